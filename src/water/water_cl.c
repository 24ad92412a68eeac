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
	cl_mem coast_counter;	   /* THAW_WATER_COAST_MOVES, _COASTED */
	struct thaw_cl_scan *scan; /* of cell_start */
	struct thaw_water shadow;  /* params and counters; no arrays */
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
	cl_mem *m[] = {&wc->key,     &wc->sorted,	&wc->cell_start, &wc->fill,
		       &wc->density, &wc->prho2,	&wc->counter,	 &wc->spheres,
		       &wc->ice_vq,  &wc->ice_carry,	&wc->ice_delta,	 &wc->ice_flags,
		       &wc->claim,   &wc->coast_counter};
	for (size_t i = 0; i < sizeof(m) / sizeof(m[0]); i++)
		release(m[i]);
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
		{8, NULL, &wc->coast_counter},
	};
	enum thaw_status rc;
	for (size_t i = 0; i < sizeof(b) / sizeof(b[0]); i++)
		if ((rc = buffer(wc, b[i].size, b[i].host, b[i].out, err)))
			return rc;
	return thaw_cl_scan_create(wc->cl, nc, &wc->scan, err);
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
	/* DFSPH runs on the C twin only so far (docs/water.md, DFSPH) */
	if (w->params.solver == THAW_WATER_DFSPH)
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, "solver",
				      "water: solver dfsph has no OpenCL path yet; run the "
				      "physics on the C twins (--device ref)");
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
	if ((rc = make_buffers(wc, w, err)))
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
 * Coasting (shared/water_coast.h) on n slots: rounds of the sort and one
 * water_coast pass, the clocks in the density/prho2 buffers (free after the
 * substeps).  Whether a round moved anything is on the device, so each round
 * ends in one blocking read of the two counters; enqueuing all
 * the rounds blind instead would cost 64 sorts a call where one round
 * finds nothing to move.
 */
static enum thaw_status coast(struct thaw_water_cl *wc, const struct thaw_water_k *k, cl_uint n,
			      float remaining, int max_rounds, struct thaw_water_stats *st,
			      struct thaw_error *err)
{
	cl_command_queue q = thaw_cl_queue(wc->cl);
	cl_mem clock[2] = {wc->density, wc->prho2};
	int ci = 0;
	float start = -remaining;
	cl_int cr = clEnqueueFillBuffer(q, clock[0], &start, sizeof(start), 0, (size_t)n * 4, 0,
					NULL, NULL);
	enum thaw_status rc = thaw_cl_check(cr, "clEnqueueFillBuffer (water clock)", err);
	if (rc || (rc = fill_uint(wc, wc->coast_counter, 0, 2, err)))
		return rc;
	const struct thaw_ice_buffers *b = &wc->ib;
	cl_uint counter[2] = {0, 0}, moves = 0;
	int rounds = 0;
	while (rounds < max_rounds) {
		if ((rc = sort_particles(wc, k, n, err)))
			return rc;
		rounds++;
		int pj = 1 - wc->pi;
		if ((rc = THAW_CL_LAUNCH(wc->cl, wc->kern[K_COAST], n, err, THAW_CL_ARG(*k),
					 THAW_CL_ARG(wc->pos[wc->pi]), THAW_CL_ARG(wc->vel[wc->pi]),
					 THAW_CL_ARG(wc->cell_start), THAW_CL_ARG(wc->sorted),
					 THAW_CL_ARG(b->cell), THAW_CL_ARG(b->alive),
					 THAW_CL_ARG(clock[ci]), THAW_CL_ARG(clock[1 - ci]),
					 THAW_CL_ARG(wc->pos[pj]), THAW_CL_ARG(wc->vel[pj]),
					 THAW_CL_ARG(wc->coast_counter))))
			return rc;
		wc->pi = pj;
		ci = 1 - ci;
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
	    (substeps && (rc = read_uint(wc, wc->cell_start, k->nbuckets, &count, err))))
		return rc;
	*live = count;
	return THAW_OK;
}

static const struct water_ops cl_ops = {cl_virtual, cl_sph, cl_coast, cl_settle, NULL, 0};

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
	if (!wc || !w || w->capacity != wc->shadow.capacity || w->ice_count != wc->shadow.ice_count)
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
	return THAW_OK;
}

cl_mem thaw_water_cl_spheres(const struct thaw_water_cl *wc, uint32_t *count)
{
	if (count)
		*count = wc->shadow.count;
	return wc->spheres;
}
