#!/usr/bin/env python3
"""A run killed with SIGKILL and resumed goes on exactly as if never killed.

resume_test.py THAW: tests/data/resume_scene.json (1000 ice particles, water,
a heat source, 12 frames) runs once to the end on the C path (--device ref)
and on OpenCL (--device cl, PoCL), then KILLS more times per device killed
at seeded random moments and resumed with --resume, every other one killed
again while it resumes, until it finishes; and with water.solver = dfsph
(its state holds DFSPH's last step and warm starts) once more and 3 kills
per device.  The frames must then be the
uninterrupted run's byte for byte, and so must every stats.jsonl line but
for its wall-clock times (sph_ms and the ms object, which no two runs
share).  Every other run writes its state every 3 frames (output.state_every),
so a resume also cuts back the frames and stats lines drawn after its state.

Then, on the C path: a state corrupted (a flipped byte; a bad value under a
good checksum), cut short, of another format version, of another build's
layout, of another scene, not a state at all; stats.jsonl holding fewer
lines than the state follows; a folder holding output but no state; a
state of one device resumed on the other.  Each is refused with
exit 2 and one line naming the file, and the folder is left as it was.
--resume into an empty folder starts at frame 0, and a finished run resumed
with more frames goes on as one run that long.  Without OpenCL the CL half
is skipped (exit 77; a failure under THAW_SKIP_IS_FAILURE).
"""
import os
import random
import re
import signal
import struct
import subprocess
import sys
import tempfile
import time
import zlib

THAW = sys.argv[1]
SRC = os.environ.get('THAW_SOURCE_ROOT', os.path.join(os.path.dirname(__file__), '..'))
SCENE = os.path.join(SRC, 'tests', 'data', 'resume_scene.json')
FRAMES = 12
KILLS = 6
# The wall-clock fields of a stats line: everything else must match.
WALL = re.compile(r'"sph_ms":[^,]*,|"ms":\{[^}]*\}')

failures = []


def check(ok, what):
    if not ok:
        failures.append(what)
        print('FAIL: ' + what, file=sys.stderr)


def args(device, *more):
    return [THAW, 'run', SCENE, '-q', '--device', device, '--tracer', 'cpu', *more]


def run(cmd):
    return subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                          timeout=300)


def frames_of(d):
    return sorted(n for n in os.listdir(d) if n.endswith('.png'))


def stats_of(d):
    with open(os.path.join(d, 'stats.jsonl')) as f:
        return [WALL.sub('', line) for line in f.read().splitlines()]


def same_run(d, ref, what):
    """d holds the uninterrupted run ref's frames and stats."""
    names = frames_of(d)
    check(names == frames_of(ref), '%s: frames %r' % (what, names))
    for n in names:
        with open(os.path.join(d, n), 'rb') as a, open(os.path.join(ref, n), 'rb') as b:
            if a.read() != b.read():
                check(False, '%s: %s differs from the uninterrupted run\'s' % (what, n))
                break
    got, want = stats_of(d), stats_of(ref)
    check(got == want, '%s: stats.jsonl differs: %r' % (
        what, next(((i, g, w) for i, (g, w) in enumerate(zip(got, want)) if g != w),
                   (len(got), len(want)))))
    left = [n for n in os.listdir(d) if n.endswith('.tmp')]
    check(not left, '%s: temporaries left: %r' % (what, left))


def state_frames(d):
    """The frames the state in d follows (its header), or None."""
    try:
        with open(os.path.join(d, 'state.thaw'), 'rb') as f:
            return struct.unpack_from('<I', f.read(64), 32)[0]
    except (OSError, struct.error):
        return None


def kill_at(cmd, seconds):
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    time.sleep(seconds)
    p.send_signal(signal.SIGKILL)
    p.wait()


def kills(device, tmp, rng, kills=KILLS, solver=()):
    """The uninterrupted run, then `kills` killed and resumed ones (with
    solver: the --set that picks the water's solver); returns the
    uninterrupted run's folder, or None when the device is missing."""
    tag = device + ('-dfsph' if solver else '')
    full = os.path.join(tmp, tag + '-full')
    t0 = time.monotonic()
    r = run(args(device, '-o', full, *solver))
    total = time.monotonic() - t0
    if device == 'cl' and r.returncode == 3:
        return None
    check(r.returncode == 0, '%s: the uninterrupted run exits 0: %s' % (tag, r.stderr))
    if r.returncode:
        return None
    resumed_from = set()
    device_tag = device
    device = tag
    for k in range(kills):
        out = os.path.join(tmp, '%s-kill%d' % (device, k))
        every = ['--set', 'output.state_every=%d' % (1 if k % 2 == 0 else 3), *solver]
        kill_at(args(device_tag, '-o', out, *every), rng.uniform(0.05, 0.95) * total)
        at = [state_frames(out)]
        if k % 2 == 1:  # killed again while it resumes
            kill_at(args(device_tag, '-o', out, '--resume', *every),
                    rng.uniform(0.05, 0.9) * total)
            at.append(state_frames(out))
        resumed_from.update(at)
        r = run(args(device_tag, '-o', out, '--resume', *every))
        check(r.returncode == 0, '%s kill %d: the resume exits 0: %s' % (device, k, r.stderr))
        same_run(out, full, '%s kill %d' % (device, k))
        print('%s kill %d: resumed after %s frames: the uninterrupted run\'s frames and stats' %
              (device, k, ' then '.join('no' if a is None else str(a) for a in at)))
    # the kills must land at different frames, or they test one moment (of
    # a few kills, at least one must resume from a state)
    check(len(resumed_from - {None}) >= (2 if kills > 3 else 1),
          '%s: the resumes went on from %r frames only' % (device, resumed_from))
    return full


