/*
 * scene_keys.h — the key table of scene format v1 (private to src/scene).
 *
 * One row per key.  The same rows drive parsing, validation, defaults,
 * thaw_scene_print and the docs check in tests/test_scene.c:
 *
 *   const struct scene_key *k = scene_key_find(SEC_RENDER, "width");
 *   scene_key_default(k, &s->render);           // 320
 *   const char *hint = thaw_scene_key_suggest("ice[0].resolutoin"); // "resolution"
 *
 * A row's field is addressed by offset inside its section's struct
 * (struct thaw_scene for the root, struct thaw_scene_render for "render",
 * one element of the array for "ice", "sources" and "lights").
 */
#ifndef THAW_SCENE_KEYS_H
#define THAW_SCENE_KEYS_H

#include <stddef.h>

#include "thaw/scene.h"

enum scene_section {
	SEC_ROOT,
	SEC_ICE,
	SEC_FLOOR,
	SEC_AIR,
	SEC_SOURCES,
	SEC_CAMERA,
	SEC_LIGHTS,
	SEC_RENDER,
	SEC_SIMULATION,
	SEC_THERMAL,
	SEC_WATER,
	SEC_OUTPUT,
	SEC_COUNT
};

struct scene_section_info {
	const char *name; /* "" for the root */
	int is_array;
	size_t offset;	     /* of the struct (or array) inside struct thaw_scene */
	size_t stride;	     /* element size for arrays */
	size_t count_offset; /* of the int count inside struct thaw_scene */
	int max_count;
	const char *help;
};

enum key_type {
	KT_FLOAT,   /* float */
	KT_INT,	    /* int */
	KT_UINT,    /* unsigned */
	KT_BOOL,    /* int, 0 or 1; JSON true/false only */
	KT_STRING,  /* char[size] */
	KT_PATH,    /* char[size]: a model file, resolved against the scene's folder */
	KT_VEC2,    /* float[2] */
	KT_VEC3,    /* float[3] */
	KT_ENUM,    /* int: index into names */
	KT_CELSIUS, /* float stored in K, written in °C: the alias of a KF_KELVIN row */
};

enum key_flags {
	KF_REQUIRED = 1 << 0, /* no default: the file must give it */
	KF_KELVIN = 1 << 1,   /* a temperature in K: printed in K and °C */
	KF_ALIAS = 1 << 2,    /* another spelling of the previous row; not printed */
	KF_NONZERO = 1 << 3,  /* a vector that must not be (0, 0, 0) */
	KF_NOSLASH = 1 << 4,  /* a file name part: no '/' */
	KF_NONEMPTY = 1 << 5, /* a string that must not be "" */
	KF_UNIT = 1 << 6,     /* a direction: normalised after validation */
};

struct scene_key {
	enum scene_section sec;
	const char *name;
	enum key_type type;
	const char *unit;	  /* SI unit as printed: "m", "K", "px"; "" if none */
	double def[3];		  /* numbers and vectors */
	const char *def_str;	  /* strings and enums */
	double min, max;	  /* inclusive, per component; in the row's unit */
	size_t offset, size;	  /* field inside the section struct */
	const char *const *names; /* KT_ENUM: NULL-terminated, in enum order */
	unsigned shapes;	  /* bit (1 << shape) where the key applies; 0 = always */
	unsigned flags;
	const char *help;
};

/* Upper bound on rows, for per-object "given" flags; checked at compile time. */
#define SCENE_MAX_KEYS 96

extern const struct scene_section_info scene_sections[SEC_COUNT];
extern const struct scene_key scene_keys[];
extern const int scene_key_count;

/** The row for name in sec, or NULL. */
const struct scene_key *scene_key_find(enum scene_section sec, const char *name);
/** The section called name (not the root), or -1. */
int scene_section_find(const char *name);
/** Byte offset of sec's "shape" field in its struct, or -1 if it has none. */
long scene_section_shape_offset(enum scene_section sec);

/** Write k's default into the section struct at base. */
void scene_key_default(const struct scene_key *k, void *base);
/** Fill every row of sec with its default; arrays: one element. */
void scene_section_defaults(enum scene_section sec, void *base);

/** The nearest key name to name among sec's keys (and, for the root, the
 *  section names), or NULL when nothing is close.  Static storage. */
const char *scene_key_nearest(enum scene_section sec, const char *name);

/**
 * The valid key nearest to the last component of a key path such as
 * "ice[0].resolutoin" (-> "resolution") or "rendr" (-> "render"); NULL when
 * nothing is close or the path's section is unknown.  Static storage.
 */
const char *thaw_scene_key_suggest(const char *key_path);

/** "ice[].resolution" for row i, the spelling docs/scene-format.md uses. */
void scene_key_doc_path(const struct scene_key *k, char *buf, size_t size);

/** Format k's value at base ("[0.03, 0.03, 0.03]", "true", "\"out\"") or,
 *  with base NULL, its default. */
void scene_key_format(const struct scene_key *k, const void *base, char *buf, size_t size);

#endif
