/*
 * trace_fixture.h — test scenes for the tracer's tests and benchmark: soups
 * (triangle, box, UV sphere), a median-split BVH in the LBVH node layout,
 * water spheres with the bvh stage's own sphere LBVH, and hand-filled
 * scenes.  Not part of the library; the bvh stage builds the real trees.
 *
 *   struct fx_mesh m = {0};
 *   fx_box(&m, (float[3]){0, 0.5f, 0}, (float[3]){1, 1, 1}, 0.0f);
 *   fx_build_bvh(&m);
 *   struct thaw_trace_frame f = fx_frame(&m);
 *   struct fx_water w = {0};
 *   fx_drop(&w, 0, 0.5f, 1, 0.1f);
 *   fx_build_water(&w);
 *   fx_add_water(&f, &w);
 *   ...
 *   fx_water_free(&w);
 *   fx_mesh_free(&m);
 */
#ifndef THAW_TRACE_FIXTURE_H
#define THAW_TRACE_FIXTURE_H

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "thaw/bvh.h"
#include "thaw/scene.h"
#include "thaw/trace.h"

struct fx_mesh {
	float *v; /* 18 floats per triangle */
	uint32_t tri_count, cap;
	struct thaw_trace_node *nodes;
	uint32_t node_count;
};

static inline void fx_mesh_free(struct fx_mesh *m)
{
	free(m->v);
	free(m->nodes);
	memset(m, 0, sizeof(*m));
}

/* One vertex: position and normal. */
struct fx_vert {
	float p[3], n[3];
};

static inline void fx_tri(struct fx_mesh *m, struct fx_vert a, struct fx_vert b, struct fx_vert c)
{
	if (m->tri_count == m->cap) {
		m->cap = m->cap ? 2 * m->cap : 64;
		m->v = realloc(m->v, (size_t)m->cap * 18 * sizeof(float));
		if (!m->v)
			abort();
	}
	float *o = m->v + (size_t)m->tri_count++ * 18;
	const struct fx_vert *vs[3] = {&a, &b, &c};
	for (int k = 0; k < 3; k++) {
		memcpy(o + 6 * k, vs[k]->p, sizeof(vs[k]->p));
		memcpy(o + 6 * k + 3, vs[k]->n, sizeof(vs[k]->n));
	}
}

/* Rotate (x, y) about z by angle (radians). */
static inline void fx_rot_z(float v[3], float angle)
{
	float c = cosf(angle), s = sinf(angle), x = v[0], y = v[1];
	v[0] = c * x - s * y;
	v[1] = s * x + c * y;
}

/* An axis-aligned box of full size `size`, turned by angle_z about its
 * centre's z axis, then centred at c: 12 triangles, flat normals, CCW from
 * outside. */
static inline void fx_box(struct fx_mesh *m, const float c[3], const float size[3], float angle_z)
{
	for (int axis = 0; axis < 3; axis++) {
		for (int sgn = -1; sgn <= 1; sgn += 2) {
			int u = (axis + 1) % 3, w = (axis + 2) % 3;
			struct fx_vert q[4];
			for (int k = 0; k < 4; k++) {
				float su = (k == 1 || k == 2) ? 1.0f : -1.0f;
				float sw = (k >= 2) ? 1.0f : -1.0f;
				float p[3] = {0}, n[3] = {0};
				p[axis] = 0.5f * sgn * size[axis];
				/* (u, w) winding is CCW seen from +axis; flip it for -axis */
				p[u] = 0.5f * su * size[u];
				p[w] = 0.5f * sw * size[w] * (float)sgn;
				n[axis] = (float)sgn;
				fx_rot_z(p, angle_z);
				fx_rot_z(n, angle_z);
				for (int i = 0; i < 3; i++) {
					q[k].p[i] = p[i] + c[i];
					q[k].n[i] = n[i];
				}
			}
			fx_tri(m, q[0], q[1], q[2]);
			fx_tri(m, q[0], q[2], q[3]);
		}
	}
}

