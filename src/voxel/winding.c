/*
 * Generalized winding number (Jacobson, Kavan & Sorkine-Hornung 2013):
 * w(p) = (1 / 4 pi) * sum over triangles of the signed solid angle the
 * triangle subtends at p.  It is 1 inside and 0 outside a closed outward
 * mesh and degrades gracefully where the mesh has holes: a hole lets w
 * drift towards 1/2 near it instead of flipping a whole row, so w > 1/2 is
 * a robust inside test for the bunny's open base.
 *
 * Speed comes from the far-field approximation of Barill et al. 2018 ("Fast
 * winding numbers"), to second order: seen from far away, a cluster of
 * triangles subtends about d . N / |d|^3 + tr(M) / |d|^3 - 3 d^T M d / |d|^5,
 * d = c - p, where N is the sum of their area vectors, c their
 * area-weighted centroid and M = sum of area (centroid - c) n^T.  Clusters
 * are the nodes of a median-split tree; a node is far when |c - p| > BETA r,
 * r bounding its vertices about c.  Near nodes are opened down to the
 * leaves, whose triangles are summed exactly.  Cell centres are split over
 * a few POSIX threads (no OpenMP in this stack).
 */
#include "voxel_internal.h"

#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static const double pi = 3.14159265358979323846;

/* Leaves hold up to this many triangles: small enough that near-field sums
 * stay short, large enough that the tree stays shallow. */
#define LEAF_TRIS 8
/* Far when farther than BETA cluster radii, as Barill et al.: the error in
 * w then stayed below 0.05 at thousands of random points on the test
 * models (mean 0.004), and w is 0 or 1 away from holes, so only cells whose
 * w is within that of 1/2 -- near a hole -- can go the other way. */
#define BETA	    2.0
#define MAX_THREADS 16

struct wnode {
	double c[3];	/* area-weighted centroid of its triangles, m */
	double n[3];	/* sum of their area vectors, m^2 */
	double m[9];	/* sum of area * (centroid - c) n^T, row-major, m^3 */
	double r;	/* all their vertices lie within r of c, m */
	uint32_t first; /* leaf: first triangle; inner: left child (right = first + 1) */
	uint32_t count; /* leaf: triangle count; inner: 0 */
};

struct winding_tree {
	struct wnode *node;
	uint32_t nodes;
	double *tri; /* 9 per triangle, in leaf order */
};

/* Solid angle of triangle (a, b, c) seen from the origin (Van Oosterom and
 * Strackee 1983): positive when it winds counter-clockwise seen from the
 * origin's far side, i.e. when the origin is behind an outward face. */
static double solid_angle(const double *a, const double *b, const double *c)
{
	double la = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
	double lb = sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
	double lc = sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
	double det = a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
		     a[2] * (b[0] * c[1] - b[1] * c[0]);
	double ab = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
	double ac = a[0] * c[0] + a[1] * c[1] + a[2] * c[2];
	double bc = b[0] * c[0] + b[1] * c[1] + b[2] * c[2];
	return 2.0 * atan2(det, la * lb * lc + ab * lc + ac * lb + bc * la);
}

static double tri_solid_angle(const double *t, const double p[3])
{
	double a[3], b[3], c[3];
	for (int k = 0; k < 3; k++) {
		a[k] = t[k] - p[k];
		b[k] = t[3 + k] - p[k];
		c[k] = t[6 + k] - p[k];
	}
	return solid_angle(a, b, c);
}

double winding_exact(const struct thaw_mesh *m, const double p[3])
{
	double sum = 0.0;
	for (uint32_t t = 0; t < m->triangle_count; t++) {
		double v[9];
		for (int k = 0; k < 3; k++)
			for (int a = 0; a < 3; a++)
				v[3 * k + a] =
					m->positions[3 * (size_t)m->indices[3 * (size_t)t + k] + a];
		sum += tri_solid_angle(v, p);
	}
	return sum / (4.0 * pi);
}

struct build {
	const struct thaw_mesh *m;
	struct winding_tree *t;
	uint32_t *perm;
	float *key; /* 3 per triangle: centroid */
};

#define KEY(i) (B->key[3 * (size_t)B->perm[i] + axis])

/* Reorder perm[lo, hi) so that perm[mid] holds the median along `axis`,
 * smaller keys before it and larger after (Hoare's selection). */
