/*
 * test_thermal_heat.c — conduction (Eqs. 3.1-3.2), thermal photons (Eqs.
 * 3.5-3.7 with 3D-DDA), the stability limit and substeps, and the new
 * parameters of the C twin.  The physics against closed forms at scale is
 * in tests/test_validation_*.c.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"
#include "thaw/thermal.h"

#include "../src/thermal/ice_block.h"

#define H	  0.001f /* m: a 1 mm voxel */
#define T_MELT	  273.15f
#define ALPHA_ICE (2.22 / (917.0 * 2090.0)) /* m^2/s */
/* Float weights and temperatures near 263 K: a relative 1e-6 covers the
 * ~20 roundings of one particle's conduction sum. */
#define SUM_REL 1e-6
/* A float rounding of a double (2^-24), with a little room. */
#define ROUND_REL 1e-7
/* Half an ulp of T near 100 K against a 0.23 K change (3e-5), and the
 * float sum of up to 92 terms. */
#define QUAD_REL 1e-4
/* The docs quote M to three decimals: half a unit of the last one, plus
 * QUAD_REL. */
#define M_DOC_TOL 6e-4
#define PI	  3.14159265358979323846

static double heat_cap(const struct thaw_ice *ice)
{
	double h = ice->h;
	return (double)ice->heat_capacity * ice->density * h * h * h;
}

/* Still air, no sources: only conduction moves heat. */
static struct thaw_thermal_params closed(enum thaw_conduction model, float radius, float dt)
{
	return (struct thaw_thermal_params){.dt = dt,
					    .air_temperature = 263.15f,
					    .air_h = 0.0f,
					    .conduction = model,
					    .conduction_radius = radius};
}

/* M = (1/2) sum_o kappa(|o|) o_x^2 of Eq. 3.2, kappa = 45 / (pi rho^6)
 * (rho - s) over the offsets with 0 < s < rho, summed here in double. */
static double thesis_moment(double rho)
{
	double m = 0.0, c = 45.0 / (PI * pow(rho, 6.0));
	for (int dz = -3; dz <= 3; dz++)
		for (int dy = -3; dy <= 3; dy++)
			for (int dx = -3; dx <= 3; dx++) {
				double s = sqrt((double)(dx * dx + dy * dy + dz * dz));
				if (s > 0.0 && s < rho)
					m += 0.5 * c * (rho - s) * dx * dx;
			}
	return m;
}

/* (a) Consistency: on T = T0 + a x^2 the SPH operator gives the centre of
 * a 7^3 block exactly Q = k V laplace(T) dt = 2 a k h^3 dt, for every
 * radius; the thesis's kernel gives M times that, the values of
 * docs/validation.md's table (M = 0.988 at r_e = 2h), and the lattice sum
 * thesis_moment() works out independently of the stage.
 * Cold (100 K + up to 90 K) so that nothing melts and T's ulp (8e-6 K) is
 * small against the 0.23 K step. */
static void test_quadratic(void)
{
	const float radii[] = {1.2f, 1.5f, 2.0f, 2.5f, 3.0f};
	/* docs/validation.md, section 1: M of Eq. 3.2, three decimals */
	const double m_doc[] = {0.959, 1.060, 0.988, 1.021, 0.956};
	const double a = 1e7; /* K/m^2 */
	for (int m = 0; m < 2; m++)
		for (size_t r = 0; r < sizeof(radii) / sizeof(radii[0]); r++) {
			struct thaw_ice *ice = ice_block_new(7, 7, 7, NULL, H, 263.15f);
			for (uint32_t i = 0; i < ice->count; i++) {
				double x = (ice->ijk[3 * i] - 3) * (double)H;
				ice->temperature[i] = (float)(100.0 + a * x * x);
			}
			uint32_t c = (uint32_t)ice->cell[(3 * 7 + 3) * 7 + 3];
			float t0 = ice->temperature[c];
			struct thaw_thermal_params p = closed(
				m ? THAW_CONDUCTION_THESIS : THAW_CONDUCTION_SPH, radii[r], 0.01f);
			CHECK(thaw_thermal_step_ref(ice, &p, 1, NULL, NULL) == THAW_OK);
			double q = heat_cap(ice) * (ice->temperature[c] - t0);
			double want = 2.0 * a * 2.22 * (double)H * H * H * 0.01;
			fprintf(stderr, "%s r_e = %.1f h: Q / (k V lap T dt) = %.5f\n",
				m ? "thesis" : "sph", radii[r], q / want);
			if (!m) {
				CHECK_NEAR(q, want, QUAD_REL * want);
			} else {
				CHECK_NEAR(q / want, m_doc[r], M_DOC_TOL);
				CHECK_NEAR(q / want, thesis_moment(radii[r]), QUAD_REL);
			}
			ice_block_free(ice);
		}
}

