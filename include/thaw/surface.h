/*
 * thaw/surface.h — the ice surface by marching cubes over the potential
 * field of the ice particles (thesis 3.6, Eq. 3.16-3.19).
 *
 *   // C twin: one call, a malloc'd triangle soup.
 *   float *verts = NULL;
 *   uint32_t tris = 0;
 *   struct thaw_surface_grid grid;
 *   if (thaw_surface_extract_ref(ice, &(struct thaw_surface_params){0}, &verts, &tris,
 *                                &grid, &err)) ...
 *   free(verts);
 *
 *   // OpenCL: two passes over the thermal stage's particle buffers.
 *   struct thaw_surface_cl *sc = NULL;
 *   thaw_surface_cl_create(cl, ice, &(struct thaw_surface_params){0}, &sc, &err);
 *   thaw_surface_cl_count(sc, ice, cell, latent, water, alive, &tris, &err);
 *   ... make verts_mem hold at least tris * 18 floats ...
 *   thaw_surface_cl_emit(sc, verts_mem, &err);   // enqueued only
 *   thaw_surface_cl_destroy(sc);
 *
 * The soup: 3 vertices per triangle, THAW_VERTEX_FLOATS floats per vertex
 * (position m, then unit outward normal), triangles counter-clockwise seen
 * from outside the ice.  Triangles come in grid-cell order (x fastest),
 * then table order within a cell, in both paths, so the C and CL outputs
 * match triangle by triangle.  The surface is closed: every edge of the
 * welded mesh is shared by two triangles, traversed in opposite directions.
 *
 * Zero fields of struct thaw_surface_params mean the documented default;
 * the derivation of the default iso is in docs/surface.md.
 */
#ifndef THAW_SURFACE_H
#define THAW_SURFACE_H

#include <stdint.h>

#include <CL/cl.h>

#include "thaw/clctx.h"
#include "thaw/common.h"
#include "thaw/mesh.h"
#include "thaw/voxel.h"

#define THAW_VERTEX_FLOATS 6

/* R in voxel sizes.  Below 1.25 each particle is nearly alone in the field
 * and flat faces turn lumpy (docs/surface.md). */
#define THAW_SURFACE_DEFAULT_SUPPORT	 1.5f
#define THAW_SURFACE_MIN_SUPPORT	 1.25f
#define THAW_SURFACE_MAX_SUPPORT	 4.0f
#define THAW_SURFACE_MAX_CELLS_PER_VOXEL 4
/* The normals' blur, sigma in voxel sizes (docs/surface.md, "Normals"). */
#define THAW_SURFACE_DEFAULT_NORMAL_SIGMA 1.0f
#define THAW_SURFACE_MIN_NORMAL_SIGMA	  0.25f
#define THAW_SURFACE_MAX_NORMAL_SIGMA	  2.0f
#define THAW_SURFACE_RAW_NORMALS	  (-1.0f) /* normal_sigma: -grad Phi itself */

struct thaw_surface_params {
	float support;	     /* R in voxel sizes, in [1.25, 4]; 0 = 1.5 */
	float iso;	     /* threshold, > 0; 0 = derived so an untouched block's
			      * faces sit on the voxel boundary */
	int cells_per_voxel; /* grid cells per voxel edge, 1..4; 0 = 1 */
	int use_water;	     /* 1 adds E_wv of Eq. 3.19 (virtual water); 0 = off */
	float normal_sigma;  /* the normals come from -grad of Phi blurred by a
			      * Gaussian of this sigma (voxel sizes, in [0.25, 2]);
			      * 0 = THAW_SURFACE_DEFAULT_NORMAL_SIGMA,
			      * THAW_SURFACE_RAW_NORMALS = from Phi itself.  The
			      * vertex positions never depend on it. */
};

/* The marching grid: dims[] vertices per axis at spacing m, vertex 0 at
 * origin; bmin/bmax bound every vertex the extractor can emit. */
struct thaw_surface_grid {
	int dims[3];
	float origin[3];
	float spacing;
	float bmin[3], bmax[3];
};

/** The default iso for a support R (voxel sizes): the largest value Phi
 *  takes on the face plane of a half-space of untouched particles, raised
 *  by 1e-4 of itself so that no grid vertex ties with it. */
float thaw_surface_default_iso(float support);

/**
 * C twin of the two CL passes.  On THAW_OK, *verts is a malloc'd soup of
 * 18 floats per triangle (caller frees; NULL when *tri_count is 0) and
 * *grid (may be NULL) describes the grid.  THAW_ERR_RANGE for bad params
 * or an ice with h <= 0, a negative size or no material; THAW_ERR_NOMEM.
 */
enum thaw_status thaw_surface_extract_ref(const struct thaw_ice *ice,
					  const struct thaw_surface_params *p, float **verts,
					  uint32_t *tri_count, struct thaw_surface_grid *grid,
					  struct thaw_error *err);

struct thaw_surface_cl;

/**
 * Build the kernels and the per-grid buffers for ice's lattice (its dims,
 * origin and h are fixed from here on; particles may melt).  cl is
 * borrowed and must outlive *out.  Caller owns *out.
 */
enum thaw_status thaw_surface_cl_create(struct thaw_cl *cl, const struct thaw_ice *ice,
					const struct thaw_surface_params *p,
					struct thaw_surface_cl **out, struct thaw_error *err);

/**
 * Pass 1: field + per-cell triangle counts + prefix sum on the device;
 * reads back only the total into *tri_count.  The particle arrays are the
 * thermal stage's CL buffers: cell (int per lattice cell, -1 none), latent
 * (float per particle), water (float per particle), alive (uchar per
 * particle).  ice gives the material and must have the lattice sc was made
 * for (THAW_ERR_RANGE otherwise).
 */
enum thaw_status thaw_surface_cl_count(struct thaw_surface_cl *sc, const struct thaw_ice *ice,
				       cl_mem cell, cl_mem latent, cl_mem water, cl_mem alive,
				       uint32_t *tri_count, struct thaw_error *err);

/**
 * Pass 2: write the triangles the last count found into verts_out (a
 * caller-owned buffer of at least tri_count * 18 floats, possibly
 * GL-shared; THAW_ERR_RANGE if smaller).  Enqueued only; no clFinish.
 * With a count of 0, verts_out may be NULL.
 */
enum thaw_status thaw_surface_cl_emit(struct thaw_surface_cl *sc, cl_mem verts_out,
				      struct thaw_error *err);

/** The grid sc was built with. */
void thaw_surface_grid_of(const struct thaw_surface_cl *sc, struct thaw_surface_grid *grid);

/** Release sc; accepts NULL. */
void thaw_surface_cl_destroy(struct thaw_surface_cl *sc);

/**
 * Weld a soup into an indexed mesh (for tests and export): vertices whose
 * positions are bit-for-bit equal become one (-0 equals +0); the first
 * occurrence's normal is kept.  Both extractors compute a shared edge's
 * point identically in every cell, so their soups weld exactly.  Caller
 * owns *out (thaw_mesh_free).  THAW_ERR_NOMEM.
 */
enum thaw_status thaw_surface_weld(const float *verts, uint32_t tri_count, struct thaw_mesh **out,
				   struct thaw_error *err);

#endif
