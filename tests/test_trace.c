/*
 * test_trace.c — the C twin of the tracer on small scenes, dry and with
 * water spheres (suite unit).
 */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"
#include "thaw/trace.h"
#include "trace_fixture.h"
#include "trace_params.h"

#define W 64
#define H 48

/* One 8-bit step: the test recomputes the shade in double precision, the
 * tracer in float; both round to 8 bits, so they may land either side of a
 * rounding boundary. */
#define SHADE_TOL 1.0
/* A colour class (red vs blue dominant) is "kept" when they differ by this
 * share of pixels at most: sky reflected at grazing angles can shift a few
 * edge pixels. */
#define CLASS_KEEP_FRAC 0.02
/* Refraction by a 0.1 m slab at ior 1.31 shifts the floor by centimetres
 * against a 0.1 m checker: far more than this share of pixels changes class. */
#define CLASS_CHANGE_FRAC 0.10

/* Water shadows: one 8-bit step of sRGB is at most 0.006 in linear near the
 * sampled floor brightness, so the ratio of two direct terms of about 0.4
 * built from rounded pixels is good to 2 * 0.003 / 0.4 = 0.015. */
#define SHADOW_RATIO_TOL 0.02

/* FNV-1a (fx_hash) of fx_scene_full + fx_mesh_full at 64x48, rendered by
 * the C twin as committed before water existed (f1d175d): full, opaque ice,
 * and no floor at depth 0.  A dry frame must still match them bit for bit. */
static const uint32_t dry_hash[3] = {0x4ea36ae3u, 0x48d19d02u, 0x710bbcafu};

static uint8_t img[W * H * 3], img2[W * H * 3], img3[W * H * 3];

static const uint8_t *px(const uint8_t *im, int x, int y)
{
	return im + 3 * (y * W + x);
}

static double srgb8(double c)
{
	c = c < 0.0 ? 0.0 : c > 1.0 ? 1.0 : c;
	c = c <= 0.0031308 ? 12.92 * c : 1.055 * pow(c, 1.0 / 2.4) - 0.055;
	return floor(c * 255.0 + 0.5);
}

static int render(const struct thaw_scene *s, const struct fx_mesh *m, uint8_t *out)
{
	struct thaw_trace_frame f = fx_frame(m);
	struct thaw_error err = {0};
	enum thaw_status st = thaw_trace_ref_render(s, &f, out, &err);
	if (st)
		thaw_error_print(&err, stderr);
	return st;
}

/* Pixel (x, y)'s primary direction for the fixture camera, computed here
 * independently of trace_params.c (fwd -z, right +x, up +y). */
static void fixture_dir(const struct thaw_scene *s, int x, int y, double d[3])
{
	double t = tan(0.5 * s->camera.fov_deg * 3.14159265358979 / 180.0);
	double sx = 2.0 * (x + 0.5) / W - 1.0, sy = 1.0 - 2.0 * (y + 0.5) / H;
	double v[3] = {sx * t * W / H, sy * t, -1.0};
	double l = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
	for (int i = 0; i < 3; i++)
		d[i] = v[i] / l;
}

static double sky_ch(const struct thaw_scene *s, const double d[3], int ch)
{
	double k = 0.5 * (d[1] + 1.0);
	return s->render.sky_bottom[ch] * (1.0 - k) + s->render.sky_top[ch] * k;
}

/* Opaque box: the centre pixel is Eq. 4.7 with alpha = 1 worked out by hand
 * (Lambert + Blinn-Phong + ambient, Schlick reflection of the sky); the top
 * left corner is the sky gradient. */
