/*
 * water_cl.c — the OpenCL path of the water stage.  The ice arrays are the
 * thermal stage's buffers; this stage adds its own virtual-water counters
 * and the particle arrays (two copies: the sort gathers from one into the
 * other).  A call enqueues the virtual water passes, reads the particle
 * count once, enqueues every substep, and reads the count once more.
 */
#include <stdlib.h>
#include <string.h>

#include "water_priv.h"

extern const char thaw_water_cl_source[];

_Static_assert(sizeof(struct thaw_water_k) == 62 * 4, "thaw_water_k layout");

enum water_kernel {
	K_RELEASE,
	K_ABSORB,
	K_APPLY,
	K_TRANSFER,
	K_CLAIM,
	K_DRIP,
	K_KEYS,
	K_SCATTER,
	K_SORT_CELLS,
	K_REORDER,
	K_DENSITY,
	K_FORCE,
	K_SPHERES,
	K_COAST,
	K_COAST_FOLLOW,
	K_COAST_ANCHOR,
	K_COAST_LINK,
	K_COAST_SUM,
	K_COAST_BOUND,
	K_COAST_WALL,
	K_DF_FOLLOW,
	K_DF_DENSITY,
	K_DF_SOURCE,
	K_DF_ACCEL,
	K_DF_RELAX,
	K_DF_SUM,
	K_DF_SPEED2,
	K_DF_SCALE,
	K_DF_KICK,
	K_DF_FORCE,
	K_DF_ADVANCE,
	K_COUNT
};

static const char *const kernel_names[K_COUNT] = {
	[K_RELEASE] = "water_release",
	[K_ABSORB] = "water_absorb",
	[K_APPLY] = "water_apply",
	[K_TRANSFER] = "water_transfer",
	[K_CLAIM] = "water_claim",
	[K_DRIP] = "water_drip",
	[K_KEYS] = "water_keys",
	[K_SCATTER] = "water_scatter",
	[K_SORT_CELLS] = "water_sort_cells",
	[K_REORDER] = "water_reorder",
	[K_DENSITY] = "water_density",
	[K_FORCE] = "water_force",
	[K_SPHERES] = "water_spheres",
	[K_COAST] = "water_coast",
	[K_COAST_FOLLOW] = "water_coast_follow",
	[K_COAST_ANCHOR] = "water_coast_anchor",
	[K_COAST_LINK] = "water_coast_link",
	[K_COAST_SUM] = "water_coast_sum",
	[K_COAST_BOUND] = "water_coast_bound",
	[K_COAST_WALL] = "water_coast_wall",
	[K_DF_FOLLOW] = "water_dfsph_follow",
	[K_DF_DENSITY] = "water_dfsph_density",
	[K_DF_SOURCE] = "water_dfsph_source",
	[K_DF_ACCEL] = "water_dfsph_accel",
	[K_DF_RELAX] = "water_dfsph_relax",
	[K_DF_SUM] = "water_dfsph_sum",
	[K_DF_SPEED2] = "water_dfsph_speed2",
	[K_DF_SCALE] = "water_dfsph_scale",
	[K_DF_KICK] = "water_dfsph_kick",
	[K_DF_FORCE] = "water_dfsph_force",
	[K_DF_ADVANCE] = "water_dfsph_advance",
};

/* DFSPH's buffers (NULL with WCSPH), as struct thaw_water_work's: the
 * factor, neighbour counts, accelerations, the warm starts pi and pi_v
 * (and the copies follow_sort gathers into), sources, errors, the
 * reductions' partials, the longest list, and the lists of `stride`
 * entries for `list_slots` slots. */
struct water_cl_dfsph {
	cl_mem factor, nbrs, acc, acc_np, pi, pi_v, pi2, pi_v2, src, err, partial, longest;
	cl_mem list_n, lj, lme, lmh, lb;
	cl_uint stride, list_slots;
	float *host_partial; /* the partials read back */
	int sorted;	     /* this call's steps ran a sort (cl_settle reads the count) */
};

struct thaw_water_cl {
	struct thaw_cl *cl; /* borrowed */
	cl_program prog;
	cl_kernel kern[K_COUNT];
	struct thaw_ice_buffers ib; /* borrowed handles; stand-ins without ice */
	cl_mem own_ice[4];	    /* the stand-ins, released by us */
	cl_mem ice_vq, ice_carry, ice_delta, ice_flags;
	cl_mem claim; /* birth spots, thaw_water_birth_slot */
	cl_uint claim_n;
	cl_mem pos[2], vel[2], pvq[2], ptag[2];
	int pi, qi; /* which copy holds pos/vel, and vq/tag */
	cl_mem key, sorted, cell_start, fill, density, prho2, counter, spheres;
	cl_mem coast_counter;		/* THAW_WATER_COAST_COUNTERS of them */
	cl_mem coast_label[2];		/* the cluster labels, and the copy a pass writes */
	cl_mem coast_sums, coast_round; /* per cluster: THAW_WATER_COAST_SUMS, _ROUND */
	struct thaw_cl_scan *scan;	/* of cell_start */
	struct water_cl_dfsph df;
	struct thaw_water shadow; /* params and counters; no arrays */
	struct thaw_water_k base;
};

static void release(cl_mem *m)
{
	if (*m)
		clReleaseMemObject(*m);
	*m = NULL;
}

void thaw_water_cl_destroy(struct thaw_water_cl *wc)
{
	if (!wc)
		return;
	thaw_cl_scan_destroy(wc->scan);
	cl_mem *m[] = {
		&wc->key,	 &wc->sorted,	     &wc->cell_start,	  &wc->fill,
		&wc->density,	 &wc->prho2,	     &wc->counter,	  &wc->spheres,
		&wc->ice_vq,	 &wc->ice_carry,     &wc->ice_delta,	  &wc->ice_flags,
		&wc->claim,	 &wc->coast_counter, &wc->coast_label[0], &wc->coast_label[1],
		&wc->coast_sums, &wc->coast_round};
	for (size_t i = 0; i < sizeof(m) / sizeof(m[0]); i++)
		release(m[i]);
	struct water_cl_dfsph *df = &wc->df;
	cl_mem *dm[] = {&df->factor, &df->nbrs,	 &df->acc, &df->acc_np, &df->pi,      &df->pi_v,
			&df->pi2,    &df->pi_v2, &df->src, &df->err,	&df->partial, &df->longest,
			&df->list_n, &df->lj,	 &df->lme, &df->lmh,	&df->lb};
	for (size_t i = 0; i < sizeof(dm) / sizeof(dm[0]); i++)
		release(dm[i]);
	free(df->host_partial);
	for (int c = 0; c < 2; c++) {
		release(&wc->pos[c]);
		release(&wc->vel[c]);
		release(&wc->pvq[c]);
		release(&wc->ptag[c]);
	}
	for (int i = 0; i < 4; i++)
		release(&wc->own_ice[i]);
	for (int i = 0; i < K_COUNT; i++)
		if (wc->kern[i])
			clReleaseKernel(wc->kern[i]);
	if (wc->prog)
		clReleaseProgram(wc->prog);
	free(wc);
}

