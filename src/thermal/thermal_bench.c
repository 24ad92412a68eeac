/*
 * thermal_bench.c — `thaw bench thermal`: what each thermal knob costs and
 * what error it buys, for the C twin and the OpenCL path.  Prints Markdown
 * tables (docs/validation.md quotes them); asserts nothing.
 *
 *   thaw bench thermal [--max N] [--quick] [--cube] [--cube-res N] [--no-cl]
 *                      [--only TABLE]
 *
 * --max N caps the particle count of the timing table (default 1000000),
 * --quick keeps every table small (a few seconds), --cube adds the melt
 * time of the default cube scene (at N voxels a side, default its 32),
 * --no-cl runs the C twin alone, --only
 * prints one table: timing, resolution, profile, dt, closed, photons,
 * surface (bodies melting in air against resolution, both forms of Eq.
 * 3.3's dA) or cube.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "thaw/bench.h"
#include "thermal_validate.h"

#include "ice_block.h"

struct bench {
	FILE *out;
	struct thaw_cl *cl;
	long max;
	int quick;
	int cube_res; /* voxels along the cube's edge */
};

/* A source like the default scene's, beside a cube of `edge` 1 mm voxels. */
static struct thaw_scene_source bench_source(int edge)
{
	float e = edge * 0.001f;
	return (struct thaw_scene_source){.shape = THAW_SOURCE_SPHERE,
					  .center = {1.7f * e, 2.3f * e, e},
					  .radius = e / 3.0f,
					  .temperature = 1200.0f,
					  .emissivity = 0.9f,
					  .photons = 16384};
}

/* ms per step of one configuration on one path; -1 when it fails. */
static double time_steps(struct thaw_cl *cl, int edge, const struct thaw_thermal_params *p)
{
	struct thaw_ice *ice = ice_block_new(edge, edge, edge, NULL, 0.001f, 263.15f);
	struct thaw_thermal_cl *tc = NULL;
	struct thaw_thermal_totals t = {0};
	struct thaw_thermal_params q = *p;
	struct thaw_error err = {0};
	double ms = -1.0;
	if (!ice || (cl && thaw_thermal_cl_create(cl, ice, &tc, &err)))
		goto out;
	/* About 2e7 particle-steps a pass, at least 3, after one warm-up
	 * step (the first CL launches compile and map). */
	int steps = (int)(2e7 / ice->count);
	steps = steps < 3 ? 3 : steps > 300 ? 300 : steps;
	/* Best of three: the machine is shared, and a slow run is noise. */
	for (int pass = 0; pass < 4; pass++) {
		int n = pass ? steps : 1;
		double t0 = thaw_now_ms();
		enum thaw_status rc = tc ? thaw_thermal_cl_step(tc, &q, n, &t, &err)
					 : thaw_thermal_step_ref(ice, &q, n, &t, &err);
		if (rc)
			goto out;
		double per = (thaw_now_ms() - t0) / n;
		if (pass && (ms < 0.0 || per < ms))
			ms = per;
		q.first_step += (unsigned)n;
	}
out:
	if (err.code)
		thaw_error_print(&err, stderr);
	thaw_thermal_cl_destroy(tc);
	ice_block_free(ice);
	return err.code ? -1.0 : ms;
}

