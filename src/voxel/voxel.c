/*
 * Thesis 3.1: a mesh becomes a lattice of cells, each inside cell one ice
 * particle.  This file sets up the lattice, picks the inside test and turns
 * the cell mask into struct thaw_ice; parity.c and winding.c hold the two
 * inside tests.
 */
#include "thaw/voxel.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "thaw/import.h"
#include "voxel_internal.h"

_Static_assert(MAX_DIM == THAW_VOXEL_MAX_DIM && MAX_CELLS == THAW_VOXEL_MAX_CELLS,
	       "voxel.h states the lattice limits");
/* Rows run along this axis.  Along y (up), the bunny's open base lets plain
 * parity leak whole columns (see docs/voxelization.md). */
#define PARITY_AXIS 1

const char *thaw_voxel_method_name(enum thaw_voxel_method m)
{
	switch (m) {
	case THAW_VOXEL_AUTO:
		return "auto";
	case THAW_VOXEL_PARITY:
		return "parity";
	case THAW_VOXEL_WINDING:
		return "winding";
	}
	return "unknown";
}

void thaw_ice_free(struct thaw_ice *ice)
{
	if (!ice)
		return;
	free(ice->ijk);
	free(ice->nbr);
	free(ice->cell);
	free(ice->temperature);
	free(ice->latent);
	free(ice->water);
	free(ice->alive);
	free(ice);
}

void thaw_ice_update_neighbours(struct thaw_ice *ice)
{
	/* Direction k steps axis k / 2 by -1 (k even) or +1 (k odd). */
	uint32_t alive = 0;
	for (uint32_t p = 0; p < ice->count; p++) {
		int32_t *nb = ice->nbr + 6 * (size_t)p;
		const int32_t *c = ice->ijk + 3 * (size_t)p;
		alive += ice->alive[p] != 0;
		for (int k = 0; k < 6; k++) {
			int32_t q[3] = {c[0], c[1], c[2]};
			q[k / 2] += (k & 1) ? 1 : -1;
			nb[k] = THAW_NBR_NONE;
			if (!ice->alive[p] || q[k / 2] < 0 || q[k / 2] >= ice->dims[k / 2])
				continue;
			int32_t o = ice->cell[(size_t)q[0] +
					      (size_t)ice->dims[0] *
						      ((size_t)q[1] + (size_t)ice->dims[1] * q[2])];
			if (o >= 0 && ice->alive[o])
				nb[k] = o;
		}
	}
	ice->alive_count = alive;
}

/* An ice body of `count` particles on lattice L, every array allocated. */
static struct thaw_ice *ice_alloc(const int32_t dims[3], const float origin[3], float h,
				  uint32_t count)
{
	struct thaw_ice *ice = calloc(1, sizeof(*ice));
	if (!ice)
		return NULL;
	size_t cells = (size_t)dims[0] * dims[1] * dims[2], n = count ? count : 1;
	memcpy(ice->dims, dims, sizeof(ice->dims));
	memcpy(ice->origin, origin, sizeof(ice->origin));
	ice->h = h;
	ice->count = count;
	ice->ijk = malloc(sizeof(*ice->ijk) * 3 * n);
	ice->nbr = malloc(sizeof(*ice->nbr) * 6 * n);
	ice->cell = malloc(sizeof(*ice->cell) * cells);
	ice->temperature = malloc(sizeof(*ice->temperature) * n);
	ice->latent = calloc(n, sizeof(*ice->latent));
	ice->water = calloc(n, sizeof(*ice->water));
	ice->alive = malloc(n);
	if (!ice->ijk || !ice->nbr || !ice->cell || !ice->temperature || !ice->latent ||
	    !ice->water || !ice->alive) {
		thaw_ice_free(ice);
		return NULL;
	}
	for (size_t c = 0; c < cells; c++)
		ice->cell[c] = THAW_NBR_NONE;
	ice->density = THAW_ICE_DENSITY;
	ice->heat_capacity = THAW_ICE_HEAT_CAPACITY;
	ice->latent_heat = THAW_ICE_LATENT_HEAT;
	return ice;
}

