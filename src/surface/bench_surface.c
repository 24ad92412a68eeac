/*
 * Marching-cubes extract time, C twin vs OpenCL, on voxelized balls of
 * 32^3 and 64^3 lattices with a little latent heat everywhere (a frame
 * early in a melt).  Run with `meson test -C build --benchmark` or directly.
 * Prints the median of REPS runs; without OpenCL, the C column only.  Each
 * configuration runs twice, with the raw -grad Phi normals and with the
 * default blurred ones, back to back: the blur's cost.
 */
#include <stdlib.h>
#include <string.h>

#include "surface_priv.h"

#define REPS 7

struct ball {
	struct thaw_ice ice;
	int32_t *cell;
	float *latent, *water;
	uint8_t *alive;
};

static void make_ball(struct ball *b, int n)
{
	size_t cells = (size_t)n * n * n;
	memset(b, 0, sizeof(*b));
	b->cell = malloc(cells * sizeof(int32_t));
	b->latent = calloc(cells, sizeof(float));
	b->water = calloc(cells, sizeof(float));
	b->alive = calloc(cells, 1);
	struct thaw_ice *ice = &b->ice;
	ice->dims[0] = ice->dims[1] = ice->dims[2] = n;
	ice->h = 1.0f / (float)n;
	ice->density = 917.0f;
	ice->latent_heat = 333550.0f;
	ice->cell = b->cell, ice->latent = b->latent, ice->water = b->water, ice->alive = b->alive;
	double r = n / 2.0 - 1.0, et = 333550.0 * 917.0 * ice->h * ice->h * ice->h;
	srand(5);
	for (int z = 0, c = 0; z < n; z++)
		for (int y = 0; y < n; y++)
			for (int x = 0; x < n; x++, c++) {
				double dx = x + 0.5 - n / 2.0, dy = y + 0.5 - n / 2.0,
				       dz = z + 0.5 - n / 2.0;
				b->cell[c] = -1;
				if (dx * dx + dy * dy + dz * dz >= r * r)
					continue;
				uint32_t j = ice->count++;
				b->cell[c] = (int32_t)j;
				b->alive[j] = 1;
				b->latent[j] = (float)(et * 0.01 * (rand() % 100) / 100.0);
			}
	ice->alive_count = ice->count;
}

static int cmp_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;
	return x < y ? -1 : x > y;
}

static double median(double *t)
{
	qsort(t, REPS, sizeof(*t), cmp_double);
	return t[REPS / 2];
}

static double time_ref(const struct ball *b, const struct thaw_surface_params *p, uint32_t *tris)
{
	double t[REPS];
	for (int i = 0; i < REPS; i++) {
		float *v = NULL;
		double t0 = thaw_now_ms();
		if (thaw_surface_extract_ref(&b->ice, p, &v, tris, NULL, NULL))
			return -1.0;
		t[i] = thaw_now_ms() - t0;
		free(v);
	}
	return median(t);
}

static double time_cl(struct thaw_cl *cl, const struct ball *b, const struct thaw_surface_params *p,
		      uint32_t *tris)
{
	struct thaw_surface_cl *sc = NULL;
	cl_context ctx = thaw_cl_context(cl);
	cl_command_queue q = thaw_cl_queue(cl);
	cl_mem_flags f = CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR;
	size_t cells = (size_t)b->ice.dims[0] * b->ice.dims[1] * b->ice.dims[2];
	cl_int rc = CL_SUCCESS;
	cl_mem cell = clCreateBuffer(ctx, f, cells * 4, b->cell, &rc);
	cl_mem latent = clCreateBuffer(ctx, f, b->ice.count * 4, b->latent, &rc);
	cl_mem water = clCreateBuffer(ctx, f, b->ice.count * 4, b->water, &rc);
	cl_mem alive = clCreateBuffer(ctx, f, b->ice.count, b->alive, &rc);
	cl_mem out = NULL;
	double t[REPS], result = -1.0;
	if (rc != CL_SUCCESS || thaw_surface_cl_create(cl, &b->ice, p, &sc, NULL))
		goto out;
	for (int i = -1; i < REPS; i++) { /* i = -1 warms the kernels up */
		double t0 = thaw_now_ms();
		if (thaw_surface_cl_count(sc, &b->ice, cell, latent, water, alive, tris, NULL))
			goto out;
		if (!out)
			out = clCreateBuffer(ctx, CL_MEM_WRITE_ONLY,
					     (size_t)*tris * 18 * sizeof(float) + 4, NULL, &rc);
		if (thaw_surface_cl_emit(sc, out, NULL) || clFinish(q) != CL_SUCCESS)
			goto out;
		if (i >= 0)
			t[i] = thaw_now_ms() - t0;
	}
	result = median(t);
out:
	if (out)
		clReleaseMemObject(out);
	clReleaseMemObject(cell), clReleaseMemObject(latent);
	clReleaseMemObject(water), clReleaseMemObject(alive);
	thaw_surface_cl_destroy(sc);
	return result;
}

int main(void)
{
	struct thaw_cl *cl = NULL;
	struct thaw_error err = {0};
	if (thaw_cl_create(NULL, &cl, &err))
		fprintf(stderr, "no OpenCL (%s): C twin only\n", err.message);
	else
		printf("device: %s\n", thaw_cl_describe(cl));
	printf("lattice  cpv  normals  particles  triangles  C ms     CL ms\n");
	static const int sizes[] = {32, 64};
	for (int s = 0; s < 2; s++)
		for (int cpv = 1; cpv <= 2; cpv++)
			/* the raw -grad Phi, then the default blurred normals */
			for (int blur = 0; blur <= 1; blur++) {
				struct ball b;
				struct thaw_surface_params p = {
					.cells_per_voxel = cpv,
					.normal_sigma = blur ? 0.0f : THAW_SURFACE_RAW_NORMALS};
				uint32_t tr = 0, tc = 0;
				make_ball(&b, sizes[s]);
				double ms_ref = time_ref(&b, &p, &tr);
				double ms_cl = cl ? time_cl(cl, &b, &p, &tc) : -1.0;
				printf("%4d^3   %d    %-7s  %8u   %8u   %7.2f  %7.2f%s\n", sizes[s],
				       cpv, blur ? "blurred" : "raw", b.ice.count, tr, ms_ref,
				       ms_cl, cl && tc != tr ? "  (CL count differs!)" : "");
				free(b.cell), free(b.latent), free(b.water), free(b.alive);
			}
	thaw_cl_destroy(cl);
	return 0;
}
