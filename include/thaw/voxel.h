/*
 * thaw/voxel.h — ice particles on a voxel lattice (thesis 3.1).
 *
 *   struct thaw_ice *ice = NULL;
 *   thaw_voxelize(mesh, &(struct thaw_voxel_desc){ .resolution = 32 }, &ice, &err);
 *   // several bodies in one lattice: voxelize each with the same .h and
 *   // .snap = 1, then thaw_ice_merge(parts, n, &ice, &err)
 *   ... thermal stages mutate ice->temperature / latent / water / alive / nbr ...
 *   thaw_ice_free(ice);
 *
 * Layout is structure-of-arrays so that each array can be a CL buffer as is.
 * Particle i sits at the centre of lattice cell ijk[3i..3i+2]:
 *   position = origin + (ijk + 0.5) * h.
 * nbr[6i + k] is the index of the 6-neighbour in direction k
 * (k: 0 -x, 1 +x, 2 -y, 3 +y, 4 -z, 5 +z; y is up), or -1 if none (air).
 */
#ifndef THAW_VOXEL_H
#define THAW_VOXEL_H

#include <stdint.h>

#include "thaw/common.h"
#include "thaw/mesh.h"

#define THAW_NBR_NONE (-1)

enum thaw_voxel_method {
	THAW_VOXEL_AUTO = 0, /* parity for closed meshes, winding number otherwise */
	THAW_VOXEL_PARITY,   /* scan conversion, even-odd along rows (thesis 3.1) */
	THAW_VOXEL_WINDING,  /* generalized winding number (robust to holes) */
};

struct thaw_ice {
	int32_t dims[3]; /* lattice size nx, ny, nz (cells) */
	float origin[3]; /* world position of the lattice's min corner, m */
	float h;	 /* voxel edge length, m */
	uint32_t count;	 /* particles (alive or not; indices never move) */
	uint32_t alive_count;
	enum thaw_voxel_method method; /* the one that ran */
	int32_t *ijk;		       /* 3 * count */
	int32_t *nbr;		       /* 6 * count */
	int32_t *cell;	    /* dims[0]*dims[1]*dims[2]: particle index or -1, x fastest */
	float *temperature; /* K */
	float *latent;	    /* J: latent heat absorbed, E_i of Eq. 3.8 */
	float *water;	    /* m^3: virtual water volume V_i */
	uint8_t *alive;	    /* 1 = ice */
	/* Material (SI), set by the voxelizer from the desc. */
	float density;	     /* kg/m^3, 917 */
	float heat_capacity; /* J/(kg K), 2090 */
	float latent_heat;   /* J/kg, 333550 */
};

/* The desc's defaults (the scene's ice[].resolution and ice[].temperature). */
#define THAW_VOXEL_RESOLUTION  32
#define THAW_VOXEL_TEMPERATURE 263.15f /* K: -10 °C */

struct thaw_voxel_desc {
	int resolution;	   /* voxels along the longest side; 0 = THAW_VOXEL_RESOLUTION */
	float temperature; /* initial K; 0 = THAW_VOXEL_TEMPERATURE */
	enum thaw_voxel_method method;
	float h;  /* voxel edge, m; 0 = longest side / resolution */
	int snap; /* 1: origin on integer multiples of h (world), so
		     bodies voxelized apart can be merged */
};

/* The lattice always keeps this many empty cells beyond the mesh's bounding
 * box on every side (room for the marching-cubes stage). */
#define THAW_VOXEL_MARGIN 2

/* The largest lattice thaw_voxelize and thaw_ice_merge build: cells a side,
 * cells in all. */
#define THAW_VOXEL_MAX_DIM   4096
#define THAW_VOXEL_MAX_CELLS (1u << 27)

/* Material of ice (SI), as thaw_voxelize sets it. */
#define THAW_ICE_DENSITY       917.0f	 /* kg/m^3 */
#define THAW_ICE_HEAT_CAPACITY 2090.0f	 /* J/(kg K) */
#define THAW_ICE_LATENT_HEAT   333550.0f /* J/kg: the thesis's 79720 cal/kg x 4.184 J/cal */

