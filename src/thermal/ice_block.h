/*
 * ice_block.h — hand-built ice for the thermal tests and benchmark, so they
 * do not wait on the voxelizer: an nx * ny * nz lattice where fill[] (x
 * fastest; NULL = every cell) says which cells hold a particle.  Header-only
 * and static: each program that includes it gets its own copy.
 */
#ifndef THAW_THERMAL_ICE_BLOCK_H
#define THAW_THERMAL_ICE_BLOCK_H

#include <stdlib.h>

#include "thaw/voxel.h"

static void ice_block_free(struct thaw_ice *ice)
{
	thaw_ice_free(ice);
}

/* Material as the voxelizer's defaults: 917 kg/m^3, 2090 J/(kg K),
 * 333550 J/kg; every particle at `temperature`, no latent heat or water. */
static struct thaw_ice *ice_block_new(int nx, int ny, int nz, const unsigned char *fill, float h,
				      float temperature)
{
	struct thaw_ice *ice = NULL;
	thaw_ice_from_cells((const int32_t[3]){nx, ny, nz}, NULL, h, fill, temperature, &ice, NULL);
	return ice;
}

#endif
