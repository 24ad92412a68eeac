/*
 * cl/shared/bvh.h — the per-element maths of the LBVH build (thesis 4.1),
 * written once for cl/bvh.cl and src/bvh/bvh_ref.c.  Rays are the tracers'
 * business (shaders/trace.comp and its C twin src/trace/trace_ref.c).
 *
 * One build serves two kinds of primitive (enum-like THAW_BVH_PRIM_*): the
 * triangles of the ice mesh and the spheres of the water particles (thesis
 * 5.5).  Only thaw_bvh_prim_box and thaw_bvh_prim_centroid look at a
 * primitive; every later step sees boxes and codes alone.
 *
 * Sorted order: keys[] are the Morton codes sorted ascending, vals[] the
 * primitive indices in the same order ("positions" below index these arrays).
 * Internal node i (0 <= i < n-1) is found from the common prefixes of keys
 * alone (Karras 2012); a child < 0 names primitive ~child.
 *
 * Every float step on the device that decides a code or a box is a single
 * correctly rounded add, subtract or multiply (the one divide is in the
 * host-side thaw_bvh_quant_setup; nothing forms a contractible a*b+c), and
 * minima are taken in a fixed order, so the C and OpenCL paths produce
 * bit-identical nodes.
 */
#ifndef THAW_CL_SHARED_BVH_H
#define THAW_CL_SHARED_BVH_H

#include "kfn.h"

#ifndef __OPENCL_VERSION__
#include <stddef.h>
#endif

#define THAW_BVH_VERTEX_FLOATS 6 /* px py pz nx ny nz */
#define THAW_BVH_TRI_FLOATS    (3 * THAW_BVH_VERTEX_FLOATS)
#define THAW_BVH_SPHERE_FLOATS 4  /* centre x y z, radius (m) */
#define THAW_BVH_MORTON_BITS   10 /* k of thesis 4.1.1, per axis: 30-bit codes */
#define THAW_BVH_MORTON_CELLS  (1 << THAW_BVH_MORTON_BITS)
/* Node indices, ~primitive and the range search's i + lmax*d stay in int32. */
#define THAW_BVH_MAX_PRIMS (1u << 28)
#define THAW_BVH_MAX_TRIS  THAW_BVH_MAX_PRIMS

/* What the leaves are; a kernel argument, so one program builds both. */
#define THAW_BVH_PRIM_TRI    0u /* THAW_BVH_TRI_FLOATS per triangle */
#define THAW_BVH_PRIM_SPHERE 1u /* THAW_BVH_SPHERE_FLOATS per sphere */

/* Radix sort (thesis 4.1.2): 4-bit digits, 8 passes cover 32 bits. */
#define THAW_BVH_RADIX_BITS  4
#define THAW_BVH_RADIX	     (1 << THAW_BVH_RADIX_BITS)
#define THAW_BVH_SORT_PASSES 8
#define THAW_BVH_SORT_WG     64 /* work-items per sort work-group */
#define THAW_BVH_SORT_ITEMS  64 /* consecutive keys per work-item */
#define THAW_BVH_SORT_BLOCK  (THAW_BVH_SORT_WG * THAW_BVH_SORT_ITEMS)

/* 32 bytes; std430 reads it as { vec3 bmin; int left; vec3 bmax; int right; }. */
struct thaw_bvh_node {
	float bmin[3];
	thaw_i32 left; /* >= 0: internal node, < 0: primitive ~left */
	float bmax[3];
	thaw_i32 right;
};

/* Quantization of centroids into the scene bounds (thesis 4.1.1). */
struct thaw_bvh_quant {
	float lo[3];
	float scale[3]; /* cells per metre; 0 on a flat axis */
};

/* Reads of node boxes another work-item wrote must not be cached. */
#ifdef __OPENCL_VERSION__
#define THAW_BVH_COHERENT volatile __global
#else
#define THAW_BVH_COHERENT
#endif

THAW_KFN float thaw_bvh_minf(float a, float b)
{
	return b < a ? b : a;
}
THAW_KFN float thaw_bvh_maxf(float a, float b)
{
	return b > a ? b : a;
}
THAW_KFN thaw_f3 thaw_bvh_min3(thaw_f3 a, thaw_f3 b)
{
	return thaw_f3_make(thaw_bvh_minf(a.x, b.x), thaw_bvh_minf(a.y, b.y),
			    thaw_bvh_minf(a.z, b.z));
}
THAW_KFN thaw_f3 thaw_bvh_max3(thaw_f3 a, thaw_f3 b)
{
	return thaw_f3_make(thaw_bvh_maxf(a.x, b.x), thaw_bvh_maxf(a.y, b.y),
			    thaw_bvh_maxf(a.z, b.z));
}

