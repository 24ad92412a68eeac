/*
 * shared/water_sph.h — weakly compressible SPH for the water particles
 * (thesis 3.5): Wendland C2 kernel with support R, Tait equation of state,
 * Morris viscosity, the interfacial tension of Eq. 3.14 towards water and
 * ice, ice particles as boundary particles, the domain box as walls
 * (mirror images: free-slip, but the floor no-slip for the physical
 * viscosity), and the uniform grid (cell edge R) the neighbours come from.
 *
 * Particle arrays are in grid-cell order after each sort, so the particles
 * of cell c are cell_start[c] .. cell_start[c+1]-1 and every sum visits
 * its terms in one fixed order in both paths.  No contraction, and only
 * + - * / sqrt, so an IEEE device with correctly rounded divide and sqrt
 * matches the C twin bit for bit (docs/water.md).
 */
#ifndef THAW_CL_SHARED_WATER_SPH_H
#define THAW_CL_SHARED_WATER_SPH_H

#include "shared/water.h"

/* Wendland C2, s = r/R: W = 21/(2 pi R^3) (1-s)^4 (1+4s). */
THAW_KFN float thaw_water_w(const struct thaw_water_k *k, float r2)
{
	float s = sqrtf(r2) * k->inv_radius;
	float q = 1.0f - s;
	return k->w_norm * (q * q) * (q * q) * (1.0f + 4.0f * s);
}

/* grad_i W = -g (x_i - x_j), g = 210/(pi R^5) (1-s)^3: no 1/r, so it is
 * finite (zero) at r = 0. */
THAW_KFN float thaw_water_grad(const struct thaw_water_k *k, float r2)
{
	float q = 1.0f - sqrtf(r2) * k->inv_radius;
	return k->g_norm * q * q * q;
}

/* Tait, p = B ((rho/rho0)^7 - 1), B = rho0 c^2 / 7; clamped to rho >= rho0
 * (no tension from the pressure: Eq. 3.14 is the cohesion) and to
 * THAW_WATER_EOS_MAX, so a pile-up cannot overflow. */
THAW_KFN float thaw_water_eos(const struct thaw_water_k *k, float rho)
{
	float x = thaw_water_min(thaw_water_max(rho / k->rho0, 1.0f), THAW_WATER_EOS_MAX);
	float x2 = x * x;
	return k->eos_b * (x2 * x2 * x2 * x - 1.0f);
}

/* Walls particle x is within R of: bit 2a for the low wall of axis a, bit
 * 2a+1 for the high one.  Their mirror images of the neighbours stand in
 * for the fluid beyond (free-slip walls, Colagrossi & Landrini 2003). */
THAW_KFN thaw_i32 thaw_water_near_walls(const struct thaw_water_k *k, thaw_f3 x)
{
	float p[3] = {x.x, x.y, x.z};
	thaw_i32 m = 0;
	for (int a = 0; a < 3; a++) {
		m |= (p[a] - k->bmin[a] < k->radius) << (2 * a);
		m |= (k->bmax[a] - p[a] < k->radius) << (2 * a + 1);
	}
	return m;
}

/* The mirror copies of a neighbour along one axis that can be within R of
 * particle i: coordinate and velocity sign of the copy as is (option 0),
 * mirrored in the low wall, in the high wall.  Returns how many. */
THAW_KFN int thaw_water_image_axis(const struct thaw_water_k *k, thaw_i32 near, int a, float xi,
				   float xj, float *c, float *sign)
{
	int n = 1;
	c[0] = xj;
	sign[0] = 1.0f;
	if ((near >> (2 * a) & 1) && (xi - k->bmin[a]) + (xj - k->bmin[a]) < k->radius) {
		c[n] = 2.0f * k->bmin[a] - xj;
		sign[n++] = -1.0f;
	}
	if ((near >> (2 * a + 1) & 1) && (k->bmax[a] - xi) + (k->bmax[a] - xj) < k->radius) {
		c[n] = 2.0f * k->bmax[a] - xj;
		sign[n++] = -1.0f;
	}
	return n;
}

/* Grid cell of a position, clamped into the grid. */
THAW_KFN thaw_i32 thaw_water_grid_coord(const struct thaw_water_k *k, float p, int axis)
{
	float u = (p - k->bmin[axis]) * k->inv_radius;
	u = thaw_water_min(thaw_water_max(u, 0.0f), (float)(k->gdims[axis] - 1));
	return (thaw_i32)u;
}

THAW_KFN thaw_u32 thaw_water_cell_of(const struct thaw_water_k *k, thaw_f3 x)
{
	thaw_u32 cx = (thaw_u32)thaw_water_grid_coord(k, x.x, 0);
	thaw_u32 cy = (thaw_u32)thaw_water_grid_coord(k, x.y, 1);
	thaw_u32 cz = (thaw_u32)thaw_water_grid_coord(k, x.z, 2);
	return (cz * (thaw_u32)k->gdims[1] + cy) * (thaw_u32)k->gdims[0] + cx;
}

/* The slot of grid cell c in cell_start: c, or Knuth's multiplicative hash
 * of it (the top bits of c * 2654435761 mod 2^32). */
THAW_KFN thaw_u32 thaw_water_bucket(const struct thaw_water_k *k, thaw_u32 c)
{
	return k->hashed ? (c * 2654435761u) >> k->bucket_shift : c;
}

/* The sort key: the bucket of a live particle's cell; a gone one (pvq = 0)
 * gets nbuckets and sorts last. */
