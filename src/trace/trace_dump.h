/*
 * trace_dump.h — `thaw bench trace --dump DIR` (trace_dump.c): the frame's
 * soup and the C twin's rays for tools/peer/embree-trace.c.
 */
#ifndef THAW_TRACE_DUMP_H
#define THAW_TRACE_DUMP_H

#include <stdio.h>

#include "thaw/scene.h"
#include "thaw/trace.h"

/* Writes the files described in trace_dump.c into dir (which must exist)
 * for the frame f (host arrays) of scene s at its render size. */
enum thaw_status trace_bench_dump(const struct thaw_scene *s, const struct thaw_trace_frame *f,
				  const char *dir, FILE *out, struct thaw_error *err);

#endif
