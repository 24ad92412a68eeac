/*
 * Unit tests of the surface stage's C twin: the generated case table, the
 * closedness and orientation of what it extracts, the derived iso value,
 * and the thesis's shrinking (Eq. 3.16-3.19).
 */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "../src/surface/surface_priv.h"
#include "testutil.h"

/* The derived iso puts the untouched block's level set on the face plane
 * or at most 0.015 h inside it (R = 1.5 h).  With one grid cell per voxel
 * the crossing is interpolated between vertices half a voxel either side
 * of the face, which lands it 0.045 h inside (docs/surface.md); with two
 * the face plane is a vertex layer and the error is 2e-4 h.  0.1 h covers
 * both and still fails an iso derived for the wrong plane (0.5 h off). */
#define EXTENT_TOL 0.1
/* An 8^3 block loses volume where its edges and corners round off (the
 * field is weaker with fewer neighbours): measured 6.0 % (c = 1) and
 * 4.1 % (c = 2).  8 % bounds that; all faces moving in by another eighth
 * of a voxel would add 9 %. */
#define CUBE_VOLUME_TOL 0.08
/* A voxelized sphere of radius 7 h against its own voxel volume: the
 * extracted surface cuts the stair steps' corners; measured 1.6 % (c = 1)
 * and 2.1 % (c = 2) smaller. */
#define SPHERE_VOLUME_TOL 0.05
/* Vertices of the water-on extraction vs the untouched one: E_s + E_wv is
 * 1 up to two cbrtf roundings (about 2.4e-7 relative each), which moves a
 * crossing by that much of a spacing; 1e-5 h is far above, far below any
 * real shift. */
#define WATER_POS_TOL 1e-5
/* The default normals' mean angle to the analytic normal, against the raw
 * -grad Phi's: at most this share of it (measured in test_normals). */
#define NORMAL_GAIN 0.7
/* A flat face of untouched ice: the field is symmetric about every column,
 * so both normals are the face's up to rounding (degrees). */
#define NORMAL_FLAT_TOL 0.01
/* Unit normals are normalized in float: 1e-5 is some 100 ulp. */
#define NORMAL_LEN_TOL 1e-5

/* --- a hand-made ice (the voxel stage's struct, filled directly) --- */

static struct thaw_ice *ice_new(int nx, int ny, int nz, float h)
{
	struct thaw_ice *ice = calloc(1, sizeof(*ice));
	size_t n = (size_t)nx * ny * nz;
	ice->dims[0] = nx, ice->dims[1] = ny, ice->dims[2] = nz;
	ice->origin[0] = -0.25f, ice->origin[1] = 0.5f, ice->origin[2] = 1.0f;
	ice->h = h;
	ice->density = 917.0f;
	ice->heat_capacity = 2090.0f;
	ice->latent_heat = 333550.0f;
	ice->cell = malloc((n ? n : 1) * sizeof(int32_t));
	ice->ijk = malloc((n ? n : 1) * 3 * sizeof(int32_t));
	ice->latent = calloc(n ? n : 1, sizeof(float));
	ice->water = calloc(n ? n : 1, sizeof(float));
	ice->temperature = calloc(n ? n : 1, sizeof(float));
	ice->alive = calloc(n ? n : 1, 1);
	for (size_t i = 0; i < n; i++)
		ice->cell[i] = -1;
	return ice;
}

static uint32_t ice_add(struct thaw_ice *ice, int x, int y, int z)
{
	uint32_t j = ice->count++;
	ice->cell[(z * ice->dims[1] + y) * ice->dims[0] + x] = (int32_t)j;
	ice->ijk[3 * j] = x, ice->ijk[3 * j + 1] = y, ice->ijk[3 * j + 2] = z;
	ice->alive[j] = 1;
	ice->temperature[j] = 263.15f;
	ice->alive_count++;
	return j;
}

static void ice_release(struct thaw_ice *ice)
{
	free(ice->cell), free(ice->ijk), free(ice->latent), free(ice->water);
	free(ice->temperature), free(ice->alive), free(ice);
}

static double e_total(const struct thaw_ice *ice)
{
	return (double)ice->latent_heat * ice->density * ice->h * ice->h * ice->h;
}

