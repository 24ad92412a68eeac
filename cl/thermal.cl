/*
 * thermal.cl — thesis 3.2 and 3.3 on the device.  Thin wrappers: the maths
 * is in shared/thermal.h and shared/photon.h, which src/thermal/thermal_ref.c
 * runs on the host in the same order.
 *
 * A step is, per active heat source, thermal_photons then thermal_deposit;
 * then per substep thermal_gather then thermal_apply.  A call ends with
 * thermal_neighbours and, when totals are wanted, thermal_tally.
 */
/* The C twin is built without contraction; fusing here would break the
 * bit-for-bit agreement that keeps alive[] identical between the paths. */
#pragma OPENCL FP_CONTRACT OFF

#include "shared/photon.h"
#include "shared/thermal.h"

#ifndef THAW_LOCAL_SIZE
#define THAW_LOCAL_SIZE 64
#endif

/* Eqs. 3.5-3.7 and the 3D-DDA: photon p of one source finds its particle.
 * Hits are integers, so the atomic order cannot change the sum; each group
 * adds its count to counts[slot] once, for the energy account. */
__kernel __attribute__((reqd_work_group_size(THAW_LOCAL_SIZE, 1, 1))) void
thermal_photons(uint photons, struct thaw_photon_source src, struct thaw_photon_grid grid,
		__global const int *cell, __global const uchar *alive, __global uint *hits,
		__global uint *counts, uint slot)
{
	__local uint group_hits;
	uint p = get_global_id(0);
	if (get_local_id(0) == 0)
		group_hits = 0;
	barrier(CLK_LOCAL_MEM_FENCE);
	if (p < photons) {
		thaw_f3 pos, dir;
		thaw_photon_emit(&src, p, &pos, &dir);
		int j = thaw_photon_march(&grid, pos, dir, cell, alive);
		if (j >= 0) {
			atomic_inc(&hits[j]);
			atomic_inc(&group_hits);
		}
	}
	barrier(CLK_LOCAL_MEM_FENCE);
	if (get_local_id(0) == 0 && group_hits)
		atomic_add(&counts[slot], group_hits);
}

/* Eq. 3.5, delta Q_i = E_p times the photons that hit i. */
__kernel void thermal_deposit(uint count, float e_p, __global uint *hits, __global float *photon_q)
{
	uint i = get_global_id(0);
	if (i >= count)
		return;
	uint n = hits[i];
	if (n) {
		photon_q[i] += (float)n * e_p;
		hits[i] = 0;
	}
}

/* Eqs. 3.1-3.3: this substep's heat of every live particle, from the old
 * temperatures; the air part is summed per group into a two-float
 * accumulator that the host reads at the end of the call. */
__kernel __attribute__((reqd_work_group_size(THAW_LOCAL_SIZE, 1, 1))) void
thermal_gather(uint count, struct thaw_thermal_k k, __constant struct thaw_thermal_offset *offs,
	       __global const int *ijk, __global const int *cell, __global int *nbr,
	       __global const float *temperature, __global const float *latent,
	       __global const uchar *alive, __global float *photon_q, __global float *area,
	       __global uchar *dirty, __global float *q, __global float *air_acc)
{
	__local float air_sum[THAW_LOCAL_SIZE];
	uint i = get_global_id(0), l = get_local_id(0);
	float air = 0.0f;
	if (i < count && alive[i])
		q[i] = thaw_thermal_gather(&k, offs, i, ijk, cell, nbr, temperature, latent, alive,
					   photon_q, area, dirty, &air);
	air_sum[l] = air;
	barrier(CLK_LOCAL_MEM_FENCE);
	for (uint s = THAW_LOCAL_SIZE / 2; s > 0; s >>= 1) {
		if (l < s)
			air_sum[l] += air_sum[l + s];
		barrier(CLK_LOCAL_MEM_FENCE);
	}
	if (l == 0) {
		uint g = get_group_id(0);
		float hi = air_acc[2 * g], lo = air_acc[2 * g + 1];
		thaw_thermal_add2(&hi, &lo, air_sum[0]);
		air_acc[2 * g] = hi;
		air_acc[2 * g + 1] = lo;
	}
}

/* Eqs. 3.4, 3.8-3.10 and thesis 3.3 step 2: apply, carry, remove (and mark
 * the areas of Eq. 3.3 a removal changes). */
__kernel void thermal_apply(uint count, struct thaw_thermal_k k, __global const float *q,
			    __global float *carry, __global float *temperature,
			    __global float *latent, __global float *water, __global uchar *alive,
			    __global const int *ijk, __global const int *cell,
			    __global uchar *dirty)
{
	uint i = get_global_id(0);
	if (i >= count || !alive[i])
		return;
	thaw_thermal_apply(&k, i, q[i], carry, temperature, latent, water, alive, ijk, cell, dirty);
}

/* Thesis 3.3 step 2 at the end of a call: drop the last removals from nbr[]. */
__kernel void thermal_neighbours(uint count, __global int *nbr, __global const uchar *alive)
{
	uint i = get_global_id(0);
	if (i >= count)
		return;
	thaw_thermal_prune_neighbours(i, nbr, alive);
}

/* Totals of one call (heat balance of Eqs. 3.4 and 3.8, removals, the heat
 * still carried): one partial sum per work-group, added up in double. */
__kernel __attribute__((reqd_work_group_size(THAW_LOCAL_SIZE, 1, 1))) void
thermal_tally(uint count, struct thaw_thermal_k k, __global const float *t0,
	      __global const float *e0, __global const uchar *alive0,
	      __global const float *temperature, __global const float *latent,
	      __global const float *water, __global const uchar *alive, __global const float *carry,
	      __global struct thaw_thermal_partial *out)
{
	__local float heat[THAW_LOCAL_SIZE], wet[THAW_LOCAL_SIZE], rest[THAW_LOCAL_SIZE];
	__local uint gone[THAW_LOCAL_SIZE];
	uint i = get_global_id(0), l = get_local_id(0);
	struct thaw_thermal_partial p = {0.0f, 0.0f, 0.0f, 0u};
	if (i < count)
		p = thaw_thermal_tally_particle(&k, t0[i], e0[i], alive0[i], temperature[i],
						latent[i], water[i], alive[i], carry[i]);
	heat[l] = p.heat;
	wet[l] = p.water;
	rest[l] = p.residual;
	gone[l] = p.removed;
	barrier(CLK_LOCAL_MEM_FENCE);
	/* A tree keeps float rounding to log2(64) = 6 additions deep. */
	for (uint s = THAW_LOCAL_SIZE / 2; s > 0; s >>= 1) {
		if (l < s) {
			heat[l] += heat[l + s];
			wet[l] += wet[l + s];
			rest[l] += rest[l + s];
			gone[l] += gone[l + s];
		}
		barrier(CLK_LOCAL_MEM_FENCE);
	}
	if (l == 0) {
		p.heat = heat[0];
		p.water = wet[0];
		p.residual = rest[0];
		p.removed = gone[0];
		out[get_group_id(0)] = p;
	}
}
