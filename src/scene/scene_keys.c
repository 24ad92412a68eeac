/*
 * The key table of scene format v1: every key's type, SI unit, default,
 * range and meaning, once.  docs/scene-format.md lists the same rows (the
 * scene_unit test checks that it names every one, with its default and
 * range).
 *
 * A stage that has a default or a limit of its own states it in its public
 * header, and the row takes it from there: a scene that loads is one the
 * stages take.  What no key range can say (the lattice a resolution makes of
 * a mesh, a time step against the stability limit of that lattice, memory)
 * thaw_run_check works out with the stages' own functions.
 */
#include "scene_keys.h"

#include <ctype.h>
#include <stdio.h>
#include <string.h>

#include "thaw/export.h"
#include "thaw/thermal.h"
#include "thaw/trace.h"
#include "thaw/voxel.h"
#include "thaw/water.h"

#define AT(type, field)                                                                            \
	.offset = offsetof(struct type, field), .size = sizeof(((struct type *)0)->field)
#define D(...)	      .def = {__VA_ARGS__}
#define RANGE(lo, hi) .min = (lo), .max = (hi)
#define ONLY(shape)   .shapes = 1u << (shape)

/* 0 °C in K, for the °C spellings' defaults and ranges. */
#define C0 THAW_KELVIN_0C

/* Names in the order of the enums they become. */
static const char *const ice_shapes[] = {
	[THAW_SHAPE_MODEL] = "model",
	[THAW_SHAPE_BOX] = "box",
	[THAW_SHAPE_SPHERE] = "sphere",
	[THAW_SHAPE_SPHERE + 1] = NULL,
};
static const char *const source_shapes[] = {
	[THAW_SOURCE_RECTANGLE] = "rectangle",
	[THAW_SOURCE_SPHERE] = "sphere",
	[THAW_SOURCE_SPHERE + 1] = NULL,
};
static const char *const conduction_models[] = {
	[THAW_CONDUCTION_SPH] = "sph",
	[THAW_CONDUCTION_THESIS] = "thesis",
	[THAW_CONDUCTION_NONE] = "none",
	[THAW_CONDUCTION_NONE + 1] = NULL,
};
static const char *const substep_policies[] = {
	[THAW_SUBSTEP_AUTO] = "auto",
	[THAW_SUBSTEP_REFUSE] = "refuse",
	[THAW_SUBSTEP_REFUSE + 1] = NULL,
};
static const char *const mesh_formats[] = {
	[THAW_EXPORT_MESH_NONE] = "none",   [THAW_EXPORT_MESH_PLY] = "ply",
	[THAW_EXPORT_MESH_OBJ] = "obj",	    [THAW_EXPORT_MESH_GLTF] = "gltf",
	[THAW_EXPORT_MESH_GLTF + 1] = NULL,
};

static const char *const particle_formats[] = {"none", "ply", NULL};

static const char *const water_looks[] = {
	[THAW_TRACE_WATER_SPHERES] = "spheres",
	[THAW_TRACE_WATER_METABALLS] = "metaballs",
	[THAW_TRACE_WATER_METABALLS + 1] = NULL,
};
static const char *const water_solvers[] = {
	[THAW_WATER_WCSPH] = "wcsph",
	[THAW_WATER_DFSPH] = "dfsph",
	[THAW_WATER_DFSPH + 1] = NULL,
};
static const char *const air_areas[] = {
	[THAW_AIR_AREA_SURFACE] = "surface",
	[THAW_AIR_AREA_FACES] = "faces",
	[THAW_AIR_AREA_FACES + 1] = NULL,
};

