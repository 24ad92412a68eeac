/*
 * test_trace_metaball.c — water as metaballs in the host tracers
 * (render.water = metaballs, thesis 4.2-4.3): the tracer's LBVH gather
 * against thaw_metaball_hit_brute, a lone drop's disc, two drops merging,
 * a ray from inside the water, water-ice refraction by n_water / n_ice,
 * shadows through ice and water, no refraction rays from opaque ice, and no
 * metaball work without water.  All through thaw_trace_ref_ray (the C
 * twin's own trace()); the CPU tracer's images are test_trace_cpu's.
 */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "shared/metaball.h"
#include "testutil.h"
#include "thaw/trace.h"
#include "trace_fixture.h"

/* Hit distance, tracer against brute force: both clip to eps = 1e-5 of an
 * interval at most 2R = 0.28 m wide (2.8e-6 m), and the sums of Eq. 4.5
 * run in another order (LBVH leaves, not array order), a few ulp of the
 * control points that move a root by far less. */
#define GATHER_T_TOL 1e-5f
/* Rays whose hit or miss may differ: ones that graze the surface, where a
 * few-ulp change of the field's maximum along the ray decides; none seen
 * in 2000, so room for 1 in 1000. */
#define GATHER_MISMATCH_MAX 2
/* The disc's rim: hits within 0.1% inside the analytic radius, misses
 * 0.1% outside (the clip's eps is 1e-5 of the chord; the rest is float
 * rounding of the field near its support). */
#define RIM_REL 1e-3f
/* Directions: float normalisation and Snell's law in single precision. */
#define DIR_TOL 2e-5f
/* A shadow's share of the light, from float colours (vis is linear in the
 * colour; float rounding of the ambient and lit terms). */
#define VIS_TOL 1e-4f

static void metaball_scene(struct thaw_scene *s)
{
	fx_scene(s, 64, 48);
	s->render.water = THAW_TRACE_WATER_METABALLS;
	s->render.max_depth = 4;
	s->render.ice_transparency = 0.3f;
	s->light_count = 0; /* no shadow rays unless a test adds a light */
}

static struct thaw_trace_ray_log lg;

/* The first segment of the ray o + t d: its end and t (0 for the sky). */
static int probe(const struct thaw_scene *s, const struct thaw_trace_frame *f, const float o[3],
		 const float d[3], float *t, float rgb[3])
{
	struct thaw_error err = {0};
	float col[3];
	CHECK_OK(thaw_trace_ref_ray(s, f, o, d, rgb ? rgb : col, &lg, &err));
	if (t)
		*t = lg.seg[0].t;
	return lg.seg[0].end;
}

