/*
 * Particle counts and voxelization times for the thesis's benchmarks
 * (Table 5.1 and Experiment 1), printed as a Markdown table for
 * docs/voxelization.md.
 *
 *   voxel_bench <models dir>      (meson test --benchmark voxel_counts)
 *
 * "res" is cells along the mesh's longest side.  The last section finds, by
 * bisection on h, the res at which this voxelizer gives each thesis count.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "thaw/import.h"
#include "thaw/voxel.h"

struct bench {
	const char *name, *file; /* file NULL: the unit cube */
	int res[6];		 /* 0 ends the list */
	long thesis[3];		 /* thesis counts to match, 0 = none */
};

static struct thaw_mesh *get_mesh(const char *dir, const struct bench *b,
				  struct thaw_mesh_report *r, double *ms)
{
	struct thaw_error err = {0};
	struct thaw_mesh *m = NULL;
	char path[1200];
	double t0 = thaw_now_ms();
	enum thaw_status s;
	if (b->file) {
		snprintf(path, sizeof(path), "%s/%s", dir, b->file);
		s = thaw_import_load(path, &m, &err);
	} else {
		s = thaw_import_box((float[3]){1, 1, 1}, &m, &err);
	}
	*ms = thaw_now_ms() - t0;
	if (s) {
		thaw_error_print(&err, stderr);
		return NULL;
	}
	thaw_mesh_analyze(m, r);
	return m;
}

static long run(const struct thaw_mesh *m, struct thaw_voxel_desc d, struct thaw_ice **keep,
		double *ms)
{
	struct thaw_error err = {0};
	struct thaw_ice *ice = NULL;
	double t0 = thaw_now_ms();
	if (thaw_voxelize(m, &d, &ice, &err)) {
		thaw_error_print(&err, stderr);
		return -1;
	}
	*ms = thaw_now_ms() - t0;
	long n = ice->count;
	if (keep)
		*keep = ice;
	else
		thaw_ice_free(ice);
	return n;
}

int main(int argc, char **argv)
{
	static const struct bench benches[] = {
		/* The cube's 13248 = 24 x 24 x 23 is a tie, not a size: see the docs. */
		{"cube", NULL, {24, 32, 0}, {0}},
		/* Experiment 1 at 16^3, 32^3, 64^3 (Table 5.1 has the 32^3 one). */
		{"sphere",
		 "uv_sphere_triangulated.obj",
		 {12, 16, 24, 32, 48, 64},
		 {1089, 7399, 54057}},
		{"bunny", "bun_zipper.ply", {48, 64, 0}, {22795}},
		{"dragon", "dragon.ply", {48, 64, 0}, {53351}},
	};
	const char *dir = argc > 1 ? argv[1] : "models";
	int fails = 0;

	printf("| model | res | method | lattice | particles | V/h^3 | ratio | time (ms) |\n");
	printf("|---|---|---|---|---|---|---|---|\n");
	for (size_t i = 0; i < sizeof(benches) / sizeof(benches[0]); i++) {
		const struct bench *b = &benches[i];
		struct thaw_mesh_report r;
		double load_ms;
		struct thaw_mesh *m = get_mesh(dir, b, &r, &load_ms);
		if (!m) {
			fails++;
			continue;
		}
		for (int k = 0; k < 6 && b->res[k]; k++) {
			for (int meth = THAW_VOXEL_PARITY; meth <= THAW_VOXEL_WINDING; meth++) {
				struct thaw_ice *ice = NULL;
				double ms;
				long n = run(m,
					     (struct thaw_voxel_desc){.resolution = b->res[k],
								      .method = meth},
					     &ice, &ms);
				if (n < 0) {
					fails++;
					continue;
				}
				double vh = r.volume / ((double)ice->h * ice->h * ice->h);
				printf("| %s | %d | %s | %dx%dx%d | %ld | %.0f | %.4f | %.1f |\n",
				       b->name, b->res[k], thaw_voxel_method_name(ice->method),
				       ice->dims[0], ice->dims[1], ice->dims[2], n, vh, n / vh, ms);
				thaw_ice_free(ice);
			}
		}
		printf("| %s | | import %.1f ms | | | | | |\n", b->name, load_ms);

		/* The res at which the count matches the thesis's: the count falls
		 * as h grows, so bisect on h (auto method). */
		double longest = 0.0;
		for (int a = 0; a < 3; a++)
			longest = fmax(longest, (double)r.bmax[a] - r.bmin[a]);
		for (int t = 0; t < 3 && b->thesis[t]; t++) {
			double lo = longest / 256, hi = longest / 4, ms;
			long n = 0;
			for (int it = 0; it < 20; it++) {
				double mid = sqrt(lo * hi);
				n = run(m, (struct thaw_voxel_desc){.h = (float)mid}, NULL, &ms);
				if (n > b->thesis[t])
					lo = mid;
				else
					hi = mid;
			}
			printf("| %s | thesis %ld = res %.2f here | | | %ld | | | |\n", b->name,
			       b->thesis[t], longest / sqrt(lo * hi), n);
		}
		thaw_mesh_free(m);
	}
	return fails ? 1 : 0;
}
