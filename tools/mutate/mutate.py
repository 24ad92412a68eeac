#!/usr/bin/env python3
"""Mutation check: does the fast test suite notice a wrong implementation?

Each entry of catalogue.json is one single-place change to the physics or
the renderer (a sign, a constant x0.5 or x2, an exponent, a term removed, an
index off by one): the file, the exact text to find (it must occur once) and
its replacement.  This script copies the source tree to a scratch folder,
builds it once, checks that the fast suite passes there unmutated, then for
each mutation applies it, rebuilds, runs the fast suite (stopping at the
first failing test) and puts the file back.  A mutation is *killed* when a
test fails or times out, *survived* when the whole suite passes; one that
does not compile is reported as such (a catalogue error, not a kill).

The fast suite is every meson test but the slow scene-scale ones (the dam
break, the water scene, golden) and the checks of the test harness itself.

    tools/mutate/mutate.py                  # the whole catalogue
    tools/mutate/mutate.py --subset ci      # the entries marked "ci" (CI runs these)
    tools/mutate/mutate.py --only ID,ID     # some entries
    tools/mutate/mutate.py --docs docs/testing.md   # rewrite the report there

Exit status: 0 when every mutation run was killed, 1 when one survived or
did not build, 2 for bad usage or an unmutated suite that already fails.
"""
import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
SLOW = {"validation_water_dambreak", "validation_water_scene", "golden"}
HARNESS = {"mutation_ci", "honest_skips", "format"}
BEGIN = "<!-- mutation-report:begin -->"
END = "<!-- mutation-report:end -->"


def say(*a):
    print(*a, flush=True)


def source_files(root):
    """Tracked and untracked-but-not-ignored files; every file without git."""
    try:
        out = subprocess.run(["git", "-C", root, "ls-files", "-co", "--exclude-standard", "-z"],
                             check=True, capture_output=True).stdout
        return [f for f in out.decode().split("\0") if f and os.path.isfile(os.path.join(root, f))]
    except (OSError, subprocess.CalledProcessError):
        files = []
        for d, dirs, names in os.walk(root):
            dirs[:] = [x for x in dirs if x not in (".git", "build") and not x.startswith("build")]
            files += [os.path.relpath(os.path.join(d, n), root) for n in names]
        return files


def copy_tree(root, dst):
    for f in source_files(root):
        os.makedirs(os.path.dirname(os.path.join(dst, f)), exist_ok=True)
        shutil.copy2(os.path.join(root, f), os.path.join(dst, f))


def clean_env():
    env = dict(os.environ)
    # An outer CI run's strictness must not turn an inner skip into a kill.
    env.pop("THAW_SKIP_IS_FAILURE", None)
    for k in list(env):
        if k.startswith("MESON_"):
            env.pop(k)
    return env


def run(cmd, cwd=None, timeout=None):
    t0 = time.monotonic()
    try:
        p = subprocess.run(cmd, cwd=cwd, env=clean_env(), capture_output=True, text=True,
                           timeout=timeout)
        return p.returncode, p.stdout + p.stderr, time.monotonic() - t0
    except subprocess.TimeoutExpired as e:
        out = (e.stdout or b"").decode(errors="replace") if isinstance(e.stdout, bytes) else (e.stdout or "")
        return 124, out, time.monotonic() - t0


def fast_tests(build):
    rc, out, _ = run(["meson", "test", "-C", build, "--list"])
    if rc:
        raise SystemExit("mutate: meson test --list failed:\n" + out)
    names = []
    for line in out.splitlines():
        m = re.match(r"^\S+:\S+ / (\S+)$", line.strip())
        if m and m.group(1) not in SLOW | HARNESS:
            names.append(m.group(1))
    return names


def first_failure(out):
    for line in out.splitlines():
        m = re.search(r"/ (\S+)\s+(FAIL|TIMEOUT|ERROR)", line)
        if m:
            return m.group(1) + (" (timeout)" if m.group(2) == "TIMEOUT" else "")
    return "?"


def suite(build, tests, timeout_mult):
    return run(["meson", "test", "-C", build, "--maxfail", "1", "--no-rebuild",
                "--timeout-multiplier", str(timeout_mult)] + tests)


def report_md(results, total_s, tests):
    killed = sum(r["status"] == "killed" for r in results)
    lines = [f"{killed} of {len(results)} mutations killed by the fast suite "
             f"({len(tests)} tests), {total_s / 60:.1f} min in all.", "",
             "| id | file | mutation | result | first failing test | s |",
             "|---|---|---|---|---|---|"]
    for r in results:
        lines.append(f"| `{r['id']}` | `{r['file']}` | {r['what']} | {r['status']} | "
                     f"{r.get('killer', '')} | {r['seconds']:.0f} |")
    return "\n".join(lines) + "\n"


