/*
 * water_bench.c — `thaw bench water`: time per SPH substep against the
 * number of water particles, split into the neighbour grid (keys, scan,
 * counting sort, reorder) and the SPH passes (density, forces), for the C
 * twin and the CL path.  Water at rest in a box of 1 cm particles with a
 * free surface, no ice: the cost of the ice boundary depends on the scene,
 * not on the particle count.
 */
#include <stdlib.h>
#include <string.h>

#include "thaw/bench.h"
#include "water_fixture.h"
#include "water_priv.h"

#define BENCH_DX	 0.01f
#define BENCH_MAX_COUNTS 16

static struct thaw_water *bench_box(uint32_t n, struct thaw_error *err)
{
	int side = (int)ceil(cbrt((double)n));
	int ny = (int)((n + (uint32_t)(side * side) - 1) / (uint32_t)(side * side));
	struct thaw_water_params p = {
		.particle_volume = BENCH_DX * BENCH_DX * BENCH_DX,
		.bounds_max = {side * BENCH_DX, 2 * ny * BENCH_DX, side * BENCH_DX},
		.capacity = n,
	};
	struct thaw_water *w = NULL;
	if (thaw_water_create(NULL, &p, &w, err))
		return NULL;
	float *pos = calloc(3 * ((size_t)side * side * ny), sizeof(float));
	float lo[3] = {0, 0, 0};
	int counts[3] = {side, ny, side};
	if (!pos || (fixture_water_box(lo, counts, BENCH_DX, pos),
		     thaw_water_add(w, n, pos, NULL, NULL, err))) {
		free(pos);
		thaw_water_free(w);
		return NULL;
	}
	free(pos);
	return w;
}

struct bench_row {
	uint32_t n;
	struct water_timing ref, cl;
	int have_ref, have_cl;
};

static int bench_one(struct bench_row *row, int steps, struct thaw_cl *cl, int do_ref)
{
	struct thaw_error err = {0};
	struct thaw_water *w = bench_box(row->n, &err);
	if (!w) {
		thaw_error_print(&err, stderr);
		return 1;
	}
	struct thaw_water_k k = w->work->base;
	int sub;
	water_setup_call(&k, w, w->dt_max, &sub);
	if (do_ref) {
		water_ref_sph(w, NULL, &k, 1, NULL); /* warm the caches */
		water_ref_sph(w, NULL, &k, steps, &row->ref);
		row->have_ref = 1;
	}
	if (cl) {
		struct thaw_water *w2 = bench_box(row->n, &err);
		struct thaw_water_cl *wc = NULL;
		if (!w2 || thaw_water_cl_create(cl, NULL, NULL, w2, &wc, &err) ||
		    water_cl_sph(wc, &k, 1, &(struct water_timing){0}, &err) ||
		    water_cl_sph(wc, &k, steps, &row->cl, &err)) {
			thaw_error_print(&err, stderr);
			thaw_water_cl_destroy(wc);
			thaw_water_free(w2);
			thaw_water_free(w);
			return 1;
		}
		row->have_cl = 1;
		thaw_water_cl_destroy(wc);
		thaw_water_free(w2);
	}
	thaw_water_free(w);
	return 0;
}

static void print_ms(FILE *out, int have, double total, int n)
{
	if (have)
		fprintf(out, " %10.3f", total / n);
	else
		fprintf(out, " %10s", "-");
}

int thaw_bench_water(int argc, char **argv, FILE *out)
{
	uint32_t counts[BENCH_MAX_COUNTS];
	int ncounts = 0, steps = 0, do_cl = 1, do_ref = 1;
	for (int i = 0; i < argc; i++) {
		if (!strcmp(argv[i], "--no-cl")) {
			do_cl = 0;
		} else if (!strcmp(argv[i], "--no-ref")) {
			do_ref = 0;
		} else if (!strcmp(argv[i], "--steps") && i + 1 < argc) {
			steps = atoi(argv[++i]);
		} else {
			long v = strtol(argv[i], NULL, 10);
			if (v < 1 || v > (1L << 26) || ncounts == BENCH_MAX_COUNTS) {
				fprintf(stderr,
					"thaw bench water: [COUNT...] [--steps N] [--no-cl] "
					"[--no-ref]\n");
				return thaw_status_exit_code(THAW_ERR_USAGE);
			}
			counts[ncounts++] = (uint32_t)v;
		}
	}
	if (!ncounts) {
		static const uint32_t dflt[] = {1000, 10000, 100000, 1000000};
		for (ncounts = 0; ncounts < 4; ncounts++)
			counts[ncounts] = dflt[ncounts];
	}
	struct thaw_cl *cl = NULL;
	struct thaw_error err = {0};
	if (do_cl && thaw_cl_create(&(struct thaw_cl_desc){0}, &cl, &err)) {
		fprintf(stderr, "thaw bench water: no OpenCL (%s); C twin only\n", err.message);
		cl = NULL;
	}
	fprintf(out, "# water SPH, ms per substep (1 cm particles at rest, support 2.4 dx)\n");
	fprintf(out, "# CL: %s\n", cl ? thaw_cl_describe(cl) : "none");
	fprintf(out, "%10s %10s %10s %10s %10s %10s %10s\n", "particles", "C grid", "C SPH",
		"C total", "CL grid", "CL SPH", "CL total");
	int rc = 0;
	for (int i = 0; i < ncounts && !rc; i++) {
		struct bench_row row = {.n = counts[i]};
		int s = steps > 0 ? steps : counts[i] >= 1000000 ? 2 : counts[i] >= 100000 ? 5 : 20;
		rc = bench_one(&row, s, cl, do_ref);
		fprintf(out, "%10u", row.n);
		print_ms(out, row.have_ref, row.ref.neighbour_ms, s);
		print_ms(out, row.have_ref, row.ref.sph_ms, s);
		print_ms(out, row.have_ref, row.ref.neighbour_ms + row.ref.sph_ms, s);
		print_ms(out, row.have_cl, row.cl.neighbour_ms, s);
		print_ms(out, row.have_cl, row.cl.sph_ms, s);
		print_ms(out, row.have_cl, row.cl.neighbour_ms + row.cl.sph_ms, s);
		fprintf(out, "\n");
		fflush(out);
	}
	thaw_cl_destroy(cl);
	return rc ? thaw_status_exit_code(THAW_ERR_DEVICE) : 0;
}
