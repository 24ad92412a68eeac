/*
 * shared/thermal.h — per-particle heat and phase maths (thesis 3.2, 3.3),
 * included by cl/thermal.cl and by src/thermal/thermal_ref.c.
 *
 * One substep of one particle is two passes:
 *   gather: q = air (Eq. 3.3) + photon heat (Eq. 3.5, marched before the
 *           step by shared/photon.h) + conduction (Eqs. 3.1-3.2), all from
 *           the temperatures at the start of the substep;
 *   apply:  q, plus the heat earlier substeps could not store in float, is
 *           split between temperature and latent heat (Eqs. 3.4, 3.8-3.10)
 *           and a melted particle is removed.
 * Conduction reads the neighbours' old temperature, so apply may only run
 * once every gather is done: two kernels, two loops in the C twin.
 *
 * Only + - * and the correctly rounded / and sqrt appear here, every
 * reciprocal of a constant is made on the host, and contraction is off on
 * both sides, so C and OpenCL agree bit for bit (docs/thermal.md).
 */
#ifndef THAW_CL_SHARED_THERMAL_H
#define THAW_CL_SHARED_THERMAL_H

#include "shared/kfn.h"

#ifdef __OPENCL_VERSION__
typedef uchar thaw_thermal_u8;
#else
typedef uint8_t thaw_thermal_u8;
#endif

/* Conduction models as the kernels see them (src/thermal/thermal.c maps
 * enum thaw_conduction onto these). */
#define THAW_K_COND_NONE   0
#define THAW_K_COND_SPH	   1 /* Cleary & Monaghan, harmonic-mean k */
#define THAW_K_COND_THESIS 2 /* Eq. 3.1 as printed: C_d of particle i */

/* dA of Eq. 3.3 as the kernels see it (enum thaw_air_area mapped onto
 * these by src/thermal/thermal.c). */
#define THAW_K_AREA_FACES   0 /* the thesis: exposed faces times h^2 */
#define THAW_K_AREA_SURFACE 1 /* each exposed face weighted by |n_a| of the surface */

/* How far along a face's axis the surface area looks for the neighbouring
 * columns' faces (docs/thermal.md, *Air*): slopes up to 4 are resolved. */
#define THAW_AREA_REACH 4
/* The most a particle's area may fall with its melted fraction, as the
 * exponent p of (1 - f)^p: 2/3 is a lone cube's, the most convex a
 * lattice particle is (float sums may overshoot it by an ulp). */
#define THAW_AREA_P_MAX (2.0f / 3.0f)
/* The curvature's height function (thaw_thermal_curvature): (2W + 1)^2
 * columns of 2 (2W + 1) + 1 cells, W = 3; neighbouring columns may differ by
 * at most one cell (a steeper surface is another axis's). */
#define THAW_CURV_W    3
#define THAW_CURV_JUMP 1

/* Per-call constants, filled by the host's one setup function
 * (src/thermal/thermal.c) for both paths.  4-byte members only, so the
 * layout is the same in C and OpenCL C and it travels as one argument. */
struct thaw_thermal_k {
	float dt;	    /* s, one substep */
	float t_air;	    /* K */
	float air_coeff;    /* h_air h^2 dt: J/K per exposed face per substep */
	float t_melt;	    /* K, 273.15 */
	float heat_cap;	    /* C = c m = c rho h^3, J/K */
	float inv_heat_cap; /* 1/C */
	float e_total;	    /* J, Eq. 3.9: L m */
	float inv_e_total;  /* 1/E_total */
	float v_d;	    /* m^3 of water one melted particle holds (docs/thermal.md) */
	thaw_i32 cond;	    /* THAW_K_COND_* */
	thaw_i32 faces;	    /* 1: every neighbour is a face one, reached through nbr[] */
	thaw_i32 offsets;   /* entries of the offset table when faces == 0 */
	float w_face;	    /* m: weight of a face neighbour when faces == 1 */
	float k_ice;	    /* W/(m K): conductivity of ice (thesis: rho c C_d) */
	float k_water;	    /* W/(m K): the same for a fully melted particle */
	thaw_i32 dims[3];   /* lattice cells */
	thaw_i32 photons;   /* 1: photon_q[] holds heat for this substep */
	thaw_i32 air_area;  /* THAW_K_AREA_*: what dA of Eq. 3.3 is */
	thaw_i32 curvature; /* 1: SURFACE's curvature term (thermal.curvature) */
};

/* One lattice neighbour of the conduction stencil: cell offset and the
 * weight V^2 K(r) in metres (K from Eq. 3.2 or the SPH kernel, see
 * src/thermal/thermal_stencil.c). */
