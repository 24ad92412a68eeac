/*
 * trace_dump.c — `thaw bench trace --dump DIR`: the bench's triangles and
 * the rays the C twin casts for one frame, as the files
 * tools/peer/embree-trace.c reads, so a peer tracer can time the same rays
 * on the same mesh.  float32, no header:
 *   soup.f32             the soup, 18 floats a triangle
 *   rays_primary.f32     8 floats a ray: ox oy oz tmin dx dy dz tmax
 *   rays_secondary.f32   reflected and refracted rays (Eqs. 4.8-4.9)
 *   rays_shadow.f32      from every hit towards every light, tmin the
 *                        tracer's step off the surface (render's optics),
 *                        tmax the light's distance; cast for all hits,
 *                        also those facing away from a light, which the
 *                        tracer skips (a few more than it casts)
 *   hits_primary.f32, hits_secondary.f32   the C twin's t where it met
 *                        the ice, -1 where it met the floor or the sky
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "thaw/trace.h"
#include "trace_dump.h"
#include "trace_params.h"

#define TMAX 1e30f

struct stream {
	FILE *rays, *hits;
	uint64_t n;
};

static FILE *open_in(const char *dir, const char *name, struct thaw_error *err)
{
	char path[4096];
	snprintf(path, sizeof(path), "%s/%s", dir, name);
	FILE *f = fopen(path, "wb");
	if (!f)
		thaw_error_set(err, THAW_ERR_IO, path, 0, 0, NULL, "cannot create the dump file");
	return f;
}

static void put_ray(struct stream *s, const float o[3], float tmin, const float d[3], float tmax,
		    float hit)
{
	float r[8] = {o[0], o[1], o[2], tmin, d[0], d[1], d[2], tmax};
	fwrite(r, sizeof(float), 8, s->rays);
	if (s->hits)
		fwrite(&hit, sizeof(float), 1, s->hits);
	s->n++;
}

enum thaw_status trace_bench_dump(const struct thaw_scene *s, const struct thaw_trace_frame *f,
				  const char *dir, FILE *out, struct thaw_error *err)
{
	struct thaw_trace_params p;
	enum thaw_status st = thaw_trace_params_setup(s, f, &p, err);
	if (st)
		return st;
	struct stream k[3] = {{0}};
	FILE *soup = open_in(dir, "soup.f32", err);
	if (!soup)
		return THAW_ERR_IO;
	size_t nsoup = (size_t)f->tri_count * 18;
	int bad = fwrite(f->verts_host, sizeof(float), nsoup, soup) != nsoup;
	bad |= fclose(soup) != 0;
	static const char *const names[3][2] = {{"rays_primary.f32", "hits_primary.f32"},
						{"rays_secondary.f32", "hits_secondary.f32"},
						{"rays_shadow.f32", NULL}};
	for (int i = 0; i < 3 && !bad; i++) {
		if (!(k[i].rays = open_in(dir, names[i][0], err)) ||
		    (names[i][1] && !(k[i].hits = open_in(dir, names[i][1], err))))
			bad = 1;
	}
	struct thaw_trace_ray_log *log = bad ? NULL : malloc(sizeof(*log));
	int w = s->render.width, h = s->render.height;
	for (int y = 0; y < h && log && !st; y++)
		for (int x = 0; x < w && !st; x++) {
			/* the pinhole ray of pixel (x, y), as the tracer makes it */
			float sx = 2.0f * ((float)x + 0.5f) / (float)w - 1.0f;
			float sy = 1.0f - 2.0f * ((float)y + 0.5f) / (float)h;
			float d[3], rgb[3];
			for (int a = 0; a < 3; a++)
				d[a] = p.cam_w[a] + sx * p.cam_u[a] + sy * p.cam_v[a];
			st = thaw_trace_ref_ray(s, f, p.cam_pos, d, rgb, log, err);
			for (int i = 0; i < log->n && !st; i++) {
				const struct thaw_trace_seg *g = &log->seg[i];
				int ice = g->end == THAW_TRACE_END_ICE;
				put_ray(&k[g->kind == THAW_TRACE_SEG_PRIMARY ? 0 : 1], g->o, 0.0f,
					g->d, TMAX, ice ? g->t : -1.0f);
				if (g->end == THAW_TRACE_END_SKY)
					continue;
				float hit[3];
				for (int a = 0; a < 3; a++)
					hit[a] = g->o[a] + g->t * g->d[a];
				for (int l = 0; l < p.flags[3]; l++) {
					float to[3], len = 0.0f;
					for (int a = 0; a < 3; a++) {
						to[a] = p.light_pos[l][a] - hit[a];
						len += to[a] * to[a];
					}
					len = sqrtf(len);
					for (int a = 0; a < 3; a++)
						to[a] /= len;
					put_ray(&k[2], hit, p.optics[2], to, len, 0.0f);
				}
			}
		}
	if (!log && !bad)
		st = thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
	free(log);
	for (int i = 0; i < 3; i++) {
		if (k[i].rays)
			bad |= fclose(k[i].rays) != 0;
		if (k[i].hits)
			bad |= fclose(k[i].hits) != 0;
	}
	if (bad && !st)
		st = err->code ? err->code
			       : thaw_error_set(err, THAW_ERR_WRITE, dir, 0, 0, NULL,
						"cannot write the dump");
	if (!st)
		fprintf(out,
			"dumped %u triangles and, at %dx%d, %llu primary, %llu secondary and %llu "
			"shadow rays into %s\n",
			f->tri_count, w, h, (unsigned long long)k[0].n, (unsigned long long)k[1].n,
			(unsigned long long)k[2].n, dir);
	return st;
}
