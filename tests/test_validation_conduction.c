/*
 * test_validation_conduction.c — particle conduction (Eqs. 3.1-3.2) on a
 * semi-infinite slab with one face held at 0 °C, against the erf solution
 * (thermal_validate.h), at four resolutions; and the time-step sweep past
 * the explicit stability limit.  docs/validation.md has the tables.
 */
#include <math.h>
#include <stdlib.h>

#include "thaw/thermal.h"
#include "cltest.h"
#include "testutil.h"

#include "../src/thermal/ice_block.h"
#include "../src/thermal/thermal_validate.h"

#define LEVELS 4 /* 4, 8, 16, 32 particles per delta = 2 sqrt(alpha t) */
/* Explicit Euler at a fixed share of the limit has dt ~ h^2, so the error
 * of the 7-point operator falls as h^2: between resolutions the observed
 * order must be within 0.2 of 2 (measured 1.98-1.99). */
#define MIN_ORDER 1.8
/* At 32 per delta the measured L2 error is 2.5e-5 of |T0 - Ts|; the bound
 * leaves 2x for other compilers' libm erf and summation. */
#define SPH_L2_MAX 5e-5
/* The thesis's operator stops converging: from 16 to 32 per delta its
 * error falls by less than this factor (measured 1.005). */
#define NO_CONVERGENCE 1.2

static void sweep(struct thaw_cl *cl, enum thaw_conduction model, int width, double *l2)
{
	for (int r = 0; r < LEVELS; r++) {
		struct tv_slab s = {.model = model, .per_delta = 4 << r, .dt_fraction = 0.5,
		                    .width = width};
		struct thaw_error err = {0};
		CHECK(tv_slab_run(cl, &s, &err) == THAW_OK);
		CHECK(s.held);
		l2[r] = s.l2;
		fprintf(stderr, "%s %s w%d: %2d/delta h %.3g mm, %5d steps: L2 %.3e, Linf %.3e, "
		        "order %5.2f, %.1f ms\n", cl ? "CL" : "C ",
		        model == THAW_CONDUCTION_SPH ? "sph   " : "thesis", width, s.per_delta,
		        s.h * 1e3, s.steps, s.l2, s.linf,
		        r ? log(l2[r - 1] / l2[r]) / log(2.0) : NAN, s.ms);
	}
}

static void test_convergence(struct thaw_cl *cl)
{
	double sph[LEVELS], thesis[LEVELS];
	sweep(cl, THAW_CONDUCTION_SPH, 1, sph);
	for (int r = 1; r < LEVELS; r++)
		CHECK(log(sph[r - 1] / sph[r]) / log(2.0) >= MIN_ORDER);
	CHECK(sph[LEVELS - 1] <= SPH_L2_MAX);
	/* Eq. 3.1 as printed, at its default r_e = 2 h: the lateral faces
	 * cut its 26-neighbour sum, and its kernel's second moment is not 1. */
	sweep(cl, THAW_CONDUCTION_THESIS, 1, thesis);
	CHECK(thesis[LEVELS - 2] / thesis[LEVELS - 1] < NO_CONVERGENCE);
	CHECK(thesis[LEVELS - 1] > 100.0 * sph[LEVELS - 1]);
}

/* Past the limit the solver substeps by itself, and the answer is the one
 * at the limit; with THAW_SUBSTEP_REFUSE it refuses instead. */
static void test_dt_sweep(void)
{
	const double fractions[] = {0.25, 0.5, 0.9, 1.0, 1.1, 2.0, 10.0, 100.0};
	double at_limit = 0.0;
	for (size_t f = 0; f < sizeof(fractions) / sizeof(fractions[0]); f++) {
		struct tv_slab s = {.model = THAW_CONDUCTION_SPH, .per_delta = 8,
		                    .dt_fraction = fractions[f], .width = 1};
		CHECK(tv_slab_run(NULL, &s, NULL) == THAW_OK);
		fprintf(stderr, "dt %6.2f x limit (%.3g s): %5d steps, %5d substeps, L2 %.3e\n",
		        fractions[f], s.dt_limit, s.steps, s.substeps, s.l2);
		CHECK(isfinite(s.l2) && s.l2 < 1e-2);
		if (fractions[f] > 1.0) {
			/* split into substeps no longer than the limit, so no
			 * worse than a run at the limit (error ~ dt) */
			CHECK(s.substeps > s.steps);
			CHECK(s.l2 <= 1.01 * at_limit);
		} else {
			CHECK(s.substeps == s.steps);
		}
		if (fractions[f] == 1.0)
			at_limit = s.l2;
	}
	struct thaw_ice *ice = ice_block_new(4, 4, 4, NULL, 0.001f, 263.15f);
	struct thaw_thermal_params p = {.air_temperature = 293.15f, .air_h = 10.0f,
	                                .substep = THAW_SUBSTEP_REFUSE};
	double lim;
	CHECK(thaw_thermal_dt_limit(ice, &p, &lim, NULL) == THAW_OK);
	p.dt = (float)(0.49 * lim);
	CHECK(thaw_thermal_step_ref(ice, &p, 1, NULL, NULL) == THAW_OK);
	p.dt = (float)(0.51 * lim);
	CHECK(thaw_thermal_step_ref(ice, &p, 1, NULL, NULL) == THAW_ERR_RANGE);
	p.stability_fraction = 1.0f;
	CHECK(thaw_thermal_step_ref(ice, &p, 1, NULL, NULL) == THAW_OK);
	ice_block_free(ice);
}

int main(void)
{
	struct thaw_cl *cl = thaw_test_cl();
	test_convergence(NULL);
	/* The CL path is the same maths: where OpenCL exists it must
	 * converge the same (bit for bit on PoCL: docs/validation.md). */
	if (cl)
		test_convergence(cl);
	test_dt_sweep();
	thaw_cl_destroy(cl);
	return thaw_test_done();
}
