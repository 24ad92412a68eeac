/*
 * trace.comp — Whitted ray tracer, one invocation per pixel (thesis 4.3,
 * Eq. 4.7-4.9).  Hand-kept twin: src/trace/trace_ref.c; each function here
 * has a namesake there, in the same order, doing the same operations.
 *
 * src/trace/trace_gl.c prepends "#version 450" and these defines, taken from
 * struct thaw_trace_params:
 *   THAW_MAX_DEPTH   reflection/refraction levels (ray stack size)
 *   THAW_REFRACTION  0 for opaque ice: ice's refraction path is compiled out
 *   THAW_FLOOR       0 without a floor
 *   THAW_WATER       1 only for frames with water particles
 *   THAW_METABALLS   1 for render.water = metaballs (thesis 4.2-4.3): the
 *                    water is one isosurface found by Bezier clipping, ice
 *                    touching it refracts against water, and shadows pay
 *                    per body crossed; also in the dry variant
 *   THAW_MAX_LIGHTS, THAW_BVH_STACK  array sizes shared with C
 *
 * The metaball maths is a GLSL twin of cl/shared/metaball.h (GLSL has no
 * pointers, which that header's list and out-parameters are written with),
 * and the metaball ray logic of cl/shared/trace_ray.h; tests/test_trace_gl.c
 * compares the images.
 */
#if !defined(THAW_MAX_DEPTH) || !defined(THAW_REFRACTION) || !defined(THAW_FLOOR) || \
	!defined(THAW_WATER) || !defined(THAW_METABALLS) || !defined(THAW_MAX_LIGHTS) || \
	!defined(THAW_BVH_STACK)
#error "trace.comp needs the defines that trace_gl.c prepends"
#endif

layout(local_size_x = 8, local_size_y = 8) in;

/* struct thaw_trace_params (src/trace/trace_params.h), field for field. */
layout(std140, binding = 0) uniform Params {
	vec4 cam_pos, cam_u, cam_v, cam_w;
	vec4 sky_top, sky_bottom, ambient, ice;
	vec4 floor_a, floor_b, optics, shade;
	ivec4 counts; /* width, height, tri_count, node_count */
	ivec4 flags;  /* max_depth, refraction, floor, light_count */
	vec4 water;   /* rgb albedo, a = alpha; ior in optics.w, shadow in shade.w */
	ivec4 wcounts; /* sphere_count, sphere_node_count, metaballs: mb_pad's float bits, no BVH */
	ivec4 samples; /* primary rays per pixel, simulation.seed's bits */
	vec4 light_pos[THAW_MAX_LIGHTS];
	vec4 light_col[THAW_MAX_LIGHTS];
} P;

/* Triangle soup: 18 floats per triangle, vertex = px py pz nx ny nz. */
layout(std430, binding = 0) readonly buffer Verts { float v[]; };
/* LBVH node i = nodes[2i] (bmin, left as int bits), nodes[2i+1] (bmax, right). */
layout(std430, binding = 1) readonly buffer Nodes { vec4 nodes[]; };
/* One uint per pixel, row 0 at the top: r | g << 8 | b << 16. */
layout(std430, binding = 2) writeonly buffer Image { uint pixels[]; };
#if THAW_WATER
/* Water particles: centre xyz and radius w (m). */
layout(std430, binding = 3) readonly buffer Spheres { vec4 spheres[]; };
/* Their LBVH, laid out as Nodes; a leaf ~c is sphere c. */
layout(std430, binding = 4) readonly buffer SphereNodes { vec4 snodes[]; };
#endif

#define STACK_SIZE (THAW_MAX_DEPTH > 0 ? THAW_MAX_DEPTH : 1)
const float FAR = 1e30;
const float DET_EPS = 1e-12; /* parallel to the triangle's plane */
const float DIR_EPS = 1e-20; /* keeps 1/d finite, so slabs never see inf * 0 */

struct Ray {
	vec3 o, d;
	float w;   /* throughput: share of this ray in the pixel */
	int depth;
	bool in_ice; /* metaballs: the ray runs inside the ice, where water is not looked for */
};

vec3 vert_pos(int tri, int k)
{
	int b = tri * 18 + k * 6;
	return vec3(v[b], v[b + 1], v[b + 2]);
}

vec3 vert_nrm(int tri, int k)
{
	int b = tri * 18 + k * 6 + 3;
	return vec3(v[b], v[b + 1], v[b + 2]);
}

/* Möller-Trumbore: t in (0, tmax) or -1; uv = barycentrics of vertices 1, 2. */
float tri_hit(vec3 o, vec3 d, int tri, float tmax, out vec2 uv)
{
	vec3 p0 = vert_pos(tri, 0);
	vec3 e1 = vert_pos(tri, 1) - p0;
	vec3 e2 = vert_pos(tri, 2) - p0;
	vec3 pv = cross(d, e2);
	float det = dot(e1, pv);
	uv = vec2(0.0);
	if (abs(det) < DET_EPS)
		return -1.0;
	float inv = 1.0 / det;
	vec3 s = o - p0;
	float a = dot(s, pv) * inv;
	if (a < 0.0 || a > 1.0)
		return -1.0;
	vec3 q = cross(s, e1);
	float b = dot(d, q) * inv;
	if (b < 0.0 || a + b > 1.0)
		return -1.0;
	float t = dot(e2, q) * inv;
	if (t <= 0.0 || t >= tmax)
		return -1.0;
	uv = vec2(a, b);
	return t;
}

/* Slab test: where the ray enters the box, or FAR if it misses it within
 * [0, tmax]. */
