/*
 * thaw/thermal.h — heat transfer and the ice/water phase change (thesis
 * 3.2-3.3) on the particles of a struct thaw_ice: conduction between
 * particles, the air, thermal photons from heat sources, latent heat.
 *
 *   struct thaw_thermal_params p = { .dt = 1.0f, .air_temperature = 293.15f,
 *                                    .air_h = 10.0f,         // the rest: defaults
 *                                    .sources = scene->sources,
 *                                    .source_count = scene->source_count,
 *                                    .seed = scene->simulation.seed };
 *   struct thaw_thermal_totals tot = {0};
 *
 *   // C twin, in place on the host arrays:
 *   thaw_thermal_step_ref(ice, &p, 100, &tot, &err);
 *
 *   // OpenCL: the arrays live on the device between calls.
 *   struct thaw_thermal_cl *tc = NULL;
 *   thaw_thermal_cl_create(cl, ice, &tc, &err);
 *   p.first_step = 0;
 *   thaw_thermal_cl_step(tc, &p, 100, &tot, &err);   // one sync per call
 *   p.first_step += 100;                             // next call's photon jitter
 *   thaw_thermal_cl_read(tc, ice, &err);             // when the host needs it
 *   thaw_thermal_cl_destroy(tc);
 *
 * A step of dt is: the photons of every source (Eq. 3.5) marched through
 * the lattice with 3D-DDA to the first live particle; then as many
 * substeps as the explicit stability limit asks for, each one gathering
 * air (Eq. 3.3) and conduction (Eq. 3.1) heat from the old temperatures
 * and then splitting it between temperature and latent heat (Eqs. 3.4,
 * 3.8-3.10).  A particle with E_ratio >= 1 is removed (alive = 0) and
 * drops out of its neighbours' nbr lists before the next substep.  Both
 * paths run the same maths (cl/shared/) in the same order and agree bit for
 * bit on IEEE devices.  docs/thermal.md has the detail, docs/validation.md
 * the measured error and cost of every knob.
 */
#ifndef THAW_THERMAL_H
#define THAW_THERMAL_H

#include <stdint.h>
#include <stdio.h>

#include <CL/cl.h>

#include "thaw/clctx.h"
#include "thaw/common.h"
#include "thaw/scene.h"
#include "thaw/voxel.h"

/* Material defaults (SI) for what struct thaw_ice does not carry. */
#define THAW_ICE_CONDUCTIVITY	 2.22f	 /* W/(m K), ice near 0 °C */
#define THAW_WATER_CONDUCTIVITY	 0.56f	 /* W/(m K), water at 0 °C */
#define THAW_WATER_HEAT_CAPACITY 4186.0f /* J/(kg K) */
#define THAW_STABILITY_FRACTION	 0.5f	 /* default share of the limit */
/* The largest material values the params take (thermal.scene keys too). */
#define THAW_CONDUCTIVITY_MAX	     1e4f /* W/(m K), ice and water */
#define THAW_WATER_HEAT_CAPACITY_MAX 1e6f /* J/(kg K) */

enum thaw_conduction {
	THAW_CONDUCTION_SPH = 0, /* consistent SPH (Cleary & Monaghan 1999), default */
	THAW_CONDUCTION_THESIS,	 /* Eq. 3.1 with Eq. 3.2 as printed */
	THAW_CONDUCTION_NONE,	 /* no heat between particles */
};

/* dA of Eq. 3.3 (docs/thermal.md, *Air*). */
enum thaw_air_area {
	THAW_AIR_AREA_SURFACE = 0, /* the smooth surface's area: each exposed face weighted
				      by |n_a| of the surface it lies on, default */
	THAW_AIR_AREA_FACES,	   /* the thesis: exposed faces times h^2 */
};

enum thaw_substep {
	THAW_SUBSTEP_AUTO = 0, /* split dt into equal substeps below the limit */
	THAW_SUBSTEP_REFUSE,   /* THAW_ERR_RANGE naming the limit instead */
};

