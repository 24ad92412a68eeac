/*
 * ice_look.c — the experiments behind docs/trace.md's "Why the ice looked
 * like marble": frame 0 of a scene's ice (as `thaw bench trace` builds it:
 * the voxel and surface stages' C twins, the bvh stage's LBVH), with the
 * surface's normals as the stage makes them or replaced, drawn by the CPU
 * tracer, and a speckle metric over the ice's pixels.  Not part of the
 * stage: built on demand (ninja -C build src/trace/ice_look).
 *
 *   ice_look SCENE OUT.png [--set KEY=VALUE]... [--sigma S] [--normals N]
 *            [--crop X Y W H]
 *
 * --sigma S: the surface's normal_sigma (voxels; -1 the raw -grad Phi).
 * --normals stage | face: the stage's vertex normals, or each triangle's
 * own (flat shading; the tracer then has no smooth normal anywhere).
 * --normals source: not the ice at all but the model it was voxelized
 * from, with area-weighted vertex normals (the smooth surface the ice
 * stands for: what a perfect surface stage would give).
 * --time N: only time the surface stage, N runs each of the raw normals
 * and of --sigma, alternated, and print the medians (process CPU ms).
 * --crop: the part of the frame written to OUT.png (the metric is always
 * over the whole frame).
 *
 * The metric.  Y = the sRGB-encoded luma 0.2126 R + 0.7152 G + 0.0722 B of
 * each pixel (0..1, as the eye sees the PNG); its high-pass is Y minus its
 * 3x3 box mean; the speckle is the RMS of that high-pass over the ice
 * pixels whose 3x3 neighbourhood all see ice first (a primary ray's first
 * hit is the mesh: thaw_trace_ref_ray's probe at max_depth 0), so the
 * silhouette's own edge does not count.  Printed on one line with the ice
 * pixel count and the surface stage's ms (median of 5).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "thaw/bvh.h"
#include "thaw/image.h"
#include "thaw/import.h"
#include "thaw/scene.h"
#include "thaw/surface.h"
#include "thaw/trace.h"
#include "thaw/voxel.h"
#include "trace_params.h"

static int cmp_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;
	return (x > y) - (x < y);
}

static int fail(struct thaw_error *err)
{
	thaw_error_print(err, stderr);
	return 3;
}

static double cpu_ms(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
	return ts.tv_sec * 1e3 + ts.tv_nsec / 1e6;
}

/* --time: the surface stage's C twin, raw normals and sigma alternated. */
static int time_surface(const struct thaw_ice *ice, float sigma, int runs)
{
	double ms[2][64];
	runs = runs > 64 ? 64 : runs;
	for (int r = 0; r < runs; r++)
		for (int m = 0; m < 2; m++) {
			float *v = NULL;
			uint32_t n = 0;
			struct thaw_error err = {0};
			double t0 = cpu_ms();
			if (thaw_surface_extract_ref(
				    ice,
				    &(struct thaw_surface_params){
					    .normal_sigma = m ? sigma : THAW_SURFACE_RAW_NORMALS},
				    &v, &n, NULL, &err))
				return fail(&err);
			ms[m][r] = cpu_ms() - t0;
			free(v);
		}
	qsort(ms[0], runs, sizeof(double), cmp_double);
	qsort(ms[1], runs, sizeof(double), cmp_double);
	printf("surface C twin, CPU ms, median of %d: raw normals %.1f, sigma %g %.1f (x%.3f)\n",
	       runs, ms[0][runs / 2], (double)sigma, ms[1][runs / 2],
	       ms[1][runs / 2] / ms[0][runs / 2]);
	return 0;
}

