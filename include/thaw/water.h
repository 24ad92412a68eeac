/*
 * thaw/water.h — meltwater (thesis 3.4-3.5): virtual water that runs over
 * the ice, water particles where it cannot go on, and SPH for those.
 *
 *   struct thaw_water *w = NULL;
 *   thaw_water_create(ice, &(struct thaw_water_params){0}, &w, &err);
 *
 *   // C twin, in place on ice->water and w's arrays; once per thermal step:
 *   thaw_thermal_step_ref(ice, &tp, 1, NULL, &err);
 *   thaw_water_step_ref(ice, w, tp.dt, &stats, &err);
 *
 *   // OpenCL, on the thermal stage's device buffers:
 *   struct thaw_water_cl *wc = NULL;
 *   thaw_water_cl_create(cl, ice, thaw_thermal_cl_buffers(tc), w, &wc, &err);
 *   thaw_thermal_cl_step(tc, &tp, 1, NULL, &err);
 *   thaw_water_cl_step(wc, tp.dt, &stats, &err);    // blocks once, at its end
 *   cl_mem spheres = thaw_water_cl_spheres(wc, &n); // n x float4 for the tracer
 *   thaw_water_cl_read(wc, w, &err);                // host copy when needed
 *   thaw_water_cl_destroy(wc);
 *   thaw_water_free(w);
 *
 * Every volume is kept as an integer number of quanta (w->quantum m^3, a
 * power of two about 2^-20 V_d), so the stage moves water without rounding:
 * ice + virtual water + particles stays constant to the thermal stage's
 * own rounding.  This stage owns ice->water between its calls: it rewrites
 * it as the quantised V_i, and reads the thermal stage's change of it as
 * the melt of the step.  docs/water.md has the model, the defaults and the
 * validation.
 */
#ifndef THAW_WATER_H
#define THAW_WATER_H

#include <stdint.h>
#include <stdio.h>

#include <CL/cl.h>

#include "thaw/clctx.h"
#include "thaw/common.h"
#include "thaw/thermal.h"
#include "thaw/voxel.h"

#include "shared/water.h" /* THAW_WATER_NO_TENSION, _NO_TRANSFER, _SLIP_FLOOR */

/* kg/m^3: liquid water at 0 °C, THAW_WATER_DENSITY of thaw/thermal.h. */
#define THAW_WATER_REST_DENSITY 999.84f
/* N/m, water-air at 0 °C: sets the Eq. 3.14 defaults. */
#define THAW_WATER_SURFACE_TENSION 0.0756f
/* m^2/s, water at 0 °C. */
#define THAW_WATER_VISCOSITY 1.79e-6f
/* Flag beside those of shared/water.h: spend no time coasting isolated
 * drops (docs/water.md).  Only the host reads it; no kernel does. */
#define THAW_WATER_NO_COAST 8
/* Host-only flag too: no physical viscosity (viscosity 0 means the
 * default; with this flag viscosity must be 0 and stays 0).  The
 * artificial viscosity (alpha) still applies. */
#define THAW_WATER_NO_VISCOSITY 16

/* The pressure solver (struct thaw_water_params.solver; the scene's
 * water.solver): the thesis's weakly compressible SPH, substeps from the
 * speed of sound, or DFSPH (Bender & Koschier 2015/2017), steps from the
 * flow's CFL (docs/water.md, DFSPH). */
enum thaw_water_solver { THAW_WATER_WCSPH = 0, THAW_WATER_DFSPH = 1 };

/* Defaults of the params below (the scene's water keys take them too). */
#define THAW_WATER_FLOW_SPEED	0.05f /* m/s */
#define THAW_WATER_LAUNCH_SPEED 0.1f  /* m/s */
#define THAW_WATER_MAX_SUBSTEPS 1000  /* per call */
/* SPH substeps a frame of thaw_run shares among its calls by default (the
 * scene's water.max_substeps; thaw_water_substeps_per_call splits it). */
