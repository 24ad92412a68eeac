/*
 * test_water_coast.c — coasting isolated drops (shared/water_coast.h) in
 * the C twin: a lone drop falls at the ballistic time and speed in a call
 * whose SPH budget covers a fraction of it; coasting drops never come
 * within R of each other; a drop within R of water, ice or a wall does not
 * coast; the quanta do not change; the knob's rules.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"
#include "thaw/water.h"

#include "../src/water/water_fixture.h"
#include "../src/water/water_priv.h"

#define DX 0.001f /* m: 1 mm drops, R = 2.4 mm */
#define G  9.81f  /* m/s^2, the default gravity */

/*
 * Each SPH substep and each coasting round rounds a coordinate once or a
 * few times, half an ulp each; two ulps of the largest magnitude per step
 * bound what n steps can gather.  The defect this suite is about is
 * centimetres (a 5 cm fall that gets 0.4 cm), 10^3-10^4 times that.
 */
#define ULPS_PER_STEP 2.0
static double round_tol(int steps, double magnitude)
{
	return steps * ULPS_PER_STEP * 0x1p-24 * fabs(magnitude);
}

/*
 * Pair distances are computed from float positions in a 0.1 m box: four
 * ulps of a coordinate (0.1 m: 2^-27 m) cover the rounding of the one
 * step that brings a pair to R (a displacement of s computed in float) and
 * of the distance itself.
 */
#define DIST_TOL (4.0 * 0x1p-27)

static unsigned seed = 2024u;

/* Air between walls 4 cm apart, floor at 0, top at 10 cm, no ice. */
static struct thaw_water *air(int max_substeps, int rounds, int flags)
{
	struct thaw_error err = {0};
	struct thaw_water *w = NULL;
	struct thaw_water_params p = {.particle_volume = DX * DX * DX,
				      .bounds_min = {-0.02f, 0.0f, -0.02f},
				      .bounds_max = {0.02f, 0.1f, 0.02f},
				      .max_substeps = max_substeps,
				      .max_coast_rounds = rounds,
				      .flags = flags};
	CHECK_OK(thaw_water_create(NULL, &p, &w, &err));
	return w;
}

static void add(struct thaw_water *w, float x, float y, float z, float vx, float vy, float vz)
{
	struct thaw_error err = {0};
	float p[3] = {x, y, z}, v[3] = {vx, vy, vz};
	CHECK_OK(thaw_water_add(w, 1, p, v, NULL, &err));
}

/* Symplectic Euler under gravity alone, n substeps of h from rest at y0
 * (thaw_water_force on a lone drop): v_n = -g h n, y_n = y0 - g h^2
 * n (n + 1) / 2. */
static void euler_fall(double y0, int n, double h, double *y, double *v)
{
	*v = -(double)G * h * n;
	*y = y0 - (double)G * h * h * n * (n + 1) / 2.0;
}

static void test_params(void)
{
	struct thaw_error err = {0};
	struct thaw_water *w = air(0, 0, 0);
	CHECK(w && w->params.max_coast_rounds == 64);
	thaw_water_free(w);
	struct thaw_water_params bad[] = {
		{.particle_volume = 1e-9f,
		 .bounds_max = {0.02f, 0.02f, 0.02f},
		 .max_coast_rounds = -1},
		{.particle_volume = 1e-9f,
		 .bounds_max = {0.02f, 0.02f, 0.02f},
		 .max_coast_rounds = 100001},
	};
	for (size_t i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
		w = NULL;
		CHECK(thaw_water_create(NULL, &bad[i], &w, &err) == THAW_ERR_RANGE && !w);
	}
}

/*
 * (1) A lone drop released at rest 5 cm up (a free fall of 0.10 s) gets one
 * call of 1 s; the SPH budget (1000 substeps of ~2.8e-5 s) covers 0.028 s.
 * It must arrive at the floor's contact distance with the speed of the
 * fall, and a call of 0.06 s must leave it where the fall is at 0.06 s.
 */
