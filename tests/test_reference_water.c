/*
 * test_reference_water.c — the SPH forces of thesis 3.5 (Eqs. 3.13, 3.14)
 * against values derived by hand from docs/water.md, *SPH*, and against
 * closed-form flows, so that a term of the wrong size or sign fails.
 *
 * a. thaw_water_force on one water particle beside one ice particle, and
 *    on a water pair: pressure, Morris viscosity and Eq. 3.14's pull, each
 *    isolated (v = 0 leaves pressure and tension; rho = rho0 makes Tait's
 *    p = 0; THAW_WATER_NO_TENSION drops Eq. 3.14), then all together.
 * b. The size of the viscosity: a Taylor-Green vortex between free-slip
 *    walls decays as exp(-2 nu k^2 t), nu = viscosity + alpha c R / 20.
 * c. The floor's no-slip term: the image force on one particle above the
 *    floor by hand, and a drop sliding on the floor, whose speed decays at
 *    a rate derived by hand from its resting height.
 *
 * Every expected value is computed here in double from the documented
 * formulas (SI units), never by calling the shared maths it checks.  The
 * only inputs taken from the stage are its float constants struct (to
 * call thaw_water_force with) and a particle's quanta (one V_d).
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"
#include "thaw/water.h"

#include "../src/water/water_fixture.h"
#include "../src/water/water_priv.h"

#define PI	3.14159265358979323846
#define RHO0	999.84	/* kg/m^3, docs/water.md: rho0 */
#define SIGMA	0.0756	/* N/m, sets Eq. 3.14's default k */
#define NU_H2O	1.79e-6 /* m^2/s, the default physical viscosity */
#define ALPHA	0.04	/* the default artificial viscosity */
#define SUPPORT 2.4	/* R / dx, the default */
#define GRAV	9.81	/* m/s^2, the default gravity */

/* Float arithmetic of some 30 operations (1e-7 each), the kernel's
 * normalisation rounded to float, and the particle mass rounded to whole
 * quanta (2^-21): 1e-5 of |a| covers them (measured: 6.3e-7 or less).  A
 * term of the wrong sign, or half or twice its size, misses by 50 % of
 * itself or more. */
#define FORCE_REL 1e-5
/* thaw_water_force is called with a substep of 0.05 s: then v_out - v is
 * 4-40 % of v in the viscous cases, so its float difference keeps 6
 * digits, and no particle moves by more than 4 cm (the walls, where a
 * particle would stop, are 10 cm away). */
#define FORCE_DT 0.05f

/* ---------------------------------------------------------------------
 * The kernel by hand (docs/water.md, SPH, Kernel and Lattice
 * normalisation).  Wendland C2 with support R:
 *   W(r) = 21 / (2 pi R^3) (1 - s)^4 (1 + 4 s) / S_w,     s = r / R,
 *   grad_i W = -g(r) (x_i - x_j),  g(r) = 210 / (pi R^5) (1 - s)^3 / S_g,
 * where S_w is the sum of the continuous W dx^3 over a cubic lattice of
 * spacing dx (so that lattice has rho0 exactly) and S_g the lattice sum of
 * the continuous g y^2 dx^3 (so the discrete gradient of a linear field is
 * exact).  Both depend on R / dx only: 1.017 and 0.985 at 2.4.
 */
struct hand {
	double dx, radius, c, nu, nu_wall, k_water, k_ice, eps2, eta2, eos_b, mass, mass_ice;
	double sw, sg;
};

static void hand_lattice(double support, double *sw, double *sg)
{
	int n = (int)support + 1;
	*sw = *sg = 0.0;
	for (int z = -n; z <= n; z++)
		for (int y = -n; y <= n; y++)
			for (int x = -n; x <= n; x++) {
				double s = sqrt((double)(x * x + y * y + z * z)) / support;
				if (s >= 1.0)
					continue;
				double q = 1.0 - s;
				*sw += 21.0 / (2.0 * PI * pow(support, 3)) * q * q * q * q *
				       (1.0 + 4.0 * s);
				*sg += 210.0 / (PI * pow(support, 5)) * q * q * q * y * y;
			}
}

/* The constants of docs/water.md for particles of edge dx, sound speed c,
 * physical viscosity nu_phys, artificial alpha, ice voxels of edge h:
 *   R = 2.4 dx, nu = nu_phys + alpha c R / 20, nu_wall = nu_phys,
 *   k_water = sigma / (1.5 rho0 dx), k_ice = 2 k_water, eps = dx / 2,
 *   eta^2 = 0.01 (R / 2)^2 (Morris), B = rho0 c^2 / 7,
 *   m = rho0 dx^3 (one V_d), m_ice = rho0 h^3. */
