#!/usr/bin/env python3
"""The key table is the one authority: every scene key of docs/scene-format.md
(whose defaults and ranges the scene_unit test holds to the table) is set in
turn just outside its range, and `thaw check` and `thaw run` must refuse it
alike: exit 2, the same one line on stderr, and `run` writes nothing (no
output folder, no file).  At each end of every range, inside it, whatever
`check` refuses (a lattice too large, say) `run` must refuse the same way.

usage: scene_limits_test.py THAW
"""
import concurrent.futures
import os
import re
import subprocess
import sys
import tempfile

THAW = sys.argv[1]
SRC = os.environ.get('THAW_SOURCE_ROOT', os.path.join(os.path.dirname(__file__), '..'))
failures = []

# Keys that only one shape takes, and the body (or source) of that shape in
# the scene below.
SHAPE_INDEX = {
    'ice[].model': 0, 'ice[].fit': 0, 'ice[].size': 1, 'ice[].radius': 2,
    'sources[].normal': 0, 'sources[].size': 0, 'sources[].radius': 1,
}
# Just outside: this share of the bound (at least of 1) beyond it, far
# above the 1e-10 rounding of the documented %.10g bounds.
STEP = 1e-6


def check(cond, what):
    if not cond:
        failures.append(what)
        print('FAIL:', what, file=sys.stderr)


def thaw(*args, env=None):
    e = dict(os.environ)
    e.update(env or {})
    p = subprocess.run([THAW, *args], capture_output=True, text=True, timeout=300, env=e)
    return p.returncode, p.stderr


def doc_rows():
    """(key, type, range) of every row of the key tables."""
    rows = []
    with open(os.path.join(SRC, 'docs', 'scene-format.md')) as f:
        for line in f:
            m = re.match(r'\| `([a-z_\[\]\.0-9]+)` \| ([^|]+) \| [^|]+ \| [^|]+ \| ([^|]+) \|', line)
            if m and ('.' in m.group(1) or m.group(1) == 'version'):
                rows.append((m.group(1), m.group(2).strip(), m.group(3).strip()))
    return rows


def path_of(key):
    if '[]' in key:
        return key.replace('[]', '[%d]' % SHAPE_INDEX.get(key, 0))
    return key


def number(x, integral):
    return str(int(x)) if integral else repr(float(x))


def values(key, typ, rng):
    """(outside, edges): values just outside the range, and its two ends."""
    m = re.match(r'\[(\S+), (\S+)\]$', rng)
    if m and typ != 'boolean':
        lo, hi = float(m.group(1)), float(m.group(2))
        integral = typ == 'integer'
        if integral:
            out, edge = [lo - 1, hi + 1], [lo, hi]
        else:
            out = [lo - max(abs(lo), 1.0) * STEP, hi + max(abs(hi), 1.0) * STEP]
            edge = [lo, hi]
        n = 3 if '×3' in typ else 2 if typ.startswith('[number,') else 1
        fmt = (lambda v: '[' + ', '.join([number(v, integral)] * n) + ']') if n > 1 else \
            (lambda v: number(v, integral))
        return [fmt(v) for v in out], [fmt(v) for v in edge]
    if typ == 'boolean':
        return ['2'], ['true', 'false']
    if typ == 'string (path)':
        return ['no/such/model.obj'], []
    m = re.search(r'< (\d+) bytes', rng)
    if m:
        out = ['x' * int(m.group(1))]
        if 'non-empty' in rng:
            out.append('""')
        if 'no `/`' in rng:
            out.append('a/b')
        return out, []
    if rng.startswith('`'):
        return ['nosuch'], [n.strip('`') for n in rng.split(', ')]
    raise ValueError('%s: no rule for type %r, range %r' % (key, typ, rng))


def scene_text(tmp):
    model = os.path.join(SRC, 'models', 'uv_sphere_triangulated.obj')
    return '''{ "version": 1,
  "ice": [ { "model": "%s", "fit": 0.03, "resolution": 8 },
           { "shape": "box", "translate": [0.05, 0, 0], "resolution": 8 },
           { "shape": "sphere", "translate": [-0.05, 0, 0], "resolution": 8 } ],
  "sources": [ { "shape": "rectangle" }, { "shape": "sphere" } ],
  "lights": [ {} ],
  "render": { "width": 16, "height": 12 },
  "simulation": { "frames": 1, "steps_per_frame": 1 },
  "output": { "dir": "%s" } }
''' % (model, os.path.join(tmp, 'out'))


def listing(tmp):
    return sorted(os.listdir(tmp))


def same_refusal(scene, out_dir, setting, what, must_refuse):
    """Check, and where check refuses, run: the same refusal, nothing
    written.  Returns 1 when both refused."""
    rc_c, err_c = thaw('check', scene, '--set', setting)
    if must_refuse:
        check(rc_c == 2, '%s: check exits 2, got %d' % (what, rc_c))
    if rc_c == 0:
        return 0
    rc_r, err_r = thaw('run', scene, '-q', '--device', 'ref', '--tracer', 'ref', '--set', setting)
    check(rc_r == rc_c, '%s: check exits %d, run %d' % (what, rc_c, rc_r))
    check(err_r == err_c, '%s: check says %r, run %r' % (what, err_c, err_r))
    lines = [l for l in err_c.splitlines() if l.strip()]
    check(len(lines) == 1, '%s: one line on stderr, got %r' % (what, err_c))
    check(err_c.startswith(scene + ':'), '%s: the message names the scene: %r' % (what, err_c))
    check(not os.path.exists(out_dir), '%s: run made the output folder' % what)
    return 1


def main():
    rows = doc_rows()
    check(len(rows) > 60, 'the docs list the keys (%d rows)' % len(rows))
    with tempfile.TemporaryDirectory() as tmp:
        scene = os.path.join(tmp, 'scene.json')
        with open(scene, 'w') as f:
            f.write(scene_text(tmp))
        rc, err = thaw('check', scene)
        check(rc == 0, 'the scene under test passes check: %s' % err)
        before = listing(tmp)
        out_dir = os.path.join(tmp, 'out')
        cases = []
        for key, typ, rng in rows:
            out, edge = values(key, typ, rng)
            path = path_of(key)
            cases += [('%s=%s' % (path, v), '%s=%s' % (path, v[:40]), True) for v in out]
            cases += [('%s=%s' % (path, v), '%s=%s (inside)' % (path, v[:40]), False)
                      for v in edge]
        # Each case is two short processes: run them side by side.
        with concurrent.futures.ThreadPoolExecutor(max_workers=4) as pool:
            refused = list(pool.map(lambda c: same_refusal(scene, out_dir, *c), cases))
        check(listing(tmp) == before, 'nothing written: %r' % (set(listing(tmp)) - set(before)))
        inside = [c for c in cases if not c[2]]
        print('%d values outside, %d ends of ranges (%d of them refused by both)' %
              (len(cases) - len(inside), len(inside), sum(r for r, c in zip(refused, cases)
                                                          if not c[2])))
    if failures:
        print('%d failed' % len(failures), file=sys.stderr)
        sys.exit(1)
    print('check and run refuse alike')


main()