/**
 * Voxelize a closed or open mesh (world coordinates) into ice particles
 * (thesis 3.1).  Cell (i, j, k) is ice when its centre origin + (ijk + 0.5) h
 * is inside the mesh: by even-odd crossings along vertical rows (PARITY,
 * exact integer predicates, so a row through an edge or a vertex counts
 * consistently), or by generalized winding number w > 0.5, evaluated at the
 * centres inside the mesh's bounding box (WINDING; w is negated for a mesh
 * whose signed volume is negative).  AUTO runs PARITY on closed meshes
 * (thaw_mesh_analyze), WINDING otherwise; ice->method says which ran.
 * Particles are numbered in cell order (x fastest); every one starts alive
 * at desc->temperature with no latent heat and no water.  desc may be NULL
 * (all defaults).  Caller owns *out.  Errors: THAW_ERR_MODEL if the mesh
 * is empty, flat, has a bad index or yields no particle; THAW_ERR_RANGE for
 * a bad resolution/h or a lattice above 4096 cells a side or 2^27 cells.
 */
enum thaw_status thaw_voxelize(const struct thaw_mesh *mesh, const struct thaw_voxel_desc *desc,
			       struct thaw_ice **out, struct thaw_error *err);

struct thaw_mesh_report; /* thaw/import.h */

/**
 * The lattice thaw_voxelize(mesh, desc) would build, without building it:
 * dims (cells), origin (m, may be NULL) and *h (m, may be NULL), from r =
 * thaw_mesh_analyze(mesh).  The same function thaw_voxelize runs, so its
 * THAW_ERR_RANGE (a bad resolution or h; key "resolution" or "h"), for a
 * lattice above THAW_VOXEL_MAX_DIM a side or THAW_VOXEL_MAX_CELLS, and its
 * THAW_ERR_MODEL for a mesh that is a single point, are the same too.
 */
enum thaw_status thaw_voxel_lattice(const struct thaw_mesh_report *r,
				    const struct thaw_voxel_desc *desc, int32_t dims[3],
				    float origin[3], float *h, struct thaw_error *err);

/**
 * Merge n bodies voxelized with the same h and desc.snap = 1 into one
 * lattice that spans them all.  Where bodies overlap, the cell keeps the
 * particle of the earliest part.  Per-particle state is copied; material and
 * method come from parts[0].  Caller owns *out; parts stay the caller's.
 * THAW_ERR_RANGE if h differs or an origin is not on the h grid.
 */
enum thaw_status thaw_ice_merge(struct thaw_ice *const *parts, int n, struct thaw_ice **out,
				struct thaw_error *err);

/** "auto", "parity" or "winding" ("unknown" otherwise); never NULL. */
const char *thaw_voxel_method_name(enum thaw_voxel_method m);

/**
 * Ice particles in the cells of a dims[0] x dims[1] x dims[2] lattice where
 * fill[c] != 0 (c = x + nx (y + ny z); fill NULL = every cell), numbered in
 * cell order, all alive at `temperature` K with no latent heat or water,
 * the ice material above and neighbours linked.  origin NULL = (0, 0, 0).
 * For scenes, tests and benches built by hand; thaw_voxelize ends here too.
 * Caller owns *out.  THAW_ERR_NOMEM.
 */
enum thaw_status thaw_ice_from_cells(const int32_t dims[3], const float origin[3], float h,
				     const uint8_t *fill, float temperature, struct thaw_ice **out,
				     struct thaw_error *err);

/** Rebuild nbr[] from cell[] and alive[] and recount alive_count: dead
 *  particles are nobody's neighbour, and have none themselves. */
void thaw_ice_update_neighbours(struct thaw_ice *ice);

/** Free the arrays and the struct; accepts NULL. */
void thaw_ice_free(struct thaw_ice *ice);

#endif
