/*
 * test_validation_water_scene.c — the shipped default scene (an ice cube
 * melting in warm air under a heat source) keeps its meltwater on the
 * ground: no particle flies faster than a drop falling from the top of the
 * ice could, and none rises above the ice.  Regression test for the blow-up
 * where an isolated ice particle that had gathered several V_d of virtual
 * water was released as one heavy particle (3.4.3, first case): Tait gave
 * it ~10^6 Pa and its neighbours left at 8 m/s for the top wall.
 *
 * Also for the splash at frame 7 where a removed, isolated ice particle's
 * water was laid out as pieces on a drop still hanging in its cell (the
 * pieces now take the drips' free-spot rule, thaw_water_release_free).
 * And for the splash from frame 10 on: the puddle at rest on the floor
 * held the bottom row's drip spots for good, so those particles' water
 * passed THAW_WATER_WAIT_MAX and was shed anyway, 0.4 dx from a resting
 * drop; Tait threw the pair out at 1.7 m/s along the floor and up the
 * walls (4.9-8 cm).  Forced drips now look for a free spot higher up the
 * side (thaw_water_drip_pick).
 *
 * The cube is voxelized at RESOLUTION, the scene's own 32, where drips
 * crowd the spots beside the cube (one birth per spot and call,
 * thaw_water_drip_claim), and run for FRAMES frames (about 90 s of test
 * time; the first drips come at frame 2, the splashes came at 7, 10 and,
 * with forced drips only one row up, 12) of the scene's 60 x 1 s thermal
 * steps and heat source, one water call per step with the pipeline's
 * share of the frame's SPH budget (run.c).  Air (AIR_T, AIR_H), walls and
 * knobs are the debug driver's, not the scene's: with them the ice melts
 * through isolated particles early, which is what made the splash.  C path
 * only: test_water_cl holds CL == C.
 */
#include <math.h>
#include <stdlib.h>

#include "testutil.h"
#include "thaw/import.h"
#include "thaw/scene.h"
#include "thaw/thermal.h"
#include "thaw/voxel.h"
#include "thaw/water.h"

#define RESOLUTION 32
#define FRAMES	   13
/* Room air with still-air convection, K and W/(m^2 K): the case the
 * splash was found in. */
#define AIR_T 293.15f
#define AIR_H 10.0f
/*
 * Speed bound sqrt(2 g H) + launch_speed + SPEED_MARGIN, H the top of the
 * ice above the floor: the fastest a drop can be on landing.  The margin is
 * for the splash where drops land on the floor or on each other (pressure
 * turns some fall into sideways speed; measured at most 0.6 m/s above the
 * free-fall speed over the run); the blow-up reached 8 m/s.
 */
#define SPEED_MARGIN 0.5f
/* Height bound: the ice top plus two particle spacings, for a drop sitting
 * on the top face before it is absorbed; the blow-up reached the top wall,
 * 3 ice heights up. */
#define HEIGHT_MARGIN_DX 2.0f
/*
 * The thesis's Experiment 3 (5.4, Fig. 5.10): the meltwater emerges on the
 * floor around the cube, not as drops on the ice.  At the end no particle
 * may sit inside a live ice cell or above the ice's top face, and at least
 * FLOOR_SHARE_MIN of the particles' water must be on the floor (centre
 * below FLOOR_SLACK dx, one drop resting on another, as in the downhill
 * test).  Measured at frame 13: 55.7 % on the floor, 0 inside, 0 on top;
 * the rest runs down the faces in slow motion (docs/water.md).
 */
