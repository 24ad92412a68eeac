/*
 * shared/water_virtual.h — virtual water on the ice (thesis 3.4): taking in
 * what the thermal stage melted, the four transfer cases of 3.4.1, water
 * particle creation (3.4.2) and the two special cases of 3.4.3.
 *
 * Every volume here is an integer count of quanta (shared/water.h).  A
 * transfer is computed by the particle that gives, which adds each share
 * to the receiver's delta[] atomically and takes the sum off its own:
 * integer adds commute, so the result is the same in any order and the
 * total never changes.  docs/water.md draws the four cases.
 */
#ifndef THAW_CL_SHARED_WATER_VIRTUAL_H
#define THAW_CL_SHARED_WATER_VIRTUAL_H

#include "shared/water.h"
#include "shared/water_sph.h" /* thaw_water_birth_free */

/* What side face f (0 -x, 1 +x, 2 -z, 3 +z) of a particle leads to. */
#define THAW_WATER_CASE_BLOCKED                                                                    \
	0		       /* a neighbour with as much water or more, or no shared surface     \
				*/
#define THAW_WATER_CASE_SIDE 1 /* case 1: P1 beside, less water */
#define THAW_WATER_CASE_EDGE 2 /* case 2: no P1; P2 one below the empty side cell */
#define THAW_WATER_CASE_WALL 3 /* case 3: no P1, no P2; P3 right below: down the wall */
#define THAW_WATER_CASE_DRIP 4 /* case 4: nothing: the water can only drip */

/* Flags the transfer pass leaves for the drip pass. */
#define THAW_WATER_F_NONE_WANTED 1 /* the wanted set W was empty */
#define THAW_WATER_F_DRIP_SHIFT	 1 /* bits 1-4: side faces in case 4 */

THAW_KFN thaw_i32 thaw_water_face_dx(int f)
{
	return f == 0 ? -1 : f == 1 ? 1 : 0;
}
THAW_KFN thaw_i32 thaw_water_face_dz(int f)
{
	return f == 2 ? -1 : f == 3 ? 1 : 0;
}

/* Open faces of the particle in cell (x, y, z): bit d set when its
 * 6-neighbour d (voxel.h order: -x +x -y +y -z +z) holds no live ice. */
THAW_KFN thaw_i32 thaw_water_open_mask(const struct thaw_water_k *k,
				       const THAW_GLOBAL thaw_i32 *cell,
				       const THAW_GLOBAL thaw_water_u8 *alive, thaw_i32 x,
				       thaw_i32 y, thaw_i32 z)
{
	thaw_i32 m = 0;
	m |= (thaw_water_ice_at(k, cell, alive, x - 1, y, z) < 0) << 0;
	m |= (thaw_water_ice_at(k, cell, alive, x + 1, y, z) < 0) << 1;
	m |= (thaw_water_ice_at(k, cell, alive, x, y - 1, z) < 0) << 2;
	m |= (thaw_water_ice_at(k, cell, alive, x, y + 1, z) < 0) << 3;
	m |= (thaw_water_ice_at(k, cell, alive, x, y, z - 1) < 0) << 4;
	m |= (thaw_water_ice_at(k, cell, alive, x, y, z + 1) < 0) << 5;
	return m;
}

/*
 * Thesis 3.4.1: the case that holds on side face f of live particle i in
 * cell (x, y, z), and in *target the particle of W it adds (or -1).
 * Case 1 also asks that P0 and P1 share a face open to the air that is not
 * the one between them (both wet on top, or both on the same wall): water
 * runs along a surface, never into the ice.
 */
