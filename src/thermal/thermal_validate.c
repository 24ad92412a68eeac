/*
 * thermal_validate.c — the closed-form experiments of docs/validation.md
 * (see thermal_validate.h for each one's set-up).
 */
#include <math.h>
#include <stdlib.h>

#include "thermal_validate.h"

#include "ice_block.h"

#define TV_DELTA 0.004 /* m: 2 sqrt(alpha t) at the end of the slab run */

int tv_finite(const struct thaw_ice *ice, const struct thaw_thermal_totals *t)
{
	for (uint32_t i = 0; ice && i < ice->count; i++)
		if (!isfinite(ice->temperature[i]) || !isfinite(ice->latent[i]) ||
		    !isfinite(ice->water[i]))
			return 0;
	if (!t)
		return 1;
	const double v[] = {t->heat_in_air,    t->water_released, t->heat_in_photons,
			    t->photon_emitted, t->heat_taken,	  t->heat_residual};
	for (size_t i = 0; i < sizeof(v) / sizeof(v[0]); i++)
		if (!isfinite(v[i]))
			return 0;
	return 1;
}

enum thaw_status tv_run(struct thaw_cl *cl, struct thaw_ice *ice,
			const struct thaw_thermal_params *p, int steps, int per_call,
			struct thaw_thermal_totals *tot, double *ms, struct thaw_error *err)
{
	struct thaw_thermal_params q = *p;
	struct thaw_thermal_cl *tc = NULL;
	enum thaw_status rc = THAW_OK;
	if (cl && (rc = thaw_thermal_cl_create(cl, ice, &tc, err)))
		return rc;
	if (per_call < 1)
		per_call = steps > 0 ? steps : 1;
	double t0 = thaw_now_ms();
	for (int done = 0; done < steps && !rc; done += per_call) {
		int n = steps - done < per_call ? steps - done : per_call;
		q.first_step = p->first_step + (unsigned)done;
		rc = tc ? thaw_thermal_cl_step(tc, &q, n, tot, err)
			: thaw_thermal_step_ref(ice, &q, n, tot, err);
	}
	if (tc && !rc)
		clFinish(thaw_cl_queue(cl));
	if (ms)
		*ms = thaw_now_ms() - t0;
	if (tc && !rc)
		rc = thaw_thermal_cl_read(tc, ice, err);
	thaw_thermal_cl_destroy(tc);
	return rc;
}

enum thaw_status tv_slab_run(struct thaw_cl *cl, struct tv_slab *s, struct thaw_error *err)
{
	const float t_s = (float)THAW_KELVIN_0C, t_0 = t_s - 2.0f;
	int w = s->width < 1 ? 1 : s->width;
	s->h = TV_DELTA / s->per_delta;
	s->cells = 4 * s->per_delta + 2; /* erfc(4) = 2e-8 at the far end */
	struct thaw_ice *ice = ice_block_new(s->cells, w, w, NULL, (float)s->h, t_0);
	if (!ice)
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
	double alpha = 2.22 / ((double)ice->density * ice->heat_capacity);
	double t_end = TV_DELTA * TV_DELTA / (4.0 * alpha), h = ice->h;
	double e_total = (double)ice->latent_heat * ice->density * h * h * h;
	for (uint32_t i = 0; i < ice->count; i++)
		if (ice->ijk[3 * i] == 0) {
			ice->temperature[i] = t_s;
			ice->latent[i] = (float)(0.99 * e_total);
		}
	struct thaw_thermal_params p = {
		.air_temperature = t_0,
		.conduction = s->model,
		.conduction_radius = s->radius,
		.ice_conductivity = 2.22f,
		.water_conductivity = 2.22f,
		/* rho_w c_w = rho_ice c_ice: water conducts like ice here */
		.water_heat_capacity =
			(float)(ice->density * ice->heat_capacity / THAW_WATER_DENSITY),
		.stability_fraction = 1.0f};
	enum thaw_status rc = thaw_thermal_dt_limit(ice, &p, &s->dt_limit, err);
	if (rc)
		goto out;
	s->steps = (int)ceil(t_end / (s->dt_fraction * s->dt_limit));
	s->dt = t_end / s->steps;
	p.dt = (float)s->dt;
	struct thaw_thermal_totals tot = {0};
	if ((rc = tv_run(cl, ice, &p, s->steps, 0, &tot, &s->ms, err)))
		goto out;
	s->substeps = (int)tot.substeps;
	/* The time the solver stepped: its float substep, n per step. */
	int per = s->substeps / s->steps;
	double t = (double)s->substeps * (float)((double)p.dt / per);
	double sq = 0.0, worst = 0.0;
	int n = 0;
	s->held = 1;
	for (uint32_t i = 0; i < ice->count; i++) {
		int x = ice->ijk[3 * i], y = ice->ijk[3 * i + 1], z = ice->ijk[3 * i + 2];
		if (x == 0)
			s->held &= ice->alive[i] && ice->latent[i] > 0.0f;
		if (y != w / 2 || z != w / 2)
			continue;
		if (s->profile)
			s->profile[x] = ice->temperature[i];
		if (x == 0)
			continue;
		double exact = t_s + (t_0 - t_s) * erf(x * h / (2.0 * sqrt(alpha * t)));
		double e = (ice->temperature[i] - exact) / (t_s - t_0);
		sq += e * e;
		worst = fmax(worst, fabs(e));
		n++;
	}
	s->l2 = sqrt(sq / n);
	s->linf = worst;
out:
	ice_block_free(ice);
	return rc;
}

