#include "stats.h"

#include <errno.h>
#include <json-c/json.h>
#include <limits.h>
#include <stdlib.h>
#include <string.h>

#include "thaw/image.h"
#include "thaw/pipeline.h"
#include "thaw/thermal.h"

/* The lines go to memory; thaw_stats_close writes the file in one go with
 * thaw_write_file_atomic (a temporary name, then renamed into place). */
struct thaw_stats {
	FILE *f; /* open_memstream over buf */
	char *buf;
	size_t len;
	char path[PATH_MAX];
};

enum thaw_status thaw_stats_open(struct thaw_stats **out, const char *dir, struct thaw_error *err)
{
	struct thaw_stats *s = calloc(1, sizeof(*s));
	if (!s)
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
	snprintf(s->path, sizeof(s->path), "%s/stats.jsonl", dir);
	s->f = open_memstream(&s->buf, &s->len);
	if (!s->f) {
		free(s);
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
	}
	*out = s;
	return THAW_OK;
}

enum thaw_status thaw_stats_write(struct thaw_stats *s, const struct thaw_stats_frame *f,
				  struct thaw_error *err)
{
	json_object *o = json_object_new_object();
	json_object_object_add(o, "frame", json_object_new_int(f->frame));
	json_object_object_add(o, "sim_time_s", json_object_new_double(f->sim_time));
	json_object_object_add(o, "particles", json_object_new_int64(f->particles));
	json_object_object_add(o, "triangles", json_object_new_int64(f->triangles));
	json_object_object_add(o, "water_particles", json_object_new_int64(f->water_particles));
	json_object_object_add(o, "heat_in_air_J", json_object_new_double(f->heat_in_air));
	json_object_object_add(o, "heat_in_photons_J", json_object_new_double(f->heat_in_photons));
	json_object_object_add(o, "sph_substeps", json_object_new_int(f->sph_substeps));
	json_object_object_add(o, "sph_time_s", json_object_new_double(f->sph_time));
	json_object_object_add(o, "sph_ms", json_object_new_double(f->sph_ms));
	json_object_object_add(o, "water_coasted", json_object_new_int64(f->coasted));
	/* Which models ran: a scene only pays for what it needs. */
	static const struct {
		uint32_t bit;
		const char *name;
	} terms[] = {
		{THAW_THERMAL_RAN_AIR, "thermal.air"},
		{THAW_THERMAL_RAN_CONDUCTION, "thermal.conduction"},
		{THAW_THERMAL_RAN_PHOTONS, "thermal.photons"},
	};
	json_object *ran = json_object_new_array();
	for (size_t i = 0; i < sizeof(terms) / sizeof(terms[0]); i++)
		if (f->thermal_ran & terms[i].bit)
			json_object_array_add(ran, json_object_new_string(terms[i].name));
	if (f->water_ran)
		json_object_array_add(ran, json_object_new_string("water"));
	json_object_array_add(ran, json_object_new_string("surface"));
	json_object_array_add(ran, json_object_new_string("bvh"));
	json_object_array_add(ran, json_object_new_string("trace"));
	json_object_object_add(o, "ran", ran);
	json_object *ms = json_object_new_object();
	for (int k = 0; k < THAW_STAGE_COUNT; k++)
		json_object_object_add(ms, thaw_stage_name(k), json_object_new_double(f->ms[k]));
	json_object_object_add(o, "ms", ms);
	int bad = fprintf(s->f, "%s\n", json_object_to_json_string_ext(o, JSON_C_TO_STRING_PLAIN)) <
		  0;
	json_object_put(o);
	if (bad)
		return thaw_error_set(err, THAW_ERR_WRITE, s->path, 0, 0, NULL, "write failed: %s",
				      strerror(errno));
	return THAW_OK;
}

enum thaw_status thaw_stats_close(struct thaw_stats *s, struct thaw_error *err)
{
	int bad = ferror(s->f);
	bad |= fclose(s->f) != 0; /* sets buf and len */
	enum thaw_status st = bad ? thaw_error_set(err, THAW_ERR_WRITE, s->path, 0, 0, NULL,
						   "cannot write: %s", strerror(errno))
				  : thaw_write_file_atomic(s->path, s->buf, s->len, err);
	free(s->buf);
	free(s);
	return st;
}

void thaw_stats_abort(struct thaw_stats *s)
{
	if (!s)
		return;
	fclose(s->f);
	free(s->buf);
	free(s);
}
