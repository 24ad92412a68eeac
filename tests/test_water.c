/*
 * test_water.c — the water stage's C twin against what it must do: the
 * parameter rules, the four transfer cases of 3.4.1, creation (3.4.2), the
 * two special cases (3.4.3), exact bookkeeping, the SPH kernel and the
 * substep rule.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"
#include "thaw/water.h"

#include "../src/water/water_fixture.h"
#include "../src/water/water_priv.h"

#define H 0.01f /* m, voxel edge */

/* Float sums of a few hundred quantised volumes in double are exact to
 * far below this; the carry adds one float rounding of a sub-quantum
 * value (2^-45 V_d) per particle and call. */
#define BUDGET_REL 1e-12

static unsigned seed = 12345u;

static void test_params(void)
{
	struct thaw_error err = {0};
	struct thaw_ice *ice = fixture_block(4, 3, 4, 2, H, 263.15f);
	struct thaw_water *w = NULL;
	CHECK(thaw_water_create(ice, NULL, &w, &err) == THAW_OK);
	if (!w)
		return;
	const struct thaw_water_params *p = &w->params;
	CHECK(p->particle_volume == thaw_thermal_melt_volume(ice));
	CHECK(p->support == 2.4f && p->sound_speed > 0.0f && p->k_water > 0.0f);
	CHECK(p->k_ice == 2.0f * p->k_water && p->capacity == 4096 && p->max_substeps == 1000);
	/* defaults: the floor under the block, x/z tripled about the lattice */
	CHECK_NEAR(p->bounds_min[1], 0.0, 1e-7);
	CHECK_NEAR(p->bounds_max[0] - p->bounds_min[0], 3.0 * 8 * H, 1e-6);
	/* quantum: a power of two with V_d in [2^20, 2^21) of them */
	int e;
	CHECK(frexpf(w->quantum, &e) == 0.5f);
	CHECK(w->nd >= (1 << 20) && w->nd <= (1 << 21));
	CHECK_NEAR(w->nd * (double)w->quantum, p->particle_volume, p->particle_volume * 1e-6);
	thaw_water_free(w);

	struct thaw_water_params bad[] = {
		{.support = 5.0f},
		{.support = 1.0f},
		{.viscosity = -1.0f},
		{.alpha = 2.0f},
		{.cfl = 2.0f},
		{.flow_speed = -1.0f},
		{.max_substeps = -3},
		{.flags = 64},
		{.bounds_min = {0, 0, 0}, .bounds_max = {0.001f, 1, 1}},
	};
	for (size_t i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
		w = NULL;
		CHECK(thaw_water_create(ice, &bad[i], &w, &err) == THAW_ERR_RANGE);
		CHECK(w == NULL);
	}
	/* without ice: the volume and the walls must be given */
	CHECK(thaw_water_create(NULL, NULL, &w, &err) == THAW_ERR_RANGE);
	CHECK(thaw_water_create(NULL, &(struct thaw_water_params){.particle_volume = 1e-6f}, &w,
				&err) == THAW_ERR_RANGE);
	CHECK(thaw_water_create(NULL,
				&(struct thaw_water_params){.particle_volume = 1e-6f,
							    .bounds_max = {0.1f, 0.1f, 0.1f}},
				&w, &err) == THAW_OK);
	CHECK(thaw_water_step_ref(NULL, w, -1.0f, NULL, &err) == THAW_ERR_RANGE);
	CHECK(thaw_water_step_ref(NULL, w, NAN, NULL, &err) == THAW_ERR_RANGE);
	CHECK(thaw_water_step_ref(ice, w, 0.01f, NULL, &err) == THAW_ERR_RANGE);
	struct thaw_water_budget b;
	CHECK(thaw_water_budget(ice, w, &b, &err) == THAW_ERR_RANGE);
	float far[3] = {5.0f, -5.0f, 0.05f};
	CHECK(thaw_water_add(w, 1, far, NULL, (float[]){-1.0f}, &err) == THAW_ERR_RANGE);
	CHECK(thaw_water_add(w, 1, far, NULL, NULL, &err) == THAW_OK);
	/* clamped into the walls */
	CHECK(w->count == 1 && w->pos[0] == 0.1f && w->pos[1] == 0.0f);
	thaw_water_free(w);
	thaw_water_free(NULL);
	fixture_ice_free(ice);
}

