#!/usr/bin/env python3
"""Run each libFuzzer target for a fixed time over a copy of its seed corpus.

    run_fuzz.py --seconds N NAME=MAX_LEN[=BINARY]...

A target given with its binary (a -Dfuzz=true clang build) runs that
binary.  Otherwise this builds the targets with clang, ASan and UBSan
(-fno-sanitize-recover=all) in the scratch folder fuzz-build of the build
root, configuring it on first use.  No clang, or a clang that cannot link
libFuzzer, is a skip (exit 77; a failure under THAW_SKIP_IS_FAILURE).

Each target runs over a fresh copy of tests/fuzz/NAME in fuzz-work/NAME
(libFuzzer adds what it finds there, never to the seeds), with the
dictionary tests/fuzz/NAME.dict when there is one.  A crash, a
sanitizer report, a leak, an input slower than 30 s or a process over
2 GiB fails the test; libFuzzer writes the input to fuzz-artifacts/NAME/,
and the line printed says how to replay it.  THAW_FUZZ_SECONDS overrides
--seconds (a long run: docs/reliability.md, "Fuzzing").
"""
import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import time

SRC = os.environ.get('THAW_SOURCE_ROOT') or os.path.dirname(os.path.dirname(os.path.dirname(
    os.path.abspath(__file__))))
BUILD = os.environ.get('THAW_BUILD_ROOT') or os.getcwd()
# One input may take this long (s) before libFuzzer calls it a hang.
INPUT_TIMEOUT_S = 30
# A target process may grow to this (MiB); assimp asking for a mesh header's
# billions of vertices is a finding, not something to wait out.
RSS_LIMIT_MB = 2048


def skip(msg):
    print('SKIP: ' + msg)
    sys.exit(1 if os.environ.get('THAW_SKIP_IS_FAILURE') else 77)


def scratch_build(names):
    """Build fuzz_NAME for each name in BUILD/fuzz-build; {name: path}."""
    clang = shutil.which('clang') or shutil.which('clang-14')
    if not clang:
        skip('clang is not installed (tools/install-deps.sh installs it)')
    meson = shutil.which('meson')
    scratch = os.path.join(BUILD, 'fuzz-build')
    if not os.path.exists(os.path.join(scratch, 'build.ninja')):
        shutil.rmtree(scratch, ignore_errors=True)
        env = dict(os.environ, CC=clang)
        subprocess.run([meson, 'setup', scratch, SRC, '-Dfuzz=true',
                        '-Db_sanitize=address,undefined', '-Db_lundef=false',
                        '-Dc_args=-fno-sanitize-recover=all'],
                       env=env, check=True, stdout=subprocess.DEVNULL)
    intro = json.loads(subprocess.run([meson, 'introspect', '--targets', scratch],
                                      check=True, capture_output=True, text=True).stdout)
    found = {t['name']: t['filename'][0] for t in intro}
    missing = [n for n in names if 'fuzz_' + n not in found]
    if missing:
        skip('clang cannot link -fsanitize=fuzzer (libclang-rt-14-dev missing?): '
             'no fuzz_%s in %s' % (', fuzz_'.join(missing), scratch))
    subprocess.run([meson, 'compile', '-C', scratch] + ['fuzz_' + n for n in names],
                   check=True, stdout=subprocess.DEVNULL)
    return {n: found['fuzz_' + n] for n in names}


def run_target(name, max_len, exe, seconds):
    seeds = os.path.join(SRC, 'tests', 'fuzz', name)
    work = os.path.join(BUILD, 'fuzz-work', name)
    artifacts = os.path.join(BUILD, 'fuzz-artifacts', name) + '/'
    shutil.rmtree(work, ignore_errors=True)
    shutil.copytree(seeds, work)
    shutil.rmtree(artifacts, ignore_errors=True)
    os.makedirs(artifacts)
    n_seeds = len(os.listdir(work))
    log = artifacts + 'fuzz.log'
    # Leaks inside assimp are suppressed by library (tests/lsan.supp); the
    # full malloc stacks that needs come from the slow unwinder.
    env = dict(os.environ,
               ASAN_OPTIONS='halt_on_error=1:detect_leaks=1:fast_unwind_on_malloc=0',
               LSAN_OPTIONS='suppressions=%s:print_suppressions=0' % os.path.join(
                   SRC, 'tests', 'lsan.supp'),
               UBSAN_OPTIONS='halt_on_error=1:print_stacktrace=1')
    cmd = [exe, '-max_total_time=%d' % seconds, '-max_len=%d' % max_len,
           '-timeout=%d' % INPUT_TIMEOUT_S, '-rss_limit_mb=%d' % RSS_LIMIT_MB,
           '-print_final_stats=1', '-artifact_prefix=' + artifacts]
    if os.path.exists(seeds + '.dict'):
        cmd.append('-dict=' + seeds + '.dict')
    cmd.append(work)
    t0 = time.monotonic()
    with open(log, 'w') as f:
        rc = subprocess.run(cmd, env=env, stdout=f, stderr=subprocess.STDOUT).returncode
    wall = time.monotonic() - t0
    with open(log, errors='replace') as f:
        text = f.read()
    execs = re.search(r'stat::number_of_executed_units:\s*(\d+)', text)
    print('%s: %s executions in %.0f s, corpus %d -> %d files, exit %d (log %s)' % (
        name, execs.group(1) if execs else '?', wall, n_seeds, len(os.listdir(work)), rc, log))
    if rc != 0:
        print('\n'.join(text.splitlines()[-60:]))
        for a in sorted(os.listdir(artifacts)):
            if a != 'fuzz.log':
                print('FAIL %s: replay with: %s %s%s' % (name, exe, artifacts, a))
        return False
    return True


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--seconds', type=int, required=True)
    ap.add_argument('targets', nargs='+', metavar='NAME=MAX_LEN[=BINARY]')
    args = ap.parse_args()
    seconds = int(os.environ.get('THAW_FUZZ_SECONDS') or args.seconds)
    targets = [t.split('=', 2) for t in args.targets]
    exes = {t[0]: t[2] for t in targets if len(t) == 3}
    need = [t[0] for t in targets if len(t) < 3]
    if need:
        exes.update(scratch_build(need))
    ok = True
    for t in targets:
        ok = run_target(t[0], int(t[1]), exes[t[0]], seconds) and ok
    return 0 if ok else 1


if __name__ == '__main__':
    sys.exit(main())
