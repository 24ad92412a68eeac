/*
 * thermal_cl_step.c — one call of the OpenCL path: enqueue every step
 * without a finish, and (with totals) tally and read back once.
 */
#include <stdlib.h>
#include <string.h>

#include "thermal_cl_priv.h"

/* Stencil, carry, air sums and photon counts for a call of `steps`. */
static enum thaw_status prepare(struct thaw_thermal_cl *tc, int steps, int snapshot,
				struct thaw_error *err)
{
	cl_command_queue q = thaw_cl_queue(tc->cl);
	const struct thermal_plan *plan = &tc->plan;
	size_t n = tc->count, slots = (size_t)steps * plan->source_count;
	const cl_uint zero = 0;
	cl_int rc = CL_SUCCESS;
	size_t obytes = (size_t)plan->offset_count * sizeof(plan->offs[0]);
	if (plan->offset_count != tc->offs_count || memcmp(tc->offs, plan->offs, obytes)) {
		/* Blocking: rare, and tc->offs must outlive the copy. */
		memcpy(tc->offs, plan->offs, obytes);
		tc->offs_count = plan->offset_count;
		if (obytes)
			rc = clEnqueueWriteBuffer(q, tc->scratch[THERMAL_S_OFFSETS], CL_TRUE, 0,
						  obytes, tc->offs, 0, NULL, NULL);
		if (rc != CL_SUCCESS)
			return thaw_cl_check(rc, "clEnqueueWriteBuffer (stencil)", err);
	}
	if (slots > tc->counts_cap || !tc->counts) {
		size_t cap = slots > 64 ? slots + slots / 2 : 64;
		uint32_t *h = realloc(tc->host_counts, cap * sizeof(*h));
		if (!h)
			return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL,
					      "out of memory");
		tc->host_counts = h;
		if (tc->counts)
			clReleaseMemObject(tc->counts);
		tc->counts = clCreateBuffer(thaw_cl_context(tc->cl), CL_MEM_READ_WRITE,
					    cap * sizeof(cl_uint), NULL, &rc);
		if (rc != CL_SUCCESS) {
			tc->counts = NULL;
			tc->counts_cap = 0;
			return thaw_cl_check(rc, "clCreateBuffer (photon counts)", err);
		}
		tc->counts_cap = cap;
	}
	rc = clEnqueueFillBuffer(q, tc->scratch[THERMAL_S_CARRY], &zero, sizeof(zero), 0,
				 n * sizeof(float), 0, NULL, NULL);
	if (rc == CL_SUCCESS)
		rc = clEnqueueFillBuffer(q, tc->scratch[THERMAL_S_AIR], &zero, sizeof(zero), 0,
					 2 * tc->groups * sizeof(float), 0, NULL, NULL);
	/* Every area of Eq. 3.3 is worked out in the call's first gather, as
	 * in the C twin, so the two paths agree for any split into calls. */
	const cl_uchar one = 1;
	if (rc == CL_SUCCESS)
		rc = clEnqueueFillBuffer(q, tc->scratch[THERMAL_S_DIRTY], &one, sizeof(one), 0, n,
					 0, NULL, NULL);
	if (rc == CL_SUCCESS && slots)
		rc = clEnqueueFillBuffer(q, tc->counts, &zero, sizeof(zero), 0,
					 slots * sizeof(cl_uint), 0, NULL, NULL);
	if (rc != CL_SUCCESS)
		return thaw_cl_check(rc, "clEnqueueFillBuffer (call state)", err);
	if (!snapshot)
		return THAW_OK;
	const struct {
		cl_mem from, to;
		size_t size;
	} c[] = {
		{tc->buf.temperature, tc->scratch[THERMAL_S_T0], n * sizeof(float)},
		{tc->buf.latent, tc->scratch[THERMAL_S_E0], n * sizeof(float)},
		{tc->buf.alive, tc->scratch[THERMAL_S_ALIVE0], n},
	};
	for (size_t i = 0; i < 3 && rc == CL_SUCCESS; i++)
		rc = clEnqueueCopyBuffer(q, c[i].from, c[i].to, 0, 0, c[i].size, 0, NULL, NULL);
	return thaw_cl_check(rc, "clEnqueueCopyBuffer (snapshot)", err);
}