/* Thesis 3.4.1: each case on a hand-made lattice slice. */
static void test_cases(void)
{
	struct thaw_error err = {0};
	/* 4 x 4 x 3, z = 1 the slice under test; z = 0 and 2 stay empty */
	unsigned char fill[4 * 4 * 3] = {0};
#define F(x, y, z) fill[((z)*4 + (y)) * 4 + (x)]
	F(1, 1, 1) = F(1, 2, 1) = 1; /* P0 at (1,2), P3 below it */
	F(2, 1, 1) = 1;		     /* P2: one below the +x side cell */
	struct thaw_ice *ice = fixture_ice(4, 4, 3, fill, H, NULL, 263.15f);
	struct thaw_water *w = NULL;
	CHECK(thaw_water_create(ice, NULL, &w, &err) == THAW_OK);
	if (!w)
		return;
	const struct thaw_water_k *k = &w->work->base;
	int32_t p0 = fixture_at(ice, 1, 2, 1), t;
	int32_t *vq = w->ice_vq;
	/* +x: no P1, P2 exists: case 2 */
	CHECK(thaw_water_face_case(k, ice->cell, ice->alive, vq, p0, 1, 2, 1, 1, &t) ==
	      THAW_WATER_CASE_EDGE);
	CHECK(t == fixture_at(ice, 2, 1, 1));
	/* -x: no P1, no P2, P3 below: case 3 */
	CHECK(thaw_water_face_case(k, ice->cell, ice->alive, vq, p0, 1, 2, 1, 0, &t) ==
	      THAW_WATER_CASE_WALL);
	CHECK(t == fixture_at(ice, 1, 1, 1));
	/* P3 (1,1) on its -x face: nothing beside or below: case 4, drip */
	int32_t p3 = fixture_at(ice, 1, 1, 1);
	CHECK(thaw_water_face_case(k, ice->cell, ice->alive, vq, p3, 1, 1, 1, 0, &t) ==
	      THAW_WATER_CASE_DRIP);
	CHECK(t == -1);
	/* P3's +x face: P1 = (2,1), both open on top: case 1 only if it has less */
	int32_t p1 = fixture_at(ice, 2, 1, 1);
	vq[p3] = 10;
	vq[p1] = 3;
	CHECK(thaw_water_face_case(k, ice->cell, ice->alive, vq, p3, 1, 1, 1, 1, &t) ==
	      THAW_WATER_CASE_SIDE);
	CHECK(t == p1);
	vq[p1] = 10;
	CHECK(thaw_water_face_case(k, ice->cell, ice->alive, vq, p3, 1, 1, 1, 1, &t) ==
	      THAW_WATER_CASE_BLOCKED);
	CHECK(t == -1);
	thaw_water_free(w);
	fixture_ice_free(ice);

	/* A full 3^3 block: the centre particle has no open face, so a wet
	 * face particle beside it never pushes water into it. */
	ice = fixture_block(3, 3, 3, 1, H, 263.15f);
	CHECK(thaw_water_create(ice, NULL, &w, &err) == THAW_OK);
	k = &w->work->base;
	int32_t face = fixture_at(ice, 1, 2, 2);
	w->ice_vq[face] = 1000;
	CHECK(thaw_water_face_case(k, ice->cell, ice->alive, w->ice_vq, face, 1, 2, 2, 1, &t) ==
	      THAW_WATER_CASE_BLOCKED);
	thaw_water_free(w);
	fixture_ice_free(ice);
#undef F
}

/* Transfers, creation, release and absorption never change the number of
 * quanta, and the float budget matches it. */
