/*
 * Scene files, format v1: load, parse, the built-in default, print, free.
 * The keys themselves live in scene_keys.c; checking them in scene_apply.c.
 */
#include "scene_internal.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* src/scene/default.json, embedded by tools/embed.py. */
extern const char thaw_scene_default_json[];

#define SCENE_PI 3.14159265358979323846

/* A scene is a few kilobytes; anything this big is not one. */
#define SCENE_TEXT_MAX (64u << 20)

/* Every section at its default, no ice, no heat source, one light. */
static void scene_init(struct thaw_scene *s)
{
	memset(s, 0, sizeof(*s));
	scene_section_defaults(SEC_ROOT, s);
	for (int sec = SEC_ROOT + 1; sec < SEC_COUNT; sec++)
		if (!scene_sections[sec].is_array)
			scene_section_defaults(sec, scene_section_base(s, sec, 0));
	s->light_count = 1;
	scene_section_defaults(SEC_LIGHTS, &s->lights[0]);
}

/* s (a buffer of size bytes) with each control character as "\n", "\t",
 * "\r" or "\xHH"; cut short, at a whole escape, when that does not fit. */
static void escape_controls(char *s, size_t size)
{
	char out[1024];
	size_t o = 0, cap = size < sizeof(out) ? size : sizeof(out);
	const unsigned char *p = (const unsigned char *)s;
	while (*p >= 0x20 && *p != 0x7f)
		p++;
	if (!*p)
		return;
	for (p = (const unsigned char *)s; *p; p++) {
		char e[5] = {(char)*p, '\0'};
		if (*p == '\n' || *p == '\t' || *p == '\r')
			snprintf(e, sizeof(e), "\\%c", *p == '\n' ? 'n' : *p == '\t' ? 't' : 'r');
		else if (*p < 0x20 || *p == 0x7f)
			snprintf(e, sizeof(e), "\\x%02x", *p);
		size_t n = strlen(e);
		if (o + n >= cap)
			break;
		memcpy(out + o, e, n);
		o += n;
	}
	out[o] = '\0';
	memcpy(s, out, o + 1);
}

enum thaw_status scene_error_one_line(enum thaw_status rc, struct thaw_error *err)
{
	if (rc != THAW_OK && err) {
		escape_controls(err->file, sizeof(err->file));
		escape_controls(err->key, sizeof(err->key));
		escape_controls(err->message, sizeof(err->message));
	}
	return rc;
}

static enum thaw_status syntax_error(struct thaw_error *err, const char *name, const char *t,
				     size_t off, const char *msg)
{
	int line, col;
	scene_linecol(t, off, &line, &col);
	return thaw_error_set(err, THAW_ERR_SYNTAX, name, line, col, NULL, "%s", msg);
}

/* json-c's tree of the text, or a syntax error where the text goes wrong. */
static enum thaw_status tokenize(const char *t, size_t n, const char *name,
				 struct json_object **root, struct thaw_error *err)
{
	size_t off;
	const char *why;
	int rc = scene_json_parse(t, n, root, &off, &why);
	if (rc == -2)
		return thaw_error_set(err, THAW_ERR_NOMEM, name, 0, 0, NULL, "out of memory");
	if (rc)
		return syntax_error(err, name, t, off, why);
	if (!json_object_is_type(*root, json_type_object)) {
		int line, col;
		json_object_put(*root);
		*root = NULL;
		scene_linecol(t, scene_skip_blank(t, n, 0), &line, &col);
		return thaw_error_set(err, THAW_ERR_TYPE, name, line, col, NULL,
				      "a scene is a JSON object: { \"version\": 1, ... }");
	}
	return THAW_OK;
}

static enum thaw_status apply_root(const struct scene_ctx *c, struct thaw_scene *s,
				   struct json_object *root)
{
	/* The version first: a newer file's keys are not unknown, just newer. */
	struct json_object *v;
	if (!json_object_object_get_ex(root, "version", &v))
		return scene_fail(c, THAW_ERR_KEY, "version", SCENE_AT_KEY,
				  "missing key 'version' (this thaw reads \"version\": %d)",
				  THAW_SCENE_VERSION);
	enum thaw_status rc =
		scene_apply_one(c, SEC_ROOT, s, scene_key_find(SEC_ROOT, "version"), v, "");
	if (rc)
		return rc;