THAW_KFN thaw_u32 thaw_water_key(const struct thaw_water_k *k, thaw_u32 p,
				 const THAW_GLOBAL float *pos, const THAW_GLOBAL thaw_u32 *pvq)
{
	if (pvq[p] == 0)
		return k->nbuckets;
	return thaw_water_bucket(k, thaw_water_cell_of(k, thaw_f3_load(pos, p)));
}

/* Distance^2 from x to grid cell (cx, cy, cz): the test that lets a
 * neighbour cell be skipped (tighter than Eq. 3.15's Chebyshev test). */
THAW_KFN float thaw_water_cell_gap2(const struct thaw_water_k *k, thaw_f3 x, thaw_i32 cx,
				    thaw_i32 cy, thaw_i32 cz)
{
	float lo0 = k->bmin[0] + (float)cx * k->radius, lo1 = k->bmin[1] + (float)cy * k->radius;
	float lo2 = k->bmin[2] + (float)cz * k->radius;
	float g0 = thaw_water_max(thaw_water_max(lo0 - x.x, x.x - (lo0 + k->radius)), 0.0f);
	float g1 = thaw_water_max(thaw_water_max(lo1 - x.y, x.y - (lo1 + k->radius)), 0.0f);
	float g2 = thaw_water_max(thaw_water_max(lo2 - x.z, x.z - (lo2 + k->radius)), 0.0f);
	return g0 * g0 + g1 * g1 + g2 * g2;
}

/* Grid cell (cx, cy, cz) as an index into cell_start, when it is inside
 * the grid and closer than sqrt(limit2) to x; -1 otherwise.  The guard of
 * every neighbour loop over the grid. */
THAW_KFN thaw_i32 thaw_water_cell_near(const struct thaw_water_k *k, thaw_f3 x, thaw_i32 cx,
				       thaw_i32 cy, thaw_i32 cz, float limit2)
{
	if (cx < 0 || cy < 0 || cz < 0 || cx >= k->gdims[0] || cy >= k->gdims[1] ||
	    cz >= k->gdims[2] || thaw_water_cell_gap2(k, x, cx, cy, cz) >= limit2)
		return -1;
	return (thaw_i32)(((thaw_u32)cz * (thaw_u32)k->gdims[1] + (thaw_u32)cy) *
				  (thaw_u32)k->gdims[0] +
			  (thaw_u32)cx);
}

/*
 * The neighbour loop over the grid: the cells within `reach` cells of x's
 * own on each axis, x fastest, then y, then z (the one visiting order both
 * paths sum in), each if thaw_water_cell_near admits it under limit2.
 * limit2 is read at every cell, so a search whose bound shrinks (the
 * nearest-drop search of coasting) prunes as it goes:
 *
 *   struct thaw_water_cells it = thaw_water_cells_around(k, x, 1);
 *   for (thaw_i32 b; (b = thaw_water_cells_next(k, x, k->radius2, &it)) >= 0;)
 *           for (thaw_u32 j = cell_start[b]; j < cell_start[b + 1]; j++) ...
 *
 * Up to THAW_WATER_REACH_MAX, the per-axis terms of thaw_water_cell_gap2
 * are worked out once, at the start (the same bits: each depends on one
 * axis's offset only, and they are added in its order).
 */
#define THAW_WATER_REACH_MAX 2
struct thaw_water_cells {
	thaw_i32 cx, cy, cz; /* x's own cell */
	thaw_i32 reach;
	thaw_i32 ox, oy, oz; /* the next cell's offset from it */
	thaw_u32 cell;	     /* the cell last returned */
	/* gap^2 to the cell at offset o on each axis, at [axis][o + reach] */
	float g2[3][2 * THAW_WATER_REACH_MAX + 1];
};

THAW_KFN struct thaw_water_cells thaw_water_cells_around(const struct thaw_water_k *k, thaw_f3 x,
							 thaw_i32 reach)
{
	struct thaw_water_cells it;
	it.cx = thaw_water_grid_coord(k, x.x, 0);
	it.cy = thaw_water_grid_coord(k, x.y, 1);
	it.cz = thaw_water_grid_coord(k, x.z, 2);
	it.reach = reach;
	it.ox = it.oy = it.oz = -reach;
	it.cell = 0;
	float p[3] = {x.x, x.y, x.z};
	thaw_i32 own[3] = {it.cx, it.cy, it.cz};
	for (int a = 0; a < 3; a++)
		for (thaw_i32 o = -reach; o <= reach && reach <= THAW_WATER_REACH_MAX; o++) {
			/* thaw_water_cell_gap2's term for this axis */
			float lo = k->bmin[a] + (float)(own[a] + o) * k->radius;
			float g = thaw_water_max(thaw_water_max(lo - p[a], p[a] - (lo + k->radius)),
						 0.0f);
			it.g2[a][o + reach] = g * g;
		}
	return it;
}

/* The next admitted cell's bucket (its slot in cell_start; the cell is in
 * it->cell), or -1 after the last.  In a hashed table a bucket also holds
 * other cells' particles, all farther than the grid's reach: a sum that
 * must count each neighbour once keeps only those of it->cell
 * (thaw_water_in_cell); a search for something within reach need not. */
