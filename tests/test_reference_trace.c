/*
 * test_reference_trace.c — the C tracer's optics against closed forms
 * (suite unit; issue 10).  One ray at a time goes through the renderer's own
 * trace() (thaw_trace_ref_ray), and every ray it spawns is checked against
 * what geometric optics says, worked out here in double precision:
 *
 *   - a parallel slab of index n: Snell inside (sin t = sin i / n), the exit
 *     ray parallel to the incident one, displaced by d = T sin(i - t) / cos t;
 *     the mirror ray R = D - 2 (D.n) n;
 *   - Fresnel: the weights are F and 1 - F with Schlick's F computed by hand,
 *     F(0) = ((n - 1)/(n + 1))^2, F -> 1 at grazing incidence, and the exact
 *     Fresnel equations within Schlick's known error;
 *   - total internal reflection at asin(1/n): a ray in the ice just below it
 *     transmits, just above it all its weight reflects; and the same for a
 *     ray let in through the slab's end face on either side of the light
 *     guide's acceptance angle asin(sqrt(n^2 - 1)).
 *
 * The ice is clear (alpha 0: no local term, refracted weight w (1 - F)),
 * min_intensity 0 (no ray is dropped), no floor, so every weight is exact.
 */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"
#include "thaw/trace.h"
#include "trace_fixture.h"
#include "trace_params.h"

#define PI 3.14159265358979323846

/* The slab: 4 m x 4 m, SLAB_T thick, centred at the origin, faces y = +-T/2. */
#define SLAB_W 4.0
#define SLAB_T 0.1
#define IOR    1.31

/* Directions: unit vectors in float carry ~6e-8 relative rounding per
 * operation, and a refraction plus normalisation is a dozen of them; the
 * mutations this test exists for move a direction by more than 1e-2. */
#define DIR_TOL 1e-6
/* Weights: products of two or three float factors in [0, 1], each a few ulp
 * (6e-8) off; Schlick's 5 -> 4 moves F by 5e-3 at 45 degrees. */
#define WEIGHT_TOL 1e-6
/* Near the critical angle k = 1 - eta^2 sin^2 cancels to ~1e-3 in float
 * (1e-7 absolute), so the transmitted cosine sqrt(k) is off by up to
 * 1e-7 / (2 sqrt(k)) ~ 1.5e-6 and F by ~1e-5 there (measured 1.1e-6 and
 * 5e-6 at 0.05 degrees below it). */
#define CRIT_DIR_TOL	1e-5
#define CRIT_WEIGHT_TOL 1e-4
/* The lateral offset: ~1e-7 m of float rounding in the hit points against
 * offsets of 1-5 cm. */
#define OFFSET_REL_TOL 1e-4
/* Hit points on a face at |y| = 0.05 m from float o + t d. */
#define POS_TOL 1e-6
/* Schlick against the exact (unpolarised) Fresnel equations for n = 1.31,
 * air side: at most 0.0066 up to 60 degrees, 0.0653 worst (at 83.6), 0.023
 * at 89 and 0.0026 at 89.9 degrees; the bounds leave 10 % room. */
#define SCHLICK_TOL_LOW 0.0073
#define SCHLICK_TOL	0.072
/* Angles either side of the critical angle: far enough that k's sign
 * (|k| ~ 1.7 delta) survives float rounding, near enough that a TIR test of
 * k < -0.1 instead of k < 0 would see them as transmitted. */
#define CRIT_DELTA_DEG	0.05
#define GUIDE_DELTA_DEG 0.5
/* The probe's linear colour against the sum of its sky segments. */
#define COLOUR_TOL 1e-5

static struct thaw_trace_ray_log lg;

static double rad(double deg)
{
	return deg * PI / 180.0;
}

static double schlick(double n1, double n2, double cos_c)
{
	double r0 = (n1 - n2) / (n1 + n2);
	r0 *= r0;
	return r0 + (1.0 - r0) * pow(1.0 - cos_c, 5.0);
}

/* The exact Fresnel reflectance of unpolarised light from n1 into n2 at
 * incidence cosine ci (1 beyond the critical angle). */