static void select_mid(struct build *B, int64_t lo, int64_t hi, int64_t mid, int axis)
{
	hi--;
	while (lo < hi) {
		float pivot = KEY((lo + hi) / 2);
		int64_t i = lo, j = hi;
		while (i <= j) {
			while (KEY(i) < pivot)
				i++;
			while (KEY(j) > pivot)
				j--;
			if (i <= j) {
				uint32_t t = B->perm[i];
				B->perm[i++] = B->perm[j];
				B->perm[j--] = t;
			}
		}
		if (mid <= j)
			hi = j;
		else if (mid >= i)
			lo = i;
		else
			return;
	}
}
#undef KEY

/* Radius about c that holds the box [bmin, bmax]. */
static double box_radius(const double c[3], const double bmin[3], const double bmax[3])
{
	double r2 = 0.0;
	for (int a = 0; a < 3; a++) {
		double d = fmax(fabs(bmin[a] - c[a]), fabs(bmax[a] - c[a]));
		r2 += d * d;
	}
	return sqrt(r2);
}

/* Moments and box of a leaf; returns its area. */
static double leaf_moments(struct build *B, struct wnode *nd, double bmin[3], double bmax[3])
{
	double wsum = 0.0, cw[3] = {0, 0, 0}, cm[3] = {0, 0, 0};
	for (int a = 0; a < 3; a++) {
		nd->n[a] = 0.0;
		bmin[a] = INFINITY;
		bmax[a] = -INFINITY;
	}
	for (uint32_t i = nd->first; i < nd->first + nd->count; i++) {
		const double *v = B->t->tri + 9 * (size_t)i;
		double u[3], w[3];
		for (int a = 0; a < 3; a++) {
			u[a] = v[3 + a] - v[a];
			w[a] = v[6 + a] - v[a];
		}
		double an[3] = {0.5 * (u[1] * w[2] - u[2] * w[1]),
				0.5 * (u[2] * w[0] - u[0] * w[2]),
				0.5 * (u[0] * w[1] - u[1] * w[0])};
		double area = sqrt(an[0] * an[0] + an[1] * an[1] + an[2] * an[2]);
		wsum += area;
		for (int a = 0; a < 3; a++) {
			double cen = (v[a] + v[3 + a] + v[6 + a]) / 3.0;
			nd->n[a] += an[a];
			cw[a] += area * cen;
			cm[a] += cen;
			for (int k = 0; k < 3; k++) {
				bmin[a] = fmin(bmin[a], v[3 * k + a]);
				bmax[a] = fmax(bmax[a], v[3 * k + a]);
			}
		}
	}
	for (int a = 0; a < 3; a++)
		nd->c[a] = wsum > 0.0 ? cw[a] / wsum : nd->count ? cm[a] / nd->count : 0.0;
	memset(nd->m, 0, sizeof(nd->m));
	for (uint32_t i = nd->first; i < nd->first + nd->count; i++) {
		const double *v = B->t->tri + 9 * (size_t)i;
		double u[3], w[3], d[3];
		for (int a = 0; a < 3; a++) {
			u[a] = v[3 + a] - v[a];
			w[a] = v[6 + a] - v[a];
			d[a] = (v[a] + v[3 + a] + v[6 + a]) / 3.0 - nd->c[a];
		}
		/* area * n = half the cross product */
		double an[3] = {0.5 * (u[1] * w[2] - u[2] * w[1]),
				0.5 * (u[2] * w[0] - u[0] * w[2]),
				0.5 * (u[0] * w[1] - u[1] * w[0])};
		for (int a = 0; a < 3; a++)
			for (int b = 0; b < 3; b++)
				nd->m[3 * a + b] += d[a] * an[b];
	}
	nd->r = box_radius(nd->c, bmin, bmax);
	return wsum;
}

/* Build node `id` over perm[lo, hi); returns its area (for the parent's
 * centroid) and its box. */
