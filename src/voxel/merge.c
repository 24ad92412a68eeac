/*
 * Several ice bodies in one lattice, so that heat flows between bodies that
 * touch.  Works because snapped lattices (desc.snap) share the world grid
 * k h: a cell of one body is exactly a cell of the union.
 */
#include "thaw/voxel.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "voxel_internal.h"

/* h may differ by float rounding of the same value; origins are k h rounded
 * to float, so off the grid by about 1e-7 of k.  Both limits sit far below
 * anything that would move a cell, far above rounding. */
#define H_REL_TOL 1e-6
#define GRID_TOL  1e-3

/* Where part q's cell (0, 0, 0) lands on the merged lattice, whose corner
 * is cell lo (in multiples of h from the world origin). */
static void part_offset(const struct thaw_ice *q, double h, const int64_t lo[3], int64_t off[3])
{
	for (int a = 0; a < 3; a++)
		off[a] = (int64_t)nearbyint(q->origin[a] / h) - lo[a];
}

/* Part cell c on the merged lattice: its ijk in g3 and its index there. */
static size_t merged_cell(const int32_t *c, const int64_t off[3], const int32_t dims[3],
			  int32_t g3[3])
{
	for (int a = 0; a < 3; a++)
		g3[a] = (int32_t)(c[a] + off[a]);
	return (size_t)g3[0] + (size_t)dims[0] * ((size_t)g3[1] + (size_t)dims[1] * g3[2]);
}

enum thaw_status thaw_ice_merge(struct thaw_ice *const *parts, int n, struct thaw_ice **out,
				struct thaw_error *err)
{
	*out = NULL;
	if (n < 1 || !parts)
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, NULL, "nothing to merge");
	const double h = parts[0]->h;
	int64_t lo[3] = {INT64_MAX, INT64_MAX, INT64_MAX},
		hi[3] = {INT64_MIN, INT64_MIN, INT64_MIN};
	for (int p = 0; p < n; p++) {
		const struct thaw_ice *q = parts[p];
		if (!q || fabs(q->h - h) > H_REL_TOL * h)
			return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, "h",
					      "part %d has h = %g m, part 0 has %g m", p,
					      q ? q->h : 0.0, h);
		for (int a = 0; a < 3; a++) {
			double g = q->origin[a] / h;
			if (fabs(g - nearbyint(g)) > GRID_TOL)
				return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, "snap",
						      "part %d's origin is off the h grid "
						      "(voxelize with snap = 1)",
						      p);
			int64_t k = (int64_t)nearbyint(g);
			lo[a] = k < lo[a] ? k : lo[a];
			hi[a] = k + q->dims[a] > hi[a] ? k + q->dims[a] : hi[a];
		}
	}
	int32_t dims[3];
	for (int a = 0; a < 3; a++) {
		if (hi[a] - lo[a] > MAX_DIM)
			return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, NULL,
					      "merged lattice would be %lld cells along axis %d",
					      (long long)(hi[a] - lo[a]), a);
		dims[a] = (int32_t)(hi[a] - lo[a]);
	}
	size_t cells = (size_t)dims[0] * dims[1] * dims[2];
	if (cells > MAX_CELLS)
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, NULL,
				      "merged lattice of %zu cells is above %u", cells, MAX_CELLS);

	struct thaw_ice *m = calloc(1, sizeof(*m));
	if (!m)
		goto err_nomem;
	memcpy(m->dims, dims, sizeof(dims));
	m->h = (float)h;
	for (int a = 0; a < 3; a++)
		m->origin[a] = (float)(lo[a] * h);
	m->cell = malloc(sizeof(*m->cell) * cells);
	if (!m->cell)
		goto err_nomem;
	for (size_t c = 0; c < cells; c++)
		m->cell[c] = THAW_NBR_NONE;

	/* First pass claims cells (earliest part wins), so the arrays can be
	 * sized before anything is copied. */
	uint32_t count = 0;
	for (int p = 0; p < n; p++) {
		const struct thaw_ice *q = parts[p];
		int64_t off[3];
		part_offset(q, h, lo, off);
		for (uint32_t i = 0; i < q->count; i++) {
			int32_t g3[3];
			size_t g = merged_cell(q->ijk + 3 * (size_t)i, off, dims, g3);
			if (m->cell[g] == THAW_NBR_NONE)
				m->cell[g] = (int32_t)count++;
		}
	}
	size_t nn = count ? count : 1;
	m->count = count;
	m->ijk = malloc(sizeof(*m->ijk) * 3 * nn);
	m->nbr = malloc(sizeof(*m->nbr) * 6 * nn);
	m->temperature = malloc(sizeof(*m->temperature) * nn);
	m->latent = malloc(sizeof(*m->latent) * nn);
	m->water = malloc(sizeof(*m->water) * nn);
	m->alive = malloc(nn);
	if (!m->ijk || !m->nbr || !m->temperature || !m->latent || !m->water || !m->alive)
		goto err_nomem;

	uint32_t next = 0;
	for (int p = 0; p < n; p++) {
		const struct thaw_ice *q = parts[p];
		int64_t off[3];
		part_offset(q, h, lo, off);
		for (uint32_t i = 0; i < q->count; i++) {
			int32_t g3[3];
			size_t g = merged_cell(q->ijk + 3 * (size_t)i, off, dims, g3);
			/* Claimed in the same order as above, so the owner is next. */
			if (m->cell[g] != (int32_t)next)
				continue;
			memcpy(m->ijk + 3 * (size_t)next, g3, sizeof(g3));
			m->temperature[next] = q->temperature[i];
			m->latent[next] = q->latent[i];
			m->water[next] = q->water[i];
			m->alive[next] = q->alive[i];
			next++;
		}
	}
	m->method = parts[0]->method;
	m->density = parts[0]->density;
	m->heat_capacity = parts[0]->heat_capacity;
	m->latent_heat = parts[0]->latent_heat;
	thaw_ice_update_neighbours(m);
	*out = m;
	return THAW_OK;

err_nomem:
	thaw_ice_free(m);
	return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory merging ice");
}