static double fresnel_exact(double n1, double n2, double ci)
{
	double st = n1 / n2 * sqrt(1.0 - ci * ci);
	if (st >= 1.0)
		return 1.0;
	double ct = sqrt(1.0 - st * st);
	double rs = (n1 * ci - n2 * ct) / (n1 * ci + n2 * ct);
	double rp = (n1 * ct - n2 * ci) / (n1 * ct + n2 * ci);
	return 0.5 * (rs * rs + rp * rp);
}

/* Clear ice, no floor, nothing dropped; the image size is unused. */
static void optics_scene(struct thaw_scene *s)
{
	fx_scene(s, 1, 1);
	s->floor.enabled = 0;
	s->render.ice_transparency = 0.0f;
	s->render.min_intensity = 0.0f;
	s->render.max_depth = 6;
	s->render.ior_ice = (float)IOR;
}

static void slab(struct fx_mesh *m)
{
	fx_box(m, (float[3]){0, 0, 0}, (float[3]){SLAB_W, SLAB_T, SLAB_W}, 0.0f);
	fx_build_bvh(m);
}

/* Trace the ray from o along d into lg; returns the status. */
static int shoot(const struct thaw_scene *s, const struct fx_mesh *m, const double o[3],
		 const double d[3], float rgb[3])
{
	struct thaw_trace_frame f = fx_frame(m);
	struct thaw_error err = {0};
	float of[3] = {(float)o[0], (float)o[1], (float)o[2]};
	float df[3] = {(float)d[0], (float)d[1], (float)d[2]};
	enum thaw_status st = thaw_trace_ref_ray(s, &f, of, df, rgb, &lg, &err);
	if (st)
		thaw_error_print(&err, stderr);
	return st;
}

/* The ray that ends at hit, coming in along d (unit), from 1 m back. */
static int shoot_at(const struct thaw_scene *s, const struct fx_mesh *m, const double hit[3],
		    const double d[3], float rgb[3])
{
	double o[3] = {hit[0] - d[0], hit[1] - d[1], hit[2] - d[2]};
	return shoot(s, m, o, d, rgb);
}

/* The child of segment parent spawned as kind, or -1. */
static int child(int parent, int kind)
{
	for (int i = 0; i < lg.n; i++)
		if (lg.seg[i].parent == parent && lg.seg[i].kind == kind)
			return i;
	return -1;
}

static void seg_dir(int i, double d[3])
{
	for (int a = 0; a < 3; a++)
		d[a] = lg.seg[i].d[a];
}

/* Where segment i met what ended it. */
static void seg_end(int i, double p[3])
{
	for (int a = 0; a < 3; a++)
		p[a] = (double)lg.seg[i].o[a] + (double)lg.seg[i].t * lg.seg[i].d[a];
}

/* Distance of p from the line through o along the unit d. */
static double line_dist(const double o[3], const double d[3], const double p[3])
{
	double v[3] = {p[0] - o[0], p[1] - o[1], p[2] - o[2]};
	double c[3] = {v[1] * d[2] - v[2] * d[1], v[2] * d[0] - v[0] * d[2],
		       v[0] * d[1] - v[1] * d[0]};
	return sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
}

static void check_dir_tol(int i, double x, double y, double z, double tol)
{
	CHECK(i >= 0);
	if (i < 0)
		return;
	CHECK_NEAR(lg.seg[i].d[0], x, tol);
	CHECK_NEAR(lg.seg[i].d[1], y, tol);
	CHECK_NEAR(lg.seg[i].d[2], z, tol);
}

static void check_dir(int i, double x, double y, double z)
{
	check_dir_tol(i, x, y, z, DIR_TOL);
}

static double seg_w(int i)
{
	return i >= 0 ? lg.seg[i].w : NAN;
}

/* The sky colour the tracer shows along d (channel ch), by hand. */
static double sky_ch(const struct thaw_scene *s, const float d[3], int ch)
{
	double k = 0.5 * (d[1] + 1.0);
	k = k < 0.0 ? 0.0 : k > 1.0 ? 1.0 : k;
	return s->render.sky_bottom[ch] * (1.0 - k) + s->render.sky_top[ch] * k;
}

/* A ray at incidence theta (degrees, in the xy plane) onto the slab's top
 * face: Snell inside, mirror and Fresnel weights at both faces, the exit
 * ray parallel to the incident one and displaced by the closed form. */
