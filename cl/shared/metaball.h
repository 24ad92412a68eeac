/*
 * cl/shared/metaball.h — water particles as metaballs along a ray (thesis
 * 4.2): the field, its Bernstein form over a ray interval, Bézier clipping
 * and the interval logic, written once for C and OpenCL C (docs/metaball.md
 * has the derivations and the measured defaults).
 *
 *   struct thaw_metaball_list l;                    // per ray, no allocation
 *   thaw_metaball_list_init(&l, tmin, tmax);
 *   for each candidate ball (from a BVH, or all of them):
 *           thaw_metaball_list_add(&l, centre, R, q, o, d);
 *   struct thaw_metaball_hit h;
 *   if (thaw_metaball_list_hit(&l, d, (struct thaw_metaball_params){0}, &h))
 *           ... h.t, h.normal, h.flags ...
 *   else if (h.flags & THAW_METABALL_RESUME)
 *           ... gather again with tmin = h.t (candidates were dropped) ...
 *
 * or, with every ball in arrays and no BVH, thaw_metaball_hit_brute(), which
 * does that loop itself and is the reference the BVH paths are checked
 * against.
 *
 * Field (Eq. 4.2): F(x) = sum_i q_i f(|x - P_i|^2 / R_i^2) - T with the
 * Wyvill/Murakami kernel f(u) = (1 - u)^3 for u < 1, else 0.  Along the ray
 * x = o + t d, g_i(t) = 1 - |x - P_i|^2 / R_i^2 = a_i - k_i (t - tc_i)^2 with
 * tc_i the closest approach, a_i = 1 - |o + tc_i d - P_i|^2 / R_i^2 (the
 * thesis's D/R^2 for a unit d, and the peak of g_i) and k_i = |d|^2 / R_i^2,
 * so a ball's field is exactly a degree-6 polynomial in t on its entry-exit
 * interval [t0, t1] = tc -/+ sqrt(a/k).
 *
 * Control points (Eqs. 4.3-4.4): on any [u0, u1] inside [t0, t1], g has
 * the three Bernstein coefficients b0 = g(u0), b1 = a - k (u0 - tc)(u1 - tc)
 * (its blossom), b2 = g(u1); q g^3 then has the seven of
 * thaw_metaball_cube().  On the whole [t0, t1] they are 0 0 0 16a^3/5 0 0 0
 * times q.  The printed Eq. 4.4 (d2 = d4 = 16a^2/27, d3 = (8a + 5) a^2/45)
 * is not this kernel: it is Wyvill's soft-object kernel
 * 1 - 4/9 u^3 + 17/9 u^2 - 22/9 u (u = r^2/R^2), which is 5/9 g^2 + 4/9 g^3,
 * and for it d2 and d4 check out but d3 lacks a factor 8: it is
 * 8 a^2 (8a + 5) / 45 (the printed value gives 0.37, not 1, at a ball's
 * centre).  tests/test_metaball.c checks both statements.
 *
 * Parameters (thaw_metaball_radius): q = 1, T = 8/27 and R = sqrt(3) r_eq,
 * r_eq = (3V / 4 pi)^(1/3): an isolated ball's surface is then exactly the
 * sphere of volume V; at the SPH spacing dx = V^(1/3) two balls merge with
 * a waist 0.87 r_eq wide.
 *
 * Caps: THAW_METABALL_MAX_BALLS balls per list (the nearest entries are
 * kept; beyond the first dropped entry the list answers RESUME, never a
 * wrong hit, unless more than the cap overlap one point: OVERFLOW);
 * THAW_METABALL_STACK_DEPTH pending halves in the clipping (full: the far half
 * is dropped, flag STACK_FULL); max_iters clips per interval (reached: CAPPED).
 * Only + - * / sqrt: no allocation, no recursion.
 */
#ifndef THAW_CL_SHARED_METABALL_H
#define THAW_CL_SHARED_METABALL_H

#include "kfn.h"

#define THAW_METABALL_DEGREE 6
#define THAW_METABALL_NCP    (THAW_METABALL_DEGREE + 1) /* control points per curve */
/* Balls per ray list: a point of bulk water lies in 4 pi/3 (R/dx)^3 = 5.2
 * supports at the default R, so 32 leaves room for clumped particles;
 * a longer ray through water resumes in further passes. */
#define THAW_METABALL_MAX_BALLS 32
/* Pending far halves of a split: one per halving, and a split happens only
 * when a clip removes less than half, so 16 is a width of 2^-16 (docs). */
