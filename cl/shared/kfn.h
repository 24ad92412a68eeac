/*
 * kfn.h — the common subset of C11 and OpenCL C that every cl/shared/ maths
 * header is written in.
 *
 * A maths header includes this file, declares its per-element functions with
 * THAW_KFN, uses the C spellings of the float maths functions (sqrtf, fminf,
 * floorf, ...) and the small vector struct thaw_f3.  In OpenCL C those names
 * are mapped onto the built-ins below; in C they are <math.h>.  Pointers to
 * device memory are written THAW_GLOBAL.
 */
#ifndef THAW_CL_SHARED_KFN_H
#define THAW_CL_SHARED_KFN_H

#ifdef __OPENCL_VERSION__
#define THAW_KFN      inline
#define THAW_GLOBAL   __global
#define THAW_CONSTANT __constant
typedef uint thaw_u32;
typedef int thaw_i32;
typedef ulong thaw_u64;
#define sqrtf	      sqrt
#define cbrtf	      cbrt
#define fminf	      fmin
#define fmaxf	      fmax
#define fabsf	      fabs
#define floorf	      floor
#define ceilf	      ceil
#define powf	      pow
#define expf	      exp
#define logf	      log
#define sinf	      sin
#define cosf	      cos
#define erff	      erf
#define THAW_INFINITY INFINITY
#else
#include <math.h>
#include <stdint.h>
#define THAW_KFN static inline
#define THAW_GLOBAL
#define THAW_CONSTANT const
typedef uint32_t thaw_u32;
typedef int32_t thaw_i32;
typedef uint64_t thaw_u64;
#define THAW_INFINITY INFINITY
#endif

/* Three floats, packed (12 bytes) in both languages: never OpenCL's float3,
 * whose 16-byte size would make host and device layouts disagree. */
typedef struct {
	float x, y, z;
} thaw_f3;

THAW_KFN thaw_f3 thaw_f3_make(float x, float y, float z)
{
	thaw_f3 r;
	r.x = x;
	r.y = y;
	r.z = z;
	return r;
}
THAW_KFN thaw_f3 thaw_f3_add(thaw_f3 a, thaw_f3 b)
{
	return thaw_f3_make(a.x + b.x, a.y + b.y, a.z + b.z);
}
THAW_KFN thaw_f3 thaw_f3_sub(thaw_f3 a, thaw_f3 b)
{
	return thaw_f3_make(a.x - b.x, a.y - b.y, a.z - b.z);
}
THAW_KFN thaw_f3 thaw_f3_scale(thaw_f3 a, float s)
{
	return thaw_f3_make(a.x * s, a.y * s, a.z * s);
}
THAW_KFN float thaw_f3_dot(thaw_f3 a, thaw_f3 b)
{
	return a.x * b.x + a.y * b.y + a.z * b.z;
}
THAW_KFN thaw_f3 thaw_f3_cross(thaw_f3 a, thaw_f3 b)
{
	return thaw_f3_make(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}
THAW_KFN thaw_f3 thaw_f3_min(thaw_f3 a, thaw_f3 b)
{
	return thaw_f3_make(fminf(a.x, b.x), fminf(a.y, b.y), fminf(a.z, b.z));
}
THAW_KFN thaw_f3 thaw_f3_max(thaw_f3 a, thaw_f3 b)
{
	return thaw_f3_make(fmaxf(a.x, b.x), fmaxf(a.y, b.y), fmaxf(a.z, b.z));
}
THAW_KFN float thaw_f3_len(thaw_f3 a)
{
	return sqrtf(thaw_f3_dot(a, a));
}
THAW_KFN thaw_f3 thaw_f3_normalize(thaw_f3 a)
{
	float l = thaw_f3_len(a);
	return l > 0.0f ? thaw_f3_scale(a, 1.0f / l) : a;
}
/* Load/store from a packed float array (3 floats per element). */
/* A 32-bit integer mix (xorshift-multiply rounds): good enough to jitter
 * photon strata and pixel samples, identical in C, OpenCL C and GLSL
 * (shaders/trace.comp, sample_hash) because unsigned arithmetic wraps. */
THAW_KFN thaw_u32 thaw_hash32(thaw_u32 x)
{
	x ^= x >> 16;
	x *= 0x9e3779b1u;
	x ^= x >> 13;
	x *= 0x85ebca77u;
	x ^= x >> 16;
	return x;
}

THAW_KFN thaw_f3 thaw_f3_load(const THAW_GLOBAL float *p, thaw_u32 i)
{
	return thaw_f3_make(p[3 * i], p[3 * i + 1], p[3 * i + 2]);
}
THAW_KFN void thaw_f3_store(THAW_GLOBAL float *p, thaw_u32 i, thaw_f3 v)
{
	p[3 * i] = v.x;
	p[3 * i + 1] = v.y;
	p[3 * i + 2] = v.z;
}

#endif
