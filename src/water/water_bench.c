/*
 * water_bench.c — `thaw bench water`: time per SPH substep against the
 * number of water particles, split into the neighbour grid (keys, scan,
 * counting sort, reorder) and the SPH passes (density, forces), for the C
 * twin and the CL path.  Water at rest on the floor of a box of 1 cm
 * particles with a free surface; with --ice N, a cube of about N ice
 * particles (1 cm, frozen) stands beside it in the same box, touching
 * the water along one face, so the table shows what the ice adds.  The
 * box is the same with and without the ice.  With --solver dfsph, DFSPH's
 * steps (water_ref_dfsph, water_cl_dfsph) are timed whole, per step: the
 * grid column is then empty and the SPH column holds the step.
 */
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "thaw/bench.h"
#include "thaw/thermal.h"
#include "water_fixture.h"
#include "water_priv.h"

#define BENCH_DX	 0.01f
#define BENCH_MAX_COUNTS 16

/* The ice cube's side in particles (0: none) and the water block's. */
struct bench_box {
	int ice_side;
	int side, ny;
};

static struct bench_box box_for(uint32_t n, uint32_t ice)
{
	struct bench_box b = {0};
	b.ice_side = ice ? (int)ceil(cbrt((double)ice)) : 0;
	b.side = (int)ceil(cbrt((double)n));
	b.ny = (int)((n + (uint32_t)(b.side * b.side) - 1) / (uint32_t)(b.side * b.side));
	return b;
}

/* Water at x >= the ice's far face, both on the floor y = 0. */
static enum thaw_water_solver bench_solver;

static struct thaw_water *bench_water(uint32_t n, const struct bench_box *b,
				      const struct thaw_ice *ice, struct thaw_error *err)
{
	float x0 = (float)b->ice_side * BENCH_DX, ice_top = x0;
	float wmax = fmaxf((float)b->side * BENCH_DX, ice_top);
	struct thaw_water_params p = {
		.solver = bench_solver,
		.particle_volume = BENCH_DX * BENCH_DX * BENCH_DX,
		.bounds_min = {0.0f, 0.0f, 0.0f},
		.bounds_max = {x0 + (float)b->side * BENCH_DX,
			       2.0f * fmaxf((float)b->ny * BENCH_DX, ice_top), wmax},
		.capacity = n,
	};
	struct thaw_water *w = NULL;
	if (thaw_water_create(ice, &p, &w, err))
		return NULL;
	float *pos = calloc(3 * ((size_t)b->side * b->side * b->ny), sizeof(float));
	float lo[3] = {x0, 0, 0};
	int counts[3] = {b->side, b->ny, b->side};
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
	uint32_t n, ice;
	struct water_timing ref, cl;
	double ref_cpu_ms; /* the C twin's CPU time, all its threads */
	int have_ref, have_cl;
};

/* CPU time of the process, ms: on a machine that others load, the C
 * twin's cost beside its wall time. */
static double cpu_ms(void)
{
	struct timespec t;
	clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
	return (double)t.tv_sec * 1e3 + (double)t.tv_nsec * 1e-6;
}

/* DFSPH: steps of its own dt over steps dt_max (a warm-up call first),
 * timed whole; t->substeps counts the steps. */
static enum thaw_status
time_dfsph(enum thaw_status (*run)(void *, const struct thaw_water_k *, float, int,
				   struct water_dfsph_run *, struct thaw_error *),
	   void *be, const struct thaw_water *w, const struct thaw_water_k *k, int steps,
	   struct water_timing *t, double *cpu, struct thaw_error *err)
{
	struct water_dfsph_run r = {0};
	enum thaw_status rc = run(be, k, w->dt_max, 1, &r, err);
	if (rc)
		return rc;
	r = (struct water_dfsph_run){.dt_prev = r.dt_prev};
	double t0 = thaw_now_ms(), c0 = cpu_ms();
	rc = run(be, k, (float)steps * w->dt_max, steps, &r, err);
	t->sph_ms += thaw_now_ms() - t0;
	*cpu += cpu_ms() - c0;
	t->substeps += r.steps;
	return rc;
}

struct bench_ref {
	struct thaw_water *w;
	const struct thaw_ice *ice;
};

static enum thaw_status ref_dfsph(void *be, const struct thaw_water_k *k, float dt, int max_steps,
				  struct water_dfsph_run *run, struct thaw_error *err)
{
	struct bench_ref *r = be;
	return water_ref_dfsph(r->w, r->ice, k, dt, max_steps, run, err);
}

static enum thaw_status cl_dfsph(void *be, const struct thaw_water_k *k, float dt, int max_steps,
				 struct water_dfsph_run *run, struct thaw_error *err)
{
	enum thaw_status rc = water_cl_dfsph(be, k, dt, max_steps, run, err);
	return rc ? rc : water_cl_finish(be, err);
}

