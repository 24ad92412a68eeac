/*
 * thermal.c — the setup both thermal paths share (parameters, stability
 * limit, substeps), their common bookkeeping, and the small queries other
 * stages make of an ice's thermal state.
 */
#include <math.h>
#include <stdlib.h>

#include "thermal_priv.h"

struct thermal_material thermal_material_of(const struct thaw_ice *ice)
{
	return (struct thermal_material){
		.h = ice->h,
		.density = ice->density,
		.heat_capacity = ice->heat_capacity,
		.latent_heat = ice->latent_heat,
		.origin = {ice->origin[0], ice->origin[1], ice->origin[2]},
		.dims = {ice->dims[0], ice->dims[1], ice->dims[2]},
	};
}

static int positive(double v)
{
	return isfinite(v) && v > 0.0;
}

/* v if set, else the default; 0 means "default" in the params. */
static double or_default(float v, double dflt)
{
	return v == 0.0f ? dflt : (double)v;
}

enum thaw_status thermal_setup_material(const struct thermal_material *mat,
					struct thaw_thermal_k *k, struct thaw_error *err)
{
	if (!positive(mat->h) || !positive(mat->density) || !positive(mat->heat_capacity) ||
	    !positive(mat->latent_heat))
		return thaw_error_set(
			err, THAW_ERR_RANGE, NULL, 0, 0, NULL,
			"thermal: ice needs h, density, heat capacity and latent heat "
			"> 0 (got %g m, %g kg/m^3, %g J/(kg K), %g J/kg)",
			mat->h, mat->density, mat->heat_capacity, mat->latent_heat);
	/* Double here, one rounding to float at the end, identical for both
	 * paths because both come through this function. */
	double h = mat->h;
	double mass = mat->density * h * h * h;
	double heat_cap = mat->heat_capacity * mass;
	double e_total = mat->latent_heat * mass; /* Eq. 3.9 */
	*k = (struct thaw_thermal_k){
		.t_melt = (float)THAW_KELVIN_0C,
		.heat_cap = (float)heat_cap,
		.inv_heat_cap = (float)(1.0 / heat_cap),
		.e_total = (float)e_total,
		.inv_e_total = (float)(1.0 / e_total),
		.v_d = (float)(mass / THAW_WATER_DENSITY),
		.dims = {mat->dims[0], mat->dims[1], mat->dims[2]},
	};
	return THAW_OK;
}

static enum thaw_status check_params(const struct thaw_thermal_params *p, struct thaw_error *err)
{
	if (!positive(p->dt) || !positive(p->air_temperature) || !isfinite(p->air_h) ||
	    p->air_h < 0.0f)
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, NULL,
				      "thermal: need dt > 0, air temperature > 0 K, air h >= 0 "
				      "(got %g s, %g K, %g W/(m^2 K))",
				      p->dt, p->air_temperature, p->air_h);
	if ((unsigned)p->conduction > THAW_CONDUCTION_NONE ||
	    (unsigned)p->substep > THAW_SUBSTEP_REFUSE ||
	    (unsigned)p->air_area > THAW_AIR_AREA_FACES)
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, NULL,
				      "thermal: unknown conduction model %d, substep policy %d or "
				      "air area %d",
				      (int)p->conduction, (int)p->substep, (int)p->air_area);
	if (p->conduction_radius != 0.0f &&
	    !(p->conduction_radius > 1.0f && p->conduction_radius <= 4.0f))
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, NULL,
				      "thermal: conduction radius must be in (1, 4] voxel edges "
				      "(got %g)",
				      p->conduction_radius);
	const float mats[3] = {p->ice_conductivity, p->water_conductivity, p->water_heat_capacity};
	const float top[3] = {THAW_CONDUCTIVITY_MAX, THAW_CONDUCTIVITY_MAX,
			      THAW_WATER_HEAT_CAPACITY_MAX};
	for (int i = 0; i < 3; i++)
		if (mats[i] != 0.0f && !(mats[i] > 0.0f && mats[i] <= top[i]))
			return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, NULL,
					      "thermal: conductivities must be in (0, 1e4] W/(m K) "
					      "and water heat capacity in (0, 1e6] J/(kg K) "
					      "(got %g, %g, %g)",
					      mats[0], mats[1], mats[2]);
	if (p->stability_fraction != 0.0f &&
	    !(p->stability_fraction > 0.0f && p->stability_fraction <= 1.0f))
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, NULL,
				      "thermal: stability fraction must be in (0, 1] (got %g)",
				      p->stability_fraction);
	return THAW_OK;
}

