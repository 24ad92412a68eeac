/*
 * JSON values into scene structs, checked against the key table: types,
 * ranges, keys that only one shape takes, spellings that collide.  Shared
 * by file parsing and --set, so both refuse the same things the same way.
 */
#include "scene_internal.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

enum thaw_status scene_fail(const struct scene_ctx *c, enum thaw_status code, const char *path,
			    enum scene_at at, const char *fmt, ...)
{
	char msg[600];
	va_list ap;
	va_start(ap, fmt);
	vsnprintf(msg, sizeof(msg), fmt, ap);
	va_end(ap);

	int line = 0, col = 0;
	if (c->text && c->locs) {
		/* A missing key has no position of its own: point at the
		 * object that lacks it. */
		char p[SCENE_PATH_MAX];
		snprintf(p, sizeof(p), "%s", path);
		const struct scene_loc *l;
		while (!(l = scene_locs_find(c->locs, p)) && *p) {
			char *cut = strrchr(p, '.'), *bra = strrchr(p, '[');
			if (bra > cut)
				cut = bra;
			if (cut)
				*cut = '\0';
			else
				*p = '\0';
		}
		size_t off = l ? (at == SCENE_AT_KEY ? l->key_off : l->val_off)
			       : scene_skip_blank(c->text, strlen(c->text), 0);
		scene_linecol(c->text, off, &line, &col);
	}
	/* With a line, thaw_error_format prints "file:line:col: message" and
	 * leaves the key out, so the message carries it. */
	if (line && *path)
		return thaw_error_set(c->err, code, c->name, line, col, path, "%s: %s", path, msg);
	return thaw_error_set(c->err, code, c->name, line, col, path, "%s", msg);
}

/* °C: far below what a float in K resolves near 273 K (3e-5 K). */
#define CELSIUS_SLACK 1e-9

static const char *type_name(struct json_object *v)
{
	switch (json_object_get_type(v)) {
	case json_type_null:
		return "null";
	case json_type_boolean:
		return "a boolean";
	case json_type_double:
	case json_type_int:
		return "a number";
	case json_type_object:
		return "an object";
	case json_type_array:
		return "an array";
	case json_type_string:
		return "a string";
	}
	return "something else";
}

static enum thaw_status get_number(const struct scene_ctx *c, const struct scene_key *k,
				   struct json_object *v, const char *path, double *out)
{
	int integral = k->type == KT_INT || k->type == KT_UINT;
	enum json_type t = json_object_get_type(v);
	if (t != json_type_int && t != json_type_double)
		return scene_fail(c, THAW_ERR_TYPE, path, SCENE_AT_VALUE, "expected %s, got %s",
				  integral ? "an integer" : "a number", type_name(v));
	double x = json_object_get_double(v);
	if (!isfinite(x))
		return scene_fail(c, THAW_ERR_RANGE, path, SCENE_AT_VALUE,
				  "must be a finite number");
	if (integral && x != floor(x))
		return scene_fail(c, THAW_ERR_TYPE, path, SCENE_AT_VALUE,
				  "expected an integer, got %.10g", x);
	if (k->sec == SEC_ROOT && !strcmp(k->name, "version") && x != THAW_SCENE_VERSION)
		return scene_fail(
			c, THAW_ERR_RANGE, path, SCENE_AT_VALUE,
			"unsupported scene format version %.10g (this thaw reads version %d)", x,
			THAW_SCENE_VERSION);
	/* A °C row's bounds are its K row's less 273.15, rounded: the
	 * documented bound itself may fall a few ulps outside them. */
	double slack = k->type == KT_CELSIUS ? CELSIUS_SLACK : 0.0;
	if (x < k->min - slack || x > k->max + slack)
		return scene_fail(c, THAW_ERR_RANGE, path, SCENE_AT_VALUE,
				  "must be in [%.10g, %.10g]%s%s, got %.10g", k->min, k->max,
				  *k->unit ? " " : "", k->unit, x);
	*out = x;
	return THAW_OK;
}

