/*
 * tests/test_bvh.c — the C LBVH: Morton codes (thesis 4.1.1), the split
 * levels of thesis figure 4.2, tree validity on random and degenerate soups
 * and sphere sets (thesis 5.5), and closest hits on the built trees against
 * brute force.
 *
 * The hits are the renderer's: every query is one primary ray through the C
 * tracer's own trace() (thaw_trace_ref_ray), so the walk, the slab test and
 * the ray-triangle and ray-sphere tests are the ones that draw the frames.
 * Brute force is the same tracer over a chain of nodes whose boxes all hold
 * the whole scene, so its walk runs the ray test on every primitive.
 */
#include "thaw/bvh.h"
#include "thaw/trace.h"

#include <stdlib.h>
#include <string.h>

#include "testutil.h"
#include "trace_fixture.h"

/* The tree's walk and the brute force run the same ray test on the same
 * primitive along the same (normalised) ray, so the nearest t must agree
 * exactly; any difference means a box test culled a subtree holding the
 * nearest hit. */
#define RAY_T_TOL 0.0
#define RAY_COUNT 10000
/* How far the brute-force chain's boxes reach past the scene (m): far more
 * than any rounding of the slab test, so no primitive is culled. */
#define CHAIN_MARGIN 0.5f

static uint64_t rng_state = 0x9e3779b97f4a7c15ull;

static float frand(void) /* [0, 1) */
{
	rng_state ^= rng_state << 13;
	rng_state ^= rng_state >> 7;
	rng_state ^= rng_state << 17;
	return (float)(rng_state >> 40) / (float)(1 << 24);
}

/* n random triangles of edge up to size in the unit cube. */
static float *make_soup(uint32_t n, float size)
{
	float *v = calloc((size_t)n * THAW_BVH_TRI_FLOATS + 1, sizeof(float));
	for (uint32_t i = 0; v && i < n; i++) {
		float *t = v + (size_t)i * THAW_BVH_TRI_FLOATS;
		float c[3] = {0.1f + 0.8f * frand(), 0.1f + 0.8f * frand(), 0.1f + 0.8f * frand()};
		for (int k = 0; k < 3; k++)
			for (int a = 0; a < 3; a++)
				t[k * THAW_BVH_VERTEX_FLOATS + a] = c[a] + size * (frand() - 0.5f);
	}
	return v;
}

/* n triangles around only `centres` box centres (equal Morton codes): all
 * boxes are [c - h, c + h], the third vertex varies inside. */
static float *make_dup_soup(uint32_t n, uint32_t centres, float h)
{
	float *v = calloc((size_t)n * THAW_BVH_TRI_FLOATS + 1, sizeof(float));
	float *c = calloc(3 * (size_t)centres, sizeof(float));
	for (uint32_t j = 0; c && j < 3 * centres; j++)
		c[j] = 0.1f + 0.8f * frand();
	for (uint32_t i = 0; v && c && i < n; i++) {
		float *t = v + (size_t)i * THAW_BVH_TRI_FLOATS, *cc = c + 3 * (i % centres);
		for (int a = 0; a < 3; a++) {
			t[a] = cc[a] - h;
			t[THAW_BVH_VERTEX_FLOATS + a] = cc[a] + h;
			t[2 * THAW_BVH_VERTEX_FLOATS + a] = cc[a] + 1.8f * h * (frand() - 0.5f);
		}
	}
	free(c);
	return v;
}

static void soup_bounds(const float *v, uint32_t n, float lo[3], float hi[3])
{
	for (int a = 0; a < 3; a++) {
		lo[a] = INFINITY;
		hi[a] = -INFINITY;
	}
	for (size_t i = 0; i < 3 * (size_t)n; i++)
		for (int a = 0; a < 3; a++) {
			float x = v[i * THAW_BVH_VERTEX_FLOATS + a];
			lo[a] = fminf(lo[a], x);
			hi[a] = fmaxf(hi[a], x);
		}
}

static int box_equal(const float *lo, const float *hi, thaw_f3 l, thaw_f3 h)
{
	return lo[0] == l.x && lo[1] == l.y && lo[2] == l.z && hi[0] == h.x && hi[1] == h.y &&
	       hi[2] == h.z;
}

static int box_inside(thaw_f3 l, thaw_f3 h, const float *lo, const float *hi)
{
	return l.x >= lo[0] && l.y >= lo[1] && l.z >= lo[2] && h.x <= hi[0] && h.y <= hi[1] &&
	       h.z <= hi[2];
}

/* A primitive's box, the sphere's written out here rather than taken from
 * the code under test, so "boxes contain the spheres" is checked. */
