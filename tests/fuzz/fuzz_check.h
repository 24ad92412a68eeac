/*
 * What every fuzz entry checks besides "no crash, no sanitizer report": a
 * failure comes back as the status it returned, in range, with a one-line
 * message (README: "Every error is one line").  A broken promise aborts, so
 * libFuzzer keeps the input as a crash and the corpus replay fails on it.
 */
#ifndef THAW_FUZZ_CHECK_H
#define THAW_FUZZ_CHECK_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "thaw/common.h"

static inline void fuzz_fail(const char *what, const struct thaw_error *err)
{
	fprintf(stderr, "fuzz: broken promise: %s (code %d, file '%s', key '%s', message '%s')\n",
		what, (int)err->code, err->file, err->key, err->message);
	abort();
}

/* s is what a call returned, err what it filled in. */
static inline void fuzz_check_error(enum thaw_status s, const struct thaw_error *err)
{
	if (s == THAW_OK)
		return;
	if ((int)s < 0 || s >= THAW_STATUS_COUNT)
		fuzz_fail("status out of range", err);
	if (err->code != s)
		fuzz_fail("err.code is not the status returned", err);
	if (!err->message[0])
		fuzz_fail("empty message", err);
	char line[2048];
	thaw_error_format(err, line, sizeof(line));
	if (strchr(line, '\n') || strchr(line, '\r'))
		fuzz_fail("message is more than one line", err);
}

#endif
