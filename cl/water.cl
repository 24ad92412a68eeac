/*
 * water.cl — the meltwater stage (thesis 3.4-3.5) on the device.  Thin
 * wrappers: the maths is in shared/water_virtual.h, shared/water_sph.h and
 * shared/water_coast.h, which src/water/water_ref.c runs on the host in the
 * same order.
 *
 * One call: water_release, water_absorb, water_apply, water_transfer,
 * water_drip (virtual water, once), then per SPH substep: water_keys, the
 * scan (cl/scan.cl), water_scatter, water_sort_cells, water_reorder,
 * water_density, water_force; when the substeps were capped, rounds of the
 * sort and the coasting passes spend the time left on free clusters
 * (drops touching neither ice nor a wall, alone or in groups);
 * water_spheres ends the call.
 *
 * DFSPH (water.solver = dfsph, shared/water_dfsph.h) in place of the
 * substeps, per step: the sort, water_dfsph_follow, water_dfsph_density
 * (again when a list outgrew the stride), the divergence solve
 * (water_dfsph_source, then per Jacobi iteration water_dfsph_accel,
 * water_dfsph_relax and water_dfsph_sum, whose partials the host adds;
 * water_dfsph_accel and water_dfsph_scale at the end), water_dfsph_kick,
 * water_dfsph_force, water_dfsph_speed2, water_dfsph_kick, the density
 * solve, water_dfsph_advance: src/water/water_dfsph.c's order.
 */
/* The C twin is built without contraction; fusing here would break the
 * bit-for-bit agreement the CL test checks. */
#pragma OPENCL FP_CONTRACT OFF

#include "shared/water_coast.h"
#include "shared/water_dfsph.h"
#include "shared/water_sph.h"
#include "shared/water_virtual.h"

/* Thesis 3.4 (Eq. 3.10's water in) and 3.4.3 case 1: take in the thermal
 * change, hand a removed particle's water on or turn it into a particle. */
__kernel void water_release(struct thaw_water_k k, __global const int *ijk,
			    __global const int *cell, __global const uchar *alive,
			    __global const float *water, __global int *vq, __global float *carry,
			    __global int *delta, __global float *pos, __global float *vel,
			    __global uint *pvq, __global uint *ptag, __global uint *counter,
			    __global const uint *cell_start)
{
	uint i = get_global_id(0);
	if (i >= k.ice_count)
		return;
	thaw_water_ingest(&k, i, water, vq, carry);
	int pieces = thaw_water_release(&k, i, ijk, cell, alive, vq, delta);
	if (!pieces)
		return;
	int spots;
	uint mask = thaw_water_release_free(&k, i, ijk, pieces, pos, pvq, cell_start, &spots);
	if (!spots)
		return;
	uint s = atomic_add(counter, (uint)spots);
	thaw_water_release_pieces(&k, i, ijk, s, pieces, mask, vq, pos, vel, pvq, ptag);
}

/* Thesis 3.4.3 case 2: particles resting on (or inside) ice go back into
 * virtual water. */
__kernel void water_absorb(struct thaw_water_k k, __global const int *cell,
			   __global const uchar *alive, __global const float *pos,
			   __global const float *vel, __global uint *pvq, __global int *delta)
{
	uint p = get_global_id(0);
	if (p >= k.count0)
		return;
	thaw_water_absorb(&k, p, pos, vel, pvq, cell, alive, delta);
}

/* Thesis 3.4: settle the shares handed out by the previous pass. */
__kernel void water_apply(struct thaw_water_k k, __global int *vq, __global int *delta)
{
	uint i = get_global_id(0);
	if (i >= k.ice_count)
		return;
	vq[i] += delta[i];
	delta[i] = 0;
}

