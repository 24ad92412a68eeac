/*
 * shared/water_dfsph.h — divergence-free SPH (Bender & Koschier 2015,
 * 2017 TVCG), the incompressible solver beside the thesis's WCSPH
 * (water.solver = dfsph; docs/water.md, DFSPH).  The same particles,
 * kernel, grid, wall images and ice boundary particles as
 * shared/water_sph.h; the pressure is not Tait's but the one that keeps
 * the density at rho0 and the velocity field divergence-free, found by
 * Jacobi iterations.  In pi = p / rho^2 (the kappa / rho of [BK17]):
 *
 *   a_i     = sum_j m_j (pi_i + pi_j) g d_ij  (+ ice: 2 pi_i)
 *   rate_i  = -sum_j m_j g d_ij . (f_i - f_j)  (ice: f_b = 0)
 *
 * where d_ij = x_i - x_j and grad W_ij = -g d_ij (thaw_water_grad): a_i is
 * the pressure acceleration, rate_i(v) = D rho_i / Dt, and dt^2 rate_i(a)
 * the density change the accelerations a make in one step.  The sums run
 * over the water and its wall images as WCSPH sees them: the image j' of
 * j mirrors x_j, moves with M f_j (M the mirror) and carries pi_j, so the
 * solve predicts the density the next step measures.  The ice is at rest
 * and mirrors pi_i, as in WCSPH's force.
 *
 * The Jacobi diagonal D_i = -d rate_i / d pi_i is exact (checked against
 * finite differences to every digit printed; the first version left the
 * images of i seen from the neighbours out, was 40 % low next to a wall and
 * let the floor layer sink).  With S_w, S_img, S_b the sums of m g d over
 * the water, all images and the ice, S_self the images of i itself:
 *
 *   A   = d a_i / d pi_i = S_w + S_img + S_self + 2 S_b
 *   D_i = (S_w + S_img + S_b) . A + m_i sum_j m_j |u_j|^2 - Q . A
 *   u_j = g d_ij + sum_j' g M d_ij'   (j != i)
 *   Q   = m_i sum_i' g M d_ii'        (i's own images)
 *
 * A Jacobi step is pi_i <- max(pi_i + omega r_i / (s D_i), 0) with r_i the
 * residual (rho* - rho0 + s rate_i(a), or D rho / Dt + s rate_i(a)) and s =
 * dt^2 (density) or dt (divergence), as SPlisHSPlasH relaxes it.
 *
 * No contraction, only + - * / sqrt, fixed visiting order: the CL path
 * matches the C twin bit for bit on an IEEE device, and the reductions
 * (THAW_WATER_DFSPH_CHUNK) sum in one order in both.
 */
#ifndef THAW_CL_SHARED_WATER_DFSPH_H
#define THAW_CL_SHARED_WATER_DFSPH_H

#include "shared/water_sph.h"

/* Jacobi relaxation: SPlisHSPlasH's 0.5. */
#define THAW_WATER_DFSPH_OMEGA 0.5f
/* Jacobi iterations a solve runs at least (SPlisHSPlasH's 2): one
 * alone stops on a mean error that the compressed floor layer hides. */
#define THAW_WATER_DFSPH_MIN_ITERATIONS 2
/* The warm start keeps this share of last step's pi (SPlisHSPlasH: 0.5). */
#define THAW_WATER_DFSPH_WARM 0.5f
/* A particle with fewer neighbours (water, images and ice within R) gets
 * no divergence pressure: its density sum is cut by the air, and making
 * its velocity divergence-free would glue the surface ([BK17] 3.2,
 * SPlisHSPlasH's 20 in 3D). */
#define THAW_WATER_DFSPH_MIN_NEIGHBOURS 20
/* Particles per partial sum of a reduction: each partial is summed in
 * index order, the partials in order by the host, in both paths. */
#define THAW_WATER_DFSPH_CHUNK 256