float box_hit(vec3 o, vec3 inv_d, vec4 lo, vec4 hi, float tmax)
{
	vec3 t0 = (lo.xyz - o) * inv_d;
	vec3 t1 = (hi.xyz - o) * inv_d;
	vec3 tn = min(t0, t1);
	vec3 tf = max(t0, t1);
	float tnear = max(max(tn.x, tn.y), max(tn.z, 0.0));
	float tfar = min(min(tf.x, tf.y), min(tf.z, tmax));
	return tnear <= tfar ? tnear : FAR;
}

float safe_inv(float x) { return 1.0 / (abs(x) < DIR_EPS ? DIR_EPS : x); }

/* One child of a node: a leaf's triangle is tested at once (narrowing tmax,
 * tri, uv); an internal node's box gives its entry distance (FAR: missed). */
float child_hit(vec3 o, vec3 d, vec3 inv_d, int c, inout float tmax, inout int tri, inout vec2 uv)
{
	if (c >= 0)
		return c < P.counts.w ? box_hit(o, inv_d, nodes[2 * c], nodes[2 * c + 1], tmax) : FAR;
	if (~c >= P.counts.z)
		return FAR;
	vec2 h;
	float t = tri_hit(o, d, ~c, tmax, h);
	if (t >= 0.0) {
		tmax = t;
		tri = ~c;
		uv = h;
	}
	return FAR;
}

/* Closest hit (any_hit false) or first hit found in (0, tmax): walk the LBVH
 * with an explicit stack of node indices, nearer child on top.  Returns t
 * (tmax if none) and the triangle (-1 if none). */
float bvh_hit(vec3 o, vec3 d, float tmax, bool any_hit, out int tri, out vec2 uv)
{
	int stack[THAW_BVH_STACK];
	int sp = 0;
	tri = -1;
	uv = vec2(0.0);
	if (P.counts.w == 0)
		return tmax;
	vec3 inv_d = vec3(safe_inv(d.x), safe_inv(d.y), safe_inv(d.z));
	if (box_hit(o, inv_d, nodes[0], nodes[1], tmax) < FAR)
		stack[sp++] = 0;
	while (sp > 0) {
		int ni = stack[--sp];
		int l = floatBitsToInt(nodes[2 * ni].w);
		int r = floatBitsToInt(nodes[2 * ni + 1].w);
		float tl = child_hit(o, d, inv_d, l, tmax, tri, uv);
		if (any_hit && tri >= 0)
			return tmax;
		float tr = child_hit(o, d, inv_d, r, tmax, tri, uv);
		if (any_hit && tri >= 0)
			return tmax;
		bool swap = tr > tl; /* push the farther first, so the nearer pops first */
		int far_c = swap ? r : l, near_c = swap ? l : r;
		float far_t = swap ? tr : tl, near_t = swap ? tl : tr;
		if (far_t < tmax && sp < THAW_BVH_STACK)
			stack[sp++] = far_c;
		if (near_t < tmax && sp < THAW_BVH_STACK)
			stack[sp++] = near_c;
	}
	return tmax;
}

#if THAW_WATER
/* Ray-sphere for a unit d: the nearer crossing in (0, tmax), the far one
 * from inside, or -1.  The discriminant comes from the closest-approach
 * point f, not from |o - c|^2 - r^2, which cancels a millimetre radius away
 * at a metre; grazing (h2 = 0) and radius-0 spheres miss. */
float sphere_hit(vec3 o, vec3 d, int i, float tmax)
{
	vec4 s = spheres[i];
	vec3 oc = o - s.xyz;
	float tc = -dot(oc, d);
	vec3 f = oc + tc * d;
	float h2 = s.w * s.w - dot(f, f);
	if (h2 <= 0.0)
		return -1.0;
	float h = sqrt(h2);
	float t = tc - h > 0.0 ? tc - h : tc + h;
	return t > 0.0 && t < tmax ? t : -1.0;
}

/* child_hit over the sphere LBVH. */
float sphere_child_hit(vec3 o, vec3 d, vec3 inv_d, int c, inout float tmax, inout int sph)
{
	if (c >= 0)
		return c < P.wcounts.y ? box_hit(o, inv_d, snodes[2 * c], snodes[2 * c + 1], tmax) : FAR;
	if (~c >= P.wcounts.x)
		return FAR;
	float t = sphere_hit(o, d, ~c, tmax);
	if (t >= 0.0) {
		tmax = t;
		sph = ~c;
	}
	return FAR;
}

/* The nearest sphere surface in (0, tmax) (any_hit: the first found), by
 * the same walk as bvh_hit.  Returns t (tmax if none) and the sphere (-1 if
 * none).  Each sphere is its own surface (render.water = spheres). */
float spheres_hit(vec3 o, vec3 d, float tmax, bool any_hit, out int sph)
{
	int stack[THAW_BVH_STACK];
	int sp = 0;
	sph = -1;
	if (P.wcounts.y == 0)
		return tmax;
	vec3 inv_d = vec3(safe_inv(d.x), safe_inv(d.y), safe_inv(d.z));
	if (box_hit(o, inv_d, snodes[0], snodes[1], tmax) < FAR)
		stack[sp++] = 0;
	while (sp > 0) {
		int ni = stack[--sp];
		int l = floatBitsToInt(snodes[2 * ni].w);
		int r = floatBitsToInt(snodes[2 * ni + 1].w);
		float tl = sphere_child_hit(o, d, inv_d, l, tmax, sph);
		if (any_hit && sph >= 0)
			return tmax;
		float tr = sphere_child_hit(o, d, inv_d, r, tmax, sph);
		if (any_hit && sph >= 0)
			return tmax;
		bool swap = tr > tl;
		int far_c = swap ? r : l, near_c = swap ? l : r;
		float far_t = swap ? tr : tl, near_t = swap ? tl : tr;
		if (far_t < tmax && sp < THAW_BVH_STACK)
			stack[sp++] = far_c;
		if (near_t < tmax && sp < THAW_BVH_STACK)
			stack[sp++] = near_c;
	}
	return tmax;
}
#endif