THAW_KFN int thaw_water_face_case(const struct thaw_water_k *k, const THAW_GLOBAL thaw_i32 *cell,
				  const THAW_GLOBAL thaw_water_u8 *alive,
				  const THAW_GLOBAL thaw_i32 *vq, thaw_i32 i, thaw_i32 x,
				  thaw_i32 y, thaw_i32 z, int f, thaw_i32 *target)
{
	thaw_i32 sx = x + thaw_water_face_dx(f), sz = z + thaw_water_face_dz(f);
	thaw_i32 p1 = thaw_water_ice_at(k, cell, alive, sx, y, sz);
	*target = -1;
	if (p1 >= 0) {
		/* faces along the P0-P1 axis are not a shared surface */
		thaw_i32 along = f < 2 ? 0x03 : 0x30;
		thaw_i32 shared = thaw_water_open_mask(k, cell, alive, x, y, z) &
				  thaw_water_open_mask(k, cell, alive, sx, y, sz) & ~along;
		if (vq[p1] < vq[i] && shared) {
			*target = p1;
			return THAW_WATER_CASE_SIDE;
		}
		return THAW_WATER_CASE_BLOCKED;
	}
	thaw_i32 p2 = thaw_water_ice_at(k, cell, alive, sx, y - 1, sz);
	if (p2 >= 0) {
		*target = p2;
		return THAW_WATER_CASE_EDGE;
	}
	thaw_i32 p3 = thaw_water_ice_at(k, cell, alive, x, y - 1, z);
	if (p3 >= 0) {
		*target = p3;
		return THAW_WATER_CASE_WALL;
	}
	return THAW_WATER_CASE_DRIP;
}

/*
 * Thesis 3.4.1 for particle i: test the four side faces in turn, collect W,
 * offer flow_q16/65536 of the water and share it among W in proportion to
 * each member's water (plus film_floor, so a dry member still gets some).
 * A case-1 share is capped at half the difference, so level neighbours
 * settle instead of swapping water back and forth.  Shares round down;
 * what is left stays with P0.  Returns the F_ flags for the drip pass.
 */
THAW_KFN thaw_i32 thaw_water_transfer_particle(const struct thaw_water_k *k, thaw_u32 i,
					       const THAW_GLOBAL thaw_i32 *ijk,
					       const THAW_GLOBAL thaw_i32 *cell,
					       const THAW_GLOBAL thaw_water_u8 *alive,
					       const THAW_GLOBAL thaw_i32 *vq,
					       THAW_GLOBAL thaw_i32 *delta)
{
	if (!alive[i])
		return 0;
	thaw_i32 x = ijk[3 * i], y = ijk[3 * i + 1], z = ijk[3 * i + 2];
	thaw_i32 self = (thaw_i32)i, mine = vq[i];
	thaw_i32 target[4], kind[4], n = 0, flags = 0;
	for (int f = 0; f < 4; f++) {
		thaw_i32 t;
		int c = thaw_water_face_case(k, cell, alive, vq, self, x, y, z, f, &t);
		if (c == THAW_WATER_CASE_DRIP)
			flags |= 1 << (THAW_WATER_F_DRIP_SHIFT + f);
		if (t >= 0) {
			target[n] = t;
			kind[n] = c;
			n++;
		}
	}
	if (n == 0)
		flags |= THAW_WATER_F_NONE_WANTED;
	if (n == 0 || mine <= 0)
		return flags;
	thaw_water_i64 offer = ((thaw_water_i64)mine * k->flow_q16) >> 16;
	thaw_water_i64 weight_sum = 0;
	for (thaw_i32 m = 0; m < n; m++)
		weight_sum +=
			(thaw_water_i64)(vq[target[m]] > 0 ? vq[target[m]] : 0) + k->film_floor;
	thaw_i32 given = 0;
	for (thaw_i32 m = 0; m < n; m++) {
		thaw_i32 theirs = vq[target[m]];
		thaw_water_i64 w = (thaw_water_i64)(theirs > 0 ? theirs : 0) + k->film_floor;
		thaw_water_i64 share = offer * w / weight_sum;
		if (kind[m] == THAW_WATER_CASE_SIDE) {
			thaw_water_i64 cap = ((thaw_water_i64)mine - theirs) / 2;
			share = share < cap ? share : cap;
		}
		if (share > 0) {
			THAW_WATER_ATOMIC_ADD(&delta[target[m]], (thaw_i32)share);
			given += (thaw_i32)share;
		}
	}
	if (given)
		THAW_WATER_ATOMIC_ADD(&delta[i], -given);
	return flags;
}

/*
 * Take the thermal stage's change of water[i] since this stage last wrote
 * it (Eq. 3.10's growth, or refreezing) into whole quanta vq[i] plus a
 * sub-quantum carry[i].  water[i] was last written as (float)vq * quantum,
 * so the difference is the thermal change exactly (Sterbenz) whenever one
 * step changes it by less than it holds.  Not-finite input is dropped.
 */
