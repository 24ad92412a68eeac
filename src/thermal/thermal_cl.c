/*
 * thermal_cl.c — the OpenCL path of the thermal stage.  The ice arrays stay
 * in device buffers; a call enqueues, per step, the photon kernels of each
 * active source and two kernels per substep, then the neighbour pass, and
 * (when totals are wanted) the tally and one blocking read.
 */
#include <stdlib.h>
#include <string.h>

#include "thermal_cl_priv.h"

extern const char thaw_thermal_cl_source[];

static const char *const thermal_kernel_names[THERMAL_K_COUNT] = {
	[THERMAL_K_PHOTONS] = "thermal_photons",       [THERMAL_K_DEPOSIT] = "thermal_deposit",
	[THERMAL_K_GATHER] = "thermal_gather",	       [THERMAL_K_APPLY] = "thermal_apply",
	[THERMAL_K_NEIGHBOURS] = "thermal_neighbours", [THERMAL_K_TALLY] = "thermal_tally",
};

static enum thaw_status make_buffer(struct thaw_thermal_cl *tc, size_t size, const void *host,
				    cl_mem *out, const char *what, struct thaw_error *err)
{
	cl_int rc;
	/* A zero-sized CL buffer is invalid; an empty ice still gets one. */
	cl_mem_flags flags = CL_MEM_READ_WRITE | (host && size ? CL_MEM_COPY_HOST_PTR : 0);
	*out = clCreateBuffer(thaw_cl_context(tc->cl), flags, size ? size : 16,
			      size ? (void *)host : NULL, &rc);
	return thaw_cl_check(rc, what, err);
}

static void release(cl_mem *m)
{
	if (*m)
		clReleaseMemObject(*m);
	*m = NULL;
}

void thaw_thermal_cl_destroy(struct thaw_thermal_cl *tc)
{
	if (!tc)
		return;
	release(&tc->counts);
	for (int i = THERMAL_S_COUNT - 1; i >= 0; i--)
		release(&tc->scratch[i]);
	cl_mem *b[] = {&tc->buf.alive, &tc->buf.water, &tc->buf.latent, &tc->buf.temperature,
		       &tc->buf.cell,  &tc->buf.nbr,   &tc->buf.ijk};
	for (size_t i = 0; i < sizeof(b) / sizeof(b[0]); i++)
		release(b[i]);
	for (int i = 0; i < THERMAL_K_COUNT; i++)
		if (tc->kern[i])
			clReleaseKernel(tc->kern[i]);
	if (tc->prog)
		clReleaseProgram(tc->prog);
	free(tc->host_counts);
	free(tc->host_partial);
	free(tc->host_air);
	free(tc);
}

static enum thaw_status upload(struct thaw_thermal_cl *tc, const struct thaw_ice *ice,
			       struct thaw_error *err)
{
	size_t n = ice->count, f = sizeof(float), g = tc->groups;
	size_t cells = (size_t)ice->dims[0] * ice->dims[1] * ice->dims[2];
	struct {
		size_t size;
		const void *host;
		cl_mem *out;
		const char *what;
	} b[] = {
		{3 * n * sizeof(int32_t), ice->ijk, &tc->buf.ijk, "ijk buffer"},
		{6 * n * sizeof(int32_t), ice->nbr, &tc->buf.nbr, "nbr buffer"},
		{cells * sizeof(int32_t), ice->cell, &tc->buf.cell, "cell buffer"},
		{n * f, ice->temperature, &tc->buf.temperature, "temperature buffer"},
		{n * f, ice->latent, &tc->buf.latent, "latent buffer"},
		{n * f, ice->water, &tc->buf.water, "water buffer"},
		{n, ice->alive, &tc->buf.alive, "alive buffer"},
		{n * f, NULL, &tc->scratch[THERMAL_S_Q], "heat buffer"},
		{n * f, NULL, &tc->scratch[THERMAL_S_CARRY], "carry buffer"},
		{n * f, NULL, &tc->scratch[THERMAL_S_PHOTON], "photon heat buffer"},
		{n * sizeof(cl_uint), NULL, &tc->scratch[THERMAL_S_HITS], "photon hit buffer"},
		{n * f, NULL, &tc->scratch[THERMAL_S_T0], "snapshot buffer"},
		{n * f, NULL, &tc->scratch[THERMAL_S_E0], "snapshot buffer"},
		{n, NULL, &tc->scratch[THERMAL_S_ALIVE0], "snapshot buffer"},
		{g * sizeof(struct thaw_thermal_partial), NULL, &tc->scratch[THERMAL_S_PARTIAL],
		 "tally buffer"},
		{2 * g * f, NULL, &tc->scratch[THERMAL_S_AIR], "air sum buffer"},
		{sizeof(tc->offs), NULL, &tc->scratch[THERMAL_S_OFFSETS], "stencil buffer"},
		{2 * n * f, NULL, &tc->scratch[THERMAL_S_AREA], "area buffer"}, /* a0, p */
		{n, NULL, &tc->scratch[THERMAL_S_DIRTY], "area mark buffer"},
	};
	for (size_t i = 0; i < sizeof(b) / sizeof(b[0]); i++) {
		enum thaw_status rc =
			make_buffer(tc, b[i].size, b[i].host, b[i].out, b[i].what, err);
		if (rc)
			return rc;
	}
	/* Photon heat and hits start at zero and each pass leaves them so. */
	cl_command_queue q = thaw_cl_queue(tc->cl);
	const cl_uint zero = 0;
	cl_int rc = CL_SUCCESS;
	if (n) {
		rc = clEnqueueFillBuffer(q, tc->scratch[THERMAL_S_PHOTON], &zero, sizeof(zero), 0,
					 n * f, 0, NULL, NULL);
		if (rc == CL_SUCCESS)
			rc = clEnqueueFillBuffer(q, tc->scratch[THERMAL_S_HITS], &zero,
						 sizeof(zero), 0, n * sizeof(cl_uint), 0, NULL,
						 NULL);
	}
	return thaw_cl_check(rc, "clEnqueueFillBuffer (photon buffers)", err);
}