static void test_box_centre_and_corner(void)
{
	struct thaw_scene s;
	struct fx_mesh m = {0};
	double d[3], p[3], l[3], h[3], ll = 0, hl = 0;
	const int cx = W / 2, cy = H / 2;

	fx_scene(&s, W, H);
	fx_box(&m, (float[3]){0, 0.5f, 0}, (float[3]){1, 1, 1}, 0.0f);
	fx_build_bvh(&m);
	CHECK(render(&s, &m, img) == THAW_OK);

	fixture_dir(&s, 0, 0, d);
	for (int ch = 0; ch < 3; ch++)
		CHECK_NEAR(px(img, 0, 0)[ch], srgb8(sky_ch(&s, d, ch)), SHADE_TOL);

	fixture_dir(&s, cx, cy, d);
	double t = (0.5 - s.camera.position[2]) / d[2]; /* front face z = 0.5 */
	for (int i = 0; i < 3; i++) {
		p[i] = s.camera.position[i] + t * d[i];
		l[i] = s.lights[0].position[i] - p[i];
		ll += l[i] * l[i];
	}
	for (int i = 0; i < 3; i++) {
		l[i] /= sqrt(ll);
		h[i] = l[i] - d[i];
		hl += h[i] * h[i];
	}
	double ndl = l[2], ndh = h[2] / sqrt(hl), cos_i = -d[2];
	double r0 = pow((1.0 - s.render.ior_ice) / (1.0 + s.render.ior_ice), 2.0);
	double F = r0 + (1.0 - r0) * pow(1.0 - cos_i, 5.0);
	double rd[3] = {d[0], d[1], -d[2]};
	for (int ch = 0; ch < 3; ch++) {
		double a = s.render.ice_color[ch];
		double amb =
			THAW_TRACE_AMBIENT * 0.5 * (s.render.sky_top[ch] + s.render.sky_bottom[ch]);
		double spec = THAW_TRACE_SPECULAR * pow(ndh, THAW_TRACE_SHININESS);
		double local = amb * a + s.lights[0].color[ch] * (a * ndl + spec);
		double want = (1.0 - F) * local + F * sky_ch(&s, rd, ch);
		CHECK_NEAR(px(img, cx, cy)[ch], srgb8(want), SHADE_TOL);
	}
	fx_mesh_free(&m);
}

/* One triangle (a one-node BVH whose children are both ~0) takes the ice
 * colour: bluish ice makes a blue pixel, reddish ice a red one. */
static void test_single_triangle(void)
{
	struct thaw_scene s;
	struct fx_mesh m = {0};
	struct fx_vert a = {{-1, 0, 0}, {0, 0, 1}}, b = {{1, 0, 0}, {0, 0, 1}},
		       c = {{0, 1.5f, 0}, {0, 0, 1}};

	fx_scene(&s, W, H);
	fx_tri(&m, a, b, c);
	fx_build_bvh(&m);
	CHECK(m.node_count == 1 && m.nodes[0].left == ~0 && m.nodes[0].right == ~0);
	CHECK(render(&s, &m, img) == THAW_OK);
	const uint8_t *q = px(img, W / 2, H / 2);
	CHECK(q[2] > q[1] && q[1] > q[0]);
	fx_set3(s.render.ice_color, 0.9f, 0.3f, 0.1f);
	CHECK(render(&s, &m, img) == THAW_OK);
	q = px(img, W / 2, H / 2);
	CHECK(q[0] > q[1] && q[1] > q[2]);
	/* the sky above the triangle's apex is untouched */
	struct fx_mesh none = {0};
	CHECK(render(&s, &none, img2) == THAW_OK);
	CHECK(memcmp(px(img, W / 2, 0), px(img2, W / 2, 0), 3) == 0);
	fx_mesh_free(&m);
}

/* 1 = red dominant, 2 = blue dominant, 0 = neither. */
static int colour_class(const uint8_t *q)
{
	return q[0] > q[2] + 20 ? 1 : q[2] > q[0] + 20 ? 2 : 0;
}

