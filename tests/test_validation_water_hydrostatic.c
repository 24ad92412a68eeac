/*
 * test_validation_water_hydrostatic.c — a water column at rest in a box:
 * the SPH pressure against rho0 g depth.
 *
 * 6 x 16 x 6 particles of 5 mm (an 8 cm column) start in the hydrostatic
 * state of Tait's equation (each layer compressed by its depth), so no
 * acoustic wave has to die out first.  After 0.15 s the pressure is
 * probed on the column's axis, one probe per layer, as the SPH average of
 * the particles' pressures around the probe, and averaged over the last
 * 0.05 s (about three periods of the column's acoustic mode, whose
 * remaining ripple is a few Pa).  Tension off: it pulls the surface in
 * and adds a pressure of its own that rho g depth does not include.
 */
#include <math.h>
#include <stdlib.h>

#include "testutil.h"
#include "thaw/water.h"

#include "../src/water/water_fixture.h"
#include "../src/water/water_priv.h"

#define NX	6
#define NY	16
#define DX	0.005 /* m */
#define SETTLE	0.10  /* s */
#define AVERAGE 0.05  /* s */

/*
 * Error of each probe more than R below the surface, relative to the
 * pressure at the floor: the bound is 2 %.  The probes alternate
 * +0.5 ... +0.7 % and -0.8 ... -0.97 % from layer to layer (the lattice
 * under the kernel), and the worst, measured 0.97 %, is held to
 * [0.90 %, 1.05 %]: the run is deterministic (C only), and rounding
 * moves its 26-sample average far less than that, while a 5 % error of
 * the pressure, the density or the probe's kernel moves it by more.
 */
#define PRESSURE_WORST_LO 0.0090
#define PRESSURE_WORST_HI 0.0105
/*
 * DFSPH (argument "dfsph", the column starting on the lattice at rest):
 * the same alternation, +0.80 % and -0.83 ... -0.85 %, worst 0.85 %, held
 * to [0.78 %, 0.92 %].  Its solves stop at a mean compression of 0.01 %,
 * so its density is Tait's at ~1 % and its pressure is the constraint's:
 * the probes' alternation is the lattice's, not the solver's.
 */
#define DFSPH_WORST_LO 0.0078
#define DFSPH_WORST_HI 0.0092

int main(int argc, char **argv)
{
	struct thaw_error err = {0};
	int dfsph = fixture_solver(argc, argv) == THAW_WATER_DFSPH;
	struct thaw_water_params p = {
		.solver = fixture_solver(argc, argv),
		.particle_volume = (float)(DX * DX * DX),
		.flags = THAW_WATER_NO_TENSION,
		.bounds_max = {(float)(NX * DX), (float)(2 * NY * DX), (float)(NX * DX)},
		.capacity = NX * NY * NX,
	};
	struct thaw_water *w = NULL;
	CHECK_OK(thaw_water_create(NULL, &p, &w, &err));
	if (!w)
		return thaw_test_done();
	const struct thaw_water_k *k = &w->work->base;
	double height = NY * DX, rg = k->rho0 * w->params.gravity;

	/* Layer j at depth d is denser by (1 + rho0 g d / B)^(1/7). */
	float *pos = calloc(3 * (size_t)p.capacity, sizeof(float));
	double y = 0.0;
	uint32_t n = 0;
	for (int j = 0; j < NY; j++) {
		double depth = height - (j + 0.5) * DX;
		/* DFSPH's water is incompressible: it starts on the lattice */
		double dy = dfsph ? DX : DX / pow(1.0 + rg * depth / k->eos_b, 1.0 / 7.0);
		for (int z = 0; z < NX; z++)
			for (int x = 0; x < NX; x++) {
				pos[3 * n] = (float)((x + 0.5) * DX);
				pos[3 * n + 1] = (float)(y + 0.5 * dy);
				pos[3 * n + 2] = (float)((z + 0.5) * DX);
				n++;
			}
		y += dy;
	}
	CHECK_OK(thaw_water_add(w, n, pos, NULL, NULL, &err));
	free(pos);

	double sum[NY] = {0}, t = 0.0;
	long steps = 0, iters = 0, iters_v = 0;
	int samples = 0;
	while (t < SETTLE + AVERAGE) {
		struct thaw_water_stats st;
		CHECK_OK(thaw_water_step_ref(NULL, w, 0.002f, &st, &err));
		t += st.sph_time;
		steps += st.substeps;
		iters += st.iterations;
		iters_v += st.iterations_v;
		if (t < SETTLE)
			continue;
		samples++;
		for (int j = 0; j < NY; j++) {
			thaw_f3 probe = thaw_f3_make((float)(NX * DX / 2), (float)((j + 0.5) * DX),
						     (float)(NX * DX / 2));
			double sw = 0.0, sp = 0.0;
			for (uint32_t q = 0; q < w->count; q++) {
				thaw_f3 d = thaw_f3_sub(probe, thaw_f3_load(w->pos, q));
				float r2 = thaw_f3_dot(d, d);
				if (r2 >= k->radius2)
					continue;
				double wt = thaw_water_w(k, r2);
				sw += wt;
				sp += wt * thaw_water_pressure(w, q);
			}
			sum[j] += sw > 0.0 ? sp / sw : 0.0;
		}
	}
	/* Probes within R of the surface see a kernel cut by the air. */
	double worst = 0.0;
	for (int j = 0; j < NY; j++) {
		double py = (j + 0.5) * DX, pm = sum[j] / samples, pe = rg * (height - py);
		double e = (pm - pe) / (rg * height);
		int used = py <= height - w->radius;
		fprintf(stderr, "y %.4f m  p %7.2f Pa  rho g depth %7.2f Pa  error %+.2f %%%s\n",
			py, pm, pe, 100.0 * e, used ? "" : "  (near the surface, not checked)");
		if (used) {
			CHECK(fabs(e) <= (dfsph ? DFSPH_WORST_HI : PRESSURE_WORST_HI));
			worst = fmax(worst, fabs(e));
		}
	}
	fprintf(stderr,
		"worst %.2f %% of rho g H over %d samples; %ld steps (%.3g s each), %.2f + %.2f "
		"iterations a step\n",
		100.0 * worst, samples, steps, t / (double)steps, (double)iters / (double)steps,
		(double)iters_v / (double)steps);
	CHECK(worst >= (dfsph ? DFSPH_WORST_LO : PRESSURE_WORST_LO));
	thaw_water_free(w);
	return thaw_test_done();
}
