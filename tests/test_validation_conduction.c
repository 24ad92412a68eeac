/*
 * test_validation_conduction.c — particle conduction (Eqs. 3.1-3.2) on a
 * semi-infinite slab with one face held at 0 °C, against the erf solution
 * (thermal_validate.h), at four resolutions; and the time-step sweep past
 * the explicit stability limit.  docs/validation.md has the tables.
 */
#include <math.h>
#include <stdlib.h>

#include "cltest.h"
#include "testutil.h"
#include "thaw/thermal.h"

#include "../src/thermal/ice_block.h"
#include "../src/thermal/thermal_validate.h"

#define LEVELS 4 /* 4, 8, 16, 32 particles per delta = 2 sqrt(alpha t) */
/*
 * The errors docs/validation.md section 1 quotes, measured by this test
 * (C and PoCL agree bit for bit), relative to |T0 - Ts|.
 */
static const double sph_l2[LEVELS] = {1.577e-3, 3.998e-4, 1.005e-4, 2.522e-5};
static const double sph_linf[LEVELS] = {3.284e-3, 8.303e-4, 2.065e-4, 5.567e-5};
static const double thesis_l2[LEVELS] = {1.271e-1, 1.320e-1, 1.337e-1, 1.344e-1};
static const double thesis_linf[LEVELS] = {3.308e-1, 3.413e-1, 3.445e-1, 3.461e-1};
/*
 * Each error is held to 2 % of its measured value.  The runs are
 * deterministic; what can move them is float rounding (another compiler's
 * FMA contraction or libm erf): at 32 per delta the float state's floor
 * (half an ulp of T near 273 K, 15 uK = 7.7e-6 of the gap) starts to
 * show, and C built with -march=native -ffp-contract=fast gives 2.517e-5
 * instead of 2.522e-5 (0.2 %).  A wrong operator, moment or weight
 * moves these by far more than 2 %: the thesis's 4 % conductivity error
 * at r_e = 1.2 h gives 4.6e-3 instead of 2.5e-5.
 */
#define ERR_REL 0.02
/* Explicit Euler at a fixed share of the limit has dt ~ h^2, so the error
 * of the 7-point operator falls as h^2: measured order 1.98, 1.99, 1.99
 * between resolutions.  An order of 2 -0.05 / +0.02 (the asymmetry: the
 * float floor can only lower it) excludes a first-order term. */
#define ORDER_LO 1.95
#define ORDER_HI 2.02
/* The thesis's operator does not converge: from 16 to 32 per delta its
 * error grows, L2(16) / L2(32) = 0.995; it must not fall by more than
 * this factor. */
#define NO_CONVERGENCE 1.02

static void check_level(double got, double want, const char *what, int per_delta)
{
	if (!(fabs(got - want) <= ERR_REL * want))
		fprintf(stderr, "%s at %d per delta: %.4e, measured %.4e\n", what, per_delta, got,
			want);
	CHECK(fabs(got - want) <= ERR_REL * want);
}

static void sweep(struct thaw_cl *cl, enum thaw_conduction model, int width, double *l2)
{
	int sph = model == THAW_CONDUCTION_SPH;
	for (int r = 0; r < LEVELS; r++) {
		struct tv_slab s = {
			.model = model, .per_delta = 4 << r, .dt_fraction = 0.5, .width = width};
		struct thaw_error err = {0};
		CHECK(tv_slab_run(cl, &s, &err) == THAW_OK);
		CHECK(s.held);
		l2[r] = s.l2;
		fprintf(stderr,
			"%s %s w%d: %2d/delta h %.3g mm, %5d steps: L2 %.3e, Linf %.3e, "
			"order %5.2f, %.1f ms\n",
			cl ? "CL" : "C ", sph ? "sph   " : "thesis", width, s.per_delta, s.h * 1e3,
			s.steps, s.l2, s.linf, r ? log(l2[r - 1] / l2[r]) / log(2.0) : NAN, s.ms);
		check_level(s.l2, (sph ? sph_l2 : thesis_l2)[r], sph ? "SPH L2" : "thesis L2",
			    s.per_delta);
		check_level(s.linf, (sph ? sph_linf : thesis_linf)[r],
			    sph ? "SPH Linf" : "thesis Linf", s.per_delta);
	}
}

