/*
 * Voxel stage: exact counts on shapes whose cells are known, parity against
 * winding number on closed meshes, the open bunny (where parity leaks and
 * winding must not), neighbour links and merging.
 *
 *   test_voxel <models dir>
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../src/voxel/voxel_internal.h"
#include "model_fixture.h"
#include "testutil.h"
#include "thaw/import.h"
#include "thaw/voxel.h"

static const double pi = 3.14159265358979323846;

/* Sampling cell centres counts a cell whenever its centre is inside: along
 * the surface about half the cut cells go each way, so the count tracks
 * volume / h^3 to about (surface cells)^(1/2) -- a few tenths of a percent
 * at 32 cells across -- plus the 0.4% the 64 x 32 polyhedron lacks. */
#define SPHERE_COUNT_REL_TOL 0.01
/* Parity and winding see the same closed surface; the winding sum is
 * approximate (below 0.06 in w, see WINDING_FAST_TOL) but w is 0 or 1 away
 * from the surface, so only a centre within rounding of a face could
 * differ. */
#define CLOSED_AGREE_FRACTION 0.001
/* The bunny's holes leave its volume uncertain by the caps' shape; the
 * solid must still be within 2% of volume / h^3 (plain parity is 3% short
 * at 64, and leaks). */
#define BUNNY_COUNT_REL_TOL 0.02
/* Second-order far field at BETA = 2 against the exact solid-angle sum:
 * measured max 0.038 over 2,000 random points around the bunny (0.049
 * around the 960-triangle sphere); 0.06 leaves room, and is still far
 * from the 0.5 that separates inside from outside. */
#define WINDING_FAST_TOL 0.06

static char models[1024];

static struct thaw_mesh *load(const char *name, struct thaw_mesh_report *r)
{
	return fixture_load_model(models, name, r);
}

static struct thaw_ice *voxelize(const struct thaw_mesh *m, struct thaw_voxel_desc d)
{
	struct thaw_error err = {0};
	struct thaw_ice *ice = NULL;
	if (thaw_voxelize(m, &d, &ice, &err) != THAW_OK) {
		thaw_error_print(&err, stderr);
		CHECK(!"voxelize succeeds");
	}
	return ice;
}

static void shift(struct thaw_mesh *m, float dx, float dy, float dz)
{
	for (uint32_t v = 0; v < m->vertex_count; v++) {
		m->positions[3 * v] += dx;
		m->positions[3 * v + 1] += dy;
		m->positions[3 * v + 2] += dz;
	}
}

static double centre(const struct thaw_ice *ice, uint32_t p, int a)
{
	return ice->origin[a] + (ice->ijk[3 * p + a] + 0.5) * ice->h;
}

/* Every link is mutual, one cell away in its direction, and every -1 faces
 * air or the lattice's edge. */
static void check_neighbours(const struct thaw_ice *ice)
{
	int bad = 0;
	for (uint32_t p = 0; p < ice->count && bad < 5; p++)
		for (int k = 0; k < 6; k++) {
			int32_t q = ice->nbr[6 * p + k], c[3];
			memcpy(c, ice->ijk + 3 * p, sizeof(c));
			c[k / 2] += (k & 1) ? 1 : -1;
			int in = c[k / 2] >= 0 && c[k / 2] < ice->dims[k / 2];
			int32_t owner =
				in ? ice->cell[c[0] + ice->dims[0] * (c[1] + ice->dims[1] * c[2])]
				   : -1;
			if (q >= 0) {
				bad += ice->nbr[6 * q + (k ^ 1)] != (int32_t)p;
				bad += memcmp(ice->ijk + 3 * q, c, sizeof(c)) != 0;
				bad += owner != q;
			} else {
				bad += owner >= 0 && ice->alive[owner] && ice->alive[p];
			}
		}
	CHECK(bad == 0);
	for (uint32_t p = 0; p < ice->count; p++) {
		const int32_t *c = ice->ijk + 3 * p;
		bad += ice->cell[c[0] + ice->dims[0] * (c[1] + ice->dims[1] * c[2])] != (int32_t)p;
	}
	CHECK(bad == 0);
}

/* Margin: no particle within THAW_VOXEL_MARGIN cells of the lattice's edge. */
static void check_margin(const struct thaw_ice *ice)
{
	int bad = 0;
	for (uint32_t p = 0; p < ice->count; p++)
		for (int a = 0; a < 3; a++)
			bad += ice->ijk[3 * p + a] < THAW_VOXEL_MARGIN ||
			       ice->ijk[3 * p + a] >= ice->dims[a] - THAW_VOXEL_MARGIN;
	CHECK(bad == 0);
}

