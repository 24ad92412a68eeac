/*
 * test_validation_water_extremes.c — no NaN and no particle outside the
 * walls at the edges of the stage's range: calls far longer than the
 * stable substep (100 x, and 10^5 x, past max_substeps), one particle,
 * a million particles, and every particle at one point.
 */
#include <math.h>
#include <stdlib.h>

#include "testutil.h"
#include "thaw/water.h"

#include "../src/water/water_fixture.h"

/* Every position finite and inside the walls, every velocity finite. */
static int sane(const struct thaw_water *w)
{
	const struct thaw_water_params *p = &w->params;
	for (uint32_t q = 0; q < w->count; q++)
		for (int a = 0; a < 3; a++) {
			float x = w->pos[3 * q + a], v = w->vel[3 * q + a];
			if (!isfinite(x) || !isfinite(v) || x < p->bounds_min[a] ||
			    x > p->bounds_max[a])
				return 0;
		}
	return 1;
}

static struct thaw_water *box_of_water(float dx, int nx, int ny, int nz, float height)
{
	struct thaw_error err = {0};
	struct thaw_water_params p = {
		.particle_volume = dx * dx * dx,
		.bounds_max = {nx * dx, height, nz * dx},
		.capacity = (uint32_t)nx * ny * nz,
	};
	struct thaw_water *w = NULL;
	CHECK_OK(thaw_water_create(NULL, &p, &w, &err));
	if (!w)
		return NULL;
	float lo[3] = {0, 0, 0}, *pos = calloc(3 * (size_t)p.capacity, sizeof(float));
	int counts[3] = {nx, ny, nz};
	uint32_t n = fixture_water_box(lo, counts, dx, pos);
	CHECK_OK(thaw_water_add(w, n, pos, NULL, NULL, &err));
	free(pos);
	return w;
}

/* A block of ice under a falling slab of water, called with steps of 100
 * and 10^5 stable substeps. */
static void test_long_steps(void)
{
	struct thaw_error err = {0};
	struct thaw_ice *ice = fixture_block(4, 3, 4, 2, 0.01f, 263.15f);
	float v_d = thaw_thermal_melt_volume(ice);
	for (uint32_t i = 0; i < ice->count; i++)
		ice->water[i] = 2.0f * v_d;
	struct thaw_water *w = NULL;
	CHECK_OK(thaw_water_create(ice, NULL, &w, &err));
	if (!w)
		return;
	float pos[3 * 64];
	float lo[3] = {0.0f, 0.06f, 0.0f};
	int counts[3] = {4, 4, 4};
	uint32_t n = fixture_water_box(lo, counts, w->dx, pos);
	CHECK_OK(thaw_water_add(w, n, pos, NULL, NULL, &err));
	struct thaw_water_stats st;
	for (int c = 0; c < 20; c++) {
		CHECK_OK(thaw_water_step_ref(ice, w, 100.0f * w->dt_max, &st, &err));
		CHECK(sane(w));
	}
	CHECK(st.substeps == 100);
	for (int c = 0; c < 3; c++) {
		CHECK_OK(thaw_water_step_ref(ice, w, 1e5f * w->dt_max, &st, &err));
		CHECK(sane(w));
	}
	/* capped: slow motion, and the stats say so */
	CHECK(st.substeps == w->params.max_substeps && st.sph_time < 1e5f * w->dt_max);
	fprintf(stderr, "long steps: %u particles, all inside\n", w->count);
	thaw_water_free(w);
	fixture_ice_free(ice);
}

