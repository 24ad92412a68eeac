/*
 * trace_cpu_kernel.c — the CPU tracer's per-ray work: cl/shared/trace_ray.h
 * (the C twin's shading, unchanged) with the mesh's hit query replaced by a
 * walk of the wide tree (trace_cpu_priv.h).  Compiled once per instruction
 * set (TRACE_CPU_ISA: portable, avx2); the vectors are GCC vector
 * extensions, lowered to whatever the target has, with AVX intrinsics where
 * they are faster.  No FMA: the boxes and triangles must give the floats
 * the C twin's scalar code gives, so the hits and the image are the same.
 */
#include <float.h>
#include <string.h>

#if defined(__AVX__) || defined(__SSE__)
#include <immintrin.h>
#endif

#include "shared/kfn.h"
#include "trace_cpu_priv.h"
#include "trace_params.h"

#ifndef TRACE_CPU_ISA
#define TRACE_CPU_ISA portable
#endif
#define CAT_(a, b)	   a##b
#define CAT(a, b)	   CAT_(a, b)
#define TRACE_CPU_FN(name) CAT(name, TRACE_CPU_ISA)

typedef float v8f __attribute__((vector_size(32)));
typedef int32_t v8i __attribute__((vector_size(32)));
typedef float v4f __attribute__((vector_size(16)));
typedef int32_t v4i __attribute__((vector_size(16)));

struct trace_ctx;
static inline float wide_hit(const struct trace_ctx *c, thaw_f3 o, thaw_f3 d, float tmax,
			     int any_hit, int *tri, float uv[2]);
#define TRACE_MESH_HIT wide_hit
#include "shared/trace_ray.h"

#if !defined(__AVX__) && defined(__SSE__)
/* Without AVX an 8-lane vector is two SSE halves: do each op on both. */
static inline v4f lo4(v8f a)
{
	return __builtin_shufflevector(a, a, 0, 1, 2, 3);
}
static inline v4f hi4(v8f a)
{
	return __builtin_shufflevector(a, a, 4, 5, 6, 7);
}
static inline v8f join(v4f l, v4f h)
{
	return __builtin_shufflevector(l, h, 0, 1, 2, 3, 4, 5, 6, 7);
}
#endif

static inline v8f min8(v8f a, v8f b)
{
#if defined(__AVX__)
	return _mm256_min_ps(a, b);
#elif defined(__SSE__)
	return join(_mm_min_ps(lo4(a), lo4(b)), _mm_min_ps(hi4(a), hi4(b)));
#else
	v8i m = a < b;
	return (v8f)((m & (v8i)a) | (~m & (v8i)b));
#endif
}

static inline v8f max8(v8f a, v8f b)
{
#if defined(__AVX__)
	return _mm256_max_ps(a, b);
#elif defined(__SSE__)
	return join(_mm_max_ps(lo4(a), lo4(b)), _mm_max_ps(hi4(a), hi4(b)));
#else
	v8i m = a > b;
	return (v8f)((m & (v8i)a) | (~m & (v8i)b));
#endif
}

static inline unsigned bits8(v8i m)
{
#if defined(__AVX__)
	return (unsigned)_mm256_movemask_ps((__m256)m);
#elif defined(__SSE__)
	v8f f = (v8f)m;
	return (unsigned)_mm_movemask_ps(lo4(f)) | (unsigned)_mm_movemask_ps(hi4(f)) << 4;
#else
	unsigned b = 0;
	for (int i = 0; i < 8; i++)
		b |= (m[i] != 0) << i;
	return b;
#endif
}

static inline unsigned bits4(v4i m)
{
#ifdef __SSE__
	return (unsigned)_mm_movemask_ps((__m128)m);
#else
	unsigned b = 0;
	for (int i = 0; i < 4; i++)
		b |= (m[i] != 0) << i;
	return b;
#endif
}

static inline v4f abs4(v4f a)
{
	return (v4f)((v4i)a & (v4i){INT32_MAX, INT32_MAX, INT32_MAX, INT32_MAX});
}

/* tri_hit on the pack's lanes at once, the same operations in the same
 * order; the nearest hit below *tmax (the lowest lane on a tie, as the twin's
 * walk keeps the first) narrows *tmax.  Returns 1 if one did. */
