/*
 * trace_ray.h — the per-ray code of the C tracers: the C twin of
 * shaders/trace.comp (src/trace/trace_ref.c) and the multi-threaded CPU
 * tracer (src/trace/trace_cpu_kernel.c) both include it, so their images
 * cannot drift apart.  Every function has a namesake in the shader, in the
 * same order, doing the same operations in the same order (keep them in
 * step: tests/test_trace_gl.c compares them); the shader's compile-time
 * switches are the run-time p->flags here (THAW_WATER: c->water).
 *
 * Written in the spelling of cl/shared/ (THAW_KFN, thaw_f3, the C names of
 * the maths functions).  The includer first includes "trace_params.h"
 * (struct thaw_trace_params) and may define, before this file:
 *   TRACE_MESH_HIT   the mesh's hit query, bvh_hit's signature (default:
 *                    bvh_hit, the LBVH walk below);
 *   TRACE_WATER_HIT  the water's, water_hit's signature (default: water_hit,
 *                    spheres, or metaballs for render.water = metaballs:
 *                    thesis 4.2-4.3, cl/shared/metaball.h; c->metaballs).
 * The probe (log_spawn, log_end) only writes down the rays trace() spawns;
 * c->rays, when set, counts them by kind.
 */
#ifndef THAW_CL_SHARED_TRACE_RAY_H
#define THAW_CL_SHARED_TRACE_RAY_H

#include "shared/kfn.h"
#include "shared/metaball.h"

#define FAR	1e30f
#define DET_EPS 1e-12f /* parallel to the triangle's plane */
#define DIR_EPS 1e-20f /* keeps 1/d finite, so slabs never see inf * 0 */

struct ray {
	thaw_f3 o, d;
	float w; /* throughput: share of this ray in the pixel */
	int depth;
	int id;	    /* its segment in ctx.log (thaw_trace_ref_ray); unused without one */
	int in_ice; /* metaballs: the ray runs inside the ice, where water is not looked for */
};

struct trace_wide; /* the CPU tracer's collapsed tree (src/trace/trace_cpu_priv.h) */

struct trace_ctx {
	THAW_GLOBAL const struct thaw_trace_params *p;
	THAW_GLOBAL const float *v;			  /* the soup, 18 floats per triangle */
	THAW_GLOBAL const struct thaw_trace_node *nodes;  /* its LBVH */
	THAW_GLOBAL const float *s;			  /* water spheres, 4 floats each */
	THAW_GLOBAL const struct thaw_trace_node *snodes; /* their LBVH */
	int water;					  /* THAW_WATER */
	int metaballs; /* render.water = metaballs: thesis 4.2-4.3 (GL: its GLSL twin) */
	float mb_pad;  /* (sqrt 3 - 1) max r: the sphere LBVH's boxes grown to the supports */
	int mb_brute;  /* gather every ball, no LBVH walk (Experiment 4, no BVH) */
	uint64_t *mb;  /* metaball queries (thaw_metaball_list_hit calls); NULL: not counted */
	const struct trace_wide *wide;	/* TRACE_MESH_HIT's tree; NULL in the C twin */
	uint64_t *rays;			/* rays per enum thaw_trace_ray_kind; NULL: none counted */
	struct thaw_trace_ray_log *log; /* thaw_trace_ref_ray's probe; NULL when rendering */
};

THAW_KFN thaw_f3 v3(THAW_GLOBAL const float *a)
{
	return thaw_f3_make(a[0], a[1], a[2]);
}
THAW_KFN thaw_f3 mul(thaw_f3 a, thaw_f3 b)
{
	return thaw_f3_make(a.x * b.x, a.y * b.y, a.z * b.z);
}
THAW_KFN float clampf(float x, float lo, float hi)
{
	return fminf(fmaxf(x, lo), hi);
}

THAW_KFN thaw_f3 vert_pos(const struct trace_ctx *c, int tri, int k)
{
	THAW_GLOBAL const float *q = c->v + tri * 18 + k * 6;
	return thaw_f3_make(q[0], q[1], q[2]);
}

THAW_KFN thaw_f3 vert_nrm(const struct trace_ctx *c, int tri, int k)
{
	THAW_GLOBAL const float *q = c->v + tri * 18 + k * 6 + 3;
	return thaw_f3_make(q[0], q[1], q[2]);
}

/* Möller-Trumbore: t in (0, tmax) or -1; uv = barycentrics of vertices 1, 2. */
THAW_KFN float tri_hit(const struct trace_ctx *c, thaw_f3 o, thaw_f3 d, int tri, float tmax,
		       float uv[2])
{
	thaw_f3 p0 = vert_pos(c, tri, 0);
	thaw_f3 e1 = thaw_f3_sub(vert_pos(c, tri, 1), p0);
	thaw_f3 e2 = thaw_f3_sub(vert_pos(c, tri, 2), p0);
	thaw_f3 pv = thaw_f3_cross(d, e2);
	float det = thaw_f3_dot(e1, pv);
	uv[0] = uv[1] = 0.0f;
	if (fabsf(det) < DET_EPS)
		return -1.0f;
	float inv = 1.0f / det;
	thaw_f3 s = thaw_f3_sub(o, p0);
	float a = thaw_f3_dot(s, pv) * inv;
	if (a < 0.0f || a > 1.0f)
		return -1.0f;
	thaw_f3 q = thaw_f3_cross(s, e1);
	float b = thaw_f3_dot(d, q) * inv;
	if (b < 0.0f || a + b > 1.0f)
		return -1.0f;
	float t = thaw_f3_dot(e2, q) * inv;
	if (t <= 0.0f || t >= tmax)
		return -1.0f;
	uv[0] = a;
	uv[1] = b;
	return t;
}

