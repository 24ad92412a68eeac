/*
 * water_dfsph.c — DFSPH's steps for a water call (Bender & Koschier 2017,
 * Algorithm 1, in SPlisHSPlasH's order): sort, density and factor, the
 * divergence-free solve on the last step's velocities, the non-pressure
 * forces, the step from the flow's CFL, the constant-density solve, the
 * move.  The C twin is here; the step rule water_dfsph_dt is shared with
 * the CL path (water_cl.c), the per-particle maths with it through
 * cl/shared/water_dfsph.h.
 */
#include <string.h>

#include "water_priv.h"

static const uint8_t no_alive[1] = {0};
static const int32_t no_cell[1] = {-1};

float water_dfsph_dt(const struct thaw_water *w, float v2max, double left, int steps_left)
{
	/* [BK17] 4: dt <= lambda (R/2) / v_max, v_max after the non-pressure
	 * forces; dt_max (viscous, contact) above it */
	double dt = w->dt_max;
	if (v2max > 0.0f)
		dt = fmin(dt, w->params.cfl * 0.5 * w->radius / sqrt((double)v2max));
	/* the call's time left in whole steps of at most dt, so the last is
	 * not a sliver; past the budget, steps of dt (slow motion) */
	double n = ceil(left / dt * (1.0 - 1e-6));
	if (n < 1.0)
		n = 1.0;
	return (float)(n <= steps_left ? left / n : dt);
}

/* The reductions, in THAW_WATER_DFSPH_CHUNK partials summed in order
 * (the CL path sums the same partials). */
static float mean_error(struct thaw_water_work *wk, uint32_t n)
{
	uint32_t chunks = (n + THAW_WATER_DFSPH_CHUNK - 1) / THAW_WATER_DFSPH_CHUNK;
	float s = 0.0f;
	for (uint32_t c = 0; c < chunks; c++)
		s += thaw_water_dfsph_chunk_sum(c, n, wk->err);
	return n ? s / (float)n : 0.0f;
}

static float max_speed2(struct thaw_water *w, uint32_t n, float dt)
{
	uint32_t chunks = (n + THAW_WATER_DFSPH_CHUNK - 1) / THAW_WATER_DFSPH_CHUNK;
	float s = 0.0f;
	for (uint32_t c = 0; c < chunks; c++)
		s = fmaxf(s, thaw_water_dfsph_chunk_speed2(c, n, dt, w->vel, w->work->acc_np));
	return s;
}

/* The warm start follows the sort (sorted[s] is the slot s came from);
 * slots the sort freed are zeroed, so a particle born there starts cold. */
static void follow_sort(float *a, float *tmp, const uint32_t *sorted, uint32_t live,
			uint32_t before)
{
	for (uint32_t s = 0; s < live; s++)
		tmp[s] = a[sorted[s]];
	memcpy(a, tmp, live * sizeof(float));
	if (before > live)
		memset(a + live, 0, (before - live) * sizeof(float));
}

/* A step's passes over the particles, as water_par ranges (each writes
 * only its own particle's slots). */
struct df_pass {
	struct thaw_water *w;
	const struct thaw_water_k *k;
	const int32_t *cell;
	const uint8_t *alive;
	const float *vel; /* the velocities a solve works on */
	float *pi;
	int divergence;
};

static void density_range(void *ctx, uint32_t begin, uint32_t end)
{
	const struct df_pass *c = ctx;
	struct thaw_water *w = c->w;
	struct thaw_water_work *wk = w->work;
	for (uint32_t i = begin; i < end; i++)
		thaw_water_dfsph_density(c->k, i, w->pos, w->vq, wk->cell_start, c->cell, c->alive,
					 wk->stride, wk->density, wk->factor, wk->nbrs, wk->list_n,
					 wk->lj, wk->lme, wk->lmh, wk->lb);
}

static void source_range(void *ctx, uint32_t begin, uint32_t end)
{
	const struct df_pass *c = ctx;
	struct thaw_water_work *wk = c->w->work;
	for (uint32_t i = begin; i < end; i++)
		thaw_water_dfsph_source(c->k, i, c->divergence, wk->stride, c->vel, wk->density,
					wk->nbrs, wk->list_n, wk->lj, wk->lmh, wk->lb, wk->src,
					c->pi);
}

static void accel_range(void *ctx, uint32_t begin, uint32_t end)
{
	const struct df_pass *c = ctx;
	struct thaw_water_work *wk = c->w->work;
	for (uint32_t i = begin; i < end; i++)
		thaw_f3_store(wk->acc, i,
			      thaw_water_dfsph_list_accel(i, wk->stride, c->pi, wk->list_n, wk->lj,
							  wk->lme, wk->lb));
}

static void relax_range(void *ctx, uint32_t begin, uint32_t end)
{
	const struct df_pass *c = ctx;
	struct thaw_water_work *wk = c->w->work;
	for (uint32_t i = begin; i < end; i++)
		thaw_water_dfsph_relax(c->k, i, c->divergence, wk->stride, wk->acc, wk->src,
				       wk->factor, wk->nbrs, wk->list_n, wk->lj, wk->lmh, wk->lb,
				       c->pi, wk->err);
}

/* The non-pressure forces (prho2 all zero) from the density pass's lists. */
static void force_range(void *ctx, uint32_t begin, uint32_t end)
{
	const struct df_pass *c = ctx;
	struct thaw_water *w = c->w;
	struct thaw_water_work *wk = w->work;
	for (uint32_t i = begin; i < end; i++)
		thaw_f3_store(wk->acc_np, i,
			      thaw_water_force_acc_list(c->k, i, wk->stride, wk->list_n, wk->lj,
							w->pos, w->vel, w->vq, wk->density,
							wk->prho2, wk->cell_start, c->cell,
							c->alive));
}