static void prim_box(const float *v, uint32_t kind, uint32_t i, thaw_f3 *l, thaw_f3 *h)
{
	if (kind == THAW_BVH_PRIM_TRI) {
		thaw_bvh_tri_box(v, i, l, h);
		return;
	}
	const float *s = v + 4 * (size_t)i;
	*l = thaw_f3_make(s[0] - s[3], s[1] - s[3], s[2] - s[3]);
	*h = thaw_f3_make(s[0] + s[3], s[1] + s[3], s[2] + s[3]);
}

static void child_box(const struct thaw_bvh_node *nodes, const float *v, uint32_t kind, int32_t c,
		      thaw_f3 *l, thaw_f3 *h)
{
	if (c < 0) {
		prim_box(v, kind, (uint32_t)~c, l, h);
		return;
	}
	*l = thaw_f3_make(nodes[c].bmin[0], nodes[c].bmin[1], nodes[c].bmin[2]);
	*h = thaw_f3_make(nodes[c].bmax[0], nodes[c].bmax[1], nodes[c].bmax[2]);
}

/*
 * Every primitive in exactly one leaf, every node reached exactly once from
 * the root (no cycles, none orphaned), every box equal to the union of its
 * children's (so it contains them), and the leaves, left to right, in Morton
 * order with equal codes by index: the order the split levels of thesis
 * 4.1.3 cut.  Returns 1 if all held.
 */
static int check_tree_of(const struct thaw_bvh_node *nodes, const float *v, uint32_t kind,
			 uint32_t n, const float lo[3], const float hi[3])
{
	int fails = thaw_test_failures;
	if (n <= 1) {
		if (n == 1) {
			thaw_f3 l, h;
			prim_box(v, kind, 0, &l, &h);
			CHECK(nodes[0].left == ~0 && nodes[0].right == ~0);
			CHECK(box_equal(nodes[0].bmin, nodes[0].bmax, l, h));
		}
		return fails == thaw_test_failures;
	}
	uint32_t nn = thaw_bvh_node_count(n);
	struct thaw_bvh_quant q = thaw_bvh_quant_setup(lo, hi);
	uint8_t *seen_node = calloc(nn, 1), *seen_tri = calloc(n, 1);
	int32_t *stack = malloc(sizeof(int32_t) * ((size_t)nn + n + 2));
	uint32_t reached = 0, leaves = 0, box_bad = 0, order_bad = 0;
	int64_t prev_key = -1, prev_tri = -1;
	int bad = 0;
	size_t sp = 0;
	stack[sp++] = 0;
	while (sp > 0 && !bad) {
		int32_t item = stack[--sp];
		if (item < 0) { /* a leaf, met in left-to-right order */
			uint32_t t = (uint32_t)~item;
			if (t >= n || seen_tri[t]++) {
				bad = 1;
				break;
			}
			int64_t key = thaw_bvh_prim_morton(v, kind, t, q);
			int in_order = key > prev_key || (key == prev_key && (int64_t)t > prev_tri);
			order_bad += !in_order;
			prev_key = key;
			prev_tri = t;
			leaves++;
			continue;
		}
		if ((uint32_t)item >= nn || seen_node[item]) {
			bad = 1;
			break;
		}
		seen_node[item] = 1;
		reached++;
		const struct thaw_bvh_node *nd = &nodes[item];
		int32_t c[2] = {nd->left, nd->right};
		thaw_f3 cl[2], ch[2];
		for (int k = 0; k < 2; k++) {
			if (c[k] >= 0 ? (uint32_t)c[k] >= nn : (uint32_t)~c[k] >= n) {
				bad = 1;
				break;
			}
			child_box(nodes, v, kind, c[k], &cl[k], &ch[k]);
		}
		if (bad)
			break;
		box_bad += !box_inside(cl[0], ch[0], nd->bmin, nd->bmax);
		box_bad += !box_inside(cl[1], ch[1], nd->bmin, nd->bmax);
		box_bad += !box_equal(nd->bmin, nd->bmax, thaw_bvh_min3(cl[0], cl[1]),
				      thaw_bvh_max3(ch[0], ch[1]));
		stack[sp++] = c[1];
		stack[sp++] = c[0];
	}
	CHECK(!bad);
	CHECK(reached == nn);
	CHECK(leaves == n);
	CHECK(box_bad == 0);
	CHECK(order_bad == 0);
	free(stack);
	free(seen_node);
	free(seen_tri);
	return fails == thaw_test_failures;
}

static int check_tree(const struct thaw_bvh_node *nodes, const float *v, uint32_t n,
		      const float lo[3], const float hi[3])
{
	return check_tree_of(nodes, v, THAW_BVH_PRIM_TRI, n, lo, hi);
}

