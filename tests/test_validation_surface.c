/*
 * test_validation_surface.c — Eq. 3.3's dA against the smooth surface
 * (thermal.air_area = surface, the default, and faces, the thesis), bodies
 * melting in air against the closed form r(t) = r0 - v t, and the photons a
 * body under a distant source absorbs against its shadow (docs/validation.md,
 * section 11).  Each on the C twin and on OpenCL.
 */
#include <math.h>
#include <stdlib.h>

#include "testutil.h"

#include "../src/thermal/thermal_validate.h"
#include "cltest.h"
#include "shared/thermal.h"
#include "thaw/import.h"
#include "thaw/voxel.h"

/* The smooth area's share the surface form must reach: the worst measured
 * at 16-64 across is 1.3 % (45° cube at 32); the faces form is 46-60 % over. */
#define AREA_TOL   0.02
#define FACES_OVER 0.40
/* The bunny at 64 against its mesh's area, whose five holes the voxel body
 * closes: measured +3.2 % (faces +46 %). */
#define BUNNY_TOL 0.04
/* Photons: the 2 %; the absorbed share equals the lattice body's own
 * shadow to the photon grid's sampling (measured within 8e-4). */
#define SHADOW_TOL  0.02
#define SHADOW_GRID 1e-3
/* Half the volume melted at 16 across, against the closed form (measured
 * sphere -3.77 %, cube at 30° +1.43 %, surface; faces -40 %, -35 %): each
 * held to 1.5 points of the measured, and faces at least 25 % early. */
#define HALF_SPHERE16 (-0.0377)
#define HALF_CUBE16   0.0143
#define HALF_TOL      0.015
#define FACES_EARLY   0.25
/* The last particle gone at 16 across (measured sphere -11.15 %, cube at
 * 30° +0.83 %), held to 1.5 points; the 3 % holds for the turned
 * cubes (at 32: +0.48 % at 30°, -0.31 % at 45°) and is checked on the cube
 * at 30° at 32 across, C path (the paths agree bit for bit, test_thermal_cl).
 * The sphere at 32 across (-5.83 %, -8.29 % before the curvature term) is
 * held to 1.5 points of the measured: the end, below r = 3-4 h, still runs
 * early (docs/validation.md, section 11). */
#define ALL_SPHERE16 (-0.1115)
#define ALL_CUBE16   0.0083
#define ALL_SPHERE32 (-0.0583)
#define ALL_TOL	     0.015
#define MELT_GOAL    0.03
/* The height-function curvature (in 1/h): within 0.005 of 2/R on the
 * sphere with a spread of at most 0.04; on the turned cubes' faces within
 * 0.05 of 0. */
#define CURV_TOL  0.005
#define CURV_SD	  0.04
#define CURV_FLAT 0.05

/* The height-function curvature (thaw_thermal_curvature) over a body's
 * unmelted surface particles, the lattice's own normal from the exposed
 * faces picking the axis: its area-weighted mean and spread where it holds,
 * and the share of the area where it holds. */