#define THAW_METABALL_STACK_DEPTH 16

/* Defaults (docs/metaball.md, "The knobs"): thresholds of one ball's own
 * field, q = 1.  eps is the width of the final clip interval in the
 * interval's own parameter s in [0, 1]. */
#define THAW_METABALL_Q		1.0f
#define THAW_METABALL_T		(8.0f / 27.0f)
#define THAW_METABALL_R_PER_REQ 1.7320508f /* sqrt(3) = 1 / sqrt(1 - (T/q)^(1/3)) */
#define THAW_METABALL_EPS	1e-5f
#define THAW_METABALL_ITERS	16u

/* thaw_metaball_hit.flags */
#define THAW_METABALL_EXIT   1u /* F > T at tmin: the ray started inside, the hit is an exit */
#define THAW_METABALL_CAPPED 2u /* max_iters reached in the hit's interval: t is approximate */
#define THAW_METABALL_STACK_FULL                                                                   \
	4u /* the clipping stack was full: a root may have been skipped                            \
	    */
#define THAW_METABALL_OVERFLOW                                                                     \
	8u			 /* more than MAX_BALLS balls at one point: field too low there    \
				  */
#define THAW_METABALL_RESUME 16u /* no hit before t; balls entering at t were dropped: resume */

/* Zero means the default of each field. */
struct thaw_metaball_params {
	float threshold;    /* T (same units as q); 0 = THAW_METABALL_T */
	float eps;	    /* final interval width in s; 0 = THAW_METABALL_EPS */
	thaw_u32 max_iters; /* clips per interval; 0 = THAW_METABALL_ITERS */
};

/* One ball seen along one ray: g(t) = a - k (t - tc)^2 on [t0, t1]. */
struct thaw_metaball_span {
	float wc[3]; /* o + tc d - P (m): from the centre to the closest approach */
	float tc, a, k, q;
	float t0, t1;
};

struct thaw_metaball_list {
	thaw_u32 n;	  /* balls kept */
	thaw_u32 dropped; /* candidates not kept (the cap) */
	float tmin, tmax;
	float t_cut; /* the first entry among the dropped; tmax when none */
	struct thaw_metaball_span ball[THAW_METABALL_MAX_BALLS];
};

struct thaw_metaball_hit {
	float t;	/* the hit (Eq. 4.6: o + t d), or where to resume */
	thaw_f3 normal; /* -grad F normalised: points out of the water */
	thaw_u32 flags;
	thaw_u32 iters; /* clips spent on the ray (for measurements) */
};

/* Parameters (docs/metaball.md, "Volume") */

/** Support radius R (m) of a ball of water volume V (m^3) and weight q whose
 *  isolated surface encloses exactly V at threshold T < q:
 *  R = r_eq / sqrt(1 - (T/q)^(1/3)), r_eq = (3V / 4 pi)^(1/3). */
THAW_KFN float thaw_metaball_radius(float volume, float q, float threshold)
{
	float r_eq = cbrtf(volume * (3.0f / (4.0f * 3.14159265f)));
	return r_eq / sqrtf(1.0f - cbrtf(threshold / q));
}

/* The field (Eq. 4.2) */

/** q f(|x - P|^2 / R^2), f(u) = (1 - u)^3 for u < 1, else 0. */
THAW_KFN float thaw_metaball_kernel(float r2_over_R2, float q)
{
	float g = 1.0f - r2_over_R2;
	return g > 0.0f ? q * g * g * g : 0.0f;
}

/** sum_i q_i f(|x - P_i|^2 / R_i^2) over n balls (centre: 3 floats each);
 *  the surface is where it equals T. */
THAW_KFN float thaw_metaball_field(const THAW_GLOBAL float *centre, const THAW_GLOBAL float *radius,
				   const THAW_GLOBAL float *q, thaw_u32 n, thaw_f3 x)
{
	float s = 0.0f;
	for (thaw_u32 i = 0; i < n; i++) {
		thaw_f3 w = thaw_f3_sub(x, thaw_f3_load(centre, i));
		s += thaw_metaball_kernel(thaw_f3_dot(w, w) / (radius[i] * radius[i]), q[i]);
	}
	return s;
}

/* Bernstein curves of degree 6 on s in [0, 1] */

/** Seven Bernstein coefficients of p^3, p the quadratic with coefficients
 *  b0 b1 b2 (Eq. 4.4 for this kernel: the product rule twice). */
