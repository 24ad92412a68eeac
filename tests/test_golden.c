/*
 * Golden images of the default scene, and the CL path against the C path.
 *
 * golden: frame 0 of the built-in scene (CL path, GL tracer) against
 *   tests/golden/default_0000.png.  On failure, or with no reference, the
 *   output and a diff image are written into the build folder; a person
 *   blesses a new reference by copying the output over.
 * cl-vs-ref: the same frames from --device cl and --device ref agree.
 * cpu tracer: frame 0 drawn by the CPU tracer is the C twin's byte for byte,
 *   and matches the golden reference within the same fuzz as GL.
 */
#include <string.h>
#include <unistd.h>

#include "testutil.h"
#include "thaw/image.h"
#include "thaw/pipeline.h"
#include "thaw/scene.h"

/* Golden fuzz: llvmpipe vs a GPU driver and a different CPU differ in the
 * last bits of float maths (FMA contraction, rsqrt precision), which moves a
 * few silhouette pixels by a whole step and shaded pixels by 1-2 8-bit
 * levels.  A wrong stage moves thousands of pixels by far more. */
#define GOLDEN_MAX_MEAN 0.25  /* mean |difference| per channel, 8-bit levels */
#define GOLDEN_MAX_BAD	0.002 /* fraction of channels off by more than 16 */
/* Seen here, llvmpipe against the reference it made: max 1, mean 0.0000.
 * One voxel less across the cube (resolution 30) gives mean 0.48 and 1 %
 * of channels off by more than 16: caught. */
/* CL vs C twin: same algorithm; float sums in another order differ by
 * ~1e-6 relative in temperature and latent heat, which can flip a marching
 * cubes vertex by a hair, not the image. */
#define CL_REF_MAX_MEAN 0.5
#define CL_REF_MAX_BAD	0.005

static int run_traced(struct thaw_scene *s, enum thaw_device dev, enum thaw_tracer tracer,
		      const char *dir, int frames, struct thaw_run_report *rep)
{
	char set[1200];
	struct thaw_error err = {0};
	snprintf(set, sizeof(set), "output.dir=%s", dir);
	CHECK(thaw_scene_set(s, set, &err) == THAW_OK);
	/* the build folder keeps the last run's frames: this test replaces them */
	CHECK(thaw_scene_set(s, "output.overwrite=true", &err) == THAW_OK);
	struct thaw_run_desc d = {.scene = s, .device = dev, .tracer = tracer, .frames = frames};
	enum thaw_status st = thaw_run(&d, rep, &err);
	if (st == THAW_ERR_NO_DEVICE)
		SKIP("%s", err.message);
	if (st)
		thaw_error_print(&err, stderr);
	return st;
}

static int run_scene(struct thaw_scene *s, enum thaw_device dev, const char *dir, int frames,
		     struct thaw_run_report *rep)
{
	return run_traced(s, dev, THAW_TRACER_GL, dir, frames, rep);
}

static uint8_t *load(const char *path, int *w, int *h)
{
	uint8_t *rgb = NULL;
	struct thaw_error err = {0};
	if (thaw_image_read_png(path, w, h, &rgb, &err)) {
		thaw_error_print(&err, stderr);
		return NULL;
	}
	return rgb;
}

static double bad_fraction(const uint8_t *a, const uint8_t *b, size_t n, int thresh)
{
	size_t bad = 0;
	for (size_t i = 0; i < n; i++)
		bad += abs((int)a[i] - (int)b[i]) > thresh;
	return (double)bad / (double)n;
}

static void write_diff(const char *path, const uint8_t *a, const uint8_t *b, int w, int h)
{
	size_t n = (size_t)w * h * 3;
	uint8_t *d = malloc(n);
	for (size_t i = 0; i < n; i++) {
		int v = abs((int)a[i] - (int)b[i]) * 8;
		d[i] = (uint8_t)(v > 255 ? 255 : v);
	}
	thaw_image_write_png(path, w, h, d, NULL);
	free(d);
}