/* (b) Conduction alone conserves heat: a closed block with random
 * temperatures keeps sum C T (the pair terms cancel exactly), and a
 * uniform block stays uniform. */
static void test_conservation(void)
{
	const enum thaw_conduction models[] = {THAW_CONDUCTION_SPH, THAW_CONDUCTION_THESIS};
	for (int m = 0; m < 2; m++) {
		struct thaw_ice *ice = ice_block_new(6, 5, 4, NULL, H, 0.0f);
		unsigned seed = 7u;
		double before = 0.0, after = 0.0;
		for (uint32_t i = 0; i < ice->count; i++) {
			seed = seed * 1103515245u + 12345u;
			ice->temperature[i] = 240.0f + (float)(seed >> 16) / 65536.0f * 30.0f;
			before += ice->temperature[i];
		}
		struct thaw_thermal_params p = closed(models[m], 2.0f, 0.05f);
		struct thaw_thermal_totals tot = {0};
		CHECK(thaw_thermal_step_ref(ice, &p, 200, &tot, NULL) == THAW_OK);
		for (uint32_t i = 0; i < ice->count; i++)
			after += ice->temperature[i];
		/* Every step moves heat; the float sum of q and the carries
		 * round to ~1e-7 of the ~1 K moved per particle. */
		CHECK_NEAR(after, before, 1e-3);
		CHECK_NEAR(tot.heat_taken, 0.0, 1e-3 * heat_cap(ice));
		CHECK(tot.heat_in_air == 0.0);
		CHECK(tot.ran_mask == (THAW_THERMAL_RAN_CONDUCTION | THAW_THERMAL_RAN_PHASE));
		ice_block_free(ice);
	}
	struct thaw_ice *ice = ice_block_new(4, 4, 4, NULL, H, 250.0f);
	struct thaw_thermal_params p = closed(THAW_CONDUCTION_SPH, 3.0f, 0.05f);
	CHECK(thaw_thermal_step_ref(ice, &p, 50, NULL, NULL) == THAW_OK);
	for (uint32_t i = 0; i < ice->count; i++)
		CHECK(ice->temperature[i] == 250.0f);
	ice_block_free(ice);
}

/* (c) The limit: h^2 / (6 alpha) for face neighbours, rho c h / (6 h_air)
 * for the air alone, the two loads added when both run; substeps split dt
 * into ceil(dt / (fraction limit)) parts. */
static void test_limit(void)
{
	struct thaw_ice *ice = ice_block_new(3, 3, 3, NULL, H, 263.15f);
	double lim = 0.0, h = H;
	struct thaw_thermal_params p = closed(THAW_CONDUCTION_SPH, 0.0f, 1.0f);
	CHECK(thaw_thermal_dt_limit(ice, &p, &lim, NULL) == THAW_OK);
	CHECK_NEAR(lim, h * h / (6.0 * ALPHA_ICE), ROUND_REL * lim);
	p.air_h = 20.0f;
	p.conduction = THAW_CONDUCTION_NONE;
	CHECK(thaw_thermal_dt_limit(ice, &p, &lim, NULL) == THAW_OK);
	CHECK_NEAR(lim, 917.0 * 2090.0 * h / (6.0 * 20.0), ROUND_REL * lim);
	p.conduction = THAW_CONDUCTION_SPH;
	CHECK(thaw_thermal_dt_limit(ice, &p, &lim, NULL) == THAW_OK);
	double want = 1.0 / (6.0 * ALPHA_ICE / (h * h) + 6.0 * 20.0 / (917.0 * 2090.0 * h));
	CHECK_NEAR(lim, want, ROUND_REL * lim);
	p.air_h = 0.0f;
	p.conduction = THAW_CONDUCTION_NONE;
	CHECK(thaw_thermal_dt_limit(ice, &p, &lim, NULL) == THAW_OK);
	CHECK(isinf(lim));

	/* dt = 1 s against 0.144 s: 14 substeps at the default half */
	p = closed(THAW_CONDUCTION_SPH, 0.0f, 1.0f);
	struct thaw_thermal_totals tot = {0};
	CHECK(thaw_thermal_step_ref(ice, &p, 3, &tot, NULL) == THAW_OK);
	double l0 = h * h / (6.0 * ALPHA_ICE);
	CHECK(tot.steps == 3);
	CHECK(tot.substeps == 3 * (uint64_t)ceil(1.0 / (0.5 * l0)));
	CHECK_NEAR(tot.dt_limit, l0, ROUND_REL * l0);
	p.stability_fraction = 1.0f;
	p.substep = THAW_SUBSTEP_REFUSE;
	struct thaw_error err = {0};
	CHECK(thaw_thermal_step_ref(ice, &p, 1, NULL, &err) == THAW_ERR_RANGE);
	CHECK(err.code == THAW_ERR_RANGE);
	p.dt = (float)(0.99 * l0);
	CHECK(thaw_thermal_step_ref(ice, &p, 1, NULL, NULL) == THAW_OK);
	ice_block_free(ice);
}

