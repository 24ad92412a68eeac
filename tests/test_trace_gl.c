/*
 * test_trace_gl.c — the GL tracer against its C twin, dry, with water
 * spheres and with metaballs (render.water = metaballs; suite gl).  With
 * --bench it instead times one 320x240 frame of a 10k-triangle sphere with
 * 0, 1k and 10k water spheres on both paths, and with --bench-metaballs the
 * same sphere in puddles of 0, 1k and 6k metaballs on GL, the C twin and the
 * CPU tracer (meson benchmark trace_frame; numbers in docs/trace.md).
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "shared/metaball.h"
#include "testutil.h"
#include "thaw/gl.h"
#include "thaw/trace.h"
#include "trace_fixture.h"

#define W 64
#define H 48

/* In 8-bit steps.  Both paths run the same float operations in the same
 * order, but GLSL on llvmpipe may fuse multiply-adds and has its own
 * pow/normalize/sqrt (a few ulp off), so a channel near a rounding boundary
 * may round the other way: FUZZ.  A few-ulp error flips a rounding on far
 * fewer than 1% of the channels, hence NOISE_MEAN_TOL, the mean difference
 * over the pixels within FUZZ (measured: 0.0001).  A ray that grazes an edge,
 * a checker line or the critical angle may take the other branch and change
 * its whole pixel: OUTLIER_FRAC of the pixels may do so, and MEAN_TOL, the
 * mean over all pixels, leaves room for that many at about 100 steps.
 * Metaballs take the same bounds: a few-ulp change of a control point moves
 * a clipped root (Bezier clipping to eps = 1e-5 of an interval) by far less
 * than a pixel's worth of shading, and a ray grazing the isosurface is one
 * more edge that may take the other branch (measured on llvmpipe: 0 pixels
 * over FUZZ in every metaball scene). */
#define FUZZ	       1
#define NOISE_MEAN_TOL 0.01
#define OUTLIER_FRAC   0.005
#define MEAN_TOL       0.5

/* The dry frames of tests/test_trace.c's dry_hash, as this GL driver drew
 * them before water existed (f1d175d).  Another driver rounds differently,
 * so there the check is only that wet frames leave dry ones alone. */
static const char dry_gl_driver[] =
	"llvmpipe (LLVM 15.0.6, 256 bits) / 4.5 (Core Profile) Mesa 22.3.6";
static const uint32_t dry_gl_hash[3] = {0x402c8246u, 0x48d19d02u, 0x710bbcafu};

struct diff {
	int max;
	double mean;	   /* all pixels */
	double noise_mean; /* pixels within FUZZ */
	int outliers;	   /* pixels with a channel off by more than FUZZ */
};

static struct diff compare(const uint8_t *a, const uint8_t *b, int w, int h)
{
	struct diff d = {0, 0.0, 0.0, 0};
	long sum = 0, noise = 0;
	for (int i = 0; i < w * h; i++) {
		int worst = 0, px = 0;
		for (int ch = 0; ch < 3; ch++) {
			int e = abs((int)a[3 * i + ch] - (int)b[3 * i + ch]);
			px += e;
			worst = e > worst ? e : worst;
		}
		sum += px;
		d.max = worst > d.max ? worst : d.max;
		if (worst > FUZZ)
			d.outliers++;
		else
			noise += px;
	}
	d.mean = (double)sum / (3.0 * w * h);
	if (d.outliers < w * h)
		d.noise_mean = (double)noise / (3.0 * (w * h - d.outliers));
	return d;
}

/* The mesh as GL buffers: the soup through a persistent map, the nodes
 * through the copy path, so both buffer kinds are exercised. */
static int upload(struct thaw_gl *gl, const struct fx_mesh *m, struct thaw_gl_buffer *vb,
		  struct thaw_gl_buffer *nb)
{
	struct thaw_error err = {0};
	size_t vbytes = (size_t)m->tri_count * 18 * sizeof(float);
	size_t nbytes = (size_t)m->node_count * sizeof(struct thaw_trace_node);

	if (thaw_gl_buffer_create(gl, vbytes, 1, vb, &err) ||
	    thaw_gl_buffer_create(gl, nbytes, 0, nb, &err) ||
	    thaw_gl_buffer_upload(nb, m->nodes, nbytes, &err)) {
		thaw_error_print(&err, stderr);
		return -1;
	}
	memcpy(vb->map, m->v, vbytes);
	return 0;
}