/* Slab test: where the ray enters the box, or FAR if it misses it within
 * [0, tmax]. */
THAW_KFN float box_hit(thaw_f3 o, thaw_f3 inv_d, THAW_GLOBAL const struct thaw_trace_node *nd,
		       float tmax)
{
	thaw_f3 t0 = mul(thaw_f3_sub(thaw_f3_load(nd->bmin, 0), o), inv_d);
	thaw_f3 t1 = mul(thaw_f3_sub(thaw_f3_load(nd->bmax, 0), o), inv_d);
	thaw_f3 tn = thaw_f3_min(t0, t1);
	thaw_f3 tf = thaw_f3_max(t0, t1);
	float tnear = fmaxf(fmaxf(tn.x, tn.y), fmaxf(tn.z, 0.0f));
	float tfar = fminf(fminf(tf.x, tf.y), fminf(tf.z, tmax));
	return tnear <= tfar ? tnear : FAR;
}

THAW_KFN float safe_inv(float x)
{
	return 1.0f / (fabsf(x) < DIR_EPS ? DIR_EPS : x);
}

/* One child of a node: a leaf's triangle is tested at once (narrowing tmax,
 * tri, uv); an internal node's box gives its entry distance (FAR: missed). */
THAW_KFN float child_hit(const struct trace_ctx *c, thaw_f3 o, thaw_f3 d, thaw_f3 inv_d, int ch,
			 float *tmax, int *tri, float uv[2])
{
	if (ch >= 0)
		return ch < c->p->counts[3] ? box_hit(o, inv_d, &c->nodes[ch], *tmax) : FAR;
	if (~ch >= c->p->counts[2])
		return FAR;
	float h[2];
	float t = tri_hit(c, o, d, ~ch, *tmax, h);
	if (t >= 0.0f) {
		*tmax = t;
		*tri = ~ch;
		uv[0] = h[0];
		uv[1] = h[1];
	}
	return FAR;
}

/* The walks' push (bvh_hit, spheres_hit): node children l and r, whose
 * boxes the ray enters at tl and tr, go on the stack if nearer than tmax,
 * the farther first, so the nearer pops first. */
THAW_KFN void push_children(int *stack, int *sp, int l, int r, float tl, float tr, float tmax)
{
	int swap = tr > tl;
	int far_c = swap ? r : l, near_c = swap ? l : r;
	float far_t = swap ? tr : tl, near_t = swap ? tl : tr;
	if (far_t < tmax && *sp < THAW_TRACE_BVH_STACK)
		stack[(*sp)++] = far_c;
	if (near_t < tmax && *sp < THAW_TRACE_BVH_STACK)
		stack[(*sp)++] = near_c;
}

/* Closest hit (any_hit 0) or first hit found in (0, tmax): walk the LBVH
 * with an explicit stack of node indices, nearer child on top.  Returns t
 * (tmax if none) and the triangle (-1 if none). */
THAW_KFN float bvh_hit(const struct trace_ctx *c, thaw_f3 o, thaw_f3 d, float tmax, int any_hit,
		       int *tri, float uv[2])
{
	int stack[THAW_TRACE_BVH_STACK];
	int sp = 0;
	*tri = -1;
	uv[0] = uv[1] = 0.0f;
	if (c->p->counts[3] == 0)
		return tmax;
	thaw_f3 inv_d = thaw_f3_make(safe_inv(d.x), safe_inv(d.y), safe_inv(d.z));
	if (box_hit(o, inv_d, &c->nodes[0], tmax) < FAR)
		stack[sp++] = 0;
	while (sp > 0) {
		THAW_GLOBAL const struct thaw_trace_node *nd = &c->nodes[stack[--sp]];
		int l = nd->left;
		int r = nd->right;
		float tl = child_hit(c, o, d, inv_d, l, &tmax, tri, uv);
		if (any_hit && *tri >= 0)
			return tmax;
		float tr = child_hit(c, o, d, inv_d, r, &tmax, tri, uv);
		if (any_hit && *tri >= 0)
			return tmax;
		push_children(stack, &sp, l, r, tl, tr, tmax);
	}
	return tmax;
}

/* Ray-sphere for a unit d: the nearer crossing in (0, tmax), the far one
 * from inside, or -1.  The discriminant comes from the closest-approach
 * point f, not from |o - c|^2 - r^2, which cancels a millimetre radius away
 * at a metre; grazing (h2 = 0) and radius-0 spheres miss. */
