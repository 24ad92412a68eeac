/*
 * settings.c — the one place where scene values become stage settings, and
 * where a stage's refusal is given back the scene file and key it came from.
 */
#include <stdio.h>
#include <string.h>

#include "run_priv.h"

/* The scene stores these as the ints its key table's names are indexed
 * by (src/scene/scene_keys.c); scene.h documents the codes. */
_Static_assert(THAW_CONDUCTION_SPH == 0 && THAW_CONDUCTION_THESIS == 1 && THAW_CONDUCTION_NONE == 2,
	       "scene.h's thermal.conduction codes (0 sph, 1 thesis, 2 none) are enum "
	       "thaw_conduction's");
_Static_assert(THAW_AIR_AREA_SURFACE == 0 && THAW_AIR_AREA_FACES == 1,
	       "scene.h's thermal.air_area codes (0 surface, 1 faces) are enum thaw_air_area's");
_Static_assert(THAW_SUBSTEP_AUTO == 0 && THAW_SUBSTEP_REFUSE == 1,
	       "scene.h's thermal.substep codes (0 auto, 1 refuse) are enum thaw_substep's");

/* Name the scene file and a key path in an error a stage raised (the
 * stages know neither). */
void run_blame(struct thaw_error *err, const struct thaw_scene *s, const char *key)
{
	if (!err)
		return;
	char k[sizeof(err->key)]; /* key may be err->key itself */
	snprintf(k, sizeof(k), "%s", key);
	snprintf(err->file, sizeof(err->file), "%.*s", (int)sizeof(err->file) - 1, s->path);
	memcpy(err->key, k, sizeof(k));
	err->line = err->column = 0;
}

struct thaw_thermal_params thaw_scene_thermal_params(const struct thaw_scene *s)
{
	return (struct thaw_thermal_params){
		.dt = s->simulation.dt,
		.air_temperature = s->air.temperature,
		.air_h = s->air.h,
		.conduction = (enum thaw_conduction)s->thermal.conduction,
		.ice_conductivity = s->thermal.ice_conductivity,
		.water_conductivity = s->thermal.water_conductivity,
		.water_heat_capacity = s->thermal.water_heat_capacity,
		.substep = (enum thaw_substep)s->thermal.substep,
		.stability_fraction = s->thermal.stability_fraction,
		.air_area = (enum thaw_air_area)s->thermal.air_area,
		.no_curvature = !s->thermal.curvature,
		.sources = s->sources,
		.source_count = s->source_count,
		.seed = s->simulation.seed,
	};
}

/* The water stage's settings.  Its walls: the floor (or the lattice's
 * bottom) below, three times the ice's x/z extent around it, twice its
 * height above. */
struct thaw_water_params run_water_params(const struct thaw_scene *s, const struct thaw_ice *ice)
{
	struct thaw_water_params wp = {
		.flow_speed = s->water.flow_speed,
		.launch_speed = s->water.launch_speed,
		/* zero is "none" in the scene; in the params, the flag says so */
		.viscosity = s->water.viscosity,
		/* the scene's budget is per frame; the stage runs once a step */
		.max_substeps = thaw_water_substeps_per_call(s->water.max_substeps,
							     s->simulation.steps_per_frame),
		.solver = s->water.solver,
		/* (size h)^3; size 1 leaves it to the stage: V_d of the ice */
		.particle_volume = s->water.particle_size > 1.0f
					   ? thaw_thermal_melt_volume(ice) *
						     s->water.particle_size *
						     s->water.particle_size * s->water.particle_size
					   : 0.0f,
		.flags = (s->water.tension ? 0 : THAW_WATER_NO_TENSION) |
			 (s->water.viscosity > 0 ? 0 : THAW_WATER_NO_VISCOSITY),
	};
	float lo[3], hi[3];
	for (int a = 0; a < 3; a++) {
		lo[a] = ice->origin[a];
		hi[a] = ice->origin[a] + ice->h * (float)ice->dims[a];
	}
	for (int a = 0; a < 3; a += 2) {
		float c = 0.5f * (lo[a] + hi[a]), e = 1.5f * (hi[a] - lo[a]);
		wp.bounds_min[a] = c - e;
		wp.bounds_max[a] = c + e;
	}
	/* The lattice's margin reaches below the ice: the floor is the wall. */
	wp.bounds_min[1] = s->floor.enabled ? s->floor.height : lo[1];
	wp.bounds_max[1] = hi[1] + 2.0f * (hi[1] - lo[1]);
	return wp;
}

/* A water stage refusal: its own knobs are scene keys under water.; the
 * rest (particle volume, bounds, capacity) follow from the ice. */
void run_water_blame(struct thaw_error *err, const struct thaw_scene *s)
{
	static const char *const keys[] = {"flow_speed",   "launch_speed", "viscosity",
					   "max_substeps", "solver",	   "particle_volume"};
	char key[64] = "water";
	if (!err)
		return;
	for (size_t i = 0; i < sizeof(keys) / sizeof(keys[0]); i++)
		if (!strcmp(err->key, keys[i]))
			snprintf(key, sizeof(key), "water.%s", keys[i]);
	/* The key says "water" now; the message need not. */
	if (!strncmp(err->message, "water: ", 7))
		memmove(err->message, err->message + 7, strlen(err->message + 7) + 1);
	run_blame(err, s, key);
}