/* One particle dropped from the top comes to rest on the floor. */
#define REST_Y	   4.823e-3 /* m, measured */
#define REST_Y_TOL 0.04e-3  /* m */
static void test_one(void)
{
	struct thaw_error err = {0};
	struct thaw_water *w = NULL;
	float dx = 0.01f;
	CHECK_OK(thaw_water_create(NULL,
				   &(struct thaw_water_params){.particle_volume = dx * dx * dx,
							       .bounds_max = {0.1f, 0.2f, 0.1f}},
				   &w, &err));
	if (!w)
		return;
	float p[3] = {0.05f, 0.2f, 0.05f};
	CHECK_OK(thaw_water_add(w, 1, p, NULL, NULL, &err));
	for (int c = 0; c < 100; c++) {
		CHECK_OK(thaw_water_step_ref(NULL, w, 0.01f, NULL, &err));
		CHECK(sane(w));
	}
	/*
	 * Resting on the floor, still: the wall's contact force holds its
	 * centre at 4.823 mm, 0.18 mm below dx/2 (docs/water.md).  That is an
	 * equilibrium of gravity and the contact, so rounding does not move
	 * it; held to 0.04 mm, a fifth of the 0.18 mm the contact gives way.
	 */
	CHECK(w->count == 1);
	CHECK_NEAR(w->pos[1], REST_Y, REST_Y_TOL);
	CHECK(fabsf(w->vel[1]) < 1e-3f);
	fprintf(stderr, "one particle: rests at y = %.4g m (dx/2 = %.4g)\n", w->pos[1], dx / 2);
	thaw_water_free(w);
}

/* A million particles at rest in a 1 m box: one substep. */
static void test_million(void)
{
	struct thaw_error err = {0};
	struct thaw_water *w = box_of_water(0.01f, 100, 100, 100, 1.2f);
	if (!w)
		return;
	CHECK(w->count == 1000000);
	struct thaw_water_stats st;
	double t0 = thaw_now_ms();
	CHECK_OK(thaw_water_step_ref(NULL, w, w->dt_max, &st, &err));
	CHECK(st.substeps == 1 && w->count == 1000000);
	CHECK(sane(w));
	fprintf(stderr, "a million particles: one substep in %.0f ms (grid %.0f, SPH %.0f)\n",
		thaw_now_ms() - t0, st.neighbour_ms, st.sph_ms);
	thaw_water_free(w);
}

#define FILL_SPREAD 0.045f /* m */

/* 2000 particles on one point in a 10 cm box: the pair-hashed directions
 * part them, the clamped Tait pressure and the speed cap keep it finite. */
static void test_one_point(void)
{
	struct thaw_error err = {0};
	struct thaw_water *w = NULL;
	float dx = 0.005f;
	uint32_t n = 2000;
	CHECK_OK(thaw_water_create(NULL,
				   &(struct thaw_water_params){.particle_volume = dx * dx * dx,
							       .bounds_max = {0.1f, 0.1f, 0.1f},
							       .capacity = n},
				   &w, &err));
	if (!w)
		return;
	float *pos = calloc(3 * (size_t)n, sizeof(float));
	for (uint32_t q = 0; q < n; q++)
		pos[3 * q] = pos[3 * q + 1] = pos[3 * q + 2] = 0.05f;
	CHECK_OK(thaw_water_add(w, n, pos, NULL, NULL, &err));
	free(pos);
	for (int c = 0; c < 10; c++) {
		CHECK_OK(thaw_water_step_ref(NULL, w, 0.002f, NULL, &err));
		CHECK(sane(w));
	}
	float spread = 0.0f;
	for (uint32_t q = 0; q < w->count; q++)
		for (int a = 0; a < 3; a++)
			spread = fmaxf(spread, fabsf(w->pos[3 * q + a] - 0.05f));
	/* They fill the box: the farthest reaches 47.8 mm from the centre of
	 * the 10 cm box (measured), against the 50 mm to its walls; it must
	 * reach 45 mm.  (sane() holds every particle inside the walls.) */
	CHECK(spread > w->radius);
	CHECK(spread >= FILL_SPREAD);
	CHECK(w->count == n);
	fprintf(stderr, "one point: %u particles spread to %.3g m in 20 ms\n", w->count, spread);
	thaw_water_free(w);
}

int main(void)
{
	test_long_steps();
	test_one();
	test_one_point();
	test_million();
	return thaw_test_done();
}