static void timing(struct bench *b)
{
	static const int edges[] = {10, 22, 46, 100}; /* 1000, 10648, 97336, 1000000 */
	fprintf(b->out,
		"\n### Time per step against particle count\n\n"
		"Solid cubes of 1 mm ice at -10 °C in 20 °C air, dt = 0.05 s (one substep: the "
		"limit is 0.14 s). `+ photons`: a 1200 K sphere beside the cube, 16384 photons "
		"a step. ms per step, best of three calls of many steps.\n\n"
		"| particles | path | air only | + sph conduction (default) | + photons | "
		"thesis r_e = 2h + photons |\n|---:|---|---:|---:|---:|---:|\n");
	for (size_t e = 0; e < sizeof(edges) / sizeof(edges[0]); e++) {
		int edge = edges[e];
		if ((long)edge * edge * edge > b->max || (b->quick && edge > 22))
			break;
		struct thaw_scene_source src = bench_source(edge);
		struct thaw_thermal_params p[4] = {
			{.dt = 0.05f,
			 .air_temperature = 293.15f,
			 .air_h = 10.0f,
			 .conduction = THAW_CONDUCTION_NONE},
			{.dt = 0.05f, .air_temperature = 293.15f, .air_h = 10.0f},
			{.dt = 0.05f,
			 .air_temperature = 293.15f,
			 .air_h = 10.0f,
			 .sources = &src,
			 .source_count = 1},
			{.dt = 0.05f,
			 .air_temperature = 293.15f,
			 .air_h = 10.0f,
			 .sources = &src,
			 .source_count = 1,
			 .conduction = THAW_CONDUCTION_THESIS},
		};
		for (int path = 0; path < (b->cl ? 2 : 1); path++) {
			fprintf(b->out, "| %d | %s |", edge * edge * edge, path ? "CL" : "C");
			for (int c = 0; c < 4; c++)
				fprintf(b->out, " %.3f |",
					time_steps(path ? b->cl : NULL, edge, &p[c]));
			fprintf(b->out, "\n");
			fflush(b->out);
		}
	}
}

static const struct {
	enum thaw_conduction model;
	float radius;
	int width;
	const char *name;
} slab_models[] = {
	{THAW_CONDUCTION_SPH, 0.0f, 1, "sph, r_e = sqrt(2) h (faces; default)"},
	{THAW_CONDUCTION_THESIS, 0.0f, 1, "thesis, r_e = 2h (default)"},
	{THAW_CONDUCTION_THESIS, 0.0f, 3, "thesis, r_e = 2h, 3 x 3 section"},
	{THAW_CONDUCTION_THESIS, 1.2f, 1, "thesis, r_e = 1.2h (faces)"},
	{THAW_CONDUCTION_SPH, 2.0f, 3, "sph, r_e = 2h, 3 x 3 section"},
};

static void resolution(struct bench *b)
{
	int top = b->quick ? 16 : 64;
	fprintf(b->out,
		"\n### Conduction error against resolution\n\n"
		"Slab at -2 °C, face held at 0 °C, against the erf solution at t = 3.45 s "
		"(delta = 2 sqrt(alpha t) = 4 mm); dt = 0.5 x the limit. Errors relative to "
		"the 2 K step, on the centre column; order from the L2 error of the row "
		"before; ms for the whole run.\n\n"
		"| model | per delta | h (mm) | steps | L2 | Linf | order | C ms | CL ms |\n"
		"|---|---:|---:|---:|---:|---:|---:|---:|---:|\n");
	for (size_t m = 0; m < sizeof(slab_models) / sizeof(slab_models[0]); m++) {
		double prev = 0.0;
		for (int n = 4; n <= top; n *= 2) {
			struct tv_slab s = {.model = slab_models[m].model,
					    .radius = slab_models[m].radius,
					    .per_delta = n,
					    .dt_fraction = 0.5,
					    .width = slab_models[m].width};
			struct tv_slab c = s;
			struct thaw_error err = {0};
			if (tv_slab_run(NULL, &s, &err) ||
			    (b->cl && tv_slab_run(b->cl, &c, &err))) {
				thaw_error_print(&err, stderr);
				continue;
			}
			fprintf(b->out, "| %s | %d | %.4g | %d | %.3e | %.3e | ",
				slab_models[m].name, n, s.h * 1e3, s.steps, s.l2, s.linf);
			if (prev > 0.0)
				fprintf(b->out, "%.2f |", log(prev / s.l2) / log(2.0));
			else
				fprintf(b->out, "– |");
			fprintf(b->out, " %.1f | ", s.ms);
			if (b->cl)
				fprintf(b->out, "%.1f%s |\n", c.ms,
					c.l2 == s.l2 ? "" : " (differs)");
			else
				fprintf(b->out, "– |\n");
			fflush(b->out);
			prev = s.l2;
		}
	}
}

