/*
 * test_water_cl.c — the CL path of the water stage against its C twin: a
 * block with holes, removed particles, wet faces and particles dropped on
 * it, over 40 calls on the thermal stage's buffers; water alone (a small
 * dam break) over 20 calls; and both with capped substeps, so that drops
 * coast; the water alone moves to a new CL context half way (a resume's
 * round trip through the host).  Each case runs with both pressure solvers, WCSPH and DFSPH
 * (water.solver = dfsph: its Jacobi iterations and the warm starts must
 * agree too).
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cltest.h"
#include "testutil.h"
#include "thaw/water.h"

#include "../src/water/water_fixture.h"
#include "../src/water/water_priv.h"

#define H     0.01f /* m */
#define CALLS 40
#define DT    0.005f /* s per call: 38 substeps */

/*
 * Both paths run the same float operations in the same order (one shared
 * header, neighbours sorted by tag, contraction off on both sides), and
 * the kernels are built with -cl-fp32-correctly-rounded-divide-sqrt where
 * the device offers it, as PoCL does: then they agree bit for bit and the
 * integers (particles, quanta) must be identical.  SPH is chaotic, so on a
 * device without IEEE divide and sqrt one ulp grows without bound; there
 * only the first call is compared, allowing a few ulps of the 0.1 m scene
 * (2^-20 m) amplified by the ~40 substeps of one call.
 */
#define POS_TOL_IEEE	   0.0
#define POS_TOL_FIRST_CALL (40.0 * 0x1p-20)

static unsigned seed = 777u;
static enum thaw_water_solver solver; /* the cases' pressure solver */
static const char *const solver_name[] = {"wcsph", "dfsph"};

/* DFSPH's warm starts (pi dt^2, pi_v dt) are state: equal bit for bit. */
static int same_warm_starts(const struct thaw_water *a, const struct thaw_water *b)
{
	if (solver != THAW_WATER_DFSPH)
		return 1;
	return a->count == b->count && a->dfsph_dt == b->dfsph_dt &&
	       memcmp(a->work->pi, b->work->pi, a->count * 4) == 0 &&
	       memcmp(a->work->pi_v, b->work->pi_v, a->count * 4) == 0;
}

static struct thaw_ice *make_ice(void)
{
	unsigned char fill[10 * 10 * 10] = {0};
	seed = 777u;
	for (int z = 2; z < 8; z++)
		for (int y = 2; y < 7; y++)
			for (int x = 2; x < 8; x++)
				fill[(z * 10 + y) * 10 + x] = fixture_uniform(&seed) > 0.1;
	float origin[3] = {-2 * H, -2 * H, -2 * H};
	struct thaw_ice *ice = fixture_ice(10, 10, 10, fill, H, origin, 263.15f);
	float v_d = thaw_thermal_melt_volume(ice);
	for (uint32_t i = 0; i < ice->count; i++) {
		ice->water[i] = (float)(1.5 * fixture_uniform(&seed) * v_d);
		if (fixture_uniform(&seed) < 0.04)
			ice->alive[i] = 0;
	}
	thaw_ice_update_neighbours(ice);
	return ice;
}

static int ieee_device(const struct thaw_cl *cl)
{
	cl_device_fp_config fp = 0;
	clGetDeviceInfo(thaw_cl_device(cl), CL_DEVICE_SINGLE_FP_CONFIG, sizeof(fp), &fp, NULL);
	return (fp & CL_FP_CORRECTLY_ROUNDED_DIVIDE_SQRT) != 0;
}

static double max_pos_diff(const struct thaw_water *a, const struct thaw_water *b)
{
	double d = 0.0;
	for (uint32_t i = 0; i < 3 * a->count && a->count == b->count; i++)
		d = fmax(d, fabs((double)a->pos[i] - b->pos[i]));
	return a->count == b->count ? d : INFINITY;
}