/* Correctly rounded / and sqrt are what keeps the paths bit for bit. */
static const char *build_options(struct thaw_cl *cl)
{
	cl_device_fp_config fp = 0;
	clGetDeviceInfo(thaw_cl_device(cl), CL_DEVICE_SINGLE_FP_CONFIG, sizeof(fp), &fp, NULL);
	return fp & CL_FP_CORRECTLY_ROUNDED_DIVIDE_SQRT ? " -cl-fp32-correctly-rounded-divide-sqrt"
							: "";
}

enum thaw_status thaw_thermal_cl_create(struct thaw_cl *cl, const struct thaw_ice *ice,
					struct thaw_thermal_cl **out, struct thaw_error *err)
{
	enum thaw_status rc;
	struct thaw_thermal_k k;
	*out = NULL;
	if (!cl || !ice)
		return thaw_error_set(err, THAW_ERR_USAGE, NULL, 0, 0, NULL,
				      "thermal: need a CL context and an ice");
	struct thermal_material mat = thermal_material_of(ice);
	rc = thermal_setup_material(&mat, &k, err);
	if (rc)
		return rc;
	if (ice->count && (!ice->ijk || !ice->nbr || !ice->cell || !ice->temperature ||
			   !ice->latent || !ice->water || !ice->alive))
		return thaw_error_set(err, THAW_ERR_USAGE, NULL, 0, 0, NULL,
				      "thermal: ice has %u particles but missing arrays",
				      ice->count);

	struct thaw_thermal_cl *tc = calloc(1, sizeof(*tc));
	if (!tc)
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
	tc->cl = cl;
	tc->mat = mat;
	tc->count = ice->count;
	tc->offs_count = -1; /* nothing uploaded yet */
	tc->groups = thaw_cl_global_size(ice->count) / THAW_CL_LOCAL_SIZE;
	tc->host_partial = calloc(tc->groups + 1, sizeof(*tc->host_partial));
	tc->host_air = calloc(2 * tc->groups + 2, sizeof(*tc->host_air));
	if (!tc->host_partial || !tc->host_air) {
		rc = thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
		goto err_tc;
	}
	rc = upload(tc, ice, err);
	if (rc)
		goto err_tc;
	char opts[128];
	snprintf(opts, sizeof(opts), "-DTHAW_LOCAL_SIZE=%d%s", THAW_CL_LOCAL_SIZE,
		 build_options(cl));
	rc = thaw_cl_build(cl, thaw_thermal_cl_source, "thermal.cl", opts, &tc->prog, err);
	if (rc)
		goto err_tc;
	rc = thaw_cl_kernels(tc->prog, thermal_kernel_names, THERMAL_K_COUNT, tc->kern, err);
	if (rc) {
		memset(tc->kern, 0, sizeof(tc->kern));
		goto err_tc;
	}
	*out = tc;
	return THAW_OK;

err_tc:
	thaw_thermal_cl_destroy(tc);
	return rc;
}

const struct thaw_ice_buffers *thaw_thermal_cl_buffers(const struct thaw_thermal_cl *tc)
{
	return &tc->buf;
}

enum thaw_status thaw_thermal_cl_read(struct thaw_thermal_cl *tc, struct thaw_ice *ice,
				      struct thaw_error *err)
{
	if (!tc || !ice)
		return thaw_error_set(err, THAW_ERR_USAGE, NULL, 0, 0, NULL,
				      "thermal: need a context and an ice");
	if (ice->count != tc->count)
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, NULL,
				      "thermal: ice has %u particles, device has %u", ice->count,
				      (unsigned)tc->count);
	if (tc->count == 0) {
		ice->alive_count = 0;
		return THAW_OK;
	}
	cl_command_queue q = thaw_cl_queue(tc->cl);
	size_t n = tc->count;
	struct {
		cl_mem m;
		size_t size;
		void *host;
	} r[] = {
		{tc->buf.temperature, n * sizeof(float), ice->temperature},
		{tc->buf.latent, n * sizeof(float), ice->latent},
		{tc->buf.water, n * sizeof(float), ice->water},
		{tc->buf.nbr, 6 * n * sizeof(int32_t), ice->nbr},
		{tc->buf.alive, n, ice->alive},
	};
	size_t nr = sizeof(r) / sizeof(r[0]);
	for (size_t i = 0; i < nr; i++) {
		/* Only the last read blocks; the in-order queue finishes the
		 * others before it. */
		cl_int rc = clEnqueueReadBuffer(q, r[i].m, i + 1 == nr ? CL_TRUE : CL_FALSE, 0,
						r[i].size, r[i].host, 0, NULL, NULL);
		if (rc != CL_SUCCESS) {
			clFinish(q);
			return thaw_cl_check(rc, "clEnqueueReadBuffer (ice)", err);
		}
	}
	uint32_t alive = 0;
	for (uint32_t i = 0; i < ice->count; i++)
		alive += ice->alive[i] != 0;
	ice->alive_count = alive;
	return THAW_OK;
}
