/*
 * shared/water.h — what every per-element function of the meltwater stage
 * (thesis 3.4-3.5) needs: the per-call constants, lattice look-ups of the
 * ice, and integer atomics that the C twin runs as plain adds.
 *
 * Included by shared/water_virtual.h (virtual water, 3.4) and
 * shared/water_sph.h (SPH, 3.5), which cl/water.cl and src/water/water_ref.c
 * include.  Water volumes are integers: multiples of one quantum, a power
 * of two near 2^-20 V_d, so that moving water never rounds and adding it
 * up in any order gives the same sum (docs/water.md, "Exact volume").
 */
#ifndef THAW_CL_SHARED_WATER_H
#define THAW_CL_SHARED_WATER_H

#include "shared/kfn.h"

#ifdef __OPENCL_VERSION__
typedef uchar thaw_water_u8;
typedef long thaw_water_i64;
#define THAW_WATER_ATOMIC_ADD(p, v) atomic_add((p), (v))
#define THAW_WATER_ATOMIC_INC(p)    atomic_inc((p))
#define THAW_WATER_ATOMIC_MIN(p, v) atomic_min((p), (v))
#else
typedef uint8_t thaw_water_u8;
typedef int64_t thaw_water_i64;
/* The C twin runs one element at a time: a plain add is the atomic. */
static inline thaw_i32 thaw_water_atomic_add(thaw_i32 *p, thaw_i32 v)
{
	thaw_i32 old = *p;
	*p = old + v;
	return old;
}
static inline thaw_u32 thaw_water_atomic_inc(thaw_u32 *p)
{
	return (*p)++;
}
#define THAW_WATER_ATOMIC_ADD(p, v) thaw_water_atomic_add((p), (v))
static inline void thaw_water_atomic_min(thaw_u32 *p, thaw_u32 v)
{
	if (v < *p)
		*p = v;
}
#define THAW_WATER_ATOMIC_INC(p)    thaw_water_atomic_inc((p))
#define THAW_WATER_ATOMIC_MIN(p, v) thaw_water_atomic_min((p), (v))
#endif

/*
 * fmaxf and fminf as the C twin's hot loops need them: glibc's are calls
 * (GCC inlines them only without NaNs and signed zeros), these are one
 * maxss or minss and return what glibc's return for every input, NaN
 * included (a > b ? a : b, the other one when one is a NaN).  OpenCL's
 * fmax and fmin are built in.
 */
#ifdef __OPENCL_VERSION__
#define thaw_water_max fmax
#define thaw_water_min fmin
#else
static inline float thaw_water_max(float a, float b)
{
	return a > b || b != b ? a : b;
}
static inline float thaw_water_min(float a, float b)
{
	return a < b || b != b ? a : b;
}
#endif

/* The C twin inlines the pair functions of the neighbour loops, which
 * GCC otherwise calls once a neighbour with a dozen arguments. */
#ifdef __OPENCL_VERSION__
#define THAW_WATER_HOT
#else
#define THAW_WATER_HOT __attribute__((always_inline))
#endif

/* Flags in struct thaw_water_k and struct thaw_water_params. */
#define THAW_WATER_NO_TENSION  1 /* drop Eq. 3.14 (validation against inviscid data) */
#define THAW_WATER_NO_TRANSFER 2 /* no virtual water transfer, creation or absorption */
#define THAW_WATER_SLIP_FLOOR  4 /* free-slip floor (default: no-slip, docs/water.md) */

/* The largest rho / rho0 the equation of state sees: a pile-up cannot
 * overflow a float.  A constant, not a member of thaw_water_k, so the
 * struct keeps its size (src/water/water_cl.c asserts it). */
#define THAW_WATER_EOS_MAX 2.0f

/*
 * Per-call constants, filled by water_setup() (src/water/water.c) for both
 * paths.  4-byte members only, so C and OpenCL C lay it out alike and it
 * travels as one kernel argument.
 */
