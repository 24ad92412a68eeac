/*
 * run.c — the frame loop: every stage in data-flow order, on OpenCL or on
 * the C twins, with the frames' buffers handed to the GL tracer.
 */
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "share.h"
#include "stats.h"
#include "thaw/bvh.h"
#include "thaw/gl.h"
#include "thaw/image.h"
#include "thaw/import.h"
#include "thaw/pipeline.h"
#include "thaw/surface.h"
#include "thaw/thermal.h"
#include "thaw/trace.h"
#include "thaw/voxel.h"
#include "thaw/water.h"

/* The stages hand each other raw buffers: their layouts must agree. */
_Static_assert(THAW_BVH_VERTEX_FLOATS == THAW_VERTEX_FLOATS, "bvh and surface vertex layouts differ");
_Static_assert(THAW_BVH_SPHERE_FLOATS == 4 && THAW_TRACE_FLOATS_PER_SPHERE == 4,
               "water spheres are 4 floats: centre, radius");
_Static_assert(sizeof(struct thaw_bvh_node) == sizeof(struct thaw_trace_node) &&
                       sizeof(struct thaw_bvh_node) == 32,
               "bvh and trace node layouts differ");

const char *thaw_stage_name(enum thaw_stage s)
{
	static const char *names[] = {
#define THAW_X_NAME(name, text) text,
		THAW_STAGE_LIST(THAW_X_NAME)
#undef THAW_X_NAME
	};
	return (unsigned)s < THAW_STAGE_COUNT ? names[s] : "?";
}

/* Everything a run holds; released by run_release in reverse order. */
struct run {
	const struct thaw_scene *scene;
	enum thaw_device device;
	struct thaw_ice *ice;
	struct thaw_gl *gl;
	struct thaw_trace_gl *tracer;
	struct thaw_cl *cl;
	struct thaw_share *share;
	struct thaw_thermal_cl *thermal;
	struct thaw_water *water;      /* NULL when the scene turns water off */
	struct thaw_water_cl *water_cl;
	float sphere_bmin[3], sphere_bmax[3];
	struct thaw_surface_cl *surface;
	struct thaw_bvh_cl *bvh;
	/* CL + GL: the shared soup and nodes.  CL without GL: plain buffers. */
	struct thaw_shared_buffer verts, nodes, spheres, sphere_nodes;
	cl_mem plain[4];               /* same four, when there is no GL */
	size_t plain_cap[4];
	/* Host copies (C path, or CL without GL). */
	float *verts_host;
	struct thaw_bvh_node *nodes_host;
	size_t nodes_host_cap;
	float *spheres_host;           /* 4 floats per water particle slot */
	struct thaw_bvh_node *sphere_nodes_host;
	/* C path + GL tracer: uploaded each frame. */
	struct thaw_gl_buffer up[4];
	uint8_t *rgb;
};

static void run_release(struct run *r)
{
	/* Nothing in flight may still write into buffers about to go. */
	if (r->cl)
		clFinish(thaw_cl_queue(r->cl));
	free(r->rgb);
	for (int i = 0; i < 4; i++) {
		thaw_gl_buffer_destroy(&r->up[i]);
		if (r->plain[i])
			clReleaseMemObject(r->plain[i]);
	}
	free(r->nodes_host);
	free(r->verts_host);
	free(r->spheres_host);
	free(r->sphere_nodes_host);
	thaw_shared_buffer_release(&r->verts);
	thaw_shared_buffer_release(&r->nodes);
	thaw_shared_buffer_release(&r->spheres);
	thaw_shared_buffer_release(&r->sphere_nodes);
	thaw_bvh_cl_destroy(r->bvh);
	thaw_surface_cl_destroy(r->surface);
	thaw_water_cl_destroy(r->water_cl);
	thaw_thermal_cl_destroy(r->thermal);
	thaw_share_destroy(r->share);
	thaw_cl_destroy(r->cl);
	thaw_trace_gl_destroy(r->tracer);
	thaw_gl_destroy(r->gl);
	thaw_water_free(r->water);
	thaw_ice_free(r->ice);
}

/* Name the scene file and a key path in an error a stage raised (the
 * stages know neither). */
static void blame(struct thaw_error *err, const struct thaw_scene *s, const char *key)
{
	if (!err)
		return;
	snprintf(err->file, sizeof(err->file), "%.*s", (int)sizeof(err->file) - 1, s->path);
	snprintf(err->key, sizeof(err->key), "%s", key);
	err->line = err->column = 0;
}

