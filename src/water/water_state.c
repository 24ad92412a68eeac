/*
 * water_state.c — the water stage's section of a state file (thaw/state.h).
 *
 * What a call reads from the calls before it: the particles (live slots:
 * a call writes a slot past count before anything reads it), their tags
 * (the order within a grid cell), the quanta and sub-quantum carry of each
 * ice slot, the counters (calls seeds the drips' spots, grid_fit sizes the
 * grid's table), and the neighbour grid of the last sort, which the next
 * call's release and drip passes read to find free birth spots.  The rest
 * of struct thaw_water_work is scratch a call writes before it reads:
 * delta and the flags end each call at zero, the claims are refilled, the
 * second copies, keys, permutation, densities and clocks are per sort or
 * per substep.  On the CL path thaw_water_cl_read brings the same arrays
 * to the host, and thaw_water_cl_create uploads them again.
 */
#include <math.h>

#include "thaw/state.h"
#include "water_priv.h"

/* A field added to the water state must be saved here, or said not to be
 * state (DFSPH: the marked place below). */
#if UINTPTR_MAX == UINT64_MAX
_Static_assert(sizeof(struct thaw_water) == 200,
	       "struct thaw_water changed: save the new field in water_state.c (and its layout)");
_Static_assert(sizeof(struct thaw_water_work) == 536,
	       "struct thaw_water_work changed: save what a call reads from the one before in "
	       "water_state.c (and its layout), or say there why it is scratch");
#endif

/* The grid's slots a state keeps: the last sort's table, which is the one
 * grid_fit sizes (water_step refits it before the sorts, and keeps it for
 * a call with no water). */
static uint32_t table_slots(const struct thaw_water *w)
{
	struct thaw_water_k k = w->work->base;
	water_grid_fit(&k, w->grid_fit);
	return k.nbuckets + 2;
}

/*
 * DFSPH (w->params.solver == THAW_WATER_DFSPH) also reads w->dfsph_dt (the
 * last step) and the warm starts wk->pi and wk->pi_v (count each, in the
 * last sort's order); its neighbour lists, factors and sources are per
 * step.  The solver comes first, so the reader needs no run to know
 * whether they follow.
 */

const char thaw_water_state_layout[] =
	"WAT1: u32 capacity, u32 ice_count, f32 quantum, i32 nd, u32 count, u32 calls, "
	"u32 grid_fit, u32 cell_slots, f32 pos[3 count], f32 vel[3 count], u32 vq[count], "
	"u32 tag[count], i32 ice_vq[ice_count], f32 ice_carry[ice_count], "
	"u32 cell_start[cell_slots], u32 solver, [DFSPH: f32 dfsph_dt, f32 pi[count], "
	"f32 pi_v[count]]";

void thaw_water_state_write(const struct thaw_water *w, struct thaw_state_out *o)
{
	const struct thaw_water_work *wk = w->work;
	size_t n = w->count, ni = w->ice_count;
	uint32_t slots = table_slots(w);
	thaw_state_put_u32(o, w->capacity);
	thaw_state_put_u32(o, w->ice_count);
	thaw_state_put_f32(o, w->quantum);
	thaw_state_put_u32(o, (uint32_t)w->nd);
	thaw_state_put_u32(o, w->count);
	thaw_state_put_u32(o, w->calls);
	thaw_state_put_u32(o, w->grid_fit);
	thaw_state_put_u32(o, slots);
	thaw_state_put_array(o, w->pos, 3 * n, 4);
	thaw_state_put_array(o, w->vel, 3 * n, 4);
	thaw_state_put_array(o, w->vq, n, 4);
	thaw_state_put_array(o, wk->tag, n, 4);
	thaw_state_put_array(o, w->ice_vq, ni, 4);
	thaw_state_put_array(o, w->ice_carry, ni, 4);
	thaw_state_put_array(o, wk->cell_start, slots, 4);
	thaw_state_put_u32(o, (uint32_t)w->params.solver);
	if (w->params.solver == THAW_WATER_DFSPH) {
		thaw_state_put_f32(o, w->dfsph_dt);
		thaw_state_put_array(o, wk->pi, n, 4);
		thaw_state_put_array(o, wk->pi_v, n, 4);
	}
}

