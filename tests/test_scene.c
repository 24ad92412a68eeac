/*
 * Scene files, format v1 (suite unit): defaults, every key of a full scene,
 * each class of error with its status, key path and position, --set, the
 * shipped scenes, the docs, and a mutation sweep that must never crash.
 * Tests assert on statuses, keys and positions, never on message text.
 */
#include "thaw/scene.h"

#include <dirent.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "../src/scene/scene_keys.h"
#include "testutil.h"
#include "thaw/water.h"

/* Floats in the struct come from decimal text through double: they differ
 * from the decimal by at most half a float ulp, 6e-8 relative. */
#define FLOAT_TOL 1e-6
/* °C to K adds 273.15 in double, then rounds to float: a float ulp at 300 K. */
#define KELVIN_TOL 3e-5
/* The benchmark models are to be fitted to "about 15 cm". */
#define FIT_TOL 0.02

static const char *source_root(void)
{
	const char *r = getenv("THAW_SOURCE_ROOT");
	if (!r)
		fprintf(stderr, "THAW_SOURCE_ROOT is not set (meson test sets it)\n");
	return r;
}

static enum thaw_status parse(const char *text, struct thaw_scene **s, struct thaw_error *e)
{
	memset(e, 0, sizeof(*e));
	return thaw_scene_parse(text, "t.json", NULL, s, e);
}

/* Parsing text must fail with code at key (NULL: don't care), at line:col
 * (0: don't care); every failure names the file and leaves *out NULL. */
static void expect_fail(int src_line, const char *text, enum thaw_status code, const char *key,
			int line, int col)
{
	struct thaw_scene *s = (struct thaw_scene *)1;
	struct thaw_error e;
	enum thaw_status rc = parse(text, &s, &e);
	int ok = rc == code && e.code == code && s == NULL && !strcmp(e.file, "t.json") &&
		 (!key || !strcmp(e.key, key)) && (!line || e.line == line) &&
		 (!col || e.column == col) && thaw_status_exit_code(rc) == 2;
	if (!ok) {
		fprintf(stderr, "line %d: wanted %s key '%s' at %d:%d, got %s key '%s' at %d:%d: ",
			src_line, thaw_status_str(code), key ? key : "*", line, col,
			thaw_status_str(rc), e.key, e.line, e.column);
		thaw_error_print(&e, stderr);
		thaw_test_failures++;
	}
	if (s && s != (struct thaw_scene *)1)
		thaw_scene_free(s);
}
#define EXPECT_FAIL(text, code, key, line, col) expect_fail(__LINE__, text, code, key, line, col)

#define MINIMAL "{ \"version\": 1, \"ice\": [ {} ] }"

static void test_defaults(void)
{
	struct thaw_scene *s = NULL;
	struct thaw_error e;
	CHECK(parse(MINIMAL, &s, &e) == THAW_OK);
	if (!s)
		return;
	CHECK(!strcmp(s->path, "t.json"));
	CHECK(s->version == 1 && s->ice_count == 1 && s->source_count == 0 && s->light_count == 1);
	CHECK(s->ice[0].shape == THAW_SHAPE_BOX);
	CHECK_NEAR(s->ice[0].size[1], 0.03, FLOAT_TOL);
	CHECK_NEAR(s->ice[0].temperature, 263.15, KELVIN_TOL);
	CHECK(s->ice[0].resolution == 32 && s->ice[0].scale == 1 && s->ice[0].fit == 0);
	CHECK(s->floor.enabled && s->floor.height == 0);
	CHECK_NEAR(s->air.temperature, 293.15, KELVIN_TOL);
	CHECK_NEAR(s->air.h, 10, FLOAT_TOL);
	CHECK(s->render.width == 320 && s->render.height == 240 && s->render.max_depth == 4);
	CHECK_NEAR(s->render.ior_ice, 1.31, FLOAT_TOL);
	CHECK_NEAR(s->render.ice_transparency, 0.3, FLOAT_TOL);
	CHECK(s->simulation.dt == 1 && s->simulation.frames == 24 &&
	      s->simulation.steps_per_frame == 60);
	CHECK(!strcmp(s->output.dir, "out") && !strcmp(s->output.prefix, "frame_"));
	CHECK(s->output.write_png == 1 && s->output.write_stats == 1);
	CHECK(s->camera.up[1] == 1 && s->camera.fov_deg == 35);
	/* Every row the table has, as the table says (an unfilled row would
	 * print as zero). */
	for (int i = 0; i < scene_key_count; i++) {
		const struct scene_key *k = &scene_keys[i];
		const struct scene_section_info *si = &scene_sections[k->sec];
		const char *base = (const char *)s + si->offset;
		if ((k->flags & KF_REQUIRED) ||
		    (k->shapes && !(k->shapes & 1u << THAW_SHAPE_BOX)) || k->sec == SEC_SOURCES)
			continue;
		char got[256], want[256];
		scene_key_format(k, base, got, sizeof(got));
		scene_key_format(k, NULL, want, sizeof(want));
		if (strcmp(got, want)) {
			fprintf(stderr, "default of %s.%s: %s, table says %s\n", si->name, k->name,
				got, want);
			thaw_test_failures++;
		}
	}
	thaw_scene_free(s);
}

/* The built-in scene is the brief's, and agrees with the table's defaults
 * everywhere but its heat source (a file without sources has none), image
 * size, water solver and the thermal curvature term. */
