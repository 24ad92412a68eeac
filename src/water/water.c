/*
 * water.c — the setup both water paths share (params -> kernel constants),
 * the host state, and the queries: budget, spheres, adding particles.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "water_priv.h"

/* Grid cells beyond this would cost more memory than the particles. */
#define WATER_MAX_CELLS (1u << 26)
/* Particle slots: the quanta of a full buffer must fit the scan's uint. */
#define WATER_MAX_CAPACITY (1u << 26)
#define WATER_PI	   3.14159265358979323846

struct water_lattice water_lattice_of(const struct thaw_ice *ice)
{
	struct water_lattice l = {{0, 0, 0}, {0, 0, 0}, 0, 0, 0, 0, 0};
	if (!ice)
		return l;
	l.lowest_row = ice->count ? ice->dims[1] : 0;
	l.highest_row = 0;
	for (uint32_t i = 0; i < ice->count; i++) {
		if (ice->ijk[3 * i + 1] < l.lowest_row)
			l.lowest_row = ice->ijk[3 * i + 1];
		if (ice->ijk[3 * i + 1] > l.highest_row)
			l.highest_row = ice->ijk[3 * i + 1];
	}
	for (int a = 0; a < 3; a++) {
		l.dims[a] = ice->dims[a];
		l.origin[a] = ice->origin[a];
	}
	l.h = ice->h;
	l.count = ice->count;
	l.v_d = ice->count ? thaw_thermal_melt_volume(ice) : 0.0f;
	return l;
}

/* v = 0 means default d; otherwise it must lie in [lo, hi]. */
static enum thaw_status knob(float *v, float d, double lo, double hi, const char *name,
			     struct thaw_error *err)
{
	if (*v == 0.0f) {
		*v = d;
		return THAW_OK;
	}
	if (!isfinite(*v) || *v < lo || *v > hi)
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, name,
				      "water: %s must be in [%g, %g] (0 = default), got %g", name,
				      lo, hi, *v);
	return THAW_OK;
}

/* The physical viscosity: the default for 0, none with the flag. */
static enum thaw_status viscosity(struct thaw_water_params *p, struct thaw_error *err)
{
	if (!(p->flags & THAW_WATER_NO_VISCOSITY))
		return knob(&p->viscosity, THAW_WATER_VISCOSITY, 0.0, 1.0, "viscosity", err);
	if (p->viscosity != 0.0f)
		return thaw_error_set(
			err, THAW_ERR_RANGE, NULL, 0, 0, "viscosity",
			"water: viscosity must be 0 with THAW_WATER_NO_VISCOSITY, got %g",
			p->viscosity);
	return THAW_OK;
}

/* Default walls around the ice: x/z extent tripled about the lattice's
 * centre, floor under the lowest particle, top twice the lattice height
 * above it. */
static void default_bounds(const struct water_lattice *lat, float *bmin, float *bmax)
{
	for (int a = 0; a < 3; a++) {
		float ext = lat->dims[a] * lat->h, c = lat->origin[a] + 0.5f * ext;
		bmin[a] = c - 1.5f * ext;
		bmax[a] = c + 1.5f * ext;
	}
	bmin[1] = lat->origin[1] + lat->lowest_row * lat->h;
	bmax[1] = bmin[1] + 2.0f * lat->dims[1] * lat->h;
}

/* The highest a drop can fall, m: from the top of the ice to the floor,
 * since water is only born on the ice (ice only melts, so its top only
 * sinks); without ice, the whole domain height.  Water placed by hand above
 * the ice should set sound_speed. */
static float fall_height(const struct water_lattice *lat, const struct thaw_water_params *p)
{
	float height = p->bounds_max[1] - p->bounds_min[1];
	if (!lat->count)
		return height;
	float top = lat->origin[1] + (float)(lat->highest_row + 1) * lat->h;
	return fminf(height, fmaxf(top - p->bounds_min[1], lat->h));
}

