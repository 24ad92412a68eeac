/*
 * test_water_float.c — no drop floats, whatever the SPH budget (issue 13,
 * item 4; docs/water.md, "Coasting free clusters").  The cube and the bunny
 * scenes (scenes/cube.json, scenes/bunny.json) made small and hot by
 * overrides, and raised (the cube 5 cm, the bunny 3 cm) so that their
 * drips fall through the air: the case where groups of drops hung in
 * mid-air.  Thermal and water once a step as the pipeline runs them, the
 * water's walls as run_water_params makes them; the scene's budget
 * (water.max_substeps, per frame of 60 calls) swept, both solvers, the C
 * twin and the CL path.  Each case runs `warm` frames at 1 substep a call
 * (the melt that makes the drops), then CHECK_FRAMES at the case's budget.
 *
 * Floating, precisely.  At the end of a frame a water particle is
 * supported when it is
 *   - on the floor or a wall: within dx of a wall (a drop resting there
 *     sits at the contact distance wall_r0 = dx / 2);
 *   - on the ice: within REACH R of a live ice centre (R the support, so
 *     SPH's ice terms hold it; REACH a little over 1 for coasting's
 *     stopping margin, R/32);
 *   - in a puddle or a film: within REACH R of a supported particle (the
 *     flood fill from the two kinds above).
 * Every other particle is unsupported.  One that is unsupported at the end
 * of a frame floats if at the end of the next it is still there,
 * unsupported, and has neither come down by DROP = min(R, its height above
 * the floor's contact) nor lost g FLIGHT_MIN of upward speed: the frame,
 * 60 s of scene time, advanced its free flight by less than FLIGHT_MIN
 * (10 ms; falling from rest covers R in about 35 ms).  The speed clause is
 * for drops a splash threw upwards, which rise while they fly.  Gone (taken
 * back into the ice) or supported is fine.
 *
 * A particle has no identity across calls (the sorts renumber them), so
 * the test gives the unsupported ones one: it adds a few quanta to each
 * one's volume (vq), about 10^-6 of a drop, to a value no other particle
 * has, and finds it by that volume a frame later (a particle's volume does
 * not change while it lives).  On the CL path the marked state goes back
 * through a new context, as a resume does.
 *
 * Without cluster coasting (isolated drops only, as before) the raised
 * cube and the raised bunny float at budgets 1 and 120 with WCSPH: the
 * table in docs/water.md.  The suite runs budgets up to top_c (C) and
 * top_cl (CL) for its time; "high" runs 10^4 and 10^6 too.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cltest.h"
#include "thaw/import.h"
#include "thaw/pipeline.h"
#include "thaw/scene.h"
#include "thaw/thermal.h"
#include "thaw/voxel.h"
#include "thaw/water.h"

/* Reach of support, in R: water-water and water-ice. */
#define REACH 1.125f
/* s: the least free flight a frame must advance an unsupported particle. */
#define FLIGHT_MIN 0.01f
/* Frames at the budget swept, after the warm ones at 1 substep a call
 * (cheap: the melt, which makes the drops, costs the same at any budget). */
#define CHECK_FRAMES 2

struct scene_case {
	const char *file;
	const char *const *sets;
	int warm;	   /* frames at 1 substep a call before the budget's */
	int top_c, top_cl; /* the suite's sweep ends there, C and CL (its time) */
};

/* Small and hot: the ice at -1 °C, a hotter source, a coarse lattice, so
 * that drops form in the first frames. */
static const char *const cube_sets[] = {"ice[0].resolution=12", "ice[0].temperature_c=-1",
					"ice[0].translate=[0,0.05,0]",
					"sources[0].temperature=1500", NULL};
static const char *const bunny_sets[] = {"ice[0].resolution=40", "ice[0].temperature_c=-1",
					 "ice[0].translate=[0,0.03,0]",
					 "sources[0].temperature=1500", NULL};
static const struct scene_case scenes[] = {
	{"scenes/cube.json", cube_sets, 4, 1000, 120},
	{"scenes/bunny.json", bunny_sets, 4, 120, 1},
};

/* Scene budgets (water.max_substeps, per frame of 60 calls). */
static const int budgets[] = {1, 120, 1000, 10000, 1000000};
/* "high" on the command line: every budget on both paths, past the
 * suite's top_c and top_cl (docs/water.md has what they gave). */
static int high;

