/*
 * C twin of cl/surface.cl: the same per-element functions, run in loops.
 */
#include <stdlib.h>

#include "surface_priv.h"

enum thaw_status surface_march_ref(const struct thaw_surface_k *k, const float *field,
				   const float *nfield, const thaw_i32 *table, float **verts,
				   uint32_t *tri_count, struct thaw_error *err)
{
	size_t ncells = surface_cell_count(k);
	*verts = NULL;
	*tri_count = 0;
	uint32_t *offset = malloc((ncells + 1) * sizeof(*offset));
	if (!offset)
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
	/* Exclusive prefix sum over cells in cell order: the CL scan's result. */
	uint64_t total = 0;
	for (size_t c = 0; c < ncells; c++) {
		offset[c] = (uint32_t)total;
		total += (uint64_t)thaw_surface_tri_count(k, field, table, (thaw_u32)c);
	}
	offset[ncells] = (uint32_t)total;
	if (total > UINT32_MAX / THAW_SURFACE_FLOATS_PER_TRI) {
		free(offset);
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, NULL,
				      "surface: %llu triangles is too many",
				      (unsigned long long)total);
	}
	if (total == 0) {
		free(offset);
		return THAW_OK;
	}
	float *out = malloc((size_t)total * THAW_SURFACE_FLOATS_PER_TRI * sizeof(float));
	if (!out) {
		free(offset);
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
	}
	for (size_t c = 0; c < ncells; c++)
		if (offset[c + 1] != offset[c])
			thaw_surface_emit_cell(k, field, nfield, table, (thaw_u32)c,
					       out + (size_t)offset[c] *
							       THAW_SURFACE_FLOATS_PER_TRI);
	free(offset);
	*verts = out;
	*tri_count = (uint32_t)total;
	return THAW_OK;
}

enum thaw_status surface_blur_ref(const struct thaw_surface_k *k, const float *field, float **out,
				  struct thaw_error *err)
{
	size_t nv = surface_vertex_count(k);
	float *a = malloc(nv * sizeof(float)), *b = malloc(nv * sizeof(float));
	*out = NULL;
	if (!a || !b) {
		free(a);
		free(b);
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
	}
	/* x: field -> a, y: a -> b, z: b -> a, as the CL passes run */
	for (size_t v = 0; v < nv; v++)
		a[v] = thaw_surface_blur_at(k, (thaw_u32)v, 0, field);
	for (size_t v = 0; v < nv; v++)
		b[v] = thaw_surface_blur_at(k, (thaw_u32)v, 1, a);
	for (size_t v = 0; v < nv; v++)
		a[v] = thaw_surface_blur_at(k, (thaw_u32)v, 2, b);
	free(b);
	*out = a;
	return THAW_OK;
}

enum thaw_status thaw_surface_extract_ref(const struct thaw_ice *ice,
					  const struct thaw_surface_params *p, float **verts,
					  uint32_t *tri_count, struct thaw_surface_grid *grid,
					  struct thaw_error *err)
{
	struct thaw_surface_k k;
	*verts = NULL;
	*tri_count = 0;
	enum thaw_status st = surface_setup(ice, p, &k, grid, err);
	if (st)
		return st;
	size_t ncell = (size_t)k.lat[0] * (size_t)k.lat[1] * (size_t)k.lat[2];
	if (ncell && !ice->cell)
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, "ice.cell",
				      "lattice of %zu cells has no cell index", ncell);
	if (ice->count && (!ice->latent || !ice->water || !ice->alive))
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, "ice.latent",
				      "%u particles but no latent/water/alive arrays", ice->count);

	thaw_i32 *table = malloc(sizeof(thaw_i32) * THAW_SURFACE_CASES * THAW_SURFACE_STRIDE);
	size_t nv = surface_vertex_count(&k);
	float *field = malloc(nv * sizeof(float));
	float *strength = malloc((ice->count ? ice->count : 1) * sizeof(float));
	if (!table || !field || !strength) {
		st = thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
		goto err_alloc;
	}
	if (surface_mc_table(table)) {
		st = thaw_error_set(err, THAW_ERR_INTERNAL, NULL, 0, 0, NULL,
				    "surface: case table generator failed its checks");
		goto err_alloc;
	}
	for (uint32_t j = 0; j < ice->count; j++)
		strength[j] = thaw_surface_particle(&k, j, ice->latent, ice->water, ice->alive);
	for (size_t v = 0; v < nv; v++)
		field[v] = thaw_surface_field_at(&k, (thaw_u32)v, ice->cell, strength);
	float *blurred = NULL;
	if (k.nradius > 0 && (st = surface_blur_ref(&k, field, &blurred, err)))
		goto err_alloc;
	st = surface_march_ref(&k, field, blurred ? blurred : field, table, verts, tri_count, err);

err_alloc:
	free(blurred);
	free(strength);
	free(field);
	free(table);
	return st;
}