def write_docs(path, md):
    text = open(path).read() if os.path.exists(path) else ""
    if BEGIN in text and END in text:
        a, rest = text.split(BEGIN, 1)
        _, b = rest.split(END, 1)
        text = a + BEGIN + "\n" + md + END + b
    else:
        text += "\n" + BEGIN + "\n" + md + END + "\n"
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, path)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--catalogue", default=os.path.join(HERE, "catalogue.json"))
    ap.add_argument("--only", help="comma-separated mutation ids")
    ap.add_argument("--subset", choices=["ci"], help="only the entries marked for CI")
    ap.add_argument("--rev", help="mutate this git revision instead of the working tree")
    ap.add_argument("--workdir", help="scratch folder (default: a new temporary one)")
    ap.add_argument("--report", help="write the Markdown report here")
    ap.add_argument("--docs", help="replace the report section of this Markdown file")
    ap.add_argument("--timeout-multiplier", type=float, default=0.2,
                    help="of each test's meson timeout (default 0.2: 120 s)")
    ap.add_argument("--no-baseline", action="store_true",
                    help="skip the check that the unmutated suite passes")
    a = ap.parse_args()

    cat = json.load(open(a.catalogue))
    if a.only:
        want = set(a.only.split(","))
        unknown = want - {m["id"] for m in cat}
        if unknown:
            say("mutate: unknown id(s): " + ", ".join(sorted(unknown)))
            return 2
        cat = [m for m in cat if m["id"] in want]
    if a.subset:
        cat = [m for m in cat if m.get(a.subset)]

    work = a.workdir or tempfile.mkdtemp(prefix="thaw-mutate-")
    src, build = os.path.join(work, "src"), os.path.join(work, "build")
    # A fresh copy gets a fresh build: copied or archived files keep old
    # times, which an existing build folder would take as up to date.
    for d in (src, build):
        if os.path.exists(d):
            shutil.rmtree(d)
    if a.rev:
        os.makedirs(src)
        arc = subprocess.run(["git", "-C", ROOT, "archive", a.rev], check=True,
                             capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", src], input=arc, check=True)
    else:
        copy_tree(ROOT, src)
    for m in cat:
        text = open(os.path.join(src, m["file"])).read()
        if text.count(m["find"]) != 1:
            say(f"mutate: {m['id']}: '{m['find']}' occurs {text.count(m['find'])} times "
                f"in {m['file']}, not once")
            return 2
    t_start = time.monotonic()
    rc, out, _ = run(["meson", "setup", build, src])
    if rc:
        say(out)
        return 2
    rc, out, s = run(["meson", "compile", "-C", build])
    if rc:
        say(out[-4000:])
        say("mutate: the unmutated tree does not build")
        return 2
    tests = fast_tests(build)
    say(f"mutate: {len(cat)} mutations, fast suite of {len(tests)} tests, in {work}")
    if not a.no_baseline:
        rc, out, s = suite(build, tests, a.timeout_multiplier)
        if rc:
            say(out[-4000:])
            say(f"mutate: the unmutated suite fails ({first_failure(out)}): nothing to measure")
            return 2
        say(f"mutate: unmutated suite passes in {s:.0f} s")

    results = []
    for i, m in enumerate(cat):
        path = os.path.join(src, m["file"])
        original = open(path).read()
        r = dict(m)
        t0 = time.monotonic()
        try:
            with open(path, "w") as f:
                f.write(original.replace(m["find"], m["replace"], 1))
            rc, out, _ = run(["meson", "compile", "-C", build])
            if rc:
                r["status"] = "does not build"
            else:
                rc, out, _ = suite(build, tests, a.timeout_multiplier)
                r["status"] = "killed" if rc else "survived"
                if rc:
                    r["killer"] = first_failure(out)
        finally:
            with open(path, "w") as f:
                f.write(original)
        r["seconds"] = time.monotonic() - t0
        results.append(r)
        say(f"[{i + 1:2d}/{len(cat)}] {r['status']:14s} {m['id']:32s} {r.get('killer', '')} "
            f"({r['seconds']:.0f} s)")

    total = time.monotonic() - t_start
    md = report_md(results, total, tests)
    if a.report:
        with open(a.report, "w") as f:
            f.write(md)
    if a.docs:
        write_docs(a.docs, md)
    if not a.workdir:
        shutil.rmtree(work, ignore_errors=True)
    killed = sum(r["status"] == "killed" for r in results)
    say(f"mutate: {killed} killed, {len(results) - killed} not killed")
    return 0 if killed == len(results) else 1


if __name__ == "__main__":
    sys.exit(main())
