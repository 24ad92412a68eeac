#!/usr/bin/env python3
"""render.samples: error against a many-sample reference, against time.

    python3 tools/samples_sweep.py THAW SCENE_OR_- [--set k=v]... [--frames N]

Runs `THAW run` on the scene (`-` for the built-in one) once per sample count
(1, 2, 4, 8, 16 and the reference's 64), --frames frames each (default 1),
and prints a markdown table for the last frame: the trace stage's median ms
over the frames (stats.jsonl), and the image's error against the 64-sample
frame: mean |difference| per channel and the share of channels off by more
than 8 levels, in 8-bit sRGB.  docs/trace.md, samples per pixel, has the
figures.  Reads PNGs with zlib alone (8-bit RGB, as thaw writes them).
"""
import json
import os
import subprocess
import sys
import tempfile
import zlib

COUNTS = [1, 2, 4, 8, 16]
REF = 64


def read_png(path):
    with open(path, 'rb') as f:
        data = f.read()
    assert data[:8] == b'\x89PNG\r\n\x1a\n', path
    pos, idat, w = 8, b'', 0
    while pos < len(data):
        n = int.from_bytes(data[pos:pos + 4], 'big')
        kind, body = data[pos + 4:pos + 8], data[pos + 8:pos + 8 + n]
        if kind == b'IHDR':
            w, h = int.from_bytes(body[0:4], 'big'), int.from_bytes(body[4:8], 'big')
            assert body[8] == 8 and body[9] == 2, 'thaw writes 8-bit RGB'
        elif kind == b'IDAT':
            idat += body
        pos += 12 + n
    raw, stride = zlib.decompress(idat), 3 * w
    out, prev = bytearray(), bytearray(stride)
    for y in range(h):
        ft, row = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = row[i - 3] if i >= 3 else 0
            b, c = prev[i], prev[i - 3] if i >= 3 else 0
            if ft == 1:
                row[i] = (row[i] + a) & 255
            elif ft == 2:
                row[i] = (row[i] + b) & 255
            elif ft == 3:
                row[i] = (row[i] + (a + b) // 2) & 255
            elif ft == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                row[i] = (row[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        out += row
        prev = row
    return out


def run(thaw, scene, extra, frames, n, tmp):
    out = os.path.join(tmp, 'spp%d' % n)
    cmd = [thaw, 'run'] + ([scene] if scene != '-' else []) + [
        '-q', '--force', '-o', out, '--frames', str(frames), '--set', 'render.samples=%d' % n
    ] + extra
    subprocess.run(cmd, check=True)
    with open(os.path.join(out, 'stats.jsonl')) as f:
        ms = sorted(json.loads(l)['ms']['trace'] for l in f)
    return out, ms[len(ms) // 2]


def main():
    thaw, scene, args = sys.argv[1], sys.argv[2], sys.argv[3:]
    frames, extra = 1, []
    while args:
        if args[0] == '--frames':
            frames, args = int(args[1]), args[2:]
        else:
            extra, args = extra + args[:2], args[2:]
    with tempfile.TemporaryDirectory() as tmp:
        last = 'frame_%04d.png' % (frames - 1)
        ref_dir, ref_ms = run(thaw, scene, extra, frames, REF, tmp)
        ref = read_png(os.path.join(ref_dir, last))
        print('| samples | trace ms (median) | x 1 sample | mean error, levels | channels off > 8 |')
        print('|---:|---:|---:|---:|---:|')
        base = None
        for n in COUNTS + [REF]:
            d, ms = (ref_dir, ref_ms) if n == REF else run(thaw, scene, extra, frames, n, tmp)
            img = read_png(os.path.join(d, last))
            diffs = [abs(a - b) for a, b in zip(img, ref)]
            base = ms if base is None else base
            print('| %d | %.1f | %.2f | %.3f | %.3f %% |' %
                  (n, ms, ms / base, sum(diffs) / len(diffs),
                   100.0 * sum(x > 8 for x in diffs) / len(diffs)))


if __name__ == '__main__':
    main()