const struct scene_section_info scene_sections[SEC_COUNT] = {
	[SEC_ROOT] = {"", 0, 0, 0, 0, 0, "the scene"},
	[SEC_ICE] = {"ice", 1, offsetof(struct thaw_scene, ice), sizeof(struct thaw_scene_ice),
		     offsetof(struct thaw_scene, ice_count), THAW_SCENE_MAX_ICE, "ice bodies"},
	[SEC_FLOOR] = {"floor", 0, offsetof(struct thaw_scene, floor), 0, 0, 0, "the floor plane"},
	[SEC_AIR] = {"air", 0, offsetof(struct thaw_scene, air), 0, 0, 0, "the surrounding air"},
	[SEC_SOURCES] = {"sources", 1, offsetof(struct thaw_scene, sources),
			 sizeof(struct thaw_scene_source),
			 offsetof(struct thaw_scene, source_count), THAW_SCENE_MAX_SOURCES,
			 "heat sources"},
	[SEC_CAMERA] = {"camera", 0, offsetof(struct thaw_scene, camera), 0, 0, 0, "the camera"},
	[SEC_LIGHTS] = {"lights", 1, offsetof(struct thaw_scene, lights),
			sizeof(struct thaw_scene_light), offsetof(struct thaw_scene, light_count),
			THAW_SCENE_MAX_LIGHTS, "point lights"},
	[SEC_RENDER] = {"render", 0, offsetof(struct thaw_scene, render), 0, 0, 0,
			"the ray tracer"},
	[SEC_SIMULATION] = {"simulation", 0, offsetof(struct thaw_scene, simulation), 0, 0, 0,
			    "time stepping"},
	[SEC_THERMAL] = {"thermal", 0, offsetof(struct thaw_scene, thermal), 0, 0, 0,
			 "heat transfer"},
	[SEC_WATER] = {"water", 0, offsetof(struct thaw_scene, water), 0, 0, 0, "meltwater"},
	[SEC_OUTPUT] = {"output", 0, offsetof(struct thaw_scene, output), 0, 0, 0, "files written"},
};

