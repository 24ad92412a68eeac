/*
 * trace_cpu.c — the CPU tracer: the C twin's per-ray code
 * (cl/shared/trace_ray.h) on every core, over a wide tree collapsed from
 * the frame's LBVH.
 *
 * Each frame: collapse the LBVH into the 8-wide tree of trace_cpu_priv.h
 * (greedy by surface area, as the SAH weighs a box by the rays it meets:
 * the largest child is opened first until a node has 8 children; subtrees
 * of up to 4 triangles become leaf packs), then draw 16x16-pixel tiles on
 * the worker threads, each taking the next tile from one atomic counter.
 * A pixel depends only on its own rays, so the image does not depend on the
 * thread count or on which thread drew which tile.  Scratch (the tree) is
 * kept between frames and grows with the triangle count; nothing is
 * allocated per ray.
 */
#include <float.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "trace_cpu_priv.h"
#include "trace_params.h"
/* after trace_params.h, whose struct it reads */
#include "shared/trace_ray.h"

#define TILE	    16
#define MAX_THREADS 256

struct thaw_trace_cpu {
	int threads;
	void (*tile)(const struct trace_ctx *c, int x0, int y0, int x1, int y1, uint8_t *rgb);
	const char *isa;
	/* the wide tree and the collapse's scratch, grown as frames need and
	 * kept: capacities in elements */
	struct trace_wnode *nodes;
	struct trace_pack *packs;
	uint32_t *count; /* triangles under each binary node */
	uint32_t node_cap, pack_cap, count_cap;
	struct thaw_trace_cpu_stats stats;
};

enum thaw_status thaw_trace_cpu_create(const struct thaw_trace_cpu_desc *desc,
				       struct thaw_trace_cpu **out, struct thaw_error *err)
{
	struct thaw_trace_cpu_desc d = desc ? *desc : (struct thaw_trace_cpu_desc){0};
	if (!out)
		return thaw_error_set(err, THAW_ERR_USAGE, NULL, 0, 0, NULL,
				      "trace: out is required");
	*out = NULL;
	if (d.threads < 0 || d.threads > MAX_THREADS)
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, NULL,
				      "trace: %d CPU tracer threads (0 to %d)", d.threads,
				      MAX_THREADS);
	struct thaw_trace_cpu *t = calloc(1, sizeof(*t));
	if (!t)
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
	if (d.threads == 0) {
		long n = sysconf(_SC_NPROCESSORS_ONLN);
		d.threads = n < 1 ? 1 : n > MAX_THREADS ? MAX_THREADS : (int)n;
	}
	t->threads = d.threads;
	t->tile = trace_cpu_tile_portable;
	t->isa = "portable";
#ifdef THAW_TRACE_CPU_AVX2
	__builtin_cpu_init();
	if (!d.portable && __builtin_cpu_supports("avx2")) {
		t->tile = trace_cpu_tile_avx2;
		t->isa = "avx2";
	}
#endif
	t->stats.threads = t->threads;
	t->stats.isa = t->isa;
	*out = t;
	return THAW_OK;
}

void thaw_trace_cpu_destroy(struct thaw_trace_cpu *t)
{
	if (!t)
		return;
	free(t->nodes);
	free(t->packs);
	free(t->count);
	free(t);
}

/* The collapse: the binary tree of f, its subtree sizes, the tree built. */
struct collapse {
	const struct trace_ctx *c;
	struct thaw_trace_cpu *t;
	uint32_t nodes, packs;
	int32_t tris, bins; /* triangle and binary node counts: bounds on child refs */
	int nomem;
};

/* Grow *p (elements of size, *cap of them; the first keep kept) to hold at
 * least n, 32-byte aligned for the vector loads.  0 when out of memory. */
static int grow_to(void **p, uint32_t *cap, uint64_t n, size_t size, uint32_t keep)
{
	if (n <= *cap)
		return 1;
	uint64_t c = *cap ? *cap : 64;
	while (c < n)
		c *= 2;
	if (c > UINT32_MAX)
		return 0;
	void *q = aligned_alloc(32, (c * size + 31) / 32 * 32);
	if (!q)
		return 0;
	if (keep)
		memcpy(q, *p, (size_t)keep * size);
	free(*p);
	*p = q;
	*cap = (uint32_t)c;
	return 1;
}

