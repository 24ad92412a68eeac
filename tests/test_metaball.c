/*
 * tests/test_metaball.c — metaballs along a ray (cl/shared/metaball.h):
 * the Bernstein form and its sub-intervals against the direct field, the
 * thesis's Eq. 4.4 against the kernel it belongs to, Bézier clipping
 * against a double-precision bisection root, the volume relation, merging
 * at the SPH spacing, normals against finite differences, and the special
 * cases (inside, tangent, coincident, over the cap, missing).
 *
 * With --bench it prints the knob table of docs/metaball.md instead: hit
 * error against bisection and ns per ray for several eps and iteration
 * caps (a benchmark, registered with meson's benchmark()).
 */
#include "shared/metaball.h"

#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "testutil.h"

#define DX  0.01 /* m: SPH spacing of the test water, V = DX^3 */
#define NCL 300	 /* balls in the test cluster */
#define PI  3.14159265358979

/* A ball's field is at most q = 1; the coefficients are built from a, k, tc
 * (a few float roundings each, ~1e-7 relative) and cubed, and the direct
 * field is taken at t0 + s (t1 - t0) with t0, t1 rounded to float, which
 * moves it by |dF/dt| ulp(t) ~ 3/R * 6e-8 * 5R for origins five supports
 * away: ~1e-6 (measured worst 3e-6 over these rays). */
#define TOL_FIELD 1e-5
/* de Casteljau is convex combinations: 6 levels add at most 6 ulps of the
 * largest coefficient on top of TOL_FIELD. */
#define TOL_SUB 1.1e-5
/* The bar: clipping against a double bisection, relative to t. */
#define TOL_HIT_REL 1e-5
/* Unit normals: float gradient sums (~1e-6) against double central
 * differences with step 1e-5 R (truncation ~1e-10, cancellation ~1e-11/1e-5). */
#define TOL_NORMAL 1e-4
/* Volume by chords on a 256^2 grid of rays: the midpoint rule on a disk
 * errs ~1e-4 at this resolution (the rim cells; measured 3.5e-5); the
 * chords themselves carry ~1e-6 relative. */
#define TOL_VOLUME 2e-4

static uint64_t rng = 0x9e3779b97f4a7c15ull;
static double urand(void) /* [0, 1) */
{
	rng ^= rng << 13;
	rng ^= rng >> 7;
	rng ^= rng << 17;
	return (double)(rng >> 11) * 0x1p-53;
}

struct balls {
	uint32_t n;
	float c[3 * 4096], r[4096], q[4096];
};

static const struct thaw_metaball_params DEFAULTS = {0};

/* Double-precision field along o + t d. */
static double field_d(const struct balls *b, const double o[3], const double d[3], double t)
{
	double s = 0.0;
	for (uint32_t i = 0; i < b->n; i++) {
		double r2 = 0.0;
		for (int a = 0; a < 3; a++) {
			double w = o[a] + t * d[a] - b->c[3 * i + a];
			r2 += w * w;
		}
		double g = 1.0 - r2 / ((double)b->r[i] * b->r[i]);
		if (g > 0.0)
			s += b->q[i] * g * g * g;
	}
	return s;
}

/* The first sign change of F - T on [t0, t1] sampled every h, bisected to
 * double precision; *slope gets |dF/dt| there.  Returns 0 if none. */
static int bisect_root(const struct balls *b, const double o[3], const double d[3], double t0,
		       double t1, double h, double T, double *root, double *slope)
{
	double fa = field_d(b, o, d, t0) - T;
	for (double ta = t0; ta < t1; ta += h) {
		double tb = fmin(ta + h, t1), fb = field_d(b, o, d, tb) - T;
		if ((fa <= 0.0) != (fb <= 0.0)) {
			double lo = ta, hi = tb, flo = fa;
			for (int it = 0; it < 200 && hi - lo > 0.0; it++) {
				double m = 0.5 * (lo + hi), fm = field_d(b, o, d, m) - T;
				if ((fm <= 0.0) == (flo <= 0.0)) {
					lo = m;
					flo = fm;
				} else {
					hi = m;
				}
				if (m == lo && m == hi)
					break;
			}
			*root = 0.5 * (lo + hi);
			double e = 1e-6 * h;
			*slope = fabs(field_d(b, o, d, *root + e) - field_d(b, o, d, *root - e)) /
				 (2.0 * e);
			return 1;
		}
		fa = fb;
	}
	return 0;
}