/* A UV sphere: 2 * slices * (stacks - 1) triangles, smooth normals. */
static inline void fx_sphere(struct fx_mesh *m, const float c[3], float radius, int slices,
			     int stacks)
{
	const float pi = 3.14159265358979f;
	for (int i = 0; i < stacks; i++) {
		for (int j = 0; j < slices; j++) {
			struct fx_vert q[4];
			for (int k = 0; k < 4; k++) {
				int ii = i + (k >= 2), jj = j + (k == 1 || k == 2);
				float th = pi * (float)ii / (float)stacks;
				float ph = 2.0f * pi * (float)jj / (float)slices;
				float n[3] = {sinf(th) * cosf(ph), cosf(th), -sinf(th) * sinf(ph)};
				for (int a = 0; a < 3; a++) {
					q[k].n[a] = n[a];
					q[k].p[a] = c[a] + radius * n[a];
				}
			}
			if (i > 0)
				fx_tri(m, q[0], q[2], q[1]);
			if (i < stacks - 1)
				fx_tri(m, q[0], q[3], q[2]);
		}
	}
}

static int fx_axis;
static const float *fx_cent;

static inline int fx_cmp(const void *a, const void *b)
{
	float x = fx_cent[3 * *(const uint32_t *)a + fx_axis];
	float y = fx_cent[3 * *(const uint32_t *)b + fx_axis];
	return (x > y) - (x < y);
}

static inline void fx_grow(float lo[3], float hi[3], const float *p)
{
	for (int a = 0; a < 3; a++) {
		lo[a] = fminf(lo[a], p[a]);
		hi[a] = fmaxf(hi[a], p[a]);
	}
}

/* Children of the subtree over idx[lo, hi): a leaf ref ~tri, or the index of
 * a new node (allocated before its children, so the root is node 0). */
static inline int32_t fx_split(struct fx_mesh *m, uint32_t *idx, uint32_t lo, uint32_t hi,
			       const float *cent)
{
	if (hi - lo == 1)
		return ~(int32_t)idx[lo];
	int32_t me = (int32_t)m->node_count++;
	float blo[3] = {INFINITY, INFINITY, INFINITY}, bhi[3] = {-INFINITY, -INFINITY, -INFINITY};
	float clo[3] = {INFINITY, INFINITY, INFINITY}, chi[3] = {-INFINITY, -INFINITY, -INFINITY};
	for (uint32_t i = lo; i < hi; i++) {
		for (int k = 0; k < 3; k++)
			fx_grow(blo, bhi, m->v + (size_t)idx[i] * 18 + 6 * k);
		fx_grow(clo, chi, cent + 3 * idx[i]);
	}
	int axis = 0;
	for (int a = 1; a < 3; a++)
		if (chi[a] - clo[a] > chi[axis] - clo[axis])
			axis = a;
	fx_axis = axis;
	fx_cent = cent;
	qsort(idx + lo, hi - lo, sizeof(*idx), fx_cmp);
	uint32_t mid = lo + (hi - lo) / 2;
	int32_t l = fx_split(m, idx, lo, mid, cent);
	int32_t r = fx_split(m, idx, mid, hi, cent);
	struct thaw_trace_node *nd = &m->nodes[me];
	memcpy(nd->bmin, blo, sizeof(blo));
	memcpy(nd->bmax, bhi, sizeof(bhi));
	nd->left = l;
	nd->right = r;
	return me;
}

