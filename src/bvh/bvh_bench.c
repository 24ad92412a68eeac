/*
 * src/bvh/bvh_bench.c — build time of the C and OpenCL LBVH for the
 * triangle (or, after --spheres, sphere) counts on the command line
 * (docs/bvh.md quotes its output).
 *
 *   bvh_bench 10000 100000 1000000
 *   bvh_bench --spheres 1000 10000 100000
 *
 * CL time is enqueue to clFinish of one build with the primitives already
 * on the device, as the pipeline runs it; each figure is the median of
 * several frames after one warm-up build.  Two inputs per count: "grid",
 * one primitive per cell in x-fastest order as marching cubes emits
 * triangles and the water stage's neighbour grid orders particles
 * (spatially coherent), and "shuffled", the same primitives in random order
 * (every leaf box read is a cache miss).
 */
#include "thaw/bvh.h"

#include <stdlib.h>
#include <string.h>

#define FRAMES 7

static uint64_t rng_state = 0x853c49e6748fea9bull;

static float frand(void)
{
	rng_state ^= rng_state << 13;
	rng_state ^= rng_state >> 7;
	rng_state ^= rng_state << 17;
	return (float)(rng_state >> 40) / (float)(1 << 24);
}

/* One small triangle per cell of an m^3 grid over the unit cube. */
static void make_grid_soup(float *v, uint32_t n)
{
	uint32_t m = (uint32_t)ceilf(cbrtf((float)n));
	float cell = 1.0f / (float)m;
	for (uint32_t i = 0; i < n; i++) {
		uint32_t c[3] = {i % m, i / m % m, i / m / m};
		for (int k = 0; k < 3; k++)
			for (int a = 0; a < 3; a++)
				v[((size_t)i * 3 + k) * THAW_BVH_VERTEX_FLOATS + a] =
					((float)c[a] + frand()) * cell;
	}
}

/* One sphere per cell, of radius up to one cell (neighbours overlap, as
 * SPH particles at rest do). */
static void make_grid_spheres(float *v, uint32_t n)
{
	uint32_t m = (uint32_t)ceilf(cbrtf((float)n));
	float cell = 1.0f / (float)m;
	for (uint32_t i = 0; i < n; i++) {
		uint32_t c[3] = {i % m, i / m % m, i / m / m};
		float *s = v + (size_t)i * THAW_BVH_SPHERE_FLOATS;
		for (int a = 0; a < 3; a++)
			s[a] = ((float)c[a] + frand()) * cell;
		s[3] = (0.5f + 0.5f * frand()) * cell;
	}
}

static void shuffle(float *v, uint32_t n, size_t floats)
{
	float tmp[THAW_BVH_TRI_FLOATS];
	for (uint32_t i = n - 1; i > 0; i--) {
		uint32_t j = (uint32_t)(frand() * (float)(i + 1)) % (i + 1);
		float *a = v + (size_t)i * floats;
		float *b = v + (size_t)j * floats;
		memcpy(tmp, a, floats * sizeof(float));
		memcpy(a, b, floats * sizeof(float));
		memcpy(b, tmp, floats * sizeof(float));
	}
}

static int cmp_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;
	return (x > y) - (x < y);
}

static double median(double *t, int n)
{
	qsort(t, (size_t)n, sizeof(*t), cmp_double);
	return t[n / 2];
}

static const float scene_lo[3] = {0, 0, 0}, scene_hi[3] = {1, 1, 1};

/* Median C build time in ms, or -1 on failure. */
static double time_ref(const float *v, uint32_t n, int spheres, struct thaw_bvh_node *nodes)
{
	struct thaw_error err = {0};
	double t[FRAMES];
	for (int f = 0; f < FRAMES; f++) {
		double t0 = thaw_now_ms();
		enum thaw_status st =
			spheres ? thaw_bvh_build_spheres_ref(v, n, scene_lo, scene_hi, nodes, &err)
				: thaw_bvh_build_ref(v, n, scene_lo, scene_hi, nodes, &err);
		if (st)
			return thaw_error_print(&err, stderr), -1;
		t[f] = thaw_now_ms() - t0;
	}
	return median(t, FRAMES);
}

