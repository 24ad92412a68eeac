/*
 * clctx_priv.h — the context's insides, shared by clctx.c (create, build,
 * launch) and scan.c (which builds its program once per context).
 */
#ifndef THAW_CLCTX_PRIV_H
#define THAW_CLCTX_PRIV_H

#include "thaw/clctx.h"

struct thaw_cl {
	cl_platform_id platform;
	cl_device_id device;
	cl_context context;
	cl_command_queue queue;
	char describe[512];
	cl_program scan_prog; /* cl/scan.cl, built by the first thaw_cl_scan_create */
};

#endif
