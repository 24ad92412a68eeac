/*
 * OpenCL path of the surface stage: field, counts and their scan
 * (thaw_cl_scan_enqueue) in pass 1, triangles in pass 2.
 */
#include <stdlib.h>
#include <string.h>

#include "surface_priv.h"

extern const char thaw_surface_cl_source[];

_Static_assert(sizeof(struct thaw_surface_k) == (18 + THAW_SURFACE_MAX_NRADIUS + 1) * 4,
	       "kernel parameter block must be packed");

enum surface_kernel { SK_STRENGTH, SK_FIELD, SK_BLUR, SK_COUNT, SK_EMIT, SK_KERNELS };
/* clang-format off */
static const char *const kernel_names[SK_KERNELS] = {
	[SK_STRENGTH] = "surface_strength",
	[SK_FIELD] = "surface_field",
	[SK_BLUR] = "surface_blur",
	[SK_COUNT] = "surface_count",
	[SK_EMIT] = "surface_emit",
};
/* clang-format on */

struct thaw_surface_cl {
	struct thaw_cl *cl;
	struct thaw_surface_params params;
	struct thaw_surface_k k;
	struct thaw_surface_grid grid;
	cl_program prog;
	cl_kernel kern[SK_KERNELS];
	cl_mem table, field;
	cl_mem blur[2];	 /* the normals' field and the blur's scratch; NULL without a blur */
	cl_mem strength; /* E_j per particle, strength_cap of them */
	uint32_t strength_cap;
	cl_mem offsets; /* per-cell counts, scanned in place; ncells + 1 */
	struct thaw_cl_scan *scan;
	uint32_t total;
	int counted;
};

static enum thaw_status make_buffer(struct thaw_surface_cl *sc, size_t bytes, void *host,
				    cl_mem *out, struct thaw_error *err)
{
	cl_int rc;
	cl_mem_flags fl = CL_MEM_READ_WRITE | (host ? CL_MEM_COPY_HOST_PTR : 0);
	*out = clCreateBuffer(thaw_cl_context(sc->cl), fl, bytes, host, &rc);
	return thaw_cl_check(rc, "clCreateBuffer (surface)", err);
}

enum thaw_status thaw_surface_cl_create(struct thaw_cl *cl, const struct thaw_ice *ice,
					const struct thaw_surface_params *p,
					struct thaw_surface_cl **out, struct thaw_error *err)
{
	enum thaw_status st;
	*out = NULL;
	struct thaw_surface_cl *sc = calloc(1, sizeof(*sc));
	thaw_i32 *table = malloc(sizeof(thaw_i32) * THAW_SURFACE_CASES * THAW_SURFACE_STRIDE);
	if (!sc || !table) {
		st = thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
		goto err_alloc;
	}
	sc->cl = cl;
	sc->params = p ? *p : (struct thaw_surface_params){0};
	if ((st = surface_setup(ice, &sc->params, &sc->k, &sc->grid, err)))
		goto err_alloc;
	/* Resolved once: each count re-runs the setup, and deriving the iso
	 * costs a lattice sum. */
	sc->params.support = sc->k.support;
	sc->params.iso = sc->k.iso;
	if (surface_mc_table(table)) {
		st = thaw_error_set(err, THAW_ERR_INTERNAL, NULL, 0, 0, NULL,
				    "surface: case table generator failed its checks");
		goto err_alloc;
	}
	if ((st = thaw_cl_build(cl, thaw_surface_cl_source, "surface.cl",
				"-cl-fp32-correctly-rounded-divide-sqrt", &sc->prog, err)))
		goto err_alloc;
	if ((st = thaw_cl_kernels(sc->prog, kernel_names, SK_KERNELS, sc->kern, err)))
		goto err_kernels;

	size_t tbytes = sizeof(thaw_i32) * THAW_SURFACE_CASES * THAW_SURFACE_STRIDE;
	if ((st = make_buffer(sc, tbytes, table, &sc->table, err)) ||
	    (st = make_buffer(sc, surface_vertex_count(&sc->k) * sizeof(float), NULL, &sc->field,
			      err)))
		goto err_buffers;
	for (int i = 0; i < 2 && sc->k.nradius > 0; i++)
		if ((st = make_buffer(sc, surface_vertex_count(&sc->k) * sizeof(float), NULL,
				      &sc->blur[i], err)))
			goto err_buffers;
	size_t n = surface_cell_count(&sc->k) + 1;
	if ((st = make_buffer(sc, n * sizeof(cl_uint), NULL, &sc->offsets, err)) ||
	    (st = thaw_cl_scan_create(cl, n, &sc->scan, err)))
		goto err_buffers;
	free(table);
	*out = sc;
	return THAW_OK;

err_buffers:
	thaw_surface_cl_destroy(sc);
	free(table);
	return st;
err_kernels:
	clReleaseProgram(sc->prog);
err_alloc:
	free(sc);
	free(table);
	return st;
}