static void test_morton(void)
{
	/* Thesis 4.1.1: (0, 1, 3) with k = 2 interleaves (z, y, x) to 100110. */
	CHECK(thaw_bvh_morton3(0, 1, 3) == 0x26u);
	CHECK(thaw_bvh_morton3(1, 0, 0) == 1u);
	CHECK(thaw_bvh_morton3(0, 1, 0) == 2u);
	CHECK(thaw_bvh_morton3(0, 0, 1) == 4u);
	CHECK(thaw_bvh_morton3(1023, 1023, 1023) == 0x3fffffffu);
	CHECK(thaw_bvh_morton3(1023, 0, 0) == 0x09249249u);
	CHECK(thaw_bvh_morton3(1024, 0, 0) == 0u); /* only 10 bits per axis */

	const float lo[3] = {-1, 0, 2}, hi[3] = {1, 4, 2}; /* z is flat */
	struct thaw_bvh_quant q = thaw_bvh_quant_setup(lo, hi);
	CHECK(thaw_bvh_quantize(-1.0f, q.lo[0], q.scale[0]) == 0);
	CHECK(thaw_bvh_quantize(1.0f, q.lo[0], q.scale[0]) == 1023);
	CHECK(thaw_bvh_quantize(0.0f, q.lo[0], q.scale[0]) == 512);
	CHECK(thaw_bvh_quantize(-5.0f, q.lo[0], q.scale[0]) == 0);
	CHECK(thaw_bvh_quantize(9.0f, q.lo[0], q.scale[0]) == 1023);
	CHECK(thaw_bvh_quantize(NAN, q.lo[0], q.scale[0]) == 0);
	CHECK(thaw_bvh_quantize(7.0f, q.lo[2], q.scale[2]) == 0);

	/* One triangle whose box centre is (0, 1, 2): cells (512, 256, 0). */
	float tri[THAW_BVH_TRI_FLOATS] = {-0.5f, 0, 2, 0, 0, 1, 0.5f, 2, 2,
					  0,	 0, 1, 0, 1, 2, 0,    0, 1};
	CHECK(thaw_bvh_tri_morton(tri, 0, q) == thaw_bvh_morton3(512, 256, 0));
}

/* Thesis figure 4.2: split list 2, 1, 2 for A..D.  The level-1 split (ℓ = 1)
 * separates AB from CD at the root; the level-2 splits separate A|B, C|D. */
static void test_split_levels(void)
{
	/* Top bits (29, 28) 00, 01, 10, 11. */
	const uint32_t keys[4] = {0u << 28, 1u << 28, 2u << 28, 3u << 28};
	CHECK(thaw_bvh_delta(keys, 4, 0, 1) - 1 == 2);
	CHECK(thaw_bvh_delta(keys, 4, 1, 2) - 1 == 1);
	CHECK(thaw_bvh_delta(keys, 4, 2, 3) - 1 == 2);
	int l, r;
	thaw_bvh_karras_children(keys, 4, 0, &l, &r);
	CHECK(l == 1 && r == 2); /* root: internal [0,1] and internal [2,3] */
	thaw_bvh_karras_children(keys, 4, 1, &l, &r);
	CHECK(l == ~0 && r == ~1); /* A | B */
	thaw_bvh_karras_children(keys, 4, 2, &l, &r);
	CHECK(l == ~2 && r == ~3); /* C | D */
	/* Equal codes fall back to positions: still distinct prefixes. */
	const uint32_t same[3] = {7, 7, 7};
	CHECK(thaw_bvh_delta(same, 3, 0, 1) == 32 + 31);
	CHECK(thaw_bvh_delta(same, 3, 1, 2) == 32 + 30);
	CHECK(thaw_bvh_delta(same, 3, 0, 3) == -1);
}

static void test_sort(void)
{
	enum { N = 5000 };
	static uint32_t k[N], v[N];
	for (uint32_t i = 0; i < N; i++) {
		k[i] = 42;
		v[i] = i;
	}
	CHECK_OK(thaw_bvh_sort_ref(k, v, N, &e_));
	uint32_t bad = 0;
	for (uint32_t i = 0; i < N; i++)
		bad += k[i] != 42 || v[i] != i;
	CHECK(bad == 0);
	for (uint32_t i = 0; i < N; i++) {
		k[i] = (uint32_t)(frand() * 64) << 24 | (uint32_t)(frand() * 4); /* many ties */
		v[i] = i;
	}
	CHECK_OK(thaw_bvh_sort_ref(k, v, N, &e_));
	for (uint32_t i = 1; i < N; i++)
		bad += k[i - 1] > k[i] || (k[i - 1] == k[i] && v[i - 1] > v[i]);
	CHECK(bad == 0);
}