static void drop_particles(struct thaw_water *w)
{
	struct thaw_error err = {0};
	float p[3 * 16];
	seed = 4242u; /* the same drops for both paths */
	for (int i = 0; i < 16; i++) {
		p[3 * i] = (float)(0.06 * fixture_uniform(&seed));
		p[3 * i + 1] = (float)(0.06 + 0.03 * fixture_uniform(&seed));
		p[3 * i + 2] = (float)(0.06 * fixture_uniform(&seed));
	}
	CHECK_OK(thaw_water_add(w, 16, p, NULL, NULL, &err));
}

static void test_ice(struct thaw_cl *cl, int ieee)
{
	struct thaw_error err = {0};
	struct thaw_ice *ia = make_ice(), *ib = make_ice();
	struct thaw_water *wa = NULL, *wb = NULL;
	struct thaw_thermal_cl *tc = NULL;
	struct thaw_water_cl *wc = NULL;
	struct thaw_water_params prm = {.solver = solver};
	CHECK_OK(thaw_water_create(ia, &prm, &wa, &err));
	CHECK_OK(thaw_water_create(ib, &prm, &wb, &err));
	if (!wa || !wb)
		return;
	drop_particles(wa);
	drop_particles(wb);
	CHECK_OK(thaw_thermal_cl_create(cl, ib, &tc, &err));
	CHECK_OK(thaw_water_cl_create(cl, ib, thaw_thermal_cl_buffers(tc), wb, &wc, &err));
	if (!tc || !wc)
		return;
	int64_t total = -1;
	for (int c = 0; c < CALLS; c++) {
		struct thaw_water_stats sa, sb;
		CHECK_OK(thaw_water_step_ref(ia, wa, DT, &sa, &err));
		CHECK_OK(thaw_water_cl_step(wc, DT, &sb, &err));
		CHECK(sa.substeps == sb.substeps);
		if (ieee || c == 0) {
			CHECK(sa.iterations == sb.iterations && sa.iterations_v == sb.iterations_v);
			CHECK(sa.particles == sb.particles);
			CHECK(sa.created == sb.created && sa.absorbed == sb.absorbed);
		}
		if (c == 0) {
			CHECK_OK(thaw_water_cl_read(wc, wb, &err));
			CHECK(max_pos_diff(wa, wb) <= (ieee ? POS_TOL_IEEE : POS_TOL_FIRST_CALL));
		}
		/* the CL path's own bookkeeping is exact too */
		CHECK_OK(thaw_water_cl_read(wc, wb, &err));
		int64_t q = 0;
		for (uint32_t i = 0; i < wb->ice_count; i++)
			q += wb->ice_vq[i];
		for (uint32_t p = 0; p < wb->count; p++)
			q += wb->vq[p];
		if (c > 0)
			CHECK(q == total);
		total = q;
	}
	CHECK_OK(thaw_water_cl_read(wc, wb, &err));
	CHECK_OK(thaw_thermal_cl_read(tc, ib, &err));
	if (ieee) {
		CHECK(wa->count == wb->count);
		CHECK(memcmp(wa->ice_vq, wb->ice_vq, wa->ice_count * sizeof(int32_t)) == 0);
		CHECK(memcmp(ia->water, ib->water, ia->count * sizeof(float)) == 0);
		CHECK(wa->count == wb->count && memcmp(wa->vq, wb->vq, wa->count * 4) == 0);
		CHECK(max_pos_diff(wa, wb) <= POS_TOL_IEEE);
		CHECK(same_warm_starts(wa, wb));
	}
	uint32_t n = 0;
	cl_mem spheres = thaw_water_cl_spheres(wc, &n);
	CHECK(spheres != NULL && n == wb->count);
	if (n) {
		float *s = calloc(4 * (size_t)n, sizeof(float)),
		      *r = calloc(4 * (size_t)n, sizeof(float));
		clEnqueueReadBuffer(thaw_cl_queue(cl), spheres, CL_TRUE, 0, 16 * (size_t)n, s, 0,
				    NULL, NULL);
		thaw_water_spheres(wb, r, n);
		/* centres copied; radii from cbrt, which OpenCL allows 2 ulp */
		for (uint32_t i = 0; i < 4 * n; i++)
			CHECK_NEAR(s[i], r[i], 4.0 * 0x1p-24 * fabs(r[i]));
		free(s);
		free(r);
	}
	fprintf(stderr, "%s, ice: %u particles (C) / %u (CL), max position difference %.3g m\n",
		solver_name[solver], wa->count, wb->count, max_pos_diff(wa, wb));
	thaw_water_cl_destroy(wc);
	thaw_thermal_cl_destroy(tc);
	thaw_water_free(wa);
	thaw_water_free(wb);
	fixture_ice_free(ia);
	fixture_ice_free(ib);
}

