/*
 * thaw/pipeline.h — one run of a scene, frame by frame, through every stage
 * in data-flow order:
 *
 *   import → voxel → [ thermal → water → surface (marching cubes) → bvh → trace → image ]
 *   per frame
 *
 *   struct thaw_run_desc d = { .scene = s };   // device and tracer: AUTO
 *   enum thaw_status st = thaw_run(&d, &report, &err);
 *
 * With THAW_DEVICE_CL the thermal, marching-cubes and LBVH stages run as
 * OpenCL kernels and hand their buffers to the GL tracer without a host
 * round trip where the platform allows (see share.h); with THAW_DEVICE_REF
 * the C twins run and no OpenCL call is made at all.
 */
#ifndef THAW_PIPELINE_H
#define THAW_PIPELINE_H

#include "thaw/common.h"
#include "thaw/import.h"
#include "thaw/scene.h"
#include "thaw/thermal.h"

/* AUTO (the default): OpenCL where a platform exists, else the C twins with
 * a one-line warning.  CL insists (THAW_ERR_NO_DEVICE without it); REF makes
 * no OpenCL call. */
enum thaw_device { THAW_DEVICE_AUTO = 0, THAW_DEVICE_CL, THAW_DEVICE_REF };
/* AUTO (the default): the fastest for the device at hand, GL on a GPU
 * driver, the CPU tracer where GL is a software renderer (llvmpipe) or
 * missing.  GL insists (THAW_ERR_NO_DEVICE without EGL / GL 4.5); CPU and
 * REF (the single-threaded C twin) make no GL call. */
enum thaw_tracer { THAW_TRACER_AUTO = 0, THAW_TRACER_GL, THAW_TRACER_REF, THAW_TRACER_CPU };

/* The stages timed per frame, in data-flow order. */
#define THAW_STAGE_LIST(X)                                                                         \
	X(THERMAL, "thermal")                                                                      \
	X(WATER, "water")                                                                          \
	X(SURFACE, "surface")                                                                      \
	X(BVH, "bvh")                                                                              \
	X(SHARE, "share")                                                                          \
	X(TRACE, "trace")                                                                          \
	X(OUTPUT, "output")

enum thaw_stage {
#define THAW_X_STAGE(name, text) THAW_STAGE_##name,
	THAW_STAGE_LIST(THAW_X_STAGE)
#undef THAW_X_STAGE
		THAW_STAGE_COUNT
};
const char *thaw_stage_name(enum thaw_stage s);

struct thaw_run_desc {
	const struct thaw_scene *scene;
	enum thaw_device device;
	enum thaw_tracer tracer; /* AUTO: GL on a GPU driver, else the CPU tracer */
	int frames;		 /* 0 = scene.simulation.frames */
	int progress;		 /* 1 = progress line on stderr */
};

struct thaw_run_report {
	uint32_t particles_initial, particles_final;
	uint32_t triangles_first, triangles_last;
	uint32_t water_particles_last;
	int frames;	 /* the run's last frame + 1 */
	int first_frame; /* the first frame this call drew: 0, or after --resume the
			    frames its state follows (the stage times cover the rest) */
	double setup_ms; /* import + voxelize + device set-up */
	double state_ms; /* writing state files (output.state_every) */
	double stage_ms[THAW_STAGE_COUNT]; /* summed over frames */
	double stage_median_ms[THAW_STAGE_COUNT];
	char share_path[64]; /* CL -> GL: "khr_gl_sharing", "zero-copy", "copy";
			      * CL without GL: "read-back"; C path: "upload"
			      * (to GL) or "host" (C tracer) */
	char voxel_method[32];
	char physics[16]; /* the backend that ran: "OpenCL" or "C" */
	char tracer[16];  /* "GL", "CPU" or "C" (the C twin) */
};

/* What thaw_run_check finds a run of the scene would build and hold. */
struct thaw_run_estimate {
	int ice_count;
	struct thaw_mesh_report meshes[THAW_SCENE_MAX_ICE]; /* each body as imported */
	int32_t dims[3];				    /* the lattice, cells (bodies merged) */
	float h;					    /* voxel edge, m */
	uint32_t particles;				    /* ice particles */
	char voxel_method[32];
	uint32_t water_capacity; /* water particle slots; 0 with water off */
	uint64_t lattice_bytes;	 /* voxelizing and the ice arrays */
	uint64_t image_bytes;	 /* the frame and the tracer's copy of it */
	uint64_t water_bytes;	 /* the water stage's slots and grid, the spheres */
	uint64_t thermal_bytes;	 /* the thermal stage's scratch, per particle */
	uint64_t surface_bytes;	 /* marching cubes: field, offsets, triangles */
	uint64_t bvh_bytes;	 /* the surface's BVH and its build's scratch */
	uint32_t triangles;	 /* surface triangles expected: 2 per exposed face */
	uint64_t total_bytes;
	uint64_t available_bytes;  /* the machine's free memory; 0 = unknown */
	char available_from[48];   /* where that came from: "MemAvailable" ... */
	uint64_t photons_per_step; /* the sources' photons, each time step */
	uint64_t steps;		   /* time steps of the whole run */
	uint64_t rays_per_frame;   /* pixels x (max_depth + 1), at most */
};

/**
 * Everything thaw_run refuses before it writes or allocates a frame, with
 * the very functions thaw_run runs: import every model (assimp, topology),
 * the lattice each resolution makes of it and whether any cell is inside,
 * the thermal plan (a dt past the stability limit), the water stage's
 * settings, the tracers' checks, the output folder, and an estimate of the
 * memory (lattice, thermal scratch, image, water budget, marching cubes,
 * BVH) against the machine's available memory (MemAvailable of
 * /proc/meminfo, else sysconf's free pages; THAW_MEMORY_AVAILABLE, in
 * bytes, overrides both), and of the work (photons, steps, rays).
 * thaw check calls it; thaw_run calls it first.  est may be NULL.  Errors
 * name the scene file and the key: THAW_ERR_MODEL, THAW_ERR_IO,
 * THAW_ERR_RANGE (a memory estimate above what is available too).
 */
enum thaw_status thaw_run_check(const struct thaw_scene *scene, struct thaw_run_estimate *est,
				struct thaw_error *err);

/** Print the estimate: bodies, lattice, memory, work ("# " comment
 *  lines). */
void thaw_run_estimate_print(const struct thaw_run_estimate *est, FILE *f);

/** The scene's thermal settings as the thermal stage takes them (the one
 *  mapping; src/pipeline/settings.c). */
struct thaw_thermal_params thaw_scene_thermal_params(const struct thaw_scene *s);

/** Run the scene: writes <output.dir>/<prefix>NNNN.png per frame,
 *  stats.jsonl and, every output.state_every frames, state.thaw; with
 *  output.resume goes on from the state in the folder (docs/reliability.md).
 *  Fills report (may be NULL) with the per-stage times;
 *  thaw_run_report_print prints them. */
enum thaw_status thaw_run(const struct thaw_run_desc *desc, struct thaw_run_report *report,
			  struct thaw_error *err);

/** Print the per-stage timing table. */
void thaw_run_report_print(const struct thaw_run_report *r, FILE *f);

#endif