static void test_exact(void)
{
	struct thaw_error err = {0};
	int n = 6;
	unsigned char fill[10 * 10 * 10] = {0};
	for (int z = 2; z < 2 + n; z++)
		for (int y = 2; y < 2 + n; y++)
			for (int x = 2; x < 2 + n; x++)
				fill[(z * 10 + y) * 10 + x] = fixture_uniform(&seed) > 0.15;
	float origin[3] = {-2 * H, -2 * H, -2 * H};
	struct thaw_ice *ice = fixture_ice(10, 10, 10, fill, H, origin, 263.15f);
	float v_d = thaw_thermal_melt_volume(ice);
	for (uint32_t i = 0; i < ice->count; i++) {
		ice->water[i] =
			(float)(2.0 * fixture_uniform(&seed) * fixture_uniform(&seed) * v_d);
		if (fixture_uniform(&seed) < 0.05)
			ice->alive[i] = 0; /* removed by the thermal stage */
	}
	thaw_ice_update_neighbours(ice);
	struct thaw_water *w = NULL;
	CHECK(thaw_water_create(ice, NULL, &w, &err) == THAW_OK);
	if (!w)
		return;
	struct thaw_water_budget b0, b;
	CHECK_OK(thaw_water_budget(ice, w, &b0, &err));
	CHECK_OK(thaw_water_step_ref(ice, w, 0.01f, NULL, &err));
	int64_t q0 = fixture_quanta(w);
	uint32_t created = 0, absorbed = 0;
	for (int c = 0; c < 150; c++) {
		struct thaw_water_stats st;
		CHECK_OK(thaw_water_step_ref(ice, w, 0.01f, &st, &err));
		created += st.created;
		absorbed += st.absorbed;
		CHECK(fixture_quanta(w) == q0);
		/* ice->water is the published V_i: whole quanta */
		for (uint32_t i = 0; i < ice->count; i++)
			if (ice->water[i] != (float)w->ice_vq[i] * w->quantum)
				CHECK(!"water[] is not vq * quantum");
	}
	CHECK(created > 0);
	CHECK_OK(thaw_water_budget(ice, w, &b, &err));
	CHECK_NEAR(b.total, b0.total, b0.total * BUDGET_REL);
	/* removed particles handed everything on */
	for (uint32_t i = 0; i < ice->count; i++)
		if (!ice->alive[i])
			CHECK(w->ice_vq[i] == 0);
	fprintf(stderr, "exact: %u created, %u absorbed, budget error %.3g\n", created, absorbed,
		(b.total - b0.total) / b0.total);
	thaw_water_free(w);
	fixture_ice_free(ice);
}

/* Thesis 3.4.2: a lone particle on the floor with 1.5 V_d sheds one water
 * particle of V_d through a side face, moving out of the ice. */
static void test_creation(void)
{
	struct thaw_error err = {0};
	struct thaw_ice *ice = fixture_block(1, 1, 1, 2, H, 263.15f);
	float v_d = thaw_thermal_melt_volume(ice);
	ice->water[0] = 1.5f * v_d;
	struct thaw_water *w = NULL;
	CHECK(thaw_water_create(ice, &(struct thaw_water_params){.launch_speed = 0.2f}, &w, &err) ==
	      THAW_OK);
	if (!w)
		return;
	struct thaw_water_stats st;
	CHECK_OK(thaw_water_step_ref(ice, w, 1e-5f, &st, &err));
	int32_t q = (int32_t)llround(1.5 * v_d / w->quantum);
	CHECK(st.created == 1 && w->count == 1);
	CHECK(w->vq[0] == (uint32_t)w->nd);
	CHECK(abs(w->ice_vq[0] - (q - w->nd)) <= 1);
	/* centre of the free side cell, at the ice particle's height */
	float cx = 0.5f * H, dx = w->pos[0] - cx, dz = w->pos[2] - cx;
	CHECK_NEAR(sqrtf(dx * dx + dz * dz), H, 1e-4);
	CHECK_NEAR(w->pos[1], 0.5f * H, 1e-4);
	/* velocity out of the ice */
	CHECK(w->vel[0] * dx + w->vel[2] * dz > 0.0f);
	/* below V_d nothing more is shed */
	CHECK_OK(thaw_water_step_ref(ice, w, 1e-5f, &st, &err));
	CHECK(st.created == 0);
	thaw_water_free(w);
	fixture_ice_free(ice);
}

/* Thesis 3.4.3: a removed particle hands its water to its live neighbours
 * (or becomes a particle when it has none); a particle at rest on ice goes
 * back into virtual water. */
