#!/bin/sh
# Formatting: every C, header and OpenCL file of the tree as clang-format
# 14 (Debian 12's clang-format-14, installed by tools/install-deps.sh)
# writes it with the committed .clang-format.  Another version formats
# differently, so it is not used; without clang-format-14 the test skips
# (a failure under skip_is_failure, as in CI).
cd "${THAW_SOURCE_ROOT:?run through meson test}" || exit 1
if ! command -v clang-format-14 >/dev/null 2>&1; then
	echo "SKIP: clang-format-14 is not installed"
	[ -n "$THAW_SKIP_IS_FAILURE" ] && exit 1
	exit 77
fi
files=$(git ls-files '*.c' '*.h' '*.cl' 2>/dev/null)
[ -n "$files" ] || files=$(find src include cl tests tools -name '*.[ch]' -o -name '*.cl')
bad=0
for f in $files; do
	if ! clang-format-14 --dry-run -Werror "$f" >/dev/null 2>&1; then
		echo "not formatted: $f (clang-format-14 -i $f)"
		bad=$((bad + 1))
	fi
done
n=$(echo "$files" | wc -w)
echo "$((n - bad)) passed, $bad failed"
[ "$bad" -eq 0 ]