static void test_default_scene(void)
{
	struct thaw_scene *d = NULL, *m = NULL;
	struct thaw_error e = {0};
	CHECK(thaw_scene_default(&d, &e) == THAW_OK);
	CHECK(parse(MINIMAL, &m, &e) == THAW_OK);
	if (!d || !m)
		goto out;
	CHECK(!strcmp(d->path, "<default>"));
	const struct thaw_scene_ice *ice = &d->ice[0];
	CHECK(d->ice_count == 1 && ice->shape == THAW_SHAPE_BOX && ice->translate[1] == 0);
	CHECK_NEAR(ice->size[0], 0.03, FLOAT_TOL);
	CHECK_NEAR(ice->temperature, THAW_KELVIN_0C - 10, KELVIN_TOL);
	CHECK(d->floor.enabled && d->floor.height == 0);
	CHECK_NEAR(d->air.temperature, THAW_KELVIN_0C + 20, KELVIN_TOL);
	CHECK(d->source_count == 1 && d->sources[0].shape == THAW_SOURCE_SPHERE);
	const struct thaw_scene_source *src = &d->sources[0];
	CHECK_NEAR(src->radius, 0.01, FLOAT_TOL);
	CHECK(src->temperature == 1200);
	CHECK_NEAR(src->emissivity, 0.9, FLOAT_TOL);
	CHECK(src->center[1] > 0.03 + src->radius); /* above the cube's top */
	CHECK(d->light_count == 1);
	CHECK(d->camera.position[1] > d->camera.look_at[1] && d->camera.position[2] > 0.05);

	/* Beyond the table's defaults: 640 x 480, DFSPH, water particles of two
	 * voxels' edge (README's first command, docs/water.md). */
	CHECK(d->render.width == 640 && d->render.height == 480);
	CHECK(d->water.solver == THAW_WATER_DFSPH && d->water.particle_size == 2.0f);
	CHECK(m->render.width == 320 && m->water.solver == THAW_WATER_WCSPH);
	m->render.width = d->render.width;
	m->render.height = d->render.height;
	m->water.solver = d->water.solver;
	m->water.particle_size = d->water.particle_size;
	CHECK(m->thermal.curvature && !d->thermal.curvature);
	m->thermal.curvature = d->thermal.curvature;

	memcpy(m->sources, d->sources, sizeof(m->sources));
	m->source_count = d->source_count;
	memcpy(m->path, d->path, sizeof(m->path));
	CHECK(memcmp(m, d, sizeof(*m)) == 0);
out:
	thaw_scene_free(d);
	thaw_scene_free(m);
}

/* A value for every key, none of them the default. */
static const char *full_scene =
	"{ \"version\": 1,\n"
	"  \"ice\": [\n"
	"    { \"shape\": \"box\", \"size\": [0.01, 0.02, 0.04], \"translate\": [0.1, 0.2, 0.3],\n"
	"      \"rotate_deg\": [10, 20, 30], \"scale\": 2, \"temperature_c\": -20,\n"
	"      \"resolution\": 40 },\n"
	"    { \"shape\": \"sphere\", \"radius\": 0.025, \"temperature\": 250 },\n"
	"    { \"model\": \"@MODEL@\", \"fit\": 0.12, \"resolution\": 48 }\n"
	"  ],\n"
	"  \"floor\": { \"enabled\": false, \"height\": -0.5, \"albedo\": [0.1, 0.2, 0.3],\n"
	"             \"albedo2\": [0.4, 0.5, 0.6], \"checker\": 0.02 },\n"
	"  \"air\": { \"temperature\": 300, \"h\": 25 },\n"
	"  \"sources\": [\n"
	"    { \"shape\": \"rectangle\", \"center\": [1, 2, 3], \"normal\": [0, 0, -2],\n"
	"      \"size\": [0.5, 0.25], \"temperature\": 800, \"emissivity\": 0.5, \"photons\": 100 "
	"},\n"
	"    { \"center\": [-1, 0.5, 0], \"radius\": 0.02, \"temperature_c\": 500 }\n"
	"  ],\n"
	"  \"camera\": { \"position\": [1, 1, 1], \"look_at\": [0, 0.5, 0], \"up\": [0, 3, 0],\n"
	"              \"fov_deg\": 55 },\n"
	"  \"lights\": [ { \"position\": [5, 6, 7], \"color\": [0.5, 0.6, 0.7], \"intensity\": 3 "
	"},\n"
	"              { \"position\": [-5, 6, 7] } ],\n"
	"  \"render\": { \"width\": 64, \"height\": 48, \"max_depth\": 7, \"ior_ice\": 1.5,\n"
	"              \"sky_top\": [0.1, 0.2, 0.3], \"sky_bottom\": [0.4, 0.5, 0.6],\n"
	"              \"ice_color\": [0.7, 0.8, 0.9], \"ice_transparency\": 0.75,\n"
	"              \"min_intensity\": 0.05 },\n"
	"  \"simulation\": { \"dt\": 0.25, \"frames\": 3, \"steps_per_frame\": 7,\n"
	"                  \"seed\": 4000000000 },\n"
	"  \"output\": { \"dir\": \"o/d\", \"prefix\": \"p_\", \"png\": false, \"stats\": false }\n"
	"}\n";

/* full_scene with @MODEL@ replaced by path; caller frees. */
static char *full_text(const char *model)
{
	const char *at = strstr(full_scene, "@MODEL@");
	size_t n = strlen(full_scene) + strlen(model);
	char *t = malloc(n);
	if (t)
		snprintf(t, n, "%.*s%s%s", (int)(at - full_scene), full_scene, model, at + 7);
	return t;
}