	struct json_object_iterator it = json_object_iter_begin(root);
	struct json_object_iterator end = json_object_iter_end(root);
	for (; !json_object_iter_equal(&it, &end); json_object_iter_next(&it)) {
		const char *name = json_object_iter_peek_name(&it);
		if (!strcmp(name, "version"))
			continue;
		int sec = scene_section_find(name);
		if (sec < 0)
			return scene_unknown_key(c, SEC_ROOT, name, name);
		rc = scene_apply_section(c, s, (enum scene_section)sec,
					 json_object_iter_peek_value(&it), name, 0);
		if (rc)
			return rc;
	}
	if (!json_object_object_get_ex(root, "ice", NULL))
		return scene_fail(c, THAW_ERR_KEY, "ice", SCENE_AT_KEY,
				  "missing key 'ice' (an array of ice bodies)");
	return scene_validate(c, s);
}

static enum thaw_status parse_text(const char *text, size_t len, const char *name,
				   const char *base_dir, struct thaw_scene **out,
				   struct thaw_error *err)
{
	enum thaw_status rc;
	struct json_object *root = NULL;
	struct scene_locs locs = {0};
	struct thaw_scene *s = NULL;

	*out = NULL;
	if (len >= 3 && !memcmp(text, "\xef\xbb\xbf", 3)) {
		text += 3; /* a UTF-8 byte order mark, as some editors write */
		len -= 3;
	}
	if (len > SCENE_TEXT_MAX)
		return thaw_error_set(err, THAW_ERR_RANGE, name, 0, 0, NULL,
				      "scene text is larger than %u MiB", SCENE_TEXT_MAX >> 20);
	rc = tokenize(text, len, name, &root, err);
	if (rc)
		goto err_tokenize;

	const struct scene_locs *where = scene_locs_scan(&locs, text, len) ? NULL : &locs;
	const struct scene_loc *first, *dup = where ? scene_locs_duplicate(where, &first) : NULL;
	if (dup) {
		int line, col, fline, fcol;
		scene_linecol(text, dup->key_off, &line, &col);
		scene_linecol(text, first->key_off, &fline, &fcol);
		rc = thaw_error_set(err, THAW_ERR_KEY, name, line, col, dup->path,
				    "%s: duplicate key (first given at %d:%d)", dup->path, fline,
				    fcol);
		goto err_scene;
	}

	s = calloc(1, sizeof(*s));
	if (!s) {
		rc = thaw_error_set(err, THAW_ERR_NOMEM, name, 0, 0, NULL, "out of memory");
		goto err_scene;
	}
	scene_init(s);
	snprintf(s->path, sizeof(s->path), "%s", name);
	struct scene_ctx c = {name, base_dir, text, where, err};
	rc = apply_root(&c, s, root);
	if (rc)
		goto err_scene;

	scene_locs_free(&locs);
	json_object_put(root);
	*out = s;
	return THAW_OK;

err_scene:
	free(s);
	scene_locs_free(&locs);
	json_object_put(root);
err_tokenize:
	return rc;
}

enum thaw_status thaw_scene_parse(const char *text, const char *name, const char *base_dir,
				  struct thaw_scene **out, struct thaw_error *err)
{
	if (!name)
		name = "<string>";
	if (!text || !out)
		return thaw_error_set(err, THAW_ERR_USAGE, name, 0, 0, NULL,
				      "thaw_scene_parse: text and out must not be NULL");
	return scene_error_one_line(parse_text(text, strlen(text), name, base_dir, out, err), err);
}

enum thaw_status thaw_scene_load(const char *path, struct thaw_scene **out, struct thaw_error *err)
{
	if (!path || !out)
		return thaw_error_set(err, THAW_ERR_USAGE, path, 0, 0, NULL,
				      "thaw_scene_load: path and out must not be NULL");
	*out = NULL;
	size_t len;
	char *text = thaw_read_file(path, &len);
	if (!text)
		return thaw_error_set(err, THAW_ERR_IO, path, 0, 0, NULL, "cannot read scene: %s",
				      strerror(errno));
	/* Models are named relative to the scene file's folder. */
	char dir[1024];
	snprintf(dir, sizeof(dir), "%s", path);
	char *slash = strrchr(dir, '/');
	if (slash == dir)
		dir[1] = '\0';
	else if (slash)
		*slash = '\0';
	enum thaw_status rc = parse_text(text, len, path, slash ? dir : NULL, out, err);
	free(text);
	return scene_error_one_line(rc, err);
}