static float ball_radius(void)
{
	return thaw_metaball_radius((float)(DX * DX * DX), THAW_METABALL_Q, THAW_METABALL_T);
}

/* NCL balls on a jittered lattice of spacing DX in a sphere at the origin:
 * water at its SPH spacing, with clumps from the jitter. */
static void make_cluster(struct balls *b, uint32_t count)
{
	double rad = cbrt(3.0 * count / (4.0 * PI)) * DX;
	b->n = 0;
	for (int z = -8; z <= 8 && b->n < count; z++)
		for (int y = -8; y <= 8 && b->n < count; y++)
			for (int x = -8; x <= 8 && b->n < count; x++) {
				double p[3] = {x * DX, y * DX, z * DX};
				if (p[0] * p[0] + p[1] * p[1] + p[2] * p[2] > rad * rad)
					continue;
				for (int a = 0; a < 3; a++)
					b->c[3 * b->n + a] =
						(float)(p[a] + 0.6 * DX * (urand() - 0.5));
				b->r[b->n] = ball_radius();
				b->q[b->n] = THAW_METABALL_Q;
				b->n++;
			}
}

/* A ray from 20 DX away at a random point of the cluster's sphere. */
static void random_ray(double o[3], double d[3], double rad)
{
	double u[3], v[3], len = 0.0, lv = 0.0;
	do {
		len = 0.0;
		for (int a = 0; a < 3; a++) {
			u[a] = 2.0 * urand() - 1.0;
			len += u[a] * u[a];
		}
	} while (len > 1.0 || len < 1e-3);
	do {
		lv = 0.0;
		for (int a = 0; a < 3; a++) {
			v[a] = (2.0 * urand() - 1.0) * rad;
			lv += v[a] * v[a];
		}
	} while (lv > rad * rad);
	double dl = 0.0;
	for (int a = 0; a < 3; a++) {
		o[a] = (float)(u[a] / sqrt(len) * 20.0 * DX);
		d[a] = v[a] - o[a];
		dl += d[a] * d[a];
	}
	for (int a = 0; a < 3; a++)
		d[a] = (float)(d[a] / sqrt(dl));
}

static thaw_f3 f3(const double v[3])
{
	return thaw_f3_make((float)v[0], (float)v[1], (float)v[2]);
}

static int hit_brute(const struct balls *b, const double o[3], const double d[3], double tmin,
		     struct thaw_metaball_params p, struct thaw_metaball_hit *h)
{
	return thaw_metaball_hit_brute(b->c, b->r, b->q, b->n, f3(o), f3(d), (float)tmin, 100.0f, p,
				       h);
}

/* A random ball and a ray that crosses its support, as a one-ball list. */
static void random_span(struct thaw_metaball_list *l, double o[3], double d[3], double c[3],
			double *radius, double *q)
{
	*radius = 0.001 + 0.05 * urand();
	*q = 0.5 + urand();
	for (;;) {
		for (int a = 0; a < 3; a++) {
			c[a] = (float)(0.2 * urand() - 0.1);
			o[a] = (float)(c[a] + (10.0 * urand() - 5.0) * *radius);
			d[a] = (float)(2.0 * urand() - 1.0); /* not unit: any length works */
		}
		thaw_metaball_list_init(l, -1e3f, 1e3f);
		if (thaw_metaball_list_add(l, f3(c), (float)*radius, (float)*q, f3(o), f3(d)))
			return;
	}
}

static double direct(const double o[3], const double d[3], const double c[3], double radius,
		     double q, double t)
{
	double r2 = 0.0;
	for (int a = 0; a < 3; a++) {
		double w = o[a] + t * d[a] - c[a];
		r2 += w * w;
	}
	double g = 1.0 - r2 / (radius * radius);
	return g > 0.0 ? q * g * g * g : 0.0;
}

/* Eqs. 4.3-4.4: the seven control points equal the field at every s, and on
 * the whole support they are 0 0 0 16a^3/5 0 0 0 (times q). */
