/*
 * thaw/trace.h — Whitted ray tracing of the ice mesh and the water
 * particles over a checker floor under a sky gradient (thesis 4.3, Eq.
 * 4.7-4.9): a GL 4.5 compute shader (shaders/trace.comp), its plain-C
 * twin, and the CPU tracer, which runs the twin's per-ray code
 * (cl/shared/trace_ray.h) on worker threads over a wide BVH.  See
 * docs/trace.md.
 *
 *   struct thaw_trace_gl *t = NULL;
 *   thaw_trace_gl_create(gl, scene, &t, &err);    // compiles the shader for this scene
 *   struct thaw_trace_frame f = {
 *           .verts = &verts, .nodes = &nodes,    // GL buffers (thaw/gl.h)
 *           .tri_count = n, .node_count = n > 1 ? n - 1 : n,
 *   };
 *   uint8_t *rgb = malloc(3 * w * h);            // scene->render.width/height
 *   thaw_trace_gl_render(t, &f, rgb, &err);      // row 0 is the top row
 *   thaw_trace_gl_destroy(t);
 *
 *   // the C twin reads f.verts_host / f.nodes_host instead:
 *   thaw_trace_ref_render(scene, &f, rgb, &err);
 *
 *   // the CPU tracer reads them too: the twin's image, on every core
 *   struct thaw_trace_cpu *c = NULL;
 *   thaw_trace_cpu_create(&(struct thaw_trace_cpu_desc){0}, &c, &err);
 *   thaw_trace_cpu_render(c, scene, &f, rgb, &err);   // every frame
 *   thaw_trace_cpu_destroy(c);
 *
 *   // water: n spheres (4 floats each) and their LBVH (thaw/bvh.h,
 *   // thaw_bvh_build_spheres_*); leave all six fields zero for a dry frame
 *   f.spheres = &spheres; f.sphere_nodes = &sphere_nodes;   // GL
 *   f.spheres_host = s; f.sphere_nodes_host = snodes;       // C twin
 *   f.sphere_count = n; f.sphere_node_count = n > 1 ? n - 1 : n;
 *
 * Inputs: a triangle soup, 18 floats per triangle (3 vertices of px py pz nx
 * ny nz, counter-clockwise seen from outside), and its LBVH, 32-byte nodes
 * laid out as struct thaw_trace_node (root 0; child < 0 is the leaf holding
 * triangle ~child; n triangles have n-1 nodes, one triangle has one node
 * whose children are both ~0, none has none).  Water particles: spheres of
 * THAW_TRACE_FLOATS_PER_SPHERE floats (centre x, y, z, radius; m) with an
 * LBVH of the same node layout and count rule; with render.water = spheres
 * each sphere is a surface of its own, with metaballs (every tracer)
 * each is a ball of support sqrt(3) radius and the drops merge into one
 * isosurface (thesis 4.2; docs/trace.md).  Output: sRGB, 8 bits
 * per channel, packed RGB, w*h*3 bytes.
 */
#ifndef THAW_TRACE_H
#define THAW_TRACE_H

#include <stdint.h>

#include "thaw/common.h"
#include "thaw/gl.h"
#include "thaw/scene.h"

/* Deepest render.max_depth accepted (the ray stack has one slot per level). */
#define THAW_TRACE_MAX_DEPTH   16
#define THAW_TRACE_MAX_SAMPLES 256 /* render.samples: primary rays per pixel */
/* The rest of what the tracers accept of a scene (its render.* and
 * camera.fov_deg keys take the same limits): image sides in pixels, the
 * refractive indices, the vertical field of view in degrees. */
#define THAW_TRACE_MAX_SIDE 16384
/* render.water: how the water particles are drawn (docs/trace.md) */
enum thaw_trace_water {
	THAW_TRACE_WATER_SPHERES = 0, /* each particle its own sphere */
	THAW_TRACE_WATER_METABALLS,   /* thesis 4.2-4.3: one isosurface */
};
#define THAW_TRACE_IOR_MIN 1.0f
#define THAW_TRACE_IOR_MAX 3.0f
#define THAW_TRACE_FOV_MIN 1.0f
#define THAW_TRACE_FOV_MAX 179.0f
/* Node-index stack of the BVH walk: deeper trees lose their deepest nodes. */
#define THAW_TRACE_BVH_STACK	     64
#define THAW_TRACE_FLOATS_PER_TRI    18
#define THAW_TRACE_FLOATS_PER_SPHERE 4

