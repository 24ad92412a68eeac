/*
 * tests/soup_util.h — measurements of a triangle soup (18 floats a
 * triangle: position and normal of each vertex) that tests make without
 * the stage that wrote it.
 */
#ifndef THAW_SOUP_UTIL_H
#define THAW_SOUP_UTIL_H

#include <stddef.h>
#include <stdint.h>

/* Enclosed volume by the divergence theorem, sum of a . (b x c) / 6 over
 * the triangles; exact for a closed, consistently wound soup. */
static inline double thaw_test_soup_volume(const float *v, uint32_t tris)
{
	double vol = 0.0;
	for (uint32_t t = 0; t < tris; t++) {
		const float *a = v + 18 * (size_t)t, *b = a + 6, *c = a + 12;
		vol += (double)a[0] * ((double)b[1] * c[2] - (double)b[2] * c[1]) +
		       (double)a[1] * ((double)b[2] * c[0] - (double)b[0] * c[2]) +
		       (double)a[2] * ((double)b[0] * c[1] - (double)b[1] * c[0]);
	}
	return vol / 6.0;
}

#endif