static int valid_ref(const struct collapse *k, int32_t ref)
{
	return ref >= 0 ? ref < k->bins : ~ref < k->tris;
}

/* Triangles under ref (a leaf counts 1); fills t->count. */
static uint32_t subtree_count(struct collapse *k, int32_t ref, int depth)
{
	if (ref < 0)
		return 1;
	const struct thaw_trace_node *nd = &k->c->nodes[ref];
	uint32_t n = 0;
	if (depth < TRACE_WIDE_MAX_DEPTH) {
		if (valid_ref(k, nd->left))
			n += subtree_count(k, nd->left, depth + 1);
		if (valid_ref(k, nd->right))
			n += subtree_count(k, nd->right, depth + 1);
	}
	return k->t->count[ref] = n;
}

static void ref_box(const struct collapse *k, int32_t ref, float lo[3], float hi[3])
{
	if (ref >= 0) {
		memcpy(lo, k->c->nodes[ref].bmin, 3 * sizeof(float));
		memcpy(hi, k->c->nodes[ref].bmax, 3 * sizeof(float));
		return;
	}
	for (int a = 0; a < 3; a++) {
		lo[a] = FLT_MAX;
		hi[a] = -FLT_MAX;
	}
	for (int v = 0; v < 3; v++) {
		thaw_f3 p = vert_pos(k->c, ~ref, v);
		float q[3] = {p.x, p.y, p.z};
		for (int a = 0; a < 3; a++) {
			lo[a] = fminf(lo[a], q[a]);
			hi[a] = fmaxf(hi[a], q[a]);
		}
	}
}

static float ref_area(const struct collapse *k, int32_t ref)
{
	float lo[3], hi[3];
	ref_box(k, ref, lo, hi);
	float dx = hi[0] - lo[0], dy = hi[1] - lo[1], dz = hi[2] - lo[2];
	return dx * dy + dy * dz + dz * dx;
}

static int opens(const struct collapse *k, int32_t ref)
{
	return ref >= 0 && k->t->count[ref] > TRACE_PACK;
}

/* The triangles under ref, left to right, into pk from lane *n on. */
static void gather(const struct collapse *k, int32_t ref, struct trace_pack *pk, int *n, int depth)
{
	if (ref >= 0) {
		const struct thaw_trace_node *nd = &k->c->nodes[ref];
		if (depth >= TRACE_WIDE_MAX_DEPTH)
			return;
		if (valid_ref(k, nd->left))
			gather(k, nd->left, pk, n, depth + 1);
		if (valid_ref(k, nd->right))
			gather(k, nd->right, pk, n, depth + 1);
		return;
	}
	if (*n == TRACE_PACK)
		return;
	int i = (*n)++, tri = ~ref;
	/* tri_hit's p0, e1 and e2, the same subtractions */
	thaw_f3 p0 = vert_pos(k->c, tri, 0);
	thaw_f3 e1 = thaw_f3_sub(vert_pos(k->c, tri, 1), p0);
	thaw_f3 e2 = thaw_f3_sub(vert_pos(k->c, tri, 2), p0);
	pk->p0[0][i] = p0.x, pk->p0[1][i] = p0.y, pk->p0[2][i] = p0.z;
	pk->e1[0][i] = e1.x, pk->e1[1][i] = e1.y, pk->e1[2][i] = e1.z;
	pk->e2[0][i] = e2.x, pk->e2[1][i] = e2.y, pk->e2[2][i] = e2.z;
	pk->tri[i] = tri;
}

static int32_t make_pack(struct collapse *k, int32_t ref, int depth)
{
	/* a valid tree has at most one pack a triangle; only one with shared
	 * subtrees would go on */
	if (k->packs > (uint32_t)k->tris + 1 ||
	    !grow_to((void **)&k->t->packs, &k->t->pack_cap, (uint64_t)k->packs + 1,
		     sizeof(*k->t->packs), k->packs)) {
		k->nomem |= k->packs <= (uint32_t)k->tris + 1;
		return TRACE_WIDE_EMPTY;
	}
	struct trace_pack *pk = &k->t->packs[k->packs];
	memset(pk, 0, sizeof(*pk));
	int n = 0;
	gather(k, ref, pk, &n, depth);
	return ~(int32_t)k->packs++;
}

