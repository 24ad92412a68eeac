/*
 * state.c — state files and --resume (docs/reliability.md, "State and
 * resume").  Every output.state_every frames, once the frame's PNG and
 * stats line are in place, the run writes <dir>/state.thaw whole (an
 * unnamed file, fsync'd, named and renamed over the last one), holding
 * everything the frames after it read: the run's counters, the thermal
 * stage's ice arrays and the water stage's particles and grid, each stage
 * writing its own section (thermal_state.c, water_state.c).  `thaw run
 * --resume` reads it back before anything is written, checks it is this
 * build's and this scene's, and goes on from the frame after it: the
 * frames and stats lines that follow are the uninterrupted run's.
 *
 * The file, every number little-endian:
 *
 *   offset  size  field
 *        0     8  "THAWSTAT"
 *        8     4  format version (THAW_STATE_VERSION)
 *       12     4  header bytes (64)
 *       16     8  layout hash: FNV-1a 64 of every section's layout string
 *       24     8  settings hash: FNV-1a 64 of the scene's resolved settings
 *       32     4  frames: the frames drawn before it (the next one to draw)
 *       36     4  physics: 0 the C twins, 1 OpenCL
 *       40     8  payload bytes
 *       48     4  payload CRC-32 (IEEE 802.3, zlib's)
 *       52     4  sections
 *       56     4  0
 *       60     4  CRC-32 of bytes 0..59
 *       64        sections: u32 tag, u32 0, u64 body bytes, body
 */
#include <dirent.h>
#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "run_priv.h"
#include "stats.h"
#include "thaw/image.h"

/* ---- checksums and hashes ---- */

static uint32_t crc_table[256];

static uint32_t crc32_of(const uint8_t *p, size_t n)
{
	if (!crc_table[1])
		for (uint32_t i = 0; i < 256; i++) {
			uint32_t c = i;
			for (int k = 0; k < 8; k++)
				c = c & 1 ? 0xedb88320u ^ (c >> 1) : c >> 1;
			crc_table[i] = c;
		}
	uint32_t c = 0xffffffffu;
	for (size_t i = 0; i < n; i++)
		c = crc_table[(c ^ p[i]) & 0xff] ^ (c >> 8);
	return c ^ 0xffffffffu;
}

#define FNV_START 0xcbf29ce484222325ull

static uint64_t fnv(uint64_t h, const void *data, size_t n)
{
	const uint8_t *p = data;
	for (size_t i = 0; i < n; i++)
		h = (h ^ p[i]) * 0x100000001b3ull;
	return h;
}

/* The run's own section. */
static const char sim_layout[] =
	"SIM1: u32 first_step, f64 heat_in_air, u32 removed, f64 water_released, "
	"f64 heat_in_photons, f64 photon_emitted, f64 heat_taken, f64 heat_residual, "
	"u64 photons_emitted, u64 photons_absorbed, u64 steps, u64 substeps, u32 ran_mask, "
	"f64 dt_limit, u32 water_particles, u32 triangles_first";

uint64_t thaw_state_layout_hash(void)
{
	const char *parts[] = {"thaw state: header 64, sections tag u32, 0 u32, bytes u64\n",
			       sim_layout, thaw_thermal_state_layout, thaw_water_state_layout};
	uint64_t h = FNV_START;
	for (size_t i = 0; i < sizeof(parts) / sizeof(parts[0]); i++)
		h = fnv(h, parts[i], strlen(parts[i]) + 1);
	return h;
}

/* What a resume may change: where the run is written, whether it is a
 * resume or replaces the folder, how often it saves, how far it goes. */
static const char *const resumable_keys[] = {"output.dir", "output.overwrite", "output.resume",
					     "output.state_every", "simulation.frames"};

