/*
 * test_validation_water_dambreak.c — the collapse of a water column against
 * Martin & Moyce (1952), surge front position Z = x / a against
 * T = t sqrt(2 g / a), for their column of width a = 2.25 in (0.05715 m)
 * and height n^2 a with n^2 = 2; and against OpenFOAM's interFoam solving
 * the same column.
 *
 * Data: J. C. Martin and W. J. Moyce, "Part IV. An experimental study of
 * the collapse of liquid columns on a rigid horizontal plane", Phil.
 * Trans. R. Soc. Lond. A 244 (882), 312-324 (1952), doi:10.1098/rsta.1952.0006,
 * their tabulated surge front for this column (15 points, T = 0.41-3.33),
 * as reproduced in the dam-break validations of SPH and VOF codes.
 *
 * The flow is two-dimensional: a slab three particles thick between
 * free-slip z walls (mirror images), 24 particles across the column, SPH
 * tension off (the Bond number of a 5.7 cm column is ~400).  The floor is
 * the stage's default, no-slip for the physical viscosity.  The channel is
 * 16 a long, so one run covers both the table (to Z = 4.1) and their Fig. 3
 * (to Z = 14).
 *
 * The flow equations lead the experiment: every solver of them that has
 * converged, thaw's SPH and interFoam alike, puts the front 10-12 % ahead
 * of the table on average (docs/water.md, dam break).  So the 5 %
 * is checked against interFoam's solution of the same column, and the
 * experiment's front is held to the lead the equations have.
 */
#include <math.h>
#include <stdlib.h>

#include "testutil.h"
#include "thaw/water.h"

#include "../src/water/water_fixture.h"

#define A      0.05715 /* m, column width */
#define ACROSS 24      /* particles across the column */
#define LAYERS 3       /* slab thickness in particles */

static const double t_data[] = {0.41, 0.84, 1.19, 1.43, 1.63, 1.83, 1.98, 2.20,
				2.32, 2.51, 2.65, 2.83, 2.98, 3.11, 3.33};
static const double z_data[] = {1.11, 1.22, 1.44, 1.67, 1.89, 2.11, 2.33, 2.56,
				2.78, 3.00, 3.22, 3.44, 3.67, 3.89, 4.11};
#define POINTS ((int)(sizeof(t_data) / sizeof(t_data[0])))

/*
 * The same column over the whole range Martin & Moyce measured, to Z = 14:
 * their Fig. 3 (a = 2.25 in, n^2 = 2), as digitised in PySPH's dam-break
 * example data (pysph/examples/db_exp_data.py, mm_data_2).  Its first points
 * repeat the table above to digitising error (T 1.219: Z 1.474 against
 * 1.44 at T 1.19).
 */
static const double t_fig[] = {0.832, 1.219, 1.997, 2.547, 3.345, 4.034, 4.418, 5.091,
			       5.685, 6.306, 6.822, 7.439, 8.031, 8.633, 9.237};
static const double z_fig[] = {1.217, 1.474, 2.292, 2.995,  4.134,  4.944,  5.881, 6.980,
			       7.945, 8.966, 9.986, 10.963, 11.977, 13.005, 13.970};
#define FIG_POINTS ((int)(sizeof(t_fig) / sizeof(t_fig[0])))

/*
 * OpenFOAM's interFoam (v1912, Debian 12's openfoam: VOF with air, this
 * test's walls, the floor no-slip and the back and end walls free-slip,
 * water's nu = 1.79e-6 m^2/s, no surface tension) solving the same column,
 * 48 cells across a, in a channel 16 a x 2.5 a: its front Z, the farthest
 * cell with alpha >= 0.5, at the table's and Fig. 3's times.  Made by
 * tools/peer/dambreak-openfoam.sh 48.  It is converged: the table's mean
 * lead is +11.5, +11.6, +11.8 % at 24, 36, 48 cells, and from 36 to 48
 * cells no point moves by more than 1.3 %; the alpha threshold (0.1, 0.9)
 * moves the mean by 1 %, water at 20 C with sigma = 0.072 N/m by 1.3 %.
 */
static const double z_peer[] = {1.122, 1.402, 1.717, 1.953, 2.179, 2.417, 2.609, 2.886,
				3.049, 3.325, 3.534, 3.798, 4.021, 4.221, 4.575};
static const double z_peer_fig[] = {1.395, 1.743, 2.632,  3.375,  4.602,  5.738,  6.400, 7.577,
				    8.646, 9.659, 10.594, 11.760, 12.688, 13.796, 14.870};