/* Median CL build time in ms (primitives uploaded beforehand), -1 on failure. */
static double time_cl(struct thaw_cl *cl, struct thaw_bvh_cl *bc, const float *v, uint32_t n,
		      int spheres)
{
	struct thaw_error err = {0};
	cl_int rc_v, rc_n;
	size_t vbytes = (size_t)n * (spheres ? THAW_BVH_SPHERE_FLOATS : THAW_BVH_TRI_FLOATS) *
			sizeof(float);
	size_t nbytes = thaw_bvh_node_count(n) * sizeof(struct thaw_bvh_node);
	cl_context ctx = thaw_cl_context(cl);
	cl_mem vm = clCreateBuffer(ctx, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, vbytes, (void *)v,
				   &rc_v);
	cl_mem nm = clCreateBuffer(ctx, CL_MEM_READ_WRITE, nbytes, NULL, &rc_n);
	double t[FRAMES], result = -1;
	if (rc_v != CL_SUCCESS || rc_n != CL_SUCCESS)
		goto out;
	for (int f = -1; f < FRAMES; f++) { /* frame -1 warms up and sizes the scratch */
		double t0 = thaw_now_ms();
		enum thaw_status st =
			spheres ? thaw_bvh_cl_build_spheres(bc, vm, n, scene_lo, scene_hi, nm, &err)
				: thaw_bvh_cl_build(bc, vm, n, scene_lo, scene_hi, nm, &err);
		if (st) {
			thaw_error_print(&err, stderr);
			goto out;
		}
		clFinish(thaw_cl_queue(cl));
		if (f >= 0)
			t[f] = thaw_now_ms() - t0;
	}
	result = median(t, FRAMES);
out:
	if (vm)
		clReleaseMemObject(vm);
	if (nm)
		clReleaseMemObject(nm);
	return result;
}

int main(int argc, char **argv)
{
	struct thaw_error err = {0};
	struct thaw_cl *cl = NULL;
	struct thaw_bvh_cl *bc = NULL;
	if (thaw_cl_create(&(struct thaw_cl_desc){0}, &cl, &err) ||
	    thaw_bvh_cl_create(cl, &bc, &err)) {
		thaw_error_print(&err, stderr);
		thaw_cl_destroy(cl);
		cl = NULL; /* C timings only */
	}
	int spheres = argc > 1 && strcmp(argv[1], "--spheres") == 0;
	size_t floats = spheres ? THAW_BVH_SPHERE_FLOATS : THAW_BVH_TRI_FLOATS;
	printf("device: %s\n", cl ? thaw_cl_describe(cl) : "none");
	printf("%10s %9s %10s %10s %8s\n", spheres ? "spheres" : "triangles", "order", "C ms",
	       "CL ms", "C/CL");
	int status = 0, counts = argc - 1 - spheres;
	for (int run = 0; run < 2 * counts && !status; run++) {
		uint32_t n = (uint32_t)strtoul(argv[1 + spheres + run / 2], NULL, 10);
		int shuffled = run % 2;
		float *v = malloc((size_t)n * floats * sizeof(float) + sizeof(float));
		struct thaw_bvh_node *nodes = malloc((thaw_bvh_node_count(n) + 1) * sizeof(*nodes));
		if (v && nodes && n > 0) {
			if (spheres)
				make_grid_spheres(v, n);
			else
				make_grid_soup(v, n);
			if (shuffled)
				shuffle(v, n, floats);
			double c_ms = time_ref(v, n, spheres, nodes);
			double g_ms = cl ? time_cl(cl, bc, v, n, spheres) : 0;
			status = c_ms < 0 || g_ms < 0 ? 3 : 0;
			printf("%10u %9s %10.2f %10.2f %8.2f\n", n, shuffled ? "shuffled" : "grid",
			       c_ms, g_ms, g_ms > 0 ? c_ms / g_ms : 0.0);
		}
		free(v);
		free(nodes);
	}
	thaw_bvh_cl_destroy(bc);
	thaw_cl_destroy(cl);
	return status;
}