struct tally {
	uint32_t particles, unsupported, floating, tracked, ambiguous;
	float least_drop; /* m: smallest descent of a tracked one that stayed unsupported */
	double water_ms, coast_ms; /* the checked frames' water calls, and their coasting */
	int calls;
	float dt_max; /* s: the stable substep (a call of 1 s needs 1 / dt_max) */
};

/* Whether each particle is supported (above); sup has w->count entries. */
static void supported(const struct thaw_ice *ice, const struct thaw_water *w, uint8_t *sup)
{
	float reach = REACH * w->radius, reach2 = reach * reach;
	const float *lo = w->params.bounds_min, *hi = w->params.bounds_max;
	int span = (int)ceilf(reach / ice->h) + 1;
	uint32_t n = w->count, *stack = malloc((n + 1) * sizeof(uint32_t)), top = 0;
	for (uint32_t p = 0; p < n; p++) {
		const float *x = w->pos + 3 * p;
		sup[p] = 0;
		for (int a = 0; a < 3; a++)
			if (x[a] - lo[a] <= w->dx || hi[a] - x[a] <= w->dx)
				sup[p] = 1;
		int c[3];
		for (int a = 0; a < 3; a++)
			c[a] = (int)floorf((x[a] - ice->origin[a]) / ice->h);
		for (int dz = -span; !sup[p] && dz <= span; dz++)
			for (int dy = -span; !sup[p] && dy <= span; dy++)
				for (int dx = -span; !sup[p] && dx <= span; dx++) {
					int q[3] = {c[0] + dx, c[1] + dy, c[2] + dz};
					if (q[0] < 0 || q[1] < 0 || q[2] < 0 ||
					    q[0] >= ice->dims[0] || q[1] >= ice->dims[1] ||
					    q[2] >= ice->dims[2])
						continue;
					int32_t j = ice->cell[((size_t)q[2] * ice->dims[1] + q[1]) *
								      ice->dims[0] +
							      q[0]];
					if (j < 0 || !ice->alive[j])
						continue;
					float d2 = 0.0f;
					for (int a = 0; a < 3; a++) {
						float e = ice->origin[a] +
							  ((float)q[a] + 0.5f) * ice->h - x[a];
						d2 += e * e;
					}
					if (d2 <= reach2)
						sup[p] = 1;
				}
		if (sup[p])
			stack[top++] = p;
	}
	while (top) {
		const float *x = w->pos + 3 * stack[--top];
		for (uint32_t q = 0; q < n; q++) {
			if (sup[q])
				continue;
			const float *y = w->pos + 3 * q;
			float d2 = 0.0f;
			for (int a = 0; a < 3; a++)
				d2 += (y[a] - x[a]) * (y[a] - x[a]);
			if (d2 <= reach2) {
				sup[q] = 1;
				stack[top++] = q;
			}
		}
	}
	free(stack);
}

struct mark {
	uint32_t vq;
	float y, vy;
};

/*
 * The frame-end check: the marks of the last frame against the state now,
 * then new marks on the unsupported particles (their vq changed in w).
 * Returns the new mark count; marks has room for w->capacity.
 */
static uint32_t check_frame(const struct thaw_ice *ice, struct thaw_water *w, struct mark *marks,
			    uint32_t nmarks, struct tally *t)
{
	uint32_t n = w->count;
	uint8_t *sup = malloc(n + 1);
	supported(ice, w, sup);
	float floor_y = w->params.bounds_min[1] + w->dx;
	for (uint32_t j = 0; j < nmarks; j++) {
		uint32_t hits = 0, at = 0;
		for (uint32_t p = 0; p < n; p++)
			if (w->vq[p] == marks[j].vq)
				hits++, at = p;
		if (hits > 1)
			t->ambiguous++;
		if (hits != 1 || sup[at])
			continue;
		t->tracked++;
		float drop = marks[j].y - w->pos[3 * at + 1];
		float need = fminf(w->radius, marks[j].y - floor_y);
		t->least_drop = fminf(t->least_drop, drop);
		float slowed = marks[j].vy - w->vel[3 * at + 1];
		if (drop < need && slowed < w->params.gravity * FLIGHT_MIN)
			t->floating++;
	}
	uint32_t m = 0;
	if (getenv("THAW_FLOAT_VERBOSE")) {
		uint32_t u = 0;
		float top = -1.0f;
		for (uint32_t p = 0; p < n; p++)
			if (!sup[p])
				u++, top = fmaxf(top, w->pos[3 * p + 1]);
		fprintf(stderr, "  frame: %u particles, %u unsupported, highest %.4f m\n", n, u,
			top);
		for (uint32_t p = 0; p < n && atoi(getenv("THAW_FLOAT_VERBOSE")) > 1; p++)
			if (!sup[p])
				fprintf(stderr, "    %u x %.4f %.4f %.4f v %.3f %.3f %.3f\n", p,
					w->pos[3 * p], w->pos[3 * p + 1], w->pos[3 * p + 2],
					w->vel[3 * p], w->vel[3 * p + 1], w->vel[3 * p + 2]);
	}
	t->particles = n > t->particles ? n : t->particles;
	for (uint32_t p = 0; p < n; p++) {
		if (sup[p])
			continue;
		t->unsupported++;
		/* a volume no other particle has */
		uint32_t v = w->vq[p] + 1;
		for (uint32_t q = 0; q < n; q++)
			if (w->vq[q] == v)
				v++, q = (uint32_t)-1;
		w->vq[p] = v;
		marks[m++] = (struct mark){w->vq[p], w->pos[3 * p + 1], w->vel[3 * p + 1]};
	}
	free(sup);
	return m;
}