/* Sums over the wall images of neighbour j (as WCSPH sees them: each is
 * j mirrored, moving with j's mirrored velocity and carrying pi_j): of W,
 * of g d (grad W = -g d), of g d . (fi - M fj) with M the image's mirror,
 * of g M d (for j = i: the self image's share of the diagonal), and the
 * image count. */
struct thaw_water_dfsph_img {
	float w;
	thaw_f3 gd, gmd;
	float gdf;
	int n;
};

THAW_KFN struct thaw_water_dfsph_img thaw_water_dfsph_images(const struct thaw_water_k *k,
							     thaw_i32 near, thaw_f3 xi, thaw_f3 xj,
							     thaw_f3 fi, thaw_f3 fj)
{
	struct thaw_water_dfsph_img s;
	s.w = 0.0f;
	s.gd = thaw_f3_make(0.0f, 0.0f, 0.0f);
	s.gmd = s.gd;
	s.gdf = 0.0f;
	s.n = 0;
	float cx[3], cy[3], cz[3], sx[3], sy[3], sz[3];
	int nx = thaw_water_image_axis(k, near, 0, xi.x, xj.x, cx, sx);
	int ny = thaw_water_image_axis(k, near, 1, xi.y, xj.y, cy, sy);
	int nz = thaw_water_image_axis(k, near, 2, xi.z, xj.z, cz, sz);
	for (int oz = 0; oz < nz; oz++)
		for (int oy = 0; oy < ny; oy++)
			for (int ox = (oy || oz) ? 0 : 1; ox < nx; ox++) {
				thaw_f3 d = thaw_f3_sub(xi, thaw_f3_make(cx[ox], cy[oy], cz[oz]));
				float r2 = thaw_f3_dot(d, d);
				if (r2 >= k->radius2)
					continue;
				s.w += thaw_water_w(k, r2);
				s.n++;
				if (r2 < k->tie2)
					continue;
				float g = thaw_water_grad(k, r2);
				thaw_f3 md = thaw_f3_make(d.x * sx[ox], d.y * sy[oy], d.z * sz[oz]);
				thaw_f3 mf =
					thaw_f3_make(fj.x * sx[ox], fj.y * sy[oy], fj.z * sz[oz]);
				s.gd = thaw_f3_add(s.gd, thaw_f3_scale(d, g));
				s.gmd = thaw_f3_add(s.gmd, thaw_f3_scale(md, g));
				s.gdf += g * thaw_f3_dot(d, thaw_f3_sub(fi, mf));
			}
	return s;
}

/* d = x_i - x_j, or the pair's tie direction when they coincide. */
THAW_KFN thaw_f3 thaw_water_dfsph_d(const struct thaw_water_k *k, thaw_u32 i, thaw_u32 j, thaw_f3 d,
				    float *r2)
{
	if (*r2 < k->tie2) {
		d = thaw_water_tie(k, i, j);
		*r2 = thaw_f3_dot(d, d);
	}
	return d;
}

/*
 * [BK17] Eq. 11 for particle i, and its neighbour list for the solves:
 * the density (thaw_water_density's sum: water, its wall images, the
 * ice), the factor 1 / D_i (0 when D_i vanishes: a lone particle), the
 * neighbour count (water, images and ice within R) and, at i * stride,
 * one entry per water neighbour j within R (j = i too when i has images
 * of itself): j, me_j = m_j e_j and mh_j = m_j h_j, where
 *
 *   e_j = g d_ij + sum_j' g d_ij'    h_j = g d_ij + sum_j' g M d_ij'
 *
 * (no g d_ii term), so that with B = sum_j me_j + S_b
 *
 *   a_i     = pi_i (B + S_b) + sum_j pi_j me_j
 *   rate_i  = -B . f_i + sum_j mh_j . f_j
 *
 * (thaw_water_dfsph_list_accel, _list_rate).  lb[6 i..] = B, B + S_b.
 * list_n[i] is the true entry count; entries past stride are not stored,
 * and the caller redoes the pass with a longer stride.
 */