/* thaw_mesh_free belongs to the import stage; this test frees by hand so
 * that it links without it. */
static void mesh_release(struct thaw_mesh *m)
{
	if (m)
		free(m->positions), free(m->normals), free(m->indices), free(m);
}

/* --- mesh measurements --- */

static int cmp_u64(const void *a, const void *b)
{
	uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
	return x < y ? -1 : x > y;
}

/* Closed and consistently oriented: every directed edge once, and its
 * reverse once.  Returns the number of undirected edges, or -1. */
static long edge_check(const struct thaw_mesh *m)
{
	size_t n = 3 * (size_t)m->triangle_count;
	uint64_t *e = malloc((n ? n : 1) * sizeof(*e));
	long bad = 0;
	for (uint32_t t = 0; t < m->triangle_count; t++) {
		const uint32_t *ix = m->indices + 3 * t;
		if (ix[0] == ix[1] || ix[1] == ix[2] || ix[2] == ix[0])
			bad++;
		for (int i = 0; i < 3; i++)
			e[3 * t + i] = (uint64_t)ix[i] << 32 | ix[(i + 1) % 3];
	}
	qsort(e, n, sizeof(*e), cmp_u64);
	for (size_t i = 0; i < n; i++) {
		uint64_t rev = e[i] << 32 | e[i] >> 32;
		if (i + 1 < n && e[i + 1] == e[i])
			bad++;
		if (!bsearch(&rev, e, n, sizeof(*e), cmp_u64))
			bad++;
	}
	free(e);
	return bad ? -1 : (long)(n / 2);
}

static double signed_volume(const struct thaw_mesh *m)
{
	double v = 0.0;
	for (uint32_t t = 0; t < m->triangle_count; t++) {
		const float *a = m->positions + 3 * m->indices[3 * t];
		const float *b = m->positions + 3 * m->indices[3 * t + 1];
		const float *c = m->positions + 3 * m->indices[3 * t + 2];
		v += (double)a[0] * ((double)b[1] * c[2] - (double)b[2] * c[1]) +
		     (double)a[1] * ((double)b[2] * c[0] - (double)b[0] * c[2]) +
		     (double)a[2] * ((double)b[0] * c[1] - (double)b[1] * c[0]);
	}
	return v / 6.0;
}

static void soup_bounds(const float *v, uint32_t tris, float lo[3], float hi[3])
{
	for (int a = 0; a < 3; a++)
		lo[a] = 1e30f, hi[a] = -1e30f;
	for (size_t i = 0; i < 3 * (size_t)tris; i++)
		for (int a = 0; a < 3; a++) {
			float x = v[THAW_VERTEX_FLOATS * i + a];
			lo[a] = x < lo[a] ? x : lo[a];
			hi[a] = x > hi[a] ? x : hi[a];
		}
}

/* Extract, weld and require a closed, outward mesh; returns its volume
 * (-1 on failure) and its Euler characteristic in *euler. */
static double extract_closed(const struct thaw_ice *ice, const struct thaw_surface_params *p,
			     long *euler, float **soup, uint32_t *tris)
{
	float *v = NULL;
	uint32_t n = 0;
	struct thaw_error err = {0};
	struct thaw_mesh *m = NULL;
	CHECK(thaw_surface_extract_ref(ice, p, &v, &n, NULL, &err) == THAW_OK);
	CHECK(n > 0);
	CHECK(thaw_surface_weld(v, n, &m, &err) == THAW_OK);
	if (!m)
		return -1.0;
	long edges = edge_check(m);
	CHECK(edges >= 0);
	double vol = signed_volume(m);
	CHECK(vol > 0.0);
	if (euler)
		*euler = (long)m->vertex_count - edges + (long)m->triangle_count;
	for (size_t i = 0; i < 3 * (size_t)n; i++) {
		const float *nv = v + THAW_VERTEX_FLOATS * i + 3;
		CHECK_NEAR(sqrt(nv[0] * nv[0] + nv[1] * nv[1] + nv[2] * nv[2]), 1.0,
			   NORMAL_LEN_TOL);
	}
	mesh_release(m);
	if (soup)
		*soup = v, *tris = n;
	else
		free(v);
	return edges >= 0 ? vol : -1.0;
}

