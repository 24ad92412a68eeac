/*
 * test_validation_air.c — heat from the air (Eqs. 3.3-3.4): a small cube
 * of particles (Biot number below 0.1) heated and cooled by air against
 * lumped capacitance, T_air + (T0 - T_air) exp(-h A t / (rho c V)).
 */
#include <math.h>

#include "cltest.h"
#include "testutil.h"
#include "thaw/thermal.h"

#include "../src/thermal/thermal_validate.h"

/*
 * |T_mean - T_lumped| / |T_lumped - T_air|, worst of 50 samples over two
 * time constants: measured 1.727e-3 heating and 1.721e-3 cooling, C and
 * PoCL alike (the bound is 5e-3).  What is left is physics the
 * lumped model leaves out: the cube's inside lags its faces by about
 * Bi / 3 of the gap, growing with t / tau.  Held to 3 % of the measured
 * value: the runs are deterministic and float rounding moves the mean
 * temperature by ~1e-7 of the gap; the error grows as Bi, so a 5 %
 * change of k or air_h (or a conduction pass that skips a face) fails.
 */
#define LUMPED_MEASURED 1.724e-3
#define LUMPED_REL	0.03
/* Bi = air_h (V / A) / k = 10 * 0.667e-3 / 2.22: docs/validation.md. */
#define BIOT	 0.0030
#define BIOT_TOL 0.0001

static void lumped(struct thaw_cl *cl, float t0, float t_air, const char *what)
{
	struct tv_lumped l = {
		.n = 4, .h = 0.001f, .t0 = t0, .t_air = t_air, .h_air = 10.0f, .dt = 1.0f};
	l.t_end = 2.0f * 917.0f * 2090.0f * 0.004f / (6.0f * 10.0f); /* two tau */
	struct thaw_error err = {0};
	CHECK(tv_lumped_run(cl, &l, &err) == THAW_OK);
	fprintf(stderr, "%s %s: Bi %.4f, tau %.1f s, worst |T - T_lumped| / gap %.3e\n",
		cl ? "CL" : "C ", what, l.biot, l.tau, l.worst);
	CHECK_NEAR(l.biot, BIOT, BIOT_TOL);
	CHECK_NEAR(l.worst, LUMPED_MEASURED, LUMPED_REL * LUMPED_MEASURED);
}

int main(void)
{
	struct thaw_cl *cl = thaw_test_cl();
	/* Both stay below 0 °C: -30 °C ice in -5 °C air, -5 °C in -40 °C. */
	lumped(NULL, 243.15f, 268.15f, "heating");
	lumped(NULL, 268.15f, 233.15f, "cooling");
	if (cl) {
		lumped(cl, 243.15f, 268.15f, "heating");
		lumped(cl, 268.15f, 233.15f, "cooling");
	}
	thaw_cl_destroy(cl);
	return thaw_test_done();
}
