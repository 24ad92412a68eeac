/*
 * shared/water_coast.h — coasting free drops and clusters (docs/water.md,
 * "Coasting free clusters").  When a call's SPH budget runs out before its
 * dt (slow motion), the time left is spent on water that touches neither
 * live ice nor a wall: a lone drop, or a cluster of drops (a falling clump,
 * a column), a connected component of the particles within the reach
 * R + 2 s_min of each other.  Such a cluster feels gravity and its own
 * internal forces, which sum to zero (SPH's pairwise terms are equal and
 * opposite), so its centre of mass falls ballistically; coasting moves the
 * cluster as one, its internal motion frozen, which for a lone drop is
 * exact away from the walls.
 *
 * The labelling is made once a call, after the first round's sort: a
 * particle within wall_r0 of a wall or R + s_min of live ice is anchored
 * (label 0), any other starts as its own cluster (its slot + 1), and link
 * passes give each connected component its least label, so a cluster
 * joined to an anchored particle is anchored.  Clusters cannot merge or
 * split during the call (they keep R apart, below, and move rigidly), so
 * the labels, and each cluster's mass-weighted mean velocity (integer sums,
 * the same in any order), hold for all its rounds.
 *
 * The time is spent in rounds, each a fresh sort of the neighbour grid and
 * three passes.  In a round a cluster moves at most
 * s = min over its members of min(R/2, (d_w - R)/2, d_i - R), d_w the
 * distance to the nearest particle of another cluster and d_i to the
 * nearest live ice centre.  Two clusters each move at most half their gap
 * beyond R, so a pair that is R or more apart stays so, and a pair closer
 * than R + 2 s_min is one cluster.  Ice does not move during a call, so a
 * cluster may close the whole of its gap to it.
 *
 * A cluster stops coasting when a member reaches a wall's contact
 * distance wall_r0, not the wall itself: there SPH's contact force starts
 * from zero, where handing SPH a drop at zero gap would give it the full
 * contact acceleration c^2 / (10 r0), a new splash.  From there SPH takes
 * it, next call.
 *
 * Each particle carries a clock of the call's time it has left, in the
 * scratch the density pass uses (free after the substeps), gathered
 * through the sort's permutation with the labels.  A clock below zero
 * means "not coasted yet" (its magnitude is the time left), so the pass
 * can count distinct coasting drops without another array.  A cluster's
 * members all take the same steps, so their clocks agree.
 *
 * Only + - * / sqrt, comparisons and integer atomics (adds, minima of
 * non-negative floats' bits), no contraction: both paths agree bit for bit
 * (docs/water.md, "C and OpenCL agree bit for bit").
 */
#ifndef THAW_CL_SHARED_WATER_COAST_H
#define THAW_CL_SHARED_WATER_COAST_H

#include "shared/water_sph.h"

/*
 * The shortest step a drop coasts, as a fraction of R.  Two drops flying at
 * each other halve their gap beyond R each round, so without a floor they
 * would use every round and never meet (Zeno); with it, they stop within
 * 2 s_min of R after log2((R/2) / s_min) = 4 rounds more, and SPH brings
 * them together next call.
 */
#define THAW_WATER_COAST_MIN_STEP 0.03125f

/* Slots of the coast counter: coasting moves summed over the rounds (the
 * host stops when a round adds none), distinct drops that coasted, labels
 * a link pass changed, particles free to coast (label > 0). */
#define THAW_WATER_COAST_MOVES	  0
#define THAW_WATER_COAST_COASTED  1
#define THAW_WATER_COAST_CHANGED  2
#define THAW_WATER_COAST_FREE	  3
#define THAW_WATER_COAST_COUNTERS 4

/* Link passes a call may run before the labels are taken as they are: an
 * unfinished labelling only splits a cluster, and two parts of one cluster
 * are closer than the reach, so neither moves (conservative). */
#define THAW_WATER_COAST_LINK_MAX 64

/* Per cluster (indexed by label - 1): members, then the weight and the
 * three momentum components as 64-bit sums in two uints each (low, high):
 * integer sums, the same in any order.  The round's two minima (bits of
 * non-negative floats, which order as their bits do) are in another
 * buffer, THAW_WATER_COAST_ROUND a cluster: the step s, the wall time. */