static void test_bernstein(void)
{
	double worst = 0.0;
	for (int n = 0; n < 2000; n++) {
		struct thaw_metaball_list l;
		double o[3], d[3], c[3], radius, q;
		random_span(&l, o, d, c, &radius, &q);
		const struct thaw_metaball_span *b = &l.ball[0];
		float e[THAW_METABALL_NCP];
		thaw_metaball_span_curve(b, b->t0, b->t1, e);
		for (int k = 0; k < THAW_METABALL_NCP; k++) {
			double want = k == 3 ? 16.0 / 5.0 * q * pow(b->a, 3.0) : 0.0;
			worst = fmax(worst, fabs(e[k] - want) / q);
		}
		for (int i = 0; i <= 64; i++) {
			float s = (float)i / 64.0f;
			double t = (double)b->t0 + (double)s * ((double)b->t1 - b->t0);
			double err = fabs(thaw_metaball_bezier_eval(e, s) -
					  direct(o, d, c, radius, q, t)) /
				     q;
			worst = fmax(worst, err);
		}
	}
	printf("Bernstein form against the direct field: worst %.2g (tol %.1g)\n", worst,
	       TOL_FIELD);
	CHECK(worst <= TOL_FIELD);
}

/* thaw_metaball_cube against the cube of the quadratic, for any b. */
static void test_cube(void)
{
	double worst = 0.0;
	for (int n = 0; n < 1000; n++) {
		float b[3] = {(float)urand(), (float)(2.0 * urand() - 0.5), (float)urand()};
		float e[THAW_METABALL_NCP];
		thaw_metaball_cube(b[0], b[1], b[2], e);
		for (int i = 0; i <= 20; i++) {
			double s = i / 20.0;
			double p = (1 - s) * (1 - s) * b[0] + 2 * s * (1 - s) * b[1] + s * s * b[2];
			worst = fmax(worst,
				     fabs(thaw_metaball_bezier_eval(e, (float)s) - p * p * p));
		}
	}
	printf("cube of a quadratic: worst %.2g\n", worst);
	CHECK(worst <= TOL_FIELD);
}

/* De Casteljau's piece of the whole-support curve equals the blossomed
 * curve of the piece and the direct field on it. */
static void test_subinterval(void)
{
	double worst = 0.0;
	for (int n = 0; n < 2000; n++) {
		struct thaw_metaball_list l;
		double o[3], d[3], c[3], radius, q;
		random_span(&l, o, d, c, &radius, &q);
		const struct thaw_metaball_span *b = &l.ball[0];
		float s0 = (float)urand(), s1 = (float)urand();
		if (s0 > s1) {
			float x = s0;
			s0 = s1;
			s1 = x;
		}
		float e[THAW_METABALL_NCP], f[THAW_METABALL_NCP];
		thaw_metaball_span_curve(b, b->t0, b->t1, e);
		thaw_metaball_bezier_sub(e, s0, s1);
		double u0 = b->t0 + (double)s0 * ((double)b->t1 - b->t0);
		double u1 = b->t0 + (double)s1 * ((double)b->t1 - b->t0);
		thaw_metaball_span_curve(b, (float)u0, (float)u1, f);
		for (int k = 0; k < THAW_METABALL_NCP; k++)
			worst = fmax(worst, fabs(e[k] - f[k]) / q);
		for (int i = 0; i <= 32; i++) {
			double s = i / 32.0, t = u0 + s * (u1 - u0);
			worst = fmax(worst, fabs(thaw_metaball_bezier_eval(e, (float)s) -
						 direct(o, d, c, radius, q, t)) /
						    q);
		}
	}
	printf("de Casteljau sub-interval against blossom and field: worst %.2g (tol %.1g)\n",
	       worst, TOL_SUB);
	CHECK(worst <= TOL_SUB);
}

/* The printed Eq. 4.4 is Wyvill's soft-object kernel with d3 missing a
 * factor 8: the corrected control points reproduce that kernel along any
 * chord, the printed ones do not (docs/metaball.md). */