static uint32_t distinct_codes(const float *v, uint32_t n, const float lo[3], const float hi[3])
{
	struct thaw_bvh_quant q = thaw_bvh_quant_setup(lo, hi);
	uint32_t *k = calloc(2 * (size_t)n, sizeof(*k)), distinct = n > 0;
	for (uint32_t i = 0; i < n; i++)
		k[i] = thaw_bvh_tri_morton(v, i, q);
	CHECK_OK(thaw_bvh_sort_ref(k, k + n, n, &e_));
	for (uint32_t i = 1; i < n; i++)
		distinct += k[i] != k[i - 1];
	free(k);
	return distinct;
}

static struct thaw_bvh_node *build(const float *v, uint32_t n, const float lo[3], const float hi[3])
{
	uint32_t nn = thaw_bvh_node_count(n);
	struct thaw_bvh_node *nodes = calloc(nn ? nn : 1, sizeof(*nodes));
	struct thaw_error err = {0};
	CHECK(thaw_bvh_build_ref(v, n, lo, hi, nodes, &err) == THAW_OK);
	return nodes;
}

static void test_trees(void)
{
	const uint32_t sizes[] = {1, 2, 3, 1000, 100000};
	for (size_t s = 0; s < sizeof(sizes) / sizeof(sizes[0]); s++) {
		uint32_t n = sizes[s];
		float *v = make_soup(n, 0.5f / cbrtf((float)n)), lo[3], hi[3];
		soup_bounds(v, n, lo, hi);
		struct thaw_bvh_node *nodes = build(v, n, lo, hi);
		if (!check_tree(nodes, v, n, lo, hi))
			fprintf(stderr, "random soup of %u triangles\n", n);
		free(nodes);
		free(v);
	}
	/* Equal Morton codes: one centroid for all, and 37 shared by 5000. */
	const uint32_t dup[][2] = {{2, 1}, {1000, 1}, {5000, 37}};
	for (size_t s = 0; s < sizeof(dup) / sizeof(dup[0]); s++) {
		uint32_t n = dup[s][0];
		float *v = make_dup_soup(n, dup[s][1], 0.01f), lo[3], hi[3];
		soup_bounds(v, n, lo, hi);
		CHECK(distinct_codes(v, n, lo, hi) <= dup[s][1]); /* the soup does what it says */
		struct thaw_bvh_node *nodes = build(v, n, lo, hi);
		if (!check_tree(nodes, v, n, lo, hi))
			fprintf(stderr, "duplicate soup %u / %u\n", n, dup[s][1]);
		free(nodes);
		free(v);
	}
	/* Bounds smaller than the soup: centroids clamp, the tree stays valid. */
	float *v = make_soup(2000, 0.05f);
	const float lo[3] = {0.4f, 0.4f, 0.4f}, hi[3] = {0.6f, 0.6f, 0.6f};
	struct thaw_bvh_node *nodes = build(v, 2000, lo, hi);
	check_tree(nodes, v, 2000, lo, hi);
	free(nodes);
	free(v);
}

static void test_errors(void)
{
	struct thaw_error err = {0};
	struct thaw_bvh_node node = {{0}, 123, {0}, 456};
	const float lo[3] = {0, 0, 0}, hi[3] = {1, 1, 1}, bad_hi[3] = {1, -1, 1};
	const float nan_lo[3] = {0, NAN, 0};
	float tri[THAW_BVH_TRI_FLOATS] = {0};
	CHECK(thaw_bvh_node_count(0) == 0);
	CHECK(thaw_bvh_node_count(1) == 1);
	CHECK(thaw_bvh_node_count(2) == 1);
	CHECK(thaw_bvh_node_count(10) == 9);
	CHECK(thaw_bvh_build_ref(tri, 0, lo, hi, &node, &err) == THAW_OK);
	CHECK(node.left == 123 && node.right == 456); /* n = 0 writes nothing */
	CHECK(thaw_bvh_build_ref(tri, 1, lo, bad_hi, &node, &err) == THAW_ERR_RANGE);
	CHECK(thaw_bvh_build_ref(tri, 1, nan_lo, hi, &node, &err) == THAW_ERR_RANGE);
	CHECK(thaw_bvh_build_ref(NULL, THAW_BVH_MAX_TRIS + 1, lo, hi, &node, &err) ==
	      THAW_ERR_RANGE);
	CHECK(thaw_bvh_build_ref(tri, 1, lo, lo, &node, &err) == THAW_OK); /* flat box is fine */
}

/* The tracer as a closest-hit query: no floor, no lights (no shadow rays)
 * and max_depth 0 (no secondary rays), so the primary ray's one segment
 * ends on the nearest ice or water, at its t, or on the sky. */
static struct thaw_scene probe_scene;