#define THAW_WATER_COAST_SUMS  9
#define THAW_WATER_COAST_ROUND 2

/* Velocity fixed point for the momentum sums: 2^-20 m/s, exact in float
 * scaling (speeds are below v_cap, far under 2^11 m/s). */
#define THAW_WATER_COAST_VSCALE 1048576.0f

#ifdef __OPENCL_VERSION__
#define THAW_WATER_COAST_UADD(p, v) atomic_add((p), (v))
THAW_KFN thaw_u32 thaw_water_coast_bits(float f)
{
	return as_uint(f);
}
THAW_KFN float thaw_water_coast_float(thaw_u32 u)
{
	return as_float(u);
}
#else
static inline thaw_u32 thaw_water_coast_uadd(thaw_u32 *p, thaw_u32 v)
{
	thaw_u32 old = *p;
	*p = old + v;
	return old;
}
#define THAW_WATER_COAST_UADD(p, v) thaw_water_coast_uadd((p), (v))
static inline thaw_u32 thaw_water_coast_bits(float f)
{
	union {
		float f;
		thaw_u32 u;
	} b = {f};
	return b.u;
}
static inline float thaw_water_coast_float(thaw_u32 u)
{
	union {
		thaw_u32 u;
		float f;
	} b = {u};
	return b.f;
}
#endif

/* A 64-bit add into two uints (low, high) with 32-bit atomics: the low
 * word's carry goes into the high one.  Sums mod 2^64, so two's complement
 * values add as they should, in any order. */
THAW_KFN void thaw_water_coast_add64(THAW_GLOBAL thaw_u32 *p, thaw_u64 v)
{
	thaw_u32 lo = (thaw_u32)v, hi = (thaw_u32)(v >> 32);
	thaw_u32 old = THAW_WATER_COAST_UADD(p, lo);
	THAW_WATER_COAST_UADD(p + 1, hi + (thaw_u32)(old + lo < old));
}

THAW_KFN thaw_water_i64 thaw_water_coast_get64(const THAW_GLOBAL thaw_u32 *p)
{
	return (thaw_water_i64)((thaw_u64)p[0] | ((thaw_u64)p[1] << 32));
}

/* The reach of a cluster: two free particles closer than R + 2 s_min are
 * one cluster (a closer pair could not coast apart, below). */
THAW_KFN float thaw_water_coast_reach(const struct thaw_water_k *k)
{
	return k->radius + 2.0f * THAW_WATER_COAST_MIN_STEP * k->radius;
}

/*
 * Squared distance from particle i (at x, of cluster label) to the nearest
 * water particle of another cluster (any other label, anchored ones'
 * label 0 included), over the grid's 5x5x5 cells around x (cell edge R, so
 * every particle within 2R), capped at (2R)^2.  Returns early with the
 * first one closer than sqrt(stop2): that cluster cannot coast, whatever
 * the nearest.  A minimum does not depend on the order of the visits, so
 * the result (and which early return happens) is the same in both paths.
 */
THAW_KFN float thaw_water_coast_water2(const struct thaw_water_k *k, thaw_f3 xi, thaw_u32 label,
				       float stop2, const THAW_GLOBAL float *pos,
				       const THAW_GLOBAL thaw_u32 *labels,
				       const THAW_GLOBAL thaw_u32 *cell_start)
{
	float best = 4.0f * k->radius2;
	struct thaw_water_cells it = thaw_water_cells_around(k, xi, 2);
	for (thaw_i32 c; (c = thaw_water_cells_next(k, xi, best, &it)) >= 0;) {
		for (thaw_u32 j = cell_start[c]; j < cell_start[c + 1]; j++) {
			if (labels[j] == label)
				continue;
			thaw_f3 d = thaw_f3_sub(thaw_f3_load(pos, j), xi);
			float r2 = thaw_f3_dot(d, d);
			if (r2 < best) {
				best = r2;
				if (best < stop2)
					return best;
			}
		}
	}
	return best;
}

/* Squared distance from x to the nearest live ice centre within 2R,
 * through the lattice as SPH finds the ice (thaw_water_ice_range_r with 2R),
 * capped at (2R)^2; early return below stop2 as above. */
