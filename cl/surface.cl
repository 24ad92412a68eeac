/*
 * surface.cl — marching cubes over the ice field (thesis 3.6).  Thin
 * wrappers around cl/shared/surface.h; between surface_count and
 * surface_emit the host enqueues the scan of cl/scan.cl, whose C twin here
 * is the serial loop in src/surface/surface_ref.c.
 */
/* Same rounding as the C twin (which never contracts a*b+c into an FMA),
 * so both paths classify grid vertices alike. */
#pragma OPENCL FP_CONTRACT OFF

#include "shared/surface.h"

/* Eq. 3.17-3.19: E_j of every particle, once, rather than once per vertex
 * that sees it. */
__kernel void surface_strength(const struct thaw_surface_k k, const uint count,
			       __global const float *latent, __global const float *water,
			       __global const uchar *alive, __global float *strength)
{
	uint j = get_global_id(0);
	if (j >= count)
		return;
	strength[j] = thaw_surface_particle(&k, j, latent, water, alive);
}

/* Eq. 3.16: Phi at every grid vertex. */
__kernel void surface_field(const struct thaw_surface_k k, const uint nverts,
			    __global const int *cell, __global const float *strength,
			    __global float *field)
{
	uint v = get_global_id(0);
	if (v >= nverts)
		return;
	field[v] = thaw_surface_field_at(&k, v, cell, strength);
}

/* One axis of the normals' blur (no equation: docs/surface.md, "Normals"). */
__kernel void surface_blur(const struct thaw_surface_k k, const uint nverts, const int axis,
			   __global const float *src, __global float *dst)
{
	uint v = get_global_id(0);
	if (v >= nverts)
		return;
	dst[v] = thaw_surface_blur_at(&k, v, axis, src);
}

/* Triangles per cell (case table lookup, no equation); counts[ncells] = 0
 * so that the exclusive scan leaves the total in offsets[ncells]. */
__kernel void surface_count(const struct thaw_surface_k k, const uint ncells,
			    __global const float *field, __global const int *table,
			    __global uint *counts)
{
	uint c = get_global_id(0);
	if (c > ncells)
		return;
	counts[c] = c < ncells ? (uint)thaw_surface_tri_count(&k, field, table, c) : 0u;
}

/* The triangles of each cell at its scanned offset (no equation: table and
 * edge interpolation); normals from nfield. */
__kernel void surface_emit(const struct thaw_surface_k k, const uint ncells,
			   __global const float *field, __global const float *nfield,
			   __global const int *table, __global const uint *offsets,
			   __global float *verts)
{
	uint c = get_global_id(0);
	if (c >= ncells || offsets[c + 1] == offsets[c])
		return;
	thaw_surface_emit_cell(&k, field, nfield, table, c,
			       verts + (size_t)offsets[c] * THAW_SURFACE_FLOATS_PER_TRI);
}