/* One case: the scene at budget (per frame) with solver, C (cl NULL) or
 * CL.  Returns 0 if it could not run. */
static int run_case(const struct scene_case *sc, int budget, const char *solver, struct thaw_cl *cl,
		    struct tally *t)
{
	struct thaw_error err = {0};
	struct thaw_scene *s = NULL;
	struct thaw_mesh *m = NULL;
	struct thaw_mesh_report rep;
	struct thaw_ice *ice = NULL;
	struct thaw_water *w = NULL;
	struct thaw_thermal_cl *tc = NULL;
	struct thaw_water_cl *wc = NULL;
	struct mark *marks = NULL;
	int ok = 0;
	char path[1024], set[64];
	const char *root = getenv("THAW_SOURCE_ROOT");
	snprintf(path, sizeof(path), "%s/%s", root ? root : ".", sc->file);
	CHECK_OK(thaw_scene_load(path, &s, &err));
	if (!s)
		return 0;
	for (int i = 0; sc->sets[i]; i++)
		CHECK_OK(thaw_scene_set(s, sc->sets[i], &err));
	snprintf(set, sizeof(set), "water.solver=\"%s\"", solver);
	CHECK_OK(thaw_scene_set(s, set, &err));
	CHECK_OK(thaw_import_scene_ice(&s->ice[0], s->path, &m, &rep, &err));
	if (!m)
		goto out;
	struct thaw_voxel_desc vd = {.resolution = s->ice[0].resolution,
				     .temperature = s->ice[0].temperature,
				     .snap = 1};
	CHECK_OK(thaw_voxelize(m, &vd, &ice, &err));
	if (!ice)
		goto out;
	/* run_water_params (src/pipeline/settings.c): walls 1.5 lattices
	 * out each side, the floor, the top at three lattice heights */
	struct thaw_water_params wp = {
		.max_substeps = 1,
		.solver = s->water.solver,
	};
	for (int a = 0; a < 3; a++) {
		float lo = ice->origin[a], hi = lo + ice->h * (float)ice->dims[a];
		float c = 0.5f * (lo + hi), e = 1.5f * (hi - lo);
		wp.bounds_min[a] = c - e;
		wp.bounds_max[a] = c + e;
		if (a == 1) {
			wp.bounds_min[1] = s->floor.enabled ? s->floor.height : lo;
			wp.bounds_max[1] = hi + 2.0f * (hi - lo);
		}
	}
	CHECK_OK(thaw_water_create(ice, &wp, &w, &err));
	if (!w)
		goto out;
	marks = malloc(((size_t)w->capacity + 1) * sizeof(*marks));
	t->dt_max = w->dt_max;
	struct thaw_thermal_params tp = thaw_scene_thermal_params(s);
	if (cl) {
		CHECK_OK(thaw_thermal_cl_create(cl, ice, &tc, &err));
		if (!tc)
			goto out;
		CHECK_OK(thaw_water_cl_create(cl, ice, thaw_thermal_cl_buffers(tc), w, &wc, &err));
		if (!wc)
			goto out;
	}
	uint32_t nmarks = 0;
	for (int f = 0; f < sc->warm + CHECK_FRAMES; f++) {
		for (int st = 0; st < s->simulation.steps_per_frame; st++) {
			struct thaw_water_stats ws = {0};
			double t0;
			if (cl) {
				CHECK_OK(thaw_thermal_cl_step(tc, &tp, 1, NULL, &err));
				t0 = thaw_now_ms();
				CHECK_OK(thaw_water_cl_step(wc, tp.dt, &ws, &err));
			} else {
				CHECK_OK(thaw_thermal_step_ref(ice, &tp, 1, NULL, &err));
				t0 = thaw_now_ms();
				CHECK_OK(thaw_water_step_ref(ice, w, tp.dt, &ws, &err));
			}
			if (f >= sc->warm) {
				t->water_ms += thaw_now_ms() - t0;
				t->coast_ms += ws.coast_ms;
				t->calls++;
			}
			tp.first_step++;
		}
		if (cl) {
			CHECK_OK(thaw_water_cl_read(wc, w, &err));
			CHECK_OK(thaw_thermal_cl_read(tc, ice, &err));
		}
		nmarks = check_frame(ice, w, marks, nmarks, t);
		if (f == sc->warm - 1)
			w->params.max_substeps =
				thaw_water_substeps_per_call(budget, s->simulation.steps_per_frame);
		if (cl) {
			/* the marks onto the device: a resume's round trip */
			thaw_water_cl_destroy(wc);
			wc = NULL;
			CHECK_OK(thaw_water_cl_create(cl, ice, thaw_thermal_cl_buffers(tc), w, &wc,
						      &err));
			if (!wc)
				goto out;
		}
	}
	ok = 1;
out:
	free(marks);
	thaw_water_cl_destroy(wc);
	thaw_thermal_cl_destroy(tc);
	thaw_water_free(w);
	thaw_ice_free(ice);
	thaw_mesh_free(m);
	thaw_scene_free(s);
	return ok;
}