#if THAW_METABALLS && THAW_WATER
/* Metaballs (thesis 4.2): the twin of cl/shared/metaball.h, function for
 * function (thaw_metaball_X is mb_X here), the same operations in the same
 * order.  The constants are the C floats, written out: q = 1, T = 8/27,
 * R = sqrt(3) r_eq, eps = 1e-5 of an interval, 16 clips per interval, 32
 * balls per list, 16 pending halves. */
#define MB_NCP	       7 /* control points of a degree-6 curve */
#define MB_MAX_BALLS   32
#define MB_STACK_DEPTH 16
const float MB_Q = 1.0;
const float MB_T = 0.296296299;		/* (8.0f / 27.0f) */
const float MB_R_PER_REQ = 1.7320508; /* sqrt 3 */
const float MB_EPS = 1e-5;
const uint MB_ITERS = 16u;
const float MB_THIRD = 0.333333343;	/* (1.0f / 3.0f) */
const float MB_FIFTEENTH = 0.0666666701; /* (1.0f / 15.0f) */
const float MB_SIXTH = 0.166666672;	/* (1.0f / 6.0f) */
const uint MB_EXIT = 1u, MB_CAPPED = 2u, MB_STACK_FULL = 4u, MB_OVERFLOW = 8u, MB_RESUME = 16u;

/* q f(|x - P|^2 / R^2), f(u) = (1 - u)^3 for u < 1, else 0 (Eq. 4.2). */
float mb_kernel(float r2_over_R2, float q)
{
	float g = 1.0 - r2_over_R2;
	return g > 0.0 ? q * g * g * g : 0.0;
}

/* Seven Bernstein coefficients of p^3, p the quadratic b0 b1 b2 (Eq. 4.4
 * for this kernel: the product rule twice). */
void mb_cube(float b0, float b1, float b2, out float e[MB_NCP])
{
	float c0 = b0 * b0, c1 = b0 * b1, c2 = (b0 * b2 + 2.0 * b1 * b1) * MB_THIRD;
	float c3 = b1 * b2, c4 = b2 * b2;
	e[0] = c0 * b0;
	e[1] = (c0 * b1 + 2.0 * c1 * b0) * MB_THIRD;
	e[2] = (c0 * b2 + 8.0 * c1 * b1 + 6.0 * c2 * b0) * MB_FIFTEENTH;
	e[3] = (c1 * b2 + 3.0 * c2 * b1 + c3 * b0) * 0.2;
	e[4] = (6.0 * c2 * b2 + 8.0 * c3 * b1 + c4 * b0) * MB_FIFTEENTH;
	e[5] = (2.0 * c3 * b2 + c4 * b1) * MB_THIRD;
	e[6] = c4 * b2;
}

/* e, a curve on [0, 1], replaced by its piece on [s0, s1] reparameterised
 * to [0, 1] (thesis 4.2.4: de Casteljau at s1, then at s0/s1).  The left
 * part's inner loop counts up where C counts k from 6 down to r: Mesa 22.3
 * llvmpipe compiles that form as if its body never ran (docs/trace.md). */
void mb_bezier_sub(inout float e[MB_NCP], float s0, float s1)
{
	if (!(s1 > 0.0)) {
		for (int k = 1; k < MB_NCP; k++)
			e[k] = e[0];
		return;
	}
	for (int r = 1; r < MB_NCP; r++)
		for (int j = 0; j < MB_NCP - r; j++) {
			int k = MB_NCP - 1 - j; /* k from 6 down to r */
			e[k] = e[k - 1] + s1 * (e[k] - e[k - 1]);
		}
	float u = s0 / s1;
	if (!(u > 0.0))
		return;
	for (int r = 1; r < MB_NCP; r++)
		for (int k = 0; k < MB_NCP - r; k++)
			e[k] = e[k] + u * (e[k + 1] - e[k]);
}

/* Bezier clipping (thesis 4.2.3): where the convex hull of (k/6, e_k) meets
 * y = 0, as the span of the sections of every segment between points on
 * either side.  false: the hull misses the line, no root in [0, 1]. */
bool mb_bezier_clip(float e[MB_NCP], out float smin, out float smax)
{
	float lo = 7.0, hi = -1.0;
	smin = 0.0;
	smax = 1.0;
	for (int i = 0; i < MB_NCP; i++) {
		if (e[i] == 0.0) {
			lo = min(lo, float(i));
			hi = max(hi, float(i));
		}
		for (int j = i + 1; j < MB_NCP; j++) {
			if (!((e[i] < 0.0 && e[j] > 0.0) || (e[i] > 0.0 && e[j] < 0.0)))
				continue;
			float x = float(i) + float(j - i) * (e[i] / (e[i] - e[j]));
			lo = min(lo, x);
			hi = max(hi, x);
		}
	}
	if (lo > hi)
		return false;
	smin = max(lo * MB_SIXTH - 1e-6, 0.0);
	smax = min(hi * MB_SIXTH + 1e-6, 1.0);
	return true;
}