THAW_KFN thaw_i32 thaw_water_cells_next(const struct thaw_water_k *k, thaw_f3 x, float limit2,
					struct thaw_water_cells *it)
{
	while (it->oz <= it->reach) {
		thaw_i32 ox = it->ox, oy = it->oy, oz = it->oz, r = it->reach, c;
		if (++it->ox > r) {
			it->ox = -r;
			if (++it->oy > r) {
				it->oy = -r;
				it->oz++;
			}
		}
		if (r > THAW_WATER_REACH_MAX) {
			c = thaw_water_cell_near(k, x, it->cx + ox, it->cy + oy, it->cz + oz,
						 limit2);
		} else {
			thaw_i32 gx = it->cx + ox, gy = it->cy + oy, gz = it->cz + oz;
			if (gx < 0 || gy < 0 || gz < 0 || gx >= k->gdims[0] || gy >= k->gdims[1] ||
			    gz >= k->gdims[2] ||
			    it->g2[0][ox + r] + it->g2[1][oy + r] + it->g2[2][oz + r] >= limit2)
				continue;
			c = (thaw_i32)(((thaw_u32)gz * (thaw_u32)k->gdims[1] + (thaw_u32)gy) *
					       (thaw_u32)k->gdims[0] +
				       (thaw_u32)gx);
		}
		if (c >= 0) {
			it->cell = (thaw_u32)c;
			return (thaw_i32)thaw_water_bucket(k, (thaw_u32)c);
		}
	}
	return -1;
}

/* Whether the particle at xj, as sorted, is in the iterator's cell. */
THAW_KFN int thaw_water_in_cell(const struct thaw_water_k *k, const struct thaw_water_cells *it,
				thaw_f3 xj)
{
	return !k->hashed || thaw_water_cell_of(k, xj) == it->cell;
}

/* Candidates a neighbour sum tests from one cell's range at a time. */
#define THAW_WATER_HIT_BLOCK 32u

/*
 * The slots j in [begin, end) (at most THAW_WATER_HIT_BLOCK) closer to xi
 * than R, in order, into hit; returns how many.  Branch-free: about one
 * candidate in five of the cells visited is within R, and the test in a
 * sum's inner loop was mispredicted often.
 */
THAW_WATER_HOT THAW_KFN thaw_u32 thaw_water_hits(const struct thaw_water_k *k, thaw_f3 xi,
						 const THAW_GLOBAL float *pos, thaw_u32 begin,
						 thaw_u32 end, thaw_u32 *hit)
{
	thaw_u32 m = 0;
	for (thaw_u32 j = begin; j < end; j++) {
		thaw_f3 d = thaw_f3_sub(xi, thaw_f3_load(pos, j));
		hit[m] = j;
		m += thaw_f3_dot(d, d) < k->radius2 ? 1u : 0u;
	}
	return m;
}

/*
 * The water neighbours of xi for the SPH sums: every slot j within R of
 * xi (itself included), in the grid's visiting order and, inside a cell,
 * slot order; a hashed bucket's other cells left out (thaw_water_in_cell):
 *
 *   struct thaw_water_nbrs nb = thaw_water_nbrs_around(k, xi);
 *   for (thaw_i32 j; (j = thaw_water_nbrs_next(k, xi, pos, cell_start, &nb)) >= 0;) ...
 */
struct thaw_water_nbrs {
	struct thaw_water_cells cells;
	thaw_u32 b, end; /* the rest of the current cell's range */
	thaw_u32 h, nh;	 /* the next hit, the hits of the block */
	thaw_u32 hit[THAW_WATER_HIT_BLOCK];
};

THAW_KFN struct thaw_water_nbrs thaw_water_nbrs_around(const struct thaw_water_k *k, thaw_f3 xi)
{
	struct thaw_water_nbrs nb;
	nb.cells = thaw_water_cells_around(k, xi, 1);
	nb.b = nb.end = nb.h = nb.nh = 0;
	return nb;
}

THAW_WATER_HOT THAW_KFN thaw_i32 thaw_water_nbrs_next(const struct thaw_water_k *k, thaw_f3 xi,
						      const THAW_GLOBAL float *pos,
						      const THAW_GLOBAL thaw_u32 *cell_start,
						      struct thaw_water_nbrs *nb)
{
	for (;;) {
		while (nb->h < nb->nh) {
			thaw_u32 j = nb->hit[nb->h++];
			if (thaw_water_in_cell(k, &nb->cells, thaw_f3_load(pos, j)))
				return (thaw_i32)j;
		}
		if (nb->b < nb->end) {
			thaw_u32 bend = nb->end - nb->b > THAW_WATER_HIT_BLOCK
						? nb->b + THAW_WATER_HIT_BLOCK
						: nb->end;
			nb->nh = thaw_water_hits(k, xi, pos, nb->b, bend, nb->hit);
			nb->h = 0;
			nb->b = bend;
			continue;
		}
		thaw_i32 c = thaw_water_cells_next(k, xi, k->radius2, &nb->cells);
		if (c < 0)
			return -1;
		nb->b = cell_start[c];
		nb->end = cell_start[c + 1];
	}
}

/*
 * Thesis 3.4.2: whether a drip may be born at p, i.e. no particle that was
 * there at the start of the call (slots below count0, in the grid of the
 * last sort) lies within dx of it.  A particle born on top of another (a
 * drop still hanging where the last one was shed) gives a density error
 * that Tait and the contact force turn into metres per second; its water
 * waits on the ice instead (up to THAW_WATER_WAIT_MAX V_d).  Since the sort each particle has moved
 * less than R/2 (the CFL bound), so the cells around p's hold every candidate.
 */