/* The wide node over binary node bin: its two children, then the child of
 * largest area opened into its two until there are TRACE_WIDE. */
static int32_t make_node(struct collapse *k, int32_t bin, int depth)
{
	if (k->nodes > (uint32_t)k->tris ||
	    !grow_to((void **)&k->t->nodes, &k->t->node_cap, (uint64_t)k->nodes + 1,
		     sizeof(*k->t->nodes), k->nodes)) {
		k->nomem |= k->nodes <= (uint32_t)k->tris;
		return make_pack(k, bin, depth);
	}
	int32_t me = (int32_t)k->nodes++;
	int32_t slot[TRACE_WIDE];
	int sdepth[TRACE_WIDE];
	float area[TRACE_WIDE];
	int n = 0;
	const struct thaw_trace_node *nd = &k->c->nodes[bin];
	int32_t kids[2] = {nd->left, nd->right};
	for (int i = 0; i < 2; i++)
		if (valid_ref(k, kids[i]) && depth + 1 <= TRACE_WIDE_MAX_DEPTH) {
			slot[n] = kids[i];
			sdepth[n] = depth + 1;
			area[n++] = ref_area(k, kids[i]);
		}
	while (n < TRACE_WIDE) {
		int best = -1;
		for (int i = 0; i < n; i++)
			if (opens(k, slot[i]) && sdepth[i] < TRACE_WIDE_MAX_DEPTH &&
			    (best < 0 || area[i] > area[best]))
				best = i;
		if (best < 0)
			break;
		const struct thaw_trace_node *b = &k->c->nodes[slot[best]];
		int d = sdepth[best] + 1, m = 0;
		int32_t sub[2] = {b->left, b->right};
		int32_t put[2];
		for (int i = 0; i < 2; i++)
			if (valid_ref(k, sub[i]))
				put[m++] = sub[i];
		/* the first takes the opened child's slot, the second the next */
		for (int i = 0; i < m; i++) {
			int s = i == 0 ? best : n++;
			slot[s] = put[i];
			sdepth[s] = d;
			area[s] = ref_area(k, put[i]);
		}
		if (m == 0) {
			slot[best] = slot[--n];
			sdepth[best] = sdepth[n];
			area[best] = area[n];
		}
	}
	int32_t child[TRACE_WIDE];
	for (int i = 0; i < n; i++)
		child[i] = opens(k, slot[i]) && sdepth[i] < TRACE_WIDE_MAX_DEPTH
				   ? make_node(k, slot[i], sdepth[i])
				   : make_pack(k, slot[i], sdepth[i]);
	struct trace_wnode *w = &k->t->nodes[me];
	for (int i = 0; i < TRACE_WIDE; i++) {
		float lo[3] = {FLT_MAX, FLT_MAX, FLT_MAX}, hi[3] = {FLT_MAX, FLT_MAX, FLT_MAX};
		if (i < n && child[i] != TRACE_WIDE_EMPTY)
			ref_box(k, slot[i], lo, hi);
		for (int a = 0; a < 3; a++) {
			w->lo[a][i] = lo[a];
			w->hi[a][i] = hi[a];
		}
		w->child[i] = i < n ? child[i] : TRACE_WIDE_EMPTY;
	}
	return me;
}

/* The worker's share: tiles from the shared counter until none is left. */
struct job {
	const struct trace_ctx *c;
	struct thaw_trace_cpu *t;
	uint8_t *rgb;
	atomic_int next;
	int tiles_x, tiles;
};

struct worker {
	struct job *job;
	struct trace_ctx c; /* the job's, with rays of its own */
	uint64_t rays[THAW_TRACE_RAY_KINDS];
	uint64_t mb; /* metaball queries */
	pthread_t thread;
};

