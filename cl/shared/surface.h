/*
 * surface.h — per-element maths of the marching-cubes stage (thesis 3.6),
 * shared by cl/surface.cl and src/surface/surface_ref.c.
 *
 * Five per-element functions, each run once per particle, vertex or cell:
 *   thaw_surface_particle  a particle's strength E_j (Eq. 3.17-3.19)
 *   thaw_surface_field_at  the potential field at a grid vertex (Eq. 3.16)
 *   thaw_surface_blur_at   one axis of the Gaussian blur under the normals
 *   thaw_surface_tri_count triangles of one cell (table lookup)
 *   thaw_surface_emit_cell those triangles, 18 floats each, into the soup
 *
 * Geometry.  Grid vertex k (per axis) sits at lattice coordinate
 * u = (k - margin) / cpv + 1/2, in voxel units from the lattice's min
 * corner; a particle in lattice cell i sits at u = i + 1/2.  So every
 * particle centre is a grid vertex for every cpv, and a finer grid only
 * adds vertices: the peak of a melting particle's term is never missed.
 * Working in voxel units keeps the field independent of h and of the
 * origin; the coordinates are exact in float for cpv 1, 2 and 4.
 * Cube corner c has offset (c & 1, c >> 1 & 1, c >> 2 & 1); cube edge e
 * runs along axis e >> 2 from its lower corner (thaw_surface_edge_lo).
 */
#ifndef THAW_CL_SHARED_SURFACE_H
#define THAW_CL_SHARED_SURFACE_H

#include "shared/kfn.h"

#ifdef __OPENCL_VERSION__
typedef uchar thaw_surface_u8;
#else
typedef uint8_t thaw_surface_u8;
#endif

/* Case table: THAW_SURFACE_CASES rows of THAW_SURFACE_STRIDE ints: the
 * triangle count, then three edge ids per triangle, CCW seen from outside.
 * Filled by surface_mc_table() in src/surface/mc_table.c, the only
 * definition; CL gets the same ints as a buffer. */
#define THAW_SURFACE_CASES	    256
#define THAW_SURFACE_MAX_TRIS	    5
#define THAW_SURFACE_STRIDE	    (1 + 3 * THAW_SURFACE_MAX_TRIS)
#define THAW_SURFACE_FLOATS_PER_TRI 18

/* Edge points are kept this fraction of a spacing away from grid vertices,
 * so points on different grid edges never coincide and welding by
 * position cannot fold two edges into one (a zero-area triangle). */
#define THAW_SURFACE_T_MIN 1.0e-4f

/* The normals' blur (docs/surface.md, "Normals"): a Gaussian of sigma
 * voxel sizes, truncated at 3 sigma, one axis at a time.  nw[0..nradius]
 * are its weights at 0, 1, ... grid spacings from the centre (normalized
 * so that the 2 nradius + 1 taps sum to 1); nradius 0 is no blur, the
 * normals then coming from Phi itself. */
#define THAW_SURFACE_MAX_NRADIUS 24

/* Everything the kernels need, computed once by surface_setup() for both
 * paths.  Only 4-byte scalars, so host and device layouts agree. */
struct thaw_surface_k {
	thaw_i32 lat[3];    /* lattice cells per axis */
	thaw_i32 dims[3];   /* grid vertices per axis */
	thaw_i32 margin;    /* grid vertices below the first particle centre */
	thaw_i32 cpv;	    /* grid cells per voxel */
	thaw_i32 use_water; /* add E_wv (Eq. 3.19) */
	float gorigin[3];   /* world position of grid vertex 0, m */
	float spacing;	    /* grid spacing g = h / cpv, m */
	float support;	    /* R / h */
	float iso;	    /* inside where field >= iso */
	float inv_e_total;  /* 1 / (L rho h^3), 1/J (Eq. 3.8, 3.9) */
	float inv_vd;	    /* 1 / h^3, 1/m^3: V_d of Eq. 3.19 */
	thaw_i32 nradius;   /* the normals' blur: taps each side, 0 = none */
	/* its weights, centre first */
	float nw[THAW_SURFACE_MAX_NRADIUS + 1];
};

/* Eq. 3.17-3.19: strength of one particle.  E_ratio (Eq. 3.8) is clamped
 * to [0, 1]: a particle at 1 is gone, so its influence fades to zero
 * continuously instead of vanishing in one frame. */