static void test_lone_drop(void)
{
	struct thaw_error err = {0};
	const double y0 = 0.05;
	/* a call shorter than the fall: the drop is mid-air at t = dt */
	for (int coast = 1; coast >= 0; coast--) {
		struct thaw_water *w = air(0, 0, coast ? 0 : THAW_WATER_NO_COAST);
		if (!w)
			return;
		add(w, 0.0f, (float)y0, 0.0f, 0, 0, 0);
		struct thaw_water_stats st;
		const float dt = 0.06f;
		CHECK_OK(thaw_water_step_ref(NULL, w, dt, &st, &err));
		double ys, vs;
		euler_fall(y0, st.substeps, st.substep_dt, &ys, &vs);
		double tau = (double)dt - st.substeps * (double)st.substep_dt;
		double y = ys + vs * tau - 0.5 * G * tau * tau, v = vs - G * tau;
		int steps = st.substeps + st.coast_rounds;
		double ty = round_tol(steps, y0), tv = round_tol(steps, v);
		fprintf(stderr,
			"lone drop, dt = %.2f s, %s: %d substeps (%.4f s of SPH), %d rounds: y = "
			"%.6f m (expected %.6f, error %.2g m), vy = %.5f m/s (expected %.5f, "
			"error %.2g m/s)\n",
			dt, coast ? "coasting" : "no coasting", st.substeps, st.sph_time,
			st.coast_rounds, w->pos[1], y, w->pos[1] - y, w->vel[1], v, w->vel[1] - v);
		if (coast) {
			/* slow motion really happened, and coasting took the rest */
			CHECK(st.sph_time < 0.5f * dt);
			CHECK(st.coasted == 1 && st.coast_rounds >= 2);
			CHECK_NEAR(w->pos[1], y, ty);
			CHECK_NEAR(w->vel[1], v, tv);
			CHECK(w->pos[0] == 0.0f && w->pos[2] == 0.0f);
			CHECK(w->vel[0] == 0.0f && w->vel[2] == 0.0f);
		} else {
			/* what the call gave before coasting: far outside the tolerance */
			CHECK(st.coasted == 0 && st.coast_rounds == 0);
			CHECK(fabs(w->pos[1] - y) > 1000.0 * ty);
		}
		thaw_water_free(w);
	}
	/* a call of 1 s, ten falls long: it reaches the contact distance */
	struct thaw_water *w = air(0, 0, 0);
	if (!w)
		return;
	add(w, 0.0f, (float)y0, 0.0f, 0, 0, 0);
	struct thaw_water_stats st;
	CHECK_OK(thaw_water_step_ref(NULL, w, 1.0f, &st, &err));
	const struct thaw_water_k *k = &w->work->base;
	float yc = k->bmin[1] + k->wall_r0;
	double ys, vs;
	euler_fall(y0, st.substeps, st.substep_dt, &ys, &vs);
	/* ballistic from the end of the substeps down to yc */
	double v = -sqrt(vs * vs + 2.0 * G * (ys - yc));
	double t_free = sqrt(2.0 * (y0 - yc) / G);
	double tv = round_tol(st.substeps + st.coast_rounds, v);
	fprintf(stderr,
		"lone drop, dt = 1 s: %d rounds, y = %.6f m (contact %.6f), vy = %.5f m/s "
		"(expected %.5f), arrival %.5f s (free fall %.5f s)\n",
		st.coast_rounds, w->pos[1], yc, w->vel[1], v, st.sph_time + (vs - w->vel[1]) / G,
		t_free);
	CHECK(st.coasted == 1 && st.coast_rounds < w->params.max_coast_rounds);
	CHECK(w->pos[1] == yc);
	CHECK_NEAR(w->vel[1], v, tv);
	/* the arrival time, from the speed (v falls by g per second), against
	 * the free fall from rest: the substeps' symplectic Euler is ahead by
	 * g h t / 2 in height, well under one substep h in time */
	CHECK_NEAR(st.sph_time + (vs - w->vel[1]) / G, t_free, st.substep_dt + tv / G);
	/* at contact, SPH's: the next call's substeps stop it on the floor */
	CHECK_OK(thaw_water_step_ref(NULL, w, 1.0f, &st, &err));
	fprintf(stderr, "next call: coasted %u, y = %.6f m, vy = %.5f m/s\n", st.coasted, w->pos[1],
		w->vel[1]);
	thaw_water_free(w);

	/* the round cap: 5 rounds move it 5 steps of at most R/2, and stop */
	w = air(0, 5, 0);
	if (!w)
		return;
	add(w, 0.0f, (float)y0, 0.0f, 0, 0, 0);
	CHECK_OK(thaw_water_step_ref(NULL, w, 1.0f, &st, &err));
	euler_fall(y0, st.substeps, st.substep_dt, &ys, &vs);
	CHECK(st.coast_rounds == 5 && st.coasted == 1);
	CHECK(w->pos[1] < ys && w->pos[1] >= ys - 5.0 * 0.5 * w->radius - round_tol(5, y0));
	thaw_water_free(w);

	/* and no more rounds than the call's substeps: 3 substeps, 3 rounds */
	w = air(3, 0, 0);
	if (!w)
		return;
	add(w, 0.0f, (float)y0, 0.0f, 0, 0, 0);
	CHECK_OK(thaw_water_step_ref(NULL, w, 1.0f, &st, &err));
	CHECK(st.substeps == 3 && st.coast_rounds == 3 && st.coasted == 1);
	thaw_water_free(w);
}