/* T along the slab at 8 per delta: each model against the erf solution. */
static void profile(struct bench *b)
{
	enum { PER = 8, CELLS = 4 * PER + 2, MODELS = 3 };
	static float t[MODELS][CELLS];
	static const int pick[MODELS] = {0, 1, 3}; /* rows of slab_models */
	struct tv_slab s = {0};
	for (int m = 0; m < MODELS; m++) {
		s = (struct tv_slab){.model = slab_models[pick[m]].model,
				     .radius = slab_models[pick[m]].radius,
				     .per_delta = PER,
				     .dt_fraction = 0.5,
				     .width = 1,
				     .profile = t[m]};
		if (tv_slab_run(NULL, &s, NULL))
			return;
	}
	double alpha = 2.22 / (917.0 * 2090.0), tt = 0.004 * 0.004 / (4.0 * alpha);
	fprintf(b->out,
		"\n### Slab profile at 8 per delta\n\n"
		"T - 273.15 K along the slab at t = 3.45 s, C twin.\n\n"
		"| x (mm) | erf solution | sph (default) | thesis r_e = 2h | thesis r_e = 1.2h |\n"
		"|---:|---:|---:|---:|---:|\n");
	for (int x = 0; x < CELLS - PER; x++) {
		double exact = -2.0 * erf(x * s.h / (2.0 * sqrt(alpha * tt)));
		fprintf(b->out, "| %.2f | %.4f | %.4f | %.4f | %.4f |\n", x * s.h * 1e3, exact,
			t[0][x] - THAW_KELVIN_0C, t[1][x] - THAW_KELVIN_0C,
			t[2][x] - THAW_KELVIN_0C);
	}
}

static void time_step(struct bench *b)
{
	static const double frac[] = {0.1, 0.25, 0.5, 0.75, 0.9, 1.0, 2.0, 10.0, 100.0};
	fprintf(b->out,
		"\n### Conduction error against time step\n\n"
		"The slab at 16 per delta (h = 0.25 mm; limit %s), default model, stability "
		"fraction 1 so that dt up to the limit runs as asked; past it the solver "
		"splits each step into substeps below the limit.\n\n"
		"| dt / limit | steps | substeps | L2 | Linf | C ms | CL ms |\n"
		"|---:|---:|---:|---:|---:|---:|---:|\n",
		"h^2 / (6 alpha) = 9.0 ms");
	for (size_t f = 0; f < sizeof(frac) / sizeof(frac[0]); f++) {
		if (b->quick && frac[f] < 0.25)
			continue;
		struct tv_slab s = {.model = THAW_CONDUCTION_SPH,
				    .per_delta = 16,
				    .dt_fraction = frac[f],
				    .width = 1};
		struct tv_slab c = s;
		struct thaw_error err = {0};
		if (tv_slab_run(NULL, &s, &err) || (b->cl && tv_slab_run(b->cl, &c, &err))) {
			thaw_error_print(&err, stderr);
			continue;
		}
		fprintf(b->out, "| %g | %d | %d | %.3e | %.3e | %.1f | ", frac[f], s.steps,
			s.substeps, s.l2, s.linf, s.ms);
		if (b->cl)
			fprintf(b->out, "%.1f |\n", c.ms);
		else
			fprintf(b->out, "– |\n");
	}
}

