#!/usr/bin/env python3
"""Honest skips: a test whose OpenCL half cannot run says so.

Each test program given runs twice with no OpenCL platform (OCL_ICD_VENDORS
pointing at an empty folder, so ocl-icd finds no ICD): plainly it must exit
77, meson's skip, and under THAW_SKIP_IS_FAILURE=1 (CI) it must exit 1.  A
program that exits 0 there has dropped its CL half silently.
"""
import os
import subprocess
import sys
import tempfile


def main():
    failed = 0
    with tempfile.TemporaryDirectory() as empty:
        for exe in sys.argv[1:]:
            name = os.path.basename(exe)
            for strict, want in ((False, 77), (True, 1)):
                env = dict(os.environ, OCL_ICD_VENDORS=empty)
                env.pop("THAW_SKIP_IS_FAILURE", None)
                if strict:
                    env["THAW_SKIP_IS_FAILURE"] = "1"
                r = subprocess.run([exe], env=env, stdout=subprocess.DEVNULL,
                                   stderr=subprocess.PIPE, text=True, timeout=300)
                said = "SKIP" in r.stderr
                ok = r.returncode == want and said
                print(f"{name:40s} skip_is_failure={int(strict)} exit {r.returncode} "
                      f"(want {want}){'' if said else ', no SKIP line'}: "
                      f"{'ok' if ok else 'FAIL'}")
                failed += not ok
    print(f"{len(sys.argv[1:]) * 2 - failed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
