/*
 * thermal_state.c — the thermal stage's section of a state file
 * (thaw/state.h): the ice particles' arrays between time steps.  A call
 * starts its scratch afresh on both paths (thermal_ref.c's scratch_alloc,
 * thermal_cl_step.c's prepare: carry zeroed, every area marked dirty, the
 * photon heat consumed by the gather), so these arrays are all the stage
 * carries from one step to the next; the photons' jitter is keyed by the
 * step's index, which the run keeps (struct thaw_state_sim.first_step).
 */
#include <math.h>

#include "thaw/state.h"
#include "thermal_priv.h"

/* A field added to the ice must be saved here, or said not to be state. */
#if UINTPTR_MAX == UINT64_MAX
_Static_assert(sizeof(struct thaw_ice) == 112,
	       "struct thaw_ice changed: save the new field in thermal_state.c (and its layout)");
#endif

const char thaw_thermal_state_layout[] =
	"ICE1: u32 count, u32 alive_count, i32 dims[3], f32 h, f32 temperature[count], "
	"f32 latent[count], f32 water[count], u8 alive[count], i32 nbr[6 count]";

void thaw_thermal_state_write(const struct thaw_ice *ice, struct thaw_state_out *o)
{
	size_t n = ice->count;
	uint32_t alive = 0; /* what the flags say: nothing in a step reads alive_count */
	for (size_t i = 0; i < n; i++)
		alive += ice->alive[i] != 0;
	thaw_state_put_u32(o, ice->count);
	thaw_state_put_u32(o, alive);
	for (int a = 0; a < 3; a++)
		thaw_state_put_u32(o, (uint32_t)ice->dims[a]);
	thaw_state_put_f32(o, ice->h);
	thaw_state_put_array(o, ice->temperature, n, 4);
	thaw_state_put_array(o, ice->latent, n, 4);
	thaw_state_put_array(o, ice->water, n, 4);
	thaw_state_put_array(o, ice->alive, n, 1);
	thaw_state_put_array(o, ice->nbr, 6 * n, 4);
}

void thaw_thermal_state_free(struct thaw_thermal_state *s)
{
	free(s->temperature);
	free(s->latent);
	free(s->water);
	free(s->alive);
	free(s->nbr);
	s->temperature = s->latent = s->water = NULL;
	s->alive = NULL;
	s->nbr = NULL;
}

static enum thaw_status bad(struct thaw_error *err, const char *file, const char *what)
{
	return thaw_error_set(err, THAW_ERR_SYNTAX, file, 0, 0, NULL,
			      "corrupted state: ice section %s", what);
}

static int all_finite(const float *a, size_t n)
{
	for (size_t i = 0; i < n; i++)
		if (!isfinite(a[i]))
			return 0;
	return 1;
}

enum thaw_status thaw_thermal_state_read(struct thaw_state_in *in, struct thaw_thermal_state *s,
					 const char *file, struct thaw_error *err)
{
	s->count = thaw_state_get_u32(in);
	s->alive_count = thaw_state_get_u32(in);
	uint64_t cells = 1;
	for (int a = 0; a < 3; a++) {
		s->dims[a] = (int32_t)thaw_state_get_u32(in);
		if (s->dims[a] < 1 || s->dims[a] > THAW_VOXEL_MAX_DIM)
			return bad(err, file, "has a lattice no run makes");
		cells *= (uint64_t)s->dims[a];
	}
	s->h = thaw_state_get_f32(in);
	size_t n = s->count;
	/* 4 + 4 + 4 + 1 + 24 bytes a particle: check before allocating */
	if (in->truncated || s->count > cells || cells > THAW_VOXEL_MAX_CELLS ||
	    !thaw_state_fits(in, n, 37))
		return bad(err, file, "is cut short or counts more particles than its lattice");
	if (!(s->h > 0.0f) || !isfinite(s->h))
		return bad(err, file, "has no voxel size");
	s->temperature = malloc(n * 4 + 4);
	s->latent = malloc(n * 4 + 4);
	s->water = malloc(n * 4 + 4);
	s->alive = malloc(n + 1);
	s->nbr = malloc(n * 24 + 4);
	if (!s->temperature || !s->latent || !s->water || !s->alive || !s->nbr)
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
	thaw_state_get_array(in, s->temperature, n, 4);
	thaw_state_get_array(in, s->latent, n, 4);
	thaw_state_get_array(in, s->water, n, 4);
	thaw_state_get_array(in, s->alive, n, 1);
	thaw_state_get_array(in, s->nbr, 6 * n, 4);
	if (in->truncated)
		return bad(err, file, "is cut short");
	uint32_t alive = 0;
	for (size_t i = 0; i < n; i++) {
		if (s->alive[i] > 1)
			return bad(err, file, "has an alive flag that is neither 0 nor 1");
		alive += s->alive[i];
	}
	if (alive != s->alive_count)
		return bad(err, file, "counts its live particles wrong");
	for (size_t i = 0; i < 6 * n; i++)
		if (s->nbr[i] < THAW_NBR_NONE || s->nbr[i] >= (int64_t)s->count)
			return bad(err, file, "has a neighbour index out of range");
	if (!all_finite(s->temperature, n) || !all_finite(s->latent, n) || !all_finite(s->water, n))
		return bad(err, file, "holds a value that is not finite");
	return THAW_OK;
}

enum thaw_status thaw_thermal_state_apply(const struct thaw_thermal_state *s, struct thaw_ice *ice,
					  const char *file, struct thaw_error *err)
{
	int same = s->count == ice->count && s->h == ice->h;
	for (int a = 0; a < 3; a++)
		same &= s->dims[a] == ice->dims[a];
	if (!same)
		return thaw_error_set(err, THAW_ERR_RANGE, file, 0, 0, NULL,
				      "the state's ice (%u particles on %dx%dx%d, h = %g m) is not "
				      "this scene's (%u on %dx%dx%d, h = %g m)",
				      s->count, s->dims[0], s->dims[1], s->dims[2], s->h,
				      ice->count, ice->dims[0], ice->dims[1], ice->dims[2], ice->h);
	size_t n = ice->count;
	memcpy(ice->temperature, s->temperature, n * 4);
	memcpy(ice->latent, s->latent, n * 4);
	memcpy(ice->water, s->water, n * 4);
	memcpy(ice->alive, s->alive, n);
	memcpy(ice->nbr, s->nbr, n * 24);
	ice->alive_count = s->alive_count;
	return THAW_OK;
}
