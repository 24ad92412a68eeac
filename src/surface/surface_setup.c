/*
 * The one setup both surface paths run: parameter defaults and checks, the
 * derived iso value and the marching grid.
 */
#include <math.h>
#include <string.h>

#include "surface_priv.h"

/* Eq. 3.16 for a half-space of untouched particles (E = 1) at
 * x = -(i + 1/2), y = a, z = b (voxel units), at the point (0, y, z) of
 * the face plane. */
static double face_field(double support, double y, double z)
{
	int n = (int)ceil(support) + 1;
	double sum = 0.0;
	for (int i = 0; i <= n; i++)
		for (int a = -n; a <= n + 1; a++)
			for (int b = -n; b <= n + 1; b++) {
				double dx = i + 0.5, dy = a - y, dz = b - z;
				double q = 1.0 - sqrt(dx * dx + dy * dy + dz * dz) / support;
				if (q > 0.0)
					sum += q * q;
			}
	return sqrt(sum);
}

/* The face plane's field repeats with the lattice and is symmetric about
 * a column, so a quarter cell holds all its values; sampling it at 1/32
 * voxel includes every point where a grid vertex can lie (multiples of
 * 1/4 from a column for cpv 1, 2, 4). */
#define ISO_SAMPLES 16
/* Above the largest face-plane value by this fraction, so that a grid
 * vertex on the face plane is never within rounding of the threshold
 * (float rounding is ~1e-7; the shift it costs is ~1e-4 h). */
#define ISO_MARGIN 1e-4

float thaw_surface_default_iso(float support)
{
	double top = 0.0;
	for (int i = 0; i <= ISO_SAMPLES; i++)
		for (int j = 0; j <= i; j++) {
			double f =
				face_field(support, 0.5 * i / ISO_SAMPLES, 0.5 * j / ISO_SAMPLES);
			top = f > top ? f : top;
		}
	return (float)(top * (1.0 + ISO_MARGIN));
}

/* The normals' Gaussian on k's grid: sigma voxels = sigma * cpv spacings,
 * cut at 3 sigma (the tail beyond holds 0.3 % of the weight), normalized
 * over the taps kept.  Computed in double, so both paths get the same
 * floats. */
static void normal_weights(struct thaw_surface_k *k, float sigma)
{
	memset(k->nw, 0, sizeof(k->nw));
	k->nradius = 0;
	if (sigma == THAW_SURFACE_RAW_NORMALS)
		return;
	double s = (double)sigma * k->cpv;
	int r = (int)ceil(3.0 * s);
	r = r > THAW_SURFACE_MAX_NRADIUS ? THAW_SURFACE_MAX_NRADIUS : r;
	double w[THAW_SURFACE_MAX_NRADIUS + 1], sum = 0.0;
	for (int i = 0; i <= r; i++) {
		w[i] = exp(-0.5 * (i / s) * (i / s));
		sum += i ? 2.0 * w[i] : w[i];
	}
	for (int i = 0; i <= r; i++)
		k->nw[i] = (float)(w[i] / sum);
	k->nradius = r;
}

size_t surface_vertex_count(const struct thaw_surface_k *k)
{
	return (size_t)k->dims[0] * (size_t)k->dims[1] * (size_t)k->dims[2];
}

size_t surface_cell_count(const struct thaw_surface_k *k)
{
	return (size_t)(k->dims[0] - 1) * (size_t)(k->dims[1] - 1) * (size_t)(k->dims[2] - 1);
}

