/*
 * test_thermal.c — the air and phase part of the C twin (thesis 3.2.2, 3.3)
 * against closed forms, with conduction off so each particle stands alone:
 * lumped heating, melting time, energy balance, refreezing, interior
 * particles and the virtual water volume.  Conduction, photons and the
 * new parameters: test_thermal_heat.c.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"
#include "thaw/thermal.h"

#include "../src/thermal/ice_block.h"

#define H      0.01f   /* m: a 1 cm voxel */
#define H_AIR  20.0f   /* W/(m^2 K): still air */
#define T_AIR  293.15f /* K: 20 °C */
#define T_MELT 273.15f
#define DT     1.0f /* s: dt/tau = 0.0063 for a fully exposed 1 cm particle */

/* Float spacing of values in [256, 512): temperatures near 0 °C and
 * latent heats up to E_total = 306 J of a 1 cm particle. */
#define ULP_256 (1.0 / 32768.0)
/* A particle's float state is rounded once per step: half an ulp, plus
 * the few roundings in Q itself (relative ~1e-7 of a 0.4 K step); one
 * ulp per step covers both. */
#define FLOAT_T_PER_STEP ULP_256
/* One step conserves Q to one rounding of T (times C) and of E, plus
 * ~8 float roundings (2^-23 each) in computing Q. */
#define STEP_Q_REL 1e-6
/* Run totals are summed in double from per-step floats that are exact
 * to a rounding each, so they match the state change far below 1e-6. */
#define ENERGY_REL_TOL 1e-6
/* Water changes by V_d dE_ratio: two ratio roundings (2^-24 each) and
 * one store per step, each at most 2^-24 V_d. */
#define WATER_PER_STEP (3.0 / 16777216.0)

static const struct thaw_thermal_params warm = {.air_area = THAW_AIR_AREA_FACES,
						.dt = DT,
						.air_temperature = T_AIR,
						.air_h = H_AIR,
						.conduction = THAW_CONDUCTION_NONE};

static double heat_cap(const struct thaw_ice *ice)
{
	double h = ice->h;
	return (double)ice->heat_capacity * ice->density * h * h * h;
}

static double e_total(const struct thaw_ice *ice)
{
	double h = ice->h;
	return (double)ice->latent_heat * ice->density * h * h * h; /* Eq. 3.9 */
}

static int faces(const struct thaw_ice *ice, uint32_t i)
{
	int f = 0;
	for (int k = 0; k < 6; k++)
		f += ice->nbr[6 * i + k] < 0;
	return f;
}

/* Sum over particles of C T + E: what the air must have put in. */
static double enthalpy(const struct thaw_ice *ice)
{
	double s = 0.0, c = heat_cap(ice);
	for (uint32_t i = 0; i < ice->count; i++)
		s += c * ((double)ice->temperature[i] - T_MELT) + ice->latent[i];
	return s;
}

/*
 * One step of the C twin, checking every live particle against Eq. 3.3
 * computed here in double from its state before the step: C dT + dE must
 * equal Q to float rounding.  Returns the worst |error| / tolerance.
 */
static double step_checked(struct thaw_ice *ice, const struct thaw_thermal_params *p,
			   struct thaw_thermal_totals *tot)
{
	uint32_t n = ice->count;
	float *t0 = malloc(n * sizeof(*t0)), *e0 = malloc(n * sizeof(*e0));
	int *f = malloc(n * sizeof(*f));
	unsigned char *live = malloc(n);
	double worst = 0.0, c = heat_cap(ice), h = ice->h;
	if (!t0 || !e0 || !f || !live) {
		CHECK(!"out of memory");
		goto out;
	}
	for (uint32_t i = 0; i < n; i++) {
		t0[i] = ice->temperature[i];
		e0[i] = ice->latent[i];
		f[i] = faces(ice, i);
		live[i] = ice->alive[i];
	}
	CHECK(thaw_thermal_step_ref(ice, p, 1, tot, NULL) == THAW_OK);
	for (uint32_t i = 0; i < n; i++) {
		double q = live[i] ? (double)p->air_h * f[i] * h * h * p->dt *
					     ((double)p->air_temperature - t0[i])
				   : 0.0; /* Eq. 3.3 */
		double got = c * ((double)ice->temperature[i] - t0[i]) +
			     ((double)ice->latent[i] - e0[i]);
		double tol = c * ULP_256 + ULP_256 + STEP_Q_REL * fabs(q);
		if (fabs(got - q) / tol > worst)
			worst = fabs(got - q) / tol;
	}
out:
	free(t0);
	free(e0);
	free(f);
	free(live);
	return worst;
}

