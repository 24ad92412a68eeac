/*
 * water_ref.c — the C twin of cl/water.cl: the same per-element maths
 * (cl/shared/water_*.h) in the same order, on the host arrays.  Where a
 * kernel uses an atomic, this file adds in index order; integer adds give
 * the same sums either way, and the per-cell sort by tag removes the only
 * order the atomics could leave behind.
 */
#include <stdlib.h>
#include <string.h>

#include "water_priv.h"

static const uint8_t no_alive[1] = {0};
static const int32_t no_cell[1] = {-1};

/* Thesis 3.4 once per call; *counter gets the slots asked for (some may
 * be past the capacity: refused). */
static void virtual_water(struct thaw_water *w, struct thaw_ice *ice, const struct thaw_water_k *k,
			  uint32_t *counter_out)
{
	struct thaw_water_work *wk = w->work;
	uint32_t n = w->ice_count, counter = w->count;
	int32_t *vq = w->ice_vq, *delta = wk->delta;

	/* water_release: the thermal change in, removed particles' water on */
	for (uint32_t i = 0; i < n; i++) {
		thaw_water_ingest(k, i, ice->water, vq, w->ice_carry);
		int32_t pieces =
			thaw_water_release(k, i, ice->ijk, ice->cell, ice->alive, vq, delta);
		if (!pieces)
			continue;
		int32_t spots;
		uint32_t mask = thaw_water_release_free(k, i, ice->ijk, pieces, w->pos, w->vq,
							wk->cell_start, &spots);
		if (!spots)
			continue;
		thaw_water_release_pieces(k, i, ice->ijk, counter, pieces, mask, vq, w->pos, w->vel,
					  w->vq, wk->tag);
		counter += (uint32_t)spots;
	}
	/* water_absorb */
	if (!(k->flags & THAW_WATER_NO_TRANSFER))
		for (uint32_t p = 0; p < k->count0; p++)
			thaw_water_absorb(k, p, w->pos, w->vel, w->vq, ice->cell, ice->alive,
					  delta);
	/* water_apply */
	for (uint32_t i = 0; i < n; i++) {
		vq[i] += delta[i];
		delta[i] = 0;
	}
	/* water_transfer */
	memset(wk->flags, 0, n);
	if (!(k->flags & THAW_WATER_NO_TRANSFER))
		for (uint32_t i = 0; i < n; i++)
			wk->flags[i] = (uint8_t)thaw_water_transfer_particle(
				k, i, ice->ijk, ice->cell, ice->alive, vq, delta);
	/* water_claim: the lowest index takes each birth spot */
	memset(wk->claim, 0xff, wk->claim_n * sizeof(uint32_t));
	for (uint32_t i = 0; i < n; i++)
		thaw_water_drip_claim(k, i, vq[i] + delta[i], wk->flags[i], ice->ijk, ice->cell,
				      ice->alive, w->pos, w->vq, wk->cell_start, wk->claim);
	/* water_drip */
	for (uint32_t i = 0; i < n; i++) {
		int32_t q = vq[i] + delta[i];
		delta[i] = 0;
		thaw_f3 p, v;
		int f = thaw_water_drip_pick(k, i, q, wk->flags[i], ice->ijk, ice->cell, ice->alive,
					     w->pos, w->vq, wk->cell_start, &p, &v);
		if (f >= 0 &&
		    wk->claim[thaw_water_birth_slot(k, ice->ijk[3 * i], ice->ijk[3 * i + 1],
						    ice->ijk[3 * i + 2], f)] == i) {
			uint32_t s = counter++;
			if (s < k->capacity) {
				thaw_water_put_particle(s, p, v, (uint32_t)k->nd, k->count0 + i,
							w->pos, w->vel, w->vq, wk->tag);
				q -= k->nd;
			}
		}
		vq[i] = q;
		ice->water[i] = (float)q * k->quantum;
	}
	*counter_out = counter;
}

/* One counting sort of the particles into grid-cell order (gone ones
 * dropped), as water_keys .. water_reorder do it. */
