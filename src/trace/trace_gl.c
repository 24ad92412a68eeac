/*
 * trace_gl.c — runs shaders/trace.comp: builds it with the scene's feature
 * defines, uploads struct thaw_trace_params as its uniform block, dispatches
 * one invocation per pixel and reads the packed pixels back.  A scene's
 * first frame with water builds a second variant (THAW_WATER 1) beside the
 * dry one, so dry frames neither pay for water nor change.  With
 * render.water = metaballs both variants are built with THAW_METABALLS 1,
 * and each wet frame first reads the radii back for the LBVH's padding.
 */
#include "thaw/trace.h"

#include <epoxy/gl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gl_check.h"
#include "shared/metaball.h"
#include "trace_params.h"

#define LOCAL_SIZE 8 /* local_size_x/y of trace.comp */

/* Binding points, as declared in trace.comp. */
enum trace_binding {
	BIND_PARAMS = 0, /* uniform block */
	BIND_VERTS = 0,	 /* shader storage blocks */
	BIND_NODES = 1,
	BIND_IMAGE = 2,
	BIND_SPHERES = 3,
	BIND_SPHERE_NODES = 4,
};

extern const char thaw_trace_comp_source[]; /* tools/embed.py */

struct thaw_trace_gl {
	GLuint program;	      /* THAW_WATER 0 */
	GLuint water_program; /* THAW_WATER 1; 0 until a frame has water */
	GLuint params_buf, image_buf, dummy_buf;
	struct thaw_trace_params params;
	int metaballs;	   /* render.water = metaballs: THAW_METABALLS 1 */
	uint32_t *staging; /* w*h packed pixels read back */
	float *spheres;	   /* metaballs: the frame's spheres read back, 4 floats each */
	size_t spheres_cap;
};

/* The info log of a shader (is_program 0) or program, whole on stderr and as
 * much as fits into err. */
static enum thaw_status build_failed(GLuint obj, int is_program, const char *what,
				     struct thaw_error *err)
{
	GLint len = 0;
	char *log;

	if (is_program)
		glGetProgramiv(obj, GL_INFO_LOG_LENGTH, &len);
	else
		glGetShaderiv(obj, GL_INFO_LOG_LENGTH, &len);
	log = calloc(1, (size_t)(len > 0 ? len : 1) + 1);
	if (log && len > 0) {
		if (is_program)
			glGetProgramInfoLog(obj, len, NULL, log);
		else
			glGetShaderInfoLog(obj, len, NULL, log);
	}
	fprintf(stderr, "thaw: trace.comp %s failed:\n%s\n", what, log ? log : "(no memory)");
	thaw_error_set(err, THAW_ERR_BUILD, "trace.comp", 0, 0, NULL, "GLSL %s failed: %s", what,
		       log ? log : "");
	free(log);
	return THAW_ERR_BUILD;
}

/* The embedded shader, or <THAW_SHADER_DIR>/trace.comp when that is set, so
 * shader edits need no rebuild. */
static char *load_source(struct thaw_error *err)
{
	const char *dir = getenv("THAW_SHADER_DIR");
	char path[1024];
	char *text;

	if (!dir || !*dir)
		return strdup(thaw_trace_comp_source);
	snprintf(path, sizeof(path), "%s/trace.comp", dir);
	text = thaw_read_file(path, NULL);
	if (!text)
		thaw_error_set(err, THAW_ERR_IO, path, 0, 0, NULL, "cannot read shader");
	return text;
}

static enum thaw_status build_program(const struct thaw_trace_params *p, int water, int metaballs,
				      GLuint *out, struct thaw_error *err)
{
	char header[512];
	const char *sources[2];
	enum thaw_status st;
	GLuint sh, prog;
	GLint ok = 0;
	char *body;

	/* "#version" must come first; the features off in this scene are compiled
	 * out; "#line 1" keeps log line numbers those of trace.comp */
	snprintf(header, sizeof(header),
		 "#version 450\n"
		 "#define THAW_MAX_DEPTH %d\n"
		 "#define THAW_REFRACTION %d\n"
		 "#define THAW_FLOOR %d\n"
		 "#define THAW_WATER %d\n"
		 "#define THAW_METABALLS %d\n"
		 "#define THAW_MAX_LIGHTS %d\n"
		 "#define THAW_BVH_STACK %d\n"
		 "#line 1\n",
		 p->flags[0], p->flags[1], p->flags[2], water != 0, metaballs != 0,
		 THAW_SCENE_MAX_LIGHTS, THAW_TRACE_BVH_STACK);
	body = load_source(err);
	if (!body)
		return err ? err->code : THAW_ERR_IO;
	sources[0] = header;
	sources[1] = body;

	sh = glCreateShader(GL_COMPUTE_SHADER);
	glShaderSource(sh, 2, sources, NULL);
	glCompileShader(sh);
	free(body);
	glGetShaderiv(sh, GL_COMPILE_STATUS, &ok);
	if (!ok) {
		st = build_failed(sh, 0, "compile", err);
		goto err_shader;
	}
	prog = glCreateProgram();
	glAttachShader(prog, sh);
	glLinkProgram(prog);
	glGetProgramiv(prog, GL_LINK_STATUS, &ok);
	if (!ok) {
		st = build_failed(prog, 1, "link", err);
		goto err_program;
	}
	glDeleteShader(sh);
	*out = prog;
	return THAW_OK;

err_program:
	glDeleteProgram(prog);
err_shader:
	glDeleteShader(sh);
	return st;
}