static enum thaw_status buffer(struct thaw_water_cl *wc, size_t size, const void *host, cl_mem *out,
			       struct thaw_error *err)
{
	cl_int rc;
	cl_mem_flags flags = CL_MEM_READ_WRITE | (host && size ? CL_MEM_COPY_HOST_PTR : 0);
	/* a zero-sized buffer is invalid in OpenCL */
	*out = clCreateBuffer(thaw_cl_context(wc->cl), flags, size ? size : 4,
			      size ? (void *)host : NULL, &rc);
	return thaw_cl_check(rc, "clCreateBuffer (water)", err);
}

static enum thaw_status make_buffers(struct thaw_water_cl *wc, const struct thaw_water *w,
				     struct thaw_error *err)
{
	size_t cap = w->capacity, ni = w->ice_count, nc = (size_t)water_grid_slots(&wc->base);
	const struct thaw_water_work *wk = w->work;
	struct {
		size_t size;
		const void *host;
		cl_mem *out;
	} b[] = {
		{ni * 4, w->ice_vq, &wc->ice_vq},
		{ni * 4, w->ice_carry, &wc->ice_carry},
		{ni * 4, wk->delta, &wc->ice_delta},
		{ni, NULL, &wc->ice_flags},
		{(size_t)wk->claim_n * 4, NULL, &wc->claim},
		{cap * 12, w->pos, &wc->pos[0]},
		{cap * 12, w->vel, &wc->vel[0]},
		{cap * 4, w->vq, &wc->pvq[0]},
		{cap * 4, wk->tag, &wc->ptag[0]},
		{cap * 12, NULL, &wc->pos[1]},
		{cap * 12, NULL, &wc->vel[1]},
		{cap * 4, NULL, &wc->pvq[1]},
		{cap * 4, NULL, &wc->ptag[1]},
		{cap * 4, NULL, &wc->key},
		{cap * 4, NULL, &wc->sorted},
		/* from the host: the drip pass reads the last call's grid */
		{nc * 4, wk->cell_start, &wc->cell_start},
		{nc * 4, NULL, &wc->fill},
		{cap * 4, NULL, &wc->density},
		{cap * 4, NULL, &wc->prho2},
		{4, NULL, &wc->counter},
		{cap * 16, NULL, &wc->spheres},
		{4 * THAW_WATER_COAST_COUNTERS, NULL, &wc->coast_counter},
		{cap * 4, NULL, &wc->coast_label[0]},
		{cap * 4, NULL, &wc->coast_label[1]},
		{cap * 4 * THAW_WATER_COAST_SUMS, NULL, &wc->coast_sums},
		{cap * 4 * THAW_WATER_COAST_ROUND, NULL, &wc->coast_round},
	};
	enum thaw_status rc;
	for (size_t i = 0; i < sizeof(b) / sizeof(b[0]); i++)
		if ((rc = buffer(wc, b[i].size, b[i].host, b[i].out, err)))
			return rc;
	return thaw_cl_scan_create(wc->cl, nc, &wc->scan, err);
}

/* DFSPH's lists for slots particles of stride entries (the old ones
 * dropped, as water_dfsph_lists_grow does); THAW_ERR_NOMEM when they do
 * not fit. */
static enum thaw_status dfsph_lists(struct thaw_water_cl *wc, cl_uint slots, cl_uint stride,
				    struct thaw_error *err)
{
	struct water_cl_dfsph *df = &wc->df;
	size_t entries = (size_t)slots * stride;
	release(&df->lj);
	release(&df->lme);
	release(&df->lmh);
	df->stride = df->list_slots = 0;
	struct thaw_error e = {0};
	if (buffer(wc, entries * 4, NULL, &df->lj, &e) ||
	    buffer(wc, entries * 12, NULL, &df->lme, &e) ||
	    buffer(wc, entries * 12, NULL, &df->lmh, &e))
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL,
				      "water: out of device memory for DFSPH's neighbour lists "
				      "(%u particles, %u neighbours each: %s)",
				      slots, stride, e.message);
	df->stride = stride;
	df->list_slots = slots;
	thaw_log_verbose("water: DFSPH neighbour lists (CL) for %u particles, %u entries each "
			 "(%.3g MB)",
			 slots, stride, (double)entries * 28.0 / 1e6);
	return THAW_OK;
}

/* DFSPH's buffers, the warm starts from the host (a resumed run's). */
static enum thaw_status dfsph_buffers(struct thaw_water_cl *wc, const struct thaw_water *w,
				      struct thaw_error *err)
{
	size_t cap = w->capacity;
	const struct thaw_water_work *wk = w->work;
	struct water_cl_dfsph *df = &wc->df;
	struct {
		size_t size;
		const void *host;
		cl_mem *out;
	} b[] = {
		{cap * 4, NULL, &df->factor},
		{cap * 4, NULL, &df->nbrs},
		{cap * 12, NULL, &df->acc},
		{cap * 12, NULL, &df->acc_np},
		{cap * 4, wk->pi, &df->pi},
		{cap * 4, wk->pi_v, &df->pi_v},
		{cap * 4, NULL, &df->pi2},
		{cap * 4, NULL, &df->pi_v2},
		{cap * 4, NULL, &df->src},
		{cap * 4, NULL, &df->err},
		{(cap / THAW_WATER_DFSPH_CHUNK + 1) * 4, NULL, &df->partial},
		{4, NULL, &df->longest},
		{cap * 4, NULL, &df->list_n},
		{cap * 24, NULL, &df->lb},
	};
	enum thaw_status rc;
	for (size_t i = 0; i < sizeof(b) / sizeof(b[0]); i++)
		if ((rc = buffer(wc, b[i].size, b[i].host, b[i].out, err)))
			return rc;
	if (!(df->host_partial = calloc(cap / THAW_WATER_DFSPH_CHUNK + 1, sizeof(float))))
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
	/* the C twin's first lists (water.c) */
	return dfsph_lists(wc, 1024, 64, err);
}

/* Without ice the kernels still need valid buffers behind cell and alive. */
static enum thaw_status stand_in_ice(struct thaw_water_cl *wc, struct thaw_error *err)
{
	static const cl_int none = -1;
	enum thaw_status rc;
	if ((rc = buffer(wc, 4, &none, &wc->own_ice[0], err)) ||
	    (rc = buffer(wc, 4, NULL, &wc->own_ice[1], err)) ||
	    (rc = buffer(wc, 4, NULL, &wc->own_ice[2], err)) ||
	    (rc = buffer(wc, 12, NULL, &wc->own_ice[3], err)))
		return rc;
	wc->ib.cell = wc->own_ice[0];
	wc->ib.alive = wc->own_ice[1];
	wc->ib.water = wc->own_ice[2];
	wc->ib.ijk = wc->own_ice[3];
	return THAW_OK;
}