/* Render s with both paths; 0 when both succeed. */
static int both(struct thaw_gl *gl, const struct thaw_scene *s, const struct thaw_trace_frame *f,
		uint8_t *gl_rgb, uint8_t *ref_rgb, double *gl_ms, double *ref_ms)
{
	struct thaw_error err = {0};
	struct thaw_trace_gl *t = NULL;
	double t0;
	int rc = -1;

	if (thaw_trace_gl_create(gl, s, &t, &err))
		goto out;
	t0 = thaw_now_ms();
	if (thaw_trace_gl_render(t, f, gl_rgb, &err))
		goto out;
	if (gl_ms)
		*gl_ms = thaw_now_ms() - t0;
	t0 = thaw_now_ms();
	if (thaw_trace_ref_render(s, f, ref_rgb, &err))
		goto out;
	if (ref_ms)
		*ref_ms = thaw_now_ms() - t0;
	rc = 0;
out:
	if (rc)
		thaw_error_print(&err, stderr);
	thaw_trace_gl_destroy(t);
	return rc;
}

static void check_same(struct thaw_gl *gl, const struct thaw_scene *s,
		       const struct thaw_trace_frame *f, const char *what)
{
	static uint8_t a[W * H * 3], b[W * H * 3];
	CHECK(both(gl, s, f, a, b, NULL, NULL) == 0);
	struct diff d = compare(a, b, W, H);
	fprintf(stderr, "%s: max %d, mean %.4f (%.4f within fuzz), %d pixel(s) over %d\n", what,
		d.max, d.mean, d.noise_mean, d.outliers, FUZZ);
	CHECK(d.outliers <= OUTLIER_FRAC * W * H);
	CHECK(d.noise_mean <= NOISE_MEAN_TOL);
	CHECK(d.mean <= MEAN_TOL);
}

/* Metaballs: the bounds of check_same, and on the driver the dry hashes
 * were recorded on, MB_RECORDED_OUTLIERS pixels over FUZZ at most.  There
 * GL and the C twin agree to FUZZ in every metaball scene (measured), so a
 * pixel more is a change of the GLSL: a threshold T off by 1.4e-5 of itself
 * moves 1-2 pixels and stays inside OUTLIER_FRAC; this catches it. */
#define MB_RECORDED_OUTLIERS 0

static void check_metaballs(struct thaw_gl *gl, const struct thaw_scene *s,
			    const struct thaw_trace_frame *f, const char *what)
{
	static uint8_t a[W * H * 3], b[W * H * 3];
	CHECK(both(gl, s, f, a, b, NULL, NULL) == 0);
	struct diff d = compare(a, b, W, H);
	fprintf(stderr, "%s: max %d, mean %.4f (%.4f within fuzz), %d pixel(s) over %d\n", what,
		d.max, d.mean, d.noise_mean, d.outliers, FUZZ);
	CHECK(d.outliers <= OUTLIER_FRAC * W * H);
	CHECK(d.noise_mean <= NOISE_MEAN_TOL);
	CHECK(d.mean <= MEAN_TOL);
	if (strcmp(thaw_gl_describe(gl), dry_gl_driver) == 0)
		CHECK(d.outliers <= MB_RECORDED_OUTLIERS);
}

static void scene_full(struct thaw_scene *s)
{
	fx_scene_full(s, W, H);
}

static void mesh_full(struct fx_mesh *m)
{
	fx_mesh_full(m);
}

static void test_compare(struct thaw_gl *gl)
{
	struct thaw_scene s;
	struct fx_mesh m = {0};
	struct thaw_gl_buffer vb = {0}, nb = {0};

	scene_full(&s);
	mesh_full(&m);
	CHECK(upload(gl, &m, &vb, &nb) == 0);
	struct thaw_trace_frame f = fx_frame(&m);
	f.verts = &vb;
	f.nodes = &nb;
	check_same(gl, &s, &f, "full (refraction, reflection, floor, shadows)");
	s.render.samples = 4; /* jittered, at the twin's offsets */
	check_same(gl, &s, &f, "full, 4 samples a pixel");
	s.render.samples = 1;

	s.render.ice_transparency = 1.0f; /* refraction compiled out */
	check_same(gl, &s, &f, "opaque");

	s.floor.enabled = 0;
	s.render.max_depth = 0;
	check_same(gl, &s, &f, "no floor, depth 0");

	/* one triangle: a single node whose children are both ~0 */
	scene_full(&s);
	struct fx_mesh one = {0};
	struct thaw_gl_buffer vb1 = {0}, nb1 = {0};
	fx_tri(&one, (struct fx_vert){{-0.6f, 0.1f, 0}, {0, 0, 1}},
	       (struct fx_vert){{0.6f, 0.1f, 0}, {0, 0, 1}},
	       (struct fx_vert){{0, 0.9f, 0.2f}, {0, 0.2f, 1}});
	fx_build_bvh(&one);
	CHECK(upload(gl, &one, &vb1, &nb1) == 0);
	f = fx_frame(&one);
	f.verts = &vb1;
	f.nodes = &nb1;
	check_same(gl, &s, &f, "one triangle");
	thaw_gl_buffer_destroy(&vb1);
	thaw_gl_buffer_destroy(&nb1);
	fx_mesh_free(&one);

	struct thaw_trace_frame empty = {0};
	check_same(gl, &s, &empty, "no mesh");

	thaw_gl_buffer_destroy(&vb);
	thaw_gl_buffer_destroy(&nb);
	fx_mesh_free(&m);
}

