/*
 * tests/test_metaball_cl.c — cl/shared/metaball.h compiled as OpenCL C (the
 * embedded header plus the small kernel below) against the same header
 * compiled as C: thaw_metaball_hit_brute on rays into a cluster, rays from
 * inside it, and a row of balls longer than the list's cap (resumes).
 *
 * Both sides run the same float operations in the same order (no
 * contraction: the pragma here, and C on x86-64 without FMA; the kernel is
 * built with correctly rounded divide and sqrt where the device offers
 * them, as PoCL does), so hit or miss and the flags must agree exactly and
 * t and the normal to TOL_T and TOL_N, which allow a few ulps for a device
 * whose divide or sqrt is not correctly rounded.
 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "cltest.h"
#include "shared/metaball.h"
#include "testutil.h"

#define TOL_T 1e-6 /* relative: ~8 ulps of t */
#define TOL_N 1e-5 /* unit normal components: the gradient sum, a few ulps */

extern const char thaw_test_metaball_source[];

/* Before the header, so that its functions are not contracted either. */
static const char pragma_src[] = "#pragma OPENCL FP_CONTRACT OFF\n";
static const char kernel_src[] =
	"__kernel void metaball_rays(__global const float *centre, __global const float *radius,\n"
	"	__global const float *q, uint n, __global const float *rays, uint nrays,\n"
	"	__global float *out, __global uint *flags)\n"
	"{\n"
	"	uint i = get_global_id(0);\n"
	"	if (i >= nrays)\n"
	"		return;\n"
	"	struct thaw_metaball_params p = {0.0f, 0.0f, 0u};\n"
	"	struct thaw_metaball_hit h;\n"
	"	int got = thaw_metaball_hit_brute(centre, radius, q, n, thaw_f3_load(rays, 2 * "
	"i),\n"
	"		thaw_f3_load(rays, 2 * i + 1), 0.0f, 100.0f, p, &h);\n"
	"	out[4 * i] = h.t;\n"
	"	out[4 * i + 1] = h.normal.x;\n"
	"	out[4 * i + 2] = h.normal.y;\n"
	"	out[4 * i + 3] = h.normal.z;\n"
	"	flags[i] = h.flags | (got ? 0x80000000u : 0u);\n"
	"}\n";

static uint32_t seed = 12345u;
static float unif(void) /* [0, 1) */
{
	seed = seed * 1664525u + 1013904223u;
	return (float)(seed >> 8) * (1.0f / 16777216.0f);
}

struct scene {
	uint32_t n, nrays;
	float *c, *r, *q, *rays;
};

/* n balls uniformly in a sphere of 4 cm (water of spacing 1 cm, clumped),
 * rays from 20 cm at it, rays from ball centres, and a row of 60 balls of
 * which the first 45 never reach T, looked along. */
static void make_scene(struct scene *s, uint32_t n, uint32_t nrays)
{
	float R = thaw_metaball_radius(1e-6f, THAW_METABALL_Q, THAW_METABALL_T);
	s->n = n + 60;
	s->nrays = nrays + 1;
	s->c = calloc(3 * s->n, sizeof(float));
	s->r = calloc(s->n, sizeof(float));
	s->q = calloc(s->n, sizeof(float));
	s->rays = calloc(6 * s->nrays, sizeof(float));
	for (uint32_t i = 0; i < n; i++) {
		float p[3], l2;
		do {
			for (int a = 0; a < 3; a++)
				p[a] = 2.0f * unif() - 1.0f;
			l2 = p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
		} while (l2 > 1.0f);
		for (int a = 0; a < 3; a++)
			s->c[3 * i + a] = 0.04f * p[a];
		s->r[i] = R;
		s->q[i] = THAW_METABALL_Q;
	}
	for (uint32_t i = 0; i < 60; i++) {
		s->c[3 * (n + i)] = 1.0f + 3.0f * R * (float)i;
		s->r[n + i] = R;
		s->q[n + i] = i < 45 ? 0.25f : 1.0f;
	}
	for (uint32_t k = 0; k < nrays; k++) {
		float *o = s->rays + 6 * k, *d = o + 3, len = 0.0f;
		if (k % 4 == 3) { /* from inside */
			memcpy(o, s->c + 3 * (k % n), 3 * sizeof(float));
			for (int a = 0; a < 3; a++)
				d[a] = 2.0f * unif() - 1.0f;
		} else {
			for (int a = 0; a < 3; a++) {
				o[a] = 0.2f * (2.0f * unif() - 1.0f);
				d[a] = 0.06f * (2.0f * unif() - 1.0f) - o[a];
			}
		}
		for (int a = 0; a < 3; a++)
			len += d[a] * d[a];
		for (int a = 0; a < 3; a++)
			d[a] /= sqrtf(len);
	}
	float *o = s->rays + 6 * nrays; /* along the row */
	o[0] = 1.0f - 2.0f * R;
	o[3] = 1.0f;
}

static cl_mem buffer(cl_context ctx, size_t bytes, void *host)
{
	cl_int rc;
	cl_mem m = clCreateBuffer(ctx, CL_MEM_READ_WRITE | (host ? CL_MEM_COPY_HOST_PTR : 0), bytes,
				  host, &rc);
	CHECK(rc == CL_SUCCESS);
	return m;
}

