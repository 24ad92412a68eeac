/*
 * test_validation_water_conservation.c — ice + virtual water + water
 * particles stays constant over 10,000 steps of a melting cube (thermal
 * stage, then this stage, each step), in the C path and the CL path; with
 * the argument `dfsph`, under DFSPH.
 *
 * The water stage's own moves are exact (integer quanta), which the C run
 * also checks around every single call.  What is left is the thermal
 * stage's float rounding of Eq. 3.10 (water += V_d dE_ratio), about one
 * rounding of a particle's water per step while it melts.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cltest.h"
#include "testutil.h"
#include "thaw/water.h"

#include "../src/water/water_fixture.h"

#define N	    6	  /* cube of N^3 particles */
#define H	    0.01f /* m */
#define STEPS	    10000
#define DT	    0.01f /* s: 100 s, the whole cube melts */
#define CHECK_EVERY 100

/*
 * The drift, worst |total - total0| / total0: the bound is 1e-6.
 * Measured 4.49e-7 (C) and 4.37e-7 (PoCL, every 100 steps): a walk of
 * float roundings of Eq. 3.10, one per melting particle and step.  Another
 * compiler's or device's rounding gives another walk of the same size, so
 * the band is wide, [2e-7, 8e-7]; it still fails if a rounding per step
 * is added or lost (the walk doubles or halves) and for any real leak,
 * which is a whole V_d (1 / 216 of the total).  DFSPH (argument `dfsph`)
 * measured 2.59e-7 (C) and 2.58e-7 (PoCL): its drops move differently, so
 * the walk is another of the same size, inside the same band.
 */
#define TOTAL_REL_LO 2e-7
#define TOTAL_REL_HI 8e-7
/* The whole cube melts into this many water particles, on both paths:
 * the total is conserved to far below one particle's volume. */
#define PARTICLES 221
/* DFSPH's drops land and merge elsewhere: 220 particles on both paths
 * (the total is the same: the count is not conserved, the quanta are). */
#define PARTICLES_DFSPH 220
/* Around one water call the change is exactly 0 (measured over all
 * 10,000 calls): the stage moves whole quanta, and the budget's double
 * sums of them are exact in any order. */
#define CALL_CHANGE 0.0

static const struct thaw_thermal_params tp = {
	.dt = DT,
	.air_temperature = 303.15f,
	/* forced air: an exposed particle melts in ~5 s (490 steps) */
	.air_h = 2.0e4f,
	/* the thesis's dA, which the measured numbers below were taken with */
	.air_area = THAW_AIR_AREA_FACES,
};

/* SPH is capped at 2 substeps a step (slow motion, reported by the stats):
 * the bookkeeping does not depend on how far the drops fall, and 76 real
 * substeps a step would take minutes.  With the argument `dfsph`, DFSPH
 * (2 steps a call) in place of WCSPH. */
static struct thaw_water_params wp = {.max_substeps = 2};

static uint32_t particles(void)
{
	return wp.solver == THAW_WATER_DFSPH ? PARTICLES_DFSPH : PARTICLES;
}

static struct thaw_ice *make_cube(void)
{
	return fixture_block(N, N, N, 2, H, 272.15f);
}

static void report(const char *path, double worst, uint32_t particles, uint32_t alive)
{
	fprintf(stderr,
		"%s: worst |total - total0| / total0 over %d steps = %.3g (%u particles, "
		"%u ice left)\n",
		path, STEPS, worst, particles, alive);
}

static void run_ref(void)
{
	struct thaw_error err = {0};
	struct thaw_ice *ice = make_cube();
	struct thaw_water *w = NULL;
	CHECK_OK(thaw_water_create(ice, &wp, &w, &err));
	if (!w)
		return;
	struct thaw_water_budget b0, before, after;
	CHECK_OK(thaw_water_budget(ice, w, &b0, &err));
	double worst = 0.0, worst_call = 0.0;
	for (int s = 0; s < STEPS; s++) {
		CHECK_OK(thaw_thermal_step_ref(ice, &tp, 1, NULL, &err));
		CHECK_OK(thaw_water_budget(ice, w, &before, &err));
		CHECK_OK(thaw_water_step_ref(ice, w, DT, NULL, &err));
		CHECK_OK(thaw_water_budget(ice, w, &after, &err));
		worst_call = fmax(worst_call, fabs(after.total - before.total) / b0.total);
		worst = fmax(worst, fabs(after.total - b0.total) / b0.total);
	}
	CHECK(worst_call == CALL_CHANGE);
	CHECK(worst >= TOTAL_REL_LO && worst <= TOTAL_REL_HI);
	/* it did melt: all of it is water now */
	CHECK(ice->alive_count == 0 && w->count == particles());
	fprintf(stderr, "C: worst change across one water call %.3g\n", worst_call);
	report("C", worst, w->count, ice->alive_count);
	thaw_water_free(w);
	fixture_ice_free(ice);
}

static void run_cl(struct thaw_cl *cl)
{
	struct thaw_error err = {0};
	struct thaw_ice *ice = make_cube();
	struct thaw_water *w = NULL;
	struct thaw_thermal_cl *tc = NULL;
	struct thaw_water_cl *wc = NULL;
	CHECK_OK(thaw_water_create(ice, &wp, &w, &err));
	CHECK_OK(thaw_thermal_cl_create(cl, ice, &tc, &err));
	if (!w || !tc)
		return;
	CHECK_OK(thaw_water_cl_create(cl, ice, thaw_thermal_cl_buffers(tc), w, &wc, &err));
	if (!wc)
		return;
	struct thaw_water_budget b0, b;
	CHECK_OK(thaw_water_budget(ice, w, &b0, &err));
	double worst = 0.0;
	for (int s = 1; s <= STEPS; s++) {
		CHECK_OK(thaw_thermal_cl_step(tc, &tp, 1, NULL, &err));
		CHECK_OK(thaw_water_cl_step(wc, DT, NULL, &err));
		if (s % CHECK_EVERY)
			continue;
		CHECK_OK(thaw_thermal_cl_read(tc, ice, &err));
		CHECK_OK(thaw_water_cl_read(wc, w, &err));
		CHECK_OK(thaw_water_budget(ice, w, &b, &err));
		worst = fmax(worst, fabs(b.total - b0.total) / b0.total);
	}
	CHECK(worst >= TOTAL_REL_LO && worst <= TOTAL_REL_HI);
	CHECK(ice->alive_count == 0 && w->count == particles());
	report("CL", worst, w->count, ice->alive_count);
	thaw_water_cl_destroy(wc);
	thaw_thermal_cl_destroy(tc);
	thaw_water_free(w);
	fixture_ice_free(ice);
}

int main(int argc, char **argv)
{
	wp.solver = fixture_solver(argc, argv);
	run_ref();
	struct thaw_cl *cl = thaw_test_cl();
	if (cl)
		run_cl(cl);
	thaw_cl_destroy(cl);
	return thaw_test_done();
}
