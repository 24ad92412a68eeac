/*
 * src/bvh/bvh_ref.c — the C twin of cl/bvh.cl: the same shared functions
 * looped over on one core, with a plain LSD radix sort, for triangles and
 * for spheres alike.
 */
#include "bvh_private.h"

#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

/* The GLSL tracer reads nodes as std430 { vec3; int; vec3; int; }. */
_Static_assert(sizeof(struct thaw_bvh_node) == 32, "struct thaw_bvh_node must stay 32 bytes");
_Static_assert(offsetof(struct thaw_bvh_node, bmax) == 16, "bmax starts the second vec4");

uint32_t thaw_bvh_node_count(uint32_t tri_count)
{
	return tri_count > 1 ? tri_count - 1 : tri_count;
}

const char *thaw_bvh_prim_name(uint32_t kind)
{
	return kind == THAW_BVH_PRIM_SPHERE ? "spheres" : "triangles";
}

enum thaw_status thaw_bvh_setup(uint32_t kind, uint32_t count, const float bmin[3],
				const float bmax[3], struct thaw_bvh_quant *q,
				struct thaw_error *err)
{
	if (count > THAW_BVH_MAX_PRIMS)
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, NULL,
				      "bvh: %u %s, at most %u", count, thaw_bvh_prim_name(kind),
				      THAW_BVH_MAX_PRIMS);
	for (int a = 0; a < 3; a++)
		if (!isfinite(bmin[a]) || !isfinite(bmax[a]) || !(bmin[a] <= bmax[a]))
			return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, NULL,
					      "bvh: bounds axis %d is [%g, %g]", a, bmin[a],
					      bmax[a]);
	*q = thaw_bvh_quant_setup(bmin, bmax);
	return THAW_OK;
}

/* 8-bit digits: a counting sort per byte is stable, so the order equals the
 * OpenCL sort's (ascending key, then input order) whatever its digit width. */
static void radix_sort(uint32_t *keys, uint32_t *vals, uint32_t *tk, uint32_t *tv, uint32_t n)
{
	for (uint32_t shift = 0; shift < 32; shift += 8) {
		uint32_t count[256] = {0};
		for (uint32_t i = 0; i < n; i++)
			count[(keys[i] >> shift) & 255]++;
		if (count[(keys[0] >> shift) & 255] == n)
			continue; /* one digit value: the pass would be the identity */
		uint32_t run = 0;
		for (int d = 0; d < 256; d++) {
			uint32_t c = count[d];
			count[d] = run;
			run += c;
		}
		for (uint32_t i = 0; i < n; i++) {
			uint32_t pos = count[(keys[i] >> shift) & 255]++;
			tk[pos] = keys[i];
			tv[pos] = vals[i];
		}
		memcpy(keys, tk, n * sizeof(*keys));
		memcpy(vals, tv, n * sizeof(*vals));
	}
}

enum thaw_status thaw_bvh_sort_ref(uint32_t *keys, uint32_t *vals, uint32_t n,
				   struct thaw_error *err)
{
	if (n < 2)
		return THAW_OK;
	uint32_t *tmp = malloc(2 * (size_t)n * sizeof(*tmp));
	if (!tmp)
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "bvh: sort scratch");
	radix_sort(keys, vals, tmp, tmp + n, n);
	free(tmp);
	return THAW_OK;
}

/* Both public builds: kind says what prims holds. */
static enum thaw_status build(const float *prims, uint32_t kind, uint32_t count,
			      const float bmin[3], const float bmax[3], struct thaw_bvh_node *nodes,
			      struct thaw_error *err)
{
	struct thaw_bvh_quant q;
	enum thaw_status st = thaw_bvh_setup(kind, count, bmin, bmax, &q, err);
	if (st)
		return st;
	int n = (int)count;
	if (n == 0)
		return THAW_OK;
	if (n == 1) {
		thaw_bvh_single_node(nodes, prims, kind);
		return THAW_OK;
	}
	/* keys, vals, two sort temporaries, visits (n-1), parents (2n-1). */
	uint32_t *mem = malloc((size_t)(7 * n - 2) * sizeof(*mem));
	if (!mem)
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL,
				      "bvh: scratch for %d %s", n, thaw_bvh_prim_name(kind));
	uint32_t *keys = mem, *vals = keys + n, *tk = vals + n, *tv = tk + n;
	uint32_t *visits = tv + n;
	int32_t *parent = (int32_t *)(visits + n - 1);

	for (int i = 0; i < n; i++) { /* 4.1.1 */
		keys[i] = thaw_bvh_prim_morton(prims, kind, (uint32_t)i, q);
		vals[i] = (uint32_t)i;
	}
	radix_sort(keys, vals, tk, tv, (uint32_t)n); /* 4.1.2 */
	for (int i = 0; i < n - 1; i++)		     /* 4.1.3-4.1.5, Karras */
		thaw_bvh_emit_node(keys, vals, n, i, nodes, parent, visits);
	for (int pos = 0; pos < n; pos++)
		thaw_bvh_climb(nodes, prims, kind, parent, visits, n, pos);
	free(mem);
	return THAW_OK;
}

enum thaw_status thaw_bvh_build_ref(const float *verts, uint32_t tri_count, const float bmin[3],
				    const float bmax[3], struct thaw_bvh_node *nodes,
				    struct thaw_error *err)
{
	return build(verts, THAW_BVH_PRIM_TRI, tri_count, bmin, bmax, nodes, err);
}

enum thaw_status thaw_bvh_build_spheres_ref(const float *spheres, uint32_t n, const float bmin[3],
					    const float bmax[3], struct thaw_bvh_node *nodes,
					    struct thaw_error *err)
{
	return build(spheres, THAW_BVH_PRIM_SPHERE, n, bmin, bmax, nodes, err);
}