static void run_cl(struct thaw_cl *cl, const struct scene *s)
{
	struct thaw_error err = {0};
	size_t pl = strlen(pragma_src), hl = strlen(thaw_test_metaball_source);
	char *src = malloc(pl + hl + sizeof(kernel_src));
	memcpy(src, pragma_src, pl);
	memcpy(src + pl, thaw_test_metaball_source, hl);
	memcpy(src + pl + hl, kernel_src, sizeof(kernel_src));
	/* The program exists only here: never the THAW_KERNEL_DIR override. */
	unsetenv("THAW_KERNEL_DIR");
	cl_device_fp_config fp = 0;
	clGetDeviceInfo(thaw_cl_device(cl), CL_DEVICE_SINGLE_FP_CONFIG, sizeof(fp), &fp, NULL);
	const char *opts = (fp & CL_FP_CORRECTLY_ROUNDED_DIVIDE_SQRT)
				   ? "-cl-fp32-correctly-rounded-divide-sqrt"
				   : "";
	cl_program prog = NULL;
	cl_kernel k = NULL;
	const char *names[] = {"metaball_rays"};
	if (thaw_cl_build(cl, src, "metaball_test.cl", opts, &prog, &err) != THAW_OK ||
	    thaw_cl_kernels(prog, names, 1, &k, &err) != THAW_OK) {
		fprintf(stderr, "metaball kernel: %s\n", err.message);
		thaw_test_failures++;
		free(src);
		if (prog)
			clReleaseProgram(prog);
		return;
	}
	free(src);
	cl_context ctx = thaw_cl_context(cl);
	cl_mem mc = buffer(ctx, 3 * s->n * sizeof(float), s->c);
	cl_mem mr = buffer(ctx, s->n * sizeof(float), s->r);
	cl_mem mq = buffer(ctx, s->n * sizeof(float), s->q);
	cl_mem mrays = buffer(ctx, 6 * s->nrays * sizeof(float), s->rays);
	cl_mem mout = buffer(ctx, 4 * s->nrays * sizeof(float), NULL);
	cl_mem mflags = buffer(ctx, s->nrays * sizeof(uint32_t), NULL);
	float *out = calloc(4 * s->nrays, sizeof(float));
	uint32_t *flags = calloc(s->nrays, sizeof(uint32_t));
	cl_uint n = s->n, nrays = s->nrays;
	CHECK(THAW_CL_LAUNCH(cl, k, s->nrays, &err, THAW_CL_ARG(mc), THAW_CL_ARG(mr),
			     THAW_CL_ARG(mq), THAW_CL_ARG(n), THAW_CL_ARG(mrays),
			     THAW_CL_ARG(nrays), THAW_CL_ARG(mout),
			     THAW_CL_ARG(mflags)) == THAW_OK);
	cl_command_queue queue = thaw_cl_queue(cl);
	CHECK(clEnqueueReadBuffer(queue, mout, CL_FALSE, 0, 4 * s->nrays * sizeof(float), out, 0,
				  NULL, NULL) == CL_SUCCESS);
	CHECK(clEnqueueReadBuffer(queue, mflags, CL_TRUE, 0, s->nrays * sizeof(uint32_t), flags, 0,
				  NULL, NULL) == CL_SUCCESS);
	uint32_t hits = 0, exits = 0, same = 0, bad = 0;
	double worst_t = 0.0, worst_n = 0.0;
	for (uint32_t i = 0; i < s->nrays; i++) {
		const float *o = s->rays + 6 * i;
		struct thaw_metaball_hit h;
		int got = thaw_metaball_hit_brute(s->c, s->r, s->q, s->n,
						  thaw_f3_make(o[0], o[1], o[2]),
						  thaw_f3_make(o[3], o[4], o[5]), 0.0f, 100.0f,
						  (struct thaw_metaball_params){0}, &h);
		uint32_t want = h.flags | (got ? 0x80000000u : 0u);
		if (flags[i] != want) {
			bad++;
			fprintf(stderr, "ray %u: flags CL %#x, C %#x\n", i, flags[i], want);
			continue;
		}
		if (!got)
			continue;
		hits++;
		exits += (h.flags & THAW_METABALL_EXIT) != 0;
		float cn[3] = {h.normal.x, h.normal.y, h.normal.z};
		same += out[4 * i] == h.t && memcmp(out + 4 * i + 1, cn, sizeof(cn)) == 0;
		worst_t = fmax(worst_t, fabs(out[4 * i] - h.t) / fmax(h.t, 1e-3));
		for (int a = 0; a < 3; a++)
			worst_n = fmax(worst_n, fabs(out[4 * i + 1 + a] - cn[a]));
	}
	/* the row: the 46th ball, past the cap of 32, found by resuming */
	float R = s->r[s->n - 1], r_eq = R / THAW_METABALL_R_PER_REQ;
	CHECK(flags[s->nrays - 1] & 0x80000000u);
	CHECK_NEAR(out[4 * (s->nrays - 1)], 2.0f * R + 3.0f * R * 45 - r_eq, 1e-5);
	printf("CL against C: %u rays, %u hits (%u exits), %u bit-identical, worst t %.2g (tol "
	       "%.1g), worst normal %.2g (tol %.1g), %u flags differ\n",
	       s->nrays, hits, exits, same, worst_t, TOL_T, worst_n, TOL_N, bad);
	CHECK(bad == 0);
	CHECK(hits > s->nrays / 2 && exits > s->nrays / 8);
	CHECK(worst_t <= TOL_T);
	CHECK(worst_n <= TOL_N);
	free(out);
	free(flags);
	clReleaseMemObject(mc);
	clReleaseMemObject(mr);
	clReleaseMemObject(mq);
	clReleaseMemObject(mrays);
	clReleaseMemObject(mout);
	clReleaseMemObject(mflags);
	clReleaseKernel(k);
	clReleaseProgram(prog);
}

int main(void)
{
	struct thaw_cl *cl = thaw_test_cl();
	if (cl) {
		struct scene s;
		make_scene(&s, 400, 2000);
		run_cl(cl, &s);
		free(s.c);
		free(s.r);
		free(s.q);
		free(s.rays);
	}
	thaw_cl_destroy(cl);
	return thaw_test_done();
}
