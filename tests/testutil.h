/*
 * tests/testutil.h — tiny assertion helpers shared by the test programs.
 *
 * A test exits 0 on success, 1 on failure and THAW_TEST_SKIP (77) when the
 * OpenCL platform or EGL device it needs is missing; meson counts 77 as a
 * skip, and CI (-Dskip_is_failure=true) as a failure.
 */
#ifndef THAW_TESTUTIL_H
#define THAW_TESTUTIL_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#define THAW_TEST_SKIP 77

static int thaw_test_failures;
/* A part of the test could not run for want of a device (thaw_test_skip_part). */
static int thaw_test_skipped;

#define CHECK(cond)                                                                                \
	do {                                                                                       \
		if (!(cond)) {                                                                     \
			fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond);   \
			thaw_test_failures++;                                                      \
		}                                                                                  \
	} while (0)

#define CHECK_NEAR(a, b, tol)                                                                      \
	do {                                                                                       \
		double a_ = (a), b_ = (b), t_ = (tol);                                             \
		if (!(fabs(a_ - b_) <= t_)) {                                                      \
			fprintf(stderr,                                                            \
				"%s:%d: CHECK_NEAR failed: %s = %.9g, %s = %.9g, tol %.3g\n",      \
				__FILE__, __LINE__, #a, a_, #b, b_, t_);                           \
			thaw_test_failures++;                                                      \
		}                                                                                  \
	} while (0)

#define CHECK_OK(expr)                                                                             \
	do {                                                                                       \
		struct thaw_error e_ = {0};                                                        \
		(void)e_;                                                                          \
		int rc_ = (expr);                                                                  \
		if (rc_ != 0) {                                                                    \
			fprintf(stderr, "%s:%d: %s returned %d\n", __FILE__, __LINE__, #expr,      \
				rc_);                                                              \
			thaw_test_failures++;                                                      \
		}                                                                                  \
	} while (0)

/* Skip (exit 77) with a reason. */
#define SKIP(...)                                                                                  \
	do {                                                                                       \
		fprintf(stderr, "SKIP: ");                                                         \
		fprintf(stderr, __VA_ARGS__);                                                      \
		fprintf(stderr, "\n");                                                             \
		exit(getenv("THAW_SKIP_IS_FAILURE") ? 1 : THAW_TEST_SKIP);                         \
	} while (0)

/* A part of the test (its CL half, say) cannot run because the device it
 * needs is missing: the rest still runs, and thaw_test_done() then reports
 * the whole test as skipped (77, or a failure under THAW_SKIP_IS_FAILURE),
 * so a skipped half is never a silent pass.  Only a missing device may
 * skip; any other set-up error is a failed check. */
static inline void thaw_test_skip_part(const char *what, const char *why)
{
	fprintf(stderr, "SKIP: %s: %s\n", what, why ? why : "");
	thaw_test_skipped = 1;
}

/* Exit status of a test: 1 if a check failed, else the skip code if a part
 * was skipped, else 0. */
static inline int thaw_test_done(void)
{
	if (thaw_test_failures) {
		fprintf(stderr, "%d check(s) failed\n", thaw_test_failures);
		return 1;
	}
	if (thaw_test_skipped)
		return getenv("THAW_SKIP_IS_FAILURE") ? 1 : THAW_TEST_SKIP;
	return 0;
}

#endif