/* --- the tests --- */

/* Each case's triangles use exactly the edges whose corners differ. */
static void test_table(void)
{
	static thaw_i32 t[THAW_SURFACE_CASES * THAW_SURFACE_STRIDE];
	CHECK(surface_mc_table(t) == 0);
	for (int c = 0; c < THAW_SURFACE_CASES; c++) {
		const thaw_i32 *row = t + c * THAW_SURFACE_STRIDE;
		int used = 0, crossed = 0;
		CHECK(row[0] >= 0 && row[0] <= THAW_SURFACE_MAX_TRIS);
		for (int i = 0; i < 3 * row[0]; i++)
			used |= 1 << row[1 + i];
		for (int e = 0; e < 12; e++) {
			int lo = thaw_surface_edge_lo(e), hi = lo | 1 << (e >> 2);
			if ((c >> lo & 1) != (c >> hi & 1))
				crossed |= 1 << e;
		}
		CHECK(used == crossed);
	}
}

/* Random fields, ambiguous faces everywhere: the welded mesh of the whole
 * grid must be closed and oriented, which fails at the first pair of cells
 * that cut a shared face differently.  Every case must have been met. */
static void test_crack_free(void)
{
	static thaw_i32 t[THAW_SURFACE_CASES * THAW_SURFACE_STRIDE];
	CHECK(surface_mc_table(t) == 0);
	struct thaw_surface_k k = {.dims = {7, 6, 6},
				   .cpv = 1,
				   .spacing = 0.5f,
				   .iso = 0.5f,
				   .gorigin = {1.0f, -2.0f, 0.25f}};
	float field[7 * 6 * 6];
	int seen[THAW_SURFACE_CASES] = {0}, fails = 0;
	srand(12345);
	for (int seed = 0; seed < 1500; seed++) {
		for (int z = 0, v = 0; z < 6; z++)
			for (int y = 0; y < 6; y++)
				for (int x = 0; x < 7; x++, v++) {
					int border = !x || !y || !z || x == 6 || y == 5 || z == 5;
					/* Mostly near 0 or 1, so saddles are common. */
					float r = (float)rand() / (float)RAND_MAX - 0.5f;
					float f = (rand() & 1 ? 0.9f : 0.1f) + 0.2f * r;
					field[v] = border ? 0.0f : f;
				}
		for (thaw_u32 c = 0; c < 6 * 5 * 5; c++)
			seen[thaw_surface_case(&k, field, c)] = 1;
		float *v = NULL;
		uint32_t n = 0;
		struct thaw_mesh *m = NULL;
		CHECK(surface_march_ref(&k, field, field, t, &v, &n, NULL) == THAW_OK);
		if (n == 0)
			continue;
		CHECK(thaw_surface_weld(v, n, &m, NULL) == THAW_OK);
		if (edge_check(m) < 0 || !(signed_volume(m) > 0.0))
			fails++;
		mesh_release(m);
		free(v);
	}
	CHECK(fails == 0);
	for (int c = 0; c < THAW_SURFACE_CASES; c++)
		CHECK(seen[c]);
}

/* Eq. 3.16 on the face plane of a half-space, R = 1.5 h, is largest
 * between four columns: four particles at sqrt(3)/2 (q = 1 - 1/sqrt(3)),
 * the others at >= R.  The default sits 1e-4 above it (docs/surface.md). */
static void test_default_iso(void)
{
	double q = 1.0 - 1.0 / sqrt(3.0);
	CHECK_NEAR(thaw_surface_default_iso(1.5f), 2.0 * q * (1.0 + 1e-4), 1e-6);
}

static struct thaw_ice *cube_ice(void)
{
	struct thaw_ice *ice = ice_new(12, 12, 12, 0.01f);
	for (int z = 2; z < 10; z++)
		for (int y = 2; y < 10; y++)
			for (int x = 2; x < 10; x++)
				ice_add(ice, x, y, z);
	return ice;
}