THAW_KFN float thaw_water_coast_ice2(const struct thaw_water_k *k, thaw_f3 xi, float stop2,
				     const THAW_GLOBAL thaw_i32 *cell,
				     const THAW_GLOBAL thaw_water_u8 *alive)
{
	float best = 4.0f * k->radius2;
	if (!k->ice_count)
		return best;
	struct thaw_water_ices it = thaw_water_ices_around(k, xi, 2.0f * k->radius);
	for (thaw_f3 d; thaw_water_ices_next(k, cell, alive, xi, &it, &d);) {
		float r2 = thaw_f3_dot(d, d);
		if (r2 < best) {
			best = r2;
			if (best < stop2)
				return best;
		}
	}
	return best;
}

/*
 * First time t > 0 at which a coordinate moving at speed v with
 * acceleration -g reaches the low plane, lo_gap below it, or the high
 * plane, hi_gap above it (both gaps > 0); infinity if neither within the
 * parabola.  The roots are written so that no two nearly equal terms are
 * subtracted (v <= 0 for the low plane, v > 0 for the high one).
 */
THAW_KFN float thaw_water_coast_plane(float v, float g, float lo_gap, float hi_gap)
{
	float t = THAW_INFINITY;
	float dl = sqrtf(v * v + 2.0f * g * lo_gap);
	if (v <= 0.0f) {
		float den = dl - v;
		if (den > 0.0f)
			t = 2.0f * lo_gap / den;
	} else if (g > 0.0f) {
		/* up first, then down to the low plane */
		t = (v + dl) / g;
	}
	if (v > 0.0f) {
		float disc = v * v - 2.0f * g * hi_gap;
		if (disc >= 0.0f)
			t = fminf(t, 2.0f * hi_gap / (v + sqrtf(disc)));
	}
	return t;
}

/*
 * The call's labelling, after the first round's sort (grid order).  A
 * particle is anchored (label 0) when it is within wall_r0 of a wall
 * (resting, sliding: SPH's) or within R + s_min of a live ice centre; any
 * other starts as its own cluster, label i + 1.  Counts the free ones.
 */
THAW_KFN thaw_u32 thaw_water_coast_anchor(const struct thaw_water_k *k, thaw_u32 i,
					  const THAW_GLOBAL float *pos,
					  const THAW_GLOBAL thaw_i32 *cell,
					  const THAW_GLOBAL thaw_water_u8 *alive,
					  THAW_GLOBAL thaw_u32 *counter)
{
	thaw_f3 xi = thaw_f3_load(pos, i);
	float p[3] = {xi.x, xi.y, xi.z};
	for (int a = 0; a < 3; a++)
		if (!(p[a] > k->bmin[a] + k->wall_r0 && p[a] < k->bmax[a] - k->wall_r0))
			return 0;
	/* live ice within ri, looked for within ri only (the lattice cells
	 * of 2R would be some five times as many) */
	float ri = k->radius + THAW_WATER_COAST_MIN_STEP * k->radius;
	if (k->ice_count) {
		struct thaw_water_ices it = thaw_water_ices_around(k, xi, ri);
		for (thaw_f3 d; thaw_water_ices_next(k, cell, alive, xi, &it, &d);)
			if (thaw_f3_dot(d, d) < ri * ri)
				return 0;
	}
	THAW_WATER_ATOMIC_INC(&counter[THAW_WATER_COAST_FREE]);
	return i + 1;
}

/*
 * One link pass (Jacobi: labels_in is not written during it): the least
 * label over i and the particles within the reach, then one jump to the
 * label that label's own particle holds.  Labels only fall, always to a
 * label of the same connected component (an anchored particle's 0
 * included), so the passes end at each component's least label whatever
 * their order; both paths run the same passes.  Counts the changes.
 */
THAW_KFN thaw_u32 thaw_water_coast_link(const struct thaw_water_k *k, thaw_u32 i,
					const THAW_GLOBAL float *pos,
					const THAW_GLOBAL thaw_u32 *labels,
					const THAW_GLOBAL thaw_u32 *cell_start,
					THAW_GLOBAL thaw_u32 *counter)
{
	thaw_u32 l0 = labels[i], l = l0;
	if (!l)
		return 0;
	thaw_f3 xi = thaw_f3_load(pos, i);
	float ra = thaw_water_coast_reach(k), ra2 = ra * ra;
	struct thaw_water_cells it = thaw_water_cells_around(k, xi, 2);
	for (thaw_i32 c; l && (c = thaw_water_cells_next(k, xi, ra2, &it)) >= 0;) {
		for (thaw_u32 j = cell_start[c]; j < cell_start[c + 1]; j++) {
			thaw_f3 d = thaw_f3_sub(thaw_f3_load(pos, j), xi);
			if (labels[j] < l && thaw_f3_dot(d, d) < ra2)
				l = labels[j];
		}
	}
	if (l && labels[l - 1] < l)
		l = labels[l - 1];
	if (l != l0)
		THAW_WATER_ATOMIC_INC(&counter[THAW_WATER_COAST_CHANGED]);
	return l;
}

