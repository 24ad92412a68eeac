/*
 * trace_bench.c — `thaw bench trace`: ms per frame and Mrays/s per ray kind
 * for each tracer (the CPU tracer on all cores and on one, the C twin, GL
 * where EGL and GL 4.5 exist) at several image sizes, on the bunny: the
 * marching-cubes surface of scenes/bunny.json's ice at frame 0 (the voxel
 * and surface stages' C twins, as a --device ref run draws it) and the bvh
 * stage's LBVH over it.  Not part of the stage: a library of its own,
 * linked by the CLI and the trace_bench program only.
 *
 * Per kind: primary = W*H / (frame at max_depth 0 with no lights); shadow =
 * shadow rays at max_depth 0 / (that frame less the primary-only one);
 * secondary = (secondary rays + their shadow rays) / (the full frame less
 * the max_depth 0 one).  Each difference includes the shading of what the
 * rays hit, so these are rates of whole rays, not of traversal alone.  The
 * counts come from the CPU tracer; every tracer casts the same rays.  Each
 * rate is given by wall time and, in brackets, by process CPU time (Mrays
 * per CPU second, all threads), which a shared machine disturbs less.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "thaw/bench.h"
#include "thaw/bvh.h"
#include "thaw/gl.h"
#include "thaw/import.h"
#include "thaw/surface.h"
#include "thaw/trace.h"
#include "thaw/voxel.h"
#include "trace_dump.h"

#define MAX_SIZES 8
#define MAX_RUNS  51
/* The C twin and GL are slow at 1080p: at most this many runs each. */
#define SLOW_RUNS 3

enum config { FULL, DEPTH0, PRIMARY, CONFIGS };

struct bunny {
	float *verts;
	uint32_t tris;
	struct thaw_bvh_node *nodes;
	double mc_ms, lbvh_ms;
};

static enum thaw_status load_bunny(const struct thaw_scene *s, struct bunny *b,
				   struct thaw_error *err)
{
	struct thaw_mesh *mesh = NULL;
	struct thaw_ice *ice = NULL;
	struct thaw_surface_grid grid;
	enum thaw_status st;
	if (s->ice_count < 1)
		return thaw_error_set(err, THAW_ERR_RANGE, s->path, 0, 0, "ice",
				      "bench trace needs a scene with ice");
	if ((st = thaw_import_scene_ice(&s->ice[0], s->path, &mesh, NULL, err)))
		return st;
	st = thaw_voxelize(mesh,
			   &(struct thaw_voxel_desc){.resolution = s->ice[0].resolution,
						     .temperature = s->ice[0].temperature,
						     .snap = 1},
			   &ice, err);
	thaw_mesh_free(mesh);
	if (st)
		return st;
	double t0 = thaw_now_ms();
	st = thaw_surface_extract_ref(ice, &(struct thaw_surface_params){0}, &b->verts, &b->tris,
				      &grid, err);
	thaw_ice_free(ice);
	if (st)
		return st;
	double t1 = thaw_now_ms();
	b->nodes = calloc(thaw_bvh_node_count(b->tris) + 1, sizeof(*b->nodes));
	if (!b->nodes)
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
	st = thaw_bvh_build_ref(b->verts, b->tris, grid.bmin, grid.bmax, b->nodes, err);
	b->mc_ms = t1 - t0;
	b->lbvh_ms = thaw_now_ms() - t1;
	return st;
}

/* One tracer as the bench drives it. */
struct tracer {
	const char *name;
	int slow;
	struct thaw_trace_cpu *cpu;
	struct thaw_gl *gl;
	struct thaw_trace_gl *glt[CONFIGS];
	struct thaw_gl_buffer vb, nb;
};

static enum thaw_status render(struct tracer *t, int config, const struct thaw_scene *s,
			       const struct thaw_trace_frame *f, uint8_t *rgb,
			       struct thaw_error *err)
{
	if (t->cpu)
		return thaw_trace_cpu_render(t->cpu, s, f, rgb, err);
	if (t->gl)
		return thaw_trace_gl_render(t->glt[config], f, rgb, err);
	return thaw_trace_ref_render(s, f, rgb, err);
}

