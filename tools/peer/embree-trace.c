/*
 * embree-trace.c — the peer behind docs/trace.md's Embree columns: the
 * same triangles and the same rays as `thaw bench trace --dump DIR`, traced
 * by Intel Embree 3 (Debian's libembree-dev), so each ray kind's Mrays/s
 * can be set beside thaw's tracers measured in the same run.  Not a thaw
 * dependency; meson never builds it and CI never runs it.
 *
 *   apt-get install libembree-dev
 *   cc -O3 -march=native tools/peer/embree-trace.c -lembree3 -lpthread -lm \
 *      -o /tmp/embree-trace
 *   /tmp/embree-trace DIR [THREADS] [REPEATS]
 *
 * DIR holds, as little-endian float32 with no header:
 *   soup.f32            thaw's triangle soup, 18 floats a triangle
 *                       (3 x px py pz nx ny nz; the normals are unused)
 *   rays_KIND.f32       8 floats a ray: ox oy oz tmin dx dy dz tmax, for
 *                       KIND = primary, shadow, secondary (any present)
 * and, when thaw wrote them, hits_KIND.f32: thaw's nearest t per ray
 * (negative for a miss; for shadow rays 1 occluded, -1 not), which this
 * checks Embree's answers against.
 *
 * For each kind it prints the rays, the hits, and the median over REPEATS
 * (default 5) of the Mrays/s of single rays (rtcIntersect1, rtcOccluded1
 * for shadows) and of packets of 16 (rtcIntersect16 / rtcOccluded16), on
 * THREADS threads (default 2) over equal blocks of the ray list; the
 * scene's build time (RTC_BUILD_QUALITY_HIGH, as a renderer of a static
 * frame would choose; MEDIUM too).
 */
#define _POSIX_C_SOURCE 200809L
#include <embree3/rtcore.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define MAX_THREADS 64
#define MAX_REPEATS 31

static double now_s(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* The whole file as floats; *n floats.  NULL if it cannot be read. */
static float *read_floats(const char *dir, const char *name, size_t *n)
{
	char path[4096];
	snprintf(path, sizeof(path), "%s/%s", dir, name);
	FILE *f = fopen(path, "rb");
	if (!f)
		return NULL;
	fseek(f, 0, SEEK_END);
	long bytes = ftell(f);
	fseek(f, 0, SEEK_SET);
	float *v = bytes > 0 ? malloc((size_t)bytes) : NULL;
	if (!v || fread(v, 1, (size_t)bytes, f) != (size_t)bytes) {
		free(v);
		fclose(f);
		return NULL;
	}
	fclose(f);
	*n = (size_t)bytes / sizeof(float);
	return v;
}

static RTCScene build_scene(RTCDevice dev, const float *soup, size_t tris,
			    enum RTCBuildQuality quality, double *ms)
{
	double t0 = now_s();
	RTCScene scene = rtcNewScene(dev);
	rtcSetSceneBuildQuality(scene, quality);
	RTCGeometry g = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
	rtcSetGeometryBuildQuality(g, quality);
	float *v = rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
					   3 * sizeof(float), 3 * tris);
	unsigned *idx = rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
						3 * sizeof(unsigned), tris);
	for (size_t t = 0; t < tris; t++)
		for (int k = 0; k < 3; k++) {
			memcpy(v + 9 * t + 3 * k, soup + 18 * t + 6 * k, 3 * sizeof(float));
			idx[3 * t + k] = (unsigned)(3 * t + k);
		}
	rtcCommitGeometry(g);
	rtcAttachGeometry(scene, g);
	rtcReleaseGeometry(g);
	rtcCommitScene(scene);
	*ms = 1e3 * (now_s() - t0);
	return scene;
}

struct job {
	RTCScene scene;
	const float *rays;
	size_t begin, end;
	int shadow, packets;
	float *t_out; /* nearest t or occluded flag per ray */
};

static struct RTCRay make_ray(const float *r)
{
	return (struct RTCRay){.org_x = r[0],
			       .org_y = r[1],
			       .org_z = r[2],
			       .tnear = r[3],
			       .dir_x = r[4],
			       .dir_y = r[5],
			       .dir_z = r[6],
			       .tfar = r[7],
			       .mask = ~0u};
}