/* Print order is table order; keep related keys together. */
const struct scene_key scene_keys[] = {
	{SEC_ROOT, "version", KT_INT, "", D(1), NULL, RANGE(1, 1), AT(thaw_scene, version),
	 .flags = KF_REQUIRED, .help = "scene format version; this thaw reads 1"},

	{SEC_ICE, "shape", KT_ENUM, "", D(0), "box", RANGE(0, 0), AT(thaw_scene_ice, shape),
	 .names = ice_shapes, .help = "box, sphere, or model (implied when model is given)"},
	{SEC_ICE, "model", KT_PATH, "", D(0), NULL, RANGE(0, 0), AT(thaw_scene_ice, model),
	 ONLY(THAW_SHAPE_MODEL), .help = "mesh file (OBJ, PLY, ...), relative to the scene file"},
	{SEC_ICE, "size", KT_VEC3, "m", D(0.03, 0.03, 0.03), NULL, RANGE(1e-4, 10),
	 AT(thaw_scene_ice, size), ONLY(THAW_SHAPE_BOX), .help = "box edge lengths along x, y, z"},
	{SEC_ICE, "radius", KT_FLOAT, "m", D(0.015), NULL, RANGE(1e-4, 10),
	 AT(thaw_scene_ice, size[0]), ONLY(THAW_SHAPE_SPHERE), .help = "sphere radius"},
	{SEC_ICE, "translate", KT_VEC3, "m", D(0, 0, 0), NULL, RANGE(-1e3, 1e3),
	 AT(thaw_scene_ice, translate),
	 .help = "bounding box centred here in x and z, its bottom at y"},
	{SEC_ICE, "rotate_deg", KT_VEC3, "deg", D(0, 0, 0), NULL, RANGE(-360, 360),
	 AT(thaw_scene_ice, rotate_deg), .help = "rotation about x, then y, then z"},
	{SEC_ICE, "scale", KT_FLOAT, "", D(1), NULL, RANGE(1e-6, 1e6), AT(thaw_scene_ice, scale),
	 .help = "uniform scale, applied before rotation"},
	{SEC_ICE, "fit", KT_FLOAT, "m", D(0), NULL, RANGE(0, 100), AT(thaw_scene_ice, fit),
	 ONLY(THAW_SHAPE_MODEL),
	 .help = "if > 0: longest bounding-box side after scaling (overrides scale)"},
	{SEC_ICE, "temperature", KT_FLOAT, "K", D(THAW_VOXEL_TEMPERATURE), NULL, RANGE(100, C0),
	 AT(thaw_scene_ice, temperature), .flags = KF_KELVIN, .help = "initial temperature"},
	{SEC_ICE, "temperature_c", KT_CELSIUS, "°C", D(THAW_VOXEL_TEMPERATURE - C0), NULL,
	 RANGE(100 - C0, 0), AT(thaw_scene_ice, temperature), .flags = KF_ALIAS,
	 .help = "the same, in °C"},
	{SEC_ICE, "resolution", KT_INT, "voxels", D(THAW_VOXEL_RESOLUTION), NULL, RANGE(2, 512),
	 AT(thaw_scene_ice, resolution), .help = "voxels along the longest bounding-box side"},

	{SEC_FLOOR, "enabled", KT_BOOL, "", D(1), NULL, RANGE(0, 1), AT(thaw_scene_floor, enabled),
	 .help = "draw the floor (it takes no heat)"},
	{SEC_FLOOR, "height", KT_FLOAT, "m", D(0), NULL, RANGE(-1e3, 1e3),
	 AT(thaw_scene_floor, height), .help = "y of the floor plane"},
	{SEC_FLOOR, "albedo", KT_VEC3, "", D(0.8, 0.8, 0.8), NULL, RANGE(0, 1),
	 AT(thaw_scene_floor, albedo), .help = "checker colour 1, linear RGB"},
	{SEC_FLOOR, "albedo2", KT_VEC3, "", D(0.3, 0.3, 0.3), NULL, RANGE(0, 1),
	 AT(thaw_scene_floor, albedo2), .help = "checker colour 2, linear RGB"},
	{SEC_FLOOR, "checker", KT_FLOAT, "m", D(0.01), NULL, RANGE(1e-4, 100),
	 AT(thaw_scene_floor, checker), .help = "checker square size"},

	{SEC_AIR, "temperature", KT_FLOAT, "K", D(293.15), NULL, RANGE(100, 1000),
	 AT(thaw_scene_air, temperature), .flags = KF_KELVIN, .help = "T_air of Eq. 3.3"},
	{SEC_AIR, "temperature_c", KT_CELSIUS, "°C", D(20), NULL, RANGE(100 - C0, 1000 - C0),
	 AT(thaw_scene_air, temperature), .flags = KF_ALIAS, .help = "the same, in °C"},
	{SEC_AIR, "h", KT_FLOAT, "W/(m^2 K)", D(10), NULL, RANGE(0, 1000), AT(thaw_scene_air, h),
	 .help = "heat transfer coefficient h of Eq. 3.3"},

	{SEC_SOURCES, "shape", KT_ENUM, "", D(0), "sphere", RANGE(0, 0),
	 AT(thaw_scene_source, shape), .names = source_shapes, .help = "rectangle or sphere"},
	{SEC_SOURCES, "center", KT_VEC3, "m", D(0.05, 0.07, 0.03), NULL, RANGE(-1e3, 1e3),
	 AT(thaw_scene_source, center), .help = "centre (P_0 of Eq. 3.6)"},
	{SEC_SOURCES, "normal", KT_VEC3, "", D(0, -1, 0), NULL, RANGE(-1e3, 1e3),
	 AT(thaw_scene_source, normal), ONLY(THAW_SOURCE_RECTANGLE), .flags = KF_NONZERO | KF_UNIT,
	 .help = "emission direction (normalised on load)"},
	{SEC_SOURCES, "size", KT_VEC2, "m", D(0.04, 0.04), NULL, RANGE(1e-4, 100),
	 AT(thaw_scene_source, size), ONLY(THAW_SOURCE_RECTANGLE), .help = "width and height"},
	{SEC_SOURCES, "radius", KT_FLOAT, "m", D(0.01), NULL, RANGE(1e-4, 100),
	 AT(thaw_scene_source, radius), ONLY(THAW_SOURCE_SPHERE), .help = "r of Eq. 3.6"},
	{SEC_SOURCES, "temperature", KT_FLOAT, "K", D(1200), NULL, RANGE(1, 1e4),
	 AT(thaw_scene_source, temperature), .flags = KF_KELVIN, .help = "T_s of Eq. 3.5"},
	{SEC_SOURCES, "temperature_c", KT_CELSIUS, "°C", D(1200 - C0), NULL,
	 RANGE(1 - C0, 1e4 - C0), AT(thaw_scene_source, temperature), .flags = KF_ALIAS,
	 .help = "the same, in °C"},
	{SEC_SOURCES, "emissivity", KT_FLOAT, "", D(0.9), NULL, RANGE(0, 1),
	 AT(thaw_scene_source, emissivity), .help = "epsilon of Eq. 3.5"},
	{SEC_SOURCES, "photons", KT_INT, "", D(16384), NULL, RANGE(1, 1e8),
	 AT(thaw_scene_source, photons), .help = "thermal photons per time step (N)"},

	{SEC_CAMERA, "position", KT_VEC3, "m", D(0.02, 0.05, 0.085), NULL, RANGE(-1e3, 1e3),
	 AT(thaw_scene_camera, position), .help = "eye point"},
	{SEC_CAMERA, "look_at", KT_VEC3, "m", D(0, 0.012, 0), NULL, RANGE(-1e3, 1e3),
	 AT(thaw_scene_camera, look_at), .help = "point at the image centre"},
	{SEC_CAMERA, "up", KT_VEC3, "", D(0, 1, 0), NULL, RANGE(-1e3, 1e3),
	 AT(thaw_scene_camera, up), .flags = KF_NONZERO | KF_UNIT,
	 .help = "up direction (normalised on load)"},
	{SEC_CAMERA, "fov_deg", KT_FLOAT, "deg", D(35), NULL,
	 RANGE(THAW_TRACE_FOV_MIN, THAW_TRACE_FOV_MAX), AT(thaw_scene_camera, fov_deg),
	 .help = "vertical field of view"},

	{SEC_LIGHTS, "position", KT_VEC3, "m", D(-0.1, 0.25, 0.2), NULL, RANGE(-1e3, 1e3),
	 AT(thaw_scene_light, position), .help = "point light position"},
	{SEC_LIGHTS, "color", KT_VEC3, "", D(1, 1, 1), NULL, RANGE(0, 1e3),
	 AT(thaw_scene_light, color), .help = "linear RGB"},
	{SEC_LIGHTS, "intensity", KT_FLOAT, "", D(1), NULL, RANGE(0, 1e6),
	 AT(thaw_scene_light, intensity), .help = "scale on color"},

	{SEC_RENDER, "width", KT_INT, "px", D(320), NULL, RANGE(1, THAW_TRACE_MAX_SIDE),
	 AT(thaw_scene_render, width), .help = "image width"},
	{SEC_RENDER, "height", KT_INT, "px", D(240), NULL, RANGE(1, THAW_TRACE_MAX_SIDE),
	 AT(thaw_scene_render, height), .help = "image height"},
	{SEC_RENDER, "max_depth", KT_INT, "", D(4), NULL, RANGE(0, THAW_TRACE_MAX_DEPTH),
	 AT(thaw_scene_render, max_depth), .help = "reflection/refraction bounces"},
	{SEC_RENDER, "samples", KT_INT, "", D(1), NULL, RANGE(1, THAW_TRACE_MAX_SAMPLES),
	 AT(thaw_scene_render, samples),
	 .help = "primary rays per pixel, averaged: 1 through the pixel's centre, more "
		 "jittered (a rotated R2 sequence, fixed by simulation.seed)"},
	{SEC_RENDER, "ior_ice", KT_FLOAT, "", D(1.31), NULL,
	 RANGE(THAW_TRACE_IOR_MIN, THAW_TRACE_IOR_MAX), AT(thaw_scene_render, ior_ice),
	 .help = "refractive index C_t of Eq. 4.9"},
	{SEC_RENDER, "ior_water", KT_FLOAT, "", D(1.33), NULL,
	 RANGE(THAW_TRACE_IOR_MIN, THAW_TRACE_IOR_MAX), AT(thaw_scene_render, ior_water),
	 .help = "refractive index of the water particles"},
	{SEC_RENDER, "water", KT_ENUM, "", D(1), "metaballs", RANGE(0, 0),
	 AT(thaw_scene_render, water), .names = water_looks,
	 .help = "water particles as metaballs (default; thesis 4.2-4.3: one isosurface) or "
		 "spheres (each its own surface); every tracer draws both"},
	{SEC_RENDER, "sky_top", KT_VEC3, "", D(0.35, 0.5, 0.8), NULL, RANGE(0, 1e3),
	 AT(thaw_scene_render, sky_top), .help = "sky colour at the zenith, linear RGB"},
	{SEC_RENDER, "sky_bottom", KT_VEC3, "", D(0.9, 0.9, 0.95), NULL, RANGE(0, 1e3),
	 AT(thaw_scene_render, sky_bottom), .help = "sky colour at the horizon, linear RGB"},
	{SEC_RENDER, "ice_color", KT_VEC3, "", D(0.85, 0.93, 1), NULL, RANGE(0, 1),
	 AT(thaw_scene_render, ice_color), .help = "ice tint, linear RGB"},
	{SEC_RENDER, "ice_transparency", KT_FLOAT, "", D(0.3), NULL, RANGE(0, 1),
	 AT(thaw_scene_render, ice_transparency), .help = "alpha of Eq. 4.7: 1 opaque, 0 clear"},
	{SEC_RENDER, "min_intensity", KT_FLOAT, "", D(0.01), NULL, RANGE(0, 1),
	 AT(thaw_scene_render, min_intensity), .help = "a ray stops below this throughput"},

	{SEC_SIMULATION, "dt", KT_FLOAT, "s", D(1), NULL, RANGE(1e-6, 3600),
	 AT(thaw_scene_simulation, dt), .help = "time step"},
	{SEC_SIMULATION, "frames", KT_INT, "", D(24), NULL, RANGE(1, 1e6),
	 AT(thaw_scene_simulation, frames), .help = "frames to simulate and render"},
	{SEC_SIMULATION, "steps_per_frame", KT_INT, "", D(60), NULL, RANGE(1, 1e6),
	 AT(thaw_scene_simulation, steps_per_frame), .help = "time steps between frames"},
	{SEC_SIMULATION, "seed", KT_UINT, "", D(1), NULL, RANGE(0, 4294967295.0),
	 AT(thaw_scene_simulation, seed), .help = "random seed (photon directions)"},

	{SEC_THERMAL, "conduction", KT_ENUM, "", D(0), "sph", RANGE(0, 0),
	 AT(thaw_scene_thermal, conduction), .names = conduction_models,
	 .help = "particle conduction: sph (consistent, default), thesis (Eq. 3.1 as printed), "
		 "none"},
	{SEC_THERMAL, "ice_conductivity", KT_FLOAT, "W/(m K)", D(THAW_ICE_CONDUCTIVITY), NULL,
	 RANGE(1e-3, THAW_CONDUCTIVITY_MAX), AT(thaw_scene_thermal, ice_conductivity),
	 .help = "thermal conductivity of ice"},
	{SEC_THERMAL, "water_conductivity", KT_FLOAT, "W/(m K)", D(THAW_WATER_CONDUCTIVITY), NULL,
	 RANGE(1e-3, THAW_CONDUCTIVITY_MAX), AT(thaw_scene_thermal, water_conductivity),
	 .help = "of water (a melting particle blends by E_ratio)"},
	{SEC_THERMAL, "water_heat_capacity", KT_FLOAT, "J/(kg K)", D(THAW_WATER_HEAT_CAPACITY),
	 NULL, RANGE(1, THAW_WATER_HEAT_CAPACITY_MAX), AT(thaw_scene_thermal, water_heat_capacity),
	 .help = "of water (C_d of the thesis model)"},
	{SEC_THERMAL, "substep", KT_ENUM, "", D(0), "auto", RANGE(0, 0),
	 AT(thaw_scene_thermal, substep), .names = substep_policies,
	 .help = "past the explicit stability limit: auto (substep) or refuse"},
	{SEC_THERMAL, "stability_fraction", KT_FLOAT, "", D(THAW_STABILITY_FRACTION), NULL,
	 RANGE(0.01, 1), AT(thaw_scene_thermal, stability_fraction),
	 .help = "substeps are at most this share of the limit"},
	{SEC_THERMAL, "air_area", KT_ENUM, "", D(0), "surface", RANGE(0, 0),
	 AT(thaw_scene_thermal, air_area), .names = air_areas,
	 .help = "dA of Eq. 3.3: surface (the smooth surface's area, default), faces (the "
		 "thesis: exposed faces)"},
	{SEC_THERMAL, "curvature", KT_BOOL, "", D(1), NULL, RANGE(0, 1),
	 AT(thaw_scene_thermal, curvature),
	 .help = "air_area = surface: shrink a curved surface's area as its ice recedes "
		 "(height-function curvature); off, the edges' term alone, which is faster"},

	{SEC_WATER, "enabled", KT_BOOL, "", D(1), NULL, RANGE(0, 1), AT(thaw_scene_water, enabled),
	 .help = "move melt water over the ice and as SPH particles (3.4-3.5)"},
	{SEC_WATER, "flow_speed", KT_FLOAT, "m/s", D(THAW_WATER_FLOW_SPEED), NULL, RANGE(1e-4, 10),
	 AT(thaw_scene_water, flow_speed), .help = "speed of virtual water over the ice (3.4.1)"},
	{SEC_WATER, "launch_speed", KT_FLOAT, "m/s", D(THAW_WATER_LAUNCH_SPEED), NULL, RANGE(0, 10),
	 AT(thaw_scene_water, launch_speed),
	 .help = "initial speed of a new water particle (3.4.2)"},
	{SEC_WATER, "viscosity", KT_FLOAT, "m^2/s", D(THAW_WATER_VISCOSITY), NULL, RANGE(0, 1),
	 AT(thaw_scene_water, viscosity),
	 .help = "kinematic viscosity (water at 0 °C: 1.79e-6); 0: none"},
	{SEC_WATER, "tension", KT_BOOL, "", D(1), NULL, RANGE(0, 1), AT(thaw_scene_water, tension),
	 .help = "interfacial tension water-water and water-ice (Eq. 3.14)"},
	{SEC_WATER, "max_substeps", KT_INT, "", D(THAW_WATER_FRAME_SUBSTEPS), NULL, RANGE(1, 1e7),
	 AT(thaw_scene_water, max_substeps),
	 .help = "SPH substeps per frame: each step gets max_substeps / steps_per_frame, rounded "
		 "down, at least 1; beyond, slow motion"},
	{SEC_WATER, "particle_size", KT_FLOAT, "", D(1), NULL, RANGE(1, 4),
	 AT(thaw_scene_water, particle_size),
	 .help = "water particle spacing in ice voxels (3.4.2's V_d is one voxel: 1); a coarser "
		 "particle holds size^3 voxels of water"},
	{SEC_WATER, "solver", KT_ENUM, "", D(0), "wcsph", RANGE(0, 0), AT(thaw_scene_water, solver),
	 .names = water_solvers,
	 .help = "pressure solver: wcsph (the thesis's Tait equation, substeps from the speed of "
		 "sound) or dfsph (incompressible, Bender & Koschier; steps from the flow's CFL, "
		 "each counted against max_substeps)"},

	{SEC_OUTPUT, "dir", KT_STRING, "", D(0), "out", RANGE(0, 0), AT(thaw_scene_output, dir),
	 .flags = KF_NONEMPTY, .help = "output folder, relative to the current directory"},
	{SEC_OUTPUT, "prefix", KT_STRING, "", D(0), "frame_", RANGE(0, 0),
	 AT(thaw_scene_output, prefix), .flags = KF_NOSLASH,
	 .help = "frame file name prefix: <dir>/<prefix>0000.png"},
	{SEC_OUTPUT, "png", KT_BOOL, "", D(1), NULL, RANGE(0, 1), AT(thaw_scene_output, write_png),
	 .help = "write a PNG per frame"},
	{SEC_OUTPUT, "stats", KT_BOOL, "", D(1), NULL, RANGE(0, 1),
	 AT(thaw_scene_output, write_stats), .help = "append per-frame stats to <dir>/stats.jsonl"},
	{SEC_OUTPUT, "overwrite", KT_BOOL, "", D(0), NULL, RANGE(0, 1),
	 AT(thaw_scene_output, overwrite),
	 .help = "replace another run's frames and stats.jsonl in <dir> (thaw run --force)"},
	{SEC_OUTPUT, "state_every", KT_INT, "frames", D(1), NULL, RANGE(0, 1e6),
	 AT(thaw_scene_output, state_every),
	 .help = "write <dir>/state.thaw at the start, every this many frames and after the last; "
		 "0: never"},
	{SEC_OUTPUT, "resume", KT_BOOL, "", D(0), NULL, RANGE(0, 1), AT(thaw_scene_output, resume),
	 .help = "go on from <dir>/state.thaw, written by a run of this scene (thaw run "
		 "--resume)"},
	{SEC_OUTPUT, "mesh", KT_ENUM, "", D(0), "none", RANGE(0, 0), AT(thaw_scene_output, mesh),
	 .names = mesh_formats,
	 .help = "the ice surface each frame, welded, with normals, through assimp: "
		 "<dir>/ice_NNNN.ply (binary), .obj or .glb (gltf: binary glTF 2.0)"},
	{SEC_OUTPUT, "particles", KT_ENUM, "", D(0), "none", RANGE(0, 0),
	 AT(thaw_scene_output, particles), .names = particle_formats,
	 .help = "the water particles each frame: <dir>/water_NNNN.ply, binary, float x y z vx vy "
		 "vz radius volume (SI)"},
};