static enum thaw_status resolve(const struct water_lattice *lat, struct thaw_water_params *p,
				struct thaw_error *err)
{
	enum thaw_status rc;
	int ice = lat->count > 0;
	if (!ice && !(p->particle_volume > 0.0f))
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, "particle_volume",
				      "water: without ice, particle_volume must be given");
	if ((rc = knob(&p->particle_volume, lat->v_d, 1e-18, 1.0, "particle_volume", err)) ||
	    (rc = knob(&p->support, 2.4f, 1.5, 4.0, "support", err)) || (rc = viscosity(p, err)) ||
	    (rc = knob(&p->alpha, 0.04f, 0.0, 1.0, "alpha", err)) ||
	    (rc = knob(&p->cfl, 0.4f, 1e-3, 1.0, "cfl", err)) ||
	    (rc = knob(&p->flow_speed, THAW_WATER_FLOW_SPEED, 1e-6, 100.0, "flow_speed", err)) ||
	    (rc = knob(&p->launch_speed, THAW_WATER_LAUNCH_SPEED, 0.0, 100.0, "launch_speed",
		       err)) ||
	    (rc = knob(&p->rest_speed, 0.05f, 1e-6, 100.0, "rest_speed", err)) ||
	    (rc = knob(&p->gravity, (float)THAW_GRAVITY, 0.0, 1000.0, "gravity", err)))
		return rc;
	float dx = cbrtf(p->particle_volume);
	if ((rc = knob(&p->k_water,
		       THAW_WATER_SURFACE_TENSION / (1.5f * THAW_WATER_REST_DENSITY * dx), 0.0, 1e6,
		       "k_water", err)) ||
	    (rc = knob(&p->k_ice, 2.0f * p->k_water, 0.0, 1e6, "k_ice", err)))
		return rc;
	int zero_box = 1;
	for (int a = 0; a < 3; a++)
		zero_box &= p->bounds_min[a] == 0.0f && p->bounds_max[a] == 0.0f;
	if (zero_box && !ice)
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, "bounds",
				      "water: without ice, the bounds must be given");
	if (zero_box)
		default_bounds(lat, p->bounds_min, p->bounds_max);
	float radius = p->support * dx;
	for (int a = 0; a < 3; a++)
		if (!isfinite(p->bounds_min[a]) || !isfinite(p->bounds_max[a]) ||
		    !(p->bounds_max[a] - p->bounds_min[a] >= radius))
			return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, "bounds",
					      "water: bounds must span at least R = %g m on every "
					      "axis (axis %d: %g .. %g)",
					      radius, a, p->bounds_min[a], p->bounds_max[a]);
	float fall = fall_height(lat, p);
	if ((rc = knob(&p->sound_speed, 10.0f * sqrtf(2.0f * fmaxf(p->gravity, 1e-3f) * fall), 1e-3,
		       1e5, "sound_speed", err)))
		return rc;
	if (p->capacity == 0) {
		uint32_t c = 4 * lat->count;
		p->capacity = c > 4096 ? c : 4096;
	}
	if (p->capacity > WATER_MAX_CAPACITY)
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, "capacity",
				      "water: capacity must be at most %u, got %u",
				      WATER_MAX_CAPACITY, p->capacity);
	if (p->max_substeps == 0)
		p->max_substeps = THAW_WATER_MAX_SUBSTEPS;
	if (p->max_substeps < 0)
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, "max_substeps",
				      "water: max_substeps must be >= 1, got %d", p->max_substeps);
	/* A fall of z takes about z / (R/2) rounds (docs/water.md); 64 covers
	 * the default scene's 2.9 cm at 0.9 mm particles twice over. */
	if (p->max_coast_rounds == 0)
		p->max_coast_rounds = 64;
	if (p->max_coast_rounds < 1 || p->max_coast_rounds > 100000)
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, "max_coast_rounds",
				      "water: max_coast_rounds must be in [1, 100000], got %d",
				      p->max_coast_rounds);
	if (p->solver != THAW_WATER_WCSPH && p->solver != THAW_WATER_DFSPH)
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, "solver",
				      "water: solver must be %d (WCSPH) or %d (DFSPH), got %d",
				      THAW_WATER_WCSPH, THAW_WATER_DFSPH, p->solver);
	/* DFSPH's stopping rules, SPlisHSPlasH's: a mean density error of
	 * 0.01 % and a mean divergence of 0.1 % of rho0 per step */
	if ((rc = knob(&p->density_error, 1e-4f, 1e-6, 0.1, "density_error", err)) ||
	    (rc = knob(&p->divergence_error, 1e-3f, 1e-6, 1.0, "divergence_error", err)))
		return rc;
	if (p->max_iterations == 0)
		p->max_iterations = 100;
	if (p->max_iterations < 1 || p->max_iterations > 10000)
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, "max_iterations",
				      "water: max_iterations must be in [1, 10000], got %d",
				      p->max_iterations);
	if (p->flags & ~(THAW_WATER_NO_TENSION | THAW_WATER_NO_TRANSFER | THAW_WATER_SLIP_FLOOR |
			 THAW_WATER_NO_COAST | THAW_WATER_NO_VISCOSITY))
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, "flags",
				      "water: unknown flags 0x%x", (unsigned)p->flags);
	return THAW_OK;
}