/* The first root in [0, 1] of e: clip, halve when a clip removes less than
 * half (near half first), until narrower than eps or max_iters clips. */
bool mb_bezier_root(float e[MB_NCP], float eps, uint max_iters, out float s, inout uint iters,
		    inout uint flags)
{
	float c[MB_NCP];
	float stack[2 * MB_STACK_DEPTH];
	int sp = 0;
	float a = 0.0, b = 1.0;
	uint it = 0u;
	s = 0.0;
	for (int k = 0; k < MB_NCP; k++)
		c[k] = e[k];
	for (;;) {
		float smin, smax;
		if (it >= max_iters) {
			flags |= MB_CAPPED;
			s = 0.5 * (a + b);
			iters += it;
			return true;
		}
		it++;
		if (!mb_bezier_clip(c, smin, smax)) {
			if (sp == 0) {
				iters += it;
				return false;
			}
			sp--;
			a = stack[2 * sp];
			b = stack[2 * sp + 1];
			for (int k = 0; k < MB_NCP; k++)
				c[k] = e[k];
			mb_bezier_sub(c, a, b);
			continue;
		}
		float na = a + (b - a) * smin, nb = a + (b - a) * smax;
		if (nb - na < eps) {
			s = 0.5 * (na + nb);
			iters += it;
			return true;
		}
		mb_bezier_sub(c, smin, smax);
		a = na;
		b = nb;
		if (smax - smin > 0.5) {
			float mid = 0.5 * (a + b);
			if (sp < MB_STACK_DEPTH) {
				stack[2 * sp] = mid;
				stack[2 * sp + 1] = b;
				sp++;
			} else {
				flags |= MB_STACK_FULL;
			}
			mb_bezier_sub(c, 0.0, 0.5);
			b = mid;
		}
	}
}

/* One ball seen along the ray: g(t) = a - k (t - tc)^2 on [t0, t1]. */
struct Span {
	vec3 wc; /* o + tc d - P */
	float tc, a, k, q, t0, t1;
};

/* The ray's list of balls (struct thaw_metaball_list): one per invocation,
 * filled by metaball_gather and read by mb_list_hit before the next. */
Span mb_ball[MB_MAX_BALLS];
uint mb_n, mb_dropped;
float mb_tmin, mb_tmax, mb_t_cut;

void mb_list_init(float tmin, float tmax)
{
	mb_n = 0u;
	mb_dropped = 0u;
	mb_tmin = tmin;
	mb_tmax = tmax;
	mb_t_cut = tmax;
}

/* Add the ball (centre, support R, weight q) as the ray o + t d sees it;
 * when the list is full the balls entering first are kept and t_cut is the
 * first entry among the others. */
bool mb_list_add(vec3 centre, float radius, float q, vec3 o, vec3 d)
{
	float dd = dot(d, d);
	if (!(dd > 0.0) || !(radius > 0.0))
		return false;
	vec3 w = o - centre;
	float tc = -dot(w, d) / dd;
	vec3 wc = w + d * tc;
	float inv_r2 = 1.0 / (radius * radius);
	float a = 1.0 - dot(wc, wc) * inv_r2;
	if (!(a > 0.0))
		return false;
	float k = dd * inv_r2;
	float reach = sqrt(a / k);
	float t0 = tc - reach, t1 = tc + reach;
	if (t1 <= mb_tmin || t0 >= mb_tmax)
		return false;
	float key = max(t0, mb_tmin);
	uint slot = mb_n;
	if (mb_n == uint(MB_MAX_BALLS)) {
		uint far_i = 0u;
		for (uint i = 1u; i < mb_n; i++)
			if (mb_ball[i].t0 > mb_ball[far_i].t0)
				far_i = i;
		float far_key = max(mb_ball[far_i].t0, mb_tmin);
		mb_dropped++;
		if (key >= far_key) {
			mb_t_cut = min(mb_t_cut, key);
			return true;
		}
		mb_t_cut = min(mb_t_cut, far_key);
		slot = far_i;
	} else {
		mb_n++;
	}
	mb_ball[slot] = Span(wc, tc, a, k, q, t0, t1);
	return true;
}

float mb_span_g(uint i, float t)
{
	float u = t - mb_ball[i].tc;
	return mb_ball[i].a - mb_ball[i].k * u * u;
}

/* Ball i's q g^3 on [u0, u1] as seven Bernstein coefficients (blossoms). */
void mb_span_curve(uint i, float u0, float u1, out float e[MB_NCP])
{
	float v0 = u0 - mb_ball[i].tc, v1 = u1 - mb_ball[i].tc;
	float a = mb_ball[i].a, k = mb_ball[i].k;
	mb_cube(a - k * v0 * v0, a - k * v0 * v1, a - k * v1 * v1, e);
	for (int j = 0; j < MB_NCP; j++)
		e[j] *= mb_ball[i].q;
}

float mb_list_field(float t)
{
	float s = 0.0;
	for (uint i = 0u; i < mb_n; i++) {
		float g = mb_span_g(i, t);
		if (g > 0.0)
			s += mb_ball[i].q * g * g * g;
	}
	return s;
}

/* -grad F at o + t d, normalised (points out of the water); -d where it
 * vanishes. */
vec3 mb_list_normal(vec3 d, float t)
{
	vec3 n = vec3(0.0);
	for (uint i = 0u; i < mb_n; i++) {
		float g = mb_span_g(i, t);
		if (!(g > 0.0))
			continue;
		vec3 r = mb_ball[i].wc + d * (t - mb_ball[i].tc);
		n = n + r * (mb_ball[i].q * mb_ball[i].k * g * g);
	}
	if (!(dot(n, n) > 0.0))
		n = -d;
	return normalize(n);
}