static enum thaw_status get_vector(const struct scene_ctx *c, const struct scene_key *k,
				   struct json_object *v, const char *path, float *out)
{
	int n = k->type == KT_VEC2 ? 2 : 3;
	if (!json_object_is_type(v, json_type_array))
		return scene_fail(c, THAW_ERR_TYPE, path, SCENE_AT_VALUE,
				  "expected an array of %d numbers, got %s", n, type_name(v));
	if ((int)json_object_array_length(v) != n)
		return scene_fail(c, THAW_ERR_TYPE, path, SCENE_AT_VALUE,
				  "expected an array of %d numbers, got %zu", n,
				  json_object_array_length(v));
	float tmp[3];
	for (int i = 0; i < n; i++) {
		char p[SCENE_PATH_MAX];
		snprintf(p, sizeof(p), "%s[%d]", path, i);
		double x;
		enum thaw_status rc = get_number(c, k, json_object_array_get_idx(v, i), p, &x);
		if (rc)
			return rc;
		tmp[i] = (float)x;
	}
	if ((k->flags & KF_NONZERO) && tmp[0] == 0 && tmp[1] == 0 && (n == 2 || tmp[2] == 0))
		return scene_fail(c, THAW_ERR_RANGE, path, SCENE_AT_VALUE, "must not be all zero");
	memcpy(out, tmp, n * sizeof(float));
	return THAW_OK;
}

static enum thaw_status get_string(const struct scene_ctx *c, const struct scene_key *k,
				   struct json_object *v, const char *path, const char **out)
{
	if (!json_object_is_type(v, json_type_string))
		return scene_fail(c, THAW_ERR_TYPE, path, SCENE_AT_VALUE,
				  "expected a string, got %s", type_name(v));
	const char *str = json_object_get_string(v);
	size_t len = (size_t)json_object_get_string_len(v);
	if (strlen(str) != len)
		return scene_fail(c, THAW_ERR_RANGE, path, SCENE_AT_VALUE, "must not contain NUL");
	if (len >= k->size)
		return scene_fail(c, THAW_ERR_RANGE, path, SCENE_AT_VALUE,
				  "must be at most %zu bytes, got %zu", k->size - 1, len);
	if ((k->flags & KF_NONEMPTY || k->type == KT_PATH) && !len)
		return scene_fail(c, THAW_ERR_RANGE, path, SCENE_AT_VALUE, "must not be empty");
	if ((k->flags & KF_NOSLASH) && strchr(str, '/'))
		return scene_fail(c, THAW_ERR_RANGE, path, SCENE_AT_VALUE,
				  "must be a file name part, without '/'");
	*out = str;
	return THAW_OK;
}

static enum thaw_status get_path(const struct scene_ctx *c, const struct scene_key *k,
				 struct json_object *v, const char *path, char *out)
{
	const char *rel;
	enum thaw_status rc = get_string(c, k, v, path, &rel);
	if (rc)
		return rc;
	char full[sizeof(((struct thaw_scene_ice *)0)->model)];
	int n;
	if (rel[0] == '/' || !c->base_dir || !*c->base_dir)
		n = snprintf(full, sizeof(full), "%s", rel);
	else
		n = snprintf(full, sizeof(full), "%s/%s", c->base_dir, rel);
	if (n < 0 || (size_t)n >= k->size || (size_t)n >= sizeof(full))
		return scene_fail(c, THAW_ERR_RANGE, path, SCENE_AT_VALUE,
				  "resolved path is longer than %zu bytes", k->size - 1);
	struct stat st;
	if (stat(full, &st))
		return scene_fail(c, THAW_ERR_IO, path, SCENE_AT_VALUE, "cannot open '%s': %s",
				  full, strerror(errno));
	if (!S_ISREG(st.st_mode))
		return scene_fail(c, THAW_ERR_IO, path, SCENE_AT_VALUE, "'%s' is not a file", full);
	memcpy(out, full, (size_t)n + 1);
	return THAW_OK;
}