/* A block of 8 x 8 x 4 at rest in a box xmax long: 0.1 m gives 90 grid
 * cells (a slot each), 20 m 16,670, more than WATER_GRID_SLACK times the
 * 1024-bucket table 256 particles get (hashed). */
static struct thaw_water *make_dam(float xmax)
{
	struct thaw_error err = {0};
	float dx = 0.005f;
	struct thaw_water *w = NULL;
	struct thaw_water_params p = {.solver = solver,
				      .particle_volume = dx * dx * dx,
				      .bounds_max = {xmax, 0.06f, 0.02f}};
	CHECK_OK(thaw_water_create(NULL, &p, &w, &err));
	float lo[3] = {0, 0, 0}, *pos = calloc(3 * 8 * 8 * 4, sizeof(float));
	int counts[3] = {8, 8, 4};
	uint32_t n = fixture_water_box(lo, counts, dx, pos);
	CHECK_OK(thaw_water_add(w, n, pos, NULL, NULL, &err));
	free(pos);
	return w;
}

static void test_water_alone(struct thaw_cl *cl, int ieee, float xmax)
{
	struct thaw_error err = {0};
	struct thaw_water *wa = make_dam(xmax), *wb = make_dam(xmax);
	struct thaw_water_cl *wc = NULL;
	CHECK_OK(thaw_water_cl_create(cl, NULL, NULL, wb, &wc, &err));
	if (!wc)
		return;
	for (int c = 0; c < 20; c++) {
		struct thaw_water_stats sa, sb;
		if (c == 10) {
			/* a resume's round trip: the device's state to the host
			 * (a state file's arrays) and into a new context; with
			 * DFSPH, warm starts that are not all zero */
			CHECK_OK(thaw_water_cl_read(wc, wb, &err));
			float pi_max = 0.0f;
			for (uint32_t i = 0; solver == THAW_WATER_DFSPH && i < wb->count; i++)
				pi_max = fmaxf(pi_max, wb->work->pi[i]);
			CHECK(solver != THAW_WATER_DFSPH || pi_max > 0.0f);
			thaw_water_cl_destroy(wc);
			wc = NULL;
			CHECK_OK(thaw_water_cl_create(cl, NULL, NULL, wb, &wc, &err));
			if (!wc)
				break;
		}
		CHECK_OK(thaw_water_step_ref(NULL, wa, DT, &sa, &err));
		CHECK_OK(thaw_water_cl_step(wc, DT, &sb, &err));
		if (ieee || c == 0)
			CHECK(sa.substeps == sb.substeps && sa.iterations == sb.iterations &&
			      sa.iterations_v == sb.iterations_v);
		if (c == 0) {
			CHECK_OK(thaw_water_cl_read(wc, wb, &err));
			CHECK(max_pos_diff(wa, wb) <= (ieee ? POS_TOL_IEEE : POS_TOL_FIRST_CALL));
		}
	}
	if (!wc)
		return;
	CHECK_OK(thaw_water_cl_read(wc, wb, &err));
	if (ieee)
		CHECK(max_pos_diff(wa, wb) <= POS_TOL_IEEE && same_warm_starts(wa, wb));
	fprintf(stderr, "%s, water alone in %g m: max position difference %.3g m\n",
		solver_name[solver], xmax, max_pos_diff(wa, wb));
	thaw_water_cl_destroy(wc);
	thaw_water_free(wa);
	thaw_water_free(wb);
}

