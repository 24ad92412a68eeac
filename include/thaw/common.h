/*
 * thaw/common.h — status codes, error reports, logging and timers shared by
 * every stage.
 *
 *   struct thaw_error err = {0};
 *   if (thaw_scene_load(path, &scene, &err) != THAW_OK) {
 *           thaw_error_print(&err, stderr);          // one line
 *           return thaw_status_exit_code(err.code);  // 2 bad input, 3 device
 *   }
 *
 * A function that can fail returns enum thaw_status and, when given a
 * non-NULL struct thaw_error, fills it in.  There is no global last error.
 */
#ifndef THAW_COMMON_H
#define THAW_COMMON_H

#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

/* X(name, exit code, description): one list, so enum and table agree. */
#define THAW_STATUS_LIST(X)                                                                        \
	X(THAW_OK, 0, "ok")                                                                        \
	X(THAW_ERR_SYNTAX, 2, "syntax error")                                                      \
	X(THAW_ERR_KEY, 2, "unknown key")                                                          \
	X(THAW_ERR_TYPE, 2, "wrong type")                                                          \
	X(THAW_ERR_RANGE, 2, "value out of range")                                                 \
	X(THAW_ERR_USAGE, 2, "bad command line")                                                   \
	X(THAW_ERR_IO, 2, "cannot open or create file")                                            \
	X(THAW_ERR_WRITE, 3, "cannot write output")                                                \
	X(THAW_ERR_MODEL, 2, "unusable model")                                                     \
	X(THAW_ERR_NOMEM, 3, "out of memory")                                                      \
	X(THAW_ERR_NO_DEVICE, 3, "no usable device")                                               \
	X(THAW_ERR_DEVICE, 3, "device failure")                                                    \
	X(THAW_ERR_BUILD, 3, "kernel or shader build failed")                                      \
	X(THAW_ERR_INTERNAL, 3, "internal error")

enum thaw_status {
#define THAW_X_ENUM(name, code, text) name,
	THAW_STATUS_LIST(THAW_X_ENUM)
#undef THAW_X_ENUM
		THAW_STATUS_COUNT
};

/** Human-readable description of a status; never NULL. */
const char *thaw_status_str(enum thaw_status s);
/** Process exit code for a status: 0 ok, 2 bad input, 3 device/runtime. */
int thaw_status_exit_code(enum thaw_status s);

/*
 * Where and what.  file is the scene/model path (may be empty), line and
 * column are 1-based (0 = unknown), key is a scene key path such as
 * "ice[0].model" (may be empty).
 */
struct thaw_error {
	enum thaw_status code;
	int line, column;
	char file[512];
	char key[256];
	char message[768];
};

/**
 * Fill err (if non-NULL) and return code.  file/key may be NULL.
 * Usage: return thaw_error_set(err, THAW_ERR_RANGE, path, 0, 0, "render.width",
 *                              "must be in [1, 16384], got %d", w);
 */
enum thaw_status thaw_error_set(struct thaw_error *err, enum thaw_status code, const char *file,
				int line, int column, const char *key, const char *fmt, ...)
	__attribute__((format(printf, 7, 8)));

/**
 * Write err as one line: "file:line:col: message", "file: key: message" or
 * "thaw: message", followed by a newline.
 */
void thaw_error_print(const struct thaw_error *err, FILE *f);
/** Same text as thaw_error_print into buf (no newline). */
void thaw_error_format(const struct thaw_error *err, char *buf, size_t size);

/* Logging: 0 = quiet (errors only), 1 = normal, 2 = verbose. */
enum thaw_log_level { THAW_LOG_QUIET = 0, THAW_LOG_NORMAL = 1, THAW_LOG_VERBOSE = 2 };
void thaw_log_set_level(enum thaw_log_level level);
/** Informational line to stderr when level >= THAW_LOG_NORMAL. */
void thaw_log_info(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
/** Detail line to stderr when level >= THAW_LOG_VERBOSE. */
void thaw_log_verbose(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
/** Warning to stderr unless quiet. */
void thaw_log_warn(const char *fmt, ...) __attribute__((format(printf, 1, 2)));

/** Monotonic clock in milliseconds. */
double thaw_now_ms(void);

/** Read a whole file; returns a NUL-terminated malloc'd buffer or NULL. */
char *thaw_read_file(const char *path, size_t *len_out);

/* Physical constants (SI). */
#define THAW_STEFAN_BOLTZMANN 5.670374419e-8 /* W/(m^2 K^4), CODATA 2018 */
#define THAW_KELVIN_0C	      273.15	     /* K at 0 °C */
#define THAW_GRAVITY	      9.81	     /* m/s^2 */
/* kg/m^3, liquid water at 0 °C.  V_d, the water-equivalent volume of an ice
 * particle, is its mass / THAW_WATER_DENSITY (docs/thermal.md says why). */
#define THAW_WATER_DENSITY 999.84

#endif