static double min_pair(const struct thaw_water *w)
{
	double m = INFINITY;
	for (uint32_t i = 0; i < w->count; i++)
		for (uint32_t j = i + 1; j < w->count; j++) {
			double d2 = 0.0;
			for (int a = 0; a < 3; a++) {
				double d = (double)w->pos[3 * i + a] - w->pos[3 * j + a];
				d2 += d * d;
			}
			m = fmin(m, sqrt(d2));
		}
	return m;
}

/* A cloud of n drops at least 1.5 R apart in the box [lo, hi], random
 * velocities up to 0.5 m/s per axis. */
static void cloud(struct thaw_water *w, int n, const float lo[3], const float hi[3])
{
	float p[3 * 64], v[3 * 64];
	double r = 1.5 * w->radius;
	seed = 99u;
	int m = 0;
	for (int tries = 0; m < n && m < 64 && tries < 100000; tries++) {
		float q[3];
		for (int a = 0; a < 3; a++)
			q[a] = (float)(lo[a] + (hi[a] - lo[a]) * fixture_uniform(&seed));
		int ok = 1;
		for (int j = 0; j < m && ok; j++) {
			double d2 = 0.0;
			for (int a = 0; a < 3; a++)
				d2 += ((double)q[a] - p[3 * j + a]) * ((double)q[a] - p[3 * j + a]);
			ok = d2 >= r * r;
		}
		if (!ok)
			continue;
		for (int a = 0; a < 3; a++) {
			p[3 * m + a] = q[a];
			v[3 * m + a] = (float)(fixture_uniform(&seed) - 0.5);
		}
		m++;
	}
	CHECK(m == n);
	struct thaw_error err = {0};
	CHECK_OK(thaw_water_add(w, (uint32_t)m, p, v, NULL, &err));
}

/*
 * (2) Coasting drops never come closer than R.  40 SPH substeps a call (a
 * call may run as many rounds as substeps), about 1 ms of the 30 ms call,
 * so coasting does nearly all of it; the state is looked at after every
 * round count from 1 to 40 (each a fresh run: the rounds are deterministic).
 */