THAW_KFN float sphere_hit(const struct trace_ctx *c, thaw_f3 o, thaw_f3 d, int i, float tmax)
{
	THAW_GLOBAL const float *s = c->s + 4 * (size_t)i;
	thaw_f3 oc = thaw_f3_sub(o, thaw_f3_make(s[0], s[1], s[2]));
	float tc = -thaw_f3_dot(oc, d);
	thaw_f3 f = thaw_f3_add(oc, thaw_f3_scale(d, tc));
	float h2 = s[3] * s[3] - thaw_f3_dot(f, f);
	if (h2 <= 0.0f)
		return -1.0f;
	float h = sqrtf(h2);
	float t = tc - h > 0.0f ? tc - h : tc + h;
	return t > 0.0f && t < tmax ? t : -1.0f;
}

/* child_hit over the sphere LBVH. */
THAW_KFN float sphere_child_hit(const struct trace_ctx *c, thaw_f3 o, thaw_f3 d, thaw_f3 inv_d,
				int ch, float *tmax, int *sph)
{
	if (ch >= 0)
		return ch < c->p->wcounts[1] ? box_hit(o, inv_d, &c->snodes[ch], *tmax) : FAR;
	if (~ch >= c->p->wcounts[0])
		return FAR;
	float t = sphere_hit(c, o, d, ~ch, *tmax);
	if (t >= 0.0f) {
		*tmax = t;
		*sph = ~ch;
	}
	return FAR;
}

/* The nearest sphere surface in (0, tmax) (any_hit: the first found), by
 * the same walk as bvh_hit.  Returns t (tmax if none) and the sphere (-1 if
 * none).  Each sphere is its own surface (render.water = spheres). */
THAW_KFN float spheres_hit(const struct trace_ctx *c, thaw_f3 o, thaw_f3 d, float tmax, int any_hit,
			   int *sph)
{
	int stack[THAW_TRACE_BVH_STACK];
	int sp = 0;
	*sph = -1;
	if (c->p->wcounts[1] == 0)
		return tmax;
	thaw_f3 inv_d = thaw_f3_make(safe_inv(d.x), safe_inv(d.y), safe_inv(d.z));
	if (box_hit(o, inv_d, &c->snodes[0], tmax) < FAR)
		stack[sp++] = 0;
	while (sp > 0) {
		THAW_GLOBAL const struct thaw_trace_node *nd = &c->snodes[stack[--sp]];
		int l = nd->left;
		int r = nd->right;
		float tl = sphere_child_hit(c, o, d, inv_d, l, &tmax, sph);
		if (any_hit && *sph >= 0)
			return tmax;
		float tr = sphere_child_hit(c, o, d, inv_d, r, &tmax, sph);
		if (any_hit && *sph >= 0)
			return tmax;
		push_children(stack, &sp, l, r, tl, tr, tmax);
	}
	return tmax;
}

/* min and max of numbers that are never NaN (slab distances: finite box,
 * origin and 1/d): plain compares, which C compilers inline where fminf
 * is a libm call. */
THAW_KFN float min_nn(float a, float b)
{
	return a < b ? a : b;
}
THAW_KFN float max_nn(float a, float b)
{
	return a > b ? a : b;
}

/* Slab test of a sphere-LBVH node grown by pad on every side (the balls'
 * supports, R = sqrt 3 r): where the ray enters it within [tmin, tmax], or
 * FAR if it misses it there. */
THAW_KFN float support_box_hit(thaw_f3 o, thaw_f3 inv_d,
			       THAW_GLOBAL const struct thaw_trace_node *nd, float pad, float tmin,
			       float tmax)
{
	thaw_f3 pv = thaw_f3_make(pad, pad, pad);
	thaw_f3 t0 = mul(thaw_f3_sub(thaw_f3_sub(thaw_f3_load(nd->bmin, 0), pv), o), inv_d);
	thaw_f3 t1 = mul(thaw_f3_sub(thaw_f3_add(thaw_f3_load(nd->bmax, 0), pv), o), inv_d);
	thaw_f3 tn = thaw_f3_make(min_nn(t0.x, t1.x), min_nn(t0.y, t1.y), min_nn(t0.z, t1.z));
	thaw_f3 tf = thaw_f3_make(max_nn(t0.x, t1.x), max_nn(t0.y, t1.y), max_nn(t0.z, t1.z));
	float tnear = max_nn(max_nn(tn.x, tn.y), max_nn(tn.z, tmin));
	float tfar = min_nn(min_nn(tf.x, tf.y), min_nn(tf.z, tmax));
	return tnear <= tfar ? tnear : FAR;
}

/* Thesis 4.2: every ball whose support (R = sqrt 3 r, docs/metaball.md) meets
 * [l->tmin, l->tmax], gathered from the sphere LBVH into l. */
