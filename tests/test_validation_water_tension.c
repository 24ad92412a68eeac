/*
 * test_validation_water_tension.c — Eq. 3.14's pair force, checked against
 * the pressure it must produce inside a drop.
 *
 * A ball of water (radius 6 dx, 1 mm particles) floats without gravity.
 * Eq. 3.14 pulls each particle towards its neighbours with an acceleration
 * k (1 - r/R)^2 r / (r^2 + eps^2).  Inside the drop these pulls cancel, but
 * the surface layer is pulled in, and the pressure of the interior holds
 * it: by the virial theorem the Tait pressure inside is the cohesive
 * pressure of the pair force,
 *
 *   Pi = (n / 6) sum_j r_j F(r_j),  F = m k (1 - r/R)^2 r / (r^2 + eps^2),
 *
 * n = 1 / dx^3 the number density, plus the Laplace pressure 2 sigma_m / r
 * of the pair force's own surface tension sigma_m (Kirkwood-Buff, pair
 * distribution 1: sigma_m = (pi / 8) n^2 int r^4 F dr = 0.123 sigma).
 * For k_water = sigma / (1.5 rho0 dx), R = 2.4 dx, eps = dx / 2 the sum
 * over the cubic lattice of the water's rest state gives Pi = 0.474
 * sigma / dx, and the integral for a liquid, (2 pi / 3) n^2 int r^3 F dr,
 * 0.513 sigma / dx: with 2 sigma_m / r, 38.9-41.9 Pa for this drop.
 * Measured inside the drop, time-averaged over the last two thirds of
 * 0.4 s: 36.6-39.6 Pa at c = 2 and 4 m/s and radius 5 or 6 dx.  The
 * Laplace term is not resolved: drops of 4-12 dx all hold 37 +- 2 Pa, so
 * the bound runs from the lattice's Pi alone to the liquid's Pi with
 * 2 sigma_m / r, with 5 % room either way: [34.1, 44.0] Pa.  Half or twice
 * the force, or none, fails.  This run's own pressure, measured 36.62 Pa,
 * is also held to 3 % of itself: Pi grows as the force, so 5 % more or
 * less force fails, while the run is deterministic (C only) and rounding
 * moves the time average far less (MEASURED below).
 *
 * With the argument `dfsph` the same drop under DFSPH, whose pressure is
 * its solves' (pi rho^2, the density solve's and the divergence solve's):
 * the same physical bound, and its own run, measured 36.34 Pa (0.00 Pa of
 * it the divergence solve's: the drop is at rest), held to the same 3 %
 * (MEASURED_DFSPH).
 *
 * Water's own 2 sigma / r (25 Pa here) is not what this checks: the pair
 * force's tension is 0.12 of it (docs/water.md, Eq. 3.14: what it does).
 */
#include <math.h>
#include <stdlib.h>

#include "testutil.h"
#include "thaw/water.h"

#include "../src/water/water_fixture.h"
#include "../src/water/water_priv.h"

#define DX		 1e-3 /* m */
#define BALL		 6    /* drop radius, particles */
#define SOUND		 2.0f /* m/s: Mach 0.05 for capillary speeds of ~0.1 m/s */
#define RUN		 0.4  /* s */
#define SIGMA		 0.0756
#define COHESION_LATTICE 0.4743 /* Pi dx / sigma: the lattice sum (above) */
#define COHESION_LIQUID	 0.5129 /* Pi dx / sigma: the integral (above) */
#define TENSION_KB	 0.1230 /* sigma_m / sigma (above) */
#define ROOM		 0.05
#define MEASURED	 36.62 /* Pa: the pressure inside, this run */
#define MEASURED_DFSPH	 36.34 /* Pa: the same, water.solver = dfsph */
#define MEASURED_REL	 0.03
#define PI		 3.14159265358979323846

/* The virial sum over one particle's neighbours on the cubic lattice, in
 * units of sigma / dx, for the default k_water, R and eps (above). */
static double lattice_virial(double support, double eps)
{
	double s = 0.0;
	int reach = (int)ceil(support);
	for (int z = -reach; z <= reach; z++)
		for (int y = -reach; y <= reach; y++)
			for (int x = -reach; x <= reach; x++) {
				double r = sqrt((double)(x * x + y * y + z * z));
				if (r == 0.0 || r >= support)
					continue;
				double q = 1.0 - r / support;
				s += r * r / (r * r + eps * eps) * q * q;
			}
	return s / (6.0 * 1.5);
}

/* int_0^support s^power / (s^2 + eps^2) (1 - s / support)^2 ds, midpoint
 * rule: with (2 pi / 3) / 1.5 and power 4 the liquid's Pi dx / sigma, with
 * (pi / 8) / 1.5 and power 5 sigma_m / sigma. */
static double pair_moment(double support, double eps, int power)
{
	const int steps = 100000;
	double sum = 0.0, h = support / steps;
	for (int i = 0; i < steps; i++) {
		double r = (i + 0.5) * h, q = 1.0 - r / support;
		sum += pow(r, power) / (r * r + eps * eps) * q * q * h;
	}
	return sum;
}

/* DFSPH's pressure of particle q: the density solve's
 * (thaw_water_pressure, pi dt^2 kept) and the divergence solve's (pi_v dt
 * kept, applied over the step before), both of which the surface leans on;
 * *div gets the second. */