static void check_slab(double theta_deg)
{
	struct thaw_scene s;
	struct fx_mesh m = {0};
	float rgb[3];
	const double hit[3] = {0.3, 0.5 * SLAB_T, 0.2};
	double d0[3] = {sin(rad(theta_deg)), -cos(rad(theta_deg)), 0.0};

	optics_scene(&s);
	slab(&m);
	CHECK(shoot_at(&s, &m, hit, d0, rgb) == THAW_OK);
	seg_dir(0, d0); /* the direction as traced: float, normalised */
	const double ci = -d0[1], si = sqrt(1.0 - ci * ci);
	const double st = si / IOR, ct = sqrt(1.0 - st * st);
	const double F = schlick(1.0, IOR, ci);
	double p[3];

	CHECK(lg.n > 0 && lg.seg[0].end == THAW_TRACE_END_ICE);
	seg_end(0, p);
	CHECK_NEAR(p[1], 0.5 * SLAB_T, POS_TOL);

	/* Eq. 4.8 at the top face: the mirror image, weight F */
	int r1 = child(0, THAW_TRACE_SEG_REFLECTED);
	check_dir(r1, d0[0], -d0[1], d0[2]);
	CHECK_NEAR(seg_w(r1), F, WEIGHT_TOL);
	CHECK(r1 >= 0 && lg.seg[r1].end == THAW_TRACE_END_SKY);

	/* Eq. 4.9 into the ice: sin t = sin i / n, in the plane of incidence,
	 * weight 1 - F */
	int t1 = child(0, THAW_TRACE_SEG_REFRACTED);
	check_dir(t1, st, -ct, 0.0);
	CHECK_NEAR(seg_w(t1), 1.0 - F, WEIGHT_TOL);
	if (t1 < 0) {
		fx_mesh_free(&m);
		return;
	}
	CHECK(lg.seg[t1].depth == 1 && lg.seg[t1].end == THAW_TRACE_END_ICE);
	seg_end(t1, p);
	CHECK_NEAR(p[1], -0.5 * SLAB_T, POS_TOL);

	/* Out through the bottom face: the incident direction again, and the
	 * same F (the exit angle is the entry angle: Fresnel is reciprocal) */
	int t2 = child(t1, THAW_TRACE_SEG_REFRACTED);
	check_dir(t2, d0[0], d0[1], d0[2]);
	CHECK_NEAR(seg_w(t2), (1.0 - F) * (1.0 - F), WEIGHT_TOL);
	int r2 = child(t1, THAW_TRACE_SEG_REFLECTED);
	check_dir(r2, st, ct, 0.0);
	CHECK_NEAR(seg_w(r2), (1.0 - F) * F, WEIGHT_TOL);

	/* The lateral offset of the exit point from the incident line.  The
	 * slab's closed form is T sin(i - t) / cos t; the tracer starts the
	 * in-ice ray EPS below the entry point (docs/trace.md), so that ray
	 * crosses T - EPS of ice from a start EPS sin(i) off the line. */
	const double eps = THAW_TRACE_EPS;
	const double off = (SLAB_T - eps) * sin(rad(theta_deg) - asin(st)) / ct + eps * si;
	const double o0[3] = {lg.seg[0].o[0], lg.seg[0].o[1], lg.seg[0].o[2]};
	double got = line_dist(o0, d0, p);
	CHECK_NEAR(got, off, OFFSET_REL_TOL * off);
	fprintf(stderr,
		"slab %5.1f deg: t %.6f (want %.6f), F %.7f (want %.7f), "
		"offset %.7f m (want %.7f; %.2e rel)\n",
		theta_deg, t1 >= 0 ? asin(hypot(lg.seg[t1].d[0], lg.seg[t1].d[2])) * 180 / PI : NAN,
		asin(st) * 180 / PI, seg_w(r1), F, got, off, fabs(got - off) / off);

	/* The colour is the sky along every ray that left, by its weight. */
	double want[3] = {0, 0, 0};
	for (int i = 0; i < lg.n; i++)
		if (lg.seg[i].end == THAW_TRACE_END_SKY)
			for (int ch = 0; ch < 3; ch++)
				want[ch] += lg.seg[i].w * sky_ch(&s, lg.seg[i].d, ch);
	CHECK(lg.dropped == 0);
	for (int ch = 0; ch < 3; ch++)
		CHECK_NEAR(rgb[ch], want[ch], COLOUR_TOL);
	fx_mesh_free(&m);
}

