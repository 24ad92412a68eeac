/*
 * test_thermal_cl.c — the CL path of the thermal stage against its C twin on
 * a 16^3 box with holes over 100 steps, split the same way into 4 calls on
 * both: warm and cold air with each conduction stencil, and heat sources.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cltest.h"
#include "testutil.h"
#include "thaw/thermal.h"

#include "../src/thermal/ice_block.h"

#define N      16
#define H      0.01f /* m */
#define STEPS  100
#define CALLS  4 /* both paths run the 100 steps as 4 calls of 25 */
#define T_MELT 273.15f

/*
 * Both paths run the same + - * and correctly rounded / and sqrt
 * (cl/shared/, every reciprocal of a constant made on the host) with
 * contraction off, so on a device with correctly rounded divide and sqrt
 * they agree bit for bit and the test demands it.  On another device a
 * division may differ by an ulp; conduction then spreads it, and a photon
 * on a cell boundary may land one cell over, so the test allows what that
 * does over 100 steps: 1 mK, 1 mJ, a removal per thousand and a photon
 * per thousand.
 */
#define TOL_T_LOOSE	1e-3
#define TOL_E_LOOSE	1e-3
#define TOL_W_LOOSE	1e-12
#define REL_COUNT_LOOSE 1e-3
/* The totals differ in summation only: the C twin adds per-particle floats
 * in double each substep; CL adds per-call floats (two roundings) in a
 * float tree of 64 (six more), then in double: at most 8 * 2^-24 of the
 * sum of the magnitudes. */
#define TOTAL_REL (8.0 / 16777216.0)

static unsigned lcg(unsigned *s)
{
	*s = *s * 1664525u + 1013904223u;
	return *s >> 8;
}

static double uniform(unsigned *s)
{
	return (lcg(s) & 0xffffff) / 16777216.0;
}

/* 1: make_box builds a ball of radius 6.5 cells instead, its inside
 * unmelted, so the surface area's height-function curvature
 * (cl/shared/thermal.h) holds on part of its surface. */
static int ball;

/* A 16^3 box with a fifth of its cells empty (or the ball), half its particles at 0 °C
 * with 95-100 % of their latent heat (so many melt within the run), the
 * rest between -30 °C and 0 °C. */
static struct thaw_ice *make_box(unsigned seed)
{
	unsigned char fill[N * N * N];
	for (int c = 0; c < N * N * N; c++) {
		double x = c % N - 7.5, y = c / N % N - 7.5, z = c / (N * N) - 7.5;
		fill[c] = ball ? x * x + y * y + z * z < 6.5 * 6.5 : uniform(&seed) >= 0.2;
	}
	struct thaw_ice *ice = ice_block_new(N, N, N, fill, H, 0.0f);
	if (!ice)
		return NULL;
	double h = ice->h, m = ice->density * h * h * h, et = ice->latent_heat * m;
	double vd = m / THAW_WATER_DENSITY;
	for (uint32_t i = 0; i < ice->count; i++) {
		/* the ball's inside stays ice, so its columns hold heights */
		int inner = ball && ice->nbr[6 * i] >= 0 && ice->nbr[6 * i + 1] >= 0 &&
			    ice->nbr[6 * i + 2] >= 0 && ice->nbr[6 * i + 3] >= 0 &&
			    ice->nbr[6 * i + 4] >= 0 && ice->nbr[6 * i + 5] >= 0;
		if (!inner && (ball || uniform(&seed) < 0.5)) {
			/* the ball's surface: a few nearly melted, the rest up to 10 %, so
			 * neighbouring heights differ by less than a cell */
			double u = uniform(&seed), r = 0.95 + 0.05 * uniform(&seed);
			if (ball)
				r = u < 0.125 ? 0.97 + 0.03 * uniform(&seed) : 0.1 * uniform(&seed);
			ice->temperature[i] = T_MELT;
			ice->latent[i] = (float)(r * et);
			ice->water[i] = (float)(r * vd);
		} else {
			ice->temperature[i] = (float)(243.15 + 30.0 * uniform(&seed));
		}
	}
	return ice;
}

/* The same particles as a, in fresh arrays. */
static struct thaw_ice *copy_ice(const struct thaw_ice *a)
{
	unsigned char fill[N * N * N];
	for (int c = 0; c < N * N * N; c++)
		fill[c] = a->cell[c] >= 0;
	struct thaw_ice *b = ice_block_new(N, N, N, fill, a->h, 0.0f);
	if (!b)
		return NULL;
	memcpy(b->temperature, a->temperature, a->count * sizeof(float));
	memcpy(b->latent, a->latent, a->count * sizeof(float));
	memcpy(b->water, a->water, a->count * sizeof(float));
	return b;
}