THAW_KFN float thaw_surface_strength(float latent, float water, float inv_e_total, float inv_vd,
				     thaw_i32 use_water)
{
	float ratio = fminf(fmaxf(latent * inv_e_total, 0.0f), 1.0f);
	float e = 1.0f - cbrtf(ratio); /* Eq. 3.18 */
	if (use_water)
		e += cbrtf(fmaxf(water * inv_vd, 0.0f)); /* Eq. 3.19 */
	return e;
}

/* One term of Eq. 3.16, (E (1 - r/R))^2, for a distance d2 = (r/h)^2. */
THAW_KFN float thaw_surface_term(float e, float d2, float support)
{
	float q = 1.0f - sqrtf(d2) / support;
	return q > 0.0f ? (e * q) * (e * q) : 0.0f;
}

/* Lattice coordinate (voxel units) of grid vertex index k along one axis. */
THAW_KFN float thaw_surface_lattice_u(const struct thaw_surface_k *k, thaw_i32 idx)
{
	return (float)(idx - k->margin) / (float)k->cpv + 0.5f;
}

/* Eq. 3.17: E_j of particle j, 0 once it is gone (alive = 0). */
THAW_KFN float thaw_surface_particle(const struct thaw_surface_k *k, thaw_u32 j,
				     const THAW_GLOBAL float *latent,
				     const THAW_GLOBAL float *water,
				     const THAW_GLOBAL thaw_surface_u8 *alive)
{
	return alive[j] ? thaw_surface_strength(latent[j], water[j], k->inv_e_total, k->inv_vd,
						k->use_water)
			: 0.0f;
}

/* Eq. 3.16: Phi at grid vertex v (x fastest) from the strengths E_j,
 * visiting exactly the lattice cells whose centre lies within R on every
 * axis; the loop order is fixed, so C and CL sum in the same order. */
THAW_KFN float thaw_surface_field_at(const struct thaw_surface_k *k, thaw_u32 v,
				     const THAW_GLOBAL thaw_i32 *cell,
				     const THAW_GLOBAL float *strength)
{
	thaw_i32 vx = (thaw_i32)(v % (thaw_u32)k->dims[0]);
	thaw_i32 vy = (thaw_i32)(v / (thaw_u32)k->dims[0] % (thaw_u32)k->dims[1]);
	thaw_i32 vz = (thaw_i32)(v / ((thaw_u32)k->dims[0] * (thaw_u32)k->dims[1]));
	/* Vertex position minus 1/2: the index of a cell whose centre is here. */
	float ux = thaw_surface_lattice_u(k, vx) - 0.5f;
	float uy = thaw_surface_lattice_u(k, vy) - 0.5f;
	float uz = thaw_surface_lattice_u(k, vz) - 0.5f;
	float s = k->support;
	/* |u - x| < s, strictly: a centre at exactly R adds nothing. */
	thaw_i32 x0 = (thaw_i32)fmaxf(floorf(ux - s) + 1.0f, 0.0f);
	thaw_i32 y0 = (thaw_i32)fmaxf(floorf(uy - s) + 1.0f, 0.0f);
	thaw_i32 z0 = (thaw_i32)fmaxf(floorf(uz - s) + 1.0f, 0.0f);
	thaw_i32 x1 = (thaw_i32)fminf(ceilf(ux + s) - 1.0f, (float)(k->lat[0] - 1));
	thaw_i32 y1 = (thaw_i32)fminf(ceilf(uy + s) - 1.0f, (float)(k->lat[1] - 1));
	thaw_i32 z1 = (thaw_i32)fminf(ceilf(uz + s) - 1.0f, (float)(k->lat[2] - 1));
	float sum = 0.0f;
	for (thaw_i32 z = z0; z <= z1; z++) {
		for (thaw_i32 y = y0; y <= y1; y++) {
			thaw_i32 row = (z * k->lat[1] + y) * k->lat[0];
			for (thaw_i32 x = x0; x <= x1; x++) {
				thaw_i32 j = cell[row + x];
				if (j < 0)
					continue;
				float e = strength[j];
				if (e == 0.0f)
					continue;
				float dx = ux - (float)x, dy = uy - (float)y, dz = uz - (float)z;
				sum += thaw_surface_term(e, dx * dx + dy * dy + dz * dz, s);
			}
		}
	}
	return sqrtf(sum);
}

