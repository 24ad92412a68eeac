/*
 * The text side of a scene: json-c's tokener wrapped so that its end-of-text
 * quirks cannot accept a broken file, and a second walk over accepted text
 * that records where each key path starts.  That walk runs only on text
 * json-c has accepted (non-strict: comments, single quotes and trailing
 * commas allowed), so it need not diagnose anything; on a surprise it stops
 * early and the errors simply carry no line.
 */
#include "scene_internal.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Offset of a block comment that never ends, or n.  Strings are skipped so
 * that a slash-star inside one is not taken for a comment. */
static size_t open_comment(const char *t, size_t n)
{
	for (size_t i = 0; i < n; i++) {
		if (t[i] == '"' || t[i] == '\'') {
			char q = t[i];
			for (i++; i < n && t[i] != q; i++)
				if (t[i] == '\\')
					i++;
		} else if (t[i] == '/' && i + 1 < n && t[i + 1] == '/') {
			while (i < n && t[i] != '\n')
				i++;
		} else if (t[i] == '/' && i + 1 < n && t[i + 1] == '*') {
			size_t start = i;
			for (i += 2; i + 1 < n && !(t[i] == '*' && t[i + 1] == '/'); i++)
				;
			if (i + 1 >= n)
				return start;
			i++;
		}
	}
	return n;
}

int scene_json_parse(const char *t, size_t n, struct json_object **out, size_t *off,
		     const char **why)
{
	*out = NULL;
	const char *nul = memchr(t, '\0', n);
	if (nul) {
		*off = (size_t)(nul - t);
		*why = "NUL byte in the text";
		return -1;
	}
	/* json-c 0.16, when the text ends inside a comment, returns whatever
	 * value it was in the middle of as a success: "[1, 2" and an open
	 * comment gives 2.
	 * So: refuse an open block comment here, and end the text with a
	 * newline (which closes a // comment) instead of handing json-c the
	 * NUL; "continue" then reliably means the text stopped too early. */
	size_t open = open_comment(t, n);
	if (open < n) {
		*off = open;
		*why = "comment never closed (a '/*' without '*/')";
		return -1;
	}
	char *buf = malloc(n + 2);
	if (!buf)
		return -2;
	memcpy(buf, t, n);
	buf[n] = '\n';
	buf[n + 1] = '\0';
	struct json_tokener *tok = json_tokener_new();
	if (!tok) {
		free(buf);
		return -2;
	}
	struct json_object *v = json_tokener_parse_ex(tok, buf, (int)n + 1);
	enum json_tokener_error jerr = json_tokener_get_error(tok);
	size_t end = json_tokener_get_parse_end(tok);
	json_tokener_free(tok);
	free(buf);
	*off = end < n ? end : n;
	if (jerr == json_tokener_continue || jerr == json_tokener_error_parse_eof) {
		json_object_put(v);
		*why = "unexpected end of the text (an unclosed '{', '[' or string?)";
		return -1;
	}
	if (jerr != json_tokener_success) {
		json_object_put(v);
		*why = json_tokener_error_desc(jerr);
		return -1;
	}
	size_t rest = scene_skip_blank(t, n, *off);
	if (rest < n) {
		json_object_put(v);
		*off = rest;
		*why = "unexpected text after the end of the value";
		return -1;
	}
	*out = v;
	return 0;
}

/* json-c refuses deeper nesting than 32; this only bounds the recursion. */
#define SCAN_MAX_DEPTH 64

size_t scene_skip_blank(const char *t, size_t n, size_t i)
{
	while (i < n) {
		if (t[i] == ' ' || t[i] == '\t' || t[i] == '\n' || t[i] == '\r') {
			i++;
		} else if (t[i] == '/' && i + 1 < n && t[i + 1] == '/') {
			while (i < n && t[i] != '\n')
				i++;
		} else if (t[i] == '/' && i + 1 < n && t[i + 1] == '*') {
			const char *end = NULL;
			for (size_t j = i + 2; j + 1 < n; j++) {
				if (t[j] == '*' && t[j + 1] == '/') {
					end = t + j + 2;
					break;
				}
			}
			if (!end)
				return i; /* unterminated: let the caller see the '/' */
			i = (size_t)(end - t);
		} else {
			break;
		}
	}
	return i;
}

void scene_linecol(const char *t, size_t off, int *line, int *col)
{
	int l = 1, c = 1;
	for (size_t i = 0; i < off && t[i]; i++) {
		if (t[i] == '\n') {
			l++;
			c = 1;
		} else if (((unsigned char)t[i] & 0xc0) != 0x80) {
			c++; /* count UTF-8 lead bytes, not continuation bytes */
		}
	}
	*line = l;
	*col = c;
}

