#!/usr/bin/env python3
"""Command-line behaviour of thaw: exit codes, one-line errors that name the
file and the line:col or the key path, and outputs that are whole or absent.

Asserts on exit codes and on the location a message names, never on the
wording of the message.
"""
import json
import os
import re
import shutil
import struct
import subprocess
import sys
import tempfile
import time

THAW = sys.argv[1]
SRC = os.environ.get('THAW_SOURCE_ROOT', os.path.join(os.path.dirname(__file__), '..'))
failures = []


def run(*args, env=None):
    e = dict(os.environ)
    if env:
        e.update(env)
    p = subprocess.run([THAW, *args], capture_output=True, text=True, env=e, timeout=900)
    return p.returncode, p.stdout, p.stderr


def check(cond, what):
    if not cond:
        failures.append(what)
        print('FAIL:', what, file=sys.stderr)


def one_line_error(err, what):
    lines = [l for l in err.splitlines() if l.strip()]
    check(len(lines) == 1, '%s: expected one line on stderr, got %r' % (what, err))
    return lines[0] if lines else ''


def write(tmp, name, text):
    path = os.path.join(tmp, name)
    with open(path, 'w') as f:
        f.write(text)
    return path


def main():
    rc, out, _ = run('--version')
    check(rc == 0 and out.startswith('thaw '), '--version')
    rc, out, _ = run('--help')
    check(rc == 0 and 'thaw run' in out, '--help')
    rc, _, err = run('frobnicate')
    check(rc == 2, 'unknown command exits 2')
    rc, _, err = run('run', '--device', 'gpu')
    check(rc == 2, 'bad --device exits 2')
    one_line_error(err, 'bad --device')
    rc, _, err = run('run', '--tracer', 'vulkan')
    check(rc == 2, 'bad --tracer exits 2')
    one_line_error(err, 'bad --tracer')

    with tempfile.TemporaryDirectory() as tmp:
        # A file that does not exist.
        missing = os.path.join(tmp, 'nope.json')
        rc, _, err = run('check', missing)
        check(rc == 2, 'missing scene exits 2')
        check(missing in one_line_error(err, 'missing scene'), 'missing scene names the file')

        # Control characters from input (a file name, a model's name and
        # what assimp says of it) are escaped by thaw_error_format: every
        # error is one line, and names the file as "\n", "\t", "\x01".
        odd = os.path.join(tmp, 'new\nline\t\x01.json')
        rc, _, err = run('check', odd)
        line = one_line_error(err, 'scene named with a newline')
        check(rc == 2 and line.startswith(os.path.join(tmp, 'new\\nline\\t\\x01.json') + ': '),
              'a scene named with a newline is named escaped: %r' % err)
        write(tmp, 'bad\nmodel.obj', 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n')
        odd = write(tmp, 'odd.json', '{ "version": 1, "ice": [ { "model": "bad\\nmodel.obj" } ] }')
        rc, _, err = run('check', odd)
        line = one_line_error(err, 'model named with a newline')
        check(rc == 2 and line.startswith(odd + ': ice[0].model: ') and 'bad\\nmodel.obj' in line,
              'a model named with a newline is named escaped: %r' % err)
        rc, _, err = run('check', odd, '--set', 'ice[0].model=' + os.path.join(tmp, 'no\rpe.obj'))
        line = one_line_error(err, 'model path with a carriage return')
        check(rc == 2 and '\r' not in line and 'no\\rpe.obj' in line,
              'a carriage return in a model path is escaped: %r' % err)

        # Syntax error: a missing comma on line 3 is reported at line 3 or 4.
        bad = write(tmp, 'syntax.json', '{\n  "version": 1,\n  "air": {"h": 10}\n  "floor": {}\n}\n')
        rc, _, err = run('check', bad)
        line = one_line_error(err, 'syntax error')
        check(rc == 2, 'syntax error exits 2')
        check(line.startswith(bad + ':4:') or line.startswith(bad + ':3:'),
              'syntax error names file:line:col, got %r' % line)

        # A misspelled key: the full key path is named.
        typo = write(tmp, 'typo.json',
                     '{ "version": 1, "ice": [ { "shape": "box", "size": [0.03,0.03,0.03], "resolutoin": 16 } ] }')
        rc, _, err = run('check', typo)
        line = one_line_error(err, 'misspelled key')
        check(rc == 2, 'misspelled key exits 2')
        # "file: path: ..." or, where the key's place is known, "file:line:col: path: ...".
        check(re.match(re.escape(typo) + r'(:\d+:\d+)?: ice\[0\]\.resolutoin: ', line) is not None,
              'misspelled key names the file and the path, got %r' % line)
        check('resolution' in line.split(':', 2)[-1], 'misspelled key suggests the nearest key')

        # A model that assimp cannot read: exit 2, the key's full path, no output.
        write(tmp, 'bad.ply', 'garbage\n')
        badmodel = write(tmp, 'badmodel.json', '{ "version": 1, "ice": [ { "model": "bad.ply" } ] }')
        rc, _, err = run('run', badmodel, '-o', os.path.join(tmp, 'bm'))
        check(rc == 2, 'broken model exits 2 (got %d)' % rc)
        check(one_line_error(err, 'broken model').startswith(badmodel + ': ice[0].model: '),
              'broken model names the key path: %r' % err)
        check(not os.path.exists(os.path.join(tmp, 'bm')), 'broken model leaves no output folder')

        # Out of range, through --set.
        rc, _, err = run('check', os.path.join(SRC, 'scenes', 'cube.json'), '--set', 'render.width=0')
        check(rc == 2, 'out-of-range --set exits 2')
        check('render.width' in one_line_error(err, 'out of range'), 'out of range names the key')

        # A time step past the stability limit, with substepping refused.
        rc, _, err = run('run', '-q', '-o', os.path.join(tmp, 'refuse'), '--frames', '2',
                         '--device', 'ref', '--tracer', 'ref', '--set', 'thermal.substep=refuse')
        check(rc == 2, 'refused time step exits 2 (got %d)' % rc)
        check(one_line_error(err, 'refused dt').startswith('<default>: '), 'refused dt names the scene')

        # thaw check prints resolved parameters.
        rc, out, _ = run('check', os.path.join(SRC, 'scenes', 'cube.json'))
        check(rc == 0 and 'render.width' in out and 'simulation.dt' in out, 'check prints parameters')

        # A missing device under --device cl: exit 3, one line.
        rc, _, err = run('run', '-q', '-o', os.path.join(tmp, 'nodev'), '--frames', '1',
                         '--device', 'cl', env={'THAW_CL_PLATFORM': '99'})
        check(rc == 3, 'missing OpenCL platform under --device cl exits 3 (got %d)' % rc)
        one_line_error(err, 'missing device')

        # No OpenCL platform at all (ocl-icd given an empty vendor folder):
        # --device auto, the default, runs the C twins with one warning;
        # --device cl refuses with exit 3 and writes no frame.
        empty = os.path.join(tmp, 'no-icd')
        os.mkdir(empty)
        small = ('--frames', '1', '--set', 'render.width=32', '--set', 'render.height=24',
                 '--tracer', 'ref')
        rc, _, err = run('run', '-o', os.path.join(tmp, 'auto'), *small,
                         env={'OCL_ICD_VENDORS': empty})
        warned = [l for l in err.splitlines() if 'C twins' in l]
        check(rc == 0 and len(warned) == 1 and
              os.path.exists(os.path.join(tmp, 'auto', 'frame_0000.png')),
              '--device auto without OpenCL runs the C twins with one warning (rc %d, %r)'
              % (rc, err[-300:]))
        rc, _, err = run('run', '-q', '-o', os.path.join(tmp, 'strict'), '--device', 'cl',
                         *small, env={'OCL_ICD_VENDORS': empty})
        check(rc == 3 and not os.path.exists(os.path.join(tmp, 'strict', 'frame_0000.png')),
              '--device cl without OpenCL exits 3 and writes no frame (got %d)' % rc)
        one_line_error(err, '--device cl without OpenCL')

        # The CPU tracer draws the C twin's frame byte for byte; --tracer auto
        # says under -v which tracer ran, the CPU one where GL is llvmpipe.
        tiny = ('--frames', '1', '--set', 'render.width=48', '--set', 'render.height=32',
                '--device', 'ref')
        frames = {}
        for tracer in ('cpu', 'ref'):
            d = os.path.join(tmp, 'tracer-' + tracer)
            rc, _, err = run('run', '-q', '-o', d, '--tracer', tracer, *tiny)
            check(rc == 0, '--tracer %s exits 0: %s' % (tracer, err[-300:]))
            png = os.path.join(d, 'frame_0000.png')
            if os.path.exists(png):
                with open(png, 'rb') as f:
                    frames[tracer] = f.read()
        check(len(frames) == 2 and frames['cpu'] == frames['ref'],
              '--tracer cpu writes the C twin\'s frame')
        rc, _, err = run('run', '-v', '-o', os.path.join(tmp, 'tracer-auto'), *tiny)
        ran = [l for l in err.splitlines() if '; tracer: ' in l]
        check(rc == 0 and len(ran) == 1 and re.search(r'tracer: (GL|CPU)\b', ran[0]),
              '-v names the tracer --tracer auto ran: %r' % err[-400:])
        if ran and 'llvmpipe' in err:
            check('tracer: CPU' in ran[0], 'auto traces on the CPU over llvmpipe: %r' % ran)

        # render.water = metaballs: GL draws it (where there is GL at all;
        # exit 3 without), auto traces it on the CPU.
        mb = ('--set', 'render.water=metaballs')
        rc, _, err = run('run', '-q', '-o', os.path.join(tmp, 'mb-gl'), '--tracer', 'gl',
                         *tiny, *mb)
        if rc != 3:
            check(rc == 0 and os.path.exists(os.path.join(tmp, 'mb-gl', 'frame_0000.png')),
                  'GL draws metaballs, exit 0: %d %r' % (rc, err[-300:]))
        rc, _, err = run('run', '-v', '-o', os.path.join(tmp, 'mb-auto'), *tiny, *mb)
        ran = [l for l in err.splitlines() if '; tracer: ' in l]
        check(rc == 0 and len(ran) == 1 and 'tracer: CPU' in ran[0],
              'auto traces metaballs on the CPU: %r' % err[-400:])

        # An output folder that cannot be made: exit 2, nothing written.
        blocker = write(tmp, 'blocker', 'x')
        rc, _, err = run('run', '-q', '-o', os.path.join(blocker, 'sub'), '--frames', '1')
        check(rc == 2, 'uncreatable output folder exits 2 (got %d)' % rc)

        # A small run of the default scene: frames, stats, no temporaries.
        # The C path, so that this test needs no OpenCL (the golden test
        # runs the CL path).
        outdir = os.path.join(tmp, 'out')
        # The thesis's water (WCSPH, one particle per V_d), so that frame 1
        # has drops: the default's coarser particles first drip in frame 4.
        small = ['--set', 'render.width=64', '--set', 'render.height=48', '--set',
                 'water.solver=wcsph', '--set', 'water.particle_size=1']
        rc, _, err = run('run', '-q', '-o', outdir, '--frames', '2', *small, '--device', 'ref',
                         '--tracer', 'ref')
        check(rc == 0, 'default run exits 0: %s' % err)
        check(err.strip() == '', '-q prints nothing: %r' % err)
        names = sorted(os.listdir(outdir)) if os.path.isdir(outdir) else []
        check(names == ['frame_0000.png', 'frame_0001.png', 'state.thaw', 'stats.jsonl'],
              'outputs: %r' % names)
        if 'stats.jsonl' in names:
            with open(os.path.join(outdir, 'stats.jsonl')) as f:
                rows = [json.loads(l) for l in f]
            check(len(rows) == 2, 'one stats row per frame')
            for r in rows:
                check(r['particles'] > 0 and r['triangles'] > 0 and 'thermal' in r['ms'],
                      'stats row fields: %r' % r)
            # frame 1 follows 60 steps of 1 s, one water call each, sharing
            # the frame's 1000 substeps: 16 a call, 960 a frame
            if len(rows) == 2:
                r = rows[1]
                check(r['sph_substeps'] == 960 and 0 < r['sph_time_s'] < 60 and
                      r['sph_ms'] > 0 and r['water_coasted'] >= 0 and 'water' in r['ran'],
                      'water stats of a frame: %r' % r)

        # --resume (tests/resume_test.py has the kills and the bad states):
        # check takes the folder of this scene's run with its state, as run
        # does; a state of other settings is refused by both with one line
        # naming it; a finished run resumed draws nothing.
        default = os.path.join(SRC, 'src', 'scene', 'default.json')  # the built-in scene
        other = small[:1] + ['render.width=80'] + small[2:]
        resume = ['--set', 'output.dir=' + outdir, '--set', 'output.resume=true']
        rc, out, _ = run('--help')
        check('--resume' in out, '--help names --resume')
        rc, _, err = run('check', default, *resume, *small)
        check(rc == 0, 'check takes the folder of a run to resume: %d %r' % (rc, err))
        before = {n: os.path.getmtime(os.path.join(outdir, n)) for n in names}
        rc, _, err = run('run', '-q', '--resume', '-o', outdir, '--frames', '2', *small,
                         '--device', 'ref', '--tracer', 'ref')
        check(rc == 0 and err.strip() == '', 'a finished run resumed: %d %r' % (rc, err))
        check(sorted(os.listdir(outdir)) == names, 'a finished run resumed keeps its files')
        check(all(os.path.getmtime(os.path.join(outdir, n)) == t
                  for n, t in before.items() if n.endswith('.png')),
              'a finished run resumed draws no frame')
        state = os.path.join(outdir, 'state.thaw')
        rc_c, _, err_c = run('check', default, *resume, *other)
        rc_r, _, err_r = run('run', '-q', '--resume', '-o', outdir, *other, '--device', 'ref',
                             '--tracer', 'ref')
        line = one_line_error(err_c, 'check --resume with other settings')
        check(rc_c == 2 and line.startswith(state + ': '),
              'check --resume with other settings names the state: %d %r' % (rc_c, line))
        check(rc_r == rc_c and err_r == err_c,
              'run --resume with other settings as check: %r, %r' % (err_c, err_r))

    # What run refuses, check refuses first, with the same line, and run
    # writes nothing: the four cases of issue 11.
    with tempfile.TemporaryDirectory() as tmp:
        cube = os.path.join(SRC, 'scenes', 'cube.json')
        out = os.path.join(tmp, 'out')

        def alike(what, scene, *sets, env=None):
            args = [a for s in sets for a in ('--set', s)]
            rc_c, _, err_c = run('check', scene, *args, env=env)
            rc_r, _, err_r = run('run', scene, '-q', '-o', out, '--device', 'ref',
                                 '--tracer', 'ref', *args, env=env)
            check(rc_c == 2, '%s: check exits 2 (got %d)' % (what, rc_c))
            check(rc_r == rc_c and err_r == err_c,
                  '%s: run as check: %r, %r' % (what, err_c, err_r))
            check(not os.path.exists(out), '%s: run made the output folder' % what)
            return one_line_error(err_c, what)

        line = alike('max_depth 20', cube, 'render.max_depth=20')
        check(line.startswith(cube + ': render.max_depth: '), 'max_depth names the key: %r' % line)
        line = alike('resolution 512', cube, 'ice[0].resolution=512')
        check(line.startswith(cube + ': ice[0].resolution: '),
              'the lattice names the key: %r' % line)
        line = alike('dt past the limit', cube, 'thermal.substep=refuse')
        check(line.startswith(cube + ': simulation.dt: '), 'the dt names the key: %r' % line)
        line = alike('memory', cube, env={'THAW_MEMORY_AVAILABLE': '1000000'})
        check(line.startswith(cube + ': ice[0].resolution: '), 'memory names the key: %r' % line)
        # The estimate before allocating (docs/reliability.md, "Estimates"),
        # against a stated memory (THAW_MEMORY_AVAILABLE, bytes) so that the
        # test does not depend on this machine's: a 16384^2 image is 1792 MiB
        # of it, refused at render.width under 1 GiB, run under 64 GiB.
        big = ('render.width=16384', 'render.height=16384')
        gib = {'THAW_MEMORY_AVAILABLE': str(1 << 30)}
        line = alike('a 16384^2 image in 1 GiB', cube, *big, env=gib)
        mibs = [float(x) for x in re.findall(r'(\d+) MiB', line)]
        check(line.startswith(cube + ': render.width: ') and mibs and 1792 < mibs[0] < 2200 and
              mibs[-1] == 1024, 'the image names render.width and the estimate: %r' % line)
        rc, printed, err = run('check', cube, *[a for b in big for a in ('--set', b)],
                               env={'THAW_MEMORY_AVAILABLE': str(64 << 30)})
        mem = [l for l in printed.splitlines() if l.startswith('# memory: about ')]
        work = [l for l in printed.splitlines() if l.startswith('# work: ')]
        depth = re.search(r'^render\.max_depth = (\d+)', printed, re.M)
        check(rc == 0 and len(mem) == 1 and 'image 1792.0' in mem[0] and
              '65536 MiB available (THAW_MEMORY_AVAILABLE)' in mem[0] and len(work) == 1 and
              depth and 'up to %d rays a frame' % (16384 * 16384 * (int(depth.group(1)) + 1))
              in work[0], 'check prints the memory and the work: %d %r %r'
              % (rc, printed[-600:], err))
        # A large lattice and a large image together: each names its key.
        line = alike('lattice 256 in 1 GiB', cube, 'ice[0].resolution=256', env=gib)
        check(line.startswith(cube + ': ice[0].resolution: '), 'the lattice names its key: %r' % line)
        rc, _, err = run('run', cube, '-v', '-o', os.path.join(tmp, 'est'), '--frames', '1',
                         '--device', 'ref', '--tracer', 'ref', '--set', 'render.width=32',
                         '--set', 'render.height=24')
        check(rc == 0 and re.search(r'memory: about [\d.]+ MiB \(lattice .*surface .*BVH .* '
                                    r'MiB available \(', err) and 'work: ' in err,
              'run -v prints the estimate: %r' % err[-600:])

        # Broken models: check opens them as run does.
        models = {
            'empty.obj': '',
            'truncated.obj': 'v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 3',
            'nan.obj': 'v nan 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n',
            'bad_index.obj':
                'v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 3 9\nf 2 3 4\n',
            'flat.obj': 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n',
        }
        for name, text in models.items():
            write(tmp, name, text)
        with open(os.path.join(tmp, 'random.ply'), 'wb') as f:
            f.write(bytes((i * 7919 + 13) % 251 for i in range(4096)))
        with open('/etc/passwd') as f:
            write(tmp, 'passwd.obj', f.read())
        for name in list(models) + ['random.ply', 'passwd.obj', '/etc/passwd']:
            scene = write(tmp, 'm.json', '{ "version": 1, "ice": [ { "model": "%s" } ] }' % name)
            line = alike('model %s' % name, scene)
            check(line.startswith(scene + ': ice[0].model: '),
                  'model %s names the key: %r' % (name, line))

        # Headers that claim more than the file holds are refused before
        # assimp reserves for them (src/import/import.c): the line names
        # the count claimed, which assimp's own messages never do, and the
        # refusal is quick (assimp spends over 20 s and 1.2 GB on the OFF).
        tri = struct.pack('<12fH', 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0)
        crafted = {
            # 80-byte header + uint32 count, 50 bytes a triangle: 4 here
            'huge.stl': (b'x' * 80 + struct.pack('<I', 0xffffffff) + tri * 4, '4294967295'),
            # 2^31 + 4 triangles: 50 times it wraps to 200 in 32 bits
            'wrap.stl': (b'x' * 80 + struct.pack('<I', 2 ** 31 + 4) + tri * 4, '2147483652'),
            'short.stl': (b'x' * 80 + struct.pack('<I', 5) + tri * 4, ' 5 '),
            'vertices.off': (b'OFF\n1000000000 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n'
                             b'3 0 1 3\n3 0 2 3\n3 1 2 3\n', '1000000000'),
            'faces.off': (b'OFF 4 1000000000 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n3 0 1 3\n'
                          b'3 0 2 3\n3 1 2 3\n', '1000000000'),
            # the fuzzer's: assimp takes the counts across lines
            'lines.off': (b'OFF\n1000000000\n1000000000 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n'
                          b'3 0 1 2\n3 0 1 3\n3 0 2 3\n3 1 2 3\n', '1000000000'),
            # the fuzzer's: a second vertex element overruns assimp's array
            'twice.ply': (b'ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n'
                          b'element vertex 4\nproperty float nz\nelement face 1\n'
                          b'property list uchar int vertex_indices\nend_header\n'
                          b'0\n1\n2\n0\n0\n0\n0\n3 0 1 2\n', "'vertex' twice"),
        }
        for name, (data, count) in crafted.items():
            with open(os.path.join(tmp, name), 'wb') as f:
                f.write(data)
            scene = write(tmp, 'm.json', '{ "version": 1, "ice": [ { "model": "%s" } ] }' % name)
            t0 = time.monotonic()
            line = alike('model %s' % name, scene)
            took = time.monotonic() - t0
            check(line.startswith(scene + ': ice[0].model: ') and count in line,
                  'model %s is refused by its header count: %r' % (name, line))
            check(took < 20, 'model %s refused in %.1f s (check and run)' % (name, took))
        # the good ones beside them still load: a 2 cm tetrahedron
        v = [(0, 0, 0), (0.02, 0, 0), (0, 0.02, 0), (0, 0, 0.02)]
        faces = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]
        good = {
            'tetra.stl': b'x' * 80 + struct.pack('<I', 4) + b''.join(
                struct.pack('<3f', 0, 0, 0) + b''.join(struct.pack('<3f', *v[i]) for i in f) +
                b'\0\0' for f in faces),
            'tetra.off': ('OFF\n# a comment\n4 4 6\n' + ''.join('%g %g %g\n' % p for p in v) +
                          ''.join('3 %d %d %d\n' % f for f in faces)).encode(),
            # an OBJ whose material library is no MTL but a program (the
            # fuzzer's: assimp's MTL parser crashed on one); thaw lets
            # assimp open no file of an OBJ's but the OBJ itself
            'tetra_mtl.obj': ('mtllib prog\n' + ''.join('v %g %g %g\n' % p for p in v) +
                              ''.join('f %d %d %d\n' % tuple(i + 1 for i in f)
                                      for f in faces)).encode(),
        }
        shutil.copy(THAW, os.path.join(tmp, 'prog'))
        for name, data in good.items():
            with open(os.path.join(tmp, name), 'wb') as f:
                f.write(data)
            scene = write(tmp, 'm.json', '{ "version": 1, "ice": [ { "model": "%s" } ] }' % name)
            rc, _, err = run('check', scene)
            check(rc == 0, 'a good %s loads: %r' % (name, err))

    # Several ice bodies share one lattice: the three 2 cm cubes of
    # scenes/cubes.json at h = 1 mm hold 3 x 20^3 particles (the one turned by
    # 30 degrees within 1 %, as its faces cross the rows obliquely).
    with tempfile.TemporaryDirectory() as tmp:
        rc, _, err = run('run', os.path.join(SRC, 'scenes', 'cubes.json'), '-q', '-o', tmp,
                         '--frames', '1', '--device', 'ref', '--tracer', 'ref',
                         '--set', 'render.width=32', '--set', 'render.height=24')
        check(rc == 0, 'several ice bodies run: %s' % err)
        if rc == 0:
            with open(os.path.join(tmp, 'stats.jsonl')) as f:
                row = json.loads(f.readline())
            check(abs(row['particles'] - 3 * 20 ** 3) <= 80, 'merged lattice holds every body: %r' % row['particles'])

    if failures:
        print('%d failed' % len(failures), file=sys.stderr)
        sys.exit(1)
    print('all CLI checks passed')


main()