/* The model itself as a soup, with area-weighted vertex normals. */
static void source_soup(const struct thaw_mesh *m, float **verts, uint32_t *tris,
			struct thaw_surface_grid *grid)
{
	float *n = calloc(3 * (size_t)m->vertex_count, sizeof(float));
	float *v = malloc(18 * sizeof(float) * m->triangle_count);
	for (int a = 0; a < 3; a++) {
		grid->bmin[a] = 1e30f;
		grid->bmax[a] = -1e30f;
	}
	for (uint32_t t = 0; t < m->triangle_count; t++) {
		const uint32_t *ix = m->indices + 3 * (size_t)t;
		const float *p0 = m->positions + 3 * ix[0], *p1 = m->positions + 3 * ix[1],
			    *p2 = m->positions + 3 * ix[2];
		float e1[3], e2[3], c[3];
		for (int a = 0; a < 3; a++) {
			e1[a] = p1[a] - p0[a];
			e2[a] = p2[a] - p0[a];
		}
		c[0] = e1[1] * e2[2] - e1[2] * e2[1];
		c[1] = e1[2] * e2[0] - e1[0] * e2[2];
		c[2] = e1[0] * e2[1] - e1[1] * e2[0];
		for (int k = 0; k < 3; k++)
			for (int a = 0; a < 3; a++)
				n[3 * ix[k] + a] += c[a];
	}
	for (uint32_t t = 0; t < m->triangle_count; t++)
		for (int k = 0; k < 3; k++) {
			uint32_t i = m->indices[3 * (size_t)t + k];
			float *q = v + 18 * (size_t)t + 6 * k, *ni = n + 3 * i;
			float l = sqrtf(ni[0] * ni[0] + ni[1] * ni[1] + ni[2] * ni[2]);
			for (int a = 0; a < 3; a++) {
				q[a] = m->positions[3 * i + a];
				q[3 + a] = l > 0.0f ? ni[a] / l : 0.0f;
				grid->bmin[a] = fminf(grid->bmin[a], q[a]);
				grid->bmax[a] = fmaxf(grid->bmax[a], q[a]);
			}
		}
	free(n);
	*verts = v;
	*tris = m->triangle_count;
}