enum thaw_status thaw_surface_cl_count(struct thaw_surface_cl *sc, const struct thaw_ice *ice,
				       cl_mem cell, cl_mem latent, cl_mem water, cl_mem alive,
				       uint32_t *tri_count, struct thaw_error *err)
{
	struct thaw_surface_k k;
	enum thaw_status st;
	*tri_count = 0;
	sc->counted = 0;
	if ((st = surface_setup(ice, &sc->params, &k, NULL, err)))
		return st;
	if (memcmp(k.dims, sc->k.dims, sizeof(k.dims)) || memcmp(k.lat, sc->k.lat, sizeof(k.lat)) ||
	    memcmp(k.gorigin, sc->k.gorigin, sizeof(k.gorigin)) || k.spacing != sc->k.spacing)
		return thaw_error_set(
			err, THAW_ERR_RANGE, NULL, 0, 0, "ice.dims",
			"surface: lattice differs from the one the surface was created for");
	sc->k = k;
	cl_uint np = ice->count;
	if (np > sc->strength_cap || !sc->strength) {
		if (sc->strength)
			clReleaseMemObject(sc->strength);
		sc->strength = NULL;
		sc->strength_cap = np;
		if ((st = make_buffer(sc, (np ? np : 1) * sizeof(float), NULL, &sc->strength, err)))
			return st;
	}

	cl_uint nv = (cl_uint)surface_vertex_count(&k), nc = (cl_uint)surface_cell_count(&k);
	/* counts[nc] = 0, so the scan leaves the total in offsets[nc]. */
	if ((st = THAW_CL_LAUNCH(sc->cl, sc->kern[SK_STRENGTH], np, err, THAW_CL_ARG(k),
				 THAW_CL_ARG(np), THAW_CL_ARG(latent), THAW_CL_ARG(water),
				 THAW_CL_ARG(alive), THAW_CL_ARG(sc->strength))) ||
	    (st = THAW_CL_LAUNCH(sc->cl, sc->kern[SK_FIELD], nv, err, THAW_CL_ARG(k),
				 THAW_CL_ARG(nv), THAW_CL_ARG(cell), THAW_CL_ARG(sc->strength),
				 THAW_CL_ARG(sc->field))) ||
	    (st = THAW_CL_LAUNCH(sc->cl, sc->kern[SK_COUNT], (size_t)nc + 1, err, THAW_CL_ARG(k),
				 THAW_CL_ARG(nc), THAW_CL_ARG(sc->field), THAW_CL_ARG(sc->table),
				 THAW_CL_ARG(sc->offsets))) ||
	    (st = thaw_cl_scan_enqueue(sc->scan, sc->offsets, (size_t)nc + 1, err)))
		return st;
	cl_uint total = 0;
	cl_int rc =
		clEnqueueReadBuffer(thaw_cl_queue(sc->cl), sc->offsets, CL_TRUE,
				    nc * sizeof(cl_uint), sizeof(cl_uint), &total, 0, NULL, NULL);
	if ((st = thaw_cl_check(rc, "reading the triangle count", err)))
		return st;
	sc->total = total;
	sc->counted = 1;
	*tri_count = total;
	return THAW_OK;
}

enum thaw_status thaw_surface_cl_emit(struct thaw_surface_cl *sc, cl_mem verts_out,
				      struct thaw_error *err)
{
	enum thaw_status st;
	if (!sc->counted)
		return thaw_error_set(err, THAW_ERR_INTERNAL, NULL, 0, 0, NULL,
				      "surface: emit without a successful count");
	if (sc->total == 0)
		return THAW_OK;
	size_t need = (size_t)sc->total * THAW_SURFACE_FLOATS_PER_TRI * sizeof(float), have = 0;
	cl_int rc = verts_out
			    ? clGetMemObjectInfo(verts_out, CL_MEM_SIZE, sizeof(have), &have, NULL)
			    : CL_INVALID_MEM_OBJECT;
	if ((st = thaw_cl_check(rc, "surface output buffer", err)))
		return st;
	if (have < need)
		return thaw_error_set(
			err, THAW_ERR_RANGE, NULL, 0, 0, NULL,
			"surface: output buffer holds %zu bytes, %u triangles need %zu", have,
			sc->total, need);
	cl_uint nc = (cl_uint)surface_cell_count(&sc->k);
	cl_uint nv = (cl_uint)surface_vertex_count(&sc->k);
	cl_mem nfield = sc->field;
	if (sc->k.nradius > 0) {
		/* the normals' blur, x: field -> blur[0], y: -> blur[1], z: -> blur[0] */
		cl_mem src[3] = {sc->field, sc->blur[0], sc->blur[1]};
		cl_mem dst[3] = {sc->blur[0], sc->blur[1], sc->blur[0]};
		for (cl_int axis = 0; axis < 3; axis++)
			if ((st = THAW_CL_LAUNCH(sc->cl, sc->kern[SK_BLUR], nv, err,
						 THAW_CL_ARG(sc->k), THAW_CL_ARG(nv),
						 THAW_CL_ARG(axis), THAW_CL_ARG(src[axis]),
						 THAW_CL_ARG(dst[axis]))))
				return st;
		nfield = sc->blur[0];
	}
	return THAW_CL_LAUNCH(sc->cl, sc->kern[SK_EMIT], nc, err, THAW_CL_ARG(sc->k),
			      THAW_CL_ARG(nc), THAW_CL_ARG(sc->field), THAW_CL_ARG(nfield),
			      THAW_CL_ARG(sc->table), THAW_CL_ARG(sc->offsets),
			      THAW_CL_ARG(verts_out));
}

void thaw_surface_grid_of(const struct thaw_surface_cl *sc, struct thaw_surface_grid *grid)
{
	*grid = sc->grid;
}

void thaw_surface_cl_destroy(struct thaw_surface_cl *sc)
{
	if (!sc)
		return;
	thaw_cl_scan_destroy(sc->scan);
	if (sc->offsets)
		clReleaseMemObject(sc->offsets);
	if (sc->field)
		clReleaseMemObject(sc->field);
	for (int i = 0; i < 2; i++)
		if (sc->blur[i])
			clReleaseMemObject(sc->blur[i]);
	if (sc->strength)
		clReleaseMemObject(sc->strength);
	if (sc->table)
		clReleaseMemObject(sc->table);
	for (int i = 0; i < SK_KERNELS; i++)
		if (sc->kern[i])
			clReleaseKernel(sc->kern[i]);
	if (sc->prog)
		clReleaseProgram(sc->prog);
	free(sc);
}
