/*
 * tests/test_bvh_cl.c — the OpenCL LBVH against the C twin, over triangles
 * and over spheres.
 *
 * Nodes are compared bit for bit (tolerance 0): codes and boxes are built
 * only from correctly rounded +, -, * and ordered min/max, with no divide in
 * a kernel and FP_CONTRACT off, so any difference is a bug, not rounding.
 * The sort is compared with the C sort on all-equal, all-distinct and tied
 * keys, including sizes around the sort's block of THAW_BVH_SORT_BLOCK.
 * A triangle and a sphere build enqueued back to back on one builder, as a
 * frame does, must each still equal its C twin.
 */
#include "thaw/bvh.h"

#include <stdlib.h>
#include <string.h>

#include "cltest.h"
#include "testutil.h"

static uint64_t rng_state = 0x2545f4914f6cdd1dull;

static float frand(void) /* [0, 1) */
{
	rng_state ^= rng_state << 13;
	rng_state ^= rng_state >> 7;
	rng_state ^= rng_state << 17;
	return (float)(rng_state >> 40) / (float)(1 << 24);
}

/* n triangles in the unit cube; centres > 0 makes them share that many box
 * centres (equal Morton codes). */
static float *make_soup(uint32_t n, uint32_t centres)
{
	float *v = calloc((size_t)n * THAW_BVH_TRI_FLOATS + 1, sizeof(float));
	float size = 0.5f / cbrtf((float)n), c[3] = {0};
	for (uint32_t i = 0; v && i < n; i++) {
		float *t = v + (size_t)i * THAW_BVH_TRI_FLOATS;
		if (centres) {
			uint64_t keep = rng_state;
			rng_state = 0x9e3779b97f4a7c15ull * (1 + i % centres);
			for (int a = 0; a < 3; a++)
				c[a] = 0.1f + 0.8f * frand();
			rng_state = keep;
			for (int a = 0; a < 3; a++) {
				t[a] = c[a] - 0.01f;
				t[THAW_BVH_VERTEX_FLOATS + a] = c[a] + 0.01f;
				float jitter = 0.018f * (frand() - 0.5f);
				t[2 * THAW_BVH_VERTEX_FLOATS + a] = c[a] + jitter;
			}
			continue;
		}
		for (int a = 0; a < 3; a++)
			c[a] = 0.1f + 0.8f * frand();
		for (int k = 0; k < 3; k++)
			for (int a = 0; a < 3; a++)
				t[k * THAW_BVH_VERTEX_FLOATS + a] = c[a] + size * (frand() - 0.5f);
	}
	return v;
}

struct ctx {
	struct thaw_cl *cl;
	struct thaw_bvh_cl *bc;
	cl_context c;
	cl_command_queue q;
};

static cl_mem upload(struct ctx *x, const void *data, size_t bytes)
{
	cl_int rc;
	cl_mem m = clCreateBuffer(x->c, CL_MEM_READ_WRITE | CL_MEM_COPY_HOST_PTR, bytes,
				  (void *)data, &rc);
	CHECK(rc == CL_SUCCESS);
	return m;
}

/* One CL build beside one C build of the same soup; the CL nodes buffer has
 * one sentinel node past the end that must stay untouched. */
static void compare_build(struct ctx *x, uint32_t n, uint32_t centres)
{
	float *v = make_soup(n, centres);
	const float lo[3] = {0, 0, 0}, hi[3] = {1, 1, 1};
	uint32_t nn = thaw_bvh_node_count(n);
	struct thaw_bvh_node *ref = calloc(nn + 1, sizeof(*ref));
	struct thaw_bvh_node *got = calloc(nn + 1, sizeof(*got));
	memset(got, 0xa5, (nn + 1) * sizeof(*got));
	struct thaw_error err = {0};
	CHECK(thaw_bvh_build_ref(v, n, lo, hi, ref, &err) == THAW_OK);

	cl_mem vm = upload(x, v, (size_t)n * THAW_BVH_TRI_FLOATS * sizeof(float) + sizeof(float));
	cl_mem nm = upload(x, got, (nn + 1) * sizeof(*got));
	CHECK(thaw_bvh_cl_build(x->bc, vm, n, lo, hi, nm, &err) == THAW_OK);
	CHECK(clEnqueueReadBuffer(x->q, nm, CL_TRUE, 0, (nn + 1) * sizeof(*got), got, 0, NULL,
				  NULL) == CL_SUCCESS);
	uint32_t diff = 0;
	for (uint32_t i = 0; i < nn; i++)
		diff += memcmp(&ref[i], &got[i], sizeof(*got)) != 0;
	if (diff)
		fprintf(stderr, "n = %u (centres %u): %u of %u nodes differ\n", n, centres, diff,
			nn);
	CHECK(diff == 0);
	struct thaw_bvh_node sentinel;
	memset(&sentinel, 0xa5, sizeof(sentinel));
	CHECK(memcmp(&got[nn], &sentinel, sizeof(sentinel)) == 0);
	clReleaseMemObject(vm);
	clReleaseMemObject(nm);
	free(ref);
	free(got);
	free(v);
}