/* Median split on the widest centroid axis: n - 1 nodes for n > 1 triangles. */
static inline void fx_build_bvh(struct fx_mesh *m)
{
	uint32_t n = m->tri_count;
	free(m->nodes);
	m->nodes = NULL;
	m->node_count = 0;
	if (n == 0)
		return;
	m->nodes = calloc(n > 1 ? n - 1 : 1, sizeof(*m->nodes));
	uint32_t *idx = malloc(n * sizeof(*idx));
	float *cent = malloc((size_t)n * 3 * sizeof(float));
	if (!m->nodes || !idx || !cent)
		abort();
	for (uint32_t i = 0; i < n; i++) {
		idx[i] = i;
		for (int a = 0; a < 3; a++) {
			const float *t = m->v + (size_t)i * 18;
			cent[3 * i + a] = (t[a] + t[6 + a] + t[12 + a]) / 3.0f;
		}
	}
	if (n == 1) {
		float lo[3] = {INFINITY, INFINITY, INFINITY},
		      hi[3] = {-INFINITY, -INFINITY, -INFINITY};
		for (int k = 0; k < 3; k++)
			fx_grow(lo, hi, m->v + 6 * k);
		memcpy(m->nodes[0].bmin, lo, sizeof(lo));
		memcpy(m->nodes[0].bmax, hi, sizeof(hi));
		m->nodes[0].left = m->nodes[0].right = ~0;
		m->node_count = 1;
	} else {
		fx_split(m, idx, 0, n, cent);
	}
	free(idx);
	free(cent);
}

static inline struct thaw_trace_frame fx_frame(const struct fx_mesh *m)
{
	struct thaw_trace_frame f = {
		.verts_host = m->v,
		.nodes_host = m->nodes,
		.tri_count = m->tri_count,
		.node_count = m->node_count,
	};
	return f;
}

static inline void fx_set3(float d[3], float x, float y, float z)
{
	d[0] = x;
	d[1] = y;
	d[2] = z;
}

/* A w x h scene: camera at (0, 0.5, 3) looking at (0, 0.5, 0), 40 degrees;
 * one white light up and to the left; opaque blue ice; no floor; a sky that
 * darkens upwards. */
static inline void fx_scene(struct thaw_scene *s, int w, int h)
{
	memset(s, 0, sizeof(*s));
	strcpy(s->path, "<fixture>");
	s->version = THAW_SCENE_VERSION;
	fx_set3(s->camera.position, 0.0f, 0.5f, 3.0f);
	fx_set3(s->camera.look_at, 0.0f, 0.5f, 0.0f);
	fx_set3(s->camera.up, 0.0f, 1.0f, 0.0f);
	s->camera.fov_deg = 40.0f;
	s->light_count = 1;
	fx_set3(s->lights[0].position, -2.0f, 3.0f, 2.0f);
	fx_set3(s->lights[0].color, 1.0f, 1.0f, 1.0f);
	s->lights[0].intensity = 1.0f;
	s->floor.enabled = 0;
	s->floor.height = 0.0f;
	fx_set3(s->floor.albedo, 0.8f, 0.1f, 0.1f);
	fx_set3(s->floor.albedo2, 0.1f, 0.1f, 0.8f);
	s->floor.checker = 0.25f;
	s->render.width = w;
	s->render.height = h;
	s->render.max_depth = 4;
	s->render.ior_ice = 1.31f;
	s->render.ior_water = 1.33f;
	fx_set3(s->render.sky_top, 0.2f, 0.35f, 0.7f);
	fx_set3(s->render.sky_bottom, 0.9f, 0.9f, 0.85f);
	fx_set3(s->render.ice_color, 0.3f, 0.5f, 0.9f);
	s->render.ice_transparency = 1.0f;
	s->render.min_intensity = 0.01f;
}

/* Water particles: 4 floats per sphere and their LBVH. */
struct fx_water {
	float *s;
	uint32_t count, cap;
	struct thaw_bvh_node *nodes;
	uint32_t node_count;
};

static inline void fx_water_free(struct fx_water *w)
{
	free(w->s);
	free(w->nodes);
	memset(w, 0, sizeof(*w));
}

static inline void fx_drop(struct fx_water *w, float x, float y, float z, float r)
{
	if (w->count == w->cap) {
		w->cap = w->cap ? 2 * w->cap : 64;
		w->s = realloc(w->s, (size_t)w->cap * 4 * sizeof(float));
		if (!w->s)
			abort();
	}
	float *o = w->s + 4 * (size_t)w->count++;
	o[0] = x;
	o[1] = y;
	o[2] = z;
	o[3] = r;
}