THAW_KFN void metaball_gather(const struct trace_ctx *c, thaw_f3 o, thaw_f3 d, thaw_f3 inv_d,
			      struct thaw_metaball_list *l)
{
	int stack[THAW_TRACE_BVH_STACK];
	int sp = 0;
	if (c->mb_brute) {
		for (int i = 0; i < c->p->wcounts[0]; i++) {
			THAW_GLOBAL const float *s = c->s + 4 * (size_t)i;
			thaw_metaball_list_add(l, thaw_f3_make(s[0], s[1], s[2]),
					       THAW_METABALL_R_PER_REQ * s[3], THAW_METABALL_Q, o,
					       d);
		}
		return;
	}
	if (support_box_hit(o, inv_d, &c->snodes[0], c->mb_pad, l->tmin, l->tmax) < FAR)
		stack[sp++] = 0;
	while (sp > 0) {
		THAW_GLOBAL const struct thaw_trace_node *nd = &c->snodes[stack[--sp]];
		int ch[2] = {nd->left, nd->right};
		/* Once the list is full, a ball entering past t_cut would only be
		 * dropped (no kept ball enters later than t_cut), so subtrees
		 * entered past it are not opened: the same list, less walking;
		 * the nearer child pops first, so t_cut falls early. */
		float hi = fminf(l->tmax, l->t_cut);
		float tn[2] = {FAR, FAR};
		for (int k = 0; k < 2; k++)
			if (ch[k] >= 0 && ch[k] < c->p->wcounts[1])
				tn[k] = support_box_hit(o, inv_d, &c->snodes[ch[k]], c->mb_pad,
							l->tmin, hi);
		int first = tn[1] > tn[0]; /* the farther, pushed first */
		for (int j = 0; j < 2; j++) {
			int k = j ? !first : first;
			if (ch[k] >= 0) {
				if (tn[k] < FAR && sp < THAW_TRACE_BVH_STACK)
					stack[sp++] = ch[k];
			} else if (~ch[k] < c->p->wcounts[0] && (k == 0 || ch[1] != ch[0])) {
				THAW_GLOBAL const float *s = c->s + 4 * (size_t)~ch[k];
				thaw_metaball_list_add(l, thaw_f3_make(s[0], s[1], s[2]),
						       THAW_METABALL_R_PER_REQ * s[3],
						       THAW_METABALL_Q, o, d);
			}
		}
	}
}

/* The first crossing of the water's isosurface (Eq. 4.2) in [tmin, tmax]
 * (thesis 4.2.6; Fig. 4.11: the mesh's hit is tmax), gathering again from
 * the list's cut while it answers RESUME.  Returns t (tmax if none), *sph
 * 0 on a hit (-1 if none) and *ng, the outward normal -grad F there; a ray
 * that starts inside the water meets its exit. */
THAW_KFN float metaball_hit(const struct trace_ctx *c, thaw_f3 o, thaw_f3 d, float tmin, float tmax,
			    int *sph, thaw_f3 *ng)
{
	*sph = -1;
	if (c->p->wcounts[1] == 0)
		return tmax;
	thaw_f3 inv_d = thaw_f3_make(safe_inv(d.x), safe_inv(d.y), safe_inv(d.z));
	/* each pass ends past an entry the last one did not reach */
	for (int pass = 0; pass <= c->p->wcounts[0]; pass++) {
		struct thaw_metaball_list l;
		struct thaw_metaball_hit h;
		thaw_metaball_list_init(&l, tmin, tmax);
		metaball_gather(c, o, d, inv_d, &l);
		if (c->mb)
			(*c->mb)++;
		if (thaw_metaball_list_hit(&l, d, (struct thaw_metaball_params){0}, &h)) {
			*sph = 0;
			*ng = h.normal;
			return h.t;
		}
		if (!(h.flags & THAW_METABALL_RESUME))
			break;
		tmin = h.t;
	}
	return tmax;
}

/* The water's field sum q f at p (Eq. 4.2 without T): the balls whose
 * support holds p, from the sphere LBVH.  Where it exceeds T the point is
 * in water: the ice's surface there is a water-ice contact (thesis 4.3). */
THAW_KFN float water_field_at(const struct trace_ctx *c, thaw_f3 p)
{
	int stack[THAW_TRACE_BVH_STACK];
	int sp = 0;
	float f = 0.0f;
	if (c->p->wcounts[1] == 0)
		return 0.0f;
	stack[sp++] = 0;
	while (sp > 0) {
		THAW_GLOBAL const struct thaw_trace_node *nd = &c->snodes[stack[--sp]];
		if (p.x < nd->bmin[0] - c->mb_pad || p.y < nd->bmin[1] - c->mb_pad ||
		    p.z < nd->bmin[2] - c->mb_pad || p.x > nd->bmax[0] + c->mb_pad ||
		    p.y > nd->bmax[1] + c->mb_pad || p.z > nd->bmax[2] + c->mb_pad)
			continue;
		int ch[2] = {nd->left, nd->right};
		for (int k = 0; k < 2; k++) {
			if (ch[k] >= 0) {
				if (ch[k] < c->p->wcounts[1] && sp < THAW_TRACE_BVH_STACK)
					stack[sp++] = ch[k];
			} else if (~ch[k] < c->p->wcounts[0] && (k == 0 || ch[1] != ch[0])) {
				THAW_GLOBAL const float *s = c->s + 4 * (size_t)~ch[k];
				float R = THAW_METABALL_R_PER_REQ * s[3];
				thaw_f3 w = thaw_f3_sub(p, thaw_f3_make(s[0], s[1], s[2]));
				f += thaw_metaball_kernel(thaw_f3_dot(w, w) / (R * R),
							  THAW_METABALL_Q);
			}
		}
	}
	return f;
}

/* The per-ray "closest water hit" in (0, tmax): spheres (any_hit: the first
 * found) or, for render.water = metaballs, the isosurface (*ng its outward
 * normal; any_hit makes no difference).  Returns t (tmax if none) and *sph
 * (-1 if none). */