/* (d) A panel straight above a 3 x 3 column of ice sends every photon into
 * the top layer, the same number to each column (a uniform grid), and
 * E = eps sigma T^4 H dt of them in all. */
static void test_rectangle(void)
{
	struct thaw_ice *ice = ice_block_new(3, 4, 3, NULL, H, 263.15f);
	struct thaw_scene_source src = {.shape = THAW_SOURCE_RECTANGLE,
					.center = {1.5f * H, 10.0f * H, 1.5f * H},
					.normal = {0.0f, -1.0f, 0.0f},
					.size = {3.0f * H, 3.0f * H},
					.temperature = 800.0f,
					.emissivity = 0.9f,
					.photons = 900};
	struct thaw_thermal_params p = closed(THAW_CONDUCTION_NONE, 0.0f, 0.01f);
	p.sources = &src;
	p.source_count = 1;
	struct thaw_thermal_totals tot = {0};
	float t0 = ice->temperature[0];
	CHECK(thaw_thermal_step_ref(ice, &p, 1, &tot, NULL) == THAW_OK);
	double e = 0.9 * THAW_STEFAN_BOLTZMANN * pow(800.0, 4.0) * 9.0 * (double)H * H * 0.01;
	CHECK(tot.photons_emitted == 900 && tot.photons_absorbed == 900);
	/* the panel's float edges round 3 h by up to 2^-24 each */
	CHECK_NEAR(tot.photon_emitted, e, 3e-7 * e);
	CHECK_NEAR(tot.heat_in_photons, e, 1e-6 * e);
	CHECK(tot.ran_mask & THAW_THERMAL_RAN_PHOTONS);
	CHECK(!(tot.ran_mask & (THAW_THERMAL_RAN_AIR | THAW_THERMAL_RAN_CONDUCTION)));
	for (int z = 0; z < 3; z++)
		for (int y = 0; y < 4; y++)
			for (int x = 0; x < 3; x++) {
				uint32_t i = (uint32_t)ice->cell[(z * 4 + y) * 3 + x];
				double got = heat_cap(ice) * (ice->temperature[i] - t0);
				CHECK_NEAR(got, y == 3 ? e / 9.0 : 0.0, 1e-5 * e / 9.0 + 1e-6);
			}
	/* Remove the top layer: the next one down catches everything. */
	for (uint32_t i = 0; i < ice->count; i++)
		if (ice->ijk[3 * i + 1] == 3)
			ice->alive[i] = 0;
	thaw_ice_update_neighbours(ice);
	struct thaw_thermal_totals t2 = {0};
	CHECK(thaw_thermal_step_ref(ice, &p, 1, &t2, NULL) == THAW_OK);
	CHECK(t2.photons_absorbed == 900);
	for (uint32_t i = 0; i < ice->count; i++)
		if (ice->ijk[3 * i + 1] == 2)
			CHECK(ice->temperature[i] > t0);
		else if (ice->ijk[3 * i + 1] < 2)
			CHECK(ice->temperature[i] == t0);
	ice_block_free(ice);

	/* A panel facing down has its width along +x and height along +z
	 * (thermal.md): 4 h x 2 h over a 4 x 1 x 2 slab misses nothing, and
	 * the same panel turned misses half. */
	ice = ice_block_new(4, 1, 2, NULL, H, 263.15f);
	struct thaw_scene_source panel = src;
	panel.center[0] = 2.0f * H;
	panel.center[2] = 1.0f * H;
	panel.size[0] = 4.0f * H;
	panel.size[1] = 2.0f * H;
	for (int turn = 0; turn < 2; turn++) {
		if (turn) {
			panel.size[0] = 2.0f * H;
			panel.size[1] = 4.0f * H;
		}
		p.sources = &panel;
		struct thaw_thermal_totals t3 = {0};
		CHECK(thaw_thermal_step_ref(ice, &p, 1, &t3, NULL) == THAW_OK);
		/* a 42 x 21 grid: 882 of the 900 photons asked for */
		CHECK(t3.photons_emitted == 882);
		CHECK(t3.photons_absorbed == (turn ? 441u : 882u));
	}
	ice_block_free(ice);
}