void water_ref_sort(struct thaw_water *w, const struct thaw_water_k *k)
{
	struct thaw_water_work *wk = w->work;
	uint32_t n = w->count, nc = k->nbuckets;
	memset(wk->cell_start, 0, (nc + 2) * sizeof(uint32_t));
	for (uint32_t p = 0; p < n; p++) {
		wk->key[p] = thaw_water_key(k, p, w->pos, w->vq);
		wk->cell_start[wk->key[p]]++;
	}
	uint32_t sum = 0;
	for (uint32_t c = 0; c <= nc; c++) {
		uint32_t v = wk->cell_start[c];
		wk->cell_start[c] = sum;
		sum += v;
	}
	wk->cell_start[nc + 1] = sum;
	memset(wk->fill, 0, (nc + 1) * sizeof(uint32_t));
	for (uint32_t p = 0; p < n; p++) {
		uint32_t c = wk->key[p];
		wk->sorted[wk->cell_start[c] + wk->fill[c]++] = p;
	}
	for (uint32_t c = 0; c < nc; c++)
		thaw_water_sort_cell(wk->cell_start[c], wk->cell_start[c + 1], wk->sorted, wk->tag);
	uint32_t live = wk->cell_start[nc];
	for (uint32_t s = 0; s < live; s++) {
		uint32_t j = wk->sorted[s];
		thaw_f3_store(wk->pos2, s, thaw_f3_load(w->pos, j));
		thaw_f3_store(wk->vel2, s, thaw_f3_load(w->vel, j));
		wk->vq2[s] = w->vq[j];
		wk->tag2[s] = s;
	}
	float *f;
	uint32_t *u;
	f = w->pos, w->pos = wk->pos2, wk->pos2 = f;
	f = w->vel, w->vel = wk->vel2, wk->vel2 = f;
	u = w->vq, w->vq = wk->vq2, wk->vq2 = u;
	u = wk->tag, wk->tag = wk->tag2, wk->tag2 = u;
	w->count = live;
}

/* The longest WCSPH list kept: a particle of a pile-up with more
 * neighbours walks the grid (water at rest has about 58). */
#define WCSPH_MAX_STRIDE 512u

/* WCSPH's neighbour lists (thaw_water_density_list) for n particles:
 * list_n for every slot, lj for 1.25 n of stride entries (kept while they
 * fit).  Without the memory the lists are off (stride 0) and the force
 * walks the grid: the same bits either way. */
static void wcsph_lists(struct thaw_water *w, uint32_t n, uint32_t stride)
{
	struct thaw_water_work *wk = w->work;
	if (stride > WCSPH_MAX_STRIDE)
		stride = WCSPH_MAX_STRIDE;
	if (!wk->list_n && !(wk->list_n = calloc(w->capacity ? w->capacity : 1, sizeof(uint32_t))))
		return;
	if (n <= wk->list_slots && stride <= wk->stride)
		return;
	uint32_t slots = n + n / 4 < w->capacity ? n + n / 4 : w->capacity;
	if (slots < wk->list_slots)
		slots = wk->list_slots;
	free(wk->lj);
	wk->lj = malloc((size_t)slots * stride * sizeof(uint32_t));
	wk->stride = wk->lj ? stride : 0;
	wk->list_slots = wk->lj ? slots : 0;
}

/* One substep's passes over the particles, as water_par ranges. */
struct sph_pass {
	struct thaw_water *w;
	const struct thaw_water_k *k;
	const int32_t *cell;
	const uint8_t *alive;
	uint32_t stride;
};

static void density_range(void *ctx, uint32_t begin, uint32_t end)
{
	const struct sph_pass *c = ctx;
	struct thaw_water_work *wk = c->w->work;
	for (uint32_t i = begin; i < end; i++)
		thaw_water_density_list(c->k, i, c->w->pos, c->w->vq, wk->cell_start, c->cell,
					c->alive, wk->density, wk->prho2, c->stride, wk->list_n,
					wk->lj);
}

static void force_range(void *ctx, uint32_t begin, uint32_t end)
{
	const struct sph_pass *c = ctx;
	const struct thaw_water *w = c->w;
	struct thaw_water_work *wk = w->work;
	for (uint32_t i = begin; i < end; i++) {
		thaw_f3 acc = c->stride
				      ? thaw_water_force_acc_list(c->k, i, c->stride, wk->list_n,
								  wk->lj, w->pos, w->vel, w->vq,
								  wk->density, wk->prho2,
								  wk->cell_start, c->cell, c->alive)
				      : thaw_water_force_acc(c->k, i, w->pos, w->vel, w->vq,
							     wk->density, wk->prho2, wk->cell_start,
							     c->cell, c->alive);
		thaw_water_advance(c->k, i, thaw_f3_load(w->pos, i), thaw_f3_load(w->vel, i), acc,
				   wk->pos2, wk->vel2);
	}
}