static int correctly_rounded_sqrt(const struct thaw_cl *cl)
{
	cl_device_fp_config fp = 0;
	clGetDeviceInfo(thaw_cl_device(cl), CL_DEVICE_SINGLE_FP_CONFIG, sizeof(fp), &fp, NULL);
	return (fp & CL_FP_CORRECTLY_ROUNDED_DIVIDE_SQRT) != 0;
}

enum thaw_status thaw_water_cl_create(struct thaw_cl *cl, const struct thaw_ice *ice,
				      const struct thaw_ice_buffers *ib, const struct thaw_water *w,
				      struct thaw_water_cl **out, struct thaw_error *err)
{
	*out = NULL;
	if (!cl || !w || (w->ice_count && (!ice || !ib || ice->count != w->ice_count)))
		return thaw_error_set(
			err, THAW_ERR_USAGE, NULL, 0, 0, NULL,
			"water: need a CL context, a state and, with ice, its buffers");
	struct thaw_water_cl *wc = calloc(1, sizeof(*wc));
	if (!wc)
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
	enum thaw_status rc;
	wc->cl = cl;
	wc->base = w->work->base;
	wc->claim_n = w->work->claim_n;
	wc->shadow = *w;
	wc->shadow.pos = wc->shadow.vel = NULL;
	wc->shadow.vq = NULL;
	wc->shadow.ice_vq = NULL;
	wc->shadow.ice_carry = NULL;
	wc->shadow.work = NULL;
	if (w->ice_count)
		wc->ib = *ib;
	else if ((rc = stand_in_ice(wc, err)))
		goto err_wc;
	if ((rc = make_buffers(wc, w, err)) ||
	    (w->params.solver == THAW_WATER_DFSPH && (rc = dfsph_buffers(wc, w, err))))
		goto err_wc;
	/* Bit-for-bit agreement with the C twin needs IEEE divide and sqrt. */
	const char *opts =
		correctly_rounded_sqrt(cl) ? "-cl-fp32-correctly-rounded-divide-sqrt" : NULL;
	if ((rc = thaw_cl_build(cl, thaw_water_cl_source, "water.cl", opts, &wc->prog, err)))
		goto err_wc;
	if ((rc = thaw_cl_kernels(wc->prog, kernel_names, K_COUNT, wc->kern, err))) {
		memset(wc->kern, 0, sizeof(wc->kern));
		goto err_wc;
	}
	*out = wc;
	return THAW_OK;

err_wc:
	thaw_water_cl_destroy(wc);
	return rc;
}

static enum thaw_status fill_uint(struct thaw_water_cl *wc, cl_mem m, cl_uint value, size_t n,
				  struct thaw_error *err)
{
	cl_int rc = clEnqueueFillBuffer(thaw_cl_queue(wc->cl), m, &value, sizeof(value), 0,
					n * sizeof(cl_uint), 0, NULL, NULL);
	return thaw_cl_check(rc, "clEnqueueFillBuffer (water)", err);
}

/* Thesis 3.4: the five virtual-water passes (kernel order of water.cl). */
static enum thaw_status virtual_water(struct thaw_water_cl *wc, const struct thaw_water_k *k,
				      struct thaw_error *err)
{
	const struct thaw_ice_buffers *b = &wc->ib;
	cl_mem pos = wc->pos[wc->pi], vel = wc->vel[wc->pi];
	cl_mem pvq = wc->pvq[wc->qi], ptag = wc->ptag[wc->qi];
	size_t ni = k->ice_count;
	int moving = !(k->flags & THAW_WATER_NO_TRANSFER);
	cl_kernel *kn = wc->kern;
	enum thaw_status rc;
	rc = THAW_CL_LAUNCH(wc->cl, kn[K_RELEASE], ni, err, THAW_CL_ARG(*k), THAW_CL_ARG(b->ijk),
			    THAW_CL_ARG(b->cell), THAW_CL_ARG(b->alive), THAW_CL_ARG(b->water),
			    THAW_CL_ARG(wc->ice_vq), THAW_CL_ARG(wc->ice_carry),
			    THAW_CL_ARG(wc->ice_delta), THAW_CL_ARG(pos), THAW_CL_ARG(vel),
			    THAW_CL_ARG(pvq), THAW_CL_ARG(ptag), THAW_CL_ARG(wc->counter),
			    THAW_CL_ARG(wc->cell_start));
	if (!rc && moving)
		rc = THAW_CL_LAUNCH(wc->cl, kn[K_ABSORB], k->count0, err, THAW_CL_ARG(*k),
				    THAW_CL_ARG(b->cell), THAW_CL_ARG(b->alive), THAW_CL_ARG(pos),
				    THAW_CL_ARG(vel), THAW_CL_ARG(pvq), THAW_CL_ARG(wc->ice_delta));
	if (!rc)
		rc = THAW_CL_LAUNCH(wc->cl, kn[K_APPLY], ni, err, THAW_CL_ARG(*k),
				    THAW_CL_ARG(wc->ice_vq), THAW_CL_ARG(wc->ice_delta));
	if (!rc && moving)
		rc = THAW_CL_LAUNCH(wc->cl, kn[K_TRANSFER], ni, err, THAW_CL_ARG(*k),
				    THAW_CL_ARG(b->ijk), THAW_CL_ARG(b->cell),
				    THAW_CL_ARG(b->alive), THAW_CL_ARG(wc->ice_vq),
				    THAW_CL_ARG(wc->ice_delta), THAW_CL_ARG(wc->ice_flags));
	if (!rc && moving)
		rc = fill_uint(wc, wc->claim, 0xffffffffu, wc->claim_n, err);
	if (!rc && moving)
		rc = THAW_CL_LAUNCH(
			wc->cl, kn[K_CLAIM], ni, err, THAW_CL_ARG(*k), THAW_CL_ARG(b->ijk),
			THAW_CL_ARG(b->cell), THAW_CL_ARG(b->alive), THAW_CL_ARG(wc->ice_vq),
			THAW_CL_ARG(wc->ice_delta), THAW_CL_ARG(wc->ice_flags), THAW_CL_ARG(pos),
			THAW_CL_ARG(pvq), THAW_CL_ARG(wc->cell_start), THAW_CL_ARG(wc->claim));
	if (!rc)
		rc = THAW_CL_LAUNCH(wc->cl, kn[K_DRIP], ni, err, THAW_CL_ARG(*k),
				    THAW_CL_ARG(b->ijk), THAW_CL_ARG(b->cell),
				    THAW_CL_ARG(b->alive), THAW_CL_ARG(wc->ice_vq),
				    THAW_CL_ARG(wc->ice_delta), THAW_CL_ARG(wc->ice_flags),
				    THAW_CL_ARG(b->water), THAW_CL_ARG(pos), THAW_CL_ARG(vel),
				    THAW_CL_ARG(pvq), THAW_CL_ARG(ptag), THAW_CL_ARG(wc->counter),
				    THAW_CL_ARG(wc->cell_start), THAW_CL_ARG(wc->claim));
	return rc;
}

