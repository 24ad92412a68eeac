/*
 * test_reference_thermal.c — the thermal stage against values worked out
 * by hand here, not by the stage's own maths (issue 10: tests that fail
 * when the physics is wrong).  Every constant of the derivations is typed
 * in below in SI units (sigma too), so a wrong mean, a phase that never
 * reaches water's conductivity or a wrong source power changes a number
 * the stage cannot also change in the expectation.  C twin, public API.
 *
 *   (a) a two-phase composite rod in steady state: a 0 °C water reservoir,
 *       then ice, its far end held cold: the series-resistance solution,
 *       exact on the lattice (SPH); and the thesis model on the same rod;
 *   (b) one substep between an ice particle and a half-melted one, SPH
 *       and thesis model;
 *   (c) the power of a sphere and a rectangle source (Eq. 3.5), counted
 *       as the heat the ice that catches every photon takes up.
 */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>

#include "testutil.h"
#include "thaw/thermal.h"
#include "thaw/voxel.h"

/* Material, SI, typed in rather than taken from the headers. */
#define RHO_ICE	  917.0		 /* kg/m^3 */
#define C_ICE	  2090.0	 /* J/(kg K) */
#define L_ICE	  333550.0	 /* J/kg */
#define K_ICE	  2.22		 /* W/(m K): the stage's default for ice */
#define K_WATER	  0.56		 /* W/(m K): the stage's default for water */
#define RHO_WATER 999.84	 /* kg/m^3, at 0 °C */
#define C_WATER	  4186.0	 /* J/(kg K) */
#define SIGMA	  5.670374419e-8 /* W/(m^2 K^4), Stefan-Boltzmann, CODATA 2018 */
#define T_MELT	  273.15	 /* K */
#define PI	  3.14159265358979323846

#define H 1e-3 /* m: a 1 mm voxel */
/* Heat capacity and latent heat of one particle: C = rho c h^3 =
 * 1.916530e-3 J/K, E_total = rho L h^3 = 0.30586535 J (Eq. 3.9). */
#define HEAT_CAP (RHO_ICE * C_ICE * H * H * H)
#define E_TOTAL	 (RHO_ICE * L_ICE * H * H * H)

/* Float spacing of a temperature in [128, 256) K. */
#define ULP_T_LOW (1.0 / 65536.0)
/* Iterated in float, the rod stops short of its steady state: each call
 * of one step starts with no carry, so a particle whose step would move it
 * by less than half an ulp (7.6e-6 K below 256 K) stays put, and with the
 * slowest mode decaying by 2 % (thesis) to 5 % (SPH) a step the profile
 * stalls ~4e-4 K from the exact one (measured: 1.7e-4 K SPH, 4.0e-4 K
 * thesis).  1e-3 K is 6e-6 of the 173 K across the rod; the mutations this
 * file is there to catch move the rod's temperatures by 4 K and more. */
#define STEADY_T_TOL 1e-3
/* A heat read back from one substep's change of T (1.8 to 3.9 K at the
 * cold end: its ulp is below 1e-5 of it) or of E (half an ulp, 1.5e-8 J,
 * of 4e-4 to 7e-3 J: up to 4e-5), plus the stall above (4e-4 K of the
 * 27 to 35 K across a link: 1.5e-5): 1e-4 (measured: 4e-6 to 6e-6).  The
 * mutations this file is there to catch move the fluxes by 16 % and more. */
#define FLUX_REL 1e-4
/* One substep's heat read from the state: one rounding of T (or E) when
 * it was stored, against the ~1e-7 of the float arithmetic before. */
#define STEP_REL 1e-6
/* The photon total: E_p is E / N rounded to float once, and each
 * particle's hits times E_p once more. */
#define PHOTON_REL 1e-6

