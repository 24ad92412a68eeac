/*
 * Reference checks of simulated frames, independent of the tracer.
 *
 * The built-in cube scene, small (96 x 72, 16 voxels across, dry, camera
 * low enough that the top rows see the sky), runs three frames through the
 * pipeline (C twins for the physics, the GL tracer, or the C tracer where
 * there is no EGL).  Beside it the test rebuilds each frame's mesh from the
 * public stages (import, voxelize, thermal, surface) and then, per pixel,
 * works out by hand what the image must show:
 *
 * - coverage: the mesh's triangles projected with the scene's pinhole
 *   camera (docs/trace.md) and the pixel centres counted inside them;
 * - where the primary ray misses the ice: the sky gradient
 *   sky_bottom (1 - k) + sky_top k, k = (d.y + 1)/2, or the floor checker
 *   lit by ambient + Lambert + Blinn-Phong from the scene's light, times
 *   1 - alpha where a shadow ray (tested here against the triangles) is
 *   blocked by ice; then the sRGB transfer and 8-bit rounding.
 *
 * Checks: every non-ice pixel has its hand colour; the ice's silhouette in
 * the image (pixels that are not their background colour) has the
 * projected mesh's area; frame 0's silhouette lies within the projected
 * box of the scene; and the silhouette and the mesh shrink frame by frame.
 */
#include <string.h>

#include "../src/trace/trace_params.h" /* THAW_TRACE_EPS */
#include "soup_util.h"
#include "testutil.h"
#include "thaw/bvh.h"
#include "thaw/image.h"
#include "thaw/import.h"
#include "thaw/pipeline.h"
#include "thaw/scene.h"
#include "thaw/surface.h"
#include "thaw/thermal.h"
#include "thaw/trace.h"
#include "thaw/voxel.h"

#define W      96
#define HT     72
#define FRAMES 3
#define STEPS  600 /* 10 simulated minutes a frame, as in the golden test */
#define RES    16

/* A background pixel against its hand colour: the tracer works in float,
 * this test in double, so a channel can land on the other side of an
 * 8-bit rounding boundary: 1 level. */
#define BG_TOL 1
/* Pixel centres within this many pixels of a projected edge, floor points
 * this close to a checker line, and shadow rays this close to a
 * triangle's edge (barycentric) are left out of the per-pixel checks:
 * float and double may decide them differently (float rounding of the
 * tracer's hit point is ~1e-7 of the distance). */
#define EDGE_PX	    1e-3
#define CHECKER_EPS 2e-5 /* m, plus CHECKER_REL of the hit distance */
/* Near the horizon t = -y_cam / d.y: float rounding of d.y (~1e-7) moves
 * the hit point by t 1e-7 / |d.y|, which far away is more than a checker
 * square; ten times that is left out. */
#define CHECKER_REL 1e-6
#define SHADOW_BARY 1e-4
/* Silhouette area, image against projected mesh: pixels the image sees as
 * ice that are no hand-ice, or hand-ice that look like background, may
 * come only from the left-out edge pixels and from ice that by chance
 * shows its background's colour (refraction of the floor behind it); 1 %
 * of the ice's pixels. */
#define AREA_TOL 0.01

/* Frame 0's mesh against the scene's box (h = 3 cm / 16).  It lies inside
 * the box: the derived iso puts faces at most 0.045 h inside the voxel
 * boundary (docs/surface.md, one cell per voxel).  At each edge of the
 * block marching cubes cuts a chamfer from the face crossing on one face
 * to the crossing on the other, both on the outermost centres' rows half
 * a voxel in, so the chamfer's middle lies (0.5 + 0.045) / 2 = 0.27 h in
 * along each face normal, a little more at corners where three meet.  The
 * block thus contains the box shrunk by 0.5 h (twice that, for the weaker
 * field at edges), and the silhouette lies between the two projections. */
#define BOX_INSET 0.5

struct cam {
	double pos[3], fwd[3], right[3], up[3], tan_half, aspect;
};