static void probe_init(void)
{
	fx_scene(&probe_scene, 1, 1);
	probe_scene.floor.enabled = 0;
	probe_scene.light_count = 0;
	probe_scene.render.max_depth = 0;
}

/* One ray from o along d through the C tracer's trace(): 1 and *t (m, along
 * d normalised) if it ends on `want` (THAW_TRACE_END_ICE or _WATER), 0 on
 * the sky, -1 if the probe failed or the ray ended anywhere else. */
static int probe(const struct thaw_trace_frame *f, const float o[3], const float d[3], int want,
		 float *t)
{
	static struct thaw_trace_ray_log lg;
	struct thaw_error err = {0};
	float rgb[3];
	if (thaw_trace_ref_ray(&probe_scene, f, o, d, rgb, &lg, &err))
		return -1;
	if (lg.n != 1 || lg.dropped)
		return -1;
	if (lg.seg[0].end == THAW_TRACE_END_SKY)
		return 0;
	if (lg.seg[0].end != want)
		return -1;
	*t = lg.seg[0].t;
	return 1;
}

static struct thaw_trace_frame tri_frame(const float *v, uint32_t n,
					 const struct thaw_bvh_node *nodes)
{
	return (struct thaw_trace_frame){.verts_host = v,
					 .nodes_host = nodes,
					 .tri_count = n,
					 .node_count = thaw_bvh_node_count(n)};
}

static struct thaw_trace_frame sphere_frame(const float *s, uint32_t n,
					    const struct thaw_bvh_node *nodes)
{
	return (struct thaw_trace_frame){.spheres_host = s,
					 .sphere_nodes_host = nodes,
					 .sphere_count = n,
					 .sphere_node_count = thaw_bvh_node_count(n)};
}

/*
 * Brute force in the LBVH node layout: node i holds primitive i and node
 * i + 1 (the last one the last two primitives), and every box is [lo, hi]
 * widened by CHAIN_MARGIN, so the tracer's walk enters every node and tests
 * every primitive, one at a time, with the renderer's own arithmetic.
 */
static struct thaw_bvh_node *chain_nodes(uint32_t n, const float lo[3], const float hi[3])
{
	uint32_t nn = thaw_bvh_node_count(n);
	struct thaw_bvh_node *c = calloc(nn ? nn : 1, sizeof(*c));
	for (uint32_t i = 0; c && i < nn; i++) {
		for (int a = 0; a < 3; a++) {
			c[i].bmin[a] = lo[a] - CHAIN_MARGIN;
			c[i].bmax[a] = hi[a] + CHAIN_MARGIN;
		}
		c[i].left = ~(int32_t)i;
		c[i].right = i + 1 < nn ? (int32_t)(i + 1) : ~(int32_t)(i + 1);
	}
	if (c && n == 1)
		c[0].right = ~0;
	return c;
}

/* Exact cases of the tracer's ray-triangle test on the triangle (0,0,0),
 * (1,0,0), (0,1,0) and on the unit square of two triangles: inside, past
 * the hypotenuse and an edge, from behind (no culling), in the plane
 * (parallel), behind the origin, and along the shared diagonal (edges count
 * as inside, so no ray slips between the two). */
static void test_ray_tri(void)
{
	float v[2 * THAW_BVH_TRI_FLOATS] = {0};
	const float p[6][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 0}, {1, 1, 0}, {0, 1, 0}};
	for (int k = 0; k < 6; k++)
		memcpy(v + k * THAW_BVH_VERTEX_FLOATS, p[k], sizeof(p[k]));
	const float lo[3] = {0, 0, 0}, hi[3] = {1, 1, 0};
	const float up[3] = {0, 0, 1}, down[3] = {0, 0, -1};
	const int I = THAW_TRACE_END_ICE;
	struct thaw_bvh_node *nodes = build(v, 1, lo, hi);
	struct thaw_trace_frame f = tri_frame(v, 1, nodes);
	float t = -1;
	CHECK(probe(&f, (float[3]){0.3f, 0.4f, -2}, up, I, &t) == 1 && t == 2.0f);
	CHECK(probe(&f, (float[3]){0.3f, 0.4f, -2}, (float[3]){0, 0, 5}, I, &t) == 1 &&
	      t == 2.0f); /* t in metres, whatever |d| */
	CHECK(probe(&f, (float[3]){0.3f, 0.4f, 2}, down, I, &t) == 1 && t == 2.0f);
	CHECK(probe(&f, (float[3]){0.6f, 0.5f, -2}, up, I, &t) == 0);
	CHECK(probe(&f, (float[3]){-0.01f, 0.5f, -2}, up, I, &t) == 0);
	CHECK(probe(&f, (float[3]){0.3f, 0.4f, 1}, up, I, &t) == 0);
	CHECK(probe(&f, (float[3]){-1, 0.2f, 0}, (float[3]){1, 0, 0}, I, &t) == 0);
	free(nodes);
	/* The square: (0,0,0), (1,0,0), (1,1,0) and (0,0,0), (1,1,0), (0,1,0). */
	memcpy(v + 2 * THAW_BVH_VERTEX_FLOATS, p[4], sizeof(p[4]));
	nodes = build(v, 2, lo, hi);
	f = tri_frame(v, 2, nodes);
	for (int k = 1; k < 10; k++) {
		float x = 0.1f * (float)k;
		CHECK(probe(&f, (float[3]){x, x, -2}, up, I, &t) == 1 && t == 2.0f);
	}
	CHECK(probe(&f, (float[3]){0.9f, 0.2f, -2}, up, I, &t) == 1 && t == 2.0f);
	CHECK(probe(&f, (float[3]){0.2f, 0.9f, -2}, up, I, &t) == 1 && t == 2.0f);
	CHECK(probe(&f, (float[3]){1.01f, 0.5f, -2}, up, I, &t) == 0);
	free(nodes);
}