void thaw_water_state_free(struct thaw_water_state *s)
{
	free(s->pos);
	free(s->vel);
	free(s->vq);
	free(s->tag);
	free(s->ice_vq);
	free(s->ice_carry);
	free(s->cell_start);
	free(s->pi);
	free(s->pi_v);
	s->pos = s->vel = s->ice_carry = s->pi = s->pi_v = NULL;
	s->vq = s->tag = s->cell_start = NULL;
	s->ice_vq = NULL;
}

static enum thaw_status bad(struct thaw_error *err, const char *file, const char *what)
{
	return thaw_error_set(err, THAW_ERR_SYNTAX, file, 0, 0, NULL,
			      "corrupted state: water section %s", what);
}

/* The limits water.c enforces at create (capacity, grid cells). */
#define STATE_MAX_CAPACITY (1u << 26)
#define STATE_MAX_SLOTS	   ((1u << 26) + 2)

enum thaw_status thaw_water_state_read(struct thaw_state_in *in, struct thaw_water_state *s,
				       const char *file, struct thaw_error *err)
{
	s->capacity = thaw_state_get_u32(in);
	s->ice_count = thaw_state_get_u32(in);
	s->quantum = thaw_state_get_f32(in);
	s->nd = (int32_t)thaw_state_get_u32(in);
	s->count = thaw_state_get_u32(in);
	s->calls = thaw_state_get_u32(in);
	s->grid_fit = thaw_state_get_u32(in);
	s->cell_slots = thaw_state_get_u32(in);
	size_t n = s->count, ni = s->ice_count, nc = s->cell_slots;
	if (in->truncated || s->capacity > STATE_MAX_CAPACITY || s->count > s->capacity ||
	    s->ice_count > THAW_VOXEL_MAX_CELLS || nc < 3 || nc > STATE_MAX_SLOTS)
		return bad(err, file, "is cut short or counts past the limits");
	if (!(s->quantum > 0.0f) || !isfinite(s->quantum) || s->nd < 1)
		return bad(err, file, "has no particle volume");
	/* 32 bytes a particle, 8 an ice slot, 4 a grid slot */
	if (!thaw_state_fits(in, (uint64_t)n * 32 + (uint64_t)ni * 8 + (uint64_t)nc * 4, 1))
		return bad(err, file, "is cut short");
	s->pos = malloc(n * 12 + 4);
	s->vel = malloc(n * 12 + 4);
	s->vq = malloc(n * 4 + 4);
	s->tag = malloc(n * 4 + 4);
	s->ice_vq = malloc(ni * 4 + 4);
	s->ice_carry = malloc(ni * 4 + 4);
	s->cell_start = malloc(nc * 4);
	if (!s->pos || !s->vel || !s->vq || !s->tag || !s->ice_vq || !s->ice_carry ||
	    !s->cell_start)
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
	thaw_state_get_array(in, s->pos, 3 * n, 4);
	thaw_state_get_array(in, s->vel, 3 * n, 4);
	thaw_state_get_array(in, s->vq, n, 4);
	thaw_state_get_array(in, s->tag, n, 4);
	thaw_state_get_array(in, s->ice_vq, ni, 4);
	thaw_state_get_array(in, s->ice_carry, ni, 4);
	thaw_state_get_array(in, s->cell_start, nc, 4);
	s->solver = thaw_state_get_u32(in);
	if (in->truncated || s->solver > THAW_WATER_DFSPH)
		return bad(err, file, "is cut short or names no solver");
	if (s->solver == THAW_WATER_DFSPH) {
		s->dfsph_dt = thaw_state_get_f32(in);
		if (!thaw_state_fits(in, (uint64_t)n * 8, 1))
			return bad(err, file, "is cut short");
		s->pi = malloc(n * 4 + 4);
		s->pi_v = malloc(n * 4 + 4);
		if (!s->pi || !s->pi_v)
			return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL,
					      "out of memory");
		thaw_state_get_array(in, s->pi, n, 4);
		thaw_state_get_array(in, s->pi_v, n, 4);
		if (in->truncated)
			return bad(err, file, "is cut short");
		if (!(s->dfsph_dt >= 0.0f) || !isfinite(s->dfsph_dt))
			return bad(err, file, "holds a DFSPH step that is not finite");
		for (size_t i = 0; i < n; i++)
			if (!(s->pi[i] >= 0.0f) || !isfinite(s->pi[i]) || !(s->pi_v[i] >= 0.0f) ||
			    !isfinite(s->pi_v[i]))
				return bad(err, file, "holds a DFSPH pressure that is not finite");
	}
	if (in->truncated)
		return bad(err, file, "is cut short");
	for (size_t i = 0; i < 3 * n; i++)
		if (!isfinite(s->pos[i]) || !isfinite(s->vel[i]))
			return bad(err, file, "holds a position or velocity that is not finite");
	for (size_t i = 0; i < ni; i++)
		if (!isfinite(s->ice_carry[i]))
			return bad(err, file, "holds a carry that is not finite");
	/* The grid is prefix sums over the particle slots: every range a
	 * pass walks lies inside the slots. */
	for (size_t c = 1; c < nc; c++)
		if (s->cell_start[c] < s->cell_start[c - 1])
			return bad(err, file, "has a neighbour grid that is not sorted");
	if (s->cell_start[nc - 1] > s->capacity)
		return bad(err, file, "has a neighbour grid past its slots");
	return THAW_OK;
}