static void trace_single(struct job *j)
{
	struct RTCIntersectContext ctx;
	for (size_t i = j->begin; i < j->end; i++) {
		rtcInitIntersectContext(&ctx);
		if (j->shadow) {
			struct RTCRay ray = make_ray(j->rays + 8 * i);
			rtcOccluded1(j->scene, &ctx, &ray);
			j->t_out[i] = ray.tfar < 0.0f ? 1.0f : -1.0f;
		} else {
			struct RTCRayHit rh = {.ray = make_ray(j->rays + 8 * i)};
			rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
			rtcIntersect1(j->scene, &ctx, &rh);
			j->t_out[i] =
				rh.hit.geomID != RTC_INVALID_GEOMETRY_ID ? rh.ray.tfar : -1.0f;
		}
	}
}

static void trace_packets(struct job *j)
{
	struct RTCIntersectContext ctx;
	for (size_t i = j->begin; i < j->end; i += 16) {
		int valid[16];
		struct RTCRayHit16 rh;
		memset(&rh, 0, sizeof(rh));
		for (int l = 0; l < 16; l++) {
			size_t k = i + (size_t)l;
			valid[l] = k < j->end ? -1 : 0;
			const float *r = j->rays + 8 * (k < j->end ? k : i);
			rh.ray.org_x[l] = r[0], rh.ray.org_y[l] = r[1], rh.ray.org_z[l] = r[2];
			rh.ray.tnear[l] = r[3];
			rh.ray.dir_x[l] = r[4], rh.ray.dir_y[l] = r[5], rh.ray.dir_z[l] = r[6];
			rh.ray.tfar[l] = r[7];
			rh.ray.mask[l] = ~0u;
			rh.hit.geomID[l] = RTC_INVALID_GEOMETRY_ID;
		}
		rtcInitIntersectContext(&ctx);
		if (j->shadow) {
			rtcOccluded16(valid, j->scene, &ctx, &rh.ray);
			for (int l = 0; l < 16 && i + (size_t)l < j->end; l++)
				j->t_out[i + (size_t)l] = rh.ray.tfar[l] < 0.0f ? 1.0f : -1.0f;
		} else {
			rtcIntersect16(valid, j->scene, &ctx, &rh);
			for (int l = 0; l < 16 && i + (size_t)l < j->end; l++)
				j->t_out[i + (size_t)l] =
					rh.hit.geomID[l] != RTC_INVALID_GEOMETRY_ID ? rh.ray.tfar[l]
										    : -1.0f;
		}
	}
}

static void *run_job(void *arg)
{
	struct job *j = arg;
	if (j->packets)
		trace_packets(j);
	else
		trace_single(j);
	return NULL;
}

/* Seconds to trace all rays on `threads` threads. */
static double trace_all(RTCScene scene, const float *rays, size_t n, int shadow, int packets,
			int threads, float *t_out)
{
	pthread_t th[MAX_THREADS];
	struct job jobs[MAX_THREADS];
	size_t per = (n + (size_t)threads - 1) / (size_t)threads;
	per = (per + 15) / 16 * 16; /* whole packets in every block but the last */
	double t0 = now_s();
	for (int i = 0; i < threads; i++) {
		size_t b = (size_t)i * per, e = b + per < n ? b + per : n;
		jobs[i] = (struct job){scene, rays, b < n ? b : n, e, shadow, packets, t_out};
		pthread_create(&th[i], NULL, run_job, &jobs[i]);
	}
	for (int i = 0; i < threads; i++)
		pthread_join(th[i], NULL);
	return now_s() - t0;
}

static int cmp_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;
	return (x > y) - (x < y);
}

static double median_mrays(RTCScene scene, const float *rays, size_t n, int shadow, int packets,
			   int threads, int repeats, float *t_out)
{
	double s[MAX_REPEATS];
	trace_all(scene, rays, n, shadow, packets, threads, t_out); /* warm */
	for (int r = 0; r < repeats; r++)
		s[r] = trace_all(scene, rays, n, shadow, packets, threads, t_out);
	qsort(s, (size_t)repeats, sizeof(double), cmp_double);
	return 1e-6 * (double)n / s[repeats / 2];
}