THAW_KFN float water_hit(const struct trace_ctx *c, thaw_f3 o, thaw_f3 d, float tmax, int any_hit,
			 int *sph, thaw_f3 *ng)
{
	if (c->metaballs)
		return metaball_hit(c, o, d, 0.0f, tmax, sph, ng);
	return spheres_hit(c, o, d, tmax, any_hit, sph);
}

/* The plug-in points: the mesh's and the water's closest (any_hit: first)
 * hit, as bvh_hit and water_hit above return them.  An includer with its own
 * walk (the CPU tracer's wide tree; metaballs for the water) defines the
 * macro to its function, declared before this file is included. */
#ifndef TRACE_MESH_HIT
#define TRACE_MESH_HIT bvh_hit
#endif
#ifndef TRACE_WATER_HIT
#define TRACE_WATER_HIT water_hit
#endif

/* The floor plane y = height: t in (0, tmax) or -1. */
THAW_KFN float floor_hit(const struct trace_ctx *c, thaw_f3 o, thaw_f3 d, float tmax)
{
	if (!c->p->flags[2])
		return -1.0f;
	if (fabsf(d.y) < DIR_EPS)
		return -1.0f;
	float t = (c->p->floor_a[3] - o.y) / d.y;
	return t > 0.0f && t < tmax ? t : -1.0f;
}

THAW_KFN thaw_f3 checker(const struct trace_ctx *c, thaw_f3 p)
{
	/* float parity: an int of a far-away coordinate would overflow */
	float s = floorf(p.x / c->p->floor_b[3]) + floorf(p.z / c->p->floor_b[3]);
	return s - 2.0f * floorf(0.5f * s) < 0.5f ? v3(c->p->floor_a) : v3(c->p->floor_b);
}

THAW_KFN thaw_f3 sky(const struct trace_ctx *c, thaw_f3 d)
{
	float s = clampf(0.5f * (d.y + 1.0f), 0.0f, 1.0f);
	return thaw_f3_add(thaw_f3_scale(v3(c->p->sky_bottom), 1.0f - s),
			   thaw_f3_scale(v3(c->p->sky_top), s));
}

/* Crossings a shadow ray follows through ice or water before it gives up
 * (render.water = metaballs); the light left after 16 bodies of clear ice
 * (1 - 0.3)^16 = 3e-3 is under any min_intensity worth setting. */
#define TRACE_SHADOW_CROSSINGS 16

/* The geometric normal of a triangle (CCW seen from outside). */
THAW_KFN thaw_f3 tri_normal(const struct trace_ctx *c, int tri)
{
	thaw_f3 p0 = vert_pos(c, tri, 0);
	return thaw_f3_normalize(thaw_f3_cross(thaw_f3_sub(vert_pos(c, tri, 1), p0),
					       thaw_f3_sub(vert_pos(c, tri, 2), p0)));
}

/* Thesis 4.3's shadows (render.water = metaballs): the light is attenuated
 * by what the ray passes through, 1 - alpha for each body of ice and each
 * body of water, counted at the faces where the ray leaves it (a shadow ray
 * that starts in a puddle pays for it too).  Opaque ice: 0 at its first
 * face, by the any-hit query. */
THAW_KFN float shadow_bodies(const struct trace_ctx *c, thaw_f3 o, thaw_f3 l, float dist)
{
	THAW_GLOBAL const struct thaw_trace_params *P = c->p;
	int tri;
	float uv[2];
	float vis = 1.0f;
	if (P->shade[2] <= 0.0f) {
		TRACE_MESH_HIT(c, o, l, dist, 1, &tri, uv);
		if (tri >= 0)
			return 0.0f;
	} else {
		float t0 = 0.0f;
		for (int i = 0; i < TRACE_SHADOW_CROSSINGS; i++) {
			thaw_f3 q = thaw_f3_add(o, thaw_f3_scale(l, t0));
			float t = TRACE_MESH_HIT(c, q, l, dist - t0, 0, &tri, uv);
			if (tri < 0)
				break;
			if (thaw_f3_dot(l, tri_normal(c, tri)) > 0.0f)
				vis *= P->shade[2];
			t0 += t + P->optics[2];
			if (t0 >= dist)
				break;
		}
	}
	if (c->water) {
		float t0 = 0.0f;
		for (int i = 0; i < TRACE_SHADOW_CROSSINGS && vis > 0.0f; i++) {
			int sph;
			thaw_f3 n;
			float t = metaball_hit(c, o, l, t0, dist, &sph, &n);
			if (sph < 0)
				break;
			if (thaw_f3_dot(l, n) > 0.0f)
				vis *= P->shade[3];
			t0 = t + P->optics[2];
			if (t0 >= dist)
				break;
		}
	}
	return vis;
}

/* Light reaching o from a light dist away along l: 0 behind the floor,
 * 1 - alpha behind ice (one factor however many faces are crossed), times
 * 1 - alpha of water behind water (likewise), else 1; with metaballs,
 * shadow_bodies. */
