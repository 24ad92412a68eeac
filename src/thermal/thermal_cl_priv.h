/*
 * thermal_cl_priv.h — the OpenCL context of the thermal stage, shared by
 * thermal_cl.c (buffers, build, read-back) and thermal_cl_step.c (a call).
 */
#ifndef THAW_THERMAL_CL_PRIV_H
#define THAW_THERMAL_CL_PRIV_H

#include "thermal_priv.h"

/* These cross to the device as raw bytes: 4-byte members only, so C and
 * OpenCL C lay them out alike. */
_Static_assert(sizeof(struct thaw_thermal_k) == 21 * 4, "thaw_thermal_k layout");
_Static_assert(sizeof(struct thaw_thermal_partial) == 16, "thaw_thermal_partial layout");
_Static_assert(sizeof(struct thaw_thermal_offset) == 16, "thaw_thermal_offset layout");
_Static_assert(sizeof(struct thaw_photon_source) == 19 * 4, "thaw_photon_source layout");
_Static_assert(sizeof(struct thaw_photon_grid) == 8 * 4, "thaw_photon_grid layout");

/* Kernels by name: thermal_kernel_names in thermal_cl.c. */
enum thermal_kernel {
	THERMAL_K_PHOTONS,
	THERMAL_K_DEPOSIT,
	THERMAL_K_GATHER,
	THERMAL_K_APPLY,
	THERMAL_K_NEIGHBOURS,
	THERMAL_K_TALLY,
	THERMAL_K_COUNT
};

/* The scratch buffers, released in one loop. */
enum thermal_scratch {
	THERMAL_S_Q,	  /* float per particle: this substep's heat */
	THERMAL_S_CARRY,  /* float per particle: heat the state could not take */
	THERMAL_S_PHOTON, /* float per particle: photon heat for the next substep */
	THERMAL_S_HITS,	  /* uint per particle: photons of the current source */
	THERMAL_S_T0,	  /* snapshot at the start of a call, for the tally */
	THERMAL_S_E0,
	THERMAL_S_ALIVE0,
	THERMAL_S_PARTIAL, /* tally sums per work-group */
	THERMAL_S_AIR,	   /* two floats per work-group: air heat of the call */
	THERMAL_S_OFFSETS, /* the conduction stencil */
	THERMAL_S_AREA,	   /* float per particle: dA of Eq. 3.3 in faces (surface) */
	THERMAL_S_DIRTY,   /* uchar per particle: 1 = area to be worked out again */
	THERMAL_S_COUNT
};

struct thaw_thermal_cl {
	struct thaw_cl *cl; /* borrowed */
	cl_program prog;
	cl_kernel kern[THERMAL_K_COUNT];
	struct thaw_ice_buffers buf;
	cl_mem scratch[THERMAL_S_COUNT];
	cl_mem counts;	   /* photons absorbed, per step and source */
	size_t counts_cap; /* entries */
	uint32_t *host_counts;
	struct thaw_thermal_partial *host_partial;
	float *host_air;
	struct thermal_plan plan;
	struct thaw_thermal_offset offs[THERMAL_MAX_OFFSETS]; /* what the buffer holds */
	int offs_count;
	struct thermal_material mat;
	cl_uint count;
	size_t groups;
};

#endif