static void test_thesis_eq44(void)
{
	double worst_fixed = 0.0, worst_printed = 0.0;
	for (int n = 0; n < 200; n++) {
		double a = urand(); /* peak of 1 - r^2/R^2 on the chord: D/R^2, unit d */
		double fixed[7] = {
			0, 0, 16 * a * a / 27, 8 * a * a * (8 * a + 5) / 45, 16 * a * a / 27, 0, 0};
		double printed[7] = {
			0, 0, 16 * a * a / 27, (8 * a + 5) * a * a / 45, 16 * a * a / 27, 0, 0};
		float ef[7], ep[7];
		for (int k = 0; k < 7; k++) {
			ef[k] = (float)fixed[k];
			ep[k] = (float)printed[k];
		}
		for (int i = 0; i <= 32; i++) {
			double s = i / 32.0, u = 1.0 - 4.0 * a * s * (1.0 - s); /* r^2/R^2 */
			double w =
				1.0 - 4.0 / 9.0 * u * u * u + 17.0 / 9.0 * u * u - 22.0 / 9.0 * u;
			worst_fixed = fmax(worst_fixed,
					   fabs(thaw_metaball_bezier_eval(ef, (float)s) - w));
			worst_printed = fmax(worst_printed,
					     fabs(thaw_metaball_bezier_eval(ep, (float)s) - w));
		}
	}
	printf("Eq. 4.4 against the soft-object kernel: corrected %.2g, as printed %.2g\n",
	       worst_fixed, worst_printed);
	CHECK(worst_fixed <= TOL_FIELD);
	CHECK(worst_printed > 0.5); /* 0.63 at a = 1: the printed curve peaks at 0.37 */
}

/* Refraction rays: from inside the water (a ball's centre) out in a random
 * direction, often through more balls than the list holds: the first
 * crossing is the exit, flagged, at the bisection root. */
static void test_inside(const struct balls *b)
{
	double R = ball_radius(), worst = 0.0;
	int exits = 0, long_rays = 0;
	for (int n = 0; n < 200; n++) {
		uint32_t i = (uint32_t)(urand() * b->n);
		double o[3] = {b->c[3 * i], b->c[3 * i + 1], b->c[3 * i + 2]}, d[3], len = 0.0;
		for (int a = 0; a < 3; a++) {
			d[a] = 2.0 * urand() - 1.0;
			len += d[a] * d[a];
		}
		for (int a = 0; a < 3; a++)
			d[a] = (float)(d[a] / sqrt(len));
		double root, slope;
		struct thaw_metaball_hit h;
		int want = bisect_root(b, o, d, 0.0, 40.0 * DX, R / 200.0, THAW_METABALL_T, &root,
				       &slope);
		CHECK(want && field_d(b, o, d, 0.0) > THAW_METABALL_T);
		if (!want || slope * R < 1e-2)
			continue;
		CHECK(hit_brute(b, o, d, 0.0, DEFAULTS, &h));
		CHECK(h.flags & THAW_METABALL_EXIT);
		/* the outward normal of an exit faces along the ray */
		CHECK(h.normal.x * d[0] + h.normal.y * d[1] + h.normal.z * d[2] > 0.0f);
		worst = fmax(worst, fabs(h.t - root) / root);
		exits++;
		long_rays += root > 4.0 * DX;
	}
	printf("from inside: %d exits (%d longer than 4 DX), worst |t - t_bisect|/t %.2g\n", exits,
	       long_rays, worst);
	CHECK(exits > 150);
	CHECK(worst <= TOL_HIT_REL);
}

/* Clipping against a bisection root of the same field, on rays into a
 * cluster; the normals against central differences of the double field. */