static void test_special_cases(void)
{
	struct thaw_error err = {0};
	struct thaw_ice *ice = fixture_block(3, 1, 1, 2, H, 263.15f);
	float v_d = thaw_thermal_melt_volume(ice);
	int32_t a = fixture_at(ice, 2, 2, 2), m = fixture_at(ice, 3, 2, 2),
		b = fixture_at(ice, 4, 2, 2);
	ice->water[m] = 0.75f * v_d;
	ice->alive[m] = 0;
	thaw_ice_update_neighbours(ice);
	struct thaw_water *w = NULL;
	CHECK(thaw_water_create(ice, &(struct thaw_water_params){.flags = THAW_WATER_NO_TRANSFER},
				&w, &err) == THAW_OK);
	if (!w)
		return;
	CHECK_OK(thaw_water_step_ref(ice, w, 1e-5f, NULL, &err));
	int32_t q = (int32_t)floor(0.75 * v_d / w->quantum);
	CHECK(w->ice_vq[m] == 0 && ice->water[m] == 0.0f);
	CHECK(w->ice_vq[a] + w->ice_vq[b] == q);
	CHECK(abs(w->ice_vq[a] - w->ice_vq[b]) <= 1);
	thaw_water_free(w);
	/* all three gone: the middle one has no neighbour left */
	ice->alive[a] = ice->alive[b] = 0;
	ice->water[a] = ice->water[b] = 0.0f;
	ice->water[m] = 0.75f * v_d;
	CHECK(thaw_water_create(ice, NULL, &w, &err) == THAW_OK);
	struct thaw_water_stats st;
	CHECK_OK(thaw_water_step_ref(ice, w, 1e-5f, &st, &err));
	CHECK(st.created == 1 && w->count == 1 && w->vq[0] == (uint32_t)q);
	thaw_water_free(w);
	fixture_ice_free(ice);

	/* absorption: a particle at rest just above the top of a 3 x 1 x 3 slab */
	ice = fixture_block(3, 1, 3, 2, H, 263.15f);
	CHECK(thaw_water_create(ice, NULL, &w, &err) == THAW_OK);
	float p[3] = {1.5f * H, H + 0.5f * w->dx, 1.5f * H};
	CHECK_OK(thaw_water_add(w, 1, p, NULL, NULL, &err));
	CHECK_OK(thaw_water_step_ref(ice, w, 1e-5f, &st, &err));
	CHECK(st.absorbed == 1 && w->count == 0);
	int64_t sum = 0;
	for (uint32_t i = 0; i < ice->count; i++)
		sum += w->ice_vq[i];
	CHECK(sum == w->nd);
	CHECK(w->ice_vq[fixture_at(ice, 3, 2, 3)] > 0);
	/* moving fast it does not rest */
	float v[3] = {0.0f, -1.0f, 0.0f};
	CHECK_OK(thaw_water_add(w, 1, p, v, NULL, &err));
	CHECK_OK(thaw_water_step_ref(ice, w, 1e-6f, &st, &err));
	CHECK(st.absorbed == 0 && w->count == 1);
	thaw_water_free(w);
	fixture_ice_free(ice);
}

/* Water on top of a tower runs down it (cases 3, then 4 at the foot). */
static void test_downhill(void)
{
	struct thaw_error err = {0};
	struct thaw_ice *ice = fixture_block(1, 4, 1, 2, H, 263.15f);
	int32_t top = fixture_at(ice, 2, 5, 2), foot = fixture_at(ice, 2, 2, 2);
	ice->water[top] = 0.5f * thaw_thermal_melt_volume(ice);
	struct thaw_water *w = NULL;
	CHECK(thaw_water_create(ice, NULL, &w, &err) == THAW_OK);
	if (!w)
		return;
	for (int c = 0; c < 200; c++)
		CHECK_OK(thaw_water_step_ref(ice, w, 0.02f, NULL, &err));
	/* a tower has no case 1: every step moves water down, none comes back */
	CHECK(w->ice_vq[top] < w->nd / 100);
	CHECK(w->ice_vq[foot] > w->nd / 3);
	thaw_water_free(w);
	fixture_ice_free(ice);
}