/* RAY_COUNT rays from around the cube towards points inside it; one in ten
 * is axis-aligned, so the slab test sees (near-)infinite inverse directions;
 * with starts (the spheres), one in five starts at a sphere's centre,
 * inside it (and often inside its neighbours), where the nearest hit is a
 * far side.  The tree's walk (ft) must find what brute force (fb, a chain)
 * finds, at the same t. */
static void compare_rays(const struct thaw_trace_frame *ft, const struct thaw_trace_frame *fb,
			 int want, const float *starts, uint32_t n, const char *what)
{
	uint32_t hits = 0, miss_match = 0, t_bad = 0, probe_bad = 0;
	for (int r = 0; r < RAY_COUNT; r++) {
		float o[3], d[3], tb = 0, tv = 0;
		for (int a = 0; a < 3; a++) {
			o[a] = -0.5f + 2.0f * frand();
			d[a] = (0.1f + 0.8f * frand()) - o[a];
		}
		if (starts && r % 5 == 1) {
			uint32_t from = (uint32_t)(frand() * (float)n) % n;
			for (int a = 0; a < 3; a++) {
				o[a] = starts[4 * from + a];
				d[a] = frand() - 0.5f;
			}
		}
		if (r % 10 == 0) {
			int axis = r / 10 % 3;
			for (int a = 0; a < 3; a++)
				d[a] = a == axis ? (r % 20 ? 1.0f : -1.0f) : 0.0f;
			o[axis] = r % 20 ? -1.0f : 2.0f;
		}
		int hb = probe(fb, o, d, want, &tb);
		int hv = probe(ft, o, d, want, &tv);
		if (hb < 0 || hv < 0) {
			probe_bad++;
			continue;
		}
		hits += hb;
		if (hb != hv) {
			miss_match++;
			continue;
		}
		if (hb)
			t_bad += !(fabs((double)tv - tb) <= RAY_T_TOL);
	}
	fprintf(stderr, "%s: %u of %d rays hit\n", what, hits, RAY_COUNT);
	CHECK(probe_bad == 0);
	CHECK(hits > RAY_COUNT / 10); /* the test means nothing if all miss */
	CHECK(miss_match == 0);
	CHECK(t_bad == 0);
}

static void test_rays(const float *v, uint32_t n, const char *what)
{
	float lo[3], hi[3];
	soup_bounds(v, n, lo, hi);
	struct thaw_bvh_node *nodes = build(v, n, lo, hi), *chain = chain_nodes(n, lo, hi);
	struct thaw_trace_frame ft = tri_frame(v, n, nodes), fb = tri_frame(v, n, chain);
	compare_rays(&ft, &fb, THAW_TRACE_END_ICE, NULL, n, what);
	free(chain);
	free(nodes);
}

static float *make_spheres(uint32_t n, float rmax)
{
	float *s = calloc(4 * (size_t)n + 1, sizeof(float));
	for (uint32_t i = 0; s && i < n; i++) {
		for (int a = 0; a < 3; a++)
			s[4 * i + a] = 0.1f + 0.8f * frand();
		s[4 * i + 3] = rmax * frand();
	}
	return s;
}

/* n spheres on only `centres` centres (equal Morton codes), radii vary. */
static float *make_dup_spheres(uint32_t n, uint32_t centres, float rmax)
{
	float *s = calloc(4 * (size_t)n + 1, sizeof(float));
	float *c = calloc(3 * (size_t)centres, sizeof(float));
	for (uint32_t j = 0; c && j < 3 * centres; j++)
		c[j] = 0.1f + 0.8f * frand();
	for (uint32_t i = 0; s && c && i < n; i++) {
		for (int a = 0; a < 3; a++)
			s[4 * i + a] = c[3 * (i % centres) + a];
		s[4 * i + 3] = rmax * frand();
	}
	free(c);
	return s;
}