static void closed_forms(struct bench *b)
{
	fprintf(b->out, "\n### Air and photons against closed forms\n\n"
			"| experiment | setting | C error | CL error |\n|---|---|---:|---:|\n");
	const float hs[] = {5.0f, 10.0f, 20.0f};
	for (int i = 0; i < 3; i++) {
		double e[2] = {NAN, NAN}, bi = 0.0;
		for (int path = 0; path < (b->cl ? 2 : 1); path++) {
			struct tv_lumped l = {.n = 4,
					      .h = 0.001f,
					      .t0 = 243.15f,
					      .t_air = 268.15f,
					      .h_air = hs[i],
					      .dt = 1.0f};
			l.t_end = (float)(2.0 * 917.0 * 2090.0 * 0.004 / (6.0 * 10.0));
			if (tv_lumped_run(path ? b->cl : NULL, &l, NULL) == THAW_OK)
				e[path] = l.worst;
			bi = l.biot;
		}
		fprintf(b->out,
			"| lumped heating, 4^3 cube, 256 s | h_air = %g W/(m^2 K), Bi = "
			"%.4f | %.2e | %.2e |\n",
			hs[i], bi, e[0], e[1]);
	}
	const float dts[] = {2.0f, 1.0f, 0.25f};
	for (int i = 0; i < 3; i++) {
		double e[2] = {NAN, NAN};
		for (int path = 0; path < (b->cl ? 2 : 1); path++) {
			struct tv_ablation a = {.n = 4,
						.depth = 12,
						.layers = 8,
						.h = 0.001f,
						.t_source = 600.0f,
						.dt = dts[i]};
			if (tv_ablation_run(path ? b->cl : NULL, &a, NULL) == THAW_OK)
				e[path] = a.v / a.v_exact - 1.0;
		}
		fprintf(b->out,
			"| ablation, 600 K panel, 1 mm | dt = %g s | %+.2f %% | %+.2f %% |\n",
			dts[i], 100.0 * e[0], 100.0 * e[1]);
	}
}

/* A sphere 20 h from the face of an 8^3 cube: the share of photons it
 * catches against its solid angle, and how unevenly one step's photons
 * fall on the face's 64 particles (rms over mean of their counts). */
static void photon_noise(struct bench *b)
{
	static const int counts[] = {1024, 4096, 16384, 65536, 262144};
	const double pi = 3.14159265358979323846, a = 4.0, d = 20.0;
	double frac = 4.0 * asin(a * a / (a * a + d * d)) / (4.0 * pi);
	fprintf(b->out,
		"\n### Photon count\n\n"
		"A 1200 K sphere 20 voxels from the face of an 8^3 cube of 1 mm voxels (solid "
		"angle %.4f of the sphere's). Share absorbed against it, photons per face "
		"particle and step, their rms spread over the face, C ms per step.\n\n"
		"| photons a step | share absorbed, error | per face particle | spread | C ms |\n"
		"|---:|---:|---:|---:|---:|\n",
		frac);
	for (size_t c = 0; c < sizeof(counts) / sizeof(counts[0]); c++) {
		if (b->quick && counts[c] > 16384)
			break;
		struct thaw_ice *ice = ice_block_new(8, 8, 8, NULL, 0.001f, 100.0f);
		if (!ice)
			return;
		struct thaw_scene_source src = {.shape = THAW_SOURCE_SPHERE,
						.center = {-0.020f, 0.004f, 0.004f},
						.radius = 0.001f,
						.temperature = 1200.0f,
						.emissivity = 1.0f,
						.photons = counts[c]};
		struct thaw_thermal_params p = {.dt = 0.001f,
						.air_temperature = 100.0f,
						.conduction = THAW_CONDUCTION_NONE,
						.sources = &src,
						.source_count = 1};
		struct thaw_thermal_totals t = {0};
		double t0 = thaw_now_ms();
		if (thaw_thermal_step_ref(ice, &p, 1, &t, NULL) == THAW_OK) {
			double ms = thaw_now_ms() - t0, s1 = 0.0, s2 = 0.0;
			double hc = 917.0 * 2090.0 * 1e-9; /* J/K of a 1 mm particle */
			double ep = t.photon_emitted / t.photons_emitted;
			for (uint32_t i = 0; i < ice->count; i++)
				if (ice->ijk[3 * i] == 0) {
					double n = (ice->temperature[i] - 100.0) * hc / ep;
					s1 += n;
					s2 += n * n;
				}
			double mean = s1 / 64.0, rms = sqrt(fmax(s2 / 64.0 - mean * mean, 0.0));
			fprintf(b->out, "| %d | %+.2f %% | %.1f | %.0f %% | %.2f |\n", counts[c],
				100.0 * ((double)t.photons_absorbed / t.photons_emitted / frac -
					 1.0),
				mean, 100.0 * rms / mean, ms);
		}
		ice_block_free(ice);
	}
}