enum thaw_status thaw_trace_gl_create(struct thaw_gl *gl, const struct thaw_scene *scene,
				      struct thaw_trace_gl **out, struct thaw_error *err)
{
	struct thaw_trace_gl *t;
	enum thaw_status st;
	size_t pixels;

	*out = NULL;
	if (!gl || !scene)
		return thaw_error_set(err, THAW_ERR_USAGE, NULL, 0, 0, NULL,
				      "trace: a GL context and a scene are required");
	t = calloc(1, sizeof(*t));
	if (!t)
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL,
				      "trace: out of memory");
	if ((st = thaw_trace_params_setup(scene, NULL, &t->params, err)))
		goto err_free;
	t->metaballs = scene->render.water == THAW_TRACE_WATER_METABALLS;
	pixels = (size_t)t->params.counts[0] * (size_t)t->params.counts[1];
	t->staging = malloc(pixels * sizeof(*t->staging));
	if (!t->staging) {
		st = thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "trace: out of memory");
		goto err_free;
	}
	if ((st = build_program(&t->params, 0, t->metaballs, &t->program, err)))
		goto err_free;

	gl_clear_errors();
	glCreateBuffers(1, &t->params_buf);
	glNamedBufferStorage(t->params_buf, sizeof(t->params), NULL, GL_DYNAMIC_STORAGE_BIT);
	glCreateBuffers(1, &t->image_buf);
	glNamedBufferStorage(t->image_buf, (GLsizeiptr)(pixels * sizeof(uint32_t)), NULL, 0);
	/* bound in place of an empty soup or BVH: a block must have a buffer */
	glCreateBuffers(1, &t->dummy_buf);
	glNamedBufferStorage(t->dummy_buf, sizeof(struct thaw_trace_node), NULL, 0);
	if ((st = gl_check("creating the tracer's buffers", err)))
		goto err_gl;
	*out = t;
	return THAW_OK;

err_gl:
	thaw_trace_gl_destroy(t);
	return st;
err_free:
	free(t->staging);
	free(t);
	return st;
}

/* The GL buffer for a binding: f's, or the dummy when there is nothing to
 * read; THAW_ERR_RANGE when it is missing or shorter than need bytes. */
static enum thaw_status pick_buffer(const struct thaw_trace_gl *t, const struct thaw_gl_buffer *b,
				    size_t need, const char *what, GLuint *out,
				    struct thaw_error *err)
{
	if (need == 0) {
		*out = t->dummy_buf;
		return THAW_OK;
	}
	if (!b || !b->name || b->size < need)
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, NULL,
				      "trace: %s buffer holds %zu bytes, needs %zu", what,
				      b && b->name ? b->size : 0, need);
	*out = b->name;
	return THAW_OK;
}

/* Metaballs: the sphere LBVH's boxes grow by (sqrt 3 - 1) max r, the C
 * twin's thaw_trace_host_setup on the same floats.  The radii are read back
 * from the GL buffer, which OpenCL may have written (the frame's host copy
 * is then stale). */
static enum thaw_status metaball_pad(struct thaw_trace_gl *t, GLuint spheres, uint32_t n,
				     float *pad, struct thaw_error *err)
{
	size_t floats = (size_t)n * THAW_TRACE_FLOATS_PER_SPHERE;
	float rmax = 0.0f;

	if (floats > t->spheres_cap) {
		float *s = realloc(t->spheres, floats * sizeof(float));
		if (!s)
			return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL,
					      "trace: out of memory");
		t->spheres = s;
		t->spheres_cap = floats;
	}
	gl_clear_errors();
	glGetNamedBufferSubData(spheres, 0, (GLsizeiptr)(floats * sizeof(float)), t->spheres);
	enum thaw_status st = gl_check("reading the water spheres back", err);
	if (st)
		return st;
	for (uint32_t i = 0; i < n; i++)
		rmax = fmaxf(rmax, t->spheres[4 * (size_t)i + 3]);
	*pad = (THAW_METABALL_R_PER_REQ - 1.0f) * rmax;
	return THAW_OK;
}

