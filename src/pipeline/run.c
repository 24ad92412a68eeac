/*
 * run.c — the frame loop: every stage in data-flow order, one path for
 * every device.  What runs where is the backends' (backend.c), chosen once
 * before the first frame; what is refused before anything is written is
 * check.c's; how the scene's values become stage settings, settings.c's.
 */
#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "run_priv.h"
#include "stats.h"
#include "thaw/export.h"
#include "thaw/image.h"

/* The stages hand each other raw buffers: their layouts must agree. */
_Static_assert(THAW_BVH_VERTEX_FLOATS == THAW_VERTEX_FLOATS,
	       "bvh and surface vertex layouts differ");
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

#define MIB(bytes) ((double)(bytes) / (1024.0 * 1024.0))

void run_release(struct run *r)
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
	thaw_trace_cpu_destroy(r->cpu_tracer);
	thaw_gl_destroy(r->gl);
	thaw_water_free(r->water);
	thaw_ice_free(r->ice);
	thaw_state_free(r->state);
	free(r->state_out.data);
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

static void progress(int frame, int first, int frames, double start_ms)
{
	double el = (thaw_now_ms() - start_ms) / 1000.0;
	double eta = frame > first ? el / (frame - first) * (frames - frame) : 0.0;
	fprintf(stderr, "\rthaw: frame %d/%d  elapsed %.1f s  ETA %.1f s   ", frame, frames, el,
		eta);
	if (frame == frames)
		fputc('\n', stderr);
	fflush(stderr);
}

static int cmp_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;
	return (x > y) - (x < y);
}

/* Everything before the first frame: the checks (thaw check's too), the
 * water stage, the output folder, the backends and the frame buffer. */
static enum thaw_status open_run(struct run *r, const struct thaw_run_desc *desc,
				 struct thaw_run_report *rep, struct thaw_error *err)
{
	const struct thaw_scene *s = r->scene;
	struct thaw_run_estimate est;
	enum thaw_status st;
	/* Bad input is found before anything is written, the folder included. */
	if ((st = run_prepare(r, &est, err)))
		return st;
	for (int i = 0; i < est.ice_count; i++) {
		const struct thaw_mesh_report *m = &est.meshes[i];
		thaw_log_info("ice[%d]: %u triangles, %u vertices, %u open edges (%u holes), "
			      "%u non-manifold edges",
			      i, m->triangles, m->vertices, m->boundary_edges, m->holes,
			      m->nonmanifold_edges);
	}
	snprintf(rep->voxel_method, sizeof(rep->voxel_method), "%s", est.voxel_method);
	thaw_log_info("voxelized: %u ice particles on a %dx%dx%d lattice, h = %.4g m (%s)",
		      r->ice->count, r->ice->dims[0], r->ice->dims[1], r->ice->dims[2], r->ice->h,
		      rep->voxel_method);
	thaw_log_verbose("memory: about %.1f MiB (lattice %.1f, thermal %.1f, water %.1f, surface "
			 "%.1f for about %u triangles, BVH %.1f, image %.1f); %.0f MiB available "
			 "(%s)",
			 MIB(est.total_bytes), MIB(est.lattice_bytes), MIB(est.thermal_bytes),
			 MIB(est.water_bytes), MIB(est.surface_bytes), est.triangles,
			 MIB(est.bvh_bytes), MIB(est.image_bytes), MIB(est.available_bytes),
			 est.available_from);
	thaw_log_verbose("work: %llu time steps, %llu photons a step, up to %llu rays a frame",
			 (unsigned long long)est.steps, (unsigned long long)est.photons_per_step,
			 (unsigned long long)est.rays_per_frame);
	/* A resumed state goes into the host arrays before the backends
	 * upload them; the water stage is made from the scene's ice first. */
	if ((s->water.enabled && (st = run_open_water(r, err))) ||
	    (r->state && (st = run_state_apply(r, err))) || (st = make_dir(s, err)) ||
	    (st = run_open_backends(r, desc->device, desc->tracer, rep, err)))
		return st;
	rep->particles_initial = r->ice->count;
	r->rgb = malloc((size_t)s->render.width * s->render.height * 3);
	if (!r->rgb)
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
	return THAW_OK;
}