static void curvature(struct tv_body b, double want, double tol, double sd_max, double share_min)
{
	struct thaw_ice *ice = tv_body_new(&b);
	struct thaw_thermal_k k = {.inv_e_total = 1.0f, .curvature = 1};
	double sum = 0.0, sum2 = 0.0, valid = 0.0, all = 0.0;
	CHECK(ice != NULL);
	for (int d = 0; d < 3; d++)
		k.dims[d] = ice->dims[d];
	for (uint32_t i = 0; i < ice->count; i++) {
		if (!thaw_thermal_exposed_faces(ice->nbr, i))
			continue;
		float ap[2], m[3] = {0.0f, 0.0f, 0.0f}, kappa = 0.0f;
		int c[3] = {ice->ijk[3 * i], ice->ijk[3 * i + 1], ice->ijk[3 * i + 2]};
		thaw_thermal_surface_area(&k, i, ice->nbr, ice->ijk, ice->cell, ice->alive,
					  ice->latent, ap);
		for (int f = 0; f < 6; f++)
			if (ice->nbr[6 * i + f] < 0)
				m[f / 2] += f % 2 ? 1.0f : -1.0f;
		all += ap[0];
		if (thaw_thermal_curvature(&k, ice->cell, ice->alive, ice->latent, c, m, &kappa)) {
			valid += ap[0];
			sum += ap[0] * kappa;
			sum2 += ap[0] * kappa * kappa;
		}
	}
	double mean = sum / valid, sd = sqrt(sum2 / valid - mean * mean);
	fprintf(stderr,
		"curvature %s %d across at %g°: %.4f (want %.4f), sd %.4f, on %.2f of the area\n",
		b.shape == TV_SPHERE ? "sphere" : "cube", b.across, b.angle, mean, want, sd,
		valid / all);
	CHECK_NEAR(mean, want, tol);
	CHECK(sd <= sd_max);
	CHECK(valid / all >= share_min);
	thaw_ice_free(ice);
}

static void area(struct thaw_cl *cl, struct tv_body b)
{
	struct thaw_error err = {0};
	struct thaw_ice *ice = tv_body_new(&b);
	double surf = 0.0, faces = 0.0;
	CHECK(ice != NULL);
	CHECK(tv_air_area(cl, ice, THAW_AIR_AREA_SURFACE, &surf, &err) == THAW_OK);
	CHECK(tv_air_area(cl, ice, THAW_AIR_AREA_FACES, &faces, &err) == THAW_OK);
	/* the smooth body of the lattice's volume */
	double s =
		tv_body_area(&b) * pow(ice->count * pow(ice->h, 3) / tv_body_volume(&b), 2.0 / 3.0);
	fprintf(stderr, "%s area %s %d across at %g°: surface %+.2f %%, faces %+.2f %%\n",
		cl ? "CL" : "C ", b.shape == TV_SPHERE ? "sphere" : "cube", b.across, b.angle,
		100.0 * (surf / s - 1.0), 100.0 * (faces / s - 1.0));
	CHECK_NEAR(surf / s, 1.0, AREA_TOL);
	if (b.angle != 0.0f || b.shape == TV_SPHERE)
		CHECK(faces / s > 1.0 + FACES_OVER);
	else
		CHECK_NEAR(surf, faces, 1e-6 * faces); /* a box on the axes: its faces */
	thaw_ice_free(ice);
}

static void bunny(struct thaw_cl *cl)
{
	char path[2048];
	snprintf(path, sizeof(path), "%s/models/bun_zipper.ply",
		 getenv("THAW_SOURCE_ROOT") ? getenv("THAW_SOURCE_ROOT") : ".");
	struct thaw_error err = {0};
	struct thaw_mesh *m = NULL;
	struct thaw_ice *ice = NULL;
	if (thaw_import_load(path, &m, &err) != THAW_OK) {
		CHECK(!"bunny loads");
		return;
	}
	CHECK(thaw_voxelize(m, &(struct thaw_voxel_desc){.resolution = 64}, &ice, &err) == THAW_OK);
	double mesh = 0.0;
	for (uint32_t t = 0; t < m->triangle_count; t++) {
		const float *p[3];
		for (int k = 0; k < 3; k++)
			p[k] = m->positions + 3 * m->indices[3 * t + k];
		double u[3], v[3];
		for (int k = 0; k < 3; k++) {
			u[k] = p[1][k] - p[0][k];
			v[k] = p[2][k] - p[0][k];
		}
		double c[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2],
			       u[0] * v[1] - u[1] * v[0]};
		mesh += 0.5 * sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
	}
	double surf = 0.0, faces = 0.0;
	CHECK(tv_air_area(cl, ice, THAW_AIR_AREA_SURFACE, &surf, &err) == THAW_OK);
	CHECK(tv_air_area(cl, ice, THAW_AIR_AREA_FACES, &faces, &err) == THAW_OK);
	fprintf(stderr, "%s area bunny 64: surface %+.2f %%, faces %+.2f %% of the mesh\n",
		cl ? "CL" : "C ", 100.0 * (surf / mesh - 1.0), 100.0 * (faces / mesh - 1.0));
	CHECK_NEAR(surf / mesh, 1.0, BUNNY_TOL);
	CHECK(faces / mesh > 1.0 + FACES_OVER / 2);
	thaw_ice_free(ice);
	thaw_mesh_free(m);
}