static void test_convergence(struct thaw_cl *cl)
{
	double sph[LEVELS], thesis[LEVELS];
	sweep(cl, THAW_CONDUCTION_SPH, 1, sph);
	for (int r = 1; r < LEVELS; r++) {
		double order = log(sph[r - 1] / sph[r]) / log(2.0);
		CHECK(order >= ORDER_LO && order <= ORDER_HI);
	}
	/* Eq. 3.1 as printed, at its default r_e = 2 h: the lateral faces
	 * cut its 26-neighbour sum, and its kernel's second moment is not 1. */
	sweep(cl, THAW_CONDUCTION_THESIS, 1, thesis);
	CHECK(thesis[LEVELS - 2] / thesis[LEVELS - 1] < NO_CONVERGENCE);
	CHECK(thesis[LEVELS - 1] > 100.0 * sph[LEVELS - 1]);
}

/*
 * Past the limit the solver substeps by itself, and the answer is the one
 * at the limit; with THAW_SUBSTEP_REFUSE it refuses instead.  The sweep
 * runs at 8 per delta (limit 36 ms; the bench's table in
 * docs/validation.md section 2 is at 16 per delta), with the fraction set
 * to 1 so that dt up to the limit runs as asked.  Measured L2 and
 * substeps (ceil(dt / limit) a step) per dt / limit; each L2 is held to
 * ERR_REL as above.
 */
static const struct {
	double fraction, l2;
	int substeps;
} dt_runs[] = {
	{0.25, 3.631e-4, 384}, {0.5, 3.998e-4, 192}, {0.9, 5.288e-4, 107},  {1.0, 5.722e-4, 96},
	{1.1, 4.107e-4, 176},  {2.0, 5.722e-4, 96},  {10.0, 5.545e-4, 100}, {100.0, 5.722e-4, 96},
};
/* A run past the limit with as many substeps as the run at the limit
 * takes the same substeps, up to the rounding of dt / n in float. */
#define SAME_AS_LIMIT_REL 1e-4

static void test_dt_sweep(void)
{
	double at_limit = 0.0;
	int limit_steps = 0;
	for (size_t f = 0; f < sizeof(dt_runs) / sizeof(dt_runs[0]); f++) {
		double fraction = dt_runs[f].fraction;
		struct tv_slab s = {.model = THAW_CONDUCTION_SPH,
				    .per_delta = 8,
				    .dt_fraction = fraction,
				    .width = 1};
		CHECK(tv_slab_run(NULL, &s, NULL) == THAW_OK);
		fprintf(stderr, "dt %6.2f x limit (%.3g s): %5d steps, %5d substeps, L2 %.3e\n",
			fraction, s.dt_limit, s.steps, s.substeps, s.l2);
		CHECK(isfinite(s.l2));
		CHECK(s.substeps == dt_runs[f].substeps);
		check_level(s.l2, dt_runs[f].l2, "dt sweep L2", s.per_delta);
		if (fraction > 1.0) {
			/* split into substeps no longer than the limit, so no
			 * worse than a run at the limit (error ~ dt) */
			CHECK(s.substeps > s.steps);
			CHECK(s.l2 <= 1.01 * at_limit);
			if (s.substeps == limit_steps)
				CHECK_NEAR(s.l2, at_limit, SAME_AS_LIMIT_REL * at_limit);
		} else {
			CHECK(s.substeps == s.steps);
		}
		if (fraction == 1.0) {
			at_limit = s.l2;
			limit_steps = s.steps;
		}
	}
	struct thaw_ice *ice = ice_block_new(4, 4, 4, NULL, 0.001f, 263.15f);
	struct thaw_thermal_params p = {
		.air_temperature = 293.15f, .air_h = 10.0f, .substep = THAW_SUBSTEP_REFUSE};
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
