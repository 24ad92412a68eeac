/*
 * Import stage: model files through assimp, the topology report, generated
 * shapes and the scene transform.
 *
 *   test_import <models dir>     everything but the shared-folder model
 *   test_import nonmanifold      tests/data/dragon_vrip_res3.ply
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "model_fixture.h"
#include "testutil.h"
#include "thaw/import.h"

/* Signed volumes are sums of ~1e5 float-derived terms in double: relative
 * error far below 1e-6; the published figures have 5 digits. */
#define VOLUME_REL_TOL 1e-4
/* 64 x 32 UV sphere: the inscribed polyhedron is 0.4% short of the ball. */
#define SPHERE_VOLUME_REL_TOL 0.005
/* Positions are floats a few units from the origin: a few ulps. */
#define POS_TOL 1e-5

static char models[900]; /* leaves room in thaw_scene_ice.model for a file name */

static struct thaw_mesh *load(const char *name, struct thaw_mesh_report *r)
{
	return fixture_load_model(models, name, r);
}

static void test_sphere_obj(void)
{
	struct thaw_mesh_report r;
	struct thaw_mesh *m = load("uv_sphere_triangulated.obj", &r);
	if (!m)
		return;
	/* Its per-face normals must not keep corners apart (f v//vn). */
	CHECK(r.triangles == 960);
	CHECK(r.vertices == 482);
	CHECK(m->vertex_count == 482);
	CHECK(r.boundary_edges == 0);
	CHECK(r.nonmanifold_edges == 0);
	CHECK(r.holes == 0);
	CHECK(r.closed);
	CHECK_NEAR(r.volume, 4.1219, 4.1219 * VOLUME_REL_TOL);
	for (int a = 0; a < 3; a++) {
		CHECK_NEAR(r.bmin[a], -1.0, POS_TOL);
		CHECK_NEAR(r.bmax[a], 1.0, POS_TOL);
	}
	thaw_mesh_free(m);
}

static void test_bunny(void)
{
	struct thaw_mesh_report r;
	struct thaw_mesh *m = load("bun_zipper.ply", &r);
	if (!m)
		return;
	CHECK(r.triangles == 69451);
	/* 35,947 in the file, 1,113 unused and dropped. */
	CHECK(r.vertices == 34834);
	CHECK(m->vertex_count == 34834);
	CHECK(r.boundary_edges == 223);
	CHECK(r.holes == 5);
	CHECK(r.nonmanifold_edges == 0);
	CHECK(!r.closed);
	CHECK(r.volume > 7.0e-4 && r.volume < 8.0e-4);
	CHECK_NEAR(r.bmin[1], 0.03299, 1e-5);
	CHECK_NEAR(r.bmax[1], 0.18732, 1e-5);
	thaw_mesh_free(m);
}

static void test_dragon(void)
{
	struct thaw_mesh_report r;
	struct thaw_mesh *m = load("dragon.ply", &r);
	if (!m)
		return;
	CHECK(r.triangles == 100000);
	CHECK(r.vertices == 50000);
	CHECK(r.closed);
	CHECK(r.boundary_edges == 0 && r.holes == 0 && r.nonmanifold_edges == 0);
	CHECK_NEAR(r.volume, 1.1024, 1.1024 * VOLUME_REL_TOL);
	thaw_mesh_free(m);
}

static void test_bad_files(void)
{
	struct thaw_error err = {0};
	struct thaw_mesh *m = (struct thaw_mesh *)1;
	const char *missing = "/nonexistent/thaw/model.ply";

	CHECK(thaw_import_load(missing, &m, &err) == THAW_ERR_IO);
	CHECK(err.code == THAW_ERR_IO);
	CHECK(strcmp(err.file, missing) == 0);
	CHECK(m == NULL);

	static const char *const garbage[][2] = {
		{"ply", "this is not a model\n\x01\x02\x03"},
		{"obj", "\x7f\x45garbage \xff\xfe\n v v v\n f\n"},
		{"stl", "solid\nnot really\n"},
	};
	for (size_t i = 0; i < sizeof(garbage) / sizeof(garbage[0]); i++) {
		char path[256];
		snprintf(path, sizeof(path), "/tmp/thaw_test_import_%ld_%zu.%s", (long)getpid(), i,
			 garbage[i][0]);
		FILE *f = fopen(path, "wb");
		CHECK(f != NULL);
		if (!f)
			continue;
		fputs(garbage[i][1], f);
		fclose(f);
		memset(&err, 0, sizeof(err));
		m = NULL;
		enum thaw_status s = thaw_import_load(path, &m, &err);
		CHECK(s == THAW_ERR_MODEL || s == THAW_ERR_IO);
		CHECK(m == NULL);
		CHECK(strcmp(err.file, path) == 0);
		thaw_mesh_free(m);
		remove(path);
	}
	thaw_mesh_free(NULL);
}