THAW_KFN int thaw_water_birth_free(const struct thaw_water_k *k, thaw_f3 p,
				   const THAW_GLOBAL float *pos, const THAW_GLOBAL thaw_u32 *pvq,
				   const THAW_GLOBAL thaw_u32 *cell_start)
{
	float dx2 = k->dx * k->dx;
	struct thaw_water_cells it = thaw_water_cells_around(k, p, 1);
	/* no gap test: particles may have left their cells since the sort */
	for (thaw_i32 c; (c = thaw_water_cells_next(k, p, THAW_INFINITY, &it)) >= 0;) {
		thaw_u32 end = cell_start[c + 1] < k->count0 ? cell_start[c + 1] : k->count0;
		for (thaw_u32 j = cell_start[c]; j < end; j++) {
			thaw_f3 d = thaw_f3_sub(thaw_f3_load(pos, j), p);
			if (pvq[j] && thaw_f3_dot(d, d) < dx2)
				return 0;
		}
	}
	return 1;
}

/* Counting sort, last pass: order one cell's slots by tag (insertion sort;
 * cells hold tens of particles), so the order does not depend on which
 * thread's atomic came first. */
THAW_KFN void thaw_water_sort_cell(thaw_u32 begin, thaw_u32 end, THAW_GLOBAL thaw_u32 *sorted,
				   const THAW_GLOBAL thaw_u32 *tag)
{
	for (thaw_u32 a = begin + 1; a < end; a++) {
		thaw_u32 v = sorted[a], t = tag[v], b = a;
		while (b > begin && tag[sorted[b - 1]] > t) {
			sorted[b] = sorted[b - 1];
			b--;
		}
		sorted[b] = v;
	}
}

/* Range of lattice cells whose ice particle centre can be within radius of
 * x on one axis (empty when x is far from the lattice). */
THAW_KFN void thaw_water_ice_range_r(const struct thaw_water_k *k, float x, int axis, float radius,
				     thaw_i32 *lo, thaw_i32 *hi)
{
	float u = (x - k->lorigin[axis]) * k->inv_h_ice - 0.5f;
	float r = radius * k->inv_h_ice;
	float a = thaw_water_max(ceilf(u - r), 0.0f);
	float b = thaw_water_min(floorf(u + r), (float)(k->lat[axis] - 1));
	*lo = (thaw_i32)thaw_water_min(a, (float)k->lat[axis]);
	*hi = (thaw_i32)thaw_water_max(b, -1.0f);
}

/*
 * The neighbour loop over the ice: the live ice particles whose lattice
 * cell is within radius of x on each axis (thaw_water_ice_range_r), x
 * fastest, then y, then z, each with d = x - its centre:
 *
 *   struct thaw_water_ices it = thaw_water_ices_around(k, x, k->radius);
 *   for (thaw_f3 d; thaw_water_ices_next(k, cell, alive, x, &it, &d);) ...
 */
struct thaw_water_ices {
	thaw_i32 lo[3], hi[3];
	thaw_i32 x, y, z; /* the next cell to look at */
};

THAW_KFN struct thaw_water_ices thaw_water_ices_around(const struct thaw_water_k *k, thaw_f3 x,
						       float radius)
{
	struct thaw_water_ices it;
	thaw_water_ice_range_r(k, x.x, 0, radius, &it.lo[0], &it.hi[0]);
	thaw_water_ice_range_r(k, x.y, 1, radius, &it.lo[1], &it.hi[1]);
	thaw_water_ice_range_r(k, x.z, 2, radius, &it.lo[2], &it.hi[2]);
	it.x = it.lo[0];
	it.y = it.lo[1];
	it.z = it.lo[2];
	if (it.lo[0] > it.hi[0] || it.lo[1] > it.hi[1]) /* empty: past the end */
		it.z = it.hi[2] + 1;
	return it;
}

/* The next live ice particle: 1 with *d set, or 0 after the last. */
THAW_KFN int thaw_water_ices_next(const struct thaw_water_k *k, const THAW_GLOBAL thaw_i32 *cell,
				  const THAW_GLOBAL thaw_water_u8 *alive, thaw_f3 x,
				  struct thaw_water_ices *it, thaw_f3 *d)
{
	while (it->z <= it->hi[2]) {
		thaw_i32 cx = it->x, cy = it->y, cz = it->z;
		if (++it->x > it->hi[0]) {
			it->x = it->lo[0];
			if (++it->y > it->hi[1]) {
				it->y = it->lo[1];
				it->z++;
			}
		}
		if (thaw_water_ice_at(k, cell, alive, cx, cy, cz) >= 0) {
			*d = thaw_f3_sub(x, thaw_water_cell_centre(k, cx, cy, cz));
			return 1;
		}
	}
	return 0;
}

/*
 * thaw_water_ices_next for the SPH sums, which keep only the ice closer
 * than R (r2 = d . d < k->radius2): it skips a row of the range whose
 * dy^2 + dz^2 is already >= R^2 without looking at it, and a cell whose r2
 * is, before its lattice look-up.  Skipped cells are exactly those the
 * sums drop (r2 = (dx^2 + dy^2) + dz^2 >= dy^2 + dz^2, rounding being
 * monotonic), so the sums are the same bits, from about half the look-ups
 * (a ball in its box), far fewer where a coarse particle's R spans many
 * lattice cells.
 */
THAW_KFN int thaw_water_ices_next_within(const struct thaw_water_k *k,
					 const THAW_GLOBAL thaw_i32 *cell,
					 const THAW_GLOBAL thaw_water_u8 *alive, thaw_f3 x,
					 struct thaw_water_ices *it, thaw_f3 *d)
{
	while (it->z <= it->hi[2]) {
		thaw_i32 cx = it->x, cy = it->y, cz = it->z;
		if (cx == it->lo[0]) {
			thaw_f3 c = thaw_water_cell_centre(k, cx, cy, cz);
			float dy = x.y - c.y, dz = x.z - c.z;
			if (dy * dy + dz * dz >= k->radius2) {
				/* the whole row */
				it->x = it->lo[0];
				if (++it->y > it->hi[1]) {
					it->y = it->lo[1];
					it->z++;
				}
				continue;
			}
		}
		if (++it->x > it->hi[0]) {
			it->x = it->lo[0];
			if (++it->y > it->hi[1]) {
				it->y = it->lo[1];
				it->z++;
			}
		}
		thaw_f3 e = thaw_f3_sub(x, thaw_water_cell_centre(k, cx, cy, cz));
		if (thaw_f3_dot(e, e) < k->radius2 &&
		    thaw_water_ice_at(k, cell, alive, cx, cy, cz) >= 0) {
			*d = e;
			return 1;
		}
	}
	return 0;
}