static void test_box(void)
{
	struct thaw_error err = {0};
	struct thaw_mesh *m = NULL;
	CHECK(thaw_import_box((float[3]){1, 1, 1}, &m, &err) == THAW_OK);
	if (!m)
		return;
	/* 32 cells exactly span the cube; rows along the face diagonals hit
	 * the shared edges of its triangles. */
	for (int meth = THAW_VOXEL_PARITY; meth <= THAW_VOXEL_WINDING; meth++) {
		struct thaw_ice *ice =
			voxelize(m, (struct thaw_voxel_desc){.resolution = 32, .method = meth});
		if (!ice)
			continue;
		CHECK(ice->count == 32 * 32 * 32);
		CHECK(ice->alive_count == ice->count);
		CHECK(ice->method == (enum thaw_voxel_method)meth);
		for (int a = 0; a < 3; a++)
			CHECK(ice->dims[a] == 32 + 2 * THAW_VOXEL_MARGIN);
		check_margin(ice);
		check_neighbours(ice);
		thaw_ice_free(ice);
	}
	thaw_mesh_free(m);

	/* Sides that are not a whole number of h: 8 x 5 x 3 cells of 0.1 m,
	 * on a centred lattice and on a snapped one. */
	CHECK(thaw_import_box((float[3]){0.8f, 0.5f, 0.3f}, &m, &err) == THAW_OK);
	if (!m)
		return;
	struct thaw_ice *ice = voxelize(m, (struct thaw_voxel_desc){.h = 0.1f, .temperature = 250});
	if (ice) {
		CHECK(ice->count == 120);
		CHECK(ice->method == THAW_VOXEL_PARITY); /* auto, closed */
		CHECK(ice->dims[0] == 12 && ice->dims[1] == 9 && ice->dims[2] == 7);
		CHECK(ice->temperature[0] == 250.0f && ice->latent[0] == 0.0f &&
		      ice->water[0] == 0.0f);
		CHECK(ice->alive[ice->count - 1] == 1);
		CHECK(ice->density == 917.0f && ice->heat_capacity == 2090.0f &&
		      ice->latent_heat == 333550.0f);
		thaw_ice_free(ice);
	}
	shift(m, 0.42f, 0.27f, 0.17f); /* to [0.02, 0.82] x [0.02, 0.52] x [0.02, 0.32] */
	ice = voxelize(m, (struct thaw_voxel_desc){.h = 0.1f, .snap = 1});
	if (ice) {
		CHECK(ice->count == 120);
		CHECK(ice->temperature[0] == 263.15f); /* the documented default */
		for (int a = 0; a < 3; a++) {
			double k = ice->origin[a] / ice->h;
			CHECK_NEAR(k, (double)(long)(k < 0 ? k - 0.5 : k + 0.5), 1e-4);
		}
		check_margin(ice);
		thaw_ice_free(ice);
	}
	thaw_mesh_free(m);
}

/* |x| + |y| + |z| <= 1 at 7 cells across: centres sit at 2a/7 for integer
 * a, so the middle rows run exactly through the apexes and along edges. */
static void test_octahedron(void)
{
	float pos[] = {1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1};
	uint32_t idx[24];
	int t = 0;
	for (int sx = 0; sx < 2; sx++)
		for (int sy = 0; sy < 2; sy++)
			for (int sz = 0; sz < 2; sz++) {
				uint32_t a = sx, b = 2 + sy, c = 4 + sz;
				/* Outward when the octant has an even number of minus signs. */
				int flip = (sx + sy + sz) & 1;
				idx[3 * t] = a;
				idx[3 * t + 1] = flip ? c : b;
				idx[3 * t + 2] = flip ? b : c;
				t++;
			}
	struct thaw_mesh m = {
		.vertex_count = 6, .triangle_count = 8, .positions = pos, .indices = idx};
	struct thaw_mesh_report r;
	thaw_mesh_analyze(&m, &r);
	CHECK(r.closed && r.volume > 0.0);
	/* Integer points with |a| + |b| + |c| <= 3: 1 + 6 + 18 + 38. */
	for (int meth = THAW_VOXEL_PARITY; meth <= THAW_VOXEL_WINDING; meth++) {
		struct thaw_ice *ice =
			voxelize(&m, (struct thaw_voxel_desc){.resolution = 7, .method = meth});
		if (ice)
			CHECK(ice->count == 63);
		thaw_ice_free(ice);
	}
}