/* (a) An isolated particle warms as T_air + (T0 - T_air) exp(-t/tau) until
 * 0 °C.  Explicit Euler multiplies the gap by (1 - x), x = dt/tau, instead
 * of exp(-x); after n steps the gap's relative error is
 * 1 - exp(n ln(1 - x) + n x) <= n x^2 / (2 (1 - x)) = (t/tau) x / (2 (1 - x)). */
static void test_lumped_heating(void)
{
	const float t_start = 263.15f;
	struct thaw_ice *ice = ice_block_new(1, 1, 1, NULL, H, t_start);
	double area = 6.0 * (double)H * H, tau = heat_cap(ice) / (H_AIR * area);
	double x = DT / tau, gap0 = t_start - T_AIR, worst = 0.0, t = 0.0, tol = 0.0, err = 0.0;
	int n = 0;
	while (ice->latent[0] == 0.0f && ice->temperature[0] < T_MELT && n < 1000) {
		worst = fmax(worst, step_checked(ice, &warm, NULL));
		t = ++n * (double)DT;
		double gap = gap0 * exp(-t / tau);
		tol = fabs(gap) * (t / tau) * x / (2.0 * (1.0 - x)) + n * FLOAT_T_PER_STEP;
		if (ice->latent[0] == 0.0f && ice->temperature[0] < T_MELT) {
			CHECK_NEAR(ice->temperature[0], T_AIR + gap, tol);
			err = fmax(err, fabs(ice->temperature[0] - (T_AIR + gap)));
		}
	}
	CHECK(worst <= 1.0);
	fprintf(stderr, "lumped: 0 °C after %d steps; worst T error %.3g K, bound %.3g K\n", n, err,
		tol);
	/* Euler's gap shrinks faster than the exact one, so it reaches 0 °C
	 * no later than the step after the exact time, and no earlier than
	 * its temperature tolerance divided by the warming rate there. */
	double t_exact = tau * log(gap0 / (T_MELT - T_AIR));
	double rate = (T_AIR - T_MELT) / tau;
	CHECK(t >= t_exact - tol / rate - DT);
	CHECK(t <= t_exact + DT);
	ice_block_free(ice);
}

/* (b) A particle at 0 °C with a = (6 - n) h^2 exposed melts in
 * rho L V / (h_air a dT); it is removed in the step its latent heat reaches
 * E_total, and its neighbour's nbr entry becomes -1 in that same step. */
