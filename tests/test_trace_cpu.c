/*
 * test_trace_cpu.c — the CPU tracer against the C twin (suite unit): the
 * scenes of trace_gl and trace_unit (clear and opaque ice, the floor, water
 * spheres, max_depth 0 and 4, one triangle, no mesh, a 10k-triangle sphere
 * at 320x240), the image independent of the thread count and of the
 * instruction set, and the inputs at the edges (0 and 1 triangles, a 1x1
 * image, refused sizes and counts).
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"
#include "thaw/trace.h"
#include "trace_fixture.h"

#define W 64
#define H 48

/* In 8-bit steps, per channel.  The CPU tracer runs the twin's own shading
 * code (cl/shared/trace_ray.h) and tests each box and triangle with the
 * twin's float operations in the twin's order, lane by lane, without FMA;
 * only the order in which the trees are walked differs.  Two triangles hit
 * at exactly the same t (a ray through a shared edge) could then be taken
 * the other way round, so a pixel may differ there; none of these scenes
 * has such a ray, and the images are byte for byte equal: MAX_DIFF 0 and
 * no differing pixel. */
#define MAX_DIFF   0
#define MAX_PIXELS 0

static int threads_of[] = {1, 2, 7};

static int count_diff(const uint8_t *a, const uint8_t *b, size_t px, int *max)
{
	int n = 0;
	*max = 0;
	for (size_t i = 0; i < px; i++) {
		int worst = 0;
		for (int ch = 0; ch < 3; ch++) {
			int e = abs((int)a[3 * i + ch] - (int)b[3 * i + ch]);
			worst = e > worst ? e : worst;
		}
		*max = worst > *max ? worst : *max;
		n += worst > 0;
	}
	return n;
}

/* The twin's image against the CPU tracer's at 1, 2 and 7 threads (the
 * three identical byte for byte) and on the portable code. */
static void check_same(const struct thaw_scene *s, const struct thaw_trace_frame *f,
		       const char *what)
{
	size_t px = (size_t)s->render.width * s->render.height;
	uint8_t *ref = malloc(3 * px), *cpu = malloc(3 * px), *other = malloc(3 * px);
	struct thaw_error err = {0};
	struct thaw_trace_cpu *t = NULL;
	CHECK(ref && cpu && other);
	CHECK(thaw_trace_ref_render(s, f, ref, &err) == THAW_OK);
	for (int k = 0; k < 3; k++) {
		CHECK(thaw_trace_cpu_create(&(struct thaw_trace_cpu_desc){.threads = threads_of[k]},
					    &t, &err) == THAW_OK);
		uint8_t *out = k == 0 ? cpu : other;
		memset(out, 0xab, 3 * px);
		CHECK(thaw_trace_cpu_render(t, s, f, out, &err) == THAW_OK);
		if (k == 0) {
			int max, n = count_diff(ref, cpu, px, &max);
			fprintf(stderr, "%-44s %dx%d: %d pixels differ, max %d\n", what,
				s->render.width, s->render.height, n, max);
			CHECK(n <= MAX_PIXELS);
			CHECK(max <= MAX_DIFF);
		} else {
			CHECK(memcmp(cpu, other, 3 * px) == 0);
		}
		thaw_trace_cpu_destroy(t);
	}
	CHECK(thaw_trace_cpu_create(&(struct thaw_trace_cpu_desc){.threads = 2, .portable = 1}, &t,
				    &err) == THAW_OK);
	CHECK(thaw_trace_cpu_render(t, s, f, other, &err) == THAW_OK);
	CHECK(memcmp(cpu, other, 3 * px) == 0);
	thaw_trace_cpu_destroy(t);
	free(ref);
	free(cpu);
	free(other);
}

static void water_50(struct fx_water *w)
{
	fx_scatter(w, 50, (float[3]){-0.9f, 0.02f, -0.6f}, (float[3]){0.9f, 0.6f, 0.9f}, 0.03f,
		   0.08f, 0x2545f4914f6cdd1dull);
	fx_build_water(w);
}