#define CHECK_V3(v, a, b, c)                                                                       \
	do {                                                                                       \
		CHECK_NEAR((v)[0], a, FLOAT_TOL);                                                  \
		CHECK_NEAR((v)[1], b, FLOAT_TOL);                                                  \
		CHECK_NEAR((v)[2], c, FLOAT_TOL);                                                  \
	} while (0)

static void check_full(const struct thaw_scene *s, const char *model)
{
	const struct thaw_scene_ice *b = &s->ice[0], *sp = &s->ice[1], *md = &s->ice[2];
	CHECK(s->ice_count == 3 && b->shape == THAW_SHAPE_BOX);
	CHECK_V3(b->size, 0.01, 0.02, 0.04);
	CHECK_V3(b->translate, 0.1, 0.2, 0.3);
	CHECK_V3(b->rotate_deg, 10, 20, 30);
	CHECK(b->scale == 2 && b->resolution == 40);
	CHECK_NEAR(b->temperature, THAW_KELVIN_0C - 20, KELVIN_TOL);
	CHECK(sp->shape == THAW_SHAPE_SPHERE && sp->temperature == 250);
	CHECK_V3(sp->size, 0.025, 0.025, 0.025);
	CHECK(md->shape == THAW_SHAPE_MODEL && !strcmp(md->model, model) && md->resolution == 48);
	CHECK_NEAR(md->fit, 0.12, FLOAT_TOL);
	CHECK(!s->floor.enabled && s->floor.height == -0.5);
	CHECK_V3(s->floor.albedo, 0.1, 0.2, 0.3);
	CHECK_V3(s->floor.albedo2, 0.4, 0.5, 0.6);
	CHECK_NEAR(s->floor.checker, 0.02, FLOAT_TOL);
	CHECK(s->air.temperature == 300 && s->air.h == 25);
	const struct thaw_scene_source *r = &s->sources[0], *q = &s->sources[1];
	CHECK(s->source_count == 2 && r->shape == THAW_SOURCE_RECTANGLE);
	CHECK_V3(r->center, 1, 2, 3);
	CHECK_V3(r->normal, 0, 0, -1); /* normalised */
	CHECK(r->size[0] == 0.5 && r->size[1] == 0.25 && r->temperature == 800);
	CHECK(r->emissivity == 0.5 && r->photons == 100);
	CHECK(q->shape == THAW_SOURCE_SPHERE && q->photons == 16384);
	CHECK_NEAR(q->radius, 0.02, FLOAT_TOL);
	CHECK_NEAR(q->temperature, THAW_KELVIN_0C + 500, KELVIN_TOL);
	CHECK_V3(s->camera.position, 1, 1, 1);
	CHECK_V3(s->camera.look_at, 0, 0.5, 0);
	CHECK_V3(s->camera.up, 0, 1, 0);
	CHECK(s->camera.fov_deg == 55);
	CHECK(s->light_count == 2 && s->lights[0].intensity == 3 && s->lights[1].intensity == 1);
	CHECK_V3(s->lights[0].position, 5, 6, 7);
	CHECK_V3(s->lights[0].color, 0.5, 0.6, 0.7);
	CHECK_V3(s->lights[1].position, -5, 6, 7);
	const struct thaw_scene_render *rd = &s->render;
	CHECK(rd->width == 64 && rd->height == 48 && rd->max_depth == 7 && rd->ior_ice == 1.5);
	CHECK_V3(rd->sky_top, 0.1, 0.2, 0.3);
	CHECK_V3(rd->sky_bottom, 0.4, 0.5, 0.6);
	CHECK_V3(rd->ice_color, 0.7, 0.8, 0.9);
	CHECK(rd->ice_transparency == 0.75);
	CHECK_NEAR(rd->min_intensity, 0.05, FLOAT_TOL);
	CHECK(s->simulation.dt == 0.25 && s->simulation.frames == 3);
	CHECK(s->simulation.steps_per_frame == 7 && s->simulation.seed == 4000000000u);
	CHECK(!strcmp(s->output.dir, "o/d") && !strcmp(s->output.prefix, "p_"));
	CHECK(!s->output.write_png && !s->output.write_stats);
}

/* Apply every line thaw_scene_print writes ("path = value unit (default
 * ...)") to another scene with thaw_scene_set: the result must be the same
 * scene, byte for byte.  This ties print, set and the table together. */
static void replay_print(const struct thaw_scene *s, struct thaw_scene *into)
{
	char *buf = NULL;
	size_t len = 0;
	FILE *f = open_memstream(&buf, &len);
	thaw_scene_print(s, f);
	fclose(f);
	struct thaw_error e = {0};
	/* As many default entries as s has, for the lines to fill in. */
	const struct {
		const char *name;
		int n;
	} arrays[] = {
		{"ice", s->ice_count}, {"sources", s->source_count}, {"lights", s->light_count}};
	for (int i = 0; i < 3; i++) {
		char set[128];
		int at = snprintf(set, sizeof(set), "%s=[", arrays[i].name);
		for (int j = 0; j < arrays[i].n; j++)
			at += snprintf(set + at, sizeof(set) - (size_t)at, "%s{}", j ? "," : "");
		snprintf(set + at, sizeof(set) - (size_t)at, "]");
		CHECK(thaw_scene_set(into, set, &e) == THAW_OK);
	}
	for (char *line = strtok(buf, "\n"); line; line = strtok(NULL, "\n")) {
		char *eq = strstr(line, " = "), *def = strstr(line, " (default ");
		if (line[0] == '#' || !eq || !def)
			continue;
		char value[1200];
		const char *v = eq + 3;
		size_t n = (size_t)(def - v);
		if (*v != '[' && *v != '"' && strchr(v, ' ') && strchr(v, ' ') < def)
			n = (size_t)(strchr(v, ' ') - v); /* drop the unit */
		if (*v == '[')
			n = (size_t)(strchr(v, ']') - v) + 1;
		/* "shape = model" comes before its model: the model implies it. */
		if (!strncmp(v, "model", n) && strstr(line, ".shape"))
			continue;
		snprintf(value, sizeof(value), "%.*s=%.*s", (int)(eq - line), line, (int)n, v);
		if (thaw_scene_set(into, value, &e) != THAW_OK) {
			fprintf(stderr, "replaying '%s': ", value);
			thaw_error_print(&e, stderr);
			thaw_test_failures++;
		}
	}
	free(buf);
}

