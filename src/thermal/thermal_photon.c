/*
 * thermal_photon.c — heat sources as the photon kernels see them (thesis
 * 3.2.3): checks, the energy of Eq. 3.5, the photon grid of each source,
 * and the per-step jitter key.  Shared by both paths.
 */
#include <math.h>

#include "thermal_priv.h"

#define PHOTON_PI 3.14159265358979323846

static int finite3(const float *v)
{
	return isfinite(v[0]) && isfinite(v[1]) && isfinite(v[2]);
}

static void set3(float *dst, double x, double y, double z)
{
	dst[0] = (float)x;
	dst[1] = (float)y;
	dst[2] = (float)z;
}

static enum thaw_status check_source(const struct thaw_scene_source *s, int i,
				     struct thaw_error *err)
{
	int ok = (s->shape == THAW_SOURCE_RECTANGLE || s->shape == THAW_SOURCE_SPHERE) &&
		 finite3(s->center) && isfinite(s->temperature) && s->temperature >= 0.0f &&
		 s->emissivity >= 0.0f && s->emissivity <= 1.0f && s->photons >= 0;
	if (ok && s->shape == THAW_SOURCE_RECTANGLE)
		ok = finite3(s->normal) && isfinite(s->size[0]) && isfinite(s->size[1]) &&
		     s->size[0] > 0.0f && s->size[1] > 0.0f &&
		     (s->normal[0] != 0.0f || s->normal[1] != 0.0f || s->normal[2] != 0.0f);
	if (ok && s->shape == THAW_SOURCE_SPHERE)
		ok = isfinite(s->radius) && s->radius > 0.0f;
	if (!ok)
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, NULL,
				      "thermal: source %d needs a known shape, finite centre, "
				      "T >= 0 K, emissivity in [0, 1], photons >= 0 and a positive "
				      "size or radius (and a normal)",
				      i);
	return THAW_OK;
}

/* Rectangle: width along u, height along v, emitting along n, with u
 * horizontal (perpendicular to +y) unless n is within 26 degrees of
 * vertical, when u is perpendicular to +z instead: a panel facing down
 * has width along +x and height along +z. */
static void rectangle(const struct thaw_scene_source *s, uint32_t n, struct thermal_source *out)
{
	double nx = s->normal[0], ny = s->normal[1], nz = s->normal[2];
	double len = sqrt(nx * nx + ny * ny + nz * nz);
	nx /= len, ny /= len, nz /= len;
	double up[3] = {0.0, 1.0, 0.0};
	if (fabs(ny) > 0.9)
		up[1] = 0.0, up[2] = 1.0;
	double ux = up[1] * nz - up[2] * ny, uy = up[2] * nx - up[0] * nz;
	double uz = up[0] * ny - up[1] * nx;
	double ul = sqrt(ux * ux + uy * uy + uz * uz);
	ux /= ul, uy /= ul, uz /= ul;
	double vx = ny * uz - nz * uy, vy = nz * ux - nx * uz, vz = nx * uy - ny * ux;
	double w = s->size[0], hgt = s->size[1];
	struct thaw_photon_source *k = &out->k;
	k->shape = THAW_PHOTON_RECTANGLE;
	/* Square grid cells, as near as whole numbers allow. */
	double na = floor(sqrt((double)n * w / hgt) + 0.5);
	na = na < 1.0 ? 1.0 : na > n ? n : na;
	k->n_a = (uint32_t)na;
	k->n_b = n / k->n_a;
	set3(k->c, s->center[0] - 0.5 * (w * ux + hgt * vx),
	     s->center[1] - 0.5 * (w * uy + hgt * vy), s->center[2] - 0.5 * (w * uz + hgt * vz));
	set3(k->u, w * ux, w * uy, w * uz);
	set3(k->v, hgt * vx, hgt * vy, hgt * vz);
	set3(k->n, nx, ny, nz);
	out->energy = w * hgt; /* area, times the flux below */
}

/* Sphere: strata of theta in [0, 2 pi) and u in [-1, 1] (Eq. 3.7) that are
 * square in (theta, u), so n_theta = pi n_u. */
static void sphere(const struct thaw_scene_source *s, uint32_t n, struct thermal_source *out)
{
	struct thaw_photon_source *k = &out->k;
	double r = s->radius;
	double nb = floor(sqrt((double)n / PHOTON_PI) + 0.5);
	nb = nb < 1.0 ? 1.0 : nb > n ? n : nb;
	k->shape = THAW_PHOTON_SPHERE;
	k->n_b = (uint32_t)nb;
	k->n_a = n / k->n_b;
	k->radius = (float)r;
	set3(k->c, s->center[0], s->center[1], s->center[2]);
	out->energy = 4.0 * PHOTON_PI * r * r;
}

enum thaw_status thermal_photon_plan(const struct thermal_material *mat,
				     const struct thaw_thermal_params *p, struct thermal_plan *plan,
				     struct thaw_error *err)
{
	plan->source_count = 0;
	plan->grid = (struct thaw_photon_grid){
		.origin = {mat->origin[0], mat->origin[1], mat->origin[2]},
		.inv_h = (float)(1.0 / mat->h),
		.dims = {mat->dims[0], mat->dims[1], mat->dims[2]},
	};
	if (p->source_count < 0 || p->source_count > THAW_SCENE_MAX_SOURCES ||
	    (p->source_count > 0 && !p->sources) || p->photons < 0)
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, NULL,
				      "thermal: need 0 to %d sources (got %d) and photons >= 0 "
				      "(got %d)",
				      THAW_SCENE_MAX_SOURCES, p->source_count, p->photons);
	for (int i = 0; i < p->source_count; i++) {
		const struct thaw_scene_source *s = &p->sources[i];
		enum thaw_status rc = check_source(s, i, err);
		if (rc)
			return rc;
		uint32_t n = (uint32_t)(p->photons > 0 ? p->photons : s->photons);
		/* No photons or no power: nothing to march (E_p = E / N
		 * would be infinite or zero). */
		if (n == 0 || s->emissivity == 0.0f || s->temperature == 0.0f)
			continue;
		struct thermal_source *out = &plan->src[plan->source_count++];
		*out = (struct thermal_source){0};
		if (s->shape == THAW_SOURCE_RECTANGLE)
			rectangle(s, n, out);
		else
			sphere(s, n, out);
		out->k.inv_a = (float)(1.0 / out->k.n_a);
		out->k.inv_b = (float)(1.0 / out->k.n_b);
		out->photons = out->k.n_a * out->k.n_b;
		double t = s->temperature;
		/* Eq. 3.5: E = eps sigma T^4 H dt, split over the photons */
		out->energy *= s->emissivity * THAW_STEFAN_BOLTZMANN * t * t * t * t * p->dt;
		out->e_p = (float)(out->energy / out->photons);
	}
	return THAW_OK;
}

uint32_t thermal_photon_key(const struct thermal_plan *plan, int s, unsigned step)
{
	uint32_t source = thaw_hash32(0x5bd1e995u + (uint32_t)s);
	return thaw_hash32(plan->seed ^ thaw_hash32(step ^ source));
}