static void *work(void *arg)
{
	struct worker *wk = arg;
	struct job *j = wk->job;
	const int w = j->c->p->counts[0], h = j->c->p->counts[1];
	for (;;) {
		int i = atomic_fetch_add(&j->next, 1);
		if (i >= j->tiles)
			break;
		int x0 = (i % j->tiles_x) * TILE, y0 = (i / j->tiles_x) * TILE;
		j->t->tile(&wk->c, x0, y0, x0 + TILE < w ? x0 + TILE : w,
			   y0 + TILE < h ? y0 + TILE : h, j->rgb);
	}
	return NULL;
}

enum thaw_status thaw_trace_cpu_render(struct thaw_trace_cpu *t, const struct thaw_scene *scene,
				       const struct thaw_trace_frame *f, uint8_t *rgb,
				       struct thaw_error *err)
{
	struct thaw_trace_params p;
	struct trace_ctx c;
	enum thaw_status st;

	if (!t || !scene || !f || !rgb)
		return thaw_error_set(err, THAW_ERR_USAGE, NULL, 0, 0, NULL,
				      "trace: tracer, scene, frame and rgb are required");
	if ((st = thaw_trace_host_setup(scene, f, &p, &c, err)))
		return st;
	double t0 = thaw_now_ms();
	/* room for the tree a frame of this size usually makes (about one
	 * node per 10 triangles, one pack per 3), grown further on demand */
	uint32_t n = f->tri_count;
	if (!grow_to((void **)&t->count, &t->count_cap, f->node_count, sizeof(*t->count), 0) ||
	    !grow_to((void **)&t->nodes, &t->node_cap, n / 8 + 1, sizeof(*t->nodes), 0) ||
	    !grow_to((void **)&t->packs, &t->pack_cap, n / 2 + 2, sizeof(*t->packs), 0))
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
	struct collapse k = {&c, t, 0, 0, (int32_t)n, (int32_t)f->node_count, 0};
	if (f->node_count) {
		subtree_count(&k, 0, 0);
		make_node(&k, 0, 0);
	}
	if (k.nomem)
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
	struct trace_wide wide = {t->nodes, t->packs, k.nodes, k.packs};
	c.wide = &wide;
	double t1 = thaw_now_ms();

	const int w = p.counts[0], h = p.counts[1];
	struct job job = {.c = &c, .t = t, .rgb = rgb, .tiles_x = (w + TILE - 1) / TILE};
	job.tiles = job.tiles_x * ((h + TILE - 1) / TILE);
	atomic_init(&job.next, 0);
	struct worker wk[MAX_THREADS];
	int workers = t->threads < job.tiles ? t->threads : job.tiles;
	int started = 1;
	for (int i = 0; i < workers; i++) {
		wk[i] = (struct worker){.job = &job, .c = c};
		wk[i].c.rays = wk[i].rays;
		wk[i].c.mb = &wk[i].mb;
	}
	/* the calling thread is worker 0; a thread that cannot start leaves
	 * its tiles to the others */
	for (int i = 1; i < workers; i++) {
		if (pthread_create(&wk[i].thread, NULL, work, &wk[i]) != 0)
			break;
		started++;
	}
	work(&wk[0]);
	for (int i = 1; i < started; i++)
		pthread_join(wk[i].thread, NULL);

	struct thaw_trace_cpu_stats *s = &t->stats;
	memset(s, 0, sizeof(*s));
	for (int i = 0; i < workers; i++)
		for (int r = 0; r < THAW_TRACE_RAY_KINDS; r++)
			s->rays[r] += wk[i].rays[r];
	for (int i = 0; i < workers; i++)
		s->metaball_queries += wk[i].mb;
	s->build_ms = t1 - t0;
	s->trace_ms = thaw_now_ms() - t1;
	s->wide_nodes = k.nodes;
	s->leaves = k.packs;
	s->threads = started;
	s->isa = t->isa;
	return THAW_OK;
}

void thaw_trace_cpu_stats(const struct thaw_trace_cpu *t, struct thaw_trace_cpu_stats *out)
{
	if (t && out)
		*out = t->stats;
}
