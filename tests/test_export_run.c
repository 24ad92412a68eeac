/*
 * Exports from a run (issue 16, suite unit): the built-in scene, small and
 * short, with output.mesh = ply, obj and gltf and output.particles = ply, on
 * the C path and on OpenCL.  Each frame's mesh is read back by assimp (thaw's
 * loader): as many triangles as that frame's stats line, closed (marching
 * cubes over a body inside the domain), within a voxel of the scene's box; its water
 * PLY holds that frame's water_particles, each inside the domain with a
 * positive volume and the radius of a ball of it.  A resume of the finished
 * run removes a stale export and an export's temporary; particles without
 * water are refused naming output.particles.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <json-c/json.h>

#include "testutil.h"
#include "thaw/import.h"
#include "thaw/pipeline.h"
#include "thaw/scene.h"

#define FRAMES 3
/* The surface lies within one voxel of the scene's box: marching cubes over
 * the latent-heat-weighted field, whose virtual water on the ice (3.4.1)
 * moves it out by up to a cell (3 cm / 12 across). */
#define BOX_TOL (0.03 / 12)

static int set(struct thaw_scene *s, const char *kv)
{
	struct thaw_error err = {0};
	if (thaw_scene_set(s, kv, &err) == THAW_OK)
		return 1;
	thaw_error_print(&err, stderr);
	CHECK(!"set");
	return 0;
}

/* stats.jsonl's value of key for each frame */
static int stats_of(const char *dir, const char *key, long out[FRAMES])
{
	char path[1200], line[8192];
	snprintf(path, sizeof(path), "%s/stats.jsonl", dir);
	FILE *f = fopen(path, "r");
	int n = 0;
	while (f && n < FRAMES && fgets(line, sizeof(line), f)) {
		struct json_object *o = json_tokener_parse(line), *v;
		if (o && json_object_object_get_ex(o, key, &v))
			out[n++] = json_object_get_int64(v);
		json_object_put(o);
	}
	if (f)
		fclose(f);
	return n;
}

/* The particles' PLY: count, and each record's checks. */
static long check_particles(const char *path)
{
	FILE *f = fopen(path, "rb");
	CHECK(f != NULL);
	if (!f)
		return -1;
	char line[256];
	long count = -1;
	while (fgets(line, sizeof(line), f) && strcmp(line, "end_header\n"))
		sscanf(line, "element vertex %ld", &count);
	for (long i = 0; i < count; i++) {
		float r[8];
		CHECK(fread(r, sizeof(r), 1, f) == 1);
		CHECK(r[1] >= 0.0f && fabsf(r[0]) < 1.0f &&
		      fabsf(r[2]) < 1.0f); /* above the floor */
		CHECK(r[7] > 0.0f);
		double want = cbrt(3.0 * r[7] / (4.0 * 3.14159265358979323846));
		CHECK(fabs(r[6] - want) < 1e-5 * want);
	}
	CHECK(fgetc(f) == EOF);
	fclose(f);
	return count;
}

