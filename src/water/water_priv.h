/*
 * water_priv.h — what the C twin and the CL path of the water stage share:
 * one setup function for the kernel constants, so the two cannot drift,
 * and the hooks the benchmark times them by.
 */
#ifndef THAW_WATER_PRIV_H
#define THAW_WATER_PRIV_H

#include "thaw/water.h"

#include "shared/water_coast.h"
#include "shared/water_dfsph.h"
#include "shared/water_sph.h"
#include "shared/water_virtual.h"

/* The lattice and material of the ice, copied at create. */
struct water_lattice {
	int32_t dims[3];
	float origin[3];
	float h;
	uint32_t count;
	int32_t lowest_row;  /* lowest lattice row holding a particle */
	int32_t highest_row; /* highest one: a drop falls from below its top */
	float v_d;	     /* m^3, thaw_thermal_melt_volume */
};

/* Scratch of the C twin: the second copy of the particle arrays (the sort
 * gathers into it), the grid, and the per-ice-slot flags and deltas. */
struct thaw_water_work {
	float *pos2, *vel2;
	uint32_t *vq2, *tag, *tag2, *key, *sorted, *cell_start, *fill;
	float *density, *prho2; /* after the substeps: the coasting clocks */
	int32_t *delta;
	uint8_t *flags;
	uint32_t *claim; /* birth spots (thaw_water_birth_slot) */
	uint32_t claim_n;
	/* DFSPH only (NULL with WCSPH): the alpha factor, neighbour counts,
	 * accelerations (pressure, non-pressure), the two solves' pi (between
	 * steps: pi dt^2 and pi_v dt, the warm start, in the last sort's
	 * order), the sources, the errors (summed in THAW_WATER_DFSPH_CHUNK
	 * partials) and the sort's scratch for the warm starts. */
	float *factor, *acc, *acc_np, *pi, *pi_v, *src, *err, *gather;
	uint32_t *nbrs;
	/* DFSPH's neighbour lists (thaw_water_dfsph_density): stride entries
	 * a slot, list_n of them used; j, me, mh per entry; B, B + S_b per
	 * slot */
	uint32_t stride, list_slots, *list_n, *lj;
	float *lme, *lmh, *lb;
	struct water_lattice lat;
	struct thaw_water_k base; /* everything but the per-call fields */
};

/* Resolve the params into w (params, quantum, nd, dx, radius, dt_max) and
 * the call-independent constants into *k.  lat may describe no ice. */
enum thaw_status water_setup(const struct water_lattice *lat, const struct thaw_water_params *p,
			     struct thaw_water *w, struct thaw_water_k *k, struct thaw_error *err);

/* The per-call part of k: call counter, particle count, transfer fraction
 * for dt, and the substep.  *substeps gets the number of substeps. */
void water_setup_call(struct thaw_water_k *k, const struct thaw_water *w, float dt, int *substeps);

struct water_lattice water_lattice_of(const struct thaw_ice *ice);

/*
 * The neighbour grid's table for n particles: B = 2n rounded up to a power
 * of two (at least WATER_MIN_BUCKETS) buckets, a hash of the cell mapping
 * into them, so a sort, and so a substep, costs O(n) whatever the domain's
 * size; but a slot per grid cell (no collisions, no filter, the plain
 * grid's results bit for bit) where the domain has at most
 * WATER_GRID_SLACK B cells, which costs at most that factor more.  A call
 * sizes it once, after the virtual water (water_step; w->grid_fit is the n
 * the last sort's table was sized for, which the next call's drip pass
 * reads).
 */
#define WATER_MIN_BUCKET_BITS 10
#define WATER_MIN_BUCKETS     (1u << WATER_MIN_BUCKET_BITS)
#define WATER_GRID_SLACK      8u
void water_grid_fit(struct thaw_water_k *k, uint32_t n);

/* Entries of cell_start to allocate: the table at the capacity, plus the
 * gone particles' bucket and the grand total. */
uint32_t water_grid_slots(const struct thaw_water_k *base);

/* Slots of the claim array for a lattice (1 without ice). */
uint32_t water_claim_count(const struct water_lattice *lat);

/* Seconds of the call a drop may coast: dt less the SPH time `sph` when
 * the substeps were capped, else 0 (n substeps of dt/n cover dt); 0 with
 * THAW_WATER_NO_COAST. */
float water_coast_time(const struct thaw_water *w, double sph, float dt);

/* Coasting rounds a call may run: max_coast_rounds, but no more than the
 * call's SPH substeps (at least 1).  A round is a sort and a light pass,
 * cheaper than a substep, so coasting at most doubles a call's cost. */
int water_coast_rounds(const struct thaw_water *w, int substeps);

/* Timings of the parts of an SPH substep, for the benchmark. */
struct water_timing {
	double neighbour_ms, sph_ms;
	int substeps;
};