static double dfsph_pressure(const struct thaw_water *w, uint32_t q, double *div)
{
	double rho = w->work->density[q], dt = w->dfsph_dt;
	*div = dt > 0.0 ? w->work->pi_v[q] / dt * rho * rho : 0.0;
	return thaw_water_pressure(w, q) + *div;
}

int main(int argc, char **argv)
{
	struct thaw_error err = {0};
	int side = 2 * BALL + 40;
	int dfsph = fixture_solver(argc, argv) == THAW_WATER_DFSPH;
	struct thaw_water_params p = {
		.solver = fixture_solver(argc, argv),
		.particle_volume = (float)(DX * DX * DX),
		.gravity = 1e-7f, /* 0 means the default 9.81 */
		.sound_speed = SOUND,
		/* the calls are never capped, but keep the density array the
		 * last substep's: coasting would reuse it */
		.flags = THAW_WATER_NO_COAST,
		.bounds_max = {(float)(side * DX), (float)(side * DX), (float)(side * DX)},
		.capacity = 8 * BALL * BALL * BALL,
	};
	struct thaw_water *w = NULL;
	CHECK_OK(thaw_water_create(NULL, &p, &w, &err));
	if (!w)
		return thaw_test_done();
	const struct thaw_water_k *k = &w->work->base;
	/* The formula above is for the defaults this test runs with. */
	CHECK(fabs(w->radius / DX - 2.4) < 1e-3);
	CHECK(fabs(k->k_water - SIGMA / (1.5 * k->rho0 * DX)) < 1e-3 * k->k_water);
	CHECK(fabs(lattice_virial(2.4, 0.5) - COHESION_LATTICE) < 1e-3);
	CHECK(fabs(2.0 * PI / 3.0 / 1.5 * pair_moment(2.4, 0.5, 4) - COHESION_LIQUID) < 1e-3);
	CHECK(fabs(PI / 8.0 / 1.5 * pair_moment(2.4, 0.5, 5) - TENSION_KB) < 1e-3);

	float *pos = calloc(3 * (size_t)p.capacity, sizeof(float));
	uint32_t n = 0;
	double centre = side * DX / 2;
	for (int z = -BALL; z < BALL; z++)
		for (int y = -BALL; y < BALL; y++)
			for (int x = -BALL; x < BALL; x++) {
				double c[3] = {x + 0.5, y + 0.5, z + 0.5};
				if (c[0] * c[0] + c[1] * c[1] + c[2] * c[2] > BALL * BALL)
					continue;
				for (int a = 0; a < 3; a++)
					pos[3 * n + a] = (float)(centre + c[a] * DX);
				n++;
			}
	CHECK_OK(thaw_water_add(w, n, pos, NULL, NULL, &err));
	free(pos);
	double r_drop = cbrt(3.0 * n * DX * DX * DX / (4.0 * PI));

	/* The Tait pressure of the particles more than R inside the surface. */
	double t = 0.0, sum = 0.0, sum_div = 0.0;
	int samples = 0;
	while (t < RUN) {
		struct thaw_water_stats st;
		CHECK_OK(thaw_water_step_ref(NULL, w, 0.002f, &st, &err));
		t += st.sph_time;
		if (t < RUN / 3)
			continue;
		double cm[3] = {0.0, 0.0, 0.0};
		for (uint32_t q = 0; q < w->count; q++)
			for (int a = 0; a < 3; a++)
				cm[a] += w->pos[3 * q + a] / w->count;
		double sp = 0.0, sd = 0.0, inner = r_drop - w->radius;
		int cnt = 0;
		for (uint32_t q = 0; q < w->count; q++) {
			double d2 = 0.0;
			for (int a = 0; a < 3; a++)
				d2 += (w->pos[3 * q + a] - cm[a]) * (w->pos[3 * q + a] - cm[a]);
			if (d2 > inner * inner)
				continue;
			double div = 0.0;
			sp += dfsph ? dfsph_pressure(w, q, &div)
				    : thaw_water_eos(k, w->work->density[q]);
			sd += div;
			cnt++;
		}
		if (cnt) {
			sum += sp / cnt;
			sum_div += sd / cnt;
			samples++;
		}
	}
	double p_in = samples ? sum / samples : 0.0, p_div = samples ? sum_div / samples : 0.0;
	double laplace = 2.0 * TENSION_KB * SIGMA / r_drop;
	double lo = (1.0 - ROOM) * COHESION_LATTICE * SIGMA / DX;
	double hi = (1.0 + ROOM) * (COHESION_LIQUID * SIGMA / DX + laplace);
	fprintf(stderr,
		"drop of %u particles, radius %.2f mm: pressure inside %.2f Pa, bound %.2f-%.2f Pa "
		"(cohesive pressure %.2f-%.2f Pa, the pair force's Laplace 0-%.2f Pa); "
		"water's 2 sigma / r would be %.2f Pa\n",
		n, 1e3 * r_drop, p_in, lo, hi, COHESION_LATTICE * SIGMA / DX,
		COHESION_LIQUID * SIGMA / DX, laplace, 2.0 * SIGMA / r_drop);
	if (dfsph)
		fprintf(stderr, "DFSPH: %.2f Pa of it from the divergence solve\n", p_div);
	CHECK(samples > 0);
	CHECK(p_in >= lo && p_in <= hi);
	double measured = dfsph ? MEASURED_DFSPH : MEASURED;
	CHECK_NEAR(p_in, measured, MEASURED_REL * measured);
	thaw_water_free(w);
	return thaw_test_done();
}