THAW_KFN float shadow(const struct trace_ctx *c, thaw_f3 o, thaw_f3 l, float dist)
{
	if (floor_hit(c, o, l, dist) > 0.0f)
		return 0.0f;
	int tri;
	float uv[2];
	if (c->rays)
		c->rays[THAW_TRACE_RAY_SHADOW]++;
	if (c->metaballs)
		return shadow_bodies(c, o, l, dist);
	TRACE_MESH_HIT(c, o, l, dist, 1, &tri, uv);
	float vis = tri >= 0 ? c->p->shade[2] : 1.0f;
	if (c->water) {
		int sph = -1;
		thaw_f3 ng;
		if (vis > 0.0f)
			TRACE_WATER_HIT(c, o, l, dist, 1, &sph, &ng);
		vis *= sph >= 0 ? c->p->shade[3] : 1.0f;
	}
	return vis;
}

/* I_c of Eq. 4.7: ambient + Lambert + Blinn-Phong from each point light.
 * n: shading normal facing the viewer; nf: geometric, same side. */
THAW_KFN thaw_f3 direct(const struct trace_ctx *c, thaw_f3 p, thaw_f3 n, thaw_f3 nf, thaw_f3 d,
			thaw_f3 albedo)
{
	THAW_GLOBAL const struct thaw_trace_params *P = c->p;
	thaw_f3 col = mul(v3(P->ambient), albedo);
	thaw_f3 o = thaw_f3_add(p, thaw_f3_scale(nf, P->optics[2]));
	for (int i = 0; i < P->flags[3]; i++) {
		thaw_f3 to_l = thaw_f3_sub(v3(P->light_pos[i]), p);
		float dist = thaw_f3_len(to_l);
		thaw_f3 l = thaw_f3_scale(to_l, 1.0f / dist);
		float ndl = thaw_f3_dot(n, l);
		if (ndl <= 0.0f)
			continue;
		float vis = shadow(c, o, l, dist);
		if (vis <= 0.0f)
			continue;
		thaw_f3 h = thaw_f3_normalize(thaw_f3_sub(l, d));
		float spec = P->shade[0] * powf(fmaxf(thaw_f3_dot(n, h), 0.0f), P->shade[1]);
		thaw_f3 lit =
			thaw_f3_add(thaw_f3_scale(albedo, ndl), thaw_f3_make(spec, spec, spec));
		col = thaw_f3_add(col, mul(thaw_f3_scale(v3(P->light_col[i]), vis), lit));
	}
	return col;
}

/* Schlick's Fresnel reflectance; cos_c is the cosine on the optically
 * thinner side, as Schlick's formula wants. */
THAW_KFN float fresnel(float n1, float n2, float cos_c)
{
	float r0 = (n1 - n2) / (n1 + n2);
	r0 *= r0;
	float m = 1.0f - cos_c;
	return r0 + (1.0f - r0) * (m * m * m * m * m);
}

#ifdef __OPENCL_VERSION__
#define log_spawn(c, r, parent, kind) 0
#define log_end(c, id, tf, tri, sph, t)
#else
/* The probe (c->log set): write down a ray as it is spawned; its id is its
 * index in log->seg, also once seg[] is full. */
THAW_KFN int log_spawn(const struct trace_ctx *c, const struct ray *r, int parent, int kind)
{
	struct thaw_trace_ray_log *L = c->log;
	int id = L->n + L->dropped;
	if (L->n == THAW_TRACE_LOG_MAX) {
		L->dropped++;
		return id;
	}
	struct thaw_trace_seg *g = &L->seg[L->n++];
	thaw_f3_store(g->o, 0, r->o);
	thaw_f3_store(g->d, 0, r->d);
	g->w = r->w;
	g->depth = r->depth;
	g->parent = parent;
	g->kind = kind;
	g->end = -1;
	g->t = 0.0f;
	return id;
}

/* The probe: what ray id met (the floor at tf, else ice or water at t, else
 * the sky), as trace() decides it. */
THAW_KFN void log_end(const struct trace_ctx *c, int id, float tf, int tri, int sph, float t)
{
	if (id >= c->log->n)
		return;
	struct thaw_trace_seg *g = &c->log->seg[id];
	g->end = tf > 0.0f  ? THAW_TRACE_END_FLOOR
		 : tri >= 0 ? THAW_TRACE_END_ICE
		 : sph >= 0 ? THAW_TRACE_END_WATER
			    : THAW_TRACE_END_SKY;
	g->t = tf > 0.0f ? tf : g->end == THAW_TRACE_END_SKY ? 0.0f : t;
}

#endif

/* Iterative Whitted tracing (thesis 4.3): reflections go on an explicit stack,
 * refraction replaces the current ray, and a ray ends below min_intensity or
 * past max_depth; then the next one is popped. */
