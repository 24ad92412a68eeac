/*
 * backend.c — what differs between devices, in one table each: the
 * physics and geometry on OpenCL or on the C twins, the frame drawn by the
 * GL compute tracer, the CPU tracer or the single-threaded C twin.  run_open_backends picks the
 * tables once, when the run starts; the frame loop only calls through them.
 */
#include <stdlib.h>
#include <string.h>

#include "run_priv.h"

enum thaw_status run_open_water(struct run *r, struct thaw_error *err)
{
	struct thaw_water_params wp = run_water_params(r->scene, r->ice);
	enum thaw_status st = thaw_water_create(r->ice, &wp, &r->water, err);
	if (st) {
		run_water_blame(err, r->scene);
		return st;
	}
	/* The sphere LBVH quantizes centres within the walls, grown by the
	 * largest radius a drop can have. */
	for (int a = 0; a < 3; a++) {
		r->sphere_bmin[a] = r->water->params.bounds_min[a] - 2.0f * r->water->dx;
		r->sphere_bmax[a] = r->water->params.bounds_max[a] + 2.0f * r->water->dx;
	}
	r->spheres_host = malloc((size_t)r->water->capacity * 4 * sizeof(float));
	r->sphere_nodes_host = malloc((size_t)thaw_bvh_node_count(r->water->capacity) *
				      sizeof(struct thaw_bvh_node));
	if (!r->spheres_host || !r->sphere_nodes_host)
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
	return THAW_OK;
}

/* A GL renderer that runs on the CPU: there the CPU tracer is faster
 * (docs/trace.md, Speed). */
static int gl_is_software(const struct thaw_gl *gl)
{
	const char *d = thaw_gl_describe(gl);
	return strstr(d, "llvmpipe") || strstr(d, "softpipe") || strstr(d, "SWR");
}

/* The tracer: THAW_TRACER_GL insists on GL; AUTO takes GL on a GPU driver
 * and the CPU tracer where GL is a software renderer or missing (with a
 * warning); CPU and REF open no GL context. */
static enum thaw_status open_tracer(struct run *r, enum thaw_tracer tracer, struct thaw_error *err)
{
	enum thaw_status st;
	if (tracer == THAW_TRACER_GL || tracer == THAW_TRACER_AUTO) {
		struct thaw_error gl_err = {0};
		st = thaw_gl_create(&r->gl, &gl_err);
		if (st && tracer == THAW_TRACER_GL) {
			if (err)
				*err = gl_err;
			return st;
		}
		if (st)
			thaw_log_warn("%s; tracing on the CPU instead", gl_err.message);
		else
			thaw_log_verbose("GL: %s", thaw_gl_describe(r->gl));
		if (!st && tracer == THAW_TRACER_AUTO && gl_is_software(r->gl)) {
			thaw_log_verbose("GL renders in software: tracing on the CPU, which is "
					 "faster there");
			thaw_gl_destroy(r->gl);
			r->gl = NULL;
		}
	}
	if (r->gl) {
		struct thaw_error tr_err = {0};
		st = thaw_trace_gl_create(r->gl, r->scene, &r->tracer, &tr_err);
		if (st && tracer == THAW_TRACER_GL) {
			if (err)
				*err = tr_err;
			return st;
		}
		if (st) {
			thaw_log_warn("%s; tracing on the CPU instead", tr_err.message);
			thaw_gl_destroy(r->gl);
			r->gl = NULL;
		}
	}
	if (!r->gl && tracer != THAW_TRACER_REF) {
		if ((st = thaw_trace_cpu_create(NULL, &r->cpu_tracer, err)))
			return st;
		struct thaw_trace_cpu_stats cs;
		thaw_trace_cpu_stats(r->cpu_tracer, &cs);
		thaw_log_verbose("CPU tracer: %d threads, %s", cs.threads, cs.isa);
	}
	return THAW_OK;
}

/* OpenCL after its context exists: a GL-sharing context where the platform
 * offers one, the CL/GL sharing path, and every stage's CL side. */