static double enthalpy(const struct thaw_ice *ice)
{
	double h = ice->h, c = (double)ice->heat_capacity * ice->density * h * h * h, s = 0.0;
	for (uint32_t i = 0; i < ice->count; i++)
		s += c * ((double)ice->temperature[i] - T_MELT) + ice->latent[i];
	return s;
}

static int exact_device(struct thaw_cl *cl)
{
	cl_device_fp_config fp = 0;
	clGetDeviceInfo(thaw_cl_device(cl), CL_DEVICE_SINGLE_FP_CONFIG, sizeof(fp), &fp, NULL);
	return (fp & CL_FP_CORRECTLY_ROUNDED_DIVIDE_SQRT) != 0;
}

static void compare(struct thaw_cl *cl, const struct thaw_thermal_params *p, unsigned seed,
		    const char *name)
{
	struct thaw_ice *ref = make_box(seed), *dev = ref ? copy_ice(ref) : NULL;
	struct thaw_ice *orig = make_box(seed);
	struct thaw_thermal_cl *tc = NULL;
	struct thaw_thermal_totals tr = {0}, td = {0};
	struct thaw_error err = {0};
	int exact = exact_device(cl);
	if (!ref || !dev || !orig) {
		CHECK(!"out of memory");
		goto out;
	}
	double before = enthalpy(ref);
	struct thaw_thermal_params q = *p;
	for (int c = 0; c < CALLS; c++) {
		q.first_step = (unsigned)(c * (STEPS / CALLS));
		CHECK(thaw_thermal_step_ref(ref, &q, STEPS / CALLS, &tr, NULL) == THAW_OK);
	}
	if (thaw_thermal_cl_create(cl, dev, &tc, &err) != THAW_OK) {
		thaw_error_print(&err, stderr);
		CHECK(!"thaw_thermal_cl_create");
		goto out;
	}
	const struct thaw_ice_buffers *b = thaw_thermal_cl_buffers(tc);
	CHECK(b && b->ijk && b->nbr && b->cell && b->temperature && b->latent && b->water &&
	      b->alive);
	for (int c = 0; c < CALLS; c++) {
		q.first_step = (unsigned)(c * (STEPS / CALLS));
		CHECK(thaw_thermal_cl_step(tc, &q, STEPS / CALLS, &td, NULL) == THAW_OK);
	}
	CHECK(thaw_thermal_cl_read(tc, dev, NULL) == THAW_OK);

	double dt_max = 0, de_max = 0, dw_max = 0, heat_mag = 0, h = ref->h;
	double c = (double)ref->heat_capacity * ref->density * h * h * h;
	int alive_diff = 0, nbr_diff = 0;
	for (uint32_t i = 0; i < ref->count; i++) {
		dt_max = fmax(dt_max, fabs((double)ref->temperature[i] - dev->temperature[i]));
		de_max = fmax(de_max, fabs((double)ref->latent[i] - dev->latent[i]));
		dw_max = fmax(dw_max, fabs((double)ref->water[i] - dev->water[i]));
		alive_diff += ref->alive[i] != dev->alive[i];
		for (int k = 0; k < 6; k++)
			nbr_diff += ref->nbr[6 * i + k] != dev->nbr[6 * i + k];
		heat_mag += fabs(c * ((double)ref->temperature[i] - orig->temperature[i]) +
				 ((double)ref->latent[i] - orig->latent[i]));
	}
	fprintf(stderr,
		"%s: %u particles, %u removed, %llu of %llu photons absorbed, %llu "
		"substeps; max |dT| %.3g K, |dE| %.3g J, |dW| %.3g m^3; air C %.9g J, CL %.9g J; "
		"photons C %.9g J, CL %.9g J\n",
		name, ref->count, tr.removed, (unsigned long long)tr.photons_absorbed,
		(unsigned long long)tr.photons_emitted, (unsigned long long)tr.substeps, dt_max,
		de_max, dw_max, tr.heat_in_air, td.heat_in_air, tr.heat_in_photons,
		td.heat_in_photons);
	if (exact) {
		CHECK(dt_max == 0.0 && de_max == 0.0 && dw_max == 0.0);
		CHECK(alive_diff == 0 && nbr_diff == 0);
		CHECK(td.removed == tr.removed);
		CHECK(td.photons_absorbed == tr.photons_absorbed);
	} else {
		CHECK(dt_max <= TOL_T_LOOSE && de_max <= TOL_E_LOOSE && dw_max <= TOL_W_LOOSE);
		CHECK(alive_diff <= REL_COUNT_LOOSE * ref->count + 1);
		CHECK(fabs((double)td.photons_absorbed - tr.photons_absorbed) <=
		      REL_COUNT_LOOSE * tr.photons_absorbed + 1);
	}
	CHECK(tr.removed > 0 || p->air_temperature < T_MELT);
	CHECK(dev->alive_count == ref->alive_count);
	CHECK(ref->alive_count == ref->count - tr.removed);
	CHECK(td.steps == tr.steps && td.substeps == tr.substeps && td.ran_mask == tr.ran_mask);
	CHECK(td.photons_emitted == tr.photons_emitted);
	CHECK(td.photon_emitted == tr.photon_emitted);
	if (exact)
		CHECK_NEAR(td.heat_in_photons, tr.heat_in_photons, 0.0);
	CHECK_NEAR(td.heat_in_air, tr.heat_in_air, TOTAL_REL * heat_mag);
	CHECK_NEAR(td.heat_taken, tr.heat_taken, TOTAL_REL * heat_mag);
	CHECK_NEAR(td.water_released, tr.water_released, TOTAL_REL * tr.water_released + 1e-15);
	/* Both tallies balance their own state (see test_thermal.c (c)). */
	CHECK_NEAR(tr.heat_taken, enthalpy(ref) - before, 1e-6 * heat_mag);
	CHECK_NEAR(td.heat_taken, enthalpy(dev) - before, 1e-6 * heat_mag);

	/* Reading into an ice of another size is refused. */
	struct thaw_ice *small = ice_block_new(1, 1, 1, NULL, H, T_MELT);
	if (small)
		CHECK(thaw_thermal_cl_read(tc, small, NULL) == THAW_ERR_RANGE);
	ice_block_free(small);
	CHECK(thaw_thermal_cl_step(tc, p, -1, NULL, NULL) == THAW_ERR_RANGE);
out:
	thaw_thermal_cl_destroy(tc);
	ice_block_free(ref);
	ice_block_free(dev);
	ice_block_free(orig);
}