THAW_KFN int thaw_bvh_clz32(thaw_u32 x)
{
#ifdef __OPENCL_VERSION__
	return (int)clz(x);
#else
	return x ? __builtin_clz(x) : 32;
#endif
}

/* Host-side setup shared by both paths: the one division happens here. */
THAW_KFN struct thaw_bvh_quant thaw_bvh_quant_setup(const float *bmin, const float *bmax)
{
	struct thaw_bvh_quant q;
	for (int a = 0; a < 3; a++) {
		float ext = bmax[a] - bmin[a];
		q.lo[a] = bmin[a];
		q.scale[a] = ext > 0.0f ? (float)THAW_BVH_MORTON_CELLS / ext : 0.0f;
	}
	return q;
}

/* Cell of one coordinate in [0, 1023]; NaN and outside points clamp. */
THAW_KFN thaw_u32 thaw_bvh_quantize(float c, float lo, float scale)
{
	float q = (c - lo) * scale;
	q = q >= 0.0f ? q : 0.0f;
	q = q <= (float)(THAW_BVH_MORTON_CELLS - 1) ? q : (float)(THAW_BVH_MORTON_CELLS - 1);
	return (thaw_u32)q;
}

/* Spread the low 10 bits of v to every third bit. */
THAW_KFN thaw_u32 thaw_bvh_expand_bits(thaw_u32 v)
{
	v &= 0x3ffu;
	v = (v | (v << 16)) & 0x030000ffu;
	v = (v | (v << 8)) & 0x0300f00fu;
	v = (v | (v << 4)) & 0x030c30c3u;
	v = (v | (v << 2)) & 0x09249249u;
	return v;
}

/* Thesis 4.1.1: interleave (z, y, x) from the top, x in each triple's low bit. */
THAW_KFN thaw_u32 thaw_bvh_morton3(thaw_u32 x, thaw_u32 y, thaw_u32 z)
{
	return thaw_bvh_expand_bits(x) | (thaw_bvh_expand_bits(y) << 1) |
	       (thaw_bvh_expand_bits(z) << 2);
}

THAW_KFN thaw_f3 thaw_bvh_vertex(const THAW_GLOBAL float *verts, thaw_u32 tri, int k)
{
	const THAW_GLOBAL float *p =
		verts + (size_t)tri * THAW_BVH_TRI_FLOATS + k * THAW_BVH_VERTEX_FLOATS;
	return thaw_f3_make(p[0], p[1], p[2]);
}

THAW_KFN void thaw_bvh_tri_box(const THAW_GLOBAL float *verts, thaw_u32 tri, thaw_f3 *lo,
			       thaw_f3 *hi)
{
	thaw_f3 a = thaw_bvh_vertex(verts, tri, 0), b = thaw_bvh_vertex(verts, tri, 1);
	thaw_f3 c = thaw_bvh_vertex(verts, tri, 2);
	*lo = thaw_bvh_min3(thaw_bvh_min3(a, b), c);
	*hi = thaw_bvh_max3(thaw_bvh_max3(a, b), c);
}

/* Sphere i's box: centre -/+ radius on each axis.  A negative radius gives
 * an empty (inverted) box that no ray enters. */
THAW_KFN void thaw_bvh_sphere_box(const THAW_GLOBAL float *spheres, thaw_u32 i, thaw_f3 *lo,
				  thaw_f3 *hi)
{
	const THAW_GLOBAL float *s = spheres + (size_t)i * THAW_BVH_SPHERE_FLOATS;
	float r = s[3];
	*lo = thaw_f3_make(s[0] - r, s[1] - r, s[2] - r);
	*hi = thaw_f3_make(s[0] + r, s[1] + r, s[2] + r);
}

/* The AABB of primitive i of the given kind (thesis 4.1.1 and 5.5). */
THAW_KFN void thaw_bvh_prim_box(const THAW_GLOBAL float *prims, thaw_u32 kind, thaw_u32 i,
				thaw_f3 *lo, thaw_f3 *hi)
{
	if (kind == THAW_BVH_PRIM_SPHERE)
		thaw_bvh_sphere_box(prims, i, lo, hi);
	else
		thaw_bvh_tri_box(prims, i, lo, hi);
}

/* Representative point: a triangle's is the centre of its AABB (thesis
 * 4.1.1), a sphere's its own centre (thesis 5.5). */