/* The normals' field, one axis at a time: src blurred along axis at grid
 * vertex v with the weights nw (docs/surface.md, "Normals").  Outside the
 * grid the field is 0 (it is 0 on the grid's border already).  Three calls
 * per vertex, x then y then z, make the separable 3D Gaussian; the taps
 * are summed from -nradius up, in the same order in both paths. */
THAW_KFN float thaw_surface_blur_at(const struct thaw_surface_k *k, thaw_u32 v, thaw_i32 axis,
				    const THAW_GLOBAL float *src)
{
	thaw_i32 p[3];
	p[0] = (thaw_i32)(v % (thaw_u32)k->dims[0]);
	p[1] = (thaw_i32)(v / (thaw_u32)k->dims[0] % (thaw_u32)k->dims[1]);
	p[2] = (thaw_i32)(v / ((thaw_u32)k->dims[0] * (thaw_u32)k->dims[1]));
	thaw_i32 stride = axis == 0 ? 1 : axis == 1 ? k->dims[0] : k->dims[0] * k->dims[1];
	float sum = 0.0f;
	for (thaw_i32 i = -k->nradius; i <= k->nradius; i++) {
		thaw_i32 q = p[axis] + i;
		if (q < 0 || q >= k->dims[axis])
			continue;
		/* the index fits (q is on the grid); unsigned wrap-around gets it */
		sum += k->nw[i < 0 ? -i : i] * src[v + (thaw_u32)i * (thaw_u32)stride];
	}
	return sum;
}

/* Grid vertex index of corner c of cell (cx, cy, cz). */
THAW_KFN thaw_u32 thaw_surface_corner_vertex(const struct thaw_surface_k *k, thaw_i32 cx,
					     thaw_i32 cy, thaw_i32 cz, thaw_i32 c)
{
	thaw_u32 x = (thaw_u32)(cx + (c & 1));
	thaw_u32 y = (thaw_u32)(cy + (c >> 1 & 1));
	thaw_u32 z = (thaw_u32)(cz + (c >> 2 & 1));
	return (z * (thaw_u32)k->dims[1] + y) * (thaw_u32)k->dims[0] + x;
}

/* Cell index -> its min-corner grid coordinates. */
THAW_KFN void thaw_surface_cell_coords(const struct thaw_surface_k *k, thaw_u32 cell, thaw_i32 *cx,
				       thaw_i32 *cy, thaw_i32 *cz)
{
	thaw_u32 nx = (thaw_u32)k->dims[0] - 1, ny = (thaw_u32)k->dims[1] - 1;
	*cx = (thaw_i32)(cell % nx);
	*cy = (thaw_i32)(cell / nx % ny);
	*cz = (thaw_i32)(cell / (nx * ny));
}

/* Corner-inside bits of a cell: bit c set when corner c has field >= iso. */
THAW_KFN thaw_i32 thaw_surface_case(const struct thaw_surface_k *k, const THAW_GLOBAL float *field,
				    thaw_u32 cell)
{
	thaw_i32 cx, cy, cz, bits = 0;
	thaw_surface_cell_coords(k, cell, &cx, &cy, &cz);
	for (thaw_i32 c = 0; c < 8; c++)
		if (field[thaw_surface_corner_vertex(k, cx, cy, cz, c)] >= k->iso)
			bits |= 1 << c;
	return bits;
}

THAW_KFN thaw_i32 thaw_surface_tri_count(const struct thaw_surface_k *k,
					 const THAW_GLOBAL float *field,
					 const THAW_GLOBAL thaw_i32 *table, thaw_u32 cell)
{
	return table[thaw_surface_case(k, field, cell) * THAW_SURFACE_STRIDE];
}

/* Edge e runs along axis e >> 2; its two low bits place the lower corner on
 * the other two axes, lower-numbered axis first. */
THAW_KFN thaw_i32 thaw_surface_edge_lo(thaw_i32 e)
{
	thaw_i32 axis = e >> 2, b = e & 3;
	thaw_i32 u = axis == 0 ? 1 : 0, w = axis == 2 ? 1 : 2;
	return (b & 1) << u | (b >> 1) << w;
}

/* Field difference along one axis at grid vertex (x, y, z), clamped at the
 * grid's faces (where the field is zero anyway). */