static void shadow(struct thaw_cl *cl, struct tv_body b)
{
	struct thaw_error err = {0};
	struct tv_shadow s = {.body = b, .photons = 262144, .steps = 8};
	CHECK(tv_shadow_run(cl, &s, &err) == THAW_OK);
	fprintf(stderr, "%s shadow %s at %g°: absorbed / (shadow x flux) %.4f, lattice %.4f\n",
		cl ? "CL" : "C ", b.shape == TV_SPHERE ? "sphere" : "cube", b.angle, s.ratio,
		s.lattice);
	CHECK_NEAR(s.ratio, 1.0, SHADOW_TOL);
	CHECK_NEAR(s.ratio, s.lattice, SHADOW_GRID);
}

static void melt(struct thaw_cl *cl, struct tv_body b, double half, double all)
{
	struct thaw_error err = {0};
	double got[2], got_all = 0.0;
	for (int f = 0; f < 2; f++) {
		struct tv_melt m = {.body = b,
				    .area = f ? THAW_AIR_AREA_FACES : THAW_AIR_AREA_SURFACE,
				    .t_air = 293.15f,
				    .h_air = 100.0f,
				    .dt = 10.0f};
		CHECK(tv_melt_run(cl, &m, &err) == THAW_OK);
		got[f] = m.t_half / m.t_half_exact - 1.0;
		if (!f)
			got_all = m.t_melt / m.t_exact - 1.0;
		fprintf(stderr,
			"%s melt %s %d across at %g°, %s: half %.0f s (closed %.0f, %+.2f %%), all "
			"%.0f s (closed %.0f, %+.2f %%)\n",
			cl ? "CL" : "C ", b.shape == TV_SPHERE ? "sphere" : "cube", b.across,
			b.angle, f ? "faces" : "surface", m.t_half, m.t_half_exact, 100.0 * got[f],
			m.t_melt, m.t_exact, 100.0 * (m.t_melt / m.t_exact - 1.0));
		CHECK(m.t_melt > 0.0);
	}
	CHECK_NEAR(got[0], half, HALF_TOL);
	CHECK_NEAR(got_all, all, ALL_TOL);
	CHECK(got[1] < -FACES_EARLY);
}

/* thermal.curvature = false: the surface form without the curvature term
 * melts the 16-across sphere's last particle as it did before that term
 * existed (-12.1 %, docs/validation.md section 11), and with it later. */
static void melt_no_curvature(struct thaw_cl *cl)
{
	struct thaw_error err = {0};
	struct tv_melt m = {.body = {TV_SPHERE, 16, 0.0f, 0.1f, 272.15f},
			    .area = THAW_AIR_AREA_SURFACE,
			    .no_curvature = 1,
			    .t_air = 293.15f,
			    .h_air = 100.0f,
			    .dt = 10.0f};
	CHECK(tv_melt_run(cl, &m, &err) == THAW_OK);
	fprintf(stderr, "%s melt sphere 16 across, surface, no curvature: all %+.2f %%\n",
		cl ? "CL" : "C ", 100.0 * (m.t_melt / m.t_exact - 1.0));
	CHECK_NEAR(m.t_melt / m.t_exact - 1.0, -0.121, 0.005);
}

/* The last particle at 32 across: the goal, within 3 % of r0 / v
 * (want 0, tol 0.03), or the measured error held to tol. */