/* A cluster's weight for particle i: its volume in units of 2^12 quanta
 * (a drop holds 2^20 to 2^21), rounded up, so no member weighs nothing. */
THAW_KFN thaw_u32 thaw_water_coast_weight(const THAW_GLOBAL thaw_u32 *vq, thaw_u32 i)
{
	return (vq[i] >> 12) + 1u;
}

/* Particle i's share of its cluster's sums (count, weight, momentum). */
THAW_KFN void thaw_water_coast_sum(thaw_u32 i, const THAW_GLOBAL thaw_u32 *labels,
				   const THAW_GLOBAL float *vel, const THAW_GLOBAL thaw_u32 *vq,
				   THAW_GLOBAL thaw_u32 *sums)
{
	thaw_u32 l = labels[i];
	if (!l)
		return;
	THAW_GLOBAL thaw_u32 *s = sums + (thaw_u64)THAW_WATER_COAST_SUMS * (l - 1);
	thaw_u32 wgt = thaw_water_coast_weight(vq, i);
	THAW_WATER_COAST_UADD(&s[0], 1u);
	thaw_water_coast_add64(s + 1, (thaw_u64)wgt);
	for (int a = 0; a < 3; a++) {
		float v = vel[3 * i + a] * THAW_WATER_COAST_VSCALE;
		v = fminf(fmaxf(v, -2.0e9f), 2.0e9f);
		thaw_water_i64 m = (thaw_water_i64)wgt * (thaw_water_i64)(thaw_i32)v;
		thaw_water_coast_add64(s + 3 + 2 * a, (thaw_u64)m);
	}
}

/*
 * The velocity particle i's cluster coasts with, `elapsed` seconds into its
 * coasting: a lone drop's own (vi); a cluster's, its mass-weighted mean at
 * the call's labelling less g elapsed (every member feels the same g, and
 * SPH's internal forces, which coasting leaves out, sum to zero), capped
 * at v_cap.  The same inputs in every member, so the same result.
 */
THAW_KFN thaw_f3 thaw_water_coast_velocity(const struct thaw_water_k *k,
					   const THAW_GLOBAL thaw_u32 *s, thaw_f3 vi, float elapsed)
{
	if (s[0] == 1u)
		return vi;
	float wsum = (float)thaw_water_coast_get64(s + 1);
	float u[3];
	for (int a = 0; a < 3; a++)
		u[a] = (float)thaw_water_coast_get64(s + 3 + 2 * a) / wsum *
		       (1.0f / THAW_WATER_COAST_VSCALE);
	thaw_f3 v = thaw_f3_make(u[0], u[1] - k->gravity * elapsed, u[2]);
	float v2 = thaw_f3_dot(v, v);
	if (v2 > k->v_cap * k->v_cap)
		v = thaw_f3_scale(v, k->v_cap / sqrtf(v2));
	return v;
}

/*
 * Round pass 1 for particle i (grid order, after the round's sort and the
 * follow): the cluster's step s is the least over its members of
 * min(R/2, (d_w - R)/2, d_i - R), d_w to the nearest particle of another
 * cluster, d_i to the nearest live ice centre; a member closer than
 * R + 2 s_min to another cluster or R + s_min to ice, or in wall contact,
 * makes it 0 (the cluster does not move this round).  Into round[0] as a
 * minimum of float bits.
 */