static void test_gather_vs_brute(void)
{
	struct thaw_scene s;
	metaball_scene(&s);
	s.render.max_depth = 0;
	struct fx_water w = {0};
	fx_scatter(&w, 300, (float[3]){-0.3f, 0.2f, -0.3f}, (float[3]){0.3f, 0.8f, 0.3f}, 0.03f,
		   0.08f, 0x9e3779b97f4a7c15ull);
	fx_build_water(&w);
	struct thaw_trace_frame f = {0};
	fx_add_water(&f, &w);
	float *centre = malloc(3 * sizeof(float) * w.count);
	float *radius = malloc(sizeof(float) * w.count), *q = malloc(sizeof(float) * w.count);
	for (uint32_t i = 0; i < w.count; i++) {
		memcpy(centre + 3 * i, w.s + 4 * i, 3 * sizeof(float));
		radius[i] = THAW_METABALL_R_PER_REQ * w.s[4 * i + 3];
		q[i] = THAW_METABALL_Q;
	}
	int hits = 0, mismatch = 0, inside = 0;
	float worst = 0.0f;
	fx_rng = 12345;
	for (int k = 0; k < 2000; k++) {
		float o[3], d[3];
		if (k % 4 == 3) { /* from a ball's centre: starts inside the water */
			uint32_t b = (uint32_t)(fx_rand() * (float)w.count);
			memcpy(o, w.s + 4 * b, sizeof(o));
			for (int a = 0; a < 3; a++)
				d[a] = fx_rand() - 0.5f;
		} else { /* from 1.5 m away at the cluster */
			float u = 6.2831853f * fx_rand(), v = fx_rand() - 0.5f;
			fx_set3(o, 1.5f * cosf(u), 0.5f + v, 1.5f * sinf(u));
			for (int a = 0; a < 3; a++)
				d[a] = 0.9f * (fx_rand() - 0.5f) - o[a] + (a == 1 ? 0.5f : 0.0f);
		}
		float n = sqrtf(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
		for (int a = 0; a < 3; a++)
			d[a] /= n;
		float t;
		int end = probe(&s, &f, o, d, &t, NULL);
		struct thaw_metaball_hit h;
		int bh = thaw_metaball_hit_brute(centre, radius, q, w.count,
						 thaw_f3_make(o[0], o[1], o[2]),
						 thaw_f3_make(d[0], d[1], d[2]), 0.0f, 1e30f,
						 (struct thaw_metaball_params){0}, &h);
		if ((end == THAW_TRACE_END_WATER) != bh) {
			mismatch++;
			continue;
		}
		if (bh) {
			hits++;
			inside += (h.flags & THAW_METABALL_EXIT) != 0;
			worst = fmaxf(worst, fabsf(t - h.t));
		}
	}
	fprintf(stderr,
		"gather vs brute: %d hits (%d from inside), %d mismatches, worst |dt| %g m\n", hits,
		inside, mismatch, (double)worst);
	CHECK(hits > 1000 && hits < 1900 && inside > 300);
	CHECK(mismatch <= GATHER_MISMATCH_MAX);
	CHECK(worst <= GATHER_T_TOL);
	free(centre);
	free(radius);
	free(q);
	fx_water_free(&w);
}

/* Rays from the camera at (0, 0.5, 3) passing at distance b of the point c
 * (in the plane z = 0, at angle u about c). */
static void ray_past(const float c[3], float b, float u, float o[3], float d[3])
{
	fx_set3(o, 0.0f, 0.5f, 3.0f);
	/* the target point's offset from c, perpendicular to the line: aim at
	 * c + b' (cos u, sin u, 0) with b' such that the line passes at b */
	float L = 3.0f;
	float bp = b * L / sqrtf(L * L - b * b); /* distance in the plane z = 0 */
	float tgt[3] = {c[0] + bp * cosf(u), c[1] + bp * sinf(u), c[2]};
	float n = 0.0f;
	for (int a = 0; a < 3; a++) {
		d[a] = tgt[a] - o[a];
		n += d[a] * d[a];
	}
	for (int a = 0; a < 3; a++)
		d[a] /= sqrtf(n);
}

static void test_lone_drop_disc(void)
{
	struct thaw_scene s;
	metaball_scene(&s);
	s.render.max_depth = 0;
	struct fx_water w = {0};
	const float r = 0.05f, c[3] = {0.0f, 0.5f, 0.0f};
	fx_drop(&w, c[0], c[1], c[2], r);
	fx_build_water(&w);
	struct thaw_trace_frame f = {0};
	fx_add_water(&f, &w);
	int in = 0, out = 0;
	for (int k = 0; k < 64; k++) {
		float u = 6.2831853f * (float)k / 64.0f, o[3], d[3];
		ray_past(c, r * (1.0f - RIM_REL), u, o, d);
		in += probe(&s, &f, o, d, NULL, NULL) == THAW_TRACE_END_WATER;
		ray_past(c, r * (1.0f + RIM_REL), u, o, d);
		out += probe(&s, &f, o, d, NULL, NULL) == THAW_TRACE_END_SKY;
	}
	fprintf(stderr, "lone drop: %d/64 hit inside the rim, %d/64 miss outside\n", in, out);
	CHECK(in == 64 && out == 64);
	/* through the centre: the front of the sphere of radius r_eq */
	float o[3], d[3], t;
	ray_past(c, 0.0f, 0.0f, o, d);
	CHECK(probe(&s, &f, o, d, &t, NULL) == THAW_TRACE_END_WATER);
	CHECK_NEAR(t, 3.0f - r, 1e-5f);
	fx_water_free(&w);
}

static void test_two_drops_merge(void)
{
	struct thaw_scene s;
	metaball_scene(&s);
	s.render.max_depth = 0;
	struct fx_water w = {0};
	const float r = 0.05f;
	/* 2.2 r apart: two spheres of radius r leave a gap of 0.2 r, the
	 * metaballs merge (they join up to 2.39 r apart, docs/metaball.md) */
	fx_drop(&w, -1.1f * r, 0.5f, 0.0f, r);
	fx_drop(&w, 1.1f * r, 0.5f, 0.0f, r);
	fx_build_water(&w);
	struct thaw_trace_frame f = {0};
	fx_add_water(&f, &w);
	int gap_mb = 0, gap_sph = 0;
	for (int k = 0; k <= 40; k++) {
		float x = -1.1f * r + 2.2f * r * (float)k / 40.0f;
		float o[3] = {0.0f, 0.5f, 3.0f}, d[3] = {x, 0.0f, -3.0f};
		float n = sqrtf(x * x + 9.0f);
		d[0] /= n;
		d[2] /= n;
		s.render.water = THAW_TRACE_WATER_METABALLS;
		gap_mb += probe(&s, &f, o, d, NULL, NULL) != THAW_TRACE_END_WATER;
		s.render.water = THAW_TRACE_WATER_SPHERES;
		gap_sph += probe(&s, &f, o, d, NULL, NULL) != THAW_TRACE_END_WATER;
	}
	fprintf(stderr, "two drops 2.2 r apart: %d gap rays as metaballs, %d as spheres\n", gap_mb,
		gap_sph);
	CHECK(gap_mb == 0);
	CHECK(gap_sph > 0);
	fx_water_free(&w);
}

static void test_from_inside(void)
{
	struct thaw_scene s;
	metaball_scene(&s);
	struct fx_water w = {0};
	const float r = 0.05f;
	fx_drop(&w, 0.0f, 0.5f, 0.0f, r);
	fx_build_water(&w);
	struct thaw_trace_frame f = {0};
	fx_add_water(&f, &w);
	/* from the centre outwards: it exits at r and refracts straight on */
	float o[3] = {0.0f, 0.5f, 0.0f}, d[3] = {1.0f, 0.0f, 0.0f}, t;
	CHECK(probe(&s, &f, o, d, &t, NULL) == THAW_TRACE_END_WATER);
	CHECK_NEAR(t, r, 1e-5f);
	int refr = -1;
	for (int i = 1; i < lg.n; i++)
		if (lg.seg[i].parent == 0 && lg.seg[i].kind == THAW_TRACE_SEG_REFRACTED)
			refr = i;
	CHECK(refr > 0);
	if (refr > 0)
		CHECK(fabsf(lg.seg[refr].d[0] - 1.0f) < DIR_TOL);
	/* at 0.85 r off the centre: sin = 0.85 > 1 / 1.33, total internal
	 * reflection, no refracted child */
	float o2[3] = {-0.5f * r, 0.5f + 0.85f * r, 0.0f};
	CHECK(probe(&s, &f, o2, d, &t, NULL) == THAW_TRACE_END_WATER);
	int n_refr = 0, n_refl = 0;
	for (int i = 1; i < lg.n; i++) {
		n_refr += lg.seg[i].parent == 0 && lg.seg[i].kind == THAW_TRACE_SEG_REFRACTED;
		n_refl += lg.seg[i].parent == 0 && lg.seg[i].kind == THAW_TRACE_SEG_REFLECTED;
	}
	CHECK(n_refr == 0 && n_refl == 1);
	fx_water_free(&w);
}

/* A wide slab of clear ice, top face y = 0.5, with a large drop sitting
 * half in it: its top face is a flat water-ice interface under the drop. */
static void test_water_ice_snell(void)
{
	struct thaw_scene s;
	metaball_scene(&s);
	struct fx_mesh m = {0};
	fx_box(&m, (float[3]){0.0f, 0.25f, 0.0f}, (float[3]){2.0f, 0.5f, 2.0f}, 0.0f);
	fx_build_bvh(&m);
	struct thaw_trace_frame f = fx_frame(&m);
	struct fx_water w = {0};
	fx_drop(&w, 0.0f, 0.5f, 0.0f, 0.2f);
	fx_build_water(&w);
	fx_add_water(&f, &w);
	const float th = 0.5235988f; /* 30 degrees from the normal */
	float o[3] = {0.0f, 0.6f, 0.0f}, d[3] = {sinf(th), -cosf(th), 0.0f}, t;
	CHECK(probe(&s, &f, o, d, &t, NULL) == THAW_TRACE_END_ICE);
	CHECK_NEAR(t, 0.1f / cosf(th), 1e-5f);
	int refr = -1;
	for (int i = 1; i < lg.n; i++)
		if (lg.seg[i].parent == 0 && lg.seg[i].kind == THAW_TRACE_SEG_REFRACTED)
			refr = i;
	CHECK(refr > 0);
	if (refr > 0) {
		float sin_phi = s.render.ior_water / s.render.ior_ice * sinf(th);
		fprintf(stderr,
			"water->ice at 30 deg: sin phi %.6f, Snell n_w/n_i %.6f, n_air/n_i %.6f\n",
			(double)lg.seg[refr].d[0], (double)sin_phi,
			(double)(sinf(th) / s.render.ior_ice));
		CHECK(fabsf(lg.seg[refr].d[0] - sin_phi) < DIR_TOL);
		CHECK(fabsf(lg.seg[refr].d[1] + sqrtf(1.0f - sin_phi * sin_phi)) < DIR_TOL);
		/* inside the ice the drop's surface (which runs on below the top
		 * face) is not looked for: the ray next meets the ice's floor */
		CHECK(lg.seg[refr].end == THAW_TRACE_END_ICE);
		CHECK_NEAR(lg.seg[refr].t, 0.5f / sqrtf(1.0f - sin_phi * sin_phi), 1e-3f);
	}
	/* The same face from air (no drop there): Snell with 1 / n_ice. */
	float o2[3] = {0.8f, 0.6f, 0.8f};
	CHECK(probe(&s, &f, o2, d, &t, NULL) == THAW_TRACE_END_ICE);
	for (int i = 1; i < lg.n; i++)
		if (lg.seg[i].parent == 0 && lg.seg[i].kind == THAW_TRACE_SEG_REFRACTED)
			CHECK(fabsf(lg.seg[i].d[0] - sinf(th) / s.render.ior_ice) < DIR_TOL);
	/* Opaque ice casts no refraction rays, with water on it or not. */
	s.render.ice_transparency = 1.0f;
	for (int k = 0; k < 2; k++) {
		CHECK(probe(&s, &f, k ? o2 : o, d, &t, NULL) == THAW_TRACE_END_ICE);
		for (int i = 1; i < lg.n; i++)
			CHECK(!(lg.seg[i].kind == THAW_TRACE_SEG_REFRACTED &&
				lg.seg[lg.seg[i].parent].end == THAW_TRACE_END_ICE));
	}
	fx_water_free(&w);
	fx_mesh_free(&m);
}

/* The light a floor point straight under a light at (0, 3, 0) gets through
 * what lies between, as a share vis of the unshadowed light. */
static float floor_vis(struct thaw_scene *s, const struct thaw_trace_frame *f)
{
	float o[3] = {0.01f, 0.05f, 0.01f}, d[3] = {0.0f, -1.0f, 0.0f}, c[3], c0[3], camb[3];
	struct thaw_trace_frame dry = {0};
	float alpha = s->render.ice_transparency;
	CHECK(probe(s, f, o, d, NULL, c) == THAW_TRACE_END_FLOOR);
	probe(s, &dry, o, d, NULL, c0);
	/* full shadow: an opaque box in the way */
	struct fx_mesh m = {0};
	fx_box(&m, (float[3]){0.0f, 2.0f, 0.0f}, (float[3]){0.5f, 0.1f, 0.5f}, 0.0f);
	fx_build_bvh(&m);
	struct thaw_trace_frame opaque = fx_frame(&m);
	s->render.ice_transparency = 1.0f;
	probe(s, &opaque, o, d, NULL, camb);
	s->render.ice_transparency = alpha;
	fx_mesh_free(&m);
	return (c[0] - camb[0]) / (c0[0] - camb[0]);
}

static void test_shadows(void)
{
	struct thaw_scene s;
	metaball_scene(&s);
	s.floor.enabled = 1;
	s.render.max_depth = 0;
	s.light_count = 1;
	fx_set3(s.lights[0].position, 0.0f, 3.0f, 0.0f);
	const float t_ice = 1.0f - s.render.ice_transparency, t_water = 0.9f;
	/* ice: one slab, then two stacked slabs */
	struct fx_mesh m = {0};
	fx_box(&m, (float[3]){0.0f, 1.0f, 0.0f}, (float[3]){0.5f, 0.1f, 0.5f}, 0.0f);
	fx_build_bvh(&m);
	struct thaw_trace_frame f = fx_frame(&m);
	float v1 = floor_vis(&s, &f);
	fx_box(&m, (float[3]){0.0f, 1.5f, 0.0f}, (float[3]){0.5f, 0.1f, 0.5f}, 0.0f);
	fx_build_bvh(&m);
	f = fx_frame(&m);
	float v2 = floor_vis(&s, &f);
	/* water: one drop, then two drops apart on the same line */
	struct fx_water w = {0};
	fx_drop(&w, 0.0f, 0.5f, 0.0f, 0.05f);
	fx_build_water(&w);
	struct thaw_trace_frame fw = {0};
	fx_add_water(&fw, &w);
	float w1 = floor_vis(&s, &fw);
	fx_drop(&w, 0.0f, 0.8f, 0.0f, 0.05f);
	fx_build_water(&w);
	fx_add_water(&fw, &w);
	float w2 = floor_vis(&s, &fw);
	/* both: the two slabs and the two drops */
	fx_add_water(&f, &w);
	float both = floor_vis(&s, &f);
	fprintf(stderr,
		"shadow: ice %.5f %.5f (want %.5f %.5f), water %.5f %.5f (want %.5f %.5f), both "
		"%.5f\n",
		(double)v1, (double)v2, (double)t_ice, (double)(t_ice * t_ice), (double)w1,
		(double)w2, (double)t_water, (double)(t_water * t_water), (double)both);
	CHECK(fabsf(v1 - t_ice) < VIS_TOL);
	CHECK(fabsf(v2 - t_ice * t_ice) < VIS_TOL);
	CHECK(fabsf(w1 - t_water) < VIS_TOL);
	CHECK(fabsf(w2 - t_water * t_water) < VIS_TOL);
	CHECK(fabsf(both - t_ice * t_ice * t_water * t_water) < VIS_TOL);
	/* a floor point under a puddle: its shadow ray starts in the water */
	struct fx_water pw = {0};
	fx_drop(&pw, 0.0f, 0.02f, 0.0f, 0.05f);
	fx_build_water(&pw);
	struct thaw_trace_frame fp = {0};
	fx_add_water(&fp, &pw);
	float o[3] = {0.01f, 0.005f, 0.01f}, d[3] = {0.0f, -1.0f, 0.0f}, c[3], c0[3];
	struct thaw_trace_frame dry = {0};
	CHECK(probe(&s, &fp, o, d, NULL, c) == THAW_TRACE_END_FLOOR);
	probe(&s, &dry, o, d, NULL, c0);
	CHECK(c[0] < c0[0]);
	fx_water_free(&pw);
	fx_water_free(&w);
	fx_mesh_free(&m);
}

/* No water, no metaball work; water, some (the CPU tracer's counter). */
static void test_counter(void)
{
	struct thaw_scene s;
	metaball_scene(&s);
	s.light_count = 1;
	struct fx_mesh m = {0};
	fx_mesh_full(&m);
	struct thaw_trace_frame f = fx_frame(&m);
	struct thaw_trace_cpu *t;
	struct thaw_error err = {0};
	uint8_t *rgb = malloc(3 * 64 * 48);
	struct thaw_trace_cpu_stats st;
	CHECK_OK(thaw_trace_cpu_create(&(struct thaw_trace_cpu_desc){.threads = 2}, &t, &err));
	CHECK_OK(thaw_trace_cpu_render(t, &s, &f, rgb, &err));
	thaw_trace_cpu_stats(t, &st);
	CHECK(st.metaball_queries == 0 && st.rays[THAW_TRACE_RAY_PRIMARY] == 64 * 48);
	struct fx_water w = {0};
	fx_drop(&w, 0.0f, 0.5f, 0.5f, 0.1f);
	fx_build_water(&w);
	fx_add_water(&f, &w);
	CHECK_OK(thaw_trace_cpu_render(t, &s, &f, rgb, &err));
	thaw_trace_cpu_stats(t, &st);
	fprintf(stderr, "metaball queries: %llu with one drop\n",
		(unsigned long long)st.metaball_queries);
	CHECK(st.metaball_queries >= 64 * 48);
	thaw_trace_cpu_destroy(t);
	free(rgb);
	fx_water_free(&w);
	fx_mesh_free(&m);
}

int main(void)
{
	test_gather_vs_brute();
	test_lone_drop_disc();
	test_two_drops_merge();
	test_from_inside();
	test_water_ice_snell();
	test_shadows();
	test_counter();
	return thaw_test_done();
}