static void test_scenes(void)
{
	struct thaw_scene s;
	struct fx_mesh m = {0};
	fx_scene_full(&s, W, H);
	fx_mesh_full(&m);
	struct thaw_trace_frame f = fx_frame(&m);
	check_same(&s, &f, "full (refraction, reflection, floor, shadows)");
	s.render.ice_transparency = 1.0f;
	check_same(&s, &f, "opaque");
	s.floor.enabled = 0;
	s.render.max_depth = 0;
	check_same(&s, &f, "no floor, depth 0");
	fx_scene_full(&s, W, H);
	s.render.max_depth = 0;
	check_same(&s, &f, "clear, floor, depth 0");

	struct fx_water w = {0};
	water_50(&w);
	fx_scene_full(&s, W, H);
	fx_add_water(&f, &w);
	check_same(&s, &f, "water: ice + floor + 50 spheres");
	s.render.ice_transparency = 1.0f;
	check_same(&s, &f, "water, opaque ice");
	s.floor.enabled = 0;
	s.render.max_depth = 0;
	check_same(&s, &f, "water, no floor, depth 0");
	fx_scene_full(&s, W, H);
	struct thaw_trace_frame only = {0};
	fx_add_water(&only, &w);
	check_same(&s, &only, "water, no mesh");
	/* render.water = metaballs (thesis 4.2-4.3): the same scenes */
	s.render.water = THAW_TRACE_WATER_METABALLS;
	check_same(&s, &only, "metaballs, no mesh");
	check_same(&s, &f, "metaballs: ice + floor + 50 drops");
	s.render.ice_transparency = 1.0f;
	check_same(&s, &f, "metaballs, opaque ice");
	fx_scene_full(&s, W, H);
	s.render.water = THAW_TRACE_WATER_METABALLS;

	/* one triangle: a single node whose children are both ~0 */
	struct fx_mesh one = {0};
	fx_tri(&one, (struct fx_vert){{-0.6f, 0.1f, 0}, {0, 0, 1}},
	       (struct fx_vert){{0.6f, 0.1f, 0}, {0, 0, 1}},
	       (struct fx_vert){{0, 0.9f, 0.2f}, {0, 0.2f, 1}});
	fx_build_bvh(&one);
	f = fx_frame(&one);
	check_same(&s, &f, "one triangle");
	struct thaw_trace_frame empty = {0};
	check_same(&s, &empty, "no mesh");

	/* 10k triangles (trace_frame's sphere) and the 1k-drop puddle, 320x240 */
	struct fx_mesh big = {0};
	fx_sphere(&big, (float[3]){0, 0.5f, 0}, 0.5f, 100, 51);
	fx_build_bvh(&big);
	fx_scene_full(&s, 320, 240);
	f = fx_frame(&big);
	check_same(&s, &f, "10k-triangle sphere");
	struct fx_water puddle = {0};
	fx_scatter(&puddle, 1000, (float[3]){-1.2f, 0.0f, -1.2f}, (float[3]){1.2f, 0.06f, 1.2f},
		   0.02f, 0.04f, 0x9e3779b97f4a7c15ull);
	fx_build_water(&puddle);
	fx_add_water(&f, &puddle);
	check_same(&s, &f, "10k-triangle sphere, 1k drops");
	s.render.water = THAW_TRACE_WATER_METABALLS;
	check_same(&s, &f, "10k-triangle sphere, 1k metaballs");

	/* a 1x1 image */
	fx_scene_full(&s, 1, 1);
	f = fx_frame(&m);
	check_same(&s, &f, "1x1");

	fx_water_free(&puddle);
	fx_mesh_free(&big);
	fx_mesh_free(&one);
	fx_water_free(&w);
	fx_mesh_free(&m);
}

/* The bvh stage's own LBVH (what the pipeline hands the tracer), not the
 * fixture's median split. */
static void test_lbvh(void)
{
	struct thaw_scene s;
	struct fx_mesh m = {0};
	struct thaw_error err = {0};
	fx_scene_full(&s, 160, 120);
	fx_sphere(&m, (float[3]){0.35f, 0.4f, 0.1f}, 0.4f, 60, 30);
	fx_box(&m, (float[3]){-0.5f, 0.3f, -0.2f}, (float[3]){0.5f, 0.6f, 0.5f}, 0.3f);
	uint32_t nn = thaw_bvh_node_count(m.tri_count);
	struct thaw_bvh_node *nodes = calloc(nn, sizeof(*nodes));
	CHECK(nodes && thaw_bvh_build_ref(m.v, m.tri_count, (float[3]){-1, -1, -1},
					  (float[3]){1, 1, 1}, nodes, &err) == THAW_OK);
	struct thaw_trace_frame f = {
		.verts_host = m.v, .nodes_host = nodes, .tri_count = m.tri_count, .node_count = nn};
	check_same(&s, &f, "LBVH of the bvh stage");
	free(nodes);
	fx_mesh_free(&m);
}