THAW_KFN void thaw_metaball_cube(float b0, float b1, float b2, float e[THAW_METABALL_NCP])
{
	/* p^2, degree 4 */
	float c0 = b0 * b0, c1 = b0 * b1, c2 = (b0 * b2 + 2.0f * b1 * b1) * (1.0f / 3.0f);
	float c3 = b1 * b2, c4 = b2 * b2;
	/* p^2 p: e_k = sum_i C(4,i) C(2,k-i) c_i b_(k-i) / C(6,k) */
	e[0] = c0 * b0;
	e[1] = (c0 * b1 + 2.0f * c1 * b0) * (1.0f / 3.0f);
	e[2] = (c0 * b2 + 8.0f * c1 * b1 + 6.0f * c2 * b0) * (1.0f / 15.0f);
	e[3] = (c1 * b2 + 3.0f * c2 * b1 + c3 * b0) * 0.2f;
	e[4] = (6.0f * c2 * b2 + 8.0f * c3 * b1 + c4 * b0) * (1.0f / 15.0f);
	e[5] = (2.0f * c3 * b2 + c4 * b1) * (1.0f / 3.0f);
	e[6] = c4 * b2;
}

/** The curve at s by de Casteljau (e is not changed). */
THAW_KFN float thaw_metaball_bezier_eval(const float e[THAW_METABALL_NCP], float s)
{
	float p[THAW_METABALL_NCP];
	for (int k = 0; k < THAW_METABALL_NCP; k++)
		p[k] = e[k];
	for (int r = 1; r < THAW_METABALL_NCP; r++)
		for (int k = 0; k < THAW_METABALL_NCP - r; k++)
			p[k] = p[k] + s * (p[k + 1] - p[k]);
	return p[0];
}

/** Replace e, a curve on [0, 1], by its piece on [s0, s1] reparameterised
 *  to [0, 1] (thesis 4.2.4: de Casteljau at s1 keeping the left part, then
 *  at s0/s1 keeping the right part). */
THAW_KFN void thaw_metaball_bezier_sub(float e[THAW_METABALL_NCP], float s0, float s1)
{
	if (!(s1 > 0.0f)) {
		for (int k = 1; k < THAW_METABALL_NCP; k++)
			e[k] = e[0];
		return;
	}
	/* left part [0, s1]: position k ends as the first point of row k */
	for (int r = 1; r < THAW_METABALL_NCP; r++)
		for (int k = THAW_METABALL_NCP - 1; k >= r; k--)
			e[k] = e[k - 1] + s1 * (e[k] - e[k - 1]);
	float u = s0 / s1;
	if (!(u > 0.0f))
		return;
	/* right part [u, 1]: position k ends as the last point of row 6 - k */
	for (int r = 1; r < THAW_METABALL_NCP; r++)
		for (int k = 0; k < THAW_METABALL_NCP - r; k++)
			e[k] = e[k] + u * (e[k + 1] - e[k]);
}

/**
 * Bézier clipping (thesis 4.2.3, Nishita & Nakamae): where the convex hull
 * of the control polygon (k/6, e_k) meets y = 0.  The hull's section by a
 * line is the span of the sections of the segments between every pair of
 * points on either side (a hull edge is such a segment, and every such
 * segment lies in the hull), so this is the hull clip without building the
 * hull (docs: equivalent to the Jarvis march of 4.2.5).  Returns 0 when
 * the hull misses the line: no root in [0, 1].
 */
THAW_KFN int thaw_metaball_bezier_clip(const float e[THAW_METABALL_NCP], float *smin, float *smax)
{
	float lo = 7.0f, hi = -1.0f;
	for (int i = 0; i < THAW_METABALL_NCP; i++) {
		if (e[i] == 0.0f) {
			lo = fminf(lo, (float)i);
			hi = fmaxf(hi, (float)i);
		}
		for (int j = i + 1; j < THAW_METABALL_NCP; j++) {
			if (!((e[i] < 0.0f && e[j] > 0.0f) || (e[i] > 0.0f && e[j] < 0.0f)))
				continue;
			float x = (float)i + (float)(j - i) * (e[i] / (e[i] - e[j]));
			lo = fminf(lo, x);
			hi = fmaxf(hi, x);
		}
	}
	if (lo > hi)
		return 0;
	/* One ulp-scale pad each side: the sub-curve's own rounding must not
	 * clip a root away. */
	*smin = fmaxf(lo * (1.0f / 6.0f) - 1e-6f, 0.0f);
	*smax = fminf(hi * (1.0f / 6.0f) + 1e-6f, 1.0f);
	return 1;
}