/* Counting sort into cell order (water_keys .. water_reorder); n slots. */
static enum thaw_status sort_particles(struct thaw_water_cl *wc, const struct thaw_water_k *k,
				       cl_uint n, struct thaw_error *err)
{
	enum thaw_status rc;
	cl_uint nc = k->nbuckets;
	cl_kernel *kn = wc->kern;
	int pj = 1 - wc->pi, qj = 1 - wc->qi;
	/* Counts of the nc cells and the gone particles' bucket, then a zero:
	 * the scan leaves the grand total there, after the gone bucket. */
	if ((rc = fill_uint(wc, wc->cell_start, 0, (size_t)nc + 2, err)) ||
	    (rc = THAW_CL_LAUNCH(wc->cl, kn[K_KEYS], n, err, THAW_CL_ARG(*k), THAW_CL_ARG(n),
				 THAW_CL_ARG(wc->pos[wc->pi]), THAW_CL_ARG(wc->pvq[wc->qi]),
				 THAW_CL_ARG(wc->key), THAW_CL_ARG(wc->cell_start))) ||
	    (rc = thaw_cl_scan_enqueue(wc->scan, wc->cell_start, (size_t)nc + 2, err)) ||
	    (rc = fill_uint(wc, wc->fill, 0, (size_t)nc + 1, err)) ||
	    (rc = THAW_CL_LAUNCH(wc->cl, kn[K_SCATTER], n, err, THAW_CL_ARG(n),
				 THAW_CL_ARG(wc->key), THAW_CL_ARG(wc->cell_start),
				 THAW_CL_ARG(wc->fill), THAW_CL_ARG(wc->sorted))) ||
	    (rc = THAW_CL_LAUNCH(wc->cl, kn[K_SORT_CELLS], nc, err, THAW_CL_ARG(*k),
				 THAW_CL_ARG(wc->cell_start), THAW_CL_ARG(wc->sorted),
				 THAW_CL_ARG(wc->ptag[wc->qi]))) ||
	    (rc = THAW_CL_LAUNCH(wc->cl, kn[K_REORDER], n, err, THAW_CL_ARG(*k), THAW_CL_ARG(n),
				 THAW_CL_ARG(wc->cell_start), THAW_CL_ARG(wc->sorted),
				 THAW_CL_ARG(wc->pos[wc->pi]), THAW_CL_ARG(wc->vel[wc->pi]),
				 THAW_CL_ARG(wc->pvq[wc->qi]), THAW_CL_ARG(wc->pos[pj]),
				 THAW_CL_ARG(wc->vel[pj]), THAW_CL_ARG(wc->pvq[qj]),
				 THAW_CL_ARG(wc->ptag[qj]))))
		return rc;
	wc->pi = pj;
	wc->qi = qj;
	return THAW_OK;
}

static enum thaw_status finish(struct thaw_water_cl *wc, struct thaw_error *err)
{
	return thaw_cl_check(clFinish(thaw_cl_queue(wc->cl)), "clFinish (water)", err);
}

enum thaw_status water_cl_sph(struct thaw_water_cl *wc, const struct thaw_water_k *k, int substeps,
			      struct water_timing *t, struct thaw_error *err)
{
	enum thaw_status rc;
	cl_uint n = wc->shadow.count;
	const struct thaw_ice_buffers *b = &wc->ib;
	for (int s = 0; s < substeps && n; s++) {
		double t0 = thaw_now_ms();
		if ((rc = sort_particles(wc, k, n, err)) || (t && (rc = finish(wc, err))))
			return rc;
		double t1 = thaw_now_ms();
		int pj = 1 - wc->pi;
		cl_mem pos = wc->pos[wc->pi], vel = wc->vel[wc->pi], pvq = wc->pvq[wc->qi];
		if ((rc = THAW_CL_LAUNCH(wc->cl, wc->kern[K_DENSITY], n, err, THAW_CL_ARG(*k),
					 THAW_CL_ARG(pos), THAW_CL_ARG(pvq),
					 THAW_CL_ARG(wc->cell_start), THAW_CL_ARG(b->cell),
					 THAW_CL_ARG(b->alive), THAW_CL_ARG(wc->density),
					 THAW_CL_ARG(wc->prho2))) ||
		    (rc = THAW_CL_LAUNCH(wc->cl, wc->kern[K_FORCE], n, err, THAW_CL_ARG(*k),
					 THAW_CL_ARG(pos), THAW_CL_ARG(vel), THAW_CL_ARG(pvq),
					 THAW_CL_ARG(wc->density), THAW_CL_ARG(wc->prho2),
					 THAW_CL_ARG(wc->cell_start), THAW_CL_ARG(b->cell),
					 THAW_CL_ARG(b->alive), THAW_CL_ARG(wc->pos[pj]),
					 THAW_CL_ARG(wc->vel[pj]))))
			return rc;
		wc->pi = pj;
		if (t) {
			if ((rc = finish(wc, err)))
				return rc;
			t->neighbour_ms += t1 - t0;
			t->sph_ms += thaw_now_ms() - t1;
			t->substeps++;
		}
	}
	return THAW_OK;
}

/*
 * Coasting (shared/water_coast.h) on n slots: rounds of the sort and the
 * passes of water_ref.c's coast(), the clocks in the density/prho2 buffers
 * (free after the substeps), the labels in coast_label.  Whether a round
 * moved anything is on the device, so each round ends in one blocking
 * read of the counters, as does each link pass of the first round;
 * enqueuing all the rounds blind instead would cost 64 sorts a call where
 * one round finds nothing to move.
 */
