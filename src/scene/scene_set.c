/*
 * --set overrides: "render.width=64", "ice[0].resolution=16",
 * "camera.position=[0,0.1,0.2]", "sources=[]", "render={\"width\":64}".
 * The value is JSON when it parses as JSON, else the bare text is a string
 * ("ice[0].shape=sphere").  The same table and checks as a file apply, on a
 * copy, so a refused override leaves the scene as it was.
 */
#include "scene_internal.h"

#include <stdlib.h>
#include <string.h>

/* The value as JSON; text that is not JSON becomes a string.  *ok = 0 only
 * when out of memory.  NULL is JSON null. */
static struct json_object *parse_value(const char *text, int *ok)
{
	struct json_object *v;
	size_t off;
	const char *why;
	int rc = scene_json_parse(text, strlen(text), &v, &off, &why);
	*ok = rc != -2;
	if (rc == 0 || rc == -2)
		return v;
	v = json_object_new_string(text);
	*ok = v != NULL;
	return v;
}

/* Split "ice[2].resolution" into section, index (-1 if none) and key (""
 * if none); on a bad path fill err and return the status. */
static enum thaw_status split_path(const struct scene_ctx *c, const struct thaw_scene *s,
				   const char *path, int *sec, int *index, const char **key)
{
	size_t n = strcspn(path, ".[");
	char name[64];
	if (n >= sizeof(name))
		return scene_fail(c, THAW_ERR_KEY, path, SCENE_AT_KEY, "unknown key");
	memcpy(name, path, n);
	name[n] = '\0';
	*index = -1;
	*key = "";
	if (!path[n] && !strcmp(name, "version")) {
		*sec = SEC_ROOT;
		*key = path;
		return THAW_OK;
	}
	*sec = scene_section_find(name);
	if (*sec < 0)
		return scene_unknown_key(c, SEC_ROOT, name, name);
	const struct scene_section_info *si = &scene_sections[*sec];
	const char *p = path + n;
	if (*p == '[') {
		char *end;
		long i = strtol(p + 1, &end, 10);
		if (!si->is_array)
			return scene_fail(c, THAW_ERR_KEY, path, SCENE_AT_KEY,
					  "'%s' is not an array", name);
		if (end == p + 1 || *end != ']' || p[1] == '-' || p[1] == '+' || p[1] == ' ')
			return scene_fail(c, THAW_ERR_KEY, path, SCENE_AT_KEY,
					  "expected %s[<index>]", name);
		int count = *(const int *)((const char *)s + si->count_offset);
		if (i >= count)
			return scene_fail(c, THAW_ERR_KEY, path, SCENE_AT_KEY,
					  "no %s[%ld]: the scene has %d", name, i, count);
		*index = (int)i;
		p = end + 1;
	} else if (si->is_array && *p) {
		return scene_fail(c, THAW_ERR_KEY, path, SCENE_AT_KEY,
				  "'%s' is an array: name an entry, as in %s[0]%s", name, name, p);
	}
	if (!*p)
		return THAW_OK;
	if (*p != '.' || !p[1])
		return scene_fail(c, THAW_ERR_KEY, path, SCENE_AT_KEY,
				  "expected '.' and a key name");
	*key = p + 1;
	if (strpbrk(*key, ".["))
		return scene_fail(c, THAW_ERR_KEY, path, SCENE_AT_KEY,
				  "set the whole value: '%.*s=...'",
				  (int)(strpbrk(*key, ".[") - path), path);
	if (!scene_key_find((enum scene_section) * sec, *key))
		return scene_unknown_key(c, (enum scene_section) * sec, *key, path);
	return THAW_OK;
}

static enum thaw_status apply(const struct scene_ctx *c, struct thaw_scene *s, int sec, int index,
			      const char *key, struct json_object *val, const char *path)
{
	const struct scene_section_info *si = &scene_sections[sec];
	char obj_path[SCENE_PATH_MAX];
	if (index >= 0)
		snprintf(obj_path, sizeof(obj_path), "%s[%d]", si->name, index);
	else
		snprintf(obj_path, sizeof(obj_path), "%s", si->name);
	void *base =
		sec == SEC_ROOT ? (void *)s : scene_section_base(s, sec, index < 0 ? 0 : index);
	if (*key)
		return scene_apply_one(c, sec, base, scene_key_find(sec, key), val, obj_path);
	if (index >= 0)
		return scene_apply_object(c, sec, base, val, path, 0);
	return scene_apply_section(c, s, sec, val, path, 1);
}

static enum thaw_status set_one(struct thaw_scene *s, const char *assignment,
				struct thaw_error *err)
{
	const char *file = s ? s->path : NULL;
	if (!s || !assignment)
		return thaw_error_set(err, THAW_ERR_USAGE, file, 0, 0, NULL,
				      "thaw_scene_set: scene and assignment must not be NULL");
	const char *eq = strchr(assignment, '=');
	size_t n = eq ? (size_t)(eq - assignment) : 0;
	if (!n || n >= SCENE_PATH_MAX)
		return thaw_error_set(err, THAW_ERR_USAGE, file, 0, 0, NULL,
				      "expected key.path=value, got '%.200s'", assignment);
	char path[SCENE_PATH_MAX];
	memcpy(path, assignment, n);
	path[n] = '\0';

	/* Models named on the command line are relative to the current
	 * directory, as the shell would complete them. */
	struct scene_ctx c = {file, NULL, NULL, NULL, err};
	int sec = SEC_ROOT, index = -1;
	const char *key = "";
	enum thaw_status rc = split_path(&c, s, path, &sec, &index, &key);
	if (rc)
		return rc;

	int ok;
	struct json_object *val = parse_value(eq + 1, &ok);
	if (!ok)
		return thaw_error_set(err, THAW_ERR_NOMEM, file, 0, 0, path, "out of memory");
	struct thaw_scene *copy = malloc(sizeof(*copy));
	if (!copy) {
		rc = thaw_error_set(err, THAW_ERR_NOMEM, file, 0, 0, path, "out of memory");
		goto err_copy;
	}
	memcpy(copy, s, sizeof(*copy));
	rc = apply(&c, copy, sec, index, key, val, path);
	if (!rc)
		rc = scene_validate(&c, copy);
	if (!rc)
		memcpy(s, copy, sizeof(*s));
	free(copy);
err_copy:
	json_object_put(val);
	return rc;
}

enum thaw_status thaw_scene_set(struct thaw_scene *s, const char *assignment,
				struct thaw_error *err)
{
	return scene_error_one_line(set_one(s, assignment, err), err);
}