static enum thaw_status open_cl(struct run *r, struct thaw_run_report *rep, struct thaw_error *err)
{
	enum thaw_status st;
	cl_context_properties props[8];
	const cl_context_properties *p =
		thaw_share_cl_properties(r->gl, thaw_cl_platform(r->cl), props);
	int khr = 0;
	if (p) {
		/* A GL-sharing context can fail (a CL platform beside another
		 * vendor's EGL): then keep the plain one. */
		struct thaw_cl *shared = NULL;
		struct thaw_error khr_err = {0};
		if (thaw_cl_create(&(struct thaw_cl_desc){.properties = p}, &shared, &khr_err) ==
		    THAW_OK) {
			thaw_cl_destroy(r->cl);
			r->cl = shared;
			khr = 1;
		} else {
			thaw_log_verbose("no GL-sharing CL context (%s)", khr_err.message);
		}
	}
	thaw_log_verbose("OpenCL: %s", thaw_cl_describe(r->cl));
	if (r->gl) {
		st = thaw_share_create(r->gl, r->cl, khr, &r->share, err);
		if (st)
			return st;
		snprintf(rep->share_path, sizeof(rep->share_path), "%s",
			 thaw_share_path_name(thaw_share_path_of(r->share)));
	} else {
		snprintf(rep->share_path, sizeof(rep->share_path), "read-back");
	}
	thaw_log_verbose("CL/GL buffer sharing: %s", rep->share_path);

	st = thaw_thermal_cl_create(r->cl, r->ice, &r->thermal, err);
	if (!st && r->water)
		st = thaw_water_cl_create(r->cl, r->ice, thaw_thermal_cl_buffers(r->thermal),
					  r->water, &r->water_cl, err);
	if (!st)
		st = thaw_surface_cl_create(
			r->cl, r->ice, &(struct thaw_surface_params){.use_water = r->water != NULL},
			&r->surface, err);
	if (!st)
		st = thaw_bvh_cl_create(r->cl, &r->bvh, err);
	return st;
}

static enum thaw_status grow_cl(struct run *r, cl_mem *m, size_t *cap, size_t size,
				struct thaw_error *err)
{
	if (size == 0)
		size = 64;
	if (*m && *cap >= size)
		return THAW_OK;
	if (*m)
		clReleaseMemObject(*m);
	*cap = size + size / 2;
	cl_int rc;
	*m = clCreateBuffer(thaw_cl_context(r->cl), CL_MEM_READ_WRITE, *cap, NULL, &rc);
	return thaw_cl_check(rc, "clCreateBuffer", err);
}

/* The four buffers a frame hands the tracer, in one order everywhere. */
enum { BUF_VERTS, BUF_NODES, BUF_SPHERES, BUF_SPHERE_NODES, BUF_COUNT };

static size_t frame_bytes(int i, uint32_t tris, uint32_t spheres)
{
	switch (i) {
	case BUF_VERTS:
		return (size_t)tris * 3 * THAW_VERTEX_FLOATS * sizeof(float);
	case BUF_NODES:
		return (size_t)thaw_bvh_node_count(tris) * sizeof(struct thaw_bvh_node);
	case BUF_SPHERES:
		return (size_t)spheres * 4 * sizeof(float);
	default:
		return (size_t)thaw_bvh_node_count(spheres) * sizeof(struct thaw_bvh_node);
	}
}

static void frame_counts(struct thaw_trace_frame *fr, uint32_t tris, uint32_t spheres)
{
	fr->tri_count = tris;
	fr->node_count = thaw_bvh_node_count(tris);
	fr->sphere_count = spheres;
	fr->sphere_node_count = thaw_bvh_node_count(spheres);
}

/* The host copies every tracer path may read, and the stage times. */
static void frame_finish(const struct run *r, struct thaw_trace_frame *fr, double *ms, double t0,
			 double t1, double t2)
{
	fr->verts_host = r->verts_host;
	fr->nodes_host = r->nodes_host;
	fr->spheres_host = r->spheres_host;
	fr->sphere_nodes_host = r->sphere_nodes_host;
	ms[THAW_STAGE_SURFACE] = t1 - t0;
	ms[THAW_STAGE_BVH] = t2 - t1;
	ms[THAW_STAGE_SHARE] = thaw_now_ms() - t2;
}

/* Surface + BVHs on OpenCL, into the shared buffers (or plain ones, read
 * back, when there is no GL). */
