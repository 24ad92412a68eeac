/*
 * trace_params.h — the one parameter block both tracers read (private to
 * src/trace).
 *
 * struct thaw_trace_params is byte-for-byte the std140 uniform block Params
 * of shaders/trace.comp: only vec4/ivec4 members, so std140 adds no padding.
 * thaw_trace_gl_render uploads it as is; thaw_trace_ref_render reads the
 * same fields, so camera, lights and colours cannot drift between the two.
 */
#ifndef THAW_TRACE_PARAMS_H
#define THAW_TRACE_PARAMS_H

#include "thaw/trace.h"

/* Shading constants the scene format does not expose (docs/trace.md). */
#define THAW_TRACE_AMBIENT   0.15f /* share of the mean sky colour lighting every point */
#define THAW_TRACE_SPECULAR  0.25f /* Blinn-Phong strength, relative to the light colour */
#define THAW_TRACE_SHININESS 48.0f /* Blinn-Phong exponent */
#define THAW_TRACE_EPS	     1e-4f /* m: ray origins step off surfaces by this */
/* Water (docs/trace.md).  Its index is the scene's render.ior_water; alpha
 * (Eq. 4.7) and tint (the rgb albedo of the local term) are fixed looks:
 * nearly clear, faintly blue. */
#define THAW_TRACE_WATER_ALPHA 0.1f
#define THAW_TRACE_WATER_TINT  0.85f, 0.93f, 1.0f

struct thaw_trace_params {
	float cam_pos[4]; /* xyz: pinhole, m */
	float cam_u[4];	  /* right * tan(fov/2) * aspect */
	float cam_v[4];	  /* true up * tan(fov/2) */
	float cam_w[4];	  /* forward, unit */
	float sky_top[4]; /* rgb, linear */
	float sky_bottom[4];
	float ambient[4];   /* rgb irradiance added at every shaded point */
	float ice[4];	    /* rgb albedo; a = alpha of Eq. 4.7 (1 opaque) */
	float floor_a[4];   /* rgb albedo; w = floor height, m */
	float floor_b[4];   /* rgb second checker albedo; w = checker size, m */
	float optics[4];    /* ior_ice, min_intensity, eps (m), ior_water */
	float shade[4];	    /* specular, shininess, shadow transmission 1 - alpha (ice, water) */
	int32_t counts[4];  /* width, height, tri_count, node_count */
	int32_t flags[4];   /* max_depth, refraction on, floor on, light_count */
	float water[4];	    /* rgb albedo; a = alpha of Eq. 4.7 for water */
	int32_t wcounts[4]; /* sphere_count, sphere_node_count; GL only, render.water =
			     * metaballs: the float bits of the LBVH boxes' growth
			     * (sqrt 3 - 1) max r, and metaball_no_bvh (the C twin
			     * keeps both in struct trace_ctx, 0 here) */
	int32_t samples[4]; /* primary rays per pixel, simulation.seed's bits, 0, 0 */
	float light_pos[THAW_SCENE_MAX_LIGHTS][4];
	float light_col[THAW_SCENE_MAX_LIGHTS][4]; /* rgb = color * intensity */
};

_Static_assert(sizeof(struct thaw_trace_params) == (17 + 2 * THAW_SCENE_MAX_LIGHTS) * 16,
	       "struct thaw_trace_params must stay vec4-only to match std140");

/** Validate scene and frame counts (f may be NULL: counts 0) and fill *p.
 *  THAW_ERR_RANGE names the offending scene key. */
enum thaw_status thaw_trace_params_setup(const struct thaw_scene *s,
					 const struct thaw_trace_frame *f,
					 struct thaw_trace_params *p, struct thaw_error *err);

/** THAW_OK when node_count fits tri_count (0 -> 0, 1 -> 1, n -> n-1). */
enum thaw_status thaw_trace_check_counts(uint32_t tri_count, uint32_t node_count,
					 struct thaw_error *err);
/** The same rule for the water: sphere_node_count against sphere_count. */
enum thaw_status thaw_trace_check_sphere_counts(uint32_t sphere_count, uint32_t node_count,
						struct thaw_error *err);

struct trace_ctx; /* cl/shared/trace_ray.h */

/** What both host tracers (the C twin, the CPU tracer) run first:
 *  thaw_trace_params_setup, then THAW_ERR_USAGE for counts without host
 *  arrays; *c (cleared) reads p and f's host arrays. */
enum thaw_status thaw_trace_host_setup(const struct thaw_scene *scene,
				       const struct thaw_trace_frame *f,
				       struct thaw_trace_params *p, struct trace_ctx *c,
				       struct thaw_error *err);

#endif
