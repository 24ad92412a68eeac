/*
 * tests/cltest.h — the OpenCL context for a test's CL half.
 *
 *   struct thaw_cl *cl = thaw_test_cl();   // NULL: the half cannot run
 *   run_c_half();
 *   if (cl)
 *           run_cl_half(cl);
 *   thaw_cl_destroy(cl);
 *   return thaw_test_done();               // 77 if the CL half was skipped
 *
 * No OpenCL platform or device is a skip of the CL half (counted by
 * thaw_test_done, so -Dskip_is_failure=true sees it); any other failure to
 * create the context is a failed check.
 */
#ifndef THAW_CLTEST_H
#define THAW_CLTEST_H

#include "testutil.h"
#include "thaw/clctx.h"

static inline struct thaw_cl *thaw_test_cl(void)
{
	struct thaw_cl *cl = NULL;
	struct thaw_error err = {0};
	enum thaw_status st = thaw_cl_create(&(struct thaw_cl_desc){0}, &cl, &err);
	if (st == THAW_ERR_NO_DEVICE) {
		thaw_test_skip_part("the OpenCL half", err.message);
		return NULL;
	}
	if (st != THAW_OK) {
		fprintf(stderr, "OpenCL set-up failed: %s\n", err.message);
		thaw_test_failures++;
		return NULL;
	}
	return cl;
}

#endif