def refused(cmd, d, what, names):
    """cmd exits 2 with one line naming the file (names: what it may
    name), and d is left as it was."""
    before = {n: os.stat(os.path.join(d, n)).st_mtime_ns for n in os.listdir(d)}
    r = run(cmd)
    lines = [l for l in r.stderr.splitlines() if l.strip()]
    check(r.returncode == 2, '%s: exit %d, not 2: %r' % (what, r.returncode, r.stderr))
    check(len(lines) == 1 and any(lines[0].startswith(n + ':') for n in names),
          '%s: one line naming %r: %r' % (what, names, r.stderr))
    after = {n: os.stat(os.path.join(d, n)).st_mtime_ns for n in os.listdir(d)}
    check(before == after, '%s: the folder changed' % what)


def patched(data, at=None, value=None, fix_crc=True):
    """The state with 4 bytes at `at` replaced, its checksums made good
    again (or not)."""
    b = bytearray(data)
    if at is not None:
        struct.pack_into('<I', b, at, value)
    if fix_crc:
        struct.pack_into('<I', b, 48, zlib.crc32(bytes(b[64:])))
        struct.pack_into('<I', b, 60, zlib.crc32(bytes(b[:60])))
    return bytes(b)


def refusals(tmp, full_ref, have_cl):
    part = os.path.join(tmp, 'part')
    r = run(args('ref', '-o', part, '--frames', '5'))
    check(r.returncode == 0, 'a 5-frame run exits 0: %s' % r.stderr)
    state = os.path.join(part, 'state.thaw')
    with open(state, 'rb') as f:
        good = f.read()
    # The ice section follows the run's: its alive flags sit after the
    # header of each (tag, 0, bytes), the run's body and the ice's scalars.
    sim_bytes = struct.unpack_from('<Q', good, 64 + 8)[0]
    ice = 64 + 16 + sim_bytes + 16
    count = struct.unpack_from('<I', good, ice)[0]
    alive_at = ice + 24 + 12 * count
    bad_alive = bytearray(good)
    bad_alive[alive_at] = 7
    flipped = bytearray(good)
    flipped[len(good) // 2] ^= 0x40
    cases = [
        ('a flipped byte', bytes(flipped)),
        ('a bad value under a good checksum', patched(bytes(bad_alive))),
        ('cut short', good[:len(good) // 2]),
        ('cut inside the header', good[:40]),
        ('another format version', patched(good, 8, 2)),
        ('an old format version', patched(good, 8, 0)),
        ('another build\'s layout', patched(good, 16, 0x12345678)),
        ('not a state', b'{"frame": 3}\n' * 10),
        ('empty', b''),
    ]
    for what, data in cases:
        with open(state, 'wb') as f:
            f.write(data)
        refused(args('ref', '-o', part, '--resume'), part, 'a state %s' % what, [state])
    with open(state, 'wb') as f:
        f.write(good)
    refused(args('ref', '-o', part, '--resume', '--set', 'air.temperature_c=50'), part,
            'a state of another scene', [state])
    if have_cl:
        refused(args('cl', '-o', part, '--resume'), part, 'a C state resumed on OpenCL', [state])
    stats = os.path.join(part, 'stats.jsonl')
    with open(stats) as f:
        text = f.read()
    with open(stats, 'w') as f:
        f.write(''.join(text.splitlines(True)[:2]))
    refused(args('ref', '-o', part, '--resume'), part, 'stats.jsonl short of its state', [stats])
    with open(stats, 'w') as f:
        f.write(text)
    os.remove(state)
    refused(args('ref', '-o', part, '--resume'), part, 'output and no state', [SCENE])
    # --resume with nothing to resume starts afresh
    fresh = os.path.join(tmp, 'fresh')
    r = run(args('ref', '-o', fresh, '--resume'))
    check(r.returncode == 0, '--resume into no folder exits 0: %s' % r.stderr)
    same_run(fresh, full_ref, '--resume into no folder')
    # a finished run resumed with more frames is one run that long
    longer = os.path.join(tmp, 'longer')
    r = run(args('ref', '-o', longer, '--frames', str(FRAMES + 3)))
    check(r.returncode == 0, 'a %d-frame run exits 0' % (FRAMES + 3))
    r = run(args('ref', '-o', fresh, '--resume', '--frames', str(FRAMES + 3)))
    check(r.returncode == 0, 'a finished run resumed with more frames: %s' % r.stderr)
    same_run(fresh, longer, 'a finished run resumed with more frames')
    refused(args('ref', '-o', fresh, '--resume', '--frames', '4'), fresh,
            'a resume with fewer frames than its state', [SCENE])


def main():
    rng = random.Random(20261223)
    with tempfile.TemporaryDirectory() as tmp:
        full_ref = kills('ref', tmp, rng)
        full_cl = kills('cl', tmp, rng)
        # DFSPH's state (its last step, both warm starts) on both devices
        dfsph = ['--set', 'water.solver=dfsph']
        kills('ref', tmp, rng, 3, dfsph)
        if full_cl:
            kills('cl', tmp, rng, 3, dfsph)
        if full_ref:
            refusals(tmp, full_ref, full_cl is not None)
    if failures:
        print('%d failed' % len(failures), file=sys.stderr)
        sys.exit(1)
    if full_cl is None:
        print('no OpenCL platform: the CL half skipped', file=sys.stderr)
        sys.exit(1 if os.environ.get('THAW_SKIP_IS_FAILURE') else 77)
    print('all resume checks passed')


main()