/* The pipeline's build: thaw_bvh_build_spheres_ref over the spheres' box. */
static inline void fx_build_water(struct fx_water *w)
{
	float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
	struct thaw_error err = {0};
	for (uint32_t i = 0; i < w->count; i++)
		for (int a = 0; a < 3; a++) {
			lo[a] = fminf(lo[a], w->s[4 * i + a] - w->s[4 * i + 3]);
			hi[a] = fmaxf(hi[a], w->s[4 * i + a] + w->s[4 * i + 3]);
		}
	free(w->nodes);
	w->node_count = thaw_bvh_node_count(w->count);
	w->nodes = calloc(w->node_count + 1, sizeof(*w->nodes));
	if (!w->nodes || thaw_bvh_build_spheres_ref(w->s, w->count, lo, hi, w->nodes, &err))
		abort();
}

/* Point the C twin's water inputs of f at w (GL buffers are the caller's). */
static inline void fx_add_water(struct thaw_trace_frame *f, const struct fx_water *w)
{
	f->spheres_host = w->s;
	f->sphere_nodes_host = w->nodes;
	f->sphere_count = w->count;
	f->sphere_node_count = w->node_count;
}

static uint64_t fx_rng = 0x853c49e6748fea9bull;

static inline float fx_rand(void) /* [0, 1) */
{
	fx_rng ^= fx_rng << 13;
	fx_rng ^= fx_rng >> 7;
	fx_rng ^= fx_rng << 17;
	return (float)(fx_rng >> 40) / (float)(1 << 24);
}

/* n drops of radius [rmin, rmax) in the box [lo, hi] (centres), a fixed
 * sequence for a given seed. */
static inline void fx_scatter(struct fx_water *w, uint32_t n, const float lo[3], const float hi[3],
			      float rmin, float rmax, uint64_t seed)
{
	fx_rng = seed;
	for (uint32_t i = 0; i < n; i++) {
		float c[3];
		for (int a = 0; a < 3; a++)
			c[a] = lo[a] + (hi[a] - lo[a]) * fx_rand();
		fx_drop(w, c[0], c[1], c[2], rmin + (rmax - rmin) * fx_rand());
	}
}

/* Everything on, at w x h: clear ice (refraction, internal reflection),
 * Fresnel reflections, the checker floor, two lights with shadows. */
static inline void fx_scene_full(struct thaw_scene *s, int w, int h)
{
	fx_scene(s, w, h);
	s->floor.enabled = 1;
	s->render.ice_transparency = 0.3f;
	s->render.max_depth = 4;
	s->light_count = 2;
	fx_set3(s->lights[1].position, 2, 2, 1);
	fx_set3(s->lights[1].color, 0.4f, 0.4f, 0.5f);
	s->lights[1].intensity = 1.0f;
	fx_set3(s->camera.position, 0.3f, 1.3f, 2.6f);
	fx_set3(s->camera.look_at, 0, 0.35f, 0);
}

/* A smooth sphere beside a turned box, both standing on the floor. */
static inline void fx_mesh_full(struct fx_mesh *m)
{
	fx_sphere(m, (float[3]){0.35f, 0.4f, 0.1f}, 0.4f, 24, 12);
	fx_box(m, (float[3]){-0.5f, 0.3f, -0.2f}, (float[3]){0.5f, 0.6f, 0.5f}, 0.3f);
	fx_build_bvh(m);
}

/* FNV-1a of an image: pins frames that must not change by a single bit. */
static inline uint32_t fx_hash(const uint8_t *p, size_t n)
{
	uint32_t h = 2166136261u;
	for (size_t i = 0; i < n; i++) {
		h ^= p[i];
		h *= 16777619u;
	}
	return h;
}

#endif