/* The water as GL buffers, both through the copy path. */
static int upload_water(struct thaw_gl *gl, const struct fx_water *w, struct thaw_gl_buffer *sb,
			struct thaw_gl_buffer *nb)
{
	struct thaw_error err = {0};
	size_t sbytes = (size_t)w->count * 4 * sizeof(float);
	size_t nbytes = (size_t)w->node_count * sizeof(struct thaw_trace_node);

	if (thaw_gl_buffer_create(gl, sbytes, 0, sb, &err) ||
	    thaw_gl_buffer_upload(sb, w->s, sbytes, &err) ||
	    thaw_gl_buffer_create(gl, nbytes, 0, nb, &err) ||
	    thaw_gl_buffer_upload(nb, w->nodes, nbytes, &err)) {
		thaw_error_print(&err, stderr);
		return -1;
	}
	return 0;
}

/* 50 drops of 3-8 cm around and in the ice, fixed seed. */
static void water_50(struct fx_water *w)
{
	fx_scatter(w, 50, (float[3]){-0.9f, 0.02f, -0.6f}, (float[3]){0.9f, 0.6f, 0.9f}, 0.03f,
		   0.08f, 0x2545f4914f6cdd1dull);
	fx_build_water(w);
}

/* Ice + floor + 50 spheres, GL against C within the dry bounds. */
static void test_water_compare(struct thaw_gl *gl)
{
	struct thaw_scene s;
	struct fx_mesh m = {0};
	struct fx_water w = {0};
	struct thaw_gl_buffer vb = {0}, nb = {0}, sb = {0}, snb = {0};

	scene_full(&s);
	mesh_full(&m);
	water_50(&w);
	CHECK(upload(gl, &m, &vb, &nb) == 0);
	CHECK(upload_water(gl, &w, &sb, &snb) == 0);
	struct thaw_trace_frame f = fx_frame(&m);
	f.verts = &vb;
	f.nodes = &nb;
	fx_add_water(&f, &w);
	f.spheres = &sb;
	f.sphere_nodes = &snb;
	check_same(gl, &s, &f, "water: ice + floor + 50 spheres");

	s.render.ice_transparency = 1.0f; /* only the water refracts */
	check_same(gl, &s, &f, "water, opaque ice");

	s.floor.enabled = 0;
	s.render.max_depth = 0;
	check_same(gl, &s, &f, "water, no floor, depth 0");

	scene_full(&s);
	struct thaw_trace_frame only = {0};
	fx_add_water(&only, &w);
	only.spheres = &sb;
	only.sphere_nodes = &snb;
	check_same(gl, &s, &only, "water, no mesh");

	thaw_gl_buffer_destroy(&sb);
	thaw_gl_buffer_destroy(&snb);
	thaw_gl_buffer_destroy(&vb);
	thaw_gl_buffer_destroy(&nb);
	fx_water_free(&w);
	fx_mesh_free(&m);
}

/* A puddle on a slab of clear ice: side x side drops per layer on a
 * jittered lattice of spacing dx (r_eq = 0.62 dx, the SPH spacing's ball,
 * docs/metaball.md), the lowest layer half sunk into the slab's top face
 * y = 0.5, so the drops merge, touch the ice and lie deeper along a ray
 * than one list holds. */
static void puddle_on_ice(struct fx_mesh *m, struct fx_water *w, int side, int layers, float dx)
{
	/* its bottom 2 cm above the floor: a face on the floor plane would
	 * tie with it, a coin flip of the last bit for every ray that gets there */
	fx_box(m, (float[3]){0.0f, 0.26f, 0.0f}, (float[3]){1.4f, 0.48f, 1.2f}, 0.0f);
	fx_build_bvh(m);
	fx_rng = 0x2545f4914f6cdd1dull;
	for (int l = 0; l < layers; l++)
		for (int i = 0; i < side * side; i++) {
			float c[3] = {((float)(i % side) - 0.5f * (float)(side - 1)) * dx,
				      0.5f + (0.2f + (float)l) * dx,
				      0.15f + ((float)(i / side) - 0.5f * (float)(side - 1)) * dx};
			for (int a = 0; a < 3; a++)
				c[a] += 0.2f * dx * (fx_rand() - 0.5f);
			fx_drop(w, c[0], c[1], c[2], 0.62f * dx);
		}
	fx_build_water(w);
}

/* The most supports (R = sqrt 3 r) of w that a primary ray of s crosses
 * above the plane y = top (the slab's face), counted by one list of all
 * the balls (kept + dropped): more than THAW_METABALL_MAX_BALLS means the
 * tracers must gather again past the list's cut (RESUME). */
