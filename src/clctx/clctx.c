#include "clctx_priv.h"

#include <stdlib.h>

const char *thaw_cl_strerror(cl_int rc)
{
	switch (rc) {
#define E(x)                                                                                       \
	case x:                                                                                    \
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
				      "no OpenCL platform found (install pocl-opencl-icd, or run "
				      "with --device ref)");
	cl_platform_id plats[16];
	if (np > 16)
		np = 16;
	clGetPlatformIDs(np, plats, NULL);
	if (want_p < 0 || (cl_uint)want_p >= np)
		return thaw_error_set(err, THAW_ERR_NO_DEVICE, NULL, 0, 0, NULL,
				      "OpenCL platform %d requested, %u present", want_p, np);
	for (cl_uint i = 0; scan && i < np; i++) {
		cl_uint n = 0;
		if (clGetDeviceIDs(plats[i], CL_DEVICE_TYPE_ALL, 0, NULL, &n) == CL_SUCCESS &&
		    n > 0) {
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

	cl_context_properties plain[] = {CL_CONTEXT_PLATFORM, (cl_context_properties)cl->platform,
					 0};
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
	if (cl->scan_prog)
		clReleaseProgram(cl->scan_prog);
	clReleaseCommandQueue(cl->queue);
	clReleaseContext(cl->context);
	free(cl);
}

cl_context thaw_cl_context(const struct thaw_cl *cl)
{
	return cl->context;
}
cl_command_queue thaw_cl_queue(const struct thaw_cl *cl)
{
	return cl->queue;
}
cl_device_id thaw_cl_device(const struct thaw_cl *cl)
{
	return cl->device;
}
cl_platform_id thaw_cl_platform(const struct thaw_cl *cl)
{
	return cl->platform;
}
const char *thaw_cl_describe(const struct thaw_cl *cl)
{
	return cl->describe;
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
			clGetProgramBuildInfo(prog, cl->device, CL_PROGRAM_BUILD_LOG, loglen, log,
					      NULL);
		fprintf(stderr, "thaw: OpenCL build log for %s:\n%s\n", filename, log ? log : "");
		thaw_error_set(err, THAW_ERR_BUILD, filename, 0, 0, NULL,
			       "OpenCL build failed: %.600s", log ? log : thaw_cl_strerror(rc));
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
					      "OpenCL: kernel %s: %s", names[i],
					      thaw_cl_strerror(rc));
		}
	}
	return THAW_OK;
}

/* THAW_ERR_DEVICE naming the kernel (as CL names it, "?" if it cannot) and,
 * for arg >= 0, the argument that CL refused. */
static enum thaw_status launch_error(cl_kernel kernel, cl_int rc, int arg, struct thaw_error *err)
{
	char name[128] = "?";
	clGetKernelInfo(kernel, CL_KERNEL_FUNCTION_NAME, sizeof(name), name, NULL);
	name[sizeof(name) - 1] = '\0';
	if (arg >= 0)
		return thaw_error_set(err, THAW_ERR_DEVICE, NULL, 0, 0, NULL,
				      "OpenCL: %s argument %d: %s (%d)", name, arg,
				      thaw_cl_strerror(rc), (int)rc);
	return thaw_error_set(err, THAW_ERR_DEVICE, NULL, 0, 0, NULL, "OpenCL: %s: %s (%d)", name,
			      thaw_cl_strerror(rc), (int)rc);
}

enum thaw_status thaw_cl_launch(struct thaw_cl *cl, cl_kernel kernel, size_t n,
				const struct thaw_cl_arg *args, int nargs, struct thaw_error *err)
{
	for (int a = 0; a < nargs; a++) {
		cl_int rc = clSetKernelArg(kernel, (cl_uint)a, args[a].size, args[a].value);
		if (rc != CL_SUCCESS)
			return launch_error(kernel, rc, a, err);
	}
	if (n == 0)
		return THAW_OK;
	/* A fixed work-group size: left to the runtime, PoCL picks one from the
	 * global size, which changes with the triangle count every frame, and
	 * compiles the kernel anew for each (about 160 ms a frame on a fresh
	 * machine, hidden by PoCL's disk cache on a warm one). */
	size_t global = thaw_cl_global_size(n), local = THAW_CL_LOCAL_SIZE;
	cl_int rc =
		clEnqueueNDRangeKernel(cl->queue, kernel, 1, NULL, &global, &local, 0, NULL, NULL);
	return rc == CL_SUCCESS ? THAW_OK : launch_error(kernel, rc, -1, err);
}