THAW_KFN void
thaw_water_dfsph_density(const struct thaw_water_k *k, thaw_u32 i, const THAW_GLOBAL float *pos,
			 const THAW_GLOBAL thaw_u32 *pvq, const THAW_GLOBAL thaw_u32 *cell_start,
			 const THAW_GLOBAL thaw_i32 *cell, const THAW_GLOBAL thaw_water_u8 *alive,
			 thaw_u32 stride, THAW_GLOBAL float *density, THAW_GLOBAL float *factor,
			 THAW_GLOBAL thaw_u32 *nbrs, THAW_GLOBAL thaw_u32 *list_n,
			 THAW_GLOBAL thaw_u32 *lj, THAW_GLOBAL float *lme, THAW_GLOBAL float *lmh,
			 THAW_GLOBAL float *lb)
{
	thaw_f3 xi = thaw_f3_load(pos, i), zero = thaw_f3_make(0.0f, 0.0f, 0.0f);
	thaw_i32 near = thaw_water_near_walls(k, xi);
	float water = 0.0f, sq = 0.0f, mi = (float)pvq[i] * k->mass_q;
	/* sum of me; me and mh of i's own images (S_self, Q) */
	thaw_f3 sme = zero, gself = zero, qself = zero;
	thaw_u32 n = 0, e = 0, base = i * stride;
	struct thaw_water_nbrs nb = thaw_water_nbrs_around(k, xi);
	for (thaw_i32 jn; (jn = thaw_water_nbrs_next(k, xi, pos, cell_start, &nb)) >= 0;) {
		thaw_u32 j = (thaw_u32)jn;
		thaw_f3 xj = thaw_f3_load(pos, j), d = thaw_f3_sub(xi, xj);
		float r2 = thaw_f3_dot(d, d);
		float m = (float)pvq[j] * k->mass_q, wj = thaw_water_w(k, r2);
		thaw_f3 ge = zero, gh = zero;
		if (near) {
			struct thaw_water_dfsph_img s =
				thaw_water_dfsph_images(k, near, xi, xj, zero, zero);
			wj += s.w;
			n += (thaw_u32)s.n;
			ge = s.gd;
			gh = s.gmd;
		}
		water += (float)pvq[j] * wj;
		if (j == i) {
			if (!near)
				continue;
			gself = thaw_f3_scale(ge, m);
			qself = thaw_f3_scale(gh, m);
		} else {
			n++;
			d = thaw_water_dfsph_d(k, i, j, d, &r2);
			thaw_f3 gd = thaw_f3_scale(d, thaw_water_grad(k, r2));
			ge = thaw_f3_add(ge, gd);
			gh = thaw_f3_add(gh, gd);
			sq += m * thaw_f3_dot(gh, gh); /* m_j |h_j|^2 */
		}
		thaw_f3 me = thaw_f3_scale(ge, m);
		sme = thaw_f3_add(sme, me);
		if (e < stride) {
			lj[base + e] = j;
			thaw_f3_store(lme, base + e, me);
			thaw_f3_store(lmh, base + e, thaw_f3_scale(gh, m));
		}
		e++;
	}
	float ice = 0.0f;
	thaw_f3 gice = zero;
	struct thaw_water_ices it_ice = thaw_water_ices_around(k, xi, k->radius);
	for (thaw_f3 d; thaw_water_ices_next_within(k, cell, alive, xi, &it_ice, &d);) {
		float r2 = thaw_f3_dot(d, d);
		if (r2 >= k->radius2)
			continue;
		ice += thaw_water_w(k, r2);
		gice = thaw_f3_add(gice, thaw_f3_scale(d, thaw_water_grad(k, r2)));
		n++;
	}
	/* A = d a_i / d pi_i (the self images carry pi_i twice, the ice
	 * mirrors it), B the sum rate_i weighs f_i with */
	thaw_f3 mice = thaw_f3_scale(gice, k->mass_ice);
	thaw_f3 b = thaw_f3_add(sme, mice), bs = thaw_f3_add(b, mice);
	thaw_f3 a = thaw_f3_add(bs, gself);
	float diag = thaw_f3_dot(b, a) + mi * sq - thaw_f3_dot(qself, a);
	density[i] = water * k->mass_q + ice * k->mass_ice;
	factor[i] = diag > 0.0f ? 1.0f / diag : 0.0f;
	nbrs[i] = n;
	list_n[i] = e;
	thaw_f3_store(lb, 2 * i, b);
	thaw_f3_store(lb, 2 * i + 1, bs);
}

