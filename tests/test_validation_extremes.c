/*
 * test_validation_extremes.c — the settings users will try: sources at
 * 3000 K, air at 1000 °C, ice at -200 °C, a single particle, a million
 * particles, zero photons.  Each must run, stay finite everywhere and keep
 * its energy account.  (The time-step sweep past the stability limit is in
 * test_validation_conduction.c.)
 */
#include <math.h>
#include <stdlib.h>

#include "cltest.h"
#include "testutil.h"
#include "thaw/thermal.h"

#include "../src/thermal/ice_block.h"
#include "../src/thermal/thermal_validate.h"

/*
 * Energy account of an extreme run, (in - taken - residual) relative to
 * the energy moved.  It is float rounding, of either sign: a 3000 K step
 * puts 10^4 E_total into one particle, and floats near there round at
 * 1e-7 of that.  Measured at most 1.07e-7 (PoCL, 3000 K sources; the C
 * path 4.4e-8), so the bound is 5e-7: a few ulps of that particle for
 * another device's rounding, 20x tighter than the 1e-5 this test had, and
 * far below any lost heat term.
 */
#define EXTREME_REL 5e-7

static struct thaw_cl *cl;

static const struct thaw_scene_source hot[2] = {
	{.shape = THAW_SOURCE_SPHERE,
	 .center = {-0.01f, 0.003f, 0.003f},
	 .radius = 0.002f,
	 .temperature = 3000.0f,
	 .emissivity = 1.0f,
	 .photons = 20000},
	{.shape = THAW_SOURCE_RECTANGLE,
	 .center = {0.003f, 0.02f, 0.003f},
	 .normal = {0.0f, -1.0f, 0.0f},
	 .size = {0.006f, 0.006f},
	 .temperature = 3000.0f,
	 .emissivity = 1.0f,
	 .photons = 3600},
};

/*
 * Each case's substeps (n = ceil(dt / (0.5 limit)) a step) and melted
 * particles, as docs/validation.md section 6 tabulates them: the same on
 * both paths, and exact (the photon seed is fixed, and the hot cases melt
 * everything).
 */
static void check_run(struct thaw_ice *ice, const struct thaw_thermal_params *p, int steps,
		      const char *what, unsigned long long substeps, uint32_t removed)
{
	for (int path = 0; path < (cl ? 2 : 1); path++) {
		struct thaw_ice *copy =
			ice_block_new(ice->dims[0], ice->dims[1], ice->dims[2], NULL, ice->h, 0.0f);
		for (uint32_t i = 0; copy && i < ice->count; i++)
			copy->temperature[i] = ice->temperature[i];
		struct thaw_thermal_totals t = {0};
		struct thaw_error err = {0};
		double ms = 0.0;
		enum thaw_status rc = THAW_ERR_NOMEM;
		if (copy)
			rc = tv_run(path ? cl : NULL, copy, p, steps, 0, &t, &ms, &err);
		CHECK(rc == THAW_OK);
		if (rc)
			thaw_error_print(&err, stderr);
		double in = t.heat_in_air + t.heat_in_photons;
		double mag = fabs(t.heat_in_air) + fabs(t.heat_in_photons) + 1e-30;
		fprintf(stderr,
			"%s %-22s %8u particles, %4d steps (%llu substeps, limit %.3g s), "
			"%.1f ms: %u removed, in %.4g J, account off by %.2e\n",
			path ? "CL" : "C ", what, ice->count, steps, (unsigned long long)t.substeps,
			t.dt_limit, ms, t.removed, in, (in - t.heat_taken - t.heat_residual) / mag);
		CHECK(tv_finite(copy, &t));
		CHECK(t.substeps == substeps);
		CHECK(t.removed == removed);
		CHECK(fabs(in - t.heat_taken - t.heat_residual) <= EXTREME_REL * mag);
		for (uint32_t i = 0; copy && i < copy->count; i++)
			CHECK(copy->temperature[i] > 0.0f);
		ice_block_free(copy);
	}
}