static void test_cluster(void)
{
	static struct balls b;
	make_cluster(&b, NCL);
	double rad = cbrt(3.0 * NCL / (4.0 * PI)) * DX, R = ball_radius();
	int hits = 0, grazing = 0, misses = 0, bad_t = 0, bad_miss = 0;
	double worst = 0.0, worst_n = 0.0;
	for (int n = 0; n < 400; n++) {
		double o[3], d[3], root, slope;
		random_ray(o, d, 1.5 * rad);
		struct thaw_metaball_hit h;
		int got = hit_brute(&b, o, d, 0.0, DEFAULTS, &h);
		misses += !got;
		int want = bisect_root(&b, o, d, 0.0, 40.0 * DX, R / 200.0, THAW_METABALL_T, &root,
				       &slope);
		if (want && slope * R < 1e-2) {
			grazing++; /* a near-double root: either answer is right */
			continue;
		}
		if (got != want) {
			bad_miss++;
			fprintf(stderr, "ray %d: clip %s, bisection %s (t %.9g)\n", n,
				got ? "hit" : "missed", want ? "hit" : "missed", got ? h.t : root);
			continue;
		}
		if (!got)
			continue;
		hits++;
		double rel = fabs(h.t - root) / root;
		worst = fmax(worst, rel);
		bad_t += rel > TOL_HIT_REL;
		CHECK(!(h.flags & (THAW_METABALL_CAPPED | THAW_METABALL_EXIT)));
		/* the normal: -grad F by central differences */
		double x[3], g[3], gl = 0.0, e = 1e-5 * R;
		for (int a = 0; a < 3; a++)
			x[a] = o[a] + root * d[a];
		for (int a = 0; a < 3; a++) {
			double dir[3] = {0, 0, 0};
			dir[a] = 1.0;
			double fp = field_d(&b, x, dir, e), fm = field_d(&b, x, dir, -e);
			g[a] = -(fp - fm) / (2.0 * e);
			gl += g[a] * g[a];
		}
		double nn[3] = {h.normal.x, h.normal.y, h.normal.z}, dn = 0.0;
		for (int a = 0; a < 3; a++)
			dn = fmax(dn, fabs(nn[a] - g[a] / sqrt(gl)));
		worst_n = fmax(worst_n, dn);
	}
	printf("cluster: %d hits, %d misses, worst |t - t_bisect|/t %.2g (tol %.1g), %d grazing, "
	       "worst normal %.2g (tol %.1g)\n",
	       hits, misses, worst, TOL_HIT_REL, grazing, worst_n, TOL_NORMAL);
	CHECK(hits > 200 && misses > 20);
	CHECK(bad_t == 0);
	CHECK(bad_miss == 0);
	CHECK(worst_n <= TOL_NORMAL);
	test_inside(&b);
}

static void one_ball(struct balls *b, double x, double y, double z, float radius, float q)
{
	b->c[3 * b->n] = (float)x;
	b->c[3 * b->n + 1] = (float)y;
	b->c[3 * b->n + 2] = (float)z;
	b->r[b->n] = radius;
	b->q[b->n] = q;
	b->n++;
}

/* An isolated ball: the surface is at r_eq for the default and for other
 * (q, T), and the volume the rays see is V. */
static void test_isolated(void)
{
	static struct balls b;
	const double V = DX * DX * DX, r_eq = cbrt(3.0 * V / (4.0 * PI));
	const float qs[3] = {1.0f, 2.0f, 1.0f}, Ts[3] = {THAW_METABALL_T, 0.5f, 0.05f};
	for (int c = 0; c < 3; c++) {
		b.n = 0;
		float R = thaw_metaball_radius((float)V, qs[c], Ts[c]);
		one_ball(&b, 0.01, -0.02, 0.03, R, qs[c]);
		struct thaw_metaball_params p = {.threshold = Ts[c]};
		for (int i = 0; i < 50; i++) {
			double off = 0.98 * r_eq * i / 50.0, o[3] = {0.01 + off, -0.02, -0.2},
			       d[3] = {0, 0, 1};
			struct thaw_metaball_hit h;
			CHECK(hit_brute(&b, o, d, 0.0, p, &h));
			double want = 0.23 - sqrt(r_eq * r_eq - off * off);
			CHECK_NEAR(h.t, want, TOL_HIT_REL * want);
		}
	}
	/* volume: chords on a grid of parallel rays, entry then exit */
	b.n = 0;
	one_ball(&b, 0.0, 0.0, 0.0, ball_radius(), THAW_METABALL_Q);
	const int N = 256;
	double cell = 2.0 * r_eq * 1.02 / N, vol = 0.0;
	for (int i = 0; i < N; i++)
		for (int j = 0; j < N; j++) {
			double o[3] = {(i + 0.5) * cell - 1.02 * r_eq,
				       (j + 0.5) * cell - 1.02 * r_eq, -0.05},
			       d[3] = {0, 0, 1};
			struct thaw_metaball_hit in, out;
			if (!hit_brute(&b, o, d, 0.0, DEFAULTS, &in))
				continue;
			CHECK(!(in.flags & THAW_METABALL_EXIT));
			CHECK(hit_brute(&b, o, d, in.t + 1e-6, DEFAULTS, &out));
			CHECK(out.flags & THAW_METABALL_EXIT);
			vol += (out.t - in.t) * cell * cell;
		}
	printf("isolated ball: rendered volume / V - 1 = %.2g (tol %.1g)\n", vol / V - 1.0,
	       TOL_VOLUME);
	CHECK_NEAR(vol / V, 1.0, TOL_VOLUME);
}