struct thaw_thermal_offset {
	thaw_i32 dx, dy, dz;
	float w;
};

/* What one work-group of the CL tally adds up; the C twin sums in double. */
struct thaw_thermal_partial {
	float heat;	  /* J taken up by the particles: C dT + dE */
	float water;	  /* m^3 held by the particles removed */
	float residual;	  /* J computed but not yet in the float state */
	thaw_u32 removed; /* particles removed */
};

/* Thesis 3.2.2: faces touching the air are 6 minus the neighbours. */
THAW_KFN int thaw_thermal_exposed_faces(const THAW_GLOBAL thaw_i32 *nbr, thaw_u32 i)
{
	int faces = 0;
	for (int k = 0; k < 6; k++)
		faces += nbr[6 * i + k] < 0;
	return faces;
}

/* Eq. 3.3 in SI: Q = h_air (T_air - T) dA dt with dA = area h^2 (area in
 * faces: the exposed faces, or thaw_thermal_surface_area's); joules. */
THAW_KFN float thaw_thermal_air_heat(const struct thaw_thermal_k *k, float t, float area)
{
	return k->air_coeff * area * (k->t_air - t);
}

/* Is lattice cell (x, y, z) a live particle?  Past the lattice is air. */
THAW_KFN int thaw_thermal_ice_at(const struct thaw_thermal_k *k, const THAW_GLOBAL thaw_i32 *cell,
				 const THAW_GLOBAL thaw_thermal_u8 *alive, int x, int y, int z)
{
	if (x < 0 || y < 0 || z < 0 || x >= k->dims[0] || y >= k->dims[1] || z >= k->dims[2])
		return 0;
	thaw_i32 j = cell[(z * k->dims[1] + y) * k->dims[0] + x];
	return j >= 0 && alive[j];
}

/* Cell c + t s e_a + q e_b, for the height search below. */
THAW_KFN int thaw_thermal_ice_off(const struct thaw_thermal_k *k, const THAW_GLOBAL thaw_i32 *cell,
				  const THAW_GLOBAL thaw_thermal_u8 *alive, const int *c, int a,
				  int s, int t, int b, int q)
{
	int p[3] = {c[0], c[1], c[2]};
	p[a] += s * t;
	p[b] += q;
	return thaw_thermal_ice_at(k, cell, alive, p[0], p[1], p[2]);
}

/*
 * The height, along s e_a, of the face of the surface in the column next to
 * cell c (one cell along e_b, side q): the nearest t in [-D, D] whose cell is
 * ice and the next one along s e_a is not.  0 when the column has no such
 * face within D: the surface ends there (an edge) or is steeper than D.
 */
THAW_KFN int thaw_thermal_face_height(const struct thaw_thermal_k *k,
				      const THAW_GLOBAL thaw_i32 *cell,
				      const THAW_GLOBAL thaw_thermal_u8 *alive, const int *c, int a,
				      int s, int b, int q, int *height)
{
	for (int t = 0; t <= THAW_AREA_REACH; t++)
		for (int sign = -1; sign <= 1; sign += 2) {
			int u = sign * t;
			if (t == 0 && sign > 0)
				continue;
			if (thaw_thermal_ice_off(k, cell, alive, c, a, s, u, b, q) &&
			    !thaw_thermal_ice_off(k, cell, alive, c, a, s, u + 1, b, q)) {
				*height = u;
				return 1;
			}
		}
	return 0;
}

/* The surface's slope along e_b at an exposed face s e_a of cell c, from
 * the face heights of the columns either side (central where both exist,
 * one-sided where one does, 0 at an edge).  edge[q] (q = 0: side -1, 1:
 * side +1) is 1 where that column has no face and the cell beside c is air:
 * the face ends there in a convex edge of the particle itself. */
THAW_KFN float thaw_thermal_face_slope(const struct thaw_thermal_k *k,
				       const THAW_GLOBAL thaw_i32 *cell,
				       const THAW_GLOBAL thaw_thermal_u8 *alive, const int *c,
				       int a, int s, int b, int *edge)
{
	int hp = 0, hm = 0;
	int up = thaw_thermal_face_height(k, cell, alive, c, a, s, b, 1, &hp);
	int down = thaw_thermal_face_height(k, cell, alive, c, a, s, b, -1, &hm);
	edge[0] = !down && !thaw_thermal_ice_off(k, cell, alive, c, a, s, 0, b, -1);
	edge[1] = !up && !thaw_thermal_ice_off(k, cell, alive, c, a, s, 0, b, 1);
	if (up && down)
		return 0.5f * (float)(hp - hm);
	return up ? (float)hp : down ? (float)-hm : 0.0f;
}