#define THAW_WATER_FRAME_SUBSTEPS 1000

/* SPH substeps each of `calls` calls may run to spend a budget of
 * `per_frame` over them: rounded down, and at least one a call, so a frame
 * of more calls than per_frame runs one substep a call. */
static inline int thaw_water_substeps_per_call(int per_frame, int calls)
{
	int n = calls > 0 ? per_frame / calls : per_frame;
	return n > 0 ? n : 1;
}

/*
 * Knobs.  Zero means the default given; out-of-range values give
 * THAW_ERR_RANGE.  dx below is particle_volume^(1/3), h the ice voxel.
 */
struct thaw_water_params {
	float particle_volume;	/* m^3, one water particle, V_d of 3.4.2; 0 = V_d of the
				   ice (thaw_thermal_melt_volume); required without ice */
	float support;		/* SPH support radius R / dx, [1.5, 4]; 0 = 2.4 */
	float sound_speed;	/* m/s, Tait's c, > 0; 0 = 10 sqrt(2 g H), H the ice top
				   above the floor, or the domain height without ice
				   (density varies ~1 %) */
	float viscosity;	/* m^2/s, physical kinematic, [0, 1]; 0 = 1.79e-6, or none
				   with THAW_WATER_NO_VISCOSITY */
	float alpha;		/* artificial viscosity, adds alpha c R / 20 to it, [0, 1];
				   0 = 0.04 */
	float k_water;		/* Eq. 3.14 water-water, m^2/s^2, >= 0; 0 = sigma /
				   (1.5 rho0 dx): the pull on a surface particle is
				   sigma / (rho0 dx^2) */
	float k_ice;		/* Eq. 3.14 water-ice, m^2/s^2; 0 = 2 k_water (water
				   wets ice: adhesion ~ sigma (1 + cos 0)) */
	float cfl;		/* (0, 1]; 0 = 0.4 (dt <= cfl (R/2) / (c + v_cap)) */
	float flow_speed;	/* m/s, how fast virtual water runs over ice, [1e-6, 100];
				   0 = 0.05: offers 1 - exp(-flow_speed dt / h) per call */
	float launch_speed;	/* m/s, new particles, [0, 100]; 0 = 0.1 */
	float rest_speed;	/* m/s below which a particle on ice rests, > 0; 0 = 0.05 */
	float gravity;		/* m/s^2 along -y, >= 0; 0 = 9.81 */
	float bounds_min[3];	/* m, the walls: floor is bounds_min[1].  Both zero =
				   ice lattice's x/z extent tripled about its centre, */
	float bounds_max[3];	/* floor at the lowest ice, top at twice the lattice
				   height above it (required without ice) */
	uint32_t capacity;	/* water particle slots; 0 = max(4 * ice particles, 4096) */
	int max_substeps;	/* per call, >= 1; 0 = 1000.  Beyond it a call runs
				   max_substeps stable substeps: slow motion, reported */
	int max_coast_rounds;	/* per call, [1, 100000]; 0 = 64.  Rounds (a sort and a
				   pass each) that spend a capped call's time left on
				   drops with no neighbour within R; off with
				   THAW_WATER_NO_COAST */
	int solver;		/* enum thaw_water_solver; 0 = WCSPH */
	float density_error;	/* DFSPH: the constant-density solve stops when the mean
				   compression is below this share of rho0, [1e-6, 0.1];
				   0 = 1e-4 (0.01 %) */
	float divergence_error; /* DFSPH: the divergence solve stops when the mean
				   D rho / Dt is below this share of rho0 per step,
				   [1e-6, 1]; 0 = 1e-3 (0.1 %) */
	int max_iterations;	/* DFSPH: cap of each solve's Jacobi iterations, [1, 10000];
				   0 = 100 */
	int flags;		/* THAW_WATER_NO_TENSION, THAW_WATER_NO_TRANSFER,
				   THAW_WATER_SLIP_FLOOR (default: the floor is no-slip
				   for the physical viscosity; other walls free-slip),
				   THAW_WATER_NO_COAST, THAW_WATER_NO_VISCOSITY */
};