static uint32_t deepest_primary(const struct thaw_scene *s, const struct fx_water *w, float top)
{
	thaw_f3 pos =
		thaw_f3_make(s->camera.position[0], s->camera.position[1], s->camera.position[2]);
	thaw_f3 fwd = thaw_f3_normalize(thaw_f3_sub(
		thaw_f3_make(s->camera.look_at[0], s->camera.look_at[1], s->camera.look_at[2]),
		pos));
	thaw_f3 rt = thaw_f3_normalize(thaw_f3_cross(
		fwd, thaw_f3_make(s->camera.up[0], s->camera.up[1], s->camera.up[2])));
	thaw_f3 up = thaw_f3_cross(rt, fwd);
	float th = tanf(0.5f * s->camera.fov_deg * 3.14159265f / 180.0f);
	float asp = (float)s->render.width / (float)s->render.height;
	static struct thaw_metaball_list l;
	uint32_t deepest = 0;
	for (int y = 0; y < s->render.height; y++)
		for (int x = 0; x < s->render.width; x++) {
			float sx = 2.0f * ((float)x + 0.5f) / (float)s->render.width - 1.0f;
			float sy = 1.0f - 2.0f * ((float)y + 0.5f) / (float)s->render.height;
			thaw_f3 d = thaw_f3_normalize(
				thaw_f3_add(thaw_f3_add(fwd, thaw_f3_scale(rt, th * asp * sx)),
					    thaw_f3_scale(up, th * sy)));
			if (!(d.y < 0.0f))
				continue;
			thaw_metaball_list_init(&l, 0.0f, (top - pos.y) / d.y);
			for (uint32_t i = 0; i < w->count; i++) {
				const float *b = w->s + 4 * (size_t)i;
				thaw_metaball_list_add(&l, thaw_f3_make(b[0], b[1], b[2]),
						       THAW_METABALL_R_PER_REQ * b[3],
						       THAW_METABALL_Q, pos, d);
			}
			if (l.n + l.dropped > deepest)
				deepest = l.n + l.dropped;
		}
	return deepest;
}

/* render.water = metaballs (thesis 4.2-4.3), GL against the C twin: the
 * dry variant (ice shadows per body), drops alone, over ice and floor,
 * opaque ice, depth 0, no LBVH (every ball gathered), and the puddle on
 * ice (merged drops, water-ice refraction, shadows through both, rays
 * deeper than a list). */
static void test_metaball_compare(struct thaw_gl *gl)
{
	struct thaw_scene s;
	struct fx_mesh m = {0};
	struct fx_water w = {0};
	struct thaw_gl_buffer vb = {0}, nb = {0}, sb = {0}, snb = {0};

	scene_full(&s);
	s.render.water = THAW_TRACE_WATER_METABALLS;
	mesh_full(&m);
	water_50(&w);
	CHECK(upload(gl, &m, &vb, &nb) == 0);
	CHECK(upload_water(gl, &w, &sb, &snb) == 0);
	struct thaw_trace_frame f = fx_frame(&m);
	f.verts = &vb;
	f.nodes = &nb;
	check_metaballs(gl, &s, &f, "metaballs, dry (ice shadows per body)");
	fx_add_water(&f, &w);
	f.spheres = &sb;
	f.sphere_nodes = &snb;
	check_metaballs(gl, &s, &f, "metaballs: ice + floor + 50 drops");
	f.metaball_no_bvh = 1;
	check_metaballs(gl, &s, &f, "metaballs, no LBVH");
	f.metaball_no_bvh = 0;

	s.render.ice_transparency = 1.0f; /* only the water refracts */
	check_metaballs(gl, &s, &f, "metaballs, opaque ice");

	s.floor.enabled = 0;
	s.render.max_depth = 0;
	check_metaballs(gl, &s, &f, "metaballs, no floor, depth 0");

	scene_full(&s);
	s.render.water = THAW_TRACE_WATER_METABALLS;
	struct thaw_trace_frame only = {0};
	fx_add_water(&only, &w);
	only.spheres = &sb;
	only.sphere_nodes = &snb;
	check_metaballs(gl, &s, &only, "metaballs, no mesh");

	struct fx_mesh pm = {0};
	struct fx_water pw = {0};
	struct thaw_gl_buffer pvb = {0}, pnb = {0}, psb = {0}, psnb = {0};
	puddle_on_ice(&pm, &pw, 12, 3, 0.05f);
	CHECK(upload(gl, &pm, &pvb, &pnb) == 0);
	CHECK(upload_water(gl, &pw, &psb, &psnb) == 0);
	struct thaw_trace_frame pf = fx_frame(&pm);
	pf.verts = &pvb;
	pf.nodes = &pnb;
	fx_add_water(&pf, &pw);
	pf.spheres = &psb;
	pf.sphere_nodes = &psnb;
	uint32_t deep = deepest_primary(&s, &pw, 0.5f);
	fprintf(stderr, "puddle: %u drops, up to %u supports along a primary ray\n", pw.count,
		deep);
	CHECK(deep > THAW_METABALL_MAX_BALLS);
	check_metaballs(gl, &s, &pf, "metaballs: a puddle of 432 drops on ice");

	thaw_gl_buffer_destroy(&pvb);
	thaw_gl_buffer_destroy(&pnb);
	thaw_gl_buffer_destroy(&psb);
	thaw_gl_buffer_destroy(&psnb);
	fx_water_free(&pw);
	fx_mesh_free(&pm);
	thaw_gl_buffer_destroy(&sb);
	thaw_gl_buffer_destroy(&snb);
	thaw_gl_buffer_destroy(&vb);
	thaw_gl_buffer_destroy(&nb);
	fx_water_free(&w);
	fx_mesh_free(&m);
}