THAW_KFN thaw_f3 thaw_bvh_prim_centroid(const THAW_GLOBAL float *prims, thaw_u32 kind, thaw_u32 i)
{
	if (kind == THAW_BVH_PRIM_SPHERE) {
		const THAW_GLOBAL float *s = prims + (size_t)i * THAW_BVH_SPHERE_FLOATS;
		return thaw_f3_make(s[0], s[1], s[2]);
	}
	thaw_f3 lo, hi;
	thaw_bvh_tri_box(prims, i, &lo, &hi);
	return thaw_f3_make((lo.x + hi.x) * 0.5f, (lo.y + hi.y) * 0.5f, (lo.z + hi.z) * 0.5f);
}

/* Thesis 4.1.1: Morton code of primitive i's representative point. */
THAW_KFN thaw_u32 thaw_bvh_prim_morton(const THAW_GLOBAL float *prims, thaw_u32 kind, thaw_u32 i,
				       struct thaw_bvh_quant q)
{
	thaw_f3 c = thaw_bvh_prim_centroid(prims, kind, i);
	thaw_u32 x = thaw_bvh_quantize(c.x, q.lo[0], q.scale[0]);
	thaw_u32 y = thaw_bvh_quantize(c.y, q.lo[1], q.scale[1]);
	thaw_u32 z = thaw_bvh_quantize(c.z, q.lo[2], q.scale[2]);
	return thaw_bvh_morton3(x, y, z);
}

THAW_KFN thaw_u32 thaw_bvh_tri_morton(const THAW_GLOBAL float *verts, thaw_u32 tri,
				      struct thaw_bvh_quant q)
{
	return thaw_bvh_prim_morton(verts, THAW_BVH_PRIM_TRI, tri, q);
}

THAW_KFN thaw_u32 thaw_bvh_digit(thaw_u32 key, thaw_u32 shift)
{
	return (key >> shift) & (THAW_BVH_RADIX - 1);
}

/*
 * Karras δ(i, j): length of the common prefix of sorted codes i and j, -1 if
 * j is outside [0, n).  Equal codes (duplicate centroids) compare their
 * positions instead, which the stable sort ordered by primitive index, so all
 * n keys behave as distinct.  Thesis 4.1.3's split level ℓ (1-based, from
 * the code's top bit) is δ - 1, the codes filling the low 30 of 32 bits.
 */
THAW_KFN int thaw_bvh_delta(const THAW_GLOBAL thaw_u32 *keys, int n, int i, int j)
{
	if (j < 0 || j >= n)
		return -1;
	thaw_u32 a = keys[i], b = keys[j];
	if (a == b)
		return 32 + thaw_bvh_clz32((thaw_u32)(i ^ j));
	return thaw_bvh_clz32(a ^ b);
}

/*
 * Karras 2012, figure 4: the range [i, j] that internal node i covers and
 * its split γ.  Children come back as internal node indices, or as ~position
 * when the child is a single key (a leaf).
 */
THAW_KFN void thaw_bvh_karras_children(const THAW_GLOBAL thaw_u32 *keys, int n, int i, int *left,
				       int *right)
{
	int d = thaw_bvh_delta(keys, n, i, i + 1) > thaw_bvh_delta(keys, n, i, i - 1) ? 1 : -1;
	int dmin = thaw_bvh_delta(keys, n, i, i - d);
	int lmax = 2;
	while (thaw_bvh_delta(keys, n, i, i + lmax * d) > dmin)
		lmax <<= 1;
	int l = 0;
	for (int t = lmax >> 1; t > 0; t >>= 1)
		if (thaw_bvh_delta(keys, n, i, i + (l + t) * d) > dmin)
			l += t;
	int j = i + l * d;
	int dnode = thaw_bvh_delta(keys, n, i, j);
	int s = 0, t = l;
	do {
		t = (t + 1) >> 1;
		if (thaw_bvh_delta(keys, n, i, i + (s + t) * d) > dnode)
			s += t;
	} while (t > 1);
	int g = i + s * d + (d < 0 ? -1 : 0);
	*left = (i < j ? i : j) == g ? ~g : g;
	*right = (i > j ? i : j) == g + 1 ? ~(g + 1) : g + 1;
}

/* One child link of node i: records the parent and turns a leaf position
 * into ~primitive.  parent[] holds n-1 internal entries, then n leaf entries. */
THAW_KFN thaw_i32 thaw_bvh_link(const THAW_GLOBAL thaw_u32 *vals, int n, int i, int c,
				THAW_GLOBAL thaw_i32 *parent)
{
	if (c >= 0) {
		parent[c] = i;
		return c;
	}
	parent[n - 1 + ~c] = i;
	return ~(thaw_i32)vals[~c];
}

