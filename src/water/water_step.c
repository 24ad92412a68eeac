/*
 * water_step.c — the one sequence of a water call, for both paths: the
 * virtual water on the ice (thesis 3.4), the SPH substeps (3.5), the
 * coasting of free drops for the time the capped substeps leave over, and
 * the count of what is left.  water_ref.c and water_cl.c supply the parts
 * (struct water_ops); the order, the counters and the timings are here.
 */
#include "water_priv.h"

float water_coast_time(const struct thaw_water *w, double sph, float dt)
{
	if (w->params.flags & THAW_WATER_NO_COAST)
		return 0.0f;
	/* water_setup_call's rule: capped when n dt_max falls short of dt by
	 * more than its 1e-6; an uncapped call's n (dt/n) is dt up to one
	 * rounding, and coasting for that would be a round for nothing */
	return sph < (double)dt * (1.0 - 1e-6) ? (float)((double)dt - sph) : 0.0f;
}

int water_coast_rounds(const struct thaw_water *w, int substeps)
{
	int n = substeps > 1 ? substeps : 1;
	return n < w->params.max_coast_rounds ? n : w->params.max_coast_rounds;
}

enum thaw_status water_step(const struct water_ops *ops, void *be, struct thaw_water *w,
			    const struct thaw_water_k *base, float dt,
			    struct thaw_water_stats *stats, struct thaw_error *err)
{
	struct thaw_water_stats st = {0};
	struct thaw_water_k k = *base;
	int substeps;
	water_setup_call(&k, w, dt, &substeps);
	enum thaw_status rc;
	double dfsph_time = 0.0;
	if (dt > 0.0f) {
		double t0 = thaw_now_ms();
		uint32_t counter = w->count;
		if (w->ice_count && (rc = ops->virtual_water(be, &k, &counter, err)))
			return rc;
		uint32_t made = counter - w->count;
		w->count = counter < k.capacity ? counter : k.capacity;
		st.refused = counter - w->count;
		st.created = made - st.refused;
		/* The grid's table for this call's sorts, sized by the water:
		 * kept with no water, so the next drip pass reads the table the
		 * last sort wrote */
		if (w->count) {
			w->grid_fit = w->count;
			water_grid_fit(&k, w->grid_fit);
		}
		double t1 = thaw_now_ms();
		st.virtual_ms = t1 - t0;
		/* Coasting and the count run on the slots as they were before
		 * the substeps: what SPH absorbed is known only after a read. */
		uint32_t slots = w->count;
		struct water_timing t = {0};
		double sph = (double)substeps * k.dt;
		if (w->params.solver == THAW_WATER_DFSPH) {
			struct water_dfsph_run run = {.dt_prev = w->dfsph_dt};
			if ((rc = ops->dfsph(be, &k, dt, w->params.max_substeps, &run, err)))
				return rc;
			w->dfsph_dt = run.dt_prev;
			substeps = run.steps;
			sph = dfsph_time = run.time;
			st.iterations = run.iterations;
			st.iterations_v = run.iterations_v;
		} else if ((rc = ops->sph(be, &k, substeps, ops->timed ? &t : NULL, err))) {
			return rc;
		}
		float remaining = water_coast_time(w, sph, dt);
		if (remaining > 0.0f && slots) {
			double t2 = thaw_now_ms();
			if ((rc = ops->coast(be, &k, slots, remaining,
					     water_coast_rounds(w, substeps), &st, err)))
				return rc;
			st.coast_ms = thaw_now_ms() - t2;
		}
		uint32_t live = slots;
		if (slots && (rc = ops->settle(be, &k, slots, substeps, &live, err)))
			return rc;
		w->count = live;
		st.absorbed = slots - live;
		/* a path that does not block per part (t not kept) has the
		 * substeps' wall time in its first blocking read: coasting's
		 * or settle's; coast_ms then holds some of it */
		st.neighbour_ms = t.neighbour_ms;
		st.sph_ms = thaw_now_ms() - t1 - st.coast_ms - st.neighbour_ms;
		w->calls++;
	}
	st.particles = w->count;
	st.substeps = substeps;
	st.substep_dt = k.dt;
	st.sph_time = (float)(substeps * (double)k.dt);
	if (w->params.solver == THAW_WATER_DFSPH) {
		st.sph_time = (float)dfsph_time;
		st.substep_dt = substeps ? (float)(dfsph_time / substeps) : 0.0f;
	}
	if (stats)
		*stats = st;
	return THAW_OK;
}
