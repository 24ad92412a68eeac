/*
 * test_validation_ablation.c — thermal photons (Eqs. 3.5-3.7, 3D-DDA) and
 * latent heat (Eqs. 3.8-3.10): ice at 0 °C under a black panel of its own
 * size melts at v = q / (rho L) with q = sigma T_s^4.
 */
#include <math.h>

#include "cltest.h"
#include "testutil.h"
#include "thaw/thermal.h"

#include "../src/thermal/thermal_validate.h"

/*
 * A layer goes in the first step whose heat reaches E_total, so v is slow
 * by up to dt / (time per layer): at 600 K and 1 mm a layer takes 41.62 s
 * of flux, so dt = 1 s takes 42 steps a layer (-0.90 %) and 0.25 s takes
 * 167 (-0.31 %); the bound is 2 %.  Each is held to 0.1 %
 * (absolute) of its measured error.  A layer's heat reaches E_total 0.38 s
 * (1 s) and 0.13 s (0.25 s) before its step ends, far more than float
 * rounding can move; one step more on one of the 8 layers moves v by
 * 0.3 % at dt = 1 s, one on every layer by 0.6 % at 0.25 s, and a 5 %
 * change of the flux by 5 %.  The photon grid pitch divides h, so there
 * is no sampling noise.
 */
#define ERR_AT_1S   (-0.0090)
#define ERR_AT_025S (-0.0031)
#define ERR_TOL	    0.0010
/* q / (rho L) for sigma (600 K)^4 = 7.35 kW/m^2: 24.03 um/s. */
#define V_EXACT	    2.4026e-5
#define V_EXACT_TOL 1e-4 /* relative: the constants' rounding */

static void ablation(struct thaw_cl *cl, float dt, double want)
{
	struct tv_ablation a = {
		.n = 4, .depth = 12, .layers = 8, .h = 0.001f, .t_source = 600.0f, .dt = dt};
	struct thaw_error err = {0};
	CHECK(tv_ablation_run(cl, &a, &err) == THAW_OK);
	fprintf(stderr, "%s dt %.2f s: v %.4e m/s, q / (rho L) %.4e m/s (%+.2f %%), %g s\n",
		cl ? "CL" : "C ", dt, a.v, a.v_exact, 100.0 * (a.v / a.v_exact - 1.0), a.t);
	CHECK_NEAR(a.v_exact, V_EXACT, V_EXACT_TOL * V_EXACT);
	CHECK_NEAR(a.v / a.v_exact - 1.0, want, ERR_TOL);
	/* ... and never faster than the heat allows */
	CHECK(a.v <= a.v_exact * (1.0 + 1e-6));
}

int main(void)
{
	struct thaw_cl *cl = thaw_test_cl();
	ablation(NULL, 1.0f, ERR_AT_1S);
	ablation(NULL, 0.25f, ERR_AT_025S);
	if (cl)
		ablation(cl, 1.0f, ERR_AT_1S);
	thaw_cl_destroy(cl);
	return thaw_test_done();
}