/*
 * The parts of a water call, one table per path (water_ref.c, water_cl.c);
 * water_step runs them in the one order.  be is the path's state.
 *   virtual_water  thesis 3.4 on the ice; *counter: the particle slots
 *                  asked for (created or refused), from w->count
 *   sph            `substeps` substeps of k->dt, timing each part into t
 *                  when t is given (t is given only when `timed`)
 *   coast          free drops on the first `slots` slots, for `remaining` s
 *   settle         after the substeps and coasting: *live, the slots left
 *                  once the gone are dropped (the path's last sort's count)
 */
/* What a call's DFSPH steps did: dt_prev in (the last step, 0 = none
 * yet) and out; steps, the time they covered, the Jacobi iterations. */
struct water_dfsph_run {
	float dt_prev;
	int steps, iterations, iterations_v;
	double time;
};

/* DFSPH's step for a call: CFL on the measured speed, within [the
 * call's time left / max_steps, dt_hi = w->dt_max] (water_dfsph_dt). */
float water_dfsph_dt(const struct thaw_water *w, float v2max, double left, int steps_left);

struct water_ops {
	enum thaw_status (*virtual_water)(void *be, const struct thaw_water_k *k, uint32_t *counter,
					  struct thaw_error *err);
	enum thaw_status (*sph)(void *be, const struct thaw_water_k *k, int substeps,
				struct water_timing *t, struct thaw_error *err);
	enum thaw_status (*coast)(void *be, const struct thaw_water_k *k, uint32_t slots,
				  float remaining, int max_rounds, struct thaw_water_stats *st,
				  struct thaw_error *err);
	enum thaw_status (*settle)(void *be, const struct thaw_water_k *k, uint32_t slots,
				   int substeps, uint32_t *live, struct thaw_error *err);
	/* DFSPH in place of sph: steps of the flow's CFL until dt is covered
	 * or max_steps (then coasting, as for capped substeps) */
	enum thaw_status (*dfsph)(void *be, const struct thaw_water_k *k, float dt, int max_steps,
				  struct water_dfsph_run *run, struct thaw_error *err);
	int timed; /* sph keeps per-part times (the C twin: they cost nothing) */
};

/* One water call of dt on w (the path's counters: the host state, or the
 * CL path's shadow) with the constants base. */
enum thaw_status water_step(const struct water_ops *ops, void *be, struct thaw_water *w,
			    const struct thaw_water_k *base, float dt,
			    struct thaw_water_stats *stats, struct thaw_error *err);

/* The C twin's passes on every core (water_par.c): fn(ctx, begin, end)
 * for disjoint ranges covering [0, n), on the pool's threads; each element
 * must write only its own slots, so the results do not depend on the
 * split. */
typedef void (*water_par_fn)(void *ctx, uint32_t begin, uint32_t end);
void water_par(uint32_t n, water_par_fn fn, void *ctx);

/* C twin: `substeps` SPH substeps of k.dt on w's particles (no virtual
 * water), timing each part into t (may be NULL). */
void water_ref_sph(struct thaw_water *w, const struct thaw_ice *ice, const struct thaw_water_k *k,
		   int substeps, struct water_timing *t);

/* C twin: one counting sort of w's particles into grid order (water_keys
 * .. water_reorder); wk->sorted keeps the permutation. */
void water_ref_sort(struct thaw_water *w, const struct thaw_water_k *k);

/* C twin: a call's DFSPH steps (water_dfsph.c); THAW_ERR_NOMEM when the
 * neighbour lists outgrow memory. */
enum thaw_status water_ref_dfsph(struct thaw_water *w, const struct thaw_ice *ice,
				 const struct thaw_water_k *k, float dt, int max_steps,
				 struct water_dfsph_run *run, struct thaw_error *err);

/* DFSPH's neighbour lists for slots particles of stride entries each
 * (the old ones are dropped: the next pass refills them); nonzero when
 * out of memory. */
int water_dfsph_lists_grow(struct thaw_water *w, uint32_t slots, uint32_t stride);

/* CL path: the same, with a clFinish after each part when t is given. */
enum thaw_status water_cl_sph(struct thaw_water_cl *wc, const struct thaw_water_k *k, int substeps,
			      struct water_timing *t, struct thaw_error *err);
const struct thaw_water_k *water_cl_base(const struct thaw_water_cl *wc);

/* CL path: a call's DFSPH steps, water_ref_dfsph's on the device. */
enum thaw_status water_cl_dfsph(struct thaw_water_cl *wc, const struct thaw_water_k *k, float dt,
				int max_steps, struct water_dfsph_run *run, struct thaw_error *err);

/* CL path: wait for everything enqueued (the benchmark's clock). */
enum thaw_status water_cl_finish(struct thaw_water_cl *wc, struct thaw_error *err);

#endif