static enum thaw_status coast(struct thaw_water_cl *wc, const struct thaw_water_k *k, cl_uint n,
			      float remaining, int max_rounds, struct thaw_water_stats *st,
			      struct thaw_error *err)
{
	cl_command_queue q = thaw_cl_queue(wc->cl);
	cl_mem clock[2] = {wc->density, wc->prho2}, *label = wc->coast_label;
	int ci = 0, li = 0;
	float start = -remaining;
	cl_int cr = clEnqueueFillBuffer(q, clock[0], &start, sizeof(start), 0, (size_t)n * 4, 0,
					NULL, NULL);
	enum thaw_status rc = thaw_cl_check(cr, "clEnqueueFillBuffer (water clock)", err);
	if (rc || (rc = fill_uint(wc, wc->coast_counter, 0, THAW_WATER_COAST_COUNTERS, err)))
		return rc;
	const struct thaw_ice_buffers *b = &wc->ib;
	cl_uint counter[THAW_WATER_COAST_COUNTERS] = {0}, moves = 0;
	int rounds = 0;
	while (rounds < max_rounds) {
		if ((rc = sort_particles(wc, k, n, err)))
			return rc;
		rounds++;
		cl_uint follow = rounds > 1;
		if ((rc = THAW_CL_LAUNCH(wc->cl, wc->kern[K_COAST_FOLLOW], n, err, THAW_CL_ARG(*k),
					 THAW_CL_ARG(wc->cell_start), THAW_CL_ARG(wc->sorted),
					 THAW_CL_ARG(clock[ci]), THAW_CL_ARG(clock[1 - ci]),
					 THAW_CL_ARG(label[li]), THAW_CL_ARG(label[1 - li]),
					 THAW_CL_ARG(follow))))
			return rc;
		ci = 1 - ci;
		li = 1 - li;
		cl_mem pos = wc->pos[wc->pi], vel = wc->vel[wc->pi];
		if (rounds == 1) {
			if ((rc = THAW_CL_LAUNCH(wc->cl, wc->kern[K_COAST_ANCHOR], n, err,
						 THAW_CL_ARG(*k), THAW_CL_ARG(pos),
						 THAW_CL_ARG(wc->cell_start), THAW_CL_ARG(b->cell),
						 THAW_CL_ARG(b->alive), THAW_CL_ARG(label[li]),
						 THAW_CL_ARG(wc->coast_counter))))
				return rc;
			cr = clEnqueueReadBuffer(q, wc->coast_counter, CL_TRUE, 0, sizeof(counter),
						 counter, 0, NULL, NULL);
			if ((rc = thaw_cl_check(cr, "clEnqueueReadBuffer (water coast)", err)))
				return rc;
			if (!counter[THAW_WATER_COAST_FREE])
				break;
			for (int it = 0; it < THAW_WATER_COAST_LINK_MAX; it++) {
				cl_uint changed = counter[THAW_WATER_COAST_CHANGED];
				if ((rc = THAW_CL_LAUNCH(wc->cl, wc->kern[K_COAST_LINK], n, err,
							 THAW_CL_ARG(*k), THAW_CL_ARG(pos),
							 THAW_CL_ARG(wc->cell_start),
							 THAW_CL_ARG(label[li]),
							 THAW_CL_ARG(label[1 - li]),
							 THAW_CL_ARG(wc->coast_counter))))
					return rc;
				li = 1 - li;
				cr = clEnqueueReadBuffer(q, wc->coast_counter, CL_TRUE, 0,
							 sizeof(counter), counter, 0, NULL, NULL);
				if ((rc = thaw_cl_check(cr, "clEnqueueReadBuffer (water coast)",
							err)))
					return rc;
				if (counter[THAW_WATER_COAST_CHANGED] == changed)
					break;
			}
			cl_mem pvq = wc->pvq[wc->qi];
			if ((rc = fill_uint(wc, wc->coast_sums, 0,
					    (size_t)n * THAW_WATER_COAST_SUMS, err)) ||
			    (rc = THAW_CL_LAUNCH(wc->cl, wc->kern[K_COAST_SUM], n, err,
						 THAW_CL_ARG(*k), THAW_CL_ARG(wc->cell_start),
						 THAW_CL_ARG(label[li]), THAW_CL_ARG(vel),
						 THAW_CL_ARG(pvq), THAW_CL_ARG(wc->coast_sums))))
				return rc;
		}
		int pj = 1 - wc->pi;
		if ((rc = fill_uint(wc, wc->coast_round, 0x7f800000u, /* +inf's bits */
				    (size_t)n * THAW_WATER_COAST_ROUND, err)) ||
		    (rc = THAW_CL_LAUNCH(wc->cl, wc->kern[K_COAST_BOUND], n, err, THAW_CL_ARG(*k),
					 THAW_CL_ARG(pos), THAW_CL_ARG(wc->cell_start),
					 THAW_CL_ARG(b->cell), THAW_CL_ARG(b->alive),
					 THAW_CL_ARG(clock[ci]), THAW_CL_ARG(label[li]),
					 THAW_CL_ARG(wc->coast_round))) ||
		    (rc = THAW_CL_LAUNCH(wc->cl, wc->kern[K_COAST_WALL], n, err, THAW_CL_ARG(*k),
					 THAW_CL_ARG(remaining), THAW_CL_ARG(pos), THAW_CL_ARG(vel),
					 THAW_CL_ARG(wc->cell_start), THAW_CL_ARG(clock[ci]),
					 THAW_CL_ARG(label[li]), THAW_CL_ARG(wc->coast_sums),
					 THAW_CL_ARG(wc->coast_round))) ||
		    (rc = THAW_CL_LAUNCH(wc->cl, wc->kern[K_COAST], n, err, THAW_CL_ARG(*k),
					 THAW_CL_ARG(remaining), THAW_CL_ARG(pos), THAW_CL_ARG(vel),
					 THAW_CL_ARG(wc->cell_start), THAW_CL_ARG(label[li]),
					 THAW_CL_ARG(wc->coast_sums), THAW_CL_ARG(wc->coast_round),
					 THAW_CL_ARG(clock[ci]), THAW_CL_ARG(wc->pos[pj]),
					 THAW_CL_ARG(wc->vel[pj]), THAW_CL_ARG(wc->coast_counter))))
			return rc;
		wc->pi = pj;
		cr = clEnqueueReadBuffer(q, wc->coast_counter, CL_TRUE, 0, sizeof(counter), counter,
					 0, NULL, NULL);
		if ((rc = thaw_cl_check(cr, "clEnqueueReadBuffer (water coast)", err)))
			return rc;
		if (counter[THAW_WATER_COAST_MOVES] == moves)
			break;
		moves = counter[THAW_WATER_COAST_MOVES];
	}
	st->coasted = counter[THAW_WATER_COAST_COASTED];
	st->coast_rounds = rounds;
	return THAW_OK;
}

/*
 * DFSPH (src/water/water_dfsph.c's steps, kernel for loop): the host knows
 * the live count from one read a step, with the longest list's, and reads
 * each reduction's partials, which it adds in order as the C twin does;
 * everything else is enqueued blind.  The sorts run over the call's slots,
 * as the WCSPH substeps' do: each marks the slots it freed empty for the
 * next one.
 */