static void test_sphere(void)
{
	struct thaw_error err = {0};
	struct thaw_mesh *m = NULL;
	CHECK(thaw_import_sphere(1.0f, 64, 32, &m, &err) == THAW_OK);
	if (!m)
		return;
	for (int res = 16; res <= 64; res *= 2) {
		struct thaw_ice *ice = voxelize(m, (struct thaw_voxel_desc){.resolution = res});
		if (!ice)
			continue;
		double h = ice->h, ball = 4.0 / 3.0 * pi / (h * h * h);
		CHECK_NEAR(ice->count, ball, ball * SPHERE_COUNT_REL_TOL * (res == 16 ? 2 : 1));
		thaw_ice_free(ice);
	}
	thaw_mesh_free(m);
}

/* Cells that one lattice fills and the other does not (same lattice). */
static uint32_t differing(const struct thaw_ice *a, const struct thaw_ice *b)
{
	uint32_t n = 0;
	size_t cells = (size_t)a->dims[0] * a->dims[1] * a->dims[2];
	for (size_t c = 0; c < cells; c++)
		n += (a->cell[c] >= 0) != (b->cell[c] >= 0);
	return n;
}

static void test_closed_agree(void)
{
	static const char *const names[] = {"uv_sphere_triangulated.obj", "dragon.ply"};
	for (int i = 0; i < 2; i++) {
		struct thaw_mesh_report r;
		struct thaw_mesh *m = load(names[i], &r);
		if (!m)
			continue;
		struct thaw_ice *p = voxelize(
			m, (struct thaw_voxel_desc){.resolution = 32, .method = THAW_VOXEL_PARITY});
		struct thaw_ice *w =
			voxelize(m, (struct thaw_voxel_desc){.resolution = 32,
							     .method = THAW_VOXEL_WINDING});
		struct thaw_ice *a = voxelize(m, (struct thaw_voxel_desc){.resolution = 32});
		if (p && w && a) {
			CHECK(memcmp(p->dims, w->dims, sizeof(p->dims)) == 0);
			CHECK(differing(p, w) <= CLOSED_AGREE_FRACTION * p->count);
			CHECK(a->method == THAW_VOXEL_PARITY);
			double vh = r.volume / ((double)p->h * p->h * p->h);
			CHECK_NEAR(p->count, vh, vh * SPHERE_COUNT_REL_TOL);
			check_neighbours(p);
		}
		thaw_ice_free(p);
		thaw_ice_free(w);
		thaw_ice_free(a);
		thaw_mesh_free(m);
	}
}

/* A leaked row shows as particles beyond the mesh's box along the row
 * (parity stays "inside" past an odd row's last crossing) and as a count
 * off volume / h^3 (the row's true inside is missing). */
static uint32_t outside_box(const struct thaw_ice *ice, const struct thaw_mesh_report *r)
{
	uint32_t n = 0;
	for (uint32_t p = 0; p < ice->count; p++) {
		int out = 0;
		for (int a = 0; a < 3; a++)
			out |= centre(ice, p, a) < r->bmin[a] || centre(ice, p, a) > r->bmax[a];
		n += out;
	}
	return n;
}

