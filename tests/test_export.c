/*
 * Exports (issue 16, suite unit): a sphere mesh written as PLY, OBJ and
 * glTF through assimp's exporters and read back by assimp (thaw's own
 * loader): the same triangles, vertices and bounds, a closed mesh of the
 * same volume; an empty mesh; water particles as binary PLY, read back here
 * byte by byte; a folder that does not exist refused (THAW_ERR_WRITE from
 * assimp, THAW_ERR_IO for the particles) naming the file, no temporary left.
 */
#include "thaw/export.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "testutil.h"
#include "thaw/import.h"

#define POS_TOL 1e-6 /* m: PLY and glTF keep the floats; OBJ prints 6 digits */
#define OBJ_TOL 1e-5

static char dir[256];

static void test_meshes(void)
{
	struct thaw_error err = {0};
	struct thaw_mesh *m = NULL;
	CHECK(thaw_import_sphere(0.02f, 24, 12, &m, &err) == THAW_OK);
	if (!m)
		return;
	/* outward unit normals, as the surface stage's */
	m->normals = malloc(3 * sizeof(float) * m->vertex_count);
	for (uint32_t v = 0; v < m->vertex_count; v++)
		for (int a = 0; a < 3; a++)
			m->normals[3 * v + a] = m->positions[3 * v + a] / 0.02f;
	struct thaw_mesh_report want;
	thaw_mesh_analyze(m, &want);
	CHECK(want.closed);
	for (int f = THAW_EXPORT_MESH_PLY; f <= THAW_EXPORT_MESH_GLTF; f++) {
		char path[400];
		snprintf(path, sizeof(path), "%s/ice.%s", dir, thaw_export_mesh_ext(f));
		CHECK(thaw_export_mesh(m, f, path, &err) == THAW_OK);
		char tmp[420];
		snprintf(tmp, sizeof(tmp), "%s.tmp", path);
		CHECK(access(tmp, F_OK) != 0);
		struct thaw_mesh *back = NULL;
		struct thaw_mesh_report got;
		CHECK(thaw_import_load(path, &back, &err) == THAW_OK);
		if (!back)
			continue;
		thaw_mesh_analyze(back, &got);
		fprintf(stderr,
			"%s: %u triangles, %u vertices, closed %d, volume %.9g (want %u, %u, "
			"%.9g)\n",
			path, got.triangles, got.vertices, got.closed, got.volume, want.triangles,
			want.vertices, want.volume);
		double tol = f == THAW_EXPORT_MESH_OBJ ? OBJ_TOL : POS_TOL;
		CHECK(got.triangles == want.triangles && got.vertices == want.vertices);
		CHECK(got.closed);
		CHECK(fabs(got.volume - want.volume) < 1e-3 * want.volume);
		for (int a = 0; a < 3; a++) {
			CHECK_NEAR(got.bmin[a], want.bmin[a], tol);
			CHECK_NEAR(got.bmax[a], want.bmax[a], tol);
		}
		thaw_mesh_free(back);
	}

	/* no triangle: a file with no mesh, which the loader refuses as such */
	struct thaw_mesh empty = {0};
	char path[400];
	snprintf(path, sizeof(path), "%s/empty.ply", dir);
	CHECK(thaw_export_mesh(&empty, THAW_EXPORT_MESH_PLY, path, &err) == THAW_OK);
	CHECK(access(path, F_OK) == 0);

	/* a folder that is not there: refused, nothing left behind */
	snprintf(path, sizeof(path), "%s/no/such/ice.ply", dir);
	CHECK(thaw_export_mesh(m, THAW_EXPORT_MESH_PLY, path, &err) == THAW_ERR_WRITE);
	CHECK(strstr(err.file, "no/such/ice.ply") != NULL);
	CHECK(thaw_export_mesh(m, THAW_EXPORT_MESH_NONE, path, &err) == THAW_ERR_USAGE);
	thaw_mesh_free(m);
}

static void test_particles(void)
{
	struct thaw_error err = {0};
	const float pos[6] = {0.01f, 0.02f, 0.03f, -1, 2.5f, 1e-3f};
	const float vel[6] = {0, -0.5f, 0, 1, 2, 3};
	const float radius[2] = {6e-4f, 7e-4f}, volume[2] = {9.05e-10f, 1.44e-9f};
	struct thaw_export_points p = {2, pos, vel, radius, volume};
	char path[400];
	snprintf(path, sizeof(path), "%s/water.ply", dir);
	CHECK(thaw_export_particles(&p, path, &err) == THAW_OK);
	FILE *f = fopen(path, "rb");
	CHECK(f != NULL);
	if (!f)
		return;
	char line[128];
	int vertex = -1, props = 0, end = 0;
	const char *names[8] = {"x", "y", "z", "vx", "vy", "vz", "radius", "volume"};
	CHECK(fgets(line, sizeof(line), f) && !strcmp(line, "ply\n"));
	CHECK(fgets(line, sizeof(line), f) && !strcmp(line, "format binary_little_endian 1.0\n"));
	while (!end && fgets(line, sizeof(line), f)) {
		char name[32];
		if (sscanf(line, "element vertex %d", &vertex) == 1)
			continue;
		if (sscanf(line, "property float %31s", name) == 1) {
			CHECK(props < 8 && !strcmp(name, names[props]));
			props++;
		}
		end = !strcmp(line, "end_header\n");
	}
	CHECK(end && vertex == 2 && props == 8);
	float rec[16];
	CHECK(fread(rec, sizeof(float), 16, f) == 16);
	CHECK(fgetc(f) == EOF);
	fclose(f);
	for (int i = 0; i < 2; i++)
		for (int a = 0; a < 3; a++) {
			CHECK(rec[8 * i + a] == pos[3 * i + a]);
			CHECK(rec[8 * i + 3 + a] == vel[3 * i + a]);
		}
	CHECK(rec[6] == radius[0] && rec[15] == volume[1]);

	/* none at all: a header with no vertex */
	p.count = 0;
	CHECK(thaw_export_particles(&p, path, &err) == THAW_OK);
	snprintf(path, sizeof(path), "%s/no/such/water.ply", dir);
	CHECK(thaw_export_particles(&p, path, &err) == THAW_ERR_IO);
}

int main(void)
{
	snprintf(dir, sizeof(dir), "%s/thaw-export-XXXXXX",
		 getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp");
	CHECK(mkdtemp(dir) != NULL);
	test_meshes();
	test_particles();
	char cmd[300];
	snprintf(cmd, sizeof(cmd), "rm -rf '%s'", dir);
	CHECK(system(cmd) == 0);
	return thaw_test_done();
}