/* Bodies off the lattice's axes melting in air (docs/validation.md, section
 * 11): each form of Eq. 3.3's dA against r(t) = r0 - v t at 8 to 64 across
 * (8 to 32 with --quick), and the order of convergence of each error. */
static void surface_melt(struct bench *b)
{
	static const struct {
		const char *name;
		enum tv_shape shape;
		float angle;
	} bodies[] = {{"sphere", TV_SPHERE, 0.0f},
		      {"cube at 30°", TV_CUBE, 30.0f},
		      {"cube at 45°", TV_CUBE, 45.0f}};
	enum { RES = 4 };
	const int across[RES] = {8, 16, 32, 64};
	const int res = b->quick ? RES - 1 : RES;
	fprintf(b->out,
		"\n### Bodies melting in air: melt time against resolution\n\n"
		"10 cm bodies at -1 °C, 20 °C air with h = 100 W/(m^2 K), SPH conduction, dt = 10 "
		"s, "
		"%s path; errors against r(t) = r0 - v t: half and 90 %% of the volume gone, and "
		"the "
		"last particle; the last column is the surface form's exposed faces per smooth "
		"area "
		"at half the volume (a smooth staircase's |n|_1: 1.51, 1.52, 1.60).\n\n"
		"| body | N | particles | half, surface | 90 %%, surface | all, surface | half, "
		"faces "
		"| 90 %%, faces | all, faces | closed form (s) | ms | faces/area at half, surface "
		"|\n"
		"|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
		b->cl ? "CL" : "C");
	for (size_t k = 0; k < sizeof(bodies) / sizeof(bodies[0]); k++) {
		double e[RES][6] = {{0}};
		for (int r = 0; r < res; r++) {
			struct tv_melt m[2];
			double ms = 0.0;
			for (int f = 0; f < 2; f++) {
				struct thaw_error err = {0};
				m[f] = (struct tv_melt){.body = {bodies[k].shape, across[r],
								 bodies[k].angle, 0.1f, 272.15f},
							.area = f ? THAW_AIR_AREA_FACES
								  : THAW_AIR_AREA_SURFACE,
							.t_air = 293.15f,
							.h_air = 100.0f,
							.dt = 10.0f};
				if (tv_melt_run(b->cl, &m[f], &err)) {
					thaw_error_print(&err, stderr);
					return;
				}
				e[r][3 * f] = m[f].t_half / m[f].t_half_exact - 1.0;
				e[r][3 * f + 1] = m[f].t_90 / m[f].t_90_exact - 1.0;
				e[r][3 * f + 2] = m[f].t_melt / m[f].t_exact - 1.0;
				ms += m[f].ms;
			}
			fprintf(b->out, "| %s | %d | %d |", bodies[k].name, across[r],
				m[0].particles);
			for (int c = 0; c < 6; c++)
				fprintf(b->out, " %+.2f %% |", 100.0 * e[r][c]);
			/* exposed faces per smooth area: a smooth staircase's |n|_1 */
			fprintf(b->out, " %.0f | %.0f | %.3f |\n", m[0].t_exact, ms,
				m[0].rough_half);
		}
		/* order between successive resolutions: log2 of the error ratio */
		for (int r = 1; r < res; r++) {
			fprintf(b->out, "| %s | order %d-%d | |", bodies[k].name, across[r - 1],
				across[r]);
			for (int c = 0; c < 6; c++) {
				double lo = fabs(e[r - 1][c]), hi = fabs(e[r][c]);
				if (lo > 0.0 && hi > 0.0)
					fprintf(b->out, " %.2f |", log2(lo / hi));
				else
					fprintf(b->out, " – |");
			}
			fprintf(b->out, " | | |\n");
		}
	}
}