static struct thaw_thermal_params thermal_params_of(const struct thaw_scene *s)
{
	return (struct thaw_thermal_params){
		.dt = s->simulation.dt,
		.air_temperature = s->air.temperature,
		.air_h = s->air.h,
		.conduction = (enum thaw_conduction)s->thermal.conduction,
		.ice_conductivity = s->thermal.ice_conductivity,
		.water_conductivity = s->thermal.water_conductivity,
		.water_heat_capacity = s->thermal.water_heat_capacity,
		.substep = (enum thaw_substep)s->thermal.substep,
		.stability_fraction = s->thermal.stability_fraction,
		.sources = s->sources,
		.source_count = s->source_count,
		.seed = s->simulation.seed,
	};
}

/* The water stage's settings.  Its walls: the floor (or the lattice's
 * bottom) below, three times the ice's x/z extent around it, twice its
 * height above. */
static struct thaw_water_params water_params_of(const struct thaw_scene *s,
                                                const struct thaw_ice *ice)
{
	struct thaw_water_params wp = {
		.flow_speed = s->water.flow_speed,
		.launch_speed = s->water.launch_speed,
		/* zero is "none" in the scene; in the params, the flag says so */
		.viscosity = s->water.viscosity,
		/* the scene's budget is per frame; the stage runs once a step */
		.max_substeps = thaw_water_substeps_per_call(s->water.max_substeps,
		                                             s->simulation.steps_per_frame),
		.flags = (s->water.tension ? 0 : THAW_WATER_NO_TENSION) |
		         (s->water.viscosity > 0 ? 0 : THAW_WATER_NO_VISCOSITY),
	};
	float lo[3], hi[3];
	for (int a = 0; a < 3; a++) {
		lo[a] = ice->origin[a];
		hi[a] = ice->origin[a] + ice->h * (float)ice->dims[a];
	}
	for (int a = 0; a < 3; a += 2) {
		float c = 0.5f * (lo[a] + hi[a]), e = 1.5f * (hi[a] - lo[a]);
		wp.bounds_min[a] = c - e;
		wp.bounds_max[a] = c + e;
	}
	/* The lattice's margin reaches below the ice: the floor is the wall. */
	wp.bounds_min[1] = s->floor.enabled ? s->floor.height : lo[1];
	wp.bounds_max[1] = hi[1] + 2.0f * (hi[1] - lo[1]);
	return wp;
}

/* A water stage refusal: its own knobs are scene keys under water.; the
 * rest (particle volume, bounds, capacity) follow from the ice. */
static void water_blame(struct thaw_error *err, const struct thaw_scene *s)
{
	static const char *const keys[] = {"flow_speed", "launch_speed", "viscosity", "max_substeps"};
	char key[64] = "water";
	if (!err)
		return;
	for (size_t i = 0; i < sizeof(keys) / sizeof(keys[0]); i++)
		if (!strcmp(err->key, keys[i]))
			snprintf(key, sizeof(key), "water.%s", keys[i]);
	/* The key says "water" now; the message need not. */
	if (!strncmp(err->message, "water: ", 7))
		memmove(err->message, err->message + 7, strlen(err->message + 7) + 1);
	blame(err, s, key);
}