/* Process CPU time, all threads (llvmpipe's and the workers' included):
 * steadier than wall time on a shared machine. */
static double cpu_ms(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
	return ts.tv_sec * 1e3 + ts.tv_nsec / 1e6;
}

static int cmp_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;
	return (x > y) - (x < y);
}

/* Median wall time, CPU time and tree build time of runs frames, after one
 * to warm up. */
static enum thaw_status time_frames(struct tracer *t, int config, const struct thaw_scene *s,
				    const struct thaw_trace_frame *f, uint8_t *rgb, int runs,
				    double *ms, double *cpu, double *build_ms,
				    struct thaw_error *err)
{
	double v[MAX_RUNS], b[MAX_RUNS], u[MAX_RUNS];
	enum thaw_status st = render(t, config, s, f, rgb, err);
	for (int i = 0; i < runs && !st; i++) {
		double t0 = thaw_now_ms(), c0 = cpu_ms();
		st = render(t, config, s, f, rgb, err);
		v[i] = thaw_now_ms() - t0;
		u[i] = cpu_ms() - c0;
		b[i] = 0.0;
		if (t->cpu) {
			struct thaw_trace_cpu_stats cs;
			thaw_trace_cpu_stats(t->cpu, &cs);
			b[i] = cs.build_ms;
		}
	}
	if (st)
		return st;
	qsort(v, runs, sizeof(*v), cmp_double);
	qsort(b, runs, sizeof(*b), cmp_double);
	qsort(u, runs, sizeof(*u), cmp_double);
	*ms = v[runs / 2];
	*cpu = u[runs / 2];
	*build_ms = b[runs / 2];
	return THAW_OK;
}

static void configure(struct thaw_scene *dst, const struct thaw_scene *s, int config, int w, int h)
{
	*dst = *s;
	dst->render.width = w;
	dst->render.height = h;
	if (config != FULL)
		dst->render.max_depth = 0;
	if (config == PRIMARY)
		dst->light_count = 0;
}

static int usage(void)
{
	fprintf(stderr,
		"usage: thaw bench trace [SCENE] [--runs N] [--size WxH]... [--no-gl] "
		"[--no-ref] [--dump DIR] [--metaballs N]... [--no-water-bvh] [--picture DIR]\n");
	return 2;
}

/* The puddle of --metaballs: n drops on a jittered lattice of spacing dx
 * (r_eq = 0.62 dx, the SPH spacing's ball, docs/metaball.md), two layers
 * on the floor in a square centred in front of the ice, as melt water
 * lies; a fixed sequence. */
#define PUDDLE_DX 0.0024f /* m: about the bunny's lattice cell (15 cm / 64) */
static void puddle(float *sph, uint32_t n, float floor_y, float bmin[3], float bmax[3])
{
	uint32_t side = 1;
	while (2 * side * side < n)
		side++;
	uint64_t x = 0x9e3779b97f4a7c15ull;
	for (int a = 0; a < 3; a++)
		bmin[a] = 1e30f, bmax[a] = -1e30f;
	for (uint32_t i = 0; i < n; i++) {
		uint32_t layer = i / (side * side), k = i % (side * side);
		float p[3] = {((float)(k % side) - 0.5f * (float)side) * PUDDLE_DX,
			      floor_y + (0.6f + (float)layer) * PUDDLE_DX,
			      0.04f + ((float)(k / side) - 0.5f * (float)side) * PUDDLE_DX};
		for (int a = 0; a < 3; a++) {
			x ^= x << 13, x ^= x >> 7, x ^= x << 17;
			p[a] += 0.2f * PUDDLE_DX * ((float)(x >> 40) / (float)(1 << 24) - 0.5f);
			sph[4 * i + a] = p[a];
		}
		sph[4 * i + 3] = 0.62f * PUDDLE_DX;
		for (int a = 0; a < 3; a++) {
			bmin[a] = fminf(bmin[a], p[a] - sph[4 * i + 3]);
			bmax[a] = fmaxf(bmax[a], p[a] + sph[4 * i + 3]);
		}
	}
}