/* Thesis 3.4.1: the four cases on the four side faces. */
__kernel void water_transfer(struct thaw_water_k k, __global const int *ijk,
			     __global const int *cell, __global const uchar *alive,
			     __global const int *vq, __global int *delta, __global uchar *flags)
{
	uint i = get_global_id(0);
	if (i >= k.ice_count)
		return;
	flags[i] = (uchar)thaw_water_transfer_particle(&k, i, ijk, cell, alive, vq, delta);
}

/* Thesis 3.4.2: each drip stakes its birth spot; the lowest index wins. */
__kernel void water_claim(struct thaw_water_k k, __global const int *ijk, __global const int *cell,
			  __global const uchar *alive, __global const int *vq,
			  __global const int *delta, __global const uchar *flags,
			  __global const float *pos, __global const uint *pvq,
			  __global const uint *cell_start, __global uint *claim)
{
	uint i = get_global_id(0);
	if (i >= k.ice_count)
		return;
	thaw_water_drip_claim(&k, i, vq[i] + delta[i], flags[i], ijk, cell, alive, pos, pvq,
			      cell_start, claim);
}

/* Thesis 3.4.2: settle the transfer, shed a particle on a spot this drip
 * won, and publish V_i (Eq. 3.19's input) as (float)vq * quantum. */
__kernel void water_drip(struct thaw_water_k k, __global const int *ijk, __global const int *cell,
			 __global const uchar *alive, __global int *vq, __global int *delta,
			 __global const uchar *flags, __global float *water, __global float *pos,
			 __global float *vel, __global uint *pvq, __global uint *ptag,
			 __global uint *counter, __global const uint *cell_start,
			 __global const uint *claim)
{
	uint i = get_global_id(0);
	if (i >= k.ice_count)
		return;
	int q = vq[i] + delta[i];
	delta[i] = 0;
	thaw_f3 p, v;
	int f = thaw_water_drip_pick(&k, i, q, flags[i], ijk, cell, alive, pos, pvq, cell_start, &p,
				     &v);
	if (f >= 0 &&
	    claim[thaw_water_birth_slot(&k, ijk[3 * i], ijk[3 * i + 1], ijk[3 * i + 2], f)] == i) {
		uint s = atomic_inc(counter);
		if (s < k.capacity) {
			thaw_water_put_particle(s, p, v, (uint)k.nd, k.count0 + i, pos, vel, pvq,
						ptag);
			q -= k.nd;
		}
	}
	vq[i] = q;
	water[i] = (float)q * k.quantum;
}

/* Neighbour grid (thesis 3.5, Eq. 3.15): cell of each particle, counted. */
__kernel void water_keys(struct thaw_water_k k, uint n, __global const float *pos,
			 __global const uint *pvq, __global uint *key, __global uint *counts)
{
	uint p = get_global_id(0);
	if (p >= n)
		return;
	uint c = thaw_water_key(&k, p, pos, pvq);
	key[p] = c;
	atomic_inc(&counts[c]);
}

/* Neighbour grid (Eq. 3.15), counting sort: each particle takes a slot
 * in its cell's range. */
__kernel void water_scatter(uint n, __global const uint *key, __global const uint *cell_start,
			    __global uint *fill, __global uint *sorted)
{
	uint p = get_global_id(0);
	if (p >= n)
		return;
	uint c = key[p];
	sorted[cell_start[c] + atomic_inc(&fill[c])] = p;
}

/* Neighbour grid (Eq. 3.15), counting sort: a fixed order inside each
 * cell. */
__kernel void water_sort_cells(struct thaw_water_k k, __global const uint *cell_start,
			       __global uint *sorted, __global const uint *tag)
{
	uint c = get_global_id(0);
	if (c >= k.nbuckets)
		return;
	thaw_water_sort_cell(cell_start[c], cell_start[c + 1], sorted, tag);
}

/* Neighbour grid (Eq. 3.15): gather the particles into cell order; gone
 * ones (last key) drop off.
 * The host keeps launching over the slots of the call's start, so the
 * slots past the live ones are marked empty for the next substep's sort. */