/* The first crossing of F = T on [tmin, min(tmax, t_cut)] (thesis 4.2.6):
 * intervals between the sorted entries and exits, the covering balls'
 * curves summed (Eq. 4.5), T subtracted, the first root clipped.  true
 * with t and normal; false with RESUME in flags and t = t_cut when balls
 * were dropped before tmax. */
bool mb_list_hit(vec3 d, out float t, out vec3 normal, out uint flags)
{
	float end = mb_tmax;
	uint iters = 0u;
	flags = 0u;
	t = mb_tmax;
	normal = -d;
	if (mb_dropped > 0u) {
		if (mb_t_cut > mb_tmin)
			end = mb_t_cut;
		else
			flags |= MB_OVERFLOW;
	}
	if (mb_list_field(mb_tmin) > MB_T)
		flags |= MB_EXIT;
	float u0 = mb_tmin;
	while (u0 < end) {
		float u1 = end;
		for (uint i = 0u; i < mb_n; i++) {
			if (mb_ball[i].t0 > u0)
				u1 = min(u1, mb_ball[i].t0);
			if (mb_ball[i].t1 > u0)
				u1 = min(u1, mb_ball[i].t1);
		}
		float e[MB_NCP] = float[MB_NCP](0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
		for (uint i = 0u; i < mb_n; i++) {
			if (mb_ball[i].t0 > u0 || mb_ball[i].t1 < u1)
				continue;
			float f[MB_NCP];
			mb_span_curve(i, u0, u1, f);
			for (int j = 0; j < MB_NCP; j++)
				e[j] += f[j]; /* Eq. 4.5 */
		}
		int below = 0, above = 0;
		for (int j = 0; j < MB_NCP; j++) {
			e[j] -= MB_T;
			below += e[j] < 0.0 ? 1 : 0;
			above += e[j] > 0.0 ? 1 : 0;
		}
		float s;
		if (below < MB_NCP && above < MB_NCP &&
		    mb_bezier_root(e, MB_EPS, MB_ITERS, s, iters, flags)) {
			t = u0 + (u1 - u0) * s; /* Eq. 4.6: the hit is o + t d */
			normal = mb_list_normal(d, t);
			return true;
		}
		u0 = u1;
	}
	if (end < mb_tmax) {
		flags |= MB_RESUME;
		t = end;
	}
	return false;
}

/* min and max of numbers that are never NaN, as plain compares (the C
 * twin's min_nn, max_nn). */
float min_nn(float a, float b) { return a < b ? a : b; }
float max_nn(float a, float b) { return a > b ? a : b; }

/* Slab test of a sphere-LBVH node grown by pad on every side (the balls'
 * supports): where the ray enters it within [tmin, tmax], or FAR. */
float support_box_hit(vec3 o, vec3 inv_d, int ni, float pad, float tmin, float tmax)
{
	vec3 pv = vec3(pad);
	vec3 t0 = (snodes[2 * ni].xyz - pv - o) * inv_d;
	vec3 t1 = (snodes[2 * ni + 1].xyz + pv - o) * inv_d;
	vec3 tn = vec3(min_nn(t0.x, t1.x), min_nn(t0.y, t1.y), min_nn(t0.z, t1.z));
	vec3 tf = vec3(max_nn(t0.x, t1.x), max_nn(t0.y, t1.y), max_nn(t0.z, t1.z));
	float tnear = max_nn(max_nn(tn.x, tn.y), max_nn(tn.z, tmin));
	float tfar = min_nn(min_nn(tf.x, tf.y), min_nn(tf.z, tmax));
	return tnear <= tfar ? tnear : FAR;
}

/* (sqrt 3 - 1) max r: every node's box grown to the supports below it
 * (trace_gl.c computes it as the C twin's host setup does). */
float mb_pad() { return intBitsToFloat(P.wcounts.z); }

void mb_add_sphere(int i, vec3 o, vec3 d)
{
	vec4 s = spheres[i];
	mb_list_add(s.xyz, MB_R_PER_REQ * s.w, MB_Q, o, d);
}

/* Thesis 4.2: every ball whose support meets [mb_tmin, mb_tmax], gathered
 * from the sphere LBVH into the list (wcounts.w: every ball, no LBVH). */
void metaball_gather(vec3 o, vec3 d, vec3 inv_d)
{
	int stack[THAW_BVH_STACK];
	int sp = 0;
	float pad = mb_pad();
	if (P.wcounts.w != 0) {
		for (int i = 0; i < P.wcounts.x; i++)
			mb_add_sphere(i, o, d);
		return;
	}
	if (support_box_hit(o, inv_d, 0, pad, mb_tmin, mb_tmax) < FAR)
		stack[sp++] = 0;
	while (sp > 0) {
		int ni = stack[--sp];
		int ch[2] = int[2](floatBitsToInt(snodes[2 * ni].w), floatBitsToInt(snodes[2 * ni + 1].w));
		/* subtrees entered past t_cut would only be dropped */
		float hi = min(mb_tmax, mb_t_cut);
		float tn[2] = float[2](FAR, FAR);
		for (int k = 0; k < 2; k++)
			if (ch[k] >= 0 && ch[k] < P.wcounts.y)
				tn[k] = support_box_hit(o, inv_d, ch[k], pad, mb_tmin, hi);
		int first = tn[1] > tn[0] ? 1 : 0; /* the farther, pushed first */
		for (int j = 0; j < 2; j++) {
			int k = j != 0 ? 1 - first : first;
			if (ch[k] >= 0) {
				if (tn[k] < FAR && sp < THAW_BVH_STACK)
					stack[sp++] = ch[k];
			} else if (~ch[k] < P.wcounts.x && (k == 0 || ch[1] != ch[0])) {
				mb_add_sphere(~ch[k], o, d);
			}
		}
	}
}

/* The first crossing of the water's isosurface (Eq. 4.2) in [tmin, tmax]
 * (Fig. 4.11: the mesh's hit is tmax), gathering again from the list's cut
 * while it answers RESUME.  Returns t (tmax if none), sph 0 on a hit (-1
 * if none) and ng, the outward normal. */
float metaball_hit(vec3 o, vec3 d, float tmin, float tmax, out int sph, out vec3 ng)
{
	sph = -1;
	ng = d;
	if (P.wcounts.y == 0)
		return tmax;
	vec3 inv_d = vec3(safe_inv(d.x), safe_inv(d.y), safe_inv(d.z));
	for (int pass = 0; pass <= P.wcounts.x; pass++) {
		float t;
		vec3 n;
		uint flags;
		mb_list_init(tmin, tmax);
		metaball_gather(o, d, inv_d);
		if (mb_list_hit(d, t, n, flags)) {
			sph = 0;
			ng = n;
			return t;
		}
		if ((flags & MB_RESUME) == 0u)
			break;
		tmin = t;
	}
	return tmax;
}

/* The water's field sum q f at p (Eq. 4.2 without T), from the balls whose
 * support holds p: above T the ice's surface there touches water. */
float water_field_at(vec3 p)
{
	int stack[THAW_BVH_STACK];
	int sp = 0;
	float f = 0.0;
	float pad = mb_pad();
	if (P.wcounts.y == 0)
		return 0.0;
	stack[sp++] = 0;
	while (sp > 0) {
		int ni = stack[--sp];
		vec4 lo = snodes[2 * ni], hi = snodes[2 * ni + 1];
		if (p.x < lo.x - pad || p.y < lo.y - pad || p.z < lo.z - pad || p.x > hi.x + pad ||
		    p.y > hi.y + pad || p.z > hi.z + pad)
			continue;
		int ch[2] = int[2](floatBitsToInt(lo.w), floatBitsToInt(hi.w));
		for (int k = 0; k < 2; k++) {
			if (ch[k] >= 0) {
				if (ch[k] < P.wcounts.y && sp < THAW_BVH_STACK)
					stack[sp++] = ch[k];
			} else if (~ch[k] < P.wcounts.x && (k == 0 || ch[1] != ch[0])) {
				vec4 s = spheres[~ch[k]];
				float R = MB_R_PER_REQ * s.w;
				vec3 w = p - s.xyz;
				f += mb_kernel(dot(w, w) / (R * R), MB_Q);
			}
		}
	}
	return f;
}
#endif /* THAW_METABALLS && THAW_WATER */

#if THAW_WATER
/* The per-ray "closest water hit" in (0, tmax): spheres (any_hit: the first
 * found) or the metaballs' isosurface (ng its outward normal).  Returns t
 * (tmax if none) and sph (-1 if none). */
float water_hit(vec3 o, vec3 d, float tmax, bool any_hit, out int sph, out vec3 ng)
{
#if THAW_METABALLS
	return metaball_hit(o, d, 0.0, tmax, sph, ng);
#else
	ng = d;
	return spheres_hit(o, d, tmax, any_hit, sph);
#endif
}
#endif

/* The floor plane y = height: t in (0, tmax) or -1. */
float floor_hit(vec3 o, vec3 d, float tmax)
{
#if THAW_FLOOR
	if (abs(d.y) < DIR_EPS)
		return -1.0;
	float t = (P.floor_a.w - o.y) / d.y;
	return t > 0.0 && t < tmax ? t : -1.0;
#else
	return -1.0;
#endif
}

vec3 checker(vec3 p)
{
	/* float parity: int() of a far-away coordinate would overflow */
	float c = floor(p.x / P.floor_b.w) + floor(p.z / P.floor_b.w);
	return c - 2.0 * floor(0.5 * c) < 0.5 ? P.floor_a.rgb : P.floor_b.rgb;
}

vec3 sky(vec3 d)
{
	float s = clamp(0.5 * (d.y + 1.0), 0.0, 1.0);
	return P.sky_bottom.rgb * (1.0 - s) + P.sky_top.rgb * s;
}

#if THAW_METABALLS
/* Crossings a shadow ray follows through ice or water before it gives up
 * (TRACE_SHADOW_CROSSINGS of the C twin). */
#define SHADOW_CROSSINGS 16

/* The geometric normal of a triangle (CCW seen from outside). */
vec3 tri_normal(int tri)
{
	vec3 p0 = vert_pos(tri, 0);
	return normalize(cross(vert_pos(tri, 1) - p0, vert_pos(tri, 2) - p0));
}

/* Thesis 4.3's shadows (render.water = metaballs): 1 - alpha for each body
 * of ice and each body of water the ray passes through, counted at the
 * faces where it leaves one.  Opaque ice: 0 at its first face. */
float shadow_bodies(vec3 o, vec3 l, float dist)
{
	int tri;
	vec2 uv;
	float vis = 1.0;
	if (P.shade.z <= 0.0) {
		bvh_hit(o, l, dist, true, tri, uv);
		if (tri >= 0)
			return 0.0;
	} else {
		float t0 = 0.0;
		for (int i = 0; i < SHADOW_CROSSINGS; i++) {
			vec3 q = o + l * t0;
			float t = bvh_hit(q, l, dist - t0, false, tri, uv);
			if (tri < 0)
				break;
			if (dot(l, tri_normal(tri)) > 0.0)
				vis *= P.shade.z;
			t0 += t + P.optics.z;
			if (t0 >= dist)
				break;
		}
	}
#if THAW_WATER
	float t0 = 0.0;
	for (int i = 0; i < SHADOW_CROSSINGS && vis > 0.0; i++) {
		int sph;
		vec3 n;
		float t = metaball_hit(o, l, t0, dist, sph, n);
		if (sph < 0)
			break;
		if (dot(l, n) > 0.0)
			vis *= P.shade.w;
		t0 = t + P.optics.z;
		if (t0 >= dist)
			break;
	}
#endif
	return vis;
}
#endif

/* Light reaching o from a light dist away along l: 0 behind the floor,
 * 1 - alpha behind ice (one factor however many faces are crossed), times
 * 1 - alpha of water behind water (likewise), else 1; with metaballs,
 * shadow_bodies. */
float shadow(vec3 o, vec3 l, float dist)
{
	if (floor_hit(o, l, dist) > 0.0)
		return 0.0;
#if THAW_METABALLS
	return shadow_bodies(o, l, dist);
#else
	int tri;
	vec2 uv;
	bvh_hit(o, l, dist, true, tri, uv);
	float vis = tri >= 0 ? P.shade.z : 1.0;
#if THAW_WATER
	int sph;
	vec3 ng;
	if (vis > 0.0)
		water_hit(o, l, dist, true, sph, ng);
	else
		sph = -1;
	vis *= sph >= 0 ? P.shade.w : 1.0;
#endif
	return vis;
#endif
}

/* I_c of Eq. 4.7: ambient + Lambert + Blinn-Phong from each point light.
 * n: shading normal facing the viewer; nf: geometric, same side. */
vec3 direct(vec3 p, vec3 n, vec3 nf, vec3 d, vec3 albedo)
{
	vec3 c = P.ambient.rgb * albedo;
	vec3 o = p + nf * P.optics.z;
	for (int i = 0; i < P.flags.w; i++) {
		vec3 to_l = P.light_pos[i].xyz - p;
		float dist = length(to_l);
		vec3 l = to_l / dist;
		float ndl = dot(n, l);
		if (ndl <= 0.0)
			continue;
		float vis = shadow(o, l, dist);
		if (vis <= 0.0)
			continue;
		vec3 h = normalize(l - d);
		float spec = P.shade.x * pow(max(dot(n, h), 0.0), P.shade.y);
		c += vis * P.light_col[i].rgb * (albedo * ndl + vec3(spec));
	}
	return c;
}

/* Schlick's Fresnel reflectance; cos_c is the cosine on the optically
 * thinner side, as Schlick's formula wants. */
float fresnel(float n1, float n2, float cos_c)
{
	float r0 = (n1 - n2) / (n1 + n2);
	r0 *= r0;
	float m = 1.0 - cos_c;
	return r0 + (1.0 - r0) * (m * m * m * m * m);
}

/* Iterative Whitted tracing (thesis 4.3): reflections go on an explicit stack,
 * refraction replaces the current ray, and a ray ends below min_intensity or
 * past max_depth; then the next one is popped. */
vec3 trace(vec3 o, vec3 d)
{
	Ray stack[STACK_SIZE];
	int sp = 0;
	Ray r = Ray(o, d, 1.0, 0, false);
	bool alive = true;
	vec3 color = vec3(0.0);
	while (alive || sp > 0) {
		if (!alive)
			r = stack[--sp];
		alive = false;
		int tri;
		vec2 uv;
		float t = bvh_hit(r.o, r.d, FAR, false, tri, uv);
#if THAW_WATER
		/* thesis 4.3: the nearer of the mesh's and the water's hit wins;
		 * the mesh's is the metaballs' tmax (Fig. 4.11) */
		int sph = -1;
		vec3 wn = r.d; /* the water's outward normal at a metaball hit */
		if (!r.in_ice) {
			t = water_hit(r.o, r.d, t, false, sph, wn);
			if (sph >= 0)
				tri = -1;
		}
#else
		const int sph = -1;
#endif
		float tf = floor_hit(r.o, r.d, t);
		if (tf > 0.0) {
			vec3 p = r.o + tf * r.d;
			vec3 n = vec3(0.0, r.d.y < 0.0 ? 1.0 : -1.0, 0.0);
			color += r.w * direct(p, n, n, r.d, checker(p));
			continue;
		}
		if (tri < 0 && sph < 0) {
			color += r.w * sky(r.d);
			continue;
		}
		vec3 p = r.o + t * r.d;
		/* The surface: normals facing the ray (nf geometric, n shading), the
		 * local albedo and alpha, the indices on either side, and whether
		 * it has a refraction path at all. */
		vec3 nf, n, albedo;
		float alpha, n1, n2;
		bool clear, inside;
#if THAW_WATER
		if (sph >= 0) {
#if THAW_METABALLS
			vec3 ng = wn;
#else
			vec3 ng = normalize(p - spheres[sph].xyz);
#endif
			inside = dot(r.d, ng) > 0.0; /* leaving this sphere (the water) */
			nf = inside ? -ng : ng;
			n = nf;
			albedo = P.water.rgb;
			alpha = inside ? 0.0 : P.water.a;
			n1 = inside ? P.optics.w : 1.0;
			n2 = inside ? 1.0 : P.optics.w;
			clear = true;
		} else
#endif
		{
			vec3 p0 = vert_pos(tri, 0);
			vec3 ng = normalize(cross(vert_pos(tri, 1) - p0, vert_pos(tri, 2) - p0));
			inside = dot(r.d, ng) > 0.0;
			nf = inside ? -ng : ng;
			n = vert_nrm(tri, 0) * (1.0 - uv.x - uv.y) + vert_nrm(tri, 1) * uv.x +
			    vert_nrm(tri, 2) * uv.y;
			n = inside ? -n : n;
			n = dot(n, r.d) < 0.0 ? normalize(n) : nf; /* a normal facing away shades nothing */
			albedo = P.ice.rgb;
#if THAW_METABALLS && THAW_WATER
			/* thesis 4.3: where the ice touches water (its surface inside
			 * the water's isosurface) the other medium is water */
			float n_out = water_field_at(p) > MB_T ? P.optics.w : 1.0;
#else
			const float n_out = 1.0;
#endif
#if THAW_REFRACTION
			alpha = inside ? 0.0 : P.ice.a; /* alpha was paid on the way in */
			n1 = inside ? P.optics.x : n_out;
			n2 = inside ? n_out : P.optics.x;
			clear = true;
#else
			alpha = 1.0;
			n1 = n_out;
			n2 = P.optics.x;
			clear = false;
#endif
		}
		float cos_i = -dot(r.d, n);
		/* Eq. 4.9: C sin(theta) = C_t sin(phi), as k = cos^2(phi) */
		float eta = n1 / n2;
		float k = 1.0 - eta * eta * (1.0 - cos_i * cos_i);
		float F = k < 0.0 ? 1.0 : fresnel(n1, n2, n1 > n2 ? sqrt(k) : cos_i);
		/* Eq. 4.7: I = alpha I_c + (1 - alpha) I_t + I_s, with Fresnel's
		 * 1 - F on the first two so the shares add up to one */
		if (alpha > 0.0)
			color += r.w * (1.0 - F) * alpha * direct(p, n, nf, r.d, albedo);
		if (r.depth >= THAW_MAX_DEPTH)
			continue;
		float wr = r.w * F;
		if (wr >= P.optics.y && sp < STACK_SIZE) {
			/* Eq. 4.8: R_s = D - 2 (D.n) n, pushed */
			vec3 rd = r.d - 2.0 * dot(r.d, n) * n;
			stack[sp++] = Ray(p + nf * P.optics.z, rd, wr, r.depth + 1, r.in_ice);
		}
#if THAW_REFRACTION || THAW_WATER
		float wt = r.w * (1.0 - F) * (1.0 - alpha);
		if (clear && k >= 0.0 && wt >= P.optics.y) {
			vec3 td = eta * r.d + (eta * cos_i - sqrt(k)) * n;
			/* metaballs: into the ice when it enters it, out when it leaves */
			bool in_ice = THAW_METABALLS != 0 && sph < 0 ? !inside : false;
			r = Ray(p - nf * P.optics.z, normalize(td), wt, r.depth + 1, in_ice);
			alive = true;
		}
#endif
	}
	return color;
}

/* Linear -> sRGB transfer, then 8 bits, rounded to nearest. */
uint encode(float c)
{
	c = clamp(c, 0.0, 1.0);
	c = c <= 0.0031308 ? 12.92 * c : 1.055 * pow(c, 1.0 / 2.4) - 0.055;
	return uint(c * 255.0 + 0.5);
}

/* Samples per pixel: trace_sample_offset in cl/shared/trace_ray.h;
 * sample_hash is thaw_hash32 of cl/shared/kfn.h. */
uint sample_hash(uint x)
{
	x ^= x >> 16;
	x *= 0x9e3779b1u;
	x ^= x >> 13;
	x *= 0x85ebca77u;
	x ^= x >> 16;
	return x;
}

vec2 sample_offset(ivec2 px, int k)
{
	if (P.samples.x <= 1)
		return vec2(0.5);
	uint pix = uint(px.y) * uint(P.counts.x) + uint(px.x);
	uint r1 = sample_hash(pix ^ sample_hash(uint(P.samples.y)));
	uint r2 = sample_hash(r1);
	return vec2(float((r1 + uint(k) * 3242174889u) >> 8),
		    float((r2 + uint(k) * 2447445414u) >> 8)) * (1.0 / 16777216.0);
}

/* Thesis 4.3, Eq. 4.7-4.9: one pixel = pinhole primary rays (the centre, or
 * render.samples jittered), trace(), their mean, encode. */
void main()
{
	ivec2 px = ivec2(gl_GlobalInvocationID.xy);
	if (px.x >= P.counts.x || px.y >= P.counts.y)
		return;
	int n = max(P.samples.x, 1);
	vec3 sum = vec3(0.0);
	for (int k = 0; k < n; k++) {
		vec2 o = sample_offset(px, k);
		float sx = 2.0 * (float(px.x) + o.x) / float(P.counts.x) - 1.0;
		float sy = 1.0 - 2.0 * (float(px.y) + o.y) / float(P.counts.y);
		vec3 d = normalize(P.cam_w.xyz + sx * P.cam_u.xyz + sy * P.cam_v.xyz);
		sum += trace(P.cam_pos.xyz, d);
	}
	vec3 c = n > 1 ? sum * (1.0 / float(n)) : sum;
	pixels[px.y * P.counts.x + px.x] = encode(c.r) | encode(c.g) << 8 | encode(c.b) << 16;
}
