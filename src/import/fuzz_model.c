/*
 * Fuzz entry for the model loader (tests/fuzz/meson.build builds it into a
 * libFuzzer binary with clang and into a corpus replay everywhere;
 * docs/reliability.md, "Fuzzing"):
 *
 *   CC=clang meson setup /tmp/build-fuzz -Dfuzz=true \
 *       -Db_sanitize=address,undefined -Db_lundef=false
 *   meson compile -C /tmp/build-fuzz fuzz_model
 *   /tmp/build-fuzz/tests/fuzz/fuzz_model -max_len=8192 CORPUS tests/fuzz/model
 *
 * thaw_import_load takes a path, so each input is written to a temporary
 * file and loaded from there: the whole path a scene's model takes, the
 * checks before assimp included.  assimp picks its reader by the file's
 * extension, and by content only when no reader claims the extension, so
 * the first byte of an input names the extension and the rest is the file:
 * 'P' .ply, 'O' .obj, 'S' .stl, 'F' .off, anything else none (assimp
 * decides by content, as for a model named "ice.bin"; binary STL and
 * headerless OBJ are then refused).  A mesh that loads must hold what
 * import.h promises; it is then measured.
 */
#define _DEFAULT_SOURCE /* mkstemps */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "fuzz_check.h"
#include "thaw/import.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* The extension each first byte names; the last entry is every other byte. */
static const struct {
	char tag;
	const char *ext;
} formats[] = {{'P', ".ply"}, {'O', ".obj"}, {'S', ".stl"}, {'F', ".off"}, {0, ""}};
#define FORMAT_COUNT (sizeof(formats) / sizeof(formats[0]))

static char tmp_path[FORMAT_COUNT][4096];

static void remove_tmp(void)
{
	for (size_t i = 0; i < FORMAT_COUNT; i++)
		if (tmp_path[i][0])
			unlink(tmp_path[i]);
}

/* The temporary file for format i, created once per process ($TMPDIR or
 * /tmp). */
static const char *tmp_file(size_t i)
{
	static int registered;
	if (tmp_path[i][0])
		return tmp_path[i];
	const char *dir = getenv("TMPDIR");
	snprintf(tmp_path[i], sizeof(tmp_path[i]), "%s/thaw-fuzz-model-XXXXXX%s",
		 dir && dir[0] ? dir : "/tmp", formats[i].ext);
	int fd = mkstemps(tmp_path[i], (int)strlen(formats[i].ext));
	if (fd < 0) {
		perror("fuzz_model: mkstemps");
		abort();
	}
	close(fd);
	if (!registered++)
		atexit(remove_tmp);
	return tmp_path[i];
}

static void check_mesh(const struct thaw_mesh *m)
{
	struct thaw_error none = {0};
	if (!m || !m->triangle_count || !m->vertex_count || !m->positions || !m->indices)
		fuzz_fail("an empty mesh loaded", &none);
	for (size_t i = 0; i < 3 * (size_t)m->triangle_count; i++)
		if (m->indices[i] >= m->vertex_count)
			fuzz_fail("an index past the vertices", &none);
	for (size_t i = 0; i < 3 * (size_t)m->vertex_count; i++)
		if (!isfinite(m->positions[i]))
			fuzz_fail("a position that is not finite", &none);
	struct thaw_mesh_report r;
	thaw_mesh_analyze(m, &r);
	if (r.triangles != m->triangle_count || r.vertices != m->vertex_count)
		fuzz_fail("the report does not count the mesh", &none);
}

/* Whether format i is fuzzed: THAW_FUZZ_MODEL_FORMATS, when set, lists the
 * tags of those that are ("PSF": PLY, STL and OFF, leaving out OBJ, whose
 * assimp reader fills a 16 MiB buffer for every input; '-' the formats by
 * content).  An input of another format returns at once. */
static int format_on(size_t i)
{
	static const char *only;
	static int read;
	if (!read++)
		only = getenv("THAW_FUZZ_MODEL_FORMATS");
	return !only || strchr(only, formats[i].tag ? formats[i].tag : '-');
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	size_t i = 0;
	while (i + 1 < FORMAT_COUNT && (!size || data[0] != formats[i].tag))
		i++;
	if (!format_on(i))
		return 0;
	const char *path = tmp_file(i);
	if (size) {
		data++;
		size--;
	}
	FILE *f = fopen(path, "wb");
	if (!f || fwrite(data, 1, size, f) != size || fclose(f) != 0) {
		perror("fuzz_model: writing the temporary file");
		abort();
	}
	struct thaw_mesh *m = NULL;
	struct thaw_error err = {0};
	enum thaw_status s = thaw_import_load(path, &m, &err);
	fuzz_check_error(s, &err);
	if (s == THAW_OK)
		check_mesh(m);
	else if (m)
		fuzz_fail("a mesh returned with an error", &err);
	else if (strcmp(err.file, path) != 0)
		fuzz_fail("a model error does not name the file", &err);
	thaw_mesh_free(m);
	return 0;
}