static void test_kernel(void)
{
	struct thaw_error err = {0};
	struct thaw_water *w = NULL;
	float dx = 0.01f;
	CHECK(thaw_water_create(NULL,
				&(struct thaw_water_params){.particle_volume = dx * dx * dx,
							    .bounds_max = {1, 1, 1}},
				&w, &err) == THAW_OK);
	if (!w)
		return;
	const struct thaw_water_k *k = &w->work->base;
	/* lattice-normalised: the lattice sum of W dx^3 is 1, and the moment
	 * of the gradient is 1 (float sums of ~60 terms: 1e-6) */
	double s = 0.0, g = 0.0;
	for (int z = -3; z <= 3; z++)
		for (int y = -3; y <= 3; y++)
			for (int x = -3; x <= 3; x++) {
				float r2 = (float)(x * x + y * y + z * z) * dx * dx;
				if (r2 >= k->radius2)
					continue;
				s += thaw_water_w(k, r2) * dx * dx * dx;
				g += thaw_water_grad(k, r2) * (y * dx) * (y * dx) * dx * dx * dx;
			}
	CHECK_NEAR(s, 1.0, 1e-5);
	CHECK_NEAR(g, 1.0, 1e-5);
	CHECK_NEAR(thaw_water_w(k, k->radius2), 0.0, 1e-9);
	CHECK_NEAR(thaw_water_grad(k, k->radius2), 0.0, 1e-9);
	/* Tait: zero at and below rho0, B (2^7 - 1) at the clamp */
	CHECK(thaw_water_eos(k, 0.5f * k->rho0) == 0.0f);
	CHECK_NEAR(thaw_water_eos(k, 10.0f * k->rho0), 127.0 * k->eos_b, k->eos_b * 1e-4);
	/* the substep rule: 100 x the stable step makes 100 substeps; beyond
	 * max_substeps the call runs slow motion */
	struct thaw_water_stats st;
	CHECK_OK(thaw_water_step_ref(NULL, w, 100.0f * w->dt_max, &st, &err));
	CHECK(st.substeps == 100 && st.substep_dt <= w->dt_max);
	CHECK_NEAR(st.sph_time, 100.0 * w->dt_max, 1e-6 * w->dt_max * 100);
	CHECK_OK(thaw_water_step_ref(NULL, w, 1e4f * w->dt_max, &st, &err));
	CHECK(st.substeps == 1000);
	CHECK_NEAR(st.sph_time, 1000.0 * w->dt_max, 1e-3 * w->dt_max);
	/* spheres: a ball of the particle's volume */
	float p[3] = {0.5f, 0.5f, 0.5f}, out[4];
	CHECK_OK(thaw_water_add(w, 1, p, NULL, NULL, &err));
	CHECK(thaw_water_spheres(w, out, 1) == 1);
	CHECK_NEAR(out[3], cbrt(3.0 * w->nd * w->quantum / (4.0 * 3.14159265358979)), 1e-7);
	thaw_water_free(w);
}

/*
 * The floor is no-slip for water's own viscosity: a lone drop of the
 * default cube's size (0.9 mm) sliding at 0.5 m/s slows to 0.18 m/s in
 * 0.2 s (measured), where free slip keeps its 0.5 m/s.  The calls are
 * never capped, so all of each call is SPH.
 */
#define SLIDE_V0   0.5f /* m/s */
#define SLIDE_TIME 0.2f /* s */
/* m/s: no-slip, measured 0.1845 (docs/validation.md, docs/water.md).  The
 * speed falls as about exp(-t / t_f), t_f = 0.2 s; held to 3 %: a 5 %
 * change of the floor's friction moves it by 5 %, and a lone drop on a
 * wall is deterministic, and rounding moves it by far less. */
#define SLIDE_SLOW     0.1845f
#define SLIDE_SLOW_TOL 0.0055f
#define SLIDE_KEEP     1e-3f /* m/s: free slip loses nothing but float rounding */
static float slide(int flags)
{
	struct thaw_error err = {0};
	struct thaw_water *w = NULL;
	float dx = 0.9e-3f;
	struct thaw_water_params p = {
		.particle_volume = dx * dx * dx,
		.bounds_min = {-0.2f, 0.0f, -0.01f},
		.bounds_max = {0.2f, 0.02f, 0.01f},
		.max_substeps = 100000,
		.flags = flags,
	};
	if (thaw_water_create(NULL, &p, &w, &err) != THAW_OK)
		return -1.0f;
	float pos[3] = {-0.15f, 0.5f * dx, 0.0f}, vel[3] = {SLIDE_V0, 0.0f, 0.0f};
	CHECK_OK(thaw_water_add(w, 1, pos, vel, NULL, &err));
	for (int c = 0; c < 20; c++)
		CHECK_OK(thaw_water_step_ref(NULL, w, SLIDE_TIME / 20.0f, NULL, &err));
	float v = w->count == 1 ? hypotf(w->vel[0], w->vel[2]) : -1.0f;
	thaw_water_free(w);
	return v;
}

