/*
 * tests/model_fixture.h — load a mesh from a test's models folder and
 * analyze it, failing the test (not aborting) if it does not load.
 */
#ifndef THAW_MODEL_FIXTURE_H
#define THAW_MODEL_FIXTURE_H

#include "testutil.h"
#include "thaw/import.h"

static struct thaw_mesh *fixture_load_model(const char *dir, const char *name,
					    struct thaw_mesh_report *r)
{
	char path[2048];
	struct thaw_error err = {0};
	struct thaw_mesh *m = NULL;
	snprintf(path, sizeof(path), "%s/%s", dir, name);
	if (thaw_import_load(path, &m, &err) != THAW_OK) {
		thaw_error_print(&err, stderr);
		CHECK(!"model loads");
		return NULL;
	}
	thaw_mesh_analyze(m, r);
	return m;
}

#endif
