#include "stats.h"

#include <errno.h>
#include <fcntl.h>
#include <json-c/json.h>
#include <limits.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "thaw/image.h"
#include "thaw/pipeline.h"
#include "thaw/thermal.h"

/* One line a frame, appended with one write(2) and fsync'd before the
 * next frame starts, so after a kill the file holds whole lines, one per
 * frame whose PNG is in place (draw writes the PNG first). */
struct thaw_stats {
	int fd;
	off_t end; /* bytes of whole lines: a failed write is cut back to it */
	char path[PATH_MAX];
};

enum thaw_status thaw_stats_open(struct thaw_stats **out, const char *dir, struct thaw_error *err)
{
	struct thaw_stats *s = calloc(1, sizeof(*s));
	if (!s)
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
	snprintf(s->path, sizeof(s->path), "%s/stats.jsonl", dir);
	s->fd = open(s->path, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
	if (s->fd < 0) {
		enum thaw_status st = thaw_error_set(err, THAW_ERR_WRITE, s->path, 0, 0, NULL,
						     "cannot create: %s", strerror(errno));
		free(s);
		return st;
	}
	*out = s;
	return THAW_OK;
}

/* The offset after line `want` of fd (read from its start), or after the
 * last whole line; *lines gets how many it found. */
static off_t line_end(int fd, int want, int *lines)
{
	char buf[65536];
	off_t at = 0, end = 0;
	*lines = 0;
	while (*lines < want) {
		ssize_t n = read(fd, buf, sizeof(buf));
		if (n < 0 && errno == EINTR)
			continue;
		if (n <= 0)
			break;
		for (ssize_t i = 0; i < n && *lines < want; i++)
			if (buf[i] == '\n') {
				++*lines;
				end = at + i + 1;
			}
		at += n;
	}
	return end;
}

int thaw_stats_lines(const char *dir, int want)
{
	char path[PATH_MAX];
	snprintf(path, sizeof(path), "%s/stats.jsonl", dir);
	int fd = open(path, O_RDONLY | O_CLOEXEC), lines = -1;
	if (fd >= 0) {
		line_end(fd, want, &lines);
		close(fd);
	}
	return lines;
}

enum thaw_status thaw_stats_resume(struct thaw_stats **out, const char *dir, int keep,
				   struct thaw_error *err)
{
	struct thaw_stats *s = calloc(1, sizeof(*s));
	if (!s)
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
	snprintf(s->path, sizeof(s->path), "%s/stats.jsonl", dir);
	enum thaw_status st = THAW_OK;
	s->fd = open(s->path, O_RDWR | O_CLOEXEC);
	if (s->fd < 0) {
		st = thaw_error_set(err, THAW_ERR_IO, s->path, 0, 0, NULL,
				    "cannot open to resume: %s", strerror(errno));
		free(s);
		return st;
	}
	/* The end of line `keep`: the lines after it are frames drawn after
	 * the state, which the resume draws again. */
	int lines = 0;
	s->end = line_end(s->fd, keep, &lines);
	if (lines < keep)
		st = thaw_error_set(err, THAW_ERR_IO, s->path, 0, 0, NULL,
				    "holds %d whole lines, the state needs %d", lines, keep);
	else if (ftruncate(s->fd, s->end) != 0 || lseek(s->fd, s->end, SEEK_SET) < 0 ||
		 fsync(s->fd) != 0)
		st = thaw_error_set(err, THAW_ERR_WRITE, s->path, 0, 0, NULL,
				    "cannot cut back to frame %d: %s", keep - 1, strerror(errno));
	if (st) {
		close(s->fd);
		free(s);
		return st;
	}
	*out = s;
	return THAW_OK;
}

/* The whole line, or the file cut back to its last whole line. */
static int append_line(struct thaw_stats *s, const char *text, size_t len)
{
	size_t done = 0;
	while (done < len) {
		ssize_t n = write(s->fd, text + done, len - done);
		if (n < 0 && errno == EINTR)
			continue;
		if (n <= 0) {
			int e = n < 0 ? errno : ENOSPC;
			if (ftruncate(s->fd, s->end) == 0)
				lseek(s->fd, s->end, SEEK_SET);
			errno = e;
			return -1;
		}
		done += (size_t)n;
	}
	if (fsync(s->fd) != 0)
		return -1;
	s->end += (off_t)len;
	return 0;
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
	size_t len = 0;
	const char *text = json_object_to_json_string_length(o, JSON_C_TO_STRING_PLAIN, &len);
	char *line = malloc(len + 1);
	int bad = !line;
	if (line) {
		memcpy(line, text, len);
		line[len] = '\n';
		bad = append_line(s, line, len + 1) != 0;
		free(line);
	}
	json_object_put(o);
	if (bad)
		return thaw_error_set(err, THAW_ERR_WRITE, s->path, 0, 0, NULL, "write failed: %s",
				      strerror(errno));
	return THAW_OK;
}

enum thaw_status thaw_stats_close(struct thaw_stats *s, struct thaw_error *err)
{
	enum thaw_status st = THAW_OK;
	if (close(s->fd) != 0)
		st = thaw_error_set(err, THAW_ERR_WRITE, s->path, 0, 0, NULL, "cannot write: %s",
				    strerror(errno));
	free(s);
	return st;
}

void thaw_stats_abort(struct thaw_stats *s)
{
	if (!s)
		return;
	close(s->fd); /* the finished frames' lines stay, as their PNGs do */
	free(s);
}