static void test_full_scene(void)
{
	char model[] = "/tmp/thaw_test_scene_XXXXXX";
	int fd = mkstemp(model);
	CHECK(fd >= 0);
	if (fd < 0)
		return;
	close(fd);
	char *text = full_text(model);
	struct thaw_scene *s = NULL, *d = NULL;
	struct thaw_error e;
	CHECK(parse(text, &s, &e) == THAW_OK);
	if (s)
		check_full(s, model);
	/* The same model named relative to base_dir resolves to base_dir/name. */
	free(text);
	text = full_text(strrchr(model, '/') + 1);
	thaw_scene_free(s);
	s = NULL;
	CHECK(thaw_scene_parse(text, "t.json", "/tmp", &s, &e) == THAW_OK);
	if (s) {
		check_full(s, model);
		CHECK(thaw_scene_default(&d, &e) == THAW_OK);
		if (d) {
			replay_print(s, d);
			memcpy(d->path, s->path, sizeof(d->path));
			CHECK(memcmp(s, d, sizeof(*s)) == 0);
		}
	}
	thaw_scene_free(s);
	thaw_scene_free(d);
	free(text);
	unlink(model);
}

static void test_syntax(void)
{
	EXPECT_FAIL("{\n  \"version\": 1\n  \"ice\": [ {} ]\n}", THAW_ERR_SYNTAX, "", 3, 3);
	EXPECT_FAIL("{\n\t\"version\": 1\n\t\"ice\": [ {} ]\n}", THAW_ERR_SYNTAX, "", 3, 2);
	/* Columns count characters: "é" is two bytes, one column. */
	EXPECT_FAIL("{ \"é\": 1 \"x\": 2 }", THAW_ERR_SYNTAX, "", 1, 10);
	EXPECT_FAIL("{ \"version\": 1, \"ice\": [ {} ]\n", THAW_ERR_SYNTAX, "", 2, 1);
	EXPECT_FAIL("{ \"version\": 1, \"ice\": [ {} ] } }", THAW_ERR_SYNTAX, "", 1, 33);
	EXPECT_FAIL("{ \"version\": 1, \"ice\": [ 1, 2 /* open", THAW_ERR_SYNTAX, "", 1, 31);
	EXPECT_FAIL("{ \"version\": 1, \"ice\": [ {} ] // no brace", THAW_ERR_SYNTAX, "", 0, 0);
	EXPECT_FAIL("{ \"version\": 1, \"ice\": [ {} ], \"a\": \"open", THAW_ERR_SYNTAX, "", 0, 0);
	EXPECT_FAIL("", THAW_ERR_SYNTAX, "", 1, 1);
	EXPECT_FAIL("   \n  ", THAW_ERR_SYNTAX, "", 0, 0);
	EXPECT_FAIL("[ 1 ]", THAW_ERR_TYPE, "", 1, 1);
	EXPECT_FAIL("null", THAW_ERR_TYPE, "", 1, 1);
}

static void test_comments(void)
{
	struct thaw_scene *s = NULL;
	struct thaw_error e;
	CHECK(parse("\xef\xbb\xbf// a scene\n{ /* block */ \"version\": 1, // v\n"
		    "  \"ice\": [ { \"resolution\": 8, }, ], \"sources\": [],\n"
		    "  \"render\": { \"width\": /* px */ 16 } } // end, no newline",
		    &s, &e) == THAW_OK);
	CHECK(s && s->ice[0].resolution == 8 && s->render.width == 16 && s->source_count == 0);
	thaw_scene_free(s);
	s = NULL;
	CHECK(parse("{ \"version\": 1, \"ice\": [ {} ], \"output\": { \"dir\": \"a/*b\" } }", &s,
		    &e) == THAW_OK);
	CHECK(s && !strcmp(s->output.dir, "a/*b"));
	thaw_scene_free(s);
}