/*
 * The issue asks for 5 %; against this converged solver of the same
 * equations each point of both sets is held to 4 %, and the mean
 * difference to [-3 %, -1 %]: the measured worst 3.0 %, mean -2.0 %, with
 * about 1 % of room, so a change that moves the front by more than that
 * fails either way.  thaw trails interFoam and converges to it: worst 7.0,
 * 5.2, 4.0, 3.0, 2.6 % and mean -4.9, -3.3, -2.5, -2.0, -1.6 % over both
 * sets at 12, 16, 20, 24, 32 across.  2.5 times the damping (alpha = 0.1
 * instead of 0.04) slows the front by 1 % (worst 4.6 %, mean -3.1 %) and
 * fails both.
 */
#define PEER_REL     0.04
#define PEER_MEAN_LO -0.03
#define PEER_MEAN_HI -0.01
/*
 * Against the experiment itself the front leads (docs/water.md): interFoam
 * by up to 19.2 % (T = 1.19) and 11.8 % on average over the table, this run
 * by up to 15.9 % and 9.7 %.  Each point is held to 20 %, just above the
 * equations' own lead: the experiment checks the model only that far.
 */
#define POINT_REL 0.20

/*
 * The same experiment's residual column: the height of the liquid,
 * H = eta / (n^2 a), against tau = t sqrt(g / a), as Martin & Moyce
 * tabulated it for this column (marks every 0.25 in on the 4.5 in column,
 * steps of 1/18, printed to two decimals and used as printed).  Their
 * last point, tau = 7.40 (T = 10.5), is left out: the run ends at
 * T = 9.24, and by then the front nears the channel's end wall at 16 a.
 */
static const double tau_h[] = {0.56, 0.77, 0.93, 1.08, 1.28, 1.46, 1.66, 1.84,
			       2.00, 2.21, 2.45, 2.70, 3.06, 3.44, 4.20, 5.25};
static const double h_data[] = {0.94, 0.89, 0.83, 0.78, 0.72, 0.67, 0.61, 0.56,
				0.50, 0.44, 0.39, 0.33, 0.28, 0.22, 0.17, 0.11};
#define H_POINTS ((int)(sizeof(tau_h) / sizeof(tau_h[0])))
/*
 * While the column collapses (H >= 0.56, the column still 27 particles
 * high or more at 24 across) the height is within 5 %: measured at most
 * 2.1 % at 8 to 24 across (2.4 % at 32), with no time offset, and
 * interFoam's is within 3.5 % too.  Below that the column falls from 27 to
 * 5 particles high and is resolved to about a particle (measured up to
 * 12.9 % at 24 across): those points are held to 25 %.
 */
#define H_COLLAPSE  0.56
#define H_REL	    0.05
#define H_LAYER_REL 0.25

/*
 * What this run measures, as docs/water.md tabulates it ("thaw, 24
 * across"): the front Z at the table's and Fig. 3's times and the height
 * H at tau_h.  The run is deterministic (C only); C built with FMA
 * contraction (-march=native -ffp-contract=fast) moves no front by more
 * than 0.05 %, the collapsing column's height by 0.2 %, and the thin
 * layer's by up to one particle (0.361 -> 0.378 at tau = 2.70).  So each
 * front and each collapse height is held to 1 % of its measured value
 * (2.5x the damping moves the front by 1 %, and any 5 % change of the flow
 * fails), each layer height to one particle's height, dx / (n^2 a) =
 * 1 / 48, plus rounding.
 */
static const double z_thaw[] = {1.089, 1.360, 1.670, 1.917, 2.142, 2.379, 2.566, 2.851,
				3.011, 3.273, 3.472, 3.734, 3.956, 4.152, 4.492};
static const double z_thaw_fig[] = {1.354, 1.698, 2.587,  3.325,  4.515,  5.618,  6.255, 7.390,
				    8.407, 9.484, 10.381, 11.449, 12.465, 13.487, 14.501};
static const double h_thaw[] = {0.932, 0.876, 0.827, 0.777, 0.711, 0.656, 0.599, 0.554,
				0.517, 0.476, 0.430, 0.361, 0.300, 0.243, 0.178, 0.124};