static enum thaw_status read_partials(struct thaw_water_cl *wc, cl_uint chunks, float *out,
				      struct thaw_error *err)
{
	cl_int rc = clEnqueueReadBuffer(thaw_cl_queue(wc->cl), wc->df.partial, CL_TRUE, 0,
					(size_t)chunks * 4, out, 0, NULL, NULL);
	return thaw_cl_check(rc, "clEnqueueReadBuffer (water DFSPH partials)", err);
}

static cl_uint chunks_of(cl_uint n)
{
	return (n + THAW_WATER_DFSPH_CHUNK - 1) / THAW_WATER_DFSPH_CHUNK;
}

/* The warm starts follow the sort; density, factors and lists for the
 * particles the sort left (*n gets their count), the lists' stride grown
 * to the longest (a pass again, as density_lists does). */
static enum thaw_status dfsph_density(struct thaw_water_cl *wc, const struct thaw_water_k *k,
				      cl_uint before, cl_uint *n, struct thaw_error *err)
{
	struct water_cl_dfsph *df = &wc->df;
	const struct thaw_ice_buffers *b = &wc->ib;
	cl_command_queue q = thaw_cl_queue(wc->cl);
	enum thaw_status rc;
	cl_int cr;
	if ((rc = THAW_CL_LAUNCH(wc->cl, wc->kern[K_DF_FOLLOW], before, err, THAW_CL_ARG(*k),
				 THAW_CL_ARG(before), THAW_CL_ARG(wc->cell_start),
				 THAW_CL_ARG(wc->sorted), THAW_CL_ARG(df->pi),
				 THAW_CL_ARG(df->pi_v), THAW_CL_ARG(df->pi2),
				 THAW_CL_ARG(df->pi_v2))))
		return rc;
	if (before && ((cr = clEnqueueCopyBuffer(q, df->pi2, df->pi, 0, 0, (size_t)before * 4, 0,
						 NULL, NULL)) ||
		       (cr = clEnqueueCopyBuffer(q, df->pi_v2, df->pi_v, 0, 0, (size_t)before * 4,
						 0, NULL, NULL))))
		return thaw_cl_check(cr, "clEnqueueCopyBuffer (water DFSPH)", err);
	/* lists for every slot the sort may have left (the C twin sizes
	 * them by the live count; the lists' size changes no result) */
	cl_uint cap = wc->shadow.capacity;
	if (before > df->list_slots &&
	    (rc = dfsph_lists(wc, before + before / 4 < cap ? before + before / 4 : cap, df->stride,
			      err)))
		return rc;
	for (;;) {
		cl_uint live = 0, longest = 0;
		if ((rc = fill_uint(wc, df->longest, 0, 1, err)) ||
		    (rc = THAW_CL_LAUNCH(
			     wc->cl, wc->kern[K_DF_DENSITY], before, err, THAW_CL_ARG(*k),
			     THAW_CL_ARG(df->stride), THAW_CL_ARG(wc->pos[wc->pi]),
			     THAW_CL_ARG(wc->pvq[wc->qi]), THAW_CL_ARG(wc->cell_start),
			     THAW_CL_ARG(b->cell), THAW_CL_ARG(b->alive), THAW_CL_ARG(wc->density),
			     THAW_CL_ARG(df->factor), THAW_CL_ARG(df->nbrs),
			     THAW_CL_ARG(df->list_n), THAW_CL_ARG(df->lj), THAW_CL_ARG(df->lme),
			     THAW_CL_ARG(df->lmh), THAW_CL_ARG(df->lb), THAW_CL_ARG(df->longest))))
			return rc;
		cr = clEnqueueReadBuffer(q, wc->cell_start, CL_FALSE, (size_t)k->nbuckets * 4, 4,
					 &live, 0, NULL, NULL);
		if (cr == CL_SUCCESS)
			cr = clEnqueueReadBuffer(q, df->longest, CL_TRUE, 0, 4, &longest, 0, NULL,
						 NULL);
		if (cr != CL_SUCCESS) {
			clFinish(q);
			return thaw_cl_check(cr, "clEnqueueReadBuffer (water DFSPH count)", err);
		}
		*n = live;
		if (longest <= df->stride)
			return THAW_OK;
		if ((rc = dfsph_lists(wc, df->list_slots, longest + longest / 4, err)))
			return rc;
	}
}

/* One solve (water_dfsph.c's solve) on the velocities vel. */
static enum thaw_status dfsph_solve(struct thaw_water_cl *wc, const struct thaw_water_k *k,
				    cl_uint n, cl_mem vel, int divergence, int *iterations,
				    struct thaw_error *err)
{
	struct water_cl_dfsph *df = &wc->df;
	const struct thaw_water *w = &wc->shadow;
	cl_mem pi = divergence ? df->pi_v : df->pi;
	float scale = divergence ? k->dt : k->dt * k->dt;
	float eta = divergence ? w->params.divergence_error * k->rho0 / k->dt
			       : w->params.density_error * k->rho0;
	cl_uint chunks = chunks_of(n), S = df->stride;
	cl_int dv = divergence;
	enum thaw_status rc;
	float *partial = df->host_partial;
	rc = THAW_CL_LAUNCH(wc->cl, wc->kern[K_DF_SOURCE], n, err, THAW_CL_ARG(*k), THAW_CL_ARG(n),
			    THAW_CL_ARG(dv), THAW_CL_ARG(S), THAW_CL_ARG(vel),
			    THAW_CL_ARG(wc->density), THAW_CL_ARG(df->nbrs),
			    THAW_CL_ARG(df->list_n), THAW_CL_ARG(df->lj), THAW_CL_ARG(df->lmh),
			    THAW_CL_ARG(df->lb), THAW_CL_ARG(df->src), THAW_CL_ARG(pi));
	int it = 0;
	float e = 0.0f;
	while (!rc) {
		if ((rc = THAW_CL_LAUNCH(wc->cl, wc->kern[K_DF_ACCEL], n, err, THAW_CL_ARG(n),
					 THAW_CL_ARG(S), THAW_CL_ARG(pi), THAW_CL_ARG(df->list_n),
					 THAW_CL_ARG(df->lj), THAW_CL_ARG(df->lme),
					 THAW_CL_ARG(df->lb), THAW_CL_ARG(df->acc))) ||
		    (rc = THAW_CL_LAUNCH(
			     wc->cl, wc->kern[K_DF_RELAX], n, err, THAW_CL_ARG(*k), THAW_CL_ARG(n),
			     THAW_CL_ARG(dv), THAW_CL_ARG(S), THAW_CL_ARG(df->acc),
			     THAW_CL_ARG(df->src), THAW_CL_ARG(df->factor), THAW_CL_ARG(df->nbrs),
			     THAW_CL_ARG(df->list_n), THAW_CL_ARG(df->lj), THAW_CL_ARG(df->lmh),
			     THAW_CL_ARG(df->lb), THAW_CL_ARG(pi), THAW_CL_ARG(df->err))))
			break;
		/* an iteration the rule runs whatever its error (the first
		 * THAW_WATER_DFSPH_MIN_ITERATIONS - 1) needs no sum and no read */
		if (it + 1 < THAW_WATER_DFSPH_MIN_ITERATIONS && it + 1 < w->params.max_iterations) {
			it++;
			continue;
		}
		if ((rc = THAW_CL_LAUNCH(wc->cl, wc->kern[K_DF_SUM], chunks, err,
					 THAW_CL_ARG(chunks), THAW_CL_ARG(n), THAW_CL_ARG(df->err),
					 THAW_CL_ARG(df->partial))) ||
		    (rc = read_partials(wc, chunks, partial, err)))
			break;
		/* mean_error's sum, in the same order */
		float s = 0.0f;
		for (cl_uint c = 0; c < chunks; c++)
			s += partial[c];
		e = n ? s / (float)n : 0.0f;
		it++;
		if (!((it < THAW_WATER_DFSPH_MIN_ITERATIONS || e > eta) &&
		      it < w->params.max_iterations))
			break;
	}
	/* every acceleration from the final pi, then pi kept as pi scale */
	if (rc ||
	    (rc = THAW_CL_LAUNCH(wc->cl, wc->kern[K_DF_ACCEL], n, err, THAW_CL_ARG(n),
				 THAW_CL_ARG(S), THAW_CL_ARG(pi), THAW_CL_ARG(df->list_n),
				 THAW_CL_ARG(df->lj), THAW_CL_ARG(df->lme), THAW_CL_ARG(df->lb),
				 THAW_CL_ARG(df->acc))) ||
	    (rc = THAW_CL_LAUNCH(wc->cl, wc->kern[K_DF_SCALE], n, err, THAW_CL_ARG(n),
				 THAW_CL_ARG(scale), THAW_CL_ARG(pi))))
		return rc;
	*iterations += it;
	return THAW_OK;
}

