/*
 * test_validation_water_downhill.c — water poured on top of an ice block
 * ends up on the floor around it (the thesis's Fig. 5.10): not inside the
 * ice, not in the air, not left on top.
 *
 * A 6 x 4 x 6 block of 1 cm ice on the floor, cold (no thermal step: no
 * melting), 3 V_d of virtual water on each top particle (108 V_d in all).
 * 4 s of calls of 10 ms.  The water runs over the top to the edges (case
 * 1), down the walls (cases 2 and 3) and leaves the bottom row as drops
 * on the floor (case 4 and 3.4.2).
 */
#include <math.h>
#include <stdlib.h>

#include "testutil.h"
#include "thaw/water.h"

#include "../src/water/water_fixture.h"

#define BX     6
#define BY     4
#define MARGIN 2
#define H      0.01f
#define CALLS  400
#define DT     0.01f

/*
 * What stays on the ice: a bottom-row particle sheds a drop only once it
 * holds more than V_d (3.4.2), so up to V_d can stay on each of the 36
 * bottom particles: at least 1 - 36/108 = 2/3 of the water must be drops
 * (the thesis's floor).  Measured: 76 drops of one V_d each, 70.4 %.  The
 * count is held to 76 +- 2 (2.6 %): the run is deterministic (C only), so
 * rounding can move a drop or two across the end of the run, while a 5 %
 * change of how much water sheds or runs down moves it by 4.
 */
#define DROPS_MIN (2.0 / 3.0)
#define DROPS	  76
#define DROPS_TOL 2
/*
 * Above the bottom row nothing should stay but the film still running down
 * when the run stops: measured 0.245 % of the water (0.079 % on the top
 * row).  Each is held to [0.6, 1.4] x its measured value: the film's tail
 * is a small difference of large flows, so rounding and a slightly faster
 * or slower run change it by tens of per cent; a film that stops (water
 * kept on top) or never forms is far outside.  The bound is 1 %.
 */
#define ABOVE	0.00245
#define ON_TOP	0.00079
#define TAIL_LO 0.6
#define TAIL_HI 1.4
/* A drop on the floor has its centre at dx/2; 1.5 dx allows one resting
 * on another in the puddle. */
#define FLOOR_SLACK 1.5f

int main(void)
{
	struct thaw_error err = {0};
	struct thaw_ice *ice = fixture_block(BX, BY, BX, MARGIN, H, 263.15f);
	float v_d = thaw_thermal_melt_volume(ice);
	int top = MARGIN + BY - 1, bottom = MARGIN;
	for (uint32_t i = 0; i < ice->count; i++)
		if (ice->ijk[3 * i + 1] == top)
			ice->water[i] = 3.0f * v_d;
	struct thaw_water *w = NULL;
	CHECK_OK(thaw_water_create(ice, NULL, &w, &err));
	if (!w)
		return thaw_test_done();
	struct thaw_water_budget b0, b;
	CHECK_OK(thaw_water_budget(ice, w, &b0, &err));
	double poured = b0.virtual_water;
	for (int c = 0; c < CALLS; c++)
		CHECK_OK(thaw_water_step_ref(ice, w, DT, NULL, &err));
	CHECK_OK(thaw_water_budget(ice, w, &b, &err));
	CHECK(b.total == b0.total);

	int inside = 0, in_air = 0;
	for (uint32_t p = 0; p < w->count; p++) {
		float x = w->pos[3 * p], y = w->pos[3 * p + 1], z = w->pos[3 * p + 2];
		int cx = (int)floorf((x - ice->origin[0]) / H),
		    cy = (int)floorf((y - ice->origin[1]) / H);
		int cz = (int)floorf((z - ice->origin[2]) / H);
		int32_t j = fixture_at(ice, cx, cy, cz);
		inside += j >= 0 && ice->alive[j];
		in_air += y > w->params.bounds_min[1] + FLOOR_SLACK * w->dx;
	}
	double above = 0.0, on_top = 0.0;
	for (uint32_t i = 0; i < ice->count; i++) {
		if (ice->ijk[3 * i + 1] > bottom)
			above += ice->water[i];
		if (ice->ijk[3 * i + 1] == top)
			on_top += ice->water[i];
	}
	double drops = b.particles / poured;
	fprintf(stderr,
		"%u drops hold %.1f %% of the water; on the ice %.1f %% (above the bottom row "
		"%.3f %%, on top %.4f %%); %d drops inside ice, %d in the air\n",
		w->count, 100.0 * drops, 100.0 * b.virtual_water / poured, 100.0 * above / poured,
		100.0 * on_top / poured, inside, in_air);
	CHECK(inside == 0);
	CHECK(in_air == 0);
	CHECK(drops >= DROPS_MIN);
	CHECK(abs((int)w->count - DROPS) <= DROPS_TOL);
	CHECK(above >= TAIL_LO * ABOVE * poured && above <= TAIL_HI * ABOVE * poured);
	CHECK(on_top >= TAIL_LO * ON_TOP * poured && on_top <= TAIL_HI * ON_TOP * poured);
	thaw_water_free(w);
	fixture_ice_free(ice);
	return thaw_test_done();
}