static double dot(const double *a, const double *b)
{
	return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static void cross(const double *a, const double *b, double *c)
{
	c[0] = a[1] * b[2] - a[2] * b[1];
	c[1] = a[2] * b[0] - a[0] * b[2];
	c[2] = a[0] * b[1] - a[1] * b[0];
}

static void normalize(double *a)
{
	double l = sqrt(dot(a, a));
	a[0] /= l, a[1] /= l, a[2] /= l;
}

/* The pinhole of docs/trace.md, from the scene's camera. */
static void cam_setup(const struct thaw_scene *s, struct cam *c)
{
	double up0[3];
	for (int a = 0; a < 3; a++) {
		c->pos[a] = s->camera.position[a];
		c->fwd[a] = s->camera.look_at[a] - s->camera.position[a];
		up0[a] = s->camera.up[a];
	}
	normalize(c->fwd);
	cross(c->fwd, up0, c->right);
	normalize(c->right);
	cross(c->right, c->fwd, c->up);
	c->tan_half = tan(0.5 * s->camera.fov_deg * 3.14159265358979323846 / 180.0);
	c->aspect = (double)W / HT;
}

/* Primary ray of pixel (x, y), unit. */
static void cam_ray(const struct cam *c, int x, int y, double *d)
{
	double sx = 2.0 * (x + 0.5) / W - 1.0, sy = 1.0 - 2.0 * (y + 0.5) / HT;
	for (int a = 0; a < 3; a++)
		d[a] = c->fwd[a] + sx * c->tan_half * c->aspect * c->right[a] +
		       sy * c->tan_half * c->up[a];
	normalize(d);
}

/* A world point in pixel coordinates (pixel centres at integers). */
static void cam_project(const struct cam *c, const double *p, double *px)
{
	double q[3] = {p[0] - c->pos[0], p[1] - c->pos[1], p[2] - c->pos[2]};
	double z = dot(q, c->fwd);
	double sx = dot(q, c->right) / (z * c->tan_half * c->aspect);
	double sy = dot(q, c->up) / (z * c->tan_half);
	px[0] = 0.5 * (sx + 1.0) * W - 0.5;
	px[1] = 0.5 * (1.0 - sy) * HT - 0.5;
}

/* Coverage of each pixel centre by projected triangles: 2 inside by more
 * than EDGE_PX, 1 within EDGE_PX of an edge, 0 outside. */
static void rasterise(const struct cam *c, const float *v, uint32_t tris, uint8_t *cov)
{
	memset(cov, 0, W * HT);
	for (uint32_t t = 0; t < tris; t++) {
		double p[3][2];
		for (int i = 0; i < 3; i++) {
			const float *f = v + (3 * (size_t)t + i) * THAW_VERTEX_FLOATS;
			double w[3] = {f[0], f[1], f[2]};
			cam_project(c, w, p[i]);
		}
		double area = (p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) -
			      (p[1][1] - p[0][1]) * (p[2][0] - p[0][0]);
		if (area == 0.0)
			continue;
		double sgn = area > 0.0 ? 1.0 : -1.0;
		int x0 = (int)floor(fmin(p[0][0], fmin(p[1][0], p[2][0]))) - 1;
		int x1 = (int)ceil(fmax(p[0][0], fmax(p[1][0], p[2][0]))) + 1;
		int y0 = (int)floor(fmin(p[0][1], fmin(p[1][1], p[2][1]))) - 1;
		int y1 = (int)ceil(fmax(p[0][1], fmax(p[1][1], p[2][1]))) + 1;
		for (int y = y0 < 0 ? 0 : y0; y <= y1 && y < HT; y++)
			for (int x = x0 < 0 ? 0 : x0; x <= x1 && x < W; x++) {
				double dmin = 1e30;
				for (int i = 0; i < 3; i++) {
					const double *a = p[i], *b = p[(i + 1) % 3];
					double ex = b[0] - a[0], ey = b[1] - a[1];
					double e = sgn * (ex * (y - a[1]) - ey * (x - a[0]));
					e /= sqrt(ex * ex + ey * ey);
					dmin = e < dmin ? e : dmin;
				}
				uint8_t k = dmin > EDGE_PX ? 2 : dmin >= -EDGE_PX ? 1 : 0;
				uint8_t *o = cov + (size_t)y * W + x;
				*o = k > *o ? k : *o;
			}
	}
}

/* Shadow ray from o along unit l against every triangle: -1 if it passes
 * within SHADOW_BARY (barycentric) of an edge, or a crossing lies within
 * SHADOW_STEP_TOL of where the tracer's walk resumes; else the number of
 * faces it crosses and, in *exits, how many of them the walk leaves the ice
 * through (l . n > 0, n the CCW normal).  The walk is the tracer's
 * (trace_ray.h, shadow_bodies): from each crossing it goes on THAW_TRACE_EPS
 * further, so a sliver of ice thinner than that (a ray grazing a corner)
 * costs nothing. */
#define SHADOW_HITS_MAX 64
#define SHADOW_STEP_TOL 1e-6 /* m: float against double of the resumed walk */
static int shadow_ray(const double *o, const double *l, const float *v, uint32_t tris, int *exits)
{
	double hit_s[SHADOW_HITS_MAX];
	int hit_exit[SHADOW_HITS_MAX], hits = 0;
	*exits = 0;
	for (uint32_t t = 0; t < tris; t++) {
		const float *f0 = v + 18 * (size_t)t, *f1 = f0 + 6, *f2 = f0 + 12;
		double e1[3] = {f1[0] - f0[0], f1[1] - f0[1], f1[2] - f0[2]};
		double e2[3] = {f2[0] - f0[0], f2[1] - f0[1], f2[2] - f0[2]};
		double pv[3], tv[3] = {o[0] - f0[0], o[1] - f0[1], o[2] - f0[2]}, qv[3], n[3];
		cross(l, e2, pv);
		double det = dot(e1, pv);
		if (fabs(det) < 1e-30)
			continue;
		double u = dot(tv, pv) / det;
		cross(tv, e1, qv);
		double w = dot(l, qv) / det, s = dot(e2, qv) / det;
		if (s <= 0.0)
			continue;
		double m = fmin(u, fmin(w, 1.0 - u - w));
		if (m < -SHADOW_BARY)
			continue;
		if (m <= SHADOW_BARY || hits == SHADOW_HITS_MAX)
			return -1;
		cross(e1, e2, n);
		/* insertion by distance */
		int k = hits++;
		for (; k > 0 && hit_s[k - 1] > s; k--) {
			hit_s[k] = hit_s[k - 1];
			hit_exit[k] = hit_exit[k - 1];
		}
		hit_s[k] = s;
		hit_exit[k] = dot(l, n) > 0.0;
	}
	double t0 = 0.0;
	for (int k = 0; k < hits; k++) {
		if (fabs(hit_s[k] - t0) < SHADOW_STEP_TOL)
			return -1;
		if (hit_s[k] < t0)
			continue;
		*exits += hit_exit[k];
		t0 = hit_s[k] + THAW_TRACE_EPS;
	}
	return hits;
}

/* Linear -> sRGB, 8 bits rounded (IEC 61966-2-1). */
static int srgb8(double c)
{
	c = c < 0.0 ? 0.0 : c > 1.0 ? 1.0 : c;
	c = c <= 0.0031308 ? 12.92 * c : 1.055 * pow(c, 1.0 / 2.4) - 0.055;
	return (int)floor(c * 255.0 + 0.5);
}

/* The hand colour of pixel (x, y) if its primary ray missed the ice.
 * Returns 0 where the pixel is left out (checker line, shadow edge). */
static int background(const struct thaw_scene *s, const struct cam *c, int x, int y, const float *v,
		      uint32_t tris, int rgb[3], int *kind)
{
	const struct thaw_scene_render *r = &s->render;
	double d[3], col[3];
	cam_ray(c, x, y, d);
	double t = d[1] < 0.0 ? (s->floor.height - c->pos[1]) / d[1] : -1.0;
	if (t <= 0.0) {
		/* the sky: bottom (1 - k) + top k, k = (d.y + 1) / 2 */
		double k = 0.5 * (d[1] + 1.0);
		for (int a = 0; a < 3; a++)
			col[a] = r->sky_bottom[a] * (1.0 - k) + r->sky_top[a] * k;
		*kind = 0;
	} else {
		double p[3] = {c->pos[0] + t * d[0], c->pos[1] + t * d[1], c->pos[2] + t * d[2]};
		double sq = s->floor.checker;
		double eps = CHECKER_EPS + t * CHECKER_REL * (1.0 + 1.0 / fabs(d[1]));
		double fx = p[0] / sq - floor(p[0] / sq), fz = p[2] / sq - floor(p[2] / sq);
		if (fmin(fx, 1.0 - fx) * sq < eps || fmin(fz, 1.0 - fz) * sq < eps)
			return 0;
		int odd = (int)(((long long)floor(p[0] / sq) + (long long)floor(p[2] / sq)) & 1);
		const float *alb = odd ? s->floor.albedo2 : s->floor.albedo;
		/* n = +y; one point light, no falloff (docs/trace.md) */
		const struct thaw_scene_light *L = &s->lights[0];
		double l[3] = {L->position[0] - p[0], L->position[1] - p[1], L->position[2] - p[2]};
		normalize(l);
		double hv[3] = {l[0] - d[0], l[1] - d[1], l[2] - d[2]};
		normalize(hv);
		double ndl = l[1], spec = 0.25 * pow(fmax(hv[1], 0.0), 48.0);
		double o[3] = {p[0], p[1] + 1e-4, p[2]};
		int exits, blocked = shadow_ray(o, l, v, tris, &exits);
		if (blocked < 0)
			return 0;
		/* render.water = spheres: one factor 1 - alpha for any ice in the
		 * way; metaballs (thesis 4.3): 1 - alpha per body of ice, counted
		 * at the faces the ray leaves it through (docs/trace.md) */
		double vis = !blocked ? 1.0
			     : r->water == THAW_TRACE_WATER_METABALLS
				     ? pow(1.0 - r->ice_transparency, exits)
				     : 1.0 - r->ice_transparency;
		for (int a = 0; a < 3; a++) {
			double amb = 0.15 * 0.5 * (r->sky_top[a] + r->sky_bottom[a]);
			col[a] = amb * alb[a] +
				 vis * L->color[a] * L->intensity * (alb[a] * ndl + spec);
		}
		*kind = blocked ? 2 : 1;
	}
	for (int a = 0; a < 3; a++)
		rgb[a] = srgb8(col[a]);
	return 1;
}

struct frame_stats {
	long hand_ice, hand_edge;   /* coverage 2, and 1 (all pixels) */
	long checked_ice;	    /* coverage 2 where the background is worked out */
	long image_ice;		    /* of those pixels: off their background by > BG_TOL */
	long bg_checked[3], bg_bad; /* sky, lit floor, shadowed floor; off by > BG_TOL */
	long ice_like_bg;	    /* hand ice (2) that shows its background colour */
	int worst_bg;
};

/* known[]: 0 where the background is left out, else 1, or 2 where the
 * image shows ice (off its background by more than BG_TOL). */
static void check_frame(const struct thaw_scene *s, const struct cam *c, const uint8_t *img,
			const float *v, uint32_t tris, struct frame_stats *fs, uint8_t *known)
{
	static uint8_t cov[W * HT];
	memset(fs, 0, sizeof(*fs));
	memset(known, 0, W * HT);
	rasterise(c, v, tris, cov);
	for (int y = 0; y < HT; y++)
		for (int x = 0; x < W; x++) {
			int rgb[3], kind = 0, k = cov[y * W + x];
			fs->hand_ice += k == 2;
			fs->hand_edge += k == 1;
			if (!background(s, c, x, y, v, tris, rgb, &kind))
				continue;
			const uint8_t *px = img + 3 * ((size_t)y * W + x);
			int off = 0;
			for (int a = 0; a < 3; a++) {
				int dd = abs(px[a] - rgb[a]);
				off = dd > off ? dd : off;
			}
			fs->image_ice += off > BG_TOL;
			known[y * W + x] = off > BG_TOL ? 2 : 1;
			fs->checked_ice += k == 2;
			if (k == 0) {
				fs->bg_checked[kind]++;
				fs->bg_bad += off > BG_TOL;
				fs->worst_bg = off > fs->worst_bg ? off : fs->worst_bg;
			} else if (k == 2) {
				fs->ice_like_bg += off <= BG_TOL;
			}
		}
}

/* The scene's box, shrunk by inset on every side, projected: its 12
 * triangles rasterised into cov. */
static void box_cover(const struct thaw_scene *s, const struct cam *c, double inset, uint8_t *cov)
{
	const struct thaw_scene_ice *ice = &s->ice[0];
	float corner[8][3];
	for (int i = 0; i < 8; i++) {
		double hx = 0.5 * ice->size[0] - inset, hz = 0.5 * ice->size[2] - inset;
		corner[i][0] = (float)(ice->translate[0] + (i & 1 ? hx : -hx));
		corner[i][1] = (float)(ice->translate[1] + (i & 2 ? ice->size[1] - inset : inset));
		corner[i][2] = (float)(ice->translate[2] + (i & 4 ? hz : -hz));
	}
	static const int quad[6][4] = {{0, 1, 3, 2}, {4, 5, 7, 6}, {0, 1, 5, 4},
				       {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 3, 7, 5}};
	float soup[12 * 18];
	for (int q = 0; q < 6; q++)
		for (int tr = 0; tr < 2; tr++)
			for (int i = 0; i < 3; i++) {
				int ci = quad[q][tr ? (i == 0 ? 0 : i + 1) : i];
				memcpy(soup + (q * 2 + tr) * 18 + i * 6, corner[ci],
				       sizeof(corner[0]));
			}
	rasterise(c, soup, 12, cov);
}

static int set(struct thaw_scene *s, const char *kv)
{
	struct thaw_error err = {0};
	if (thaw_scene_set(s, kv, &err) == THAW_OK)
		return 1;
	thaw_error_print(&err, stderr);
	CHECK(!"scene override refused");
	return 0;
}

/* The pipeline's ice, rebuilt from the public stages as thaw_run does:
 * one body, h = longest side / resolution, snapped lattice. */
static struct thaw_ice *build_ice(const struct thaw_scene *s)
{
	struct thaw_mesh *m = NULL;
	struct thaw_mesh_report rep;
	struct thaw_ice *ice = NULL;
	struct thaw_error err = {0};
	if (thaw_import_scene_ice(&s->ice[0], s->path, &m, &rep, &err)) {
		thaw_error_print(&err, stderr);
		return NULL;
	}
	float l = 0.0f;
	for (int a = 0; a < 3; a++)
		l = fmaxf(l, rep.bmax[a] - rep.bmin[a]);
	struct thaw_voxel_desc vd = {.resolution = s->ice[0].resolution,
				     .temperature = s->ice[0].temperature,
				     .h = l / (float)s->ice[0].resolution,
				     .snap = 1};
	if (thaw_voxelize(m, &vd, &ice, &err))
		thaw_error_print(&err, stderr);
	thaw_mesh_free(m);
	return ice;
}

int main(void)
{
	const char *build = getenv("THAW_BUILD_ROOT");
	if (!build)
		SKIP("THAW_BUILD_ROOT not set (run through meson test)");
	char dir[1200], path[1400];
	snprintf(dir, sizeof(dir), "output.dir=%s/reference-frames", build);

	struct thaw_scene *s = NULL;
	struct thaw_error err = {0};
	CHECK(thaw_scene_default(&s, &err) == THAW_OK);
	if (!s)
		return thaw_test_done();
	thaw_log_set_level(THAW_LOG_QUIET);
	char res[64], steps[64];
	snprintf(res, sizeof(res), "ice[0].resolution=%d", RES);
	snprintf(steps, sizeof(steps), "simulation.steps_per_frame=%d", STEPS);
	if (!set(s, dir) || !set(s, "render.width=96") || !set(s, "render.height=72") ||
	    !set(s, res) || !set(s, steps) || !set(s, "water.enabled=false") ||
	    !set(s, "output.stats=false") || !set(s, "output.overwrite=true") ||
	    !set(s, "camera.position=[0.02, 0.03, 0.085]"))
		return thaw_test_done();
	CHECK(s->render.width == W && s->render.height == HT && s->light_count == 1);

	/* The pipeline: C physics, GL tracer (or the C tracer without EGL). */
	int no_gl = 0;
	struct thaw_run_report rep = {0};
	struct thaw_run_desc d = {
		.scene = s, .device = THAW_DEVICE_REF, .tracer = THAW_TRACER_GL, .frames = FRAMES};
	enum thaw_status st = thaw_run(&d, &rep, &err);
	if (st == THAW_ERR_NO_DEVICE) {
		fprintf(stderr, "no GL (%s): checking the C tracer's frames\n", err.message);
		no_gl = 1;
		d.tracer = THAW_TRACER_REF;
		st = thaw_run(&d, &rep, &err);
	}
	if (st)
		thaw_error_print(&err, stderr);
	CHECK(st == THAW_OK && rep.frames == FRAMES);

	/* The same frames' meshes, rebuilt. */
	struct thaw_ice *ice = build_ice(s);
	CHECK(ice != NULL);
	if (!ice || st)
		return thaw_test_done();
	/* The pipeline's own mapping of the scene, so both simulate alike. */
	struct thaw_thermal_params tp = thaw_scene_thermal_params(s);
	struct cam c;
	cam_setup(s, &c);
	static uint8_t box_out[W * HT], box_in[W * HT];
	box_cover(s, &c, 0.0, box_out);
	box_cover(s, &c, BOX_INSET * ice->h, box_in);
	long prev_image = 0, prev_hand = 0;
	double prev_vol = 0.0;
	uint32_t tris = 0;
	for (int f = 0; f < FRAMES; f++) {
		for (int k = 0; f > 0 && k < STEPS; k++, tp.first_step++)
			CHECK(thaw_thermal_step_ref(ice, &tp, 1, NULL, &err) == THAW_OK);
		float *v = NULL;
		CHECK(thaw_surface_extract_ref(ice, NULL, &v, &tris, NULL, &err) == THAW_OK);
		snprintf(path, sizeof(path), "%s/reference-frames/frame_%04d.png", build, f);
		uint8_t *img = NULL;
		int w = 0, h = 0;
		CHECK(thaw_image_read_png(path, &w, &h, &img, &err) == THAW_OK);
		CHECK(w == W && h == HT);
		if (!img || w != W || h != HT || !v) {
			free(img), free(v);
			break;
		}
		struct frame_stats fs;
		static uint8_t known[W * HT];
		check_frame(s, &c, img, v, tris, &fs, known);
		double vol = thaw_test_soup_volume(v, tris);
		fprintf(stderr,
			"frame %d: %u triangles, mesh volume %.4f cm^3, projected mesh %ld px "
			"(+%ld on edges); where the background is known: projected %ld, image ice "
			"%ld, projected but background-coloured %ld; background sky %ld, floor "
			"%ld, shadow %ld px: %ld off by > %d (worst %d)\n",
			f, tris, vol * 1e6, fs.hand_ice, fs.hand_edge, fs.checked_ice, fs.image_ice,
			fs.ice_like_bg, fs.bg_checked[0], fs.bg_checked[1], fs.bg_checked[2],
			fs.bg_bad, BG_TOL, fs.worst_bg);
		/* every pixel that is not ice is the hand colour */
		CHECK(fs.bg_bad == 0);
		CHECK(fs.bg_checked[0] > 100 && fs.bg_checked[1] > 100 && fs.bg_checked[2] > 0);
		/* the silhouette: image against projected mesh */
		CHECK(fabs((double)(fs.image_ice - fs.checked_ice)) <=
		      AREA_TOL * fs.checked_ice + fs.hand_edge);
		CHECK(fs.ice_like_bg <= AREA_TOL * fs.checked_ice);
		if (f == 0) {
			/* the untouched block: between the projected box and the
			 * box shrunk by BOX_INSET, counted where the background is
			 * known; and no image ice outside the box at all */
			long n_out = 0, n_in = 0, outside = 0;
			for (int i = 0; i < W * HT; i++) {
				n_out += known[i] && box_out[i];
				n_in += known[i] && box_in[i];
				outside += known[i] == 2 && !box_out[i];
			}
			fprintf(stderr,
				"frame 0: image ice %ld px, projected box %ld, box shrunk by %.2f "
				"h "
				"%ld, image ice outside the box %ld\n",
				fs.image_ice, n_out, BOX_INSET, n_in, outside);
			CHECK(outside == 0);
			CHECK(fs.image_ice <= n_out && fs.image_ice >= n_in);
		} else {
			/* it melts: smaller in the image and in volume */
			CHECK(fs.image_ice < prev_image);
			CHECK(fs.hand_ice < prev_hand);
			CHECK(vol < prev_vol);
		}
		prev_image = fs.image_ice, prev_hand = fs.hand_ice, prev_vol = vol;
		free(img);
		free(v);
	}
	/* the rebuilt frames are the pipeline's */
	CHECK(tris == rep.triangles_last);
	CHECK(ice->alive_count == rep.particles_final);
	thaw_ice_free(ice);
	thaw_scene_free(s);
	if (no_gl && !thaw_test_failures)
		SKIP("no EGL/GL 4.5: the C tracer's frames passed, the GL tracer's are unchecked");
	return thaw_test_done();
}