/* The floor's checker shows: both albedos appear in the lower half. */
static void test_floor_checker(void)
{
	struct thaw_scene s;
	struct fx_mesh none = {0};
	int count[3] = {0};

	fx_scene(&s, W, H);
	s.floor.enabled = 1;
	fx_set3(s.camera.position, 0, 2, 3);
	fx_set3(s.camera.look_at, 0, 0, 0);
	CHECK(render(&s, &none, img) == THAW_OK);
	for (int y = H / 2; y < H; y++)
		for (int x = 0; x < W; x++)
			count[colour_class(px(img, x, y))]++;
	CHECK(count[1] > W * H / 20);
	CHECK(count[2] > W * H / 20);
}

static double brightness(const uint8_t *im, int x0, int y0)
{
	double sum = 0;
	for (int y = y0 - 2; y <= y0 + 2; y++)
		for (int x = x0 - 2; x <= x0 + 2; x++)
			for (int ch = 0; ch < 3; ch++)
				sum += px(im, x, y)[ch];
	return sum / 75.0;
}

/* The box's shadow on the floor: the light at (-2, 3, 0) throws it to
 * x in (0.5, 1.75); the camera looks straight at (1.1, 0, 0) from where the
 * box does not hide it.  Opaque ice leaves only ambient light there; clear
 * ice (alpha 0.3) lets 1 - alpha of the light through. */
static void test_shadow(void)
{
	struct thaw_scene s;
	struct fx_mesh m = {0}, none = {0};

	fx_scene(&s, W, H);
	s.floor.enabled = 1;
	fx_set3(s.floor.albedo, 0.6f, 0.6f, 0.6f);
	fx_set3(s.floor.albedo2, 0.6f, 0.6f, 0.6f);
	fx_set3(s.lights[0].position, -2, 3, 0);
	fx_set3(s.camera.position, 1.1f, 5, 3);
	fx_set3(s.camera.look_at, 1.1f, 0, 0);
	fx_box(&m, (float[3]){0, 0.5f, 0}, (float[3]){1, 1, 1}, 0.0f);
	fx_build_bvh(&m);
	CHECK(render(&s, &none, img) == THAW_OK);
	CHECK(render(&s, &m, img2) == THAW_OK);
	s.render.ice_transparency = 0.3f;
	CHECK(render(&s, &m, img3) == THAW_OK);
	double lit = brightness(img, W / 2, H / 2), dark = brightness(img2, W / 2, H / 2),
	       half = brightness(img3, W / 2, H / 2);
	CHECK(dark < 0.5 * lit);
	CHECK(half > dark + 10.0 && half < lit - 10.0);
	fx_mesh_free(&m);
}

static double class_mismatch(const uint8_t *a, const uint8_t *b)
{
	int n = 0, diff = 0;
	for (int y = H / 4; y < 3 * H / 4; y++)
		for (int x = W / 4; x < 3 * W / 4; x++, n++)
			diff += colour_class(px(a, x, y)) != colour_class(px(b, x, y));
	return (double)diff / n;
}

/* A clear tilted slab over the checker: at ior 1.0 the primary rays pass
 * straight through, at 1.31 they bend and the checker behind shifts. */
static void test_refraction(void)
{
	struct thaw_scene s;
	struct fx_mesh m = {0}, none = {0};

	fx_scene(&s, W, H);
	s.floor.enabled = 1;
	s.floor.checker = 0.1f;
	s.render.ice_transparency = 0.0f;
	s.render.max_depth = 6;
	fx_set3(s.camera.position, 0, 1.5f, 2);
	fx_set3(s.camera.look_at, 0, 0, 0);
	fx_box(&m, (float[3]){0, 0.4f, 0}, (float[3]){1.5f, 0.1f, 1.5f}, 0.5f);
	fx_build_bvh(&m);
	CHECK(render(&s, &none, img) == THAW_OK);
	s.render.ior_ice = 1.0f;
	CHECK(render(&s, &m, img2) == THAW_OK);
	s.render.ior_ice = 1.31f;
	CHECK(render(&s, &m, img3) == THAW_OK);
	CHECK(class_mismatch(img, img2) <= CLASS_KEEP_FRAC);
	CHECK(class_mismatch(img2, img3) >= CLASS_CHANGE_FRAC);
	fx_mesh_free(&m);
}