/* An untouched 8^3 block: the surface sits on the voxel boundary. */
static void test_cube(void)
{
	struct thaw_ice *ice = cube_ice();
	double h = ice->h, block = 8.0 * h;
	for (int cpv = 1; cpv <= 2; cpv++) {
		float *v = NULL, lo[3], hi[3];
		uint32_t n = 0;
		long euler = 0;
		double vol = extract_closed(
			ice, &(struct thaw_surface_params){.cells_per_voxel = cpv}, &euler, &v, &n);
		CHECK(euler == 2);
		soup_bounds(v, n, lo, hi);
		for (int a = 0; a < 3; a++) {
			CHECK_NEAR(lo[a], ice->origin[a] + 2.0 * h, EXTENT_TOL * h);
			CHECK_NEAR(hi[a], ice->origin[a] + 10.0 * h, EXTENT_TOL * h);
		}
		CHECK_NEAR(vol / (block * block * block), 1.0, CUBE_VOLUME_TOL);
		fprintf(stderr,
			"cube cpv %d: %u triangles, x [%+.4f, %+.4f] h off, volume %.4f of "
			"the voxels\n",
			cpv, n, (lo[0] - ice->origin[0]) / h - 2.0,
			(hi[0] - ice->origin[0]) / h - 10.0, vol / (block * block * block));
		free(v);
	}
	ice_release(ice);
}

/* A voxelized sphere: closed, genus 0, outward normals, about its volume. */
static void test_sphere(void)
{
	struct thaw_ice *ice = ice_new(20, 20, 20, 0.005f);
	for (int z = 0; z < 20; z++)
		for (int y = 0; y < 20; y++)
			for (int x = 0; x < 20; x++) {
				double dx = x - 9.5, dy = y - 9.5, dz = z - 9.5;
				if (dx * dx + dy * dy + dz * dz < 49.0)
					ice_add(ice, x, y, z);
			}
	double h = ice->h, voxels = ice->count * h * h * h;
	for (int cpv = 1; cpv <= 2; cpv++) {
		float *v = NULL;
		uint32_t n = 0;
		long euler = 0;
		double vol = extract_closed(
			ice, &(struct thaw_surface_params){.cells_per_voxel = cpv}, &euler, &v, &n);
		CHECK(euler == 2);
		CHECK_NEAR(vol / voxels, 1.0, SPHERE_VOLUME_TOL);
		int inward = 0;
		for (size_t i = 0; i < 3 * (size_t)n; i++) {
			const float *p = v + THAW_VERTEX_FLOATS * i;
			double d = 0.0;
			for (int a = 0; a < 3; a++)
				d += (p[a] - (ice->origin[a] + 10.0 * h)) * p[3 + a];
			inward += d <= 0.0;
		}
		CHECK(inward == 0);
		fprintf(stderr, "sphere cpv %d: %u triangles, volume %.4f of the voxels\n", cpv, n,
			vol / voxels);
		free(v);
	}
	ice_release(ice);
}

/* Mean angle (degrees) between the soup's normals and an analytic normal:
 * the sphere's radial direction from centre c (box 0), or the outward
 * normal of the face of the box (centre c, half-size half) the vertex is
 * nearest to (box 1), over the vertices at least edge from the box's
 * edges (0: all of them). */
static double normal_error(const float *v, uint32_t n, const double c[3], int box, double half,
			   double edge)
{
	double sum = 0.0;
	long count = 0;
	for (size_t i = 0; i < 3 * (size_t)n; i++) {
		const float *p = v + THAW_VERTEX_FLOATS * i;
		double a[3], len = 0.0, dot = 0.0, side = 0.0;
		int far = 0;
		for (int k = 0; k < 3; k++) {
			a[k] = p[k] - c[k];
			if (fabs(a[k]) > fabs(a[far]))
				far = k;
		}
		for (int k = 0; k < 3; k++)
			side = k != far && fabs(a[k]) > side ? fabs(a[k]) : side;
		if (box && half - side < edge)
			continue;
		if (box)
			for (int k = 0; k < 3; k++)
				a[k] = k == far ? (a[k] > 0.0 ? 1.0 : -1.0) : 0.0;
		for (int k = 0; k < 3; k++)
			len += a[k] * a[k];
		for (int k = 0; k < 3; k++)
			dot += a[k] / sqrt(len) * p[3 + k];
		sum += acos(fmin(fmax(dot, -1.0), 1.0)) * 180.0 / 3.14159265358979323846;
		count++;
	}
	return count ? sum / (double)count : 0.0;
}