static void test_slab(void)
{
	const double angles[] = {20.0, 45.0, 70.0};
	for (size_t i = 0; i < sizeof(angles) / sizeof(angles[0]); i++)
		check_slab(angles[i]);
}

/* Normal incidence: straight through, F = ((n - 1)/(n + 1))^2 exactly. */
static void test_normal_incidence(void)
{
	struct thaw_scene s;
	struct fx_mesh m = {0};
	float rgb[3];
	const double hit[3] = {0.3, 0.5 * SLAB_T, 0.2}, d0[3] = {0, -1, 0};
	const double r0 = pow((IOR - 1.0) / (IOR + 1.0), 2.0);

	optics_scene(&s);
	slab(&m);
	CHECK(shoot_at(&s, &m, hit, d0, rgb) == THAW_OK);
	int r1 = child(0, THAW_TRACE_SEG_REFLECTED), t1 = child(0, THAW_TRACE_SEG_REFRACTED);
	check_dir(r1, 0, 1, 0);
	check_dir(t1, 0, -1, 0);
	CHECK_NEAR(seg_w(r1), r0, WEIGHT_TOL);
	CHECK_NEAR(seg_w(r1), fresnel_exact(1.0, IOR, 1.0), WEIGHT_TOL);
	CHECK_NEAR(seg_w(t1), 1.0 - r0, WEIGHT_TOL);
	fprintf(stderr, "normal: F %.8f (want %.8f)\n", seg_w(r1), r0);
	fx_mesh_free(&m);
}

/* Fresnel from 0 to 89.9 degrees: Schlick's F by hand, rising to 1 at
 * grazing incidence, and within Schlick's error of the exact equations. */
static void test_fresnel_grazing(void)
{
	struct thaw_scene s;
	struct fx_mesh m = {0};
	float rgb[3];
	const double hit[3] = {0.3, 0.5 * SLAB_T, 0.2};
	const double angles[] = {0.0, 30.0, 45.0, 60.0, 80.0, 85.0, 89.0, 89.9};
	double last = 0.0;

	optics_scene(&s);
	slab(&m);
	for (size_t i = 0; i < sizeof(angles) / sizeof(angles[0]); i++) {
		double d0[3] = {sin(rad(angles[i])), -cos(rad(angles[i])), 0.0};
		CHECK(shoot_at(&s, &m, hit, d0, rgb) == THAW_OK);
		seg_dir(0, d0);
		int r1 = child(0, THAW_TRACE_SEG_REFLECTED);
		double F = seg_w(r1), exact = fresnel_exact(1.0, IOR, -d0[1]);
		CHECK_NEAR(F, schlick(1.0, IOR, -d0[1]), WEIGHT_TOL);
		CHECK_NEAR(seg_w(child(0, THAW_TRACE_SEG_REFRACTED)), 1.0 - F, WEIGHT_TOL);
		CHECK_NEAR(F, exact, angles[i] <= 60.0 ? SCHLICK_TOL_LOW : SCHLICK_TOL);
		CHECK(F > last);
		last = F;
		fprintf(stderr, "fresnel %4.1f deg: F %.6f, Schlick %.6f, exact %.6f\n", angles[i],
			F, schlick(1.0, IOR, -d0[1]), exact);
	}
	CHECK(last > 0.99); /* F -> 1 as cos -> 0 */
	fx_mesh_free(&m);
}

/* A ray inside the ice meeting the bottom face at theta (degrees). */
static void shoot_inside(const struct thaw_scene *s, const struct fx_mesh *m, double theta_deg)
{
	float rgb[3];
	const double o[3] = {0.3, 0.0, 0.2};
	const double d[3] = {sin(rad(theta_deg)), -cos(rad(theta_deg)), 0.0};
	CHECK(shoot(s, m, o, d, rgb) == THAW_OK);
	CHECK(lg.n > 0 && lg.seg[0].end == THAW_TRACE_END_ICE);
}