THAW_KFN thaw_f3 trace(const struct trace_ctx *c, thaw_f3 o, thaw_f3 d)
{
	THAW_GLOBAL const struct thaw_trace_params *P = c->p;
	const int max_depth = P->flags[0], refraction = P->flags[1];
	const int stack_size = max_depth > 0 ? max_depth : 1;
	struct ray stack[THAW_TRACE_MAX_DEPTH > 0 ? THAW_TRACE_MAX_DEPTH : 1];
	int sp = 0;
	struct ray r = {o, d, 1.0f, 0, 0, 0};
	if (c->log)
		r.id = log_spawn(c, &r, -1, THAW_TRACE_SEG_PRIMARY);
	int alive = 1;
	thaw_f3 color = thaw_f3_make(0.0f, 0.0f, 0.0f);
	while (alive || sp > 0) {
		if (!alive)
			r = stack[--sp];
		alive = 0;
		int tri, sph = -1;
		float uv[2];
		thaw_f3 wn = r.d; /* the water's outward normal at a metaball hit */
		if (c->rays)
			c->rays[r.depth > 0 ? THAW_TRACE_RAY_SECONDARY : THAW_TRACE_RAY_PRIMARY]++;
		float t = TRACE_MESH_HIT(c, r.o, r.d, FAR, 0, &tri, uv);
		if (c->water && !r.in_ice) {
			/* thesis 4.3: the nearer of the mesh's and the water's hit
			 * wins; the mesh's is the metaballs' tmax (Fig. 4.11) */
			t = TRACE_WATER_HIT(c, r.o, r.d, t, 0, &sph, &wn);
			if (sph >= 0)
				tri = -1;
		}
		float tf = floor_hit(c, r.o, r.d, t);
		if (c->log)
			log_end(c, r.id, tf, tri, sph, t);
		if (tf > 0.0f) {
			thaw_f3 p = thaw_f3_add(r.o, thaw_f3_scale(r.d, tf));
			thaw_f3 n = thaw_f3_make(0.0f, r.d.y < 0.0f ? 1.0f : -1.0f, 0.0f);
			color = thaw_f3_add(
				color, thaw_f3_scale(direct(c, p, n, n, r.d, checker(c, p)), r.w));
			continue;
		}
		if (tri < 0 && sph < 0) {
			color = thaw_f3_add(color, thaw_f3_scale(sky(c, r.d), r.w));
			continue;
		}
		thaw_f3 p = thaw_f3_add(r.o, thaw_f3_scale(r.d, t));
		/* The surface: normals facing the ray (nf geometric, n shading), the
		 * local albedo and alpha, the indices on either side, and whether
		 * it has a refraction path at all. */
		thaw_f3 nf, n, albedo;
		float alpha, n1, n2;
		int clear;
		int inside;
		if (sph >= 0) {
			THAW_GLOBAL const float *sp_c = c->s + 4 * (size_t)sph;
			thaw_f3 ng = c->metaballs
					     ? wn
					     : thaw_f3_normalize(thaw_f3_sub(
						       p, thaw_f3_make(sp_c[0], sp_c[1], sp_c[2])));
			inside = thaw_f3_dot(r.d, ng) > 0.0f; /* leaving this sphere (the water) */
			nf = inside ? thaw_f3_scale(ng, -1.0f) : ng;
			n = nf;
			albedo = v3(P->water);
			alpha = inside ? 0.0f : P->water[3];
			n1 = inside ? P->optics[3] : 1.0f;
			n2 = inside ? 1.0f : P->optics[3];
			clear = 1;
		} else {
			thaw_f3 p0 = vert_pos(c, tri, 0);
			thaw_f3 ng = thaw_f3_normalize(
				thaw_f3_cross(thaw_f3_sub(vert_pos(c, tri, 1), p0),
					      thaw_f3_sub(vert_pos(c, tri, 2), p0)));
			inside = thaw_f3_dot(r.d, ng) > 0.0f;
			nf = inside ? thaw_f3_scale(ng, -1.0f) : ng;
			n = thaw_f3_add(thaw_f3_add(thaw_f3_scale(vert_nrm(c, tri, 0),
								  1.0f - uv[0] - uv[1]),
						    thaw_f3_scale(vert_nrm(c, tri, 1), uv[0])),
					thaw_f3_scale(vert_nrm(c, tri, 2), uv[1]));
			n = inside ? thaw_f3_scale(n, -1.0f) : n;
			n = thaw_f3_dot(n, r.d) < 0.0f ? thaw_f3_normalize(n) : nf;
			albedo = v3(P->ice);
			/* thesis 4.3: where the ice touches water (its surface inside
			 * the water's isosurface) the other medium is water */
			float n_out =
				c->metaballs && c->water && water_field_at(c, p) > THAW_METABALL_T
					? P->optics[3]
					: 1.0f;
			alpha = 1.0f;
			n1 = n_out;
			n2 = P->optics[0];
			clear = refraction;
			if (refraction) {
				/* alpha was paid on the way in */
				alpha = inside ? 0.0f : P->ice[3];
				n1 = inside ? P->optics[0] : n_out;
				n2 = inside ? n_out : P->optics[0];
			}
		}
		float cos_i = -thaw_f3_dot(r.d, n);
		/* Eq. 4.9: C sin(theta) = C_t sin(phi), as k = cos^2(phi) */
		float eta = n1 / n2;
		float k = 1.0f - eta * eta * (1.0f - cos_i * cos_i);
		float F = k < 0.0f ? 1.0f : fresnel(n1, n2, n1 > n2 ? sqrtf(k) : cos_i);
		/* Eq. 4.7: I = alpha I_c + (1 - alpha) I_t + I_s, with Fresnel's
		 * 1 - F on the first two so the shares add up to one */
		if (alpha > 0.0f)
			color = thaw_f3_add(color, thaw_f3_scale(direct(c, p, n, nf, r.d, albedo),
								 r.w * (1.0f - F) * alpha));
		if (r.depth >= max_depth)
			continue;
		float wr = r.w * F;
		if (wr >= P->optics[1] && sp < stack_size) {
			/* Eq. 4.8: R_s = D - 2 (D.n) n, pushed */
			thaw_f3 rd = thaw_f3_sub(r.d, thaw_f3_scale(n, 2.0f * thaw_f3_dot(r.d, n)));
			struct ray s = {thaw_f3_add(p, thaw_f3_scale(nf, P->optics[2])),
					rd,
					wr,
					r.depth + 1,
					0,
					r.in_ice};
			if (c->log)
				s.id = log_spawn(c, &s, r.id, THAW_TRACE_SEG_REFLECTED);
			stack[sp++] = s;
		}
		if (!clear)
			continue;
		float wt = r.w * (1.0f - F) * (1.0f - alpha);
		if (k >= 0.0f && wt >= P->optics[1]) {
			thaw_f3 td = thaw_f3_add(thaw_f3_scale(r.d, eta),
						 thaw_f3_scale(n, eta * cos_i - sqrtf(k)));
			/* into the ice when it enters it; out of it when it leaves */
			int in_ice = c->metaballs && sph < 0 ? !inside : 0;
			struct ray s = {thaw_f3_sub(p, thaw_f3_scale(nf, P->optics[2])),
					thaw_f3_normalize(td),
					wt,
					r.depth + 1,
					0,
					in_ice};
			if (c->log)
				s.id = log_spawn(c, &s, r.id, THAW_TRACE_SEG_REFRACTED);
			r = s;
			alive = 1;
		}
	}
	return color;
}