/* Over the cubic lattice of unit spacing, support s: the sum of the
 * continuously normalised Wendland kernel (1.034 at 2, 1.017 at 2.4, 1.003
 * at 3) into *w, and the moment sum g y^2 of its gradient, which is 1 in
 * the continuum (0.982, 0.985, 1.001) into *g. */
static void lattice_sums(double s, double *w, double *g)
{
	int n = (int)s + 1;
	*w = *g = 0.0;
	for (int z = -n; z <= n; z++)
		for (int y = -n; y <= n; y++)
			for (int x = -n; x <= n; x++) {
				double q = sqrt((double)(x * x + y * y + z * z)) / s;
				if (q >= 1.0)
					continue;
				*w += 21.0 / (2.0 * WATER_PI * s * s * s) * pow(1.0 - q, 4.0) *
				      (1.0 + 4.0 * q);
				*g += 210.0 / (WATER_PI * pow(s, 5.0)) * pow(1.0 - q, 3.0) * y * y;
			}
}

enum thaw_status water_setup(const struct water_lattice *lat, const struct thaw_water_params *in,
			     struct thaw_water *w, struct thaw_water_k *k, struct thaw_error *err)
{
	struct thaw_water_params p = in ? *in : (struct thaw_water_params){0};
	enum thaw_status rc = resolve(lat, &p, err);
	if (rc)
		return rc;
	/* Double here, one rounding to float at the end, for both paths. */
	double vol = p.particle_volume;
	int e;
	frexp(vol, &e); /* vol = m 2^e, m in [0.5, 1) */
	double quantum = ldexp(1.0, e - 21);
	double dx = cbrt(vol), radius = p.support * dx, hs = 0.5 * radius;
	double c = p.sound_speed, rho0 = THAW_WATER_REST_DENSITY;
	double nu = p.viscosity + p.alpha * c * radius / 20.0;
	double eps = 0.5 * dx;
	/* Speed cap: twice the fastest drop, one launched and fallen the
	 * whole fall height.  Only a splash the pressure or contact force
	 * makes from nothing could pass it (the scene test's bound is below
	 * it, so such a splash still fails there); capping at c instead
	 * halved the CFL step for speeds no drop reaches. */
	double v_fall = sqrt(2.0 * fmax(p.gravity, 1e-3) * fall_height(lat, &p)) + p.launch_speed;
	double v_cap = fmin(c, 2.0 * v_fall);
	/* Substep bounds: CFL on R/2 with every speed below v_cap, viscous
	 * diffusion, and the largest pull Eq. 3.14 can give (about 60
	 * neighbours at r = eps, where k r / (r^2 + eps^2) peaks at k / 2 eps). */
	double dt_cfl = p.cfl * hs / (c + v_cap);
	double dt_visc = nu > 0.0 ? 0.125 * hs * hs / nu : INFINITY;
	double a_max = p.gravity + 30.0 * (p.k_water + p.k_ice) / eps;
	double dt_force = 0.25 * sqrt(hs / fmax(a_max, 1e-9));
	double dt_max = fmin(dt_cfl, fmin(dt_visc, dt_force));
	/* DFSPH has no speed of sound: its contact forces take v_cap's
	 * stiffness, v_cap^2 / (10 r0), and its step is the flow's CFL
	 * (water_dfsph_dt) below dt_max = the viscous bound and half a
	 * period of the stiffest contact (below) */
	int dfsph = p.solver == THAW_WATER_DFSPH;
	double c_contact = dfsph ? v_cap : c, dt_contact = INFINITY;
	thaw_log_verbose("water: dt_max %.3g s = min(CFL %.3g (c %.3g, v_cap %.3g m/s), viscous "
			 "%.3g, force %.3g (a_max %.3g m/s^2))",
			 dt_max, dt_cfl, c, v_cap, dt_visc, dt_force, a_max);