/*
 * Zero means the default in every field after the first three, and "no
 * sources" for sources / source_count.  Out of range gives THAW_ERR_RANGE
 * and changes nothing.
 */
struct thaw_thermal_params {
	float dt;			 /* s, > 0: one step (no default) */
	float air_temperature;		 /* K, > 0 (no default) */
	float air_h;			 /* W/(m^2 K), >= 0: heat transfer coefficient of Eq.
					    3.3 (the thesis's "thermal conductivity" h);
					    0 = no convection */
	enum thaw_conduction conduction; /* default SPH */
	float conduction_radius;	 /* r_e of Eq. 3.1 in voxel edges, (1, 4]; 0 =
					    sqrt(2) for SPH (face neighbours only),
					    2 for THESIS (the 26 around) */
	float ice_conductivity;		 /* W/(m K), (0, 1e4]; 0 = 2.22 */
	float water_conductivity;	 /* W/(m K), (0, 1e4]; 0 = 0.56: a melting
					    particle's k is linear in E_ratio between */
	float water_heat_capacity;	 /* J/(kg K), (0, 1e6]; 0 = 4186: C_d of water
					    in the THESIS model, k / (rho c) */
	enum thaw_substep substep;	 /* default AUTO */
	float stability_fraction;	 /* (0, 1]; 0 = 0.5: substeps are at most this
					    share of the stability limit */
	const struct thaw_scene_source *sources; /* borrowed for the call */
	int source_count;			 /* [0, THAW_SCENE_MAX_SOURCES] */
	int photons;				 /* photons per source per step, >= 0; 0 = each
						    source's own .photons */
	unsigned seed;				 /* photon jitter; any value */
	unsigned first_step;			 /* index of this call's first step, so that a
						    run split into calls jitters like one call */
	enum thaw_air_area air_area;		 /* dA of Eq. 3.3; default SURFACE */
	int no_curvature; /* 1: SURFACE without its curvature term (thermal.curvature =
			     false; docs/validation.md section 11) */
};

/* Which heat terms a call ran (struct thaw_thermal_totals.ran_mask). */
enum thaw_thermal_ran {
	THAW_THERMAL_RAN_AIR = 1u << 0,	       /* air_h > 0 */
	THAW_THERMAL_RAN_CONDUCTION = 1u << 1, /* conduction != NONE */
	THAW_THERMAL_RAN_PHOTONS = 1u << 2,    /* a source with photons and power */
	THAW_THERMAL_RAN_PHASE = 1u << 3,      /* any step at all */
};

/*
 * Accumulated (+=, |= for ran_mask) by each step call; the caller zeroes it
 * once.  The energy account of a run: heat_in_air + heat_in_photons =
 * heat_taken + heat_residual, to float rounding of the per-particle sums
 * (docs/thermal.md).
 */
struct thaw_thermal_totals {
	double heat_in_air;	/* J from the air by Eq. 3.3 (negative when it cools) */
	uint32_t removed;	/* particles removed */
	double water_released;	/* m^3 of virtual water held by removed particles */
	double heat_in_photons; /* J the photons brought to particles */
	double photon_emitted;	/* J the sources emitted (Eq. 3.5) */
	double heat_taken;	/* J: change of sum (C T + E) of the particles */
	double heat_residual;	/* J computed but below the float state's
				   resolution when a call ended (dropped) */
	uint64_t photons_emitted, photons_absorbed;
	uint64_t steps, substeps;
	uint32_t ran_mask; /* enum thaw_thermal_ran */
	double dt_limit;   /* s: the last call's explicit stability limit
			      (INFINITY when nothing limits it) */
};

/**
 * The explicit stability limit, in seconds, for ice of this lattice and
 * material under p (dt and sources are not used): the longest substep for
 * which every particle's new temperature is a weighted mean of old ones
 * (docs/validation.md derives it).  INFINITY when neither air nor
 * conduction runs.  THAW_ERR_RANGE for bad material or params.
 */