enum thaw_status tv_lumped_run(struct thaw_cl *cl, struct tv_lumped *s, struct thaw_error *err)
{
	struct thaw_ice *ice = ice_block_new(s->n, s->n, s->n, NULL, s->h, s->t0);
	if (!ice)
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
	double side = (double)s->n * s->h;
	s->tau = (double)ice->density * ice->heat_capacity * side / (6.0 * s->h_air);
	s->biot = s->h_air * (side / 6.0) / THAW_ICE_CONDUCTIVITY;
	struct thaw_thermal_params p = {
		.dt = s->dt, .air_temperature = s->t_air, .air_h = s->h_air};
	int steps = (int)ceil(s->t_end / s->dt), every = steps / 50 > 0 ? steps / 50 : 1;
	enum thaw_status rc = THAW_OK;
	struct thaw_thermal_cl *tc = NULL;
	if (cl && (rc = thaw_thermal_cl_create(cl, ice, &tc, err)))
		goto out;
	s->worst = 0.0;
	for (int done = 0; done < steps; done += every) {
		p.first_step = (unsigned)done;
		rc = tc ? thaw_thermal_cl_step(tc, &p, every, NULL, err)
			: thaw_thermal_step_ref(ice, &p, every, NULL, err);
		if (!rc && tc)
			rc = thaw_thermal_cl_read(tc, ice, err);
		if (rc)
			break;
		double mean = 0.0, t = (double)(done + every) * s->dt;
		for (uint32_t i = 0; i < ice->count; i++)
			mean += ice->temperature[i];
		mean /= ice->count;
		double exact = s->t_air + (s->t0 - s->t_air) * exp(-t / s->tau);
		s->worst = fmax(s->worst, fabs(mean - exact) / fabs(exact - s->t_air));
	}
out:
	thaw_thermal_cl_destroy(tc);
	ice_block_free(ice);
	return rc;
}

enum thaw_status tv_ablation_run(struct thaw_cl *cl, struct tv_ablation *s, struct thaw_error *err)
{
	int n = s->n, ny = s->depth + 4;
	/* Air above the ice: the top four layers of the lattice are empty. */
	unsigned char *fill = malloc((size_t)n * ny * n);
	if (!fill)
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
	for (int c = 0; c < n * ny * n; c++)
		fill[c] = c / n % ny < s->depth;
	struct thaw_ice *ice = ice_block_new(n, ny, n, fill, s->h, (float)THAW_KELVIN_0C);
	free(fill);
	if (!ice)
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
	double q = THAW_STEFAN_BOLTZMANN * pow(s->t_source, 4.0);
	s->v_exact = q / ((double)ice->density * ice->latent_heat);
	struct thaw_scene_source src = {
		.shape = THAW_SOURCE_RECTANGLE,
		.center = {0.5f * n * s->h, (s->depth + 3.5f) * s->h, 0.5f * n * s->h},
		.normal = {0.0f, -1.0f, 0.0f},
		.size = {n * s->h, n * s->h},
		.temperature = s->t_source,
		.emissivity = 1.0f,
		.photons = 16 * n * n}; /* 4 x 4 per column, whatever the jitter */
	struct thaw_thermal_params p = {.dt = s->dt,
					.air_temperature = (float)THAW_KELVIN_0C,
					.sources = &src,
					.source_count = 1};
	uint32_t target = (uint32_t)(s->layers * n * n);
	int max_steps = (int)(4.0 * s->layers * s->h / (s->v_exact * s->dt)) + 10, steps = 0;
	struct thaw_thermal_totals tot = {0};
	struct thaw_thermal_cl *tc = NULL;
	enum thaw_status rc = THAW_OK;
	if (cl && (rc = thaw_thermal_cl_create(cl, ice, &tc, err)))
		goto out;
	while (tot.removed < target && steps < max_steps && !rc) {
		p.first_step = (unsigned)steps++;
		rc = tc ? thaw_thermal_cl_step(tc, &p, 1, &tot, err)
			: thaw_thermal_step_ref(ice, &p, 1, &tot, err);
	}
	s->t = steps * (double)s->dt;
	s->v = tot.removed >= target ? s->layers * (double)s->h / s->t : 0.0;
out:
	thaw_thermal_cl_destroy(tc);
	ice_block_free(ice);
	return rc;
}
