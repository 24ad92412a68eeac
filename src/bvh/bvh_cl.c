/*
 * src/bvh/bvh_cl.c — enqueue the LBVH build of cl/bvh.cl.
 *
 * One build is 1 + 3 * THAW_BVH_SORT_PASSES + 2 = 27 enqueues on the
 * in-order queue and no wait (up to 4M primitives, while a pass's digit
 * histogram is small enough for one scan launch, thaw_cl_scan_enqueue):
 * the queue's order is the only synchronisation the stages need, and
 * nothing is read back.  The triangle and the sphere build each have their
 * own scratch, so a frame's two builds neither wait for nor regrow each
 * other's buffers; they still run one after the other, in the order
 * enqueued, because the queue is in order.
 */
#include "bvh_private.h"

#include <stdlib.h>

extern const char thaw_bvh_cl_source[];

_Static_assert(THAW_BVH_SORT_WG == THAW_CL_LOCAL_SIZE, "the sort's work-groups are the launch's");

enum bvh_kernel { K_MORTON, K_COUNT, K_SCATTER, K_HIERARCHY, K_BOUNDS, K_KERNELS };

static const char *const kernel_names[K_KERNELS] = {
	[K_MORTON] = "bvh_morton",	   [K_COUNT] = "bvh_radix_count",
	[K_SCATTER] = "bvh_radix_scatter", [K_HIERARCHY] = "bvh_hierarchy",
	[K_BOUNDS] = "bvh_bounds",
};

/* One build's buffers, kept between frames. */
struct scratch {
	uint32_t cap;	     /* pairs the buffers below hold */
	cl_mem keys, vals;   /* Morton pairs, sorted in place */
	cl_mem tkeys, tvals; /* the sort's other half */
	cl_mem hist;	     /* THAW_BVH_RADIX * blocks */
	cl_mem parent;	     /* 2 cap - 1 */
	cl_mem visits;	     /* cap - 1 */
};

struct thaw_bvh_cl {
	struct thaw_cl *cl;
	cl_program prog;
	cl_kernel k[K_KERNELS];
	struct thaw_cl_scan *scan; /* of a sort pass's digit histogram */
	struct scratch s[2];	   /* indexed by THAW_BVH_PRIM_*; thaw_bvh_cl_sort uses [TRI] */
};

static uint32_t sort_blocks(uint32_t n)
{
	return (n + THAW_BVH_SORT_BLOCK - 1) / THAW_BVH_SORT_BLOCK;
}

static void release_scratch(struct scratch *sc)
{
	cl_mem *m[] = {&sc->keys, &sc->vals,   &sc->tkeys, &sc->tvals,
		       &sc->hist, &sc->parent, &sc->visits};
	for (size_t i = 0; i < sizeof(m) / sizeof(m[0]); i++) {
		if (*m[i])
			clReleaseMemObject(*m[i]);
		*m[i] = NULL;
	}
	sc->cap = 0;
}

/* Grow by a quarter beyond the request: marching-cubes triangle counts
 * drift from frame to frame and each regrowth reallocates everything.
 * Buffers still used by enqueued work are freed by CL once it completes. */
static enum thaw_status reserve(struct thaw_bvh_cl *bc, struct scratch *sc, uint32_t n,
				struct thaw_error *err)
{
	if (n <= sc->cap)
		return THAW_OK;
	release_scratch(sc);
	uint64_t want = (uint64_t)n + n / 4;
	uint32_t cap = want > THAW_BVH_MAX_PRIMS ? THAW_BVH_MAX_PRIMS : (uint32_t)want;
	cl_context ctx = thaw_cl_context(bc->cl);
	size_t u = sizeof(cl_uint);
	struct {
		cl_mem *m;
		size_t bytes;
	} want_bufs[] = {
		{&sc->keys, u * cap},
		{&sc->vals, u * cap},
		{&sc->tkeys, u * cap},
		{&sc->tvals, u * cap},
		{&sc->hist, u * THAW_BVH_RADIX * sort_blocks(cap)},
		{&sc->parent, u * (2 * (size_t)cap - 1)},
		{&sc->visits, u * cap},
	};
	for (size_t i = 0; i < sizeof(want_bufs) / sizeof(want_bufs[0]); i++) {
		cl_int rc;
		*want_bufs[i].m =
			clCreateBuffer(ctx, CL_MEM_READ_WRITE, want_bufs[i].bytes, NULL, &rc);
		if (rc != CL_SUCCESS) {
			release_scratch(sc);
			return thaw_cl_check(rc, "clCreateBuffer (bvh scratch)", err);
		}
	}
	sc->cap = cap;
	return THAW_OK;
}

enum thaw_status thaw_bvh_cl_create(struct thaw_cl *cl, struct thaw_bvh_cl **out,
				    struct thaw_error *err)
{
	*out = NULL;
	struct thaw_bvh_cl *bc = calloc(1, sizeof(*bc));
	if (!bc)
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "bvh: out of memory");
	bc->cl = cl;
	enum thaw_status st = thaw_cl_build(cl, thaw_bvh_cl_source, "bvh.cl", NULL, &bc->prog, err);
	if (st)
		goto err_build;
	st = thaw_cl_kernels(bc->prog, kernel_names, K_KERNELS, bc->k, err);
	if (st)
		goto err_kernels;
	st = thaw_cl_scan_create(cl, (size_t)THAW_BVH_RADIX * sort_blocks(THAW_BVH_MAX_PRIMS),
				 &bc->scan, err);
	if (st)
		goto err_scan;
	*out = bc;
	return THAW_OK;

err_scan:
	for (int i = 0; i < K_KERNELS; i++)
		clReleaseKernel(bc->k[i]);