static double build_node(struct build *B, uint32_t id, uint32_t lo, uint32_t hi, double bmin[3],
			 double bmax[3])
{
	struct wnode *nd = &B->t->node[id];
	if (hi - lo <= LEAF_TRIS) {
		nd->first = lo;
		nd->count = hi - lo;
		for (uint32_t i = lo; i < hi; i++) {
			const uint32_t *ix = B->m->indices + 3 * (size_t)B->perm[i];
			for (int k = 0; k < 3; k++)
				for (int a = 0; a < 3; a++)
					B->t->tri[9 * (size_t)i + 3 * k + a] =
						B->m->positions[3 * (size_t)ix[k] + a];
		}
		return leaf_moments(B, nd, bmin, bmax);
	}
	float kmin[3] = {INFINITY, INFINITY, INFINITY}, kmax[3] = {-INFINITY, -INFINITY, -INFINITY};
	for (uint32_t i = lo; i < hi; i++)
		for (int a = 0; a < 3; a++) {
			float k = B->key[3 * (size_t)B->perm[i] + a];
			kmin[a] = fminf(kmin[a], k);
			kmax[a] = fmaxf(kmax[a], k);
		}
	int axis = 0;
	for (int a = 1; a < 3; a++)
		if (kmax[a] - kmin[a] > kmax[axis] - kmin[axis])
			axis = a;
	uint32_t mid = lo + (hi - lo) / 2;
	select_mid(B, lo, hi, mid, axis);

	uint32_t left = B->t->nodes;
	B->t->nodes += 2;
	nd->first = left;
	nd->count = 0;
	double lmin[3], lmax[3], rmin[3], rmax[3];
	double al = build_node(B, left, lo, mid, lmin, lmax);
	double ar = build_node(B, left + 1, mid, hi, rmin, rmax);
	nd = &B->t->node[id];
	const struct wnode *l = &B->t->node[left], *r = &B->t->node[left + 1];
	for (int a = 0; a < 3; a++) {
		nd->n[a] = l->n[a] + r->n[a];
		nd->c[a] = al + ar > 0.0 ? (al * l->c[a] + ar * r->c[a]) / (al + ar)
					 : 0.5 * (l->c[a] + r->c[a]);
		bmin[a] = fmin(lmin[a], rmin[a]);
		bmax[a] = fmax(lmax[a], rmax[a]);
	}
	/* Moving a child's expansion point from its c to ours adds (c_child - c) N^T. */
	for (int a = 0; a < 3; a++)
		for (int b = 0; b < 3; b++)
			nd->m[3 * a + b] = l->m[3 * a + b] + (l->c[a] - nd->c[a]) * l->n[b] +
					   r->m[3 * a + b] + (r->c[a] - nd->c[a]) * r->n[b];
	nd->r = box_radius(nd->c, bmin, bmax);
	return al + ar;
}

enum thaw_status winding_tree_build(const struct thaw_mesh *m, struct winding_tree **out,
				    struct thaw_error *err)
{
	uint32_t nt = m->triangle_count;
	struct build B = {.m = m};
	struct winding_tree *t = calloc(1, sizeof(*t));

	*out = NULL;
	if (!t)
		goto err_nomem;
	B.t = t;
	/* Every leaf holds a triangle, so a binary tree has below 2n nodes. */
	t->node = malloc(sizeof(*t->node) * (2 * (size_t)nt + 1));
	t->tri = malloc(sizeof(*t->tri) * 9 * (size_t)(nt ? nt : 1));
	B.perm = malloc(sizeof(*B.perm) * (nt ? nt : 1));
	B.key = malloc(sizeof(*B.key) * 3 * (size_t)(nt ? nt : 1));
	if (!t->node || !t->tri || !B.perm || !B.key)
		goto err_nomem;
	for (uint32_t i = 0; i < nt; i++) {
		B.perm[i] = i;
		for (int a = 0; a < 3; a++) {
			double s = 0.0;
			for (int k = 0; k < 3; k++)
				s += m->positions[3 * (size_t)m->indices[3 * (size_t)i + k] + a];
			B.key[3 * (size_t)i + a] = (float)(s / 3.0);
		}
	}
	double bmin[3], bmax[3];
	t->nodes = 1;
	build_node(&B, 0, 0, nt, bmin, bmax);
	free(B.perm);
	free(B.key);
	*out = t;
	return THAW_OK;

err_nomem:
	free(B.perm);
	free(B.key);
	winding_tree_free(t);
	return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL,
			      "out of memory building the winding-number tree");
}

void winding_tree_free(struct winding_tree *t)
{
	if (!t)
		return;
	free(t->node);
	free(t->tri);
	free(t);
}