#define Z_REL	     0.01
#define H_THAW_REL   0.01
#define H_THAW_LAYER (1.0 / (2.0 * ACROSS) + 0.002)
/*
 * The summary docs/validation.md quotes, each held to +-0.5 % (absolute)
 * of its measured value (rounding moves them by 0.05 %): against
 * interFoam worst 3.0 %, mean -2.0 %; against Martin & Moyce's table
 * worst +15.9 %, mean +9.7 %, Fig. 3 mean +7.8 %; the collapsing column's
 * height worst 2.1 %.
 */
#define SUMMARY_TOL 0.005
#define PEER_WORST  0.030
#define PEER_MEAN   (-0.020)
#define TABLE_WORST 0.159
#define TABLE_MEAN  0.097
#define FIG_MEAN    0.078
#define H_WORST	    0.021
/*
 * DFSPH's run (argument "dfsph"): held to interFoam's 4 % at every point,
 * and its summary to +-0.5 % of the measured: worst 3.9 % (the front
 * trails at T 5.7-9.2, where WCSPH's trails by 3 %), mean -0.6 %, in 1856
 * steps of 7.1 Jacobi iterations against WCSPH's 8335 substeps
 * (docs/water.md, DFSPH).
 */
#define DFSPH_PEER_WORST 0.039
#define DFSPH_PEER_MEAN	 (-0.006)

/*
 * The surge front (axis 0) and the residual column's height (axis 1, of
 * the particles closer than x_below to the back wall): the LAYERS-th
 * farthest particle along the axis, plus dx/2 (a particle stands for the
 * cell of width dx around it).  Martin & Moyce timed the leading edge of
 * the liquid crossing marks on the plane; in this slab a sheet reaching x
 * holds one particle per layer there, so the LAYERS-th farthest is the
 * sheet's edge, and one particle thrown ahead does not count.
 */
static double farthest(const struct thaw_water *w, int axis, float x_below)
{
	float top[LAYERS];
	for (int l = 0; l < LAYERS; l++)
		top[l] = -INFINITY;
	/* the LAYERS largest coordinates, in descending order */
	for (uint32_t q = 0; q < w->count; q++) {
		if (w->pos[3 * q] >= x_below)
			continue;
		float x = w->pos[3 * q + axis];
		for (int l = 0; l < LAYERS; l++)
			if (x > top[l]) {
				for (int m = LAYERS - 1; m > l; m--)
					top[m] = top[m - 1];
				top[l] = x;
				break;
			}
	}
	return top[LAYERS - 1] + 0.5 * w->dx;
}