/* (e) A sphere source inside a closed shell of ice loses no photon; one
 * far from a small cube hits it in proportion to the solid angle; the same
 * seed repeats a run exactly and another one does not. */
static void test_sphere(void)
{
	unsigned char fill[9 * 9 * 9];
	for (int c = 0; c < 9 * 9 * 9; c++) {
		int x = c % 9, y = c / 9 % 9, z = c / 81;
		fill[c] = x == 0 || y == 0 || z == 0 || x == 8 || y == 8 || z == 8;
	}
	struct thaw_ice *ice = ice_block_new(9, 9, 9, fill, H, 263.15f);
	struct thaw_scene_source src = {.shape = THAW_SOURCE_SPHERE,
					.center = {4.5f * H, 4.5f * H, 4.5f * H},
					.radius = 0.5f * H,
					.temperature = 1000.0f,
					.emissivity = 1.0f,
					.photons = 5000};
	struct thaw_thermal_params p = closed(THAW_CONDUCTION_NONE, 0.0f, 0.01f);
	p.sources = &src;
	p.source_count = 1;
	struct thaw_thermal_totals tot = {0};
	CHECK(thaw_thermal_step_ref(ice, &p, 2, &tot, NULL) == THAW_OK);
	CHECK(tot.photons_absorbed == tot.photons_emitted && tot.photons_emitted > 9000);
	CHECK_NEAR(tot.heat_in_photons, tot.photon_emitted, 1e-6 * tot.photon_emitted);
	ice_block_free(ice);

	/* A 4 x 4 x 4 cube seen from 20 h along +x: its near face subtends
	 * Omega = 4 asin(a^2 / (a^2 + d^2)) with a = 2 h, d = 18 h. */
	float *runs[3] = {0};
	const unsigned seeds[3] = {1u, 1u, 2u};
	for (int r = 0; r < 3; r++) {
		ice = ice_block_new(4, 4, 4, NULL, H, 263.15f);
		src.center[0] = -18.0f * H;
		src.center[1] = src.center[2] = 2.0f * H;
		src.photons = 200000;
		p.seed = seeds[r];
		struct thaw_thermal_totals t = {0};
		CHECK(thaw_thermal_step_ref(ice, &p, 1, &t, NULL) == THAW_OK);
		double a = 2.0, d = 18.0, frac = 4.0 * asin(a * a / (a * a + d * d)) / (4.0 * PI);
		double got = (double)t.photons_absorbed / t.photons_emitted;
		/* Strata make the count nearly exact: a few photons' worth. */
		CHECK_NEAR(got, frac, 0.01 * frac);
		if (r == 0)
			fprintf(stderr, "sphere: %.5f of the photons hit, solid angle %.5f\n", got,
				frac);
		runs[r] = malloc(ice->count * sizeof(float));
		if (runs[r])
			memcpy(runs[r], ice->temperature, ice->count * sizeof(float));
		ice_block_free(ice);
	}
	if (runs[0] && runs[1] && runs[2]) {
		CHECK(!memcmp(runs[0], runs[1], 64 * sizeof(float)));
		CHECK(memcmp(runs[0], runs[2], 64 * sizeof(float)));
	}
	for (int r = 0; r < 3; r++)
		free(runs[r]);
}