static void test_no_overlap(void)
{
	struct thaw_error err = {0};
	double closest_pair = INFINITY, closest_cloud = INFINITY;
	float radius = 0.0f;
	for (int r = 1; r <= 40; r++) {
		/* head-on at 0.5 m/s each, 16 mm apart: they would meet in 16 ms */
		struct thaw_water *w = air(40, r, 0);
		if (!w)
			return;
		radius = w->radius;
		add(w, -0.008f, 0.06f, 0.0f, 0.5f, 0, 0);
		add(w, 0.008f, 0.06f, 0.0f, -0.5f, 0, 0);
		struct thaw_water_stats st;
		CHECK_OK(thaw_water_step_ref(NULL, w, 0.03f, &st, &err));
		double d = min_pair(w);
		CHECK(d >= w->radius - DIST_TOL);
		closest_pair = fmin(closest_pair, d);
		thaw_water_free(w);

		w = air(40, r, 0);
		if (!w)
			return;
		cloud(w, 40, (const float[3]){-0.015f, 0.05f, -0.015f},
		      (const float[3]){0.015f, 0.09f, 0.015f});
		CHECK_OK(thaw_water_step_ref(NULL, w, 0.03f, &st, &err));
		d = min_pair(w);
		CHECK(d >= w->radius - DIST_TOL);
		CHECK(st.coasted > 0);
		closest_cloud = fmin(closest_cloud, d);
		thaw_water_free(w);
	}
	fprintf(stderr, "no overlap: closest pair %.4f R, closest in the cloud %.4f R\n",
		closest_pair / radius, closest_cloud / radius);
	/* they did close in: the pair to within 2 s_min (R/16) of R */
	CHECK(closest_pair < radius * (1.0 + 2.0 * THAW_WATER_COAST_MIN_STEP) + DIST_TOL);
	CHECK(closest_cloud < 1.5 * radius);
}

/* The particle of w nearest to (x, y, z). */
static uint32_t nearest(const struct thaw_water *w, float x, float y, float z)
{
	uint32_t best = 0;
	double bd = INFINITY;
	for (uint32_t i = 0; i < w->count; i++) {
		double dx = w->pos[3 * i] - x, dy = w->pos[3 * i + 1] - y,
		       dz = w->pos[3 * i + 2] - z;
		double d = dx * dx + dy * dy + dz * dz;
		if (d < bd) {
			bd = d;
			best = i;
		}
	}
	return best;
}

/* Particle i of a and the one at the same start of b are in the same
 * state, bit for bit. */
static int same_particle(const struct thaw_water *a, uint32_t i, const struct thaw_water *b,
			 uint32_t j)
{
	return memcmp(&a->pos[3 * i], &b->pos[3 * j], 12) == 0 &&
	       memcmp(&a->vel[3 * i], &b->vel[3 * j], 12) == 0 && a->vq[i] == b->vq[j];
}

/* An ice block of 2 x 2 x 2 cells of 1 cm, 4 cm above the floor, in a box. */
static struct thaw_ice *hanging_block(void)
{
	unsigned char fill[6 * 6 * 6] = {0};
	for (int z = 2; z < 4; z++)
		for (int y = 2; y < 4; y++)
			for (int x = 2; x < 4; x++)
				fill[(z * 6 + y) * 6 + x] = 1;
	float origin[3] = {-0.03f, 0.02f, -0.03f};
	return fixture_ice(6, 6, 6, fill, 0.01f, origin, 263.15f);
}

/*
 * (3) A drop within R of live ice or in contact with a wall does not
 * coast, nor does one joined to those through other drops (a drop 0.8 R
 * above one resting on the floor): they end exactly as without coasting.
 * A pair 0.8 R apart in mid-air coasts as one cluster (docs/water.md,
 * "Coasting free clusters"): both fall to the floor's contact distance,
 * their separation kept; a lone drop coasts too; and a drop beside ice that
 * has melted away coasts (only live ice counts).
 */
