/*
 * glctx.c — headless GL 4.5 core through EGL (no window system, no surface)
 * and the GL buffers of thaw/gl.h.
 */
#include "thaw/gl.h"

#include <epoxy/egl.h>
#include <epoxy/gl.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "gl_check.h"

struct thaw_gl {
	EGLDisplay dpy;
	EGLContext ctx;
	char describe[512];
};

static int has_ext(const char *list, const char *name)
{
	size_t n = strlen(name);
	const char *p = list;

	while (p && (p = strstr(p, name))) {
		if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0'))
			return 1;
		p += n;
	}
	return 0;
}

/* A display that needs no window system: Mesa's surfaceless platform, else
 * the first EGL device.  EGL_NO_DISPLAY if neither initializes. */
static EGLDisplay open_display(const char *client_ext)
{
	EGLDisplay dpy;
	EGLDeviceEXT dev;
	EGLint n = 0;

	if (has_ext(client_ext, "EGL_MESA_platform_surfaceless")) {
		dpy = eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY,
					       NULL);
		if (dpy != EGL_NO_DISPLAY && eglInitialize(dpy, NULL, NULL))
			return dpy;
	}
	if (has_ext(client_ext, "EGL_EXT_platform_device") &&
	    has_ext(client_ext, "EGL_EXT_device_enumeration") && eglQueryDevicesEXT(1, &dev, &n) &&
	    n > 0) {
		dpy = eglGetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT, dev, NULL);
		if (dpy != EGL_NO_DISPLAY && eglInitialize(dpy, NULL, NULL))
			return dpy;
	}
	return EGL_NO_DISPLAY;
}

enum thaw_status thaw_gl_create(struct thaw_gl **out, struct thaw_error *err)
{
	static const EGLint attribs[] = {
		EGL_CONTEXT_MAJOR_VERSION,
		4,
		EGL_CONTEXT_MINOR_VERSION,
		5,
		EGL_CONTEXT_OPENGL_PROFILE_MASK,
		EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
		EGL_NONE,
	};
	enum thaw_status st;
	const char *client_ext, *dpy_ext;
	struct thaw_gl *gl;

	*out = NULL;
	gl = calloc(1, sizeof(*gl));
	if (!gl)
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "GL: out of memory");
	/* NULL here means EGL lacks client extensions (EGL 1.5 / EXT_client_extensions),
	 * so there is no way to ask for a platform without a window system. */
	client_ext = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
	if (!client_ext) {
		st = thaw_error_set(err, THAW_ERR_NO_DEVICE, NULL, 0, 0, NULL,
				    "GL: EGL has no client extensions (no headless platform)");
		goto err_free;
	}
	gl->dpy = open_display(client_ext);
	if (gl->dpy == EGL_NO_DISPLAY) {
		st = thaw_error_set(err, THAW_ERR_NO_DEVICE, NULL, 0, 0, NULL,
				    "GL: no EGL display (tried EGL_MESA_platform_surfaceless and "
				    "EGL_EXT_platform_device)");
		goto err_free;
	}
	dpy_ext = eglQueryString(gl->dpy, EGL_EXTENSIONS);
	if (!has_ext(dpy_ext, "EGL_KHR_no_config_context") ||
	    !has_ext(dpy_ext, "EGL_KHR_surfaceless_context")) {
		st = thaw_error_set(err, THAW_ERR_NO_DEVICE, NULL, 0, 0, NULL,
				    "GL: EGL display lacks EGL_KHR_no_config_context or "
				    "EGL_KHR_surfaceless_context");
		goto err_terminate;
	}
	if (!eglBindAPI(EGL_OPENGL_API)) {
		st = thaw_error_set(err, THAW_ERR_NO_DEVICE, NULL, 0, 0, NULL,
				    "GL: EGL cannot bind desktop OpenGL (0x%x)", eglGetError());
		goto err_terminate;
	}
	gl->ctx = eglCreateContext(gl->dpy, EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT, attribs);
	if (gl->ctx == EGL_NO_CONTEXT) {
		st = thaw_error_set(err, THAW_ERR_NO_DEVICE, NULL, 0, 0, NULL,
				    "GL: no OpenGL 4.5 core context (EGL error 0x%x)",
				    eglGetError());
		goto err_terminate;
	}
	if (!eglMakeCurrent(gl->dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, gl->ctx)) {
		st = thaw_error_set(err, THAW_ERR_DEVICE, NULL, 0, 0, NULL,
				    "GL: eglMakeCurrent failed (0x%x)", eglGetError());
		goto err_context;
	}
	if (epoxy_gl_version() < 45 || !epoxy_has_gl_extension("GL_ARB_buffer_storage")) {
		st = thaw_error_set(err, THAW_ERR_NO_DEVICE, NULL, 0, 0, NULL,
				    "GL: need OpenGL 4.5 with GL_ARB_buffer_storage, got %s",
				    (const char *)glGetString(GL_VERSION));
		goto err_current;
	}
	snprintf(gl->describe, sizeof(gl->describe), "%s / %s",
		 (const char *)glGetString(GL_RENDERER), (const char *)glGetString(GL_VERSION));
	*out = gl;
	return THAW_OK;