int main(int argc, char **argv)
{
	struct thaw_error err = {0};
	struct thaw_scene *s = NULL;
	if (argc < 3) {
		fprintf(stderr, "usage: ice_look SCENE OUT.png [--set K=V]... [--sigma S] "
				"[--normals stage|face] [--crop X Y W H]\n");
		return 2;
	}
	if (thaw_scene_load(argv[1], &s, &err))
		return fail(&err);
	const char *out = argv[2];
	float sigma = 0.0f;
	int face = 0, source = 0, timing = 0, crop[4] = {0, 0, 0, 0};
	for (int i = 3; i < argc; i++) {
		if (!strcmp(argv[i], "--set") && i + 1 < argc) {
			if (thaw_scene_set(s, argv[++i], &err))
				return fail(&err);
		} else if (!strcmp(argv[i], "--sigma") && i + 1 < argc) {
			sigma = strtof(argv[++i], NULL);
		} else if (!strcmp(argv[i], "--normals") && i + 1 < argc) {
			i++;
			face = !strcmp(argv[i], "face");
			source = !strcmp(argv[i], "source");
		} else if (!strcmp(argv[i], "--time") && i + 1 < argc) {
			timing = atoi(argv[++i]);
		} else if (!strcmp(argv[i], "--crop") && i + 4 < argc) {
			for (int a = 0; a < 4; a++)
				crop[a] = atoi(argv[++i]);
		} else {
			fprintf(stderr, "ice_look: unknown argument %s\n", argv[i]);
			return 2;
		}
	}
	struct thaw_mesh *mesh = NULL;
	struct thaw_ice *ice = NULL;
	if (thaw_import_scene_ice(&s->ice[0], s->path, &mesh, NULL, &err) ||
	    thaw_voxelize(mesh,
			  &(struct thaw_voxel_desc){.resolution = s->ice[0].resolution,
						    .temperature = s->ice[0].temperature,
						    .snap = 1},
			  &ice, &err))
		return fail(&err);
	if (timing > 0)
		return time_surface(ice, sigma, timing);
	float *verts = NULL;
	uint32_t tris = 0;
	struct thaw_surface_grid grid;
	double ms[5] = {0};
	if (source)
		source_soup(mesh, &verts, &tris, &grid);
	thaw_mesh_free(mesh);
	for (int r = 0; r < 5 && !source; r++) {
		free(verts);
		double t0 = thaw_now_ms();
		if (thaw_surface_extract_ref(ice,
					     &(struct thaw_surface_params){.normal_sigma = sigma},
					     &verts, &tris, &grid, &err))
			return fail(&err);
		ms[r] = thaw_now_ms() - t0;
	}
	qsort(ms, 5, sizeof(ms[0]), cmp_double);
	if (face)
		for (uint32_t t = 0; t < tris; t++) {
			float *v = verts + 18 * (size_t)t, e1[3], e2[3], n[3];
			for (int a = 0; a < 3; a++) {
				e1[a] = v[6 + a] - v[a];
				e2[a] = v[12 + a] - v[a];
			}
			n[0] = e1[1] * e2[2] - e1[2] * e2[1];
			n[1] = e1[2] * e2[0] - e1[0] * e2[2];
			n[2] = e1[0] * e2[1] - e1[1] * e2[0];
			float l = sqrtf(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
			for (int k = 0; k < 3; k++)
				for (int a = 0; a < 3; a++)
					v[6 * k + 3 + a] = l > 0.0f ? n[a] / l : 0.0f;
		}
	struct thaw_bvh_node *nodes = calloc(thaw_bvh_node_count(tris) + 1, sizeof(*nodes));
	if (!nodes || thaw_bvh_build_ref(verts, tris, grid.bmin, grid.bmax, nodes, &err))
		return fail(&err);
	struct thaw_trace_frame f = {.verts_host = verts,
				     .nodes_host = nodes,
				     .tri_count = tris,
				     .node_count = thaw_bvh_node_count(tris)};
	int w = s->render.width, h = s->render.height;
	uint8_t *rgb = malloc((size_t)w * h * 3);
	unsigned char *ice_px = calloc((size_t)w * h, 1);
	struct thaw_trace_cpu *cpu = NULL;
	if (!rgb || !ice_px || thaw_trace_cpu_create(NULL, &cpu, &err) ||
	    thaw_trace_cpu_render(cpu, s, &f, rgb, &err))
		return fail(&err);
	/* The mask: each pixel's primary ray, as trace_pixel casts it. */
	struct thaw_scene probe = *s;
	probe.render.max_depth = 0;
	probe.light_count = 0;
	struct thaw_trace_params p;
	if (thaw_trace_params_setup(&probe, &f, &p, &err))
		return fail(&err);
	static struct thaw_trace_ray_log log;
	for (int y = 0; y < h; y++)
		for (int x = 0; x < w; x++) {
			float sx = 2.0f * ((float)x + 0.5f) / (float)w - 1.0f;
			float sy = 1.0f - 2.0f * ((float)y + 0.5f) / (float)h;
			float d[3], c[3];
			for (int a = 0; a < 3; a++)
				d[a] = p.cam_w[a] + sx * p.cam_u[a] + sy * p.cam_v[a];
			if (thaw_trace_ref_ray(&probe, &f, p.cam_pos, d, c, &log, &err))
				return fail(&err);
			ice_px[(size_t)y * w + x] =
				log.n > 0 && log.seg[0].end == THAW_TRACE_END_ICE;
		}
	double sum2 = 0.0;
	long n = 0, nice = 0;
	for (int y = 1; y + 1 < h; y++)
		for (int x = 1; x + 1 < w; x++) {
			int all = 1;
			double mean = 0.0, yc = 0.0;
			for (int j = -1; j <= 1; j++)
				for (int i = -1; i <= 1; i++) {
					size_t q = (size_t)(y + j) * w + (x + i);
					all &= ice_px[q];
					const uint8_t *c = rgb + 3 * q;
					double l = (0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]) /
						   255.0;
					mean += l / 9.0;
					if (!i && !j)
						yc = l;
				}
			nice += ice_px[(size_t)y * w + x];
			if (!all)
				continue;
			sum2 += (yc - mean) * (yc - mean);
			n++;
		}
	printf("speckle %.5f  ice_px %ld  inner_px %ld  tris %u  surface_ms %.1f\n",
	       n ? sqrt(sum2 / n) : 0.0, nice, n, tris, ms[2]);
	int cw = crop[2] ? crop[2] : w, ch = crop[3] ? crop[3] : h;
	uint8_t *c = malloc((size_t)cw * ch * 3);
	for (int y = 0; y < ch; y++)
		memcpy(c + (size_t)y * cw * 3, rgb + ((size_t)(y + crop[1]) * w + crop[0]) * 3,
		       (size_t)cw * 3);
	if (thaw_image_write_png(out, cw, ch, c, &err))
		return fail(&err);
	free(c);
	thaw_trace_cpu_destroy(cpu);
	free(ice_px);
	free(rgb);
	free(nodes);
	free(verts);
	thaw_ice_free(ice);
	thaw_scene_free(s);
	return 0;
}
