/*
 * thaw/scene.h — scene files (JSON, format v1; see docs/scene-format.md).
 *
 *   struct thaw_scene *s = NULL;
 *   struct thaw_error err = {0};
 *   if (thaw_scene_load("scenes/cube.json", &s, &err)) { thaw_error_print(&err, stderr); ... }
 *   thaw_scene_set(s, "render.width=320", &err);   // --set overrides
 *   ...
 *   thaw_scene_free(s);
 *
 * Every quantity is SI: metres, seconds, kelvin for temperatures (the file
 * may say "temperature_c" where documented; the struct always holds K),
 * W/(m^2 K), watts, joules.  A NULL or zeroed field never means "default":
 * the loader fills every field with its documented default.
 */
#ifndef THAW_SCENE_H
#define THAW_SCENE_H

#include "thaw/common.h"

#define THAW_SCENE_VERSION     1
#define THAW_SCENE_MAX_ICE     16
#define THAW_SCENE_MAX_SOURCES 16
#define THAW_SCENE_MAX_LIGHTS  8

enum thaw_shape { THAW_SHAPE_MODEL, THAW_SHAPE_BOX, THAW_SHAPE_SPHERE };
enum thaw_source_shape { THAW_SOURCE_RECTANGLE, THAW_SOURCE_SPHERE };

struct thaw_scene_ice {
	enum thaw_shape shape;
	char model[1024]; /* resolved path (relative to the scene file's folder) */
	float size[3];	  /* box: full edge lengths, m; sphere: size[0] = radius, m */
	/* Transform, applied to the model/shape: scale, then rotation (degrees
	 * about x, then y, then z), then translation.  For a model, "fit" is the
	 * length (m) of the longest side of its bounding box after scaling; if
	 * fit > 0 it overrides scale.  The model is placed so that its bounding
	 * box is centred on translate in x and z and its bottom rests at
	 * translate.y. */
	float translate[3];
	float rotate_deg[3];
	float scale;
	float fit;
	float temperature; /* initial, K */
	int resolution;	   /* voxels along the longest side of the bounding box */
};

struct thaw_scene_floor {
	int enabled;
	float height;	 /* y of the floor plane, m */
	float albedo[3]; /* checker colours, linear RGB in [0,1] */
	float albedo2[3];
	float checker; /* checker square size, m */
};

struct thaw_scene_air {
	float temperature; /* K */
	float h;	   /* heat transfer coefficient, W/(m^2 K) */
};

struct thaw_scene_source {
	enum thaw_source_shape shape;
	float center[3];   /* m */
	float normal[3];   /* rectangle: emission direction (unit) */
	float size[2];	   /* rectangle: width, height, m */
	float radius;	   /* sphere, m */
	float temperature; /* K */
	float emissivity;  /* [0,1] */
	int photons;	   /* thermal photons per time step */
};

struct thaw_scene_camera {
	float position[3];
	float look_at[3];
	float up[3];
	float fov_deg; /* vertical field of view */
};

struct thaw_scene_light {
	float position[3]; /* point light, m */
	float color[3];	   /* linear RGB radiance scale */
	float intensity;
};

struct thaw_scene_render {
	int width, height;
	int max_depth;	 /* reflection/refraction bounces */
	int samples;	 /* primary rays per pixel: 1 at the centre, else jittered */
	float ior_ice;	 /* 1.31 */
	float ior_water; /* 1.33 */
	int water;	 /* enum thaw_trace_water: metaballs (default) or spheres */
	float sky_top[3], sky_bottom[3];
	float ice_color[3];
	float ice_transparency; /* alpha of Eq. 4.7: 1 = opaque, 0 = clear */
	float min_intensity;	/* ray terminated below this throughput */
};

struct thaw_scene_simulation {
	float dt; /* time step, s */
	int frames;
	int steps_per_frame;
	unsigned seed;
};

/* Heat between particles and the time-step policy (thesis 3.2-3.3); the
 * numbers mirror struct thaw_thermal_params. */