/* The CFL's speed: the partials' max, in order (max_speed2). */
static enum thaw_status dfsph_speed2(struct thaw_water_cl *wc, cl_uint n, float dt, float *v2,
				     struct thaw_error *err)
{
	cl_uint chunks = chunks_of(n);
	float *partial = wc->df.host_partial;
	enum thaw_status rc;
	if (!(rc = THAW_CL_LAUNCH(wc->cl, wc->kern[K_DF_SPEED2], chunks, err, THAW_CL_ARG(chunks),
				  THAW_CL_ARG(n), THAW_CL_ARG(dt), THAW_CL_ARG(wc->vel[wc->pi]),
				  THAW_CL_ARG(wc->df.acc_np), THAW_CL_ARG(wc->df.partial))) &&
	    !(rc = read_partials(wc, chunks, partial, err))) {
		float s = 0.0f;
		for (cl_uint c = 0; c < chunks; c++)
			s = fmaxf(s, partial[c]);
		*v2 = s;
	}
	return rc;
}

static enum thaw_status kick(struct thaw_water_cl *wc, cl_uint n, float dt, cl_mem vel, cl_mem acc,
			     cl_mem out, struct thaw_error *err)
{
	return THAW_CL_LAUNCH(wc->cl, wc->kern[K_DF_KICK], n, err, THAW_CL_ARG(n), THAW_CL_ARG(dt),
			      THAW_CL_ARG(vel), THAW_CL_ARG(acc), THAW_CL_ARG(out));
}

enum thaw_status water_cl_dfsph(struct thaw_water_cl *wc, const struct thaw_water_k *k0,
				float dt_call, int max_steps, struct water_dfsph_run *run,
				struct thaw_error *err)
{
	struct water_cl_dfsph *df = &wc->df;
	const struct thaw_ice_buffers *b = &wc->ib;
	struct thaw_water_k k = *k0;
	cl_uint slots = wc->shadow.count, n = slots;
	double left = dt_call;
	float dt_prev = run->dt_prev > 0.0f ? run->dt_prev : wc->shadow.dt_max;
	enum thaw_status rc;
	df->sorted = 0;
	while (left > 1e-6 * dt_call && run->steps < max_steps) {
		cl_uint before = n;
		if ((rc = sort_particles(wc, &k, slots, err)))
			return rc;
		df->sorted = 1;
		if ((rc = dfsph_density(wc, &k, before, &n, err)))
			return rc;
		if (!n) {
			run->time += left;
			break;
		}
		/* the divergence-free solve, at the step the velocities came from */
		k.dt = dt_prev;
		cl_mem vel = wc->vel[wc->pi], vel2 = wc->vel[1 - wc->pi];
		if ((rc = dfsph_solve(wc, &k, n, vel, 1, &run->iterations_v, err)) ||
		    (rc = kick(wc, n, k.dt, vel, df->acc, vel, err)))
			return rc;
		/* viscosity, Eq. 3.14, contact, gravity: WCSPH's with no pressure */
		static const float zero = 0.0f;
		cl_int cr = clEnqueueFillBuffer(thaw_cl_queue(wc->cl), wc->prho2, &zero,
						sizeof(zero), 0, (size_t)n * 4, 0, NULL, NULL);
		if ((rc = thaw_cl_check(cr, "clEnqueueFillBuffer (water DFSPH)", err)) ||
		    (rc = THAW_CL_LAUNCH(
			     wc->cl, wc->kern[K_DF_FORCE], n, err, THAW_CL_ARG(k), THAW_CL_ARG(n),
			     THAW_CL_ARG(df->stride), THAW_CL_ARG(df->list_n), THAW_CL_ARG(df->lj),
			     THAW_CL_ARG(wc->pos[wc->pi]), THAW_CL_ARG(vel),
			     THAW_CL_ARG(wc->pvq[wc->qi]), THAW_CL_ARG(wc->density),
			     THAW_CL_ARG(wc->prho2), THAW_CL_ARG(wc->cell_start),
			     THAW_CL_ARG(b->cell), THAW_CL_ARG(b->alive), THAW_CL_ARG(df->acc_np))))
			return rc;
		float v2 = 0.0f;
		if ((rc = dfsph_speed2(wc, n, dt_prev, &v2, err)))
			return rc;
		k.dt = water_dfsph_dt(&wc->shadow, v2, left, max_steps - run->steps);
		/* the other copy of vel holds v*, and the move writes both
		 * copies' other halves (the C twin: vel2, pos2) */
		int pj = 1 - wc->pi;
		if ((rc = kick(wc, n, k.dt, vel, df->acc_np, vel2, err)) ||
		    (rc = dfsph_solve(wc, &k, n, vel2, 0, &run->iterations, err)) ||
		    (rc = THAW_CL_LAUNCH(wc->cl, wc->kern[K_DF_ADVANCE], n, err, THAW_CL_ARG(k),
					 THAW_CL_ARG(n), THAW_CL_ARG(wc->pos[wc->pi]),
					 THAW_CL_ARG(vel2), THAW_CL_ARG(df->acc),
					 THAW_CL_ARG(wc->pos[pj]), THAW_CL_ARG(vel2))))
			return rc;
		wc->pi = pj;
		dt_prev = k.dt;
		left -= k.dt;
		run->time += k.dt;
		run->steps++;
	}
	run->dt_prev = dt_prev;
	return THAW_OK;
}

