/*
 * trace_params.c — scene -> struct thaw_trace_params, shared by the GL
 * tracer and its C twin.
 */
#include "trace_params.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "shared/kfn.h"

#define PI_F 3.14159265358979f

static void put3(float dst[4], thaw_f3 v, float w)
{
	dst[0] = v.x;
	dst[1] = v.y;
	dst[2] = v.z;
	dst[3] = w;
}

static thaw_f3 get3(const float v[3])
{
	return thaw_f3_make(v[0], v[1], v[2]);
}

static enum thaw_status range(const struct thaw_scene *s, struct thaw_error *err, const char *key,
			      const char *fmt, ...) __attribute__((format(printf, 4, 5)));

static enum thaw_status range(const struct thaw_scene *s, struct thaw_error *err, const char *key,
			      const char *fmt, ...)
{
	char msg[256];
	va_list ap;

	va_start(ap, fmt);
	vsnprintf(msg, sizeof(msg), fmt, ap);
	va_end(ap);
	return thaw_error_set(err, THAW_ERR_RANGE, s->path, 0, 0, key, "%s", msg);
}

static enum thaw_status check_counts(const char *what, uint32_t count, uint32_t node_count,
				     struct thaw_error *err)
{
	uint32_t want = count > 1 ? count - 1 : count;

	if (node_count == want && count <= INT32_MAX)
		return THAW_OK;
	return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, NULL,
			      "trace: %u %s need %u BVH nodes, got %u", count, what, want,
			      node_count);
}

enum thaw_status thaw_trace_check_counts(uint32_t tri_count, uint32_t node_count,
					 struct thaw_error *err)
{
	return check_counts("triangles", tri_count, node_count, err);
}

enum thaw_status thaw_trace_check_sphere_counts(uint32_t sphere_count, uint32_t node_count,
						struct thaw_error *err)
{
	return check_counts("water spheres", sphere_count, node_count, err);
}

/* The limits are those of the scene's key table (trace.h): a scene that
 * loaded passes. */
static enum thaw_status check_scene(const struct thaw_scene *s, struct thaw_error *err)
{
	const struct thaw_scene_render *r = &s->render;
	const double ior_lo = THAW_TRACE_IOR_MIN, ior_hi = THAW_TRACE_IOR_MAX;
	const double fov_lo = THAW_TRACE_FOV_MIN, fov_hi = THAW_TRACE_FOV_MAX;

	if (r->width < 1 || r->width > THAW_TRACE_MAX_SIDE)
		return range(s, err, "render.width", "must be in [1, %d], got %d",
			     THAW_TRACE_MAX_SIDE, r->width);
	if (r->height < 1 || r->height > THAW_TRACE_MAX_SIDE)
		return range(s, err, "render.height", "must be in [1, %d], got %d",
			     THAW_TRACE_MAX_SIDE, r->height);
	/* 0 (a scene made in code and cleared) means one sample */
	if (r->samples < 0 || r->samples > THAW_TRACE_MAX_SAMPLES)
		return range(s, err, "render.samples", "must be in [1, %d], got %d",
			     THAW_TRACE_MAX_SAMPLES, r->samples);
	if (r->max_depth < 0 || r->max_depth > THAW_TRACE_MAX_DEPTH)
		return range(s, err, "render.max_depth", "must be in [0, %d], got %d",
			     THAW_TRACE_MAX_DEPTH, r->max_depth);
	if (!(r->ior_ice >= ior_lo && r->ior_ice <= ior_hi))
		return range(s, err, "render.ior_ice", "must be in [%g, %g], got %g", ior_lo,
			     ior_hi, (double)r->ior_ice);
	if (!(r->ior_water >= ior_lo && r->ior_water <= ior_hi))
		return range(s, err, "render.ior_water", "must be in [%g, %g], got %g", ior_lo,
			     ior_hi, (double)r->ior_water);
	if (!(r->ice_transparency >= 0.0f && r->ice_transparency <= 1.0f))
		return range(s, err, "render.ice_transparency", "must be in [0, 1], got %g",
			     (double)r->ice_transparency);
	if (!(r->min_intensity >= 0.0f && r->min_intensity <= 1.0f))
		return range(s, err, "render.min_intensity", "must be in [0, 1], got %g",
			     (double)r->min_intensity);
	if (!(s->camera.fov_deg >= fov_lo && s->camera.fov_deg <= fov_hi))
		return range(s, err, "camera.fov_deg", "must be in [%g, %g], got %g", fov_lo,
			     fov_hi, (double)s->camera.fov_deg);
	if (s->light_count < 0 || s->light_count > THAW_SCENE_MAX_LIGHTS)
		return range(s, err, "lights", "at most %d lights, got %d", THAW_SCENE_MAX_LIGHTS,
			     s->light_count);
	if (s->floor.enabled && !(s->floor.checker > 0.0f))
		return range(s, err, "floor.checker", "must be > 0, got %g",
			     (double)s->floor.checker);
	return THAW_OK;
}