static void compare_sort(struct ctx *x, uint32_t n, int kind)
{
	uint32_t *k = malloc(sizeof(uint32_t) * n), *v = malloc(sizeof(uint32_t) * n);
	uint32_t *gk = malloc(sizeof(uint32_t) * n), *gv = malloc(sizeof(uint32_t) * n);
	for (uint32_t i = 0; i < n; i++) {
		if (kind == 0)
			k[i] = 0x2aaaaaaau; /* all equal */
		else if (kind == 1)
			k[i] = i * 2654435761u; /* odd multiplier: a permutation, all distinct */
		else				/* 128 distinct values: long runs of ties */
			k[i] = (uint32_t)(frand() * 16) << 28 | (uint32_t)(frand() * 8) << 9;
		v[i] = i;
	}
	cl_mem km = upload(x, k, sizeof(uint32_t) * n), vm = upload(x, v, sizeof(uint32_t) * n);
	struct thaw_error err = {0};
	CHECK(thaw_bvh_sort_ref(k, v, n, &err) == THAW_OK);
	CHECK(thaw_bvh_cl_sort(x->bc, km, vm, n, &err) == THAW_OK);
	CHECK(clEnqueueReadBuffer(x->q, km, CL_FALSE, 0, sizeof(uint32_t) * n, gk, 0, NULL, NULL) ==
	      CL_SUCCESS);
	CHECK(clEnqueueReadBuffer(x->q, vm, CL_TRUE, 0, sizeof(uint32_t) * n, gv, 0, NULL, NULL) ==
	      CL_SUCCESS);
	uint32_t bad = 0;
	for (uint32_t i = 0; i < n; i++)
		bad += gk[i] != k[i] || gv[i] != v[i] || (i && k[i - 1] > k[i]);
	if (bad)
		fprintf(stderr, "sort n = %u kind %d: %u entries wrong\n", n, kind, bad);
	CHECK(bad == 0);
	clReleaseMemObject(km);
	clReleaseMemObject(vm);
	free(k);
	free(v);
	free(gk);
	free(gv);
}

/* n spheres in the unit cube, radii up to a cell; centres > 0 makes them
 * share that many centres. */
static float *make_spheres(uint32_t n, uint32_t centres)
{
	float *s = calloc(4 * (size_t)n + 1, sizeof(float));
	float rmax = 0.5f / cbrtf((float)n);
	for (uint32_t i = 0; s && i < n; i++) {
		uint64_t keep = rng_state;
		if (centres)
			rng_state = 0x9e3779b97f4a7c15ull * (1 + i % centres);
		for (int a = 0; a < 3; a++)
			s[4 * i + a] = 0.1f + 0.8f * frand();
		if (centres)
			rng_state = keep;
		s[4 * i + 3] = rmax * frand();
	}
	return s;
}

/* Enqueue one CL build of n primitives (spheres or triangles) into a fresh
 * nodes buffer with a sentinel node past the end; p->ref gets the C nodes. */
struct pending {
	uint32_t n, nn;
	float *prims;
	cl_mem pm, nm;
	struct thaw_bvh_node *ref, *got;
	const char *what;
};

static void enqueue_build(struct ctx *x, struct pending *p, int spheres, uint32_t n,
			  uint32_t centres)
{
	const float lo[3] = {0, 0, 0}, hi[3] = {1, 1, 1};
	struct thaw_error err = {0};
	p->n = n;
	p->nn = thaw_bvh_node_count(n);
	p->what = spheres ? "spheres" : "triangles";
	p->prims = spheres ? make_spheres(n, centres) : make_soup(n, centres);
	p->ref = calloc(p->nn + 1, sizeof(*p->ref));
	p->got = calloc(p->nn + 1, sizeof(*p->got));
	memset(p->got, 0xa5, (p->nn + 1) * sizeof(*p->got));
	size_t floats = spheres ? 4 : THAW_BVH_TRI_FLOATS;
	CHECK((spheres ? thaw_bvh_build_spheres_ref(p->prims, n, lo, hi, p->ref, &err)
		       : thaw_bvh_build_ref(p->prims, n, lo, hi, p->ref, &err)) == THAW_OK);
	p->pm = upload(x, p->prims, (size_t)n * floats * sizeof(float) + sizeof(float));
	p->nm = upload(x, p->got, (p->nn + 1) * sizeof(*p->got));
	CHECK((spheres ? thaw_bvh_cl_build_spheres(x->bc, p->pm, n, lo, hi, p->nm, &err)
		       : thaw_bvh_cl_build(x->bc, p->pm, n, lo, hi, p->nm, &err)) == THAW_OK);
}