static void test_keys(void)
{
	EXPECT_FAIL("{ \"version\": 1,\n  \"ice\": [ { \"resolutoin\": 16 } ] }", THAW_ERR_KEY,
		    "ice[0].resolutoin", 2, 14);
	CHECK(!strcmp(thaw_scene_key_suggest("ice[0].resolutoin"), "resolution"));
	CHECK(!strcmp(thaw_scene_key_suggest("rendr"), "render"));
	CHECK(!strcmp(thaw_scene_key_suggest("render.widht"), "width"));
	CHECK(!strcmp(thaw_scene_key_suggest("camera.fov"), "fov_deg"));
	CHECK(!strcmp(thaw_scene_key_suggest("versoin"), "version"));
	CHECK(!strcmp(thaw_scene_key_suggest("sources[1].temprature_c"), "temperature_c"));
	CHECK(thaw_scene_key_suggest("render.zzzzzzzz") == NULL);
	CHECK(thaw_scene_key_suggest("nosuch.width") == NULL);
	EXPECT_FAIL("{ \"version\": 1, \"ice\": [ {} ], \"rendr\": {} }", THAW_ERR_KEY, "rendr", 1,
		    32);
	EXPECT_FAIL("{ \"version\": 1, \"ice\": [ {} ], \"render\": { \"zzzzzz\": 1 } }",
		    THAW_ERR_KEY, "render.zzzzzz", 0, 0);
	/* json-c keeps the last of two equal keys; a scene refuses both. */
	EXPECT_FAIL("{ \"version\": 1, \"ice\": [ {} ],\n \"render\": { \"width\": 8,\n \"width\": "
		    "9 } }",
		    THAW_ERR_KEY, "render.width", 3, 2);
	EXPECT_FAIL("{ \"ice\": [ {} ] }", THAW_ERR_KEY, "version", 1, 1);
	EXPECT_FAIL("{ \"version\": 1 }", THAW_ERR_KEY, "ice", 0, 0);
	EXPECT_FAIL(
		"{ \"version\": 1, \"ice\": [ { \"temperature\": 250, \"temperature_c\": -5 } ] }",
		THAW_ERR_KEY, "ice[0].temperature_c", 0, 0);
	EXPECT_FAIL("{ \"version\": 1, \"ice\": [ { \"radius\": 0.1 } ] }", THAW_ERR_KEY,
		    "ice[0].radius", 0, 0);
	EXPECT_FAIL("{ \"version\": 1, \"ice\": [ { \"shape\": \"model\" } ] }", THAW_ERR_KEY,
		    "ice[0].model", 0, 0);
	EXPECT_FAIL("{ \"version\": 1, \"ice\": [ { \"fit\": 0.1 } ] }", THAW_ERR_KEY, "ice[0].fit",
		    0, 0);
	EXPECT_FAIL("{ \"version\": 1, \"ice\": [ {} ], \"sources\": [ { \"normal\": [0,1,0] } ] }",
		    THAW_ERR_KEY, "sources[0].normal", 0, 0);
}

static void test_types(void)
{
	EXPECT_FAIL("{ \"version\": 1, \"ice\": [ {} ], \"render\": { \"width\": \"big\" } }",
		    THAW_ERR_TYPE, "render.width", 1, 53);
	EXPECT_FAIL("{ \"version\": 1, \"ice\": [ {} ], \"render\": { \"width\": 1.5 } }",
		    THAW_ERR_TYPE, "render.width", 0, 0);
	EXPECT_FAIL("{ \"version\": \"1\", \"ice\": [ {} ] }", THAW_ERR_TYPE, "version", 0, 0);
	EXPECT_FAIL("{ \"version\": 1, \"ice\": {} }", THAW_ERR_TYPE, "ice", 0, 0);
	EXPECT_FAIL("{ \"version\": 1, \"ice\": [ 3 ] }", THAW_ERR_TYPE, "ice[0]", 0, 0);
	EXPECT_FAIL("{ \"version\": 1, \"ice\": [ {} ], \"camera\": [] }", THAW_ERR_TYPE, "camera",
		    0, 0);
	EXPECT_FAIL("{ \"version\": 1, \"ice\": [ {} ], \"camera\": { \"up\": [0, 1] } }",
		    THAW_ERR_TYPE, "camera.up", 0, 0);
	EXPECT_FAIL("{ \"version\": 1, \"ice\": [ {} ], \"camera\": { \"up\": [0, \"1\", 0] } }",
		    THAW_ERR_TYPE, "camera.up[1]", 0, 0);
	EXPECT_FAIL("{ \"version\": 1, \"ice\": [ {} ], \"output\": { \"png\": 1 } }",
		    THAW_ERR_TYPE, "output.png", 0, 0);
	EXPECT_FAIL("{ \"version\": 1, \"ice\": [ { \"shape\": 1 } ] }", THAW_ERR_TYPE,
		    "ice[0].shape", 0, 0);
}