enum thaw_status thaw_trace_gl_render(struct thaw_trace_gl *t, const struct thaw_trace_frame *f,
				      uint8_t *rgb, struct thaw_error *err)
{
	enum thaw_status st;
	GLuint verts, nodes, spheres, sphere_nodes, program;
	size_t i, pixels;
	int w, h;

	if (!t || !f || !rgb)
		return thaw_error_set(err, THAW_ERR_USAGE, NULL, 0, 0, NULL,
				      "trace: tracer, frame and rgb are required");
	if ((st = thaw_trace_check_counts(f->tri_count, f->node_count, err)))
		return st;
	if ((st = pick_buffer(t, f->verts,
			      (size_t)f->tri_count * THAW_TRACE_FLOATS_PER_TRI * sizeof(float),
			      "vertex", &verts, err)))
		return st;
	if ((st = pick_buffer(t, f->nodes, (size_t)f->node_count * sizeof(struct thaw_trace_node),
			      "BVH node", &nodes, err)))
		return st;
	if ((st = thaw_trace_check_sphere_counts(f->sphere_count, f->sphere_node_count, err)))
		return st;
	if ((st = pick_buffer(t, f->spheres,
			      (size_t)f->sphere_count * THAW_TRACE_FLOATS_PER_SPHERE *
				      sizeof(float),
			      "water sphere", &spheres, err)))
		return st;
	if ((st = pick_buffer(t, f->sphere_nodes,
			      (size_t)f->sphere_node_count * sizeof(struct thaw_trace_node),
			      "water BVH node", &sphere_nodes, err)))
		return st;
	/* compiled once, on the first wet frame: a dry scene never builds it */
	if (f->sphere_count > 0 && !t->water_program &&
	    (st = build_program(&t->params, 1, t->metaballs, &t->water_program, err)))
		return st;
	float pad = 0.0f;
	if (t->metaballs && f->sphere_count > 0 &&
	    (st = metaball_pad(t, spheres, f->sphere_count, &pad, err)))
		return st;
	program = f->sphere_count > 0 ? t->water_program : t->program;
	w = t->params.counts[0];
	h = t->params.counts[1];
	t->params.counts[2] = (int32_t)f->tri_count;
	t->params.counts[3] = (int32_t)f->node_count;
	t->params.wcounts[0] = (int32_t)f->sphere_count;
	t->params.wcounts[1] = (int32_t)f->sphere_node_count;
	memcpy(&t->params.wcounts[2], &pad, sizeof(pad)); /* intBitsToFloat in the shader */
	t->params.wcounts[3] = f->metaball_no_bvh != 0;

	gl_clear_errors();
	glNamedBufferSubData(t->params_buf, 0, sizeof(t->params), &t->params);
	glBindBufferBase(GL_UNIFORM_BUFFER, BIND_PARAMS, t->params_buf);
	glBindBufferBase(GL_SHADER_STORAGE_BUFFER, BIND_VERTS, verts);
	glBindBufferBase(GL_SHADER_STORAGE_BUFFER, BIND_NODES, nodes);
	glBindBufferBase(GL_SHADER_STORAGE_BUFFER, BIND_IMAGE, t->image_buf);
	glBindBufferBase(GL_SHADER_STORAGE_BUFFER, BIND_SPHERES, spheres);
	glBindBufferBase(GL_SHADER_STORAGE_BUFFER, BIND_SPHERE_NODES, sphere_nodes);
	glUseProgram(program);
	glDispatchCompute((GLuint)(w + LOCAL_SIZE - 1) / LOCAL_SIZE,
			  (GLuint)(h + LOCAL_SIZE - 1) / LOCAL_SIZE, 1);
	/* the read-back below must see the shader's stores */
	glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
	pixels = (size_t)w * (size_t)h;
	glGetNamedBufferSubData(t->image_buf, 0, (GLsizeiptr)(pixels * sizeof(uint32_t)),
				t->staging);
	glUseProgram(0);
	if ((st = gl_check("tracing a frame", err)))
		return st;
	for (i = 0; i < pixels; i++) {
		uint32_t px = t->staging[i];
		rgb[3 * i] = (uint8_t)(px & 0xff);
		rgb[3 * i + 1] = (uint8_t)(px >> 8 & 0xff);
		rgb[3 * i + 2] = (uint8_t)(px >> 16 & 0xff);
	}
	return THAW_OK;
}

void thaw_trace_gl_destroy(struct thaw_trace_gl *t)
{
	if (!t)
		return;
	glDeleteBuffers(1, &t->dummy_buf);
	glDeleteBuffers(1, &t->image_buf);
	glDeleteBuffers(1, &t->params_buf);
	glDeleteProgram(t->water_program);
	glDeleteProgram(t->program);
	free(t->spheres);
	free(t->staging);
	free(t);
}
