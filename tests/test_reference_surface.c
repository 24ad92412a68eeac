/*
 * Hand-worked references for the ice surface (thesis 3.6, Eq. 3.16-3.19),
 * checked through the public C twin thaw_surface_extract_ref.
 *
 * Every expected number is worked out here from the equations, not by
 * calling the stage's own functions:
 *
 *   Phi(x) = sqrt( sum_j (E_j (1 - r_j/R))^2 )            (3.16)
 *   E_j    = 1 - cbrt(E_ratio) + cbrt(V_j / V_d)           (3.17-3.19)
 *
 * For an isolated particle Phi = E (1 - r/R), so the iso-surface is the
 * sphere r* = R (1 - iso/E).  On the grid lines through the particle's
 * centre Phi is affine in the grid coordinate, so marching cubes' linear
 * interpolation puts those vertices at r* exactly (up to float rounding).
 * Off those lines the interpolation error is bounded below (EDGE_SAG).
 *
 * For a row of particles the crossing on a grid line is the linear
 * interpolation of Phi between the two grid vertices that bracket iso;
 * both values are computed here in double from Eq. 3.16.
 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "soup_util.h"
#include "testutil.h"
#include "thaw/surface.h"

/* The set-up: R = 1.5 h (the default), a threshold low enough that a lone
 * particle has a surface a few grid cells across, and 4 grid cells per
 * voxel (g = h/4), so the sphere is resolved and the crossing of every
 * case below sits more than g inside R (Phi stays affine in r on each
 * bracketing edge: no kink at r = R). */
#define SUPPORT 1.5
#define ISO	0.25
#define CPV	4
#define H	0.01 /* m */
#define PI	3.14159265358979323846

/* Float rounding: Phi at a grid vertex is a float sum of a few terms and a
 * float sqrt (relative error ~6e-7); divided by the slope |dPhi/dr| >=
 * E/R = 0.27/h that moves a crossing by ~3e-6 h (measured <= 3.4e-7 h).
 * The edge-point clamp t >= 1e-4 could add 2.5e-5 h where a crossing sat
 * on a grid vertex; no case below does.  1e-4 h is far below the shift of
 * every mutation listed below (>= 0.02 h in at least one case each). */
#define POS_TOL 1e-4 /* h */

/* A lone particle off the grid lines through its centre: the bracketing
 * edge is at distance >= r* - g from the centre, where r(s) = sqrt(s^2 +
 * c^2) along the edge has r'' = c^2/r^3 <= 1/(r* - g).  Phi = E (1 - r/R)
 * is affine in r, so the interpolated point lies inside the sphere by at
 * most the chord error of r: g^2 / (8 (r* - g)). */
static double edge_sag(double r_star, double g)
{
	return g * g / (8.0 * (r_star - g));
}

/* The triangles are flat: with vertices at most EDGE_SAG inside the
 * sphere and edges at most sqrt(3) g long (a cell's diagonal), a face's
 * points lie at least (sqrt(3) g)^2 / (6 r) further in.  The volume's
 * radius (3V / 4 pi)^(1/3) is therefore within [r* - sag - that, r*]. */
static double face_sag(double r_in, double g)
{
	return 3.0 * g * g / (6.0 * r_in);
}

/* The material, as the voxel stage sets it, and the two reference sizes:
 * E_total = L rho h^3 = 333550 * 917 * 1e-6 = 305.86535 J (Eq. 3.9) and
 * V_d = rho h^3 / rho_water = 917e-6 / 999.84 = 9.1714674e-7 m^3. */
#define LATENT_HEAT 333550.0
#define DENSITY	    917.0
#define E_TOTAL	    305.86535
#define V_D	    9.1714674e-7

struct fixture {
	struct thaw_ice ice;
	int32_t cell[5 * 3 * 3];
	int32_t ijk[3 * 3];
	float latent[3], water[3], temperature[3];
	uint8_t alive[3];
};

/* A lattice of nx x 3 x 3 cells, origin 0, with n particles on the row
 * y = z = 1 at x = 1 .. n. */