/* tan(phi / 2) of the angle phi between two unit normals, phi at most 90°
 * (a sharper edge than the lattice's own is not resolved). */
THAW_KFN float thaw_thermal_half_turn(const float *n, const float *m)
{
	float cphi = n[0] * m[0] + n[1] * m[1] + n[2] * m[2];
	cphi = cphi < 0.0f ? 0.0f : cphi > 1.0f ? 1.0f : cphi;
	return sqrtf((1.0f - cphi) / (1.0f + cphi));
}

/* Ice fraction of lattice cell p: 1 - E_ratio of a live particle (Eq.
 * 3.8), 0 for air and past the lattice. */
THAW_KFN float thaw_thermal_ice_fraction(const struct thaw_thermal_k *k,
					 const THAW_GLOBAL thaw_i32 *cell,
					 const THAW_GLOBAL thaw_thermal_u8 *alive,
					 const THAW_GLOBAL float *latent, const int *p)
{
	if (!thaw_thermal_ice_at(k, cell, alive, p[0], p[1], p[2]))
		return 0.0f;
	thaw_i32 j = cell[(p[2] * k->dims[1] + p[1]) * k->dims[0] + p[0]];
	float r = latent[j] * k->inv_e_total;
	return r >= 1.0f ? 0.0f : r <= 0.0f ? 1.0f : 1.0f - r;
}

/* Volume-of-fluid height of the column through c + u e_b + v e_e (b, e
 * the axes after a) along s e_a: the sum of the ice fractions of its cells
 * t = -L..L (L = 2 THAW_CURV_W + 1).  1 when the column crosses the surface:
 * it starts in ice and ends in air. */
THAW_KFN int thaw_thermal_column(const struct thaw_thermal_k *k, const THAW_GLOBAL thaw_i32 *cell,
				 const THAW_GLOBAL thaw_thermal_u8 *alive,
				 const THAW_GLOBAL float *latent, const int *c, int a, int s, int u,
				 int v, float *height, int *cells)
{
	const int len = 2 * THAW_CURV_W + 1;
	int b = (a + 1) % 3, e = (a + 2) % 3;
	float sum = 0.0f;
	int ok = 1, n = 0;
	for (int t = -len; t <= len; t++) {
		int p[3] = {c[0], c[1], c[2]};
		p[a] += s * t;
		p[b] += u;
		p[e] += v;
		float fr = thaw_thermal_ice_fraction(k, cell, alive, latent, p);
		int ice = thaw_thermal_ice_at(k, cell, alive, p[0], p[1], p[2]);
		if (t == -len && !ice)
			ok = 0;
		n += ice;
		if (t == len && fr != 0.0f)
			ok = 0;
		sum += fr;
	}
	*height = sum;
	*cells = n;
	return ok;
}

/*
 * The mean curvature kappa = div n (outward n, in 1/h: 2/R on a sphere of
 * R cells) of the ice surface at cell c, from a volume-of-fluid height
 * function (Cummins, Francois & Kothe 2005; Popinet 2009): along the axis
 * a of the normal m's largest component (the others in turn where that
 * fails), the heights H(u, v) of the (2W + 1)^2 columns around c, W =
 * THAW_CURV_W; a quadratic fitted to them by least squares (on the
 * product grid its moments decouple); kappa = -(H_uu (1 + H_v^2) + H_vv
 * (1 + H_u^2) - 2 H_uv H_u H_v) / (1 + H_u^2 + H_v^2)^(3/2).  An axis
 * fails where a column does not cross the surface or two neighbouring
 * columns differ by more than THAW_CURV_JUMP: the stencil reaches a body's
 * edge or corner, or a body thinner than it.  Returns 0 where every axis
 * fails (*kappa untouched).
 */