static void test_hot_sources(void)
{
	struct thaw_ice *ice = ice_block_new(6, 6, 6, NULL, 0.001f, 263.15f);
	struct thaw_thermal_params p = {.dt = 1.0f,
					.air_temperature = 293.15f,
					.air_h = 10.0f,
					.sources = hot,
					.source_count = 2};
	check_run(ice, &p, 20, "3000 K sources", 280, 216);
	ice_block_free(ice);
}

static void test_hot_air(void)
{
	struct thaw_ice *ice = ice_block_new(6, 6, 6, NULL, 0.001f, 263.15f);
	struct thaw_thermal_params p = {.dt = 1.0f, .air_temperature = 1273.15f, .air_h = 25.0f};
	check_run(ice, &p, 200, "air at 1000 C", 3000, 216);
	ice_block_free(ice);
}

static void test_cold_ice(void)
{
	struct thaw_ice *ice = ice_block_new(6, 6, 6, NULL, 0.001f, 73.15f);
	struct thaw_thermal_params p = {.dt = 1.0f,
					.air_temperature = 293.15f,
					.air_h = 10.0f,
					.sources = hot,
					.source_count = 2};
	check_run(ice, &p, 20, "ice at -200 C", 280, 216);
	ice_block_free(ice);
}

static void test_single(void)
{
	struct thaw_ice *ice = ice_block_new(1, 1, 1, NULL, 0.001f, 263.15f);
	struct thaw_scene_source s = hot[0];
	s.temperature = 1200.0f;
	s.center[1] = s.center[2] = 0.0005f;
	struct thaw_thermal_params p = {.dt = 1.0f,
					.air_temperature = 293.15f,
					.air_h = 10.0f,
					.sources = &s,
					.source_count = 1};
	check_run(ice, &p, 400, "single particle", 5600, 1);
	ice_block_free(ice);
}

static void test_million(void)
{
	struct thaw_ice *ice = ice_block_new(100, 100, 100, NULL, 0.001f, 263.15f);
	if (!ice) {
		CHECK(!"out of memory for 1e6 particles");
		return;
	}
	struct thaw_scene_source s = hot[0];
	s.center[0] = -0.05f;
	s.center[1] = s.center[2] = 0.05f;
	s.temperature = 1200.0f;
	struct thaw_thermal_params p = {.dt = 0.05f,
					.air_temperature = 293.15f,
					.air_h = 10.0f,
					.sources = &s,
					.source_count = 1};
	check_run(ice, &p, 3, "a million particles", 3, 0);
	ice_block_free(ice);
}

static void test_zero_photons(void)
{
	struct thaw_ice *ice = ice_block_new(4, 4, 4, NULL, 0.001f, 263.15f);
	struct thaw_scene_source s[2] = {hot[0], hot[1]};
	s[0].photons = 0;
	s[1].photons = 0;
	struct thaw_thermal_params p = {.dt = 1.0f,
					.air_temperature = 293.15f,
					.air_h = 10.0f,
					.sources = s,
					.source_count = 2};
	check_run(ice, &p, 10, "zero photons", 140, 0);
	struct thaw_thermal_totals t = {0};
	CHECK(thaw_thermal_step_ref(ice, &p, 2, &t, NULL) == THAW_OK);
	CHECK(!(t.ran_mask & THAW_THERMAL_RAN_PHOTONS) && t.photons_emitted == 0);
	/* One photon a step still carries all of E. */
	p.photons = 1;
	check_run(ice, &p, 10, "one photon", 140, 4);
	ice_block_free(ice);
}

int main(void)
{
	cl = thaw_test_cl();
	test_hot_sources();
	test_hot_air();
	test_cold_ice();
	test_single();
	test_million();
	test_zero_photons();
	thaw_cl_destroy(cl);
	return thaw_test_done();
}
