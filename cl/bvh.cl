/*
 * cl/bvh.cl — LBVH build (thesis 4.1): Morton codes, a stable LSD radix
 * sort, Karras's hierarchy and atomic bottom-up bounds.  The maths is in
 * shared/bvh.h; src/bvh/bvh_cl.c enqueues these in order without waiting.
 * `kind` (THAW_BVH_PRIM_TRI or _SPHERE) says what prims[] holds: the same
 * kernels build the mesh's tree and the water particles' (thesis 5.5).
 */
/* Codes and boxes must match the C twin bit for bit: no fused a*b+c. */
#pragma OPENCL FP_CONTRACT OFF

#include "shared/bvh.h"

/* Thesis 4.1.1 (and 5.5 for spheres): one Morton code per primitive,
 * paired with its index. */
__kernel void bvh_morton(__global const float *prims, uint n, uint kind, struct thaw_bvh_quant q,
			 __global uint *keys, __global uint *vals)
{
	uint i = get_global_id(0);
	if (i >= n)
		return;
	keys[i] = thaw_bvh_prim_morton(prims, kind, i, q);
	vals[i] = i;
}

/* Per-work-item digit counts of its THAW_BVH_SORT_ITEMS consecutive keys,
 * column lid of cnt[digit][lid]. */
static void radix_local_count(__global const uint *keys, uint n, uint shift, uint base, uint lid,
			      __local uint *cnt)
{
	for (uint d = 0; d < THAW_BVH_RADIX; d++)
		cnt[d * THAW_BVH_SORT_WG + lid] = 0;
	uint first = base + lid * THAW_BVH_SORT_ITEMS;
	for (uint k = 0; k < THAW_BVH_SORT_ITEMS; k++) {
		uint idx = first + k;
		if (idx < n)
			cnt[thaw_bvh_digit(keys[idx], shift) * THAW_BVH_SORT_WG + lid]++;
	}
}

/* Thesis 4.1.2, radix pass step 1: the block's digit histogram, stored
 * digit-major (hist[d * blocks + block]) so that one exclusive scan of the
 * whole array (step 2, cl/scan.cl) gives every (digit, block) its first
 * output position. */
__kernel __attribute__((reqd_work_group_size(THAW_BVH_SORT_WG, 1, 1))) void
bvh_radix_count(__global const uint *keys, uint n, uint shift, __global uint *hist)
{
	__local uint cnt[THAW_BVH_RADIX * THAW_BVH_SORT_WG];
	uint lid = get_local_id(0), blk = get_group_id(0);
	radix_local_count(keys, n, shift, blk * THAW_BVH_SORT_BLOCK, lid, cnt);
	barrier(CLK_LOCAL_MEM_FENCE);
	if (lid < THAW_BVH_RADIX) {
		uint s = 0;
		for (uint k = 0; k < THAW_BVH_SORT_WG; k++)
			s += cnt[lid * THAW_BVH_SORT_WG + k];
		hist[lid * get_num_groups(0) + blk] = s;
	}
}

/* Thesis 4.1.2, radix pass step 3: stable scatter.  Each work-item's keys
 * land after those of the blocks and work-items before it with the same
 * digit, in their input order. */
__kernel __attribute__((reqd_work_group_size(THAW_BVH_SORT_WG, 1, 1))) void
bvh_radix_scatter(__global const uint *keys, __global const uint *vals, uint n, uint shift,
		  __global const uint *hist, __global uint *keys_out, __global uint *vals_out)
{
	__local uint cnt[THAW_BVH_RADIX * THAW_BVH_SORT_WG];
	uint lid = get_local_id(0), blk = get_group_id(0);
	uint base = blk * THAW_BVH_SORT_BLOCK;
	radix_local_count(keys, n, shift, base, lid, cnt);
	barrier(CLK_LOCAL_MEM_FENCE);
	if (lid < THAW_BVH_RADIX) {
		__local uint *row = cnt + lid * THAW_BVH_SORT_WG;
		uint run = hist[lid * get_num_groups(0) + blk];
		for (uint k = 0; k < THAW_BVH_SORT_WG; k++) {
			uint v = row[k];
			row[k] = run;
			run += v;
		}
	}
	barrier(CLK_LOCAL_MEM_FENCE);
	uint first = base + lid * THAW_BVH_SORT_ITEMS;
	for (uint k = 0; k < THAW_BVH_SORT_ITEMS; k++) {
		uint idx = first + k;
		if (idx >= n)
			break;
		uint key = keys[idx];
		uint pos = cnt[thaw_bvh_digit(key, shift) * THAW_BVH_SORT_WG + lid]++;
		keys_out[pos] = key;
		vals_out[pos] = vals[idx];
	}
}

/* Thesis 4.1.3-4.1.5 by Karras 2012: internal node i from the prefix
 * lengths δ of the sorted codes, independently of every other node. */
__kernel void bvh_hierarchy(__global const uint *keys, __global const uint *vals, uint n,
			    __global struct thaw_bvh_node *nodes, __global int *parent,
			    __global uint *visits)
{
	uint i = get_global_id(0);
	if (i + 1 >= n)
		return;
	thaw_bvh_emit_node(keys, vals, (int)n, (int)i, nodes, parent, visits);
}

/* Bounds bottom-up from each leaf position; the second arrival at a node
 * merges its children (atomic visit counters armed by bvh_hierarchy). */
__kernel void bvh_bounds(__global const float *prims, uint n, uint kind,
			 __global struct thaw_bvh_node *nodes, __global const int *parent,
			 __global uint *visits)
{
	uint pos = get_global_id(0);
	if (pos >= n)
		return;
	if (n == 1) {
		thaw_bvh_single_node(nodes, prims, kind);
		return;
	}
	thaw_bvh_climb(nodes, prims, kind, parent, visits, (int)n, (int)pos);
}