/* SPH density of particle i: water neighbours (itself included) and their
 * images in the walls near i, ice boundary particles; then Tait.  With
 * stride > 0 it also writes i's neighbour list for the force pass
 * (thaw_water_force_acc_list): at lj[i * stride ..] each water neighbour
 * within R in visiting order (i itself only when it has images), their
 * count in list_n[i], entries past stride left out (thaw_water_density:
 * no list). */
THAW_KFN void
thaw_water_density_list(const struct thaw_water_k *k, thaw_u32 i, const THAW_GLOBAL float *pos,
			const THAW_GLOBAL thaw_u32 *pvq, const THAW_GLOBAL thaw_u32 *cell_start,
			const THAW_GLOBAL thaw_i32 *cell, const THAW_GLOBAL thaw_water_u8 *alive,
			THAW_GLOBAL float *density, THAW_GLOBAL float *prho2, thaw_u32 stride,
			THAW_GLOBAL thaw_u32 *list_n, THAW_GLOBAL thaw_u32 *lj)
{
	thaw_u32 e = 0, base = i * stride;
	thaw_f3 xi = thaw_f3_load(pos, i);
	thaw_i32 near = thaw_water_near_walls(k, xi);
	float water = 0.0f;
	struct thaw_water_nbrs nb = thaw_water_nbrs_around(k, xi);
	for (thaw_i32 jn; (jn = thaw_water_nbrs_next(k, xi, pos, cell_start, &nb)) >= 0;) {
		thaw_u32 j = (thaw_u32)jn;
		thaw_f3 xj = thaw_f3_load(pos, j), d = thaw_f3_sub(xi, xj);
		float r2 = thaw_f3_dot(d, d);
		float wj = thaw_water_w(k, r2);
		if (near) {
			float cx[3], cy[3], cz[3], sx[3], sy[3], sz[3];
			int nx = thaw_water_image_axis(k, near, 0, xi.x, xj.x, cx, sx);
			int ny = thaw_water_image_axis(k, near, 1, xi.y, xj.y, cy, sy);
			int nz = thaw_water_image_axis(k, near, 2, xi.z, xj.z, cz, sz);
			for (int oz = 0; oz < nz; oz++)
				for (int oy = 0; oy < ny; oy++)
					for (int ox = (oy || oz) ? 0 : 1; ox < nx; ox++) {
						d = thaw_f3_sub(
							xi, thaw_f3_make(cx[ox], cy[oy], cz[oz]));
						r2 = thaw_f3_dot(d, d);
						if (r2 < k->radius2)
							wj += thaw_water_w(k, r2);
					}
		}
		water += (float)pvq[j] * wj;
		if (j != i || near) {
			if (e < stride)
				lj[base + e] = j;
			e++;
		}
	}
	if (stride)
		list_n[i] = e;
	float rho = water * k->mass_q;
	float ice = 0.0f;
	struct thaw_water_ices it_ice = thaw_water_ices_around(k, xi, k->radius);
	for (thaw_f3 d; thaw_water_ices_next_within(k, cell, alive, xi, &it_ice, &d);) {
		float r2 = thaw_f3_dot(d, d);
		if (r2 < k->radius2)
			ice += thaw_water_w(k, r2);
	}
	rho += ice * k->mass_ice;
	density[i] = rho;
	prho2[i] = thaw_water_eos(k, rho) / (rho * rho);
}

THAW_KFN void thaw_water_density(const struct thaw_water_k *k, thaw_u32 i,
				 const THAW_GLOBAL float *pos, const THAW_GLOBAL thaw_u32 *pvq,
				 const THAW_GLOBAL thaw_u32 *cell_start,
				 const THAW_GLOBAL thaw_i32 *cell,
				 const THAW_GLOBAL thaw_water_u8 *alive, THAW_GLOBAL float *density,
				 THAW_GLOBAL float *prho2)
{
	thaw_water_density_list(k, i, pos, pvq, cell_start, cell, alive, density, prho2, 0u,
				(THAW_GLOBAL thaw_u32 *)0, (THAW_GLOBAL thaw_u32 *)0);
}

/* Contact repulsion along the unit normal for a gap r below r0, less the
 * damping of the normal speed vn (> 0 when parting): an acceleration. */
THAW_KFN float thaw_water_contact(float r, float r0, float a, float damp, float vn)
{
	if (r >= r0)
		return 0.0f;
	float q = 1.0f - r / r0;
	return a * q * q - (vn < 0.0f ? damp * vn : 0.0f);
}

/* Two particles at one point have no direction between them: give the
 * pair a fixed pseudo-random one (opposite for the other of the two), so
 * pressure can part them.  Length sqrt(tie2). */