const int scene_key_count = (int)(sizeof(scene_keys) / sizeof(scene_keys[0]));
_Static_assert(sizeof(scene_keys) / sizeof(scene_keys[0]) <= SCENE_MAX_KEYS,
	       "raise SCENE_MAX_KEYS");

const struct scene_key *scene_key_find(enum scene_section sec, const char *name)
{
	for (int i = 0; i < scene_key_count; i++)
		if (scene_keys[i].sec == sec && !strcmp(scene_keys[i].name, name))
			return &scene_keys[i];
	return NULL;
}

int scene_section_find(const char *name)
{
	for (int i = SEC_ROOT + 1; i < SEC_COUNT; i++)
		if (!strcmp(scene_sections[i].name, name))
			return i;
	return -1;
}

long scene_section_shape_offset(enum scene_section sec)
{
	const struct scene_key *k = scene_key_find(sec, "shape");
	return k ? (long)k->offset : -1;
}

void scene_key_default(const struct scene_key *k, void *base)
{
	char *p = (char *)base + k->offset;
	switch (k->type) {
	case KT_FLOAT:
		*(float *)p = (float)k->def[0];
		break;
	case KT_CELSIUS:
		*(float *)p = (float)(k->def[0] + THAW_KELVIN_0C);
		break;
	case KT_INT:
	case KT_BOOL:
	case KT_ENUM:
		if (k->type == KT_ENUM) {
			int v = 0;
			for (int i = 0; k->names[i]; i++)
				if (!strcmp(k->names[i], k->def_str))
					v = i;
			*(int *)p = v;
		} else {
			*(int *)p = (int)k->def[0];
		}
		break;
	case KT_UINT:
		*(unsigned *)p = (unsigned)k->def[0];
		break;
	case KT_STRING:
	case KT_PATH:
		snprintf(p, k->size, "%s", k->def_str ? k->def_str : "");
		break;
	case KT_VEC2:
	case KT_VEC3:
		for (int i = 0; i < (k->type == KT_VEC2 ? 2 : 3); i++)
			((float *)p)[i] = (float)k->def[i];
		break;
	}
}