/* The steps_per_frame time steps before a frame.  The water stage follows
 * each thermal step (thesis 3: every time step runs heat, phase change,
 * virtual water and particle motion), so virtual water runs down the ice a
 * cell per step and drips as it arrives, not a cell per frame. */
static enum thaw_status simulate(struct run *r, struct run_sim *m, double *ms,
				 struct thaw_error *err)
{
	const struct thaw_scene *s = r->scene;
	m->frame_ws = (struct thaw_water_stats){.particles = m->ws.particles};
	for (int step = 0; step < s->simulation.steps_per_frame; step++) {
		double t0 = thaw_now_ms();
		enum thaw_status st = r->physics->thermal_step(r, &m->tp, &m->totals, err);
		if (st) {
			/* A refused time step is the scene's fault: name it. */
			if (st == THAW_ERR_RANGE && err && !err->file[0])
				snprintf(err->file, sizeof(err->file), "%.*s",
					 (int)sizeof(err->file) - 1, s->path);
			return st;
		}
		m->tp.first_step++;
		double tw = thaw_now_ms();
		ms[THAW_STAGE_THERMAL] += tw - t0;
		if (!r->water)
			continue;
		if ((st = r->physics->water_step(r, m->tp.dt, &m->ws, err)))
			return st;
		ms[THAW_STAGE_WATER] += thaw_now_ms() - tw;
		struct thaw_water_stats *f = &m->frame_ws;
		f->particles = m->ws.particles;
		f->substeps += m->ws.substeps;
		f->sph_time += m->ws.sph_time;
		f->coasted += m->ws.coasted;
		f->neighbour_ms += m->ws.neighbour_ms;
		f->sph_ms += m->ws.sph_ms + m->ws.coast_ms;
	}
	return THAW_OK;
}

/* output.mesh and output.particles: frame f's ice surface, welded, through
 * assimp, and its water particles, each written whole (thaw/export.h). */
static enum thaw_status export_frame(struct run *r, const struct thaw_trace_frame *fr, int f,
				     struct thaw_error *err)
{
	const struct thaw_scene *s = r->scene;
	char path[1400];
	enum thaw_status st = THAW_OK;
	if (s->output.mesh) {
		struct thaw_mesh *mesh = NULL;
		if ((st = thaw_surface_weld(fr->verts_host, fr->tri_count, &mesh, err)))
			return st;
		snprintf(path, sizeof(path), "%s/ice_%04d.%s", s->output.dir, f,
			 thaw_export_mesh_ext(s->output.mesh));
		st = thaw_export_mesh(mesh, s->output.mesh, path, err);
		thaw_mesh_free(mesh);
		if (st)
			return st;
	}
	if (!s->output.particles || !r->water)
		return THAW_OK;
	if ((st = r->physics->sync_host(r, err)))
		return st;
	const struct thaw_water *w = r->water;
	float *ball = malloc(((size_t)w->count * 6 + 1) * sizeof(float));
	if (!ball)
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
	float *radius = ball + 4 * (size_t)w->count, *volume = radius + w->count;
	uint32_t n = thaw_water_spheres(w, ball, w->count);
	for (uint32_t i = 0; i < n; i++) {
		radius[i] = ball[4 * i + 3];
		volume[i] = (float)w->vq[i] * w->quantum;
	}
	struct thaw_export_points pts = {n, w->pos, w->vel, radius, volume};
	snprintf(path, sizeof(path), "%s/water_%04d.ply", s->output.dir, f);
	st = thaw_export_particles(&pts, path, err);
	free(ball);
	return st;
}

/* Frame f drawn and written: geometry, trace, PNG, exports, the report,
 * stats. */
