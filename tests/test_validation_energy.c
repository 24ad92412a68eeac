/*
 * test_validation_energy.c — the energy account of a run with every heat
 * term: a 1 cm cube of ice at -10 °C in 20 °C air beside a 1200 K sphere,
 * conducting, melting and losing particles.  The energy that came in
 * (air by Eq. 3.3, photons by Eq. 3.5) must equal the change of sensible
 * plus latent heat of the particles, sum (C T + E).
 */
#include <math.h>
#include <stdlib.h>

#include "cltest.h"
#include "testutil.h"
#include "thaw/thermal.h"

#include "../src/thermal/ice_block.h"
#include "../src/thermal/thermal_validate.h"

/*
 * The account, (in - change of sum (C T + E)) / in, for the consistent
 * SPH operator: the bound is 1e-6.  Measured -2.5e-8 (C, 60 steps
 * a call), 1.8e-9 (C, 600), -2.8e-8 (PoCL, 60), and 1e-8 or less with
 * the residual (heat the float state could not hold) added back.  What is
 * left is float rounding, of either sign, so the band is |x| <= 1e-7:
 * 3.5x the worst measured, for another device's or compiler's rounding;
 * a real leak is far larger (the thesis operator's is 2e-3).
 */
#define ACCOUNT_MAX 1e-7
/*
 * Eq. 3.1 as printed creates heat at phase boundaries: measured
 * (in - change) / in = -2.06e-3.  It is a systematic error, not rounding,
 * so it is held to 4 % of itself.
 */
/*
 * The residual, heat the float state could not hold when a call ended, is
 * 3.5e-8 of the heat in with 60 steps a call (C and PoCL; 3.3e-8 with FMA
 * contraction): half an ulp of T on each live particle, ten times.  Its
 * size is held to [1.5e-8, 6e-8] of the heat in.
 */
#define RESIDUAL_LO	   1.5e-8
#define RESIDUAL_HI	   6e-8
#define THESIS_ACCOUNT	   (-2.06e-3)
#define THESIS_ACCOUNT_REL 0.04
/*
 * The heat that came in, J (docs/validation.md section 5): C and PoCL
 * agree to 1e-6 J, and the photons' seed is fixed.  Air is held to
 * 0.2 %, photons to 0.5 % (another libm's sin and cos may send a few of
 * the 2.5 million photons elsewhere): a 5 % change of air_h, emissivity
 * or the absorbed share fails.  653 of the 1000 particles melt; +-10 is
 * 1.5 %, a few per cent of the heat.
 */
#define AIR_IN_SPH	  61.864
#define PHOTONS_IN_SPH	  195.614
#define AIR_IN_THESIS	  61.805
#define PHOTONS_IN_THESIS 195.279
#define AIR_REL		  0.002
#define PHOTONS_REL	  0.005
#define REMOVED		  653
#define REMOVED_TOL	  10

static double enthalpy(const struct thaw_ice *ice)
{
	double h = ice->h, c = (double)ice->heat_capacity * ice->density * h * h * h, s = 0.0;
	for (uint32_t i = 0; i < ice->count; i++)
		s += c * ((double)ice->temperature[i] - THAW_KELVIN_0C) + ice->latent[i];
	return s;
}

static void run(struct thaw_cl *cl, enum thaw_conduction model, int per_call)
{
	struct thaw_ice *ice = ice_block_new(10, 10, 10, NULL, 0.001f, 263.15f);
	const struct thaw_scene_source src = {.shape = THAW_SOURCE_SPHERE,
					      .center = {-0.025f, 0.005f, 0.005f},
					      .radius = 0.005f,
					      .temperature = 1200.0f,
					      .emissivity = 0.9f,
					      .photons = 4096};
	struct thaw_thermal_params p = {.dt = 1.0f,
					.air_temperature = 293.15f,
					.air_h = 10.0f,
					/* the thesis's dA, as section 5's table */
					.air_area = THAW_AIR_AREA_FACES,
					.conduction = model,
					.sources = &src,
					.source_count = 1,
					.seed = 3u};
	struct thaw_thermal_totals t = {0};
	struct thaw_error err = {0};
	double before = enthalpy(ice);
	CHECK(tv_run(cl, ice, &p, 600, per_call, &t, NULL, &err) == THAW_OK);
	double gained = enthalpy(ice) - before, in = t.heat_in_air + t.heat_in_photons;
	double mag = fabs(t.heat_in_air) + fabs(t.heat_in_photons);
	fprintf(stderr,
		"%s %s, %3d steps a call: %u of %u removed; in: air %.6f J + photons "
		"%.6f J; state %.6f J + residual %.3g J; (in - state - residual) / in %.2e, "
		"(in - state) / in %.2e\n",
		cl ? "CL" : "C ", model == THAW_CONDUCTION_SPH ? "sph" : "thesis", per_call,
		t.removed, ice->count, t.heat_in_air, t.heat_in_photons, gained, t.heat_residual,
		(in - gained - t.heat_residual) / in, (in - gained) / in);
	int sph = model == THAW_CONDUCTION_SPH;
	double air_in = sph ? AIR_IN_SPH : AIR_IN_THESIS;
	double photons_in = sph ? PHOTONS_IN_SPH : PHOTONS_IN_THESIS;
	CHECK_NEAR(t.heat_in_air, air_in, AIR_REL * air_in);
	CHECK_NEAR(t.heat_in_photons, photons_in, PHOTONS_REL * photons_in);
	CHECK(abs((int)t.removed - REMOVED) <= REMOVED_TOL);
	CHECK(t.ran_mask == (THAW_THERMAL_RAN_AIR | THAW_THERMAL_RAN_CONDUCTION |
			     THAW_THERMAL_RAN_PHOTONS | THAW_THERMAL_RAN_PHASE));
	CHECK(tv_finite(ice, &t));
	/* The tally is the state change summed another way: per substep in
	 * float (2^-24 each, random), against once in double here. */
	CHECK_NEAR(t.heat_taken, gained, 1e-7 * mag);
	if (sph && per_call == 60) {
		double r = fabs(t.heat_residual) / in;
		CHECK(r >= RESIDUAL_LO && r <= RESIDUAL_HI);
	}
	if (sph) {
		CHECK_NEAR(in, gained + t.heat_residual, ACCOUNT_MAX * mag);
		CHECK_NEAR(in, gained, ACCOUNT_MAX * mag);
	} else {
		CHECK_NEAR((in - gained) / in, THESIS_ACCOUNT,
			   THESIS_ACCOUNT_REL * -THESIS_ACCOUNT);
	}
	/* Photons leave the sphere in every direction: the cube, 2.5 cm
	 * away, catches a few per cent; the rest is lost, not absorbed. */
	CHECK(t.heat_in_photons > 0.0 && t.heat_in_photons < 0.1 * t.photon_emitted);
	ice_block_free(ice);
}

int main(void)
{
	struct thaw_cl *cl = thaw_test_cl();
	run(NULL, THAW_CONDUCTION_SPH, 60);
	run(NULL, THAW_CONDUCTION_SPH, 600);
	/* Eq. 3.1 as printed uses C_d of particle i alone: between ice and a
	 * melting particle what one gains the other does not lose. */
	run(NULL, THAW_CONDUCTION_THESIS, 60);
	if (cl)
		run(cl, THAW_CONDUCTION_SPH, 60);
	thaw_cl_destroy(cl);
	return thaw_test_done();
}