static struct thaw_ice *block(int nx, int ny, int nz, const uint8_t *fill, float t)
{
	struct thaw_ice *ice = NULL;
	CHECK(thaw_ice_from_cells((const int32_t[3]){nx, ny, nz}, NULL, (float)H, fill, t, &ice,
				  NULL) == THAW_OK);
	if (ice) {
		/* The derivations below use these; say so, not assume it. */
		CHECK(ice->density == (float)RHO_ICE && ice->heat_capacity == (float)C_ICE &&
		      ice->latent_heat == (float)L_ICE);
	}
	return ice;
}

/* Still air (air_h = 0: Eq. 3.3 is off), conductivities and water's heat
 * capacity at the stage's defaults, the values typed in above. */
static struct thaw_thermal_params still(enum thaw_conduction model, float dt)
{
	return (struct thaw_thermal_params){
		.dt = dt, .air_temperature = 263.15f, .air_h = 0.0f, .conduction = model};
}

/* The thesis model's "conductivity" of water: Eq. 3.1 gives dT/dt with
 * C_d = k / (rho c) of the particle's own phase, and the stage turns it into
 * heat with the ice particle's C: k' = rho_ice c_ice k_w / (rho_w c_w)
 * = 0.56 x 1916530 / 4185330.24 = 0.256433 W/(m K). */
static double thesis_k_water(void)
{
	return RHO_ICE * C_ICE * K_WATER / (RHO_WATER * C_WATER);
}

/*
 * (a) Composite rod.  Six particles in a row along x (a 6 x 1 x 1 lattice,
 * so only the two face neighbours along x exist), no air.  Particle 0 is a
 * melting particle with E_ratio r = 1 - 1e-5 (at E_ratio 1 it would be
 * removed): it sits at 0 °C and its k is k_0 = k_ice + r (k_w - k_ice) =
 * 0.5600166 W/(m K), water for all practical purposes.  Particle 5 is held
 * at T_c = 100 K, far below 0 °C so that the float stall (STEADY_T_TOL) is
 * small against the range.  After every call of one step (one substep:
 * dt is 0.87 and 0.79 of the SPH and thesis limits, 0.1439 s and 0.2543 s,
 * at stability_fraction 1) the test puts particle 0's latent heat and
 * particle 5's temperature back; both are read only by the gathers, which
 * all run before any apply, so every substep sees exactly these Dirichlet
 * values.
 *
 * Closed form.  Each particle is a cell of edge h centred on it, cross-
 * section A = h^2.  Between the centres of 0 and 5 lie h/2 of water (the
 * half of cell 0 towards 1) and 4.5 h of ice, in series:
 *   R_w = (h/2) / (k_0 A) = 892.8306 K/W,  R_i = 4.5 h / (k_ice A) = 2027.027 K/W,
 *   P = (T_melt - T_c) / (R_w + R_i) = 173.15 / 2919.858 = 5.930084e-2 W,
 *   T_if = T_melt - P R_w = 220.2044 K   (the water/ice interface, x = h/2),
 *   T_j = T_if - P (j - 1/2) h / (k_ice A)   for the ice particles j = 1..5.
 * The lattice's steady state is this network exactly: the SPH weight of a
 * face neighbour is h (thermal.md), so a link conducts h k_io, and
 * 2 k_0 k_ice / (k_0 + k_ice) h = 1 / ((h/2)/(k_0 A) + (h/2)/(k_ice A)) is
 * the two half cells in series — the harmonic mean is what makes it so.
 * An arithmetic mean would give the first link 1.39 h instead of 0.894 h
 * (16 % more flux), and a k_0 stuck at k_ice 2.22 h (30 % more).
 *
 * Thesis model on the same rod: each particle uses its own phase's k, so
 * the ice sees only ice and its profile is the straight line from 0 °C to
 * T_c, P_i = w k_ice (T_melt - T_c) / 5 with w = h 45 / (64 pi) (Eq. 3.2 at
 * r_e = 2 h, s = 1), while the reservoir loses w k_0' (T_melt - T_1) with
 * k_0' = k_ice + r (k_w' - k_ice) = 0.256453 (thesis_k_water()): 0.1155 of
 * P_i.  The difference is the heat the thesis model creates at a phase
 * boundary (validation.md section 5).
 */