/* Two balls at the SPH spacing merge: a ray in the midplane hits at the
 * analytic waist, and the hit depth is continuous across the neck. */
static void test_merge(void)
{
	static struct balls b;
	b.n = 0;
	float R = ball_radius();
	double r_eq = cbrt(3.0 * DX * DX * DX / (4.0 * PI)), z0 = -0.1;
	one_ball(&b, -0.5 * DX, 0.0, 0.0, R, 1.0f);
	one_ball(&b, 0.5 * DX, 0.0, 0.0, R, 1.0f);
	/* the waist: 2 (1 - (DX^2/4 + y^2)/R^2)^3 = T */
	double waist = sqrt((double)R * R * (1.0 - cbrt(THAW_METABALL_T / 2.0)) - 0.25 * DX * DX);
	double o[3] = {0.0, 0.0, z0}, d[3] = {0, 0, 1};
	struct thaw_metaball_hit h;
	CHECK(hit_brute(&b, o, d, 0.0, DEFAULTS, &h));
	CHECK_NEAR(h.t, -z0 - waist, TOL_HIT_REL * -z0);
	printf("two balls at the SPH spacing: waist %.3f r_eq\n", waist / r_eq);
	CHECK(waist > 0.8 * r_eq);
	/* sweep across the neck and the caps: the hit depth is a continuous
	 * function with bounded slope (no gap, no jump) */
	const int steps = 400;
	double xmax = 0.5 * DX + 0.6 * r_eq, step = 2.0 * xmax / steps, prev = 0.0, worst = 0.0;
	int missed = 0;
	for (int i = 0; i <= steps; i++) {
		double oo[3] = {-xmax + i * step, 0.0, z0};
		if (!hit_brute(&b, oo, d, 0.0, DEFAULTS, &h)) {
			missed++;
			continue;
		}
		if (i)
			worst = fmax(worst, fabs(h.t - prev) / step);
		prev = h.t;
	}
	printf("neck sweep: %d missed, steepest |dt/dx| %.2f\n", missed, worst);
	CHECK(missed == 0);
	CHECK(worst < 2.0); /* at x = 0.5 DX + 0.6 r_eq the slope is 0.75 on a sphere */
}

static void test_special(void)
{
	static struct balls b;
	float R = ball_radius();
	double r_eq = cbrt(3.0 * DX * DX * DX / (4.0 * PI));
	struct thaw_metaball_hit h;
	/* inside: from the centre the first crossing is the exit, normal along d */
	b.n = 0;
	one_ball(&b, 0.0, 0.0, 0.0, R, 1.0f);
	double o[3] = {0, 0, 0}, d[3] = {0.6, 0.0, 0.8};
	CHECK(hit_brute(&b, o, d, 0.0, DEFAULTS, &h));
	CHECK(h.flags & THAW_METABALL_EXIT);
	CHECK_NEAR(h.t, r_eq, TOL_HIT_REL * r_eq);
	CHECK_NEAR(h.normal.x, 0.6, TOL_NORMAL);
	CHECK_NEAR(h.normal.z, 0.8, TOL_NORMAL);
	/* a miss, no balls at all, an empty range */
	double far[3] = {0.0, 2.0 * R, -0.1}, z[3] = {0, 0, 1};
	CHECK(!hit_brute(&b, far, z, 0.0, DEFAULTS, &h));
	CHECK(h.flags == 0);
	CHECK(!thaw_metaball_hit_brute(b.c, b.r, b.q, 0, f3(o), f3(d), 0.0f, 1.0f, DEFAULTS, &h));
	CHECK(!thaw_metaball_hit_brute(b.c, b.r, b.q, 1, f3(far), f3(z), 0.05f, 0.05f, DEFAULTS,
				       &h));
	/* tangent: just inside the silhouette hits at the right t, just outside
	 * misses, exactly on it either, bounded and finite */
	for (int k = -1; k <= 1; k++) {
		double off = r_eq * (1.0 + 1e-3 * k), oo[3] = {off, 0.0, -0.1};
		int got = hit_brute(&b, oo, z, 0.0, DEFAULTS, &h);
		if (k < 0) {
			CHECK(got);
			CHECK_NEAR(h.t, 0.1 - sqrt(r_eq * r_eq - off * off), 1e-3 * r_eq);
		}
		if (k > 0)
			CHECK(!got);
		if (k == 0 && got)
			CHECK(fabs(h.t - 0.1) < 0.1 * r_eq && isfinite(h.normal.x));
		CHECK(h.iters <= 8 * THAW_METABALL_ITERS);
	}
	/* coincident balls: equal boundaries make no empty interval; the field
	 * doubles, 2 (1 - r^2/R^2)^3 = T */
	b.n = 0;
	one_ball(&b, 0.0, 0.0, 0.0, R, 1.0f);
	one_ball(&b, 0.0, 0.0, 0.0, R, 1.0f);
	double oz[3] = {0.0, 0.0, -0.1};
	CHECK(hit_brute(&b, oz, z, 0.0, DEFAULTS, &h));
	double rs2 = R * sqrt(1.0 - cbrt(THAW_METABALL_T / 2.0));
	CHECK_NEAR(h.t, 0.1 - rs2, TOL_HIT_REL * 0.1);
	/* a ray starting on a support boundary, and one starting on the surface
	 * going out: no hit, no exit flag confusion beyond the start */
	double ob[3] = {0.0, 0.0, -R}, oout[3] = {0.0, 0.0, 1.01 * rs2};
	CHECK(hit_brute(&b, ob, z, 0.0, DEFAULTS, &h) && !(h.flags & THAW_METABALL_EXIT));
	CHECK(!hit_brute(&b, oout, z, 0.0, DEFAULTS, &h));
}