/* rate_i(f) = D rho_i / Dt of the field f (velocities: [BK17] Eq. 9;
 * accelerations: the density change they make per dt^2), from i's list. */
THAW_KFN float thaw_water_dfsph_list_rate(thaw_u32 i, thaw_u32 stride, const THAW_GLOBAL float *f,
					  const THAW_GLOBAL thaw_u32 *list_n,
					  const THAW_GLOBAL thaw_u32 *lj,
					  const THAW_GLOBAL float *lmh, const THAW_GLOBAL float *lb)
{
	float sum = -thaw_f3_dot(thaw_f3_load(lb, 2 * i), thaw_f3_load(f, i));
	for (thaw_u32 e = i * stride, end = e + list_n[i]; e < end; e++)
		sum += thaw_f3_dot(thaw_f3_load(lmh, e), thaw_f3_load(f, lj[e]));
	return sum;
}

/* The pressure acceleration of particle i from pi = p / rho^2 ([BK17]
 * Eq. 4 in this form), from i's list. */
THAW_KFN thaw_f3 thaw_water_dfsph_list_accel(thaw_u32 i, thaw_u32 stride,
					     const THAW_GLOBAL float *pi,
					     const THAW_GLOBAL thaw_u32 *list_n,
					     const THAW_GLOBAL thaw_u32 *lj,
					     const THAW_GLOBAL float *lme,
					     const THAW_GLOBAL float *lb)
{
	thaw_f3 acc = thaw_f3_scale(thaw_f3_load(lb, 2 * i + 1), pi[i]);
	for (thaw_u32 e = i * stride, end = e + list_n[i]; e < end; e++)
		acc = thaw_f3_add(acc, thaw_f3_scale(thaw_f3_load(lme, e), pi[lj[e]]));
	return acc;
}

/*
 * One Jacobi step of [BK17] Algorithms 2 and 3 for particle i: src is the
 * error before the pressure (rho* - rho0, or D rho / Dt), rate its change
 * per `scale` (dt^2 or dt) from the current accelerations, so r = src +
 * scale rate is what is left; pi moves by omega r / (scale D_i), never
 * below 0 (the pressure only pushes).  Returns the error left, max(r, 0).
 */
THAW_KFN float thaw_water_dfsph_jacobi(float src, float rate, float scale, float factor,
				       THAW_GLOBAL float *pi)
{
	float r = src + scale * rate;
	*pi = fmaxf(*pi + THAW_WATER_DFSPH_OMEGA * r * factor / scale, 0.0f);
	return fmaxf(r, 0.0f);
}

/* The start of a solve: the source and the warm start (THAW_WATER_DFSPH_WARM
 * of last step's pi, kept as pi scale, so dt can change between steps),
 * only where the source compresses and, with min_nbrs, where the particle
 * has the neighbours (THAW_WATER_DFSPH_MIN_NEIGHBOURS). */
THAW_KFN float thaw_water_dfsph_warm(float src, float kept, float scale, thaw_u32 nbrs,
				     thaw_u32 min_nbrs)
{
	return src > 0.0f && nbrs >= min_nbrs ? THAW_WATER_DFSPH_WARM * kept / scale : 0.0f;
}

/*
 * The start of a solve for particle i: src[i] = D rho / Dt of the
 * velocities (divergence) or rho* - rho0 = rho + dt D rho / Dt - rho0
 * (density), and pi[i] warm-started from the pi scale kept in it, where
 * scale = dt (divergence) or dt^2.  A divergence solve leaves particles
 * with fewer than THAW_WATER_DFSPH_MIN_NEIGHBOURS out (src 0, pi 0).
 */
