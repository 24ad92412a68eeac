/*
 * Fuzz entry for the scene parser and --set (tests/fuzz/meson.build builds
 * it into a libFuzzer binary with clang and into a corpus replay
 * everywhere; docs/reliability.md, "Fuzzing"):
 *
 *   CC=clang meson setup /tmp/build-fuzz -Dfuzz=true \
 *       -Db_sanitize=address,undefined -Db_lundef=false
 *   meson compile -C /tmp/build-fuzz fuzz_scene
 *   /tmp/build-fuzz/tests/fuzz/fuzz_scene -max_len=8192 CORPUS tests/fuzz/scene
 *
 * Each input is parsed as a scene named "fuzz"; when it loads, it is
 * printed.  The same bytes are also applied as one override to the default
 * scene.  A parse error must name the scene and a line or a key path.
 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz_check.h"
#include "thaw/scene.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	static FILE *sink;
	if (!sink)
		sink = fopen("/dev/null", "w");
	char *text = malloc(size + 1);
	if (!text)
		return 0;
	memcpy(text, data, size);
	text[size] = '\0';

	struct thaw_scene *s = NULL;
	struct thaw_error err = {0};
	enum thaw_status st = thaw_scene_parse(text, "fuzz", NULL, &s, &err);
	fuzz_check_error(st, &err);
	if (st == THAW_OK && sink)
		thaw_scene_print(s, sink);
	if (st != THAW_OK && strcmp(err.file, "fuzz") != 0)
		fuzz_fail("a parse error does not name the scene", &err);
	if (st != THAW_OK && err.line <= 0 && !err.key[0])
		fuzz_fail("a parse error names neither a line nor a key", &err);
	thaw_scene_free(s);

	/* The default scene is parsed once; a scene is plain data (scene.h), so
	 * each override goes to a fresh copy. */
	static struct thaw_scene *def;
	if (!def && thaw_scene_default(&def, &err) != THAW_OK)
		fuzz_fail("the default scene does not load", &err);
	s = malloc(sizeof(*s));
	if (s) {
		memcpy(s, def, sizeof(*s));
		fuzz_check_error(thaw_scene_set(s, text, &err), &err);
	}
	thaw_scene_free(s);
	free(text);
	return 0;
}