/*
 * Host state: the C twin's arrays, and the host copy of the CL path's.
 * Particles 0 .. count-1 are live (vq > 0), in neighbour-grid order after
 * a step.  Transparent for tests and the renderer; thaw_water_free frees
 * it whole.
 */
struct thaw_water {
	struct thaw_water_params params; /* as resolved: no zero left */
	uint32_t count, capacity;
	float *pos;	    /* 3 * capacity, m */
	float *vel;	    /* 3 * capacity, m/s */
	uint32_t *vq;	    /* capacity: quanta per particle */
	uint32_t ice_count; /* ice slots (0 without ice) */
	int32_t *ice_vq;    /* quanta of virtual water per ice slot */
	float *ice_carry;   /* m^3 below one quantum, per ice slot */
	float quantum;	    /* m^3 per quantum, a power of two */
	int32_t nd;	    /* quanta in one particle_volume */
	float dx, radius;   /* m: nominal spacing, support radius R */
	float dt_max;	    /* s: the stable substep */
	uint32_t calls;
	uint32_t grid_fit;	      /* particles the neighbour grid's table was last sized for */
	float dfsph_dt;		      /* s: DFSPH's last step (0 before the first) */
	struct thaw_water_work *work; /* scratch of the C twin */
};

/* Filled by each step call (not accumulated). */
struct thaw_water_stats {
	uint32_t particles; /* water particles after the call */
	uint32_t created;   /* this call, drips (3.4.2) and removed isolated ice */
	uint32_t absorbed;  /* this call, back into virtual water (3.4.3) */
	uint32_t refused;   /* creations refused: capacity full (water stays) */
	int substeps;
	float substep_dt;    /* s */
	float sph_time;	     /* s of SPH motion this call; < dt when capped */
	double virtual_ms;   /* wall time: virtual water passes */
	double neighbour_ms; /* wall time: grid build (keys, scan, sort, reorder) */
	double sph_ms;	     /* wall time: density and force passes */
	uint32_t coasted;    /* this call, drops that coasted (ballistic, docs/water.md) */
	int coast_rounds;    /* coasting rounds run, each a sort and a coast pass */
	double coast_ms;     /* wall time: the coasting rounds, their sorts included (in CL
				it also waits out the substeps enqueued before) */
	int iterations;	     /* DFSPH: Jacobi iterations of the constant-density solves */
	int iterations_v;    /* DFSPH: those of the divergence solves (0 with WCSPH) */
};

/* m^3, for conservation checks; every term summed in double. */
struct thaw_water_budget {
	double ice;	      /* water-equivalent of the ice left: sum V_d (1 - E_ratio) */
	double virtual_water; /* sum over slots of ice->water + carry */
	double particles;     /* sum of particle volumes */
	double total;
};

/**
 * What thaw_water_create(ice, p) would refuse, without allocating: the same
 * resolve and grid checks.  With resolved non-NULL it gets p as resolved (no
 * zero left: capacity, bounds), with bytes non-NULL the host memory
 * thaw_water_create would allocate.  THAW_ERR_RANGE as thaw_water_create.
 */
enum thaw_status thaw_water_params_check(const struct thaw_ice *ice,
					 const struct thaw_water_params *p,
					 struct thaw_water_params *resolved, uint64_t *bytes,
					 struct thaw_error *err);

/**
 * Resolve p (NULL = all defaults) against ice (may be NULL: SPH only, then
 * particle_volume and the bounds are required) and allocate the state.
 * The ice is only read here; its lattice, material and count must not
 * change afterwards.  Caller owns *out (thaw_water_free).  THAW_ERR_RANGE
 * for a bad knob or a grid above 2^26 cells; THAW_ERR_NOMEM.
 */
enum thaw_status thaw_water_create(const struct thaw_ice *ice, const struct thaw_water_params *p,
				   struct thaw_water **out, struct thaw_error *err);