/* Water alone (no ice) in p's box: n particles at pos, vel on both
 * paths, 20 calls of 10 ms; C and CL must agree bit for bit.  Returns the
 * drops coasted over the calls (C). */
static uint32_t coast_alone(struct thaw_cl *cl, int ieee, const struct thaw_water_params *p,
			    uint32_t n, const float *pos, const float *vel, const char *what)
{
	struct thaw_error err = {0};
	struct thaw_water *wa = NULL, *wb = NULL;
	struct thaw_water_cl *wc = NULL;
	uint32_t coasted = 0;
	CHECK_OK(thaw_water_create(NULL, p, &wa, &err));
	CHECK_OK(thaw_water_create(NULL, p, &wb, &err));
	if (!wa || !wb)
		goto out;
	CHECK_OK(thaw_water_add(wa, n, pos, vel, NULL, &err));
	CHECK_OK(thaw_water_add(wb, n, pos, vel, NULL, &err));
	CHECK_OK(thaw_water_cl_create(cl, NULL, NULL, wb, &wc, &err));
	if (!wc)
		goto out;
	for (int c = 0; c < 20; c++) {
		struct thaw_water_stats sa, sb;
		CHECK_OK(thaw_water_step_ref(NULL, wa, 0.01f, &sa, &err));
		CHECK_OK(thaw_water_cl_step(wc, 0.01f, &sb, &err));
		if (ieee || c == 0)
			CHECK(sa.coasted == sb.coasted && sa.coast_rounds == sb.coast_rounds);
		coasted += sa.coasted;
	}
	CHECK_OK(thaw_water_cl_read(wc, wb, &err));
	if (ieee)
		CHECK(max_pos_diff(wa, wb) <= POS_TOL_IEEE &&
		      memcmp(wa->vel, wb->vel, wa->count * 12) == 0 && same_warm_starts(wa, wb));
	fprintf(stderr,
		"%s, coast, %s: %u coastings over 20 calls, max position difference %.3g m\n",
		solver_name[solver], what, coasted, max_pos_diff(wa, wb));
out:
	thaw_water_cl_destroy(wc);
	thaw_water_free(wa);
	thaw_water_free(wb);
	return coasted;
}

/*
 * Coasting (shared/water_coast.h): the ice scene with its drops, but 4
 * substeps a call, so most of each call's 20 ms is spent coasting; and
 * drops alone in the air over 1-substep calls; clumps of drops in the air
 * (clusters).  The counts, the rounds and the state must agree bit for
 * bit, as for SPH.
 */