__kernel void water_reorder(struct thaw_water_k k, uint n, __global const uint *cell_start,
			    __global const uint *sorted, __global const float *pos,
			    __global const float *vel, __global const uint *pvq,
			    __global float *pos_out, __global float *vel_out,
			    __global uint *pvq_out, __global uint *tag_out)
{
	uint s = get_global_id(0);
	if (s >= n)
		return;
	if (s >= cell_start[k.nbuckets]) {
		pvq_out[s] = 0u;
		return;
	}
	uint j = sorted[s];
	thaw_f3_store(pos_out, s, thaw_f3_load(pos, j));
	thaw_f3_store(vel_out, s, thaw_f3_load(vel, j));
	pvq_out[s] = pvq[j];
	tag_out[s] = s;
}

/* Thesis 3.5: SPH density and Tait pressure. */
__kernel void water_density(struct thaw_water_k k, __global const float *pos,
			    __global const uint *pvq, __global const uint *cell_start,
			    __global const int *cell, __global const uchar *alive,
			    __global float *density, __global float *prho2)
{
	uint i = get_global_id(0);
	if (i >= cell_start[k.nbuckets])
		return;
	thaw_water_density(&k, i, pos, pvq, cell_start, cell, alive, density, prho2);
}

/* Eqs. 3.11, 3.13, 3.14: forces and one substep of motion. */
__kernel void water_force(struct thaw_water_k k, __global const float *pos,
			  __global const float *vel, __global const uint *pvq,
			  __global const float *density, __global const float *prho2,
			  __global const uint *cell_start, __global const int *cell,
			  __global const uchar *alive, __global float *pos_out,
			  __global float *vel_out)
{
	uint i = get_global_id(0);
	if (i >= cell_start[k.nbuckets])
		return;
	thaw_water_force(&k, i, pos, vel, pvq, density, prho2, cell_start, cell, alive, pos_out,
			 vel_out);
}

/* Spheres for the renderer (thesis 4, water as balls until the metaballs
 * of [KSN08]): centre xyz and radius, 4 floats each. */
__kernel void water_spheres(struct thaw_water_k k, uint n, __global const float *pos,
			    __global const uint *pvq, __global float *out)
{
	uint p = get_global_id(0);
	if (p >= n)
		return;
	thaw_water_sphere(&k, p, pos, pvq, out);
}

/* Coasting (docs/water.md, shared/water_coast.h).  Each round's sort is
 * followed by water_coast_follow (the clocks and, after the first round,
 * the cluster labels through sorted[]), then water_coast_bound,
 * water_coast_wall and water_coast.  The first round labels the clusters
 * (water_coast_anchor, water_coast_link until nothing changes) and sums
 * them (water_coast_sum) before its passes. */
__kernel void water_coast_follow(struct thaw_water_k k, __global const uint *cell_start,
				 __global const uint *sorted, __global const float *clock_in,
				 __global float *clock_out, __global const uint *label_in,
				 __global uint *label_out, uint labels)
{
	uint i = get_global_id(0);
	if (i >= cell_start[k.nbuckets])
		return;
	clock_out[i] = clock_in[sorted[i]];
	label_out[i] = labels ? label_in[sorted[i]] : 0u;
}

__kernel void water_coast_anchor(struct thaw_water_k k, __global const float *pos,
				 __global const uint *cell_start, __global const int *cell,
				 __global const uchar *alive, __global uint *label,
				 __global uint *counter)
{
	uint i = get_global_id(0);
	if (i >= cell_start[k.nbuckets])
		return;
	label[i] = thaw_water_coast_anchor(&k, i, pos, cell, alive, counter);
}

__kernel void water_coast_link(struct thaw_water_k k, __global const float *pos,
			       __global const uint *cell_start, __global const uint *label_in,
			       __global uint *label_out, __global uint *counter)
{
	uint i = get_global_id(0);
	if (i >= cell_start[k.nbuckets])
		return;
	label_out[i] = thaw_water_coast_link(&k, i, pos, label_in, cell_start, counter);
}