static void test_ranges(void)
{
	const char *head = "{ \"version\": 1, \"ice\": [ {} ], ";
	static const struct {
		const char *tail, *key;
	} cases[] = {
		{"\"simulation\": { \"dt\": -1 } }", "simulation.dt"},
		{"\"simulation\": { \"dt\": 0 } }", "simulation.dt"},
		{"\"render\": { \"width\": 0 } }", "render.width"},
		{"\"render\": { \"height\": 1e9 } }", "render.height"},
		{"\"render\": { \"width\": 99999999999999999999 } }", "render.width"},
		{"\"render\": { \"ior_ice\": NaN } }", "render.ior_ice"},
		{"\"render\": { \"ior_ice\": 1e999 } }", "render.ior_ice"},
		{"\"sources\": [ { \"emissivity\": 1.5 } ] }", "sources[0].emissivity"},
		{"\"sources\": [ { \"shape\": \"rectangle\", \"normal\": [0, 0, 0] } ] }",
		 "sources[0].normal"},
		{"\"simulation\": { \"seed\": -1 } }", "simulation.seed"},
		{"\"output\": { \"prefix\": \"a/b\" } }", "output.prefix"},
		{"\"output\": { \"dir\": \"\" } }", "output.dir"},
		{"\"camera\": { \"position\": [0, 1, 0], \"look_at\": [0, 1, 0] } }",
		 "camera.look_at"},
		{"\"camera\": { \"position\": [0, 1, 0], \"look_at\": [0, 0, 0] } }", "camera.up"},
		{"\"lights\": [{},{},{},{},{},{},{},{},{}] }", "lights"},
	};
	for (size_t i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
		char text[512];
		snprintf(text, sizeof(text), "%s%s", head, cases[i].tail);
		EXPECT_FAIL(text, THAW_ERR_RANGE, cases[i].key, 0, 0);
	}
	EXPECT_FAIL("{ \"version\": 1, \"ice\": [ { \"resolution\": 100000 } ] }", THAW_ERR_RANGE,
		    "ice[0].resolution", 1, 42);
	EXPECT_FAIL("{ \"version\": 1, \"ice\": [ { \"temperature_c\": 5 } ] }", THAW_ERR_RANGE,
		    "ice[0].temperature_c", 0, 0);
	EXPECT_FAIL("{ \"version\": 1, \"ice\": [ { \"shape\": \"cube\" } ] }", THAW_ERR_RANGE,
		    "ice[0].shape", 0, 0);
	EXPECT_FAIL("{ \"version\": 1, \"ice\": [] }", THAW_ERR_RANGE, "ice", 0, 0);
	/* A newer file is refused for its version, not for keys this thaw
	 * does not know. */
	EXPECT_FAIL("{ \"ice\": [ { \"glass\": 1 } ],\n  \"version\": 2 }", THAW_ERR_RANGE,
		    "version", 2, 14);
	EXPECT_FAIL("{ \"version\": 0, \"ice\": [ {} ] }", THAW_ERR_RANGE, "version", 0, 0);
}

static void test_model_io(void)
{
	EXPECT_FAIL("{ \"version\": 1, \"ice\": [ { \"model\": \"/nonexistent/bunny.ply\" } ] }",
		    THAW_ERR_IO, "ice[0].model", 1, 37);
	EXPECT_FAIL("{ \"version\": 1, \"ice\": [ { \"model\": \"/tmp\" } ] }", THAW_ERR_IO,
		    "ice[0].model", 0, 0);
	struct thaw_scene *s = (struct thaw_scene *)1;
	struct thaw_error e = {0};
	CHECK(thaw_scene_load("/nonexistent/scene.json", &s, &e) == THAW_ERR_IO && s == NULL);
	CHECK(!strcmp(e.file, "/nonexistent/scene.json"));
}

static void test_set(void)
{
	struct thaw_scene *s = NULL, *before = malloc(sizeof(*s));
	struct thaw_error e = {0};
	CHECK(thaw_scene_default(&s, &e) == THAW_OK);
	if (!s || !before)
		goto out;
	CHECK(thaw_scene_set(s, "render.width=64", &e) == THAW_OK && s->render.width == 64);
	CHECK(thaw_scene_set(s, "ice[0].resolution=16", &e) == THAW_OK &&
	      s->ice[0].resolution == 16);
	CHECK(thaw_scene_set(s, "camera.position=[0, 0.1, 0.2]", &e) == THAW_OK);
	CHECK_V3(s->camera.position, 0, 0.1, 0.2);
	CHECK(thaw_scene_set(s, "output.dir=out2", &e) == THAW_OK &&
	      !strcmp(s->output.dir, "out2"));
	CHECK(thaw_scene_set(s, "air.temperature_c=25", &e) == THAW_OK);
	CHECK_NEAR(s->air.temperature, THAW_KELVIN_0C + 25, KELVIN_TOL);
	CHECK(thaw_scene_set(s, "render={\"height\": 48}", &e) == THAW_OK);
	CHECK(s->render.height == 48 && s->render.width == 64); /* merged */
	CHECK(thaw_scene_set(s, "ice[0].shape=sphere", &e) == THAW_OK);
	CHECK(s->ice[0].shape == THAW_SHAPE_SPHERE);
	CHECK_NEAR(s->ice[0].size[0], 0.015, FLOAT_TOL); /* the radius default */
	CHECK(thaw_scene_set(s, "ice[0]={\"radius\": 0.02}", &e) == THAW_OK);
	CHECK_NEAR(s->ice[0].size[2], 0.02, FLOAT_TOL);
	CHECK(thaw_scene_set(s, "sources=[]", &e) == THAW_OK && s->source_count == 0);
	CHECK(thaw_scene_set(s, "version=1", &e) == THAW_OK);

	static const struct {
		const char *set, *key;
		enum thaw_status code;
	} bad[] = {
		{"rendr.width=3", "rendr", THAW_ERR_KEY},
		{"render.wdth=3", "render.wdth", THAW_ERR_KEY},
		{"ice[1].resolution=8", "ice[1].resolution", THAW_ERR_KEY},
		{"ice.resolution=8", "ice.resolution", THAW_ERR_KEY},
		{"ice[x].resolution=8", "ice[x].resolution", THAW_ERR_KEY},
		{"render[0].width=8", "render[0].width", THAW_ERR_KEY},
		{"camera.position[1]=0", "camera.position[1]", THAW_ERR_KEY},
		{"ice[0].size=[1,1,1]", "ice[0].size", THAW_ERR_KEY}, /* a sphere now */
		{"render.width=0", "render.width", THAW_ERR_RANGE},
		{"ice[0].resolution=100000", "ice[0].resolution", THAW_ERR_RANGE},
		{"simulation.dt=-1", "simulation.dt", THAW_ERR_RANGE},
		{"version=2", "version", THAW_ERR_RANGE},
		{"camera.look_at=[0, 0.1, 0.2]", "camera.look_at", THAW_ERR_RANGE},
		{"ice=[]", "ice", THAW_ERR_RANGE},
		{"render.width=wide", "render.width", THAW_ERR_TYPE},
		{"render.width=", "render.width", THAW_ERR_TYPE},
		{"output.png=1", "output.png", THAW_ERR_TYPE},
		{"output.dir=true", "output.dir", THAW_ERR_TYPE},
		{"ice[0].model=/nonexistent.obj", "ice[0].model", THAW_ERR_IO},
		{"render.width", "", THAW_ERR_USAGE},
		{"=3", "", THAW_ERR_USAGE},
	};
	memcpy(before, s, sizeof(*s));
	for (size_t i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
		memset(&e, 0, sizeof(e));
		enum thaw_status rc = thaw_scene_set(s, bad[i].set, &e);
		if (rc != bad[i].code || strcmp(e.key, bad[i].key) || strcmp(e.file, "<default>") ||
		    thaw_status_exit_code(rc) != 2) {
			fprintf(stderr, "--set %s: wanted %s at '%s', got %s at '%s'\n", bad[i].set,
				thaw_status_str(bad[i].code), bad[i].key, thaw_status_str(rc),
				e.key);
			thaw_test_failures++;
		}
		CHECK(memcmp(before, s, sizeof(*s)) == 0); /* refused: unchanged */
	}
	CHECK(!strcmp(thaw_scene_key_suggest("render.wdth"), "width"));
	CHECK(thaw_scene_set(NULL, "render.width=1", &e) == THAW_ERR_USAGE);
out:
	thaw_scene_free(s);
	free(before);
}