THAW_KFN void
thaw_water_dfsph_source(const struct thaw_water_k *k, thaw_u32 i, int divergence, thaw_u32 stride,
			const THAW_GLOBAL float *vel, const THAW_GLOBAL float *density,
			const THAW_GLOBAL thaw_u32 *nbrs, const THAW_GLOBAL thaw_u32 *list_n,
			const THAW_GLOBAL thaw_u32 *lj, const THAW_GLOBAL float *lmh,
			const THAW_GLOBAL float *lb, THAW_GLOBAL float *src, THAW_GLOBAL float *pi)
{
	float rate = thaw_water_dfsph_list_rate(i, stride, vel, list_n, lj, lmh, lb);
	float scale = divergence ? k->dt : k->dt * k->dt;
	thaw_u32 min_nbrs = divergence ? THAW_WATER_DFSPH_MIN_NEIGHBOURS : 0u;
	float s = divergence ? rate : density[i] - k->rho0 + k->dt * rate;
	if (nbrs[i] < min_nbrs)
		s = 0.0f;
	src[i] = s;
	pi[i] = thaw_water_dfsph_warm(s, pi[i], scale, nbrs[i], min_nbrs);
}

/* One Jacobi iteration's update of particle i (the accelerations acc of
 * the current pi are in): err[i] gets the error left. */
THAW_KFN void thaw_water_dfsph_relax(const struct thaw_water_k *k, thaw_u32 i, int divergence,
				     thaw_u32 stride, const THAW_GLOBAL float *acc,
				     const THAW_GLOBAL float *src, const THAW_GLOBAL float *factor,
				     const THAW_GLOBAL thaw_u32 *nbrs,
				     const THAW_GLOBAL thaw_u32 *list_n,
				     const THAW_GLOBAL thaw_u32 *lj, const THAW_GLOBAL float *lmh,
				     const THAW_GLOBAL float *lb, THAW_GLOBAL float *pi,
				     THAW_GLOBAL float *err)
{
	if (divergence && nbrs[i] < THAW_WATER_DFSPH_MIN_NEIGHBOURS) {
		err[i] = 0.0f;
		return;
	}
	float rate = thaw_water_dfsph_list_rate(i, stride, acc, list_n, lj, lmh, lb);
	float scale = divergence ? k->dt : k->dt * k->dt;
	err[i] = thaw_water_dfsph_jacobi(src[i], rate, scale, factor[i], &pi[i]);
}

/* Partial c of a reduction over n values: their sum in index order. */
THAW_KFN float thaw_water_dfsph_chunk_sum(thaw_u32 c, thaw_u32 n, const THAW_GLOBAL float *v)
{
	thaw_u32 end = (c + 1u) * THAW_WATER_DFSPH_CHUNK;
	float s = 0.0f;
	for (thaw_u32 i = c * THAW_WATER_DFSPH_CHUNK; i < end && i < n; i++)
		s += v[i];
	return s;
}

/* Partial c of the CFL's speed: max |v_i + dt a_i|^2 (SPlisHSPlasH's
 * speed after the non-pressure forces of the last step's dt). */
THAW_KFN float thaw_water_dfsph_chunk_speed2(thaw_u32 c, thaw_u32 n, float dt,
					     const THAW_GLOBAL float *vel,
					     const THAW_GLOBAL float *acc)
{
	thaw_u32 end = (c + 1u) * THAW_WATER_DFSPH_CHUNK;
	float s = 0.0f;
	for (thaw_u32 i = c * THAW_WATER_DFSPH_CHUNK; i < end && i < n; i++) {
		thaw_f3 v =
			thaw_f3_add(thaw_f3_load(vel, i), thaw_f3_scale(thaw_f3_load(acc, i), dt));
		s = fmaxf(s, thaw_f3_dot(v, v));
	}
	return s;
}

#endif
