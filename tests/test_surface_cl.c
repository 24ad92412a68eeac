/*
 * The OpenCL surface passes against the C twin on a 16^3 lattice with
 * random latent heat: same triangle count, same triangle order, positions
 * and normals within the tolerances below, with the normals' blur at its
 * default, off, and at its widest.
 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "cltest.h"
#include "testutil.h"
#include "thaw/surface.h"

/* Both paths sum the same terms in the same order without FMA and with
 * correctly rounded sqrt and divide; what differs is cbrt (glibc's cbrtf
 * vs the OpenCL built-in, up to 2 ulp apart).  A field value off by a few
 * ulp moves a crossing by ulp / (f_b - f_a) of a spacing, and adjacent
 * vertex values differ by at least ~1e-3 except at rare near-ties; 1e-4
 * of a spacing covers that with room.  Measured on PoCL: 3e-6. */
#define POS_TOL_SPACINGS 1e-4
/* Normals are differences of neighbouring field values (a few ulp each
 * apart between the paths) over gradients of order 0.1 per spacing.
 * Measured on PoCL: 5e-6. */
#define NORMAL_TOL 1e-4

struct lattice {
	struct thaw_ice ice;
	int32_t cell[16 * 16 * 16];
	float latent[16 * 16 * 16], water[16 * 16 * 16];
	uint8_t alive[16 * 16 * 16];
};

/* A ragged ball of particles with random latent heat, some gone. */
static void make_lattice(struct lattice *l, int uniform)
{
	memset(l, 0, sizeof(*l));
	struct thaw_ice *ice = &l->ice;
	ice->dims[0] = ice->dims[1] = ice->dims[2] = 16;
	ice->origin[0] = 0.1f, ice->origin[1] = -0.2f, ice->origin[2] = 0.05f;
	ice->h = 0.01f;
	ice->density = 917.0f;
	ice->latent_heat = 333550.0f;
	ice->heat_capacity = 2090.0f;
	ice->cell = l->cell, ice->latent = l->latent, ice->water = l->water, ice->alive = l->alive;
	double et = (double)ice->latent_heat * ice->density * ice->h * ice->h * ice->h;
	for (int z = 0, c = 0; z < 16; z++)
		for (int y = 0; y < 16; y++)
			for (int x = 0; x < 16; x++, c++) {
				double dx = x - 7.5, dy = y - 7.5, dz = z - 7.5;
				l->cell[c] = -1;
				if (dx * dx + dy * dy + dz * dz > 42.0 || rand() % 5 == 0)
					continue;
				uint32_t j = ice->count++;
				double r = (rand() % 1000) / 1000.0;
				l->cell[c] = (int32_t)j;
				l->latent[j] = (float)(et * (uniform ? r : r * r * r));
				l->water[j] = (float)((rand() % 1000) / 1000.0 * ice->h * ice->h *
						      ice->h);
				l->alive[j] = rand() % 10 != 0;
			}
	ice->alive_count = ice->count;
}

struct bufs {
	cl_mem cell, latent, water, alive;
};

static void upload(struct thaw_cl *cl, const struct lattice *l, struct bufs *b)
{
	cl_context ctx = thaw_cl_context(cl);
	cl_mem_flags f = CL_MEM_READ_WRITE | CL_MEM_COPY_HOST_PTR;
	size_t n = l->ice.count ? l->ice.count : 1;
	cl_int rc[4];
	b->cell = clCreateBuffer(ctx, f, sizeof(l->cell), (void *)l->cell, &rc[0]);
	b->latent = clCreateBuffer(ctx, f, n * sizeof(float), (void *)l->latent, &rc[1]);
	b->water = clCreateBuffer(ctx, f, n * sizeof(float), (void *)l->water, &rc[2]);
	b->alive = clCreateBuffer(ctx, f, n, (void *)l->alive, &rc[3]);
	for (int i = 0; i < 4; i++)
		CHECK(rc[i] == CL_SUCCESS);
}

static void release(struct bufs *b)
{
	clReleaseMemObject(b->cell), clReleaseMemObject(b->latent);
	clReleaseMemObject(b->water), clReleaseMemObject(b->alive);
}

