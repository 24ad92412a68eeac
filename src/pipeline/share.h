/*
 * share.h — buffers written by the OpenCL stages and read by the GL tracer.
 *
 * Three paths, best first; thaw_share_create picks the first that works and
 * says which (-v prints it):
 *  - khr_gl_sharing: the platform offers cl_khr_gl_sharing; the CL context is
 *    made on the EGL context and each GL buffer is wrapped with
 *    clCreateFromGLBuffer, acquired around the CL work.
 *  - zero-copy: a persistently, coherently mapped GL buffer is wrapped as a
 *    CL buffer with CL_MEM_USE_HOST_PTR (PoCL runs kernels on host memory, so
 *    both APIs see the same bytes).  OpenCL only promises host_ptr holds the
 *    buffer's bytes while mapped, so each frame ends with a blocking map and
 *    unmap (free on PoCL).  Verified at start-up by a fill through CL read
 *    back through the GL mapping; if the bytes do not show, this path is not
 *    used.
 *  - copy: a plain CL buffer, read once per frame into the GL buffer's
 *    mapping (one copy).
 */
#ifndef THAW_SHARE_H
#define THAW_SHARE_H

#include "thaw/clctx.h"
#include "thaw/gl.h"

enum thaw_share_path { THAW_SHARE_KHR, THAW_SHARE_ZERO_COPY, THAW_SHARE_COPY };

struct thaw_share;

struct thaw_shared_buffer {
	struct thaw_gl_buffer gl;
	cl_mem cl;
	size_t capacity; /* bytes */
	size_t used;	 /* bytes the CL side wrote this frame */
};

/** Decide the path for this GL/CL pair.  khr: cl was created with
 *  thaw_share_cl_properties' list (then wrapping GL buffers is tried first;
 *  if it fails, the other paths are).  THAW_SHARE=copy|zero-copy|khr in the
 *  environment forces a path (for tests). */
enum thaw_status thaw_share_create(struct thaw_gl *gl, struct thaw_cl *cl, int khr,
				   struct thaw_share **out, struct thaw_error *err);
void thaw_share_destroy(struct thaw_share *s);
enum thaw_share_path thaw_share_path_of(const struct thaw_share *s);
const char *thaw_share_path_name(enum thaw_share_path p);

/** Context properties for a CL context that shares with gl, or NULL if the
 *  platform has no cl_khr_gl_sharing.  props must hold 8 entries. */
const cl_context_properties *thaw_share_cl_properties(struct thaw_gl *gl, cl_platform_id platform,
						      cl_context_properties props[8]);

/** Make sure b holds at least size bytes (grows by 1.5x, contents lost). */
enum thaw_status thaw_share_ensure(struct thaw_share *s, struct thaw_shared_buffer *b, size_t size,
				   struct thaw_error *err);
void thaw_shared_buffer_release(struct thaw_shared_buffer *b);

/** Before the CL stages write the buffers (acquire on the KHR path). */
enum thaw_status thaw_share_begin_cl(struct thaw_share *s, struct thaw_shared_buffer *const *bufs,
				     int n, struct thaw_error *err);
/** After them: finish the queue and make the bytes visible to GL (release,
 *  or nothing, or the one copy). */
enum thaw_status thaw_share_end_cl(struct thaw_share *s, struct thaw_shared_buffer *const *bufs,
				   int n, struct thaw_error *err);

#endif