	int32_t gd[3];
	double cells = 1.0;
	for (int a = 0; a < 3; a++) {
		double span = (double)p.bounds_max[a] - p.bounds_min[a];
		gd[a] = (int32_t)fmax(1.0, ceil(span / radius - 1e-6));
		cells *= gd[a];
	}
	if (cells > WATER_MAX_CELLS)
		return thaw_error_set(
			err, THAW_ERR_RANGE, NULL, 0, 0, "bounds",
			"water: the neighbour grid would have %.0f cells (at most %u): "
			"shrink the bounds or raise particle_volume",
			cells, WATER_MAX_CELLS);

	*k = (struct thaw_water_k){0};
	for (int a = 0; a < 3; a++) {
		k->lat[a] = lat->count ? lat->dims[a] : 0;
		k->lorigin[a] = lat->origin[a];
		k->bmin[a] = p.bounds_min[a];
		k->bmax[a] = p.bounds_max[a];
		k->gdims[a] = gd[a];
	}
	k->h_ice = lat->count ? lat->h : 0.0f;
	k->inv_h_ice = lat->count ? (float)(1.0 / lat->h) : 0.0f;
	k->ice_count = lat->count;
	k->quantum = (float)quantum;
	k->inv_quantum = (float)(1.0 / quantum);
	k->nd = (int32_t)llround(vol / quantum);
	k->film_floor = k->nd / 16;
	k->launch_speed = p.launch_speed;
	k->rest_speed2 = p.rest_speed * p.rest_speed;
	k->dx = (float)dx;
	k->radius = (float)radius;
	k->inv_radius = (float)(1.0 / radius);
	k->radius2 = (float)(radius * radius);
	/* Normalise the kernel by its sum over a cubic lattice of spacing dx,
	 * so water at rest on that lattice has rho0 exactly: the continuous
	 * normalisation alone leaves it 1.7 % dense at support 2.4, which
	 * Tait turns into four times the hydrostatic pressure of a 10 cm
	 * column, and a column released from a lattice explodes.  The
	 * gradient is normalised by its own lattice moment, so the discrete
	 * pressure gradient of a linear field is exact there (else a column
	 * at rest needs 3 % more pressure than rho g depth to stand). */
	double lat_w, lat_g;
	lattice_sums(p.support, &lat_w, &lat_g);
	k->w_norm = (float)(21.0 / (2.0 * WATER_PI * radius * radius * radius) / lat_w);
	k->g_norm = (float)(210.0 / (WATER_PI * pow(radius, 5.0)) / lat_g);
	k->rho0 = (float)rho0;
	k->mass_q = (float)(rho0 * quantum);
	k->mass_ice = lat->count ? (float)(rho0 * lat->h * lat->h * lat->h) : 0.0f;
	k->eos_b = (float)(rho0 * c * c / 7.0);
	k->nu = (float)nu;
	/* The floor's no-slip friction takes the physical viscosity only: the
	 * alpha term is a numerical damping, 100-200 times water's nu in
	 * the dam break, and as wall friction it would stop a thin sheet (see
	 * thaw_water_image_force). */
	k->nu_wall = (p.flags & THAW_WATER_SLIP_FLOOR) ? 0.0f : p.viscosity;
	k->eta2 = (float)(0.01 * hs * hs);
	k->k_water = p.k_water;
	k->k_ice = p.k_ice;
	k->eps2 = (float)(eps * eps);
	k->tie2 = (float)(1e-6 * radius * radius);
	/* Contact stiffness a = c^2 / (10 r0): at full overlap that is far
	 * above any weight it has to hold, and its frequency sqrt(2 a / r0)
	 * stays below 0.5 / dt_cfl; damp = that frequency (about critical). */
	double r0s[3] = {0.5 * dx, 0.5 * (lat->count ? lat->h : dx) + 0.5 * dx, 0.7 * dx};
	float *dst[3][3] = {{&k->wall_r0, &k->wall_a, &k->wall_damp},
			    {&k->ice_r0, &k->ice_a, &k->ice_damp},
			    {&k->water_r0, &k->water_a, &k->water_damp}};
	for (int i = 0; i < 3; i++) {
		double a = c_contact * c_contact / (10.0 * r0s[i]);
		/* Between water particles the contact only has to beat Eq.
		 * 3.14's pull and one drop's weight; at c^2 / (10 r0) two drops
		 * shed into one cell in one call part at metres per second (it
		 * stores a r0 / 3 per unit mass).  Twenty times that load parts
		 * them at ~0.4 m/s. */
		if (i == 2)
			a = fmin(a, 20.0 * (p.gravity + p.k_water / (2.0 * eps)));
		*dst[i][0] = (float)r0s[i];
		*dst[i][1] = (float)a;
		*dst[i][2] = (float)sqrt(2.0 * a / r0s[i]);
		dt_contact = fmin(dt_contact, 0.5 / sqrt(2.0 * a / r0s[i]));
	}
	if (dfsph) {
		dt_max = fmin(dt_visc, dt_contact);
		thaw_log_verbose("water: DFSPH dt_hi %.3g s = min(viscous %.3g, contact %.3g)",
				 dt_max, dt_visc, dt_contact);
	}
	k->gravity = p.gravity;
	k->v_cap = (float)v_cap;
	k->dt = (float)dt_max;
	k->ncells = (thaw_u32)cells;
	water_grid_fit(k, 0);
	k->capacity = p.capacity;
	k->flags = p.flags;

