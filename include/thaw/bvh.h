/*
 * thaw/bvh.h — a linear BVH over a triangle soup, or over the water
 * particles' spheres, rebuilt every frame (thesis 4.1: Morton codes, radix
 * sort, hierarchy from the sorted codes; thesis 5.5 for the spheres).
 *
 *   // C path
 *   uint32_t nn = thaw_bvh_node_count(tris);
 *   struct thaw_bvh_node *nodes = calloc(nn ? nn : 1, sizeof(*nodes));
 *   if (thaw_bvh_build_ref(verts, tris, bmin, bmax, nodes, &err)) ...
 *
 *   // OpenCL path: vertices and nodes stay on the device, nothing is read back
 *   struct thaw_bvh_cl *bc = NULL;
 *   if (thaw_bvh_cl_create(cl, &bc, &err)) ...
 *   every frame: thaw_bvh_cl_build(bc, verts_mem, tris, bmin, bmax, nodes_mem, &err);
 *                thaw_bvh_cl_build_spheres(bc, spheres_mem, n, bmin, bmax, snodes_mem, &err);
 *   thaw_bvh_cl_destroy(bc);
 *
 *   // spheres: the same calls with _spheres, the same node layout and count
 *   thaw_bvh_build_spheres_ref(spheres, n, bmin, bmax, snodes, &err);
 *
 * verts is a soup: triangle i is floats [18 i, 18 i + 18), three vertices of
 * THAW_BVH_VERTEX_FLOATS (px py pz nx ny nz, m); only positions are read.
 * bmin/bmax (m) are the box the centroids are quantized in (10 bits per
 * axis); centroids outside it clamp to its faces, which costs tree quality,
 * never correctness.
 *
 * spheres are THAW_BVH_SPHERE_FLOATS = 4 floats each: centre x, y, z and
 * radius r >= 0 (m), the water stage's particle array.  A sphere's box is
 * [c - r, c + r] and its representative point the centre c (thesis 5.5).
 * Overlapping spheres are separate leaves; nothing merges them.
 *
 * Nodes (struct thaw_bvh_node, 32 bytes, defined in cl/shared/bvh.h): root
 * is node 0; n primitives give n-1 internal nodes; a child >= 0 is a node
 * index, a child < 0 is primitive ~child (leaves are not stored).  n = 1
 * gives one node with left = right = ~0; n = 0 gives none.  Both paths give
 * bit-identical nodes for the same input.  Nothing here traces rays: the
 * tracers walk the nodes themselves (thaw/trace.h).
 */
#ifndef THAW_BVH_H
#define THAW_BVH_H

#include <CL/cl.h>
#include <stdint.h>

#include "shared/bvh.h"
#include "thaw/clctx.h"
#include "thaw/common.h"

/** Nodes a build of tri_count triangles (or spheres) writes: max(1, n-1),
 *  0 for n = 0. */
uint32_t thaw_bvh_node_count(uint32_t tri_count);

/**
 * Build on the CPU into nodes (caller-allocated, thaw_bvh_node_count
 * entries).  THAW_ERR_RANGE for more than THAW_BVH_MAX_TRIS triangles or
 * bounds that are not finite with bmin <= bmax; THAW_ERR_NOMEM.
 */
enum thaw_status thaw_bvh_build_ref(const float *verts, uint32_t tri_count, const float bmin[3],
				    const float bmax[3], struct thaw_bvh_node *nodes,
				    struct thaw_error *err);

/** The same over n spheres (4 floats each): nodes has thaw_bvh_node_count(n)
 *  entries.  Errors as thaw_bvh_build_ref (THAW_BVH_MAX_PRIMS spheres). */
enum thaw_status thaw_bvh_build_spheres_ref(const float *spheres, uint32_t n, const float bmin[3],
					    const float bmax[3], struct thaw_bvh_node *nodes,
					    struct thaw_error *err);

/** Stable ascending sort of (keys, vals) pairs by key, in place, on the CPU:
 *  the order the OpenCL sort produces.  THAW_ERR_NOMEM. */
enum thaw_status thaw_bvh_sort_ref(uint32_t *keys, uint32_t *vals, uint32_t n,
				   struct thaw_error *err);

struct thaw_bvh_cl;

/** Compile the kernels on cl (borrowed; must outlive the builder).  Caller
 *  owns *out (thaw_bvh_cl_destroy). */
enum thaw_status thaw_bvh_cl_create(struct thaw_cl *cl, struct thaw_bvh_cl **out,
				    struct thaw_error *err);

/**
 * Enqueue the whole build on cl's in-order queue: verts (tri_count * 18
 * floats) in, nodes (at least thaw_bvh_node_count(tri_count) nodes; may be a
 * GL-shared buffer the caller has acquired) out.  Scratch buffers grow as
 * needed and are kept between frames.  Nothing waits: the nodes are ready
 * for whatever the caller enqueues next, or after clFinish.  Same errors as
 * thaw_bvh_build_ref, plus THAW_ERR_DEVICE.
 */
enum thaw_status thaw_bvh_cl_build(struct thaw_bvh_cl *bc, cl_mem verts, uint32_t tri_count,
				   const float bmin[3], const float bmax[3], cl_mem nodes,
				   struct thaw_error *err);

/**
 * The same over n spheres (cl_mem of 4 floats each); nodes bit-identical to
 * thaw_bvh_build_spheres_ref.  Has scratch of its own, so a triangle build
 * and a sphere build may be enqueued in the same frame, in either order and
 * without a wait between them; the in-order queue runs them one after the
 * other.
 */
enum thaw_status thaw_bvh_cl_build_spheres(struct thaw_bvh_cl *bc, cl_mem spheres, uint32_t n,
					   const float bmin[3], const float bmax[3], cl_mem nodes,
					   struct thaw_error *err);

/** Enqueue the stable radix sort of n (keys, vals) uint pairs in place (the
 *  build's own sort, exposed for tests and other LBVHs).  No wait. */
enum thaw_status thaw_bvh_cl_sort(struct thaw_bvh_cl *bc, cl_mem keys, cl_mem vals, uint32_t n,
				  struct thaw_error *err);

/** Release kernels and scratch; accepts NULL. */
void thaw_bvh_cl_destroy(struct thaw_bvh_cl *bc);

#endif