/* A chain (node i: triangle i and node i + 1) and the median split are both
 * valid trees over the same soup: the image must not depend on the shape. */
static void test_tree_shape(void)
{
	struct thaw_scene s;
	struct fx_mesh m = {0};

	fx_scene(&s, W, H);
	s.floor.enabled = 1;
	s.render.ice_transparency = 0.4f;
	fx_sphere(&m, (float[3]){0.3f, 0.5f, 0}, 0.4f, 12, 8);
	fx_box(&m, (float[3]){-0.5f, 0.3f, -0.3f}, (float[3]){0.5f, 0.6f, 0.5f}, 0.3f);
	fx_build_bvh(&m);
	CHECK(render(&s, &m, img) == THAW_OK);

	uint32_t n = m.tri_count;
	for (uint32_t i = 0; i + 1 < n; i++) {
		struct thaw_trace_node *nd = &m.nodes[i];
		for (int a = 0; a < 3; a++) {
			nd->bmin[a] = INFINITY;
			nd->bmax[a] = -INFINITY;
		}
		for (uint32_t t = i; t < n; t++)
			for (int k = 0; k < 3; k++)
				fx_grow(nd->bmin, nd->bmax, m.v + (size_t)t * 18 + 6 * k);
		nd->left = ~(int32_t)i;
		nd->right = i + 2 < n ? (int32_t)i + 1 : ~(int32_t)(n - 1);
	}
	CHECK(render(&s, &m, img2) == THAW_OK);
	CHECK(memcmp(img, img2, sizeof(img)) == 0);
	fx_mesh_free(&m);
}

static void test_errors(void)
{
	struct thaw_scene s;
	struct fx_mesh m = {0};
	struct thaw_error err = {0};
	struct thaw_trace_frame f;

	fx_scene(&s, W, H);
	fx_box(&m, (float[3]){0, 0.5f, 0}, (float[3]){1, 1, 1}, 0.0f);
	fx_build_bvh(&m);
	f = fx_frame(&m);
	f.node_count = m.tri_count;
	CHECK(thaw_trace_ref_render(&s, &f, img, &err) == THAW_ERR_RANGE);
	f = fx_frame(&m);
	f.verts_host = NULL;
	CHECK(thaw_trace_ref_render(&s, &f, img, &err) == THAW_ERR_USAGE);
	f = fx_frame(&m);
	CHECK(thaw_trace_ref_render(&s, &f, NULL, &err) == THAW_ERR_USAGE);
	s.render.max_depth = THAW_TRACE_MAX_DEPTH + 1;
	CHECK(thaw_trace_ref_render(&s, &f, img, &err) == THAW_ERR_RANGE);
	fx_scene(&s, W, H);
	fx_set3(s.camera.up, 0, 0, -1); /* along the view direction */
	CHECK(thaw_trace_ref_render(&s, &f, img, &err) == THAW_ERR_RANGE);
	fx_scene(&s, W, H);
	s.render.width = 0;
	CHECK(thaw_trace_ref_render(&s, &f, img, &err) == THAW_ERR_RANGE);
	fx_scene(&s, W, H);
	s.render.max_depth = 0; /* no secondary rays at all is still an image */
	CHECK(thaw_trace_ref_render(&s, &f, img, NULL) == THAW_OK);
	fx_mesh_free(&m);
}

static int render_frame(const struct thaw_scene *s, const struct thaw_trace_frame *f, uint8_t *out)
{
	struct thaw_error err = {0};
	enum thaw_status st = thaw_trace_ref_render(s, f, out, &err);
	if (st)
		thaw_error_print(&err, stderr);
	return st;
}

static int render_wet(const struct thaw_scene *s, const struct fx_mesh *m, const struct fx_water *w,
		      uint8_t *out)
{
	struct thaw_trace_frame f = fx_frame(m);
	fx_add_water(&f, w);
	return render_frame(s, &f, out);
}

