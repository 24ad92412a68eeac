#include "thaw/clctx.h"

#include <stdlib.h>
#include <string.h>

struct thaw_cl {
	cl_platform_id platform;
	cl_device_id device;
	cl_context context;
	cl_command_queue queue;
	char describe[512];
	char *extensions;
};

const char *thaw_cl_strerror(cl_int rc)
{
	switch (rc) {
#define E(x)                                                                 \
	case x:                                                              \
		return #x;
		E(CL_SUCCESS)
		E(CL_DEVICE_NOT_FOUND)
		E(CL_DEVICE_NOT_AVAILABLE)
		E(CL_COMPILER_NOT_AVAILABLE)
		E(CL_MEM_OBJECT_ALLOCATION_FAILURE)
		E(CL_OUT_OF_RESOURCES)
		E(CL_OUT_OF_HOST_MEMORY)
		E(CL_BUILD_PROGRAM_FAILURE)
		E(CL_INVALID_VALUE)
		E(CL_INVALID_PLATFORM)
		E(CL_INVALID_DEVICE)
		E(CL_INVALID_CONTEXT)
		E(CL_INVALID_COMMAND_QUEUE)
		E(CL_INVALID_MEM_OBJECT)
		E(CL_INVALID_BUFFER_SIZE)
		E(CL_INVALID_HOST_PTR)
		E(CL_INVALID_PROGRAM)
		E(CL_INVALID_PROGRAM_EXECUTABLE)
		E(CL_INVALID_KERNEL_NAME)
		E(CL_INVALID_KERNEL)
		E(CL_INVALID_ARG_INDEX)
		E(CL_INVALID_ARG_VALUE)
		E(CL_INVALID_ARG_SIZE)
		E(CL_INVALID_KERNEL_ARGS)
		E(CL_INVALID_WORK_DIMENSION)
		E(CL_INVALID_WORK_GROUP_SIZE)
		E(CL_INVALID_WORK_ITEM_SIZE)
		E(CL_INVALID_GLOBAL_OFFSET)
		E(CL_INVALID_EVENT_WAIT_LIST)
		E(CL_INVALID_OPERATION)
		E(CL_INVALID_GL_OBJECT)
		E(CL_INVALID_BUILD_OPTIONS)
#undef E
	case -1001: /* CL_PLATFORM_NOT_FOUND_KHR (cl_khr_icd) */
		return "CL_PLATFORM_NOT_FOUND_KHR";
	default:
		return "CL_UNKNOWN_ERROR";
	}
}

enum thaw_status thaw_cl_check(cl_int rc, const char *what, struct thaw_error *err)
{
	if (rc == CL_SUCCESS)
		return THAW_OK;
	return thaw_error_set(err, THAW_ERR_DEVICE, NULL, 0, 0, NULL, "OpenCL: %s: %s (%d)", what,
	                      thaw_cl_strerror(rc), (int)rc);
}

size_t thaw_cl_global_size(size_t n)
{
	size_t l = THAW_CL_LOCAL_SIZE;
	if (n == 0)
		return l;
	return (n + l - 1) / l * l;
}

static int env_int(const char *name, int fallback)
{
	const char *v = getenv(name);
	return v && *v ? atoi(v) : fallback;
}

enum thaw_status thaw_cl_create(const struct thaw_cl_desc *desc, struct thaw_cl **out,
                                struct thaw_error *err)
{
	struct thaw_cl_desc d = desc ? *desc : (struct thaw_cl_desc){0};
	int want_p = env_int("THAW_CL_PLATFORM", d.platform_index);
	int want_d = env_int("THAW_CL_DEVICE", d.device_index);
	/* Without an explicit choice, take the first platform that has a
	 * device: an ICD with none (Clover without a GPU) may sort first. */
	int scan = !getenv("THAW_CL_PLATFORM") && d.platform_index == 0;
	*out = NULL;

	cl_uint np = 0;
	cl_int rc = clGetPlatformIDs(0, NULL, &np);
	if (rc != CL_SUCCESS || np == 0)
		return thaw_error_set(err, THAW_ERR_NO_DEVICE, NULL, 0, 0, NULL,
		                      "no OpenCL platform found (install pocl-opencl-icd, or run with --device ref)");
	cl_platform_id plats[16];
	if (np > 16)
		np = 16;
	clGetPlatformIDs(np, plats, NULL);
	if (want_p < 0 || (cl_uint)want_p >= np)
		return thaw_error_set(err, THAW_ERR_NO_DEVICE, NULL, 0, 0, NULL,
		                      "OpenCL platform %d requested, %u present", want_p, np);
	for (cl_uint i = 0; scan && i < np; i++) {
		cl_uint n = 0;
		if (clGetDeviceIDs(plats[i], CL_DEVICE_TYPE_ALL, 0, NULL, &n) == CL_SUCCESS && n > 0) {
			want_p = (int)i;
			break;
		}
	}

	struct thaw_cl *cl = calloc(1, sizeof(*cl));
	if (!cl)
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
	cl->platform = plats[want_p];
	cl_uint nd = 0;
	cl_device_id devs[16];
	rc = clGetDeviceIDs(cl->platform, CL_DEVICE_TYPE_ALL, 16, devs, &nd);
	if (nd > 16)
		nd = 16; /* nd counts all devices, devs holds 16 */
	if (rc != CL_SUCCESS || nd == 0 || want_d < 0 || (cl_uint)want_d >= nd) {
		free(cl);
		return thaw_error_set(err, THAW_ERR_NO_DEVICE, NULL, 0, 0, NULL,
		                      "OpenCL device %d not found on platform %d", want_d, want_p);
	}
	cl->device = devs[want_d];