/* argv filters, for a look at one case: "c" or "cl", a scene's name, a
 * solver, a budget; "high" for the budgets past max_budget */
static const char *only_path, *only_scene, *only_solver;
static int only_budget;

static void sweep(struct thaw_cl *cl)
{
	static const char *const solvers[] = {"wcsph", "dfsph"};
	for (size_t i = 0; i < sizeof(scenes) / sizeof(scenes[0]); i++)
		for (int so = 0; so < 2; so++)
			for (size_t b = 0; b < sizeof(budgets) / sizeof(budgets[0]); b++) {
				if ((only_scene && !strstr(scenes[i].file, only_scene)) ||
				    (only_solver && strcmp(only_solver, solvers[so])) ||
				    (only_budget && only_budget != budgets[b]) ||
				    (!high &&
				     budgets[b] > (cl ? scenes[i].top_cl : scenes[i].top_c)))
					continue;
				struct tally t = {.least_drop = INFINITY};
				double t0 = thaw_now_ms();
				if (!run_case(&scenes[i], budgets[b], solvers[so], cl, &t))
					continue;
				fprintf(stderr,
					"%s %s %s budget %7d: %4u particles at most, %4u "
					"unsupported particle-frames, %u tracked, %u floating "
					"(least drop %.4f m), %u ambiguous; a call %.2f ms, "
					"coasting "
					"%.2f ms (dt_max %.3g s); %.1f s\n",
					cl ? "CL" : "C ", scenes[i].file, solvers[so], budgets[b],
					t.particles, t.unsupported, t.tracked, t.floating,
					t.least_drop, t.ambiguous, t.water_ms / t.calls,
					t.coast_ms / t.calls, t.dt_max,
					(thaw_now_ms() - t0) / 1000.0);
				CHECK(t.particles >
				      0); /* the melt must drip, or this tests nothing */
				CHECK(t.floating == 0);
			}
}

int main(int argc, char **argv)
{
	for (int i = 1; i < argc; i++) {
		if (!strcmp(argv[i], "c") || !strcmp(argv[i], "cl"))
			only_path = argv[i];
		else if (!strcmp(argv[i], "wcsph") || !strcmp(argv[i], "dfsph"))
			only_solver = argv[i];
		else if (!strcmp(argv[i], "high"))
			high = 1;
		else if (atoi(argv[i]) > 0)
			only_budget = atoi(argv[i]);
		else
			only_scene = argv[i];
	}
	if (!only_path || !strcmp(only_path, "c"))
		sweep(NULL);
	struct thaw_cl *cl = only_path && !strcmp(only_path, "c") ? NULL : thaw_test_cl();
	if (cl)
		sweep(cl);
	thaw_cl_destroy(cl);
	return thaw_test_done();
}