/* The normals' blur (docs/surface.md, "Normals") moves no vertex: every
 * position is bit for bit the raw extraction's, whatever sigma. */
static void check_same_positions(const float *a, const float *b, uint32_t n)
{
	int moved = 0;
	for (size_t i = 0; i < 3 * (size_t)n; i++)
		moved += memcmp(a + THAW_VERTEX_FLOATS * i, b + THAW_VERTEX_FLOATS * i,
				3 * sizeof(float)) != 0;
	CHECK(moved == 0);
}

/* Ice for test_normals: a voxelized sphere of radius 7 h or 11 h on a 26^3
 * lattice, or an untouched 16^3 block (shape 2); c its centre. */
static struct thaw_ice *normals_ice(int shape, double c[3])
{
	struct thaw_ice *ice = ice_new(26, 26, 26, 0.005f);
	double r = shape == 0 ? 7.0 : 11.0;
	for (int a = 0; a < 3; a++)
		c[a] = ice->origin[a] + 13.0 * ice->h;
	for (int z = 0; z < 26; z++)
		for (int y = 0; y < 26; y++)
			for (int x = 0; x < 26; x++) {
				double dx = x - 12.5, dy = y - 12.5, dz = z - 12.5;
				int in = shape == 2 ? x >= 5 && x < 21 && y >= 5 && y < 21 &&
							      z >= 5 && z < 21
						    : dx * dx + dy * dy + dz * dz < r * r;
				if (in)
					ice_add(ice, x, y, z);
			}
	return ice;
}

/* The default normals against the raw -grad Phi, c = 1 and 2: on every
 * shape the positions are the raw extraction's bit for bit; on the
 * spheres the mean angle to the radial normal is at most NORMAL_GAIN of
 * the raw one's; on the block's faces, 4 voxels or more from an edge,
 * both are exact (below NORMAL_FLAT_TOL).  Near the block's edges the
 * blur turns the normals over a wider band than the raw field's rounding:
 * the sweep printed over sigma measures it (docs/surface.md's table). */
static void test_normals(void)
{
	const float sigmas[] = {THAW_SURFACE_RAW_NORMALS, 0.5f, 0.75f, 1.0f, 1.5f, 2.0f};
	const int ns = (int)(sizeof(sigmas) / sizeof(sigmas[0]));
	const char *names[] = {"sphere r 7h", "sphere r 11h", "16^3 block", "16^3 block faces"};
	for (int shape = 0; shape < 4; shape++) {
		double c[3];
		struct thaw_ice *ice = normals_ice(shape < 3 ? shape : 2, c);
		double h = ice->h, edge = shape == 3 ? 4.0 * h : 0.0;
		for (int cpv = 1; cpv <= 2; cpv++) {
			float *raw = NULL;
			uint32_t nraw = 0;
			double err_raw = 0.0, err_def = 0.0;
			fprintf(stderr, "normals, %s, c = %d: mean angle to the analytic normal",
				names[shape], cpv);
			for (int i = -1; i < ns; i++) {
				float *v = NULL;
				uint32_t n = 0;
				float sg = i < 0 ? 0.0f : sigmas[i];
				CHECK(thaw_surface_extract_ref(
					      ice,
					      &(struct thaw_surface_params){.cells_per_voxel = cpv,
									    .normal_sigma = sg},
					      &v, &n, NULL, NULL) == THAW_OK);
				double e = normal_error(v, n, c, shape >= 2, 8.0 * h, edge);
				if (i < 0) {
					err_def = e;
				} else if (i == 0) {
					err_raw = e;
					raw = v;
					nraw = n;
					v = NULL;
				} else {
					CHECK(n == nraw);
					if (n == nraw)
						check_same_positions(raw, v, n);
				}
				if (i >= 0)
					fprintf(stderr, "%s %s %.3f deg", i ? "," : "",
						i ? "" : "raw", e);
				if (i > 0)
					fprintf(stderr, " (%g)", (double)sigmas[i]);
				free(v);
			}
			fprintf(stderr, "\n");
			if (shape < 2)
				CHECK(err_def < NORMAL_GAIN * err_raw);
			if (shape == 3)
				CHECK(err_def < NORMAL_FLAT_TOL && err_raw < NORMAL_FLAT_TOL);
			free(raw);
		}
		ice_release(ice);
	}
}