THAW_KFN void thaw_water_ingest(const struct thaw_water_k *k, thaw_u32 i,
				const THAW_GLOBAL float *water, THAW_GLOBAL thaw_i32 *vq,
				THAW_GLOBAL float *carry)
{
	float was = (float)vq[i] * k->quantum;
	float t = (water[i] - was) * k->inv_quantum;
	if (!(fabsf(t) < 1.0e9f))
		return;
	float whole = floorf(t);
	/* t - floor(t) and the scaling by a power of two are exact. */
	float c = carry[i] + (t - whole) * k->quantum;
	float more = floorf(c * k->inv_quantum);
	carry[i] = c - more * k->quantum;
	vq[i] = vq[i] + (thaw_i32)whole + (thaw_i32)more;
}

/* V_d a live ice particle may hold while its drips wait for a spot beyond
 * its faces that no drop of the call's start is near
 * (thaw_water_birth_free).  Past it a drip may be born next to such a drop
 * (still never where another drip of the same call is born:
 * thaw_water_drip_claim), so the quanta stay below 2^24 (~8 V_d), where
 * (float)vq * quantum in ice->water is exact (nd < 2^21); at 6-7 V_d the
 * conservation test breaks. */
#define THAW_WATER_WAIT_MAX 4

/* Most particles one isolated removed ice particle's water becomes (a
 * 3 x 3 x 3 block); beyond 27 V_d the pieces are heavier than V_d. */
#define THAW_WATER_RELEASE_MAX 27

/*
 * Thesis 3.4.3, first case: a removed particle hands its water to its live
 * 6-neighbours, in equal integer shares (the first takes the remainder).
 * Returns how many particles its water becomes when it has no live
 * neighbour and holds water (0 otherwise): one per V_d begun, at most
 * THAW_WATER_RELEASE_MAX, placed by thaw_water_release_pieces.  Only
 * removed particles' own vq is written.
 */
THAW_KFN int thaw_water_release(const struct thaw_water_k *k, thaw_u32 i,
				const THAW_GLOBAL thaw_i32 *ijk, const THAW_GLOBAL thaw_i32 *cell,
				const THAW_GLOBAL thaw_water_u8 *alive, THAW_GLOBAL thaw_i32 *vq,
				THAW_GLOBAL thaw_i32 *delta)
{
	thaw_i32 mine = vq[i];
	if (alive[i] || mine == 0)
		return 0;
	thaw_i32 x = ijk[3 * i], y = ijk[3 * i + 1], z = ijk[3 * i + 2];
	thaw_i32 nb[6], n = 0;
	for (int d = 0; d < 6; d++) {
		thaw_i32 ox = d == 0 ? -1 : d == 1 ? 1 : 0;
		thaw_i32 oy = d == 2 ? -1 : d == 3 ? 1 : 0;
		thaw_i32 oz = d == 4 ? -1 : d == 5 ? 1 : 0;
		thaw_i32 j = thaw_water_ice_at(k, cell, alive, x + ox, y + oy, z + oz);
		if (j >= 0)
			nb[n++] = j;
	}
	if (n == 0) {
		if (mine <= 0)
			return 0;
		thaw_i32 pieces = (thaw_i32)(((thaw_water_i64)mine + k->nd - 1) / k->nd);
		return pieces < THAW_WATER_RELEASE_MAX ? pieces : THAW_WATER_RELEASE_MAX;
	}
	thaw_i32 each = mine / n; /* truncates toward zero, so a debt splits too */
	THAW_WATER_ATOMIC_ADD(&delta[nb[0]], mine - each * (n - 1));
	for (thaw_i32 m = 1; m < n; m++)
		THAW_WATER_ATOMIC_ADD(&delta[nb[m]], each);
	vq[i] = 0;
	return 0;
}

/* Spot m of the block of n (thaw_water_release) on which removed ice
 * particle i's water is laid out: spacing dx about the cell's centre. */
THAW_KFN thaw_f3 thaw_water_release_spot(const struct thaw_water_k *k, thaw_u32 i,
					 const THAW_GLOBAL thaw_i32 *ijk, thaw_i32 n, thaw_i32 m)
{
	thaw_i32 side = 1;
	while (side * side * side < n)
		side++;
	thaw_f3 c = thaw_water_cell_centre(k, ijk[3 * i], ijk[3 * i + 1], ijk[3 * i + 2]);
	float mid = 0.5f * (float)(side - 1);
	thaw_f3 off = thaw_f3_make((float)(m % side) - mid, (float)(m / side % side) - mid,
				   (float)(m / (side * side)) - mid);
	return thaw_water_clamp_domain(k, thaw_f3_add(c, thaw_f3_scale(off, k->dx)));
}