static enum thaw_status frame_geometry_cl(struct run *r, struct thaw_trace_frame *fr, double *ms,
					  struct thaw_error *err)
{
	cl_command_queue q = thaw_cl_queue(r->cl);
	const struct thaw_ice_buffers *ib = thaw_thermal_cl_buffers(r->thermal);
	double t0 = thaw_now_ms(), t1 = t0, t2 = t0;
	uint32_t tris = 0, nsph = 0;
	enum thaw_status st = thaw_surface_cl_count(r->surface, r->ice, ib->cell, ib->latent,
						    ib->water, ib->alive, &tris, err);
	if (st)
		return st;
	cl_mem water_spheres = r->water_cl ? thaw_water_cl_spheres(r->water_cl, &nsph) : NULL;
	struct thaw_shared_buffer *bufs[BUF_COUNT] = {&r->verts, &r->nodes, &r->spheres,
						      &r->sphere_nodes};
	cl_mem mem[BUF_COUNT];
	for (int i = 0; i < BUF_COUNT; i++) {
		size_t bytes = frame_bytes(i, tris, nsph);
		if (r->share) {
			if ((st = thaw_share_ensure(r->share, bufs[i], bytes, err)))
				return st;
			bufs[i]->used = bytes;
			mem[i] = bufs[i]->cl;
		} else {
			if ((st = grow_cl(r, &r->plain[i], &r->plain_cap[i], bytes, err)))
				return st;
			mem[i] = r->plain[i];
		}
	}
	if (r->share && (st = thaw_share_begin_cl(r->share, bufs, BUF_COUNT, err)))
		return st;
	if (tris && (st = thaw_surface_cl_emit(r->surface, mem[BUF_VERTS], err)))
		goto err_shared;
	if ((st = thaw_cl_check(clFinish(q), "marching cubes", err)))
		goto err_shared;
	t1 = thaw_now_ms();
	struct thaw_surface_grid grid;
	thaw_surface_grid_of(r->surface, &grid);
	if (tris && (st = thaw_bvh_cl_build(r->bvh, mem[BUF_VERTS], tris, grid.bmin, grid.bmax,
					    mem[BUF_NODES], err)))
		goto err_shared;
	if (nsph) {
		cl_int rc =
			clEnqueueCopyBuffer(q, water_spheres, mem[BUF_SPHERES], 0, 0,
					    frame_bytes(BUF_SPHERES, tris, nsph), 0, NULL, NULL);
		if ((st = thaw_cl_check(rc, "copying water spheres", err)) ||
		    (st = thaw_bvh_cl_build_spheres(r->bvh, water_spheres, nsph, r->sphere_bmin,
						    r->sphere_bmax, mem[BUF_SPHERE_NODES], err)))
			goto err_shared;
	}
	if ((st = thaw_cl_check(clFinish(q), "LBVH build", err)))
		goto err_shared;
	t2 = thaw_now_ms();
	frame_counts(fr, tris, nsph);
	if (r->share && r->scene->output.mesh) {
		/* output.mesh: the soup on the host too, for the exporter */
		size_t vbytes = frame_bytes(BUF_VERTS, tris, nsph);
		free(r->verts_host);
		r->verts_host = malloc(vbytes ? vbytes : 1);
		if (!r->verts_host)
			st = thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
		else if (vbytes)
			st = thaw_cl_check(clEnqueueReadBuffer(q, mem[BUF_VERTS], CL_TRUE, 0,
							       vbytes, r->verts_host, 0, NULL,
							       NULL),
					   "reading the surface back", err);
		if (st)
			goto err_shared;
	}
	if (r->share) {
		st = thaw_share_end_cl(r->share, bufs, BUF_COUNT, err);
		fr->verts = &r->verts.gl;
		fr->nodes = &r->nodes.gl;
		fr->spheres = &r->spheres.gl;
		fr->sphere_nodes = &r->sphere_nodes.gl;
	} else {
		/* No GL: the C tracer reads host copies. */
		size_t vbytes = frame_bytes(BUF_VERTS, tris, nsph);
		uint32_t nn = fr->node_count;
		free(r->verts_host);
		r->verts_host = malloc(vbytes ? vbytes : 1);
		if (nn > r->nodes_host_cap) {
			free(r->nodes_host);
			r->nodes_host = malloc((size_t)nn * sizeof(*r->nodes_host));
			r->nodes_host_cap = nn;
		}
		if (!r->verts_host || (nn && !r->nodes_host))
			return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL,
					      "out of memory");
		void *dst[BUF_COUNT] = {r->verts_host, r->nodes_host, r->spheres_host,
					r->sphere_nodes_host};
		cl_int rc = CL_SUCCESS;
		for (int i = 0; i < BUF_COUNT && rc == CL_SUCCESS; i++) {
			size_t bytes = frame_bytes(i, tris, nsph);
			if (bytes)
				rc = clEnqueueReadBuffer(q, mem[i], CL_TRUE, 0, bytes, dst[i], 0,
							 NULL, NULL);
		}
		st = thaw_cl_check(rc, "reading the frame back", err);
	}
	frame_finish(r, fr, ms, t0, t1, t2);
	return st;