enum thaw_status thaw_trace_params_setup(const struct thaw_scene *s,
					 const struct thaw_trace_frame *f,
					 struct thaw_trace_params *p, struct thaw_error *err)
{
	const struct thaw_scene_render *r = &s->render;
	enum thaw_status st;
	thaw_f3 pos, fwd, right, up;
	float tan_half, aspect, alpha;
	int i;

	if ((st = check_scene(s, err)))
		return st;
	if (f && (st = thaw_trace_check_counts(f->tri_count, f->node_count, err)))
		return st;
	if (f && (st = thaw_trace_check_sphere_counts(f->sphere_count, f->sphere_node_count, err)))
		return st;

	pos = get3(s->camera.position);
	fwd = thaw_f3_sub(get3(s->camera.look_at), pos);
	if (!(thaw_f3_len(fwd) > 0.0f))
		return range(s, err, "camera.look_at", "must differ from camera.position");
	fwd = thaw_f3_normalize(fwd);
	right = thaw_f3_cross(fwd, get3(s->camera.up));
	if (!(thaw_f3_len(right) > 1e-6f))
		return range(s, err, "camera.up",
			     "must not be parallel to the view direction (|fwd x up| = %g)",
			     (double)thaw_f3_len(right));
	right = thaw_f3_normalize(right);
	up = thaw_f3_cross(right, fwd);
	tan_half = tanf(0.5f * s->camera.fov_deg * PI_F / 180.0f);
	aspect = (float)r->width / (float)r->height;
	alpha = r->ice_transparency;

	memset(p, 0, sizeof(*p));
	put3(p->cam_pos, pos, 0.0f);
	put3(p->cam_u, thaw_f3_scale(right, tan_half * aspect), 0.0f);
	put3(p->cam_v, thaw_f3_scale(up, tan_half), 0.0f);
	put3(p->cam_w, fwd, 0.0f);
	put3(p->sky_top, get3(r->sky_top), 0.0f);
	put3(p->sky_bottom, get3(r->sky_bottom), 0.0f);
	put3(p->ambient,
	     thaw_f3_scale(thaw_f3_add(get3(r->sky_top), get3(r->sky_bottom)),
			   0.5f * THAW_TRACE_AMBIENT),
	     0.0f);
	put3(p->ice, get3(r->ice_color), alpha);
	put3(p->floor_a, get3(s->floor.albedo), s->floor.height);
	put3(p->floor_b, get3(s->floor.albedo2), s->floor.checker);
	p->optics[0] = r->ior_ice;
	p->optics[1] = r->min_intensity;
	p->optics[2] = THAW_TRACE_EPS;
	p->optics[3] = r->ior_water;
	p->shade[0] = THAW_TRACE_SPECULAR;
	p->shade[1] = THAW_TRACE_SHININESS;
	p->shade[2] = 1.0f - alpha;
	p->shade[3] = 1.0f - THAW_TRACE_WATER_ALPHA;
	p->counts[0] = r->width;
	p->counts[1] = r->height;
	p->counts[2] = f ? (int32_t)f->tri_count : 0;
	p->counts[3] = f ? (int32_t)f->node_count : 0;
	p->flags[0] = r->max_depth;
	p->flags[1] = alpha < 1.0f; /* opaque ice: no refraction path at all */
	p->flags[2] = s->floor.enabled != 0;
	p->flags[3] = s->light_count;
	put3(p->water, thaw_f3_make(THAW_TRACE_WATER_TINT), THAW_TRACE_WATER_ALPHA);
	p->wcounts[0] = f ? (int32_t)f->sphere_count : 0;
	p->wcounts[1] = f ? (int32_t)f->sphere_node_count : 0;
	p->samples[0] = r->samples > 0 ? r->samples : 1;
	p->samples[1] = (int32_t)s->simulation.seed;
	for (i = 0; i < s->light_count; i++) {
		const struct thaw_scene_light *l = &s->lights[i];
		put3(p->light_pos[i], get3(l->position), 0.0f);
		put3(p->light_col[i], thaw_f3_scale(get3(l->color), l->intensity), 0.0f);
	}
	return THAW_OK;
}

enum thaw_status thaw_trace_scene_check(const struct thaw_scene *s, struct thaw_error *err)
{
	struct thaw_trace_params p;

	return thaw_trace_params_setup(s, NULL, &p, err);
}