/* Total internal reflection at asin(1/n): just below, the ray leaves with
 * sin(out) = n sin(in) and weight 1 - F (Schlick at the air side's cosine);
 * just above, nothing leaves and the mirror ray takes all the weight. */
static void test_critical_angle(void)
{
	struct thaw_scene s;
	struct fx_mesh m = {0};
	const double crit = asin(1.0 / IOR) * 180.0 / PI;
	double d0[3];

	optics_scene(&s);
	slab(&m);

	shoot_inside(&s, &m, crit - CRIT_DELTA_DEG);
	seg_dir(0, d0);
	double so = IOR * d0[0], co = sqrt(1.0 - so * so);
	double F = schlick(IOR, 1.0, co);
	int t = child(0, THAW_TRACE_SEG_REFRACTED), r = child(0, THAW_TRACE_SEG_REFLECTED);
	check_dir_tol(t, so, -co, 0.0, CRIT_DIR_TOL);
	check_dir(r, d0[0], -d0[1], 0.0);
	CHECK_NEAR(seg_w(r), F, CRIT_WEIGHT_TOL);
	CHECK_NEAR(seg_w(t), 1.0 - F, CRIT_WEIGHT_TOL);
	CHECK(F < 1.0 - 0.1); /* it does transmit, and well beyond the tolerances */
	fprintf(stderr, "critical %.4f deg - %.2f: out at %.3f deg, F %.6f (want %.6f)\n", crit,
		CRIT_DELTA_DEG, asin(so) * 180 / PI, seg_w(r), F);

	shoot_inside(&s, &m, crit + CRIT_DELTA_DEG);
	seg_dir(0, d0);
	t = child(0, THAW_TRACE_SEG_REFRACTED);
	r = child(0, THAW_TRACE_SEG_REFLECTED);
	CHECK(t < 0);
	check_dir(r, d0[0], -d0[1], 0.0);
	CHECK_NEAR(seg_w(r), 1.0, WEIGHT_TOL);
	fprintf(stderr, "critical %.4f deg + %.2f: %s, reflected weight %.7f\n", crit,
		CRIT_DELTA_DEG, t < 0 ? "no transmission" : "TRANSMITS", seg_w(r));
	fx_mesh_free(&m);
}

/* A light guide: a ray let in through the slab's end face (x = +W/2) at phi
 * meets the top face at 90 - t, critical when sin(phi) = sqrt(n^2 - 1).
 * Above that the top face lets it out, at sin(out) = n cos(t); below it
 * the ray is trapped, reflected with all its weight at both faces. */
static void test_light_guide(void)
{
	struct thaw_scene s;
	struct fx_mesh m = {0};
	float rgb[3];
	const double hit[3] = {0.5 * SLAB_W, -0.3 * SLAB_T, 0.3};
	const double accept = asin(sqrt(IOR * IOR - 1.0)) * 180.0 / PI;

	optics_scene(&s);
	slab(&m);
	for (int side = -1; side <= 1; side += 2) {
		double phi = accept + side * GUIDE_DELTA_DEG,
		       d0[3] = {-cos(rad(phi)), sin(rad(phi)), 0};
		CHECK(shoot_at(&s, &m, hit, d0, rgb) == THAW_OK);
		seg_dir(0, d0);
		const double st = d0[1] / IOR, ct = sqrt(1.0 - st * st); /* t from the x axis */
		const double Fs = schlick(1.0, IOR, -d0[0]);
		int in = child(0, THAW_TRACE_SEG_REFRACTED);
		check_dir(in, -ct, st, 0.0);
		CHECK_NEAR(seg_w(in), 1.0 - Fs, WEIGHT_TOL);
		if (in < 0)
			continue;
		double p[3];
		CHECK(lg.seg[in].end == THAW_TRACE_END_ICE);
		seg_end(in, p);
		CHECK_NEAR(p[1], 0.5 * SLAB_T, POS_TOL);
		int out = child(in, THAW_TRACE_SEG_REFRACTED);
		int r = child(in, THAW_TRACE_SEG_REFLECTED);
		check_dir(r, -ct, -st, 0.0);
		if (side > 0) {
			double so = IOR * ct, co = sqrt(1.0 - so * so);
			double Ft = schlick(IOR, 1.0, co);
			check_dir(out, -so, co, 0.0);
			CHECK_NEAR(seg_w(out), (1.0 - Fs) * (1.0 - Ft), CRIT_WEIGHT_TOL);
			CHECK_NEAR(seg_w(r), (1.0 - Fs) * Ft, CRIT_WEIGHT_TOL);
			fprintf(stderr,
				"guide %.4f deg + %.1f: out at %.3f deg, weight %.6f "
				"(want %.6f)\n",
				accept, GUIDE_DELTA_DEG, asin(so) * 180 / PI, seg_w(out),
				(1.0 - Fs) * (1.0 - Ft));
		} else {
			CHECK(out < 0);
			CHECK_NEAR(seg_w(r), 1.0 - Fs, WEIGHT_TOL);
			/* ... and again at the bottom face: trapped */
			int r2 = r >= 0 ? child(r, THAW_TRACE_SEG_REFLECTED) : -1;
			CHECK(r >= 0 && child(r, THAW_TRACE_SEG_REFRACTED) < 0);
			check_dir(r2, -ct, st, 0.0);
			CHECK_NEAR(seg_w(r2), 1.0 - Fs, WEIGHT_TOL);
			fprintf(stderr, "guide %.4f deg - %.1f: trapped, weight %.7f (want %.7f)\n",
				accept, GUIDE_DELTA_DEG, seg_w(r2), 1.0 - Fs);
		}
	}
	fx_mesh_free(&m);
}