static void test_bunny(void)
{
	struct thaw_mesh_report r;
	struct thaw_mesh *m = load("bun_zipper.ply", &r);
	if (!m)
		return;
	CHECK(!r.closed);
	struct thaw_ice *w = voxelize(m, (struct thaw_voxel_desc){.resolution = 64});
	struct thaw_ice *p = voxelize(
		m, (struct thaw_voxel_desc){.resolution = 64, .method = THAW_VOXEL_PARITY});
	if (w && p) {
		double vh = r.volume / ((double)w->h * w->h * w->h);
		CHECK(w->method == THAW_VOXEL_WINDING); /* auto, open */
		CHECK(outside_box(w, &r) == 0);
		CHECK_NEAR(w->count, vh, vh * BUNNY_COUNT_REL_TOL);
		/* Below the base nothing, in every column. */
		uint32_t below = 0;
		for (uint32_t i = 0; i < w->count; i++)
			below += centre(w, i, 1) < r.bmin[1];
		CHECK(below == 0);
		check_margin(w);
		check_neighbours(w);
		/* The same checks fail for plain parity: the test can tell. */
		CHECK(outside_box(p, &r) > 0);
		CHECK(fabs(p->count - vh) > vh * BUNNY_COUNT_REL_TOL);
	}
	thaw_ice_free(w);
	thaw_ice_free(p);

	/* The far-field approximation against the exact sum. */
	struct thaw_error err = {0};
	struct winding_tree *tree = NULL;
	CHECK(winding_tree_build(m, &tree, &err) == THAW_OK);
	if (tree) {
		double worst = 0.0;
		srand(7);
		for (int i = 0; i < 150; i++) {
			double q[3];
			for (int a = 0; a < 3; a++) {
				double s = r.bmax[a] - r.bmin[a];
				q[a] = r.bmin[a] - 0.1 * s + 1.2 * s * rand() / RAND_MAX;
			}
			worst = fmax(worst, fabs(winding_tree_eval(tree, q) - winding_exact(m, q)));
		}
		CHECK(worst <= WINDING_FAST_TOL);
		double inside[3] = {-0.02, 0.1, 0.0}, outside[3] = {0.2, 0.1, 0.0};
		CHECK(winding_exact(m, inside) > 0.9);
		CHECK(fabs(winding_exact(m, outside)) < 0.1);
	}
	winding_tree_free(tree);
	thaw_mesh_free(m);
}

static void test_update_neighbours(void)
{
	struct thaw_error err = {0};
	struct thaw_mesh *m = NULL;
	CHECK(thaw_import_box((float[3]){0.3f, 0.3f, 0.3f}, &m, &err) == THAW_OK);
	struct thaw_ice *ice = m ? voxelize(m, (struct thaw_voxel_desc){.h = 0.1f}) : NULL;
	if (ice && ice->count == 27) {
		/* Cell order (x fastest): particle 13 is the middle one. */
		int n = 0;
		for (int k = 0; k < 6; k++)
			n += ice->nbr[6 * 13 + k] >= 0;
		CHECK(n == 6);
		CHECK(ice->nbr[6 * 13 + 1] == 14 && ice->nbr[6 * 13 + 3] == 16 &&
		      ice->nbr[6 * 13 + 5] == 22);
		n = 0;
		for (int k = 0; k < 6; k++)
			n += ice->nbr[k] >= 0;
		CHECK(n == 3); /* a corner */
		ice->alive[13] = 0;
		thaw_ice_update_neighbours(ice);
		CHECK(ice->alive_count == 26);
		for (uint32_t p = 0; p < ice->count; p++)
			for (int k = 0; k < 6; k++)
				CHECK(ice->nbr[6 * p + k] != 13);
		for (int k = 0; k < 6; k++)
			CHECK(ice->nbr[6 * 13 + k] == THAW_NBR_NONE);
		check_neighbours(ice);
	} else {
		CHECK(!"27-particle box");
	}
	thaw_ice_free(ice);
	thaw_ice_free(NULL);
	thaw_mesh_free(m);
}