THAW_KFN float thaw_surface_diff(const struct thaw_surface_k *k, const THAW_GLOBAL float *field,
				 thaw_i32 x, thaw_i32 y, thaw_i32 z, thaw_i32 axis)
{
	thaw_i32 p[3] = {x, y, z}, q[3] = {x, y, z};
	p[axis] = p[axis] + 1 < k->dims[axis] ? p[axis] + 1 : p[axis];
	q[axis] = q[axis] > 0 ? q[axis] - 1 : q[axis];
	thaw_u32 a =
		((thaw_u32)p[2] * (thaw_u32)k->dims[1] + (thaw_u32)p[1]) * (thaw_u32)k->dims[0] +
		(thaw_u32)p[0];
	thaw_u32 b =
		((thaw_u32)q[2] * (thaw_u32)k->dims[1] + (thaw_u32)q[1]) * (thaw_u32)k->dims[0] +
		(thaw_u32)q[0];
	return field[a] - field[b];
}

/* Write the 6 floats of the surface point on edge e of a cell.  The point
 * is computed from field (Phi) and global grid indices, lower end first,
 * so every cell sharing the edge writes the same bits (welding relies on
 * that).  The normal is -grad of nfield (Phi blurred, or Phi itself) by
 * central differences, blended along the edge at the point's t. */
THAW_KFN void thaw_surface_edge_vertex(const struct thaw_surface_k *k,
				       const THAW_GLOBAL float *field,
				       const THAW_GLOBAL float *nfield, thaw_i32 cx, thaw_i32 cy,
				       thaw_i32 cz, thaw_i32 e, THAW_GLOBAL float *out)
{
	thaw_i32 axis = e >> 2, lo = thaw_surface_edge_lo(e), hi = lo | 1 << axis;
	thaw_i32 a[3] = {cx + (lo & 1), cy + (lo >> 1 & 1), cz + (lo >> 2 & 1)};
	thaw_i32 b[3] = {cx + (hi & 1), cy + (hi >> 1 & 1), cz + (hi >> 2 & 1)};
	float fa = field[thaw_surface_corner_vertex(k, cx, cy, cz, lo)];
	float fb = field[thaw_surface_corner_vertex(k, cx, cy, cz, hi)];
	float t = (k->iso - fa) / (fb - fa);
	t = fminf(fmaxf(t, THAW_SURFACE_T_MIN), 1.0f - THAW_SURFACE_T_MIN);
	float pos[3], grad[3];
	for (thaw_i32 i = 0; i < 3; i++) {
		float ki = i == axis ? (float)a[i] + t : (float)a[i];
		pos[i] = k->gorigin[i] + ki * k->spacing;
		float ga = thaw_surface_diff(k, nfield, a[0], a[1], a[2], i);
		float gb = thaw_surface_diff(k, nfield, b[0], b[1], b[2], i);
		grad[i] = ga + t * (gb - ga);
	}
	thaw_f3 n = thaw_f3_make(-grad[0], -grad[1], -grad[2]);
	if (thaw_f3_dot(n, n) <= 0.0f) {
		/* Flat field: point from the inside end to the outside end. */
		float dir = fa >= k->iso ? 1.0f : -1.0f;
		n = thaw_f3_make(0.0f, 0.0f, 0.0f);
		if (axis == 0)
			n.x = dir;
		else if (axis == 1)
			n.y = dir;
		else
			n.z = dir;
	}
	n = thaw_f3_normalize(n);
	out[0] = pos[0];
	out[1] = pos[1];
	out[2] = pos[2];
	out[3] = n.x;
	out[4] = n.y;
	out[5] = n.z;
}

/* The triangles of one cell, in table order, at out (18 floats each):
 * positions from field, normals from nfield. */
THAW_KFN void thaw_surface_emit_cell(const struct thaw_surface_k *k, const THAW_GLOBAL float *field,
				     const THAW_GLOBAL float *nfield,
				     const THAW_GLOBAL thaw_i32 *table, thaw_u32 cell,
				     THAW_GLOBAL float *out)
{
	thaw_i32 cx, cy, cz;
	thaw_surface_cell_coords(k, cell, &cx, &cy, &cz);
	const THAW_GLOBAL thaw_i32 *row =
		table + thaw_surface_case(k, field, cell) * THAW_SURFACE_STRIDE;
	thaw_i32 n = row[0];
	for (thaw_i32 i = 0; i < 3 * n; i++)
		thaw_surface_edge_vertex(k, field, nfield, cx, cy, cz, row[1 + i], out + 6 * i);
}

#endif
