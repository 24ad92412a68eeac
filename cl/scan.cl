/*
 * scan.cl — exclusive prefix sum of unsigned counts in place (no equation:
 * the offsets of a counting sort or a compaction).  src/clctx/scan.c
 * enqueues it in levels: each work-group scans its block and leaves the
 * block's total in sums[group]; the level above scans those totals, and
 * scan_add pushes them back down.  The per-element maths and its C twin
 * are in shared/scan.h.
 */
#include "shared/scan.h"

/* Runs of `items` elements per work-item, one work-group per
 * THAW_SCAN_WG * items of a; the group's total goes to sums[group]. */
__kernel __attribute__((reqd_work_group_size(THAW_SCAN_WG, 1, 1))) void
scan_block(__global uint *a, uint n, uint items, __global uint *sums)
{
	__local uint t[THAW_SCAN_WG];
	uint lid = get_local_id(0), grp = get_group_id(0);
	uint base = (grp * THAW_SCAN_WG + lid) * items;
	uint count = base < n ? min(items, n - base) : 0u;
	t[lid] = count ? thaw_scan_sum(a + base, count) : 0u;
	barrier(CLK_LOCAL_MEM_FENCE);
	for (uint off = 1; off < THAW_SCAN_WG; off <<= 1) {
		uint add = lid >= off ? t[lid - off] : 0u;
		barrier(CLK_LOCAL_MEM_FENCE);
		t[lid] += add;
		barrier(CLK_LOCAL_MEM_FENCE);
	}
	if (count)
		thaw_scan_exclusive(a + base, count, lid ? t[lid - 1] : 0u);
	if (lid == THAW_SCAN_WG - 1)
		sums[grp] = t[lid];
}

/* Add each block's offset, from the scanned level above, to its elements. */
__kernel void scan_add(__global uint *a, uint n, __global const uint *sums)
{
	uint i = get_global_id(0);
	if (i < n)
		a[i] += sums[i / THAW_SCAN_BLOCK];
}