__kernel void water_coast_sum(struct thaw_water_k k, __global const uint *cell_start,
			      __global const uint *label, __global const float *vel,
			      __global const uint *pvq, __global uint *sums)
{
	uint i = get_global_id(0);
	if (i >= cell_start[k.nbuckets])
		return;
	thaw_water_coast_sum(i, label, vel, pvq, sums);
}

__kernel void water_coast_bound(struct thaw_water_k k, __global const float *pos,
				__global const uint *cell_start, __global const int *cell,
				__global const uchar *alive, __global const float *clock,
				__global const uint *label, __global uint *round)
{
	uint i = get_global_id(0);
	if (i >= cell_start[k.nbuckets])
		return;
	thaw_water_coast_bound(&k, i, clock[i], pos, label, cell_start, cell, alive, round);
}

__kernel void water_coast_wall(struct thaw_water_k k, float remaining, __global const float *pos,
			       __global const float *vel, __global const uint *cell_start,
			       __global const float *clock, __global const uint *label,
			       __global const uint *sums, __global uint *round)
{
	uint i = get_global_id(0);
	if (i >= cell_start[k.nbuckets])
		return;
	thaw_water_coast_wall(&k, i, clock[i], remaining, pos, vel, label, sums, round);
}

__kernel void water_coast(struct thaw_water_k k, float remaining, __global const float *pos,
			  __global const float *vel, __global const uint *cell_start,
			  __global const uint *label, __global const uint *sums,
			  __global const uint *round, __global float *clock,
			  __global float *pos_out, __global float *vel_out, __global uint *counter)
{
	uint i = get_global_id(0);
	if (i >= cell_start[k.nbuckets])
		return;
	clock[i] = thaw_water_coast(&k, i, clock[i], remaining, pos, vel, label, sums, round,
				    pos_out, vel_out, counter);
}

/* DFSPH: the warm starts follow the sort (sorted[s] is the slot s came
 * from); slots the sort freed, up to n (the slots before it), get 0. */
__kernel void water_dfsph_follow(struct thaw_water_k k, uint n, __global const uint *cell_start,
				 __global const uint *sorted, __global const float *pi,
				 __global const float *pi_v, __global float *pi_out,
				 __global float *pi_v_out)
{
	uint s = get_global_id(0);
	if (s >= n)
		return;
	int live = s < cell_start[k.nbuckets];
	pi_out[s] = live ? pi[sorted[s]] : 0.0f;
	pi_v_out[s] = live ? pi_v[sorted[s]] : 0.0f;
}

/* [BK17] Eq. 11: density, factor, neighbour count and list; *longest
 * gets the longest list, so the host can redo the pass with a longer
 * stride. */
__kernel void water_dfsph_density(struct thaw_water_k k, uint stride, __global const float *pos,
				  __global const uint *pvq, __global const uint *cell_start,
				  __global const int *cell, __global const uchar *alive,
				  __global float *density, __global float *factor,
				  __global uint *nbrs, __global uint *list_n, __global uint *lj,
				  __global float *lme, __global float *lmh, __global float *lb,
				  __global uint *longest)
{
	uint i = get_global_id(0);
	if (i >= cell_start[k.nbuckets])
		return;
	thaw_water_dfsph_density(&k, i, pos, pvq, cell_start, cell, alive, stride, density, factor,
				 nbrs, list_n, lj, lme, lmh, lb);
	atomic_max(longest, list_n[i]);
}

/* The start of a solve: source and warm start. */
__kernel void water_dfsph_source(struct thaw_water_k k, uint n, int divergence, uint stride,
				 __global const float *vel, __global const float *density,
				 __global const uint *nbrs, __global const uint *list_n,
				 __global const uint *lj, __global const float *lmh,
				 __global const float *lb, __global float *src, __global float *pi)
{
	uint i = get_global_id(0);
	if (i >= n)
		return;
	thaw_water_dfsph_source(&k, i, divergence, stride, vel, density, nbrs, list_n, lj, lmh, lb,
				src, pi);
}

