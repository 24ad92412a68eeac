#!/usr/bin/env python3
"""A run killed with SIGKILL keeps exactly its finished frames.

kill_test.py THAW: runs the default scene (C path, CPU tracer, no water, a
small image) once to the end, then five more times killed at seeded random
moments.  After each kill: stats.jsonl exists, every line parses, there is
one line per frame PNG in place, frames 0..n-1 in order with the
uninterrupted run's frame, particle and triangle counts, and no temporary
file is left (stats has none; a PNG is written unnamed, O_TMPFILE, and
named only once whole).
"""
import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import time

THAW = sys.argv[1]
FRAMES = 6
ARGS = ['run', '-q', '--frames', str(FRAMES), '--set', 'render.width=64', '--set',
        'render.height=48', '--set', 'water.enabled=false', '--device', 'ref', '--tracer', 'cpu']
KILLS = 5

failures = []


def check(ok, what):
    if not ok:
        failures.append(what)
        print('FAIL: ' + what, file=sys.stderr)


def rows_of(d):
    with open(os.path.join(d, 'stats.jsonl')) as f:
        text = f.read()
    check(text == '' or text.endswith('\n'), '%s: stats ends in a whole line' % d)
    return [json.loads(l) for l in text.splitlines()]


def main():
    rng = random.Random(20261222)
    with tempfile.TemporaryDirectory() as tmp:
        full = os.path.join(tmp, 'full')
        t0 = time.monotonic()
        rc = subprocess.run([THAW] + ARGS + ['-o', full]).returncode
        total = time.monotonic() - t0
        check(rc == 0, 'the uninterrupted run exits 0 (got %d)' % rc)
        ref = rows_of(full) if rc == 0 else []
        check(len(ref) == FRAMES, 'the uninterrupted run has %d rows' % FRAMES)
        pngs_seen = set()
        for k in range(KILLS):
            out = os.path.join(tmp, 'kill%d' % k)
            p = subprocess.Popen([THAW] + ARGS + ['-o', out])
            time.sleep(rng.uniform(0.05, 0.8) * total)
            p.send_signal(signal.SIGKILL)
            p.wait()
            if not os.path.isdir(out):
                continue  # killed before the folder was made: nothing to check
            names = sorted(os.listdir(out))
            pngs = [n for n in names if n.endswith('.png')]
            left = [n for n in names if n.endswith('.tmp')]
            check(not left, 'kill %d: temporaries left: %r' % (k, left))
            if 'stats.jsonl' not in names:
                check(not pngs, 'kill %d: frames without stats.jsonl' % k)
                continue
            rows = rows_of(out)
            check(len(rows) == len(pngs),
                  'kill %d: %d stats lines for %d frames' % (k, len(rows), len(pngs)))
            check(pngs == ['frame_%04d.png' % i for i in range(len(pngs))],
                  'kill %d: frames %r' % (k, pngs))
            for i, r in enumerate(rows):
                want = ref[i] if i < len(ref) else {}
                check(all(r.get(key) == want.get(key)
                          for key in ('frame', 'particles', 'triangles')),
                      'kill %d: row %d is the uninterrupted run\'s: %r' % (k, i, r))
            pngs_seen.add(len(pngs))
            print('kill %d: %d of %d frames, stats whole' % (k, len(pngs), FRAMES))
        # the kills must land at different frames, or they test one moment
        check(len(pngs_seen) >= 2, 'kills landed at %r frames' % sorted(pngs_seen))

        # A folder holding a run's output is refused, by check as by run,
        # before anything is written; --force replaces it.
        before = {n: os.path.getmtime(os.path.join(full, n)) for n in os.listdir(full)}
        for cmd in ('check', 'run'):
            args = [THAW, cmd] + (['scenes/cube.json', '--set', 'output.dir=' + full]
                                  if cmd == 'check' else ARGS[1:] + ['-o', full])
            r = subprocess.run(args, stderr=subprocess.PIPE, stdout=subprocess.DEVNULL,
                               cwd=os.environ.get('THAW_SOURCE_ROOT', '.'))
            err = r.stderr.decode()
            check(r.returncode == 2 and len(err.strip().splitlines()) == 1 and
                  "holds another run's output" in err and full in err and 'output.dir' in err,
                  '%s into a used folder: exit %d, %r' % (cmd, r.returncode, err))
        after = {n: os.path.getmtime(os.path.join(full, n)) for n in os.listdir(full)}
        check(before == after, 'the refused run touched the folder')
        r = subprocess.run([THAW] + ARGS + ['--frames', '1', '--force', '-o', full])
        check(r.returncode == 0, '--force replaces it (exit %d)' % r.returncode)
        check(len(rows_of(full)) == 1, '--force starts the stats afresh')
    if failures:
        print('%d failed' % len(failures), file=sys.stderr)
        sys.exit(1)
    print('all kill checks passed')


main()
