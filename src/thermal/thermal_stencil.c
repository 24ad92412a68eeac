/*
 * thermal_stencil.c — the lattice form of Eq. 3.1: which neighbours a
 * particle exchanges heat with and how much weight each carries.
 *
 * Both models write particle i's conduction heat over a substep as
 *   Q_i = dt sum_o w_o k_io (T_{i+o} - T_i),   w_o = V^2 K(|o| h) / M,
 * with V = h^3 the particle volume (m_j / rho_j of Eq. 3.1).  In voxel
 * units K(s h) = kappa(s) / h^5, so w_o = h kappa(s) / M.
 *
 *  - THESIS: kappa is Eq. 3.2, 45 / (pi rho^6) (rho - s), and M = 1.
 *  - SPH (Cleary & Monaghan 1999): kappa = -2 W'(r) / r of the cubic
 *    spline with support r_e, and M = (1/2) sum_o kappa(|o|) o_x^2, the
 *    lattice's second moment.  Dividing by it makes
 *    sum_o kappa_o / (M h^2) (T_{i+o} - T_i) the Laplacian of T exactly
 *    for every quadratic T, so the operator is consistent at any r_e / h.
 *    Without it, it tends to M times the Laplacian as h -> 0: the
 *    thesis's kernel has M between 0.74 and 1.09 for the radii allowed
 *    (docs/validation.md), an error no resolution removes.
 */
#include <math.h>

#include "thermal_priv.h"

#define THERMAL_PI 3.14159265358979323846

/* Eq. 3.2 in voxel units, r_e = rho h. */
static double kappa_thesis(double s, double rho)
{
	return 45.0 / (THERMAL_PI * pow(rho, 6.0)) * (rho - s);
}

/* -2 W'(r) / r of the cubic spline (M4) with smoothing length rho / 2,
 * so that it reaches zero at r_e; voxel units. */
static double kappa_sph(double s, double rho)
{
	double hs = 0.5 * rho, q = s / hs, f;
	if (q < 1.0)
		f = 3.0 - 2.25 * q;
	else if (q < 2.0)
		f = 0.75 * (2.0 - q) * (2.0 - q) / q;
	else
		return 0.0;
	return 2.0 * f / (THERMAL_PI * pow(hs, 5.0));
}

void thermal_stencil(int model, double radius, double h, struct thaw_thermal_offset *offs,
		     int *count, int *faces, double *w_face, double *sum_w)
{
	double kap[THERMAL_MAX_OFFSETS], moment = 0.0;
	int n = 0, r = (int)ceil(radius), only_faces = 1;
	for (int dz = -r; dz <= r; dz++)
		for (int dy = -r; dy <= r; dy++)
			for (int dx = -r; dx <= r; dx++) {
				int s2 = dx * dx + dy * dy + dz * dz;
				double s = sqrt((double)s2);
				if (s2 == 0 || !(s < radius) || n == THERMAL_MAX_OFFSETS)
					continue;
				double kv = model == THAW_K_COND_THESIS ? kappa_thesis(s, radius)
									: kappa_sph(s, radius);
				if (!(kv > 0.0))
					continue;
				offs[n] = (struct thaw_thermal_offset){dx, dy, dz, 0.0f};
				kap[n++] = kv;
				moment += 0.5 * kv * dx * dx;
				only_faces &= s2 == 1;
			}
	double norm = model == THAW_K_COND_SPH && moment > 0.0 ? 1.0 / moment : 1.0;
	*sum_w = 0.0;
	*w_face = 0.0;
	for (int i = 0; i < n; i++) {
		/* One rounding per weight; o and -o get the same float. */
		double w = h * kap[i] * norm;
		offs[i].w = (float)w;
		*sum_w += w;
		*w_face = w;
	}
	*count = n;
	*faces = only_faces && n > 0;
	if (!*faces)
		*w_face = 0.0;
}