static void run_one(enum thaw_device dev, const char *mesh, const char *ext, const char *dir)
{
	struct thaw_scene *s = NULL;
	struct thaw_error err = {0};
	CHECK(thaw_scene_default(&s, &err) == THAW_OK);
	if (!s)
		return;
	char kv[1400];
	snprintf(kv, sizeof(kv), "output.dir=%s", dir);
	snprintf(kv + 700, 700, "output.mesh=%s", mesh);
	if (!set(s, kv) || !set(s, kv + 700) || !set(s, "output.particles=ply") ||
	    !set(s, "output.overwrite=true") || !set(s, "render.width=48") ||
	    !set(s, "render.height=36") || !set(s, "ice[0].resolution=12") ||
	    !set(s, "simulation.steps_per_frame=400") || !set(s, "water.particle_size=1")) {
		thaw_scene_free(s);
		return;
	}
	struct thaw_run_desc d = {
		.scene = s, .device = dev, .tracer = THAW_TRACER_REF, .frames = FRAMES};
	struct thaw_run_report rep = {0};
	enum thaw_status st = thaw_run(&d, &rep, &err);
	if (st == THAW_ERR_NO_DEVICE) {
		thaw_scene_free(s);
		SKIP("%s", err.message);
	}
	if (st)
		thaw_error_print(&err, stderr);
	CHECK(st == THAW_OK);
	long tris[FRAMES], water[FRAMES];
	CHECK(stats_of(dir, "triangles", tris) == FRAMES);
	CHECK(stats_of(dir, "water_particles", water) == FRAMES);
	const float *size = s->ice[0].size;
	for (int f = 0; f < FRAMES; f++) {
		char path[1400];
		snprintf(path, sizeof(path), "%s/ice_%04d.%s", dir, f, ext);
		struct thaw_mesh *m = NULL;
		struct thaw_mesh_report r;
		CHECK(thaw_import_load(path, &m, &err) == THAW_OK);
		if (m) {
			thaw_mesh_analyze(m, &r);
			fprintf(stderr, "%s: %u triangles (stats %ld), closed %d, y %.5f..%.5f\n",
				path, r.triangles, tris[f], r.closed, r.bmin[1], r.bmax[1]);
			CHECK((long)r.triangles == tris[f]);
			CHECK(r.closed);
			CHECK(r.bmin[1] >= -BOX_TOL && r.bmax[1] <= size[1] + BOX_TOL);
			CHECK(r.bmin[0] >= -0.5 * size[0] - BOX_TOL &&
			      r.bmax[0] <= 0.5 * size[0] + BOX_TOL);
			thaw_mesh_free(m);
		}
		snprintf(path, sizeof(path), "%s/water_%04d.ply", dir, f);
		long n = check_particles(path);
		fprintf(stderr, "%s: %ld particles (stats %ld)\n", path, n, water[f]);
		CHECK(n == water[f]);
	}
	CHECK(water[FRAMES - 1] > 0); /* the check above saw water */

	/* resume the finished run: a later frame's export and a temporary go */
	char stale[1400], tmp[1400];
	snprintf(stale, sizeof(stale), "%s/water_%04d.ply", dir, FRAMES + 2);
	snprintf(tmp, sizeof(tmp), "%s/ice_%04d.%s.tmp", dir, FRAMES - 1, ext);
	FILE *f = fopen(stale, "w");
	FILE *g = fopen(tmp, "w");
	CHECK(f && g);
	if (f)
		fclose(f);
	if (g)
		fclose(g);
	CHECK(set(s, "output.resume=true"));
	CHECK(thaw_run(&d, &rep, &err) == THAW_OK);
	CHECK(access(stale, F_OK) != 0 && access(tmp, F_OK) != 0);
	thaw_scene_free(s);
}

int main(void)
{
	const char *build = getenv("THAW_BUILD_ROOT");
	char dir[1024];
	snprintf(dir, sizeof(dir), "%s/export-run", build ? build : ".");
	thaw_log_set_level(THAW_LOG_QUIET);
	run_one(THAW_DEVICE_REF, "ply", "ply", dir);
	run_one(THAW_DEVICE_REF, "obj", "obj", dir);
	run_one(THAW_DEVICE_CL, "gltf", "glb", dir);

	/* particles with no water: refused before anything is written */
	struct thaw_scene *s = NULL;
	struct thaw_error err = {0};
	struct thaw_run_estimate est;
	CHECK(thaw_scene_default(&s, &err) == THAW_OK);
	if (s && set(s, "output.particles=ply") && set(s, "water.enabled=false")) {
		CHECK(thaw_run_check(s, &est, &err) == THAW_ERR_RANGE);
		CHECK(!strcmp(err.key, "output.particles"));
	}
	thaw_scene_free(s);
	return thaw_test_done();
}