static int pack_hit(const struct trace_pack *pk, thaw_f3 o, thaw_f3 d, float *tmax, int *tri,
		    float uv[2])
{
	v4f dx = {d.x, d.x, d.x, d.x}, dy = {d.y, d.y, d.y, d.y}, dz = {d.z, d.z, d.z, d.z};
	v4f e1x, e1y, e1z, e2x, e2y, e2z, p0x, p0y, p0z;
	memcpy(&p0x, pk->p0[0], 16);
	memcpy(&p0y, pk->p0[1], 16);
	memcpy(&p0z, pk->p0[2], 16);
	memcpy(&e1x, pk->e1[0], 16);
	memcpy(&e1y, pk->e1[1], 16);
	memcpy(&e1z, pk->e1[2], 16);
	memcpy(&e2x, pk->e2[0], 16);
	memcpy(&e2y, pk->e2[1], 16);
	memcpy(&e2z, pk->e2[2], 16);
	/* pv = d x e2, det = e1 . pv */
	v4f pvx = dy * e2z - dz * e2y, pvy = dz * e2x - dx * e2z, pvz = dx * e2y - dy * e2x;
	v4f det = e1x * pvx + e1y * pvy + e1z * pvz;
	v4f one = {1, 1, 1, 1}, zero = {0, 0, 0, 0};
	v4f inv = one / det;
	v4f sx = (v4f){o.x, o.x, o.x, o.x} - p0x, sy = (v4f){o.y, o.y, o.y, o.y} - p0y,
	    sz = (v4f){o.z, o.z, o.z, o.z} - p0z;
	v4f a = (sx * pvx + sy * pvy + sz * pvz) * inv;
	/* q = s x e1 */
	v4f qx = sy * e1z - sz * e1y, qy = sz * e1x - sx * e1z, qz = sx * e1y - sy * e1x;
	v4f b = (dx * qx + dy * qy + dz * qz) * inv;
	v4f t = (e2x * qx + e2y * qy + e2z * qz) * inv;
	v4f tm = {*tmax, *tmax, *tmax, *tmax};
	/* tri_hit's rejections, NaN-for-NaN: a NaN a or b passes them there too */
	v4i miss = (abs4(det) < (v4f){DET_EPS, DET_EPS, DET_EPS, DET_EPS}) | (a < zero) |
		   (a > one) | (b < zero) | (a + b > one);
	unsigned m = bits4(~miss & (t > zero) & (t < tm));
	int found = 0;
	while (m) {
		int i = __builtin_ctz(m);
		m &= m - 1;
		if (t[i] < *tmax) {
			*tmax = t[i];
			*tri = pk->tri[i];
			uv[0] = a[i];
			uv[1] = b[i];
			found = 1;
		}
	}
	return found;
}

struct wentry {
	int32_t ref;
	float t;
};

/* bvh_hit over the wide tree: the closest triangle hit in (0, tmax), or with
 * any_hit the first found.  Children are visited nearest first and a
 * waiting entry is dropped once a hit is nearer than its box. */
__attribute__((always_inline)) static inline float wide_hit(const struct trace_ctx *c, thaw_f3 o,
							    thaw_f3 d, float tmax, int any_hit,
							    int *tri, float uv[2])
{
	const struct trace_wide *W = c->wide;
	*tri = -1;
	uv[0] = uv[1] = 0.0f;
	if (W->node_count == 0)
		return tmax;
	const float ix_ = safe_inv(d.x), iy_ = safe_inv(d.y), iz_ = safe_inv(d.z);
	const v8f ox = {o.x, o.x, o.x, o.x, o.x, o.x, o.x, o.x};
	const v8f oy = {o.y, o.y, o.y, o.y, o.y, o.y, o.y, o.y};
	const v8f oz = {o.z, o.z, o.z, o.z, o.z, o.z, o.z, o.z};
	const v8f ix = {ix_, ix_, ix_, ix_, ix_, ix_, ix_, ix_};
	const v8f iy = {iy_, iy_, iy_, iy_, iy_, iy_, iy_, iy_};
	const v8f iz = {iz_, iz_, iz_, iz_, iz_, iz_, iz_, iz_};
	const v8f zero = {0};
	struct wentry stack[TRACE_WIDE_STACK];
	int sp = 0;
	stack[sp++] = (struct wentry){0, 0.0f};
	while (sp > 0) {
		struct wentry e = stack[--sp];
		if (e.t >= tmax)
			continue;
		if (e.ref < 0) {
			if (pack_hit(&W->packs[~e.ref], o, d, &tmax, tri, uv) && any_hit)
				return tmax;
			continue;
		}
		const struct trace_wnode *nd = &W->nodes[e.ref];
		v8f lo, hi;
		/* box_hit's slab test, lane by lane */
		memcpy(&lo, nd->lo[0], 32);
		memcpy(&hi, nd->hi[0], 32);
		v8f t0 = (lo - ox) * ix, t1 = (hi - ox) * ix;
		v8f tn = min8(t0, t1), tf = max8(t0, t1);
		memcpy(&lo, nd->lo[1], 32);
		memcpy(&hi, nd->hi[1], 32);
		t0 = (lo - oy) * iy;
		t1 = (hi - oy) * iy;
		v8f tny = min8(t0, t1), tfy = max8(t0, t1);
		memcpy(&lo, nd->lo[2], 32);
		memcpy(&hi, nd->hi[2], 32);
		t0 = (lo - oz) * iz;
		t1 = (hi - oz) * iz;
		v8f tnz = min8(t0, t1), tfz = max8(t0, t1);
		v8f tm = {tmax, tmax, tmax, tmax, tmax, tmax, tmax, tmax};
		v8f tnear = max8(max8(tn, tny), max8(tnz, zero));
		v8f tfar = min8(min8(tf, tfy), min8(tfz, tm));
		unsigned m = bits8((tnear <= tfar) & (tnear < tm));
		if (!m)
			continue;
		if (any_hit) {
			while (m) {
				int i = __builtin_ctz(m);
				m &= m - 1;
				stack[sp++] = (struct wentry){nd->child[i], tnear[i]};
			}
			continue;
		}
		/* push the farther first, so the nearest pops first */
		int base = sp;
		while (m) {
			int i = __builtin_ctz(m);
			m &= m - 1;
			struct wentry w = {nd->child[i], tnear[i]};
			int j = sp++;
			while (j > base && stack[j - 1].t < w.t) {
				stack[j] = stack[j - 1];
				j--;
			}
			stack[j] = w;
		}
	}
	return tmax;
}

void TRACE_CPU_FN(trace_cpu_tile_)(const struct trace_ctx *c, int x0, int y0, int x1, int y1,
				   uint8_t *rgb)
{
	const int w = c->p->counts[0];
	for (int y = y0; y < y1; y++)
		for (int x = x0; x < x1; x++)
			trace_pixel(c, x, y, rgb + 3 * ((size_t)y * w + x));
}
