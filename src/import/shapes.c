/*
 * Generated ice shapes and the scene transform that puts any ice body into
 * the world (scene.h: scale or fit, rotate x→y→z, rest on translate.y).
 */
#include "thaw/import.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static const double pi = 3.14159265358979323846;

static struct thaw_mesh *mesh_alloc(uint32_t verts, uint32_t tris)
{
	struct thaw_mesh *m = calloc(1, sizeof(*m));
	if (!m)
		return NULL;
	m->vertex_count = verts;
	m->triangle_count = tris;
	m->positions = calloc(3 * (size_t)verts, sizeof(float));
	m->indices = calloc(3 * (size_t)tris, sizeof(uint32_t));
	if (!m->positions || !m->indices) {
		thaw_mesh_free(m);
		return NULL;
	}
	return m;
}

/* Make triangle t face along `out` (a vector pointing away from the solid):
 * generating code then need not get every winding right by hand. */
static void face_outward(struct thaw_mesh *m, uint32_t t, const double out[3])
{
	uint32_t *ix = m->indices + 3 * (size_t)t;
	const float *a = m->positions + 3 * (size_t)ix[0];
	const float *b = m->positions + 3 * (size_t)ix[1];
	const float *c = m->positions + 3 * (size_t)ix[2];
	double u[3], v[3];
	for (int k = 0; k < 3; k++) {
		u[k] = (double)b[k] - a[k];
		v[k] = (double)c[k] - a[k];
	}
	double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2],
		       u[0] * v[1] - u[1] * v[0]};
	if (n[0] * out[0] + n[1] * out[1] + n[2] * out[2] < 0) {
		uint32_t s = ix[1];
		ix[1] = ix[2];
		ix[2] = s;
	}
}

/* Vertex s (mod segments) of parallel r (1 .. rings - 1); 0 is the north pole. */
static uint32_t ring_vertex(int r, int s, int segments)
{
	return 1 + (uint32_t)(r - 1) * (uint32_t)segments + (uint32_t)(s % segments);
}

static void put_tri(struct thaw_mesh *m, uint32_t *t, uint32_t a, uint32_t b, uint32_t c)
{
	uint32_t *ix = m->indices + 3 * (size_t)*t;
	ix[0] = a;
	ix[1] = b;
	ix[2] = c;
	(*t)++;
}

enum thaw_status thaw_import_box(const float size[3], struct thaw_mesh **out,
				 struct thaw_error *err)
{
	/* Corner v has x at bit 0, y at bit 1, z at bit 2; each face is a quad
	 * of corners that agree on one bit. */
	static const uint8_t quads[6][4] = {
		{0, 2, 6, 4}, {1, 3, 7, 5}, {0, 1, 5, 4}, {2, 3, 7, 6}, {0, 1, 3, 2}, {4, 5, 7, 6},
	};
	*out = NULL;
	for (int a = 0; a < 3; a++)
		if (!(size[a] > 0.0f) || !isfinite(size[a]))
			return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, "size",
					      "box edge %d must be > 0 m, got %g", a, size[a]);
	struct thaw_mesh *m = mesh_alloc(8, 12);
	if (!m)
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
	for (int v = 0; v < 8; v++)
		for (int a = 0; a < 3; a++)
			m->positions[3 * v + a] = (v >> a & 1) ? 0.5f * size[a] : -0.5f * size[a];
	for (int f = 0; f < 6; f++) {
		double outward[3] = {0, 0, 0};
		outward[f / 2] = (f & 1) ? 1.0 : -1.0;
		uint32_t t = 2 * f;
		put_tri(m, &t, quads[f][0], quads[f][1], quads[f][2]);
		put_tri(m, &t, quads[f][0], quads[f][2], quads[f][3]);
		face_outward(m, 2 * f, outward);
		face_outward(m, 2 * f + 1, outward);
	}
	*out = m;
	return THAW_OK;
}

enum thaw_status thaw_import_sphere(float radius, int segments, int rings, struct thaw_mesh **out,
				    struct thaw_error *err)
{
	*out = NULL;
	if (!(radius > 0.0f) || !isfinite(radius))
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, "size",
				      "sphere radius must be > 0 m, got %g", radius);
	if (segments < 3 || rings < 2 || segments > 4096 || rings > 4096)
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, NULL,
				      "sphere needs 3..4096 segments and 2..4096 rings, got %d, %d",
				      segments, rings);
	/* Two poles and rings - 1 parallels of `segments` vertices. */
	uint32_t nv = 2 + (uint32_t)(rings - 1) * (uint32_t)segments;
	uint32_t nt = 2 * (uint32_t)segments * (uint32_t)(rings - 1);
	struct thaw_mesh *m = mesh_alloc(nv, nt);
	if (!m)
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
	float *p = m->positions;
	p[1] = radius;
	p[3 * (nv - 1) + 1] = -radius;
	for (int r = 1; r < rings; r++) {
		double th = pi * r / rings;
		for (int s = 0; s < segments; s++) {
			double ph = 2.0 * pi * s / segments;
			float *q = p + 3 * (size_t)ring_vertex(r, s, segments);
			q[0] = (float)(radius * sin(th) * cos(ph));
			q[1] = (float)(radius * cos(th));
			q[2] = (float)(radius * sin(th) * sin(ph));
		}
	}
	uint32_t t = 0;
	for (int s = 0; s < segments; s++) {
		put_tri(m, &t, 0, ring_vertex(1, s, segments), ring_vertex(1, s + 1, segments));
		put_tri(m, &t, nv - 1, ring_vertex(rings - 1, s + 1, segments),
			ring_vertex(rings - 1, s, segments));
		for (int r = 1; r < rings - 1; r++) {
			uint32_t a = ring_vertex(r, s, segments),
				 b = ring_vertex(r + 1, s, segments);
			uint32_t c = ring_vertex(r + 1, s + 1, segments),
				 d = ring_vertex(r, s + 1, segments);
			put_tri(m, &t, a, b, c);
			put_tri(m, &t, a, c, d);
		}
	}
	/* Convex and centred on the origin: a triangle's centroid points out. */
	for (t = 0; t < nt; t++) {
		double c[3] = {0, 0, 0};
		for (int k = 0; k < 3; k++)
			for (int a = 0; a < 3; a++)
				c[a] += p[3 * (size_t)m->indices[3 * t + k] + a];
		face_outward(m, t, c);
	}
	*out = m;
	return THAW_OK;
}