enum thaw_status thaw_water_state_apply(const struct thaw_water_state *s, struct thaw_water *w,
					const char *file, struct thaw_error *err)
{
	uint32_t fit = w->grid_fit;
	w->grid_fit = s->grid_fit;
	uint32_t slots = table_slots(w);
	w->grid_fit = fit;
	if (s->solver != (uint32_t)w->params.solver)
		return thaw_error_set(err, THAW_ERR_RANGE, file, 0, 0, NULL,
				      "the state's water solver is not this scene's");
	if (s->capacity != w->capacity || s->ice_count != w->ice_count ||
	    s->quantum != w->quantum || s->nd != w->nd || s->cell_slots != slots ||
	    s->grid_fit > s->capacity)
		return thaw_error_set(err, THAW_ERR_RANGE, file, 0, 0, NULL,
				      "the state's water (%u slots, %u ice slots, %u grid slots) "
				      "is not this scene's (%u, %u, %u)",
				      s->capacity, s->ice_count, s->cell_slots, w->capacity,
				      w->ice_count, slots);
	struct thaw_water_work *wk = w->work;
	size_t n = s->count, ni = s->ice_count;
	memcpy(w->pos, s->pos, n * 12);
	memcpy(w->vel, s->vel, n * 12);
	memcpy(w->vq, s->vq, n * 4);
	memcpy(wk->tag, s->tag, n * 4);
	memcpy(w->ice_vq, s->ice_vq, ni * 4);
	memcpy(w->ice_carry, s->ice_carry, ni * 4);
	memcpy(wk->cell_start, s->cell_start, (size_t)s->cell_slots * 4);
	if (s->solver == THAW_WATER_DFSPH) {
		memcpy(wk->pi, s->pi, n * 4);
		memcpy(wk->pi_v, s->pi_v, n * 4);
		w->dfsph_dt = s->dfsph_dt;
	}
	w->count = s->count;
	w->calls = s->calls;
	w->grid_fit = s->grid_fit;
	return THAW_OK;
}
