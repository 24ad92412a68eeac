/*
 * thaw — command line.
 *
 *   thaw run [SCENE] [-o DIR] [--frames N] [--set key=value]... [--device auto|cl|ref]
 *            [--tracer auto|gl|cpu|ref] [--force] [--resume] [-q|-v]
 *   thaw check SCENE [--set key=value]...   (refuses what run refuses, writes nothing)
 *   thaw bench thermal|water|trace [options]
 *   thaw --help | --version
 *
 * Exit status: 0 success, 2 bad input (scene, model, command line),
 * 3 no usable device or a runtime failure.
 */
#include <getopt.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "thaw/bench.h"
#include "thaw/pipeline.h"
#include "thaw/scene.h"
#include "thaw/thermal.h"
#include "thaw/water.h"

static const char usage[] =
	"usage: thaw run [SCENE] [options]     simulate and render a scene (default: built-in "
	"cube)\n"
	"       thaw check SCENE [--set k=v]   validate a scene as run would (models, lattice, "
	"memory)\n"
	"                                      and print every resolved parameter\n"
	"       thaw bench thermal [--quick] [--max N] [--no-cl] [--cube]\n"
	"                                      thermal step time vs particle count, error vs "
	"resolution\n"
	"                                      and time step, C and OpenCL paths\n"
	"       thaw bench water [N...] [--no-cl] [--no-ref] [--steps N] [--ice N]\n"
	"                        [--solver wcsph|dfsph]\n"
	"                                      SPH step and neighbour-search time vs water "
	"particles\n"
	"       thaw bench trace [SCENE] [--runs N] [--size WxH]... [--no-gl] [--no-ref]\n"
	"                                      ms per frame and Mrays/s per ray kind of each "
	"tracer\n"
	"       thaw --help | --version\n"
	"\n"
	"options for run:\n"
	"  -o, --output DIR       write frames and stats.jsonl to DIR (overrides output.dir)\n"
	"  -n, --frames N         number of frames (overrides simulation.frames)\n"
	"  -s, --set KEY=VALUE    override one scene key, e.g. --set render.width=640\n"
	"  -d, --device auto|cl|ref  OpenCL kernels where a platform exists, else the C twins\n"
	"                         (default); OpenCL or fail; the plain-C reference path\n"
	"  -t, --tracer auto|gl|cpu|ref  the fastest here (default: GL on a GPU driver, else\n"
	"                         cpu); the GL compute shader or fail; the multi-threaded CPU\n"
	"                         tracer; the single-threaded C twin\n"
	"  -f, --force            replace another run's frames and stats in DIR\n"
	"                         (output.overwrite); without it such a folder is refused\n"
	"  -r, --resume           go on from DIR/state.thaw, written by an earlier run of\n"
	"                         the same scene (output.resume); the frames and stats after\n"
	"                         it are the uninterrupted run's\n"
	"  -q, --quiet            print nothing but errors\n"
	"  -v, --verbose          print devices, sharing path and set-up details\n"
	"\n"
	"a relative SCENE not found as given is looked up in the installed copy\n"
	"(share/thaw: scenes/*.json and the models they name); man thaw has the rest\n"
	"\n"
	"exit status: 0 success, 2 bad input, 3 no usable device or a runtime failure\n";

static int fail_usage(const char *fmt, const char *arg)
{
	fprintf(stderr, "thaw: ");
	fprintf(stderr, fmt, arg);
	fprintf(stderr, " (see thaw --help)\n");
	return 2;
}

/* A scene path as given if there is a file there; else, if it is relative,
 * the installed copy's (meson.build: <datadir>/thaw, reached from the
 * executable's folder, then at the configured prefix), so `thaw run
 * scenes/bunny.json` works from anywhere once installed.  Not found at all:
 * the path as given, which the scene loader's error then names. */
static const char *find_scene(const char *path, char *buf, size_t cap)
{
	if (access(path, F_OK) == 0 || path[0] == '/')
		return path;
	char exe[PATH_MAX];
	ssize_t n = readlink("/proc/self/exe", exe, sizeof(exe) - 1);
	if (n > 0 && THAW_DATADIR_REL[0]) {
		exe[n] = '\0';
		char *slash = strrchr(exe, '/');
		if (slash) {
			*slash = '\0';
			snprintf(buf, cap, "%s/%s/%s", exe, THAW_DATADIR_REL, path);
			if (access(buf, R_OK) == 0)
				return buf;
		}
	}
	snprintf(buf, cap, "%s/%s", THAW_DATADIR, path);
	return access(buf, R_OK) == 0 ? buf : path;
}

/* The exit status follows the status returned, never only the error's
 * code: a failure that set no message still exits non-zero. */
static int report(enum thaw_status st, const struct thaw_error *err)
{
	if (err->code)
		thaw_error_print(err, stderr);
	else
		fprintf(stderr, "thaw: %s\n", thaw_status_str(st));
	return thaw_status_exit_code(st ? st : err->code);
}

