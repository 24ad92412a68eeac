/*
 * test_validation_ablation.c — thermal photons (Eqs. 3.5-3.7, 3D-DDA) and
 * latent heat (Eqs. 3.8-3.10): ice at 0 °C under a black panel of its own
 * size melts at v = q / (rho L) with q = sigma T_s^4.
 */
#include <math.h>

#include "thaw/thermal.h"
#include "cltest.h"
#include "testutil.h"

#include "../src/thermal/thermal_validate.h"

/* The bound.  A layer goes in the first step whose heat reaches
 * E_total, so v is slow by up to dt / (time per layer): at 600 K and 1 mm
 * a layer takes 41.6 s, so dt = 1 s costs 0.9 % and 0.25 s 0.3 %. */
#define ABLATION_REL 0.02

static void ablation(struct thaw_cl *cl, float dt)
{
	struct tv_ablation a = {.n = 4, .depth = 12, .layers = 8, .h = 0.001f,
	                        .t_source = 600.0f, .dt = dt};
	struct thaw_error err = {0};
	CHECK(tv_ablation_run(cl, &a, &err) == THAW_OK);
	fprintf(stderr, "%s dt %.2f s: v %.4e m/s, q / (rho L) %.4e m/s (%+.2f %%), %g s\n",
	        cl ? "CL" : "C ", dt, a.v, a.v_exact, 100.0 * (a.v / a.v_exact - 1.0), a.t);
	CHECK(fabs(a.v / a.v_exact - 1.0) <= ABLATION_REL);
	/* ... and never faster than the heat allows */
	CHECK(a.v <= a.v_exact * (1.0 + 1e-6));
}

int main(void)
{
	struct thaw_cl *cl = thaw_test_cl();
	ablation(NULL, 1.0f);
	ablation(NULL, 0.25f);
	if (cl)
		ablation(cl, 1.0f);
	thaw_cl_destroy(cl);
	return thaw_test_done();
}
