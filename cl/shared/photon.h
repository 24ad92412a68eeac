/*
 * shared/photon.h — thermal photons (thesis 3.2.3, Eqs. 3.5-3.7): where
 * photon p of a source starts and where it goes, and the 3D-DDA walk
 * (Amanatides & Woo 1987) that finds the first live ice particle on its
 * path.  Included by cl/thermal.cl and src/thermal/thermal_ref.c.
 *
 * Everything is integer hashing, + - *, comparisons, floor and the
 * correctly rounded / and sqrt, so both paths send every photon through the same cells and
 * count the same hits.  cos and sin are a polynomial here for that reason:
 * OpenCL's built-ins are allowed a few ulp.
 */
#ifndef THAW_CL_SHARED_PHOTON_H
#define THAW_CL_SHARED_PHOTON_H

#include "shared/kfn.h"

#define THAW_PHOTON_RECTANGLE 0
#define THAW_PHOTON_SPHERE    1

/* One source for one step, filled by src/thermal/thermal_photon.c.  The
 * photons sit on an n_a x n_b grid: rectangle, (u, v) cells of its face;
 * sphere, strata of theta x u = cos(phi) (Eq. 3.7).  4-byte members only. */
struct thaw_photon_source {
	thaw_i32 shape; /* THAW_PHOTON_* */
	thaw_u32 n_a;	/* rectangle: cells along edge u; sphere: theta strata */
	thaw_u32 n_b;	/* rectangle: cells along edge v; sphere: u strata */
	thaw_u32 key;	/* hash of seed, step and source: this step's jitter */
	float inv_a;	/* 1 / n_a */
	float inv_b;	/* 1 / n_b */
	float radius;	/* sphere: r of Eq. 3.6, m */
	float c[3];	/* rectangle: corner; sphere: centre P_0; m */
	float u[3];	/* rectangle: full first edge, m */
	float v[3];	/* rectangle: full second edge, m */
	float n[3];	/* rectangle: emission direction (unit) */
};

/* The voxel lattice as the walk sees it. */
struct thaw_photon_grid {
	float origin[3]; /* m: min corner */
	float inv_h;	 /* 1/m */
	thaw_i32 dims[3];
	thaw_i32 pad;
};

/* min and max by comparison (no libm call in C; no NaN can reach them). */
THAW_KFN float thaw_photon_min(float a, float b)
{
	return a < b ? a : b;
}

THAW_KFN float thaw_photon_max(float a, float b)
{
	return a > b ? a : b;
}

/* A float in [0, 1) from the top 24 bits: exact, no rounding. */
THAW_KFN float thaw_photon_unit(thaw_u32 x)
{
	return (float)(x >> 8) * (1.0f / 16777216.0f);
}

/* cos and sin of 2 pi t for t in [0, 1]: quarter-turn reduction, then
 * Taylor series on [-pi/4, pi/4] (error below 2e-9, under float's ulp). */
THAW_KFN void thaw_photon_turn(float t, float *c, float *s)
{
	float x4 = 4.0f * t;
	int q = (int)floorf(x4 + 0.5f);
	float x = (x4 - (float)q) * 1.57079632679f;
	float x2 = x * x;
	float sn = x * (1.0f + x2 * (-1.0f / 6.0f +
				     x2 * (1.0f / 120.0f +
					   x2 * (-1.0f / 5040.0f + x2 * (1.0f / 362880.0f)))));
	float cs = 1.0f +
		   x2 * (-0.5f + x2 * (1.0f / 24.0f +
				       x2 * (-1.0f / 720.0f +
					     x2 * (1.0f / 40320.0f + x2 * (-1.0f / 3628800.0f)))));
	switch (q & 3) {
	case 0:
		*c = cs;
		*s = sn;
		break;
	case 1:
		*c = -sn;
		*s = cs;
		break;
	case 2:
		*c = -cs;
		*s = -sn;
		break;
	default:
		*c = sn;
		*s = -cs;
		break;
	}
}

/*
 * Photon p of source src: start *pos and direction *dir.  Rectangle: the
 * centre of grid cell (a, b) shifted by one jitter shared by the whole
 * step, so the grid stays uniform (every column under the face gets the
 * same count) but does not alias with the lattice from step to step;
 * direction the normal.  Sphere: a jittered point in stratum (a, b) of
 * theta in [0, 2 pi) and u in [-1, 1], P = P_0 + r B (Eqs. 3.6-3.7),
 * direction D_p = P - P_0, i.e. B.
 */
