/*
 * check.c — everything a run refuses before it writes anything: thaw check
 * (thaw_run_check) and thaw_run (run_prepare) come through the same
 * functions: every model imported, each body's lattice, the memory a run
 * would hold against the memory available, the thermal plan, the water
 * settings, the tracer's checks and the output folder.
 */
#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "run_priv.h"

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
 * THAW_MEMORY_AVAILABLE (bytes) overrides both, for tests.  from says
 * which it was. */
static uint64_t available_memory(char *from, size_t size)
{
	const char *env = getenv("THAW_MEMORY_AVAILABLE");
	if (env && *env) {
		snprintf(from, size, "THAW_MEMORY_AVAILABLE");
		return strtoull(env, NULL, 10);
	}
	FILE *f = fopen("/proc/meminfo", "r");
	char line[256];
	unsigned long long kb = 0;
	while (f && fgets(line, sizeof(line), f))
		if (sscanf(line, "MemAvailable: %llu kB", &kb) == 1)
			break;
	if (f)
		fclose(f);
	if (kb) {
		snprintf(from, size, "MemAvailable");
		return (uint64_t)kb * 1024;
	}
#ifdef _SC_AVPHYS_PAGES
	long pages = sysconf(_SC_AVPHYS_PAGES), psize = sysconf(_SC_PAGESIZE);
	if (pages > 0 && psize > 0) {
		snprintf(from, size, "sysconf(_SC_AVPHYS_PAGES)");
		return (uint64_t)pages * (uint64_t)psize;
	}
#endif
	snprintf(from, size, "unknown");
	return 0;
}

static double mib(uint64_t bytes)
{
	return (double)bytes / (1024.0 * 1024.0);
}

/* Refuse a run whose estimate is above the memory available, naming the
 * key that asks for most of it: the image is render.width x
 * render.height's, everything else grows with the finest body's
 * resolution (the lattice, its particles, the surface and the water
 * slots, 4 per particle). */
static enum thaw_status fits(const struct thaw_scene *s, const struct thaw_run_estimate *e,
			     uint64_t lattice, uint64_t rest, int fine, struct thaw_error *err)
{
	uint64_t image = image_bytes(s), total = lattice + image + rest;
	if (!e->available_bytes || total <= e->available_bytes)
		return THAW_OK;
	char key[64] = "render.width";
	if (image < lattice + rest)
		snprintf(key, sizeof(key), "ice[%d].resolution", fine);
	return thaw_error_set(err, THAW_ERR_RANGE, s->path, 0, 0, key,
			      "the run needs about %.0f MiB: %.0f for ice[%d].resolution's lattice "
			      "and the stages it sizes, %.0f for the render.width x render.height "
			      "image; %.0f MiB of memory is available (%s)",
			      mib(total), mib(lattice + rest), fine, mib(image),
			      mib(e->available_bytes), e->available_from);
}

/* What the stages after voxelizing hold, from the lattice that is built:
 * the thermal scratch (thermal_ref.c: q, carry, photon_q, hits, two areas,
 * a dirty flag: 25 bytes a particle), the marching grid at one cell a
 * voxel with THAW_SURFACE_DEFAULT_SUPPORT's margin of 2 (a float a vertex,
 * an offset a cell, a strength a particle), the triangles, 2 a face of ice
 * open to the air (the surface of frame 0: measured within the ratio
 * docs/reliability.md gives), 72 bytes each, and their BVH (its nodes and
 * thaw_bvh_build_ref's scratch, 9 words a triangle). */
static void estimate_stages(const struct thaw_ice *ice, struct thaw_run_estimate *e)
{
	uint64_t exposed = 0, n = ice->count;
	for (uint64_t i = 0; i < n; i++)
		if (ice->alive[i])
			for (int k = 0; k < 6; k++)
				exposed += ice->nbr[6 * i + k] == THAW_NBR_NONE;
	uint64_t tris = 2 * exposed, verts = 1, cells = 1;
	if (tris > UINT32_MAX)
		tris = UINT32_MAX;
	for (int a = 0; a < 3; a++) {
		verts *= (uint64_t)ice->dims[a] + 4;
		cells *= (uint64_t)ice->dims[a] + 3;
	}
	e->triangles = (uint32_t)tris;
	e->thermal_bytes = 25 * n;
	e->surface_bytes = 4 * verts + 4 * cells + 4 * n + tris * THAW_TRACE_FLOATS_PER_TRI * 4;
	e->bvh_bytes =
		(uint64_t)thaw_bvh_node_count((uint32_t)tris) * sizeof(struct thaw_bvh_node) +
		tris * 9 * 4;
}