enum thaw_status surface_setup(const struct thaw_ice *ice, const struct thaw_surface_params *p,
			       struct thaw_surface_k *k, struct thaw_surface_grid *grid,
			       struct thaw_error *err)
{
	struct thaw_surface_params d = p ? *p : (struct thaw_surface_params){0};
	if (!ice)
		return thaw_error_set(err, THAW_ERR_INTERNAL, NULL, 0, 0, NULL, "surface: no ice");
	if (d.support == 0.0f)
		d.support = THAW_SURFACE_DEFAULT_SUPPORT;
	if (!(d.support >= THAW_SURFACE_MIN_SUPPORT && d.support <= THAW_SURFACE_MAX_SUPPORT))
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, "surface.support",
				      "must be in [%g, %g] voxel sizes, got %g",
				      THAW_SURFACE_MIN_SUPPORT, THAW_SURFACE_MAX_SUPPORT,
				      d.support);
	if (d.iso == 0.0f)
		d.iso = thaw_surface_default_iso(d.support);
	if (!(d.iso > 0.0f && isfinite(d.iso)))
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, "surface.iso",
				      "must be > 0, got %g", d.iso);
	if (d.cells_per_voxel == 0)
		d.cells_per_voxel = 1;
	if (d.cells_per_voxel < 1 || d.cells_per_voxel > THAW_SURFACE_MAX_CELLS_PER_VOXEL)
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, "surface.cells_per_voxel",
				      "must be in [1, %d], got %d",
				      THAW_SURFACE_MAX_CELLS_PER_VOXEL, d.cells_per_voxel);
	if (d.normal_sigma == 0.0f)
		d.normal_sigma = THAW_SURFACE_DEFAULT_NORMAL_SIGMA;
	if (d.normal_sigma != THAW_SURFACE_RAW_NORMALS &&
	    !(d.normal_sigma >= THAW_SURFACE_MIN_NORMAL_SIGMA &&
	      d.normal_sigma <= THAW_SURFACE_MAX_NORMAL_SIGMA))
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, "surface.normal_sigma",
				      "must be in [%g, %g] voxel sizes (or %g: no blur), got %g",
				      THAW_SURFACE_MIN_NORMAL_SIGMA, THAW_SURFACE_MAX_NORMAL_SIGMA,
				      THAW_SURFACE_RAW_NORMALS, d.normal_sigma);
	if (!(ice->h > 0.0f && isfinite(ice->h)))
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, "ice.h",
				      "voxel size must be > 0, got %g", ice->h);
	if (!(ice->latent_heat > 0.0f) || !(ice->density > 0.0f))
		return thaw_error_set(
			err, THAW_ERR_RANGE, NULL, 0, 0, "ice.latent_heat",
			"latent heat and density must be > 0 (got %g J/kg, %g kg/m^3)",
			ice->latent_heat, ice->density);

	int c = d.cells_per_voxel;
	/* m vertices beyond the outermost centres on each side put every
	 * border vertex at least R from every particle: the field is exactly
	 * zero there, so the surface closes inside the grid. */
	int m = (int)ceilf(d.support * (float)c);
	double nverts = 1.0;
	for (int a = 0; a < 3; a++) {
		if (ice->dims[a] < 0 || ice->dims[a] > 1 << 20)
			return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, "ice.dims",
					      "lattice size %d out of range", ice->dims[a]);
		k->lat[a] = ice->dims[a];
		k->dims[a] = (ice->dims[a] - 1) * c + 1 + 2 * m;
		nverts *= k->dims[a];
	}
	if (nverts > (double)(1u << 31))
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, "surface.cells_per_voxel",
				      "marching grid of %.0f vertices is too large", nverts);
	double h = ice->h;
	k->margin = m;
	k->cpv = c;
	k->use_water = d.use_water != 0;
	k->spacing = (float)(h / c);
	for (int a = 0; a < 3; a++)
		k->gorigin[a] = (float)(ice->origin[a] + 0.5 * h - m * h / c);
	k->support = d.support;
	k->iso = d.iso;
	/* Eq. 3.9: E_total = L * m, the particle's mass being rho h^3. */
	k->inv_e_total = (float)(1.0 / ((double)ice->latent_heat * ice->density * h * h * h));
	/* Eq. 3.19's V_d: the water-equivalent volume of a particle, the
	 * thermal stage's (mass / water density), so that ice holding its own
	 * melt has E_s + E_wv = 1 exactly. */
	k->inv_vd = (float)(THAW_WATER_DENSITY / ((double)ice->density * h * h * h));
	normal_weights(k, d.normal_sigma);

	if (grid) {
		for (int a = 0; a < 3; a++) {
			grid->dims[a] = k->dims[a];
			grid->origin[a] = k->gorigin[a];
			grid->bmin[a] = k->gorigin[a];
			grid->bmax[a] = k->gorigin[a] + (float)(k->dims[a] - 1) * k->spacing;
		}
		grid->spacing = k->spacing;
	}
	return THAW_OK;
}