struct thaw_water_k {
	/* The ice lattice (all zero without ice). */
	thaw_i32 lat[3];    /* cells per axis */
	float lorigin[3];   /* world position of the lattice's min corner, m */
	float h_ice;	    /* voxel edge, m */
	float inv_h_ice;    /* 1/m */
	thaw_u32 ice_count; /* ice slots */
	/* Volume bookkeeping (3.4). */
	float quantum; /* m^3 per unit of volume, a power of two */
	float inv_quantum;
	thaw_i32 nd;	     /* quanta in one water particle, V_d */
	thaw_i32 flow_q16;   /* fraction of its water a particle offers per call, /65536 */
	thaw_i32 film_floor; /* quanta added to each receiver's weight */
	thaw_u32 call;	     /* call counter: rotates the drip-face order */
	thaw_u32 count0;     /* water particles at the start of the call */
	float launch_speed;  /* m/s, new particles (3.4.2) */
	float rest_speed2;   /* (m/s)^2 below which a particle rests (3.4.3) */
	/* SPH (3.5). */
	float dx;     /* nominal particle spacing V_d^(1/3), m */
	float radius; /* support radius R, m */
	float inv_radius;
	float radius2;
	float w_norm;	/* 21 / (2 pi R^3) */
	float g_norm;	/* 210 / (pi R^5) */
	float rho0;	/* kg/m^3 */
	float mass_q;	/* kg per quantum: rho0 quantum */
	float mass_ice; /* kg of one boundary (ice) particle: rho0 h_ice^3 */
	float eos_b;	/* Tait stiffness rho0 c^2 / 7, Pa */
	float nu;	/* kinematic viscosity, physical + artificial, m^2/s */
	float nu_wall;	/* m^2/s: the floor's no-slip friction, the physical nu only
			   (0 with THAW_WATER_SLIP_FLOOR) */
	float eta2;	/* Morris's 0.01 h^2 against r = 0, m^2 */
	float k_water;	/* Eq. 3.14 coefficients, m^2/s^2 */
	float k_ice;
	float eps2; /* Eq. 3.14 regularisation (dx/2)^2, m^2 */
	float tie2; /* below this r^2 two particles count as coincident */
	/* Contact repulsion a (1 - r/r0)^2 for r < r0, damped by -damp v_n:
	 * holds particles that have no pressure (alone, at a free surface)
	 * off the walls, the ice and each other. */
	float wall_r0, wall_a, wall_damp;    /* r0 = dx/2 from a wall plane */
	float ice_r0, ice_a, ice_damp;	     /* r0 = (h + dx)/2 from an ice centre */
	float water_r0, water_a, water_damp; /* r0 = 0.7 dx between particles */
	float gravity;			     /* m/s^2, along -y */
	float v_cap;   /* m/s: no particle moves faster (the CFL bound holds) */
	float dt;      /* s, one SPH substep */
	float bmin[3]; /* domain walls, m */
	float bmax[3];
	thaw_i32 gdims[3]; /* neighbour grid cells per axis, cell edge = R */
	thaw_u32 ncells;
	/* The table the grid's cells are counted in (cell_start): a slot per
	 * cell (hashed 0, nbuckets = ncells), or nbuckets = 2^(32 - shift)
	 * slots a hash of the cell maps into, sized by the water, not the
	 * domain (water_grid_fit). */
	thaw_u32 nbuckets;
	thaw_u32 bucket_shift;
	thaw_i32 hashed;
	thaw_u32 capacity; /* water particle slots */
	thaw_i32 flags;
};

/* Index of the live ice particle in lattice cell (x, y, z), or -1 when the
 * cell is outside the lattice, empty or melted. */
THAW_KFN thaw_i32 thaw_water_ice_at(const struct thaw_water_k *k, const THAW_GLOBAL thaw_i32 *cell,
				    const THAW_GLOBAL thaw_water_u8 *alive, thaw_i32 x, thaw_i32 y,
				    thaw_i32 z)
{
	if (x < 0 || y < 0 || z < 0 || x >= k->lat[0] || y >= k->lat[1] || z >= k->lat[2])
		return -1;
	thaw_i32 j = cell[(z * k->lat[1] + y) * k->lat[0] + x];
	return j >= 0 && alive[j] ? j : -1;
}

/* Centre of lattice cell (x, y, z), m. */
THAW_KFN thaw_f3 thaw_water_cell_centre(const struct thaw_water_k *k, thaw_i32 x, thaw_i32 y,
					thaw_i32 z)
{
	return thaw_f3_make(k->lorigin[0] + ((float)x + 0.5f) * k->h_ice,
			    k->lorigin[1] + ((float)y + 0.5f) * k->h_ice,
			    k->lorigin[2] + ((float)z + 0.5f) * k->h_ice);
}

/* Lattice cell holding world position p along each axis (may be outside). */
THAW_KFN thaw_i32 thaw_water_lattice_coord(const struct thaw_water_k *k, float p, int axis)
{
	float u = (p - k->lorigin[axis]) * k->inv_h_ice;
	/* Clamp before converting: far positions must not overflow an int. */
	return (thaw_i32)floorf(
		thaw_water_min(thaw_water_max(u, -2.0f), (float)k->lat[axis] + 1.0f));
}

/* Keep p inside the domain walls; returns the clamped position. */
THAW_KFN thaw_f3 thaw_water_clamp_domain(const struct thaw_water_k *k, thaw_f3 p)
{
	return thaw_f3_make(thaw_water_min(thaw_water_max(p.x, k->bmin[0]), k->bmax[0]),
			    thaw_water_min(thaw_water_max(p.y, k->bmin[1]), k->bmax[1]),
			    thaw_water_min(thaw_water_max(p.z, k->bmin[2]), k->bmax[2]));
}

/* Write one new water particle into slot s. */
THAW_KFN void thaw_water_put_particle(thaw_u32 s, thaw_f3 p, thaw_f3 v, thaw_u32 q, thaw_u32 tag,
				      THAW_GLOBAL float *pos, THAW_GLOBAL float *vel,
				      THAW_GLOBAL thaw_u32 *pvq, THAW_GLOBAL thaw_u32 *ptag)
{
	thaw_f3_store(pos, s, p);
	thaw_f3_store(vel, s, v);
	pvq[s] = q;
	ptag[s] = tag;
}

#endif