static int add(struct scene_locs *L, const char *path, size_t key_off, size_t val_off, int is_key)
{
	if (L->n == L->cap) {
		size_t cap = L->cap ? L->cap * 2 : 64;
		struct scene_loc *v = realloc(L->v, cap * sizeof(*v));
		if (!v)
			return -1;
		L->v = v;
		L->cap = cap;
	}
	struct scene_loc *e = &L->v[L->n++];
	snprintf(e->path, sizeof(e->path), "%s", path);
	e->key_off = key_off;
	e->val_off = val_off;
	e->is_key = is_key;
	return 0;
}

/* Skip a quoted string at i; copy its text (\" and \\ undone) into out. */
static size_t scan_string(const char *t, size_t n, size_t i, char *out, size_t size)
{
	char q = t[i++];
	size_t o = 0;
	while (i < n && t[i] != q) {
		char ch = t[i];
		if (ch == '\\' && i + 1 < n) {
			i++;
			if (t[i] == '"' || t[i] == '\\' || t[i] == '\'' || t[i] == '/')
				ch = t[i];
			else
				ch = '?'; /* \n, \u...: no key in the table looks like that */
		}
		if (out && o + 1 < size)
			out[o++] = ch;
		i++;
	}
	if (out)
		out[o] = '\0';
	return i < n ? i + 1 : n;
}

static size_t scan_value(struct scene_locs *L, const char *t, size_t n, size_t i, const char *path,
			 int depth, int *oom)
{
	char child[SCENE_PATH_MAX];
	i = scene_skip_blank(t, n, i);
	if (i >= n || depth > SCAN_MAX_DEPTH)
		return n;
	if (t[i] == '{' || t[i] == '[') {
		int is_obj = t[i] == '{';
		char close = is_obj ? '}' : ']';
		for (int index = 0;; index++) {
			i = scene_skip_blank(t, n, i + 1);
			if (i >= n)
				return n;
			if (t[i] == close)
				return i + 1;
			size_t key_off = i;
			int w;
			if (is_obj) {
				char key[SCENE_PATH_MAX];
				if (t[i] != '"' && t[i] != '\'')
					return n;
				i = scene_skip_blank(t, n, scan_string(t, n, i, key, sizeof(key)));
				if (i >= n || t[i] != ':')
					return n;
				i = scene_skip_blank(t, n, i + 1);
				w = snprintf(child, sizeof(child), "%s%s%s", path, *path ? "." : "",
					     key);
			} else {
				w = snprintf(child, sizeof(child), "%s[%d]", path, index);
			}
			/* A path too long to keep could collide with another; no
			 * table key is anywhere near that long, so drop it. */
			if (w < (int)sizeof(child) && add(L, child, key_off, i, is_obj)) {
				*oom = 1;
				return n;
			}
			i = scene_skip_blank(t, n, scan_value(L, t, n, i, child, depth + 1, oom));
			if (i >= n)
				return n;
			if (t[i] == close)
				return i + 1;
			if (t[i] != ',')
				return n;
		}
	}
	if (t[i] == '"' || t[i] == '\'')
		return scan_string(t, n, i, NULL, 0);
	while (i < n && !strchr(",]} \t\r\n/", t[i]))
		i++;
	return i;
}

int scene_locs_scan(struct scene_locs *L, const char *text, size_t len)
{
	int oom = 0;
	scan_value(L, text, len, 0, "", 0, &oom);
	return oom ? -1 : 0;
}

const struct scene_loc *scene_locs_find(const struct scene_locs *L, const char *path)
{
	for (size_t i = 0; L && i < L->n; i++)
		if (!strcmp(L->v[i].path, path))
			return &L->v[i];
	return NULL;
}

static int by_path(const void *a, const void *b)
{
	const struct scene_loc *x = *(const struct scene_loc *const *)a;
	const struct scene_loc *y = *(const struct scene_loc *const *)b;
	int d = strcmp(x->path, y->path);
	if (d)
		return d;
	return x->key_off < y->key_off ? -1 : x->key_off > y->key_off;
}

const struct scene_loc *scene_locs_duplicate(const struct scene_locs *L,
					     const struct scene_loc **first)
{
	/* Sorted pointers, not a quadratic scan: a hostile file may hold many
	 * keys. */
	const struct scene_loc *dup = NULL;
	const struct scene_loc **p = L->n ? malloc(L->n * sizeof(*p)) : NULL;
	if (!p)
		return NULL;
	for (size_t i = 0; i < L->n; i++)
		p[i] = &L->v[i];
	qsort(p, L->n, sizeof(*p), by_path);
	for (size_t i = 1; i < L->n; i++) {
		if (p[i]->is_key && !strcmp(p[i]->path, p[i - 1]->path) &&
		    (!dup || p[i]->key_off < dup->key_off)) {
			dup = p[i];
			*first = p[i - 1];
		}
	}
	free(p);
	return dup;
}

void scene_locs_free(struct scene_locs *L)
{
	if (!L)
		return;
	free(L->v);
	L->v = NULL;
	L->n = L->cap = 0;
}
