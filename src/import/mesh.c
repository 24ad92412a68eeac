/*
 * Whole-mesh bookkeeping: freeing and the topology report that decides
 * whether a mesh can be voxelized by plain parity (thesis 3.1 assumes a
 * closed model).
 */
#include "thaw/import.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void thaw_mesh_free(struct thaw_mesh *m)
{
	if (!m)
		return;
	free(m->positions);
	free(m->normals);
	free(m->indices);
	free(m);
}

static int cmp_u64(const void *a, const void *b)
{
	uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
	return (x > y) - (x < y);
}

static uint32_t edge_lo(uint64_t e)
{
	return (uint32_t)(e >> 33);
}
static uint32_t edge_hi(uint64_t e)
{
	return (uint32_t)(e >> 1) & 0xffffffffu;
}

static uint32_t uf_find(uint32_t *parent, uint32_t v)
{
	while (parent[v] != v) {
		parent[v] = parent[parent[v]];
		v = parent[v];
	}
	return v;
}

static int tri_valid(const struct thaw_mesh *m, uint32_t t)
{
	const uint32_t *ix = m->indices + 3 * (size_t)t;
	return ix[0] < m->vertex_count && ix[1] < m->vertex_count && ix[2] < m->vertex_count;
}

static double det3(const double a[3], const double b[3], const double c[3])
{
	return a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
	       a[2] * (b[0] * c[1] - b[1] * c[0]);
}

static void vertex_rel(const struct thaw_mesh *m, uint32_t v, const double c[3], double out[3])
{
	for (int a = 0; a < 3; a++)
		out[a] = m->positions[3 * (size_t)v + a] - c[a];
}

/*
 * Union-find over the boundary edges' vertices: each connected part of the
 * boundary graph is one hole (a simple loop when no boundary vertex has
 * degree above 2, as in the bunny).  *cap_vol6 gets six times the volume
 * that fans from each hole's centroid would add, so that the signed volume
 * of an open mesh does not depend on the point it is taken about.
 */
static uint32_t boundary_loops(const struct thaw_mesh *m, const uint64_t *edges, size_t n,
			       const double c[3], double *cap_vol6)
{
	size_t nv = m->vertex_count;
	uint32_t *parent = malloc(sizeof(*parent) * nv);
	uint8_t *on = calloc(nv, 1);
	double *sum = calloc(4 * nv, sizeof(*sum)); /* per root: x, y, z, count */
	uint32_t holes = 0;

	*cap_vol6 = 0.0;
	if (!parent || !on || !sum)
		goto out;
	for (uint32_t v = 0; v < nv; v++)
		parent[v] = v;
	for (size_t i = 0; i < n;) {
		size_t j = i;
		while (j < n && edges[j] >> 1 == edges[i] >> 1)
			j++;
		if (j - i == 1) {
			uint32_t a = edge_lo(edges[i]), b = edge_hi(edges[i]);
			on[a] = on[b] = 1;
			parent[uf_find(parent, a)] = uf_find(parent, b);
		}
		i = j;
	}
	for (uint32_t v = 0; v < nv; v++) {
		if (!on[v])
			continue;
		uint32_t root = uf_find(parent, v);
		double p[3];
		vertex_rel(m, v, c, p);
		for (int a = 0; a < 3; a++)
			sum[4 * (size_t)root + a] += p[a];
		sum[4 * (size_t)root + 3] += 1.0;
		holes += root == v;
	}
	for (size_t i = 0; i < n;) {
		size_t j = i;
		while (j < n && edges[j] >> 1 == edges[i] >> 1)
			j++;
		if (j - i == 1) {
			/* The triangle runs from -> to; its cap runs to -> from. */
			int down = edges[i] & 1;
			uint32_t from = down ? edge_hi(edges[i]) : edge_lo(edges[i]);
			uint32_t to = down ? edge_lo(edges[i]) : edge_hi(edges[i]);
			const double *s = sum + 4 * (size_t)uf_find(parent, from);
			double pf[3], pt[3], pc[3] = {s[0] / s[3], s[1] / s[3], s[2] / s[3]};
			vertex_rel(m, from, c, pf);
			vertex_rel(m, to, c, pt);
			*cap_vol6 += det3(pt, pf, pc);
		}
		i = j;
	}
out:
	free(parent);
	free(on);
	free(sum);
	return holes;
}

void thaw_mesh_analyze(const struct thaw_mesh *m, struct thaw_mesh_report *r)
{
	memset(r, 0, sizeof(*r));
	if (!m || !m->triangle_count || !m->vertex_count)
		return;
	r->triangles = m->triangle_count;

	uint8_t *used = calloc(m->vertex_count, 1);
	uint64_t *edges = malloc(sizeof(*edges) * 3 * (size_t)m->triangle_count);
	if (!used || !edges)
		goto out;

	size_t n = 0;
	for (uint32_t t = 0; t < m->triangle_count; t++) {
		if (!tri_valid(m, t))
			continue;
		const uint32_t *ix = m->indices + 3 * (size_t)t;
		for (int k = 0; k < 3; k++) {
			uint32_t a = ix[k], b = ix[(k + 1) % 3];
			used[a] = 1;
			/* Low bit: traversed high-to-low (needed to cap holes). */
			edges[n++] = a < b ? (uint64_t)a << 33 | (uint64_t)b << 1
					   : (uint64_t)b << 33 | (uint64_t)a << 1 | 1;
		}
	}
	qsort(edges, n, sizeof(*edges), cmp_u64);
	for (size_t i = 0; i < n;) {
		size_t j = i;
		while (j < n && edges[j] >> 1 == edges[i] >> 1)
			j++;
		if (j - i == 1)
			r->boundary_edges++;
		else if (j - i > 2)
			r->nonmanifold_edges++;
		i = j;
	}
	for (int a = 0; a < 3; a++) {
		r->bmin[a] = INFINITY;
		r->bmax[a] = -INFINITY;
	}
	for (uint32_t v = 0; v < m->vertex_count; v++) {
		if (!used[v])
			continue;
		r->vertices++;
		for (int a = 0; a < 3; a++) {
			float x = m->positions[3 * (size_t)v + a];
			r->bmin[a] = x < r->bmin[a] ? x : r->bmin[a];
			r->bmax[a] = x > r->bmax[a] ? x : r->bmax[a];
		}
	}
	if (!r->vertices)
		memset(r->bmin, 0, sizeof(r->bmin)), memset(r->bmax, 0, sizeof(r->bmax));
	r->closed = n > 0 && r->boundary_edges == 0 && r->nonmanifold_edges == 0;

	/* Divergence theorem about the box centre, so that a model far from the
	 * origin keeps its digits. */
	double c[3], cap6 = 0.0, vol6 = 0.0;
	for (int a = 0; a < 3; a++)
		c[a] = r->vertices ? 0.5 * ((double)r->bmin[a] + r->bmax[a]) : 0.0;
	if (r->boundary_edges)
		r->holes = boundary_loops(m, edges, n, c, &cap6);
	for (uint32_t t = 0; t < m->triangle_count; t++) {
		if (!tri_valid(m, t))
			continue;
		double p[3][3];
		for (int k = 0; k < 3; k++)
			vertex_rel(m, m->indices[3 * (size_t)t + k], c, p[k]);
		vol6 += det3(p[0], p[1], p[2]);
	}
	r->volume = (vol6 + cap6) / 6.0;
out:
	free(used);
	free(edges);
}