static void fixture_init(struct fixture *f, int nx, int n)
{
	memset(f, 0, sizeof(*f));
	struct thaw_ice *ice = &f->ice;
	ice->dims[0] = nx, ice->dims[1] = 3, ice->dims[2] = 3;
	ice->h = (float)H;
	ice->density = (float)DENSITY;
	ice->heat_capacity = 2090.0f;
	ice->latent_heat = (float)LATENT_HEAT;
	ice->cell = f->cell, ice->ijk = f->ijk, ice->latent = f->latent;
	ice->water = f->water, ice->temperature = f->temperature, ice->alive = f->alive;
	for (int i = 0; i < nx * 9; i++)
		f->cell[i] = -1;
	for (int j = 0; j < n; j++) {
		int x = 1 + j;
		f->cell[(1 * 3 + 1) * nx + x] = j;
		f->ijk[3 * j] = x, f->ijk[3 * j + 1] = 1, f->ijk[3 * j + 2] = 1;
		f->alive[j] = 1;
		f->temperature[j] = 273.15f;
	}
	ice->count = ice->alive_count = (uint32_t)n;
}

/* Particle j's state from its latent heat fraction and water fraction. */
static void fixture_set(struct fixture *f, int j, double ratio, double water_frac)
{
	f->latent[j] = (float)(ratio * E_TOTAL);
	f->water[j] = (float)(water_frac * V_D);
}

static float *extract(const struct fixture *f, int use_water, uint32_t *tris)
{
	float *v = NULL;
	struct thaw_error err = {0};
	struct thaw_surface_params p = {.support = (float)SUPPORT,
					.iso = (float)ISO,
					.cells_per_voxel = CPV,
					.use_water = use_water};
	*tris = 0;
	CHECK(thaw_surface_extract_ref(&f->ice, &p, &v, tris, NULL, &err) == THAW_OK);
	CHECK(*tris > 0);
	return v;
}

/* Centre of lattice cell (x, 1, 1), m. */
static void centre(int x, double c[3])
{
	c[0] = (x + 0.5) * H, c[1] = 1.5 * H, c[2] = 1.5 * H;
}

/* The soup's one vertex on the grid line through c along axis a, on the
 * side sign; its signed offset from c in h, or NAN if there is none or
 * there are points at different offsets. */
static double line_vertex(const float *v, uint32_t tris, const double c[3], int a, int sign)
{
	double found = NAN;
	for (size_t i = 0; i < 3 * (size_t)tris; i++) {
		const float *p = v + THAW_VERTEX_FLOATS * i;
		int on = 1;
		for (int b = 0; b < 3; b++)
			if (b != a && fabs(p[b] - c[b]) > 1e-6 * H)
				on = 0;
		double d = (p[a] - c[a]) / H;
		if (!on || d * sign <= 0.0)
			continue;
		if (isnan(found))
			found = d;
		else if (fabs(found - d) > 1e-6)
			return NAN;
	}
	return found;
}

/* Eq. 3.16 in double at a point given in h from the row's first centre. */
static double phi(const double *e, int n, double x, double y, double z)
{
	double sum = 0.0;
	for (int j = 0; j < n; j++) {
		double dx = x - j, r = sqrt(dx * dx + y * y + z * z);
		double q = 1.0 - r / SUPPORT;
		if (q > 0.0)
			sum += (e[j] * q) * (e[j] * q);
	}
	return sqrt(sum);
}

/* The expected crossing on the grid line from point (x, y, z) (in h,
 * row coordinates) along unit axis dir: Phi at the grid vertices k g,
 * k = 0, 1, ..., linearly interpolated between the pair that brackets
 * iso, as marching cubes does.  Offset from the start point in h. */
