#include "thaw/common.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static const struct {
	const char *text;
	int exit_code;
} status_table[] = {
#define THAW_X_TABLE(name, code, text) {text, code},
	THAW_STATUS_LIST(THAW_X_TABLE)
#undef THAW_X_TABLE
};

const char *thaw_status_str(enum thaw_status s)
{
	if ((unsigned)s >= THAW_STATUS_COUNT)
		return "unknown status";
	return status_table[s].text;
}

int thaw_status_exit_code(enum thaw_status s)
{
	if ((unsigned)s >= THAW_STATUS_COUNT)
		return 3;
	return status_table[s].exit_code;
}

/* buf (size bytes) with each control byte written as "\n", "\t", "\r" or
 * "\xHH", so that a file name, a key or a library's message holding one
 * cannot break the line; cut short, at a whole escape, when that does not
 * fit.  The scene's own escaping (scene.c) writes the same text, so text
 * escaped there passes here unchanged. */
static void escape_controls(char *buf, size_t size)
{
	const unsigned char *p = (const unsigned char *)buf;
	while (*p >= 0x20 && *p != 0x7f)
		p++;
	if (!*p)
		return;
	size_t n = strlen(buf);
	char *in = malloc(n + 1);
	if (!in) {
		for (char *q = buf; *q; q++)
			if ((unsigned char)*q < 0x20 || *q == 0x7f)
				*q = '?';
		return;
	}
	memcpy(in, buf, n + 1);
	size_t o = 0;
	for (p = (const unsigned char *)in; *p; p++) {
		char e[5] = {(char)*p, '\0'};
		if (*p == '\n' || *p == '\t' || *p == '\r')
			snprintf(e, sizeof(e), "\\%c", *p == '\n' ? 'n' : *p == '\t' ? 't' : 'r');
		else if (*p < 0x20 || *p == 0x7f)
			snprintf(e, sizeof(e), "\\x%02x", *p);
		size_t k = strlen(e);
		if (o + k >= size)
			break;
		memcpy(buf + o, e, k);
		o += k;
	}
	buf[o] = '\0';
	free(in);
}

enum thaw_status thaw_error_set(struct thaw_error *err, enum thaw_status code, const char *file,
				int line, int column, const char *key, const char *fmt, ...)
{
	if (!err)
		return code;
	memset(err, 0, sizeof(*err));
	err->code = code;
	err->line = line;
	err->column = column;
	if (file)
		snprintf(err->file, sizeof(err->file), "%s", file);
	if (key)
		snprintf(err->key, sizeof(err->key), "%s", key);
	va_list ap;
	va_start(ap, fmt);
	vsnprintf(err->message, sizeof(err->message), fmt, ap);
	va_end(ap);
	/* One line, always: a library's message (assimp's, a driver's) may
	 * hold newlines, and is printed on its own by the warnings. */
	escape_controls(err->message, sizeof(err->message));
	return code;
}

/* The line, as its fields hold it. */
static void format_raw(const struct thaw_error *err, char *buf, size_t size)
{
	const char *msg = err->message[0] ? err->message : thaw_status_str(err->code);
	if (err->file[0] && err->line > 0)
		snprintf(buf, size, "%s:%d:%d: %s", err->file, err->line,
			 err->column > 0 ? err->column : 1, msg);
	else if (err->file[0] && err->key[0])
		snprintf(buf, size, "%s: %s: %s", err->file, err->key, msg);
	else if (err->file[0])
		snprintf(buf, size, "%s: %s", err->file, msg);
	else if (err->key[0])
		snprintf(buf, size, "thaw: %s: %s", err->key, msg);
	else
		snprintf(buf, size, "thaw: %s", msg);
}

void thaw_error_format(const struct thaw_error *err, char *buf, size_t size)
{
	if (!err || !size)
		return;
	format_raw(err, buf, size);
	escape_controls(buf, size);
}

void thaw_error_print(const struct thaw_error *err, FILE *f)
{
	char buf[2048];
	thaw_error_format(err, buf, sizeof(buf));
	fprintf(f, "%s\n", buf);
}

static enum thaw_log_level log_level = THAW_LOG_NORMAL;

void thaw_log_set_level(enum thaw_log_level level)
{
	log_level = level;
}

static void vlog(const char *prefix, const char *fmt, va_list ap)
{
	fputs(prefix, stderr);
	vfprintf(stderr, fmt, ap);
	fputc('\n', stderr);
}

void thaw_log_info(const char *fmt, ...)
{
	if (log_level < THAW_LOG_NORMAL)
		return;
	va_list ap;
	va_start(ap, fmt);
	vlog("thaw: ", fmt, ap);
	va_end(ap);
}

void thaw_log_verbose(const char *fmt, ...)
{
	if (log_level < THAW_LOG_VERBOSE)
		return;
	va_list ap;
	va_start(ap, fmt);
	vlog("thaw: ", fmt, ap);
	va_end(ap);
}

void thaw_log_warn(const char *fmt, ...)
{
	if (log_level < THAW_LOG_NORMAL)
		return;
	va_list ap;
	va_start(ap, fmt);
	vlog("thaw: warning: ", fmt, ap);
	va_end(ap);
}

double thaw_now_ms(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

char *thaw_read_file(const char *path, size_t *len_out)
{
	FILE *f = fopen(path, "rb");
	if (!f)
		return NULL;
	char *buf = NULL;
	size_t len = 0, cap = 0;
	for (;;) {
		if (len + 4096 + 1 > cap) {
			size_t ncap = cap ? cap * 2 : 65536;
			char *nb = realloc(buf, ncap);
			if (!nb) {
				free(buf);
				fclose(f);
				return NULL;
			}
			buf = nb;
			cap = ncap;
		}
		size_t n = fread(buf + len, 1, cap - len - 1, f);
		len += n;
		if (n == 0)
			break;
	}
	int bad = ferror(f);
	fclose(f);
	if (bad) {
		free(buf);
		return NULL;
	}
	buf[len] = '\0';
	if (len_out)
		*len_out = len;
	return buf;
}