/* The probe is the renderer: a 1x1 image's one pixel is the camera's
 * forward ray, so it must encode to the probe's colour for that ray. */
static void test_probe_is_renderer(void)
{
	struct thaw_scene s;
	struct fx_mesh m = {0};
	struct thaw_trace_frame f;
	struct thaw_error err = {0};
	uint8_t px[3];
	float rgb[3], rgb2[3], o[3], d[3];

	fx_scene_full(&s, 1, 1);
	fx_mesh_full(&m);
	f = fx_frame(&m);
	for (int a = 0; a < 3; a++) {
		o[a] = s.camera.position[a];
		d[a] = s.camera.look_at[a] - s.camera.position[a];
	}
	CHECK(thaw_trace_ref_render(&s, &f, px, &err) == THAW_OK);
	CHECK(thaw_trace_ref_ray(&s, &f, o, d, rgb, &lg, &err) == THAW_OK);
	CHECK(lg.n > 1 && lg.seg[0].parent == -1 && lg.seg[0].kind == THAW_TRACE_SEG_PRIMARY);
	CHECK(thaw_trace_ref_ray(&s, &f, o, d, rgb2, NULL, &err) == THAW_OK);
	CHECK(memcmp(rgb, rgb2, sizeof(rgb)) == 0);
	for (int ch = 0; ch < 3; ch++) {
		double c = rgb[ch] < 0.0f ? 0.0 : rgb[ch] > 1.0f ? 1.0 : rgb[ch];
		c = c <= 0.0031308 ? 12.92 * c : 1.055 * pow(c, 1.0 / 2.4) - 0.055;
		CHECK_NEAR(px[ch], floor(255.0 * c + 0.5), 1.0); /* float vs double sRGB */
	}
	/* errors: missing arguments, a zero direction, a bad frame */
	CHECK(thaw_trace_ref_ray(&s, &f, NULL, d, rgb, &lg, &err) == THAW_ERR_USAGE);
	CHECK(thaw_trace_ref_ray(&s, &f, o, d, NULL, &lg, &err) == THAW_ERR_USAGE);
	CHECK(thaw_trace_ref_ray(&s, &f, o, (float[3]){0, 0, 0}, rgb, &lg, &err) == THAW_ERR_USAGE);
	f.node_count = m.tri_count;
	CHECK(thaw_trace_ref_ray(&s, &f, o, d, rgb, &lg, &err) == THAW_ERR_RANGE);
	fx_mesh_free(&m);
}

int main(void)
{
	test_slab();
	test_normal_incidence();
	test_fresnel_grazing();
	test_critical_angle();
	test_light_guide();
	test_probe_is_renderer();
	return thaw_test_done();
}