static void test_floor_friction(void)
{
	float stick = slide(0), slip = slide(THAW_WATER_SLIP_FLOOR);
	fprintf(stderr, "floor: %.4f m/s no-slip, %.4f m/s free slip after %.1f s\n", stick, slip,
		(double)SLIDE_TIME);
	CHECK_NEAR(stick, SLIDE_SLOW, SLIDE_SLOW_TOL);
	CHECK(fabsf(slip - SLIDE_V0) < SLIDE_KEEP);
}

/*
 * The hashed neighbour grid: in a domain of far more cells than twice the
 * water (a 2 m box of 1 cm particles: 83^3 cells), the table is 2^k
 * buckets and many occupied cells share one.  Clumps of water spread over
 * the box: each particle's SPH density after the sort must equal the
 * brute-force sum over every pair within R (away from the walls: no
 * images), so no neighbour is lost to a collision and none counted twice.
 */
static void test_hashed_grid(void)
{
	struct thaw_water_params p = {
		.particle_volume = 1e-6f,
		.bounds_max = {2.0f, 2.0f, 2.0f},
		.capacity = 8192,
		.flags = THAW_WATER_NO_TENSION,
	};
	struct thaw_water *w = NULL;
	struct thaw_error err = {0};
	CHECK_OK(thaw_water_create(NULL, &p, &w, &err));
	enum { CLUMPS = 40, SIDE = 5, N = CLUMPS * SIDE * SIDE * SIDE };
	float pos[3 * N];
	unsigned rng = 7;
	uint32_t n = 0;
	for (int c = 0; c < CLUMPS; c++) {
		float lo[3];
		for (int a = 0; a < 3; a++)
			lo[a] = 0.1f + 1.7f * (float)fixture_uniform(&rng);
		int counts[3] = {SIDE, SIDE, SIDE};
		n += fixture_water_box(lo, counts, w->dx, pos + 3 * n);
	}
	CHECK(n == N);
	CHECK_OK(thaw_water_add(w, n, pos, NULL, NULL, &err));
	w->grid_fit = w->count;
	struct thaw_water_k k = w->work->base;
	int sub;
	water_setup_call(&k, w, w->dt_max, &sub);
	/* the call's table, the smallest one the stage uses, and 16 buckets:
	 * by the pigeonhole, cells among each particle's 27 share a bucket */
	for (int table = 0; table < 3; table++) {
		if (table == 1)
			water_grid_fit(&k, 0);
		if (table == 2)
			k.nbuckets = 16, k.bucket_shift = 28;
		CHECK(k.hashed && k.nbuckets * 32 < k.ncells);
		water_ref_sph(w, NULL, &k, 1, NULL);
		/* the density pass saw the positions before the force pass: pos2 */
		const float *x = w->work->pos2;
		double worst = 0.0;
		for (uint32_t i = 0; i < w->count; i++) {
			double sum = 0.0;
			for (uint32_t j = 0; j < w->count; j++) {
				thaw_f3 d = thaw_f3_sub(thaw_f3_load(x, i), thaw_f3_load(x, j));
				float r2 = thaw_f3_dot(d, d);
				if (r2 < k.radius2)
					sum += (double)w->vq[j] * thaw_water_w(&k, r2);
			}
			double rho = sum * k.mass_q;
			double e = fabs(w->work->density[i] - rho) / rho;
			worst = e > worst ? e : worst;
		}
		fprintf(stderr,
			"hashed grid: %u particles, %u buckets for %u cells, worst density "
			"error %.2e\n",
			w->count, k.nbuckets, k.ncells, worst);
		CHECK(w->count == N);
		CHECK(worst < 1e-5); /* float sums of ~60 terms in another order */
	}
	thaw_water_free(w);
}

int main(void)
{
	test_params();
	test_cases();
	test_exact();
	test_creation();
	test_special_cases();
	test_downhill();
	test_kernel();
	test_floor_friction();
	test_hashed_grid();
	/* the pipeline's share of a frame's SPH budget per step */
	CHECK(thaw_water_substeps_per_call(1000, 60) == 16);
	CHECK(thaw_water_substeps_per_call(1000, 1) == 1000);
	CHECK(thaw_water_substeps_per_call(10, 600) == 1);
	return thaw_test_done();
}