#define ROD_N	  6
#define ROD_COLD  100.0 /* K */
#define ROD_R	  (1.0 - 1e-5)
#define ROD_STEPS 4000 /* the slowest mode decays by e^-0.02 a step (thesis) */

static void rod_hold(struct thaw_ice *ice)
{
	ice->temperature[0] = (float)T_MELT;
	ice->latent[0] = (float)(ROD_R * E_TOTAL);
	ice->temperature[ROD_N - 1] = (float)ROD_COLD;
}

/* Run the rod to its steady state; then one more step, whose heat flows
 * (W) into the cold end and out of the reservoir come back in *p_cold and
 * *p_res, and the steady temperatures in t[]. */
static void rod_run(enum thaw_conduction model, double *t, double *p_cold, double *p_res)
{
	struct thaw_ice *ice = block(ROD_N, 1, 1, NULL, (float)ROD_COLD);
	if (!ice)
		return;
	float dt = model == THAW_CONDUCTION_SPH ? 0.125f : 0.2f;
	struct thaw_thermal_params p = still(model, dt);
	p.stability_fraction = 1.0f;
	rod_hold(ice);
	for (int s = 0; s < ROD_STEPS; s++) {
		struct thaw_thermal_totals tot = {0};
		CHECK(thaw_thermal_step_ref(ice, &p, 1, &tot, NULL) == THAW_OK);
		if (s == 0)
			CHECK(tot.substeps == 1);
		rod_hold(ice);
	}
	for (int j = 0; j < ROD_N; j++)
		t[j] = ice->temperature[j];
	CHECK(thaw_thermal_step_ref(ice, &p, 1, NULL, NULL) == THAW_OK);
	CHECK(ice->alive[0] && ice->temperature[0] == (float)T_MELT);
	*p_cold = HEAT_CAP * ((double)ice->temperature[ROD_N - 1] - ROD_COLD) / dt;
	*p_res = ((double)(float)(ROD_R * E_TOTAL) - ice->latent[0]) / dt;
	/* steady: the next step changes the inside by rounding only */
	for (int j = 1; j < ROD_N - 1; j++)
		CHECK_NEAR(ice->temperature[j], t[j], STEADY_T_TOL);
	thaw_ice_free(ice);
}

static void test_rod(void)
{
	const double a = H * H;
	double k0 = K_ICE + ROD_R * (K_WATER - K_ICE);
	double r_w = 0.5 * H / (k0 * a), r_i = (ROD_N - 1.5) * H / (K_ICE * a);
	double pw = (T_MELT - ROD_COLD) / (r_w + r_i);
	double t_if = T_MELT - pw * r_w;
	double t[ROD_N], p_cold = 0.0, p_res = 0.0;

	rod_run(THAW_CONDUCTION_SPH, t, &p_cold, &p_res);
	fprintf(stderr,
		"rod, SPH: P = %.6e W into the cold end, %.6e W out of the water "
		"(closed form %.6e), interface %.4f K\n",
		p_cold, p_res, pw, t_if);
	for (int j = 1; j < ROD_N; j++) {
		double want = t_if - pw * (j - 0.5) * H / (K_ICE * a);
		fprintf(stderr, "  T_%d = %.5f K (closed form %.5f)\n", j, t[j], want);
		CHECK_NEAR(t[j], want, STEADY_T_TOL);
	}
	CHECK_NEAR(p_cold, pw, FLUX_REL * pw);
	CHECK_NEAR(p_res, pw, FLUX_REL * pw); /* SPH conserves heat pair by pair */

	/* Thesis model: straight line through the ice, and a reservoir that
	 * gives only k_0' / k_ice of what the ice takes. */
	double w = H * 45.0 / (64.0 * PI);
	double k0t = K_ICE + ROD_R * (thesis_k_water() - K_ICE);
	double p_ice = w * K_ICE * (T_MELT - ROD_COLD) / (ROD_N - 1);
	rod_run(THAW_CONDUCTION_THESIS, t, &p_cold, &p_res);
	for (int j = 1; j < ROD_N; j++) {
		double want = T_MELT - (T_MELT - ROD_COLD) * j / (ROD_N - 1);
		fprintf(stderr, "  T_%d = %.5f K (closed form %.5f)\n", j, t[j], want);
		CHECK_NEAR(t[j], want, STEADY_T_TOL);
	}
	double p_res_want = w * k0t * (T_MELT - t[1]);
	fprintf(stderr,
		"rod, thesis: P ice = %.6e W (closed form %.6e), reservoir %.6e W "
		"(closed form %.6e)\n",
		p_cold, p_ice, p_res, p_res_want);
	CHECK_NEAR(p_cold, p_ice, FLUX_REL * p_ice);
	CHECK_NEAR(p_res, p_res_want, FLUX_REL * p_res_want);
}