/*
 * Thesis 3.4.3, first case, isolated: bit m set for each of the n spots
 * (thaw_water_release_spot) with no drop of the call's start within dx
 * (thaw_water_birth_free, the drips' rule).  A piece laid on a drop that
 * is still there (the last release's, hanging in the cell) doubles the
 * density at that point, and Tait throws both out at metres per second;
 * the piece's water waits in vq[i] instead.  *free_n: how many bits.
 */
THAW_KFN thaw_u32 thaw_water_release_free(const struct thaw_water_k *k, thaw_u32 i,
					  const THAW_GLOBAL thaw_i32 *ijk, thaw_i32 n,
					  const THAW_GLOBAL float *pos,
					  const THAW_GLOBAL thaw_u32 *pvq,
					  const THAW_GLOBAL thaw_u32 *cell_start, thaw_i32 *free_n)
{
	thaw_u32 mask = 0;
	*free_n = 0;
	for (thaw_i32 m = 0; m < n; m++)
		if (thaw_water_birth_free(k, thaw_water_release_spot(k, i, ijk, n, m), pos, pvq,
					  cell_start)) {
			mask |= 1u << m;
			*free_n += 1;
		}
	return mask;
}

/*
 * Thesis 3.4.3, first case, isolated: removed ice particle i's water
 * becomes particles in slots s0, s0+1, ... (those below capacity), one on
 * each free spot (mask, thaw_water_release_free) of its block of n.  The n
 * shares are equal (spot 0 takes the remainder), so a piece holds at most
 * V_d: one particle holding all of it would be several V_d at one point,
 * Tait would give it ~10^6 Pa and it would blow its neighbours away.  The
 * shares of occupied spots, and of pieces past capacity, stay in vq[i]
 * for the next call.  Tags count0 + m ice_count + i keep every new
 * particle's tag distinct.
 */
THAW_KFN void thaw_water_release_pieces(const struct thaw_water_k *k, thaw_u32 i,
					const THAW_GLOBAL thaw_i32 *ijk, thaw_u32 s0, thaw_i32 n,
					thaw_u32 mask, THAW_GLOBAL thaw_i32 *vq,
					THAW_GLOBAL float *pos, THAW_GLOBAL float *vel,
					THAW_GLOBAL thaw_u32 *pvq, THAW_GLOBAL thaw_u32 *ptag)
{
	thaw_i32 mine = vq[i], each = mine / n;
	thaw_i32 left = mine;
	thaw_u32 s = s0;
	for (thaw_i32 m = 0; m < n; m++) {
		if (!(mask >> m & 1u))
			continue;
		if (s >= k->capacity)
			break;
		thaw_i32 q = m == 0 ? mine - each * (n - 1) : each;
		thaw_water_put_particle(s, thaw_water_release_spot(k, i, ijk, n, m),
					thaw_f3_make(0.0f, 0.0f, 0.0f), (thaw_u32)q,
					k->count0 + (thaw_u32)m * k->ice_count + i, pos, vel, pvq,
					ptag);
		left -= q;
		s++;
	}
	vq[i] = left;
}

/*
 * Thesis 3.4.3, second case: a water particle inside a live ice cell, or at
 * rest on top of one, goes back into that ice particle's virtual water.
 * Returns 1 when particle p was taken in (its pvq is then 0: gone).
 */
THAW_KFN int thaw_water_absorb(const struct thaw_water_k *k, thaw_u32 p,
			       const THAW_GLOBAL float *pos, const THAW_GLOBAL float *vel,
			       THAW_GLOBAL thaw_u32 *pvq, const THAW_GLOBAL thaw_i32 *cell,
			       const THAW_GLOBAL thaw_water_u8 *alive, THAW_GLOBAL thaw_i32 *delta)
{
	if (pvq[p] == 0 || k->lat[0] == 0)
		return 0;
	thaw_f3 x = thaw_f3_load(pos, p);
	thaw_i32 cx = thaw_water_lattice_coord(k, x.x, 0);
	thaw_i32 cy = thaw_water_lattice_coord(k, x.y, 1);
	thaw_i32 cz = thaw_water_lattice_coord(k, x.z, 2);
	thaw_i32 b = thaw_water_ice_at(k, cell, alive, cx, cy, cz);
	if (b < 0) {
		thaw_f3 v = thaw_f3_load(vel, p);
		if (thaw_f3_dot(v, v) < k->rest_speed2)
			b = thaw_water_ice_at(k, cell, alive, cx, cy - 1, cz);
	}
	if (b < 0)
		return 0;
	THAW_WATER_ATOMIC_ADD(&delta[b], (thaw_i32)pvq[p]);
	pvq[p] = 0;
	return 1;
}