/* Dry frames on one tracer before and after a wet one: bit-identical to
 * each other, and on the recorded driver to the images from before water. */
static void test_dry_unchanged(struct thaw_gl *gl)
{
	static uint8_t a[W * H * 3], b[W * H * 3], c[W * H * 3];
	struct thaw_scene s;
	struct fx_mesh m = {0};
	struct fx_water w = {0};
	struct thaw_gl_buffer vb = {0}, nb = {0}, sb = {0}, snb = {0};
	struct thaw_error err = {0};
	int same_driver = strcmp(thaw_gl_describe(gl), dry_gl_driver) == 0;

	if (!same_driver)
		fprintf(stderr, "dry hashes were recorded on %s: not compared here\n",
			dry_gl_driver);
	mesh_full(&m);
	water_50(&w);
	CHECK(upload(gl, &m, &vb, &nb) == 0);
	CHECK(upload_water(gl, &w, &sb, &snb) == 0);
	for (int var = 0; var < 3; var++) {
		struct thaw_trace_gl *t = NULL;
		scene_full(&s);
		if (var == 1)
			s.render.ice_transparency = 1.0f;
		if (var == 2) {
			s.floor.enabled = 0;
			s.render.max_depth = 0;
		}
		struct thaw_trace_frame dry = fx_frame(&m), wet;
		dry.verts = &vb;
		dry.nodes = &nb;
		wet = dry;
		fx_add_water(&wet, &w);
		wet.spheres = &sb;
		wet.sphere_nodes = &snb;
		CHECK(thaw_trace_gl_create(gl, &s, &t, &err) == THAW_OK);
		CHECK(thaw_trace_gl_render(t, &dry, a, &err) == THAW_OK);
		CHECK(thaw_trace_gl_render(t, &wet, b, &err) == THAW_OK);
		CHECK(thaw_trace_gl_render(t, &dry, c, &err) == THAW_OK);
		CHECK(memcmp(a, c, sizeof(a)) == 0);
		CHECK(memcmp(a, b, sizeof(a)) != 0);
		if (same_driver) {
			uint32_t h = fx_hash(a, sizeof(a));
			if (h != dry_gl_hash[var])
				fprintf(stderr, "dry GL variant %d: hash 0x%08x, want 0x%08x\n",
					var, h, dry_gl_hash[var]);
			CHECK(h == dry_gl_hash[var]);
		}
		thaw_trace_gl_destroy(t);
	}
	thaw_gl_buffer_destroy(&sb);
	thaw_gl_buffer_destroy(&snb);
	thaw_gl_buffer_destroy(&vb);
	thaw_gl_buffer_destroy(&nb);
	fx_water_free(&w);
	fx_mesh_free(&m);
}