err_shared:
	/* Hand the GL objects back even on failure (status already set). */
	if (r->share)
		thaw_share_end_cl(r->share, bufs, BUF_COUNT, NULL);
	return st;
}

static enum thaw_status upload(struct thaw_gl *gl, struct thaw_gl_buffer *b, const void *data,
			       size_t size, struct thaw_error *err)
{
	if (size == 0)
		size = 64, data = NULL;
	if (b->size < size) {
		thaw_gl_buffer_destroy(b);
		enum thaw_status st = thaw_gl_buffer_create(gl, size + size / 2, 0, b, err);
		if (st)
			return st;
	}
	return data ? thaw_gl_buffer_upload(b, data, size, err) : THAW_OK;
}

/* Surface + BVHs with the C twins; uploaded to GL when GL traces. */
static enum thaw_status frame_geometry_ref(struct run *r, struct thaw_trace_frame *fr, double *ms,
					   struct thaw_error *err)
{
	double t0 = thaw_now_ms();
	uint32_t tris = 0, nsph = 0;
	struct thaw_surface_grid grid;
	free(r->verts_host);
	r->verts_host = NULL;
	enum thaw_status st = thaw_surface_extract_ref(
		r->ice, &(struct thaw_surface_params){.use_water = r->water != NULL},
		&r->verts_host, &tris, &grid, err);
	if (st)
		return st;
	double t1 = thaw_now_ms();
	uint32_t nn = thaw_bvh_node_count(tris);
	if (nn > r->nodes_host_cap) {
		free(r->nodes_host);
		r->nodes_host = malloc((size_t)nn * sizeof(*r->nodes_host));
		r->nodes_host_cap = nn;
		if (!r->nodes_host)
			return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL,
					      "out of memory");
	}
	if (tris && (st = thaw_bvh_build_ref(r->verts_host, tris, grid.bmin, grid.bmax,
					     r->nodes_host, err)))
		return st;
	if (r->water) {
		nsph = thaw_water_spheres(r->water, r->spheres_host, r->water->capacity);
		if (nsph &&
		    (st = thaw_bvh_build_spheres_ref(r->spheres_host, nsph, r->sphere_bmin,
						     r->sphere_bmax, r->sphere_nodes_host, err)))
			return st;
	}
	double t2 = thaw_now_ms();
	frame_counts(fr, tris, nsph);
	if (r->gl) {
		const void *src[BUF_COUNT] = {r->verts_host, r->nodes_host, r->spheres_host,
					      r->sphere_nodes_host};
		for (int i = 0; i < BUF_COUNT; i++)
			if ((st = upload(r->gl, &r->up[i], src[i], frame_bytes(i, tris, nsph),
					 err)))
				return st;
		fr->verts = &r->up[BUF_VERTS];
		fr->nodes = &r->up[BUF_NODES];
		fr->spheres = &r->up[BUF_SPHERES];
		fr->sphere_nodes = &r->up[BUF_SPHERE_NODES];
	}
	frame_finish(r, fr, ms, t0, t1, t2);
	return THAW_OK;
}

