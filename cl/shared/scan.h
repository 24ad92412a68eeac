/*
 * scan.h — the exclusive prefix sum of unsigned counts, shared by cl/scan.cl
 * (each work-item runs it over its own run of elements) and the C twin
 * (which runs it over the whole array).  Sums wrap modulo 2^32 in both, so
 * any split of the array into runs gives the same result bit for bit.
 */
#ifndef THAW_CL_SHARED_SCAN_H
#define THAW_CL_SHARED_SCAN_H

#include "kfn.h"

/* Work-items per scan work-group (= THAW_CL_LOCAL_SIZE); elements per
 * work-item below the top level; at most this many per work-item at the
 * top, so an array of up to THAW_SCAN_WG * THAW_SCAN_TOP_ITEMS elements is
 * scanned by one work-group in one launch. */
#define THAW_SCAN_WG	    64
#define THAW_SCAN_ITEMS	    4
#define THAW_SCAN_BLOCK	    (THAW_SCAN_WG * THAW_SCAN_ITEMS)
#define THAW_SCAN_TOP_ITEMS 256
#define THAW_SCAN_TOP_MAX   (THAW_SCAN_WG * THAW_SCAN_TOP_ITEMS)

/* Sum of a[0..n). */
THAW_KFN thaw_u32 thaw_scan_sum(const THAW_GLOBAL thaw_u32 *a, thaw_u32 n)
{
	thaw_u32 s = 0;
	for (thaw_u32 i = 0; i < n; i++)
		s += a[i];
	return s;
}

/* a[i] = first + a[0] + ... + a[i-1] for i < n, in place; returns first plus
 * the sum of all n. */
THAW_KFN thaw_u32 thaw_scan_exclusive(THAW_GLOBAL thaw_u32 *a, thaw_u32 n, thaw_u32 first)
{
	thaw_u32 run = first;
	for (thaw_u32 i = 0; i < n; i++) {
		thaw_u32 v = a[i];
		a[i] = run;
		run += v;
	}
	return run;
}

#endif