THAW_KFN int thaw_thermal_curvature(const struct thaw_thermal_k *k,
				    const THAW_GLOBAL thaw_i32 *cell,
				    const THAW_GLOBAL thaw_thermal_u8 *alive,
				    const THAW_GLOBAL float *latent, const int *c, const float *m,
				    float *kappa)
{
	const int w = THAW_CURV_W;
	float am[3], hs[2 * THAW_CURV_W + 1][2 * THAW_CURV_W + 1];
	int hn[2 * THAW_CURV_W + 1][2 * THAW_CURV_W + 1];
	int order[3] = {0, 1, 2};
	for (int d = 0; d < 3; d++)
		am[d] = m[d] < 0.0f ? -m[d] : m[d];
	for (int x = 0; x < 2; x++)
		for (int y = 0; y < 2 - x; y++)
			if (am[order[y + 1]] > am[order[y]]) {
				int t = order[y];
				order[y] = order[y + 1];
				order[y + 1] = t;
			}
	for (int o = 0; o < 3; o++) {
		int a = order[o], s = m[a] > 0.0f ? 1 : -1, ok = 1;
		if (am[a] == 0.0f)
			break;
		for (int u = -w; u <= w && ok; u++)
			for (int v = -w; v <= w && ok; v++)
				ok = thaw_thermal_column(k, cell, alive, latent, c, a, s, u, v,
							 &hs[u + w][v + w], &hn[u + w][v + w]);
		for (int u = 0; u <= 2 * w && ok; u++)
			for (int v = 0; v < 2 * w && ok; v++) {
				int d1 = hn[u][v + 1] - hn[u][v], d2 = hn[v + 1][u] - hn[v][u];
				ok = d1 <= THAW_CURV_JUMP && d1 >= -THAW_CURV_JUMP &&
				     d2 <= THAW_CURV_JUMP && d2 >= -THAW_CURV_JUMP;
			}
		if (!ok)
			continue;
		/* grid moments: sum u^2, sum (u^2 - mean u^2)^2, per axis */
		float n = (float)(2 * w + 1), mean2 = 0.0f, m2 = 0.0f, m4 = 0.0f;
		for (int u = -w; u <= w; u++)
			mean2 += (float)(u * u);
		mean2 = mean2 / n;
		float su = 0.0f, sv = 0.0f, suv = 0.0f, suu = 0.0f, svv = 0.0f;
		for (int u = -w; u <= w; u++) {
			float fu = (float)u, cu = fu * fu - mean2;
			m2 += fu * fu;
			m4 += cu * cu;
			for (int v = -w; v <= w; v++) {
				float fv = (float)v, cv = fv * fv - mean2, z = hs[u + w][v + w];
				su += fu * z;
				sv += fv * z;
				suv += fu * fv * z;
				suu += cu * z;
				svv += cv * z;
			}
		}
		float hu = su / (m2 * n), hv = sv / (m2 * n), huv = suv / (m2 * m2);
		float huu = 2.0f * suu / (m4 * n), hvv = 2.0f * svv / (m4 * n);
		float g = 1.0f + hu * hu + hv * hv;
		*kappa = -(huu * (1.0f + hv * hv) + hvv * (1.0f + hu * hu) - 2.0f * huv * hu * hv) /
			 (g * sqrtf(g));
		return 1;
	}
	return 0;
}

/*
 * Eq. 3.3's dA from the true surface, in faces (h^2), as two numbers:
 * out[0] = a0, the area of the particle's smooth surface, and out[1] = p,
 * how that area falls as the particle melts (thaw_thermal_melt_area).
 *
 * a0: a staircase over a surface of unit normal n shows |n_a| exposed faces
 * along axis a per unit of its area, so weighting each face by its |n_a|
 * counts sum_a n_a^2 = 1: the surface's area.  n at a face along a comes
 * from the surface seen as a height field over the other two axes, x_a =
 * X(x_b, x_c): |n_a| = 1 / sqrt(1 + X_b^2 + X_c^2), the slopes from the
 * neighbouring columns' face heights.  A flat face, and a box's faces up to
 * their edges, weigh 1.
 *
 * p: as the particle melts, its ice moves in by delta (cells) from every
 * exposed face.  Where a face ends in a convex edge of the particle itself
 * (the next column has no face and the particle's own face along e_b
 * meets it), the face's width shrinks by delta tan(phi/2), phi the turn
 * between the two faces' normals (an offset polygon): tan 45° = 1 at a
 * box's edge, 0 between two steps of one staircase.  The area falls as
 * a0 - a1 delta, a1 = sum_f w_f sum tan(phi/2); a layer of area a0 and
 * volume 1 has delta = f / a0 at melted fraction f, so the area is
 * a0 (1 - f)^p to first order, p = a1 / a0^2.  A box's edge particle
 * (p = 1/2), its corner and a lone particle (2/3) shrink exactly so, the
 * box keeps its shape and its faces recede at one speed; a face without an
 * edge (p = 0) keeps its area.
 *
 * On a curved surface the ice delta inside the faces has the area
 * a0 (1 - kappa delta) to first order, kappa = div n (Steiner's formula for
 * an inward offset), so where the height function holds
 * (thaw_thermal_curvature) p = kappa / a0 replaces the edges' term, which
 * counts part of the same loss; elsewhere (edges, corners, a body thinner
 * than the stencil) the edges' term stays.  p is clamped to [0, 2/3]: a
 * concave surface's area would grow, and that is not modelled.
 */