/* Topology of internal node i; also arms its visit counter for the bounds. */
THAW_KFN void thaw_bvh_emit_node(const THAW_GLOBAL thaw_u32 *keys, const THAW_GLOBAL thaw_u32 *vals,
				 int n, int i, THAW_GLOBAL struct thaw_bvh_node *nodes,
				 THAW_GLOBAL thaw_i32 *parent, THAW_GLOBAL thaw_u32 *visits)
{
	int l, r;
	thaw_bvh_karras_children(keys, n, i, &l, &r);
	nodes[i].left = thaw_bvh_link(vals, n, i, l, parent);
	nodes[i].right = thaw_bvh_link(vals, n, i, r, parent);
	visits[i] = 0;
}

THAW_KFN void thaw_bvh_store_box(THAW_BVH_COHERENT struct thaw_bvh_node *nodes, int p, thaw_f3 lo,
				 thaw_f3 hi)
{
	nodes[p].bmin[0] = lo.x;
	nodes[p].bmin[1] = lo.y;
	nodes[p].bmin[2] = lo.z;
	nodes[p].bmax[0] = hi.x;
	nodes[p].bmax[1] = hi.y;
	nodes[p].bmax[2] = hi.z;
}

/* Box of child c: a primitive's from its data, a node's as stored. */
THAW_KFN void thaw_bvh_child_box(const THAW_BVH_COHERENT struct thaw_bvh_node *nodes,
				 const THAW_GLOBAL float *prims, thaw_u32 kind, thaw_i32 c,
				 thaw_f3 *lo, thaw_f3 *hi)
{
	if (c < 0) {
		thaw_bvh_prim_box(prims, kind, (thaw_u32)~c, lo, hi);
		return;
	}
	*lo = thaw_f3_make(nodes[c].bmin[0], nodes[c].bmin[1], nodes[c].bmin[2]);
	*hi = thaw_f3_make(nodes[c].bmax[0], nodes[c].bmax[1], nodes[c].bmax[2]);
}

/* Box of node p from its children, left operand first: a fixed order keeps
 * the result bit-stable (the ordered min differs only on -0 vs +0). */
THAW_KFN void thaw_bvh_merge_node(THAW_BVH_COHERENT struct thaw_bvh_node *nodes,
				  const THAW_GLOBAL float *prims, thaw_u32 kind, int p)
{
	thaw_f3 la, ha, lb, hb;
	thaw_bvh_child_box(nodes, prims, kind, nodes[p].left, &la, &ha);
	thaw_bvh_child_box(nodes, prims, kind, nodes[p].right, &lb, &hb);
	thaw_bvh_store_box(nodes, p, thaw_bvh_min3(la, lb), thaw_bvh_max3(ha, hb));
}

/* Count one arrival at node p; returns the arrivals before this one. */
THAW_KFN thaw_u32 thaw_bvh_visit(THAW_GLOBAL thaw_u32 *visits, int p)
{
#ifdef __OPENCL_VERSION__
	/* Publish this subtree's box before the sibling can see the count, and
	 * read the sibling's box only after it. */
	mem_fence(CLK_GLOBAL_MEM_FENCE);
	thaw_u32 old = atomic_inc(&visits[p]);
	mem_fence(CLK_GLOBAL_MEM_FENCE);
	return old;
#else
	return visits[p]++;
#endif
}

/* Bottom-up bounds from leaf position pos: the second arrival at a node has
 * both children finished, merges them and climbs on; the first stops. */
THAW_KFN void thaw_bvh_climb(THAW_BVH_COHERENT struct thaw_bvh_node *nodes,
			     const THAW_GLOBAL float *prims, thaw_u32 kind,
			     const THAW_GLOBAL thaw_i32 *parent, THAW_GLOBAL thaw_u32 *visits,
			     int n, int pos)
{
	int p = parent[n - 1 + pos];
	for (;;) {
		if (thaw_bvh_visit(visits, p) == 0)
			return;
		thaw_bvh_merge_node(nodes, prims, kind, p);
		if (p == 0)
			return;
		p = parent[p];
	}
}

/* n == 1: one node whose both children are primitive 0. */
THAW_KFN void thaw_bvh_single_node(THAW_GLOBAL struct thaw_bvh_node *nodes,
				   const THAW_GLOBAL float *prims, thaw_u32 kind)
{
	thaw_f3 lo, hi;
	thaw_bvh_prim_box(prims, kind, 0, &lo, &hi);
	nodes[0].left = ~0;
	nodes[0].right = ~0;
	thaw_bvh_store_box(nodes, 0, lo, hi);
}

#endif
