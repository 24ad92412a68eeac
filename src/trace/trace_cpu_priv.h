/*
 * trace_cpu_priv.h — the CPU tracer's wide tree (private to src/trace).
 *
 * trace_cpu.c collapses the bvh stage's binary LBVH, every frame, into a
 * TRACE_WIDE-ary tree whose child boxes are stored axis by axis, so one
 * node's children are tested in one pass of 8-lane vector operations, and
 * whose leaves are packs of up to TRACE_PACK triangles stored the same way
 * (p0 and the two edges, precomputed as tri_hit computes them, so the hit
 * is the same float for float).  trace_cpu_kernel.c walks it; it is
 * compiled once per instruction set and trace_cpu.c picks one at run time.
 */
#ifndef THAW_TRACE_CPU_PRIV_H
#define THAW_TRACE_CPU_PRIV_H

#include <stdint.h>

#include "thaw/trace.h"

#define TRACE_WIDE 8 /* children per node: one AVX register of boxes */
#define TRACE_PACK 4 /* triangles per leaf: one SSE register */
/* An unused child slot: its box is a point at FLT_MAX, which no ray with
 * tmax <= 1e30 reaches, so the box test needs no mask. */
#define TRACE_WIDE_EMPTY INT32_MIN
/* Deepest binary level the collapse follows, as the LBVH walk's stack. */
#define TRACE_WIDE_MAX_DEPTH THAW_TRACE_BVH_STACK
/* The walk's stack: at most TRACE_WIDE - 1 entries wait per level. */
#define TRACE_WIDE_STACK (TRACE_WIDE_MAX_DEPTH * (TRACE_WIDE - 1) + 1)

struct trace_wnode {
	float lo[3][TRACE_WIDE], hi[3][TRACE_WIDE]; /* child boxes, axis by axis */
	/* >= 0: a node; TRACE_WIDE_EMPTY: unused; else the leaf pack ~child */
	int32_t child[TRACE_WIDE];
} __attribute__((aligned(32)));

struct trace_pack {
	float p0[3][TRACE_PACK], e1[3][TRACE_PACK], e2[3][TRACE_PACK];
	int32_t tri[TRACE_PACK]; /* soup index; unused lanes have zero edges (det 0: miss) */
} __attribute__((aligned(16)));

struct trace_wide {
	const struct trace_wnode *nodes; /* root is node 0; none without triangles */
	const struct trace_pack *packs;
	uint32_t node_count, pack_count;
};

struct trace_ctx;

/* Draw the pixels (x, y) with x0 <= x < x1, y0 <= y < y1 into rgb (the whole
 * image, row 0 at the top), one variant per instruction set. */
void trace_cpu_tile_portable(const struct trace_ctx *c, int x0, int y0, int x1, int y1,
			     uint8_t *rgb);
void trace_cpu_tile_avx2(const struct trace_ctx *c, int x0, int y0, int x1, int y1, uint8_t *rgb);

#endif