/* --picture DIR: merging drops close up (docs/trace.md), as metaballs and
 * as spheres, DIR/drops_metaballs.ppm and DIR/drops_spheres.ppm: pairs of
 * drops of r_eq 5 mm whose centres are 1.8 to 2.8 r_eq apart (spheres touch
 * at 2, metaballs join up to 2.39), a row of seven at 1.6 r_eq and a lone
 * drop, on the floor. */
static enum thaw_status picture(const char *dir, const struct thaw_scene *scene, struct tracer *tr,
				struct thaw_error *err)
{
	const float r = 0.005f, y = scene->floor.height + 0.8f * r;
	float sph[64 * 4], lo[3] = {1e30f, 1e30f, 1e30f}, hi[3] = {-1e30f, -1e30f, -1e30f};
	uint32_t n = 0;
	for (int k = 0; k < 6; k++) { /* pairs, left to right */
		float gap = (1.8f + 0.2f * (float)k) * r, x = (-0.06f + 0.024f * (float)k);
		for (int j = 0; j < 2; j++) {
			float *q = sph + 4 * n++;
			q[0] = x + (j ? 0.5f : -0.5f) * gap, q[1] = y, q[2] = 0.0f, q[3] = r;
		}
	}
	for (int j = 0; j < 7; j++) { /* a row behind */
		float *q = sph + 4 * n++;
		q[0] = -0.03f + 1.6f * r * (float)j, q[1] = y, q[2] = -0.03f, q[3] = r;
	}
	float *q = sph + 4 * n++; /* a lone drop in front */
	q[0] = 0.0f, q[1] = y, q[2] = 0.025f, q[3] = r;
	for (uint32_t i = 0; i < n; i++)
		for (int a = 0; a < 3; a++) {
			lo[a] = fminf(lo[a], sph[4 * i + a] - r);
			hi[a] = fmaxf(hi[a], sph[4 * i + a] + r);
		}
	struct thaw_bvh_node nodes[64];
	enum thaw_status st = thaw_bvh_build_spheres_ref(sph, n, lo, hi, nodes, err);
	struct thaw_scene sc = *scene;
	sc.render.width = 960;
	sc.render.height = 400;
	sc.floor.checker = 0.01f;
	sc.camera.position[0] = 0.0f, sc.camera.position[1] = y + 0.045f;
	sc.camera.position[2] = 0.1f;
	sc.camera.look_at[0] = 0.0f, sc.camera.look_at[1] = y, sc.camera.look_at[2] = -0.005f;
	sc.camera.fov_deg = 40.0f;
	struct thaw_trace_frame f = {.spheres_host = sph,
				     .sphere_nodes_host = nodes,
				     .sphere_count = n,
				     .sphere_node_count = thaw_bvh_node_count(n)};
	uint8_t *rgb = malloc((size_t)sc.render.width * sc.render.height * 3);
	if (!rgb)
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
	for (int k = 0; k < 2 && !st; k++) {
		sc.render.water = k ? THAW_TRACE_WATER_SPHERES : THAW_TRACE_WATER_METABALLS;
		st = thaw_trace_cpu_render(tr->cpu, &sc, &f, rgb, err);
		char path[4096];
		snprintf(path, sizeof(path), "%s/drops_%s.ppm", dir, k ? "spheres" : "metaballs");
		FILE *o = st ? NULL : fopen(path, "wb");
		if (!st && !o)
			st = thaw_error_set(err, THAW_ERR_IO, path, 0, 0, NULL, "cannot create");
		if (o) {
			fprintf(o, "P6\n%d %d\n255\n", sc.render.width, sc.render.height);
			fwrite(rgb, 3, (size_t)sc.render.width * sc.render.height, o);
			fclose(o);
		}
	}
	free(rgb);
	return st;
}

/* --metaballs: the CPU tracer (GL draws them too, 5x slower on llvmpipe:
 * docs/trace.md; the C twin draws the same bytes, slower) on the bunny
 * with n metaballs, the water LBVH (the bvh stage's C build, timed) or
 * none (every ball gathered per ray). */