enum thaw_status thaw_thermal_dt_limit(const struct thaw_ice *ice,
				       const struct thaw_thermal_params *p, double *limit,
				       struct thaw_error *err);

/**
 * Everything a step call would refuse in p for this ice, without stepping:
 * the same checks (params, sources, material) and the same stability plan,
 * so THAW_ERR_RANGE for a dt past the limit under THAW_SUBSTEP_REFUSE, or
 * one that would need more substeps than a step takes.  THAW_ERR_NOMEM.
 */
enum thaw_status thaw_thermal_params_check(const struct thaw_ice *ice,
					   const struct thaw_thermal_params *p,
					   struct thaw_error *err);

/**
 * C twin: advance `steps` (>= 0) steps in place on ice's arrays and update
 * ice->alive_count.  totals may be NULL.  Returns THAW_ERR_RANGE for bad
 * params or material (or dt past the limit with THAW_SUBSTEP_REFUSE),
 * THAW_ERR_NOMEM, THAW_OK otherwise.
 */
enum thaw_status thaw_thermal_step_ref(struct thaw_ice *ice, const struct thaw_thermal_params *p,
				       int steps, struct thaw_thermal_totals *totals,
				       struct thaw_error *err);

/* CL path: the ice arrays live in CL buffers between calls. */
struct thaw_thermal_cl;

/* Device copies of struct thaw_ice's arrays, same element types (alive is
 * uchar).  Owned by the thaw_thermal_cl. */
struct thaw_ice_buffers {
	cl_mem ijk, nbr, cell, temperature, latent, water, alive;
};

/**
 * Upload ice (borrowed for the call) and build the kernels.  cl is borrowed
 * and must outlive *out.  Caller owns *out (thaw_thermal_cl_destroy).
 * THAW_ERR_RANGE for a bad material, THAW_ERR_BUILD / THAW_ERR_DEVICE from
 * OpenCL.
 */
enum thaw_status thaw_thermal_cl_create(struct thaw_cl *cl, const struct thaw_ice *ice,
					struct thaw_thermal_cl **out, struct thaw_error *err);

/**
 * Enqueue `steps` (>= 0) steps with no finish between them.  With totals
 * non-NULL one tally kernel and one blocking read end the call; with
 * totals NULL nothing blocks and the caller's next blocking read orders
 * the work.  Same errors as thaw_thermal_step_ref, plus THAW_ERR_DEVICE.
 */
enum thaw_status thaw_thermal_cl_step(struct thaw_thermal_cl *tc,
				      const struct thaw_thermal_params *p, int steps,
				      struct thaw_thermal_totals *totals, struct thaw_error *err);

/** The device buffers (for the marching-cubes stage to read without a
 *  copy); valid until thaw_thermal_cl_destroy. */
const struct thaw_ice_buffers *thaw_thermal_cl_buffers(const struct thaw_thermal_cl *tc);

/**
 * Copy the device state back into ice (temperature, latent, water, alive,
 * nbr) and recount ice->alive_count.  THAW_ERR_RANGE if ice->count differs
 * from the uploaded one.  Blocks.
 */
enum thaw_status thaw_thermal_cl_read(struct thaw_thermal_cl *tc, struct thaw_ice *ice,
				      struct thaw_error *err);

/** Release everything tc owns; NULL is fine. */
void thaw_thermal_cl_destroy(struct thaw_thermal_cl *tc);

/** E_ratio of particle i (Eq. 3.8), clamped to [0, 1], for other stages. */
float thaw_ice_energy_ratio(const struct thaw_ice *ice, uint32_t i);

/** V_d of Eq. 3.10: m^3 of water in one fully melted particle of ice,
 *  rho_ice h^3 / THAW_WATER_DENSITY. */
float thaw_thermal_melt_volume(const struct thaw_ice *ice);

#endif