static double line_crossing(const double *e, int n, const double p0[3], int a, int sign)
{
	double g = 1.0 / CPV;
	for (int k = 0; k < 4 * CPV; k++) {
		double p[3] = {p0[0], p0[1], p0[2]}, q[3] = {p0[0], p0[1], p0[2]};
		p[a] += sign * k * g, q[a] += sign * (k + 1) * g;
		double fa = phi(e, n, p[0], p[1], p[2]), fb = phi(e, n, q[0], q[1], q[2]);
		if (fa >= ISO && fb < ISO)
			return sign * (k + (fa - ISO) / (fa - fb)) * g;
	}
	return NAN;
}

/*
 * One particle, alone.  Hand-worked cases (R = 1.5, iso = 0.25):
 *
 *   E_ratio  V/V_d   E = 1 - cbrt(E_ratio) + cbrt(V/V_d)   r* = R (1 - iso/E)
 *   0        -       1 - 0 = 1                              1.5 * 0.75   = 1.125
 *   0.027    -       1 - 0.3 = 0.7                          1.5 * 9/14   = 0.9642857
 *   0.216    -       1 - 0.6 = 0.4                          1.5 * 0.375  = 0.5625
 *   0.125    0.001   1 - 0.5 + 0.1 = 0.6                    1.5 * 7/12   = 0.875
 *   0        0.008   1 - 0 + 0.2 = 1.2                      1.5 * 19/24  = 1.1875
 *   0.216    0.064   1 - 0.6 + 0.4 = 0.8                    1.5 * 11/16  = 1.03125
 *
 * (the last three with use_water on; a particle that keeps its own melt,
 * V = E_ratio V_d, has E = 1 exactly: the 0.216 / 0.216 row).
 *   0.216    0.216   1 - 0.6 + 0.6 = 1                      1.125
 *
 * Mutations and what they give for the 0.125 / 0.001 case (r* = 0.875):
 * no cbrt on either term: E = 0.876, r* = 1.0719; none on E_s: E = 0.975,
 * r* = 1.1154; none on E_wv: E = 0.501, r* = 0.7515; (E q) unsquared:
 * r* = R (1 - iso^2/E) = 1.3438; R x 0.5: 0.4375; R x 2: 1.75.
 */
struct lone_case {
	double ratio, water;
	int use_water;
	double r_star; /* h, from the table */
};

static const struct lone_case lone_cases[] = {
	{0.0, 0.0, 0, 1.125},	  {0.027, 0.0, 0, 0.96428571}, {0.216, 0.0, 0, 0.5625},
	{0.125, 0.001, 1, 0.875}, {0.0, 0.008, 1, 1.1875},     {0.216, 0.064, 1, 1.03125},
	{0.216, 0.216, 1, 1.125},
};

static void test_lone_particle(void)
{
	const double g = 1.0 / CPV;
	double prev_dry_volume = 1e30;
	for (size_t i = 0; i < sizeof(lone_cases) / sizeof(lone_cases[0]); i++) {
		const struct lone_case *lc = &lone_cases[i];
		/* The table's r* against the formula, in case of a typo. */
		double e = 1.0 - cbrt(lc->ratio) + (lc->use_water ? cbrt(lc->water) : 0.0);
		CHECK_NEAR(lc->r_star, SUPPORT * (1.0 - ISO / e), 1e-7);
		struct fixture f;
		fixture_init(&f, 3, 1);
		fixture_set(&f, 0, lc->ratio, lc->water);
		uint32_t tris = 0;
		float *v = extract(&f, lc->use_water, &tris);
		if (!v)
			continue;
		double c[3];
		centre(1, c);
		/* The six vertices on the grid lines through the centre: exact. */
		double worst_axis = 0.0;
		for (int a = 0; a < 3; a++)
			for (int s = -1; s <= 1; s += 2) {
				double d = line_vertex(v, tris, c, a, s);
				CHECK_NEAR(fabs(d), lc->r_star, POS_TOL);
				if (!(fabs(fabs(d) - lc->r_star) <= worst_axis))
					worst_axis = fabs(fabs(d) - lc->r_star);
			}
		/* Every vertex: on the sphere or at most EDGE_SAG inside it. */
		double sag = edge_sag(lc->r_star, g), rmin = 1e30, rmax = 0.0;
		for (size_t k = 0; k < 3 * (size_t)tris; k++) {
			const float *p = v + THAW_VERTEX_FLOATS * k;
			double r = 0.0;
			for (int a = 0; a < 3; a++)
				r += (p[a] - c[a]) * (p[a] - c[a]);
			r = sqrt(r) / H;
			rmin = r < rmin ? r : rmin;
			rmax = r > rmax ? r : rmax;
		}
		CHECK(rmax <= lc->r_star + POS_TOL);
		CHECK(rmin >= lc->r_star - sag - POS_TOL);
		/* The enclosed volume's radius, between the two sags. */
		double vol = thaw_test_soup_volume(v, tris) / (H * H * H);
		double r_vol = cbrt(3.0 * vol / (4.0 * PI));
		double r_lo = lc->r_star - sag - face_sag(lc->r_star - sag, g);
		CHECK(r_vol <= lc->r_star + POS_TOL);
		CHECK(r_vol >= r_lo);
		/* Dry rows: E_ratio rising shrinks it (0 -> 0.027 -> 0.216). */
		if (!lc->use_water) {
			CHECK(vol < prev_dry_volume);
			prev_dry_volume = vol;
		}
		fprintf(stderr,
			"lone E_ratio %.3f V/V_d %.3f: r* %.6f h, axis error %.2e h, vertices "
			"[%.6f, %.6f] (sag bound %.4f), volume radius %.4f in [%.4f, %.4f], "
			"%u triangles\n",
			lc->ratio, lc->water, lc->r_star, worst_axis, rmin, rmax, sag, r_vol, r_lo,
			lc->r_star, tris);
		free(v);
	}
}