/* More candidates than the cap: 100 separate balls in a row, the first 80
 * too weak to reach T.  The list keeps the 32 nearest and says where to
 * resume; the brute-force entry resumes and finds ball 80. */
static void test_cap(void)
{
	static struct balls b;
	float R = ball_radius();
	double r_eq = cbrt(3.0 * DX * DX * DX / (4.0 * PI));
	b.n = 0;
	for (int i = 0; i < 100; i++)
		one_ball(&b, 3.0 * R * i, 0.0, 0.0, R, i < 80 ? 0.25f : 1.0f);
	thaw_f3 o = thaw_f3_make(-2.0f * R, 0.0f, 0.0f), d = thaw_f3_make(1.0f, 0.0f, 0.0f);
	struct thaw_metaball_list l;
	thaw_metaball_list_init(&l, 0.0f, 10.0f);
	/* in reverse, so the cap has to replace kept balls */
	for (int i = 99; i >= 0; i--)
		thaw_metaball_list_add(&l, thaw_f3_load(b.c, (thaw_u32)i), R, b.q[i], o, d);
	CHECK(l.n == THAW_METABALL_MAX_BALLS && l.dropped == 100 - THAW_METABALL_MAX_BALLS);
	struct thaw_metaball_hit h;
	CHECK(!thaw_metaball_list_hit(&l, d, DEFAULTS, &h));
	CHECK(h.flags & THAW_METABALL_RESUME);
	CHECK_NEAR(h.t, 2.0 * R + 3.0 * R * THAW_METABALL_MAX_BALLS - R, 1e-5);
	double oo[3] = {-2.0 * R, 0.0, 0.0}, dd[3] = {1.0, 0.0, 0.0};
	CHECK(hit_brute(&b, oo, dd, 0.0, DEFAULTS, &h));
	CHECK_NEAR(h.t, 2.0 * R + 3.0 * R * 80 - r_eq, TOL_HIT_REL * h.t);
	CHECK(!(h.flags & THAW_METABALL_OVERFLOW));
	/* more than the cap at one point: 40 coincident balls of q 0.008 make
	 * 0.32 > T at the centre, 32 of them only 0.256: a miss, flagged */
	b.n = 0;
	for (int i = 0; i < 40; i++)
		one_ball(&b, 0.0, 0.0, 0.0, R, 0.008f);
	CHECK(!hit_brute(&b, oo, dd, 0.0, DEFAULTS, &h));
	CHECK(h.flags & THAW_METABALL_OVERFLOW);
}

/* docs/metaball.md's knob table: for each (eps, max_iters), the worst and
 * median relative error against bisection, and the median of RUNS runs of
 * ns per ray spent in thaw_metaball_list_hit on lists gathered beforehand
 * (the clipping and interval logic alone; the brute-force gather over
 * every ball is timed once, at the defaults). */
static int cmp_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;
	return (x > y) - (x < y);
}