uint64_t run_settings_hash(const struct thaw_scene *s)
{
	char *text = NULL;
	size_t len = 0;
	FILE *f = open_memstream(&text, &len);
	if (!f)
		return 0;
	thaw_scene_print(s, f);
	fclose(f);
	/* Every "key = value" line, cut before its " (default ...)": comment
	 * lines name the scene file and the frames; a default is the build's. */
	uint64_t h = FNV_START;
	for (char *line = text; line && *line;) {
		char *eol = strchr(line, '\n');
		size_t n = eol ? (size_t)(eol - line) : strlen(line);
		int skip = line[0] == '#';
		for (size_t i = 0; !skip && i < sizeof(resumable_keys) / sizeof(resumable_keys[0]);
		     i++) {
			size_t k = strlen(resumable_keys[i]);
			skip = n > k + 2 && !strncmp(line, resumable_keys[i], k) &&
			       !strncmp(line + k, " = ", 3);
		}
		if (!skip) {
			char *def = strstr(line, " (default ");
			size_t m = def && def < line + n ? (size_t)(def - line) : n;
			h = fnv(h, line, m);
			h = fnv(h, "\n", 1);
		}
		line = eol ? eol + 1 : NULL;
	}
	free(text);
	return h;
}

/* ---- the run's section ---- */

_Static_assert(sizeof(struct thaw_thermal_totals) == 104,
	       "struct thaw_thermal_totals changed: save the new field in the SIM section");

static void sim_write(const struct run_sim *m, const struct thaw_run_report *rep,
		      struct thaw_state_out *o)
{
	const struct thaw_thermal_totals *t = &m->totals;
	thaw_state_put_u32(o, m->tp.first_step);
	thaw_state_put_f64(o, t->heat_in_air);
	thaw_state_put_u32(o, t->removed);
	thaw_state_put_f64(o, t->water_released);
	thaw_state_put_f64(o, t->heat_in_photons);
	thaw_state_put_f64(o, t->photon_emitted);
	thaw_state_put_f64(o, t->heat_taken);
	thaw_state_put_f64(o, t->heat_residual);
	thaw_state_put_u64(o, t->photons_emitted);
	thaw_state_put_u64(o, t->photons_absorbed);
	thaw_state_put_u64(o, t->steps);
	thaw_state_put_u64(o, t->substeps);
	thaw_state_put_u32(o, t->ran_mask);
	thaw_state_put_f64(o, t->dt_limit);
	thaw_state_put_u32(o, m->ws.particles);
	thaw_state_put_u32(o, rep->triangles_first);
}

static void sim_read(struct thaw_state_in *in, struct thaw_state_sim *s)
{
	s->first_step = thaw_state_get_u32(in);
	s->heat_in_air = thaw_state_get_f64(in);
	s->removed = thaw_state_get_u32(in);
	s->water_released = thaw_state_get_f64(in);
	s->heat_in_photons = thaw_state_get_f64(in);
	s->photon_emitted = thaw_state_get_f64(in);
	s->heat_taken = thaw_state_get_f64(in);
	s->heat_residual = thaw_state_get_f64(in);
	s->photons_emitted = thaw_state_get_u64(in);
	s->photons_absorbed = thaw_state_get_u64(in);
	s->steps = thaw_state_get_u64(in);
	s->substeps = thaw_state_get_u64(in);
	s->ran_mask = thaw_state_get_u32(in);
	s->dt_limit = thaw_state_get_f64(in);
	s->water_particles = thaw_state_get_u32(in);
	s->triangles_first = thaw_state_get_u32(in);
}

/* ---- reading ---- */

void thaw_state_free(struct thaw_state *st)
{
	if (!st)
		return;
	thaw_thermal_state_free(&st->ice);
	thaw_water_state_free(&st->water);
	free(st);
}

/* A malformed file: THAW_ERR_SYNTAX naming it. */
static enum thaw_status refuse(struct thaw_error *err, const char *name, const char *fmt, ...)
	__attribute__((format(printf, 3, 4)));

static enum thaw_status refuse(struct thaw_error *err, const char *name, const char *fmt, ...)
{
	char msg[400];
	va_list ap;
	va_start(ap, fmt);
	vsnprintf(msg, sizeof(msg), fmt, ap);
	va_end(ap);
	return thaw_error_set(err, THAW_ERR_SYNTAX, name, 0, 0, NULL, "%s", msg);
}