static void test_coast(struct thaw_cl *cl, int ieee)
{
	struct thaw_error err = {0};
	struct thaw_ice *ia = make_ice(), *ib = make_ice();
	struct thaw_water *wa = NULL, *wb = NULL;
	struct thaw_thermal_cl *tc = NULL;
	struct thaw_water_cl *wc = NULL;
	struct thaw_water_params p = {.solver = solver, .max_substeps = 4};
	CHECK_OK(thaw_water_create(ia, &p, &wa, &err));
	CHECK_OK(thaw_water_create(ib, &p, &wb, &err));
	if (!wa || !wb)
		return;
	drop_particles(wa);
	drop_particles(wb);
	/* and 8 drops of V_d (R = 2.5 cm) on a ring 7 cm apart, 15 cm up:
	 * isolated, they fall beside the block and onto it */
	float ring[3 * 8];
	for (int i = 0; i < 8; i++) {
		ring[3 * i] = 0.03f + 0.09f * cosf(0.785398f * i);
		ring[3 * i + 1] = 0.15f;
		ring[3 * i + 2] = 0.03f + 0.09f * sinf(0.785398f * i);
	}
	CHECK_OK(thaw_water_add(wa, 8, ring, NULL, NULL, &err));
	CHECK_OK(thaw_water_add(wb, 8, ring, NULL, NULL, &err));
	CHECK_OK(thaw_thermal_cl_create(cl, ib, &tc, &err));
	CHECK_OK(thaw_water_cl_create(cl, ib, thaw_thermal_cl_buffers(tc), wb, &wc, &err));
	if (!tc || !wc)
		return;
	uint32_t coasted = 0;
	int rounds = 0;
	for (int c = 0; c < 30; c++) {
		struct thaw_water_stats sa, sb;
		CHECK_OK(thaw_water_step_ref(ia, wa, 0.02f, &sa, &err));
		CHECK_OK(thaw_water_cl_step(wc, 0.02f, &sb, &err));
		if (ieee || c == 0) {
			CHECK(sa.particles == sb.particles && sa.created == sb.created);
			CHECK(sa.coasted == sb.coasted && sa.coast_rounds == sb.coast_rounds);
		}
		if (c == 0) {
			CHECK_OK(thaw_water_cl_read(wc, wb, &err));
			CHECK(max_pos_diff(wa, wb) <= (ieee ? POS_TOL_IEEE : POS_TOL_FIRST_CALL));
		}
		coasted += sa.coasted;
		rounds += sa.coast_rounds;
	}
	CHECK_OK(thaw_water_cl_read(wc, wb, &err));
	if (ieee) {
		CHECK(wa->count == wb->count && memcmp(wa->vq, wb->vq, wa->count * 4) == 0);
		CHECK(memcmp(wa->vel, wb->vel, wa->count * 12) == 0);
		CHECK(max_pos_diff(wa, wb) <= POS_TOL_IEEE);
		CHECK(same_warm_starts(wa, wb));
	}
	/* the case is not empty: drops did coast, over several rounds */
	CHECK(coasted > 0 && rounds > 30);
	fprintf(stderr,
		"%s, coast, ice: %u coastings in %d rounds over 30 calls, %u particles, max "
		"position difference %.3g m\n",
		solver_name[solver], coasted, rounds, wa->count, max_pos_diff(wa, wb));
	thaw_water_cl_destroy(wc);
	thaw_thermal_cl_destroy(tc);
	thaw_water_free(wa);
	thaw_water_free(wb);
	fixture_ice_free(ia);
	fixture_ice_free(ib);

	/* the dam's box with 16 drops above the water, 1 substep a call */
	p = (struct thaw_water_params){.solver = solver,
				       .particle_volume = 0.005f * 0.005f * 0.005f,
				       .bounds_max = {0.1f, 0.06f, 0.02f},
				       .sound_speed = 20.0f,
				       .max_substeps = 1};
	float pos[3 * 16], vel[3 * 16];
	seed = 99u;
	for (int i = 0; i < 16; i++) {
		pos[3 * i] = (float)(0.01 + 0.08 * fixture_uniform(&seed));
		pos[3 * i + 1] = (float)(0.02 + 0.035 * fixture_uniform(&seed));
		pos[3 * i + 2] = (float)(0.005 + 0.01 * fixture_uniform(&seed));
		for (int a = 0; a < 3; a++)
			vel[3 * i + a] = (float)(fixture_uniform(&seed) - 0.5);
	}
	CHECK(coast_alone(cl, ieee, &p, 16, pos, vel, "air") > 0);

	/* clusters: three clumps of 2 x 2 drops 6 mm apart (R = 12 mm), each
	 * thrown its own way, no drop alone: what coasts, coasts as a cluster
	 * (the sums' integer atomics, the labels' passes) */
	seed = 7u;
	for (int c = 0; c < 3; c++) {
		float u[3];
		for (int a = 0; a < 3; a++)
			u[a] = (float)(fixture_uniform(&seed) - 0.5);
		u[2] *= 0.1f;
		for (int i = 0; i < 4; i++) {
			int j = 4 * c + i;
			pos[3 * j] = 0.02f + 0.03f * (float)c + 0.006f * (float)(i & 1);
			pos[3 * j + 1] = 0.035f + 0.006f * (float)(i >> 1);
			pos[3 * j + 2] = 0.01f;
			for (int a = 0; a < 3; a++)
				vel[3 * j + a] =
					u[a] + (float)(0.02 * (fixture_uniform(&seed) - 0.5));
		}
	}
	CHECK(coast_alone(cl, ieee, &p, 12, pos, vel, "clusters") >= 12);
}