void water_ref_sph(struct thaw_water *w, const struct thaw_ice *ice, const struct thaw_water_k *k,
		   int substeps, struct water_timing *t)
{
	struct thaw_water_work *wk = w->work;
	const int32_t *cell = ice && ice->count ? ice->cell : no_cell;
	const uint8_t *alive = ice && ice->count ? ice->alive : no_alive;
	/* DFSPH's lists are its own (a state of that solver running WCSPH
	 * substeps, as the benchmark does, walks the grid) */
	int lists = w->params.solver != THAW_WATER_DFSPH;
	for (int s = 0; s < substeps; s++) {
		double t0 = thaw_now_ms();
		water_ref_sort(w, k);
		double t1 = thaw_now_ms();
		uint32_t n = w->count;
		if (lists)
			wcsph_lists(w, n, wk->stride ? wk->stride : 64);
		struct sph_pass c = {w, k, cell, alive,
				     lists && n <= wk->list_slots ? wk->stride : 0};
		water_par(n, density_range, &c);
		water_par(n, force_range, &c);
		/* a list that did not fit walked the grid; the next substep's
		 * lists are long enough */
		uint32_t longest = 0;
		for (uint32_t i = 0; c.stride && i < n; i++)
			longest = longest > wk->list_n[i] ? longest : wk->list_n[i];
		if (longest > c.stride && c.stride && c.stride < WCSPH_MAX_STRIDE)
			wcsph_lists(w, n, longest + longest / 4);
		float *f;
		f = w->pos, w->pos = wk->pos2, wk->pos2 = f;
		f = w->vel, w->vel = wk->vel2, wk->vel2 = f;
		if (t) {
			t->neighbour_ms += t1 - t0;
			t->sph_ms += thaw_now_ms() - t1;
			t->substeps++;
		}
	}
}

/*
 * Coasting (shared/water_coast.h): rounds of a sort and the three passes,
 * until a round moves nothing or max_rounds.  The clocks start at
 * -remaining (not coasted yet) and, with the cluster labels, follow each
 * sort's permutation (sorted[]); the labels and the clusters' sums are
 * made once, after the first round's sort.
 */
static void coast(struct thaw_water *w, const struct thaw_ice *ice, const struct thaw_water_k *k,
		  float remaining, int max_rounds, struct thaw_water_stats *st)
{
	struct thaw_water_work *wk = w->work;
	const int32_t *cell = ice && ice->count ? ice->cell : no_cell;
	const uint8_t *alive = ice && ice->count ? ice->alive : no_alive;
	float *clock = wk->density, *clock2 = wk->prho2, *f;
	uint32_t slots = w->count, *u;
	uint32_t *label = malloc(((size_t)slots + 1) * sizeof(uint32_t));
	uint32_t *label2 = malloc(((size_t)slots + 1) * sizeof(uint32_t));
	uint32_t *sums = calloc((size_t)slots * THAW_WATER_COAST_SUMS + 1, sizeof(uint32_t));
	uint32_t *round = malloc(((size_t)slots * THAW_WATER_COAST_ROUND + 1) * sizeof(uint32_t));
	uint32_t counter[THAW_WATER_COAST_COUNTERS] = {0}, moves = 0;
	int rounds = 0;
	if (!label || !label2 || !sums || !round)
		goto out; /* no coasting: slow motion, as without it */
	for (uint32_t p = 0; p < slots; p++)
		clock[p] = -remaining;
	while (rounds < max_rounds) {
		water_ref_sort(w, k);
		rounds++;
		uint32_t n = w->count;
		for (uint32_t i = 0; i < n; i++) {
			clock2[i] = clock[wk->sorted[i]];
			label2[i] = rounds > 1 ? label[wk->sorted[i]] : 0;
		}
		f = clock, clock = clock2, clock2 = f;
		u = label, label = label2, label2 = u;
		if (rounds == 1) {
			for (uint32_t i = 0; i < n; i++)
				label[i] =
					thaw_water_coast_anchor(k, i, w->pos, cell, alive, counter);
			if (!counter[THAW_WATER_COAST_FREE])
				break;
			for (int it = 0; it < THAW_WATER_COAST_LINK_MAX; it++) {
				uint32_t changed = counter[THAW_WATER_COAST_CHANGED];
				for (uint32_t i = 0; i < n; i++)
					label2[i] = thaw_water_coast_link(k, i, w->pos, label,
									  wk->cell_start, counter);
				u = label, label = label2, label2 = u;
				if (counter[THAW_WATER_COAST_CHANGED] == changed)
					break;
			}
			for (uint32_t i = 0; i < n; i++)
				thaw_water_coast_sum(i, label, w->vel, w->vq, sums);
		}
		uint32_t inf = thaw_water_coast_bits(INFINITY);
		for (size_t j = 0; j < (size_t)n * THAW_WATER_COAST_ROUND; j++)
			round[j] = inf;
		for (uint32_t i = 0; i < n; i++)
			thaw_water_coast_bound(k, i, clock[i], w->pos, label, wk->cell_start, cell,
					       alive, round);
		for (uint32_t i = 0; i < n; i++)
			thaw_water_coast_wall(k, i, clock[i], remaining, w->pos, w->vel, label,
					      sums, round);
		for (uint32_t i = 0; i < n; i++)
			clock[i] =
				thaw_water_coast(k, i, clock[i], remaining, w->pos, w->vel, label,
						 sums, round, wk->pos2, wk->vel2, counter);
		f = w->pos, w->pos = wk->pos2, wk->pos2 = f;
		f = w->vel, w->vel = wk->vel2, wk->vel2 = f;
		if (counter[THAW_WATER_COAST_MOVES] == moves)
			break;
		moves = counter[THAW_WATER_COAST_MOVES];
	}
out:
	free(label);
	free(label2);
	free(sums);
	free(round);
	st->coasted = counter[THAW_WATER_COAST_COASTED];
	st->coast_rounds = rounds;
}