/* The default scene's cube (docs/scene-format.md), thermal stage alone,
 * with one form of Eq. 3.3's dA. */
static void cube_one(struct bench *b, enum thaw_air_area area)
{
	const int n = b->cube_res;
	const float side = 0.03f, h = side / n;
	struct thaw_ice *ice = ice_block_new(n, n, n, NULL, h, 263.15f);
	if (!ice)
		return;
	ice->origin[0] = ice->origin[2] = -0.5f * side;
	const struct thaw_scene_source src = {.shape = THAW_SOURCE_SPHERE,
					      .center = {0.05f, 0.07f, 0.03f},
					      .radius = 0.01f,
					      .temperature = 1200.0f,
					      .emissivity = 0.9f,
					      .photons = 16384};
	struct thaw_thermal_params p = {.dt = 1.0f,
					.air_temperature = 293.15f,
					.air_h = 10.0f,
					.sources = &src,
					.source_count = 1,
					.seed = 1,
					.air_area = area};
	struct thaw_thermal_totals t = {0};
	struct thaw_thermal_cl *tc = NULL;
	struct thaw_error err = {0};
	if (b->cl && thaw_thermal_cl_create(b->cl, ice, &tc, &err)) {
		thaw_error_print(&err, stderr);
		ice_block_free(ice);
		return;
	}
	double m = (double)ice->density * side * side * side;
	double need = m * (ice->heat_capacity * 10.0 + ice->latent_heat);
	double half = -1.0, p_in0 = 0.0, t0 = thaw_now_ms();
	const int per_call = 60, max_steps = 6 * 3600;
	/* The plot script takes the first heading with "Melt time": surface. */
	fprintf(b->out,
		"\n### %s\n\n"
		"3 cm cube of %d^3 particles at -10 °C, 20 °C air with h = 10 W/(m^2 K) on "
		"every face (the floor is not modelled), the 1200 K sphere of r = 1 cm at "
		"(5, 7, 3) cm with 16384 photons a step, dt = 1 s, thermal.air_area = %s, %s "
		"path.\n\n"
		"| simulated time (s) | ice left | air in (J) | photons in (J) |\n"
		"|---:|---:|---:|---:|\n",
		area == THAW_AIR_AREA_FACES ? "The default cube scene, thesis's faces"
					    : "Melt time of the default cube scene",
		n, area == THAW_AIR_AREA_FACES ? "faces" : "surface", tc ? "CL" : "C");
	int steps = 0;
	while (steps < max_steps) {
		p.first_step = (unsigned)steps;
		enum thaw_status rc = tc ? thaw_thermal_cl_step(tc, &p, per_call, &t, &err)
					 : thaw_thermal_step_ref(ice, &p, per_call, &t, &err);
		if (rc) {
			thaw_error_print(&err, stderr);
			break;
		}
		steps += per_call;
		if (steps == 600)
			p_in0 = (t.heat_in_air + t.heat_in_photons) / 600.0;
		double left = 1.0 - (double)t.removed / ice->count;
		if (half < 0.0 && left <= 0.5)
			half = steps;
		if (steps % 300 == 0 || left == 0.0)
			fprintf(b->out, "| %d | %.1f %% | %.0f | %.0f |\n", steps, 100.0 * left,
				t.heat_in_air, t.heat_in_photons);
		if (left == 0.0)
			break;
	}
	double a0 = 6.0 * side * side;
	fprintf(b->out,
		"\nMelted half the particles at %.0f s and all at %d s (%.1f min); wall "
		"time %.1f s. Heat to melt it all: m (c 10 K + L) = %.0f J. Mean power in over "
		"the first 10 min: %.2f W (air at 0 °C surface: h A dT = %.2f W). "
		"Energy-balance estimates: constant area, %.0f J / %.2f W = %.0f s; area "
		"shrinking as V^(2/3), 3 x that = %.0f s.\n",
		half, steps, steps / 60.0, (thaw_now_ms() - t0) / 1e3, need, p_in0,
		10.0 * a0 * 20.0, need, p_in0, need / p_in0, 3.0 * need / p_in0);
	thaw_thermal_cl_destroy(tc);
	ice_block_free(ice);
}