	w->params = p;
	w->capacity = p.capacity;
	w->quantum = k->quantum;
	w->nd = k->nd;
	w->dx = k->dx;
	w->radius = k->radius;
	w->dt_max = (float)dt_max;
	return THAW_OK;
}

void water_setup_call(struct thaw_water_k *k, const struct thaw_water *w, float dt, int *substeps)
{
	k->call = w->calls;
	k->count0 = w->count;
	double f = k->h_ice > 0.0f ? 1.0 - exp(-(double)w->params.flow_speed * dt / k->h_ice) : 0.0;
	k->flow_q16 = (int32_t)fmin(floor(f * 65536.0), 65536.0);
	water_grid_fit(k, w->grid_fit);
	int n = 0;
	k->dt = w->dt_max;
	if (dt > 0.0f) {
		/* a call of exactly n stable substeps must not round up to n + 1 */
		double need = ceil((double)dt / w->dt_max * (1.0 - 1e-6));
		if (need <= w->params.max_substeps) {
			n = need < 1.0 ? 1 : (int)need;
			k->dt = (float)((double)dt / n);
		} else {
			n = w->params.max_substeps;
		}
	}
	*substeps = n;
}

void water_grid_fit(struct thaw_water_k *k, uint32_t n)
{
	uint32_t want = WATER_MIN_BUCKETS;
	int bits = WATER_MIN_BUCKET_BITS;
	while (want < k->ncells && want / 2 < n) {
		want <<= 1;
		bits++;
	}
	if ((uint64_t)want * WATER_GRID_SLACK >= k->ncells) {
		k->hashed = 0;
		k->nbuckets = k->ncells;
		k->bucket_shift = 0;
	} else {
		k->hashed = 1;
		k->nbuckets = want;
		k->bucket_shift = (thaw_u32)(32 - bits);
	}
}

