/*
 * src/bvh/bvh_private.h — what the C and OpenCL builders share beyond
 * cl/shared/bvh.h: the one argument check and quantization setup, so both
 * paths accept the same inputs and quantize identically.
 */
#ifndef THAW_BVH_PRIVATE_H
#define THAW_BVH_PRIVATE_H

#include "thaw/bvh.h"

/** Plural noun of a THAW_BVH_PRIM_* kind, for messages. */
const char *thaw_bvh_prim_name(uint32_t kind);

/** THAW_ERR_RANGE unless count <= THAW_BVH_MAX_PRIMS and every axis has
 *  finite bmin <= bmax; on success fills *q.  kind names the primitives in
 *  the message. */
enum thaw_status thaw_bvh_setup(uint32_t kind, uint32_t count, const float bmin[3],
				const float bmax[3], struct thaw_bvh_quant *q,
				struct thaw_error *err);

#endif