#define FLOOR_SLACK	1.5f
#define FLOOR_SHARE_MIN 0.45
/*
 * What the run measures, as docs/validation.md and docs/water.md quote it.
 * The run is deterministic, but SPH is chaotic.  The hashed neighbour
 * table (docs/water.md), which orders a cell's particles by another slot
 * order while the water is small, moved 7386 made to 7187, the floor's
 * share from 55.7 % to 56.4 %, the virtual water from 25.8 % to 27.4 %,
 * fastest 0.779 to 0.802 m/s, highest 3.01 to 3.04 cm.  C built with FMA
 * contraction (-march=native -ffp-contract=fast) made 7290 particles
 * instead of 7386, fastest 0.717 m/s instead of 0.779, highest 3.00 cm
 * instead of 3.01, 55.9 % on the floor instead of 55.7 %, 26.2 % virtual
 * instead of 25.8 % (and 2 particles above the top face, which fails the
 * check of none above: docs/water.md).  The bands are set by that:
 * - particles made 7187 +- 3 % (the melt: a 5 % change of the heat fails);
 * - the floor's share 56.4 % +- 2.5 points (Experiment 3; the 45 % floor
 *   above is the thesis's claim, this the measured value);
 * - the virtual water still on the ice, 27.4 % of all the liquid,
 *   +- 2.5 points;
 * - the live ice's top face, 31 of its 32 rows (2.91 cm), to half a row;
 * - the fastest particle 0.802 m/s and the highest 3.04 cm: extremes of
 *   7000 drops, which rounding moves by 8 % and 0.3 mm; held to
 *   [0.65, 0.95] m/s (within the splash bound above) and [2.95, 3.10] cm.
 */
#define MADE	      7187
#define MADE_REL      0.03
#define FLOOR_SHARE   0.564
#define VIRTUAL_SHARE 0.274
#define SHARE_TOL     0.025
#define TOP_FACE      0.0291f /* m */
#define TOP_FACE_TOL  0.0004f /* m: under half a row of 0.94 mm */
#define FASTEST_LO    0.65f   /* m/s */
#define FASTEST_HI    0.95f
#define HIGHEST_LO    0.0295f /* m */
#define HIGHEST_HI    0.0310f

/* Whether ice cell (x, y, z) holds a live particle. */
static int live_at(const struct thaw_ice *ice, int x, int y, int z)
{
	if (x < 0 || y < 0 || z < 0 || x >= ice->dims[0] || y >= ice->dims[1] || z >= ice->dims[2])
		return 0;
	int32_t j = ice->cell[((size_t)z * ice->dims[1] + y) * ice->dims[0] + x];
	return j >= 0 && ice->alive[j];
}