void scene_section_defaults(enum scene_section sec, void *base)
{
	long shape_off = scene_section_shape_offset(sec);
	const struct scene_key *shape = shape_off >= 0 ? scene_key_find(sec, "shape") : NULL;
	if (shape)
		scene_key_default(shape, base);
	unsigned cur = 1u << (shape ? *(int *)((char *)base + shape_off) : 0);
	/* Aliases share a field with the row before them: skip them.  Rows of
	 * different shapes may share storage too (a sphere's radius is
	 * size[0]), so the default shape's rows go last and win. */
	for (int pass = 0; pass < 2; pass++) {
		for (int i = 0; i < scene_key_count; i++) {
			const struct scene_key *k = &scene_keys[i];
			if (k->sec != sec || (k->flags & KF_ALIAS) || k == shape)
				continue;
			int mine = !k->shapes || (k->shapes & cur);
			if (mine == (pass == 1))
				scene_key_default(k, base);
		}
	}
}

/* Optimal string alignment distance (Levenshtein plus adjacent swaps), case
 * folded: "resolutoin" is one swap from "resolution". */
static int edit_distance(const char *a, const char *b)
{
	enum { MAXLEN = 64 };
	size_t n = strlen(a), m = strlen(b);
	if (n >= MAXLEN || m >= MAXLEN)
		return 1000;
	int d[MAXLEN + 1][MAXLEN + 1];
	for (size_t i = 0; i <= n; i++)
		d[i][0] = (int)i;
	for (size_t j = 0; j <= m; j++)
		d[0][j] = (int)j;
	for (size_t i = 1; i <= n; i++) {
		for (size_t j = 1; j <= m; j++) {
			int ca = tolower((unsigned char)a[i - 1]),
			    cb = tolower((unsigned char)b[j - 1]);
			int best = d[i - 1][j - 1] + (ca != cb);
			if (d[i - 1][j] + 1 < best)
				best = d[i - 1][j] + 1;
			if (d[i][j - 1] + 1 < best)
				best = d[i][j - 1] + 1;
			if (i > 1 && j > 1 && ca == tolower((unsigned char)b[j - 2]) &&
			    tolower((unsigned char)a[i - 2]) == cb && d[i - 2][j - 2] + 1 < best)
				best = d[i - 2][j - 2] + 1;
			d[i][j] = best;
		}
	}
	return d[n][m];
}