static enum thaw_status draw(struct run *r, const struct run_sim *m, int f, double *ms,
			     struct thaw_stats *stats, struct thaw_run_report *rep,
			     struct thaw_error *err)
{
	const struct thaw_scene *s = r->scene;
	struct thaw_trace_frame fr = {0};
	enum thaw_status st;
	if ((st = r->physics->geometry(r, &fr, ms, err)))
		return st;
	double t3 = thaw_now_ms();
	if ((st = r->tracer_ops->render(r, &fr, err)))
		return st;
	double t4 = thaw_now_ms();
	ms[THAW_STAGE_TRACE] = t4 - t3;
	if (s->output.write_png) {
		char path[1400];
		snprintf(path, sizeof(path), "%s/%s%04d.png", s->output.dir, s->output.prefix, f);
		if ((st = thaw_image_write_png(path, s->render.width, s->render.height, r->rgb,
					       err)))
			return st;
	}
	if ((st = export_frame(r, &fr, f, err)))
		return st;
	ms[THAW_STAGE_OUTPUT] = thaw_now_ms() - t4;
	uint32_t alive = r->ice->count - m->totals.removed;
	if (f == 0)
		rep->triangles_first = fr.tri_count;
	rep->triangles_last = fr.tri_count;
	rep->particles_final = alive;
	rep->water_particles_last = m->ws.particles;
	rep->frames = f + 1;
	if (!stats)
		return THAW_OK;
	struct thaw_stats_frame sf = {
		.frame = f,
		.sim_time = (double)f * s->simulation.steps_per_frame * s->simulation.dt,
		.particles = alive,
		.triangles = fr.tri_count,
		.heat_in_air = m->totals.heat_in_air,
		.heat_in_photons = m->totals.heat_in_photons,
		.water_particles = m->ws.particles,
		.sph_substeps = m->frame_ws.substeps,
		.sph_time = m->frame_ws.sph_time,
		.coasted = m->frame_ws.coasted,
		.sph_ms = m->frame_ws.neighbour_ms + m->frame_ws.sph_ms,
		.thermal_ran = m->totals.ran_mask,
		.water_ran = r->water != NULL && f > 0,
		.ms = ms,
	};
	return thaw_stats_write(stats, &sf, err);
}

/* Each stage's total and median over the frames this call drew. */
static enum thaw_status stage_times(struct thaw_run_report *rep, const double *per_frame,
				    struct thaw_error *err)
{
	int n = rep->frames - rep->first_frame;
	per_frame += (size_t)rep->first_frame * THAW_STAGE_COUNT;
	double *col = malloc(((size_t)n + 1) * sizeof(double));
	if (!col)
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
	for (int k = 0; k < THAW_STAGE_COUNT; k++) {
		for (int f = 0; f < n; f++) {
			col[f] = per_frame[(size_t)f * THAW_STAGE_COUNT + k];
			rep->stage_ms[k] += col[f];
		}
		qsort(col, (size_t)n, sizeof(double), cmp_double);
		rep->stage_median_ms[k] =
			n ? (n % 2 ? col[n / 2] : 0.5 * (col[n / 2 - 1] + col[n / 2])) : 0;
	}
	free(col);
	return THAW_OK;
}

enum thaw_status thaw_run(const struct thaw_run_desc *desc, struct thaw_run_report *report,
			  struct thaw_error *err)
{
	struct thaw_run_report rep_local;
	struct thaw_run_report *rep = report ? report : &rep_local;
	memset(rep, 0, sizeof(*rep));
	const struct thaw_scene *s = desc->scene;
	struct run r = {.scene = s};
	int frames = desc->frames > 0 ? desc->frames : s->simulation.frames;
	double *per_frame = NULL;
	struct thaw_stats *stats = NULL;
	double t_setup = thaw_now_ms();
	enum thaw_status st;