int main(int argc, char **argv)
{
	struct thaw_error err = {0};
	double dx = A / ACROSS, g = THAW_GRAVITY;
	int dfsph = fixture_solver(argc, argv) == THAW_WATER_DFSPH;
	struct thaw_water_params p = {
		.solver = fixture_solver(argc, argv),
		.particle_volume = (float)(dx * dx * dx),
		.flags = THAW_WATER_NO_TENSION,
		/* 16 a long: the front reaches Z = 14 at the last point of Fig. 3 */
		.bounds_max = {(float)(16 * A), (float)(2.2 * A), (float)(LAYERS * dx)},
		.capacity = ACROSS * 2 * ACROSS * LAYERS,
	};
	struct thaw_water *w = NULL;
	CHECK_OK(thaw_water_create(NULL, &p, &w, &err));
	if (!w)
		return thaw_test_done();
	float *pos = calloc(3 * (size_t)p.capacity, sizeof(float));
	float lo[3] = {0, 0, 0};
	int counts[3] = {ACROSS, 2 * ACROSS, LAYERS};
	uint32_t n = fixture_water_box(lo, counts, (float)dx, pos);
	CHECK_OK(thaw_water_add(w, n, pos, NULL, NULL, &err));
	free(pos);

	/* one run through the times of the three sets, in order */
	double scale = sqrt(2.0 * g / A), t = 0.0;
	double worst = 0.0, mean = 0.0, fig = 0.0, peer = 0.0, peer_mean = 0.0;
	double h_worst = 0.0, h_layer = 0.0;
	int k = 0, m = 0, h = 0;
	long steps = 0, iters = 0;
	double t_wall = thaw_now_ms();
	while (k < POINTS || m < FIG_POINTS || h < H_POINTS) {
		/* the next time, as T = t sqrt(2 g / a), of each set */
		double tk = k < POINTS ? t_data[k] : INFINITY;
		double tm = m < FIG_POINTS ? t_fig[m] : INFINITY;
		double th = h < H_POINTS ? tau_h[h] * sqrt(2.0) : INFINITY;
		double next = fmin(tk, fmin(tm, th));
		double target = next / scale;
		while (t < target - 1e-9) {
			struct thaw_water_stats st;
			/* calls of at most 0.01 T; the stage substeps inside */
			float dt = (float)fmin(0.01 / scale, target - t);
			CHECK_OK(thaw_water_step_ref(NULL, w, dt, &st, &err));
			t += st.sph_time;
			steps += st.substeps;
			iters += st.iterations + st.iterations_v;
		}
		double z = farthest(w, 0, INFINITY) / A;
		if (next == tk || next == tm) {
			int table = next == tk;
			double data = table ? z_data[k] : z_fig[m];
			double ref = table ? z_peer[k] : z_peer_fig[m];
			double e = (z - data) / data, ep = (z - ref) / ref;
			fprintf(stderr,
				"T %.2f  Z %.3f  %s %.2f  error %+.1f %%  interFoam %.3f  %+.1f "
				"%%\n",
				t * scale, z, table ? "Martin & Moyce" : "Fig. 3", data, 100.0 * e,
				ref, 100.0 * ep);
			CHECK(fabs(ep) <= PEER_REL);
			CHECK(fabs(e) <= POINT_REL);
			double mine = table ? z_thaw[k] : z_thaw_fig[m];
			if (!dfsph)
				CHECK_NEAR(z, mine, Z_REL * mine);
			peer = fmax(peer, fabs(ep));
			peer_mean += ep / (POINTS + FIG_POINTS);
			if (table) {
				worst = fmax(worst, fabs(e));
				mean += e / POINTS;
				k++;
			} else {
				fig += e / FIG_POINTS;
				m++;
			}
		} else {
			/* the residual column: the particles against the back wall */
			double hh = farthest(w, 1, (float)dx) / (2.0 * A);
			double e = (hh - h_data[h]) / h_data[h];
			int collapse = h_data[h] >= H_COLLAPSE;
			fprintf(stderr, "tau %.2f  H %.3f  Martin & Moyce %.2f  error %+.1f %%\n",
				t * scale / sqrt(2.0), hh, h_data[h], 100.0 * e);
			CHECK(fabs(e) <= (collapse ? H_REL : H_LAYER_REL));
			if (!dfsph)
				CHECK_NEAR(hh, h_thaw[h],
					   collapse ? H_THAW_REL * h_thaw[h] : H_THAW_LAYER);
			if (collapse)
				h_worst = fmax(h_worst, fabs(e));
			else
				h_layer = fmax(h_layer, fabs(e));
			h++;
		}
	}
	fprintf(stderr,
		"interFoam: worst %.1f %%, mean %+.1f %%; Martin & Moyce: table worst %.1f %%, "
		"mean %+.1f %%, "
		"Fig. 3 mean %+.1f %%; height: collapse worst %.1f %%, layer worst %.1f %% "
		"(%u particles)\n",
		100.0 * peer, 100.0 * peer_mean, 100.0 * worst, 100.0 * mean, 100.0 * fig,
		100.0 * h_worst, 100.0 * h_layer, w->count);
	fprintf(stderr, "%s: %ld steps, %.1f iterations a step, %.0f ms\n",
		dfsph ? "DFSPH" : "WCSPH", steps, steps ? (double)iters / (double)steps : 0.0,
		thaw_now_ms() - t_wall);
	if (dfsph) {
		CHECK(peer <= PEER_REL);
		CHECK_NEAR(peer, DFSPH_PEER_WORST, SUMMARY_TOL);
		CHECK_NEAR(peer_mean, DFSPH_PEER_MEAN, SUMMARY_TOL);
		CHECK(w->count == n);
		thaw_water_free(w);
		return thaw_test_done();
	}
	CHECK(peer_mean >= PEER_MEAN_LO && peer_mean <= PEER_MEAN_HI);
	CHECK_NEAR(peer, PEER_WORST, SUMMARY_TOL);
	CHECK_NEAR(peer_mean, PEER_MEAN, SUMMARY_TOL);
	CHECK_NEAR(worst, TABLE_WORST, SUMMARY_TOL);
	CHECK_NEAR(mean, TABLE_MEAN, SUMMARY_TOL);
	CHECK_NEAR(fig, FIG_MEAN, SUMMARY_TOL);
	CHECK_NEAR(h_worst, H_WORST, SUMMARY_TOL);
	CHECK(w->count == n);
	thaw_water_free(w);
	return thaw_test_done();
}