THAW_KFN void thaw_thermal_surface_area(const struct thaw_thermal_k *k, thaw_u32 i,
					const THAW_GLOBAL thaw_i32 *nbr,
					const THAW_GLOBAL thaw_i32 *ijk,
					const THAW_GLOBAL thaw_i32 *cell,
					const THAW_GLOBAL thaw_thermal_u8 *alive,
					const THAW_GLOBAL float *latent, float *out)
{
	int c[3] = {ijk[3 * i], ijk[3 * i + 1], ijk[3 * i + 2]};
	float n[6][3], w[6];
	int edge[6][2][2];
	float a0 = 0.0f, a1 = 0.0f;
	for (int f = 0; f < 6; f++) {
		w[f] = 0.0f;
		if (nbr[6 * i + f] >= 0)
			continue;
		int a = f / 2, s = f % 2 ? 1 : -1; /* nbr order: -x +x -y +y -z +z */
		int b1 = (a + 1) % 3, b2 = (a + 2) % 3;
		float s1 = thaw_thermal_face_slope(k, cell, alive, c, a, s, b1, edge[f][0]);
		float s2 = thaw_thermal_face_slope(k, cell, alive, c, a, s, b2, edge[f][1]);
		w[f] = 1.0f / sqrtf(1.0f + s1 * s1 + s2 * s2);
		/* the outward normal of x_a s = X(x_b, x_c) */
		n[f][a] = (float)s * w[f];
		n[f][b1] = -s1 * w[f];
		n[f][b2] = -s2 * w[f];
		a0 += w[f];
	}
	for (int f = 0; f < 6; f++) {
		if (w[f] == 0.0f)
			continue;
		float shrink = 0.0f;
		for (int j = 0; j < 2; j++) {
			int b = (f / 2 + 1 + j) % 3;
			for (int q = 0; q < 2; q++)
				if (edge[f][j][q] && w[2 * b + q] != 0.0f)
					shrink += thaw_thermal_half_turn(n[f], n[2 * b + q]);
		}
		a1 += w[f] * shrink;
	}
	float p = a0 > 0.0f ? a1 / (a0 * a0) : 0.0f;
	if (a0 > 0.0f && k->curvature) {
		/* the area-weighted normal picks the height function's axis */
		float m[3] = {0.0f, 0.0f, 0.0f};
		for (int f = 0; f < 6; f++)
			if (w[f] != 0.0f)
				for (int d = 0; d < 3; d++)
					m[d] += w[f] * n[f][d];
		float kappa = 0.0f;
		if (thaw_thermal_curvature(k, cell, alive, latent, c, m, &kappa))
			p = kappa / a0; /* the smooth surface's loss replaces the edges' */
	}
	p = p < 0.0f ? 0.0f : p;
	out[0] = a0;
	out[1] = p > THAW_AREA_P_MAX ? THAW_AREA_P_MAX : p;
}

/* x^p for x in (0, 1] and 0 <= p <= 1 from + - * / alone, so C and
 * OpenCL agree bit for bit: x = m 2^e with m in [1/2, 1), ln m from the
 * atanh series (|z| <= 1/3, 7 terms: 1e-8), then exp by powers of 2 and a
 * degree-9 Taylor series on |r| <= ln2 / 2: within 2e-6 of pow. */
THAW_KFN float thaw_thermal_pow01(float x, float p)
{
	const float ln2 = 0.693147181f, inv_ln2 = 1.44269504f;
	if (x >= 1.0f || p == 0.0f)
		return 1.0f;
	if (x < 1e-30f)
		x = 1e-30f;
	int e = 0;
	while (x < 0.5f) {
		x = x * 2.0f;
		e--;
	}
	float z = (x - 1.0f) / (x + 1.0f), z2 = z * z;
	/* 2 atanh z = 2 (z + z^3/3 + ... + z^13/13) */
	float series = 0.153846154f;
	series = series * z2 + 0.181818182f;
	series = series * z2 + 0.222222222f;
	series = series * z2 + 0.285714286f;
	series = series * z2 + 0.4f;
	series = series * z2 + 0.666666667f;
	series = (series * z2 + 2.0f) * z;
	float y = p * ((float)e * ln2 + series); /* p ln x, in [-70, 0] */
	int m = (int)(y * inv_ln2 - 0.5f);
	float r = y - (float)m * ln2;
	/* e^r = sum r^k / k!, k <= 9 */
	float ex = 2.75573192e-6f;
	ex = ex * r + 2.48015873e-5f;
	ex = ex * r + 1.98412698e-4f;
	ex = ex * r + 1.38888889e-3f;
	ex = ex * r + 8.33333333e-3f;
	ex = ex * r + 4.16666667e-2f;
	ex = ex * r + 0.166666667f;
	ex = ex * r + 0.5f;
	ex = ex * r + 1.0f;
	ex = ex * r + 1.0f;
	for (; m < 0; m++)
		ex = ex * 0.5f;
	return ex;
}