enum thaw_status thaw_ice_from_cells(const int32_t dims[3], const float origin[3], float h,
				     const uint8_t *fill, float temperature, struct thaw_ice **out,
				     struct thaw_error *err)
{
	size_t cells = (size_t)dims[0] * dims[1] * dims[2];
	uint32_t count = 0;
	for (size_t c = 0; c < cells; c++)
		count += !fill || fill[c];
	struct thaw_ice *ice =
		ice_alloc(dims, origin ? origin : (const float[3]){0, 0, 0}, h, count);
	if (!ice)
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL,
				      "out of memory for %u particles", count);
	/* Particles in cell order, x fastest: the order every stage expects. */
	uint32_t p = 0;
	for (int32_t k = 0; k < dims[2]; k++)
		for (int32_t j = 0; j < dims[1]; j++)
			for (int32_t i = 0; i < dims[0]; i++) {
				size_t c = (size_t)i +
					   (size_t)dims[0] * ((size_t)j + (size_t)dims[1] * k);
				if (fill && !fill[c])
					continue;
				ice->cell[c] = (int32_t)p;
				ice->ijk[3 * (size_t)p] = i;
				ice->ijk[3 * (size_t)p + 1] = j;
				ice->ijk[3 * (size_t)p + 2] = k;
				ice->temperature[p] = temperature;
				ice->alive[p] = 1;
				p++;
			}
	thaw_ice_update_neighbours(ice);
	*out = ice;
	return THAW_OK;
}

static enum thaw_status make_lattice(const struct thaw_mesh_report *r,
				     const struct thaw_voxel_desc *d, struct lattice *L,
				     float origin[3], float *h_out, struct thaw_error *err)
{
	double size[3], longest = 0.0;
	for (int a = 0; a < 3; a++) {
		size[a] = (double)r->bmax[a] - r->bmin[a];
		longest = fmax(longest, size[a]);
	}
	if (!(longest > 0.0))
		return thaw_error_set(err, THAW_ERR_MODEL, NULL, 0, 0, NULL,
				      "mesh is a single point; nothing to voxelize");
	int res = d->resolution ? d->resolution : THAW_VOXEL_RESOLUTION;
	if (d->h == 0.0f && (res < 1 || res > MAX_DIM - 2 * THAW_VOXEL_MARGIN))
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, "resolution",
				      "must be in [1, %d], got %d", MAX_DIM - 2 * THAW_VOXEL_MARGIN,
				      res);
	if (!(d->h >= 0.0f) || !isfinite(d->h))
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, "h",
				      "must be > 0 m (or 0 for longest side / resolution), got %g",
				      d->h);
	float h = d->h > 0.0f ? d->h : (float)(longest / res);
	if (!(h > 0.0f))
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, "h",
				      "voxel size underflows");

	for (int a = 0; a < 3; a++) {
		double lo, n;
		if (d->snap) {
			/* Whole cells of the world grid k h, the margin beyond the
			 * cells that hold the box's ends. */
			lo = floor(r->bmin[a] / (double)h) - THAW_VOXEL_MARGIN;
			n = floor(r->bmax[a] / (double)h) + 1 + THAW_VOXEL_MARGIN - lo;
			origin[a] = (float)(lo * h);
		} else {
			/* Cells to cover the box (a side of exactly res cells must not
			 * become res + 1 by rounding), centred on it. */
			double cover = fmax(1.0, ceil(size[a] / h * (1.0 - 1e-6)));
			n = cover + 2 * THAW_VOXEL_MARGIN;
			origin[a] = (float)(0.5 * ((double)r->bmin[a] + r->bmax[a]) - 0.5 * n * h);
		}
		if (n > MAX_DIM)
			return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, "h",
					      "lattice would be %.0f cells along axis %d (max %d)",
					      n, a, MAX_DIM);
		L->n[a] = (int32_t)n;
		L->o[a] = origin[a];
	}
	if ((double)L->n[0] * L->n[1] * L->n[2] > MAX_CELLS)
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, "h",
				      "lattice of %d x %d x %d cells is above %u", L->n[0], L->n[1],
				      L->n[2], MAX_CELLS);
	L->h = h;
	*h_out = h;
	return THAW_OK;
}

