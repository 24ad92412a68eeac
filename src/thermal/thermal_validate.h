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

/*
 * Bodies off the lattice's axes (thermal_validate_body.c): a sphere of
 * `across` particles' diameter, or a cube of `across` particles' edge
 * turned by `angle` degrees about z and then about x (0: on the axes).  A
 * cell is ice when its centre is inside.
 */
enum tv_shape { TV_SPHERE, TV_CUBE };
struct tv_body {
	enum tv_shape shape;
	int across;  /* particles across the diameter or the edge */
	float angle; /* degrees, cube only */
	float size;  /* m: the diameter or the edge */
	float t0;    /* K: every particle's start */
};
struct thaw_ice *tv_body_new(const struct tv_body *b);
/* The smooth body's area and volume (m^2, m^3) and its shadow along -y. */
double tv_body_area(const struct tv_body *b);
double tv_body_volume(const struct tv_body *b);
double tv_body_shadow(const struct tv_body *b);

/* Sum of Eq. 3.3's dA over the ice (m^2), measured as the heat one short
 * step of air alone gives, over h_air (T_air - T) dt. */
enum thaw_status tv_air_area(struct thaw_cl *cl, struct thaw_ice *ice, enum thaw_air_area mode,
			     double *area, struct thaw_error *err);

/*
 * The body melting in air at T_air with uniform h_air (default conduction,
 * no sources), against the closed form of a surface held at 0 °C that
 * recedes at v = h_air (T_air - T_m) / (rho (L + c (T_m - T0))): every face
 * of the cube and the sphere's radius move at v, so r(t) = r0 - v t and
 * the melt time is r0 / v (r0 the radius, or half the edge, of the smooth
 * body of the lattice's volume).  Half the volume is gone at the closed
 * form's (1 - 2^(-1/3)) r0 / v, 90 % at (1 - 10^(-1/3)) r0 / v.
 */
struct tv_melt {
	struct tv_body body;	     /* in */
	enum thaw_air_area area;     /* in */
	int no_curvature;	     /* in: thermal.curvature = false */
	float t_air, h_air, dt;	     /* in: K, W/(m^2 K), s */
	double t_melt, t_exact;	     /* out: s, the last particle gone; closed form */
	double t_half, t_half_exact; /* out: s, half the volume gone */
	double t_90, t_90_exact;     /* out: s, 90 % of the volume gone */
	double area0;		     /* out: initial dA sum over the smooth area */
	double rough_half;	     /* out: exposed faces per smooth area at half the volume */
	double ms;		     /* out: wall time */
	int particles;		     /* out */
};
enum thaw_status tv_melt_run(struct thaw_cl *cl, struct tv_melt *m, struct thaw_error *err);

/*
 * The body under a distant source: a black panel at T_s above it, facing
 * -y, 1.5 times the body's size, `photons` photons a step for `steps`
 * steps.  absorbed / expected, with expected = shadow x flux (the panel's
 * flux sigma T_s^4 over the smooth body's shadow along -y).
 */
struct tv_shadow {
	struct tv_body body; /* in */
	int photons, steps;  /* in */
	double ratio;	     /* out: absorbed / (shadow x flux) */
	double lattice;	     /* out: the lattice body's own shadow over the smooth one's */
};
enum thaw_status tv_shadow_run(struct thaw_cl *cl, struct tv_shadow *s, struct thaw_error *err);

#endif