/* The pressure accelerations of the current pi. */
__kernel void water_dfsph_accel(uint n, uint stride, __global const float *pi,
				__global const uint *list_n, __global const uint *lj,
				__global const float *lme, __global const float *lb,
				__global float *acc)
{
	uint i = get_global_id(0);
	if (i >= n)
		return;
	thaw_f3_store(acc, i, thaw_water_dfsph_list_accel(i, stride, pi, list_n, lj, lme, lb));
}

/* One Jacobi update of pi; err gets the error left. */
__kernel void water_dfsph_relax(struct thaw_water_k k, uint n, int divergence, uint stride,
				__global const float *acc, __global const float *src,
				__global const float *factor, __global const uint *nbrs,
				__global const uint *list_n, __global const uint *lj,
				__global const float *lmh, __global const float *lb,
				__global float *pi, __global float *err)
{
	uint i = get_global_id(0);
	if (i >= n)
		return;
	thaw_water_dfsph_relax(&k, i, divergence, stride, acc, src, factor, nbrs, list_n, lj, lmh,
			       lb, pi, err);
}

/* The partial sums of v, THAW_WATER_DFSPH_CHUNK values each. */
__kernel void water_dfsph_sum(uint chunks, uint n, __global const float *v, __global float *partial)
{
	uint c = get_global_id(0);
	if (c >= chunks)
		return;
	partial[c] = thaw_water_dfsph_chunk_sum(c, n, v);
}

/* The partial maxima of the CFL's speed. */
__kernel void water_dfsph_speed2(uint chunks, uint n, float dt, __global const float *vel,
				 __global const float *acc, __global float *partial)
{
	uint c = get_global_id(0);
	if (c >= chunks)
		return;
	partial[c] = thaw_water_dfsph_chunk_speed2(c, n, dt, vel, acc);
}

/* pi kept as pi scale for the next step's warm start. */
__kernel void water_dfsph_scale(uint n, float scale, __global float *pi)
{
	uint i = get_global_id(0);
	if (i >= n)
		return;
	pi[i] *= scale;
}

/* vel_out = vel + dt acc (may be vel itself). */
__kernel void water_dfsph_kick(uint n, float dt, __global const float *vel,
			       __global const float *acc, __global float *vel_out)
{
	uint i = get_global_id(0);
	if (i >= n)
		return;
	thaw_f3_store(vel_out, i,
		      thaw_f3_add(thaw_f3_load(vel, i), thaw_f3_scale(thaw_f3_load(acc, i), dt)));
}

/* Viscosity, Eq. 3.14, contact, gravity: WCSPH's forces with prho2 = 0,
 * from the density pass's neighbour lists. */
__kernel void water_dfsph_force(struct thaw_water_k k, uint n, uint stride,
				__global const uint *list_n, __global const uint *lj,
				__global const float *pos, __global const float *vel,
				__global const uint *pvq, __global const float *density,
				__global const float *prho2, __global const uint *cell_start,
				__global const int *cell, __global const uchar *alive,
				__global float *acc)
{
	uint i = get_global_id(0);
	if (i >= n)
		return;
	thaw_f3_store(acc, i,
		      thaw_water_force_acc_list(&k, i, stride, list_n, lj, pos, vel, pvq, density,
						prho2, cell_start, cell, alive));
}

/* The move: the velocities after the density solve, its accelerations
 * (vel_out may be vel). */
__kernel void water_dfsph_advance(struct thaw_water_k k, uint n, __global const float *pos,
				  __global const float *vel, __global const float *acc,
				  __global float *pos_out, __global float *vel_out)
{
	uint i = get_global_id(0);
	if (i >= n)
		return;
	thaw_water_advance(&k, i, thaw_f3_load(pos, i), thaw_f3_load(vel, i), thaw_f3_load(acc, i),
			   pos_out, vel_out);
}