double winding_tree_eval(const struct winding_tree *t, const double p[3])
{
	uint32_t stack[128];
	int sp = 0;
	double sum = 0.0;

	stack[sp++] = 0;
	while (sp) {
		const struct wnode *nd = &t->node[stack[--sp]];
		double d[3] = {nd->c[0] - p[0], nd->c[1] - p[1], nd->c[2] - p[2]};
		double d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
		if (d2 > BETA * BETA * nd->r * nd->r) {
			/* Taylor terms of the solid angle g(x) . n dA, g(x) = (x - p) / |x - p|^3,
			 * about c: g(c) . N + tr(J M), J = I / r^3 - 3 d d^T / r^5. */
			const double *M = nd->m;
			double r1 = sqrt(d2), r3 = d2 * r1;
			double dMd = d[0] * (M[0] * d[0] + M[1] * d[1] + M[2] * d[2]) +
				     d[1] * (M[3] * d[0] + M[4] * d[1] + M[5] * d[2]) +
				     d[2] * (M[6] * d[0] + M[7] * d[1] + M[8] * d[2]);
			sum += (d[0] * nd->n[0] + d[1] * nd->n[1] + d[2] * nd->n[2]) / r3 +
			       (M[0] + M[4] + M[8]) / r3 - 3.0 * dMd / (r3 * d2);
		} else if (nd->count) {
			for (uint32_t i = nd->first; i < nd->first + nd->count; i++)
				sum += tri_solid_angle(t->tri + 9 * (size_t)i, p);
		} else {
			stack[sp++] = nd->first;
			stack[sp++] = nd->first + 1;
		}
	}
	return sum / (4.0 * pi);
}

struct job {
	const struct winding_tree *tree;
	const struct lattice *L;
	int32_t lo[3], hi[3]; /* cell index ranges, inclusive */
	double sign;
	uint8_t *inside;
	int tid, threads;
};

static void *run_job(void *arg)
{
	const struct job *J = arg;
	const struct lattice *L = J->L;
	/* Interleaved slabs of z balance the load: w costs most near the surface. */
	for (int32_t k = J->lo[2] + J->tid; k <= J->hi[2]; k += J->threads)
		for (int32_t j = J->lo[1]; j <= J->hi[1]; j++)
			for (int32_t i = J->lo[0]; i <= J->hi[0]; i++) {
				double p[3] = {L->o[0] + (i + 0.5) * L->h,
					       L->o[1] + (j + 0.5) * L->h,
					       L->o[2] + (k + 0.5) * L->h};
				if (J->sign * winding_tree_eval(J->tree, p) > 0.5)
					J->inside[lattice_index(L, i, j, k)] = 1;
			}
	return NULL;
}

enum thaw_status voxel_winding(const struct thaw_mesh *m, const struct lattice *L,
			       const float lo[3], const float hi[3], double sign, uint8_t *inside,
			       struct thaw_error *err)
{
	struct winding_tree *tree;
	enum thaw_status s = winding_tree_build(m, &tree, err);
	if (s)
		return s;

	struct job base = {.tree = tree, .L = L, .sign = sign, .inside = inside};
	for (int a = 0; a < 3; a++) {
		/* Cells whose centre lies in the box: the solid never leaves it. */
		base.lo[a] = (int32_t)ceil((lo[a] - L->o[a]) / L->h - 0.5);
		base.hi[a] = (int32_t)floor((hi[a] - L->o[a]) / L->h - 0.5);
		base.lo[a] = base.lo[a] < 0 ? 0 : base.lo[a];
		base.hi[a] = base.hi[a] > L->n[a] - 1 ? L->n[a] - 1 : base.hi[a];
	}
	long cpus = sysconf(_SC_NPROCESSORS_ONLN);
	int threads = cpus < 1 ? 1 : cpus > MAX_THREADS ? MAX_THREADS : (int)cpus;
	struct job jobs[MAX_THREADS];
	pthread_t tid[MAX_THREADS];
	int started = 0;
	for (int i = 0; i < threads; i++) {
		jobs[i] = base;
		jobs[i].tid = i;
		jobs[i].threads = threads;
	}
	/* Thread 0 is this one; if a thread cannot start, its slabs are redone
	 * here, so the result never depends on how many started. */
	for (int i = 1; i < threads; i++) {
		if (pthread_create(&tid[i], NULL, run_job, &jobs[i]) != 0)
			break;
		started = i;
	}
	for (int i = started + 1; i < threads; i++)
		run_job(&jobs[i]);
	run_job(&jobs[0]);
	for (int i = 1; i <= started; i++)
		pthread_join(tid[i], NULL);
	winding_tree_free(tree);
	return THAW_OK;
}
