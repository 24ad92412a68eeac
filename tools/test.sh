#!/bin/sh
# Every test, as CI runs it (README: "Run every test"; .ci/run):
#   1. the whole suite in build (a plain 'meson test' leaves out the fuzz
#      suite: tests/fuzz/meson.build);
#   2. the fuzz suite: each fuzzer for a fixed time (tests/fuzz/run_fuzz.py);
#   3. the suite of 1 built with ASan and UBSan in build-san, every report
#      fatal, less the mutation check (it builds and tests its own scratch
#      copies, ~6 min, and finds nothing a sanitizer would).  build-san is
#      configured on first use with build's skip_is_failure, so a skip fails
#      there exactly when it fails in build.
# Exit status 0 when all three pass.  THAW_BUILD and THAW_SAN_BUILD name other
# build folders.  docs/reliability.md, "Sanitizers", has the timings.
set -u
cd "$(dirname "$0")/.." || exit 1
build=${THAW_BUILD:-build}
san=${THAW_SAN_BUILD:-build-san}
status=0

meson test -C "$build" --print-errorlogs || status=1
meson test -C "$build" --print-errorlogs --setup fuzz --suite fuzz || status=1

skip=$(meson introspect "$build" --buildoptions | python3 -c '
import json, sys
opts = {o["name"]: o["value"] for o in json.load(sys.stdin)}
print("true" if opts["skip_is_failure"] else "false")') || exit 1
if [ -f "$san/build.ninja" ]; then
	meson configure "$san" -Dskip_is_failure="$skip" || exit 1
else
	meson setup "$san" -Db_sanitize=address,undefined -Db_lundef=false \
		-Dc_args=-fno-sanitize-recover=all -Dskip_is_failure="$skip" >/dev/null || exit 1
fi
start=$(date +%s)
# Leaks inside assimp and the drivers are suppressed by library name
# (tests/lsan.supp).  gcc's ASan takes operator new itself, so a C++
# library's allocation has that library as the caller frame that the
# (default) fast unwinder sees; the slow unwinder deadlocks in llvmpipe's
# JIT.  A sanitized test runs 2-4 times slower: the timeout multiplier.
ASAN_OPTIONS=halt_on_error=1:detect_leaks=1 \
	LSAN_OPTIONS="suppressions=$(pwd)/tests/lsan.supp:print_suppressions=0" \
	UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
	meson test -C "$san" --print-errorlogs --no-suite mutation --no-suite fuzz \
	--timeout-multiplier 4 || status=1
echo "sanitizer pass (ASan + UBSan, $san): $(($(date +%s) - start)) s"
exit $status