/* Conduction constants and the stability limit (docs/validation.md):
 * particle i's next temperature is a weighted mean of its own, its
 * neighbours' and the air's while
 *   dt (k_max sum_o w_o + 6 h_air h^2) <= C,
 * i.e. its own weight stays >= 0.  k_max bounds every pair's k. */
static void plan_conduction(const struct thermal_material *mat, const struct thaw_thermal_params *p,
			    struct thermal_plan *plan)
{
	struct thaw_thermal_k *k = &plan->k;
	double k_ice = or_default(p->ice_conductivity, THAW_ICE_CONDUCTIVITY);
	double k_w = or_default(p->water_conductivity, THAW_WATER_CONDUCTIVITY);
	double c_w = or_default(p->water_heat_capacity, THAW_WATER_HEAT_CAPACITY);
	double sum_w = 0.0, w_face = 0.0;
	int faces = 0;
	k->cond = p->conduction == THAW_CONDUCTION_THESIS ? THAW_K_COND_THESIS
		  : p->conduction == THAW_CONDUCTION_NONE ? THAW_K_COND_NONE
							  : THAW_K_COND_SPH;
	if (k->cond == THAW_K_COND_THESIS) {
		/* Eq. 3.1 gives dT/dt with C_d = k / (rho c) of particle i's
		 * phase; times the particle's C (Eq. 3.4) that is a heat with
		 * rho_ice c_ice C_d in the place of a conductivity. */
		k_w *= (double)mat->density * mat->heat_capacity / (THAW_WATER_DENSITY * c_w);
	}
	plan->offset_count = 0;
	if (k->cond != THAW_K_COND_NONE) {
		double radius = or_default(p->conduction_radius,
					   k->cond == THAW_K_COND_SPH ? sqrt(2.0) : 2.0);
		thermal_stencil(k->cond, radius, mat->h, plan->offs, &plan->offset_count, &faces,
				&w_face, &sum_w);
	}
	k->faces = faces;
	k->offsets = faces ? 0 : plan->offset_count;
	k->w_face = (float)w_face;
	k->k_ice = (float)k_ice;
	k->k_water = (float)k_w;

	double h = mat->h, heat_cap = (double)mat->density * mat->heat_capacity * h * h * h;
	double load = (k_ice > k_w ? k_ice : k_w) * sum_w + 6.0 * p->air_h * h * h;
	plan->dt_limit = load > 0.0 ? heat_cap / load : INFINITY;
}

enum thaw_status thermal_plan(const struct thermal_material *mat,
			      const struct thaw_thermal_params *p, struct thermal_plan *plan,
			      struct thaw_error *err)
{
	enum thaw_status rc = thermal_setup_material(mat, &plan->k, err);
	if (rc || (rc = check_params(p, err)))
		return rc;
	plan_conduction(mat, p, plan);

	double frac = or_default(p->stability_fraction, THAW_STABILITY_FRACTION);
	double sub_max = frac * plan->dt_limit;
	double n = ceil((double)p->dt / sub_max); /* 0 when nothing limits dt */
	if (n < 1.0)
		n = 1.0;
	if (p->substep == THAW_SUBSTEP_REFUSE && n > 1.0)
		return thaw_error_set(
			err, THAW_ERR_RANGE, NULL, 0, 0, NULL,
			"thermal: dt %g s is past %g s, %g of the explicit stability "
			"limit %g s of this lattice and material (docs/validation.md)",
			p->dt, sub_max, frac, plan->dt_limit);
	if (n > THERMAL_MAX_SUBSTEPS)
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, NULL,
				      "thermal: dt %g s would need %.0f substeps of the stability "
				      "limit %g s (at most %d)",
				      p->dt, n, plan->dt_limit, THERMAL_MAX_SUBSTEPS);
	plan->substeps = (int)n;
	double dt = (double)p->dt / n, h = mat->h;
	plan->k.dt = (float)dt;
	plan->k.t_air = p->air_temperature;
	plan->k.air_coeff = (float)((double)p->air_h * h * h * dt);
	plan->k.air_area =
		p->air_area == THAW_AIR_AREA_FACES ? THAW_K_AREA_FACES : THAW_K_AREA_SURFACE;
	plan->k.curvature = plan->k.air_area == THAW_K_AREA_SURFACE && !p->no_curvature;

	plan->ran = THAW_THERMAL_RAN_PHASE;
	if (p->air_h > 0.0f)
		plan->ran |= THAW_THERMAL_RAN_AIR;
	if (plan->k.cond != THAW_K_COND_NONE)
		plan->ran |= THAW_THERMAL_RAN_CONDUCTION;
	plan->seed = p->seed;
	plan->first_step = p->first_step;
	if ((rc = thermal_photon_plan(mat, p, plan, err)))
		return rc;
	plan->k.photons = plan->source_count > 0;
	if (plan->source_count)
		plan->ran |= THAW_THERMAL_RAN_PHOTONS;
	return THAW_OK;
}