int main(int argc, char **argv)
{
	if (argc < 2)
		return fail_usage("%s", "no command given");
	if (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h") || !strcmp(argv[1], "help")) {
		fputs(usage, stdout);
		return 0;
	}
	if (!strcmp(argv[1], "--version")) {
		printf("thaw %s\n", THAW_VERSION);
		return 0;
	}
	const char *cmd = argv[1];
	if (!strcmp(cmd, "bench")) {
		if (argc < 3)
			return fail_usage("%s", "bench needs a topic: thermal, water or trace");
		if (!strcmp(argv[2], "thermal"))
			return thaw_bench_thermal(argc - 2, argv + 2, stdout);
		if (!strcmp(argv[2], "water"))
			return thaw_bench_water(argc - 3, argv + 3, stdout);
		if (!strcmp(argv[2], "trace"))
			return thaw_bench_trace(argc - 3, argv + 3, stdout);
		return fail_usage("unknown bench topic '%s' (thermal, water or trace)", argv[2]);
	}
	int is_run = !strcmp(cmd, "run"), is_check = !strcmp(cmd, "check");
	if (!is_run && !is_check)
		return fail_usage("unknown command '%s'", cmd);

	/* one option a line */
	/* clang-format off */
	static const struct option longopts[] = {
		{"output", required_argument, NULL, 'o'},
		{"frames", required_argument, NULL, 'n'},
		{"set", required_argument, NULL, 's'},
		{"device", required_argument, NULL, 'd'},
		{"tracer", required_argument, NULL, 't'},
		{"quiet", no_argument, NULL, 'q'},
		{"verbose", no_argument, NULL, 'v'},
		{"force", no_argument, NULL, 'f'},
		{"resume", no_argument, NULL, 'r'},
		{"help", no_argument, NULL, 'h'},
		{NULL, 0, NULL, 0},
	};
	/* clang-format on */
	const char *sets[256];
	int nsets = 0;
	const char *out_dir = NULL, *frames = NULL;
	int force = 0, resume = 0;
	struct thaw_run_desc desc = {.device = THAW_DEVICE_AUTO, .tracer = THAW_TRACER_AUTO};
	enum thaw_log_level level = THAW_LOG_NORMAL;
	optind = 2;
	opterr = 0;
	int c;
	while ((c = getopt_long(argc, argv, ":o:n:s:d:t:qvfrh", longopts, NULL)) != -1) {
		switch (c) {
		case 'o':
			out_dir = optarg;
			break;
		case 'n':
			frames = optarg;
			break;
		case 's':
			if (nsets == 256)
				return fail_usage("%s", "too many --set options");
			sets[nsets++] = optarg;
			break;
		case 'd':
			if (!strcmp(optarg, "auto"))
				desc.device = THAW_DEVICE_AUTO;
			else if (!strcmp(optarg, "cl"))
				desc.device = THAW_DEVICE_CL;
			else if (!strcmp(optarg, "ref"))
				desc.device = THAW_DEVICE_REF;
			else
				return fail_usage("--device must be auto, cl or ref, not '%s'",
						  optarg);
			break;
		case 't':
			if (!strcmp(optarg, "auto"))
				desc.tracer = THAW_TRACER_AUTO;
			else if (!strcmp(optarg, "gl"))
				desc.tracer = THAW_TRACER_GL;
			else if (!strcmp(optarg, "cpu"))
				desc.tracer = THAW_TRACER_CPU;
			else if (!strcmp(optarg, "ref"))
				desc.tracer = THAW_TRACER_REF;
			else
				return fail_usage("--tracer must be auto, gl, cpu or ref, not '%s'",
						  optarg);
			break;
		case 'q':
			level = THAW_LOG_QUIET;
			break;
		case 'v':
			level = THAW_LOG_VERBOSE;
			break;
		case 'f':
			force = 1;
			break;
		case 'r':
			resume = 1;
			break;
		case 'h':
			fputs(usage, stdout);
			return 0;
		case ':':
			return fail_usage("option '%s' needs a value", argv[optind - 1]);
		default:
			return fail_usage("unknown option '%s'", argv[optind - 1]);
		}
	}
	thaw_log_set_level(level);
	const char *scene_path = NULL;
	if (optind < argc)
		scene_path = argv[optind++];
	if (optind < argc)
		return fail_usage("unexpected argument '%s'", argv[optind]);
	if (is_check && !scene_path)
		return fail_usage("%s", "check needs a SCENE file");

	struct thaw_error err = {0};
	struct thaw_scene *scene = NULL;
	char found[PATH_MAX + 64];
	if (scene_path)
		scene_path = find_scene(scene_path, found, sizeof(found));
	enum thaw_status st = scene_path ? thaw_scene_load(scene_path, &scene, &err)
					 : thaw_scene_default(&scene, &err);
	if (st)
		return report(st, &err);
	char buf[1200];
	for (int i = 0; i < nsets && !st; i++)
		st = thaw_scene_set(scene, sets[i], &err);
	if (!st && out_dir) {
		snprintf(buf, sizeof(buf), "output.dir=%s", out_dir);
		st = thaw_scene_set(scene, buf, &err);
	}
	if (!st && frames) {
		snprintf(buf, sizeof(buf), "simulation.frames=%s", frames);
		st = thaw_scene_set(scene, buf, &err);
	}
	if (!st && force)
		st = thaw_scene_set(scene, "output.overwrite=true", &err);
	if (!st && resume)
		st = thaw_scene_set(scene, "output.resume=true", &err);
	if (st) {
		thaw_scene_free(scene);
		return report(st, &err);
	}
	if (is_check) {
		/* What run would refuse, by the functions run calls, before
		 * anything is printed. */
		struct thaw_run_estimate est;
		if ((st = thaw_run_check(scene, &est, &err))) {
			thaw_scene_free(scene);
			return report(st, &err);
		}
		thaw_scene_print(scene, stdout);
		thaw_run_estimate_print(&est, stdout);
		thaw_scene_free(scene);
		return 0;
	}

	desc.scene = scene;
	desc.progress = level >= THAW_LOG_NORMAL && isatty(STDERR_FILENO);
	struct thaw_run_report rep;
	st = thaw_run(&desc, &rep, &err);
	if (st) {
		if (desc.progress)
			fputc('\n', stderr);
		thaw_scene_free(scene);
		return report(st, &err);
	}
	if (level >= THAW_LOG_NORMAL)
		thaw_run_report_print(&rep, stderr);
	thaw_scene_free(scene);
	return 0;
}