static enum thaw_status get_enum(const struct scene_ctx *c, const struct scene_key *k,
				 struct json_object *v, const char *path, int *out)
{
	if (!json_object_is_type(v, json_type_string))
		return scene_fail(c, THAW_ERR_TYPE, path, SCENE_AT_VALUE,
				  "expected a string, got %s", type_name(v));
	const char *str = json_object_get_string(v);
	char list[256] = "";
	for (int i = 0; k->names[i]; i++) {
		if (!strcmp(k->names[i], str)) {
			*out = i;
			return THAW_OK;
		}
		size_t l = strlen(list);
		snprintf(list + l, sizeof(list) - l, "%s\"%s\"", i ? ", " : "", k->names[i]);
	}
	return scene_fail(c, THAW_ERR_RANGE, path, SCENE_AT_VALUE,
			  "must be one of %s, got \"%.64s\"", list, str);
}

static enum thaw_status apply_value(const struct scene_ctx *c, const struct scene_key *k,
				    void *base, struct json_object *v, const char *path)
{
	char *p = (char *)base + k->offset;
	double x;
	const char *str;
	enum thaw_status rc = THAW_OK;
	switch (k->type) {
	case KT_FLOAT:
	case KT_CELSIUS:
	case KT_INT:
	case KT_UINT:
		if ((rc = get_number(c, k, v, path, &x)))
			return rc;
		if (k->type == KT_FLOAT)
			*(float *)p = (float)x;
		else if (k->type == KT_CELSIUS)
			*(float *)p = (float)(x + THAW_KELVIN_0C);
		else if (k->type == KT_INT)
			*(int *)p = (int)x;
		else
			*(unsigned *)p = (unsigned)x;
		return THAW_OK;
	case KT_BOOL:
		if (!json_object_is_type(v, json_type_boolean))
			return scene_fail(c, THAW_ERR_TYPE, path, SCENE_AT_VALUE,
					  "expected true or false, got %s", type_name(v));
		*(int *)p = json_object_get_boolean(v) ? 1 : 0;
		return THAW_OK;
	case KT_STRING:
		if ((rc = get_string(c, k, v, path, &str)))
			return rc;
		memcpy(p, str, strlen(str) + 1);
		return THAW_OK;
	case KT_PATH:
		return get_path(c, k, v, path, p);
	case KT_ENUM:
		return get_enum(c, k, v, path, (int *)p);
	case KT_VEC2:
	case KT_VEC3:
		return get_vector(c, k, v, path, (float *)p);
	}
	return THAW_OK;
}

static void key_path(char *buf, const char *obj_path, const char *name)
{
	snprintf(buf, SCENE_PATH_MAX, "%s%s%s", obj_path, *obj_path ? "." : "", name);
}

/* What one object's keys mean together: a model implies shape "model",
 * shape-specific keys need that shape, a value and its °C spelling
 * exclude each other. */