/* A water ball in front of the camera over the floor: every pixel of its
 * disc changes, the sky above it does not. */
static void test_water_visible(void)
{
	struct thaw_scene s;
	struct fx_mesh none = {0};
	struct fx_water w = {0};
	const double rad = 0.3, dist = 3.0; /* the fixture camera is 3 m away */

	fx_scene(&s, W, H);
	s.floor.enabled = 1;
	fx_drop(&w, 0.0f, 0.5f, 0.0f, (float)rad);
	fx_build_water(&w);
	CHECK(render(&s, &none, img) == THAW_OK);
	CHECK(render_wet(&s, &none, &w, img2) == THAW_OK);
	/* disc radius in pixels: angular radius over the pixel's angle */
	double px_rad =
		asin(rad / dist) / atan(tan(0.5 * s.camera.fov_deg * 3.14159265 / 180.0) / (H / 2));
	int inside = 0, inside_same = 0, sky_same = 1;
	for (int y = 0; y < H; y++)
		for (int x = 0; x < W; x++) {
			double dx = x + 0.5 - W / 2.0, dy = y + 0.5 - H / 2.0;
			int same = memcmp(px(img, x, y), px(img2, x, y), 3) == 0;
			if (sqrt(dx * dx + dy * dy) < px_rad - 1.0) {
				inside++;
				inside_same += same;
			}
			if (y < H / 2 - px_rad - 2.0)
				sky_same &= same;
		}
	CHECK(inside > 50);
	CHECK(inside_same == 0);
	CHECK(sky_same);
	fx_water_free(&w);
}

/* A ball behind opaque ice: hidden, so the image is the dry one to the bit;
 * the same ball in front of the ice shows. */
static void test_water_hidden(void)
{
	struct thaw_scene s;
	struct fx_mesh m = {0};
	struct fx_water behind = {0}, front = {0};

	fx_scene(&s, W, H);
	fx_box(&m, (float[3]){0, 0.5f, 0}, (float[3]){1, 1, 1}, 0.0f);
	fx_build_bvh(&m);
	fx_drop(&behind, 0.0f, 0.5f, -1.2f, 0.2f);
	fx_build_water(&behind);
	fx_drop(&front, 0.0f, 0.5f, 1.0f, 0.2f);
	fx_build_water(&front);
	CHECK(render(&s, &m, img) == THAW_OK);
	CHECK(render_wet(&s, &m, &behind, img2) == THAW_OK);
	CHECK(render_wet(&s, &m, &front, img3) == THAW_OK);
	CHECK(memcmp(img, img2, sizeof(img)) == 0);
	CHECK(memcmp(px(img, W / 2, H / 2), px(img3, W / 2, H / 2), 3) != 0);
	fx_mesh_free(&m);
	fx_water_free(&behind);
	fx_water_free(&front);
}

static double linear(double c8)
{
	double c = c8 / 255.0;
	return c <= 0.04045 ? c / 12.92 : pow((c + 0.055) / 1.055, 2.4);
}

/* A ball's shadow on the floor passes 1 - alpha of the direct light, one
 * factor although the shadow ray crosses two surfaces: the camera looks
 * straight down at the shadow's centre (0.5, 0, 0), beside the ball. */
static void test_water_shadow(void)
{
	struct thaw_scene s;
	struct fx_mesh none = {0};
	struct fx_water w = {0};

	fx_scene(&s, W, H);
	s.floor.enabled = 1;
	fx_set3(s.floor.albedo, 0.6f, 0.6f, 0.6f);
	fx_set3(s.floor.albedo2, 0.6f, 0.6f, 0.6f);
	fx_set3(s.lights[0].position, -2, 3, 0);
	fx_set3(s.camera.position, 0.5f, 5, 0);
	fx_set3(s.camera.look_at, 0.5f, 0, 0);
	fx_set3(s.camera.up, 0, 0, -1);
	fx_drop(&w, 0.0f, 0.6f, 0.0f, 0.25f);
	fx_build_water(&w);
	CHECK(render(&s, &none, img) == THAW_OK);
	CHECK(render_wet(&s, &none, &w, img2) == THAW_OK);
	for (int ch = 0; ch < 3; ch++) {
		double amb = THAW_TRACE_AMBIENT * 0.5 *
			     (s.render.sky_top[ch] + s.render.sky_bottom[ch]) * s.floor.albedo[ch];
		double lit = linear(px(img, W / 2, H / 2)[ch]) - amb;
		double wet = linear(px(img2, W / 2, H / 2)[ch]) - amb;
		CHECK(lit > 0.2);
		CHECK_NEAR(wet / lit, 1.0 - THAW_TRACE_WATER_ALPHA, SHADOW_RATIO_TOL);
	}
	fx_water_free(&w);
}