static void test_errors(void)
{
	struct thaw_scene s;
	struct fx_mesh m = {0};
	struct thaw_error err = {0};
	struct thaw_trace_cpu *t = NULL;
	static uint8_t rgb[W * H * 3];

	CHECK(thaw_trace_cpu_create(&(struct thaw_trace_cpu_desc){.threads = -1}, &t, &err) ==
	      THAW_ERR_RANGE);
	CHECK(thaw_trace_cpu_create(&(struct thaw_trace_cpu_desc){.threads = 257}, &t, &err) ==
	      THAW_ERR_RANGE);
	CHECK(t == NULL);
	CHECK(thaw_trace_cpu_create(NULL, NULL, &err) == THAW_ERR_USAGE);
	CHECK(thaw_trace_cpu_create(NULL, &t, &err) == THAW_OK);
	struct thaw_trace_cpu_stats st;
	thaw_trace_cpu_stats(t, &st);
	CHECK(st.rays[THAW_TRACE_RAY_PRIMARY] == 0);
	CHECK(st.threads >= 1 && st.isa != NULL);

	fx_scene_full(&s, W, H);
	fx_mesh_full(&m);
	struct thaw_trace_frame f = fx_frame(&m);
	CHECK(thaw_trace_cpu_render(NULL, &s, &f, rgb, &err) == THAW_ERR_USAGE);
	CHECK(thaw_trace_cpu_render(t, &s, &f, NULL, &err) == THAW_ERR_USAGE);
	f.node_count = 0;
	CHECK(thaw_trace_cpu_render(t, &s, &f, rgb, &err) == THAW_ERR_RANGE);
	f = fx_frame(&m);
	f.nodes_host = NULL;
	CHECK(thaw_trace_cpu_render(t, &s, &f, rgb, &err) == THAW_ERR_USAGE);
	f = fx_frame(&m);
	/* the size checks every tracer runs: one side past the limit */
	s.render.width = THAW_TRACE_MAX_SIDE + 1;
	CHECK(thaw_trace_cpu_render(t, &s, &f, rgb, &err) == THAW_ERR_RANGE);
	s.render.width = 0;
	CHECK(thaw_trace_cpu_render(t, &s, &f, rgb, &err) == THAW_ERR_RANGE);
	s.render.width = W;
	s.render.max_depth = THAW_TRACE_MAX_DEPTH + 1;
	CHECK(thaw_trace_cpu_render(t, &s, &f, rgb, &err) == THAW_ERR_RANGE);
	s.render.max_depth = 4;
	struct fx_water w = {0};
	water_50(&w);
	fx_add_water(&f, &w);
	f.sphere_node_count = w.count;
	CHECK(thaw_trace_cpu_render(t, &s, &f, rgb, &err) == THAW_ERR_RANGE);
	f.sphere_node_count = w.node_count;
	f.spheres_host = NULL;
	CHECK(thaw_trace_cpu_render(t, &s, &f, rgb, &err) == THAW_ERR_USAGE);

	/* the counts: one primary ray a pixel, shadow and secondary rays */
	f = fx_frame(&m);
	CHECK(thaw_trace_cpu_render(t, &s, &f, rgb, &err) == THAW_OK);
	thaw_trace_cpu_stats(t, &st);
	CHECK(st.rays[THAW_TRACE_RAY_PRIMARY] == W * H);
	CHECK(st.rays[THAW_TRACE_RAY_SHADOW] > 0);
	CHECK(st.rays[THAW_TRACE_RAY_SECONDARY] > 0);
	CHECK(st.wide_nodes > 0 && st.leaves > 0);
	/* a smaller frame after a larger one reuses the scratch */
	struct fx_mesh one = {0};
	fx_tri(&one, (struct fx_vert){{-0.6f, 0.1f, 0}, {0, 0, 1}},
	       (struct fx_vert){{0.6f, 0.1f, 0}, {0, 0, 1}},
	       (struct fx_vert){{0, 0.9f, 0.2f}, {0, 0.2f, 1}});
	fx_build_bvh(&one);
	f = fx_frame(&one);
	CHECK(thaw_trace_cpu_render(t, &s, &f, rgb, &err) == THAW_OK);
	thaw_trace_cpu_stats(t, &st);
	CHECK(st.wide_nodes == 1 && st.leaves == 2);
	thaw_trace_cpu_destroy(t);
	thaw_trace_cpu_destroy(NULL);
	fx_mesh_free(&one);
	fx_water_free(&w);
	fx_mesh_free(&m);
}

/* 8-bit sRGB -> linear (IEC 61966-2-1), and back with rounding. */
static double lin(int v)
{
	double c = v / 255.0;
	return c <= 0.04045 ? c / 12.92 : pow((c + 0.055) / 1.055, 2.4);
}