/* The box the pipeline would quantize in: around every sphere. */
static void sphere_bounds(const float *s, uint32_t n, float lo[3], float hi[3])
{
	for (int a = 0; a < 3; a++) {
		lo[a] = INFINITY;
		hi[a] = -INFINITY;
	}
	for (uint32_t i = 0; i < n; i++)
		for (int a = 0; a < 3; a++) {
			lo[a] = fminf(lo[a], s[4 * i + a] - s[4 * i + 3]);
			hi[a] = fmaxf(hi[a], s[4 * i + a] + s[4 * i + 3]);
		}
}

static struct thaw_bvh_node *build_spheres(const float *s, uint32_t n, const float lo[3],
					   const float hi[3])
{
	uint32_t nn = thaw_bvh_node_count(n);
	struct thaw_bvh_node *nodes = calloc(nn ? nn : 1, sizeof(*nodes));
	struct thaw_error err = {0};
	CHECK(thaw_bvh_build_spheres_ref(s, n, lo, hi, nodes, &err) == THAW_OK);
	return nodes;
}

/* Representative point is the centre (thesis 5.5), not the box's centre
 * rounded: a sphere at (0, 1, 2) codes like a triangle whose box centre is
 * (0, 1, 2). */
static void test_sphere_morton(void)
{
	const float lo[3] = {-1, 0, 2}, hi[3] = {1, 4, 2};
	struct thaw_bvh_quant q = thaw_bvh_quant_setup(lo, hi);
	const float s[8] = {0, 1, 2, 0.25f, 0.5f, 2, 2, 3};
	CHECK(thaw_bvh_prim_morton(s, THAW_BVH_PRIM_SPHERE, 0, q) == thaw_bvh_morton3(512, 256, 0));
	CHECK(thaw_bvh_prim_morton(s, THAW_BVH_PRIM_SPHERE, 1, q) ==
	      thaw_bvh_morton3(768, 512, 0)); /* a radius past the bounds does not matter */
	thaw_f3 l, h;
	thaw_bvh_prim_box(s, THAW_BVH_PRIM_SPHERE, 0, &l, &h);
	CHECK(l.x == -0.25f && l.y == 0.75f && l.z == 1.75f);
	CHECK(h.x == 0.25f && h.y == 1.25f && h.z == 2.25f);
}

/* Exact cases of the tracer's ray-sphere test: in front of the unit sphere,
 * from inside it either way, behind it, tangent to it (grazing misses), a
 * direction that is not unit length, a zero direction (refused); a 1 mm drop
 * seen from 1 m, and a drop of radius 0 (misses). */
static void test_ray_sphere(void)
{
	float s[4] = {0, 0, 0, 1};
	const float lo[3] = {-1, -1, -1}, hi[3] = {1, 1, 1};
	const int W = THAW_TRACE_END_WATER;
	const float o[3] = {0, 0, -5}, d[3] = {0, 0, 1};
	struct thaw_bvh_node *nodes = build_spheres(s, 1, lo, hi);
	struct thaw_trace_frame f = sphere_frame(s, 1, nodes);
	float t = -1;
	CHECK(probe(&f, o, d, W, &t) == 1 && t == 4.0f);
	CHECK(probe(&f, o, (float[3]){0, 0, 2}, W, &t) == 1 && t == 4.0f);
	CHECK(probe(&f, (float[3]){0, 0, 0}, d, W, &t) == 1 && t == 1.0f);
	CHECK(probe(&f, (float[3]){0, 0, 0.5f}, (float[3]){0, 0, -1}, W, &t) == 1 && t == 1.5f);
	CHECK(probe(&f, (float[3]){0, 0, 5}, d, W, &t) == 0); /* behind */
	CHECK(probe(&f, (float[3]){0.999f, 0, -5}, d, W, &t) == 1);
	CHECK(probe(&f, (float[3]){1, 0, -5}, d, W, &t) == 0);
	CHECK(probe(&f, (float[3]){1.001f, 0, -5}, d, W, &t) == 0);
	CHECK(probe(&f, o, (float[3]){0, 0, 0}, W, &t) == -1);
	free(nodes);
	/* the closest-approach form keeps a 1 mm radius seen from 1 m */
	const float drop[4] = {0.3f, 0.2f, -1.0f, 0.001f}, eye[3] = {0, 0, 0};
	memcpy(s, drop, sizeof(s));
	nodes = build_spheres(s, 1, lo, hi);
	f = sphere_frame(s, 1, nodes);
	CHECK(probe(&f, eye, (float[3]){0.3f + 0.0009f, 0.2f, -1.0f}, W, &t) == 1);
	CHECK(probe(&f, eye, (float[3]){0.3f + 0.0011f, 0.2f, -1.0f}, W, &t) == 0);
	free(nodes);
	s[3] = 0.0f;
	nodes = build_spheres(s, 1, lo, hi);
	f = sphere_frame(s, 1, nodes);
	CHECK(probe(&f, eye, (float[3]){0.3f, 0.2f, -1.0f}, W, &t) == 0);
	free(nodes);
}