static int compare(const char *what, const uint8_t *a, const uint8_t *b, int w, int h,
		   double max_mean, double max_bad, const char *diff_path)
{
	int mx;
	double mean;
	thaw_image_diff(a, b, w, h, &mx, &mean);
	double bad = bad_fraction(a, b, (size_t)w * h * 3, 16);
	fprintf(stderr, "%s: max %d, mean %.4f, >16: %.4f%%\n", what, mx, mean, bad * 100);
	int ok = mean <= max_mean && bad <= max_bad;
	if (!ok && diff_path)
		write_diff(diff_path, a, b, w, h);
	return ok;
}

int main(void)
{
	const char *src = getenv("THAW_SOURCE_ROOT");
	const char *build = getenv("THAW_BUILD_ROOT");
	if (!src || !build)
		SKIP("THAW_SOURCE_ROOT/THAW_BUILD_ROOT not set (run through meson test)");
	char dir_cl[1024], dir_ref[1024], path[2048], ref_path[2048];
	snprintf(dir_cl, sizeof(dir_cl), "%s/golden-cl", build);
	snprintf(dir_ref, sizeof(dir_ref), "%s/golden-ref", build);

	struct thaw_scene *s = NULL;
	struct thaw_error err = {0};
	CHECK(thaw_scene_default(&s, &err) == THAW_OK);
	if (!s)
		return thaw_test_done();
	thaw_log_set_level(THAW_LOG_QUIET);
	/* Three frames of the default scene, 10 simulated minutes apart: enough
	 * for the cube's edges to melt, so frames 1 and 2 test the thermal
	 * stage's CL path against its C twin through the whole pipeline. */
	const int frames = 3;
	CHECK(thaw_scene_set(s, "simulation.steps_per_frame=600", &err) == THAW_OK);
	struct thaw_run_report rcl = {0}, rref = {0};
	CHECK(run_scene(s, THAW_DEVICE_CL, dir_cl, frames, &rcl) == THAW_OK);
	CHECK(run_scene(s, THAW_DEVICE_REF, dir_ref, frames, &rref) == THAW_OK);
	CHECK(rcl.particles_final < rcl.particles_initial); /* it melts */
	CHECK(rcl.triangles_last != rcl.triangles_first);
	CHECK(rcl.particles_final == rref.particles_final);
	CHECK(rcl.triangles_last == rref.triangles_last);

	int w, h, w2, h2;
	for (int f = 0; f < frames; f++) {
		snprintf(path, sizeof(path), "%s/frame_%04d.png", dir_cl, f);
		snprintf(ref_path, sizeof(ref_path), "%s/frame_%04d.png", dir_ref, f);
		uint8_t *a = load(path, &w, &h), *b = load(ref_path, &w2, &h2);
		CHECK(a && b && w == w2 && h == h2);
		if (a && b) {
			char diff[2100];
			snprintf(diff, sizeof(diff), "%s/diff_cl_ref_%04d.png", build, f);
			CHECK(compare("cl vs ref", a, b, w, h, CL_REF_MAX_MEAN, CL_REF_MAX_BAD,
				      diff));
		}
		free(a);
		free(b);
	}

	/* The one-copy sharing path draws the same frames as zero-copy. */
	char dir_copy[1024];
	snprintf(dir_copy, sizeof(dir_copy), "%s/golden-copy", build);
	setenv("THAW_SHARE", "copy", 1);
	struct thaw_run_report rcopy = {0};
	CHECK(run_scene(s, THAW_DEVICE_CL, dir_copy, 2, &rcopy) == THAW_OK);
	unsetenv("THAW_SHARE");
	CHECK(!strcmp(rcopy.share_path, "copy"));
	for (int f = 0; f < 2; f++) {
		snprintf(path, sizeof(path), "%s/frame_%04d.png", dir_copy, f);
		snprintf(ref_path, sizeof(ref_path), "%s/frame_%04d.png", dir_cl, f);
		uint8_t *a = load(path, &w, &h), *b = load(ref_path, &w2, &h2);
		CHECK(a && b && w == w2 && h == h2);
		if (a && b) {
			int mx;
			double mean;
			thaw_image_diff(a, b, w, h, &mx, &mean);
			CHECK(mx == 0); /* same bytes, only moved differently */
		}
		free(a);
		free(b);
	}

	/* The golden reference for frame 0. */
	snprintf(ref_path, sizeof(ref_path), "%s/tests/golden/default_0000.png", src);
	snprintf(path, sizeof(path), "%s/frame_0000.png", dir_cl);
	uint8_t *out = load(path, &w, &h);
	CHECK(out != NULL);
	if (access(ref_path, F_OK) != 0) {
		fprintf(stderr, "no reference %s: bless it with\n  cp %s %s\n", ref_path, path,
			ref_path);
		CHECK(!"golden reference missing");
	} else if (out) {
		uint8_t *gold = load(ref_path, &w2, &h2);
		CHECK(gold && w == w2 && h == h2);
		if (gold && w == w2 && h == h2) {
			char diff[2100];
			snprintf(diff, sizeof(diff), "%s/diff_golden_0000.png", build);
			int ok = compare("golden", out, gold, w, h, GOLDEN_MAX_MEAN, GOLDEN_MAX_BAD,
					 diff);
			if (!ok)
				fprintf(stderr, "output: %s, diff: %s\n", path, diff);
			CHECK(ok);
		}
		free(gold);
	}
	free(out);

	/* The CPU tracer: frame 0 of the CL run drawn by it and by the C twin,
	 * byte for byte the same (docs/trace.md), and against the golden
	 * reference within the fuzz GL gets. */
	char dir_cpu[1024], dir_twin[1024];
	snprintf(dir_cpu, sizeof(dir_cpu), "%s/golden-cpu", build);
	snprintf(dir_twin, sizeof(dir_twin), "%s/golden-twin", build);
	struct thaw_run_report rcpu = {0}, rtwin = {0};
	CHECK(run_traced(s, THAW_DEVICE_CL, THAW_TRACER_CPU, dir_cpu, 1, &rcpu) == THAW_OK);
	CHECK(run_traced(s, THAW_DEVICE_CL, THAW_TRACER_REF, dir_twin, 1, &rtwin) == THAW_OK);
	CHECK(!strcmp(rcpu.tracer, "CPU") && !strcmp(rtwin.tracer, "C"));
	snprintf(path, sizeof(path), "%s/frame_0000.png", dir_cpu);
	snprintf(ref_path, sizeof(ref_path), "%s/frame_0000.png", dir_twin);
	uint8_t *cpu = load(path, &w, &h), *twin = load(ref_path, &w2, &h2);
	CHECK(cpu && twin && w == w2 && h == h2);
	if (cpu && twin && w == w2 && h == h2)
		CHECK(memcmp(cpu, twin, (size_t)w * h * 3) == 0);
	snprintf(ref_path, sizeof(ref_path), "%s/tests/golden/default_0000.png", src);
	uint8_t *gold = access(ref_path, F_OK) == 0 ? load(ref_path, &w2, &h2) : NULL;
	if (cpu && gold && w == w2 && h == h2) {
		char diff[2100];
		snprintf(diff, sizeof(diff), "%s/diff_golden_cpu_0000.png", build);
		CHECK(compare("golden, cpu tracer", cpu, gold, w, h, GOLDEN_MAX_MEAN,
			      GOLDEN_MAX_BAD, diff));
	}
	free(gold);
	free(cpu);
	free(twin);

	/* The melt shows: the last frame differs from the first. */
	snprintf(path, sizeof(path), "%s/frame_%04d.png", dir_cl, frames - 1);
	snprintf(ref_path, sizeof(ref_path), "%s/frame_0000.png", dir_cl);
	uint8_t *last = load(path, &w, &h), *first = load(ref_path, &w2, &h2);
	if (last && first) {
		int mx;
		double mean;
		thaw_image_diff(last, first, w, h, &mx, &mean);
		CHECK(mx > 0);
	}
	free(last);
	free(first);
	thaw_scene_free(s);
	return thaw_test_done();
}