/* Read back and compare bit for bit; frees everything. */
static void finish_build(struct ctx *x, struct pending *p)
{
	CHECK(clEnqueueReadBuffer(x->q, p->nm, CL_TRUE, 0, (p->nn + 1) * sizeof(*p->got), p->got, 0,
				  NULL, NULL) == CL_SUCCESS);
	uint32_t diff = 0;
	for (uint32_t i = 0; i < p->nn; i++)
		diff += memcmp(&p->ref[i], &p->got[i], sizeof(*p->got)) != 0;
	if (diff)
		fprintf(stderr, "%u %s: %u of %u nodes differ\n", p->n, p->what, diff, p->nn);
	CHECK(diff == 0);
	struct thaw_bvh_node sentinel;
	memset(&sentinel, 0xa5, sizeof(sentinel));
	CHECK(memcmp(&p->got[p->nn], &sentinel, sizeof(sentinel)) == 0);
	clReleaseMemObject(p->pm);
	clReleaseMemObject(p->nm);
	free(p->ref);
	free(p->got);
	free(p->prims);
}

static void compare_spheres(struct ctx *x, uint32_t n, uint32_t centres)
{
	struct pending p;
	enqueue_build(x, &p, 1, n, centres);
	finish_build(x, &p);
}

/* One frame: triangles then spheres (and the reverse), enqueued back to back
 * with no wait, sizes chosen so each build regrows its own scratch. */
static void compare_same_frame(struct ctx *x, uint32_t tris, uint32_t spheres)
{
	struct pending a, b;
	enqueue_build(x, &a, 0, tris, 0);
	enqueue_build(x, &b, 1, spheres, 0);
	finish_build(x, &a);
	finish_build(x, &b);
	enqueue_build(x, &b, 1, tris, 0);
	enqueue_build(x, &a, 0, spheres, 0);
	finish_build(x, &b);
	finish_build(x, &a);
}

int main(void)
{
	struct ctx x = {0};
	struct thaw_error err = {0};
	x.cl = thaw_test_cl();
	if (!x.cl)
		return thaw_test_done();
	fprintf(stderr, "OpenCL: %s\n", thaw_cl_describe(x.cl));
	x.c = thaw_cl_context(x.cl);
	x.q = thaw_cl_queue(x.cl);
	enum thaw_status st = thaw_bvh_cl_create(x.cl, &x.bc, &err);
	CHECK(st == THAW_OK);
	if (st) {
		thaw_error_print(&err, stderr);
		thaw_cl_destroy(x.cl);
		return thaw_test_done();
	}

	const uint32_t sort_sizes[] = {2, 3, 1023, 1024, 1025, 5000, 100000};
	for (size_t s = 0; s < sizeof(sort_sizes) / sizeof(sort_sizes[0]); s++)
		for (int kind = 0; kind < 3; kind++)
			compare_sort(&x, sort_sizes[s], kind);

	/* Sizes shrink and grow on one builder: scratch kept between frames. */
	const uint32_t sizes[] = {1, 2, 3, 63, 64, 65, 1000, 100000, 1025, 7, 4097, 65536};
	for (size_t s = 0; s < sizeof(sizes) / sizeof(sizes[0]); s++)
		compare_build(&x, sizes[s], 0);
	compare_build(&x, 2, 1);
	compare_build(&x, 3000, 1);
	compare_build(&x, 20000, 45);

	/* Spheres: 1 to 100 000, shrinking and growing, and shared centres. */
	const uint32_t sphere_sizes[] = {1, 2, 3, 63, 64, 65, 1000, 4097, 100000, 7, 65536};
	for (size_t s = 0; s < sizeof(sphere_sizes) / sizeof(sphere_sizes[0]); s++)
		compare_spheres(&x, sphere_sizes[s], 0);
	compare_spheres(&x, 2, 1);
	compare_spheres(&x, 3000, 1);
	compare_spheres(&x, 20000, 45);
	compare_same_frame(&x, 30000, 12000);
	compare_same_frame(&x, 1, 50000);

	/* Same argument check as the C path; n = 0 enqueues nothing. */
	const float lo[3] = {0, 0, 0}, hi[3] = {1, NAN, 1};
	CHECK(thaw_bvh_cl_build(x.bc, NULL, 10, lo, hi, NULL, &err) == THAW_ERR_RANGE);
	CHECK(thaw_bvh_cl_build(x.bc, NULL, 0, lo, lo, NULL, &err) == THAW_OK);
	CHECK(thaw_bvh_cl_build_spheres(x.bc, NULL, 10, lo, hi, NULL, &err) == THAW_ERR_RANGE);
	CHECK(thaw_bvh_cl_build_spheres(x.bc, NULL, THAW_BVH_MAX_PRIMS + 1, lo, lo, NULL, &err) ==
	      THAW_ERR_RANGE);
	CHECK(thaw_bvh_cl_build_spheres(x.bc, NULL, 0, lo, lo, NULL, &err) == THAW_OK);

	thaw_bvh_cl_destroy(x.bc);
	thaw_bvh_cl_destroy(NULL);
	thaw_cl_destroy(x.cl);
	return thaw_test_done();
}