static int bench_one(struct bench_row *row, int steps, struct thaw_cl *cl, int do_ref,
		     uint32_t ice_n)
{
	struct thaw_error err = {0};
	struct bench_box b = box_for(row->n, ice_n);
	struct thaw_ice *ice =
		b.ice_side ? fixture_block(b.ice_side, b.ice_side, b.ice_side, 0, BENCH_DX, 263.15f)
			   : NULL;
	struct thaw_water *w = (!b.ice_side || ice) ? bench_water(row->n, &b, ice, &err) : NULL;
	if (!w) {
		thaw_error_print(&err, stderr);
		fixture_ice_free(ice);
		return 1;
	}
	row->ice = ice ? ice->count : 0;
	struct thaw_water_k k = w->work->base;
	w->grid_fit = w->count; /* as a call sizes it after its virtual water */
	int sub;
	water_setup_call(&k, w, w->dt_max, &sub);
	int dfsph = bench_solver == THAW_WATER_DFSPH;
	if (do_ref && dfsph) {
		if (time_dfsph(ref_dfsph, &(struct bench_ref){w, ice}, w, &k, steps, &row->ref,
			       &row->ref_cpu_ms, &err)) {
			thaw_error_print(&err, stderr);
			thaw_water_free(w);
			fixture_ice_free(ice);
			return 1;
		}
		row->have_ref = 1;
	} else if (do_ref) {
		water_ref_sph(w, ice, &k, 1, NULL); /* warm the caches */
		double c0 = cpu_ms();
		water_ref_sph(w, ice, &k, steps, &row->ref);
		row->ref_cpu_ms = cpu_ms() - c0;
		row->have_ref = 1;
	}
	int rc = 0;
	if (cl) {
		struct thaw_water *w2 = bench_water(row->n, &b, ice, &err);
		struct thaw_thermal_cl *tc = NULL;
		struct thaw_water_cl *wc = NULL;
		if (!w2 || (ice && thaw_thermal_cl_create(cl, ice, &tc, &err)) ||
		    thaw_water_cl_create(cl, ice, tc ? thaw_thermal_cl_buffers(tc) : NULL, w2, &wc,
					 &err) ||
		    (dfsph ? time_dfsph(cl_dfsph, wc, w2, &k, steps, &row->cl, &(double){0}, &err)
			   : (water_cl_sph(wc, &k, 1, &(struct water_timing){0}, &err) ||
			      water_cl_sph(wc, &k, steps, &row->cl, &err)))) {
			thaw_error_print(&err, stderr);
			rc = 1;
		} else {
			row->have_cl = 1;
		}
		thaw_water_cl_destroy(wc);
		thaw_thermal_cl_destroy(tc);
		thaw_water_free(w2);
	}
	thaw_water_free(w);
	fixture_ice_free(ice);
	return rc;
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
	uint32_t ice_n = 0;
	for (int i = 0; i < argc; i++) {
		if (!strcmp(argv[i], "--no-cl")) {
			do_cl = 0;
		} else if (!strcmp(argv[i], "--no-ref")) {
			do_ref = 0;
		} else if (!strcmp(argv[i], "--steps") && i + 1 < argc) {
			steps = atoi(argv[++i]);
		} else if (!strcmp(argv[i], "--solver") && i + 1 < argc &&
			   (!strcmp(argv[i + 1], "wcsph") || !strcmp(argv[i + 1], "dfsph"))) {
			bench_solver =
				strcmp(argv[++i], "dfsph") ? THAW_WATER_WCSPH : THAW_WATER_DFSPH;
		} else if (!strcmp(argv[i], "--ice") && i + 1 < argc) {
			ice_n = (uint32_t)strtoul(argv[++i], NULL, 10);
		} else {
			long v = strtol(argv[i], NULL, 10);
			if (v < 1 || v > (1L << 26) || ncounts == BENCH_MAX_COUNTS) {
				fprintf(stderr,
					"thaw bench water: [COUNT...] [--steps N] [--ice N] "
					"[--solver wcsph|dfsph] [--no-cl] [--no-ref]\n");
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
	if (bench_solver == THAW_WATER_DFSPH)
		fprintf(out,
			"# water DFSPH, ms per step, whole (1 cm particles at rest, support "
			"2.4 dx)%s\n",
			ice_n ? ", an ice cube beside the water" : "");
	else
		fprintf(out,
			"# water SPH, ms per substep (1 cm particles at rest, support 2.4 dx)%s\n",
			ice_n ? ", an ice cube beside the water" : "");
	fprintf(out, "# CL: %s\n", cl ? thaw_cl_describe(cl) : "none");
	fprintf(out, "%10s %10s %10s %10s %10s %10s %10s %10s %10s\n", "particles", "ice", "C grid",
		"C SPH", "C total", "C CPU", "CL grid", "CL SPH", "CL total");
	int rc = 0;
	for (int i = 0; i < ncounts && !rc; i++) {
		struct bench_row row = {.n = counts[i]};
		int s = steps > 0 ? steps : counts[i] >= 1000000 ? 2 : counts[i] >= 100000 ? 5 : 20;
		rc = bench_one(&row, s, cl, do_ref, ice_n);
		if (bench_solver == THAW_WATER_DFSPH) /* the steps it took */
			s = row.have_ref && row.ref.substeps ? row.ref.substeps
			    : row.cl.substeps		     ? row.cl.substeps
							     : 1;
		fprintf(out, "%10u %10u", row.n, row.ice);
		print_ms(out, row.have_ref, row.ref.neighbour_ms, s);
		print_ms(out, row.have_ref, row.ref.sph_ms, s);
		print_ms(out, row.have_ref, row.ref.neighbour_ms + row.ref.sph_ms, s);
		print_ms(out, row.have_ref, row.ref_cpu_ms, s);
		print_ms(out, row.have_cl, row.cl.neighbour_ms, s);
		print_ms(out, row.have_cl, row.cl.sph_ms, s);
		print_ms(out, row.have_cl, row.cl.neighbour_ms + row.cl.sph_ms, s);
		fprintf(out, "\n");
		fflush(out);
	}
	thaw_cl_destroy(cl);
	return rc ? thaw_status_exit_code(THAW_ERR_DEVICE) : 0;
}
