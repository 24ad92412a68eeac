/*
 * thermal_ref.c — the C twin of cl/thermal.cl: the same per-particle and
 * per-photon maths (cl/shared/) in the same order, on the host arrays.
 */
#include <stdlib.h>
#include <string.h>

#include "thermal_priv.h"

static enum thaw_status check_ice(const struct thaw_ice *ice, struct thaw_error *err)
{
	if (!ice)
		return thaw_error_set(err, THAW_ERR_USAGE, NULL, 0, 0, NULL, "thermal: no ice");
	if (ice->count && (!ice->ijk || !ice->nbr || !ice->cell || !ice->temperature ||
			   !ice->latent || !ice->water || !ice->alive))
		return thaw_error_set(err, THAW_ERR_USAGE, NULL, 0, 0, NULL,
				      "thermal: ice has %u particles but missing arrays",
				      ice->count);
	return THAW_OK;
}

/* Scratch of one call; the carry starts at zero, as on the device. */
struct scratch {
	float *q, *carry, *photon_q, *area; /* area: a0, p per particle */
	uint32_t *hits;
	uint8_t *dirty; /* 1: area[] to be worked out again (Eq. 3.3's dA) */
};

static void scratch_free(struct scratch *s)
{
	free(s->q);
	free(s->carry);
	free(s->photon_q);
	free(s->hits);
	free(s->area);
	free(s->dirty);
}

static int scratch_alloc(struct scratch *s, size_t n)
{
	s->q = calloc(n + 1, sizeof(*s->q));
	s->carry = calloc(n + 1, sizeof(*s->carry));
	s->photon_q = calloc(n + 1, sizeof(*s->photon_q));
	s->hits = calloc(n + 1, sizeof(*s->hits));
	s->area = calloc(2 * n + 2, sizeof(*s->area)); /* a0 and p (shared/thermal.h) */
	s->dirty = malloc(n + 1);
	if (s->dirty) /* every area is worked out in a call's first gather, as on the device */
		memset(s->dirty, 1, n + 1);
	return s->q && s->carry && s->photon_q && s->hits && s->area && s->dirty;
}

/* Thermal photons of one step (kernels thermal_photons, thermal_deposit). */
static void photons(const struct thermal_plan *plan, const struct thaw_ice *ice, unsigned step,
		    struct scratch *s, uint64_t *absorbed)
{
	for (int si = 0; si < plan->source_count; si++) {
		struct thaw_photon_source src = plan->src[si].k;
		src.key = thermal_photon_key(plan, si, step);
		for (uint32_t p = 0; p < plan->src[si].photons; p++) {
			thaw_f3 pos, dir;
			thaw_photon_emit(&src, p, &pos, &dir);
			int32_t j = thaw_photon_march(&plan->grid, pos, dir, ice->cell, ice->alive);
			if (j >= 0) {
				s->hits[j]++;
				absorbed[si]++;
			}
		}
		float e_p = plan->src[si].e_p;
		for (uint32_t i = 0; i < ice->count; i++)
			if (s->hits[i]) {
				s->photon_q[i] += (float)s->hits[i] * e_p; /* Eq. 3.5 */
				s->hits[i] = 0;
			}
	}
}

enum thaw_status thaw_thermal_step_ref(struct thaw_ice *ice, const struct thaw_thermal_params *p,
				       int steps, struct thaw_thermal_totals *totals,
				       struct thaw_error *err)
{
	enum thaw_status rc = check_ice(ice, err);
	if (rc)
		return rc;
	if (!p || steps < 0)
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, NULL,
				      "thermal: need params and steps >= 0 (got %d)", steps);
	struct thermal_material mat = thermal_material_of(ice);
	struct thermal_plan *plan = malloc(sizeof(*plan));
	struct scratch s = {0};
	if (!plan)
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
	if ((rc = thermal_plan(&mat, p, plan, err)))
		goto out;
	if (!scratch_alloc(&s, ice->count)) {
		rc = thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
		goto out;
	}

	/* Double sums: float would drift by ~1e-7 per addition over a run. */
	double air = 0.0, taken = 0.0, water = 0.0, residual = 0.0;
	uint64_t absorbed[THAW_SCENE_MAX_SOURCES] = {0};
	uint32_t removed = 0;
	const struct thaw_thermal_k *k = &plan->k;
	for (int st = 0; st < steps; st++) {
		photons(plan, ice, plan->first_step + (unsigned)st, &s, absorbed);
		for (int sub = 0; sub < plan->substeps; sub++) {
			/* Every gather before any apply, as the two kernels. */
			for (uint32_t i = 0; i < ice->count; i++) {
				if (!ice->alive[i])
					continue;
				float a;
				s.q[i] = thaw_thermal_gather(k, plan->offs, i, ice->ijk, ice->cell,
							     ice->nbr, ice->temperature,
							     ice->latent, ice->alive, s.photon_q,
							     s.area, s.dirty, &a);
				air += a;
			}
			for (uint32_t i = 0; i < ice->count; i++) {
				if (!ice->alive[i])
					continue;
				taken += thaw_thermal_apply(k, i, s.q[i], s.carry, ice->temperature,
							    ice->latent, ice->water, ice->alive,
							    ice->ijk, ice->cell, s.dirty);
				if (!ice->alive[i]) {
					removed++;
					water += ice->water[i];
				}
			}
		}
	}
	/* Thesis 3.3 step 2 for the last substep's removals. */
	for (uint32_t i = 0; i < ice->count; i++)
		thaw_thermal_prune_neighbours(i, ice->nbr, ice->alive);
	for (uint32_t i = 0; i < ice->count; i++)
		residual += s.carry[i];
	ice->alive_count = ice->alive_count > removed ? ice->alive_count - removed : 0;
	if (totals)
		thermal_totals_add(totals, plan, steps, air, taken, residual, water, removed,
				   absorbed);
	rc = THAW_OK;
out:
	scratch_free(&s);
	free(plan);
	return rc;
}