static void cube(struct bench *b)
{
	cube_one(b, THAW_AIR_AREA_SURFACE);
	cube_one(b, THAW_AIR_AREA_FACES);
}

int thaw_bench_thermal(int argc, char **argv, FILE *out)
{
	static const struct {
		const char *name;
		void (*run)(struct bench *);
	} tables[] = {{"timing", timing},	 {"resolution", resolution},
		      {"profile", profile},	 {"dt", time_step},
		      {"closed", closed_forms},	 {"photons", photon_noise},
		      {"surface", surface_melt}, {"cube", cube}};
	enum { TABLES = sizeof(tables) / sizeof(tables[0]) };
	struct bench b = {.out = out, .max = 1000000, .cube_res = 32};
	int want[TABLES] = {1, 1, 1, 1, 1, 1, 1, 0}, want_cl = 1;
	for (int a = 1; a < argc; a++) {
		if (!strcmp(argv[a], "--max") && a + 1 < argc) {
			b.max = strtol(argv[++a], NULL, 10);
		} else if (!strcmp(argv[a], "--only") && a + 1 < argc) {
			const char *name = argv[++a];
			int found = 0;
			for (int t = 0; t < TABLES; t++) {
				want[t] = !strcmp(name, tables[t].name);
				found |= want[t];
			}
			if (!found) {
				fprintf(stderr, "%s: no table '%s'\n", argv[0], name);
				return 2;
			}
			continue;
		} else if (!strcmp(argv[a], "--quick")) {
			b.quick = 1;
		} else if (!strcmp(argv[a], "--cube")) {
			want[TABLES - 1] = 1;
		} else if (!strcmp(argv[a], "--cube-res") && a + 1 < argc) {
			b.cube_res = (int)strtol(argv[++a], NULL, 10);
			if (b.cube_res < 2 || b.cube_res > 128) {
				fprintf(stderr, "%s: --cube-res needs 2 to 128\n", argv[0]);
				return 2;
			}
		} else if (!strcmp(argv[a], "--no-cl")) {
			want_cl = 0;
		} else {
			fprintf(stderr,
				"usage: %s [--max N] [--quick] [--cube] [--no-cl] "
				"[--cube-res N] [--only TABLE]\n",
				argc ? argv[0] : "thermal");
			return 2;
		}
	}
	if (b.max < 1) {
		fprintf(stderr, "%s: --max needs a positive particle count\n", argv[0]);
		return 2;
	}
	struct thaw_error err = {0};
	if (want_cl && thaw_cl_create(&(struct thaw_cl_desc){0}, &b.cl, &err) != THAW_OK) {
		thaw_error_print(&err, stderr);
		b.cl = NULL;
	}
	fprintf(out, "# thaw bench thermal\n\nOpenCL: %s\n",
		b.cl ? thaw_cl_describe(b.cl) : "none (C twin only)");
	for (int t = 0; t < TABLES; t++)
		if (want[t])
			tables[t].run(&b);
	thaw_cl_destroy(b.cl);
	return 0;
}