enum thaw_status water_cl_finish(struct thaw_water_cl *wc, struct thaw_error *err)
{
	return finish(wc, err);
}

const struct thaw_water_k *water_cl_base(const struct thaw_water_cl *wc)
{
	return &wc->base;
}

static enum thaw_status read_uint(struct thaw_water_cl *wc, cl_mem m, size_t index, cl_uint *out,
				  struct thaw_error *err)
{
	cl_int rc = clEnqueueReadBuffer(thaw_cl_queue(wc->cl), m, CL_TRUE, index * 4, 4, out, 0,
					NULL, NULL);
	return thaw_cl_check(rc, "clEnqueueReadBuffer (water count)", err);
}

/* The CL path's parts of water_step: be is the struct thaw_water_cl. */
static enum thaw_status cl_virtual(void *be, const struct thaw_water_k *k, uint32_t *counter,
				   struct thaw_error *err)
{
	struct thaw_water_cl *wc = be;
	cl_uint n = wc->shadow.count;
	enum thaw_status rc;
	if ((rc = fill_uint(wc, wc->counter, n, 1, err)) || (rc = virtual_water(wc, k, err)) ||
	    (rc = read_uint(wc, wc->counter, 0, &n, err)))
		return rc;
	*counter = n;
	return THAW_OK;
}

static enum thaw_status cl_sph(void *be, const struct thaw_water_k *k, int substeps,
			       struct water_timing *t, struct thaw_error *err)
{
	return water_cl_sph(be, k, substeps, t, err);
}

static enum thaw_status cl_coast(void *be, const struct thaw_water_k *k, uint32_t slots,
				 float remaining, int max_rounds, struct thaw_water_stats *st,
				 struct thaw_error *err)
{
	return coast(be, k, slots, remaining, max_rounds, st, err);
}

/* The spheres the tracer draws, and the live count from the last sort's
 * grand total (none ran without substeps). */
static enum thaw_status cl_settle(void *be, const struct thaw_water_k *k, uint32_t slots,
				  int substeps, uint32_t *live, struct thaw_error *err)
{
	struct thaw_water_cl *wc = be;
	cl_uint n = slots, count = slots;
	enum thaw_status rc;
	if ((rc = THAW_CL_LAUNCH(wc->cl, wc->kern[K_SPHERES], n, err, THAW_CL_ARG(*k),
				 THAW_CL_ARG(n), THAW_CL_ARG(wc->pos[wc->pi]),
				 THAW_CL_ARG(wc->pvq[wc->qi]), THAW_CL_ARG(wc->spheres))) ||
	    ((substeps || wc->df.sorted) &&
	     (rc = read_uint(wc, wc->cell_start, k->nbuckets, &count, err))))
		return rc;
	*live = count;
	return THAW_OK;
}

static enum thaw_status cl_dfsph(void *be, const struct thaw_water_k *k, float dt, int max_steps,
				 struct water_dfsph_run *run, struct thaw_error *err)
{
	return water_cl_dfsph(be, k, dt, max_steps, run, err);
}

static const struct water_ops cl_ops = {cl_virtual, cl_sph, cl_coast, cl_settle, cl_dfsph, 0};

enum thaw_status thaw_water_cl_step(struct thaw_water_cl *wc, float dt,
				    struct thaw_water_stats *stats, struct thaw_error *err)
{
	if (!wc || !(dt >= 0.0f) || !isfinite(dt))
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, NULL,
				      "water: need a context and a finite dt >= 0 (got %g s)", dt);
	return water_step(&cl_ops, wc, &wc->shadow, &wc->base, dt, stats, err);
}

enum thaw_status thaw_water_cl_read(struct thaw_water_cl *wc, struct thaw_water *w,
				    struct thaw_error *err)
{
	if (!wc || !w || w->capacity != wc->shadow.capacity ||
	    w->ice_count != wc->shadow.ice_count || w->params.solver != wc->shadow.params.solver)
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, NULL,
				      "water: the host state does not match the device's");
	cl_command_queue q = thaw_cl_queue(wc->cl);
	size_t n = wc->shadow.count, ni = w->ice_count;
	struct {
		cl_mem m;
		size_t size;
		void *host;
	} r[] = {
		{wc->pos[wc->pi], n * 12, w->pos},
		{wc->vel[wc->pi], n * 12, w->vel},
		{wc->pvq[wc->qi], n * 4, w->vq},
		{wc->ptag[wc->qi], n * 4, w->work->tag},
		{wc->ice_vq, ni * 4, w->ice_vq},
		{wc->ice_carry, ni * 4, w->ice_carry},
		/* the next call's births look up free spots in the last sort's
		 * grid: a resumed run needs it (src/water/water_state.c) */
		{wc->cell_start, (size_t)water_grid_slots(&wc->base) * 4, w->work->cell_start},
		/* DFSPH's warm starts (pi dt^2, pi_v dt), which a state file
		 * keeps */
		{wc->df.pi, wc->df.pi ? n * 4 : 0, w->work->pi},
		{wc->df.pi_v, wc->df.pi_v ? n * 4 : 0, w->work->pi_v},
	};
	size_t nr = sizeof(r) / sizeof(r[0]);
	for (size_t i = 0; i < nr; i++) {
		if (!r[i].size)
			continue;
		cl_int rc = clEnqueueReadBuffer(q, r[i].m, CL_FALSE, 0, r[i].size, r[i].host, 0,
						NULL, NULL);
		if (rc != CL_SUCCESS) {
			clFinish(q);
			return thaw_cl_check(rc, "clEnqueueReadBuffer (water)", err);
		}
	}
	enum thaw_status rc = finish(wc, err);
	if (rc)
		return rc;
	w->count = wc->shadow.count;
	w->calls = wc->shadow.calls;
	w->grid_fit = wc->shadow.grid_fit;
	w->dfsph_dt = wc->shadow.dfsph_dt;
	return THAW_OK;
}

cl_mem thaw_water_cl_spheres(const struct thaw_water_cl *wc, uint32_t *count)
{
	if (count)
		*count = wc->shadow.count;
	return wc->spheres;
}