int main(void)
{
	struct thaw_error err = {0};
	struct thaw_scene *s = NULL;
	struct thaw_mesh *m = NULL;
	struct thaw_mesh_report rep;
	struct thaw_ice *ice = NULL;
	struct thaw_water *w = NULL;
	CHECK_OK(thaw_scene_default(&s, &err));
	if (!s)
		return thaw_test_done();
	CHECK_OK(thaw_import_scene_ice(&s->ice[0], s->path, &m, &rep, &err));
	if (!m)
		goto out;
	struct thaw_voxel_desc vd = {
		.resolution = RESOLUTION, .temperature = s->ice[0].temperature, .snap = 1};
	CHECK_OK(thaw_voxelize(m, &vd, &ice, &err));
	if (!ice)
		goto out;

	/* The debug driver's case: default water knobs, walls at x, z = +-4.5 cm
	 * and y = 0 .. 10 cm (about run.c's open_water(): 1.5x the lattice
	 * each side, top at 3x its height).  run.c's exact walls and the
	 * scene's knobs do not show the splash in FRAMES frames. */
	struct thaw_water_params wp = {
		.bounds_min = {-0.045f, 0.0f, -0.045f},
		.bounds_max = {0.045f, 0.1f, 0.045f},
		.max_substeps = thaw_water_substeps_per_call(s->water.max_substeps,
							     s->simulation.steps_per_frame),
	};
	CHECK_OK(thaw_water_create(ice, &wp, &w, &err));
	if (!w)
		goto out;

	int top_row = 0;
	for (uint32_t i = 0; i < ice->count; i++)
		if (ice->ijk[3 * i + 1] > top_row)
			top_row = ice->ijk[3 * i + 1];
	float ice_top = ice->origin[1] + (float)(top_row + 1) * ice->h;
	float fall = ice_top - wp.bounds_min[1];
	float v_max = sqrtf(2.0f * w->params.gravity * fall) + w->params.launch_speed;
	float speed_bound = v_max + SPEED_MARGIN;
	float y_bound = ice_top + HEIGHT_MARGIN_DX * w->dx;

	struct thaw_thermal_params tp = {
		.dt = s->simulation.dt,
		.air_temperature = AIR_T,
		.air_h = AIR_H,
		/* the thesis's dA, which the measured numbers were taken with */
		.air_area = THAW_AIR_AREA_FACES,
		.sources = s->sources,
		.source_count = s->source_count,
		.seed = 1,
	};
	int steps = s->simulation.steps_per_frame;
	float worst_v = 0.0f, worst_y = wp.bounds_min[1];
	uint32_t fast = 0, high = 0, made = 0;
	for (int f = 1; f <= FRAMES; f++) {
		for (int st = 0; st < steps; st++) {
			struct thaw_water_stats ws;
			CHECK_OK(thaw_thermal_step_ref(ice, &tp, 1, NULL, &err));
			tp.first_step++;
			CHECK_OK(thaw_water_step_ref(ice, w, tp.dt, &ws, &err));
			made += ws.created;
		}
		for (uint32_t p = 0; p < w->count; p++) {
			const float *v = w->vel + 3 * p;
			float sp = sqrtf(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
			float y = w->pos[3 * p + 1];
			worst_v = fmaxf(worst_v, sp);
			worst_y = fmaxf(worst_y, y);
			fast += !(sp <= speed_bound);
			high += !(y <= y_bound);
		}
	}
	fprintf(stderr,
		"%u particles made, %u live; fastest %.3f m/s (bound %.3f), highest y %.4f m "
		"(bound %.4f); %u fast, %u high particle-frames\n",
		made, w->count, worst_v, speed_bound, worst_y, y_bound, fast, high);
	/* Experiment 3: where the particles' water is at the end */
	int live_top = -1;
	for (uint32_t i = 0; i < ice->count; i++)
		if (ice->alive[i] && ice->ijk[3 * i + 1] > live_top)
			live_top = ice->ijk[3 * i + 1];
	float top_face = ice->origin[1] + (float)(live_top + 1) * ice->h;
	double all = 0.0, on_floor = 0.0;
	uint32_t inside = 0, on_top = 0;
	for (uint32_t p = 0; p < w->count; p++) {
		const float *x = w->pos + 3 * p;
		int c[3];
		for (int a = 0; a < 3; a++)
			c[a] = (int)floorf((x[a] - ice->origin[a]) / ice->h);
		all += w->vq[p];
		inside += live_at(ice, c[0], c[1], c[2]);
		on_top += x[1] > top_face;
		if (x[1] < wp.bounds_min[1] + FLOOR_SLACK * w->dx)
			on_floor += w->vq[p];
	}
	double floor_share = all > 0.0 ? on_floor / all : 0.0;
	struct thaw_water_budget b = {0};
	CHECK_OK(thaw_water_budget(ice, w, &b, &err));
	double liquid = b.virtual_water + b.particles;
	double virtual_share = liquid > 0.0 ? b.virtual_water / liquid : 0.0;
	fprintf(stderr,
		"Experiment 3: %.1f %% of the particles' water on the floor (min %.0f %%), %u "
		"particles inside the ice, %u above its top face (%.4f m); %.1f %% of the "
		"liquid is virtual water on the ice\n",
		100.0 * floor_share, 100.0 * FLOOR_SHARE_MIN, inside, on_top, top_face,
		100.0 * virtual_share);
	CHECK(made > 0); /* the scene must melt enough to drip, or this tests nothing */
	CHECK(inside == 0);
	CHECK(on_top == 0);
	CHECK(floor_share >= FLOOR_SHARE_MIN);
	CHECK(fast == 0);
	CHECK(high == 0);
	/* the measured values, in the bands above */
	CHECK(fabs((double)made - MADE) <= MADE_REL * MADE);
	CHECK_NEAR(floor_share, FLOOR_SHARE, SHARE_TOL);
	CHECK_NEAR(virtual_share, VIRTUAL_SHARE, SHARE_TOL);
	CHECK_NEAR(top_face, TOP_FACE, TOP_FACE_TOL);
	CHECK(worst_v >= FASTEST_LO && worst_v <= FASTEST_HI);
	CHECK(worst_y >= HIGHEST_LO && worst_y <= HIGHEST_HI);

out:
	thaw_water_free(w);
	thaw_ice_free(ice);
	thaw_mesh_free(m);
	thaw_scene_free(s);
	return thaw_test_done();
}
