/*
 * test_validation_energy.c — the energy account of a run with every heat
 * term: a 1 cm cube of ice at -10 °C in 20 °C air beside a 1200 K sphere,
 * conducting, melting and losing particles.  The energy that came in
 * (air by Eq. 3.3, photons by Eq. 3.5) must equal the change of sensible
 * plus latent heat of the particles, sum (C T + E).
 */
#include <math.h>
#include <stdlib.h>

#include "thaw/thermal.h"
#include "cltest.h"
#include "testutil.h"

#include "../src/thermal/ice_block.h"
#include "../src/thermal/thermal_validate.h"

/* The bound, relative to the energy that came in. */
#define ENERGY_REL 1e-6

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
	const struct thaw_scene_source src = {
		.shape = THAW_SOURCE_SPHERE, .center = {-0.025f, 0.005f, 0.005f}, .radius = 0.005f,
		.temperature = 1200.0f, .emissivity = 0.9f, .photons = 4096};
	struct thaw_thermal_params p = {.dt = 1.0f, .air_temperature = 293.15f, .air_h = 10.0f,
	                                .conduction = model, .sources = &src, .source_count = 1,
	                                .seed = 3u};
	struct thaw_thermal_totals t = {0};
	struct thaw_error err = {0};
	double before = enthalpy(ice);
	CHECK(tv_run(cl, ice, &p, 600, per_call, &t, NULL, &err) == THAW_OK);
	double gained = enthalpy(ice) - before, in = t.heat_in_air + t.heat_in_photons;
	double mag = fabs(t.heat_in_air) + fabs(t.heat_in_photons);
	fprintf(stderr, "%s %s, %3d steps a call: %u of %u removed; in: air %.6f J + photons "
	        "%.6f J; state %.6f J + residual %.3g J; (in - state - residual) / in %.2e, "
	        "(in - state) / in %.2e\n", cl ? "CL" : "C ",
	        model == THAW_CONDUCTION_SPH ? "sph" : "thesis", per_call, t.removed, ice->count,
	        t.heat_in_air, t.heat_in_photons, gained, t.heat_residual,
	        (in - gained - t.heat_residual) / in, (in - gained) / in);
	CHECK(t.removed > 100 && t.removed < ice->count);
	CHECK(t.ran_mask == (THAW_THERMAL_RAN_AIR | THAW_THERMAL_RAN_CONDUCTION |
	                     THAW_THERMAL_RAN_PHOTONS | THAW_THERMAL_RAN_PHASE));
	CHECK(tv_finite(ice, &t));
	/* The tally is the state change summed another way: per substep in
	 * float (2^-24 each, random), against once in double here. */
	CHECK_NEAR(t.heat_taken, gained, 1e-7 * mag);
	if (model == THAW_CONDUCTION_SPH) {
		CHECK_NEAR(in, gained + t.heat_residual, ENERGY_REL * mag);
		CHECK_NEAR(in, gained, ENERGY_REL * mag);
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