/* dA of a particle with smooth-surface area a0 and shrink exponent p
 * (thaw_thermal_surface_area) when a fraction f of it has melted:
 * a0 (1 - f)^p, at most its exposed faces (the stability limit's bound). */
THAW_KFN float thaw_thermal_melt_area(float a0, float p, float f, int faces)
{
	float a = a0 * thaw_thermal_pow01(1.0f - f, p);
	return a > (float)faces ? (float)faces : a;
}

/* A removal changes the area of every particle whose height search reads
 * its cell: within THAW_AREA_REACH + 1 along one axis and one cell off it.
 * Mark them, so the next gather works their area out again. */
THAW_KFN void thaw_thermal_area_touch(const struct thaw_thermal_k *k, thaw_u32 i,
				      const THAW_GLOBAL thaw_i32 *ijk,
				      const THAW_GLOBAL thaw_i32 *cell,
				      THAW_GLOBAL thaw_thermal_u8 *dirty)
{
	const int reach = THAW_AREA_REACH + 1;
	int c[3] = {ijk[3 * i], ijk[3 * i + 1], ijk[3 * i + 2]};
	for (int a = 0; a < 3; a++)
		for (int side = 0; side < 5; side++) {
			/* the column itself, then one cell off it along each other axis */
			int p[3] = {c[0], c[1], c[2]};
			if (side)
				p[(a + 1 + (side - 1) / 2) % 3] += side % 2 ? 1 : -1;
			for (int t = -reach; t <= reach; t++) {
				int x = p[0], y = p[1], z = p[2];
				if (a == 0)
					x += t;
				else if (a == 1)
					y += t;
				else
					z += t;
				if (x < 0 || y < 0 || z < 0 || x >= k->dims[0] || y >= k->dims[1] ||
				    z >= k->dims[2])
					continue;
				thaw_i32 j = cell[(z * k->dims[1] + y) * k->dims[0] + x];
				/* Every writer stores the same 1: the order is moot. */
				if (j >= 0)
					dirty[j] = 1;
			}
		}
}

/* Comparisons, not fminf/fmaxf: C compilers call libm for those (they
 * must order NaNs), and this runs for every neighbour of every particle. */
THAW_KFN float thaw_thermal_clamp01(float x)
{
	return x < 0.0f ? 0.0f : x > 1.0f ? 1.0f : x;
}

/* Eq. 3.8, clamped to [0, 1] for the water volume it drives. */
THAW_KFN float thaw_thermal_energy_ratio(const struct thaw_thermal_k *k, float e)
{
	return thaw_thermal_clamp01(e * k->inv_e_total);
}

/* The phase-dependent constant of Eq. 3.1, linear in the water fraction
 * E_ratio between the ice and the water value. */
THAW_KFN float thaw_thermal_phase_k(const struct thaw_thermal_k *k, float e)
{
	return k->k_ice + thaw_thermal_energy_ratio(k, e) * (k->k_water - k->k_ice);
}

/* Conductivity between i and j.  SPH: the harmonic mean (Cleary &
 * Monaghan's 4 k_i k_j / (k_i + k_j) is it times the 2 the weights carry),
 * which keeps the flux continuous across a phase boundary and is
 * symmetric, so what i gains j loses exactly.  Thesis: C_d of i alone. */
THAW_KFN float thaw_thermal_pair_k(const struct thaw_thermal_k *k, float ki, float kj)
{
	if (k->cond == THAW_K_COND_THESIS || ki == kj)
		return ki;
	return 2.0f * ki * kj / (ki + kj);
}

/* Eq. 3.1 (thesis) or its SPH form, times C: heat in joules that particle i
 * at temperature ti takes from its live lattice neighbours this substep. */