/* Linear -> sRGB transfer, then 8 bits, rounded to nearest. */
THAW_KFN uint8_t encode(float c)
{
	c = clampf(c, 0.0f, 1.0f);
	c = c <= 0.0031308f ? 12.92f * c : 1.055f * powf(c, 1.0f / 2.4f) - 0.055f;
	return (uint8_t)(c * 255.0f + 0.5f);
}

/* Samples per pixel (render.samples, docs/trace.md): sample k of n > 1
 * sits at the fractional parts of r + k (a1, a2), the R2 sequence (a the
 * inverse powers of the plastic number) rotated by r, a hash of the pixel
 * and simulation.seed.  Fixed point in 32 bits, so every tracer puts the
 * samples at the same floats; one sample is the pixel's centre. */
#define TRACE_R2_A1 3242174889u /* 2^32 / 1.32471795724... */
#define TRACE_R2_A2 2447445414u /* 2^32 / 1.32471795724...^2 */

/* Offsets in [0, 1) of sample k in pixel (x, y), 24 bits each. */
THAW_KFN void trace_sample_offset(THAW_GLOBAL const struct thaw_trace_params *P, int x, int y,
				  int k, float *ox, float *oy)
{
	if (P->samples[0] <= 1) {
		*ox = *oy = 0.5f;
		return;
	}
	thaw_u32 pix = (thaw_u32)y * (thaw_u32)P->counts[0] + (thaw_u32)x;
	thaw_u32 r1 = thaw_hash32(pix ^ thaw_hash32((thaw_u32)P->samples[1]));
	thaw_u32 r2 = thaw_hash32(r1);
	*ox = (float)((r1 + (thaw_u32)k * TRACE_R2_A1) >> 8) * (1.0f / 16777216.0f);
	*oy = (float)((r2 + (thaw_u32)k * TRACE_R2_A2) >> 8) * (1.0f / 16777216.0f);
}

/* One pixel (thesis 4.3, Eq. 4.7-4.9): the pinhole's primary rays through
 * pixel (x, y) (its centre, or render.samples jittered), trace(), their
 * mean in linear light, encode; rgb gets 3 bytes. */
THAW_KFN void trace_pixel(const struct trace_ctx *c, int x, int y, THAW_GLOBAL uint8_t *rgb)
{
	THAW_GLOBAL const struct thaw_trace_params *P = c->p;
	const int w = P->counts[0], h = P->counts[1], n = P->samples[0] > 1 ? P->samples[0] : 1;
	thaw_f3 sum = thaw_f3_make(0.0f, 0.0f, 0.0f);
	for (int k = 0; k < n; k++) {
		float ox, oy;
		trace_sample_offset(P, x, y, k, &ox, &oy);
		float sx = 2.0f * ((float)x + ox) / (float)w - 1.0f;
		float sy = 1.0f - 2.0f * ((float)y + oy) / (float)h;
		thaw_f3 d = thaw_f3_normalize(
			thaw_f3_add(thaw_f3_add(v3(P->cam_w), thaw_f3_scale(v3(P->cam_u), sx)),
				    thaw_f3_scale(v3(P->cam_v), sy)));
		sum = thaw_f3_add(sum, trace(c, v3(P->cam_pos), d));
	}
	thaw_f3 col = n > 1 ? thaw_f3_scale(sum, 1.0f / (float)n) : sum;
	rgb[0] = encode(col.x);
	rgb[1] = encode(col.y);
	rgb[2] = encode(col.z);
}

#endif