static void test_merge(void)
{
	struct thaw_error err = {0};
	struct thaw_mesh *a = NULL, *b = NULL;
	CHECK(thaw_import_box((float[3]){0.4f, 0.4f, 0.4f}, &a, &err) == THAW_OK);
	CHECK(thaw_import_box((float[3]){0.4f, 0.4f, 0.4f}, &b, &err) == THAW_OK);
	if (!a || !b)
		goto out;
	/* [0, 0.4]^3 and [0.3, 0.7] x [0, 0.4]^2: 4^3 cells each, one slab of
	 * 16 shared. */
	shift(a, 0.2f, 0.2f, 0.2f);
	shift(b, 0.5f, 0.2f, 0.2f);
	struct thaw_ice *pa =
		voxelize(a, (struct thaw_voxel_desc){.h = 0.1f, .snap = 1, .temperature = 250});
	struct thaw_ice *pb =
		voxelize(b, (struct thaw_voxel_desc){.h = 0.1f, .snap = 1, .temperature = 260});
	struct thaw_ice *merged = NULL;
	if (pa && pb) {
		CHECK(pa->count == 64 && pb->count == 64);
		struct thaw_ice *parts[2] = {pa, pb};
		CHECK(thaw_ice_merge(parts, 2, &merged, &err) == THAW_OK);
	}
	if (merged) {
		CHECK(merged->count == 112);
		CHECK(merged->alive_count == 112);
		check_neighbours(merged);
		check_margin(merged);
		uint32_t cold = 0, joined = 0;
		for (uint32_t p = 0; p < merged->count; p++) {
			double x = centre(merged, p, 0);
			cold += merged->temperature[p] == 250.0f;
			/* The shared slab (x = 0.35) is the first part's. */
			if (fabs(x - 0.35) < 0.01)
				CHECK(merged->temperature[p] == 250.0f);
			/* Heat can cross: the first body's cells link to the second's. */
			int32_t q = merged->nbr[6 * p + 1];
			joined += q >= 0 && merged->temperature[p] == 250.0f &&
				  merged->temperature[q] == 260.0f;
		}
		CHECK(cold == 64);
		CHECK(joined == 16);
	}
	thaw_ice_free(merged);
	merged = NULL;

	/* Not mergeable: another h, or an origin off the grid (a centred
	 * lattice of 4 + 4 cells about x = 0.55 starts at 0.15). */
	struct thaw_ice *pc = voxelize(b, (struct thaw_voxel_desc){.h = 0.05f, .snap = 1});
	shift(b, 0.05f, 0.0f, 0.0f);
	struct thaw_ice *pd = voxelize(b, (struct thaw_voxel_desc){.h = 0.1f});
	if (pa && pc && pd) {
		struct thaw_ice *bad_h[2] = {pa, pc}, *bad_o[2] = {pa, pd};
		CHECK(thaw_ice_merge(bad_h, 2, &merged, &err) == THAW_ERR_RANGE);
		CHECK(merged == NULL);
		CHECK(thaw_ice_merge(bad_o, 2, &merged, &err) == THAW_ERR_RANGE);
		CHECK(merged == NULL);
	}
	thaw_ice_free(pa);
	thaw_ice_free(pb);
	thaw_ice_free(pc);
	thaw_ice_free(pd);
out:
	thaw_mesh_free(a);
	thaw_mesh_free(b);
}

static void test_errors(void)
{
	struct thaw_error err = {0};
	struct thaw_ice *ice = NULL;
	float pos[] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
	uint32_t idx[] = {0, 1, 2}, bad[] = {0, 1, 3};
	struct thaw_mesh tri = {
		.vertex_count = 3, .triangle_count = 1, .positions = pos, .indices = idx};
	struct thaw_mesh empty = {0};

	CHECK(thaw_voxelize(&empty, NULL, &ice, &err) == THAW_ERR_MODEL);
	CHECK(ice == NULL);
	/* A lone triangle encloses nothing. */
	CHECK(thaw_voxelize(&tri, NULL, &ice, &err) == THAW_ERR_MODEL);
	CHECK(thaw_voxelize(&tri, &(struct thaw_voxel_desc){.resolution = -1}, &ice, &err) ==
	      THAW_ERR_RANGE);
	CHECK(thaw_voxelize(&tri, &(struct thaw_voxel_desc){.h = -0.1f}, &ice, &err) ==
	      THAW_ERR_RANGE);
	CHECK(thaw_voxelize(&tri, &(struct thaw_voxel_desc){.h = 1e-6f}, &ice, &err) ==
	      THAW_ERR_RANGE); /* a million cells a side */
	tri.indices = bad;
	CHECK(thaw_voxelize(&tri, NULL, &ice, &err) == THAW_ERR_MODEL);
	CHECK(ice == NULL);

	CHECK(strcmp(thaw_voxel_method_name(THAW_VOXEL_PARITY), "parity") == 0);
	CHECK(strcmp(thaw_voxel_method_name(THAW_VOXEL_WINDING), "winding") == 0);
	CHECK(thaw_voxel_method_name((enum thaw_voxel_method)42) != NULL);
	CHECK(thaw_ice_merge(NULL, 0, &ice, &err) == THAW_ERR_RANGE);
}

int main(int argc, char **argv)
{
	const char *root = getenv("THAW_SOURCE_ROOT");
	if (argc > 1)
		snprintf(models, sizeof(models), "%s", argv[1]);
	else
		snprintf(models, sizeof(models), "%s/models", root ? root : ".");

	test_box();
	test_octahedron();
	test_sphere();
	test_closed_agree();
	test_bunny();
	test_update_neighbours();
	test_merge();
	test_errors();
	return thaw_test_done();
}
