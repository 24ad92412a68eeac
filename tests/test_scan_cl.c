/*
 * test_scan_cl.c — the one exclusive prefix sum (cl/scan.cl, its C twin in
 * cl/shared/scan.h) against a plain 64-bit running sum taken modulo 2^32,
 * at the sizes where its levels change: empty, one element, around a
 * work-group block (256), around the single-launch limit (16384), across
 * two and three levels, with counts large enough to wrap.
 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "cltest.h"
#include "shared/scan.h"
#include "testutil.h"

static uint32_t lcg(uint32_t *s)
{
	*s = *s * 1664525u + 1013904223u;
	return *s;
}

/* The reference: out[i] = sum of in[0..i) mod 2^32, in 64 bits. */
static void reference(const uint32_t *in, uint32_t *out, size_t n)
{
	uint64_t run = 0;
	for (size_t i = 0; i < n; i++) {
		out[i] = (uint32_t)run;
		run += in[i];
	}
}

static void fill(uint32_t *a, size_t n, int wrap, uint32_t seed)
{
	for (size_t i = 0; i < n; i++)
		a[i] = wrap ? lcg(&seed) : lcg(&seed) % 64u;
}

static void test_twin(void)
{
	const size_t sizes[] = {0, 1, 7, 1000};
	for (size_t s = 0; s < sizeof(sizes) / sizeof(sizes[0]); s++) {
		size_t n = sizes[s];
		uint32_t *a = malloc((n + 1) * 4), *want = malloc((n + 1) * 4);
		fill(a, n, (int)(s & 1), 7u + (uint32_t)s);
		reference(a, want, n);
		uint64_t total = 5;
		for (size_t i = 0; i < n; i++)
			total += a[i];
		uint32_t got = thaw_scan_exclusive(a, (uint32_t)n, 0);
		CHECK(got == (uint32_t)(total - 5));
		CHECK(n == 0 || memcmp(a, want, n * 4) == 0);
		free(a);
		free(want);
	}
}

static void test_cl(struct thaw_cl *cl)
{
	const size_t sizes[] = {0,     1,     255,   256,   257,    1023,	16383,
				16384, 16385, 65536, 70001, 262145, 4194304 + 3};
	const size_t max_n = 4194304 + 3;
	struct thaw_error err = {0};
	struct thaw_cl_scan *scan = NULL;
	CHECK_OK(thaw_cl_scan_create(cl, max_n, &scan, &err));
	if (!scan)
		return;
	cl_int rc;
	cl_mem buf = clCreateBuffer(thaw_cl_context(cl), CL_MEM_READ_WRITE, max_n * 4, NULL, &rc);
	CHECK(rc == CL_SUCCESS);
	uint32_t *a = malloc(max_n * 4), *want = malloc(max_n * 4), *got = malloc(max_n * 4);
	cl_command_queue q = thaw_cl_queue(cl);
	for (size_t s = 0; rc == CL_SUCCESS && s < sizeof(sizes) / sizeof(sizes[0]); s++) {
		size_t n = sizes[s];
		for (int wrap = 0; wrap < 2; wrap++) {
			fill(a, n, wrap, 11u + (uint32_t)s);
			reference(a, want, n);
			if (n)
				rc = clEnqueueWriteBuffer(q, buf, CL_TRUE, 0, n * 4, a, 0, NULL,
							  NULL);
			CHECK_OK(thaw_cl_scan_enqueue(scan, buf, n, &err));
			if (n)
				rc |= clEnqueueReadBuffer(q, buf, CL_TRUE, 0, n * 4, got, 0, NULL,
							  NULL);
			CHECK(rc == CL_SUCCESS);
			int same = n == 0 || memcmp(got, want, n * 4) == 0;
			if (!same)
				fprintf(stderr, "scan of %zu (%s) differs\n", n,
					wrap ? "wrapping" : "small");
			CHECK(same);
		}
	}
	/* More than it was made for is an error, not a silent overrun. */
	CHECK(thaw_cl_scan_enqueue(scan, buf, max_n + 1, &err) != THAW_OK);
	fprintf(stderr, "scan: %zu sizes up to %zu, small and wrapping counts, C and CL\n",
		sizeof(sizes) / sizeof(sizes[0]), max_n);
	free(a);
	free(want);
	free(got);
	clReleaseMemObject(buf);
	thaw_cl_scan_destroy(scan);
}

int main(void)
{
	test_twin();
	struct thaw_cl *cl = thaw_test_cl();
	if (cl)
		test_cl(cl);
	thaw_cl_destroy(cl);
	return thaw_test_done();
}
