/*
 * thermal_validate_body.c — bodies off the lattice's axes for the closed
 * forms of docs/validation.md, section 11: the area Eq. 3.3 sees, a body
 * melting in air, and the photons a body under a distant source absorbs.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "thermal_validate.h"

#include "ice_block.h"

#define TV_PI 3.14159265358979323846

static int lattice_cells(const struct tv_body *b)
{
	/* A turned cube reaches sqrt(3)/2 of its edge from the centre. */
	return b->shape == TV_SPHERE ? b->across + 4 : (int)ceil(1.8 * b->across) + 4;
}

/* Body coordinates of a point relative to the centre: turned about z,
 * then about x, by the angle. */
static void to_body(const struct tv_body *b, const double p[3], double q[3])
{
	double a = b->angle * TV_PI / 180.0, c = cos(a), s = sin(a);
	double u = c * p[0] + s * p[1], v = -s * p[0] + c * p[1], w = p[2];
	q[0] = u;
	q[1] = c * v + s * w;
	q[2] = -s * v + c * w;
}

static int inside(const struct tv_body *b, const double p[3])
{
	double r = 0.5 * b->across;
	if (b->shape == TV_SPHERE)
		return p[0] * p[0] + p[1] * p[1] + p[2] * p[2] < r * r;
	double q[3];
	to_body(b, p, q);
	return fabs(q[0]) < r && fabs(q[1]) < r && fabs(q[2]) < r;
}

struct thaw_ice *tv_body_new(const struct tv_body *b)
{
	int n = lattice_cells(b);
	unsigned char *fill = calloc((size_t)n * n * n, 1);
	if (!fill)
		return NULL;
	for (int z = 0; z < n; z++)
		for (int y = 0; y < n; y++)
			for (int x = 0; x < n; x++) {
				double p[3] = {x + 0.5 - 0.5 * n, y + 0.5 - 0.5 * n,
					       z + 0.5 - 0.5 * n};
				fill[((size_t)z * n + y) * n + x] = (unsigned char)inside(b, p);
			}
	struct thaw_ice *ice = ice_block_new(n, n, n, fill, b->size / b->across, b->t0);
	free(fill);
	return ice;
}

double tv_body_area(const struct tv_body *b)
{
	double d = b->size;
	return b->shape == TV_SPHERE ? TV_PI * d * d : 6.0 * d * d;
}

double tv_body_volume(const struct tv_body *b)
{
	double d = b->size;
	return b->shape == TV_SPHERE ? TV_PI * d * d * d / 6.0 : d * d * d;
}

double tv_body_shadow(const struct tv_body *b)
{
	double d = b->size;
	if (b->shape == TV_SPHERE)
		return TV_PI * d * d / 4.0;
	/* A convex body's shadow along y is half of sum |n . y| A over its
	 * faces: the edge^2 times the y components of the three body axes. */
	double a = b->angle * TV_PI / 180.0, c = cos(a), s = sin(a);
	return d * d * (fabs(s) + c * c + fabs(s * c));
}

enum thaw_status tv_air_area(struct thaw_cl *cl, struct thaw_ice *ice, enum thaw_air_area mode,
			     double *area, struct thaw_error *err)
{
	/* One substep of air alone, then the temperatures as they were. */
	size_t bytes = ice->count * sizeof(float);
	float *saved = malloc(bytes ? bytes : 1);
	if (!saved)
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
	memcpy(saved, ice->temperature, bytes);
	const float t0 = 250.0f, t_air = 260.0f, h_air = 10.0f, dt = 1e-3f;
	for (uint32_t i = 0; i < ice->count; i++)
		ice->temperature[i] = t0;
	struct thaw_thermal_params p = {.dt = dt,
					.air_temperature = t_air,
					.air_h = h_air,
					.conduction = THAW_CONDUCTION_NONE,
					.air_area = mode};
	struct thaw_thermal_totals tot = {0};
	enum thaw_status rc = tv_run(cl, ice, &p, 1, 1, &tot, NULL, err);
	memcpy(ice->temperature, saved, bytes);
	free(saved);
	if (!rc)
		*area = tot.heat_in_air / ((double)h_air * (t_air - t0) * dt);
	return rc;
}

static double ice_volume(const struct thaw_ice *ice)
{
	double v = 0.0, h = ice->h;
	for (uint32_t i = 0; i < ice->count; i++)
		if (ice->alive[i])
			v += 1.0 - thaw_ice_energy_ratio(ice, i);
	return v * h * h * h;
}

/* Exposed faces of the live particles, in h^2: a staircase over a smooth
 * surface shows |n|_1 of them per unit of its area (1.5 over a sphere). */
static double exposed_faces(const struct thaw_ice *ice)
{
	const int *d = ice->dims;
	double faces = 0.0;
	for (uint32_t i = 0; i < ice->count; i++) {
		if (!ice->alive[i])
			continue;
		for (int f = 0; f < 6; f++) {
			int c[3] = {ice->ijk[3 * i], ice->ijk[3 * i + 1], ice->ijk[3 * i + 2]};
			c[f / 2] += f % 2 ? 1 : -1;
			int out = c[0] < 0 || c[1] < 0 || c[2] < 0 || c[0] >= d[0] ||
				  c[1] >= d[1] || c[2] >= d[2];
			int32_t j =
				out ? -1 : ice->cell[((size_t)c[2] * d[1] + c[1]) * d[0] + c[0]];
			faces += j < 0 || !ice->alive[j];
		}
	}
	return faces;
}