/* A ragged blob, partly melted, some particles gone: still closed, outward. */
static void test_blob(void)
{
	srand(777);
	for (int trial = 0; trial < 20; trial++) {
		struct thaw_ice *ice = ice_new(14, 13, 12, 0.02f);
		for (int z = 0; z < 12; z++)
			for (int y = 0; y < 13; y++)
				for (int x = 0; x < 14; x++) {
					double dx = x - 6.5, dy = y - 6, dz = z - 5.5;
					if (dx * dx + dy * dy + dz * dz > 30.0 || rand() % 4 == 0)
						continue;
					uint32_t j = ice_add(ice, x, y, z);
					/* E_s = 1 - cbrt(E_ratio) falls fast (0.54 at
					 * 0.1), so keep most ratios small, a few high. */
					double r = (rand() % 1000) / 1000.0;
					ice->latent[j] = (float)(e_total(ice) * r * r * r);
					if (rand() % 10 == 0)
						ice->alive[j] = 0;
				}
		int cpv = 1 + trial % 2;
		extract_closed(ice, &(struct thaw_surface_params){.cells_per_voxel = cpv}, NULL,
			       NULL, NULL);
		ice_release(ice);
	}
}

/* The thesis's point (Eq. 3.18): latent heat shrinks the surface
 * continuously, down to what is left once the particle is gone. */
static void test_shrink(void)
{
	static const double ratios[] = {0.0, 0.2, 0.4, 0.6, 0.8, 0.9, 0.99, 1.0};
	struct thaw_ice *ice = cube_ice();
	uint32_t corner = (uint32_t)ice->cell[(2 * 12 + 2) * 12 + 2];
	double prev = 1e30;
	for (size_t i = 0; i < sizeof(ratios) / sizeof(ratios[0]); i++) {
		ice->latent[corner] = (float)(ratios[i] * e_total(ice));
		double vol = extract_closed(ice, NULL, NULL, NULL, NULL);
		CHECK(vol < prev);
		prev = vol;
	}
	float *a = NULL, *b = NULL;
	uint32_t na = 0, nb = 0;
	ice->latent[corner] = (float)(1.5 * e_total(ice)); /* clamped to E_ratio = 1 */
	CHECK(thaw_surface_extract_ref(ice, NULL, &a, &na, NULL, NULL) == THAW_OK);
	ice->latent[corner] = 0.0f;
	ice->alive[corner] = 0;
	CHECK(thaw_surface_extract_ref(ice, NULL, &b, &nb, NULL, NULL) == THAW_OK);
	CHECK(na == nb && a && b && !memcmp(a, b, (size_t)na * 18 * sizeof(float)));
	free(a), free(b);
	ice_release(ice);
}

/* Eq. 3.19 switched on: with water V_i = E_ratio V_d (no transfer), E = 1
 * and the surface is the untouched one (the thesis's own check). */
static void test_water(void)
{
	struct thaw_ice *ice = cube_ice();
	float *a = NULL, *b = NULL;
	uint32_t na = 0, nb = 0;
	CHECK(thaw_surface_extract_ref(ice, NULL, &a, &na, NULL, NULL) == THAW_OK);
	srand(99);
	/* V_d: the water-equivalent volume, as the thermal stage grows it. */
	double vd = (double)ice->density * ice->h * ice->h * ice->h / THAW_WATER_DENSITY;
	for (uint32_t j = 0; j < ice->count; j++) {
		double r = (rand() % 1000) / 1000.0;
		ice->latent[j] = (float)(r * e_total(ice));
		ice->water[j] = (float)(r * vd);
	}
	CHECK(thaw_surface_extract_ref(ice, &(struct thaw_surface_params){.use_water = 1}, &b, &nb,
				       NULL, NULL) == THAW_OK);
	CHECK(na == nb);
	double worst = 0.0;
	for (size_t i = 0; na == nb && i < 3 * (size_t)na; i++)
		for (int c = 0; c < 3; c++) {
			double d = fabs(a[6 * i + c] - b[6 * i + c]);
			worst = d > worst ? d : worst;
		}
	CHECK(worst <= WATER_POS_TOL * ice->h);
	/* Off (the default), the same latent heat does shrink it. */
	float *c = NULL;
	uint32_t nc = 0;
	CHECK(thaw_surface_extract_ref(ice, NULL, &c, &nc, NULL, NULL) == THAW_OK);
	CHECK(nc != na || memcmp(a, c, (size_t)na * 18 * sizeof(float)));
	free(a), free(b), free(c);
	ice_release(ice);
}