/* Hand-built meshes pin the analyzer's definitions. */
static void test_analyze_small(void)
{
	float pos[] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1};
	uint32_t one[] = {0, 1, 2};
	uint32_t fin[] = {0, 1, 2, 1, 0, 3, 0, 1, 4}; /* edge 0-1 used three times */
	struct thaw_mesh m = {
		.vertex_count = 5, .triangle_count = 1, .positions = pos, .indices = one};
	struct thaw_mesh_report r;

	thaw_mesh_analyze(&m, &r);
	CHECK(r.triangles == 1 && r.vertices == 3);
	CHECK(r.boundary_edges == 3 && r.holes == 1 && r.nonmanifold_edges == 0 && !r.closed);
	CHECK_NEAR(r.bmax[2], 0.0, 0.0); /* the unused vertices 3, 4 do not count */

	m.triangle_count = 3;
	m.indices = fin;
	thaw_mesh_analyze(&m, &r);
	CHECK(r.nonmanifold_edges == 1 && !r.closed);
	CHECK(r.boundary_edges == 6);

	struct thaw_mesh empty = {0};
	thaw_mesh_analyze(&empty, &r);
	CHECK(r.triangles == 0 && !r.closed);
}

static void test_shapes(void)
{
	struct thaw_error err = {0};
	struct thaw_mesh *m = NULL;
	struct thaw_mesh_report r;

	CHECK(thaw_import_box((float[3]){1, 2, 3}, &m, &err) == THAW_OK);
	if (m) {
		thaw_mesh_analyze(m, &r);
		CHECK(r.vertices == 8 && r.triangles == 12);
		CHECK(r.closed);
		CHECK_NEAR(r.volume, 6.0, 6.0 * VOLUME_REL_TOL); /* > 0: outward */
		CHECK_NEAR(r.bmin[1], -1.0, POS_TOL);
		CHECK_NEAR(r.bmax[2], 1.5, POS_TOL);
	}
	thaw_mesh_free(m);

	const double rad = 0.5, ball = 4.0 / 3.0 * 3.14159265358979 * rad * rad * rad;
	CHECK(thaw_import_sphere((float)rad, 64, 32, &m, &err) == THAW_OK);
	if (m) {
		thaw_mesh_analyze(m, &r);
		CHECK(r.vertices == 2 + 31 * 64 && r.triangles == 2 * 64 * 31);
		CHECK(r.closed);
		CHECK(r.volume > 0.0);
		CHECK_NEAR(r.volume, ball, ball * SPHERE_VOLUME_REL_TOL);
	}
	thaw_mesh_free(m);

	/* Blender's layout: the same counts as the thesis sphere. */
	CHECK(thaw_import_sphere(1.0f, 32, 16, &m, &err) == THAW_OK);
	if (m) {
		thaw_mesh_analyze(m, &r);
		CHECK(r.vertices == 482 && r.triangles == 960 && r.closed);
		CHECK_NEAR(r.volume, 4.1219, 4.1219 * 1e-3); /* the OBJ's, from other trig */
	}
	thaw_mesh_free(m);

	CHECK(thaw_import_box((float[3]){1, 0, 1}, &m, &err) == THAW_ERR_RANGE);
	CHECK(m == NULL);
	CHECK(thaw_import_sphere(-1.0f, 64, 32, &m, &err) == THAW_ERR_RANGE);
	CHECK(thaw_import_sphere(1.0f, 2, 32, &m, &err) == THAW_ERR_RANGE);
}