enum thaw_status tv_melt_run(struct thaw_cl *cl, struct tv_melt *m, struct thaw_error *err)
{
	struct thaw_ice *ice = tv_body_new(&m->body);
	if (!ice)
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
	enum thaw_status rc = THAW_OK;
	struct thaw_thermal_cl *tc = NULL;
	double area = 0.0;
	if ((rc = tv_air_area(cl, ice, m->area, &area, err)))
		goto out;
	m->area0 = area / (tv_body_area(&m->body) *
			   pow(ice->count * pow(ice->h, 3) / tv_body_volume(&m->body), 2.0 / 3.0));
	m->particles = (int)ice->count;
	double v0 = ice_volume(ice);
	double r0 = m->body.shape == TV_SPHERE ? cbrt(3.0 * v0 / (4.0 * TV_PI)) : 0.5 * cbrt(v0);
	double t_m = THAW_KELVIN_0C;
	double v = m->h_air * (m->t_air - t_m) /
		   ((double)ice->density *
		    (ice->latent_heat + ice->heat_capacity * (t_m - m->body.t0)));
	m->t_exact = r0 / v;
	m->t_half_exact = (1.0 - pow(0.5, 1.0 / 3.0)) * r0 / v;
	m->t_90_exact = (1.0 - pow(0.1, 1.0 / 3.0)) * r0 / v;
	struct thaw_thermal_params p = {.dt = m->dt,
					.air_temperature = m->t_air,
					.air_h = m->h_air,
					.air_area = m->area,
					.no_curvature = m->no_curvature};
	int per_call = (int)(m->t_exact / (500.0 * m->dt));
	if (per_call < 1)
		per_call = 1;
	if (cl && (rc = thaw_thermal_cl_create(cl, ice, &tc, err)))
		goto out;
	double t = 0.0, v_prev = v0, t_prev = 0.0, t0 = thaw_now_ms();
	m->t_half = m->t_90 = m->t_melt = -1.0;
	/* At most three times the closed form: a run that never ends fails. */
	for (unsigned done = 0; ice->alive_count > 0 && t < 3.0 * m->t_exact; done += per_call) {
		p.first_step = done;
		rc = tc ? thaw_thermal_cl_step(tc, &p, per_call, NULL, err)
			: thaw_thermal_step_ref(ice, &p, per_call, NULL, err);
		if (!rc && tc)
			rc = thaw_thermal_cl_read(tc, ice, err);
		if (rc)
			goto out;
		t += per_call * (double)m->dt;
		double vol = ice_volume(ice);
		if (m->t_half < 0.0 && vol <= 0.5 * v0) {
			m->t_half = t_prev + (t - t_prev) * (v_prev - 0.5 * v0) / (v_prev - vol);
			/* the smooth body of the volume left, in h^2 */
			double hh = (double)ice->h * ice->h;
			m->rough_half = exposed_faces(ice) * hh /
					(tv_body_area(&m->body) *
					 pow(vol / tv_body_volume(&m->body), 2.0 / 3.0));
		}
		if (m->t_90 < 0.0 && vol <= 0.1 * v0)
			m->t_90 = t_prev + (t - t_prev) * (v_prev - 0.1 * v0) / (v_prev - vol);
		v_prev = vol;
		t_prev = t;
	}
	m->ms = thaw_now_ms() - t0;
	if (ice->alive_count == 0)
		m->t_melt = t;
out:
	thaw_thermal_cl_destroy(tc);
	ice_block_free(ice);
	return rc;
}

enum thaw_status tv_shadow_run(struct thaw_cl *cl, struct tv_shadow *s, struct thaw_error *err)
{
	struct thaw_ice *ice = tv_body_new(&s->body);
	if (!ice)
		return thaw_error_set(err, THAW_ERR_NOMEM, NULL, 0, 0, NULL, "out of memory");
	int n = ice->dims[0];
	double h = ice->h, side = n * h;
	/* The lattice body's own shadow: the columns along y holding ice. */
	uint32_t columns = 0;
	for (int z = 0; z < n; z++)
		for (int x = 0; x < n; x++) {
			int any = 0;
			for (int y = 0; y < n && !any; y++)
				any = ice->cell[((size_t)z * n + y) * n + x] >= 0;
			columns += (uint32_t)any;
		}
	s->lattice = columns * h * h / tv_body_shadow(&s->body);
	/* Cold ice, so nothing melts: each particle only counts its photons. */
	const float t_s = 1000.0f, dt = 1e-3f;
	float panel = (float)(0.95 * side);
	struct thaw_scene_source src = {
		.shape = THAW_SOURCE_RECTANGLE,
		.center = {ice->origin[0] + 0.5f * (float)side, ice->origin[1] + 1.2f * (float)side,
			   ice->origin[2] + 0.5f * (float)side},
		.normal = {0.0f, -1.0f, 0.0f},
		.size = {panel, panel},
		.temperature = t_s,
		.emissivity = 1.0f,
		.photons = s->photons,
	};
	struct thaw_thermal_params p = {.dt = dt,
					.air_temperature = 100.0f,
					.air_h = 0.0f,
					.conduction = THAW_CONDUCTION_NONE,
					.sources = &src,
					.source_count = 1,
					.seed = 7};
	struct thaw_thermal_totals tot = {0};
	enum thaw_status rc = tv_run(cl, ice, &p, s->steps, s->steps, &tot, NULL, err);
	if (!rc) {
		double flux = tot.photon_emitted / ((double)panel * panel); /* J/m^2 over the run */
		s->ratio = tot.heat_in_photons / (tv_body_shadow(&s->body) * flux);
	}
	ice_block_free(ice);
	return rc;
}