static void bbox(const struct thaw_mesh *m, double lo[3], double hi[3])
{
	for (int a = 0; a < 3; a++) {
		lo[a] = INFINITY;
		hi[a] = -INFINITY;
	}
	for (uint32_t v = 0; v < m->vertex_count; v++)
		for (int a = 0; a < 3; a++) {
			double x = m->positions[3 * (size_t)v + a];
			lo[a] = x < lo[a] ? x : lo[a];
			hi[a] = x > hi[a] ? x : hi[a];
		}
}

/* Scale, then rotate about x, y, z in that order (right-handed, degrees). */
static void scale_rotate(struct thaw_mesh *m, double s, const float deg[3])
{
	double c[3], sn[3];
	for (int a = 0; a < 3; a++) {
		c[a] = cos(deg[a] * pi / 180.0);
		sn[a] = sin(deg[a] * pi / 180.0);
	}
	for (uint32_t v = 0; v < m->vertex_count; v++) {
		float *p = m->positions + 3 * (size_t)v;
		double x = s * p[0], y = s * p[1], z = s * p[2], t;
		t = c[0] * y - sn[0] * z, z = sn[0] * y + c[0] * z, y = t;
		t = c[1] * x + sn[1] * z, z = -sn[1] * x + c[1] * z, x = t;
		t = c[2] * x - sn[2] * y, y = sn[2] * x + c[2] * y, x = t;
		p[0] = (float)x, p[1] = (float)y, p[2] = (float)z;
	}
}

enum thaw_status thaw_import_scene_ice(const struct thaw_scene_ice *ice, const char *scene_path,
				       struct thaw_mesh **out, struct thaw_mesh_report *report,
				       struct thaw_error *err)
{
	struct thaw_mesh *m = NULL;
	enum thaw_status s;
	double lo[3], hi[3], scale = ice->scale;

	*out = NULL;
	switch (ice->shape) {
	case THAW_SHAPE_MODEL:
		s = thaw_import_load(ice->model, &m, err);
		break;
	case THAW_SHAPE_BOX:
		s = thaw_import_box(ice->size, &m, err);
		break;
	case THAW_SHAPE_SPHERE:
		/* 64 x 32: the inscribed polyhedron's volume is within 0.5% of the
		 * ball's (Blender's 32 x 16 is 1.6% short). */
		s = thaw_import_sphere(ice->size[0], 64, 32, &m, err);
		break;
	default:
		return thaw_error_set(err, THAW_ERR_RANGE, scene_path, 0, 0, "shape",
				      "unknown ice shape %d", (int)ice->shape);
	}
	if (s)
		goto err_key;

	if (ice->shape == THAW_SHAPE_MODEL && ice->fit > 0.0f) {
		bbox(m, lo, hi);
		double longest = fmax(hi[0] - lo[0], fmax(hi[1] - lo[1], hi[2] - lo[2]));
		if (!(longest > 0.0)) {
			s = thaw_error_set(err, THAW_ERR_MODEL, scene_path, 0, 0, "fit",
					   "'%s' is flat in every direction; cannot fit it",
					   ice->model);
			goto err_mesh;
		}
		scale = ice->fit / longest;
	}
	if (!(scale > 0.0) || !isfinite(scale)) {
		s = thaw_error_set(err, THAW_ERR_RANGE, scene_path, 0, 0, "scale",
				   "scale must be > 0, got %g", scale);
		goto err_mesh;
	}
	scale_rotate(m, scale, ice->rotate_deg);
	bbox(m, lo, hi);
	double shift[3] = {
		ice->translate[0] - 0.5 * (lo[0] + hi[0]),
		ice->translate[1] - lo[1],
		ice->translate[2] - 0.5 * (lo[2] + hi[2]),
	};
	for (uint32_t v = 0; v < m->vertex_count; v++)
		for (int a = 0; a < 3; a++)
			m->positions[3 * (size_t)v + a] =
				(float)(m->positions[3 * (size_t)v + a] + shift[a]);
	if (report)
		thaw_mesh_analyze(m, report);
	*out = m;
	return THAW_OK;

err_mesh:
	thaw_mesh_free(m);
	return s;
err_key:
	if (err && scene_path) {
		/* Keep the message (it names the model), blame the scene's key. */
		char msg[sizeof(err->message)], key[sizeof(err->key)];
		memcpy(msg, err->message, sizeof(msg));
		memcpy(key, err->key, sizeof(key));
		thaw_error_set(err, s, scene_path, 0, 0, key[0] ? key : "model", "%s", msg);
	}
	return s;
}