static enum thaw_status open_water(struct run *r, struct thaw_error *err)
{
	struct thaw_water_params wp = water_params_of(r->scene, r->ice);
	enum thaw_status st = thaw_water_create(r->ice, &wp, &r->water, err);
	if (st) {
		water_blame(err, r->scene);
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

static float longest_side(const struct thaw_mesh_report *rep)
{
	float l = 0;
	for (int k = 0; k < 3; k++)
		l = fmaxf(l, rep->bmax[k] - rep->bmin[k]);
	return l;
}

/* Host bytes of a struct thaw_ice on a lattice of `cells` with
 * `particles`, as thaw_ice_from_cells allocates it. */
static uint64_t ice_bytes(uint64_t cells, uint64_t particles)
{
	const struct thaw_ice *z = NULL;
	uint64_t per = 3 * sizeof(*z->ijk) + 6 * sizeof(*z->nbr) + sizeof(*z->temperature) +
	               sizeof(*z->latent) + sizeof(*z->water) + sizeof(*z->alive);
	return sizeof(*z) + cells * sizeof(*z->cell) + particles * per;
}

/* The frame's RGB and the tracer's staging copy. */
static uint64_t image_bytes(const struct thaw_scene *s)
{
	return (uint64_t)s->render.width * (uint64_t)s->render.height * (3 + 4);
}

/* MemAvailable of /proc/meminfo, else the free pages; 0 when unknown.
 * THAW_MEMORY_AVAILABLE (bytes) overrides both, for tests. */
static uint64_t available_memory(void)
{
	const char *env = getenv("THAW_MEMORY_AVAILABLE");
	if (env && *env)
		return strtoull(env, NULL, 10);
	FILE *f = fopen("/proc/meminfo", "r");
	char line[256];
	unsigned long long kb = 0;
	while (f && fgets(line, sizeof(line), f))
		if (sscanf(line, "MemAvailable: %llu kB", &kb) == 1)
			break;
	if (f)
		fclose(f);
	if (kb)
		return (uint64_t)kb * 1024;
#ifdef _SC_AVPHYS_PAGES
	long pages = sysconf(_SC_AVPHYS_PAGES), size = sysconf(_SC_PAGESIZE);
	if (pages > 0 && size > 0)
		return (uint64_t)pages * (uint64_t)size;
#endif
	return 0;
}

static double mib(uint64_t bytes)
{
	return (double)bytes / (1024.0 * 1024.0);
}

/* Refuse a run whose estimate is above the memory available, naming the key
 * that asks for most of it. */
static enum thaw_status fits(const struct thaw_scene *s, const struct thaw_run_estimate *e,
                             uint64_t lattice, uint64_t water, int fine, struct thaw_error *err)
{
	uint64_t image = image_bytes(s), total = lattice + image + water;
	if (!e->available_bytes || total <= e->available_bytes)
		return THAW_OK;
	char key[64] = "render.width";
	if (image < lattice + water)
		snprintf(key, sizeof(key), "ice[%d].resolution", fine);
	return thaw_error_set(err, THAW_ERR_RANGE, s->path, 0, 0, key,
	                      "the run needs about %.0f MiB (lattice %.0f, image %.0f, water %.0f), "
	                      "above the %.0f MiB of memory available",
	                      mib(total), mib(lattice), mib(image), mib(water),
	                      mib(e->available_bytes));
}

/* An import, lattice or voxelization refusal of body i: the lattice's
 * limits are the resolution's (body `fine` sets the voxel size), an empty
 * voxelization is the model's. */
static void body_blame(struct thaw_error *err, const struct thaw_scene *s, int i, int fine)
{
	char key[64];
	if (!err)
		return;
	if (err->code == THAW_ERR_RANGE) {
		snprintf(key, sizeof(key), "ice[%d].resolution", fine);
	} else if (s->ice[i].shape == THAW_SHAPE_MODEL) {
		char msg[sizeof(err->message)];
		snprintf(msg, sizeof(msg), "%s", err->message);
		snprintf(err->message, sizeof(err->message), "'%.300s': %.400s", s->ice[i].model, msg);
		snprintf(key, sizeof(key), "ice[%d].model", i);
	} else {
		snprintf(key, sizeof(key), "ice[%d].shape", i);
	}
	blame(err, s, key);
}

/* The lattice the bodies' lattices make merged, as thaw_ice_merge spans
 * it, and its limits, before any is allocated. */
static enum thaw_status span(const struct thaw_scene *s, int32_t (*dims)[3], float (*origin)[3],
                             float h, int fine, struct thaw_run_estimate *e, struct thaw_error *err)
{
	int64_t lo[3] = {INT64_MAX, INT64_MAX, INT64_MAX}, hi[3] = {INT64_MIN, INT64_MIN, INT64_MIN};
	for (int i = 0; i < s->ice_count; i++)
		for (int a = 0; a < 3; a++) {
			int64_t k = (int64_t)nearbyint(origin[i][a] / (double)h);
			lo[a] = k < lo[a] ? k : lo[a];
			hi[a] = k + dims[i][a] > hi[a] ? k + dims[i][a] : hi[a];
		}
	double cells = 1.0;
	for (int a = 0; a < 3; a++)
		cells *= (double)(hi[a] - lo[a]);
	for (int a = 0; a < 3; a++)
		if (hi[a] - lo[a] > THAW_VOXEL_MAX_DIM || cells > THAW_VOXEL_MAX_CELLS) {
			char key[64];
			snprintf(key, sizeof(key), "ice[%d].resolution", fine);
			return thaw_error_set(err, THAW_ERR_RANGE, s->path, 0, 0, key,
			                      "the bodies span a lattice of %lld x %lld x %lld cells at "
			                      "h = %g m, above %d a side or %u in all",
			                      (long long)(hi[0] - lo[0]), (long long)(hi[1] - lo[1]),
			                      (long long)(hi[2] - lo[2]), h, THAW_VOXEL_MAX_DIM,
			                      THAW_VOXEL_MAX_CELLS);
		}
	for (int a = 0; a < 3; a++)
		e->dims[a] = (int32_t)(hi[a] - lo[a]);
	return THAW_OK;
}

static struct thaw_voxel_desc body_desc(const struct thaw_scene *s, int i, float h)
{
	return (struct thaw_voxel_desc){
		.resolution = s->ice[i].resolution,
		.temperature = s->ice[i].temperature,
		.h = h,
		.snap = 1,
	};
}

/* Import every ice body, work out each one's lattice on one snapped grid
 * and the memory it takes, then voxelize each and merge. */
static enum thaw_status build_ice(struct run *r, struct thaw_run_estimate *e, int *fine_out,
                                  struct thaw_error *err)
{
	const struct thaw_scene *s = r->scene;
	struct thaw_mesh *meshes[THAW_SCENE_MAX_ICE] = {0};
	struct thaw_ice *parts[THAW_SCENE_MAX_ICE] = {0};
	int32_t dims[THAW_SCENE_MAX_ICE][3];
	float origin[THAW_SCENE_MAX_ICE][3];
	enum thaw_status st = THAW_OK;
	float h = 0;
	int fine = 0; /* the body whose resolution sets h */

	e->ice_count = s->ice_count;
	for (int i = 0; i < s->ice_count && !st; i++) {
		st = thaw_import_scene_ice(&s->ice[i], s->path, &meshes[i], &e->meshes[i], err);
		if (st) {
			/* The import names the body's key ("model", "size"): give
			 * it its full path in the scene. */
			if (err && err->key[0] && strncmp(err->key, "ice[", 4)) {
				char key[sizeof(err->key)];
				snprintf(key, sizeof(key), "ice[%d].%.200s", i, err->key);
				memcpy(err->key, key, sizeof(key));
			}
			break;
		}
		float hi = longest_side(&e->meshes[i]) / (float)s->ice[i].resolution;
		if (i == 0 || hi < h)
			fine = i;
		h = i == 0 ? hi : fminf(h, hi);
	}
	*fine_out = fine;
	/* The lattices first, with the function thaw_voxelize runs, so that
	 * their limits and their memory are known before any is allocated:
	 * an upper bound of every cell a particle. */
	uint64_t bound = 0;
	for (int i = 0; i < s->ice_count && !st; i++) {
		struct thaw_voxel_desc vd = body_desc(s, i, h);
		st = thaw_voxel_lattice(&e->meshes[i], &vd, dims[i], origin[i], NULL, err);
		if (st) {
			body_blame(err, s, i, fine);
			break;
		}
		uint64_t cells = (uint64_t)dims[i][0] * dims[i][1] * dims[i][2];
		bound += cells + ice_bytes(cells, cells);
	}
	if (!st)
		st = span(s, dims, origin, h, fine, e, err);
	if (!st && s->ice_count > 1) {
		uint64_t cells = (uint64_t)e->dims[0] * e->dims[1] * e->dims[2];
		bound += ice_bytes(cells, cells);
	}
	if (!st)
		st = fits(s, e, bound, 0, fine, err);

	uint64_t lattice = 0;
	for (int i = 0; i < s->ice_count && !st; i++) {
		struct thaw_voxel_desc vd = body_desc(s, i, h);
		st = thaw_voxelize(meshes[i], &vd, &parts[i], err);
		if (st) {
			body_blame(err, s, i, fine);
			break;
		}
		uint64_t cells = (uint64_t)dims[i][0] * dims[i][1] * dims[i][2];
		lattice += cells + ice_bytes(cells, parts[i]->count);
	}
	if (!st && s->ice_count == 1) {
		r->ice = parts[0];
		parts[0] = NULL;
	} else if (!st) {
		st = thaw_ice_merge(parts, s->ice_count, &r->ice, err);
		if (st)
			body_blame(err, s, 0, fine);
	}
	for (int i = 0; i < s->ice_count; i++) {
		thaw_mesh_free(meshes[i]);
		thaw_ice_free(parts[i]);
	}
	if (st)
		return st;
	if (s->ice_count > 1)
		lattice += ice_bytes((uint64_t)r->ice->dims[0] * r->ice->dims[1] * r->ice->dims[2],
		                     r->ice->count);
	e->lattice_bytes = lattice;
	memcpy(e->dims, r->ice->dims, sizeof(e->dims));
	e->h = r->ice->h;
	e->particles = r->ice->count;
	snprintf(e->voxel_method, sizeof(e->voxel_method), "%s",
	         thaw_voxel_method_name(r->ice->method));
	return THAW_OK;
}

/* Whether make_dir could make the output folder, without making it: the
 * folder is one, or the nearest part of its path that exists is a folder
 * this process may write into. */
static enum thaw_status dir_check(const struct thaw_scene *s, struct thaw_error *err)
{
	char path[sizeof(s->output.dir)];
	struct stat sb;
	snprintf(path, sizeof(path), "%s", s->output.dir);
	if (stat(path, &sb) == 0) {
		if (!S_ISDIR(sb.st_mode))
			return thaw_error_set(err, THAW_ERR_IO, s->path, 0, 0, "output.dir",
			                      "'%.400s' is not a folder", s->output.dir);
		if (access(path, W_OK | X_OK) != 0)
			return thaw_error_set(err, THAW_ERR_IO, s->path, 0, 0, "output.dir",
			                      "cannot write into '%.400s': %s", s->output.dir,
			                      strerror(errno));
		return THAW_OK;
	}
	int e = errno;
	while (e == ENOENT) {
		char *slash = strrchr(path, '/');
		while (slash && slash > path && slash[-1] == '/')
			slash--;
		if (!slash)
			snprintf(path, sizeof(path), ".");
		else if (slash == path)
			path[1] = '\0';
		else
			*slash = '\0';
		if (stat(path, &sb) == 0) {
			e = !S_ISDIR(sb.st_mode) ? ENOTDIR : access(path, W_OK | X_OK) ? errno : 0;
			break;
		}
		e = errno;
	}
	if (e)
		return thaw_error_set(err, THAW_ERR_IO, s->path, 0, 0, "output.dir",
		                      "cannot create folder '%.400s': %s", s->output.dir, strerror(e));
	return THAW_OK;
}

/* Everything a run refuses before it writes: thaw check and thaw_run both
 * come through here.  r->ice is built; the water stage is not. */
static enum thaw_status prepare(struct run *r, struct thaw_run_estimate *e, struct thaw_error *err)
{
	const struct thaw_scene *s = r->scene;
	enum thaw_status st;
	int fine = 0;

	memset(e, 0, sizeof(*e));
	e->available_bytes = available_memory();
	e->image_bytes = image_bytes(s);
	if ((st = build_ice(r, e, &fine, err)))
		return st;
	struct thaw_thermal_params tp = thermal_params_of(s);
	if ((st = thaw_thermal_params_check(r->ice, &tp, err))) {
		/* The scene's table keeps every param in range: what is left is
		 * the time step against this lattice's stability limit. */
		blame(err, s, err && err->key[0] ? err->key : "simulation.dt");
		return st;
	}
	if (s->water.enabled) {
		struct thaw_water_params wp = water_params_of(s, r->ice), got;
		uint64_t bytes = 0;
		if ((st = thaw_water_params_check(r->ice, &wp, &got, &bytes, err))) {
			water_blame(err, s);
			return st;
		}
		e->water_capacity = got.capacity;
		e->water_bytes = bytes + (uint64_t)got.capacity * 4 * sizeof(float) +
		                 (uint64_t)thaw_bvh_node_count(got.capacity) * sizeof(struct thaw_bvh_node);
	}
	if ((st = thaw_trace_scene_check(s, err)) || (st = dir_check(s, err)))
		return st;
	e->total_bytes = e->lattice_bytes + e->image_bytes + e->water_bytes;
	return fits(s, e, e->lattice_bytes, e->water_bytes, fine, err);
}

enum thaw_status thaw_run_check(const struct thaw_scene *scene, struct thaw_run_estimate *est,
                                struct thaw_error *err)
{
	struct thaw_run_estimate local;
	struct run r = {.scene = scene, .device = THAW_DEVICE_REF};
	enum thaw_status st = prepare(&r, est ? est : &local, err);
	run_release(&r);
	return st;
}

void thaw_run_estimate_print(const struct thaw_run_estimate *e, FILE *f)
{
	for (int i = 0; i < e->ice_count; i++) {
		const struct thaw_mesh_report *m = &e->meshes[i];
		fprintf(f, "# ice[%d]: %u triangles, %u vertices, %u open edges (%u holes), "
		           "%u non-manifold edges, %s\n",
		        i, m->triangles, m->vertices, m->boundary_edges, m->holes, m->nonmanifold_edges,
		        m->closed ? "closed" : "open");
	}
	fprintf(f, "# lattice: %d x %d x %d cells, h = %.4g m, %u ice particles (%s)\n", e->dims[0],
	        e->dims[1], e->dims[2], e->h, e->particles, e->voxel_method);
	fprintf(f, "# memory: about %.1f MiB: lattice %.1f, image %.1f, water %.1f (%u slots)",
	        mib(e->total_bytes), mib(e->lattice_bytes), mib(e->image_bytes), mib(e->water_bytes),
	        e->water_capacity);
	if (e->available_bytes)
		fprintf(f, "; %.0f MiB available\n", mib(e->available_bytes));
	else
		fprintf(f, "; available memory unknown\n");
}

static enum thaw_status open_devices(struct run *r, enum thaw_tracer tracer,
                                     struct thaw_run_report *rep, struct thaw_error *err)
{
	enum thaw_status st;
	if (tracer != THAW_TRACER_REF) {
		struct thaw_error gl_err = {0};
		st = thaw_gl_create(&r->gl, &gl_err);
		if (st && tracer == THAW_TRACER_GL) {
			*err = gl_err;
			return st;
		}
		if (st)
			thaw_log_warn("%s; tracing with the C twin instead", gl_err.message);
		else
			thaw_log_verbose("GL: %s", thaw_gl_describe(r->gl));
	}
	if (r->gl) {
		struct thaw_error tr_err = {0};
		st = thaw_trace_gl_create(r->gl, r->scene, &r->tracer, &tr_err);
		if (st && tracer == THAW_TRACER_GL) {
			*err = tr_err;
			return st;
		}
		if (st) {
			thaw_log_warn("%s; tracing with the C twin instead", tr_err.message);
			thaw_gl_destroy(r->gl);
			r->gl = NULL;
		}
	}
	if (r->device == THAW_DEVICE_REF) {
		snprintf(rep->share_path, sizeof(rep->share_path), "%s", r->gl ? "upload" : "host");
		return THAW_OK;
	}

	st = thaw_cl_create(&(struct thaw_cl_desc){0}, &r->cl, err);
	if (st)
		return st;
	cl_context_properties props[8];
	const cl_context_properties *p = thaw_share_cl_properties(r->gl, thaw_cl_platform(r->cl), props);
	int khr = 0;
	if (p) {
		/* A GL-sharing context can fail (a CL platform beside another
		 * vendor's EGL): then keep the plain one. */
		struct thaw_cl *shared = NULL;
		struct thaw_error khr_err = {0};
		if (thaw_cl_create(&(struct thaw_cl_desc){.properties = p}, &shared, &khr_err) == THAW_OK) {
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
		st = thaw_water_cl_create(r->cl, r->ice, thaw_thermal_cl_buffers(r->thermal), r->water,
		                          &r->water_cl, err);
	if (!st)
		st = thaw_surface_cl_create(r->cl, r->ice,
		                            &(struct thaw_surface_params){.use_water = r->water != NULL},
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
	enum thaw_status st = thaw_surface_cl_count(r->surface, r->ice, ib->cell, ib->latent, ib->water,
	                                            ib->alive, &tris, err);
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
		cl_int rc = clEnqueueCopyBuffer(q, water_spheres, mem[BUF_SPHERES], 0, 0,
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
			return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
		void *dst[BUF_COUNT] = {r->verts_host, r->nodes_host, r->spheres_host,
		                        r->sphere_nodes_host};
		cl_int rc = CL_SUCCESS;
		for (int i = 0; i < BUF_COUNT && rc == CL_SUCCESS; i++) {
			size_t bytes = frame_bytes(i, tris, nsph);
			if (bytes)
				rc = clEnqueueReadBuffer(q, mem[i], CL_TRUE, 0, bytes, dst[i], 0, NULL, NULL);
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
		r->ice, &(struct thaw_surface_params){.use_water = r->water != NULL}, &r->verts_host,
		&tris, &grid, err);
	if (st)
		return st;
	double t1 = thaw_now_ms();
	uint32_t nn = thaw_bvh_node_count(tris);
	if (nn > r->nodes_host_cap) {
		free(r->nodes_host);
		r->nodes_host = malloc((size_t)nn * sizeof(*r->nodes_host));
		r->nodes_host_cap = nn;
		if (!r->nodes_host)
			return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
	}
	if (tris && (st = thaw_bvh_build_ref(r->verts_host, tris, grid.bmin, grid.bmax, r->nodes_host, err)))
		return st;
	if (r->water) {
		nsph = thaw_water_spheres(r->water, r->spheres_host, r->water->capacity);
		if (nsph && (st = thaw_bvh_build_spheres_ref(r->spheres_host, nsph, r->sphere_bmin,
		                                             r->sphere_bmax, r->sphere_nodes_host, err)))
			return st;
	}
	double t2 = thaw_now_ms();
	frame_counts(fr, tris, nsph);
	if (r->gl) {
		const void *src[BUF_COUNT] = {r->verts_host, r->nodes_host, r->spheres_host,
		                              r->sphere_nodes_host};
		for (int i = 0; i < BUF_COUNT; i++)
			if ((st = upload(r->gl, &r->up[i], src[i], frame_bytes(i, tris, nsph), err)))
				return st;
		fr->verts = &r->up[BUF_VERTS];
		fr->nodes = &r->up[BUF_NODES];
		fr->spheres = &r->up[BUF_SPHERES];
		fr->sphere_nodes = &r->up[BUF_SPHERE_NODES];
	}
	frame_finish(r, fr, ms, t0, t1, t2);
	return THAW_OK;
}

static enum thaw_status make_dir(const struct thaw_scene *s, struct thaw_error *err)
{
	char path[1024];
	snprintf(path, sizeof(path), "%s", s->output.dir);
	for (char *p = path + 1; *p; p++) {
		if (*p != '/')
			continue;
		*p = '\0';
		mkdir(path, 0777);
		*p = '/';
	}
	if (mkdir(path, 0777) != 0 && errno != EEXIST)
		return thaw_error_set(err, THAW_ERR_IO, s->path, 0, 0, "output.dir",
		                      "cannot create folder '%.400s': %s", s->output.dir,
		                      strerror(errno));
	struct stat sb;
	if (stat(path, &sb) != 0 || !S_ISDIR(sb.st_mode))
		return thaw_error_set(err, THAW_ERR_IO, s->path, 0, 0, "output.dir",
		                      "'%.400s' is not a folder", s->output.dir);
	return THAW_OK;
}

static void progress(int frame, int frames, double start_ms)
{
	double el = (thaw_now_ms() - start_ms) / 1000.0;
	double eta = frame > 0 ? el / frame * (frames - frame) : 0.0;
	fprintf(stderr, "\rthaw: frame %d/%d  elapsed %.1f s  ETA %.1f s   ", frame, frames, el, eta);
	if (frame == frames)
		fputc('\n', stderr);
	fflush(stderr);
}

static int cmp_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;
	return (x > y) - (x < y);
}

enum thaw_status thaw_run(const struct thaw_run_desc *desc, struct thaw_run_report *report,
                          struct thaw_error *err)
{
	struct thaw_run_report rep_local;
	struct thaw_run_report *rep = report ? report : &rep_local;
	memset(rep, 0, sizeof(*rep));
	const struct thaw_scene *s = desc->scene;
	struct run r = {.scene = s, .device = desc->device};
	int frames = desc->frames > 0 ? desc->frames : s->simulation.frames;
	double *per_frame = NULL;
	struct thaw_stats *stats = NULL;
	double t_setup = thaw_now_ms();
	enum thaw_status st;

	/* Bad input is found before anything is written, the folder included:
	 * thaw check comes through prepare too. */
	struct thaw_run_estimate est;
	if ((st = prepare(&r, &est, err)))
		goto out;
	for (int i = 0; i < est.ice_count; i++) {
		const struct thaw_mesh_report *m = &est.meshes[i];
		thaw_log_info("ice[%d]: %u triangles, %u vertices, %u open edges (%u holes), "
		              "%u non-manifold edges",
		              i, m->triangles, m->vertices, m->boundary_edges, m->holes,
		              m->nonmanifold_edges);
	}
	snprintf(rep->voxel_method, sizeof(rep->voxel_method), "%s", est.voxel_method);
	thaw_log_info("voxelized: %u ice particles on a %dx%dx%d lattice, h = %.4g m (%s)",
	              r.ice->count, r.ice->dims[0], r.ice->dims[1], r.ice->dims[2], r.ice->h,
	              rep->voxel_method);
	thaw_log_verbose("memory: about %.1f MiB (lattice %.1f, image %.1f, water %.1f)",
	                 mib(est.total_bytes), mib(est.lattice_bytes), mib(est.image_bytes),
	                 mib(est.water_bytes));
	if ((s->water.enabled && (st = open_water(&r, err))) || (st = make_dir(s, err)) ||
	    (st = open_devices(&r, desc->tracer, rep, err)))
		goto out;
	rep->particles_initial = r.ice->count;
	r.rgb = malloc((size_t)s->render.width * s->render.height * 3);
	per_frame = calloc((size_t)frames * THAW_STAGE_COUNT, sizeof(double));
	if (!r.rgb || !per_frame) {
		st = thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
		goto out;
	}
	if (s->output.write_stats && (st = thaw_stats_open(&stats, s->output.dir, err)))
		goto out;
	rep->setup_ms = thaw_now_ms() - t_setup;
	thaw_log_verbose("set-up: %.1f ms", rep->setup_ms);

	struct thaw_thermal_params tp = thermal_params_of(s);
	const int steps = s->simulation.steps_per_frame;
	struct thaw_thermal_totals totals = {0};
	struct thaw_water_stats ws = {0};
	double t_start = thaw_now_ms();
	for (int f = 0; f < frames; f++) {
		double *ms = per_frame + (size_t)f * THAW_STAGE_COUNT;
		struct thaw_trace_frame fr = {0};
		/* Frame 0 shows the initial state; each later frame follows
		 * steps_per_frame thermal steps.  The water stage follows each
		 * one (thesis 3: every time step runs heat, phase change, virtual
		 * water and particle motion), so virtual water runs down the ice
		 * a cell per step and drips as it arrives, not a cell per frame. */
		struct thaw_water_stats frame_ws = {.particles = ws.particles};
		for (int step = 0; f > 0 && step < steps; step++) {
			double t0 = thaw_now_ms();
			st = r.device == THAW_DEVICE_CL
			             ? thaw_thermal_cl_step(r.thermal, &tp, 1, &totals, err)
			             : thaw_thermal_step_ref(r.ice, &tp, 1, &totals, err);
			if (st) {
				/* A refused time step is the scene's fault: name it. */
				if (st == THAW_ERR_RANGE && err && !err->file[0])
					snprintf(err->file, sizeof(err->file), "%.*s", (int)sizeof(err->file) - 1, s->path);
				goto out;
			}
			tp.first_step++;
			double tw = thaw_now_ms();
			ms[THAW_STAGE_THERMAL] += tw - t0;
			if (!r.water)
				continue;
			st = r.device == THAW_DEVICE_CL ? thaw_water_cl_step(r.water_cl, tp.dt, &ws, err)
			                                : thaw_water_step_ref(r.ice, r.water, tp.dt, &ws, err);
			if (st)
				goto out;
			ms[THAW_STAGE_WATER] += thaw_now_ms() - tw;
			frame_ws.particles = ws.particles;
			frame_ws.substeps += ws.substeps;
			frame_ws.sph_time += ws.sph_time;
			frame_ws.coasted += ws.coasted;
			frame_ws.neighbour_ms += ws.neighbour_ms;
			frame_ws.sph_ms += ws.sph_ms + ws.coast_ms;
		}
		st = r.device == THAW_DEVICE_CL ? frame_geometry_cl(&r, &fr, ms, err)
		                                : frame_geometry_ref(&r, &fr, ms, err);
		if (st)
			goto out;
		double t3 = thaw_now_ms();
		st = r.tracer ? thaw_trace_gl_render(r.tracer, &fr, r.rgb, err)
		              : thaw_trace_ref_render(s, &fr, r.rgb, err);
		if (st)
			goto out;
		double t4 = thaw_now_ms();
		ms[THAW_STAGE_TRACE] = t4 - t3;
		if (s->output.write_png) {
			char path[1400];
			snprintf(path, sizeof(path), "%s/%s%04d.png", s->output.dir, s->output.prefix, f);
			if ((st = thaw_image_write_png(path, s->render.width, s->render.height, r.rgb, err)))
				goto out;
		}
		ms[THAW_STAGE_OUTPUT] = thaw_now_ms() - t4;
		uint32_t alive = r.ice->count - totals.removed;
		if (f == 0)
			rep->triangles_first = fr.tri_count;
		rep->triangles_last = fr.tri_count;
		rep->particles_final = alive;
		rep->water_particles_last = ws.particles;
		rep->frames = f + 1;
		if (stats) {
			struct thaw_stats_frame sf = {
				.frame = f,
				.sim_time = (double)f * s->simulation.steps_per_frame * s->simulation.dt,
				.particles = alive,
				.triangles = fr.tri_count,
				.heat_in_air = totals.heat_in_air,
				.heat_in_photons = totals.heat_in_photons,
				.water_particles = ws.particles,
				.sph_substeps = frame_ws.substeps,
				.sph_time = frame_ws.sph_time,
				.coasted = frame_ws.coasted,
				.sph_ms = frame_ws.neighbour_ms + frame_ws.sph_ms,
				.thermal_ran = totals.ran_mask,
				.water_ran = r.water != NULL && f > 0,
				.ms = ms,
			};
			if ((st = thaw_stats_write(stats, &sf, err)))
				goto out;
		}
		if (desc->progress)
			progress(f + 1, frames, t_start);
	}

	double *col = malloc(((size_t)rep->frames + 1) * sizeof(double));
	if (!col) {
		st = thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
		goto out;
	}
	for (int k = 0; k < THAW_STAGE_COUNT; k++) {
		int n = rep->frames;
		for (int f = 0; f < n; f++) {
			col[f] = per_frame[(size_t)f * THAW_STAGE_COUNT + k];
			rep->stage_ms[k] += col[f];
		}
		qsort(col, (size_t)n, sizeof(double), cmp_double);
		rep->stage_median_ms[k] = n ? (n % 2 ? col[n / 2] : 0.5 * (col[n / 2 - 1] + col[n / 2])) : 0;
	}
	free(col);
	st = stats ? thaw_stats_close(stats, err) : THAW_OK;
	stats = NULL;
out:
	thaw_stats_abort(stats);
	free(per_frame);
	run_release(&r);
	return st;
}

void thaw_run_report_print(const struct thaw_run_report *r, FILE *f)
{
	fprintf(f, "thaw: %d frames, %u -> %u ice particles, %u water particles, %u -> %u triangles, "
	           "voxelization %s, sharing %s\n",
	        r->frames, r->particles_initial, r->particles_final, r->water_particles_last,
	        r->triangles_first, r->triangles_last, r->voxel_method, r->share_path);
	fprintf(f, "  %-8s %12s %12s %12s\n", "stage", "total ms", "ms/frame", "median ms");
	double total = 0;
	for (int k = 0; k < THAW_STAGE_COUNT; k++) {
		fprintf(f, "  %-8s %12.1f %12.2f %12.2f\n", thaw_stage_name(k), r->stage_ms[k],
		        r->frames ? r->stage_ms[k] / r->frames : 0.0, r->stage_median_ms[k]);
		total += r->stage_ms[k];
	}
	fprintf(f, "  %-8s %12.1f %12.2f\n", "all", total, r->frames ? total / r->frames : 0.0);
	fprintf(f, "  %-8s %12.1f\n", "set-up", r->setup_ms);
}