/**
 * The first root in [0, 1] of the curve e: clip, keep the nearer half when
 * a clip removes less than half, until the interval is narrower than eps
 * (then *s is its centre) or max_iters clips are spent (flag CAPPED, *s the
 * centre of the interval reached).  Returns 1 with *s, or 0 (no root).
 * *iters counts the clips; *flags gains CAPPED or STACK_FULL.
 */
THAW_KFN int thaw_metaball_bezier_root(const float e[THAW_METABALL_NCP], float eps,
				       thaw_u32 max_iters, float *s, thaw_u32 *iters,
				       thaw_u32 *flags)
{
	float c[THAW_METABALL_NCP];
	float stack[2 * THAW_METABALL_STACK_DEPTH];
	int sp = 0;
	float a = 0.0f, b = 1.0f;
	thaw_u32 it = 0;
	for (int k = 0; k < THAW_METABALL_NCP; k++)
		c[k] = e[k];
	for (;;) {
		float smin, smax;
		if (it >= max_iters) {
			*flags |= THAW_METABALL_CAPPED;
			*s = 0.5f * (a + b);
			*iters += it;
			return 1;
		}
		it++;
		if (!thaw_metaball_bezier_clip(c, &smin, &smax)) {
			if (sp == 0) {
				*iters += it;
				return 0;
			}
			sp--;
			a = stack[2 * sp];
			b = stack[2 * sp + 1];
			for (int k = 0; k < THAW_METABALL_NCP; k++)
				c[k] = e[k];
			thaw_metaball_bezier_sub(c, a, b);
			continue;
		}
		float na = a + (b - a) * smin, nb = a + (b - a) * smax;
		if (nb - na < eps) {
			*s = 0.5f * (na + nb);
			*iters += it;
			return 1;
		}
		thaw_metaball_bezier_sub(c, smin, smax);
		a = na;
		b = nb;
		if (smax - smin > 0.5f) {
			/* Slow progress (several roots, or a tangency): halve, the
			 * near half first so the first root is found first. */
			float mid = 0.5f * (a + b);
			if (sp < THAW_METABALL_STACK_DEPTH) {
				stack[2 * sp] = mid;
				stack[2 * sp + 1] = b;
				sp++;
			} else {
				*flags |= THAW_METABALL_STACK_FULL;
			}
			thaw_metaball_bezier_sub(c, 0.0f, 0.5f);
			b = mid;
		}
	}
}

/* One ray's list of balls */

THAW_KFN void thaw_metaball_list_init(struct thaw_metaball_list *l, float tmin, float tmax)
{
	l->n = 0;
	l->dropped = 0;
	l->tmin = tmin;
	l->tmax = tmax;
	l->t_cut = tmax;
}

/**
 * Add the ball (centre P m, support R m, weight q) as seen by the ray o + t d
 * (d non-zero, any length).  Returns 1 if its support meets [tmin, tmax]
 * (kept, or dropped and counted), 0 if not.  When the list is full, the
 * balls entering first are kept and t_cut becomes the first entry among the
 * others: the list is exact up to t_cut.
 */
THAW_KFN int thaw_metaball_list_add(struct thaw_metaball_list *l, thaw_f3 centre, float radius,
				    float q, thaw_f3 o, thaw_f3 d)
{
	float dd = thaw_f3_dot(d, d);
	if (!(dd > 0.0f) || !(radius > 0.0f))
		return 0;
	thaw_f3 w = thaw_f3_sub(o, centre);
	float tc = -thaw_f3_dot(w, d) / dd;
	/* the offset from the centre at the closest approach, formed once as a
	 * vector: |w|^2 - (w.d)^2/|d|^2 would cancel for a far origin */
	thaw_f3 wc = thaw_f3_add(w, thaw_f3_scale(d, tc));
	float inv_r2 = 1.0f / (radius * radius);
	float a = 1.0f - thaw_f3_dot(wc, wc) * inv_r2;
	if (!(a > 0.0f))
		return 0; /* misses, or only touches, the support */
	float k = dd * inv_r2;
	float reach = sqrtf(a / k);
	float t0 = tc - reach, t1 = tc + reach;
	if (t1 <= l->tmin || t0 >= l->tmax)
		return 0;
	float key = fmaxf(t0, l->tmin);
	thaw_u32 slot = l->n;
	if (l->n == THAW_METABALL_MAX_BALLS) {
		/* keep the nearest entries: replace the latest-entering kept ball
		 * if this one enters earlier */
		thaw_u32 far = 0;
		for (thaw_u32 i = 1; i < l->n; i++)
			if (l->ball[i].t0 > l->ball[far].t0)
				far = i;
		float far_key = fmaxf(l->ball[far].t0, l->tmin);
		l->dropped++;
		if (key >= far_key) {
			l->t_cut = fminf(l->t_cut, key);
			return 1;
		}
		l->t_cut = fminf(l->t_cut, far_key);
		slot = far;
	} else {
		l->n++;
	}
	struct thaw_metaball_span *b = &l->ball[slot];
	b->wc[0] = wc.x;
	b->wc[1] = wc.y;
	b->wc[2] = wc.z;
	b->tc = tc;
	b->a = a;
	b->k = k;
	b->q = q;
	b->t0 = t0;
	b->t1 = t1;
	return 1;
}

