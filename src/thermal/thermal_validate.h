/*
 * thermal_validate.h — the closed-form experiments of docs/validation.md,
 * shared by the validation tests (which assert on them) and `thaw bench
 * thermal` (which prints them), so both measure the same thing.  Each runs
 * on the C twin when cl is NULL and on OpenCL otherwise.
 */
#ifndef THAW_THERMAL_VALIDATE_H
#define THAW_THERMAL_VALIDATE_H

#include "thaw/thermal.h"

/*
 * Semi-infinite slab at T0 = -2 °C whose face x = 0 is held at Ts = 0 °C
 * (a layer of particles with 99 % of their latent heat, which stays at
 * 0 °C while it gives heat away), against
 *   T = Ts + (T0 - Ts) erf(x / (2 sqrt(alpha t)))
 * at t = delta^2 / (4 alpha) for delta = 4 mm, with h = delta / per_delta.
 * Water is given ice's k and rho c so only one phase conducts.  The
 * cross-section is width x width particles; errors are on its centre
 * column, relative to |T0 - Ts|.
 */
struct tv_slab {
	enum thaw_conduction model; /* in */
	float radius;		    /* in: r_e / h, 0 = the model's default */
	int per_delta;		    /* in: particles per delta */
	double dt_fraction;	    /* in: dt / stability limit */
	int width;		    /* in: 1 or more */
	double l2, linf;	    /* out: relative errors */
	double ms;		    /* out: wall time of the steps */
	double h, dt, dt_limit;	    /* out: m, s, s */
	int cells, steps, substeps; /* out */
	int held;		    /* out: 1 if the held face kept its latent heat */
	float *profile;		    /* out if not NULL: the centre column's T, K,
				       cells entries from the held face */
};
enum thaw_status tv_slab_run(struct thaw_cl *cl, struct tv_slab *s, struct thaw_error *err);

/*
 * A cube of n^3 particles of edge h at T0 in air at T_air (the run stays
 * below 0 °C), against lumped cooling T_air + (T0 - T_air) exp(-t / tau),
 * tau = rho c V / (h_air A), sampled every `every` steps up to t_end.
 */
struct tv_lumped {
	int n;				      /* in */
	float h, t0, t_air, h_air, dt, t_end; /* in: m, K, K, W/(m^2 K), s, s */
	double worst;			      /* out: max |T_mean - T_exact| / |T_exact - T_air| */
	double biot, tau;		      /* out: h_air (V / A) / k, s */
};
enum thaw_status tv_lumped_run(struct thaw_cl *cl, struct tv_lumped *s, struct thaw_error *err);

/*
 * Ice at 0 °C, n x n columns `depth` deep, under a black rectangle at
 * T_s the size of its top face: the flux q = sigma T_s^4 melts it at
 * v = q / (rho L).  v is measured from the time the first `layers` layers
 * take to go.
 */
struct tv_ablation {
	int n, depth, layers;  /* in */
	float h, t_source, dt; /* in: m, K, s */
	double v, v_exact;     /* out: m/s */
	double t;	       /* out: s to remove the layers */
};
enum thaw_status tv_ablation_run(struct thaw_cl *cl, struct tv_ablation *s, struct thaw_error *err);

/* Step ice by `steps` in calls of `per_call` on either path, timing the
 * stepping alone (ms may be NULL); the device copy is read back into ice. */
enum thaw_status tv_run(struct thaw_cl *cl, struct thaw_ice *ice,
			const struct thaw_thermal_params *p, int steps, int per_call,
			struct thaw_thermal_totals *tot, double *ms, struct thaw_error *err);

/* 1 if every T, E, water of ice and every total is finite. */
int tv_finite(const struct thaw_ice *ice, const struct thaw_thermal_totals *t);

#endif