struct thaw_scene_thermal {
	int conduction;		   /* 0 sph (default), 1 thesis (Eq. 3.1 as printed), 2 none */
	float ice_conductivity;	   /* W/(m K) */
	float water_conductivity;  /* W/(m K) */
	float water_heat_capacity; /* J/(kg K) */
	int substep;		   /* 0 auto, 1 refuse a dt past the stability limit */
	float stability_fraction;  /* substep at most this share of the limit */
	int air_area;		   /* dA of Eq. 3.3: 0 surface (default), 1 faces (the thesis) */
	int curvature;		   /* surface: the height-function curvature term (default on) */
};

/* Meltwater (thesis 3.4-3.5); the full set of knobs is struct
 * thaw_water_params, these are the ones a scene sets. */
struct thaw_scene_water {
	int enabled;	     /* 0: melt water is only counted, never moved */
	float flow_speed;    /* m/s, virtual water running over the ice */
	float launch_speed;  /* m/s, a new water particle leaving the ice */
	float viscosity;     /* m^2/s, kinematic */
	int tension;	     /* interfacial tension of Eq. 3.14 on/off */
	int max_substeps;    /* SPH substeps per frame; beyond: slow motion */
	int solver;	     /* enum thaw_water_solver */
	float particle_size; /* water particle spacing in ice voxels (1: V_d of 3.4.2) */
};

struct thaw_scene_output {
	char dir[1024];	  /* resolved relative to the current directory */
	char prefix[128]; /* frame file name prefix: <dir>/<prefix>0000.png */
	int write_png;
	int write_stats; /* <dir>/stats.jsonl */
	int overwrite;	 /* replace another run's frames and stats in dir (--force) */
	int state_every; /* frames between state files (<dir>/state.thaw); 0 = none */
	int resume;	 /* go on from dir's state file (--resume) */
	int mesh;	 /* enum thaw_export_mesh: <dir>/ice_NNNN.<ply|obj|glb> a frame */
	int particles;	 /* 1: <dir>/water_NNNN.ply a frame (thaw/export.h) */
};

struct thaw_scene {
	char path[1024]; /* the file it came from, "<default>" for the built-in one */
	int version;
	int ice_count;
	struct thaw_scene_ice ice[THAW_SCENE_MAX_ICE];
	struct thaw_scene_floor floor;
	struct thaw_scene_air air;
	int source_count;
	struct thaw_scene_source sources[THAW_SCENE_MAX_SOURCES];
	struct thaw_scene_camera camera;
	int light_count;
	struct thaw_scene_light lights[THAW_SCENE_MAX_LIGHTS];
	struct thaw_scene_render render;
	struct thaw_scene_simulation simulation;
	struct thaw_scene_thermal thermal;
	struct thaw_scene_water water;
	struct thaw_scene_output output;
};

/** Load and validate a scene file.  Caller owns *out (thaw_scene_free).
 *  Errors: THAW_ERR_IO, THAW_ERR_SYNTAX (file:line:col), THAW_ERR_KEY /
 *  THAW_ERR_TYPE / THAW_ERR_RANGE (file: key.path: ...). */
enum thaw_status thaw_scene_load(const char *path, struct thaw_scene **out, struct thaw_error *err);

/** Parse a scene from memory; name is used in error messages and base_dir
 *  resolves relative model paths.  Caller owns *out. */
enum thaw_status thaw_scene_parse(const char *text, const char *name, const char *base_dir,
				  struct thaw_scene **out, struct thaw_error *err);

/** The built-in default scene (an ice cube on a floor, warm air, one sphere
 *  heat source, a camera).  Caller owns *out. */
enum thaw_status thaw_scene_default(struct thaw_scene **out, struct thaw_error *err);

/** Apply one "key.path=value" override (value is JSON or a bare string),
 *  validated like the file. */
enum thaw_status thaw_scene_set(struct thaw_scene *s, const char *assignment,
				struct thaw_error *err);

/** Print every resolved parameter with its unit and default (thaw check). */
void thaw_scene_print(const struct thaw_scene *s, FILE *f);

void thaw_scene_free(struct thaw_scene *s);

#endif