static void test_blocked(void)
{
	struct thaw_error err = {0};
	struct thaw_water *on = air(0, 0, 0), *off = air(0, 0, THAW_WATER_NO_COAST);
	if (!on || !off)
		return;
	float rr = 0.8f * on->radius, r0 = on->work->base.wall_r0;
	/* where the floor's contact force a (1 - y/r0)^2 holds the weight */
	float y_rest = r0 * (1.0f - sqrtf(G / on->work->base.wall_a));
	for (int c = 0; c < 2; c++) {
		struct thaw_water *w = c ? off : on;
		add(w, -0.012f, 0.06f, 0.0f, 0, 0, 0); /* a pair, 0.8 R apart */
		add(w, -0.012f + rr, 0.06f, 0.0f, 0, 0, 0);
		add(w, 0.0f, y_rest, 0.01f, 0, 0, 0);	   /* resting on the floor */
		add(w, 0.0f, y_rest + rr, 0.01f, 0, 0, 0); /* on the resting one */
		add(w, 0.012f, 0.06f, 0.0f, 0, 0, 0);	   /* alone: coasts */
	}
	struct thaw_water_stats st;
	CHECK_OK(thaw_water_step_ref(NULL, on, 0.5f, &st, &err));
	CHECK(st.coasted == 3);
	CHECK_OK(thaw_water_step_ref(NULL, off, 0.5f, &st, &err));
	CHECK(on->count == 5 && off->count == 5);
	/* the two on the floor end bit for bit as without coasting (the
	 * extra sorts may have changed the order) */
	int same = 0;
	for (uint32_t i = 0; i < off->count; i++)
		for (uint32_t j = 0; j < on->count; j++)
			same += same_particle(off, i, on, j);
	CHECK(same == 2);
	/* the lone one fell to the floor's contact distance */
	float contact = on->work->base.bmin[1] + r0;
	uint32_t a = nearest(on, 0.012f, 0.0f, 0.0f);
	CHECK(on->pos[3 * a] == 0.012f && on->pos[3 * a + 1] == contact);
	/* so did the pair, as one: on the contact plane, as far apart as the
	 * substeps (the same in both runs) left them */
	uint32_t p0 = nearest(on, -0.012f, 0.0f, 0.0f), p1 = nearest(on, -0.012f + rr, 0.0f, 0.0f);
	uint32_t q0 = nearest(off, -0.012f, 0.06f, 0.0f),
		 q1 = nearest(off, -0.012f + rr, 0.06f, 0.0f);
	float sep = on->pos[3 * p1] - on->pos[3 * p0],
	      sep_off = off->pos[3 * q1] - off->pos[3 * q0];
	fprintf(stderr,
		"pair: y %.6f and %.6f m (contact %.6f), %.7f R apart (%.7f R without coasting)\n",
		on->pos[3 * p0 + 1], on->pos[3 * p1 + 1], contact, sep / on->radius,
		sep_off / on->radius);
	CHECK(p0 != p1 && on->pos[3 * p0 + 1] == contact && on->pos[3 * p1 + 1] == contact);
	CHECK(fabsf(sep - sep_off) <= 1e-6f * on->radius);
	/* and as fast as the lone drop: the pair's forces are along x, so its
	 * mean falls as a drop does (the cluster's velocity, V0 - g t) */
	float vy_pair = 0.5f * (on->vel[3 * p0 + 1] + on->vel[3 * p1 + 1]),
	      vy_lone = on->vel[3 * a + 1];
	fprintf(stderr, "pair lands at %.5f m/s, the lone drop at %.5f m/s\n", vy_pair, vy_lone);
	CHECK(fabsf(vy_pair - vy_lone) <= 1e-3f * fabsf(vy_lone));
	thaw_water_free(on);
	thaw_water_free(off);

	/* ice: a drop 0.8 R under the block's bottom face centres */
	for (int dead = 0; dead < 2; dead++) {
		struct thaw_ice *ia = hanging_block(), *ib = hanging_block();
		struct thaw_water *wa = NULL, *wb = NULL;
		/* 10 substeps: 4 ms of SPH, the rest of the call to coast */
		struct thaw_water_params p = {.bounds_min = {-0.03f, 0.0f, -0.03f},
					      .bounds_max = {0.03f, 0.08f, 0.03f},
					      .max_substeps = 10,
					      .flags = THAW_WATER_NO_TRANSFER};
		CHECK_OK(thaw_water_create(ia, &p, &wa, &err));
		p.flags |= THAW_WATER_NO_COAST;
		CHECK_OK(thaw_water_create(ib, &p, &wb, &err));
		if (!wa || !wb)
			return;
		if (dead)
			for (uint32_t i = 0; i < ia->count; i++)
				ia->alive[i] = ib->alive[i] = 0;
		/* the lowest ice centres are at y = 0.045 m, x, z = +-0.005 m */
		float y = 0.045f - 0.8f * wa->radius;
		add(wa, 0.005f, y, 0.005f, 0, 0, 0);
		add(wb, 0.005f, y, 0.005f, 0, 0, 0);
		struct thaw_water_stats sa, sb;
		CHECK_OK(thaw_water_step_ref(ia, wa, 0.5f, &sa, &err));
		CHECK_OK(thaw_water_step_ref(ib, wb, 0.5f, &sb, &err));
		fprintf(stderr,
			"drop 0.8 R under %s ice: coasted %u, y %.5f m (without coasting %.5f)\n",
			dead ? "melted" : "live", sa.coasted, wa->pos[1], wb->pos[1]);
		CHECK(wa->count == 1 && wb->count == 1);
		if (dead)
			CHECK(sa.coasted == 1 &&
			      wa->pos[1] == wa->work->base.bmin[1] + wa->work->base.wall_r0);
		else
			CHECK(sa.coasted == 0 && same_particle(wa, 0, wb, 0));
		thaw_water_free(wa);
		thaw_water_free(wb);
		fixture_ice_free(ia);
		fixture_ice_free(ib);
	}
}