/*
 * Thesis 3.4.2: the spots where live particle i (flags from the transfer
 * pass) may shed a water particle, in the order it tries them: its case-4
 * side faces, from a face that rotates with the call and the particle so
 * no side is favoured; then, when W was empty, straight down if that cell
 * is free and above the floor.  faces[] gets 0-3 (side) or 4 (down);
 * returns how many (0-5).
 */
THAW_KFN int thaw_water_drip_faces(const struct thaw_water_k *k, thaw_u32 i, thaw_i32 flags,
				   const THAW_GLOBAL thaw_i32 *ijk,
				   const THAW_GLOBAL thaw_i32 *cell,
				   const THAW_GLOBAL thaw_water_u8 *alive, int *faces)
{
	thaw_i32 side = flags >> THAW_WATER_F_DRIP_SHIFT & 15;
	int n = 0;
	for (thaw_u32 t = 0; t < 4; t++) {
		int f = (int)((t + k->call + i) & 3u);
		if (side >> f & 1)
			faces[n++] = f;
	}
	if (!(flags & THAW_WATER_F_NONE_WANTED))
		return n;
	thaw_i32 x = ijk[3 * i], y = ijk[3 * i + 1], z = ijk[3 * i + 2];
	thaw_f3 below = thaw_water_cell_centre(k, x, y - 1, z);
	if (thaw_water_ice_at(k, cell, alive, x, y - 1, z) < 0 &&
	    below.y >= k->bmin[1] + 0.5f * k->dx)
		faces[n++] = 4;
	return n;
}

/* The first spot of thaw_water_drip_faces, or -1 when it cannot shed. */
THAW_KFN int thaw_water_drip_face(const struct thaw_water_k *k, thaw_u32 i, thaw_i32 flags,
				  const THAW_GLOBAL thaw_i32 *ijk, const THAW_GLOBAL thaw_i32 *cell,
				  const THAW_GLOBAL thaw_water_u8 *alive)
{
	int faces[5];
	return thaw_water_drip_faces(k, i, flags, ijk, cell, alive, faces) ? faces[0] : -1;
}

/* Position and velocity of a particle shed by the ice particle in cell
 * (x, y, z) through face f (thaw_water_drip_face): the centre of the free
 * cell beyond the face, moving out of the ice at launch_speed. */
THAW_KFN void thaw_water_drip_start(const struct thaw_water_k *k, thaw_i32 x, thaw_i32 y,
				    thaw_i32 z, int f, thaw_f3 *p, thaw_f3 *v)
{
	thaw_f3 dir = f == 4 ? thaw_f3_make(0.0f, -1.0f, 0.0f)
			     : thaw_f3_make((float)thaw_water_face_dx(f), 0.0f,
					    (float)thaw_water_face_dz(f));
	thaw_f3 c = thaw_water_cell_centre(k, x, y, z);
	*p = thaw_water_clamp_domain(k, thaw_f3_add(c, thaw_f3_scale(dir, k->h_ice)));
	*v = thaw_f3_scale(dir, k->launch_speed);
}

/* Slot of the birth spot beyond face f (thaw_water_drip_faces) of the
 * lattice cell (x, y, z) in the claim array: the lattice grown by one cell
 * on each side, (lat[0] + 2) (lat[1] + 2) (lat[2] + 2) slots.  Distinct
 * lattice cells are h > dx apart, so one birth per slot and call never
 * puts two new drops inside each other. */
THAW_KFN thaw_u32 thaw_water_birth_slot(const struct thaw_water_k *k, thaw_i32 x, thaw_i32 y,
					thaw_i32 z, int f)
{
	/* f = face + 5 m: the spot m rows up (thaw_water_drip_pick) */
	y += f / 5;
	f %= 5;
	thaw_i32 bx = x + (f < 4 ? thaw_water_face_dx(f) : 0) + 1;
	thaw_i32 by = y - (f == 4) + 1;
	thaw_i32 bz = z + (f < 4 ? thaw_water_face_dz(f) : 0) + 1;
	return ((thaw_u32)bz * (thaw_u32)(k->lat[1] + 2) + (thaw_u32)by) *
		       (thaw_u32)(k->lat[0] + 2) +
	       (thaw_u32)bx;
}