static void test_errors(struct thaw_gl *gl)
{
	struct thaw_scene s;
	struct fx_mesh m = {0};
	struct thaw_gl_buffer vb = {0}, nb = {0}, small = {0};
	struct thaw_trace_gl *t = NULL;
	struct thaw_error err = {0};
	static uint8_t rgb[W * H * 3];

	CHECK(thaw_gl_buffer_create(gl, 0, 1, &small, &err) == THAW_ERR_RANGE);
	CHECK(thaw_gl_buffer_create(gl, 16, 0, &small, &err) == THAW_OK);
	CHECK(thaw_gl_buffer_upload(&small, rgb, 17, &err) == THAW_ERR_RANGE);
	thaw_gl_buffer_destroy(&small);
	thaw_gl_buffer_destroy(&small); /* zeroed: a no-op */
	thaw_gl_buffer_destroy(NULL);

	scene_full(&s);
	mesh_full(&m);
	CHECK(upload(gl, &m, &vb, &nb) == 0);
	CHECK(thaw_trace_gl_create(gl, &s, &t, &err) == THAW_OK);
	struct thaw_trace_frame f = fx_frame(&m);
	f.verts = &nb; /* far too small for the soup */
	f.nodes = &nb;
	CHECK(thaw_trace_gl_render(t, &f, rgb, &err) == THAW_ERR_RANGE);
	f.verts = &vb;
	f.node_count = 0;
	CHECK(thaw_trace_gl_render(t, &f, rgb, &err) == THAW_ERR_RANGE);
	/* water: a sphere buffer too small, a node count that does not fit,
	 * no sphere buffers at all */
	struct fx_water w = {0};
	struct thaw_gl_buffer sb = {0}, snb = {0};
	water_50(&w);
	CHECK(upload_water(gl, &w, &sb, &snb) == 0);
	f = fx_frame(&m);
	f.verts = &vb;
	f.nodes = &nb;
	fx_add_water(&f, &w);
	f.spheres = &sb;
	f.sphere_nodes = &sb; /* 800 bytes where 49 nodes need 1568 */
	CHECK(thaw_trace_gl_render(t, &f, rgb, &err) == THAW_ERR_RANGE);
	f.sphere_nodes = &snb;
	f.sphere_node_count = w.count;
	CHECK(thaw_trace_gl_render(t, &f, rgb, &err) == THAW_ERR_RANGE);
	f.sphere_node_count = w.node_count;
	f.spheres = NULL;
	CHECK(thaw_trace_gl_render(t, &f, rgb, &err) == THAW_ERR_RANGE);
	thaw_gl_buffer_destroy(&sb);
	thaw_gl_buffer_destroy(&snb);
	fx_water_free(&w);
	thaw_trace_gl_destroy(t);
	thaw_trace_gl_destroy(NULL);

	/* a shader that does not compile: THAW_ERR_BUILD, log on stderr */
	char dir[] = "/tmp/thaw-trace-XXXXXX", path[64];
	if (mkdtemp(dir)) {
		snprintf(path, sizeof(path), "%s/trace.comp", dir);
		FILE *fp = fopen(path, "w");
		if (fp) {
			fputs("void main() { this is not GLSL; }\n", fp);
			fclose(fp);
			setenv("THAW_SHADER_DIR", dir, 1);
			t = NULL;
			CHECK(thaw_trace_gl_create(gl, &s, &t, &err) == THAW_ERR_BUILD);
			CHECK(t == NULL);
			unsetenv("THAW_SHADER_DIR");
			remove(path);
		}
		rmdir(dir);
	}
	thaw_gl_buffer_destroy(&vb);
	thaw_gl_buffer_destroy(&nb);
	fx_mesh_free(&m);
}

/* Process CPU time, all threads (llvmpipe's included): steadier than wall
 * time on a shared machine. */