uint32_t water_grid_slots(const struct thaw_water_k *base)
{
	struct thaw_water_k k = *base;
	water_grid_fit(&k, base->capacity);
	return k.nbuckets + 2;
}

uint32_t water_claim_count(const struct water_lattice *lat)
{
	if (!lat->count)
		return 1;
	return (uint32_t)(lat->dims[0] + 2) * (uint32_t)(lat->dims[1] + 2) *
	       (uint32_t)(lat->dims[2] + 2);
}

void thaw_water_free(struct thaw_water *w)
{
	if (!w)
		return;
	struct thaw_water_work *wk = w->work;
	if (wk) {
		free(wk->pos2);
		free(wk->vel2);
		free(wk->vq2);
		free(wk->tag);
		free(wk->tag2);
		free(wk->key);
		free(wk->sorted);
		free(wk->cell_start);
		free(wk->fill);
		free(wk->density);
		free(wk->prho2);
		free(wk->delta);
		free(wk->flags);
		free(wk->claim);
		float *df[] = {wk->factor, wk->acc, wk->acc_np, wk->pi,
			       wk->pi_v,   wk->src, wk->err,	wk->gather};
		for (size_t i = 0; i < sizeof(df) / sizeof(df[0]); i++)
			free(df[i]);
		free(wk->nbrs);
		free(wk->list_n);
		free(wk->lb);
		free(wk->lj);
		free(wk->lme);
		free(wk->lmh);
		free(wk);
	}
	free(w->pos);
	free(w->vel);
	free(w->vq);
	free(w->ice_vq);
	free(w->ice_carry);
	free(w);
}

/* Host bytes thaw_water_create allocates below, array by array. */
static uint64_t create_bytes(const struct thaw_water *w, const struct thaw_water_work *wk)
{
	uint64_t cap = w->capacity, ni = (uint64_t)wk->lat.count + 1;
	uint64_t nc = water_grid_slots(&wk->base);
	uint64_t per_slot = 2 * 3 * (sizeof(*w->pos) + sizeof(*w->vel)) + 2 * sizeof(*w->vq) +
			    sizeof(*wk->tag) + sizeof(*wk->tag2) + sizeof(*wk->key) +
			    sizeof(*wk->sorted) + sizeof(*wk->density) + sizeof(*wk->prho2);
	uint64_t per_ice = sizeof(*w->ice_vq) + sizeof(*w->ice_carry) + sizeof(*wk->delta) +
			   sizeof(*wk->flags);
	if (w->params.solver == THAW_WATER_DFSPH)
		per_slot += 20 * sizeof(float) + sizeof(*wk->nbrs) + sizeof(*wk->list_n);
	return sizeof(*w) + sizeof(*wk) + cap * per_slot + ni * per_ice +
	       nc * (sizeof(*wk->cell_start) + sizeof(*wk->fill)) +
	       (uint64_t)water_claim_count(&wk->lat) * sizeof(*wk->claim);
}

enum thaw_status thaw_water_params_check(const struct thaw_ice *ice,
					 const struct thaw_water_params *p,
					 struct thaw_water_params *resolved, uint64_t *bytes,
					 struct thaw_error *err)
{
	struct thaw_water *w = calloc(1, sizeof(*w));
	struct thaw_water_work *wk = calloc(1, sizeof(*wk));
	enum thaw_status rc = THAW_OK;
	if (!w || !wk) {
		rc = thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
		goto out;
	}
	wk->lat = water_lattice_of(ice);
	if ((rc = water_setup(&wk->lat, p, w, &wk->base, err)))
		goto out;
	if (resolved)
		*resolved = w->params;
	if (bytes)
		*bytes = create_bytes(w, wk);
out:
	free(w);
	free(wk);
	return rc;
}