static void test_empty(void)
{
	struct thaw_ice *ice = ice_new(4, 4, 4, 0.01f);
	float *v = (float *)&v;
	uint32_t n = 99;
	struct thaw_surface_grid g;
	CHECK(thaw_surface_extract_ref(ice, NULL, &v, &n, &g, NULL) == THAW_OK);
	CHECK(n == 0 && v == NULL);
	CHECK(g.dims[0] == 4 + 2 * 2 && g.spacing == ice->h);
	ice_release(ice);
	ice = ice_new(0, 0, 0, 0.01f);
	CHECK(thaw_surface_extract_ref(ice, NULL, &v, &n, NULL, NULL) == THAW_OK);
	CHECK(n == 0 && v == NULL);
	ice_release(ice);
}

static void test_bad_input(void)
{
	struct thaw_ice *ice = cube_ice();
	float *v = NULL;
	uint32_t n = 0;
	struct thaw_error err = {0};
	CHECK(thaw_surface_extract_ref(ice, &(struct thaw_surface_params){.support = 0.5f}, &v, &n,
				       NULL, &err) == THAW_ERR_RANGE);
	CHECK(err.code == THAW_ERR_RANGE);
	CHECK(thaw_surface_extract_ref(ice, &(struct thaw_surface_params){.cells_per_voxel = 5}, &v,
				       &n, NULL, NULL) == THAW_ERR_RANGE);
	CHECK(thaw_surface_extract_ref(ice, &(struct thaw_surface_params){.iso = -1.0f}, &v, &n,
				       NULL, NULL) == THAW_ERR_RANGE);
	CHECK(thaw_surface_extract_ref(ice, &(struct thaw_surface_params){.normal_sigma = 0.1f}, &v,
				       &n, NULL, NULL) == THAW_ERR_RANGE);
	CHECK(thaw_surface_extract_ref(ice, &(struct thaw_surface_params){.normal_sigma = 2.5f}, &v,
				       &n, NULL, NULL) == THAW_ERR_RANGE);
	ice->latent_heat = 0.0f;
	CHECK(thaw_surface_extract_ref(ice, NULL, &v, &n, NULL, NULL) == THAW_ERR_RANGE);
	ice->latent_heat = 333550.0f;
	ice->h = 0.0f;
	CHECK(thaw_surface_extract_ref(ice, NULL, &v, &n, NULL, NULL) == THAW_ERR_RANGE);
	CHECK(v == NULL && n == 0);
	ice_release(ice);
}

/* -0 and +0 weld; distinct bits stay apart. */
static void test_weld(void)
{
	const float soup[] = {
		0, 0, 0,     0, 0, 1, 1, 0, 0, 0, 0, 1, 0,     1, 0, 0, 0, 1,
		1, 0, -0.0f, 0, 0, 1, 1, 1, 0, 0, 0, 1, -0.0f, 1, 0, 0, 0, 1,
	};
	struct thaw_mesh *m = NULL;
	CHECK(thaw_surface_weld(soup, 2, &m, NULL) == THAW_OK);
	CHECK(m && m->vertex_count == 4 && m->triangle_count == 2);
	CHECK(m && m->indices[3] == 1 && m->indices[5] == 2);
	mesh_release(m);
	CHECK(thaw_surface_weld(NULL, 0, &m, NULL) == THAW_OK);
	CHECK(m && m->vertex_count == 0);
	mesh_release(m);
}

int main(void)
{
	test_table();
	test_crack_free();
	test_default_iso();
	test_weld();
	test_cube();
	test_sphere();
	test_normals();
	test_blob();
	test_shrink();
	test_water();
	test_empty();
	test_bad_input();
	return thaw_test_done();
}