typedef unsigned long long ull;

static uint32_t le32(const uint8_t *p)
{
	return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

static uint64_t le64(const uint8_t *p)
{
	return (uint64_t)le32(p) | (uint64_t)le32(p + 4) << 32;
}

/* The sections, each once: SIM and ICE always, WAT1 with water. */
static enum thaw_status read_sections(struct thaw_state *st, const uint8_t *p, size_t n,
				      uint32_t count, const char *name, struct thaw_error *err)
{
	struct thaw_state_in in = {.data = p, .len = n};
	int seen_sim = 0, seen_ice = 0;
	enum thaw_status rc;
	for (uint32_t i = 0; i < count; i++) {
		uint32_t tag = thaw_state_get_u32(&in), zero = thaw_state_get_u32(&in);
		uint64_t bytes = thaw_state_get_u64(&in);
		if (in.truncated || zero || !thaw_state_fits(&in, bytes, 1))
			return refuse(err, name, "corrupted state: section %u of %u is cut short",
				      i + 1, count);
		struct thaw_state_in body = {.data = p + in.off, .len = (size_t)bytes};
		in.off += (size_t)bytes;
		rc = THAW_OK;
		if (tag == THAW_STATE_TAG_SIM && !seen_sim++) {
			sim_read(&body, &st->sim);
			if (body.truncated)
				rc = refuse(err, name,
					    "corrupted state: the run's section is cut short");
		} else if (tag == THAW_STATE_TAG_ICE && !seen_ice++) {
			rc = thaw_thermal_state_read(&body, &st->ice, name, err);
		} else if (tag == THAW_STATE_TAG_WATER && !st->has_water++) {
			rc = thaw_water_state_read(&body, &st->water, name, err);
		} else {
			return refuse(err, name,
				      "corrupted state: section %u (tag 0x%08x) is unknown or "
				      "repeated",
				      i + 1, tag);
		}
		if (rc)
			return rc;
		if (body.off != body.len)
			return refuse(err, name,
				      "corrupted state: section %u has %llu bytes past its end",
				      i + 1, (ull)(body.len - body.off));
	}
	if (!seen_sim || !seen_ice)
		return refuse(err, name,
			      "corrupted state: the run's or the ice's section is missing");
	if (in.off != in.len)
		return refuse(err, name, "corrupted state: %llu bytes after the last section",
			      (ull)(in.len - in.off));
	if (st->has_water && st->water.ice_count && st->water.ice_count != st->ice.count)
		return refuse(err, name, "corrupted state: %u water ice slots for %u ice particles",
			      st->water.ice_count, st->ice.count);
	return THAW_OK;
}

enum thaw_status thaw_state_read_mem(const void *data, size_t size, const char *name,
				     unsigned flags, struct thaw_state **out,
				     struct thaw_error *err)
{
	const uint8_t *p = data;
	*out = NULL;
	if (size < 8 || memcmp(p, THAW_STATE_MAGIC, 8))
		return refuse(err, name, "not a thaw state file");
	if (size < THAW_STATE_HEADER)
		return refuse(err, name, "truncated state: %llu bytes, shorter than its header",
			      (ull)size);
	uint32_t version = le32(p + 8);
	if (version != THAW_STATE_VERSION)
		return refuse(err, name, "state format version %u; this build reads version %u",
			      version, THAW_STATE_VERSION);
	if (le32(p + 12) != THAW_STATE_HEADER || le32(p + 56) != 0)
		return refuse(err, name, "corrupted state: a header of %u bytes, not %u",
			      le32(p + 12), THAW_STATE_HEADER);
	if (!(flags & THAW_STATE_NO_CHECKSUM) && crc32_of(p, 60) != le32(p + 60))
		return refuse(err, name, "corrupted state: the header's checksum is %08x, not %08x",
			      crc32_of(p, 60), le32(p + 60));
	uint64_t layout = le64(p + 16);
	if (layout != thaw_state_layout_hash())
		return refuse(err, name,
			      "written by another build of thaw (state layout %016llx; this "
			      "build's is %016llx)",
			      (ull)layout, (ull)thaw_state_layout_hash());
	uint64_t payload = le64(p + 40);
	if (payload > THAW_STATE_MAX_BYTES || size - THAW_STATE_HEADER < payload)
		return refuse(err, name, "truncated state: %llu bytes, its header says %llu",
			      (ull)size, (ull)(THAW_STATE_HEADER + payload));
	if (size - THAW_STATE_HEADER > payload)
		return refuse(err, name, "corrupted state: %llu bytes, its header says %llu",
			      (ull)size, (ull)(THAW_STATE_HEADER + payload));
	const uint8_t *body = p + THAW_STATE_HEADER;
	uint32_t crc = crc32_of(body, (size_t)payload);
	if (!(flags & THAW_STATE_NO_CHECKSUM) && crc != le32(p + 48))
		return refuse(err, name, "corrupted state: the checksum is %08x, not %08x", crc,
			      le32(p + 48));
	uint32_t physics = le32(p + 36);
	if (physics > 1)
		return refuse(err, name, "corrupted state: physics %u is neither 0 nor 1", physics);
	struct thaw_state *st = calloc(1, sizeof(*st));
	if (!st)
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
	st->version = version;
	st->layout_hash = layout;
	st->settings_hash = le64(p + 24);
	st->frames = le32(p + 32);
	st->physics = physics;
	enum thaw_status rc = read_sections(st, body, (size_t)payload, le32(p + 52), name, err);
	if (!rc && st->frames > 1 && st->sim.first_step < st->frames - 1)
		rc = refuse(err, name, "corrupted state: %u frames after %u time steps", st->frames,
			    st->sim.first_step);
	if (rc) {
		thaw_state_free(st);
		return rc;
	}
	*out = st;
	return THAW_OK;
}

enum thaw_status thaw_state_read_file(const char *path, struct thaw_state **out,
				      struct thaw_error *err)
{
	size_t len = 0;
	*out = NULL;
	char *data = thaw_read_file(path, &len);
	if (!data)
		return thaw_error_set(err, THAW_ERR_IO, path, 0, 0, NULL, "cannot read: %s",
				      strerror(errno));
	enum thaw_status rc = thaw_state_read_mem(data, len, path, 0, out, err);
	free(data);
	return rc;
}

/* ---- the run's side ---- */

static void state_path(const struct thaw_scene *s, char *buf, size_t size)
{
	snprintf(buf, size, "%s/%s", s->output.dir, THAW_STATE_FILE);
}

static uint32_t physics_code(const struct run_physics *p)
{
	return !strcmp(p->name, "OpenCL");
}

enum thaw_status run_state_load(struct run *r, struct thaw_error *err)
{
	const struct thaw_scene *s = r->scene;
	char path[1200];
	if (!s->output.resume)
		return THAW_OK;
	state_path(s, path, sizeof(path));
	if (access(path, F_OK) != 0 && (errno == ENOENT || errno == ENOTDIR))
		return THAW_OK; /* nothing to resume: the run starts at frame 0 */
	struct thaw_state *st = NULL;
	enum thaw_status rc = thaw_state_read_file(path, &st, err);
	if (rc)
		return rc;
	uint64_t want = run_settings_hash(s);
	if (st->settings_hash != want)
		rc = thaw_error_set(err, THAW_ERR_RANGE, path, 0, 0, NULL,
				    "written for another scene or other settings (settings hash "
				    "%016llx; this scene's is %016llx): --force without --resume "
				    "starts afresh",
				    (unsigned long long)st->settings_hash,
				    (unsigned long long)want);
	else if (st->has_water != (s->water.enabled != 0))
		rc = thaw_error_set(err, THAW_ERR_SYNTAX, path, 0, 0, NULL,
				    "corrupted state: water %s in the state, %s in the scene",
				    st->has_water ? "on" : "off", s->water.enabled ? "on" : "off");
	else if ((int64_t)st->frames > s->simulation.frames)
		rc = thaw_error_set(err, THAW_ERR_RANGE, s->path, 0, 0, "simulation.frames",
				    "the state in '%.400s' follows %u frames: a resume needs at "
				    "least as many, not %d",
				    path, st->frames, s->simulation.frames);
	else if (st->sim.first_step !=
		 (st->frames ? (uint64_t)(st->frames - 1) * s->simulation.steps_per_frame : 0))
		rc = thaw_error_set(err, THAW_ERR_SYNTAX, path, 0, 0, NULL,
				    "corrupted state: %u time steps after %u frames of %d steps",
				    st->sim.first_step, st->frames, s->simulation.steps_per_frame);
	/* the stats it continues, counted now: a resume writes nothing before
	 * every check has passed */
	char stats[1200];
	snprintf(stats, sizeof(stats), "%s/stats.jsonl", s->output.dir);
	int lines = !rc && s->output.write_stats ? thaw_stats_lines(s->output.dir, st->frames)
						 : (int)st->frames;
	if (!rc && lines < (int)st->frames)
		rc = thaw_error_set(err, THAW_ERR_IO, stats, 0, 0, NULL,
				    "%s: %s follows %u frames, this holds %d whole lines",
				    lines < 0 ? "cannot be read" : "cut short", THAW_STATE_FILE,
				    st->frames, lines < 0 ? 0 : lines);
	if (rc) {
		thaw_state_free(st);
		return rc;
	}
	r->state = st;
	return THAW_OK;
}

enum thaw_status run_state_apply(struct run *r, struct thaw_error *err)
{
	char path[1200];
	state_path(r->scene, path, sizeof(path));
	enum thaw_status rc = thaw_thermal_state_apply(&r->state->ice, r->ice, path, err);
	if (!rc && r->water)
		rc = thaw_water_state_apply(&r->state->water, r->water, path, err);
	return rc;
}

/* Whether name is a frame's file (run_frame_file: the PNG and the
 * exports) of frame frames or later, or one of the temporaries (a frame
 * file's .tmp, state.thaw.tmp) that a run killed on a file system without
 * O_TMPFILE can leave. */
static int stale(const char *name, const char *prefix, uint32_t frames)
{
	uint32_t frame;
	int tmp;
	if (!strcmp(name, THAW_STATE_FILE ".tmp"))
		return 1;
	return run_frame_file(name, prefix, &frame, &tmp) && (tmp || frame >= frames);
}

enum thaw_status run_state_resume(struct run *r, struct run_sim *m, struct thaw_run_report *rep,
				  struct thaw_error *err)
{
	const struct thaw_scene *s = r->scene;
	const struct thaw_state *st = r->state;
	char path[1200];
	state_path(s, path, sizeof(path));
	uint32_t here = physics_code(r->physics);
	if (st->physics != here)
		return thaw_error_set(err, THAW_ERR_RANGE, path, 0, 0, NULL,
				      "written by the %s physics, this run's is %s: resume with "
				      "--device %s (frames are identical per device only)",
				      st->physics ? "OpenCL" : "C", r->physics->name,
				      st->physics ? "cl" : "ref");
	const struct thaw_state_sim *q = &st->sim;
	m->tp.first_step = q->first_step;
	m->totals = (struct thaw_thermal_totals){
		.heat_in_air = q->heat_in_air,
		.removed = q->removed,
		.water_released = q->water_released,
		.heat_in_photons = q->heat_in_photons,
		.photon_emitted = q->photon_emitted,
		.heat_taken = q->heat_taken,
		.heat_residual = q->heat_residual,
		.photons_emitted = q->photons_emitted,
		.photons_absorbed = q->photons_absorbed,
		.steps = q->steps,
		.substeps = q->substeps,
		.ran_mask = q->ran_mask,
		.dt_limit = q->dt_limit,
	};
	m->ws = (struct thaw_water_stats){.particles = q->water_particles};
	rep->triangles_first = q->triangles_first;
	rep->first_frame = (int)st->frames;
	rep->particles_final = st->ice.alive_count;
	rep->water_particles_last = q->water_particles;
	/* The frames after the state are drawn again; a kill between their
	 * removal and their new PNGs leaves fewer frames, never others. */
	DIR *d = opendir(s->output.dir);
	if (!d)
		return thaw_error_set(err, THAW_ERR_IO, s->path, 0, 0, "output.dir",
				      "cannot read folder '%.400s': %s", s->output.dir,
				      strerror(errno));
	for (struct dirent *e; (e = readdir(d));) {
		if (!stale(e->d_name, s->output.prefix, st->frames))
			continue;
		char name[1400];
		snprintf(name, sizeof(name), "%s/%s", s->output.dir, e->d_name);
		if (unlink(name) != 0 && errno != ENOENT) {
			closedir(d);
			return thaw_error_set(err, THAW_ERR_WRITE, name, 0, 0, NULL,
					      "cannot remove: %s", strerror(errno));
		}
	}
	closedir(d);
	thaw_log_info("resuming at frame %u from %s", st->frames, path);
	return THAW_OK;
}

static size_t section_begin(struct thaw_state_out *o, uint32_t tag)
{
	thaw_state_put_u32(o, tag);
	thaw_state_put_u32(o, 0);
	size_t at = o->len;
	thaw_state_put_u64(o, 0);
	return at;
}

static void patch(struct thaw_state_out *o, size_t at, const void *bytes, size_t n)
{
	if (!o->failed)
		memcpy(o->data + at, bytes, n);
}

static void patch_u32(struct thaw_state_out *o, size_t at, uint32_t v)
{
	uint8_t b[4] = {(uint8_t)v, (uint8_t)(v >> 8), (uint8_t)(v >> 16), (uint8_t)(v >> 24)};
	patch(o, at, b, 4);
}

static void patch_u64(struct thaw_state_out *o, size_t at, uint64_t v)
{
	patch_u32(o, at, (uint32_t)v);
	patch_u32(o, at + 4, (uint32_t)(v >> 32));
}

static void section_end(struct thaw_state_out *o, size_t at)
{
	patch_u64(o, at, (uint64_t)(o->len - at - 8));
}

enum thaw_status run_state_save(struct run *r, const struct run_sim *m,
				const struct thaw_run_report *rep, int frames,
				struct thaw_error *err)
{
	const struct thaw_scene *s = r->scene;
	enum thaw_status rc = r->physics->sync_host(r, err);
	if (rc)
		return rc;
	struct thaw_state_out *o = &r->state_out;
	o->len = 0;
	o->failed = 0;
	static const uint8_t zero[THAW_STATE_HEADER];
	thaw_state_put(o, zero, sizeof(zero));
	uint32_t sections = 0;
	size_t at = section_begin(o, THAW_STATE_TAG_SIM);
	sim_write(m, rep, o);
	section_end(o, at);
	sections++;
	at = section_begin(o, THAW_STATE_TAG_ICE);
	thaw_thermal_state_write(r->ice, o);
	section_end(o, at);
	sections++;
	if (r->water) {
		at = section_begin(o, THAW_STATE_TAG_WATER);
		thaw_water_state_write(r->water, o);
		section_end(o, at);
		sections++;
	}
	if (o->failed)
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
	size_t payload = o->len - THAW_STATE_HEADER;
	patch(o, 0, THAW_STATE_MAGIC, 8);
	patch_u32(o, 8, THAW_STATE_VERSION);
	patch_u32(o, 12, THAW_STATE_HEADER);
	patch_u64(o, 16, thaw_state_layout_hash());
	patch_u64(o, 24, run_settings_hash(s));
	patch_u32(o, 32, (uint32_t)frames);
	patch_u32(o, 36, physics_code(r->physics));
	patch_u64(o, 40, payload);
	patch_u32(o, 48, crc32_of(o->data + THAW_STATE_HEADER, payload));
	patch_u32(o, 52, sections);
	patch_u32(o, 60, crc32_of(o->data, 60));
	char path[1200];
	state_path(s, path, sizeof(path));
	return thaw_image_write_file(path, o->data, o->len, err);
}