enum thaw_status thaw_scene_default(struct thaw_scene **out, struct thaw_error *err)
{
	if (!out)
		return thaw_error_set(err, THAW_ERR_USAGE, NULL, 0, 0, NULL,
				      "thaw_scene_default: out must not be NULL");
	return parse_text(thaw_scene_default_json, strlen(thaw_scene_default_json), "<default>",
			  NULL, out, err);
}

void thaw_scene_free(struct thaw_scene *s)
{
	free(s);
}

static void print_key(FILE *f, const struct scene_key *k, const void *base, const char *prefix)
{
	char val[1200], def[256];
	scene_key_format(k, base, val, sizeof(val));
	scene_key_format(k, NULL, def, sizeof(def));
	fprintf(f, "%s%s%s = ", prefix, *prefix ? "." : "", k->name);
	if (k->flags & KF_KELVIN) {
		double t = *(const float *)((const char *)base + k->offset);
		fprintf(f, "%s K = %g °C (default %s K = %g °C)\n", val, t - THAW_KELVIN_0C, def,
			k->def[0] - THAW_KELVIN_0C);
	} else {
		fprintf(f, "%s%s%s (default %s)\n", val, *k->unit ? " " : "", k->unit, def);
	}
}

static void print_struct(FILE *f, enum scene_section sec, const void *base, const char *prefix)
{
	long so = scene_section_shape_offset(sec);
	int shape = so >= 0 ? *(const int *)((const char *)base + so) : 0;
	for (int i = 0; i < scene_key_count; i++) {
		const struct scene_key *k = &scene_keys[i];
		if (k->sec != sec || (k->flags & KF_ALIAS))
			continue;
		if (k->shapes && !(k->shapes & (1u << shape)))
			continue;
		print_key(f, k, base, prefix);
	}
}

/* Eq. 3.5 per second: E/dt = eps sigma T_s^4 H, H the emitting area. */
static double source_power(const struct thaw_scene_source *src)
{
	double area = src->shape == THAW_SOURCE_SPHERE
			      ? 4.0 * SCENE_PI * (double)src->radius * src->radius
			      : (double)src->size[0] * src->size[1];
	return src->emissivity * THAW_STEFAN_BOLTZMANN * pow(src->temperature, 4) * area;
}

void thaw_scene_print(const struct thaw_scene *s, FILE *f)
{
	fprintf(f, "# scene %s (format v%d); SI units; temperatures in K and °C\n", s->path,
		s->version);
	for (int sec = SEC_ROOT; sec < SEC_COUNT; sec++) {
		const struct scene_section_info *si = &scene_sections[sec];
		if (!si->is_array) {
			const void *base = (const char *)s + si->offset;
			print_struct(f, (enum scene_section)sec, base, si->name);
			continue;
		}
		int n = *(const int *)((const char *)s + si->count_offset);
		if (!n)
			fprintf(f, "%s = [] (none)\n", si->name);
		for (int i = 0; i < n; i++) {
			char prefix[64];
			snprintf(prefix, sizeof(prefix), "%s[%d]", si->name, i);
			const void *base = (const char *)s + si->offset + (size_t)i * si->stride;
			print_struct(f, (enum scene_section)sec, base, prefix);
			if (sec == SEC_SOURCES) {
				const struct thaw_scene_source *src = base;
				double w = source_power(src);
				fprintf(f,
					"# %s radiates %.4g W (Eq. 3.5), %.4g J per photon per "
					"step\n",
					prefix, w, w * s->simulation.dt / src->photons);
			}
		}
	}
	const struct thaw_scene_simulation *sim = &s->simulation;
	double t = (double)sim->frames * sim->steps_per_frame * sim->dt;
	fprintf(f, "# simulated time: %d frames x %d steps x %g s = %g s (%.3g min)\n", sim->frames,
		sim->steps_per_frame, sim->dt, t, t / 60);
}
