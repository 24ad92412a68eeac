#include "share.h"

#include <CL/cl_gl.h>
#include <epoxy/gl.h>
#include <stdlib.h>
#include <string.h>

struct thaw_share {
	enum thaw_share_path path;
	struct thaw_gl *gl;
	struct thaw_cl *cl;
};

const char *thaw_share_path_name(enum thaw_share_path p)
{
	switch (p) {
	case THAW_SHARE_KHR:
		return "khr_gl_sharing";
	case THAW_SHARE_ZERO_COPY:
		return "zero-copy";
	case THAW_SHARE_COPY:
		return "copy";
	}
	return "?";
}

enum thaw_share_path thaw_share_path_of(const struct thaw_share *s)
{
	return s->path;
}

static int platform_has(cl_platform_id p, const char *ext)
{
	char buf[4096] = "";
	clGetPlatformInfo(p, CL_PLATFORM_EXTENSIONS, sizeof(buf) - 1, buf, NULL);
	return strstr(buf, ext) != NULL;
}

const cl_context_properties *thaw_share_cl_properties(struct thaw_gl *gl, cl_platform_id platform,
						      cl_context_properties props[8])
{
	if (!gl || !platform_has(platform, "cl_khr_gl_sharing"))
		return NULL;
	int i = 0;
	props[i++] = CL_GL_CONTEXT_KHR;
	props[i++] = (cl_context_properties)thaw_gl_egl_context(gl);
	props[i++] = CL_EGL_DISPLAY_KHR;
	props[i++] = (cl_context_properties)thaw_gl_egl_display(gl);
	props[i++] = CL_CONTEXT_PLATFORM;
	props[i++] = (cl_context_properties)platform;
	props[i++] = 0;
	return props;
}

/* The CL side of b for the current path; the GL buffer exists already. */
static enum thaw_status wrap(struct thaw_share *s, struct thaw_shared_buffer *b,
			     struct thaw_error *err)
{
	cl_int rc;
	cl_context ctx = thaw_cl_context(s->cl);
	switch (s->path) {
	case THAW_SHARE_KHR:
		b->cl = clCreateFromGLBuffer(ctx, CL_MEM_READ_WRITE, b->gl.name, &rc);
		return thaw_cl_check(rc, "clCreateFromGLBuffer", err);
	case THAW_SHARE_ZERO_COPY:
		b->cl = clCreateBuffer(ctx, CL_MEM_READ_WRITE | CL_MEM_USE_HOST_PTR, b->capacity,
				       b->gl.map, &rc);
		return thaw_cl_check(rc, "clCreateBuffer(CL_MEM_USE_HOST_PTR)", err);
	case THAW_SHARE_COPY:
		b->cl = clCreateBuffer(ctx, CL_MEM_READ_WRITE, b->capacity, NULL, &rc);
		return thaw_cl_check(rc, "clCreateBuffer", err);
	}
	return THAW_ERR_INTERNAL;
}

void thaw_shared_buffer_release(struct thaw_shared_buffer *b)
{
	if (!b)
		return;
	if (b->cl)
		clReleaseMemObject(b->cl);
	thaw_gl_buffer_destroy(&b->gl);
	memset(b, 0, sizeof(*b));
}

enum thaw_status thaw_share_ensure(struct thaw_share *s, struct thaw_shared_buffer *b, size_t size,
				   struct thaw_error *err)
{
	if (size == 0)
		size = 64; /* GL and CL both refuse empty buffers */
	if (b->capacity >= size && b->cl)
		return THAW_OK;
	thaw_shared_buffer_release(b);
	size_t cap = size + size / 2;
	cap = (cap + 4095) & ~(size_t)4095;
	/* The KHR path wraps any GL buffer; the others need it mapped. */
	enum thaw_status st =
		thaw_gl_buffer_create(s->gl, cap, s->path != THAW_SHARE_KHR, &b->gl, err);
	if (st)
		return st;
	b->capacity = cap;
	st = wrap(s, b, err);
	if (st)
		thaw_shared_buffer_release(b);
	return st;
}

/* OpenCL defines host_ptr's contents only while the buffer is mapped: a
 * blocking map + unmap is the synchronization point (free on PoCL, where
 * the buffer is the host memory). */
static cl_int sync_host_ptr(cl_command_queue q, cl_mem m, size_t size)
{
	cl_int rc;
	void *p = clEnqueueMapBuffer(q, m, CL_TRUE, CL_MAP_READ, 0, size, 0, NULL, NULL, &rc);
	if (rc != CL_SUCCESS)
		return rc;
	return clEnqueueUnmapMemObject(q, m, p, 0, NULL, NULL);
}