/*
 * The neighbour lists outgrow their first size: 1152 particles (more than
 * the first 1024 slots) packed at 0.8 dx, so a particle has about twice
 * the 64 neighbours the first stride holds.  DFSPH's paths redo the
 * density pass with longer lists; WCSPH's C twin walks the grid for a
 * list that did not fit and grows them for the next substep (its CL path
 * always walks the grid).  Either way the paths must agree, with the C
 * twin's passes split over the threads (more than WATER_PAR_MIN).
 */
static void test_lists(struct thaw_cl *cl, int ieee)
{
	struct thaw_error err = {0};
	float dx = 0.005f;
	struct thaw_water_params p = {.solver = solver,
				      .particle_volume = dx * dx * dx,
				      .bounds_max = {0.08f, 0.08f, 0.08f}};
	struct thaw_water *wa = NULL, *wb = NULL;
	struct thaw_water_cl *wc = NULL;
	CHECK_OK(thaw_water_create(NULL, &p, &wa, &err));
	CHECK_OK(thaw_water_create(NULL, &p, &wb, &err));
	if (!wa || !wb)
		return;
	float lo[3] = {0.01f, 0, 0.01f}, *pos = calloc(3 * 12 * 8 * 12, sizeof(float));
	int counts[3] = {12, 8, 12};
	uint32_t n = fixture_water_box(lo, counts, 0.8f * dx, pos);
	CHECK_OK(thaw_water_add(wa, n, pos, NULL, NULL, &err));
	CHECK_OK(thaw_water_add(wb, n, pos, NULL, NULL, &err));
	free(pos);
	CHECK_OK(thaw_water_cl_create(cl, NULL, NULL, wb, &wc, &err));
	if (!wc)
		return;
	for (int c = 0; c < 4; c++) {
		struct thaw_water_stats sa, sb;
		CHECK_OK(thaw_water_step_ref(NULL, wa, DT, &sa, &err));
		CHECK_OK(thaw_water_cl_step(wc, DT, &sb, &err));
		if (ieee || c == 0)
			CHECK(sa.substeps == sb.substeps && sa.iterations == sb.iterations &&
			      sa.iterations_v == sb.iterations_v);
	}
	CHECK_OK(thaw_water_cl_read(wc, wb, &err));
	/* the case is not empty: the C twin's lists grew both ways */
	CHECK(wa->work->stride > 64 && wa->work->list_slots > 1024);
	if (ieee)
		CHECK(max_pos_diff(wa, wb) <= POS_TOL_IEEE && same_warm_starts(wa, wb));
	fprintf(stderr,
		"%s, lists grown to %u entries for %u slots: %u particles, max position "
		"difference %.3g m\n",
		solver_name[solver], wa->work->stride, wa->work->list_slots, wa->count,
		max_pos_diff(wa, wb));
	thaw_water_cl_destroy(wc);
	thaw_water_free(wa);
	thaw_water_free(wb);
}

int main(void)
{
	struct thaw_cl *cl = thaw_test_cl();
	if (!cl)
		return thaw_test_done();
	int ieee = ieee_device(cl);
	fprintf(stderr, "%s, correctly rounded divide/sqrt: %s\n", thaw_cl_describe(cl),
		ieee ? "yes" : "no");
	for (int s = THAW_WATER_WCSPH; s <= THAW_WATER_DFSPH; s++) {
		solver = (enum thaw_water_solver)s;
		test_ice(cl, ieee);
		test_water_alone(cl, ieee, 0.1f);
		test_water_alone(cl, ieee, 20.0f);
		test_coast(cl, ieee);
		test_lists(cl, ieee);
	}
	thaw_water_cl_destroy(NULL);
	thaw_cl_destroy(cl);
	return thaw_test_done();
}