err_kernels:
	clReleaseProgram(bc->prog);
err_build:
	free(bc);
	return st;
}

void thaw_bvh_cl_destroy(struct thaw_bvh_cl *bc)
{
	if (!bc)
		return;
	release_scratch(&bc->s[THAW_BVH_PRIM_TRI]);
	release_scratch(&bc->s[THAW_BVH_PRIM_SPHERE]);
	thaw_cl_scan_destroy(bc->scan);
	for (int i = 0; i < K_KERNELS; i++)
		clReleaseKernel(bc->k[i]);
	clReleaseProgram(bc->prog);
	free(bc);
}

/* Sort (keys, vals) with (tkeys, tvals) as the other half; an even number
 * of passes leaves the result where it started. */
static enum thaw_status sort_pairs(struct thaw_bvh_cl *bc, struct scratch *sc, cl_mem keys,
				   cl_mem vals, uint32_t n, struct thaw_error *err)
{
	cl_uint nn = n, blocks = sort_blocks(n);
	size_t items = (size_t)blocks * THAW_BVH_SORT_WG;
	cl_mem k2[2] = {keys, sc->tkeys}, v2[2] = {vals, sc->tvals};
	enum thaw_status st = THAW_OK;
	for (cl_uint pass = 0; pass < THAW_BVH_SORT_PASSES && !st; pass++) {
		cl_uint shift = pass * THAW_BVH_RADIX_BITS, i = pass & 1, o = !i;
		st = THAW_CL_LAUNCH(bc->cl, bc->k[K_COUNT], items, err, THAW_CL_ARG(k2[i]),
				    THAW_CL_ARG(nn), THAW_CL_ARG(shift), THAW_CL_ARG(sc->hist));
		if (!st)
			st = thaw_cl_scan_enqueue(bc->scan, sc->hist,
						  (size_t)THAW_BVH_RADIX * blocks, err);
		if (!st)
			st = THAW_CL_LAUNCH(bc->cl, bc->k[K_SCATTER], items, err,
					    THAW_CL_ARG(k2[i]), THAW_CL_ARG(v2[i]), THAW_CL_ARG(nn),
					    THAW_CL_ARG(shift), THAW_CL_ARG(sc->hist),
					    THAW_CL_ARG(k2[o]), THAW_CL_ARG(v2[o]));
	}
	return st;
}

enum thaw_status thaw_bvh_cl_sort(struct thaw_bvh_cl *bc, cl_mem keys, cl_mem vals, uint32_t n,
				  struct thaw_error *err)
{
	if (n > THAW_BVH_MAX_PRIMS)
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, NULL,
				      "bvh: %u pairs, at most %u", n, THAW_BVH_MAX_PRIMS);
	if (n < 2)
		return THAW_OK;
	struct scratch *sc = &bc->s[THAW_BVH_PRIM_TRI];
	enum thaw_status st = reserve(bc, sc, n, err);
	return st ? st : sort_pairs(bc, sc, keys, vals, n, err);
}

/* Both public builds: kind says what prims holds and picks the scratch. */
static enum thaw_status build(struct thaw_bvh_cl *bc, cl_mem prims, cl_uint kind, uint32_t count,
			      const float bmin[3], const float bmax[3], cl_mem nodes,
			      struct thaw_error *err)
{
	struct thaw_bvh_quant q;
	enum thaw_status st = thaw_bvh_setup(kind, count, bmin, bmax, &q, err);
	if (st || count == 0)
		return st;
	struct scratch *sc = &bc->s[kind];
	st = reserve(bc, sc, count, err);
	if (st)
		return st;
	cl_uint n = count;
	if (n > 1) {
		st = THAW_CL_LAUNCH(bc->cl, bc->k[K_MORTON], n, err, THAW_CL_ARG(prims),
				    THAW_CL_ARG(n), THAW_CL_ARG(kind), THAW_CL_ARG(q),
				    THAW_CL_ARG(sc->keys), THAW_CL_ARG(sc->vals));
		if (!st)
			st = sort_pairs(bc, sc, sc->keys, sc->vals, n, err);
		if (!st)
			st = THAW_CL_LAUNCH(bc->cl, bc->k[K_HIERARCHY], n, err,
					    THAW_CL_ARG(sc->keys), THAW_CL_ARG(sc->vals),
					    THAW_CL_ARG(n), THAW_CL_ARG(nodes),
					    THAW_CL_ARG(sc->parent), THAW_CL_ARG(sc->visits));
	}
	if (!st)
		st = THAW_CL_LAUNCH(bc->cl, bc->k[K_BOUNDS], n, err, THAW_CL_ARG(prims),
				    THAW_CL_ARG(n), THAW_CL_ARG(kind), THAW_CL_ARG(nodes),
				    THAW_CL_ARG(sc->parent), THAW_CL_ARG(sc->visits));
	return st;
}

enum thaw_status thaw_bvh_cl_build(struct thaw_bvh_cl *bc, cl_mem verts, uint32_t tri_count,
				   const float bmin[3], const float bmax[3], cl_mem nodes,
				   struct thaw_error *err)
{
	return build(bc, verts, THAW_BVH_PRIM_TRI, tri_count, bmin, bmax, nodes, err);
}

enum thaw_status thaw_bvh_cl_build_spheres(struct thaw_bvh_cl *bc, cl_mem spheres, uint32_t n,
					   const float bmin[3], const float bmax[3], cl_mem nodes,
					   struct thaw_error *err)
{
	return build(bc, spheres, THAW_BVH_PRIM_SPHERE, n, bmin, bmax, nodes, err);
}
