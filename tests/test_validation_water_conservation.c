/*
 * test_validation_water_conservation.c — ice + virtual water + water
 * particles stays constant over 10,000 steps of a melting cube (thermal
 * stage, then this stage, each step), in the C path and the CL path.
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
#define DT	    0.01f /* s: 100 s, most of the cube melts */
#define CHECK_EVERY 100

/* The bound: bookkeeping exact, the rest float rounding. */
#define TOTAL_REL 1e-6
/* Around one water call: sums in double of a few hundred quantised
 * volumes and sub-quantum carries, exact to far below this. */
#define CALL_REL 1e-12

static const struct thaw_thermal_params tp = {
    .dt = DT,
    .air_temperature = 303.15f,
    /* forced air: an exposed particle melts in ~5 s (490 steps) */
    .air_h = 2.0e4f,
};

/* SPH is capped at 2 substeps a step (slow motion, reported by the stats):
 * the bookkeeping does not depend on how far the drops fall, and 76 real
 * substeps a step would take minutes. */
static const struct thaw_water_params wp = {.max_substeps = 2};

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
	CHECK(worst_call <= CALL_REL);
	CHECK(worst <= TOTAL_REL);
	/* it did melt: most of the volume is water now */
	CHECK(after.ice < 0.5 * b0.total && w->count > 0);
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
	CHECK(worst <= TOTAL_REL);
	CHECK(b.ice < 0.5 * b0.total && w->count > 0);
	report("CL", worst, w->count, ice->alive_count);
	thaw_water_cl_destroy(wc);
	thaw_thermal_cl_destroy(tc);
	thaw_water_free(w);
	fixture_ice_free(ice);
}

int main(void)
{
	run_ref();
	struct thaw_cl *cl = thaw_test_cl();
	if (cl)
		run_cl(cl);
	thaw_cl_destroy(cl);
	return thaw_test_done();
}