static void test_scene_ice(void)
{
	struct thaw_error err = {0};
	struct thaw_mesh *m = NULL;
	struct thaw_mesh_report r;

	/* A 1 x 2 x 3 box turned 90° about z is 2 x 1 x 3, resting on y = 0.5. */
	struct thaw_scene_ice box = {
		.shape = THAW_SHAPE_BOX,
		.size = {1, 2, 3},
		.translate = {1, 0.5f, -2},
		.rotate_deg = {0, 0, 90},
		.scale = 1,
	};
	CHECK(thaw_import_scene_ice(&box, "test.json", &m, &r, &err) == THAW_OK);
	if (m) {
		CHECK(r.closed);
		CHECK_NEAR(r.volume, 6.0, 6.0 * VOLUME_REL_TOL);
		CHECK_NEAR(r.bmax[0] - r.bmin[0], 2.0, POS_TOL);
		CHECK_NEAR(r.bmax[1] - r.bmin[1], 1.0, POS_TOL);
		CHECK_NEAR(r.bmax[2] - r.bmin[2], 3.0, POS_TOL);
		CHECK_NEAR(r.bmin[1], 0.5, POS_TOL);
		CHECK_NEAR(0.5 * (r.bmin[0] + r.bmax[0]), 1.0, POS_TOL);
		CHECK_NEAR(0.5 * (r.bmin[2] + r.bmax[2]), -2.0, POS_TOL);
	}
	thaw_mesh_free(m);

	/* fit: the model's longest side becomes 0.3 m, whatever scale says. */
	struct thaw_scene_ice model = {.shape = THAW_SHAPE_MODEL, .scale = 7, .fit = 0.3f};
	snprintf(model.model, sizeof(model.model), "%s/uv_sphere_triangulated.obj", models);
	CHECK(thaw_import_scene_ice(&model, "test.json", &m, &r, &err) == THAW_OK);
	if (m) {
		CHECK(r.closed);
		CHECK_NEAR(r.bmax[0] - r.bmin[0], 0.3, POS_TOL);
		CHECK_NEAR(r.bmin[1], 0.0, POS_TOL);
		CHECK_NEAR(r.volume, 4.1219 * 0.15 * 0.15 * 0.15,
			   4.1219 * 0.003375 * VOLUME_REL_TOL);
	}
	thaw_mesh_free(m);

	struct thaw_scene_ice ball = {.shape = THAW_SHAPE_SPHERE, .size = {0.02f}, .scale = 1};
	CHECK(thaw_import_scene_ice(&ball, NULL, &m, NULL, &err) == THAW_OK);
	if (m) {
		thaw_mesh_analyze(m, &r);
		CHECK(r.closed && r.volume > 0.0);
		CHECK_NEAR(r.bmax[1], 0.04, POS_TOL);
	}
	thaw_mesh_free(m);

	snprintf(model.model, sizeof(model.model), "%s/no_such_model.obj", models);
	CHECK(thaw_import_scene_ice(&model, "test.json", &m, &r, &err) == THAW_ERR_IO);
	CHECK(strcmp(err.file, "test.json") == 0);
	CHECK(m == NULL);
	ball.size[0] = 0;
	CHECK(thaw_import_scene_ice(&ball, "test.json", &m, NULL, &err) == THAW_ERR_RANGE);
	box.scale = 0;
	CHECK(thaw_import_scene_ice(&box, "test.json", &m, NULL, &err) == THAW_ERR_RANGE);
	CHECK(m == NULL);
}

static int test_nonmanifold(void)
{
	/* A test-only copy ships in tests/data (no scene uses it). */
	const char *dir = getenv("THAW_SOURCE_ROOT");
	char path[1200];
	if (!dir || !dir[0])
		SKIP("THAW_SOURCE_ROOT is not set (run through meson test)");
	snprintf(path, sizeof(path), "%s/tests/data/dragon_vrip_res3.ply", dir);
	if (access(path, R_OK) != 0)
		SKIP("%s is missing", path);

	struct thaw_error err = {0};
	struct thaw_mesh *m = NULL;
	struct thaw_mesh_report r;
	CHECK(thaw_import_load(path, &m, &err) == THAW_OK);
	if (m) {
		thaw_mesh_analyze(m, &r);
		CHECK(r.triangles == 47794);
		CHECK(r.vertices == 22982); /* 16 of 22,998 unused */
		CHECK(r.nonmanifold_edges == 2094);
		CHECK(r.boundary_edges == 0);
		CHECK(!r.closed);
	}
	thaw_mesh_free(m);
	return thaw_test_done();
}

int main(int argc, char **argv)
{
	if (argc > 1 && strcmp(argv[1], "nonmanifold") == 0)
		return test_nonmanifold();
	const char *root = getenv("THAW_SOURCE_ROOT");
	if (argc > 1)
		snprintf(models, sizeof(models), "%s", argv[1]);
	else
		snprintf(models, sizeof(models), "%s/models", root ? root : ".");

	test_sphere_obj();
	test_bunny();
	test_dragon();
	test_bad_files();
	test_analyze_small();
	test_shapes();
	test_scene_ice();
	return thaw_test_done();
}