/* The node layout both paths read (the bvh stage's struct thaw_bvh_node). */
struct thaw_trace_node {
	float bmin[3];
	int32_t left; /* >= 0 internal node, < 0 leaf: triangle (sphere) ~left */
	float bmax[3];
	int32_t right;
};

struct thaw_trace_frame {		    /* what one frame draws */
	const struct thaw_gl_buffer *verts; /* GL path: the soup; C path uses verts_host */
	const struct thaw_gl_buffer *nodes;
	const float *verts_host; /* C twin inputs */
	const void *nodes_host;	 /* struct thaw_bvh_node-compatible, 32 bytes each */
	uint32_t tri_count, node_count;
	/* Water particles; all zero (sphere_count 0) draws a dry frame,
	 * exactly as before water existed. */
	const struct thaw_gl_buffer *spheres;	   /* GL path: 16 bytes per sphere */
	const struct thaw_gl_buffer *sphere_nodes; /* GL path: their LBVH */
	const float *spheres_host;		   /* C twin inputs */
	const void *sphere_nodes_host;
	uint32_t sphere_count, sphere_node_count;
	/* render.water = metaballs, host tracers: gather every ball for every
	 * ray instead of walking their LBVH (Experiment 4's "no BVH" row,
	 * thaw bench trace --no-water-bvh); hits differ only by the order
	 * of Eq. 4.5's sums. */
	int metaball_no_bvh;
};

struct thaw_trace_gl;

/** Compile the tracer for scene (features it does not use are compiled out)
 *  and keep its parameters; the scene is not kept.  THAW_ERR_RANGE for an
 *  unusable camera or render block, THAW_ERR_BUILD (log on stderr) if the
 *  shader fails to build.  Caller owns *out (thaw_trace_gl_destroy). */
enum thaw_status thaw_trace_gl_create(struct thaw_gl *gl, const struct thaw_scene *scene,
				      struct thaw_trace_gl **out, struct thaw_error *err);
/** Render into rgb (w*h*3 bytes, caller-owned), reading the frame's GL buffers
 *  (verts/nodes may be NULL when tri_count is 0, spheres/sphere_nodes when
 *  sphere_count is 0).  Blocks until done.  THAW_ERR_RANGE if the counts
 *  disagree or a buffer is too small.  The first frame with water compiles
 *  a second shader variant (kept for later wet frames; dry frames go on
 *  using the first), so it may also fail with THAW_ERR_BUILD. */
enum thaw_status thaw_trace_gl_render(struct thaw_trace_gl *t, const struct thaw_trace_frame *f,
				      uint8_t *rgb, struct thaw_error *err);
/** Accepts NULL. */
void thaw_trace_gl_destroy(struct thaw_trace_gl *t);

/** What both tracers refuse in a scene before they draw (THAW_ERR_RANGE
 *  naming the file and the render.* or camera.* key), checked without a
 *  frame or a GL context: the same check their render calls run. */
enum thaw_status thaw_trace_scene_check(const struct thaw_scene *scene, struct thaw_error *err);

/** C twin: the same image as thaw_trace_gl_render within the tolerance in
 *  docs/trace.md, from f->verts_host, f->nodes_host and, with water,
 *  f->spheres_host and f->sphere_nodes_host.  Single-threaded and slow;
 *  meant for tests and the probe below (thaw_trace_cpu_render draws the
 *  same image on every core). */
enum thaw_status thaw_trace_ref_render(const struct thaw_scene *scene,
				       const struct thaw_trace_frame *f, uint8_t *rgb,
				       struct thaw_error *err);

/* Rays by kind, as the host tracers count them: a pixel's first ray, the
 * shadow rays towards the lights, and every reflected or refracted ray. */
enum thaw_trace_ray_kind {
	THAW_TRACE_RAY_PRIMARY,
	THAW_TRACE_RAY_SHADOW,
	THAW_TRACE_RAY_SECONDARY,
	THAW_TRACE_RAY_KINDS
};

/* The CPU tracer (docs/trace.md): the C twin's per-ray code
 * (cl/shared/trace_ray.h) on worker threads, over an 8-wide tree collapsed
 * from each frame's LBVH and walked with 8-lane box and 4-lane triangle
 * tests (AVX2 where the CPU has it, portable vectors elsewhere). */