/* Does a CL write through a USE_HOST_PTR wrapper land in the GL mapping? */
static int zero_copy_works(struct thaw_share *s, struct thaw_error *err)
{
	struct thaw_shared_buffer probe = {0};
	s->path = THAW_SHARE_ZERO_COPY;
	if (thaw_share_ensure(s, &probe, 4096, err))
		return 0;
	memset(probe.gl.map, 0, 256);
	const cl_uint pattern = 0xA5C3E10Fu;
	cl_command_queue q = thaw_cl_queue(s->cl);
	cl_int rc =
		clEnqueueFillBuffer(q, probe.cl, &pattern, sizeof(pattern), 0, 256, 0, NULL, NULL);
	if (rc == CL_SUCCESS)
		rc = sync_host_ptr(q, probe.cl, 256);
	if (rc == CL_SUCCESS)
		rc = clFinish(q);
	int ok = rc == CL_SUCCESS;
	for (int i = 0; ok && i < 64; i++)
		ok = ((const cl_uint *)probe.gl.map)[i] == pattern;
	thaw_shared_buffer_release(&probe);
	return ok;
}

/* Can a GL buffer be wrapped (and acquired) on this context? */
static int khr_works(struct thaw_share *s, struct thaw_error *err)
{
	struct thaw_shared_buffer probe = {0};
	s->path = THAW_SHARE_KHR;
	if (thaw_share_ensure(s, &probe, 4096, err))
		return 0;
	struct thaw_shared_buffer *bufs[1] = {&probe};
	int ok = thaw_share_begin_cl(s, bufs, 1, err) == THAW_OK &&
		 thaw_share_end_cl(s, bufs, 1, err) == THAW_OK;
	thaw_shared_buffer_release(&probe);
	return ok;
}

enum thaw_status thaw_share_create(struct thaw_gl *gl, struct thaw_cl *cl, int khr,
				   struct thaw_share **out, struct thaw_error *err)
{
	struct thaw_share *s = calloc(1, sizeof(*s));
	if (!s)
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
	s->gl = gl;
	s->cl = cl;
	const char *force = getenv("THAW_SHARE");
	struct thaw_error probe_err = {0};
	if (force && !strcmp(force, "copy")) {
		s->path = THAW_SHARE_COPY;
	} else if (khr && (!force || !strcmp(force, "khr")) && khr_works(s, &probe_err)) {
		s->path = THAW_SHARE_KHR;
	} else if (zero_copy_works(s, &probe_err)) {
		s->path = THAW_SHARE_ZERO_COPY;
	} else {
		thaw_log_verbose(
			"zero-copy CL/GL sharing unavailable (%s); using one copy per frame",
			probe_err.message[0] ? probe_err.message : "bytes did not show");
		s->path = THAW_SHARE_COPY;
	}
	*out = s;
	return THAW_OK;
}

void thaw_share_destroy(struct thaw_share *s)
{
	free(s);
}

enum thaw_status thaw_share_begin_cl(struct thaw_share *s, struct thaw_shared_buffer *const *bufs,
				     int n, struct thaw_error *err)
{
	if (s->path != THAW_SHARE_KHR)
		return THAW_OK;
	if (n > 8)
		return thaw_error_set(err, THAW_ERR_INTERNAL, NULL, 0, 0, NULL,
				      "too many shared buffers");
	glFinish(); /* GL must be done with the buffers before CL owns them */
	cl_mem mems[8];
	for (int i = 0; i < n && i < 8; i++)
		mems[i] = bufs[i]->cl;
	cl_int rc =
		clEnqueueAcquireGLObjects(thaw_cl_queue(s->cl), (cl_uint)n, mems, 0, NULL, NULL);
	return thaw_cl_check(rc, "clEnqueueAcquireGLObjects", err);
}

enum thaw_status thaw_share_end_cl(struct thaw_share *s, struct thaw_shared_buffer *const *bufs,
				   int n, struct thaw_error *err)
{
	cl_command_queue q = thaw_cl_queue(s->cl);
	cl_int rc = CL_SUCCESS;
	if (n > 8)
		return thaw_error_set(err, THAW_ERR_INTERNAL, NULL, 0, 0, NULL,
				      "too many shared buffers");
	if (s->path == THAW_SHARE_KHR) {
		cl_mem mems[8];
		for (int i = 0; i < n && i < 8; i++)
			mems[i] = bufs[i]->cl;
		rc = clEnqueueReleaseGLObjects(q, (cl_uint)n, mems, 0, NULL, NULL);
	} else if (s->path == THAW_SHARE_COPY) {
		for (int i = 0; i < n && rc == CL_SUCCESS; i++)
			if (bufs[i]->used)
				rc = clEnqueueReadBuffer(q, bufs[i]->cl, CL_FALSE, 0, bufs[i]->used,
							 bufs[i]->gl.map, 0, NULL, NULL);
	} else {
		for (int i = 0; i < n && rc == CL_SUCCESS; i++)
			if (bufs[i]->used)
				rc = sync_host_ptr(q, bufs[i]->cl, bufs[i]->used);
	}
	if (rc == CL_SUCCESS)
		rc = clFinish(q);
	/* The mapping is coherent, so GL sees these bytes in later commands
	 * without a barrier.  Nothing can overwrite them while GL still reads:
	 * the tracer's result read-back (glGetNamedBufferSubData) blocks until
	 * the dispatch is done, before the next frame's CL work starts. */
	return thaw_cl_check(rc, "sharing buffers with GL", err);
}
