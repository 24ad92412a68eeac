/*
 * thermal_priv.h — what the C twin and the CL path of the thermal stage
 * share: the one setup (thermal_plan), so their constants cannot drift.
 */
#ifndef THAW_THERMAL_PRIV_H
#define THAW_THERMAL_PRIV_H

#include "thaw/thermal.h"

#include "shared/photon.h"
#include "shared/thermal.h"

/* Offsets with |o| < 4 (radius's upper bound) number 250. */
#define THERMAL_MAX_OFFSETS 256
/* A step past this many substeps is a mistake, not a simulation. */
#define THERMAL_MAX_SUBSTEPS 1000000

/* The material and lattice of an ice, copied so the CL path needs no ice
 * after create. */
struct thermal_material {
	float h;	     /* m */
	float density;	     /* kg/m^3 */
	float heat_capacity; /* J/(kg K) */
	float latent_heat;   /* J/kg */
	float origin[3];     /* m */
	int32_t dims[3];
};

/* One heat source as a step uses it. */
struct thermal_source {
	struct thaw_photon_source k; /* key filled per step (thermal_photon_key) */
	uint32_t photons;	     /* n_a n_b */
	double energy;		     /* J emitted per step, Eq. 3.5 */
	float e_p;		     /* J per photon, E / N */
};

/* Everything a call needs, worked out once from material and params. */
struct thermal_plan {
	struct thaw_thermal_k k; /* one substep */
	int substeps;		 /* per step */
	double dt_limit;	 /* s */
	uint32_t ran;		 /* enum thaw_thermal_ran of every step */
	int offset_count;	 /* table entries (0 with k.faces) */
	struct thaw_thermal_offset offs[THERMAL_MAX_OFFSETS];
	struct thaw_photon_grid grid;
	int source_count; /* active sources only */
	struct thermal_source src[THAW_SCENE_MAX_SOURCES];
	unsigned seed, first_step;
};

struct thermal_material thermal_material_of(const struct thaw_ice *ice);

/* Fill the material part of k (heat_cap, e_total, v_d, t_melt and their
 * reciprocals).  THAW_ERR_RANGE unless every value is finite and > 0. */
enum thaw_status thermal_setup_material(const struct thermal_material *mat,
					struct thaw_thermal_k *k, struct thaw_error *err);

/* Check p and build the plan (see thaw/thermal.h for what is refused). */
enum thaw_status thermal_plan(const struct thermal_material *mat,
			      const struct thaw_thermal_params *p, struct thermal_plan *plan,
			      struct thaw_error *err);

/*
 * The conduction stencil (thermal_stencil.c): for model THAW_K_COND_* and
 * r_e = radius h, the offsets with a positive weight and V^2 K(r) / M in
 * metres (M = 1 for the thesis's kernel, the lattice's second moment for
 * SPH).  *faces is 1 when only face neighbours carry weight (then
 * *w_face is theirs).  *sum_w is the sum of all weights, for the limit.
 */
void thermal_stencil(int model, double radius, double h, struct thaw_thermal_offset *offs,
		     int *count, int *faces, double *w_face, double *sum_w);

/* Check and set up p's sources for steps of p->dt (thermal_photon.c). */
enum thaw_status thermal_photon_plan(const struct thermal_material *mat,
				     const struct thaw_thermal_params *p, struct thermal_plan *plan,
				     struct thaw_error *err);

/* The jitter key of source s in step `step` of the run. */
uint32_t thermal_photon_key(const struct thermal_plan *plan, int s, unsigned step);

/* Add one call's counts to totals (both paths). */
void thermal_totals_add(struct thaw_thermal_totals *t, const struct thermal_plan *plan, int steps,
			double air, double taken, double residual, double water, uint32_t removed,
			const uint64_t *absorbed);

#endif
