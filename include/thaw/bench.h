/*
 * thaw/bench.h — the benchmarks `thaw bench` runs.  They live in their own
 * libraries (thaw_thermal_bench, thaw_water_bench, thaw_trace_bench), linked by the CLI and
 * the bench executables only, never by the stages.
 */
#ifndef THAW_BENCH_H
#define THAW_BENCH_H

#include <stdio.h>

/**
 * `thaw bench thermal [--max N] [--quick] [--cube] [--cube-res N] [--no-cl]
 * [--only TABLE]`: time per step against particle count (1k ... --max, 1M
 * by default), error against resolution and time step, the closed-form
 * checks, C twin and OpenCL, as Markdown tables on out (docs/validation.md);
 * --cube adds the melt time of the default cube scene.  About 2 minutes on
 * 2 cores (3 with --cube), seconds with --quick.  argv[0] is the command
 * name.  Returns the process exit status (0, or 2 for bad arguments).
 */
int thaw_bench_thermal(int argc, char **argv, FILE *out);

/**
 * `thaw bench water`: SPH step and neighbour search times against the
 * number of water particles, C twin and CL, as a table on out.  argv:
 * optional particle counts (default 1000 10000 100000 1000000), "--no-cl",
 * "--no-ref", "--steps N", "--ice N" (a frozen cube of about N ice
 * particles beside the water).  Returns a process exit code.
 */
int thaw_bench_water(int argc, char **argv, FILE *out);

/**
 * `thaw bench trace [SCENE] [--runs N] [--size WxH]... [--no-gl] [--no-ref]
 * [--dump DIR]`:
 * ms per frame and Mrays/s per ray kind (primary, shadow, secondary) for
 * each tracer (CPU on all cores and on one, the C twin, GL where it exists)
 * on the marching-cubes surface of SCENE's ice (default scenes/bunny.json,
 * under $THAW_SOURCE_ROOT if set) at 320x240, 720x720 and 1920x1080 (or
 * the --size list), median of N runs (5; the C twin and GL at most 3), as a
 * Markdown table on out (docs/trace.md).  --dump DIR writes the surface and
 * the C twin's rays of one frame (the first --size, else 720x720) for
 * tools/peer/embree-trace.c instead, and times nothing.  Returns a process
 * exit code.
 */
int thaw_bench_trace(int argc, char **argv, FILE *out);

#endif