/* The work: the sources' photons a step, the steps, the rays a frame. */
static void estimate_work(const struct thaw_scene *s, struct thaw_run_estimate *e)
{
	e->photons_per_step = 0;
	for (int i = 0; i < s->source_count; i++)
		e->photons_per_step += (uint64_t)s->sources[i].photons;
	e->steps = (uint64_t)s->simulation.frames > 1
			   ? ((uint64_t)s->simulation.frames - 1) *
				     (uint64_t)s->simulation.steps_per_frame
			   : 0;
	e->rays_per_frame =
		(uint64_t)s->render.width * s->render.height * ((uint64_t)s->render.max_depth + 1);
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
		snprintf(err->message, sizeof(err->message), "'%.300s': %.400s", s->ice[i].model,
			 msg);
		snprintf(key, sizeof(key), "ice[%d].model", i);
	} else {
		snprintf(key, sizeof(key), "ice[%d].shape", i);
	}
	run_blame(err, s, key);
}

/* The lattice the bodies' lattices make merged, as thaw_ice_merge spans
 * it, and its limits, before any is allocated. */
static enum thaw_status span(const struct thaw_scene *s, int32_t (*dims)[3], float (*origin)[3],
			     float h, int fine, struct thaw_run_estimate *e, struct thaw_error *err)
{
	int64_t lo[3] = {INT64_MAX, INT64_MAX, INT64_MAX},
		hi[3] = {INT64_MIN, INT64_MIN, INT64_MIN};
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
			return thaw_error_set(
				err, THAW_ERR_RANGE, s->path, 0, 0, key,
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

int run_frame_file(const char *name, const char *prefix, uint32_t *frame, int *tmp)
{
	static const char *const kinds[][2] = {
		{NULL, ".png"},	  {"ice_", ".ply"},   {"ice_", ".obj"},
		{"ice_", ".glb"}, {"water_", ".ply"},
	};
	size_t n = strlen(name);
	*tmp = n > 4 && !strcmp(name + n - 4, ".tmp");
	if (*tmp)
		n -= 4;
	for (size_t k = 0; k < sizeof(kinds) / sizeof(kinds[0]); k++) {
		const char *stem = kinds[k][0] ? kinds[k][0] : prefix;
		size_t ns = strlen(stem), digits = strspn(name + ns, "0123456789");
		if (n == ns + 8 && !strncmp(name, stem, ns) && digits == 4 &&
		    !strncmp(name + ns + 4, kinds[k][1], 4)) {
			*frame = (uint32_t)atoi(name + ns);
			return 1;
		}
	}
	return 0;
}

/* Whether folder dir holds a run's output: stats.jsonl, state.thaw or a
 * frame's file (run_frame_file); the first found is named in found. */
static int holds_output(const char *dir, const char *prefix, char found[300])
{
	DIR *d = opendir(dir);
	if (!d)
		return 0;
	int hit = 0;
	for (struct dirent *e; !hit && (e = readdir(d));) {
		uint32_t frame;
		int tmp;
		hit = !strcmp(e->d_name, "stats.jsonl") || !strcmp(e->d_name, THAW_STATE_FILE) ||
		      (run_frame_file(e->d_name, prefix, &frame, &tmp) && !tmp);
		if (hit)
			snprintf(found, 300, "%.299s", e->d_name);
	}
	closedir(d);
	return hit;
}

/* Whether make_dir could make the output folder, without making it: the
 * folder is one, or the nearest part of its path that exists is a folder
 * this process may write into.  One that holds another run's output only
 * with --force, or with --resume when it holds the state of this scene's
 * run (resuming: run_state_load has read and checked it). */
static enum thaw_status dir_check(const struct thaw_scene *s, int resuming, struct thaw_error *err)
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
		char found[300];
		if (!s->output.overwrite && !resuming &&
		    holds_output(path, s->output.prefix, found))
			return thaw_error_set(err, THAW_ERR_IO, s->path, 0, 0, "output.dir",
					      "'%.400s' holds another run's output (%s)%s; --force "
					      "(output.overwrite) replaces it",
					      s->output.dir, found,
					      s->output.resume ? " and no state to resume from"
							       : "");
		return THAW_OK;
	}
	int e = errno;
	while (e == ENOENT) {
		char *slash = strrchr(path, '/');
		while (slash && slash > path && slash[-1] == '/')
			slash--;
		if (!slash && !strcmp(path, "."))
			break; /* the working folder itself is gone: e stays ENOENT */
		if (!slash)
			snprintf(path, sizeof(path), ".");
		else if (slash == path && path[1] == '\0')
			break; /* "/" does not exist: e stays ENOENT */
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
				      "cannot create folder '%.400s': %s", s->output.dir,
				      strerror(e));
	return THAW_OK;
}