void thermal_totals_add(struct thaw_thermal_totals *t, const struct thermal_plan *plan, int steps,
			double air, double taken, double residual, double water, uint32_t removed,
			const uint64_t *absorbed)
{
	t->heat_in_air += air;
	t->heat_taken += taken;
	t->heat_residual += residual;
	t->water_released += water;
	t->removed += removed;
	for (int s = 0; s < plan->source_count; s++) {
		t->photon_emitted += plan->src[s].energy * steps;
		t->photons_emitted += (uint64_t)plan->src[s].photons * steps;
		t->photons_absorbed += absorbed[s];
		t->heat_in_photons += (double)absorbed[s] * plan->src[s].e_p;
	}
	t->steps += (uint64_t)steps;
	t->substeps += (uint64_t)steps * plan->substeps;
	if (steps > 0)
		t->ran_mask |= plan->ran;
	t->dt_limit = plan->dt_limit;
}

enum thaw_status thaw_thermal_dt_limit(const struct thaw_ice *ice,
				       const struct thaw_thermal_params *p, double *limit,
				       struct thaw_error *err)
{
	if (!ice || !p || !limit)
		return thaw_error_set(
			err, THAW_ERR_USAGE, NULL, 0, 0, NULL,
			"thermal: need an ice, params and somewhere to put the limit");
	struct thermal_material mat = thermal_material_of(ice);
	struct thaw_thermal_params q = *p;
	struct thermal_plan *plan = malloc(sizeof(*plan));
	if (!plan)
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
	/* The limit depends on neither dt nor T_air nor the sources. */
	q.dt = 1e-30f;
	q.air_temperature = (float)THAW_KELVIN_0C;
	q.substep = THAW_SUBSTEP_AUTO;
	q.sources = NULL;
	q.source_count = 0;
	enum thaw_status rc = thermal_plan(&mat, &q, plan, err);
	if (!rc)
		*limit = plan->dt_limit;
	free(plan);
	return rc;
}

enum thaw_status thaw_thermal_params_check(const struct thaw_ice *ice,
					   const struct thaw_thermal_params *p,
					   struct thaw_error *err)
{
	if (!ice || !p)
		return thaw_error_set(err, THAW_ERR_USAGE, NULL, 0, 0, NULL,
				      "thermal: need an ice and params");
	struct thermal_material mat = thermal_material_of(ice);
	struct thermal_plan *plan = malloc(sizeof(*plan));
	if (!plan)
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
	enum thaw_status rc = thermal_plan(&mat, p, plan, err);
	free(plan);
	return rc;
}

float thaw_ice_energy_ratio(const struct thaw_ice *ice, uint32_t i)
{
	struct thermal_material mat = thermal_material_of(ice);
	struct thaw_thermal_k k;
	if (i >= ice->count || thermal_setup_material(&mat, &k, NULL))
		return 0.0f;
	return thaw_thermal_energy_ratio(&k, ice->latent[i]);
}

float thaw_thermal_melt_volume(const struct thaw_ice *ice)
{
	struct thermal_material mat = thermal_material_of(ice);
	struct thaw_thermal_k k;
	if (thermal_setup_material(&mat, &k, NULL))
		return 0.0f;
	return k.v_d;
}