/** g(t) = 1 - r^2/R^2 of a listed ball (negative outside its support). */
THAW_KFN float thaw_metaball_span_g(const struct thaw_metaball_span *b, float t)
{
	float u = t - b->tc;
	return b->a - b->k * u * u;
}

/** The ball's q g^3 on [u0, u1] (inside its [t0, t1]) as seven Bernstein
 *  coefficients, by blossoming the quadratic g (Eq. 4.4 for this kernel). */
THAW_KFN void thaw_metaball_span_curve(const struct thaw_metaball_span *b, float u0, float u1,
				       float e[THAW_METABALL_NCP])
{
	float v0 = u0 - b->tc, v1 = u1 - b->tc;
	thaw_metaball_cube(b->a - b->k * v0 * v0, b->a - b->k * v0 * v1, b->a - b->k * v1 * v1, e);
	for (int j = 0; j < THAW_METABALL_NCP; j++)
		e[j] *= b->q;
}

/** The listed balls' field sum_i q_i f_i at o + t d. */
THAW_KFN float thaw_metaball_list_field(const struct thaw_metaball_list *l, float t)
{
	float s = 0.0f;
	for (thaw_u32 i = 0; i < l->n; i++) {
		float g = thaw_metaball_span_g(&l->ball[i], t);
		if (g > 0.0f)
			s += l->ball[i].q * g * g * g;
	}
	return s;
}

/** -grad F at o + t d, normalised: sum_i q_i g_i^2 (x - P_i) / R_i^2 (the
 *  common 6 and |d|^2 dropped); -d normalised where it vanishes. */
THAW_KFN thaw_f3 thaw_metaball_list_normal(const struct thaw_metaball_list *l, thaw_f3 d, float t)
{
	thaw_f3 n = thaw_f3_make(0.0f, 0.0f, 0.0f);
	for (thaw_u32 i = 0; i < l->n; i++) {
		const struct thaw_metaball_span *b = &l->ball[i];
		float g = thaw_metaball_span_g(b, t);
		if (!(g > 0.0f))
			continue;
		thaw_f3 r = thaw_f3_add(thaw_f3_make(b->wc[0], b->wc[1], b->wc[2]),
					thaw_f3_scale(d, t - b->tc));
		n = thaw_f3_add(n, thaw_f3_scale(r, b->q * b->k * g * g));
	}
	if (!(thaw_f3_dot(n, n) > 0.0f))
		n = thaw_f3_scale(d, -1.0f);
	return thaw_f3_normalize(n);
}

/**
 * The first crossing of F = T on [tmin, min(tmax, t_cut)] (thesis 4.2.6):
 * the entries and exits split the ray into intervals, visited in order (the
 * next boundary is the least one past the current, so equal boundaries of
 * coincident balls make no empty interval); in each, the curves of the
 * balls whose support covers it are summed (Eq. 4.5), T subtracted, and
 * the first root found by clipping.  Returns 1 and fills hit (t, normal,
 * flags: EXIT when F > T at tmin).  Returns 0 when there is none; then
 * flags has RESUME and t = t_cut if balls were dropped before tmax (gather
 * again from there; a BVH traversal may keep the ball test it has).
 */