/* Run both paths on l with p; compare triangle by triangle. */
static void compare(struct thaw_cl *cl, const struct lattice *l,
		    const struct thaw_surface_params *p, const char *what)
{
	struct thaw_surface_cl *sc = NULL;
	struct thaw_surface_grid gref, gcl;
	struct bufs b;
	float *ref = NULL;
	uint32_t nref = 0, ncl = 0;
	CHECK(thaw_surface_extract_ref(&l->ice, p, &ref, &nref, &gref, NULL) == THAW_OK);
	CHECK(thaw_surface_cl_create(cl, &l->ice, p, &sc, NULL) == THAW_OK);
	if (!sc)
		return;
	upload(cl, l, &b);
	thaw_surface_grid_of(sc, &gcl);
	CHECK(!memcmp(&gref, &gcl, sizeof(gref)));
	CHECK(thaw_surface_cl_count(sc, &l->ice, b.cell, b.latent, b.water, b.alive, &ncl, NULL) ==
	      THAW_OK);
	CHECK(ncl == nref && nref > 0);
	size_t floats = (size_t)ncl * 18;
	cl_int rc;
	cl_mem out = clCreateBuffer(thaw_cl_context(cl), CL_MEM_READ_WRITE,
				    (floats ? floats : 1) * sizeof(float), NULL, &rc);
	float *got = calloc(floats ? floats : 1, sizeof(float));
	CHECK(thaw_surface_cl_emit(sc, out, NULL) == THAW_OK);
	CHECK(clEnqueueReadBuffer(thaw_cl_queue(cl), out, CL_TRUE, 0, floats * sizeof(float), got,
				  0, NULL, NULL) == CL_SUCCESS);
	double dpos = 0.0, dnor = 0.0;
	size_t exact = 0;
	for (size_t i = 0; ncl == nref && i < floats; i++) {
		double d = fabs((double)got[i] - ref[i]);
		if (i % 6 < 3)
			dpos = d > dpos ? d : dpos;
		else
			dnor = d > dnor ? d : dnor;
		exact += d == 0.0;
	}
	CHECK(dpos <= POS_TOL_SPACINGS * gref.spacing);
	CHECK(dnor <= NORMAL_TOL);
	fprintf(stderr,
		"%s: %u triangles, max |dp| %.3g spacings, max |dn| %.3g, %.1f %% floats "
		"bit-equal\n",
		what, ncl, dpos / gref.spacing, dnor, floats ? 100.0 * exact / floats : 100.0);

	/* An output buffer one triangle short is refused. */
	if (ncl > 1) {
		cl_mem small = clCreateBuffer(thaw_cl_context(cl), CL_MEM_READ_WRITE,
					      (floats - 18) * sizeof(float), NULL, &rc);
		CHECK(thaw_surface_cl_emit(sc, small, NULL) == THAW_ERR_RANGE);
		clReleaseMemObject(small);
	}
	free(got);
	free(ref);
	clReleaseMemObject(out);
	release(&b);
	thaw_surface_cl_destroy(sc);
}

/* Melting between counts: the same handle follows the buffers. */
static void test_recount(struct thaw_cl *cl, struct lattice *l)
{
	struct thaw_surface_cl *sc = NULL;
	struct bufs b;
	uint32_t n0 = 0, n1 = 0, nref = 0;
	float *ref = NULL;
	CHECK(thaw_surface_cl_create(cl, &l->ice, NULL, &sc, NULL) == THAW_OK);
	if (!sc)
		return;
	upload(cl, l, &b);
	CHECK(thaw_surface_cl_count(sc, &l->ice, b.cell, b.latent, b.water, b.alive, &n0, NULL) ==
	      0);
	for (uint32_t j = 0; j < l->ice.count; j += 3)
		l->alive[j] = 0;
	CHECK(clEnqueueWriteBuffer(thaw_cl_queue(cl), b.alive, CL_TRUE, 0, l->ice.count, l->alive,
				   0, NULL, NULL) == CL_SUCCESS);
	CHECK(thaw_surface_cl_count(sc, &l->ice, b.cell, b.latent, b.water, b.alive, &n1, NULL) ==
	      0);
	CHECK(thaw_surface_extract_ref(&l->ice, NULL, &ref, &nref, NULL, NULL) == THAW_OK);
	CHECK(n1 == nref && n1 != n0);
	free(ref);

	/* A different lattice is refused rather than read out of bounds. */
	struct thaw_ice other = l->ice;
	other.dims[2] = 8;
	CHECK(thaw_surface_cl_count(sc, &other, b.cell, b.latent, b.water, b.alive, &n1, NULL) ==
	      THAW_ERR_RANGE);
	CHECK(thaw_surface_cl_emit(sc, NULL, NULL) == THAW_ERR_INTERNAL);
	release(&b);
	thaw_surface_cl_destroy(sc);
}

static void test_empty(struct thaw_cl *cl, struct lattice *l)
{
	struct thaw_surface_cl *sc = NULL;
	struct bufs b;
	uint32_t n = 99;
	for (int i = 0; i < 16 * 16 * 16; i++)
		l->cell[i] = -1;
	l->ice.count = l->ice.alive_count = 0;
	CHECK(thaw_surface_cl_create(cl, &l->ice, NULL, &sc, NULL) == THAW_OK);
	if (!sc)
		return;
	upload(cl, l, &b);
	CHECK(thaw_surface_cl_count(sc, &l->ice, b.cell, b.latent, b.water, b.alive, &n, NULL) ==
	      0);
	CHECK(n == 0);
	CHECK(thaw_surface_cl_emit(sc, NULL, NULL) == THAW_OK);
	release(&b);
	thaw_surface_cl_destroy(sc);
}

int main(void)
{
	struct thaw_cl *cl = thaw_test_cl();
	if (!cl)
		return thaw_test_done();
	fprintf(stderr, "device: %s\n", thaw_cl_describe(cl));
	struct lattice *l = malloc(sizeof(*l));
	srand(2024);
	make_lattice(l, 0);
	compare(cl, l, NULL, "default");
	compare(cl, l, &(struct thaw_surface_params){.cells_per_voxel = 2}, "2 cells per voxel");
	compare(cl, l, &(struct thaw_surface_params){.use_water = 1, .support = 2.0f},
		"water, R = 2h");
	/* the normals' blur: without it, and the widest at c = 2 (24 taps a side) */
	compare(cl, l, &(struct thaw_surface_params){.normal_sigma = THAW_SURFACE_RAW_NORMALS},
		"raw normals");
	compare(cl, l,
		&(struct thaw_surface_params){.cells_per_voxel = 2,
					      .normal_sigma = THAW_SURFACE_MAX_NORMAL_SIGMA},
		"sigma 2, 2 cells per voxel");
	make_lattice(l, 1);
	compare(cl, l, NULL, "uniform E_ratio");
	make_lattice(l, 0);
	test_recount(cl, l);
	test_empty(cl, l);
	free(l);
	thaw_cl_destroy(cl);
	return thaw_test_done();
}