static void test_print(void)
{
	struct thaw_scene *s = NULL;
	struct thaw_error e = {0};
	CHECK(thaw_scene_default(&s, &e) == THAW_OK);
	if (!s)
		return;
	char *buf = NULL;
	size_t len = 0;
	FILE *f = open_memstream(&buf, &len);
	thaw_scene_print(s, f);
	fclose(f);
	CHECK(strstr(buf, "\nrender.width = 640 px (default 320)\n") != NULL);
	CHECK(strstr(buf, "\nair.temperature = 293.15 K = 20 °C (default 293.15 K = 20 °C)\n"));
	CHECK(strstr(buf, "\nice[0].temperature = 263.15 K = -10 °C") != NULL);
	CHECK(strstr(buf, "radius") && !strstr(buf, "ice[0].radius")); /* a box: no radius */
	free(buf);
	thaw_scene_free(s);
	thaw_scene_free(NULL);
}

/* Every scene in scenes/ loads; the four benchmarks say what the thesis used. */
static void test_shipped(const char *root)
{
	char dir[1024], path[1300];
	snprintf(dir, sizeof(dir), "%s/scenes", root);
	DIR *d = opendir(dir);
	CHECK(d != NULL);
	int found = 0;
	for (struct dirent *de; d && (de = readdir(d));) {
		size_t n = strlen(de->d_name);
		if (n < 5 || strcmp(de->d_name + n - 5, ".json"))
			continue;
		snprintf(path, sizeof(path), "%s/%s", dir, de->d_name);
		struct thaw_scene *s = NULL;
		struct thaw_error e = {0};
		if (thaw_scene_load(path, &s, &e) != THAW_OK) {
			thaw_error_print(&e, stderr);
			thaw_test_failures++;
			continue;
		}
		const struct thaw_scene_ice *ice = &s->ice[0];
		const char *model = strrchr(ice->model, '/') ? strrchr(ice->model, '/') + 1 : "";
		if (!strcmp(de->d_name, "cube.json"))
			found += ice->shape == THAW_SHAPE_BOX && ice->resolution == 32;
		else if (!strcmp(de->d_name, "sphere.json"))
			found += !strcmp(model, "uv_sphere_triangulated.obj") &&
				 ice->resolution == 32;
		else if (!strcmp(de->d_name, "bunny.json"))
			found += !strcmp(model, "bun_zipper.ply") && ice->resolution == 64 &&
				 fabs(ice->fit - 0.15) < FIT_TOL;
		else if (!strcmp(de->d_name, "dragon.json"))
			found += !strcmp(model, "dragon.ply") && ice->resolution == 64 &&
				 fabs(ice->fit - 0.15) < FIT_TOL;
		thaw_scene_free(s);
	}
	if (d)
		closedir(d);
	CHECK(found == 4);
}