static void test_melt_time(void)
{
	/* A 3 x 3 slab at y = 0 with the particle under test on its centre:
	 * it has 5 faces in the air, the slab particles at most 4 and start
	 * colder, so it melts first. */
	unsigned char fill[3 * 2 * 3] = {0};
	for (int z = 0; z < 3; z++)
		for (int x = 0; x < 3; x++)
			fill[(z * 2 + 0) * 3 + x] = 1;
	fill[(1 * 2 + 1) * 3 + 1] = 1;
	struct thaw_ice *ice = ice_block_new(3, 2, 3, fill, H, 263.15f);
	int32_t top = ice->cell[(1 * 2 + 1) * 3 + 1], below = ice->cell[(1 * 2 + 0) * 3 + 1];
	ice->temperature[top] = T_MELT;
	CHECK(faces(ice, top) == 5);
	CHECK(ice->nbr[6 * below + 3] == top);

	double q = H_AIR * 5.0 * (double)H * H * (T_AIR - T_MELT) * DT; /* J per step */
	double t_melt = e_total(ice) / (q / DT);
	struct thaw_thermal_totals tot = {0};
	double worst = 0.0;
	int n = 0;
	while (ice->alive[top] && n < 5000) {
		worst = fmax(worst, step_checked(ice, &warm, &tot));
		n++;
	}
	CHECK(worst <= 1.0);
	/* Removal comes in the first step with E >= E_total: within one dt
	 * after t_melt, widened by the latent heat's float rounding (half an
	 * ulp per step) converted to time. */
	double slack = n * ULP_256 / 2.0 / (q / DT);
	CHECK(!ice->alive[top]);
	CHECK(n * (double)DT >= t_melt - slack);
	CHECK(n * (double)DT <= t_melt + DT + slack);
	CHECK(ice->nbr[6 * below + 3] == THAW_NBR_NONE);
	for (uint32_t i = 0; i < ice->count; i++) {
		CHECK(i == (uint32_t)top || ice->alive[i]);
		for (int k = 0; k < 6; k++)
			CHECK(ice->nbr[6 * i + k] != top);
	}
	CHECK(tot.removed == 1);
	CHECK(ice->alive_count == ice->count - 1);
	float vd = thaw_thermal_melt_volume(ice);
	CHECK_NEAR(tot.water_released, vd, n * WATER_PER_STEP * vd);
	ice_block_free(ice);
}

/* (c) Over a run with warming, melting and removal, the heat taken from the
 * air equals the change of sum(C T + E) of the particles, plus the heat the
 * float state could not hold when each one-step call ended. */
static void test_energy(void)
{
	struct thaw_ice *ice = ice_block_new(4, 3, 2, NULL, H, 0.0f);
	double et = e_total(ice);
	float vd = thaw_thermal_melt_volume(ice);
	for (uint32_t i = 0; i < ice->count; i++) {
		if (i % 3 == 0) {
			ice->temperature[i] = T_MELT;
			ice->latent[i] = (float)(et * (0.2 + 0.25 * (i % 4)));
			ice->water[i] = (float)(vd * (0.2 + 0.25 * (i % 4)));
		} else {
			ice->temperature[i] = 250.0f + 4.0f * (float)(i % 5);
		}
	}
	double before = enthalpy(ice), worst = 0.0;
	struct thaw_thermal_totals tot = {0};
	const int steps = 2500;
	for (int s = 0; s < steps; s++)
		worst = fmax(worst, step_checked(ice, &warm, &tot));
	CHECK(worst <= 1.0);
	double gained = enthalpy(ice) - before;
	fprintf(stderr,
		"energy: %u of %u removed, heat in %.9g J, state gained %.9g J "
		"+ residual %.3g J (rel %.2g), worst step error %.2g of its tolerance\n",
		tot.removed, ice->count, tot.heat_in_air, gained, tot.heat_residual,
		(tot.heat_in_air - gained - tot.heat_residual) / gained, worst);
	CHECK(tot.removed > 0 && tot.removed < ice->count);
	CHECK_NEAR(tot.heat_in_air, gained + tot.heat_residual, ENERGY_REL_TOL * fabs(gained));
	CHECK_NEAR(tot.heat_taken, gained, ENERGY_REL_TOL * fabs(gained));
	/* A one-step call drops at most half an ulp of T (or E) per particle. */
	CHECK(fabs(tot.heat_residual) <= steps * ice->count * heat_cap(ice) * ULP_256);
	CHECK(ice->alive_count == ice->count - tot.removed);
	CHECK_NEAR(tot.water_released, tot.removed * (double)vd,
		   tot.removed * steps * WATER_PER_STEP * vd);
	ice_block_free(ice);
}