static double now_ns(void)
{
	struct timespec t;
	clock_gettime(CLOCK_MONOTONIC, &t);
	return t.tv_sec * 1e9 + t.tv_nsec;
}

static void bench(void)
{
	static struct balls b;
	enum { RAYS = 2000, RUNS = 7 };
	static double o[RAYS][3], d[RAYS][3], root[RAYS], err[RAYS];
	static struct thaw_metaball_list lists[RAYS];
	static int has[RAYS];
	make_cluster(&b, NCL);
	double rad = cbrt(3.0 * NCL / (4.0 * PI)) * DX, R = ball_radius();
	int nhit = 0;
	for (int i = 0; i < RAYS; i++) {
		double slope;
		random_ray(o[i], d[i], rad);
		if (i % 4 == 3) /* a refraction ray: from a ball's centre outwards */
			for (int a = 0; a < 3; a++)
				o[i][a] = b.c[3 * (i % b.n) + a];
		has[i] = bisect_root(&b, o[i], d[i], 0.0, 40.0 * DX, R / 200.0, THAW_METABALL_T,
				     &root[i], &slope) &&
			 slope * R >= 1e-2;
		nhit += has[i];
		thaw_metaball_list_init(&lists[i], 0.0f, 100.0f);
		for (uint32_t k = 0; k < b.n; k++)
			thaw_metaball_list_add(&lists[i], thaw_f3_load(b.c, k), b.r[k], b.q[k],
					       f3(o[i]), f3(d[i]));
	}
	double brute[RUNS];
	for (int run = 0; run < RUNS; run++) {
		double t0 = now_ns();
		for (int i = 0; i < RAYS; i++) {
			struct thaw_metaball_hit h;
			hit_brute(&b, o[i], d[i], 0.0, DEFAULTS, &h);
		}
		brute[run] = (now_ns() - t0) / RAYS;
	}
	qsort(brute, RUNS, sizeof(double), cmp_double);
	const float eps[] = {1e-3f, 1e-4f, 1e-5f, 1e-6f};
	const thaw_u32 caps[] = {4, 8, 16, 32};
	printf("%d balls, %d rays (1 in 4 from inside; %d simple roots); brute force at the "
	       "defaults %.0f ns/ray\n",
	       b.n, RAYS, nhit, brute[RUNS / 2]);
	printf("| eps | max_iters | worst rel. error | median rel. error | capped | clips/ray | "
	       "ns/ray |\n|---|---|---|---|---|---|---|\n");
	for (int ie = 0; ie < 4; ie++)
		for (int ic = 0; ic < 4; ic++) {
			struct thaw_metaball_params p = {.eps = eps[ie], .max_iters = caps[ic]};
			double times[RUNS], clips = 0.0, worst = 0.0;
			int capped = 0, m = 0;
			for (int i = 0; i < RAYS; i++) {
				struct thaw_metaball_hit h;
				int got = hit_brute(&b, o[i], d[i], 0.0, p, &h);
				clips += h.iters;
				capped += got && (h.flags & THAW_METABALL_CAPPED);
				if (has[i]) {
					err[m] = got ? fabs(h.t - root[i]) / root[i] : 1.0;
					worst = fmax(worst, err[m]);
					m++;
				}
			}
			for (int run = 0; run < RUNS; run++) {
				double t0 = now_ns();
				for (int i = 0; i < RAYS; i++) {
					struct thaw_metaball_hit h;
					thaw_metaball_list_hit(&lists[i], f3(d[i]), p, &h);
				}
				times[run] = (now_ns() - t0) / RAYS;
			}
			qsort(times, RUNS, sizeof(double), cmp_double);
			qsort(err, (size_t)m, sizeof(double), cmp_double);
			printf("| %.0e | %u | %.2g | %.2g | %d | %.2f | %.0f |\n", eps[ie],
			       caps[ic], worst, err[m / 2], capped, clips / RAYS, times[RUNS / 2]);
		}
}

int main(int argc, char **argv)
{
	if (argc > 1 && strcmp(argv[1], "--bench") == 0) {
		bench();
		return 0;
	}
	test_cube();
	test_bernstein();
	test_subinterval();
	test_thesis_eq44();
	test_isolated();
	test_merge();
	test_special();
	test_cap();
	test_cluster();
	return thaw_test_done();
}
