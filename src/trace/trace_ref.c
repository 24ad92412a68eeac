/*
 * trace_ref.c — the C twin of shaders/trace.comp: a single-threaded loop over
 * the pixels.  The per-ray code, with a namesake for every function of the
 * shader, is cl/shared/trace_ray.h, which the CPU tracer (trace_cpu.c)
 * shares; this file walks the LBVH itself (bvh_hit there).  Keep the two in
 * step with the shader: tests/test_trace_gl.c compares them.
 */
#include "thaw/trace.h"

#include <math.h>
#include <stdlib.h>

#include "trace_params.h"
/* after trace_params.h, whose struct it reads */
#include "shared/trace_ray.h"

/* Every entry point of both host tracers: validate, fill p and the context
 * over f. */
enum thaw_status thaw_trace_host_setup(const struct thaw_scene *scene,
				       const struct thaw_trace_frame *f,
				       struct thaw_trace_params *p, struct trace_ctx *c,
				       struct thaw_error *err)
{
	enum thaw_status st;

	if ((st = thaw_trace_params_setup(scene, f, p, err)))
		return st;
	if (f->tri_count && (!f->verts_host || !f->nodes_host))
		return thaw_error_set(err, THAW_ERR_USAGE, NULL, 0, 0, NULL,
				      "trace: %u triangles but no host verts/nodes", f->tri_count);
	if (f->sphere_count && (!f->spheres_host || !f->sphere_nodes_host))
		return thaw_error_set(err, THAW_ERR_USAGE, NULL, 0, 0, NULL,
				      "trace: %u water spheres but no host spheres/nodes",
				      f->sphere_count);
	*c = (struct trace_ctx){
		.p = p,
		.v = f->verts_host,
		.nodes = f->nodes_host,
		.s = f->spheres_host,
		.snodes = f->sphere_nodes_host,
		.water = f->sphere_count > 0,
		.metaballs = scene->render.water == THAW_TRACE_WATER_METABALLS,
		.mb_brute = f->metaball_no_bvh,
	};
	/* Metaballs scale at trace time: the buffer carries r_eq, a ball's
	 * support is R = sqrt 3 r_eq, and the LBVH's boxes (the spheres')
	 * grow by (sqrt 3 - 1) max r to hold every support below them. */
	if (c->metaballs) {
		float rmax = 0.0f;
		for (uint32_t i = 0; i < f->sphere_count; i++)
			rmax = fmaxf(rmax, f->spheres_host[4 * (size_t)i + 3]);
		c->mb_pad = (THAW_METABALL_R_PER_REQ - 1.0f) * rmax;
	}
	return THAW_OK;
}

enum thaw_status thaw_trace_ref_render(const struct thaw_scene *scene,
				       const struct thaw_trace_frame *f, uint8_t *rgb,
				       struct thaw_error *err)
{
	struct thaw_trace_params p;
	struct trace_ctx c;
	enum thaw_status st;

	if (!scene || !f || !rgb)
		return thaw_error_set(err, THAW_ERR_USAGE, NULL, 0, 0, NULL,
				      "trace: scene, frame and rgb are required");
	if ((st = thaw_trace_host_setup(scene, f, &p, &c, err)))
		return st;
	const int w = p.counts[0], h = p.counts[1];
	for (int y = 0; y < h; y++)
		for (int x = 0; x < w; x++)
			trace_pixel(&c, x, y, rgb + 3 * ((size_t)y * w + x));
	return THAW_OK;
}

enum thaw_status thaw_trace_ref_ray(const struct thaw_scene *scene,
				    const struct thaw_trace_frame *f, const float o[3],
				    const float d[3], float rgb[3], struct thaw_trace_ray_log *log,
				    struct thaw_error *err)
{
	struct thaw_trace_params p;
	struct trace_ctx c;
	enum thaw_status st;

	if (!scene || !f || !o || !d || !rgb)
		return thaw_error_set(err, THAW_ERR_USAGE, NULL, 0, 0, NULL,
				      "trace: scene, frame, o, d and rgb are required");
	thaw_f3 dir = thaw_f3_make(d[0], d[1], d[2]);
	if (!(thaw_f3_len(dir) > 0.0f))
		return thaw_error_set(err, THAW_ERR_USAGE, NULL, 0, 0, NULL,
				      "trace: the ray's direction is zero");
	if ((st = thaw_trace_host_setup(scene, f, &p, &c, err)))
		return st;
	if (log) {
		log->n = log->dropped = 0;
		c.log = log;
	}
	thaw_f3 col = trace(&c, thaw_f3_make(o[0], o[1], o[2]), thaw_f3_normalize(dir));
	thaw_f3_store(rgb, 0, col);
	return THAW_OK;
}
