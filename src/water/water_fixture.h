/*
 * water_fixture.h — hand-built ice and water for the water tests and the
 * benchmark, so they do not wait on the voxelizer: an nx * ny * nz lattice
 * whose fill[] (x fastest; NULL = every cell) says which cells hold ice,
 * with the voxelizer's material and neighbour order.  Header-only and
 * static inline: each program that includes it gets its own copy.
 */
#ifndef THAW_WATER_FIXTURE_H
#define THAW_WATER_FIXTURE_H

#include <stdlib.h>
#include <string.h>

#include "thaw/voxel.h"
#include "thaw/water.h"

/* Uniform in [0, 1) from a 32-bit LCG (Numerical Recipes' constants): the
 * tests' scenes are the same on every machine.  *state is the seed. */
static inline double fixture_uniform(unsigned *state)
{
	*state = *state * 1664525u + 1013904223u;
	return (*state >> 8 & 0xffffff) / 16777216.0;
}

/* The solver a validation test runs: DFSPH when its first argument is
 * "dfsph" (the dfsph twin of each test in src/water/meson.build). */
static inline int fixture_solver(int argc, char **argv)
{
	return argc > 1 && !strcmp(argv[1], "dfsph") ? THAW_WATER_DFSPH : THAW_WATER_WCSPH;
}

/* Every quantum the state holds: virtual water on the ice and particles. */
static inline int64_t fixture_quanta(const struct thaw_water *w)
{
	int64_t s = 0;
	for (uint32_t i = 0; i < w->ice_count; i++)
		s += w->ice_vq[i];
	for (uint32_t p = 0; p < w->count; p++)
		s += w->vq[p];
	return s;
}

static inline void fixture_ice_free(struct thaw_ice *ice)
{
	thaw_ice_free(ice);
}

/* Every particle alive at `temperature` K, no latent heat, no water; the
 * lattice's min corner at origin (m). */
static inline struct thaw_ice *fixture_ice(int nx, int ny, int nz, const unsigned char *fill,
					   float h, const float origin[3], float temperature)
{
	struct thaw_ice *ice = NULL;
	thaw_ice_from_cells((const int32_t[3]){nx, ny, nz}, origin, h, fill, temperature, &ice,
			    NULL);
	return ice;
}

/* A box of bx * by * bz cells filled with ice, `margin` empty cells around
 * it on every side, and the box's bottom face at y = 0 (the lattice origin
 * is at -margin h). */
static inline struct thaw_ice *fixture_block(int bx, int by, int bz, int margin, float h,
					     float temperature)
{
	int nx = bx + 2 * margin, ny = by + 2 * margin, nz = bz + 2 * margin;
	unsigned char *fill = calloc((size_t)nx * ny * nz, 1);
	if (!fill)
		return NULL;
	for (int z = margin; z < margin + bz; z++)
		for (int y = margin; y < margin + by; y++)
			for (int x = margin; x < margin + bx; x++)
				fill[((size_t)z * ny + y) * nx + x] = 1;
	float origin[3] = {-margin * h, -margin * h, -margin * h};
	struct thaw_ice *ice = fixture_ice(nx, ny, nz, fill, h, origin, temperature);
	free(fill);
	return ice;
}

/* Index of the particle in lattice cell (x, y, z), or -1. */
static inline int32_t fixture_at(const struct thaw_ice *ice, int x, int y, int z)
{
	if (x < 0 || y < 0 || z < 0 || x >= ice->dims[0] || y >= ice->dims[1] || z >= ice->dims[2])
		return -1;
	return ice->cell[((size_t)z * ice->dims[1] + y) * ice->dims[0] + x];
}

/* n particles on a cubic lattice of spacing dx filling [lo, lo + counts dx)
 * (cell centres), into pos (3 floats each); returns how many. */
static inline uint32_t fixture_water_box(const float lo[3], const int counts[3], float dx,
					 float *pos)
{
	uint32_t n = 0;
	for (int z = 0; z < counts[2]; z++)
		for (int y = 0; y < counts[1]; y++)
			for (int x = 0; x < counts[0]; x++) {
				pos[3 * n] = lo[0] + (x + 0.5f) * dx;
				pos[3 * n + 1] = lo[1] + (y + 0.5f) * dx;
				pos[3 * n + 2] = lo[2] + (z + 0.5f) * dx;
				n++;
			}
	return n;
}

#endif