/* Embree against thaw's own answers: rays whose hit or miss differ, and
 * the worst relative t difference of the rays both hit. */
static void compare(const char *dir, const char *kind, const float *t, size_t n)
{
	char name[64];
	snprintf(name, sizeof(name), "hits_%s.f32", kind);
	size_t m = 0;
	float *ref = read_floats(dir, name, &m);
	if (!ref || m != n) {
		free(ref);
		return;
	}
	size_t differ = 0, off = 0, at = 0;
	double worst = 0.0;
	for (size_t i = 0; i < n; i++) {
		int a = t[i] >= 0.0f, b = ref[i] >= 0.0f;
		if (a != b) {
			differ++;
			continue;
		}
		if (a && ref[i] > 0.0f) {
			double e = fabs((double)t[i] - ref[i]) / ref[i];
			off += e > 1e-4;
			if (e > worst)
				worst = e, at = i;
		}
	}
	printf("  against thaw: %zu of %zu rays differ in hit or miss (%.3f %%); %zu hit at t "
	       "more than 1e-4 apart, worst %.2e (ray %zu: thaw %g, embree %g)\n",
	       differ, n, 100.0 * (double)differ / (double)n, off, worst, at, ref[at], t[at]);
	free(ref);
}

int main(int argc, char **argv)
{
	if (argc < 2) {
		fprintf(stderr, "usage: embree-trace DIR [THREADS] [REPEATS]\n");
		return 2;
	}
	const char *dir = argv[1];
	int threads = argc > 2 ? atoi(argv[2]) : 2, repeats = argc > 3 ? atoi(argv[3]) : 5;
	if (threads < 1 || threads > MAX_THREADS || repeats < 1 || repeats > MAX_REPEATS) {
		fprintf(stderr, "embree-trace: THREADS 1..%d, REPEATS 1..%d\n", MAX_THREADS,
			MAX_REPEATS);
		return 2;
	}
	size_t nf = 0;
	float *soup = read_floats(dir, "soup.f32", &nf);
	if (!soup || nf % 18) {
		fprintf(stderr, "embree-trace: %s/soup.f32: missing or not 18 floats a triangle\n",
			dir);
		return 2;
	}
	size_t tris = nf / 18;
	RTCDevice dev = rtcNewDevice(NULL);
	if (!dev) {
		fprintf(stderr, "embree-trace: rtcNewDevice failed\n");
		return 3;
	}
	double ms_med = 0.0, ms_high = 0.0;
	RTCScene med = build_scene(dev, soup, tris, RTC_BUILD_QUALITY_MEDIUM, &ms_med);
	rtcReleaseScene(med);
	RTCScene scene = build_scene(dev, soup, tris, RTC_BUILD_QUALITY_HIGH, &ms_high);
	printf("embree %s: %zu triangles; build %.1f ms (medium), %.1f ms (high); %d threads, "
	       "median of %d\n",
	       RTC_VERSION_STRING, tris, ms_med, ms_high, threads, repeats);
	static const char *const kinds[] = {"primary", "shadow", "secondary"};
	for (int k = 0; k < 3; k++) {
		char name[64];
		snprintf(name, sizeof(name), "rays_%s.f32", kinds[k]);
		size_t n = 0;
		float *rays = read_floats(dir, name, &n);
		if (!rays)
			continue;
		n /= 8;
		float *t = calloc(n ? n : 1, sizeof(float));
		int shadow = k == 1;
		double single = median_mrays(scene, rays, n, shadow, 0, threads, repeats, t);
		double packet = median_mrays(scene, rays, n, shadow, 1, threads, repeats, t);
		size_t hits = 0;
		for (size_t i = 0; i < n; i++)
			hits += t[i] >= 0.0f;
		printf("%-9s %9zu rays, %9zu hits: %7.2f Mrays/s single, %7.2f Mrays/s in packets "
		       "of 16\n",
		       kinds[k], n, hits, single, packet);
		trace_single(&(struct job){scene, rays, 0, n, shadow, 0, t});
		compare(dir, kinds[k], t, n);
		free(t);
		free(rays);
	}
	rtcReleaseScene(scene);
	rtcReleaseDevice(dev);
	free(soup);
	return 0;
}
