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
 *                    spheres; metaballs plug in here).
 * The probe (log_spawn, log_end) only writes down the rays trace() spawns;
 * c->rays, when set, counts them by kind.
 */
#ifndef THAW_CL_SHARED_TRACE_RAY_H
#define THAW_CL_SHARED_TRACE_RAY_H

#include "shared/kfn.h"

#define FAR	1e30f
#define DET_EPS 1e-12f /* parallel to the triangle's plane */
#define DIR_EPS 1e-20f /* keeps 1/d finite, so slabs never see inf * 0 */

struct ray {
	thaw_f3 o, d;
	float w; /* throughput: share of this ray in the pixel */
	int depth;
	int id; /* its segment in ctx.log (thaw_trace_ref_ray); unused without one */
};

struct trace_wide; /* the CPU tracer's collapsed tree (src/trace/trace_cpu_priv.h) */

struct trace_ctx {
	THAW_GLOBAL const struct thaw_trace_params *p;
	THAW_GLOBAL const float *v;			  /* the soup, 18 floats per triangle */
	THAW_GLOBAL const struct thaw_trace_node *nodes;  /* its LBVH */
	THAW_GLOBAL const float *s;			  /* water spheres, 4 floats each */
	THAW_GLOBAL const struct thaw_trace_node *snodes; /* their LBVH */
	int water;					  /* THAW_WATER */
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
		int swap = tr > tl; /* push the farther first, so the nearer pops first */
		int far_c = swap ? r : l, near_c = swap ? l : r;
		float far_t = swap ? tr : tl, near_t = swap ? tl : tr;
		if (far_t < tmax && sp < THAW_TRACE_BVH_STACK)
			stack[sp++] = far_c;
		if (near_t < tmax && sp < THAW_TRACE_BVH_STACK)
			stack[sp++] = near_c;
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

/* The per-ray "closest water hit": the nearest sphere surface in (0, tmax)
 * (any_hit: the first found), by the same walk as bvh_hit.  Returns t (tmax
 * if none) and the sphere (-1 if none).  Each sphere is its own surface;
 * metaballs (thesis 4.2, Bezier clipping) will replace this function. */
THAW_KFN float water_hit(const struct trace_ctx *c, thaw_f3 o, thaw_f3 d, float tmax, int any_hit,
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
		int swap = tr > tl;
		int far_c = swap ? r : l, near_c = swap ? l : r;
		float far_t = swap ? tr : tl, near_t = swap ? tl : tr;
		if (far_t < tmax && sp < THAW_TRACE_BVH_STACK)
			stack[sp++] = far_c;
		if (near_t < tmax && sp < THAW_TRACE_BVH_STACK)
			stack[sp++] = near_c;
	}
	return tmax;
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

/* Light reaching o from a light dist away along l: 0 behind the floor,
 * 1 - alpha behind ice (one factor however many faces are crossed), times
 * 1 - alpha of water behind water (likewise), else 1. */
THAW_KFN float shadow(const struct trace_ctx *c, thaw_f3 o, thaw_f3 l, float dist)
{
	if (floor_hit(c, o, l, dist) > 0.0f)
		return 0.0f;
	int tri;
	float uv[2];
	if (c->rays)
		c->rays[THAW_TRACE_RAY_SHADOW]++;
	TRACE_MESH_HIT(c, o, l, dist, 1, &tri, uv);
	float vis = tri >= 0 ? c->p->shade[2] : 1.0f;
	if (c->water) {
		int sph = -1;
		if (vis > 0.0f)
			TRACE_WATER_HIT(c, o, l, dist, 1, &sph);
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
	struct ray r = {o, d, 1.0f, 0, 0};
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
		if (c->rays)
			c->rays[r.depth > 0 ? THAW_TRACE_RAY_SECONDARY : THAW_TRACE_RAY_PRIMARY]++;
		float t = TRACE_MESH_HIT(c, r.o, r.d, FAR, 0, &tri, uv);
		if (c->water) {
			/* thesis 4.3: the nearer of the mesh's and the water's hit wins */
			t = TRACE_WATER_HIT(c, r.o, r.d, t, 0, &sph);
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
		if (sph >= 0) {
			THAW_GLOBAL const float *sp_c = c->s + 4 * (size_t)sph;
			thaw_f3 ng = thaw_f3_normalize(
				thaw_f3_sub(p, thaw_f3_make(sp_c[0], sp_c[1], sp_c[2])));
			int inside = thaw_f3_dot(r.d, ng) > 0.0f; /* leaving this sphere */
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
			int inside = thaw_f3_dot(r.d, ng) > 0.0f;
			nf = inside ? thaw_f3_scale(ng, -1.0f) : ng;
			n = thaw_f3_add(thaw_f3_add(thaw_f3_scale(vert_nrm(c, tri, 0),
								  1.0f - uv[0] - uv[1]),
						    thaw_f3_scale(vert_nrm(c, tri, 1), uv[0])),
					thaw_f3_scale(vert_nrm(c, tri, 2), uv[1]));
			n = inside ? thaw_f3_scale(n, -1.0f) : n;
			n = thaw_f3_dot(n, r.d) < 0.0f ? thaw_f3_normalize(n) : nf;
			albedo = v3(P->ice);
			alpha = 1.0f;
			n1 = 1.0f;
			n2 = P->optics[0];
			clear = refraction;
			if (refraction) {
				/* alpha was paid on the way in */
				alpha = inside ? 0.0f : P->ice[3];
				n1 = inside ? P->optics[0] : 1.0f;
				n2 = inside ? 1.0f : P->optics[0];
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
			struct ray s = {thaw_f3_add(p, thaw_f3_scale(nf, P->optics[2])), rd, wr,
					r.depth + 1, 0};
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
			struct ray s = {thaw_f3_sub(p, thaw_f3_scale(nf, P->optics[2])),
					thaw_f3_normalize(td), wt, r.depth + 1, 0};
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

/* One pixel (thesis 4.3, Eq. 4.7-4.9): the pinhole's primary ray through
 * the centre of pixel (x, y), trace(), encode; rgb gets 3 bytes. */
THAW_KFN void trace_pixel(const struct trace_ctx *c, int x, int y, THAW_GLOBAL uint8_t *rgb)
{
	THAW_GLOBAL const struct thaw_trace_params *P = c->p;
	const int w = P->counts[0], h = P->counts[1];
	float sx = 2.0f * ((float)x + 0.5f) / (float)w - 1.0f;
	float sy = 1.0f - 2.0f * ((float)y + 0.5f) / (float)h;
	thaw_f3 d = thaw_f3_normalize(
		thaw_f3_add(thaw_f3_add(v3(P->cam_w), thaw_f3_scale(v3(P->cam_u), sx)),
			    thaw_f3_scale(v3(P->cam_v), sy)));
	thaw_f3 col = trace(c, v3(P->cam_pos), d);
	rgb[0] = encode(col.x);
	rgb[1] = encode(col.y);
	rgb[2] = encode(col.z);
}

#endif