/* Dry frames are the images from before water, bit for bit, also when the
 * frame carries sphere arrays but sphere_count 0. */
static void test_dry_unchanged(void)
{
	struct thaw_scene s;
	struct fx_mesh m = {0};
	struct fx_water w = {0};

	fx_mesh_full(&m);
	fx_drop(&w, 0.0f, 0.2f, 0.6f, 0.1f);
	fx_build_water(&w);
	for (int var = 0; var < 3; var++) {
		fx_scene_full(&s, W, H);
		if (var == 1)
			s.render.ice_transparency = 1.0f;
		if (var == 2) {
			s.floor.enabled = 0;
			s.render.max_depth = 0;
		}
		struct thaw_trace_frame f = fx_frame(&m);
		CHECK(render_frame(&s, &f, img) == THAW_OK);
		uint32_t h = fx_hash(img, sizeof(img));
		if (h != dry_hash[var])
			fprintf(stderr, "dry variant %d: hash 0x%08x, want 0x%08x\n", var, h,
				dry_hash[var]);
		CHECK(h == dry_hash[var]);
		f.spheres_host = w.s;
		f.sphere_nodes_host = w.nodes;
		CHECK(render_frame(&s, &f, img2) == THAW_OK);
		CHECK(memcmp(img, img2, sizeof(img)) == 0);
		fx_add_water(&f, &w); /* and the water does show in this scene */
		CHECK(render_frame(&s, &f, img2) == THAW_OK);
		CHECK(memcmp(img, img2, sizeof(img)) != 0);
	}
	fx_mesh_free(&m);
	fx_water_free(&w);
}

static void test_water_errors(void)
{
	struct thaw_scene s;
	struct fx_mesh none = {0};
	struct fx_water w = {0};
	struct thaw_error err = {0};
	struct thaw_trace_frame f;

	fx_scene(&s, W, H);
	fx_drop(&w, 0.0f, 0.5f, 0.0f, 0.1f);
	fx_drop(&w, 0.2f, 0.5f, 0.0f, 0.1f);
	fx_build_water(&w);
	f = fx_frame(&none);
	fx_add_water(&f, &w);
	f.sphere_node_count = 2;
	CHECK(thaw_trace_ref_render(&s, &f, img, &err) == THAW_ERR_RANGE);
	f.sphere_node_count = 1;
	f.spheres_host = NULL;
	CHECK(thaw_trace_ref_render(&s, &f, img, &err) == THAW_ERR_USAGE);
	f.spheres_host = w.s;
	f.sphere_nodes_host = NULL;
	CHECK(thaw_trace_ref_render(&s, &f, img, &err) == THAW_ERR_USAGE);
	f.sphere_nodes_host = w.nodes;
	CHECK(thaw_trace_ref_render(&s, &f, img, &err) == THAW_OK);
	fx_water_free(&w);
}

int main(void)
{
	test_box_centre_and_corner();
	test_single_triangle();
	test_floor_checker();
	test_shadow();
	test_refraction();
	test_tree_shape();
	test_errors();
	test_water_visible();
	test_water_hidden();
	test_water_shadow();
	test_dry_unchanged();
	test_water_errors();
	return thaw_test_done();
}
