/*
 * shared/water_coast.h — coasting isolated drops (docs/water.md, "Coasting
 * isolated drops").  When a call's SPH budget runs out before its dt (slow
 * motion), the time left is spent on drops that have no water particle and
 * no live ice centre within the support R: such a drop feels only gravity
 * (and, within R/2 of a wall, its own mirror image, which coasting leaves
 * out), so moving it ballistically is exact away from the walls.
 *
 * The time is spent in rounds, each a fresh sort of the neighbour grid and
 * one pass of thaw_water_coast.  In a round a drop moves at most
 * s = min(R/2, (d_w - R)/2, d_i - R), d_w the distance to the nearest other
 * particle and d_i to the nearest live ice centre.  Two drops each move at
 * most half their gap beyond R, so a pair that is R or more apart stays so,
 * and a pair closer than R does not move at all (neither coasts).  Ice does
 * not move during a call, so a drop may close the whole of its gap to it.
 *
 * A drop stops coasting when it reaches a wall's contact distance wall_r0,
 * not the wall itself: there SPH's contact force starts from zero, where
 * handing SPH a drop at zero gap would give it the full contact
 * acceleration c^2 / (10 r0), a new splash.  From there SPH takes it, next
 * call.
 *
 * Each particle carries a clock of the call's time it has left, in the
 * scratch the density pass uses (free after the substeps), gathered
 * through the sort's permutation by the coast pass itself.  A clock below
 * zero means "not coasted yet" (its magnitude is the time left), so the
 * pass can count distinct coasting drops without another array.
 *
 * Only + - * / sqrt and comparisons, no contraction: both paths agree bit
 * for bit (docs/water.md, "C and OpenCL agree bit for bit").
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
 * host stops when a round adds none), and distinct drops that coasted. */
#define THAW_WATER_COAST_MOVES	 0
#define THAW_WATER_COAST_COASTED 1

/*
 * Squared distance from particle i (at x) to the nearest other water
 * particle, over the grid's 5x5x5 cells around x (cell edge R, so every
 * particle within 2R), capped at (2R)^2.  Returns early with the first one
 * closer than sqrt(stop2): that drop cannot coast, whatever the nearest.
 * A minimum does not depend on the order of the visits, so the result
 * (and which early return happens) is the same in both paths.
 */
