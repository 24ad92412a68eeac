/*
 * scan.c — the host side of cl/scan.cl: plan the levels of a scan and
 * enqueue them, in order, on the context's in-order queue without waiting.
 */
#include "clctx_priv.h"

#include <stdlib.h>

#include "shared/scan.h"

extern const char thaw_scan_cl_source[];

_Static_assert(THAW_SCAN_WG == THAW_CL_LOCAL_SIZE, "scan.cl's work-groups are the launch's");

/* Levels for 2^32 elements: 2^24, 2^16, 2^8 block totals, the last one
 * scanned by one work-group. */
#define SCAN_LEVELS 4

enum scan_kernel { K_BLOCK, K_ADD, K_COUNT };

static const char *const kernel_names[K_COUNT] = {
	[K_BLOCK] = "scan_block",
	[K_ADD] = "scan_add",
};

struct thaw_cl_scan {
	struct thaw_cl *cl; /* borrowed */
	cl_kernel k[K_COUNT];
	size_t max_n;
	cl_mem sums[SCAN_LEVELS]; /* block totals of each level */
};

/* Level l scans n[l] elements, items[l] per work-item, in groups[l]
 * work-groups; its totals are level l + 1's elements.  The top level is the
 * first that one work-group covers. */
struct plan {
	int levels;
	cl_uint n[SCAN_LEVELS], items[SCAN_LEVELS], groups[SCAN_LEVELS];
};

static void plan_levels(size_t n, struct plan *p)
{
	for (p->levels = 0; p->levels < SCAN_LEVELS; p->levels++) {
		int l = p->levels;
		p->n[l] = (cl_uint)n;
		if (n <= THAW_SCAN_TOP_MAX) {
			p->items[l] = n ? (cl_uint)((n + THAW_SCAN_WG - 1) / THAW_SCAN_WG) : 1;
			p->groups[l] = 1;
			p->levels++;
			return;
		}
		p->items[l] = THAW_SCAN_ITEMS;
		p->groups[l] = (cl_uint)((n + THAW_SCAN_BLOCK - 1) / THAW_SCAN_BLOCK);
		n = p->groups[l];
	}
}

void thaw_cl_scan_destroy(struct thaw_cl_scan *scan)
{
	if (!scan)
		return;
	for (int l = 0; l < SCAN_LEVELS; l++)
		if (scan->sums[l])
			clReleaseMemObject(scan->sums[l]);
	for (int i = 0; i < K_COUNT; i++)
		if (scan->k[i])
			clReleaseKernel(scan->k[i]);
	free(scan);
}

enum thaw_status thaw_cl_scan_create(struct thaw_cl *cl, size_t max_n, struct thaw_cl_scan **out,
				     struct thaw_error *err)
{
	*out = NULL;
	if (max_n >= UINT32_MAX - THAW_SCAN_TOP_MAX)
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, NULL,
				      "scan: %zu elements is too many", max_n);
	enum thaw_status st;
	if (!cl->scan_prog &&
	    (st = thaw_cl_build(cl, thaw_scan_cl_source, "scan.cl", NULL, &cl->scan_prog, err)))
		return st;
	struct thaw_cl_scan *scan = calloc(1, sizeof(*scan));
	if (!scan)
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "scan: out of memory");
	scan->cl = cl;
	scan->max_n = max_n;
	if ((st = thaw_cl_kernels(cl->scan_prog, kernel_names, K_COUNT, scan->k, err))) {
		free(scan);
		return st;
	}
	/* A smaller scan has no more levels, nor more groups in any. */
	struct plan p;
	plan_levels(max_n, &p);
	for (int l = 0; l < p.levels; l++) {
		cl_int rc;
		scan->sums[l] = clCreateBuffer(cl->context, CL_MEM_READ_WRITE,
					       p.groups[l] * sizeof(cl_uint), NULL, &rc);
		if (rc != CL_SUCCESS) {
			scan->sums[l] = NULL;
			thaw_cl_scan_destroy(scan);
			return thaw_cl_check(rc, "clCreateBuffer (scan)", err);
		}
	}
	*out = scan;
	return THAW_OK;
}

enum thaw_status thaw_cl_scan_enqueue(struct thaw_cl_scan *scan, cl_mem data, size_t n,
				      struct thaw_error *err)
{
	if (n > scan->max_n)
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, NULL,
				      "scan: %zu elements, made for at most %zu", n, scan->max_n);
	if (n == 0)
		return THAW_OK;
	struct plan p;
	plan_levels(n, &p);
	enum thaw_status st = THAW_OK;
	for (int l = 0; l < p.levels && !st; l++) {
		cl_mem in = l ? scan->sums[l - 1] : data;
		st = THAW_CL_LAUNCH(scan->cl, scan->k[K_BLOCK], (size_t)p.groups[l] * THAW_SCAN_WG,
				    err, THAW_CL_ARG(in), THAW_CL_ARG(p.n[l]),
				    THAW_CL_ARG(p.items[l]), THAW_CL_ARG(scan->sums[l]));
	}
	/* The top level fit one work-group; push its offsets back down. */
	for (int l = p.levels - 2; l >= 0 && !st; l--) {
		cl_mem in = l ? scan->sums[l - 1] : data;
		st = THAW_CL_LAUNCH(scan->cl, scan->k[K_ADD], p.n[l], err, THAW_CL_ARG(in),
				    THAW_CL_ARG(p.n[l]), THAW_CL_ARG(scan->sums[l]));
	}
	return st;
}