enum thaw_status thaw_water_create(const struct thaw_ice *ice, const struct thaw_water_params *p,
				   struct thaw_water **out, struct thaw_error *err)
{
	*out = NULL;
	if (ice && ice->count &&
	    (!ice->ijk || !ice->cell || !ice->water || !ice->alive || !(ice->h > 0.0f)))
		return thaw_error_set(err, THAW_ERR_USAGE, NULL, 0, 0, NULL,
				      "water: ice has %u particles but missing arrays or h",
				      ice->count);
	struct thaw_water *w = calloc(1, sizeof(*w));
	struct thaw_water_work *wk = calloc(1, sizeof(*wk));
	if (!w || !wk) {
		free(w);
		free(wk);
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
	}
	w->work = wk;
	wk->lat = water_lattice_of(ice);
	enum thaw_status rc = water_setup(&wk->lat, p, w, &wk->base, err);
	if (rc)
		goto err_w;
	size_t cap = w->capacity, ni = wk->lat.count, nc = water_grid_slots(&wk->base);
	w->ice_count = (uint32_t)ni;
	w->pos = calloc(3 * cap, sizeof(float));
	w->vel = calloc(3 * cap, sizeof(float));
	w->vq = calloc(cap, sizeof(uint32_t));
	w->ice_vq = calloc(ni + 1, sizeof(int32_t));
	w->ice_carry = calloc(ni + 1, sizeof(float));
	wk->pos2 = calloc(3 * cap, sizeof(float));
	wk->vel2 = calloc(3 * cap, sizeof(float));
	wk->vq2 = calloc(cap, sizeof(uint32_t));
	wk->tag = calloc(cap, sizeof(uint32_t));
	wk->tag2 = calloc(cap, sizeof(uint32_t));
	wk->key = calloc(cap, sizeof(uint32_t));
	wk->sorted = calloc(cap, sizeof(uint32_t));
	wk->cell_start = calloc(nc, sizeof(uint32_t));
	wk->fill = calloc(nc, sizeof(uint32_t));
	wk->density = calloc(cap, sizeof(float));
	wk->prho2 = calloc(cap, sizeof(float));
	wk->delta = calloc(ni + 1, sizeof(int32_t));
	wk->flags = calloc(ni + 1, 1);
	wk->claim_n = water_claim_count(&wk->lat);
	wk->claim = calloc(wk->claim_n, sizeof(uint32_t));
	if (!wk->claim || !w->pos || !w->vel || !w->vq || !w->ice_vq || !w->ice_carry ||
	    !wk->pos2 || !wk->vel2 || !wk->vq2 || !wk->tag || !wk->tag2 || !wk->key ||
	    !wk->sorted || !wk->cell_start || !wk->fill || !wk->density || !wk->prho2 ||
	    !wk->delta || !wk->flags) {
		rc = thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
		goto err_w;
	}
	if (w->params.solver == THAW_WATER_DFSPH) {
		wk->factor = calloc(cap, sizeof(float));
		wk->acc = calloc(3 * cap, sizeof(float));
		wk->acc_np = calloc(3 * cap, sizeof(float));
		wk->pi = calloc(cap, sizeof(float));
		wk->pi_v = calloc(cap, sizeof(float));
		wk->src = calloc(cap, sizeof(float));
		wk->err = calloc(cap, sizeof(float));
		wk->gather = calloc(cap, sizeof(float));
		wk->nbrs = calloc(cap, sizeof(uint32_t));
		wk->list_n = calloc(cap, sizeof(uint32_t));
		wk->lb = calloc(6 * (size_t)cap, sizeof(float));
		if (!wk->factor || !wk->acc || !wk->acc_np || !wk->pi || !wk->pi_v || !wk->src ||
		    !wk->err || !wk->gather || !wk->nbrs || !wk->list_n || !wk->lb ||
		    water_dfsph_lists_grow(w, 1024, 64)) {
			rc = thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
			goto err_w;
		}
	}
	*out = w;
	return THAW_OK;

err_w:
	thaw_water_free(w);
	return rc;
}