static struct hand hand_make(double dx, double c, double nu_phys, double alpha, double h)
{
	struct hand p;
	p.dx = dx;
	p.radius = SUPPORT * dx;
	p.c = c;
	p.nu = nu_phys + alpha * c * p.radius / 20.0;
	p.nu_wall = nu_phys;
	p.k_water = SIGMA / (1.5 * RHO0 * dx);
	p.k_ice = 2.0 * p.k_water;
	p.eps2 = 0.25 * dx * dx;
	p.eta2 = 0.01 * 0.25 * p.radius * p.radius;
	p.eos_b = RHO0 * c * c / 7.0;
	p.mass = RHO0 * dx * dx * dx;
	p.mass_ice = RHO0 * h * h * h;
	hand_lattice(SUPPORT, &p.sw, &p.sg);
	return p;
}

static double hand_w(const struct hand *p, double r)
{
	double s = r / p->radius, q = 1.0 - s;
	if (s >= 1.0)
		return 0.0;
	return 21.0 / (2.0 * PI * pow(p->radius, 3)) * q * q * q * q * (1.0 + 4.0 * s) / p->sw;
}

static double hand_g(const struct hand *p, double r)
{
	double q = 1.0 - r / p->radius;
	if (q <= 0.0)
		return 0.0;
	return 210.0 / (PI * pow(p->radius, 5)) * q * q * q / p->sg;
}

/* Tait, clamped to rho >= rho0: p = B ((rho / rho0)^7 - 1). */
static double hand_tait(const struct hand *p, double rho)
{
	double x = fmax(rho / RHO0, 1.0);
	return p->eos_b * (pow(x, 7) - 1.0);
}

/* Morris's r^2 / (r^2 + eta^2) */
static double hand_morris(const struct hand *p, double r)
{
	return r * r / (r * r + p->eta2);
}

/* Eq. 3.14's pull per unit length of x_i - x_j: k (1 - r/R)^2 / (r^2 + eps^2) */
static double hand_pull(const struct hand *p, double k, double r)
{
	double q = 1.0 - r / p->radius;
	return k * q * q / (r * r + p->eps2);
}

/* ---------------------------------------------------------------------
 * Calling thaw_water_force on a few particles: the grid by hand (particles
 * in key order, cell_start[c] = how many have a key below c), the density
 * and p / rho^2 given, gravity off, and a substep of FORCE_DT.
 */
struct pt {
	float x[3], v[3];
	float rho, prho2;
};

#define MAX_PTS 2

static const int32_t no_cell[1] = {-1};
static const uint8_t no_alive[1] = {0};

/* Particles in[0..n) into the arrays in cell-key order; cell_start (ncells
 * + 2 entries, allocated) as the sort leaves it; returns the slot of
 * in[which]. */
static int hand_grid(const struct thaw_water_k *k, int n, const struct pt *in, uint32_t vq,
		     int which, float *pos, float *vel, float *rho, float *prho2, uint32_t *pvq,
		     uint32_t **cell_start)
{
	uint32_t key[MAX_PTS];
	int order[MAX_PTS], slot = 0;
	for (int i = 0; i < n; i++) {
		order[i] = i;
		pvq[i] = vq;
		memcpy(pos + 3 * i, in[i].x, sizeof(in[i].x));
		key[i] = thaw_water_key(k, (uint32_t)i, pos, pvq);
	}
	if (n == 2 && key[1] < key[0])
		order[0] = 1, order[1] = 0;
	for (int s = 0; s < n; s++) {
		const struct pt *q = &in[order[s]];
		memcpy(pos + 3 * s, q->x, sizeof(q->x));
		memcpy(vel + 3 * s, q->v, sizeof(q->v));
		rho[s] = q->rho;
		prho2[s] = q->prho2;
		if (order[s] == which)
			slot = s;
	}
	*cell_start = calloc((size_t)k->nbuckets + 2, sizeof(uint32_t));
	for (uint32_t c = 0; c <= k->nbuckets + 1; c++)
		for (int i = 0; i < n; i++)
			(*cell_start)[c] += key[i] < c;
	return slot;
}

static void force_on(const struct thaw_water_k *base, int flags, const struct thaw_ice *ice, int n,
		     const struct pt *in, uint32_t vq, int which, double acc[3])
{
	struct thaw_water_k k = *base;
	k.dt = FORCE_DT;
	k.gravity = 0.0f;
	k.v_cap = 1e6f;
	k.flags |= flags;
	float pos[3 * MAX_PTS], vel[3 * MAX_PTS], rho[MAX_PTS], prho2[MAX_PTS];
	float pos_out[3 * MAX_PTS], vel_out[3 * MAX_PTS];
	uint32_t pvq[MAX_PTS], *cell_start;
	int slot = hand_grid(&k, n, in, vq, which, pos, vel, rho, prho2, pvq, &cell_start);
	thaw_water_force(&k, (uint32_t)slot, pos, vel, pvq, rho, prho2, cell_start,
			 ice ? ice->cell : no_cell, ice ? ice->alive : no_alive, pos_out, vel_out);
	for (int a = 0; a < 3; a++)
		acc[a] = ((double)vel_out[3 * slot + a] - vel[3 * slot + a]) / FORCE_DT;
	free(cell_start);
}