/* (d) Cold air takes latent heat back at 0 °C before the particle cools. */
static void test_refreeze(void)
{
	struct thaw_ice *ice = ice_block_new(1, 1, 1, NULL, H, T_MELT);
	const struct thaw_thermal_params cold = {.air_area = THAW_AIR_AREA_FACES,
						 .dt = DT,
						 .air_temperature = 253.15f,
						 .air_h = H_AIR,
						 .conduction = THAW_CONDUCTION_NONE};
	double et = e_total(ice), vd = thaw_thermal_melt_volume(ice);
	ice->latent[0] = (float)(0.5 * et);
	ice->water[0] = (float)(0.5 * vd);
	double q = H_AIR * 6.0 * (double)H * H * (T_MELT - 253.15f) * DT;
	double t_frozen = 0.5 * et / (q / DT), worst = 0.0;
	int n = 0;
	while (ice->latent[0] > 0.0f && n < 5000) {
		worst = fmax(worst, step_checked(ice, &cold, NULL));
		n++;
		if (ice->latent[0] > 0.0f) {
			CHECK(ice->temperature[0] == T_MELT);
			CHECK_NEAR(ice->water[0], vd * ice->latent[0] / et,
				   n * WATER_PER_STEP * vd);
		}
	}
	double slack = n * ULP_256 / 2.0 / (q / DT);
	CHECK(n * (double)DT >= t_frozen - slack);
	CHECK(n * (double)DT <= t_frozen + DT + slack);
	CHECK(ice->temperature[0] < T_MELT);
	CHECK(fabs(ice->water[0]) <= n * WATER_PER_STEP * vd);
	for (int s = 0; s < 100; s++) {
		float before = ice->temperature[0];
		worst = fmax(worst, step_checked(ice, &cold, NULL));
		CHECK(ice->latent[0] == 0.0f);
		CHECK(ice->temperature[0] < before);
	}
	CHECK(worst <= 1.0);
	CHECK(ice->alive[0]);
	ice_block_free(ice);
}

/* (e) A particle with 6 neighbours touches no air and gets no heat; a
 * corner one gets exactly 3 faces' worth. */
static void test_interior(void)
{
	struct thaw_ice *ice = ice_block_new(3, 3, 3, NULL, H, 263.15f);
	int32_t centre = ice->cell[13], corner = ice->cell[0];
	CHECK(faces(ice, centre) == 0);
	double worst = step_checked(ice, &warm, NULL);
	double dt_corner = H_AIR * 3.0 * (double)H * H * (T_AIR - 263.15f) * DT / heat_cap(ice);
	CHECK_NEAR(ice->temperature[corner] - 263.15f, dt_corner, 2.0 * FLOAT_T_PER_STEP);
	for (int s = 0; s < 49; s++)
		worst = fmax(worst, step_checked(ice, &warm, NULL));
	CHECK(worst <= 1.0);
	CHECK(ice->temperature[centre] == 263.15f);
	CHECK(ice->latent[centre] == 0.0f);
	CHECK(ice->temperature[corner] > 263.15f + 10.0f * dt_corner);
	ice_block_free(ice);
}

/* (f) After a partial melt the virtual water is V_d E_ratio (Eq. 3.10), with
 * V_d the water-equivalent volume rho_ice h^3 / rho_water. */
static void test_water_volume(void)
{
	struct thaw_ice *ice = ice_block_new(1, 1, 1, NULL, H, T_MELT);
	double h = ice->h, vd_expect = ice->density * h * h * h / THAW_WATER_DENSITY;
	float vd = thaw_thermal_melt_volume(ice);
	CHECK_NEAR(vd, vd_expect, 1e-6 * vd_expect); /* one float rounding */
	const int steps = 600;			     /* about 47 % melted */
	CHECK(thaw_thermal_step_ref(ice, &warm, steps, NULL, NULL) == THAW_OK);
	double ratio = ice->latent[0] / e_total(ice);
	CHECK(ratio > 0.4 && ratio < 0.6);
	CHECK_NEAR(thaw_ice_energy_ratio(ice, 0), ratio, 1e-6); /* a rounding or two */
	CHECK_NEAR(ice->water[0], vd * ratio, steps * WATER_PER_STEP * vd);
	ice_block_free(ice);
}