/** Free the arrays and the struct; accepts NULL. */
void thaw_water_free(struct thaw_water *w);

/**
 * Add n particles (scenes, tests): pos and vel 3 floats each (vel may be
 * NULL: at rest), volume m^3 each (NULL: particle_volume), rounded to whole
 * quanta.  Positions are clamped into the walls.  THAW_ERR_RANGE when the
 * capacity would be exceeded or a volume is not positive; nothing is added
 * then.  Use on the host state before thaw_water_cl_create.
 */
enum thaw_status thaw_water_add(struct thaw_water *w, uint32_t n, const float *pos,
				const float *vel, const float *volume, struct thaw_error *err);

/**
 * C twin: one call of the stage, after the thermal step(s) it follows.
 * Virtual water once (3.4, with dt for the transfer), then SPH over dt in
 * automatic substeps.  ice may be NULL only if w was made without ice;
 * ice->water is read and rewritten.  stats may be NULL.  THAW_ERR_RANGE for
 * dt < 0, not finite, or an ice that does not match w.
 */
enum thaw_status thaw_water_step_ref(struct thaw_ice *ice, struct thaw_water *w, float dt,
				     struct thaw_water_stats *stats, struct thaw_error *err);

/** Where the water is now (host state: after thaw_water_cl_read for CL). */
enum thaw_status thaw_water_budget(const struct thaw_ice *ice, const struct thaw_water *w,
				   struct thaw_water_budget *b, struct thaw_error *err);

/** Spheres for rendering: out gets 4 floats per live particle (centre m,
 *  radius of a ball of its volume m), at most max; returns how many. */
uint32_t thaw_water_spheres(const struct thaw_water *w, float *out, uint32_t max);

/**
 * Pressure of particle q (Pa) in the last SPH substep or step of the C
 * twin: Tait's of its density (WCSPH), or p = pi rho^2 of the last
 * constant-density solve (DFSPH; the divergence solve's is left out).  Meaningless after coasting,
 * which reuses the scratch (THAW_WATER_NO_COAST keeps it).
 */
float thaw_water_pressure(const struct thaw_water *w, uint32_t q);

/* CL path: the stage's state lives in device buffers between calls. */
struct thaw_water_cl;

/**
 * Upload w's state and build the kernels.  ib are the thermal stage's
 * buffers for ice (cell, ijk, alive, water; borrowed, must outlive *out),
 * NULL with ice NULL.  cl is borrowed.  w is read now and not kept.
 * Caller owns *out.  THAW_ERR_BUILD / THAW_ERR_DEVICE from OpenCL.
 */
enum thaw_status thaw_water_cl_create(struct thaw_cl *cl, const struct thaw_ice *ice,
				      const struct thaw_ice_buffers *ib, const struct thaw_water *w,
				      struct thaw_water_cl **out, struct thaw_error *err);

/**
 * The CL twin of thaw_water_step_ref, enqueued after the thermal kernels on
 * the same in-order queue.  Two blocking reads of one uint each (the
 * particle count after creation, and after the last sort), and one of two
 * uints per coasting round (whether to stop).
 */
enum thaw_status thaw_water_cl_step(struct thaw_water_cl *wc, float dt,
				    struct thaw_water_stats *stats, struct thaw_error *err);

/** Copy the device state into w (made with the same ice and params).
 *  Blocks.  The ice's water buffer stays the thermal stage's to read. */
enum thaw_status thaw_water_cl_read(struct thaw_water_cl *wc, struct thaw_water *w,
				    struct thaw_error *err);

/** float4 per particle (centre xyz m, radius m), *count of them, written
 *  at the end of each step; owned by wc. */
cl_mem thaw_water_cl_spheres(const struct thaw_water_cl *wc, uint32_t *count);

/** Release everything wc owns; NULL is fine. */
void thaw_water_cl_destroy(struct thaw_water_cl *wc);

#endif