enum thaw_status thaw_voxel_lattice(const struct thaw_mesh_report *r,
				    const struct thaw_voxel_desc *desc, int32_t dims[3],
				    float origin[3], float *h, struct thaw_error *err)
{
	static const struct thaw_voxel_desc zero;
	struct lattice L;
	float o[3], hh = 0.0f;
	enum thaw_status s = make_lattice(r, desc ? desc : &zero, &L, o, &hh, err);
	if (s)
		return s;
	for (int a = 0; a < 3; a++) {
		dims[a] = L.n[a];
		if (origin)
			origin[a] = o[a];
	}
	if (h)
		*h = hh;
	return THAW_OK;
}

static enum thaw_status check_mesh(const struct thaw_mesh *m, struct thaw_error *err)
{
	if (!m || !m->triangle_count || !m->vertex_count || !m->positions || !m->indices)
		return thaw_error_set(err, THAW_ERR_MODEL, NULL, 0, 0, NULL, "mesh is empty");
	for (size_t i = 0; i < 3 * (size_t)m->triangle_count; i++)
		if (m->indices[i] >= m->vertex_count)
			return thaw_error_set(err, THAW_ERR_MODEL, NULL, 0, 0, NULL,
					      "triangle %zu uses vertex %u of %u", i / 3,
					      m->indices[i], m->vertex_count);
	for (size_t i = 0; i < 3 * (size_t)m->vertex_count; i++)
		if (!isfinite(m->positions[i]))
			return thaw_error_set(err, THAW_ERR_MODEL, NULL, 0, 0, NULL,
					      "vertex %zu is not finite", i / 3);
	return THAW_OK;
}

enum thaw_status thaw_voxelize(const struct thaw_mesh *mesh, const struct thaw_voxel_desc *desc,
			       struct thaw_ice **out, struct thaw_error *err)
{
	static const struct thaw_voxel_desc zero;
	const struct thaw_voxel_desc *d = desc ? desc : &zero;
	struct thaw_mesh_report rep;
	struct lattice L;
	float origin[3], h = 0.0f;
	enum thaw_status s;

	*out = NULL;
	if ((s = check_mesh(mesh, err)))
		return s;
	thaw_mesh_analyze(mesh, &rep);
	if ((s = make_lattice(&rep, d, &L, origin, &h, err)))
		return s;
	if ((unsigned)d->method > THAW_VOXEL_WINDING)
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, "method",
				      "unknown voxelization method %d", (int)d->method);
	enum thaw_voxel_method method = d->method;
	if (method == THAW_VOXEL_AUTO)
		method = rep.closed ? THAW_VOXEL_PARITY : THAW_VOXEL_WINDING;

	size_t cells = (size_t)L.n[0] * L.n[1] * L.n[2];
	uint8_t *inside = calloc(cells, 1);
	if (!inside)
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL,
				      "out of memory for %zu cells", cells);
	double t0 = thaw_now_ms();
	uint32_t odd = 0;
	if (method == THAW_VOXEL_PARITY)
		s = voxel_parity(mesh, &L, PARITY_AXIS, inside, &odd, err);
	else
		s = voxel_winding(mesh, &L, rep.bmin, rep.bmax, rep.volume < 0.0 ? -1.0 : 1.0,
				  inside, err);
	if (s)
		goto err_inside;

	uint32_t count = 0;
	for (size_t c = 0; c < cells; c++)
		count += inside[c];
	if (!count) {
		s = thaw_error_set(err, THAW_ERR_MODEL, NULL, 0, 0, NULL,
				   "no cell centre is inside the mesh (h = %g m, %s)", h,
				   thaw_voxel_method_name(method));
		goto err_inside;
	}
	struct thaw_ice *ice = NULL;
	float temp = d->temperature > 0.0f ? d->temperature : THAW_VOXEL_TEMPERATURE;
	if ((s = thaw_ice_from_cells(L.n, origin, h, inside, temp, &ice, err)))
		goto err_inside;
	ice->method = method;
	thaw_log_verbose("voxel: %u particles on %d x %d x %d, h = %g m, %s, %.1f ms, %u odd rows",
			 count, L.n[0], L.n[1], L.n[2], h, thaw_voxel_method_name(method),
			 thaw_now_ms() - t0, odd);
	free(inside);
	*out = ice;
	return THAW_OK;

err_inside:
	free(inside);
	return s;
}