	if ((st = open_run(&r, desc, rep, err)))
		goto out;
	per_frame = calloc((size_t)frames * THAW_STAGE_COUNT, sizeof(double));
	if (!per_frame) {
		st = thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
		goto out;
	}
	if (r.state && (int64_t)r.state->frames > frames) {
		st = thaw_error_set(err, THAW_ERR_RANGE, s->path, 0, 0, "simulation.frames",
				    "the state follows %u frames: a resume needs at least as many, "
				    "not %d",
				    r.state->frames, frames);
		goto out;
	}
	if (s->output.resume && !r.state)
		thaw_log_info("no %s in '%s' to resume from: starting at frame 0", THAW_STATE_FILE,
			      s->output.dir);
	/* Frame 0 shows the initial state; each later one follows
	 * steps_per_frame time steps.  A resume goes on from its state, with
	 * the stats cut back to it.  A fresh run writes its initial state
	 * before anything else (replacing another run's whole), so a folder
	 * with output always holds a state to go on from. */
	struct run_sim m = {.tp = thaw_scene_thermal_params(s)};
	int every = s->output.state_every;
	char state_path[1200];
	snprintf(state_path, sizeof(state_path), "%s/%s", s->output.dir, THAW_STATE_FILE);
	if (r.state) {
		if ((st = run_state_resume(&r, &m, rep, err)) ||
		    (s->output.write_stats &&
		     (st = thaw_stats_resume(&stats, s->output.dir, rep->first_frame, err))))
			goto out;
		thaw_state_free(r.state); /* all of it is in the stages and m now */
		r.state = NULL;
	} else {
		if (every > 0 && (st = run_state_save(&r, &m, rep, 0, err)))
			goto out;
		if (every == 0 && unlink(state_path) != 0 && errno != ENOENT) {
			st = thaw_error_set(err, THAW_ERR_WRITE, state_path, 0, 0, NULL,
					    "cannot remove: %s", strerror(errno));
			goto out;
		}
		if (s->output.write_stats && (st = thaw_stats_open(&stats, s->output.dir, err)))
			goto out;
	}
	rep->setup_ms = thaw_now_ms() - t_setup;
	thaw_log_verbose("set-up: %.1f ms", rep->setup_ms);
	rep->frames = rep->first_frame;
	double t_start = thaw_now_ms();
	for (int f = rep->first_frame; f < frames; f++) {
		double *ms = per_frame + (size_t)f * THAW_STAGE_COUNT;
		if ((f > 0 && (st = simulate(&r, &m, ms, err))) ||
		    (st = draw(&r, &m, f, ms, stats, rep, err)))
			goto out;
		/* after the frame's PNG and stats line: a state never runs
		 * ahead of the stats it continues */
		if (every > 0 && ((f + 1) % every == 0 || f == frames - 1)) {
			double t0 = thaw_now_ms();
			if ((st = run_state_save(&r, &m, rep, f + 1, err)))
				goto out;
			rep->state_ms += thaw_now_ms() - t0;
		}
		if (desc->progress)
			progress(f + 1, rep->first_frame, frames, t_start);
	}
	if ((st = stage_times(rep, per_frame, err)))
		goto out;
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
	fprintf(f,
		"thaw: %d frames, %u -> %u ice particles, %u water particles, %u -> %u triangles, "
		"voxelization %s, sharing %s\n",
		r->frames, r->particles_initial, r->particles_final, r->water_particles_last,
		r->triangles_first, r->triangles_last, r->voxel_method, r->share_path);
	if (r->first_frame)
		fprintf(f, "  resumed at frame %d: the times cover the %d frames drawn since\n",
			r->first_frame, r->frames - r->first_frame);
	int n = r->frames - r->first_frame;
	fprintf(f, "  %-8s %12s %12s %12s\n", "stage", "total ms", "ms/frame", "median ms");
	double total = 0;
	for (int k = 0; k < THAW_STAGE_COUNT; k++) {
		fprintf(f, "  %-8s %12.1f %12.2f %12.2f\n", thaw_stage_name(k), r->stage_ms[k],
			n > 0 ? r->stage_ms[k] / n : 0.0, r->stage_median_ms[k]);
		total += r->stage_ms[k];
	}
	fprintf(f, "  %-8s %12.1f %12.2f\n", "all", total, n > 0 ? total / n : 0.0);
	fprintf(f, "  %-8s %12.1f\n", "set-up", r->setup_ms);
	if (r->state_ms > 0)
		fprintf(f, "  %-8s %12.1f\n", "state", r->state_ms);
}