static void melt_goal(struct thaw_cl *cl, struct tv_body b, double want, double tol)
{
	struct thaw_error err = {0};
	struct tv_melt m = {.body = b,
			    .area = THAW_AIR_AREA_SURFACE,
			    .t_air = 293.15f,
			    .h_air = 100.0f,
			    .dt = 10.0f};
	CHECK(tv_melt_run(cl, &m, &err) == THAW_OK);
	fprintf(stderr,
		"%s melt %s %d across at %g°, surface: all %.0f s (closed %.0f, %+.2f %%)\n",
		cl ? "CL" : "C ", b.shape == TV_SPHERE ? "sphere" : "cube", b.across, b.angle,
		m.t_melt, m.t_exact, 100.0 * (m.t_melt / m.t_exact - 1.0));
	CHECK(m.t_melt > 0.0);
	CHECK_NEAR(m.t_melt / m.t_exact - 1.0, want, tol);
}

int main(void)
{
	struct thaw_cl *cl = thaw_test_cl();
	/* 2/R on the sphere (measured 0.1276 and 0.0628 at 32 and 64 across,
	 * spread 0.022 and 0.024, on 60 % and 85 % of the area), 0 on the turned
	 * cubes' faces (0.0042 and 0.0369, spread 0.03 and 0.10, on 49 % and
	 * 54 %), exactly 0 on a box on the axes (on 66 %). */
	curvature((struct tv_body){TV_SPHERE, 32, 0.0f, 0.1f, 260.0f}, 2.0 / 16, CURV_TOL, CURV_SD,
		  0.5);
	curvature((struct tv_body){TV_SPHERE, 64, 0.0f, 0.1f, 260.0f}, 2.0 / 32, CURV_TOL, CURV_SD,
		  0.75);
	curvature((struct tv_body){TV_CUBE, 32, 30.0f, 0.1f, 260.0f}, 0.0, CURV_FLAT, 0.1, 0.4);
	curvature((struct tv_body){TV_CUBE, 32, 45.0f, 0.1f, 260.0f}, 0.0, CURV_FLAT, 0.15, 0.4);
	curvature((struct tv_body){TV_CUBE, 32, 0.0f, 0.1f, 260.0f}, 0.0, 0.0, 0.0, 0.5);
	for (int pass = 0; pass < 2; pass++) {
		struct thaw_cl *c = pass ? cl : NULL;
		if (pass && !c)
			break;
		for (int n = 16; n <= 64; n *= 2) {
			area(c, (struct tv_body){TV_SPHERE, n, 0.0f, 0.1f, 260.0f});
			area(c, (struct tv_body){TV_CUBE, n, 30.0f, 0.1f, 260.0f});
			area(c, (struct tv_body){TV_CUBE, n, 45.0f, 0.1f, 260.0f});
		}
		area(c, (struct tv_body){TV_CUBE, 8, 0.0f, 0.1f, 260.0f});
		bunny(c);
		shadow(c, (struct tv_body){TV_SPHERE, 32, 0.0f, 0.1f, 100.0f});
		shadow(c, (struct tv_body){TV_CUBE, 32, 30.0f, 0.1f, 100.0f});
		shadow(c, (struct tv_body){TV_CUBE, 32, 45.0f, 0.1f, 100.0f});
		melt(c, (struct tv_body){TV_SPHERE, 16, 0.0f, 0.1f, 272.15f}, HALF_SPHERE16,
		     ALL_SPHERE16);
		melt_no_curvature(c);
		melt(c, (struct tv_body){TV_CUBE, 16, 30.0f, 0.1f, 272.15f}, HALF_CUBE16,
		     ALL_CUBE16);
		if (!pass) {
			melt_goal(NULL, (struct tv_body){TV_CUBE, 32, 30.0f, 0.1f, 272.15f}, 0.0,
				  MELT_GOAL);
			melt_goal(NULL, (struct tv_body){TV_SPHERE, 32, 0.0f, 0.1f, 272.15f},
				  ALL_SPHERE32, ALL_TOL);
		}
	}
	thaw_cl_destroy(cl);
	return thaw_test_done();
}