THAW_KFN float thaw_water_coast_water2(const struct thaw_water_k *k, thaw_u32 i, thaw_f3 xi,
				       float stop2, const THAW_GLOBAL float *pos,
				       const THAW_GLOBAL thaw_u32 *cell_start)
{
	float best = 4.0f * k->radius2;
	struct thaw_water_cells it = thaw_water_cells_around(k, xi, 2);
	for (thaw_i32 c; (c = thaw_water_cells_next(k, xi, best, &it)) >= 0;) {
		for (thaw_u32 j = cell_start[c]; j < cell_start[c + 1]; j++) {
			if (j == i)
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
 * One coasting round for particle i (grid order, after the round's sort):
 * clock is its time left (negative: it has not coasted yet this call).
 * Writes its position and velocity, moved or not, to the out arrays (the
 * inputs are the neighbours' positions and must not change during the
 * pass); returns the new clock.  A drop that moves counts once in
 * counter[THAW_WATER_COAST_MOVES], and in [THAW_WATER_COAST_COASTED] the
 * first time.
 *
 * It moves when: it has time left, it is farther than wall_r0 from every
 * wall, and s (above) is at least THAW_WATER_COAST_MIN_STEP R.  It moves
 * for tau = min(time left, time to travel s), the travel bounded by
 * |v| t + g t^2 / 2 (so t = 2 s / (|v| + sqrt(v^2 + 2 g s))), or until it
 * reaches a wall's contact distance, where it stops coasting for the call
 * (clock 0) at exactly that distance, keeping its velocity.  The speed cap
 * of thaw_water_force applies, so SPH's CFL bound still holds.
 */
THAW_KFN float thaw_water_coast(const struct thaw_water_k *k, thaw_u32 i, float clock,
				const THAW_GLOBAL float *pos, const THAW_GLOBAL float *vel,
				const THAW_GLOBAL thaw_u32 *cell_start,
				const THAW_GLOBAL thaw_i32 *cell,
				const THAW_GLOBAL thaw_water_u8 *alive, THAW_GLOBAL float *pos_out,
				THAW_GLOBAL float *vel_out, THAW_GLOBAL thaw_u32 *counter)
{
	thaw_f3 xi = thaw_f3_load(pos, i), vi = thaw_f3_load(vel, i);
	thaw_f3_store(pos_out, i, xi);
	thaw_f3_store(vel_out, i, vi);
	float left = fabsf(clock);
	if (!(left > 0.0f))
		return clock;
	float p[3] = {xi.x, xi.y, xi.z}, u[3] = {vi.x, vi.y, vi.z}, lo[3], hi[3];
	for (int a = 0; a < 3; a++) {
		lo[a] = k->bmin[a] + k->wall_r0;
		hi[a] = k->bmax[a] - k->wall_r0;
		/* in contact with a wall already: SPH's */
		if (!(p[a] > lo[a] && p[a] < hi[a]))
			return clock;
	}
	float smin = THAW_WATER_COAST_MIN_STEP * k->radius;
	float rw = k->radius + 2.0f * smin, ri = k->radius + smin;
	float dw2 = thaw_water_coast_water2(k, i, xi, rw * rw, pos, cell_start);
	if (dw2 < rw * rw)
		return clock;
	float di2 = thaw_water_coast_ice2(k, xi, ri * ri, cell, alive);
	if (di2 < ri * ri)
		return clock;
	float s = fminf(0.5f * k->radius,
			fminf(0.5f * (sqrtf(dw2) - k->radius), sqrtf(di2) - k->radius));
	if (!(s >= smin))
		return clock;
	float g = k->gravity, sp = sqrtf(thaw_f3_dot(vi, vi));
	float den = sp + sqrtf(sp * sp + 2.0f * g * s);
	float tau = den > 0.0f ? fminf(left, 2.0f * s / den) : left;
	float tw = THAW_INFINITY;
	int hit = -1;
	for (int a = 0; a < 3; a++) {
		float t =
			thaw_water_coast_plane(u[a], a == 1 ? g : 0.0f, p[a] - lo[a], hi[a] - p[a]);
		if (t < tw) {
			tw = t;
			hit = a;
		}
	}
	if (tw <= tau)
		tau = tw;
	else
		hit = -1;
	float q[3] = {p[0] + tau * u[0], p[1] + tau * (u[1] - 0.5f * g * tau), p[2] + tau * u[2]};
	for (int a = 0; a < 3; a++) {
		/* rounding must not leave a drop past a contact plane; the one it
		 * reached it sits on exactly */
		q[a] = fminf(fmaxf(q[a], lo[a]), hi[a]);
		if (a == hit)
			q[a] = q[a] - lo[a] < hi[a] - q[a] ? lo[a] : hi[a];
	}
	thaw_f3 v = thaw_f3_make(u[0], u[1] - g * tau, u[2]);
	float v2 = thaw_f3_dot(v, v);
	if (v2 > k->v_cap * k->v_cap)
		v = thaw_f3_scale(v, k->v_cap / sqrtf(v2));
	thaw_f3_store(pos_out, i, thaw_f3_make(q[0], q[1], q[2]));
	thaw_f3_store(vel_out, i, v);
	/* a drop with no speed and no gravity has not moved: no count, so
	 * the rounds stop */
	if (tau * (sp + g * tau) > 0.0f) {
		THAW_WATER_ATOMIC_INC(&counter[THAW_WATER_COAST_MOVES]);
		if (clock < 0.0f)
			THAW_WATER_ATOMIC_INC(&counter[THAW_WATER_COAST_COASTED]);
	}
	return hit >= 0 ? 0.0f : left - tau;
}

#endif