THAW_KFN thaw_f3 thaw_water_tie(const struct thaw_water_k *k, thaw_u32 i, thaw_u32 j)
{
	thaw_u32 a = i < j ? i : j, b = i < j ? j : i;
	thaw_u32 h = a * 0x9e3779b1u ^ (b + 0x7f4a7c15u) * 0x85ebca77u;
	h ^= h >> 15;
	h *= 0x2c1b3c6du;
	h ^= h >> 12;
	float len = sqrtf(k->tie2) * (i < j ? 1.0f : -1.0f);
	/* components in (-1, 1), never all zero */
	return thaw_f3_scale(thaw_f3_make(((float)(h & 1023u) + 0.5f) / 512.0f - 1.0f,
					  ((float)(h >> 10 & 1023u) + 0.5f) / 512.0f - 1.0f,
					  ((float)(h >> 20 & 1023u) + 0.5f) / 512.0f - 1.0f),
			     len);
}

/*
 * Pressure and viscosity from the wall images of neighbour j: mirrored
 * position and mirrored normal velocity (free slip) for the whole nu; mp =
 * m_j (p_i/rho_i^2 + p_j/rho_j^2), mn = m_j (1/rho_i + 1/rho_j).
 *
 * The floor is no-slip for the physical viscosity (Morris et al. 1997: the
 * image carries the opposite tangential velocity too, so the velocity is
 * zero on the wall plane).  The artificial part of nu is a numerical
 * device that damps the particle noise; it keeps seeing the free-slip
 * mirror, or it would give the floor a friction ~200 times water's.  So
 * the floor image adds nu_wall (v_m - v_ns), v_ns = -v_j: the total is
 * nu_art (v_i - v_m) + nu_phys (v_i - v_ns).  The other walls are scene
 * bounds and stay free-slip.
 */
THAW_KFN thaw_f3 thaw_water_image_force(const struct thaw_water_k *k, thaw_i32 near, thaw_f3 xi,
					thaw_f3 vi, thaw_f3 xj, thaw_f3 vj, float mp, float mn)
{
	float cx[3], cy[3], cz[3], sx[3], sy[3], sz[3];
	int nx = thaw_water_image_axis(k, near, 0, xi.x, xj.x, cx, sx);
	int ny = thaw_water_image_axis(k, near, 1, xi.y, xj.y, cy, sy);
	int nz = thaw_water_image_axis(k, near, 2, xi.z, xj.z, cz, sz);
	/* thaw_water_image_axis lists the low wall's copy first: with this,
	 * option 1 of the y axis is the floor's */
	int floor1 = (near >> 2 & 1) && (xi.y - k->bmin[1]) + (xj.y - k->bmin[1]) < k->radius;
	thaw_f3 acc = thaw_f3_make(0.0f, 0.0f, 0.0f);
	for (int oz = 0; oz < nz; oz++)
		for (int oy = 0; oy < ny; oy++)
			for (int ox = (oy || oz) ? 0 : 1; ox < nx; ox++) {
				thaw_f3 d = thaw_f3_sub(xi, thaw_f3_make(cx[ox], cy[oy], cz[oz]));
				float r2 = thaw_f3_dot(d, d);
				if (r2 >= k->radius2 || r2 < k->tie2)
					continue;
				float g = thaw_water_grad(k, r2);
				thaw_f3 vm =
					thaw_f3_make(vj.x * sx[ox], vj.y * sy[oy], vj.z * sz[oz]);
				acc = thaw_f3_add(acc, thaw_f3_scale(d, mp * g));
				float f = r2 / (r2 + k->eta2);
				float visc = mn * k->nu * g * f;
				acc = thaw_f3_sub(acc, thaw_f3_scale(thaw_f3_sub(vi, vm), visc));
				if (oy == 1 && floor1) {
					/* v_m - v_ns: twice the image's tangential velocity */
					thaw_f3 slip = thaw_f3_make(2.0f * vm.x, 0.0f, 2.0f * vm.z);
					acc = thaw_f3_sub(
						acc, thaw_f3_scale(slip, mn * k->nu_wall * g * f));
				}
			}
	return acc;
}

/*
 * One water neighbour j's share of Eq. 3.11/3.13 on particle i, added to
 * acc: pressure and viscosity through j's wall images, then (j != i) the
 * pressure (symmetric form), Morris viscosity, Eq. 3.14 tension and the
 * contact repulsion.  The one pair function of both neighbour loops
 * (thaw_water_force_acc over the grid, thaw_water_force_acc_list over a
 * list), so the two give the same bits.
 */
THAW_WATER_HOT THAW_KFN thaw_f3 thaw_water_force_pair(const struct thaw_water_k *k, thaw_u32 i,
						      thaw_u32 j, thaw_i32 near, thaw_f3 xi,
						      thaw_f3 vi, float pr_i, float inv_rho_i,
						      thaw_f3 xj, thaw_f3 vj, float m, float pr_j,
						      float rho_j, thaw_f3 acc)
{
	thaw_f3 d = thaw_f3_sub(xi, xj);
	float r2 = thaw_f3_dot(d, d);
	float pij = pr_i + pr_j, nij = inv_rho_i + 1.0f / rho_j;
	/* images: pressure and viscosity, no tension */
	if (near)
		acc = thaw_f3_add(
			acc, thaw_water_image_force(k, near, xi, vi, xj, vj, m * pij, m * nij));
	if (j == i)
		return acc;
	if (r2 < k->tie2) {
		d = thaw_water_tie(k, i, j);
		r2 = thaw_f3_dot(d, d);
	}
	float g = thaw_water_grad(k, r2);
	/* pressure, Eq. 3.13's f_press */
	acc = thaw_f3_add(acc, thaw_f3_scale(d, m * pij * g));
	/* viscosity (Morris), Eq. 3.13's f_vis */
	float visc = m * k->nu * nij * g * (r2 / (r2 + k->eta2));
	thaw_f3 vij = thaw_f3_sub(vi, vj);
	acc = thaw_f3_sub(acc, thaw_f3_scale(vij, visc));
	float r = sqrtf(r2);
	/* Eq. 3.14, water-water, regularised and tapered */
	if (!(k->flags & THAW_WATER_NO_TENSION)) {
		float q = 1.0f - r * k->inv_radius;
		acc = thaw_f3_sub(acc, thaw_f3_scale(d, k->k_water * q * q / (r2 + k->eps2)));
	}
	if (r < k->water_r0) {
		float vn = thaw_f3_dot(vij, d) / r;
		float rep = thaw_water_contact(r, k->water_r0, k->water_a, k->water_damp, vn);
		acc = thaw_f3_add(acc, thaw_f3_scale(d, rep / r));
	}
	return acc;
}