int main(void)
{
	struct thaw_cl *cl = thaw_test_cl();
	if (!cl)
		return thaw_test_done();
	fprintf(stderr, "device: %s (%s)\n", thaw_cl_describe(cl),
		exact_device(cl) ? "bit for bit" : "within tolerance");
	/* Forced convection (50 W/(m^2 K)) at dt = 0.5 s melts the nearly
	 * melted particles within the run; cold air refreezes them. */
	const struct thaw_thermal_params warm = {
		.dt = 0.5f, .air_temperature = 293.15f, .air_h = 50.0f};
	struct thaw_thermal_params p = warm;
	compare(cl, &p, 12345u, "warm, sph faces");
	p.air_temperature = 233.15f;
	compare(cl, &p, 777u, "cold, sph faces");
	p = warm;
	p.conduction = THAW_CONDUCTION_THESIS;
	compare(cl, &p, 4242u, "warm, thesis r_e = 2h");
	p.conduction = THAW_CONDUCTION_SPH;
	p.conduction_radius = 2.5f;
	p.dt = 20.0f; /* 3 substeps of the 18 s limit */
	compare(cl, &p, 99u, "warm, sph r_e = 2.5h, substeps");
	/* A hot sphere beside the box and a panel above it. */
	const struct thaw_scene_source src[2] = {
		{.shape = THAW_SOURCE_SPHERE,
		 .center = {-0.05f, 0.08f, 0.08f},
		 .radius = 0.01f,
		 .temperature = 1500.0f,
		 .emissivity = 0.9f,
		 .photons = 20000},
		{.shape = THAW_SOURCE_RECTANGLE,
		 .center = {0.08f, 0.3f, 0.08f},
		 .normal = {0.1f, -1.0f, 0.05f},
		 .size = {0.1f, 0.12f},
		 .temperature = 900.0f,
		 .emissivity = 0.8f,
		 .photons = 5000},
	};
	p = warm;
	p.sources = src;
	p.source_count = 2;
	p.seed = 5u;
	compare(cl, &p, 31337u, "warm, two sources");
	ball = 1;
	compare(cl, &warm, 2024u, "warm, ball");
	thaw_cl_destroy(cl);
	return thaw_test_done();
}