/* Density, factors and neighbour lists ([BK17] Eq. 11); the lists'
 * stride grows to the longest list (once in a while: a pass again).
 * Returns nonzero when the longer lists do not fit in memory. */
static int density_lists(struct thaw_water *w, const struct thaw_water_k *k, const int32_t *cell,
			 const uint8_t *alive)
{
	struct thaw_water_work *wk = w->work;
	uint32_t n = w->count;
	if (n > wk->list_slots &&
	    water_dfsph_lists_grow(w, n + n / 4 < w->capacity ? n + n / 4 : w->capacity,
				   wk->stride))
		return 1;
	for (;;) {
		uint32_t S = wk->stride, longest = 0;
		struct df_pass c = {w, k, cell, alive, NULL, NULL, 0};
		water_par(n, density_range, &c);
		for (uint32_t i = 0; i < n; i++)
			longest = longest > wk->list_n[i] ? longest : wk->list_n[i];
		if (longest <= S)
			return 0;
		if (water_dfsph_lists_grow(w, wk->list_slots, longest + longest / 4))
			return 1;
	}
}

/* One solve ([BK17] Algorithm 2 with divergence, else 3) on velocities
 * vel; leaves the pressure accelerations of the final pi in wk->acc and
 * pi scale kept for the next step's warm start.  Returns the iterations. */
static int solve(struct thaw_water *w, const struct thaw_water_k *k, const int32_t *cell,
		 const uint8_t *alive, const float *vel, int divergence)
{
	struct thaw_water_work *wk = w->work;
	uint32_t n = w->count;
	float *pi = divergence ? wk->pi_v : wk->pi;
	float scale = divergence ? k->dt : k->dt * k->dt;
	float eta = divergence ? w->params.divergence_error * k->rho0 / k->dt
			       : w->params.density_error * k->rho0;
	struct df_pass c = {w, k, cell, alive, vel, pi, divergence};
	water_par(n, source_range, &c);
	int it = 0;
	float e;
	do {
		water_par(n, accel_range, &c);
		water_par(n, relax_range, &c);
		e = mean_error(wk, n);
		it++;
	} while ((it < THAW_WATER_DFSPH_MIN_ITERATIONS || e > eta) &&
		 it < w->params.max_iterations);
	/* every acceleration from the final pi before any pi is rescaled
	 * (one loop doing both read rescaled neighbours: the column sank) */
	water_par(n, accel_range, &c);
	for (uint32_t i = 0; i < n; i++)
		pi[i] *= scale;
	return it;
}

enum thaw_status water_ref_dfsph(struct thaw_water *w, const struct thaw_ice *ice,
				 const struct thaw_water_k *k0, float dt_call, int max_steps,
				 struct water_dfsph_run *run, struct thaw_error *err)
{
	struct thaw_water_work *wk = w->work;
	const int32_t *cell = ice && ice->count ? ice->cell : no_cell;
	const uint8_t *alive = ice && ice->count ? ice->alive : no_alive;
	struct thaw_water_k k = *k0;
	double left = dt_call;
	float dt_prev = run->dt_prev > 0.0f ? run->dt_prev : w->dt_max;
	while (left > 1e-6 * dt_call && run->steps < max_steps) {
		uint32_t before = w->count;
		water_ref_sort(w, &k);
		uint32_t n = w->count;
		follow_sort(wk->pi, wk->gather, wk->sorted, n, before);
		follow_sort(wk->pi_v, wk->gather, wk->sorted, n, before);
		if (!n) {
			run->time += left;
			break;
		}
		if (density_lists(w, &k, cell, alive))
			return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL,
					      "water: out of memory for DFSPH's neighbour lists "
					      "(%u particles, %u neighbours each)",
					      w->count, w->work->stride);
		/* the divergence-free solve, at the step the velocities came from */
		k.dt = dt_prev;
		run->iterations_v += solve(w, &k, cell, alive, w->vel, 1);
		for (uint32_t i = 0; i < n; i++)
			thaw_f3_store(w->vel, i,
				      thaw_f3_add(thaw_f3_load(w->vel, i),
						  thaw_f3_scale(thaw_f3_load(wk->acc, i), k.dt)));
		/* viscosity, Eq. 3.14, contact, gravity: WCSPH's with no pressure */
		memset(wk->prho2, 0, n * sizeof(float));
		water_par(n, force_range, &(struct df_pass){w, &k, cell, alive, NULL, NULL, 0});
		k.dt = water_dfsph_dt(w, max_speed2(w, n, dt_prev), left, max_steps - run->steps);
		for (uint32_t i = 0; i < n; i++)
			thaw_f3_store(
				wk->vel2, i,
				thaw_f3_add(thaw_f3_load(w->vel, i),
					    thaw_f3_scale(thaw_f3_load(wk->acc_np, i), k.dt)));
		run->iterations += solve(w, &k, cell, alive, wk->vel2, 0);
		for (uint32_t i = 0; i < n; i++)
			thaw_water_advance(&k, i, thaw_f3_load(w->pos, i),
					   thaw_f3_load(wk->vel2, i), thaw_f3_load(wk->acc, i),
					   wk->pos2, w->vel);

		float *f = w->pos;
		w->pos = wk->pos2, wk->pos2 = f;
		dt_prev = k.dt;
		left -= k.dt;
		run->time += k.dt;
		run->steps++;
	}
	run->dt_prev = dt_prev;
	return THAW_OK;
}