/*
 * (b) One substep between two face neighbours: particle 0 ice at
 * T_a = -50 °C, E = 0; particle 1 half melted, T = 0 °C, E = E_total / 2.
 * No air, dt = 0.05 s (one substep).
 *   SPH: k_1 = (k_ice + k_w) / 2 = 1.39, k_01 = 2 k_ice k_1 / (k_ice + k_1)
 *        = 1.7095845 W/(m K); Q = dt h k_01 (T_melt - T_a) = 4.2739612e-3 J
 *        into 0 (its T rises by Q / C = 2.23005 K), out of 1's latent heat.
 *   Thesis (r_e = 2 h: w = 45 h / (64 pi) = 2.2381e-4 m): particle 0 takes
 *        Q_0 = dt w k_ice 50 K = 1.2421546e-3 J, particle 1 gives
 *        Q_1 = dt w k_1' 50 K with k_1' = (k_ice + k_w') / 2 = 1.2382165,
 *        6.9281816e-4 J: each side uses its own phase.
 */
#define PAIR_T_ICE 223.15 /* K */
#define PAIR_DT	   0.05f

static void pair_run(enum thaw_conduction model, double *q_ice, double *q_melt)
{
	struct thaw_ice *ice = block(2, 1, 1, NULL, (float)PAIR_T_ICE);
	if (!ice)
		return;
	float e1 = (float)(0.5 * E_TOTAL);
	ice->temperature[1] = (float)T_MELT;
	ice->latent[1] = e1;
	struct thaw_thermal_params p = still(model, PAIR_DT);
	struct thaw_thermal_totals tot = {0};
	CHECK(thaw_thermal_step_ref(ice, &p, 1, &tot, NULL) == THAW_OK);
	CHECK(tot.substeps == 1);
	CHECK(ice->latent[0] == 0.0f && ice->temperature[1] == (float)T_MELT);
	*q_ice = HEAT_CAP * ((double)ice->temperature[0] - (double)(float)PAIR_T_ICE);
	*q_melt = (double)e1 - ice->latent[1];
	thaw_ice_free(ice);
}

