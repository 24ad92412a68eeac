/*
 * thaw/clctx.h — the OpenCL context every CL stage shares.
 *
 *   struct thaw_cl *cl = NULL;
 *   if (thaw_cl_create(&(struct thaw_cl_desc){0}, &cl, &err)) ...   // exit 3
 *   cl_program prog;
 *   thaw_cl_build(cl, thaw_thermal_cl_source, "thermal.cl", "-DFOO=1", &prog, &err);
 *   cl_kernel k[K_COUNT];
 *   thaw_cl_kernels(prog, kernel_names, K_COUNT, k, &err);  // names by an enum
 *   THAW_CL_LAUNCH(cl, k[K_AIR], n, &err, THAW_CL_ARG(n), THAW_CL_ARG(buf));
 *   struct thaw_cl_scan *scan;
 *   thaw_cl_scan_create(cl, max_n, &scan, &err);
 *   thaw_cl_scan_enqueue(scan, counts, n, &err);   // exclusive, in place
 *   ...
 *   thaw_cl_scan_destroy(scan);
 *   thaw_cl_destroy(cl);
 *
 * The context is opaque; its queue and context are handed out for the
 * stages' own copies and reads.  Every kernel launch goes through
 * THAW_CL_LAUNCH, which sets all the kernel's arguments and enqueues it
 * without waiting.  Errors name the failing call (or kernel and argument)
 * and its CL error code.  A kernel build failure puts the compiler log into
 * the error message and prints it whole to stderr.
 */
#ifndef THAW_CLCTX_H
#define THAW_CLCTX_H

#include <CL/cl.h>

#include "thaw/common.h"

struct thaw_cl;

struct thaw_cl_desc {
	/* Platform/device index; 0 = first GPU-or-CPU device of the first
	 * platform that has one.  THAW_CL_PLATFORM / THAW_CL_DEVICE in the
	 * environment override these. */
	int platform_index;
	int device_index;
	/* Optional: a cl_context_properties list to share with GL (KHR
	 * gl_sharing).  NULL = plain context. */
	const cl_context_properties *properties;
};

/** Create a context and an in-order queue.  THAW_ERR_NO_DEVICE if no OpenCL
 *  platform or device exists. Caller owns *out (thaw_cl_destroy). */
enum thaw_status thaw_cl_create(const struct thaw_cl_desc *desc, struct thaw_cl **out,
				struct thaw_error *err);
void thaw_cl_destroy(struct thaw_cl *cl);

cl_context thaw_cl_context(const struct thaw_cl *cl);
cl_command_queue thaw_cl_queue(const struct thaw_cl *cl);
cl_device_id thaw_cl_device(const struct thaw_cl *cl);
cl_platform_id thaw_cl_platform(const struct thaw_cl *cl);
/** "platform name / device name" for -v output. */
const char *thaw_cl_describe(const struct thaw_cl *cl);

/**
 * Build a program from an embedded source (made by tools/embed.py).  If
 * THAW_KERNEL_DIR is set, <dir>/<filename> is read instead and compiled with
 * -I<dir> so edits need no rebuild.  options may be NULL.  Caller owns
 * *out (clReleaseProgram).
 */
enum thaw_status thaw_cl_build(struct thaw_cl *cl, const char *source, const char *filename,
			       const char *options, cl_program *out, struct thaw_error *err);

/** Create kernels by name: names[i] -> out[i].  On failure releases what it
 *  made. */
enum thaw_status thaw_cl_kernels(cl_program prog, const char *const *names, int count,
				 cl_kernel *out, struct thaw_error *err);

/** Describe a CL error code ("CL_OUT_OF_RESOURCES"). */
const char *thaw_cl_strerror(cl_int rc);

/** If rc != CL_SUCCESS: fill err with "what: CL_..." and return
 *  THAW_ERR_DEVICE; else THAW_OK. */
enum thaw_status thaw_cl_check(cl_int rc, const char *what, struct thaw_error *err);

/** Round n up to a multiple of the work-group size used for 1-D launches
 *  (64). */
size_t thaw_cl_global_size(size_t n);
#define THAW_CL_LOCAL_SIZE 64

/* One kernel argument: size bytes at value. */
struct thaw_cl_arg {
	size_t size;
	const void *value;
};
/* An argument from an lvalue whose type is the kernel parameter's. */
/* clang-format off */
#define THAW_CL_ARG(x) {sizeof(x), &(x)}
/* clang-format on */

/**
 * Set arguments 0 .. nargs-1 of kernel and enqueue it on cl's queue over
 * n work-items, rounded up to THAW_CL_LOCAL_SIZE, in work-groups of that
 * size; n = 0 sets the arguments and enqueues nothing.  Does not wait.
 * THAW_ERR_DEVICE names the kernel (and the argument) that failed.
 */
enum thaw_status thaw_cl_launch(struct thaw_cl *cl, cl_kernel kernel, size_t n,
				const struct thaw_cl_arg *args, int nargs, struct thaw_error *err);
/* thaw_cl_launch with the argument list written out, in parameter order:
 *   THAW_CL_LAUNCH(cl, k, n, err, THAW_CL_ARG(n), THAW_CL_ARG(buf), ...) */
#define THAW_CL_LAUNCH(cl, kernel, n, err, ...)                                                    \
	thaw_cl_launch((cl), (kernel), (n), (const struct thaw_cl_arg[]){__VA_ARGS__},             \
		       (int)(sizeof((const struct thaw_cl_arg[]){__VA_ARGS__}) /                   \
			     sizeof(struct thaw_cl_arg)),                                          \
		       (err))

/*
 * Exclusive prefix sum of cl_uints in a device buffer, in place, modulo
 * 2^32: a[i] = a[0] + ... + a[i-1].  A caller that wants the grand total
 * scans one element more, set to zero (the total lands there).  Arrays of
 * up to 16384 elements take one launch; larger ones 2 L - 1 launches for
 * L levels of 256.  Its C twin is thaw_scan_exclusive() in cl/shared/scan.h.
 */
struct thaw_cl_scan;

/** Kernels and level buffers for scans of up to max_n (< 2^32 - 2^14)
 *  elements on cl's queue.  Caller owns *out (thaw_cl_scan_destroy); cl
 *  must outlive it. */
enum thaw_status thaw_cl_scan_create(struct thaw_cl *cl, size_t max_n, struct thaw_cl_scan **out,
				     struct thaw_error *err);
/** Enqueue the scan of data[0 .. n), n <= max_n; does not wait.
 *  THAW_ERR_RANGE when n is above max_n. */
enum thaw_status thaw_cl_scan_enqueue(struct thaw_cl_scan *scan, cl_mem data, size_t n,
				      struct thaw_error *err);
void thaw_cl_scan_destroy(struct thaw_cl_scan *scan);

#endif