/* thaw_water_density of in[which]. */
static double density_of(const struct thaw_water_k *k, const struct thaw_ice *ice, int n,
			 const struct pt *in, uint32_t vq, int which)
{
	float pos[3 * MAX_PTS], vel[3 * MAX_PTS], rho[MAX_PTS], prho2[MAX_PTS];
	uint32_t pvq[MAX_PTS], *cell_start;
	int slot = hand_grid(k, n, in, vq, which, pos, vel, rho, prho2, pvq, &cell_start);
	thaw_water_density(k, (uint32_t)slot, pos, pvq, cell_start, ice ? ice->cell : no_cell,
			   ice ? ice->alive : no_alive, rho, prho2);
	free(cell_start);
	return rho[slot];
}

static double norm3(const double v[3])
{
	return sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

static void check_acc(const char *what, const double got[3], const double want[3])
{
	double tol = FORCE_REL * norm3(want);
	fprintf(stderr, "%-34s want (%+.6e %+.6e %+.6e) m/s^2\n%-34s got  (%+.6e %+.6e %+.6e)\n",
		what, want[0], want[1], want[2], "", got[0], got[1], got[2]);
	CHECK(norm3(want) > 0.0);
	double worst = 0.0;
	for (int a = 0; a < 3; a++) {
		CHECK_NEAR(got[a], want[a], tol);
		worst = fmax(worst, fabs(got[a] - want[a]));
	}
	fprintf(stderr, "%-34s error %.1e of |a|\n", "", worst / norm3(want));
}

/* ---------------------------------------------------------------------
 * a. One water particle i beside one ice particle, and a water pair.
 *
 * 1 mm particles and 1 mm ice voxels, c = 2 m/s, default viscosity:
 * nu = 1.79e-6 + 0.04 * 2 * 2.4e-3 / 20 = 1.1390e-5 m^2/s.  The one ice
 * voxel fills [0, h]^3, so its centre is (h/2, h/2, h/2); the walls are
 * 10 cm away, beyond R (no images), and gravity is switched off in the
 * call.  With d = x_i - x_j and r = |d| (dx < r < R, so no contact force:
 * r0 is (h + dx)/2 = dx to an ice centre, 0.7 dx between particles), Eqs.
 * 3.13-3.14 as docs/water.md states them give
 *
 *   pressure  a = m_j (p_i / rho_i^2 + p_j / rho_j^2) g(r) d,
 *             ice mirrors p_i: p_j / rho_j^2 = p_i / rho_i^2;
 *   viscosity a = -m_j nu (1/rho_i + 1/rho_j) g(r) r^2/(r^2 + eta^2) v_ij,
 *             the ice at rest, rho_j = rho0;
 *   Eq. 3.14  a = -k (1 - r/R)^2 d / (r^2 + eps^2), k_ice or k_water.
 *
 * Numbers (printed by the test): beside the ice r = 1.543 dx, g(r) =
 * 3.883e13 m^-5; at rho_i = 1.02 rho0 (p_i = 84.95 Pa) the pressure term
 * is 9.79 m/s^2, the pull 7.55 m/s^2, the viscosity 0.879 /s times v.
 * For the pair r = 1.049 dx, g(r) = 1.521e14 m^-5: 19.5 m/s^2 of
 * pressure (rho_j = 1.01 rho0), 12.4 m/s^2 of pull, 8.0 /s times v_ij.
 */
#define A_DX	 1e-3
#define A_C	 2.0
#define A_RHO_I	 1.02 /* rho_i / rho0: p_i > 0 */
#define A_RHO_J	 1.01
#define A_RHO_LO 0.99 /* below rho0: Tait's clamp gives p = 0 */

static void test_pair_forces(void)
{
	struct thaw_error err = {0};
	float h = (float)A_DX;
	struct thaw_ice *ice = fixture_block(1, 1, 1, 0, h, 263.15f);
	struct thaw_water *w = NULL;
	struct thaw_water_params par = {
		.particle_volume = h * h * h,
		.sound_speed = (float)A_C,
		.bounds_min = {-0.1f, -0.1f, -0.1f},
		.bounds_max = {0.1f, 0.1f, 0.1f},
	};
	CHECK_OK(thaw_water_create(ice, &par, &w, &err));
	if (!w || !ice) {
		thaw_water_free(w);
		fixture_ice_free(ice);
		return;
	}
	const struct thaw_water_k *k = &w->work->base;
	struct hand p = hand_make(A_DX, A_C, NU_H2O, ALPHA, A_DX);
	uint32_t vq = (uint32_t)w->nd; /* one V_d */
	fprintf(stderr, "lattice sums S_w %.5f, S_g %.5f; nu %.5e m^2/s\n", p.sw, p.sg, p.nu);

	/* the Tait pressure at 1.02 rho0, and the clamp below rho0 */
	double rho_i = A_RHO_I * RHO0, p_i = hand_tait(&p, rho_i);
	fprintf(stderr, "Tait at %.2f rho0: %.4f Pa\n", A_RHO_I, p_i);
	CHECK_NEAR(thaw_water_eos(k, (float)rho_i), p_i, FORCE_REL * p_i);
	CHECK(thaw_water_eos(k, (float)(A_RHO_LO * RHO0)) == 0.0f);

	/* --- water i beside the ice particle --- */
	double ci[3] = {0.5 * A_DX, 0.5 * A_DX, 0.5 * A_DX};
	const double off[3] = {0.6, 0.9, 1.1}; /* d / dx: r = 1.543 dx */
	struct pt a = {{0}, {0}, 0.0f, 0.0f};
	double d[3];
	for (int c = 0; c < 3; c++) {
		a.x[c] = (float)(ci[c] + off[c] * A_DX);
		d[c] = (double)a.x[c] - ci[c];
	}
	double r = norm3(d), g = hand_g(&p, r);
	fprintf(stderr, "water-ice: r = %.4f dx, g(r) = %.5e m^-5\n", r / A_DX, g);

	/* density: i's own W(0) and the ice's W(r) */
	double dens = density_of(k, ice, 1, &a, vq, 0);
	double want_rho = p.mass * hand_w(&p, 0.0) + p.mass_ice * hand_w(&p, r);
	fprintf(stderr, "density beside the ice: want %.6f, got %.6f kg/m^3\n", want_rho, dens);
	CHECK_NEAR(dens, want_rho, FORCE_REL * want_rho);

	double got[3], want[3];
	const float v_i[3] = {0.3f, -0.2f, 0.5f};
	/* pressure alone: v = 0, Eq. 3.14 off */
	a.rho = (float)rho_i;
	a.prho2 = (float)(p_i / (rho_i * rho_i));
	force_on(k, THAW_WATER_NO_TENSION, ice, 1, &a, vq, 0, got);
	for (int c = 0; c < 3; c++)
		want[c] = p.mass_ice * 2.0 * p_i / (rho_i * rho_i) * g * d[c];
	check_acc("water-ice pressure", got, want);
	/* Eq. 3.14 alone: p = 0 at rho0, v = 0 */
	a.rho = (float)RHO0;
	a.prho2 = 0.0f;
	force_on(k, 0, ice, 1, &a, vq, 0, got);
	for (int c = 0; c < 3; c++)
		want[c] = -hand_pull(&p, p.k_ice, r) * d[c];
	check_acc("water-ice Eq. 3.14", got, want);
	/* viscosity alone: p = 0, Eq. 3.14 off, the ice at rest */
	memcpy(a.v, v_i, sizeof(v_i));
	force_on(k, THAW_WATER_NO_TENSION, ice, 1, &a, vq, 0, got);
	double visc = p.mass_ice * p.nu * (1.0 / RHO0 + 1.0 / RHO0) * g * hand_morris(&p, r);
	for (int c = 0; c < 3; c++)
		want[c] = -visc * v_i[c];
	check_acc("water-ice viscosity", got, want);
	/* all three at once: the sum */
	a.rho = (float)rho_i;
	a.prho2 = (float)(p_i / (rho_i * rho_i));
	force_on(k, 0, ice, 1, &a, vq, 0, got);
	visc = p.mass_ice * p.nu * (1.0 / rho_i + 1.0 / RHO0) * g * hand_morris(&p, r);
	for (int c = 0; c < 3; c++)
		want[c] = p.mass_ice * 2.0 * p_i / (rho_i * rho_i) * g * d[c] -
			  hand_pull(&p, p.k_ice, r) * d[c] - visc * v_i[c];
	check_acc("water-ice, all three", got, want);

	/* --- a water pair, 6 mm from the ice and the walls --- */
	struct pt b[2] = {{{0}, {0}, 0.0f, 0.0f}, {{0}, {0}, 0.0f, 0.0f}};
	const double off2[3] = {0.5, -0.7, 0.6}; /* r = 1.049 dx */
	for (int c = 0; c < 3; c++) {
		b[0].x[c] = (float)(6.0 * A_DX + off2[c] * A_DX);
		b[1].x[c] = (float)(6.0 * A_DX);
		d[c] = (double)b[0].x[c] - b[1].x[c];
	}
	r = norm3(d);
	g = hand_g(&p, r);
	fprintf(stderr, "water pair: r = %.4f dx, g(r) = %.5e m^-5\n", r / A_DX, g);
	dens = density_of(k, ice, 2, b, vq, 0);
	want_rho = p.mass * (hand_w(&p, 0.0) + hand_w(&p, r));
	fprintf(stderr, "density of a pair: want %.6f, got %.6f kg/m^3\n", want_rho, dens);
	CHECK_NEAR(dens, want_rho, FORCE_REL * want_rho);
	double rho_j = A_RHO_J * RHO0, p_j = hand_tait(&p, rho_j);
	double pij = p_i / (rho_i * rho_i) + p_j / (rho_j * rho_j);
	const float v_j[3] = {-0.4f, 0.1f, 0.2f};
	/* pressure alone, on i and on j (equal and opposite) */
	b[0].rho = (float)rho_i;
	b[0].prho2 = (float)(p_i / (rho_i * rho_i));
	b[1].rho = (float)rho_j;
	b[1].prho2 = (float)(p_j / (rho_j * rho_j));
	force_on(k, THAW_WATER_NO_TENSION, ice, 2, b, vq, 0, got);
	for (int c = 0; c < 3; c++)
		want[c] = p.mass * pij * g * d[c];
	check_acc("water-water pressure on i", got, want);
	force_on(k, THAW_WATER_NO_TENSION, ice, 2, b, vq, 1, got);
	for (int c = 0; c < 3; c++)
		want[c] = -p.mass * pij * g * d[c];
	check_acc("water-water pressure on j", got, want);
	/* Eq. 3.14 alone: rho0 and below (p = 0), at rest */
	b[0].rho = (float)RHO0;
	b[1].rho = (float)(A_RHO_LO * RHO0);
	b[0].prho2 = b[1].prho2 = 0.0f;
	force_on(k, 0, ice, 2, b, vq, 0, got);
	for (int c = 0; c < 3; c++)
		want[c] = -hand_pull(&p, p.k_water, r) * d[c];
	check_acc("water-water Eq. 3.14", got, want);
	/* viscosity alone */
	memcpy(b[0].v, v_i, sizeof(v_i));
	memcpy(b[1].v, v_j, sizeof(v_j));
	force_on(k, THAW_WATER_NO_TENSION, ice, 2, b, vq, 0, got);
	visc = p.mass * p.nu * (1.0 / RHO0 + 1.0 / (A_RHO_LO * RHO0)) * g * hand_morris(&p, r);
	for (int c = 0; c < 3; c++)
		want[c] = -visc * ((double)v_i[c] - v_j[c]);
	check_acc("water-water viscosity", got, want);
	/* all three */
	b[0].rho = (float)rho_i;
	b[0].prho2 = (float)(p_i / (rho_i * rho_i));
	b[1].rho = (float)rho_j;
	b[1].prho2 = (float)(p_j / (rho_j * rho_j));
	force_on(k, 0, ice, 2, b, vq, 0, got);
	visc = p.mass * p.nu * (1.0 / rho_i + 1.0 / rho_j) * g * hand_morris(&p, r);
	for (int c = 0; c < 3; c++)
		want[c] = p.mass * pij * g * d[c] - hand_pull(&p, p.k_water, r) * d[c] -
			  visc * ((double)v_i[c] - v_j[c]);
	check_acc("water-water, all three", got, want);

	thaw_water_free(w);
	fixture_ice_free(ice);
}

/* ---------------------------------------------------------------------
 * c. The floor, by hand.  A particle at height y above the floor (the
 * other walls and the ice beyond R) has one neighbour: its own mirror
 * image in the floor, at d = x_i - x_image = (0, 2y, 0), r = 2y < R.  The
 * image carries i's pressure, the mirrored normal velocity for the whole
 * nu (free slip), and, for the physical nu_wall only, the opposite
 * tangential velocity (no slip, Morris et al. 1997): docs/water.md, Walls.
 * With m_j = m, rho_j = rho_i, j = i:
 *
 *   pressure   a_y = m (2 p_i / rho_i^2) g(2y) 2y,
 *   normal     a_y = -m nu (2 / rho_i) g f 2 v_y         (v_i - v_mirror),
 *   tangential a_x = -m nu_wall (2 / rho_i) g f 2 v_x    (v_i - (-v_x)),
 *
 * f = Morris's r^2 / (r^2 + eta^2) at r = 2y; a_z like a_x.  y = 0.8 dx is
 * above the contact distance dx/2, so no contact force.
 */
#define C_Y 0.8 /* height / dx */

static void test_floor_image(void)
{
	struct thaw_error err = {0};
	float h = (float)A_DX;
	struct thaw_water *w = NULL;
	struct thaw_water_params par = {
		.particle_volume = h * h * h,
		.sound_speed = (float)A_C,
		.bounds_min = {-0.1f, -0.1f, -0.1f},
		.bounds_max = {0.1f, 0.1f, 0.1f},
	};
	CHECK_OK(thaw_water_create(NULL, &par, &w, &err));
	if (!w)
		return;
	const struct thaw_water_k *k = &w->work->base;
	struct hand p = hand_make(A_DX, A_C, NU_H2O, ALPHA, A_DX);
	uint32_t vq = (uint32_t)w->nd;
	struct pt a = {{-0.05f, (float)(-0.1 + C_Y * A_DX), -0.05f}, {0}, 0.0f, 0.0f};
	double y = (double)a.x[1] - (-0.1f), r = 2.0 * y, g = hand_g(&p, r);
	double f = hand_morris(&p, r);
	/* its density: itself and its image */
	double rho_self = p.mass * (hand_w(&p, 0.0) + hand_w(&p, r));
	double dens = density_of(k, NULL, 1, &a, vq, 0);
	fprintf(stderr, "floor: y = %.4f dx, density want %.6f got %.6f kg/m^3\n", y / A_DX,
		rho_self, dens);
	CHECK_NEAR(dens, rho_self, FORCE_REL * rho_self);

	double got[3], want[3];
	/* sliding: the no-slip term alone (rho < rho0: p = 0) */
	a.rho = (float)rho_self;
	a.v[0] = 0.3f;
	a.v[2] = -0.2f;
	force_on(k, 0, NULL, 1, &a, vq, 0, got);
	double slip = p.mass * p.nu_wall * (2.0 / rho_self) * g * f * 2.0;
	want[0] = -slip * a.v[0];
	want[1] = 0.0;
	want[2] = -slip * a.v[2];
	fprintf(stderr, "floor: no-slip rate %.5f /s\n", slip);
	check_acc("floor no-slip (sliding)", got, want);
	/* moving up: the free-slip image with the whole nu */
	a.v[0] = a.v[2] = 0.0f;
	a.v[1] = 0.2f;
	force_on(k, 0, NULL, 1, &a, vq, 0, got);
	want[0] = want[2] = 0.0;
	want[1] = -p.mass * p.nu * (2.0 / rho_self) * g * f * 2.0 * a.v[1];
	check_acc("floor image, normal viscosity", got, want);
	/* pressure: given rho_i = 1.02 rho0, at rest */
	double rho_i = A_RHO_I * RHO0, p_i = hand_tait(&p, rho_i);
	a.v[1] = 0.0f;
	a.rho = (float)rho_i;
	a.prho2 = (float)(p_i / (rho_i * rho_i));
	force_on(k, 0, NULL, 1, &a, vq, 0, got);
	want[1] = p.mass * 2.0 * p_i / (rho_i * rho_i) * g * r;
	check_acc("floor image, pressure", got, want);
	/* all at once */
	a.v[0] = 0.3f, a.v[1] = 0.2f, a.v[2] = -0.2f;
	force_on(k, 0, NULL, 1, &a, vq, 0, got);
	double mn = p.mass * (2.0 / rho_i) * g * f * 2.0;
	want[0] = -mn * p.nu_wall * a.v[0];
	want[1] = p.mass * 2.0 * p_i / (rho_i * rho_i) * g * r - mn * p.nu * a.v[1];
	want[2] = -mn * p.nu_wall * a.v[2];
	check_acc("floor image, all", got, want);
	thaw_water_free(w);
}

/*
 * c, in motion.  A lone 1 mm drop slides on the floor under gravity (c = 1
 * m/s).  Alone it has rho = m (W(0) + W(2y)) ~ 0.35 rho0 < rho0, so no
 * pressure: the wall's contact force a (1 - y/r0)^2, a = c^2 / (10 r0),
 * r0 = dx/2, holds its weight, at
 *
 *   y = r0 (1 - sqrt(g / a)) = 0.3893 dx,
 *
 * and the only horizontal force is the no-slip term above: du/dt = -beta u,
 *
 *   beta = 4 nu_wall g(2y) f(2y) / (W(0) + W(2y))   (m / rho = 1 / sum W),
 *
 * so u = u0 exp(-beta t) (symplectic Euler: (1 - beta dt)^n, 1e-4 off).
 */
#define SLIDE_DX    1e-3
#define SLIDE_C	    1.0
#define SLIDE_U0    0.1 /* m/s */
#define SLIDE_T	    0.2 /* s */
#define SLIDE_CALLS 20
/* The height: float rounding of a (1 - y/r0)^2 = g; 1e-4 dx. */
#define SLIDE_Y_TOL 1e-4
/* The rate: the height's error moves beta by < 1e-4; Euler's 1e-4; the
 * drop's horizontal speed in float over 833 substeps, < 1e-4.  1e-3
 * (measured +2.3e-4); half or twice the no-slip term misses by 50 %. */
#define SLIDE_RATE_REL 1e-3

static void test_floor_slide(void)
{
	struct thaw_error err = {0};
	float dx = (float)SLIDE_DX;
	struct thaw_water *w = NULL;
	struct thaw_water_params par = {
		.particle_volume = dx * dx * dx,
		.sound_speed = (float)SLIDE_C,
		.bounds_min = {-0.05f, 0.0f, -0.005f},
		.bounds_max = {0.05f, 0.01f, 0.005f},
		.max_substeps = 100000,
		.flags = THAW_WATER_NO_COAST,
	};
	CHECK_OK(thaw_water_create(NULL, &par, &w, &err));
	if (!w)
		return;
	struct hand p = hand_make(SLIDE_DX, SLIDE_C, NU_H2O, ALPHA, SLIDE_DX);
	double r0 = 0.5 * SLIDE_DX, stiff = SLIDE_C * SLIDE_C / (10.0 * r0);
	double y = r0 * (1.0 - sqrt(GRAV / stiff)), r = 2.0 * y;
	double beta = 4.0 * p.nu_wall * hand_g(&p, r) * hand_morris(&p, r) /
		      (hand_w(&p, 0.0) + hand_w(&p, r));
	float pos[3] = {-0.03f, (float)y, 0.0f}, vel[3] = {(float)SLIDE_U0, 0.0f, 0.0f};
	CHECK_OK(thaw_water_add(w, 1, pos, vel, NULL, &err));
	double ysum = 0.0;
	for (int c = 0; c < SLIDE_CALLS; c++) {
		CHECK_OK(thaw_water_step_ref(NULL, w, (float)(SLIDE_T / SLIDE_CALLS), NULL, &err));
		ysum += w->pos[1];
	}
	double ym = ysum / SLIDE_CALLS, u = w->vel[0];
	double rate = log(SLIDE_U0 / u) / SLIDE_T;
	fprintf(stderr,
		"slide: height want %.5f dx, got %.5f dx; u(%.1f s) want %.5f, got %.5f m/s; "
		"rate want %.4f, got %.4f /s\n",
		y / SLIDE_DX, ym / SLIDE_DX, SLIDE_T, SLIDE_U0 * exp(-beta * SLIDE_T), u, beta,
		rate);
	CHECK(w->count == 1);
	CHECK_NEAR(ym / SLIDE_DX, y / SLIDE_DX, SLIDE_Y_TOL);
	CHECK_NEAR(rate, beta, SLIDE_RATE_REL * beta);
	thaw_water_free(w);
}

/* ---------------------------------------------------------------------
 * b. The size of the viscosity: a Taylor-Green vortex in the x-z plane,
 *
 *   u_x = U sin(k x) cos(k z),  u_z = -U cos(k x) sin(k z),  k = pi / L,
 *
 * in a box L x 3 dx x L of free-slip walls (the floor too:
 * THAW_WATER_SLIP_FLOOR), which are its planes of mirror symmetry, so the
 * walls' images continue it.  It solves Navier-Stokes, and decays as
 * exp(-2 nu k^2 t).  At Re = U L / nu < 0.1 and Mach U / c = 1e-3 the flow
 * is Stokes flow, and nu is the whole kinematic viscosity of the Morris
 * term: nu = viscosity + alpha c R / 20 (docs/water.md).
 *
 * On the rest lattice the Morris sum gives the mode exactly the rate
 *   lambda_d = 2 nu dx^3 sum_j g(r_j) f(r_j) (1 - cos(k a_j) cos(k b_j)),
 * (a_j, b_j the x and z offsets of neighbour j), which is 2 nu k^2 times
 * 1 - O((k dx)^2) - O(eta^2 / dx^2): 0.986 here.
 *
 * The 20 x 20 x 3 particles sit on that lattice, with the x and z walls
 * TG_GAP beyond the usual half spacing (L = 20.1 dx).  At exactly dx/2 the
 * first layer sits on the wall's contact distance r0, and the contact's
 * damping of a particle moving into the wall (docs/water.md, Contact
 * repulsion) takes energy from the mode: +9.5 % on lambda_d at c = 2 m/s,
 * U = 1 mm/s, +17 % at U = 0.1 mm/s (one-sided, so not linear in U).  Its
 * first layer then has a density a little below rho0, where Tait gives 0.
 */
#define TG_N	 20 /* particles across x and z */
#define TG_NY	 3  /* layers in y: 3 dx > R, one mirror suffices */
#define TG_DX	 1e-3
#define TG_GAP	 0.05 /* dx, each x and z wall beyond dx/2 from the first layer */
#define TG_U	 1e-3 /* m/s */
#define TG_CALLS 10
/* Measured within 0.2 % of lambda_d (1e-3 and 1e-4 m/s alike); 1 % holds
 * that with room for a different float summation order. */
#define TG_REL_LATTICE 0.01
/* lambda_d is 1.4 % below 2 nu k^2 (above), measured 1.2-1.4 %: 3 %.
 * Half or twice the viscosity misses either bound by 50 % or more; half or
 * twice only the water-water term by 41 % and 77 % (the walls' images keep
 * theirs). */
#define TG_REL 0.03

static double tg_lambda(float viscosity, float alpha, float c, double t_end, double *want,
			double *want_d)
{
	struct thaw_error err = {0};
	double gap = TG_GAP * TG_DX, L = TG_N * TG_DX + 2.0 * gap, kw = PI / L;
	float dx = (float)TG_DX;
	struct thaw_water *w = NULL;
	struct thaw_water_params par = {
		.particle_volume = dx * dx * dx,
		.sound_speed = c,
		.viscosity = viscosity,
		.alpha = alpha,
		.gravity = 1e-6f, /* none to speak of (0 would mean 9.81) */
		.bounds_max = {(float)L, (float)(TG_NY * TG_DX), (float)L},
		.capacity = TG_N * TG_N * TG_NY,
		.max_substeps = 100000,
		.flags = THAW_WATER_NO_TENSION | THAW_WATER_SLIP_FLOOR | THAW_WATER_NO_COAST,
	};
	CHECK_OK(thaw_water_create(NULL, &par, &w, &err));
	if (!w)
		return 0.0;
	struct hand p = hand_make(TG_DX, c, viscosity, alpha, TG_DX);
	*want = 2.0 * p.nu * kw * kw;
	double lat = 0.0;
	for (int z = -3; z <= 3; z++)
		for (int y = -3; y <= 3; y++)
			for (int x = -3; x <= 3; x++) {
				double r = TG_DX * sqrt((double)(x * x + y * y + z * z));
				if (r == 0.0 || r >= p.radius)
					continue;
				lat += hand_g(&p, r) * hand_morris(&p, r) *
				       (1.0 - cos(kw * x * TG_DX) * cos(kw * z * TG_DX));
			}
	*want_d = 2.0 * p.nu * pow(TG_DX, 3) * lat;

	int counts[3] = {TG_N, TG_NY, TG_N};
	uint32_t n = (uint32_t)(TG_N * TG_N * TG_NY);
	float *pos = calloc(3 * (size_t)n, sizeof(float)),
	      *vel = calloc(3 * (size_t)n, sizeof(float));
	fixture_water_box((const float[3]){(float)gap, 0.0f, (float)gap}, counts, dx, pos);
	for (uint32_t i = 0; i < n; i++) {
		double x = pos[3 * i], z = pos[3 * i + 2];
		vel[3 * i] = (float)(TG_U * sin(kw * x) * cos(kw * z));
		vel[3 * i + 2] = (float)(-TG_U * cos(kw * x) * sin(kw * z));
	}
	CHECK_OK(thaw_water_add(w, n, pos, vel, NULL, &err));
	free(pos);
	free(vel);
	/* least squares of ln A against t, A the mode's amplitude (the
	 * projection of the velocities on it at the particles' positions) */
	double st = 0.0, sl = 0.0, stt = 0.0, stl = 0.0, t = 0.0;
	int m = 0;
	for (int call = 0; call <= TG_CALLS; call++) {
		if (call) {
			struct thaw_water_stats stats;
			CHECK_OK(thaw_water_step_ref(NULL, w, (float)(t_end / TG_CALLS), &stats,
						     &err));
			t += stats.sph_time;
		}
		double num = 0.0, den = 0.0;
		for (uint32_t i = 0; i < w->count; i++) {
			double x = w->pos[3 * i], z = w->pos[3 * i + 2];
			double fx = sin(kw * x) * cos(kw * z), fz = -cos(kw * x) * sin(kw * z);
			num += w->vel[3 * i] * fx + w->vel[3 * i + 2] * fz;
			den += fx * fx + fz * fz;
		}
		double la = log(num / den / TG_U);
		st += t, sl += la, stt += t * t, stl += t * la;
		m++;
	}
	thaw_water_free(w);
	return -(m * stl - st * sl) / (m * stt - st * st);
}

static void tg_check(const char *what, float viscosity, float alpha, float c, double t_end)
{
	double want, want_d, got = tg_lambda(viscosity, alpha, c, t_end, &want, &want_d);
	fprintf(stderr,
		"Taylor-Green, %s: lambda = 2 nu k^2 %.4f /s, lattice %.4f, measured %.4f "
		"(%+.2f %%, %+.2f %%)\n",
		what, want, want_d, got, 100.0 * (got / want - 1.0), 100.0 * (got / want_d - 1.0));
	CHECK_NEAR(got, want_d, TG_REL_LATTICE * want_d);
	CHECK_NEAR(got, want, TG_REL * want);
}

static void test_viscous_decay(void)
{
	/* a viscous liquid (1e-3 m^2/s, glycerol's order) at c = 1 m/s:
	 * nu = 1e-3 + 0.04 * 1 * 2.4e-3 / 20 = 1.0048e-3, 99.5 % physical.
	 * Water's own 1.79e-6 m^2/s would take 14 s to decay across 2 cm,
	 * and the Morris term is linear in nu. */
	tg_check("viscosity 1e-3", 1e-3f, (float)ALPHA, 1.0f, 0.03);
	/* water's nu with alpha = 1 at c = 2 m/s: nu = 1.79e-6 + 2.4e-4, the
	 * artificial part 99.3 % of it, acting like a physical one */
	tg_check("water, alpha 1", (float)NU_H2O, 1.0f, 2.0f, 0.05);
}

int main(void)
{
	test_pair_forces();
	test_floor_image();
	test_floor_slide();
	test_viscous_decay();
	return thaw_test_done();
}