THAW_KFN void
thaw_water_coast_bound(const struct thaw_water_k *k, thaw_u32 i, float clock,
		       const THAW_GLOBAL float *pos, const THAW_GLOBAL thaw_u32 *labels,
		       const THAW_GLOBAL thaw_u32 *cell_start, const THAW_GLOBAL thaw_i32 *cell,
		       const THAW_GLOBAL thaw_water_u8 *alive, THAW_GLOBAL thaw_u32 *round)
{
	thaw_u32 l = labels[i];
	if (!l || !(fabsf(clock) > 0.0f))
		return;
	THAW_GLOBAL thaw_u32 *r = round + THAW_WATER_COAST_ROUND * (l - 1);
	thaw_f3 xi = thaw_f3_load(pos, i);
	float p[3] = {xi.x, xi.y, xi.z};
	for (int a = 0; a < 3; a++) {
		/* in contact with a wall already: SPH's */
		if (!(p[a] > k->bmin[a] + k->wall_r0 && p[a] < k->bmax[a] - k->wall_r0)) {
			THAW_WATER_ATOMIC_MIN(&r[0], 0u);
			return;
		}
	}
	float smin = THAW_WATER_COAST_MIN_STEP * k->radius;
	float rw = k->radius + 2.0f * smin, ri = k->radius + smin;
	float s = 0.0f;
	float dw2 = thaw_water_coast_water2(k, xi, l, rw * rw, pos, labels, cell_start);
	if (!(dw2 < rw * rw)) {
		float di2 = thaw_water_coast_ice2(k, xi, ri * ri, cell, alive);
		if (!(di2 < ri * ri))
			s = fminf(0.5f * k->radius,
				  fminf(0.5f * (sqrtf(dw2) - k->radius), sqrtf(di2) - k->radius));
	}
	if (!(s >= smin))
		s = 0.0f;
	THAW_WATER_ATOMIC_MIN(&r[0], thaw_water_coast_bits(s));
}

/* The round's step for a cluster that moves: tau = min(time left, the
 * time to travel s), the travel bounded by |V| t + g t^2 / 2 (so
 * t = 2 s / (|V| + sqrt(V^2 + 2 g s))). */
THAW_KFN float thaw_water_coast_tau(const struct thaw_water_k *k, float s, thaw_f3 v, float left)
{
	float sp = sqrtf(thaw_f3_dot(v, v));
	float den = sp + sqrtf(sp * sp + 2.0f * k->gravity * s);
	return den > 0.0f ? fminf(left, 2.0f * s / den) : left;
}

/* The first time member x, moving with its cluster at v, reaches a wall's
 * contact plane, and the axis (*hit). */
THAW_KFN float thaw_water_coast_wall_time(const struct thaw_water_k *k, thaw_f3 x, thaw_f3 v,
					  int *hit)
{
	float p[3] = {x.x, x.y, x.z}, u[3] = {v.x, v.y, v.z};
	float tw = THAW_INFINITY;
	*hit = -1;
	for (int a = 0; a < 3; a++) {
		float lo = k->bmin[a] + k->wall_r0, hi = k->bmax[a] - k->wall_r0;
		float t = thaw_water_coast_plane(u[a], a == 1 ? k->gravity : 0.0f, p[a] - lo,
						 hi - p[a]);
		if (t < tw) {
			tw = t;
			*hit = a;
		}
	}
	return tw;
}

/* Round pass 2: the cluster's first wall time is the least of its
 * members', into round[1] (a minimum of float bits). */
THAW_KFN void thaw_water_coast_wall(const struct thaw_water_k *k, thaw_u32 i, float clock,
				    float remaining, const THAW_GLOBAL float *pos,
				    const THAW_GLOBAL float *vel,
				    const THAW_GLOBAL thaw_u32 *labels,
				    const THAW_GLOBAL thaw_u32 *sums, THAW_GLOBAL thaw_u32 *round)
{
	thaw_u32 l = labels[i];
	if (!l || !(fabsf(clock) > 0.0f))
		return;
	THAW_GLOBAL thaw_u32 *r = round + THAW_WATER_COAST_ROUND * (l - 1);
	float s = thaw_water_coast_float(r[0]);
	if (!(s >= THAW_WATER_COAST_MIN_STEP * k->radius))
		return;
	float left = fabsf(clock);
	thaw_f3 v = thaw_water_coast_velocity(k, sums + (thaw_u64)THAW_WATER_COAST_SUMS * (l - 1),
					      thaw_f3_load(vel, i), remaining - left);
	int hit;
	float tw = thaw_water_coast_wall_time(k, thaw_f3_load(pos, i), v, &hit);
	if (tw < THAW_INFINITY)
		THAW_WATER_ATOMIC_MIN(&r[1], thaw_water_coast_bits(tw));
}