/* The volume's radius follows r*(E) = R (1 - iso/E) as E_ratio changes:
 * from E_ratio 0 (r* 1.125) to 0.216 (E 0.4, r* 0.5625) the radius ratio
 * is 1/2 and the volume ratio 1/8, up to the sags of both. */
static void test_lone_volume_ratio(void)
{
	const double g = 1.0 / CPV;
	double vol[2];
	const double ratio[2] = {0.0, 0.216}, r_star[2] = {1.125, 0.5625};
	for (int i = 0; i < 2; i++) {
		struct fixture f;
		fixture_init(&f, 3, 1);
		fixture_set(&f, 0, ratio[i], 0.0);
		uint32_t tris = 0;
		float *v = extract(&f, 0, &tris);
		vol[i] = v ? thaw_test_soup_volume(v, tris) : 0.0;
		free(v);
	}
	/* Each radius is within [r* - sag_i, r*], so the ratio of radii lies
	 * within [(r1 - sag1) / r0, r1 / (r0 - sag0)]. */
	double s0 = edge_sag(r_star[0], g), s1 = edge_sag(r_star[1], g);
	s0 += face_sag(r_star[0] - s0, g), s1 += face_sag(r_star[1] - s1, g);
	double rr = cbrt(vol[1] / vol[0]);
	CHECK(rr >= (r_star[1] - s1) / r_star[0]);
	CHECK(rr <= r_star[1] / (r_star[0] - s0));
	fprintf(stderr,
		"lone volume ratio E_ratio 0.216 / 0: %.4f (spheres 1/8), "
		"radius ratio %.4f in [%.4f, %.4f]\n",
		vol[1] / vol[0], rr, (r_star[1] - s1) / r_star[0], r_star[1] / (r_star[0] - s0));
}