/* Everything a run refuses before it writes: thaw check and thaw_run both
 * come through here.  r->ice is built; the water stage is not. */
enum thaw_status run_prepare(struct run *r, struct thaw_run_estimate *e, struct thaw_error *err)
{
	const struct thaw_scene *s = r->scene;
	enum thaw_status st;
	int fine = 0;

	memset(e, 0, sizeof(*e));
	e->available_bytes = available_memory(e->available_from, sizeof(e->available_from));
	e->image_bytes = image_bytes(s);
	estimate_work(s, e);
	if ((st = build_ice(r, e, &fine, err)))
		return st;
	estimate_stages(r->ice, e);
	struct thaw_thermal_params tp = thaw_scene_thermal_params(s);
	if ((st = thaw_thermal_params_check(r->ice, &tp, err))) {
		/* The scene's table keeps every param in range: what is left is
		 * the time step against this lattice's stability limit. */
		run_blame(err, s, err && err->key[0] ? err->key : "simulation.dt");
		return st;
	}
	if (s->water.enabled) {
		struct thaw_water_params wp = run_water_params(s, r->ice), got;
		uint64_t bytes = 0;
		if ((st = thaw_water_params_check(r->ice, &wp, &got, &bytes, err))) {
			run_water_blame(err, s);
			return st;
		}
		e->water_capacity = got.capacity;
		e->water_bytes =
			bytes + (uint64_t)got.capacity * 4 * sizeof(float) +
			(uint64_t)thaw_bvh_node_count(got.capacity) * sizeof(struct thaw_bvh_node);
	}
	if (s->output.particles && !s->water.enabled)
		return thaw_error_set(
			err, THAW_ERR_RANGE, s->path, 0, 0, "output.particles",
			"water.enabled is false: there are no water particles to write");
	if ((st = thaw_trace_scene_check(s, err)) || (st = run_state_load(r, err)) ||
	    (st = dir_check(s, r->state != NULL, err)))
		return st;
	uint64_t rest = e->thermal_bytes + e->surface_bytes + e->bvh_bytes + e->water_bytes;
	e->total_bytes = e->lattice_bytes + e->image_bytes + rest;
	return fits(s, e, e->lattice_bytes, rest, fine, err);
}

enum thaw_status thaw_run_check(const struct thaw_scene *scene, struct thaw_run_estimate *est,
				struct thaw_error *err)
{
	struct thaw_run_estimate local;
	struct run r = {.scene = scene};
	enum thaw_status st = run_prepare(&r, est ? est : &local, err);
	run_release(&r);
	return st;
}

void thaw_run_estimate_print(const struct thaw_run_estimate *e, FILE *f)
{
	for (int i = 0; i < e->ice_count; i++) {
		const struct thaw_mesh_report *m = &e->meshes[i];
		fprintf(f,
			"# ice[%d]: %u triangles, %u vertices, %u open edges (%u holes), "
			"%u non-manifold edges, %s\n",
			i, m->triangles, m->vertices, m->boundary_edges, m->holes,
			m->nonmanifold_edges, m->closed ? "closed" : "open");
	}
	fprintf(f, "# lattice: %d x %d x %d cells, h = %.4g m, %u ice particles (%s)\n", e->dims[0],
		e->dims[1], e->dims[2], e->h, e->particles, e->voxel_method);
	fprintf(f,
		"# memory: about %.1f MiB: lattice %.1f, thermal %.1f, water %.1f (%u slots), "
		"surface %.1f (about %u triangles), BVH %.1f, image %.1f",
		mib(e->total_bytes), mib(e->lattice_bytes), mib(e->thermal_bytes),
		mib(e->water_bytes), e->water_capacity, mib(e->surface_bytes), e->triangles,
		mib(e->bvh_bytes), mib(e->image_bytes));
	if (e->available_bytes)
		fprintf(f, "; %.0f MiB available (%s)\n", mib(e->available_bytes),
			e->available_from);
	else
		fprintf(f, "; available memory unknown\n");
	fprintf(f,
		"# work: %llu time steps, %llu photons a step (%.3g in all), up to %llu rays a "
		"frame\n",
		(unsigned long long)e->steps, (unsigned long long)e->photons_per_step,
		(double)e->photons_per_step * (double)e->steps,
		(unsigned long long)e->rays_per_frame);
}