static enum thaw_status check_object(const struct scene_ctx *c, enum scene_section sec, void *base,
				     const unsigned char *given, int old_shape,
				     const char *obj_path)
{
	char p[SCENE_PATH_MAX];
	long so = scene_section_shape_offset(sec);
	int *shape = so >= 0 ? (int *)((char *)base + so) : NULL;
	const struct scene_key *ks = scene_key_find(sec, "shape");
	if (sec == SEC_ICE) {
		const struct scene_key *km = scene_key_find(sec, "model");
		if (given[km - scene_keys] && !given[ks - scene_keys])
			*shape = THAW_SHAPE_MODEL;
		if (given[km - scene_keys] && *shape != THAW_SHAPE_MODEL) {
			key_path(p, obj_path, "shape");
			return scene_fail(
				c, THAW_ERR_KEY, p, SCENE_AT_KEY,
				"shape \"%s\" conflicts with 'model' (a model is shape \"model\")",
				ks->names[*shape]);
		}
	}
	for (int i = 0; i < scene_key_count; i++) {
		const struct scene_key *k = &scene_keys[i];
		if (k->sec != sec)
			continue;
		int applies = !k->shapes || (shape && (k->shapes & (1u << *shape)));
		/* A new shape brings its own size keys' defaults (a sphere's
		 * radius shares size[0] with the box edge). */
		if (shape && *shape != old_shape && applies && k->shapes && !given[i])
			scene_key_default(k, base);
		if (!given[i])
			continue;
		key_path(p, obj_path, k->name);
		if (!applies) {
			const char *const *names = ks->names;
			int want = 0;
			while (!(k->shapes & (1u << want)))
				want++;
			return scene_fail(c, THAW_ERR_KEY, p, SCENE_AT_KEY,
					  "'%s' applies only to shape \"%s\", not \"%s\"", k->name,
					  names[want], names[*shape]);
		}
		if ((k->flags & KF_ALIAS) && given[i - 1])
			return scene_fail(c, THAW_ERR_KEY, p, SCENE_AT_KEY,
					  "give either '%s' or '%s', not both",
					  scene_keys[i - 1].name, k->name);
		if (k->flags & KF_UNIT) {
			float *v = (float *)((char *)base + k->offset);
			double len = sqrt((double)v[0] * v[0] + (double)v[1] * v[1] +
					  (double)v[2] * v[2]);
			for (int j = 0; j < 3; j++)
				v[j] = (float)(v[j] / len);
		}
	}
	if (sec == SEC_ICE) {
		struct thaw_scene_ice *ice = base;
		if (ice->shape == THAW_SHAPE_MODEL && !ice->model[0]) {
			key_path(p, obj_path, "model");
			return scene_fail(
				c, THAW_ERR_KEY, p, SCENE_AT_KEY,
				"missing key 'model' (the mesh file) for shape \"model\"");
		}
		if (ice->shape == THAW_SHAPE_SPHERE)
			ice->size[1] = ice->size[2] = ice->size[0];
	}
	return THAW_OK;
}

enum thaw_status scene_unknown_key(const struct scene_ctx *c, enum scene_section sec,
				   const char *name, const char *path)
{
	const char *hint = scene_key_nearest(sec, name);
	if (hint)
		return scene_fail(c, THAW_ERR_KEY, path, SCENE_AT_KEY,
				  "unknown key '%.64s'; did you mean '%s'?", name, hint);
	char list[400] = "";
	for (int i = 0; i < scene_key_count; i++) {
		size_t l = strlen(list);
		if (scene_keys[i].sec == sec)
			snprintf(list + l, sizeof(list) - l, "%s%s", l ? ", " : "",
				 scene_keys[i].name);
	}
	for (int i = SEC_ROOT + 1; sec == SEC_ROOT && i < SEC_COUNT; i++) {
		size_t l = strlen(list);
		snprintf(list + l, sizeof(list) - l, ", %s", scene_sections[i].name);
	}
	return scene_fail(c, THAW_ERR_KEY, path, SCENE_AT_KEY, "unknown key '%.64s' (valid: %s)",
			  name, list);
}

enum thaw_status scene_apply_object(const struct scene_ctx *c, enum scene_section sec, void *base,
				    struct json_object *obj, const char *path, int fill_defaults)
{
	unsigned char given[SCENE_MAX_KEYS] = {0};
	if (!json_object_is_type(obj, json_type_object))
		return scene_fail(c, THAW_ERR_TYPE, path, SCENE_AT_VALUE,
				  "expected an object, got %s", type_name(obj));
	if (fill_defaults)
		scene_section_defaults(sec, base);
	long so = scene_section_shape_offset(sec);
	int old_shape = so >= 0 ? *(int *)((char *)base + so) : 0;