THAW_KFN int thaw_metaball_list_hit(const struct thaw_metaball_list *l, thaw_f3 d,
				    struct thaw_metaball_params p, struct thaw_metaball_hit *hit)
{
	float T = p.threshold > 0.0f ? p.threshold : THAW_METABALL_T;
	float eps = p.eps > 0.0f ? p.eps : THAW_METABALL_EPS;
	thaw_u32 max_iters = p.max_iters ? p.max_iters : THAW_METABALL_ITERS;
	float end = l->tmax;
	hit->flags = 0;
	hit->iters = 0;
	hit->t = l->tmax;
	hit->normal = thaw_f3_scale(d, -1.0f);
	if (l->dropped) {
		if (l->t_cut > l->tmin)
			end = l->t_cut;
		else
			hit->flags |= THAW_METABALL_OVERFLOW;
	}
	if (thaw_metaball_list_field(l, l->tmin) > T)
		hit->flags |= THAW_METABALL_EXIT;
	float u0 = l->tmin;
	while (u0 < end) {
		/* the next boundary past u0, and the curve of the balls over [u0, u1] */
		float u1 = end;
		for (thaw_u32 i = 0; i < l->n; i++) {
			if (l->ball[i].t0 > u0)
				u1 = fminf(u1, l->ball[i].t0);
			if (l->ball[i].t1 > u0)
				u1 = fminf(u1, l->ball[i].t1);
		}
		float e[THAW_METABALL_NCP] = {0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
		for (thaw_u32 i = 0; i < l->n; i++) {
			const struct thaw_metaball_span *b = &l->ball[i];
			if (b->t0 > u0 || b->t1 < u1)
				continue;
			float f[THAW_METABALL_NCP];
			thaw_metaball_span_curve(b, u0, u1, f);
			for (int j = 0; j < THAW_METABALL_NCP; j++)
				e[j] += f[j]; /* Eq. 4.5 */
		}
		int below = 0, above = 0;
		for (int j = 0; j < THAW_METABALL_NCP; j++) {
			e[j] -= T;
			below += e[j] < 0.0f;
			above += e[j] > 0.0f;
		}
		float s;
		if (below < THAW_METABALL_NCP && above < THAW_METABALL_NCP &&
		    thaw_metaball_bezier_root(e, eps, max_iters, &s, &hit->iters, &hit->flags)) {
			hit->t = u0 + (u1 - u0) * s; /* Eq. 4.6: the hit is o + t d */
			hit->normal = thaw_metaball_list_normal(l, d, hit->t);
			return 1;
		}
		u0 = u1;
	}
	if (end < l->tmax) {
		hit->flags |= THAW_METABALL_RESUME;
		hit->t = end;
	}
	return 0;
}

/**
 * The nearest crossing along o + t d, t in [tmin, tmax], against all n balls
 * (centre 3 floats, radius, q per ball): no BVH (Experiment 4's column and
 * the reference for the BVH paths).  Resumes past the list's cap by itself,
 * so it is exact for any n unless more than THAW_METABALL_MAX_BALLS supports
 * overlap one point of the ray (OVERFLOW).  Returns 1 with hit, or 0.
 */
THAW_KFN int thaw_metaball_hit_brute(const THAW_GLOBAL float *centre,
				     const THAW_GLOBAL float *radius, const THAW_GLOBAL float *q,
				     thaw_u32 n, thaw_f3 o, thaw_f3 d, float tmin, float tmax,
				     struct thaw_metaball_params p, struct thaw_metaball_hit *hit)
{
	struct thaw_metaball_list l;
	float t = tmin;
	thaw_u32 exit_flag = 0, sticky = 0, iters = 0;
	/* each pass ends past a ball's entry that the pass before did not
	 * reach, so n + 1 passes always suffice */
	for (thaw_u32 pass = 0; pass <= n; pass++) {
		thaw_metaball_list_init(&l, t, tmax);
		for (thaw_u32 i = 0; i < n; i++)
			thaw_metaball_list_add(&l, thaw_f3_load(centre, i), radius[i], q[i], o, d);
		int found = thaw_metaball_list_hit(&l, d, p, hit);
		if (pass == 0)
			exit_flag = hit->flags & THAW_METABALL_EXIT;
		iters += hit->iters;
		hit->iters = iters;
		sticky |= hit->flags & (THAW_METABALL_STACK_FULL | THAW_METABALL_OVERFLOW);
		hit->flags = (hit->flags & ~THAW_METABALL_EXIT) | exit_flag | sticky;
		if (found)
			return 1;
		if (!(hit->flags & THAW_METABALL_RESUME))
			return 0;
		hit->flags &= ~THAW_METABALL_RESUME;
		t = hit->t;
	}
	return 0;
}

#endif
