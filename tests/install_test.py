#!/usr/bin/env python3
"""meson install: the command, its man page, the scenes and models (issue 16).

    install_test.py BUILD_DIR SOURCE_ROOT

Installs the build into a scratch folder (meson install --destdir), then from
another folder, with only the installed copy on hand:
- `thaw check scenes/bunny.json` finds the scene and its model under
  share/thaw, and `thaw run scenes/bunny.json` (small: 16 voxels across, one
  frame of one step, 32x24) writes its frame;
- a scene found nowhere is refused with exit 2 and one line naming it as
  given; a path that exists in the working folder wins over the installed one;
- the man page is installed, groff renders it with no warning, and it names
  every command, every option of `thaw --help` and every exit status.
"""
import os
import re
import subprocess
import sys
import tempfile

failures = 0


def check(ok, what):
    global failures
    if not ok:
        failures += 1
        print('FAIL: ' + what, file=sys.stderr)


def main():
    build, src = sys.argv[1], sys.argv[2]
    with tempfile.TemporaryDirectory() as tmp:
        dest = os.path.join(tmp, 'dest')
        r = subprocess.run(['meson', 'install', '-C', build, '--no-rebuild', '--quiet',
                            '--destdir', dest], capture_output=True, text=True)
        check(r.returncode == 0, 'meson install: %s %s' % (r.stdout, r.stderr))
        exes = [os.path.join(d, f) for d, _, fs in os.walk(dest) for f in fs
                if f == 'thaw' and os.path.basename(d) == 'bin']
        check(len(exes) == 1, 'one installed thaw: %r' % exes)
        if len(exes) != 1:
            return 1
        thaw = exes[0]
        share = os.path.join(os.path.dirname(os.path.dirname(thaw)), 'share')
        for rel in ['thaw/scenes/bunny.json', 'thaw/models/bun_zipper.ply',
                    'thaw/models/README.md', 'man/man1/thaw.1']:
            check(os.path.isfile(os.path.join(share, rel)), 'installed: share/' + rel)

        work = os.path.join(tmp, 'elsewhere')
        os.mkdir(work)

        def run(*args):
            return subprocess.run([thaw] + list(args), cwd=work, capture_output=True,
                                  text=True, timeout=300)

        r = run('check', 'scenes/bunny.json')
        check(r.returncode == 0 and 'bun_zipper.ply' in r.stdout,
              'check scenes/bunny.json from the installed copy: %d %s' % (r.returncode,
                                                                         r.stderr))
        small = ['--set', 'ice[0].resolution=16', '--set', 'simulation.steps_per_frame=1',
                 '--set', 'render.width=32', '--set', 'render.height=24', '--device', 'ref',
                 '--tracer', 'ref', '-q']
        r = run('run', 'scenes/bunny.json', '-o', 'out', '--frames', '1', *small)
        check(r.returncode == 0 and os.path.isfile(os.path.join(work, 'out', 'frame_0000.png')),
              'run scenes/bunny.json from the installed copy: %d %s' % (r.returncode, r.stderr))

        r = run('check', 'scenes/no_such_scene.json')
        lines = r.stderr.strip().splitlines()
        check(r.returncode == 2 and len(lines) == 1 and
              lines[0].startswith('scenes/no_such_scene.json'),
              'a scene found nowhere: exit 2, one line naming it: %d %r' % (r.returncode,
                                                                           r.stderr))
        # the working folder's own scenes/bunny.json comes first
        os.mkdir(os.path.join(work, 'scenes'))
        with open(os.path.join(work, 'scenes', 'bunny.json'), 'w') as f:
            f.write('{"version": 1, "ice": [{"shape": "sphere", "radius": 0.01}], '
                    '"output": {"dir": "out2"}}\n')
        r = run('check', 'scenes/bunny.json')
        check(r.returncode == 0 and 'bun_zipper.ply' not in r.stdout and
              'sphere' in r.stdout, 'a scene in the working folder wins: %s' % r.stderr)

        # the man page
        page = os.path.join(share, 'man', 'man1', 'thaw.1')
        r = subprocess.run(['groff', '-man', '-ww', '-z', page], capture_output=True,
                           text=True)
        check(r.returncode == 0 and r.stderr == '', 'groff renders thaw.1 cleanly: %s' %
              r.stderr)
        with open(page) as f:
            text = f.read().replace('\\-', '-')
        r = run('--help')
        options = set(re.findall(r'(?<![\w-])(--?[a-zA-Z][\w-]*)', r.stdout))
        check(len(options) > 15, 'options found in --help: %r' % sorted(options))
        for o in sorted(options):
            check(re.search(r'(?<![\w-])' + re.escape(o) + r'(?![\w-])', text) is not None,
                  'thaw.1 names %s' % o)
        for c in ['run', 'check', 'bench thermal', 'bench water', 'bench trace']:
            check('.B %s' % c in text, 'thaw.1 has the command %s' % c)
        status = text[text.index('.SH EXIT STATUS'):]
        for code in ['0', '2', '3']:
            check('.B %s\n' % code in status, 'thaw.1 explains exit status %s' % code)
        check(os.path.getsize(os.path.join(src, 'docs', 'thaw.1')) == os.path.getsize(page),
              'the installed page is docs/thaw.1')
    print('%d failed' % failures)
    return 1 if failures else 0


if __name__ == '__main__':
    sys.exit(main())