static void test_pair(void)
{
	const double dt = PAIR_DT, dtemp = T_MELT - (double)(float)PAIR_T_ICE;
	/* one ulp of T (and of E near 0.15 J) on top of the float arithmetic */
	const double tol_t = HEAT_CAP * ULP_T_LOW, tol_e = 1.0 / 67108864.0;
	double q_ice = 0.0, q_melt = 0.0;

	double k1 = K_ICE + 0.5 * (K_WATER - K_ICE);
	double k01 = 2.0 * K_ICE * k1 / (K_ICE + k1);
	double q = dt * H * k01 * dtemp;
	pair_run(THAW_CONDUCTION_SPH, &q_ice, &q_melt);
	fprintf(stderr, "pair, SPH: ice takes %.7e J, melting gives %.7e J (closed form %.7e)\n",
		q_ice, q_melt, q);
	CHECK_NEAR(q_ice, q, tol_t + STEP_REL * q);
	CHECK_NEAR(q_melt, q, tol_e + STEP_REL * q);

	double w = H * 45.0 / (64.0 * PI);
	double q0 = dt * w * K_ICE * dtemp;
	double q1 = dt * w * (K_ICE + 0.5 * (thesis_k_water() - K_ICE)) * dtemp;
	pair_run(THAW_CONDUCTION_THESIS, &q_ice, &q_melt);
	fprintf(stderr,
		"pair, thesis: ice takes %.7e J (closed form %.7e), melting gives "
		"%.7e J (closed form %.7e)\n",
		q_ice, q0, q_melt, q1);
	CHECK_NEAR(q_ice, q0, tol_t + STEP_REL * q0);
	CHECK_NEAR(q_melt, q1, tol_e + STEP_REL * q1);
}

/* Sum over the particles of C (T - T0) + E: the heat the state holds. */
static double heat_held(const struct thaw_ice *ice, float t0)
{
	double s = 0.0;
	for (uint32_t i = 0; i < ice->count; i++)
		s += HEAT_CAP * ((double)ice->temperature[i] - t0) + ice->latent[i];
	return s;
}

/* One float rounding of T (one ulp at most) per particle, as heat. */
static double held_tol(const struct thaw_ice *ice)
{
	return ice->count * HEAT_CAP * ULP_T_LOW;
}

/*
 * (c) Eq. 3.5, E = eps sigma T_s^4 H dt.  H is the surface area of the
 * source (thesis 3.2.3): 4 pi r^2 for a sphere; for the rectangle the one
 * face w x h it emits from ("perpendicular to the surface", one way along
 * its normal), so a panel lights only the side its normal faces.
 *
 * Sphere: r = 0.4 mm at the centre of a closed 9^3 shell of 1 mm ice at
 * -20 °C (386 particles), T_s = 1200 K, eps = 0.85, dt = 0.5 s, no air, no
 * conduction: every photon is absorbed, and
 *   E = 0.85 x 5.670374419e-8 x 1200^4 x 4 pi (4e-4)^2 x 0.5 = 0.1004744 J.
 * Rectangle: 5 h wide (along z), 3 h high (along y), facing +x from the
 * middle of an 8 x 6 x 8 lattice whose layers x = 0, 1 and x = 6, 7 are ice:
 * T_s = 900 K, eps = 0.7, dt = 1 s, so
 *   E = 0.7 x 5.670374419e-8 x 900^4 x 15e-6 x 1 = 0.3906349 J,
 * all of it in the layer x = 6, none behind the panel.
 */
