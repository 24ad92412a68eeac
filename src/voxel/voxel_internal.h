/*
 * Private to the voxel stage: the lattice being classified and the two
 * inside tests that fill a cell mask from it.
 */
#ifndef THAW_VOXEL_INTERNAL_H
#define THAW_VOXEL_INTERNAL_H

#include <stdint.h>

#include "thaw/common.h"
#include "thaw/mesh.h"

/* Lattice limits: parity.c's integer grid needs at most 2^12 cells a side;
 * 2^27 cells are 640 MiB of cell[] and mask. */
#define MAX_DIM	  4096
#define MAX_CELLS (1u << 27)

/* Cell (i, j, k) has centre o + (ijk + 0.5) h; o and h are the float values
 * stored in struct thaw_ice, widened, so that the centres tested here are
 * the positions other stages compute. */
struct lattice {
	int32_t n[3];
	double o[3];
	double h;
};

static inline size_t lattice_index(const struct lattice *L, int32_t i, int32_t j, int32_t k)
{
	return (size_t)i + (size_t)L->n[0] * ((size_t)j + (size_t)L->n[1] * (size_t)k);
}

/* Thesis 3.1 scan conversion: rows along `axis` (0 x, 1 y, 2 z), even-odd
 * rule.  Sets inside[cell] = 1 for cells inside; *odd_rows (may be NULL)
 * gets the number of rows that cross the surface an odd number of times,
 * which a closed mesh never has.  THAW_ERR_NOMEM only. */
enum thaw_status voxel_parity(const struct thaw_mesh *m, const struct lattice *L, int axis,
			      uint8_t *inside, uint32_t *odd_rows, struct thaw_error *err);

/* Generalized winding number (Jacobson et al. 2013) at every cell centre
 * inside the box [lo, hi]; inside[cell] = 1 where sign * w > 0.5.  Cells
 * outside the box are left alone.  THAW_ERR_NOMEM only. */
enum thaw_status voxel_winding(const struct thaw_mesh *m, const struct lattice *L,
			       const float lo[3], const float hi[3], double sign, uint8_t *inside,
			       struct thaw_error *err);

/* The winding-number evaluator on its own (tests compare the far-field
 * approximation with the exact sum). */
struct winding_tree;
enum thaw_status winding_tree_build(const struct thaw_mesh *m, struct winding_tree **out,
				    struct thaw_error *err);
/* Far-field approximated w at p. */
double winding_tree_eval(const struct winding_tree *t, const double p[3]);
/* Exact w at p: the solid-angle sum over every triangle. */
double winding_exact(const struct thaw_mesh *m, const double p[3]);
void winding_tree_free(struct winding_tree *t);

#endif