/* Bad parameters are refused without touching the ice; dead particles and
 * zero steps change nothing. */
static void test_params(void)
{
	struct thaw_ice *ice = ice_block_new(2, 1, 1, NULL, H, 263.15f);
	const struct thaw_thermal_params bad[] = {
		{.dt = 0.0f, .air_temperature = T_AIR, .air_h = H_AIR},
		{.dt = -1.0f, .air_temperature = T_AIR, .air_h = H_AIR},
		/* > tau = 160 s, and refusing to substep */
		{.dt = 1000.0f,
		 .air_temperature = T_AIR,
		 .air_h = H_AIR,
		 .conduction = THAW_CONDUCTION_NONE,
		 .substep = THAW_SUBSTEP_REFUSE},
		{.dt = DT, .air_temperature = 0.0f, .air_h = H_AIR},
		{.dt = DT, .air_temperature = NAN, .air_h = H_AIR},
		{.dt = DT, .air_temperature = T_AIR, .air_h = -1.0f},
		{.dt = DT, .air_temperature = T_AIR, .air_h = INFINITY},
	};
	for (size_t i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
		struct thaw_error err = {0};
		CHECK(thaw_thermal_step_ref(ice, &bad[i], 1, NULL, &err) == THAW_ERR_RANGE);
		CHECK(err.code == THAW_ERR_RANGE);
	}
	CHECK(thaw_thermal_step_ref(ice, &warm, -1, NULL, NULL) == THAW_ERR_RANGE);
	CHECK(thaw_thermal_step_ref(ice, NULL, 1, NULL, NULL) == THAW_ERR_RANGE);
	CHECK(thaw_thermal_step_ref(NULL, &warm, 1, NULL, NULL) == THAW_ERR_USAGE);
	struct thaw_thermal_totals tot = {0};
	CHECK(thaw_thermal_step_ref(ice, &warm, 0, &tot, NULL) == THAW_OK);
	CHECK(ice->temperature[0] == 263.15f && tot.heat_in_air == 0.0);

	ice->alive[1] = 0; /* dead: never heated, never anyone's neighbour */
	CHECK(thaw_thermal_step_ref(ice, &warm, 10, &tot, NULL) == THAW_OK);
	CHECK(ice->temperature[1] == 263.15f);
	CHECK(ice->nbr[6 * 0 + 1] == THAW_NBR_NONE);
	CHECK(ice->temperature[0] > 263.15f);
	/* air_h = 0 is allowed: no convection, nothing changes */
	float t = ice->temperature[0];
	const struct thaw_thermal_params still = {.air_area = THAW_AIR_AREA_FACES,
						  .dt = DT,
						  .air_temperature = T_AIR,
						  .conduction = THAW_CONDUCTION_NONE};
	CHECK(thaw_thermal_step_ref(ice, &still, 10, NULL, NULL) == THAW_OK);
	CHECK(ice->temperature[0] == t);

	ice->density = 0.0f;
	CHECK(thaw_thermal_step_ref(ice, &warm, 1, NULL, NULL) == THAW_ERR_RANGE);
	CHECK(thaw_ice_energy_ratio(ice, 0) == 0.0f);
	thaw_thermal_cl_destroy(NULL);
	ice_block_free(ice);
}

int main(void)
{
	test_lumped_heating();
	test_melt_time();
	test_energy();
	test_refreeze();
	test_interior();
	test_water_volume();
	test_params();
	return thaw_test_done();
}
