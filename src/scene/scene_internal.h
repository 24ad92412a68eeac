/*
 * scene_internal.h — what the scene stage's files share (private to src/scene).
 *
 * Parsing runs in two passes over the text: json-c builds the tree (and
 * reports syntax errors), then scene_locs_scan walks the same text once
 * more, recording where every key path starts, so that key, type and range
 * errors can name a line and column too (json-c keeps no positions), and
 * so that duplicate keys, which json-c silently collapses, are refused.
 */
#ifndef THAW_SCENE_INTERNAL_H
#define THAW_SCENE_INTERNAL_H

#include <json-c/json.h>

#include "scene_keys.h"

#define SCENE_PATH_MAX 256

struct scene_loc {
	char path[SCENE_PATH_MAX]; /* "ice[0].resolution", "ice[0]" */
	size_t key_off;		   /* the key's opening quote (array elements: the value) */
	size_t val_off;		   /* the value's first byte */
	int is_key;		   /* 1 for object members, 0 for array elements */
};

struct scene_locs {
	struct scene_loc *v;
	size_t n, cap;
};

/**
 * Parse a whole JSON text of n bytes (non-strict json-c: comments, trailing
 * commas).  0 with *out (caller puts it; NULL for "null"), -1 for a syntax
 * error at byte *off with a reason *why (static), -2 when out of memory.
 */
int scene_json_parse(const char *text, size_t n, struct json_object **out, size_t *off,
		     const char **why);
/** Record every key path of an already-parsed JSON text.  0, or -1 when out
 *  of memory (positions are a convenience: the caller goes on without). */
int scene_locs_scan(struct scene_locs *L, const char *text, size_t len);
/** The first location recorded for path, or NULL. */
const struct scene_loc *scene_locs_find(const struct scene_locs *L, const char *path);
/** A key that appears twice in one object (the second), or NULL; *first gets
 *  the earlier one. */
const struct scene_loc *scene_locs_duplicate(const struct scene_locs *L,
					     const struct scene_loc **first);
void scene_locs_free(struct scene_locs *L);
/** 1-based line and column (in characters, a tab counts one) of byte off. */
void scene_linecol(const char *text, size_t off, int *line, int *col);
/** Offset of the first byte at or after off that is neither white space nor
 *  inside a comment. */
size_t scene_skip_blank(const char *text, size_t len, size_t off);

struct scene_ctx {
	const char *name;	       /* err->file: the scene path */
	const char *base_dir;	       /* model paths resolve against it; NULL = cwd */
	const char *text;	       /* NULL when there is no text (--set) */
	const struct scene_locs *locs; /* NULL when unknown */
	struct thaw_error *err;
};

enum scene_at { SCENE_AT_KEY, SCENE_AT_VALUE };

/** Fill c->err for the key path (line and column when the text has it). */
enum thaw_status scene_fail(const struct scene_ctx *c, enum thaw_status code, const char *path,
			    enum scene_at at, const char *fmt, ...)
	__attribute__((format(printf, 5, 6)));

/**
 * Apply a JSON value to a whole section at path ("render", "ice"): an
 * object for a plain section, an array of objects for an array section
 * (which it replaces).  With merge, a plain section keeps the keys the
 * object does not give; otherwise they get their defaults.
 */
enum thaw_status scene_apply_section(const struct scene_ctx *c, struct thaw_scene *s,
				     enum scene_section sec, struct json_object *val,
				     const char *path, int merge);
/** Apply an object to one element or section struct at base; fill_defaults
 *  first resets base to the defaults. */
enum thaw_status scene_apply_object(const struct scene_ctx *c, enum scene_section sec, void *base,
				    struct json_object *obj, const char *path, int fill_defaults);
/** Apply one key's value to base (an existing element or section) and
 *  re-check that struct; obj_path names it ("ice[0]", "render"). */
enum thaw_status scene_apply_one(const struct scene_ctx *c, enum scene_section sec, void *base,
				 const struct scene_key *k, struct json_object *val,
				 const char *obj_path);
/** Checks that span sections (at least one ice body, a usable camera). */
enum thaw_status scene_validate(const struct scene_ctx *c, struct thaw_scene *s);

/** Unknown key name in sec at path: THAW_ERR_KEY with the nearest valid key. */
enum thaw_status scene_unknown_key(const struct scene_ctx *c, enum scene_section sec,
				   const char *name, const char *path);

/** Write any control character that err's file, key or message echo from
 *  the input (a key "a\nb" in a file or a --set) as a C escape, so that the
 *  error stays one line; returns rc.  Every public entry point that fails
 *  passes its status through this. */
enum thaw_status scene_error_one_line(enum thaw_status rc, struct thaw_error *err);

/** Base address of sec (element i for arrays) inside s. */
void *scene_section_base(struct thaw_scene *s, enum scene_section sec, int i);

#endif