	struct json_object_iterator it = json_object_iter_begin(obj);
	struct json_object_iterator end = json_object_iter_end(obj);
	for (; !json_object_iter_equal(&it, &end); json_object_iter_next(&it)) {
		const char *name = json_object_iter_peek_name(&it);
		char p[SCENE_PATH_MAX];
		key_path(p, path, name);
		const struct scene_key *k = scene_key_find(sec, name);
		if (!k)
			return scene_unknown_key(c, sec, name, p);
		enum thaw_status rc = apply_value(c, k, base, json_object_iter_peek_value(&it), p);
		if (rc)
			return rc;
		given[k - scene_keys] = 1;
	}
	return check_object(c, sec, base, given, old_shape, path);
}

enum thaw_status scene_apply_one(const struct scene_ctx *c, enum scene_section sec, void *base,
				 const struct scene_key *k, struct json_object *val,
				 const char *obj_path)
{
	unsigned char given[SCENE_MAX_KEYS] = {0};
	char p[SCENE_PATH_MAX];
	long so = scene_section_shape_offset(sec);
	int old_shape = so >= 0 ? *(int *)((char *)base + so) : 0;
	key_path(p, obj_path, k->name);
	enum thaw_status rc = apply_value(c, k, base, val, p);
	if (rc)
		return rc;
	given[k - scene_keys] = 1;
	return check_object(c, sec, base, given, old_shape, obj_path);
}

void *scene_section_base(struct thaw_scene *s, enum scene_section sec, int i)
{
	const struct scene_section_info *si = &scene_sections[sec];
	return (char *)s + si->offset + (size_t)i * si->stride;
}

enum thaw_status scene_apply_section(const struct scene_ctx *c, struct thaw_scene *s,
				     enum scene_section sec, struct json_object *val,
				     const char *path, int merge)
{
	const struct scene_section_info *si = &scene_sections[sec];
	if (!si->is_array)
		return scene_apply_object(c, sec, scene_section_base(s, sec, 0), val, path, !merge);
	if (!json_object_is_type(val, json_type_array))
		return scene_fail(c, THAW_ERR_TYPE, path, SCENE_AT_VALUE,
				  "expected an array of objects, got %s", type_name(val));
	size_t n = json_object_array_length(val);
	if (n > (size_t)si->max_count)
		return scene_fail(c, THAW_ERR_RANGE, path, SCENE_AT_VALUE,
				  "at most %d entries, got %zu", si->max_count, n);
	int *count = (int *)((char *)s + si->count_offset);
	*count = 0;
	for (size_t i = 0; i < n; i++) {
		char p[SCENE_PATH_MAX];
		snprintf(p, sizeof(p), "%s[%zu]", path, i);
		enum thaw_status rc = scene_apply_object(c, sec, scene_section_base(s, sec, (int)i),
							 json_object_array_get_idx(val, i), p, 1);
		if (rc)
			return rc;
		*count = (int)i + 1;
	}
	return THAW_OK;
}

static double dot3(const float *a, const float *b)
{
	return (double)a[0] * b[0] + (double)a[1] * b[1] + (double)a[2] * b[2];
}

enum thaw_status scene_validate(const struct scene_ctx *c, struct thaw_scene *s)
{
	if (s->ice_count < 1)
		return scene_fail(c, THAW_ERR_RANGE, "ice", SCENE_AT_VALUE,
				  "a scene needs at least one ice body");
	const struct thaw_scene_camera *cam = &s->camera;
	float d[3];
	for (int i = 0; i < 3; i++)
		d[i] = cam->look_at[i] - cam->position[i];
	double dd = dot3(d, d);
	if (dd < 1e-12)
		return scene_fail(c, THAW_ERR_RANGE, "camera.look_at", SCENE_AT_VALUE,
				  "must differ from camera.position");
	/* up is unit length here; |d x up|^2 = |d|^2 - (d.up)^2. */
	double du = dot3(d, cam->up);
	if (dd - du * du < 1e-6 * dd)
		return scene_fail(c, THAW_ERR_RANGE, "camera.up", SCENE_AT_VALUE,
				  "must not be parallel to the view direction");
	return THAW_OK;
}