/* Eqs. 3.5-3.7 for step `step` (slot st of the call).  Each launch lists
 * its arguments in the kernel's parameter order in cl/thermal.cl. */
static enum thaw_status photons(struct thaw_thermal_cl *tc, unsigned step, int st,
				struct thaw_error *err)
{
	const struct thermal_plan *plan = &tc->plan;
	const struct thaw_ice_buffers *b = &tc->buf;
	cl_mem *sc = tc->scratch;
	enum thaw_status rc = THAW_OK;
	for (int s = 0; s < plan->source_count && !rc; s++) {
		struct thaw_photon_source src = plan->src[s].k;
		cl_uint np = plan->src[s].photons, slot = (cl_uint)(st * plan->source_count + s);
		src.key = thermal_photon_key(plan, s, step);
		rc = THAW_CL_LAUNCH(tc->cl, tc->kern[THERMAL_K_PHOTONS], np, err, THAW_CL_ARG(np),
				    THAW_CL_ARG(src), THAW_CL_ARG(plan->grid), THAW_CL_ARG(b->cell),
				    THAW_CL_ARG(b->alive), THAW_CL_ARG(sc[THERMAL_S_HITS]),
				    THAW_CL_ARG(tc->counts), THAW_CL_ARG(slot));
		if (!rc)
			rc = THAW_CL_LAUNCH(tc->cl, tc->kern[THERMAL_K_DEPOSIT], tc->count, err,
					    THAW_CL_ARG(tc->count), THAW_CL_ARG(plan->src[s].e_p),
					    THAW_CL_ARG(sc[THERMAL_S_HITS]),
					    THAW_CL_ARG(sc[THERMAL_S_PHOTON]));
	}
	return rc;
}

/* Eqs. 3.1-3.3 and the phase change: one substep. */
static enum thaw_status substep(struct thaw_thermal_cl *tc, struct thaw_error *err)
{
	const struct thaw_ice_buffers *b = &tc->buf;
	cl_mem *s = tc->scratch;
	const struct thaw_thermal_k *k = &tc->plan.k;
	enum thaw_status rc = THAW_CL_LAUNCH(
		tc->cl, tc->kern[THERMAL_K_GATHER], tc->count, err, THAW_CL_ARG(tc->count),
		THAW_CL_ARG(*k), THAW_CL_ARG(s[THERMAL_S_OFFSETS]), THAW_CL_ARG(b->ijk),
		THAW_CL_ARG(b->cell), THAW_CL_ARG(b->nbr), THAW_CL_ARG(b->temperature),
		THAW_CL_ARG(b->latent), THAW_CL_ARG(b->alive), THAW_CL_ARG(s[THERMAL_S_PHOTON]),
		THAW_CL_ARG(s[THERMAL_S_AREA]), THAW_CL_ARG(s[THERMAL_S_DIRTY]),
		THAW_CL_ARG(s[THERMAL_S_Q]), THAW_CL_ARG(s[THERMAL_S_AIR]));
	if (rc)
		return rc;
	return THAW_CL_LAUNCH(tc->cl, tc->kern[THERMAL_K_APPLY], tc->count, err,
			      THAW_CL_ARG(tc->count), THAW_CL_ARG(*k), THAW_CL_ARG(s[THERMAL_S_Q]),
			      THAW_CL_ARG(s[THERMAL_S_CARRY]), THAW_CL_ARG(b->temperature),
			      THAW_CL_ARG(b->latent), THAW_CL_ARG(b->water), THAW_CL_ARG(b->alive),
			      THAW_CL_ARG(b->ijk), THAW_CL_ARG(b->cell),
			      THAW_CL_ARG(s[THERMAL_S_DIRTY]));
}