struct thaw_trace_cpu_desc {
	int threads;  /* workers, calling thread included; 0 = the CPUs online; at most 256 */
	int portable; /* 1: the portable vector code even where AVX2 exists */
};

struct thaw_trace_cpu_stats { /* the last frame drawn */
	double build_ms;      /* collapsing the LBVH into the wide tree */
	double trace_ms;      /* drawing the pixels */
	uint64_t rays[THAW_TRACE_RAY_KINDS];
	uint64_t metaball_queries; /* thaw_metaball_list_hit calls (render.water = metaballs) */
	uint32_t wide_nodes, leaves;
	int threads;	 /* workers that ran */
	const char *isa; /* "avx2" or "portable" (static string) */
};

struct thaw_trace_cpu;

/** A CPU tracer; desc may be NULL (all defaults).  THAW_ERR_RANGE for a
 *  thread count outside 0..256.  Caller owns *out (thaw_trace_cpu_destroy). */
enum thaw_status thaw_trace_cpu_create(const struct thaw_trace_cpu_desc *desc,
				       struct thaw_trace_cpu **out, struct thaw_error *err);
/** Draw f into rgb (w*h*3 bytes, caller-owned) from its host arrays, as
 *  thaw_trace_ref_render does, with the same inputs and errors (plus
 *  THAW_ERR_NOMEM): byte for byte the C twin's image on every scene the
 *  tests draw (docs/trace.md says why, and where it may differ), whatever
 *  the thread count.  The wide tree is rebuilt every call, inside it; its
 *  scratch is kept in t and grows with the triangle count.  Not reentrant
 *  on one t. */
enum thaw_status thaw_trace_cpu_render(struct thaw_trace_cpu *t, const struct thaw_scene *scene,
				       const struct thaw_trace_frame *f, uint8_t *rgb,
				       struct thaw_error *err);
/** What the last thaw_trace_cpu_render did (before the first: only threads,
 *  the count it will start, and isa). */
void thaw_trace_cpu_stats(const struct thaw_trace_cpu *t, struct thaw_trace_cpu_stats *out);
/** Accepts NULL. */
void thaw_trace_cpu_destroy(struct thaw_trace_cpu *t);

/* The C twin's probe: one ray through the very trace() the renderer runs,
 * with every ray it spawns written down (tests/test_reference_trace.c). */
#define THAW_TRACE_LOG_MAX 64

/* How a segment was spawned. */
enum thaw_trace_seg_kind {
	THAW_TRACE_SEG_PRIMARY,
	THAW_TRACE_SEG_REFLECTED, /* Eq. 4.8, pushed on the ray stack */
	THAW_TRACE_SEG_REFRACTED, /* Eq. 4.9, replaced its parent */
};

/* What a segment met. */
enum thaw_trace_seg_end {
	THAW_TRACE_END_SKY,
	THAW_TRACE_END_FLOOR,
	THAW_TRACE_END_ICE,
	THAW_TRACE_END_WATER,
};

struct thaw_trace_seg {
	float o[3], d[3]; /* origin (stepped 0.1 mm off its surface), unit direction */
	float w;	  /* throughput: its share of the pixel */
	int depth;	  /* 0 for the primary ray */
	int parent;	  /* index of the segment that spawned it; -1 for the primary */
	int kind;	  /* enum thaw_trace_seg_kind */
	int end;	  /* enum thaw_trace_seg_end */
	float t;	  /* distance along d to what it met; 0 for the sky */
};

struct thaw_trace_ray_log {
	int n;	     /* segments in seg[], in the order trace() spawned them */
	int dropped; /* spawned past seg[]'s end; they would have been seg[n], seg[n + 1], ... */
	struct thaw_trace_seg seg[THAW_TRACE_LOG_MAX];
};

/** Trace one ray from o along d (normalised here) through the C twin's
 *  trace(), exactly as a pixel's primary ray: rgb gets its linear colour
 *  (before clamping and sRGB), and log, if not NULL, every segment (it is
 *  cleared first; rays the tracer drops for max_depth or min_intensity are
 *  never spawned, so never logged).  Same inputs and errors as
 *  thaw_trace_ref_render; render.width/height are only validated. */
enum thaw_status thaw_trace_ref_ray(const struct thaw_scene *scene,
				    const struct thaw_trace_frame *f, const float o[3],
				    const float d[3], float rgb[3], struct thaw_trace_ray_log *log,
				    struct thaw_error *err);

#endif