THAW_KFN float
thaw_thermal_conduction(const struct thaw_thermal_k *k,
			THAW_CONSTANT struct thaw_thermal_offset *offs, thaw_u32 i, float ti,
			float ki, const THAW_GLOBAL thaw_i32 *ijk, const THAW_GLOBAL thaw_i32 *cell,
			const THAW_GLOBAL thaw_i32 *nbr, const THAW_GLOBAL float *temperature,
			const THAW_GLOBAL float *latent, const THAW_GLOBAL thaw_thermal_u8 *alive)
{
	float sum = 0.0f;
	int sph = k->cond == THAW_K_COND_SPH;
	if (k->faces) {
		/* nbr[] is pruned already: every entry >= 0 is alive. */
		for (int f = 0; f < 6; f++) {
			thaw_i32 j = nbr[6 * i + f];
			if (j < 0)
				continue;
			float kj = sph ? thaw_thermal_phase_k(k, latent[j]) : ki;
			sum += k->w_face * thaw_thermal_pair_k(k, ki, kj) * (temperature[j] - ti);
		}
	} else {
		int x = ijk[3 * i], y = ijk[3 * i + 1], z = ijk[3 * i + 2];
		for (int o = 0; o < k->offsets; o++) {
			int xj = x + offs[o].dx, yj = y + offs[o].dy, zj = z + offs[o].dz;
			if (xj < 0 || yj < 0 || zj < 0 || xj >= k->dims[0] || yj >= k->dims[1] ||
			    zj >= k->dims[2])
				continue;
			thaw_i32 j = cell[(zj * k->dims[1] + yj) * k->dims[0] + xj];
			if (j < 0 || !alive[j])
				continue;
			float kj = sph ? thaw_thermal_phase_k(k, latent[j]) : ki;
			sum += offs[o].w * thaw_thermal_pair_k(k, ki, kj) * (temperature[j] - ti);
		}
	}
	return k->dt * sum;
}

/* Thesis 3.3 step 2 for particle i's own list: a removed particle is
 * nobody's neighbour.  Writes only what changes, to spare the traffic. */
THAW_KFN void thaw_thermal_prune_neighbours(thaw_u32 i, THAW_GLOBAL thaw_i32 *nbr,
					    const THAW_GLOBAL thaw_thermal_u8 *alive)
{
	for (int k = 0; k < 6; k++) {
		thaw_i32 j = nbr[6 * i + k];
		if (j >= 0 && !alive[j])
			nbr[6 * i + k] = -1;
	}
}

/*
 * Gather pass for live particle i: prune its neighbour list (removals of
 * the last substep, so the air sees the faces they uncovered), then add up
 * this substep's heat.  The air part alone goes to *air for the energy
 * account.  Photon heat is taken once and cleared.
 */
THAW_KFN float
thaw_thermal_gather(const struct thaw_thermal_k *k, THAW_CONSTANT struct thaw_thermal_offset *offs,
		    thaw_u32 i, const THAW_GLOBAL thaw_i32 *ijk, const THAW_GLOBAL thaw_i32 *cell,
		    THAW_GLOBAL thaw_i32 *nbr, const THAW_GLOBAL float *temperature,
		    const THAW_GLOBAL float *latent, const THAW_GLOBAL thaw_thermal_u8 *alive,
		    THAW_GLOBAL float *photon_q, THAW_GLOBAL float *area,
		    THAW_GLOBAL thaw_thermal_u8 *dirty, float *air)
{
	thaw_thermal_prune_neighbours(i, nbr, alive);
	float t = temperature[i];
	int faces = thaw_thermal_exposed_faces(nbr, i);
	float da = (float)faces;
	if (k->air_area == THAW_K_AREA_SURFACE) {
		/* Worked out again only when a removal nearby touched it. */
		if (dirty[i]) {
			float ap[2];
			thaw_thermal_surface_area(k, i, nbr, ijk, cell, alive, latent, ap);
			area[2 * i] = ap[0];
			area[2 * i + 1] = ap[1];
			dirty[i] = 0;
		}
		da = thaw_thermal_melt_area(area[2 * i], area[2 * i + 1],
					    thaw_thermal_energy_ratio(k, latent[i]), faces);
	}
	float a = thaw_thermal_air_heat(k, t, da); /* Eq. 3.3 */
	float q = a;
	if (k->photons) {
		float p = photon_q[i]; /* Eq. 3.5: E_p times the photons that hit i */
		if (p != 0.0f) {
			q += p;
			photon_q[i] = 0.0f;
		}
	}
	if (k->cond != THAW_K_COND_NONE)
		q += thaw_thermal_conduction(k, offs, i, t, thaw_thermal_phase_k(k, latent[i]), ijk,
					     cell, nbr, temperature, latent, alive);
	*air = a;
	return q;
}