static void test_sphere_power(void)
{
	uint8_t fill[9 * 9 * 9];
	for (int c = 0; c < 9 * 9 * 9; c++) {
		int x = c % 9, y = c / 9 % 9, z = c / 81;
		fill[c] = x == 0 || y == 0 || z == 0 || x == 8 || y == 8 || z == 8;
	}
	const float t0 = 253.15f;
	struct thaw_ice *ice = block(9, 9, 9, fill, t0);
	if (!ice)
		return;
	const double r = 0.4e-3, ts = 1200.0, eps = 0.85, dt = 0.5;
	struct thaw_scene_source src = {
		.shape = THAW_SOURCE_SPHERE,
		.center = {(float)(4.5 * H), (float)(4.5 * H), (float)(4.5 * H)},
		.radius = (float)r,
		.temperature = (float)ts,
		.emissivity = (float)eps,
		.photons = 20000};
	struct thaw_thermal_params p = still(THAW_CONDUCTION_NONE, (float)dt);
	p.sources = &src;
	p.source_count = 1;
	struct thaw_thermal_totals tot = {0};
	CHECK(thaw_thermal_step_ref(ice, &p, 1, &tot, NULL) == THAW_OK);
	/* the float radius is within 2^-24 of 0.4 mm, and r^2 within 2^-23 */
	double e = eps * SIGMA * ts * ts * ts * ts * 4.0 * PI * r * r * dt;
	double held = heat_held(ice, t0);
	fprintf(stderr, "sphere: ice took %.6e J, closed form %.6e J (%u of %u photons)\n", held, e,
		(unsigned)tot.photons_absorbed, (unsigned)tot.photons_emitted);
	CHECK(tot.photons_emitted > 19000 && tot.photons_absorbed == tot.photons_emitted);
	CHECK_NEAR(tot.photon_emitted, e, PHOTON_REL * e);
	CHECK_NEAR(tot.heat_in_photons, e, PHOTON_REL * e);
	CHECK_NEAR(held, e, held_tol(ice) + PHOTON_REL * e);
	for (uint32_t i = 0; i < ice->count; i++)
		CHECK(ice->alive[i] && ice->latent[i] == 0.0f);
	thaw_ice_free(ice);
}

static void test_rectangle_power(void)
{
	uint8_t fill[8 * 6 * 8];
	for (int c = 0; c < 8 * 6 * 8; c++) {
		int x = c % 8;
		fill[c] = x <= 1 || x >= 6;
	}
	const float t0 = 233.15f;
	struct thaw_ice *ice = block(8, 6, 8, fill, t0);
	if (!ice)
		return;
	const double w = 5.0 * H, hgt = 3.0 * H, ts = 900.0, eps = 0.7, dt = 1.0;
	struct thaw_scene_source src = {
		.shape = THAW_SOURCE_RECTANGLE,
		.center = {(float)(4.0 * H), (float)(3.0 * H), (float)(4.0 * H)},
		.normal = {1.0f, 0.0f, 0.0f},
		.size = {(float)w, (float)hgt},
		.temperature = (float)ts,
		.emissivity = (float)eps,
		.photons = 6000};
	struct thaw_thermal_params p = still(THAW_CONDUCTION_NONE, (float)dt);
	p.sources = &src;
	p.source_count = 1;
	struct thaw_thermal_totals tot = {0};
	CHECK(thaw_thermal_step_ref(ice, &p, 1, &tot, NULL) == THAW_OK);
	double e = eps * SIGMA * ts * ts * ts * ts * w * hgt * dt;
	double held = heat_held(ice, t0), behind = 0.0;
	for (uint32_t i = 0; i < ice->count; i++)
		if (ice->ijk[3 * i] <= 1)
			behind += HEAT_CAP * ((double)ice->temperature[i] - t0);
	fprintf(stderr,
		"rectangle: ice took %.6e J, closed form %.6e J, behind it %.3g J "
		"(%u of %u photons)\n",
		held, e, behind, (unsigned)tot.photons_absorbed, (unsigned)tot.photons_emitted);
	CHECK(tot.photons_emitted > 5900 && tot.photons_absorbed == tot.photons_emitted);
	/* the float size rounds w and h by 2^-24 each */
	CHECK_NEAR(tot.photon_emitted, e, PHOTON_REL * e);
	CHECK_NEAR(tot.heat_in_photons, e, PHOTON_REL * e);
	CHECK_NEAR(held, e, held_tol(ice) + PHOTON_REL * e);
	CHECK(behind == 0.0);
	for (uint32_t i = 0; i < ice->count; i++)
		CHECK(ice->alive[i] && ice->latent[i] == 0.0f);
	thaw_ice_free(ice);
}

int main(void)
{
	test_rod();
	test_pair();
	test_sphere_power();
	test_rectangle_power();
	return thaw_test_done();
}