static int enc(double c)
{
	c = c < 0.0 ? 0.0 : c > 1.0 ? 1.0 : c;
	c = c <= 0.0031308 ? 12.92 * c : 1.055 * pow(c, 1.0 / 2.4) - 0.055;
	return (int)floor(c * 255.0 + 0.5);
}

/* Mean |difference| per channel, 8-bit levels. */
static double mean_diff(const uint8_t *a, const uint8_t *b, size_t n)
{
	double sum = 0.0;
	for (size_t i = 0; i < n; i++)
		sum += abs((int)a[i] - (int)b[i]);
	return sum / (double)n;
}

/* render.samples: the samples lie inside their pixel and are averaged in
 * linear light, so n of them approach the pixel's mean over its area.
 * Reference: the same frame at 8x the width and height, one sample at each
 * sub-pixel's centre (the pinhole maps the 8x8 sub-pixels exactly onto the
 * pixel), averaged in linear light.  16 jittered samples must be far closer
 * to it than the centre ray; the CPU tracer draws them as the twin does,
 * the same seed gives the same image and another seed another. */
static void test_samples(void)
{
	enum { SS = 8 };
	struct thaw_scene s;
	struct fx_mesh m = {0};
	struct thaw_error err = {0};
	struct thaw_trace_cpu *t = NULL;
	size_t n = 3 * (size_t)W * H;
	uint8_t *big = malloc(n * SS * SS), *ref = malloc(n), *one = malloc(n), *many = malloc(n),
		*again = malloc(n);
	CHECK(big && ref && one && many && again);
	CHECK(thaw_trace_cpu_create(NULL, &t, &err) == THAW_OK);
	fx_mesh_full(&m);
	struct thaw_trace_frame f = fx_frame(&m);

	fx_scene_full(&s, W * SS, H * SS);
	CHECK(thaw_trace_cpu_render(t, &s, &f, big, &err) == THAW_OK);
	for (int y = 0; y < H; y++)
		for (int x = 0; x < W; x++)
			for (int ch = 0; ch < 3; ch++) {
				double sum = 0.0;
				for (int j = 0; j < SS; j++)
					for (int i = 0; i < SS; i++)
						sum += lin(big[3 * ((size_t)(y * SS + j) * W * SS +
								    (size_t)(x * SS + i)) +
							       ch]);
				ref[3 * ((size_t)y * W + x) + ch] = (uint8_t)enc(sum / (SS * SS));
			}

	fx_scene_full(&s, W, H);
	CHECK(thaw_trace_cpu_render(t, &s, &f, one, &err) == THAW_OK);
	s.render.samples = 16;
	CHECK(thaw_trace_cpu_render(t, &s, &f, many, &err) == THAW_OK);
	struct thaw_trace_cpu_stats st;
	thaw_trace_cpu_stats(t, &st);
	CHECK(st.rays[THAW_TRACE_RAY_PRIMARY] == 16 * W * H);
	double e1 = mean_diff(one, ref, n), e16 = mean_diff(many, ref, n);
	fprintf(stderr,
		"samples against an %dx%d supersampled reference: 1: %.3f, 16: %.3f levels\n", SS,
		SS, e1, e16);
	CHECK(e16 < 0.35 * e1);
	CHECK(thaw_trace_cpu_render(t, &s, &f, again, &err) == THAW_OK);
	CHECK(memcmp(many, again, n) == 0);
	s.simulation.seed = 7;
	CHECK(thaw_trace_cpu_render(t, &s, &f, again, &err) == THAW_OK);
	CHECK(memcmp(many, again, n) != 0);
	CHECK(mean_diff(again, ref, n) < 0.35 * e1);

	s.render.samples = 4;
	check_same(&s, &f, "4 samples a pixel");
	s.render.samples = THAW_TRACE_MAX_SAMPLES + 1;
	CHECK(thaw_trace_cpu_render(t, &s, &f, again, &err) == THAW_ERR_RANGE);
	CHECK(!strcmp(err.key, "render.samples"));

	thaw_trace_cpu_destroy(t);
	fx_mesh_free(&m);
	free(big);
	free(ref);
	free(one);
	free(many);
	free(again);
}

int main(void)
{
	test_scenes();
	test_samples();
	test_lbvh();
	test_errors();
	if (thaw_test_failures)
		fprintf(stderr, "%d check(s) failed\n", thaw_test_failures);
	return thaw_test_failures ? 1 : 0;
}