/* The backends' operations, each a thin call into its stage. */
static enum thaw_status thermal_cl(struct run *r, const struct thaw_thermal_params *tp,
				   struct thaw_thermal_totals *totals, struct thaw_error *err)
{
	return thaw_thermal_cl_step(r->thermal, tp, 1, totals, err);
}

static enum thaw_status thermal_ref(struct run *r, const struct thaw_thermal_params *tp,
				    struct thaw_thermal_totals *totals, struct thaw_error *err)
{
	return thaw_thermal_step_ref(r->ice, tp, 1, totals, err);
}

static enum thaw_status water_cl(struct run *r, float dt, struct thaw_water_stats *ws,
				 struct thaw_error *err)
{
	return thaw_water_cl_step(r->water_cl, dt, ws, err);
}

static enum thaw_status water_ref(struct run *r, float dt, struct thaw_water_stats *ws,
				  struct thaw_error *err)
{
	return thaw_water_step_ref(r->ice, r->water, dt, ws, err);
}

/* The device's state into the host arrays (the state file reads them). */
static enum thaw_status sync_cl(struct run *r, struct thaw_error *err)
{
	enum thaw_status st = thaw_thermal_cl_read(r->thermal, r->ice, err);
	if (!st && r->water_cl)
		st = thaw_water_cl_read(r->water_cl, r->water, err);
	return st;
}

static enum thaw_status sync_ref(struct run *r, struct thaw_error *err)
{
	(void)r, (void)err; /* the C twins work on the host arrays */
	return THAW_OK;
}

static enum thaw_status render_gl(struct run *r, const struct thaw_trace_frame *fr,
				  struct thaw_error *err)
{
	return thaw_trace_gl_render(r->tracer, fr, r->rgb, err);
}

static enum thaw_status render_ref(struct run *r, const struct thaw_trace_frame *fr,
				   struct thaw_error *err)
{
	return thaw_trace_ref_render(r->scene, fr, r->rgb, err);
}

static enum thaw_status render_cpu(struct run *r, const struct thaw_trace_frame *fr,
				   struct thaw_error *err)
{
	return thaw_trace_cpu_render(r->cpu_tracer, r->scene, fr, r->rgb, err);
}

/* One table per device; a new backend (another GPU API) is one more. */
static const struct run_physics physics_cl = {"OpenCL", thermal_cl, water_cl, frame_geometry_cl,
					      sync_cl};
static const struct run_physics physics_ref = {"C", thermal_ref, water_ref, frame_geometry_ref,
					       sync_ref};
static const struct run_tracer tracer_gl = {"GL", render_gl};
static const struct run_tracer tracer_ref = {"C", render_ref};
static const struct run_tracer tracer_cpu = {"CPU", render_cpu};

enum thaw_status run_open_backends(struct run *r, enum thaw_device device, enum thaw_tracer tracer,
				   struct thaw_run_report *rep, struct thaw_error *err)
{
	enum thaw_status st = open_tracer(r, tracer, err);
	if (st)
		return st;
	r->tracer_ops = r->tracer ? &tracer_gl : r->cpu_tracer ? &tracer_cpu : &tracer_ref;
	if (device != THAW_DEVICE_REF) {
		/* AUTO takes OpenCL where a platform exists and the C twins
		 * otherwise; CL insists.  Any other CL failure is an error. */
		struct thaw_error cl_err = {0};
		st = thaw_cl_create(&(struct thaw_cl_desc){0}, &r->cl, &cl_err);
		if (st == THAW_ERR_NO_DEVICE && device == THAW_DEVICE_AUTO) {
			thaw_log_warn("%s; running the physics on the C twins", cl_err.message);
			st = THAW_OK;
		} else if (st) {
			if (err)
				*err = cl_err;
			return st;
		}
	}
	if (r->cl) {
		r->physics = &physics_cl;
		st = open_cl(r, rep, err);
	} else {
		r->physics = &physics_ref;
		snprintf(rep->share_path, sizeof(rep->share_path), "%s", r->gl ? "upload" : "host");
	}
	snprintf(rep->physics, sizeof(rep->physics), "%s", r->physics->name);
	snprintf(rep->tracer, sizeof(rep->tracer), "%s", r->tracer_ops->name);
	thaw_log_verbose("physics: %s; tracer: %s", r->physics->name, r->tracer_ops->name);
	return st;
}