static enum thaw_status bench_water(FILE *out, const struct thaw_scene *scene,
				    const struct bunny *b, struct tracer *tr, int sizes[][2],
				    int nsizes, const int *counts, int ncounts, int no_bvh,
				    int runs, struct thaw_error *err)
{
	enum thaw_status st = THAW_OK;
	fprintf(out, "\n### metaballs (render.water = metaballs), CPU tracer\n\n"
		     "| size | metaballs | water BVH | BVH build ms | tracer | frame ms | frame "
		     "CPU ms | depth 0 ms | metaball queries |\n"
		     "|---|---:|---|---:|---|---:|---:|---:|---:|\n");
	for (int ci = 0; ci < ncounts && !st; ci++) {
		uint32_t n = (uint32_t)counts[ci];
		float *sph = malloc((size_t)(n ? n : 1) * 4 * sizeof(float));
		struct thaw_bvh_node *nodes = calloc(thaw_bvh_node_count(n) + 1, sizeof(*nodes));
		float lo[3], hi[3];
		if (!sph || !nodes) {
			free(sph);
			free(nodes);
			return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL,
					      "out of memory");
		}
		puddle(sph, n, scene->floor.height, lo, hi);
		double t0 = thaw_now_ms();
		if (n)
			st = thaw_bvh_build_spheres_ref(sph, n, lo, hi, nodes, err);
		double build = thaw_now_ms() - t0;
		for (int si = 0; si < nsizes && !st; si++) {
			int w = sizes[si][0], h = sizes[si][1];
			uint8_t *rgb = malloc((size_t)w * h * 3);
			if (!rgb) {
				st = thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL,
						    "out of memory");
				break;
			}
			for (int nb = 0; nb <= (no_bvh && n) && !st; nb++)
				for (int ti = 0; ti < 2 && !st; ti++) {
					if (nb && ti)
						continue; /* no BVH: all cores only */
					struct thaw_trace_frame f = {
						.verts_host = b->verts,
						.nodes_host = b->nodes,
						.tri_count = b->tris,
						.node_count = thaw_bvh_node_count(b->tris),
						.spheres_host = sph,
						.sphere_nodes_host = nodes,
						.sphere_count = n,
						.sphere_node_count = thaw_bvh_node_count(n),
						.metaball_no_bvh = nb};
					if (!n)
						f.sphere_node_count = 0;
					double ms[2] = {0, 0}, cpu[2] = {0, 0}, bld;
					struct thaw_scene sc;
					/* no BVH is slow: one full frame, no warm-up */
					for (int c = 0; c < (nb ? 1 : 2) && !st; c++) {
						configure(&sc, scene, c ? DEPTH0 : FULL, w, h);
						sc.render.water = THAW_TRACE_WATER_METABALLS;
						if (nb) {
							double t1 = thaw_now_ms(), c1 = cpu_ms();
							st = render(&tr[ti], c, &sc, &f, rgb, err);
							ms[c] = thaw_now_ms() - t1;
							cpu[c] = cpu_ms() - c1;
						} else {
							st = time_frames(&tr[ti], c, &sc, &f, rgb,
									 runs, &ms[c], &cpu[c],
									 &bld, err);
						}
					}
					if (st)
						break;
					/* the full frame's queries */
					if (!nb) {
						configure(&sc, scene, FULL, w, h);
						sc.render.water = THAW_TRACE_WATER_METABALLS;
						st = thaw_trace_cpu_render(tr[ti].cpu, &sc, &f, rgb,
									   err);
					}
					struct thaw_trace_cpu_stats cs;
					thaw_trace_cpu_stats(tr[ti].cpu, &cs);
					char bs[32] = "—", d0[32] = "—";
					if (!nb)
						snprintf(d0, sizeof(d0), "%.1f", ms[1]);
					if (n && !nb)
						snprintf(bs, sizeof(bs), "%.2f", build);
					fprintf(out,
						"| %dx%d | %u | %s | %s | %s | %.1f | %.0f | %s | "
						"%llu |\n",
						w, h, n,
						!n   ? "—"
						: nb ? "none"
						     : "LBVH (C build)",
						bs, tr[ti].name, ms[0], cpu[0], d0,
						(unsigned long long)cs.metaball_queries);
					fflush(out);
				}
			free(rgb);
		}
		free(sph);
		free(nodes);
	}
	return st;
}