THAW_KFN void thaw_photon_emit(const struct thaw_photon_source *src, thaw_u32 p, thaw_f3 *pos,
			       thaw_f3 *dir)
{
	thaw_u32 a = p % src->n_a, b = p / src->n_a;
	if (src->shape == THAW_PHOTON_RECTANGLE) {
		thaw_u32 h = thaw_hash32(src->key);
		float fa = ((float)a + thaw_photon_unit(h)) * src->inv_a;
		thaw_u32 h2 = thaw_hash32(h ^ 0x68bc21ebu);
		float fb = ((float)b + thaw_photon_unit(h2)) * src->inv_b;
		*pos = thaw_f3_make(src->c[0] + fa * src->u[0] + fb * src->v[0],
				    src->c[1] + fa * src->u[1] + fb * src->v[1],
				    src->c[2] + fa * src->u[2] + fb * src->v[2]);
		*dir = thaw_f3_make(src->n[0], src->n[1], src->n[2]);
		return;
	}
	thaw_u32 h = thaw_hash32(src->key ^ thaw_hash32(p));
	float turns = ((float)a + thaw_photon_unit(h)) * src->inv_a;
	float u = -1.0f + 2.0f * (((float)b + thaw_photon_unit(thaw_hash32(h))) * src->inv_b);
	float ring = sqrtf(thaw_photon_max(1.0f - u * u, 0.0f));
	float c, s;
	thaw_photon_turn(turns, &c, &s);
	/* Eq. 3.7: B = (sqrt(1 - u^2) cos theta, sqrt(1 - u^2) sin theta, u) */
	*dir = thaw_f3_make(ring * c, ring * s, u);
	*pos = thaw_f3_make(src->c[0] + src->radius * dir->x, src->c[1] + src->radius * dir->y,
			    src->c[2] + src->radius * dir->z);
}

/*
 * Amanatides & Woo's 3D-DDA: walk the cells the ray pos + t dir (t >= 0)
 * crosses, in order, from where it enters the lattice.  Returns the first
 * cell's particle that is alive, or -1 when the ray leaves the lattice
 * first.  The walk is in lattice units, so a cell is [i, i + 1).
 */
THAW_KFN thaw_i32 thaw_photon_march(const struct thaw_photon_grid *g, thaw_f3 pos, thaw_f3 dir,
				    const THAW_GLOBAL thaw_i32 *cell,
				    const THAW_GLOBAL unsigned char *alive)
{
	float o[3], d[3], inv[3], tmax[3], tdelta[3];
	int c[3], step[3];
	o[0] = (pos.x - g->origin[0]) * g->inv_h;
	o[1] = (pos.y - g->origin[1]) * g->inv_h;
	o[2] = (pos.z - g->origin[2]) * g->inv_h;
	d[0] = dir.x;
	d[1] = dir.y;
	d[2] = dir.z;
	/* Clip to the lattice box (slab method). */
	float t0 = 0.0f, t1 = THAW_INFINITY;
	for (int a = 0; a < 3; a++) {
		float n = (float)g->dims[a];
		if (d[a] == 0.0f) {
			inv[a] = 0.0f;
			if (o[a] < 0.0f || o[a] >= n)
				return -1;
			continue;
		}
		inv[a] = 1.0f / d[a];
		float ta = (0.0f - o[a]) * inv[a], tb = (n - o[a]) * inv[a];
		t0 = thaw_photon_max(t0, thaw_photon_min(ta, tb));
		t1 = thaw_photon_min(t1, thaw_photon_max(ta, tb));
	}
	if (!(t0 < t1))
		return -1;
	for (int a = 0; a < 3; a++) {
		int ci = (int)floorf(o[a] + t0 * d[a]);
		/* the entry point may round onto the far face */
		ci = ci < 0 ? 0 : ci >= g->dims[a] ? g->dims[a] - 1 : ci;
		c[a] = ci;
		if (d[a] > 0.0f) {
			step[a] = 1;
			tmax[a] = ((float)(ci + 1) - o[a]) * inv[a];
			tdelta[a] = inv[a];
		} else if (d[a] < 0.0f) {
			step[a] = -1;
			tmax[a] = ((float)ci - o[a]) * inv[a];
			tdelta[a] = -inv[a];
		} else {
			step[a] = 0;
			tmax[a] = THAW_INFINITY;
			tdelta[a] = THAW_INFINITY;
		}
	}
	int limit = g->dims[0] + g->dims[1] + g->dims[2] + 3;
	for (int it = 0; it < limit; it++) {
		thaw_i32 j = cell[(c[2] * g->dims[1] + c[1]) * g->dims[0] + c[0]];
		if (j >= 0 && alive[j])
			return j;
		int a = tmax[0] <= tmax[1] ? (tmax[0] <= tmax[2] ? 0 : 2)
					   : (tmax[1] <= tmax[2] ? 1 : 2);
		if (tmax[a] > t1)
			return -1;
		c[a] += step[a];
		if (c[a] < 0 || c[a] >= g->dims[a])
			return -1;
		tmax[a] += tdelta[a];
	}
	return -1;
}

#endif