/*
 * Eqs. 3.4 and 3.8-3.10: put q joules into a particle in state (t, e, w).
 * Heat first warms the particle up to the melting point and the rest becomes
 * latent heat; cold (q < 0) takes latent heat back first and only then cools
 * below 0 °C.  Nothing is clamped away, so C dT + dE = q to float rounding.
 * Returns 1 when the particle has melted (E_ratio >= 1).
 */
THAW_KFN int thaw_thermal_apply_heat(const struct thaw_thermal_k *k, float q, float *t, float *e,
				     float *w)
{
	float t0 = *t, e0 = *e;
	float r0 = thaw_thermal_energy_ratio(k, e0);

	if (q >= 0.0f) {
		/* Eq. 3.4 up to 0 °C; a particle above 0 °C has a negative
		 * need, so its surplus moves into latent heat too. */
		float need = k->heat_cap * (k->t_melt - t0);
		if (q <= need) {
			*t = t0 + q * k->inv_heat_cap;
		} else {
			*t = k->t_melt;
			*e = e0 + (q - need);
		}
	} else if (e0 + q >= 0.0f) {
		*e = e0 + q;
	} else {
		/* latent heat gone: the remainder refreezes below 0 °C (Eq. 3.4) */
		float rest = e0 + q;
		*e = 0.0f;
		*t = t0 + rest * k->inv_heat_cap;
	}
	/* Eq. 3.10: dV = V_d dE_ratio; negative when water refreezes. */
	*w = *w + k->v_d * (thaw_thermal_energy_ratio(k, *e) - r0);
	return *e * k->inv_e_total >= 1.0f;
}

/* Heat a particle took up between two states: C dT + dE, the balance that
 * Eq. 3.4 and Eq. 3.8 split between them. */
THAW_KFN float thaw_thermal_heat_taken(const struct thaw_thermal_k *k, float t0, float e0, float t1,
				       float e1)
{
	return k->heat_cap * (t1 - t0) + (e1 - e0);
}

/*
 * Apply pass for particle i (thesis 3.3 step 1, then the removal of step
 * 2): q plus the carried remainder goes into the state; what the float
 * state could not take (a fraction of an ulp of T times C, or of E) is
 * carried to the next substep instead of being lost.  Returns the heat the
 * state took, for the C twin's account.
 */
THAW_KFN float thaw_thermal_apply(const struct thaw_thermal_k *k, thaw_u32 i, float q,
				  THAW_GLOBAL float *carry, THAW_GLOBAL float *temperature,
				  THAW_GLOBAL float *latent, THAW_GLOBAL float *water,
				  THAW_GLOBAL thaw_thermal_u8 *alive,
				  const THAW_GLOBAL thaw_i32 *ijk, const THAW_GLOBAL thaw_i32 *cell,
				  THAW_GLOBAL thaw_thermal_u8 *dirty)
{
	float t0 = temperature[i], e0 = latent[i];
	float t = t0, e = e0, w = water[i];
	float qt = q + carry[i];
	int melted = thaw_thermal_apply_heat(k, qt, &t, &e, &w);
	float taken = thaw_thermal_heat_taken(k, t0, e0, t, e);
	carry[i] = qt - taken;
	temperature[i] = t;
	latent[i] = e;
	water[i] = w;
	if (melted) {
		alive[i] = 0;
		if (k->air_area == THAW_K_AREA_SURFACE)
			thaw_thermal_area_touch(k, i, ijk, cell, dirty);
	}
	return taken;
}

/* What particle i adds to a call's totals, from its state at the start of
 * the call (t0, e0, alive0) and now. */
THAW_KFN struct thaw_thermal_partial thaw_thermal_tally_particle(const struct thaw_thermal_k *k,
								 float t0, float e0, int alive0,
								 float t1, float e1, float w1,
								 int alive1, float carry)
{
	struct thaw_thermal_partial p;
	int gone = alive0 && !alive1;
	p.heat = thaw_thermal_heat_taken(k, t0, e0, t1, e1);
	p.water = gone ? w1 : 0.0f;
	p.residual = carry;
	p.removed = (thaw_u32)gone;
	return p;
}

/* Knuth's two-sum: (*hi, *lo) += x with the rounding error of the add kept
 * in lo, so a float accumulator holds a long run to ~1e-14. */
THAW_KFN void thaw_thermal_add2(float *hi, float *lo, float x)
{
	float s = *hi + x;
	float bp = s - *hi;
	float err = (*hi - (s - bp)) + (x - bp);
	*hi = s;
	*lo = *lo + err;
}

#endif