/*
 * Thesis 3.4.2: the face live ice particle i, holding q quanta after the
 * transfer, sheds a drip through this call, or -1: the first of its spots
 * (thaw_water_drip_faces) with no drop of the call's start within dx.
 * Once it holds more than THAW_WATER_WAIT_MAX V_d it may also shed up the
 * side: the first free spot beside one of its side faces m = 1, 2, ... rows
 * higher (up to the lattice top) whose cell holds no ice, returned as
 * face + 5 m; only when none is free, simply its first spot.  A puddle
 * at rest on the floor holds the bottom row's spots for good; a drip forced
 * into it was born 0.4 dx from a drop, and Tait threw both out at 1.7 m/s
 * (docs/water.md).
 * *p, *v: where the drip starts and how fast.  The claim pass and the drip
 * pass both ask this, on the same inputs, so they agree.
 */
THAW_KFN int thaw_water_drip_pick(const struct thaw_water_k *k, thaw_u32 i, thaw_i32 q,
				  thaw_i32 flags, const THAW_GLOBAL thaw_i32 *ijk,
				  const THAW_GLOBAL thaw_i32 *cell,
				  const THAW_GLOBAL thaw_water_u8 *alive,
				  const THAW_GLOBAL float *pos, const THAW_GLOBAL thaw_u32 *pvq,
				  const THAW_GLOBAL thaw_u32 *cell_start, thaw_f3 *p, thaw_f3 *v)
{
	if (!alive[i] || q <= k->nd || (k->flags & THAW_WATER_NO_TRANSFER))
		return -1;
	int faces[5];
	int n = thaw_water_drip_faces(k, i, flags, ijk, cell, alive, faces);
	thaw_i32 x = ijk[3 * i], y = ijk[3 * i + 1], z = ijk[3 * i + 2];
	for (int m = 0; m < n; m++) {
		thaw_water_drip_start(k, x, y, z, faces[m], p, v);
		if (thaw_water_birth_free(k, *p, pos, pvq, cell_start))
			return faces[m];
	}
	if (n == 0 || q <= THAW_WATER_WAIT_MAX * k->nd)
		return -1;
	for (int up = 1; y + up <= k->lat[1]; up++)
		for (int m = 0; m < n; m++) {
			int f = faces[m];
			if (f == 4 || thaw_water_ice_at(k, cell, alive, x + thaw_water_face_dx(f),
							y + up, z + thaw_water_face_dz(f)) >= 0)
				continue;
			thaw_water_drip_start(k, x, y + up, z, f, p, v);
			if (thaw_water_birth_free(k, *p, pos, pvq, cell_start))
				return f + 5 * up;
		}
	thaw_water_drip_start(k, x, y, z, faces[0], p, v);
	return faces[0];
}

/*
 * Thesis 3.4.2, one birth per spot: ice particle i stakes its pick on the
 * spot's claim slot (all ~0 at the start of the call); the lowest index
 * wins, whatever order the work-items run in, so C and CL agree.
 */
THAW_KFN void thaw_water_drip_claim(const struct thaw_water_k *k, thaw_u32 i, thaw_i32 q,
				    thaw_i32 flags, const THAW_GLOBAL thaw_i32 *ijk,
				    const THAW_GLOBAL thaw_i32 *cell,
				    const THAW_GLOBAL thaw_water_u8 *alive,
				    const THAW_GLOBAL float *pos, const THAW_GLOBAL thaw_u32 *pvq,
				    const THAW_GLOBAL thaw_u32 *cell_start,
				    THAW_GLOBAL thaw_u32 *claim)
{
	thaw_f3 p, v;
	int f = thaw_water_drip_pick(k, i, q, flags, ijk, cell, alive, pos, pvq, cell_start, &p,
				     &v);
	if (f >= 0)
		THAW_WATER_ATOMIC_MIN(&claim[thaw_water_birth_slot(k, ijk[3 * i], ijk[3 * i + 1],
								   ijk[3 * i + 2], f)],
				      i);
}

#endif