/*
 * (4) Coasting moves particles through the sort, round after round: none
 * may be lost, doubled or changed.  Ice with wet faces drips, drops rain
 * on it, 4 substeps a call; the quanta (ice + particles) are constant.
 */
static void test_conservation(void)
{
	struct thaw_error err = {0};
	unsigned char fill[8 * 8 * 8] = {0};
	seed = 31u;
	for (int z = 2; z < 6; z++)
		for (int y = 1; y < 6; y++)
			for (int x = 2; x < 6; x++)
				fill[(z * 8 + y) * 8 + x] = fixture_uniform(&seed) > 0.15;
	float origin[3] = {-0.04f, -0.01f, -0.04f};
	struct thaw_ice *ice = fixture_ice(8, 8, 8, fill, 0.01f, origin, 263.15f);
	float v_d = thaw_thermal_melt_volume(ice);
	for (uint32_t i = 0; i < ice->count; i++)
		ice->water[i] = (float)(2.0 * fixture_uniform(&seed) * v_d);
	struct thaw_water *w = NULL;
	CHECK_OK(thaw_water_create(ice, &(struct thaw_water_params){.max_substeps = 4}, &w, &err));
	if (!w)
		return;
	/* above the ice (its top is at 5 cm), drops of V_d: R = 2.5 cm */
	cloud(w, 20, (const float[3]){-0.1f, 0.07f, -0.1f}, (const float[3]){0.1f, 0.15f, 0.1f});
	int64_t q0 = -1;
	uint32_t coasted = 0;
	for (int c = 0; c < 30; c++) {
		struct thaw_water_stats st;
		uint32_t before = w->count;
		CHECK_OK(thaw_water_step_ref(ice, w, 0.02f, &st, &err));
		CHECK(w->count == before + st.created - st.absorbed);
		int64_t q = fixture_quanta(w);
		if (c > 0)
			CHECK(q == q0);
		q0 = q;
		coasted += st.coasted;
		for (uint32_t p = 0; p < w->count; p++)
			CHECK(w->vq[p] > 0);
	}
	fprintf(stderr, "conservation: %u particles, %u coastings over 30 calls, quanta %lld\n",
		w->count, coasted, (long long)q0);
	CHECK(coasted > 0);
	thaw_water_free(w);
	fixture_ice_free(ice);
}

int main(void)
{
	test_params();
	test_lone_drop();
	test_no_overlap();
	test_blocked();
	test_conservation();
	return thaw_test_done();
}