/*
 * A row of three particles one voxel apart, E_ratio 0, 0.125, 0.027 (E =
 * 1, 0.5, 0.7, dry), or wet (second block).  The crossings on the grid
 * lines along the row beyond its ends, and across it through each centre,
 * against Eq. 3.16 evaluated here.  Two worked by hand, dry row:
 *
 * +x from the last centre (E 0.7), at distance d (grid vertices d = k/4)
 * the others are at d + 1 (E 0.5) and d + 2 (E 1, beyond R for d >= 0):
 *   Phi(0.5)^2  = (0.7 * 2/3)^2 + (0.5 * 0)^2        = 0.217778, Phi 0.466667
 *   Phi(0.75)^2 = (0.7 * 0.5)^2                      = 0.1225,   Phi 0.35
 *   Phi(1.0)^2  = (0.7 / 3)^2                        = 0.054444, Phi 0.233333
 *   crossing between 0.75 and 1: 0.75 + 0.25 (0.35 - 0.25)/(0.35 - 0.233333)
 *                                 = 0.75 + 0.25 * 0.857143 = 0.964286
 * (as for a lone E = 0.7 particle: Phi is affine there.)
 *
 * +y through the middle centre (E 0.5), neighbours at sqrt(1 + d^2):
 *   d = 0.5: (0.5 * 2/3)^2 + 2 (1 - sqrt(1.25)/1.5)^2 ...  see phi().
 */
static void test_row(int wet)
{
	/* dry: E = 1 - cbrt(E_ratio): 1, 1 - 0.5, 1 - 0.3.
	 * wet: E = 1 - cbrt(E_ratio) + cbrt(V/V_d): 1 - 0.4 + 0.2 = 0.8 (0.064,
	 * 0.008), 1 - 0 + 0.1 = 1.1 (0, 0.001), 1 - 0.5 + 0.3 = 0.8 (0.125,
	 * 0.027). */
	static const double dry_ratio[3] = {0.0, 0.125, 0.027}, dry_e[3] = {1.0, 0.5, 0.7};
	static const double wet_ratio[3] = {0.064, 0.0, 0.125},
			    wet_water[3] = {0.008, 0.001, 0.027};
	static const double wet_e[3] = {0.8, 1.1, 0.8};
	const double *e = wet ? wet_e : dry_e;
	struct fixture f;
	fixture_init(&f, 5, 3);
	for (int j = 0; j < 3; j++)
		fixture_set(&f, j, wet ? wet_ratio[j] : dry_ratio[j], wet ? wet_water[j] : 0.0);
	uint32_t tris = 0;
	float *v = extract(&f, wet, &tris);
	if (!v)
		return;
	if (!wet) {
		/* The hand-worked number above. */
		double p[3] = {2.0, 0.0, 0.0};
		CHECK_NEAR(line_crossing(e, 3, p, 0, 1), 0.96428571, 1e-7);
	}
	double worst = 0.0;
	int lines = 0;
	/* Along the row beyond each end. */
	for (int s = -1; s <= 1; s += 2) {
		int j = s < 0 ? 0 : 2;
		double c[3], p[3] = {(double)j, 0.0, 0.0};
		centre(1 + j, c);
		double want = line_crossing(e, 3, p, 0, s);
		double got = line_vertex(v, tris, c, 0, s);
		CHECK_NEAR(got, want, POS_TOL);
		worst = fmax(worst, fabs(got - want)), lines++;
		fprintf(stderr, "row %s, axis x side %+d: expected %+.6f h, got %+.6f h\n",
			wet ? "wet" : "dry", s, want, got);
	}
	/* Across the row through each centre, on y and z, both sides. */
	for (int j = 0; j < 3; j++)
		for (int a = 1; a < 3; a++)
			for (int s = -1; s <= 1; s += 2) {
				double c[3], p[3] = {(double)j, 0.0, 0.0};
				centre(1 + j, c);
				double want = line_crossing(e, 3, p, a, s);
				double got = line_vertex(v, tris, c, a, s);
				CHECK_NEAR(got, want, POS_TOL);
				worst = fmax(worst, fabs(got - want)), lines++;
				if (a == 1 && s == 1)
					fprintf(stderr,
						"row %s, particle %d (E %.2f), +y: expected %.6f "
						"h, "
						"got %.6f h\n",
						wet ? "wet" : "dry", j, e[j], want, got);
			}
	fprintf(stderr, "row %s: %d grid lines, worst |error| %.2e h\n", wet ? "wet" : "dry", lines,
		worst);
	free(v);
}

int main(void)
{
	test_lone_particle();
	test_lone_volume_ratio();
	test_row(0);
	test_row(1);
	return thaw_test_done();
}