static double cpu_ms(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
	return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

/* One frame of f on t: GL wall time (median of RUNS after a warm-up that
 * also compiles the water variant when f has water) and GL CPU time, then
 * one C frame; prints one line.  0 on success. */
static int bench_frame(struct thaw_trace_gl *t, const struct thaw_scene *s,
		       const struct thaw_trace_frame *f, uint8_t *a, uint8_t *b, int bw, int bh)
{
	enum { RUNS = 5 };
	struct thaw_error err = {0};
	double ms[RUNS], t0, c0, gl_cpu, ref_ms, ref_cpu;

	t0 = thaw_now_ms();
	if (thaw_trace_gl_render(t, f, a, &err))
		return thaw_error_print(&err, stderr), 1;
	double first_ms = thaw_now_ms() - t0;
	c0 = cpu_ms();
	for (int i = 0; i < RUNS; i++) {
		t0 = thaw_now_ms();
		if (thaw_trace_gl_render(t, f, a, &err))
			return 1;
		ms[i] = thaw_now_ms() - t0;
	}
	gl_cpu = (cpu_ms() - c0) / RUNS;
	for (int i = 1; i < RUNS; i++) /* insertion sort for the median */
		for (int j = i; j > 0 && ms[j] < ms[j - 1]; j--) {
			double x = ms[j];
			ms[j] = ms[j - 1];
			ms[j - 1] = x;
		}
	t0 = thaw_now_ms();
	c0 = cpu_ms();
	if (thaw_trace_ref_render(s, f, b, &err))
		return 1;
	ref_ms = thaw_now_ms() - t0;
	ref_cpu = cpu_ms() - c0;
	struct diff d = compare(a, b, bw, bh);
	printf("%6u %9.1f %8.1f %9.1f %8.1f %8.1f %9.1f   max %d, mean %.4f, %d over %d\n",
	       f->sphere_count, ms[RUNS / 2], ms[0], gl_cpu, ref_ms, ref_cpu, first_ms, d.max,
	       d.mean, d.outliers, FUZZ);
	return 0;
}

/* 320x240, a 10k-triangle sphere (100 slices x 51 stacks), clear ice over
 * the floor, in a puddle of 0, 1k and 10k water spheres of 2-4 cm (the
 * bvh stage's LBVH over them): GL frame time (median of 5 after a warm-up)
 * vs one C frame. */
static int bench(struct thaw_gl *gl)
{
	enum { BW = 320, BH = 240 };
	static const uint32_t counts[] = {0, 1000, 10000};
	struct thaw_scene s;
	struct fx_mesh m = {0};
	struct thaw_gl_buffer vb = {0}, nb = {0};
	struct thaw_trace_gl *t = NULL;
	struct thaw_error err = {0};
	uint8_t *a = malloc(BW * BH * 3), *b = malloc(BW * BH * 3);
	double t0;
	int rc = 0;

	fx_scene(&s, BW, BH);
	s.floor.enabled = 1;
	s.render.ice_transparency = 0.3f;
	fx_sphere(&m, (float[3]){0, 0.5f, 0}, 0.5f, 100, 51);
	t0 = thaw_now_ms();
	fx_build_bvh(&m);
	fprintf(stderr, "bench: %u triangles, %u nodes (test BVH built in %.1f ms)\n", m.tri_count,
		m.node_count, thaw_now_ms() - t0);
	if (!a || !b || upload(gl, &m, &vb, &nb) || thaw_trace_gl_create(gl, &s, &t, &err))
		return 1;
	printf("trace %dx%d, %u triangles; ms per frame (GL: median and min of 5; CPU: all "
	       "threads)\n",
	       BW, BH, m.tri_count);
	printf("%6s %9s %8s %9s %8s %8s %9s   GL vs C\n", "water", "GL wall", "GL min", "GL CPU",
	       "C wall", "C CPU", "GL first");
	for (size_t k = 0; k < sizeof(counts) / sizeof(counts[0]) && !rc; k++) {
		struct fx_water w = {0};
		struct thaw_gl_buffer sb = {0}, snb = {0};
		struct thaw_trace_frame f = fx_frame(&m);
		f.verts = &vb;
		f.nodes = &nb;
		if (counts[k]) {
			fx_scatter(&w, counts[k], (float[3]){-1.2f, 0.0f, -1.2f},
				   (float[3]){1.2f, 0.06f, 1.2f}, 0.02f, 0.04f,
				   0x9e3779b97f4a7c15ull);
			t0 = thaw_now_ms();
			fx_build_water(&w);
			fprintf(stderr, "bench: %u spheres, LBVH (C) in %.1f ms\n", w.count,
				thaw_now_ms() - t0);
			if (upload_water(gl, &w, &sb, &snb))
				rc = 1;
			fx_add_water(&f, &w);
			f.spheres = &sb;
			f.sphere_nodes = &snb;
		}
		if (!rc)
			rc = bench_frame(t, &s, &f, a, b, BW, BH);
		thaw_gl_buffer_destroy(&sb);
		thaw_gl_buffer_destroy(&snb);
		fx_water_free(&w);
	}
	thaw_trace_gl_destroy(t);
	thaw_gl_buffer_destroy(&vb);
	thaw_gl_buffer_destroy(&nb);
	fx_mesh_free(&m);
	free(a);
	free(b);
	return rc;
}

/* Median of n wall times (sorts ms). */
static double median_ms(double *ms, int n)
{
	for (int i = 1; i < n; i++)
		for (int j = i; j > 0 && ms[j] < ms[j - 1]; j--) {
			double x = ms[j];
			ms[j] = ms[j - 1];
			ms[j - 1] = x;
		}
	return ms[n / 2];
}

/* --bench-metaballs: render.water = metaballs, 320x240, the 10k-triangle
 * sphere of bench() (clear ice over the floor, one light, max_depth 4) in a
 * puddle of n drops, two layers on a jittered lattice of spacing 3 cm
 * (r_eq = 0.62 dx, the SPH spacing's ball) around its foot: GL (median of
 * 3 after a first frame that also builds the shader), the C twin (one
 * frame) and the CPU tracer on every core (median of 3), GL against C. */
static int bench_metaballs(struct thaw_gl *gl)
{
	enum { BW = 320, BH = 240, RUNS = 3 };
	static const uint32_t counts[] = {0, 1000, 6000};
	const float dx = 0.03f;
	struct thaw_scene s;
	struct fx_mesh m = {0};
	struct thaw_gl_buffer vb = {0}, nb = {0};
	struct thaw_trace_cpu *cpu = NULL;
	struct thaw_error err = {0};
	uint8_t *a = malloc(BW * BH * 3), *b = malloc(BW * BH * 3), *c = malloc(BW * BH * 3);
	int rc = 0;

	fx_scene(&s, BW, BH);
	s.floor.enabled = 1;
	s.render.ice_transparency = 0.3f;
	s.render.water = THAW_TRACE_WATER_METABALLS;
	fx_sphere(&m, (float[3]){0, 0.5f, 0}, 0.5f, 100, 51);
	fx_build_bvh(&m);
	if (!a || !b || !c || upload(gl, &m, &vb, &nb) ||
	    thaw_trace_cpu_create(&(struct thaw_trace_cpu_desc){0}, &cpu, &err))
		return 1;
	printf("metaballs %dx%d, %u triangles; ms per frame (GL: median of %d after the first; "
	       "C twin: one frame; CPU tracer: median of %d, all cores)\n",
	       BW, BH, m.tri_count, RUNS, RUNS);
	printf("%6s %9s %9s %9s %9s   GL vs C\n", "drops", "GL first", "GL", "C twin", "CPU");
	for (size_t k = 0; k < sizeof(counts) / sizeof(counts[0]) && !rc; k++) {
		struct fx_water w = {0};
		struct thaw_gl_buffer sb = {0}, snb = {0};
		struct thaw_trace_frame f = fx_frame(&m);
		struct thaw_trace_gl *t = NULL;
		double ms[RUNS], gl_first, gl_ms, ref_ms, cpu_med, t0;
		f.verts = &vb;
		f.nodes = &nb;
		uint32_t side = 1;
		while (2 * side * side < counts[k])
			side++;
		fx_rng = 0x9e3779b97f4a7c15ull;
		for (uint32_t i = 0; i < counts[k]; i++) {
			uint32_t layer = i / (side * side), q = i % (side * side);
			float x = ((float)(q % side) - 0.5f * (float)side) * dx;
			float z = 0.3f + ((float)(q / side) - 0.5f * (float)side) * dx;
			float y = (0.6f + (float)layer) * dx;
			fx_drop(&w, x + 0.2f * dx * (fx_rand() - 0.5f),
				y + 0.2f * dx * (fx_rand() - 0.5f),
				z + 0.2f * dx * (fx_rand() - 0.5f), 0.62f * dx);
		}
		if (w.count) {
			fx_build_water(&w);
			if (upload_water(gl, &w, &sb, &snb))
				rc = 1;
			fx_add_water(&f, &w);
			f.spheres = &sb;
			f.sphere_nodes = &snb;
		}
		if (!rc && thaw_trace_gl_create(gl, &s, &t, &err))
			rc = 1;
		t0 = thaw_now_ms();
		if (!rc && thaw_trace_gl_render(t, &f, a, &err))
			rc = 1;
		gl_first = thaw_now_ms() - t0;
		for (int i = 0; i < RUNS && !rc; i++) {
			t0 = thaw_now_ms();
			rc = thaw_trace_gl_render(t, &f, a, &err) != THAW_OK;
			ms[i] = thaw_now_ms() - t0;
		}
		gl_ms = rc ? 0.0 : median_ms(ms, RUNS);
		t0 = thaw_now_ms();
		if (!rc && thaw_trace_ref_render(&s, &f, b, &err))
			rc = 1;
		ref_ms = thaw_now_ms() - t0;
		for (int i = 0; i < RUNS && !rc; i++) {
			t0 = thaw_now_ms();
			rc = thaw_trace_cpu_render(cpu, &s, &f, c, &err) != THAW_OK;
			ms[i] = thaw_now_ms() - t0;
		}
		cpu_med = rc ? 0.0 : median_ms(ms, RUNS);
		if (rc) {
			thaw_error_print(&err, stderr);
		} else {
			struct diff d = compare(a, b, BW, BH);
			printf("%6u %9.1f %9.1f %9.1f %9.1f   max %d, mean %.4f, %d over %d; CPU "
			       "%s\n",
			       w.count, gl_first, gl_ms, ref_ms, cpu_med, d.max, d.mean, d.outliers,
			       FUZZ, memcmp(b, c, BW * BH * 3) ? "differs" : "= C twin");
		}
		fflush(stdout);
		thaw_trace_gl_destroy(t);
		thaw_gl_buffer_destroy(&sb);
		thaw_gl_buffer_destroy(&snb);
		fx_water_free(&w);
	}
	thaw_trace_cpu_destroy(cpu);
	thaw_gl_buffer_destroy(&vb);
	thaw_gl_buffer_destroy(&nb);
	fx_mesh_free(&m);
	free(a);
	free(b);
	free(c);
	return rc;
}

int main(int argc, char **argv)
{
	struct thaw_gl *gl = NULL;
	struct thaw_error err = {0};
	enum thaw_status st = thaw_gl_create(&gl, &err);

	if (st == THAW_ERR_NO_DEVICE) {
		thaw_error_print(&err, stderr);
		SKIP("no EGL / OpenGL 4.5 core context");
	}
	CHECK(st == THAW_OK);
	if (st)
		return thaw_test_done();
	fprintf(stderr, "GL: %s\n", thaw_gl_describe(gl));
	CHECK(thaw_gl_egl_display(gl) != NULL && thaw_gl_egl_context(gl) != NULL);
	if (argc > 1 && strcmp(argv[1], "--bench") == 0) {
		int rc = bench(gl);
		thaw_gl_destroy(gl);
		return rc;
	}
	if (argc > 1 && strcmp(argv[1], "--bench-metaballs") == 0) {
		int rc = bench_metaballs(gl);
		thaw_gl_destroy(gl);
		return rc;
	}
	test_compare(gl);
	test_water_compare(gl);
	test_metaball_compare(gl);
	test_dry_unchanged(gl);
	test_errors(gl);
	thaw_gl_destroy(gl);
	thaw_gl_destroy(NULL);
	return thaw_test_done();
}
