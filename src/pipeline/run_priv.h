/*
 * run_priv.h — what the pipeline's files share: the run's state, the
 * scene-to-settings mapping (settings.c), the checks made before anything is
 * written (check.c) and the backends (backend.c), one table of operations
 * per device, chosen once when a run starts, so the frame loop (run.c) is a
 * single path that never asks which device it is on.
 */
#ifndef THAW_PIPELINE_RUN_PRIV_H
#define THAW_PIPELINE_RUN_PRIV_H

#include "share.h"
#include "thaw/bvh.h"
#include "thaw/gl.h"
#include "thaw/pipeline.h"
#include "thaw/state.h"
#include "thaw/surface.h"
#include "thaw/thermal.h"
#include "thaw/trace.h"
#include "thaw/voxel.h"
#include "thaw/water.h"

struct run;

/* The physics and geometry of one device: the thermal step, the water
 * step (only called when the scene has water), and a frame's surface and
 * BVHs made ready for the tracer. */
struct run_physics {
	const char *name; /* "OpenCL" or "C" */
	enum thaw_status (*thermal_step)(struct run *r, const struct thaw_thermal_params *tp,
					 struct thaw_thermal_totals *totals,
					 struct thaw_error *err);
	enum thaw_status (*water_step)(struct run *r, float dt, struct thaw_water_stats *ws,
				       struct thaw_error *err);
	enum thaw_status (*geometry)(struct run *r, struct thaw_trace_frame *fr, double *ms,
				     struct thaw_error *err);
	/* the stages' state into the host arrays (r->ice, r->water), where
	 * the state file's writer reads it; the device keeps running on its
	 * own copy */
	enum thaw_status (*sync_host)(struct run *r, struct thaw_error *err);
};

/* What draws a frame into r->rgb. */
struct run_tracer {
	const char *name; /* "GL", "CPU" or "C" */
	enum thaw_status (*render)(struct run *r, const struct thaw_trace_frame *fr,
				   struct thaw_error *err);
};

/* Everything a run holds; released by run_release in reverse order. */
struct run {
	const struct thaw_scene *scene;
	const struct run_physics *physics; /* chosen once, by run_open_backends */
	const struct run_tracer *tracer_ops;
	struct thaw_ice *ice;
	struct thaw_gl *gl;
	struct thaw_trace_gl *tracer;
	struct thaw_trace_cpu *cpu_tracer; /* the CPU tracer, when it draws */
	struct thaw_cl *cl;
	struct thaw_share *share;
	struct thaw_thermal_cl *thermal;
	struct thaw_water *water; /* NULL when the scene turns water off */
	struct thaw_water_cl *water_cl;
	float sphere_bmin[3], sphere_bmax[3];
	struct thaw_surface_cl *surface;
	struct thaw_bvh_cl *bvh;
	/* CL + GL: the shared soup and nodes.  CL without GL: plain buffers. */
	struct thaw_shared_buffer verts, nodes, spheres, sphere_nodes;
	cl_mem plain[4]; /* same four, when there is no GL */
	size_t plain_cap[4];
	/* Host copies (C path, or CL without GL). */
	float *verts_host;
	struct thaw_bvh_node *nodes_host;
	size_t nodes_host_cap;
	float *spheres_host; /* 4 floats per water particle slot */
	struct thaw_bvh_node *sphere_nodes_host;
	/* C path + GL tracer: uploaded each frame. */
	struct thaw_gl_buffer up[4];
	uint8_t *rgb;
	/* --resume: the state read by run_prepare (NULL when starting at
	 * frame 0); the state file's bytes, reused frame to frame. */
	struct thaw_state *state;
	struct thaw_state_out state_out;
};

/* The simulation's state between frames, beside the stages'. */
struct run_sim {
	struct thaw_thermal_params tp;
	struct thaw_thermal_totals totals;
	struct thaw_water_stats ws;	  /* the last water call's */
	struct thaw_water_stats frame_ws; /* summed over the frame's calls */
};

/* settings.c: the scene's values as the stages' settings. */
struct thaw_water_params run_water_params(const struct thaw_scene *s, const struct thaw_ice *ice);
void run_blame(struct thaw_error *err, const struct thaw_scene *s, const char *key);
void run_water_blame(struct thaw_error *err, const struct thaw_scene *s);

/* check.c: whether name is one of a run's per-frame files, <prefix>NNNN.png,
 * ice_NNNN.ply|obj|glb or water_NNNN.ply, or one of those with ".tmp"
 * after it (*tmp); *frame gets NNNN. */
int run_frame_file(const char *name, const char *prefix, uint32_t *frame, int *tmp);

/* check.c: everything a run refuses before it writes; r->ice is built. */
enum thaw_status run_prepare(struct run *r, struct thaw_run_estimate *e, struct thaw_error *err);

/* backend.c: the water stage's host side, the devices and their tables. */
enum thaw_status run_open_water(struct run *r, struct thaw_error *err);
enum thaw_status run_open_backends(struct run *r, enum thaw_device device, enum thaw_tracer tracer,
				   struct thaw_run_report *rep, struct thaw_error *err);

/* state.c: state files and --resume (docs/reliability.md). */
/* FNV-1a 64 of the scene's resolved settings, less those a resume may
 * change (output.dir, .overwrite, .resume, .state_every, simulation.frames). */
uint64_t run_settings_hash(const struct thaw_scene *s);
/* With output.resume: read and check <dir>/state.thaw into r->state (left
 * NULL when there is none); before anything is written. */
enum thaw_status run_state_load(struct run *r, struct thaw_error *err);
/* r->state into r->ice and r->water, before the backends upload them. */
enum thaw_status run_state_apply(struct run *r, struct thaw_error *err);
/* After the backends: the physics the state was written by must run; the
 * run's own state (m, the report) from r->state; the folder tidied (the
 * frames drawn after the state, and temporaries, gone). */
enum thaw_status run_state_resume(struct run *r, struct run_sim *m, struct thaw_run_report *rep,
				  struct thaw_error *err);
/* Write <dir>/state.thaw after `frames` frames (0: the initial state),
 * replacing the last one whole. */
enum thaw_status run_state_save(struct run *r, const struct run_sim *m,
				const struct thaw_run_report *rep, int frames,
				struct thaw_error *err);

/* run.c */
void run_release(struct run *r);

#endif