static void test_sphere_trees(void)
{
	const uint32_t sizes[] = {1, 2, 3, 1000, 100000};
	for (size_t k = 0; k < sizeof(sizes) / sizeof(sizes[0]); k++) {
		uint32_t n = sizes[k];
		float *s = make_spheres(n, 0.3f / cbrtf((float)n)), lo[3], hi[3];
		sphere_bounds(s, n, lo, hi);
		struct thaw_bvh_node *nodes = build_spheres(s, n, lo, hi);
		if (!check_tree_of(nodes, s, THAW_BVH_PRIM_SPHERE, n, lo, hi))
			fprintf(stderr, "random spheres: %u\n", n);
		free(nodes);
		free(s);
	}
	/* Equal centres: one for all (radius 0 among them), and 37 for 5000. */
	const uint32_t dup[][2] = {{2, 1}, {1000, 1}, {5000, 37}};
	for (size_t k = 0; k < sizeof(dup) / sizeof(dup[0]); k++) {
		uint32_t n = dup[k][0];
		float *s = make_dup_spheres(n, dup[k][1], 0.02f), lo[3], hi[3];
		s[3] = 0.0f;
		sphere_bounds(s, n, lo, hi);
		struct thaw_bvh_node *nodes = build_spheres(s, n, lo, hi);
		if (!check_tree_of(nodes, s, THAW_BVH_PRIM_SPHERE, n, lo, hi))
			fprintf(stderr, "duplicate spheres %u / %u\n", n, dup[k][1]);
		free(nodes);
		free(s);
	}
	/* Bounds smaller than the spheres: centres clamp, the tree stays valid. */
	float *s = make_spheres(2000, 0.05f);
	const float lo[3] = {0.4f, 0.4f, 0.4f}, hi[3] = {0.6f, 0.6f, 0.6f};
	struct thaw_bvh_node *nodes = build_spheres(s, 2000, lo, hi);
	check_tree_of(nodes, s, THAW_BVH_PRIM_SPHERE, 2000, lo, hi);
	free(nodes);
	/* The same argument checks as the triangle build. */
	struct thaw_error err = {0};
	struct thaw_bvh_node node = {{0}, 123, {0}, 456};
	const float bad_hi[3] = {1, -1, 1};
	CHECK(thaw_bvh_build_spheres_ref(s, 0, lo, hi, &node, &err) == THAW_OK);
	CHECK(node.left == 123 && node.right == 456);
	CHECK(thaw_bvh_build_spheres_ref(s, 1, lo, bad_hi, &node, &err) == THAW_ERR_RANGE);
	CHECK(thaw_bvh_build_spheres_ref(NULL, THAW_BVH_MAX_PRIMS + 1, lo, hi, &node, &err) ==
	      THAW_ERR_RANGE);
	free(s);
}

static void test_sphere_rays(const float *s, uint32_t n, const char *what)
{
	float lo[3], hi[3];
	sphere_bounds(s, n, lo, hi);
	struct thaw_bvh_node *nodes = build_spheres(s, n, lo, hi), *chain = chain_nodes(n, lo, hi);
	struct thaw_trace_frame ft = sphere_frame(s, n, nodes), fb = sphere_frame(s, n, chain);
	compare_rays(&ft, &fb, THAW_TRACE_END_WATER, s, n, what);
	free(chain);
	free(nodes);
}

int main(void)
{
	probe_init();
	test_morton();
	test_split_levels();
	test_sort();
	test_errors();
	test_trees();
	test_ray_tri();
	float *v = make_soup(10000, 0.05f);
	test_rays(v, 10000, "random soup");
	free(v);
	v = make_dup_soup(3000, 20, 0.05f);
	test_rays(v, 3000, "duplicate centroids");
	free(v);

	test_sphere_morton();
	test_ray_sphere();
	test_sphere_trees();
	float *s = make_spheres(10000, 0.03f);
	test_sphere_rays(s, 10000, "random spheres");
	free(s);
	s = make_dup_spheres(3000, 20, 0.08f); /* concentric shells: many ties broken by t */
	test_sphere_rays(s, 3000, "concentric spheres");
	free(s);
	return thaw_test_done();
}