/* How far a candidate may be and still be offered: about one typo per three
 * letters, and any candidate that the word is a prefix of ("fov" ->
 * "fov_deg"). */
static int closeness(const char *word, const char *cand)
{
	size_t n = strlen(word);
	int d = edit_distance(word, cand);
	int limit = n / 3 > 2 ? (int)(n / 3) : 2;
	if (d <= limit)
		return d;
	if (n >= 2 && !strncmp(word, cand, n))
		return d;
	return -1;
}

const char *scene_key_nearest(enum scene_section sec, const char *name)
{
	const char *best = NULL;
	int best_d = 0;
	for (int i = 0; i < scene_key_count; i++) {
		if (scene_keys[i].sec != sec)
			continue;
		int d = closeness(name, scene_keys[i].name);
		if (d >= 0 && (!best || d < best_d)) {
			best = scene_keys[i].name;
			best_d = d;
		}
	}
	for (int i = SEC_ROOT + 1; sec == SEC_ROOT && i < SEC_COUNT; i++) {
		int d = closeness(name, scene_sections[i].name);
		if (d >= 0 && (!best || d < best_d)) {
			best = scene_sections[i].name;
			best_d = d;
		}
	}
	return best;
}

const char *thaw_scene_key_suggest(const char *key_path)
{
	static char word[128];
	const char *dot = strrchr(key_path, '.');
	const char *last = dot ? dot + 1 : key_path;
	snprintf(word, sizeof(word), "%.*s", (int)strcspn(last, "["), last);
	if (!dot)
		return scene_key_nearest(SEC_ROOT, word);
	char sec_name[64];
	snprintf(sec_name, sizeof(sec_name), "%.*s", (int)strcspn(key_path, ".["), key_path);
	int sec = scene_section_find(sec_name);
	return sec < 0 ? NULL : scene_key_nearest((enum scene_section)sec, word);
}