	cl_context_properties plain[] = {CL_CONTEXT_PLATFORM, (cl_context_properties)cl->platform, 0};
	cl->context = clCreateContext(d.properties ? d.properties : plain, 1, &cl->device, NULL,
	                              NULL, &rc);
	if (rc != CL_SUCCESS)
		goto err_context;
	cl->queue = clCreateCommandQueue(cl->context, cl->device, 0, &rc);
	if (rc != CL_SUCCESS)
		goto err_queue;

	char pname[200] = "", dname[200] = "";
	clGetPlatformInfo(cl->platform, CL_PLATFORM_NAME, sizeof(pname), pname, NULL);
	clGetDeviceInfo(cl->device, CL_DEVICE_NAME, sizeof(dname), dname, NULL);
	snprintf(cl->describe, sizeof(cl->describe), "%s / %s", pname, dname);
	size_t elen = 0;
	clGetDeviceInfo(cl->device, CL_DEVICE_EXTENSIONS, 0, NULL, &elen);
	cl->extensions = calloc(elen + 1, 1);
	if (cl->extensions)
		clGetDeviceInfo(cl->device, CL_DEVICE_EXTENSIONS, elen, cl->extensions, NULL);
	*out = cl;
	return THAW_OK;

err_queue:
	clReleaseContext(cl->context);
	free(cl);
	return thaw_error_set(err, THAW_ERR_DEVICE, NULL, 0, 0, NULL,
	                      "OpenCL: cannot create a command queue: %s", thaw_cl_strerror(rc));
err_context:
	free(cl);
	return thaw_error_set(err, THAW_ERR_DEVICE, NULL, 0, 0, NULL,
	                      "OpenCL: cannot create a context: %s", thaw_cl_strerror(rc));
}

void thaw_cl_destroy(struct thaw_cl *cl)
{
	if (!cl)
		return;
	clReleaseCommandQueue(cl->queue);
	clReleaseContext(cl->context);
	free(cl->extensions);
	free(cl);
}

cl_context thaw_cl_context(const struct thaw_cl *cl) { return cl->context; }
cl_command_queue thaw_cl_queue(const struct thaw_cl *cl) { return cl->queue; }
cl_device_id thaw_cl_device(const struct thaw_cl *cl) { return cl->device; }
cl_platform_id thaw_cl_platform(const struct thaw_cl *cl) { return cl->platform; }
const char *thaw_cl_describe(const struct thaw_cl *cl) { return cl->describe; }

int thaw_cl_has_extension(const struct thaw_cl *cl, const char *ext)
{
	if (!cl->extensions)
		return 0;
	size_t n = strlen(ext);
	for (const char *p = cl->extensions; (p = strstr(p, ext)); p += n)
		if ((p == cl->extensions || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0'))
			return 1;
	return 0;
}

enum thaw_status thaw_cl_build(struct thaw_cl *cl, const char *source, const char *filename,
                               const char *options, cl_program *out, struct thaw_error *err)
{
	const char *dir = getenv("THAW_KERNEL_DIR");
	char *disk = NULL;
	char opts[2048];
	snprintf(opts, sizeof(opts), "-cl-std=CL1.2 %s", options ? options : "");
	if (dir && *dir) {
		char path[1024];
		snprintf(path, sizeof(path), "%s/%s", dir, filename);
		disk = thaw_read_file(path, NULL);
		if (!disk)
			return thaw_error_set(err, THAW_ERR_IO, path, 0, 0, NULL,
			                      "cannot read kernel source (THAW_KERNEL_DIR is set)");
		snprintf(opts, sizeof(opts), "-cl-std=CL1.2 -I%s %s", dir, options ? options : "");
		source = disk;
	}
	cl_int rc;
	cl_program prog = clCreateProgramWithSource(cl->context, 1, &source, NULL, &rc);
	free(disk);
	if (rc != CL_SUCCESS)
		return thaw_cl_check(rc, "clCreateProgramWithSource", err);
	rc = clBuildProgram(prog, 1, &cl->device, opts, NULL, NULL);
	if (rc != CL_SUCCESS) {
		size_t loglen = 0;
		clGetProgramBuildInfo(prog, cl->device, CL_PROGRAM_BUILD_LOG, 0, NULL, &loglen);
		char *log = calloc(loglen + 1, 1);
		if (log)
			clGetProgramBuildInfo(prog, cl->device, CL_PROGRAM_BUILD_LOG, loglen, log, NULL);
		fprintf(stderr, "thaw: OpenCL build log for %s:\n%s\n", filename, log ? log : "");
		thaw_error_set(err, THAW_ERR_BUILD, filename, 0, 0, NULL, "OpenCL build failed: %.600s",
		               log ? log : thaw_cl_strerror(rc));
		free(log);
		clReleaseProgram(prog);
		return THAW_ERR_BUILD;
	}
	*out = prog;
	return THAW_OK;
}

enum thaw_status thaw_cl_kernels(cl_program prog, const char *const *names, int count,
                                 cl_kernel *out, struct thaw_error *err)
{
	for (int i = 0; i < count; i++) {
		cl_int rc;
		out[i] = clCreateKernel(prog, names[i], &rc);
		if (rc != CL_SUCCESS) {
			for (int j = 0; j < i; j++)
				clReleaseKernel(out[j]);
			return thaw_error_set(err, THAW_ERR_BUILD, NULL, 0, 0, NULL,
			                      "OpenCL: kernel %s: %s", names[i], thaw_cl_strerror(rc));
		}
	}
	return THAW_OK;
}
