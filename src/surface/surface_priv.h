/*
 * surface_priv.h — what the C and CL paths of the surface stage share
 * besides cl/shared/surface.h: the one setup function and the table
 * generator.  Tests include it to drive marching cubes on hand-made fields.
 */
#ifndef THAW_SURFACE_PRIV_H
#define THAW_SURFACE_PRIV_H

#include "shared/surface.h"
#include "thaw/surface.h"

/* Fill table (THAW_SURFACE_CASES * THAW_SURFACE_STRIDE ints).  Returns 0,
 * or -1 if the generator's own consistency checks fail. */
int surface_mc_table(thaw_i32 *table);

/* Validate ice and params and derive the kernel parameters and the grid;
 * both paths call this, so they cannot disagree on a parameter. */
enum thaw_status surface_setup(const struct thaw_ice *ice, const struct thaw_surface_params *p,
			       struct thaw_surface_k *k, struct thaw_surface_grid *grid,
			       struct thaw_error *err);

/* Number of grid vertices and cells of k. */
size_t surface_vertex_count(const struct thaw_surface_k *k);
size_t surface_cell_count(const struct thaw_surface_k *k);

/* Marching cubes over a field already sampled on k's grid: count, prefix
 * sum, emit, exactly as the CL passes do; positions from field, normals
 * from nfield (field itself for the raw normals).  *verts malloc'd (NULL
 * if no triangle). */
enum thaw_status surface_march_ref(const struct thaw_surface_k *k, const float *field,
				   const float *nfield, const thaw_i32 *table, float **verts,
				   uint32_t *tri_count, struct thaw_error *err);

/* The normals' field: field blurred along x, y, then z with k's weights
 * (thaw_surface_blur_at), into a malloc'd *out of k's vertex count. */
enum thaw_status surface_blur_ref(const struct thaw_surface_k *k, const float *field, float **out,
				  struct thaw_error *err);

#endif