/* The rest of Eq. 3.11/3.13 on particle i after its water neighbours
 * (acc): the ice boundary particles, the walls' contact and gravity. */
THAW_KFN thaw_f3 thaw_water_force_rest(const struct thaw_water_k *k, thaw_f3 xi, thaw_f3 vi,
				       float pr_i, float inv_rho_i,
				       const THAW_GLOBAL thaw_i32 *cell,
				       const THAW_GLOBAL thaw_water_u8 *alive, thaw_f3 acc)
{
	int tension = !(k->flags & THAW_WATER_NO_TENSION);
	float visc_ice = k->mass_ice * k->nu * (inv_rho_i + 1.0f / k->rho0);
	struct thaw_water_ices it_ice = thaw_water_ices_around(k, xi, k->radius);
	for (thaw_f3 d; thaw_water_ices_next_within(k, cell, alive, xi, &it_ice, &d);) {
		float r2 = thaw_f3_dot(d, d);
		if (r2 >= k->radius2)
			continue;
		float g = thaw_water_grad(k, r2), r = sqrtf(r2);
		acc = thaw_f3_add(acc, thaw_f3_scale(d, k->mass_ice * 2.0f * pr_i * g));
		acc = thaw_f3_sub(acc, thaw_f3_scale(vi, visc_ice * g * (r2 / (r2 + k->eta2))));
		if (tension) {
			float q = 1.0f - r * k->inv_radius;
			/* Eq. 3.14, water-ice */
			acc = thaw_f3_sub(acc, thaw_f3_scale(d, k->k_ice * q * q / (r2 + k->eps2)));
		}
		if (r < k->ice_r0 && r > 0.0f) {
			float rep = thaw_water_contact(r, k->ice_r0, k->ice_a, k->ice_damp,
						       thaw_f3_dot(vi, d) / r);
			acc = thaw_f3_add(acc, thaw_f3_scale(d, rep / r));
		}
	}
	/* Walls: the images push through the pressure; the contact repulsion
	 * holds particles that have none (alone, at the surface) off. */
	float wall[3] = {0.0f, 0.0f, 0.0f};
	for (int a = 0; a < 3; a++) {
		float p = a == 0 ? xi.x : a == 1 ? xi.y : xi.z;
		float vn = a == 0 ? vi.x : a == 1 ? vi.y : vi.z;
		wall[a] +=
			thaw_water_contact(p - k->bmin[a], k->wall_r0, k->wall_a, k->wall_damp, vn);
		wall[a] -= thaw_water_contact(k->bmax[a] - p, k->wall_r0, k->wall_a, k->wall_damp,
					      -vn);
	}
	return thaw_f3_add(acc, thaw_f3_make(wall[0], wall[1] - k->gravity, wall[2]));
}

/*
 * Eq. 3.11/3.13 for particle i: the acceleration from pressure (symmetric
 * form; ice and walls mirror p_i), Morris viscosity (towards water and the
 * resting ice), Eq. 3.14 tension, the contact repulsion and gravity, its
 * water neighbours found through the grid.  With prho2 all zero it is the
 * non-pressure part DFSPH integrates (shared/water_dfsph.h).
 */
THAW_KFN thaw_f3 thaw_water_force_acc(const struct thaw_water_k *k, thaw_u32 i,
				      const THAW_GLOBAL float *pos, const THAW_GLOBAL float *vel,
				      const THAW_GLOBAL thaw_u32 *pvq,
				      const THAW_GLOBAL float *density,
				      const THAW_GLOBAL float *prho2,
				      const THAW_GLOBAL thaw_u32 *cell_start,
				      const THAW_GLOBAL thaw_i32 *cell,
				      const THAW_GLOBAL thaw_water_u8 *alive)
{
	thaw_f3 xi = thaw_f3_load(pos, i), vi = thaw_f3_load(vel, i);
	float pr_i = prho2[i], inv_rho_i = 1.0f / density[i];
	thaw_i32 near = thaw_water_near_walls(k, xi);
	thaw_f3 acc = thaw_f3_make(0.0f, 0.0f, 0.0f);
	struct thaw_water_nbrs nb = thaw_water_nbrs_around(k, xi);
	for (thaw_i32 jn; (jn = thaw_water_nbrs_next(k, xi, pos, cell_start, &nb)) >= 0;) {
		thaw_u32 j = (thaw_u32)jn;
		thaw_f3 xj = thaw_f3_load(pos, j);
		acc = thaw_water_force_pair(k, i, j, near, xi, vi, pr_i, inv_rho_i, xj,
					    thaw_f3_load(vel, j), (float)pvq[j] * k->mass_q,
					    prho2[j], density[j], acc);
	}
	return thaw_water_force_rest(k, xi, vi, pr_i, inv_rho_i, cell, alive, acc);
}