/* (f) What the scene does not need does not run: a source without photons
 * or power, and no source at all, leave the photon bit out. */
static void test_ran(void)
{
	struct thaw_ice *ice = ice_block_new(2, 2, 2, NULL, H, 263.15f);
	struct thaw_scene_source src[2] = {
		{.shape = THAW_SOURCE_SPHERE,
		 .center = {0.1f, 0, 0},
		 .radius = 0.01f,
		 .temperature = 1000.0f,
		 .emissivity = 0.9f,
		 .photons = 0},
		{.shape = THAW_SOURCE_SPHERE,
		 .center = {0.1f, 0, 0},
		 .radius = 0.01f,
		 .temperature = 1000.0f,
		 .emissivity = 0.0f,
		 .photons = 100},
	};
	struct thaw_thermal_params p = {.dt = 0.01f,
					.air_temperature = 293.15f,
					.air_h = 10.0f,
					.sources = src,
					.source_count = 2};
	struct thaw_thermal_totals tot = {0};
	CHECK(thaw_thermal_step_ref(ice, &p, 3, &tot, NULL) == THAW_OK);
	CHECK(tot.ran_mask ==
	      (THAW_THERMAL_RAN_AIR | THAW_THERMAL_RAN_CONDUCTION | THAW_THERMAL_RAN_PHASE));
	CHECK(tot.photons_emitted == 0 && tot.photon_emitted == 0.0);
	p.source_count = 0;
	struct thaw_thermal_totals t0 = {0};
	CHECK(thaw_thermal_step_ref(ice, &p, 0, &t0, NULL) == THAW_OK);
	CHECK(t0.ran_mask == 0);
	ice_block_free(ice);
}

/* (g) Out-of-range parameters are refused and change nothing. */
static void test_bad_params(void)
{
	struct thaw_ice *ice = ice_block_new(2, 1, 1, NULL, H, 263.15f);
	const struct thaw_scene_source ok = {.shape = THAW_SOURCE_SPHERE,
					     .radius = 0.01f,
					     .temperature = 500.0f,
					     .emissivity = 0.5f,
					     .photons = 10};
	struct thaw_scene_source bad_src[] = {ok, ok, ok, ok, ok};
	bad_src[0].radius = 0.0f;
	bad_src[1].emissivity = 1.5f;
	bad_src[2].photons = -1;
	bad_src[3].shape = THAW_SOURCE_RECTANGLE; /* zero size and normal */
	bad_src[4].temperature = NAN;
	for (int i = 0; i < 5; i++) {
		struct thaw_thermal_params p = {.dt = 0.01f,
						.air_temperature = 293.15f,
						.sources = &bad_src[i],
						.source_count = 1};
		CHECK(thaw_thermal_step_ref(ice, &p, 1, NULL, NULL) == THAW_ERR_RANGE);
	}
	struct thaw_thermal_params base = {.dt = 0.01f, .air_temperature = 293.15f};
	struct thaw_thermal_params bad[10];
	for (int i = 0; i < 10; i++)
		bad[i] = base;
	bad[0].conduction_radius = 1.0f;
	bad[1].conduction_radius = 4.5f;
	bad[2].conduction = (enum thaw_conduction)7;
	bad[3].ice_conductivity = -1.0f;
	bad[4].water_heat_capacity = INFINITY;
	bad[5].stability_fraction = 1.5f;
	bad[6].substep = (enum thaw_substep)9;
	bad[7].photons = -3;
	bad[8].source_count = THAW_SCENE_MAX_SOURCES + 1;
	bad[9].source_count = 1; /* and no array */
	for (int i = 0; i < 10; i++) {
		struct thaw_error err = {0};
		CHECK(thaw_thermal_step_ref(ice, &bad[i], 1, NULL, &err) == THAW_ERR_RANGE);
		CHECK(err.code == THAW_ERR_RANGE);
	}
	CHECK(ice->temperature[0] == 263.15f && ice->temperature[1] == 263.15f);
	double lim;
	CHECK(thaw_thermal_dt_limit(NULL, &base, &lim, NULL) == THAW_ERR_USAGE);
	ice_block_free(ice);
}

int main(void)
{
	test_quadratic();
	test_conservation();
	test_limit();
	test_rectangle();
	test_sphere();
	test_ran();
	test_bad_params();
	return thaw_test_done();
}