void scene_key_doc_path(const struct scene_key *k, char *buf, size_t size)
{
	const struct scene_section_info *s = &scene_sections[k->sec];
	if (k->sec == SEC_ROOT)
		snprintf(buf, size, "%s", k->name);
	else
		snprintf(buf, size, "%s%s.%s", s->name, s->is_array ? "[]" : "", k->name);
}

void scene_key_format(const struct scene_key *k, const void *base, char *buf, size_t size)
{
	const char *p = base ? (const char *)base + k->offset : NULL;
	int n = k->type == KT_VEC2 ? 2 : 3;
	switch (k->type) {
	case KT_FLOAT:
		snprintf(buf, size, "%g", p ? *(const float *)p : k->def[0]);
		break;
	case KT_CELSIUS:
		snprintf(buf, size, "%g", p ? *(const float *)p - THAW_KELVIN_0C : k->def[0]);
		break;
	case KT_INT:
		snprintf(buf, size, "%d", p ? *(const int *)p : (int)k->def[0]);
		break;
	case KT_UINT:
		snprintf(buf, size, "%u", p ? *(const unsigned *)p : (unsigned)k->def[0]);
		break;
	case KT_BOOL:
		snprintf(buf, size, "%s",
			 (p ? *(const int *)p : k->def[0] != 0) ? "true" : "false");
		break;
	case KT_ENUM:
		if (p && *(const int *)p >= 0)
			snprintf(buf, size, "%s", k->names[*(const int *)p]);
		else
			snprintf(buf, size, "%s", k->def_str);
		break;
	case KT_STRING:
	case KT_PATH:
		if (!p && !k->def_str)
			snprintf(buf, size, "none");
		else
			snprintf(buf, size, "\"%s\"", p ? p : k->def_str);
		break;
	case KT_VEC2:
	case KT_VEC3:
		if (p) {
			const float *v = (const float *)p;
			if (n == 2)
				snprintf(buf, size, "[%g, %g]", v[0], v[1]);
			else
				snprintf(buf, size, "[%g, %g, %g]", v[0], v[1], v[2]);
		} else if (n == 2) {
			snprintf(buf, size, "[%g, %g]", k->def[0], k->def[1]);
		} else {
			snprintf(buf, size, "[%g, %g, %g]", k->def[0], k->def[1], k->def[2]);
		}
		break;
	}
}
