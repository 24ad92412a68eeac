/*
 * Scan conversion with the even-odd rule (thesis 3.1, after Kaufman 1987):
 * every row of cells along one axis is a ray; where it crosses the surface
 * the inside/outside state flips.
 *
 * Whether a row's line passes through a triangle is decided exactly: the
 * triangle is projected onto the plane across the rows, its vertices are
 * rounded to a 1/4096-cell integer grid (the same vertex always rounds to
 * the same point, so the mesh stays watertight), and the edge functions are
 * evaluated in 64-bit integers.  A row through an edge or a vertex is
 * treated as if moved by (eps, eps^2) in the plane (simulation of
 * simplicity), so it passes through exactly one of two triangles sharing an
 * edge and counts do not depend on luck.
 */
#include "voxel_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Sub-cell grid of the projected vertices: 2^12 per cell keeps products of
 * coordinates (lattice below 2^12 cells a side, so |q| < 2^25) below 2^51. */
#define QSCALE 4096

struct crossing {
	uint32_t row;
	float t; /* along the row, in cells from the lattice origin */
};

struct crossings {
	struct crossing *v;
	size_t n, cap;
};

static int push(struct crossings *c, uint32_t row, float t)
{
	if (c->n == c->cap) {
		size_t cap = c->cap ? 2 * c->cap : 4096;
		struct crossing *v = realloc(c->v, cap * sizeof(*v));
		if (!v)
			return -1;
		c->v = v;
		c->cap = cap;
	}
	c->v[c->n].row = row;
	c->v[c->n].t = t;
	c->n++;
	return 0;
}

/* Edge function of u->v at p: twice the signed area of (u, v, p). */
static int64_t edge_fn(const int64_t u[2], const int64_t v[2], const int64_t p[2])
{
	return (v[0] - u[0]) * (p[1] - u[1]) - (v[1] - u[1]) * (p[0] - u[0]);
}

/* p strictly left of u->v, or on it and left after the (eps, eps^2) shift. */
static int left_of(const int64_t u[2], const int64_t v[2], const int64_t p[2], int64_t f)
{
	if (f)
		return f > 0;
	int64_t db = v[0] - u[0], dc = v[1] - u[1];
	return dc < 0 || (dc == 0 && db > 0);
}

static int64_t floor_div(int64_t a, int64_t b)
{
	int64_t q = a / b;
	return (a % b != 0 && (a < 0) != (b < 0)) ? q - 1 : q;
}

/* Every crossing of triangle t with the rows. */
static int scan_triangle(const struct thaw_mesh *m, const struct lattice *L, int axis, uint32_t t,
			 struct crossings *out)
{
	const int b = (axis + 1) % 3, c = (axis + 2) % 3;
	int64_t q[3][2];
	double along[3];
	for (int k = 0; k < 3; k++) {
		const float *p = m->positions + 3 * (size_t)m->indices[3 * (size_t)t + k];
		q[k][0] = llround((p[b] - L->o[b]) / L->h * QSCALE);
		q[k][1] = llround((p[c] - L->o[c]) / L->h * QSCALE);
		along[k] = (p[axis] - L->o[axis]) / L->h;
	}
	int64_t area = edge_fn(q[0], q[1], q[2]);
	if (!area)
		return 0; /* edge-on to the rows: no row crosses it */
	if (area < 0) {
		/* Counter-clockwise from here on; the crossing point is the same. */
		int64_t s0 = q[1][0], s1 = q[1][1];
		double sa = along[1];
		q[1][0] = q[2][0], q[1][1] = q[2][1], along[1] = along[2];
		q[2][0] = s0, q[2][1] = s1, along[2] = sa;
		area = -area;
	}
	int64_t lo[2], hi[2];
	for (int d = 0; d < 2; d++) {
		int64_t mn = q[0][d], mx = q[0][d];
		for (int k = 1; k < 3; k++) {
			mn = q[k][d] < mn ? q[k][d] : mn;
			mx = q[k][d] > mx ? q[k][d] : mx;
		}
		/* Rows whose centre (j + 1/2) QSCALE lies in [mn, mx]. */
		lo[d] = floor_div(mn - QSCALE / 2 + QSCALE - 1, QSCALE);
		hi[d] = floor_div(mx - QSCALE / 2, QSCALE);
		int64_t nmax = (d ? L->n[c] : L->n[b]) - 1;
		lo[d] = lo[d] < 0 ? 0 : lo[d];
		hi[d] = hi[d] > nmax ? nmax : hi[d];
	}
	for (int64_t jc = lo[1]; jc <= hi[1]; jc++) {
		for (int64_t jb = lo[0]; jb <= hi[0]; jb++) {
			int64_t p[2] = {jb * QSCALE + QSCALE / 2, jc * QSCALE + QSCALE / 2};
			int64_t w0 = edge_fn(q[1], q[2], p), w1 = edge_fn(q[2], q[0], p);
			int64_t w2 = edge_fn(q[0], q[1], p);
			if (!left_of(q[1], q[2], p, w0) || !left_of(q[2], q[0], p, w1) ||
			    !left_of(q[0], q[1], p, w2))
				continue;
			double tt = ((double)w0 * along[0] + (double)w1 * along[1] +
				     (double)w2 * along[2]) /
				    (double)area;
			if (push(out, (uint32_t)(jb + (int64_t)L->n[b] * jc), (float)tt))
				return -1;
		}
	}
	return 0;
}

static int cmp_crossing(const void *a, const void *b)
{
	const struct crossing *x = a, *y = b;
	if (x->row != y->row)
		return x->row < y->row ? -1 : 1;
	return (x->t > y->t) - (x->t < y->t);
}

enum thaw_status voxel_parity(const struct thaw_mesh *m, const struct lattice *L, int axis,
			      uint8_t *inside, uint32_t *odd_rows, struct thaw_error *err)
{
	const int b = (axis + 1) % 3, c = (axis + 2) % 3;
	struct crossings cr = {0};
	uint32_t odd = 0;

	for (uint32_t t = 0; t < m->triangle_count; t++)
		if (scan_triangle(m, L, axis, t, &cr)) {
			free(cr.v);
			return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL,
					      "out of memory scanning rows");
		}
	qsort(cr.v, cr.n, sizeof(*cr.v), cmp_crossing);

	for (size_t s = 0; s < cr.n;) {
		size_t e = s;
		while (e < cr.n && cr.v[e].row == cr.v[s].row)
			e++;
		uint32_t row = cr.v[s].row;
		int32_t jb = (int32_t)(row % (uint32_t)L->n[b]),
			jc = (int32_t)(row / (uint32_t)L->n[b]);
		odd += (e - s) & 1;
		/* Walk the cells, flipping at each crossing passed; an odd row
		 * stays "inside" to the lattice's end, as the plain rule says. */
		size_t x = s;
		int in = 0;
		for (int32_t i = 0; i < L->n[axis]; i++) {
			while (x < e && cr.v[x].t < (float)i + 0.5f) {
				in ^= 1;
				x++;
			}
			if (in) {
				int32_t ijk[3];
				ijk[axis] = i, ijk[b] = jb, ijk[c] = jc;
				inside[lattice_index(L, ijk[0], ijk[1], ijk[2])] = 1;
			}
		}
		s = e;
	}
	if (odd_rows)
		*odd_rows = odd;
	free(cr.v);
	return THAW_OK;
}
