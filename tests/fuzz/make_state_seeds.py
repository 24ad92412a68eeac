#!/usr/bin/env python3
"""Write the state fuzzer's seeds (tests/fuzz/state/) from real state files.

    make_state_seeds.py OUT_DIR NAME=STATE_FILE...

Each seed is one mode byte and a file (src/pipeline/fuzz_state.c: 0 as it
is, 1 repaired after mutation, 2 repaired but for the payload size, 3
without the checksums).  Every real state becomes a mode-0 seed; the first
WCSPH one also gives the corrupted seeds below and the first DFSPH one the
DFSPH ones, each refused by a different check of thaw_state_read_mem or a
section reader.  The real states come from tiny runs of
tests/fuzz/state_scene.json (under 10 kB each), e.g.

    thaw run tests/fuzz/state_scene.json -o o_cl_dfsph --device cl \
        --set water.solver=dfsph
    thaw run tests/fuzz/state_scene.json -o o_ref_dry --frames 2 \
        --set water.enabled=false
    make_state_seeds.py tests/fuzz/state cl_dfsph=o_cl_dfsph/state.thaw ...

(the seeds kept: ref and cl, WCSPH and DFSPH, 8 frames; ref without water,
2 frames; ref after frame 0.)
"""
import os
import struct
import sys
import zlib

HEADER = 64


def sections(data):
    """[(offset of the section header, tag, body offset, body bytes)]."""
    out, off = [], HEADER
    for _ in range(struct.unpack_from('<I', data, 52)[0]):
        tag, zero, n = struct.unpack_from('<4sIQ', data, off)
        out.append((off, tag, off + 16, n))
        off += 16 + n
    return out


def fix(data, size=True):
    """Both CRC-32s (and the payload size) worked out again."""
    d = bytearray(data)
    if size:
        struct.pack_into('<Q', d, 40, len(d) - HEADER)
    struct.pack_into('<I', d, 48, zlib.crc32(bytes(d[HEADER:])) & 0xffffffff)
    struct.pack_into('<I', d, 60, zlib.crc32(bytes(d[:60])) & 0xffffffff)
    return bytes(d)


def body(data, tag):
    for s in sections(data):
        if s[1] == tag:
            return s
    raise SystemExit('no section %r' % tag)


def poke(data, off, fmt, value):
    d = bytearray(data)
    struct.pack_into(fmt, d, off, value)
    return bytes(d)


def corrupted(wet):
    ice = body(wet, b'ICE1')
    wat = body(wet, b'WAT1')
    n = struct.unpack_from('<I', wet, ice[2])[0]
    arrays = ice[2] + 24  # count, alive_count, dims[3], h
    temperature, alive, nbr = arrays, arrays + 12 * n, arrays + 13 * n
    w_count = struct.unpack_from('<I', wet, wat[2] + 16)[0]
    cut = wet[:len(wet) // 2]
    return {
        # refused at the header, checksums on (mode 0)
        'bad_magic': b'\0' + b'THAWSTAX' + wet[8:],
        'bad_version': b'\0' + fix(poke(wet, 8, '<I', 2)),
        'bad_header_crc': b'\0' + poke(wet, 60, '<I', struct.unpack_from('<I', wet, 60)[0] ^ 1),
        'bad_payload_crc': b'\0' + poke(wet, HEADER + 100, 'B', wet[HEADER + 100] ^ 0x10),
        'other_layout': b'\0' + fix(poke(wet, 16, '<Q', 0x0123456789abcdef)),
        'truncated': b'\0' + cut,
        'trailing_bytes': b'\0' + fix(wet, size=False) + b'\0' * 8,
        'header_only': b'\0' + wet[:HEADER],
        # past the checksums: mode 1 repairs them after the change
        'ice_alive_2': b'\1' + poke(wet, alive, 'B', 2),
        'ice_nan_temperature': b'\1' + poke(wet, temperature, '<I', 0x7fc00000),
        'ice_nbr_out_of_range': b'\1' + poke(wet, nbr, '<i', n),
        'ice_count_huge': b'\1' + poke(wet, ice[2], '<I', 0xffffffff),
        'ice_dims_zero': b'\1' + poke(wet, ice[2] + 8, '<I', 0),
        'water_count_huge': b'\1' + poke(wet, wat[2] + 16, '<I', 0xfffffff0),
        'water_capacity_huge': b'\1' + poke(wet, wat[2], '<I', 0xffffffff),
        'water_slots_huge': b'\1' + poke(wet, wat[2] + 28, '<I', 0xffffffff),
        'water_nan_position': b'\1' + poke(wet, wat[2] + 32, '<I', 0x7f800000),
        'section_bytes_huge': b'\1' + poke(wet, ice[0] + 8, '<Q', 1 << 62),
        'section_tag_unknown': b'\1' + poke(wet, ice[0], '<4s', b'XYZ1'),
        'section_count_0': b'\1' + poke(wet, 52, '<I', 0),
        'section_count_huge': b'\1' + poke(wet, 52, '<I', 0xffffffff),
        'physics_2': b'\1' + poke(wet, 36, '<I', 2),
        'frames_past_steps': b'\1' + poke(wet, 32, '<I', 1000),
        # mode 2: the size claim left as it is
        'payload_claims_more': b'\2' + poke(wet, 40, '<Q', len(wet)),
        'payload_claims_huge': b'\2' + poke(wet, 40, '<Q', 1 << 40),
        # mode 3: no checksums, the bytes as they are
        'nocrc_water_count': b'\3' + poke(wet, wat[2] + 16, '<I', w_count + 1),
    }


def corrupted_dfsph(d):
    """A DFSPH state's warm starts and step made what no run writes."""
    wat = body(d, b'WAT1')
    n = struct.unpack_from('<I', d, wat[2] + 16)[0]
    pi = wat[2] + wat[3] - 8 * n
    return {
        'dfsph_nan_pressure': b'\1' + poke(d, pi, '<I', 0x7fc00000),
        'dfsph_negative_pressure': b'\1' + poke(d, pi + 4 * n, '<f', -1.0),
        'dfsph_infinite_step': b'\1' + poke(d, pi - 4, '<I', 0x7f800000),
        'dfsph_solver_2': b'\1' + poke(d, pi - 8, '<I', 2),
    }


def solver(data):
    """The water section's solver (0 WCSPH, 1 DFSPH), None without water."""
    for s in sections(data):
        if s[1] == b'WAT1':
            n, ni, nc = (struct.unpack_from('<I', data, s[2] + k)[0] for k in (16, 4, 28))
            return struct.unpack_from('<I', data, s[2] + 32 + 32 * n + 8 * ni + 4 * nc)[0]
    return None


def main():
    out = sys.argv[1]
    os.makedirs(out, exist_ok=True)
    first = dfsph = None
    for arg in sys.argv[2:]:
        name, path = arg.split('=', 1)
        data = open(path, 'rb').read()
        if first is None and solver(data) == 0:
            first = data
        if dfsph is None and solver(data) == 1:
            dfsph = data
        open(os.path.join(out, name), 'wb').write(b'\0' + data)
    for name, data in list(corrupted(first).items()) + list(corrupted_dfsph(dfsph).items()):
        open(os.path.join(out, 'bad_' + name if not name.startswith('bad_') else name),
             'wb').write(data)


if __name__ == '__main__':
    main()