static enum thaw_status tally(struct thaw_thermal_cl *tc, int steps,
			      struct thaw_thermal_totals *totals, struct thaw_error *err)
{
	cl_command_queue q = thaw_cl_queue(tc->cl);
	const struct thermal_plan *plan = &tc->plan;
	size_t slots = (size_t)steps * plan->source_count;
	const struct thaw_ice_buffers *b = &tc->buf;
	cl_mem *s = tc->scratch;
	enum thaw_status st = THAW_CL_LAUNCH(
		tc->cl, tc->kern[THERMAL_K_TALLY], tc->count, err, THAW_CL_ARG(tc->count),
		THAW_CL_ARG(plan->k), THAW_CL_ARG(s[THERMAL_S_T0]), THAW_CL_ARG(s[THERMAL_S_E0]),
		THAW_CL_ARG(s[THERMAL_S_ALIVE0]), THAW_CL_ARG(b->temperature),
		THAW_CL_ARG(b->latent), THAW_CL_ARG(b->water), THAW_CL_ARG(b->alive),
		THAW_CL_ARG(s[THERMAL_S_CARRY]), THAW_CL_ARG(s[THERMAL_S_PARTIAL]));
	if (st)
		return st;
	const struct {
		cl_mem m;
		size_t size;
		void *host;
	} r[] = {
		{tc->counts, slots * sizeof(cl_uint), tc->host_counts},
		{tc->scratch[THERMAL_S_AIR], 2 * tc->groups * sizeof(float), tc->host_air},
		{tc->scratch[THERMAL_S_PARTIAL], tc->groups * sizeof(*tc->host_partial),
		 tc->host_partial},
	};
	for (size_t i = 0; i < 3; i++) {
		if (!r[i].size)
			continue;
		/* Only the last read blocks; the in-order queue does the rest. */
		cl_int rc = clEnqueueReadBuffer(q, r[i].m, i == 2 ? CL_TRUE : CL_FALSE, 0,
						r[i].size, r[i].host, 0, NULL, NULL);
		if (rc != CL_SUCCESS) {
			clFinish(q);
			return thaw_cl_check(rc, "clEnqueueReadBuffer (tally)", err);
		}
	}
	double air = 0.0, heat = 0.0, water = 0.0, residual = 0.0;
	uint32_t removed = 0;
	uint64_t absorbed[THAW_SCENE_MAX_SOURCES] = {0};
	for (size_t g = 0; g < tc->groups; g++) {
		air += (double)tc->host_air[2 * g] + tc->host_air[2 * g + 1];
		heat += tc->host_partial[g].heat;
		water += tc->host_partial[g].water;
		residual += tc->host_partial[g].residual;
		removed += tc->host_partial[g].removed;
	}
	for (size_t i = 0; i < slots; i++)
		absorbed[i % plan->source_count] += tc->host_counts[i];
	thermal_totals_add(totals, plan, steps, air, heat, residual, water, removed, absorbed);
	return THAW_OK;
}

enum thaw_status thaw_thermal_cl_step(struct thaw_thermal_cl *tc,
				      const struct thaw_thermal_params *p, int steps,
				      struct thaw_thermal_totals *totals, struct thaw_error *err)
{
	if (!tc || !p || steps < 0)
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, NULL,
				      "thermal: need a context, params and steps >= 0 (got %d)",
				      steps);
	enum thaw_status rc = thermal_plan(&tc->mat, p, &tc->plan, err);
	if (rc)
		return rc;
	if (steps == 0 || tc->count == 0) {
		if (totals)
			thermal_totals_add(totals, &tc->plan, steps, 0.0, 0.0, 0.0, 0.0, 0,
					   (const uint64_t[THAW_SCENE_MAX_SOURCES]){0});
		return THAW_OK;
	}
	if ((rc = prepare(tc, steps, totals != NULL, err)))
		return rc;
	for (int st = 0; st < steps; st++) {
		/* In-order queue: each kernel sees all of the one before. */
		if ((rc = photons(tc, tc->plan.first_step + (unsigned)st, st, err)))
			return rc;
		for (int sub = 0; sub < tc->plan.substeps; sub++)
			if ((rc = substep(tc, err)))
				return rc;
	}
	if ((rc = THAW_CL_LAUNCH(tc->cl, tc->kern[THERMAL_K_NEIGHBOURS], tc->count, err,
				 THAW_CL_ARG(tc->count), THAW_CL_ARG(tc->buf.nbr),
				 THAW_CL_ARG(tc->buf.alive))))
		return rc;
	return totals ? tally(tc, steps, totals, err) : THAW_OK;
}