/* tests/scene_bad: each file fails as listed, at the listed place. */
static void test_bad_files(const char *root)
{
	static const struct {
		const char *file, *key;
		enum thaw_status code;
		int line, col;
	} bad[] = {
		{"missing_comma.json", "", THAW_ERR_SYNTAX, 3, 3},
		{"unclosed_brace.json", "", THAW_ERR_SYNTAX, 5, 1},
		{"unclosed_comment.json", "", THAW_ERR_SYNTAX, 4, 3},
		{"unknown_key.json", "ice[0].resolutoin", THAW_ERR_KEY, 5, 21},
		{"duplicate_key.json", "render.width", THAW_ERR_KEY, 6, 5},
		{"wrong_shape_key.json", "ice[0].size", THAW_ERR_KEY, 3, 33},
		{"wrong_type.json", "render.width", THAW_ERR_TYPE, 4, 24},
		{"out_of_range.json", "simulation.dt", THAW_ERR_RANGE, 5, 11},
		{"version2.json", "version", THAW_ERR_RANGE, 2, 14},
		{"missing_model.json", "ice[0].model", THAW_ERR_IO, 4, 16},
	};
	for (size_t i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
		char path[1300];
		snprintf(path, sizeof(path), "%s/tests/scene_bad/%s", root, bad[i].file);
		struct thaw_scene *s = NULL;
		struct thaw_error e = {0};
		enum thaw_status rc = thaw_scene_load(path, &s, &e);
		if (rc != bad[i].code || strcmp(e.key, bad[i].key) || e.line != bad[i].line ||
		    e.column != bad[i].col || strcmp(e.file, path) ||
		    thaw_status_exit_code(rc) != 2) {
			fprintf(stderr, "%s: wanted %s '%s' %d:%d, got: ", bad[i].file,
				thaw_status_str(bad[i].code), bad[i].key, bad[i].line, bad[i].col);
			thaw_error_print(&e, stderr);
			thaw_test_failures++;
		}
		thaw_scene_free(s);
	}
}

/* docs/scene-format.md names every key of the table, with the table's
 * default and range for every number, and its example scene loads (as if
 * it sat in scenes/). */
static void test_docs(const char *root)
{
	char path[1300];
	snprintf(path, sizeof(path), "%s/docs/scene-format.md", root);
	char *doc = thaw_read_file(path, NULL);
	CHECK(doc != NULL);
	if (!doc)
		return;
	for (int i = 0; i < scene_key_count; i++) {
		const struct scene_key *k = &scene_keys[i];
		char key[128], quoted[140];
		scene_key_doc_path(k, key, sizeof(key));
		snprintf(quoted, sizeof(quoted), "| `%s` |", key);
		const char *row = strstr(doc, quoted);
		if (!row) {
			fprintf(stderr, "docs/scene-format.md has no row for `%s`\n", key);
			thaw_test_failures++;
			continue;
		}
		if (k->type == KT_BOOL || k->type == KT_ENUM || k->type == KT_STRING ||
		    k->type == KT_PATH)
			continue;
		/* A number's row: | key | type | unit | default | range | meaning | */
		char want[200], def[64];
		if (k->flags & KF_REQUIRED)
			snprintf(def, sizeof(def), "required");
		else
			scene_key_format(k, NULL, def, sizeof(def));
		snprintf(want, sizeof(want), " | %s | [%.10g, %.10g] | ", def, k->min, k->max);
		const char *eol = strchr(row, '\n');
		const char *at = strstr(row, want);
		if (!at || (eol && at > eol)) {
			fprintf(stderr, "docs/scene-format.md: `%s` wants default and range '%s'\n",
				key, want);
			thaw_test_failures++;
		}
	}
	char *json = strstr(doc, "```json\n"), *end = json ? strstr(json + 8, "```") : NULL;
	CHECK(json && end);
	if (json && end) {
		*end = '\0';
		snprintf(path, sizeof(path), "%s/scenes", root);
		struct thaw_scene *s = NULL;
		struct thaw_error e = {0};
		if (thaw_scene_parse(json + 8, "docs example", path, &s, &e) != THAW_OK) {
			thaw_error_print(&e, stderr);
			thaw_test_failures++;
		}
		thaw_scene_free(s);
	}
	free(doc);
}

/* Every byte of a full scene cut off, deleted or replaced by a few bytes
 * that matter to a parser: no crash (the sanitizer builds watch), and
 * every answer is OK or a bad-input status naming the file. */
static void test_mutations(void)
{
	char *text = full_text("/nonexistent/model.ply");
	size_t n = strlen(text);
	char *m = malloc(n + 1);
	static const char subst[] = {'\0', '"', '{', '}', '[', ']', ',', ':', '/', '*', '\\', '9'};
	int bad = 0;
	for (size_t i = 0; i < n && m; i++) {
		for (size_t j = 0; j < sizeof(subst) + 1; j++) {
			memcpy(m, text, n + 1);
			if (j == sizeof(subst))
				memmove(m + i, m + i + 1, n - i); /* delete */
			else
				m[i] = subst[j]; /* '\0' cuts the text off */
			struct thaw_scene *s = NULL;
			struct thaw_error e;
			enum thaw_status rc = parse(m, &s, &e);
			if ((rc && (thaw_status_exit_code(rc) != 2 || strcmp(e.file, "t.json"))) ||
			    (!rc) != (s != NULL))
				bad++;
			thaw_scene_free(s);
		}
	}
	CHECK(bad == 0);
	free(m);
	free(text);
}

static void test_exit_codes(void)
{
	static const enum thaw_status input[] = {THAW_ERR_SYNTAX, THAW_ERR_KEY, THAW_ERR_TYPE,
						 THAW_ERR_RANGE,  THAW_ERR_IO,	THAW_ERR_USAGE};
	for (size_t i = 0; i < sizeof(input) / sizeof(input[0]); i++)
		CHECK(thaw_status_exit_code(input[i]) == 2);
}

int main(void)
{
	test_defaults();
	test_default_scene();
	test_full_scene();
	test_syntax();
	test_comments();
	test_keys();
	test_types();
	test_ranges();
	test_model_io();
	test_set();
	test_print();
	test_mutations();
	test_exit_codes();
	const char *root = source_root();
	CHECK(root != NULL);
	if (root) {
		test_shipped(root);
		test_bad_files(root);
		test_docs(root);
	}
	return thaw_test_done();
}