/*
 * Round pass 3 for particle i: its cluster moves as one, every member by
 * the same V tau - g tau^2 / 2 (its internal motion frozen), for
 * tau = min(time left, the time to travel s, the cluster's first wall
 * time).  A cluster that reaches a wall's contact plane stops coasting for
 * the call (clock 0); the member that reached it sits on it exactly.  A
 * member's own velocity changes by -g tau (capped at v_cap, as in
 * thaw_water_force).  Writes position and velocity, moved or not, to the
 * out arrays and returns the new clock; a moving member counts once in
 * counter[THAW_WATER_COAST_MOVES], and in [THAW_WATER_COAST_COASTED] the
 * first time.  A lone drop (a cluster of one) moves as it always did.
 */
THAW_KFN float thaw_water_coast(const struct thaw_water_k *k, thaw_u32 i, float clock,
				float remaining, const THAW_GLOBAL float *pos,
				const THAW_GLOBAL float *vel, const THAW_GLOBAL thaw_u32 *labels,
				const THAW_GLOBAL thaw_u32 *sums, const THAW_GLOBAL thaw_u32 *round,
				THAW_GLOBAL float *pos_out, THAW_GLOBAL float *vel_out,
				THAW_GLOBAL thaw_u32 *counter)
{
	thaw_f3 xi = thaw_f3_load(pos, i), vi = thaw_f3_load(vel, i);
	thaw_f3_store(pos_out, i, xi);
	thaw_f3_store(vel_out, i, vi);
	thaw_u32 l = labels[i];
	float left = fabsf(clock);
	if (!l || !(left > 0.0f))
		return clock;
	const THAW_GLOBAL thaw_u32 *r = round + THAW_WATER_COAST_ROUND * (l - 1);
	float s = thaw_water_coast_float(r[0]);
	if (!(s >= THAW_WATER_COAST_MIN_STEP * k->radius))
		return clock;
	float g = k->gravity;
	thaw_f3 v = thaw_water_coast_velocity(k, sums + (thaw_u64)THAW_WATER_COAST_SUMS * (l - 1),
					      vi, remaining - left);
	float tau = thaw_water_coast_tau(k, s, v, left);
	int hit;
	float mine = thaw_water_coast_wall_time(k, xi, v, &hit);
	float tw = thaw_water_coast_float(r[1]);
	int stop = tw <= tau;
	if (stop)
		tau = tw;
	if (!(stop && mine == tw))
		hit = -1;
	float p[3] = {xi.x, xi.y, xi.z}, u[3] = {v.x, v.y, v.z};
	float q[3] = {p[0] + tau * u[0], p[1] + tau * (u[1] - 0.5f * g * tau), p[2] + tau * u[2]};
	for (int a = 0; a < 3; a++) {
		float lo = k->bmin[a] + k->wall_r0, hi = k->bmax[a] - k->wall_r0;
		/* rounding must not leave a member past a contact plane; the
		 * one that reached it sits on it exactly */
		q[a] = fminf(fmaxf(q[a], lo), hi);
		if (a == hit)
			q[a] = q[a] - lo < hi - q[a] ? lo : hi;
	}
	thaw_f3 vn = thaw_f3_make(vi.x, vi.y - g * tau, vi.z);
	float v2 = thaw_f3_dot(vn, vn);
	if (v2 > k->v_cap * k->v_cap)
		vn = thaw_f3_scale(vn, k->v_cap / sqrtf(v2));
	thaw_f3_store(pos_out, i, thaw_f3_make(q[0], q[1], q[2]));
	thaw_f3_store(vel_out, i, vn);
	/* a cluster with no speed and no gravity has not moved: no count, so
	 * the rounds stop */
	float sp = sqrtf(thaw_f3_dot(v, v));
	if (tau * (sp + g * tau) > 0.0f) {
		THAW_WATER_ATOMIC_INC(&counter[THAW_WATER_COAST_MOVES]);
		if (clock < 0.0f)
			THAW_WATER_ATOMIC_INC(&counter[THAW_WATER_COAST_COASTED]);
	}
	return stop ? 0.0f : left - tau;
}

#endif