/*
 * thaw_water_force_acc from i's neighbour list (lj[i * stride ..], list_n
 * of them: the water neighbours within R in the grid's visiting order, i
 * itself among them only when it has images), which the density pass
 * wrote from the same positions: the same terms in the same order, so the
 * same bits, without the grid walk.  A list longer than stride was not
 * stored whole: that particle walks the grid.
 */
THAW_KFN thaw_f3
thaw_water_force_acc_list(const struct thaw_water_k *k, thaw_u32 i, thaw_u32 stride,
			  const THAW_GLOBAL thaw_u32 *list_n, const THAW_GLOBAL thaw_u32 *lj,
			  const THAW_GLOBAL float *pos, const THAW_GLOBAL float *vel,
			  const THAW_GLOBAL thaw_u32 *pvq, const THAW_GLOBAL float *density,
			  const THAW_GLOBAL float *prho2, const THAW_GLOBAL thaw_u32 *cell_start,
			  const THAW_GLOBAL thaw_i32 *cell, const THAW_GLOBAL thaw_water_u8 *alive)
{
	if (list_n[i] > stride)
		return thaw_water_force_acc(k, i, pos, vel, pvq, density, prho2, cell_start, cell,
					    alive);
	thaw_f3 xi = thaw_f3_load(pos, i), vi = thaw_f3_load(vel, i);
	float pr_i = prho2[i], inv_rho_i = 1.0f / density[i];
	thaw_i32 near = thaw_water_near_walls(k, xi);
	thaw_f3 acc = thaw_f3_make(0.0f, 0.0f, 0.0f);
	for (thaw_u32 e = i * stride, end = e + list_n[i]; e < end; e++) {
		thaw_u32 j = lj[e];
		acc = thaw_water_force_pair(k, i, j, near, xi, vi, pr_i, inv_rho_i,
					    thaw_f3_load(pos, j), thaw_f3_load(vel, j),
					    (float)pvq[j] * k->mass_q, prho2[j], density[j], acc);
	}
	return thaw_water_force_rest(k, xi, vi, pr_i, inv_rho_i, cell, alive, acc);
}

/* One symplectic Euler step of k->dt from (xi, vi) under acc: the new
 * velocity (capped at v_cap) and position (inside the walls) into the out
 * arrays at i. */
THAW_KFN void thaw_water_advance(const struct thaw_water_k *k, thaw_u32 i, thaw_f3 xi, thaw_f3 vi,
				 thaw_f3 acc, THAW_GLOBAL float *pos_out,
				 THAW_GLOBAL float *vel_out)
{
	thaw_f3 v = thaw_f3_add(vi, thaw_f3_scale(acc, k->dt));
	float v2 = thaw_f3_dot(v, v);
	if (!(v2 <= k->v_cap * k->v_cap))
		v = v2 > 0.0f ? thaw_f3_scale(v, k->v_cap / sqrtf(v2))
			      : thaw_f3_make(0.0f, 0.0f, 0.0f);
	thaw_f3 xn = thaw_f3_add(xi, thaw_f3_scale(v, k->dt));
	if (!(thaw_f3_dot(xn, xn) >= 0.0f)) {
		/* not finite: keep the particle where it was, at rest */
		xn = xi;
		v = thaw_f3_make(0.0f, 0.0f, 0.0f);
	}
	thaw_f3 xc = thaw_water_clamp_domain(k, xn);
	/* a wall stops the velocity into it */
	if (xc.x != xn.x)
		v.x = 0.0f;
	if (xc.y != xn.y)
		v.y = 0.0f;
	if (xc.z != xn.z)
		v.z = 0.0f;
	thaw_f3_store(pos_out, i, xc);
	thaw_f3_store(vel_out, i, v);
}

/* Eq. 3.11/3.13 for particle i, one symplectic Euler substep of WCSPH:
 * thaw_water_force_acc, then thaw_water_advance.  The inputs are only
 * read. */
THAW_KFN void thaw_water_force(const struct thaw_water_k *k, thaw_u32 i,
			       const THAW_GLOBAL float *pos, const THAW_GLOBAL float *vel,
			       const THAW_GLOBAL thaw_u32 *pvq, const THAW_GLOBAL float *density,
			       const THAW_GLOBAL float *prho2,
			       const THAW_GLOBAL thaw_u32 *cell_start,
			       const THAW_GLOBAL thaw_i32 *cell,
			       const THAW_GLOBAL thaw_water_u8 *alive, THAW_GLOBAL float *pos_out,
			       THAW_GLOBAL float *vel_out)
{
	thaw_f3 acc =
		thaw_water_force_acc(k, i, pos, vel, pvq, density, prho2, cell_start, cell, alive);
	thaw_water_advance(k, i, thaw_f3_load(pos, i), thaw_f3_load(vel, i), acc, pos_out, vel_out);
}

/* Sphere for rendering: centre and the radius of a ball of the particle's
 * volume (0 for an empty slot). */
THAW_KFN void thaw_water_sphere(const struct thaw_water_k *k, thaw_u32 p,
				const THAW_GLOBAL float *pos, const THAW_GLOBAL thaw_u32 *pvq,
				THAW_GLOBAL float *out)
{
	float vol = (float)pvq[p] * k->quantum;
	out[4 * p] = pos[3 * p];
	out[4 * p + 1] = pos[3 * p + 1];
	out[4 * p + 2] = pos[3 * p + 2];
	out[4 * p + 3] = cbrtf(vol * 0.238732414637843f); /* 3 / (4 pi) */
}

#endif