int thaw_bench_trace(int argc, char **argv, FILE *out)
{
	const char *scene_path = NULL, *dump = NULL, *picture_dir = NULL;
	int runs = 5, nsizes = 0, no_gl = 0, no_ref = 0, ncounts = 0, no_water_bvh = 0;
	int sizes[MAX_SIZES][2], counts[MAX_SIZES];
	for (int i = 0; i < argc; i++) {
		if (!strcmp(argv[i], "--runs") && i + 1 < argc) {
			runs = atoi(argv[++i]);
			if (runs < 1 || runs > MAX_RUNS)
				return usage();
		} else if (!strcmp(argv[i], "--size") && i + 1 < argc) {
			if (nsizes == MAX_SIZES ||
			    sscanf(argv[++i], "%dx%d", &sizes[nsizes][0], &sizes[nsizes][1]) != 2)
				return usage();
			nsizes++;
		} else if (!strcmp(argv[i], "--no-gl")) {
			no_gl = 1;
		} else if (!strcmp(argv[i], "--no-ref")) {
			no_ref = 1;
		} else if (!strcmp(argv[i], "--metaballs") && i + 1 < argc) {
			if (ncounts == MAX_SIZES || (counts[ncounts] = atoi(argv[++i])) < 0)
				return usage();
			ncounts++;
		} else if (!strcmp(argv[i], "--no-water-bvh")) {
			no_water_bvh = 1;
		} else if (!strcmp(argv[i], "--picture") && i + 1 < argc) {
			picture_dir = argv[++i];
		} else if (!strcmp(argv[i], "--dump") && i + 1 < argc) {
			dump = argv[++i];
		} else if (argv[i][0] != '-' && !scene_path) {
			scene_path = argv[i];
		} else {
			return usage();
		}
	}
	/* --dump: the first --size, else the thesis's 720x720 */
	int dump_size[2] = {nsizes ? sizes[0][0] : 720, nsizes ? sizes[0][1] : 720};
	if (nsizes == 0) {
		static const int def[3][2] = {{320, 240}, {720, 720}, {1920, 1080}};
		memcpy(sizes, def, sizeof(def));
		nsizes = 3;
	}
	char path[1200];
	if (!scene_path) {
		const char *root = getenv("THAW_SOURCE_ROOT");
		snprintf(path, sizeof(path), "%s%sscenes/bunny.json", root ? root : "",
			 root ? "/" : "");
		scene_path = path;
	}

	struct thaw_error err = {0};
	struct thaw_scene *scene = NULL;
	struct bunny b = {0};
	enum thaw_status st = thaw_scene_load(scene_path, &scene, &err);
	if (!st)
		st = load_bunny(scene, &b, &err);
	if (dump) {
		if (!st) {
			struct thaw_scene sc = *scene;
			sc.render.width = dump_size[0];
			sc.render.height = dump_size[1];
			struct thaw_trace_frame f = {.verts_host = b.verts,
						     .nodes_host = b.nodes,
						     .tri_count = b.tris,
						     .node_count = thaw_bvh_node_count(b.tris)};
			st = trace_bench_dump(&sc, &f, dump, out, &err);
		}
		free(b.verts);
		free(b.nodes);
		thaw_scene_free(scene);
		if (st)
			thaw_error_print(&err, stderr);
		return thaw_status_exit_code(st);
	}
	struct tracer tr[4] = {{.name = "cpu"},
			       {.name = "cpu, 1 thread"},
			       {.name = "ref (C twin)", .slow = 1},
			       {.name = "gl", .slow = 1}};
	int ntr = 0;
	if (!st)
		st = thaw_trace_cpu_create(NULL, &tr[0].cpu, &err);
	if (!st)
		st = thaw_trace_cpu_create(&(struct thaw_trace_cpu_desc){.threads = 1}, &tr[1].cpu,
					   &err);
	ntr = 2;
	if (!st && !no_ref)
		tr[ntr++] = tr[2];
	if (!st && !no_gl) {
		struct tracer *g = &tr[ntr];
		*g = tr[3];
		struct thaw_error gl_err = {0};
		size_t vbytes = (size_t)b.tris * 18 * sizeof(float);
		size_t nbytes = (size_t)thaw_bvh_node_count(b.tris) * sizeof(*b.nodes);
		if (thaw_gl_create(&g->gl, &gl_err) ||
		    thaw_gl_buffer_create(g->gl, vbytes, 0, &g->vb, &gl_err) ||
		    thaw_gl_buffer_upload(&g->vb, b.verts, vbytes, &gl_err) ||
		    thaw_gl_buffer_create(g->gl, nbytes, 0, &g->nb, &gl_err) ||
		    thaw_gl_buffer_upload(&g->nb, b.nodes, nbytes, &gl_err)) {
			fprintf(out, "(no GL tracer: %s)\n\n", gl_err.message);
			thaw_gl_buffer_destroy(&g->vb);
			thaw_gl_buffer_destroy(&g->nb);
			thaw_gl_destroy(g->gl);
			g->gl = NULL;
		} else {
			ntr++;
		}
	}
	if (st)
		goto out;
	if (picture_dir) {
		st = picture(picture_dir, scene, &tr[0], &err);
		goto out;
	}
	if (ncounts) {
		/* --metaballs: the water table only */
		st = bench_water(out, scene, &b, tr, sizes, nsizes, counts, ncounts, no_water_bvh,
				 runs, &err);
		goto out;
	}

	struct thaw_trace_cpu_stats cs;
	thaw_trace_cpu_stats(tr[0].cpu, &cs);
	fprintf(out,
		"## thaw bench trace: %s\n\n%u triangles (marching cubes of ice[0], C twin, "
		"%.0f ms; LBVH %.1f ms), max_depth %d, %d light(s), ice_transparency %.2f; "
		"median of %d runs (%d for the C twin and GL), wall ms\n\n",
		scene_path, b.tris, b.mc_ms, b.lbvh_ms, scene->render.max_depth, scene->light_count,
		scene->render.ice_transparency, runs, runs < SLOW_RUNS ? runs : SLOW_RUNS);
	/* the machine may be shared: say how busy it was */
	double load = -1;
	FILE *la = fopen("/proc/loadavg", "r");
	if (la) {
		if (fscanf(la, "%lf", &load) != 1)
			load = -1;
		fclose(la);
	}
	fprintf(out, "load average (1 min) at the start: %.2f\n\n", load);
	fprintf(out, "| size | tracer | frame ms | frame CPU ms | depth 0 ms | primary only ms "
		     "| tree build ms | primary Mrays/s (per CPU-s) | shadow Mrays/s (per CPU-s) "
		     "| secondary Mrays/s (per CPU-s) |\n");
	fprintf(out, "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|\n");
	uint8_t *rgb = NULL;
	for (int si = 0; si < nsizes && !st; si++) {
		int w = sizes[si][0], h = sizes[si][1];
		free(rgb);
		rgb = malloc((size_t)w * h * 3);
		if (!rgb) {
			st = thaw_error_set(&err, THAW_ERR_NOMEM, NULL, 0, 0, NULL,
					    "out of memory");
			break;
		}
		struct thaw_trace_frame f = {.verts_host = b.verts,
					     .nodes_host = b.nodes,
					     .tri_count = b.tris,
					     .node_count = thaw_bvh_node_count(b.tris),
					     .verts = &tr[ntr - 1].vb,
					     .nodes = &tr[ntr - 1].nb};
		/* the rays each configuration casts, counted by the CPU tracer */
		uint64_t rays[CONFIGS][THAW_TRACE_RAY_KINDS];
		for (int c = 0; c < CONFIGS && !st; c++) {
			struct thaw_scene sc;
			configure(&sc, scene, c, w, h);
			st = thaw_trace_cpu_render(tr[0].cpu, &sc, &f, rgb, &err);
			thaw_trace_cpu_stats(tr[0].cpu, &cs);
			memcpy(rays[c], cs.rays, sizeof(cs.rays));
		}
		/* GL keeps the scene it was built for, the image size included */
		for (int ti = 0; ti < ntr && !st; ti++)
			for (int c = 0; c < CONFIGS && !st && tr[ti].gl; c++) {
				struct thaw_scene sc;
				configure(&sc, scene, c, w, h);
				thaw_trace_gl_destroy(tr[ti].glt[c]);
				tr[ti].glt[c] = NULL;
				st = thaw_trace_gl_create(tr[ti].gl, &sc, &tr[ti].glt[c], &err);
			}
		for (int ti = 0; ti < ntr && !st; ti++) {
			double ms[CONFIGS], cpu[CONFIGS], build[CONFIGS];
			int n = tr[ti].slow && runs > SLOW_RUNS ? SLOW_RUNS : runs;
			for (int c = 0; c < CONFIGS && !st; c++) {
				struct thaw_scene sc;
				configure(&sc, scene, c, w, h);
				st = time_frames(&tr[ti], c, &sc, &f, rgb, n, &ms[c], &cpu[c],
						 &build[c], &err);
			}
			if (st)
				break;
			/* per kind, by wall time and by CPU time (Mrays per CPU second) */
			double n_prim = (double)rays[PRIMARY][THAW_TRACE_RAY_PRIMARY];
			double n_shad = (double)rays[DEPTH0][THAW_TRACE_RAY_SHADOW];
			double n_sec = (double)(rays[FULL][THAW_TRACE_RAY_SECONDARY] +
						rays[FULL][THAW_TRACE_RAY_SHADOW] -
						rays[DEPTH0][THAW_TRACE_RAY_SHADOW]);
			double rate[2][3];
			for (int k = 0; k < 2; k++) {
				const double *m = k ? cpu : ms;
				rate[k][0] = n_prim / m[PRIMARY] / 1e3;
				rate[k][1] = n_shad / (m[DEPTH0] - m[PRIMARY]) / 1e3;
				rate[k][2] = n_sec / (m[FULL] - m[DEPTH0]) / 1e3;
			}
			char bs[32] = "—";
			if (tr[ti].cpu)
				snprintf(bs, sizeof(bs), "%.2f", build[FULL]);
			fprintf(out,
				"| %dx%d | %s | %.1f | %.0f | %.1f | %.1f | %s | %.1f (%.1f) | "
				"%.1f (%.1f) | %.1f (%.1f) |\n",
				w, h, tr[ti].name, ms[FULL], cpu[FULL], ms[DEPTH0], ms[PRIMARY], bs,
				rate[0][0], rate[1][0], rate[0][1], rate[1][1], rate[0][2],
				rate[1][2]);
			fflush(out);
		}
		fprintf(stderr,
			"%dx%d: rays primary %llu, shadow %llu (depth 0: %llu), "
			"secondary %llu\n",
			w, h, (unsigned long long)rays[FULL][THAW_TRACE_RAY_PRIMARY],
			(unsigned long long)rays[FULL][THAW_TRACE_RAY_SHADOW],
			(unsigned long long)rays[DEPTH0][THAW_TRACE_RAY_SHADOW],
			(unsigned long long)rays[FULL][THAW_TRACE_RAY_SECONDARY]);
	}
	free(rgb);
	thaw_trace_cpu_stats(tr[0].cpu, &cs);
	if (!st)
		fprintf(out, "\nCPU tracer: %d threads, %s; wide tree %u nodes, %u leaves\n",
			cs.threads, cs.isa, cs.wide_nodes, cs.leaves);
out:
	for (int i = 0; i < 4; i++) {
		thaw_trace_cpu_destroy(tr[i].cpu);
		for (int c = 0; c < CONFIGS; c++)
			thaw_trace_gl_destroy(tr[i].glt[c]);
		thaw_gl_buffer_destroy(&tr[i].vb);
		thaw_gl_buffer_destroy(&tr[i].nb);
		thaw_gl_destroy(tr[i].gl);
	}
	free(b.verts);
	free(b.nodes);
	thaw_scene_free(scene);
	if (st) {
		thaw_error_print(&err, stderr);
		return thaw_status_exit_code(st);
	}
	return 0;
}