err_current:
	eglMakeCurrent(gl->dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
err_context:
	eglDestroyContext(gl->dpy, gl->ctx);
err_terminate:
	eglTerminate(gl->dpy);
err_free:
	free(gl);
	return st;
}

void thaw_gl_destroy(struct thaw_gl *gl)
{
	if (!gl)
		return;
	eglMakeCurrent(gl->dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
	eglDestroyContext(gl->dpy, gl->ctx);
	eglTerminate(gl->dpy);
	eglReleaseThread();
	free(gl);
}

const char *thaw_gl_describe(const struct thaw_gl *gl)
{
	return gl->describe;
}
void *thaw_gl_egl_display(const struct thaw_gl *gl)
{
	return gl->dpy;
}
void *thaw_gl_egl_context(const struct thaw_gl *gl)
{
	return gl->ctx;
}

enum thaw_status thaw_gl_buffer_create(struct thaw_gl *gl, size_t size, int persistent,
				       struct thaw_gl_buffer *out, struct thaw_error *err)
{
	const GLbitfield map_flags =
		GL_MAP_PERSISTENT_BIT | GL_MAP_COHERENT_BIT | GL_MAP_WRITE_BIT | GL_MAP_READ_BIT;
	enum thaw_status st;
	GLuint name = 0;

	(void)gl; /* the context is the current one; gl proves it exists */
	memset(out, 0, sizeof(*out));
	if (size == 0 || size > (size_t)PTRDIFF_MAX)
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, NULL,
				      "GL: buffer size must be in [1, PTRDIFF_MAX], got %zu", size);
	gl_clear_errors();
	glCreateBuffers(1, &name);
	glNamedBufferStorage(name, (GLsizeiptr)size, NULL,
			     persistent ? map_flags : GL_DYNAMIC_STORAGE_BIT);
	if ((st = gl_check("glNamedBufferStorage", err)))
		goto err_delete;
	if (persistent) {
		out->map = glMapNamedBufferRange(name, 0, (GLsizeiptr)size, map_flags);
		if (!out->map) {
			st = gl_check("glMapNamedBufferRange", err);
			if (!st)
				st = thaw_error_set(err, THAW_ERR_DEVICE, NULL, 0, 0, NULL,
						    "GL: glMapNamedBufferRange returned NULL");
			goto err_delete;
		}
	}
	out->name = name;
	out->size = size;
	return THAW_OK;

err_delete:
	glDeleteBuffers(1, &name);
	memset(out, 0, sizeof(*out));
	return st;
}

void thaw_gl_buffer_destroy(struct thaw_gl_buffer *b)
{
	if (!b || !b->name)
		return;
	/* deleting a mapped buffer unmaps it */
	glDeleteBuffers(1, &b->name);
	memset(b, 0, sizeof(*b));
}

enum thaw_status thaw_gl_buffer_upload(struct thaw_gl_buffer *b, const void *data, size_t size,
				       struct thaw_error *err)
{
	if (!b || !b->name || size > b->size || (size && !data))
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, NULL,
				      "GL: upload of %zu bytes into a buffer of %zu", size,
				      b ? b->size : 0);
	if (size == 0)
		return THAW_OK;
	if (b->map) {
		memcpy(b->map, data, size);
		return THAW_OK;
	}
	gl_clear_errors();
	glNamedBufferSubData(b->name, 0, (GLsizeiptr)size, data);
	return gl_check("glNamedBufferSubData", err);
}