enum thaw_status thaw_water_add(struct thaw_water *w, uint32_t n, const float *pos,
				const float *vel, const float *volume, struct thaw_error *err)
{
	if (!w || (n && !pos))
		return thaw_error_set(err, THAW_ERR_USAGE, NULL, 0, 0, NULL,
				      "water: nothing to add");
	if (n > w->capacity - w->count)
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, "capacity",
				      "water: %u particles do not fit (%u of %u slots used)", n,
				      w->count, w->capacity);
	for (uint32_t i = 0; volume && i < n; i++) {
		double q = volume[i] / w->quantum;
		if (!(q >= 0.5 && q < 2147483647.0))
			return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, "volume",
					      "water: particle volume %g m^3 out of range",
					      volume[i]);
	}
	const struct thaw_water_k *k = &w->work->base;
	for (uint32_t i = 0; i < n; i++) {
		uint32_t s = w->count + i;
		thaw_f3 p = thaw_water_clamp_domain(
			k, thaw_f3_make(pos[3 * i], pos[3 * i + 1], pos[3 * i + 2]));
		thaw_f3 v = vel ? thaw_f3_make(vel[3 * i], vel[3 * i + 1], vel[3 * i + 2])
				: thaw_f3_make(0.0f, 0.0f, 0.0f);
		uint32_t q = volume ? (uint32_t)llround(volume[i] / w->quantum) : (uint32_t)w->nd;
		thaw_water_put_particle(s, p, v, q, s, w->pos, w->vel, w->vq, w->work->tag);
	}
	w->count += n;
	return THAW_OK;
}

enum thaw_status thaw_water_budget(const struct thaw_ice *ice, const struct thaw_water *w,
				   struct thaw_water_budget *b, struct thaw_error *err)
{
	if (!w || !b || (ice && ice->count != w->ice_count) || (!ice && w->ice_count))
		return thaw_error_set(err, THAW_ERR_RANGE, NULL, 0, 0, NULL,
				      "water: budget needs the ice the water was made with");
	*b = (struct thaw_water_budget){0};
	if (ice && ice->count) {
		double v_d = thaw_thermal_melt_volume(ice);
		for (uint32_t i = 0; i < ice->count; i++) {
			if (ice->alive[i])
				b->ice += v_d * (1.0 - (double)thaw_ice_energy_ratio(ice, i));
			b->virtual_water += (double)ice->water[i] + (double)w->ice_carry[i];
		}
	}
	for (uint32_t p = 0; p < w->count; p++)
		b->particles += (double)w->vq[p] * w->quantum;
	b->total = b->ice + b->virtual_water + b->particles;
	return THAW_OK;
}

uint32_t thaw_water_spheres(const struct thaw_water *w, float *out, uint32_t max)
{
	uint32_t n = w->count < max ? w->count : max;
	for (uint32_t p = 0; p < n; p++)
		thaw_water_sphere(&w->work->base, p, w->pos, w->vq, out);
	return n;
}

int water_dfsph_lists_grow(struct thaw_water *w, uint32_t slots, uint32_t stride)
{
	struct thaw_water_work *wk = w->work;
	size_t entries = (size_t)slots * stride;
	free(wk->lj), free(wk->lme), free(wk->lmh);
	wk->lj = malloc(entries * sizeof(uint32_t));
	wk->lme = malloc(3 * entries * sizeof(float));
	wk->lmh = malloc(3 * entries * sizeof(float));
	int ok = wk->lj && wk->lme && wk->lmh;
	wk->stride = ok ? stride : 0;
	wk->list_slots = ok ? slots : 0;
	thaw_log_verbose("water: DFSPH neighbour lists for %u particles, %u entries each (%.3g MB)",
			 slots, stride, (double)entries * 28.0 / 1e6);
	return !ok;
}

float thaw_water_pressure(const struct thaw_water *w, uint32_t q)
{
	const struct thaw_water_work *wk = w->work;
	float rho = wk->density[q];
	float dt = w->dfsph_dt;
	if (w->params.solver == THAW_WATER_DFSPH) /* pi kept as pi dt^2 */
		return dt > 0.0f ? wk->pi[q] / (dt * dt) * rho * rho : 0.0f;
	return thaw_water_eos(&wk->base, rho);
}