/* The C twin's parts of water_step: be is a struct ref. */
struct ref {
	struct thaw_ice *ice;
	struct thaw_water *w;
};

static enum thaw_status ref_virtual(void *be, const struct thaw_water_k *k, uint32_t *counter,
				    struct thaw_error *err)
{
	(void)err;
	struct ref *r = be;
	virtual_water(r->w, r->ice, k, counter);
	return THAW_OK;
}

static enum thaw_status ref_sph(void *be, const struct thaw_water_k *k, int substeps,
				struct water_timing *t, struct thaw_error *err)
{
	(void)err;
	struct ref *r = be;
	water_ref_sph(r->w, r->ice, k, substeps, t);
	return THAW_OK;
}

static enum thaw_status ref_coast(void *be, const struct thaw_water_k *k, uint32_t slots,
				  float remaining, int max_rounds, struct thaw_water_stats *st,
				  struct thaw_error *err)
{
	(void)err;
	(void)slots; /* w->count: the host knows what SPH absorbed */
	struct ref *r = be;
	coast(r->w, r->ice, k, remaining, max_rounds, st);
	return THAW_OK;
}

static enum thaw_status ref_settle(void *be, const struct thaw_water_k *k, uint32_t slots,
				   int substeps, uint32_t *live, struct thaw_error *err)
{
	(void)k, (void)slots, (void)substeps, (void)err;
	*live = ((struct ref *)be)->w->count; /* the sorts dropped the gone */
	return THAW_OK;
}

static enum thaw_status ref_dfsph(void *be, const struct thaw_water_k *k, float dt, int max_steps,
				  struct water_dfsph_run *run, struct thaw_error *err)
{
	struct ref *r = be;
	return water_ref_dfsph(r->w, r->ice, k, dt, max_steps, run, err);
}

static const struct water_ops ref_ops = {ref_virtual, ref_sph, ref_coast, ref_settle, ref_dfsph, 1};

enum thaw_status thaw_water_step_ref(struct thaw_ice *ice, struct thaw_water *w, float dt,
				     struct thaw_water_stats *stats, struct thaw_error *err)
{
	if (!w || !(dt >= 0.0f) || !isfinite(dt))
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, NULL,
				      "water: need a state and a finite dt >= 0 (got %g s)", dt);
	if (w->ice_count ? !ice || ice->count != w->ice_count : ice && ice->count)
		return thaw_error_set(
			err, THAW_ERR_RANGE, NULL, 0, 0, NULL,
			"water: the ice does not match the one the state was made for");
	struct ref r = {ice, w};
	return water_step(&ref_ops, &r, w, &w->work->base, dt, stats, err);
}
