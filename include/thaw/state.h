/*
 * thaw/state.h — state files: everything a run needs to go on from a frame
 * (`thaw run --resume`, docs/reliability.md, "State and resume").
 *
 *   // each stage writes and reads its own section body:
 *   struct thaw_state_out o = {0};
 *   thaw_thermal_state_write(ice, &o);
 *   ...
 *   struct thaw_state_in in = {.data = o.data, .len = o.len};
 *   struct thaw_thermal_state ts = {0};
 *   if (!thaw_thermal_state_read(&in, &ts, "state.thaw", &err))
 *           thaw_thermal_state_apply(&ts, ice, "state.thaw", &err);
 *   thaw_thermal_state_free(&ts);
 *   free(o.data);
 *
 *   // the whole file (src/pipeline/state.c), from memory, with no run:
 *   struct thaw_state *st = NULL;
 *   thaw_state_read_mem(bytes, size, "state.thaw", 0, &st, &err);
 *   thaw_state_free(st);
 *
 * The file: a 64-byte header (magic, format version, the build's layout
 * hash, the scene's settings hash, the frames drawn, the physics, the payload's
 * size and CRC-32, the header's own CRC-32), then sections, each a tag, a
 * length and a body.  Every number is little-endian; floats are their IEEE
 * bits, so a state holds the run's values exactly.  A reader checks all of
 * it before it hands anything on; a stage's apply checks that the live
 * simulation is the one the section came from.
 */
#ifndef THAW_STATE_H
#define THAW_STATE_H

#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "thaw/common.h"

/* The file <output.dir>/THAW_STATE_FILE, replaced whole each time. */
#define THAW_STATE_FILE	     "state.thaw"
#define THAW_STATE_MAGIC     "THAWSTAT" /* 8 bytes, no terminator in the file */
#define THAW_STATE_VERSION   1u
#define THAW_STATE_HEADER    64u
#define THAW_STATE_MAX_BYTES (1ull << 36) /* a larger header claim is refused */

/* Section tags: four ASCII bytes, read as a little-endian uint32. */
#define THAW_STATE_TAG(a, b, c, d)                                                                 \
	((uint32_t)(a) | (uint32_t)(b) << 8 | (uint32_t)(c) << 16 | (uint32_t)(d) << 24)
#define THAW_STATE_TAG_SIM   THAW_STATE_TAG('S', 'I', 'M', '1')
#define THAW_STATE_TAG_ICE   THAW_STATE_TAG('I', 'C', 'E', '1')
#define THAW_STATE_TAG_WATER THAW_STATE_TAG('W', 'A', 'T', '1')

/* thaw_state_read_mem flags. */
#define THAW_STATE_NO_CHECKSUM 1u /* fuzzing: accept a wrong CRC so the sections are read */

/* ---- the byte stream a section body is written into and read from ---- */

/* Grows as it is written; a failed allocation sets failed and drops the
 * rest (the writer checks failed once, at the end).  Caller frees data. */
struct thaw_state_out {
	uint8_t *data;
	size_t len, cap;
	int failed;
};

/* Reads past the end set truncated and give zeros. */
struct thaw_state_in {
	const uint8_t *data;
	size_t len, off;
	int truncated;
};

static inline void thaw_state_put(struct thaw_state_out *o, const void *bytes, size_t n)
{
	if (o->failed || !n)
		return;
	if (o->cap - o->len < n) {
		size_t cap = o->cap ? o->cap : 4096;
		while (cap - o->len < n)
			cap *= 2;
		uint8_t *d = realloc(o->data, cap);
		if (!d) {
			o->failed = 1;
			return;
		}
		o->data = d;
		o->cap = cap;
	}
	memcpy(o->data + o->len, bytes, n);
	o->len += n;
}

static inline void thaw_state_put_u32(struct thaw_state_out *o, uint32_t v)
{
	uint8_t b[4] = {(uint8_t)v, (uint8_t)(v >> 8), (uint8_t)(v >> 16), (uint8_t)(v >> 24)};
	thaw_state_put(o, b, 4);
}

static inline void thaw_state_put_u64(struct thaw_state_out *o, uint64_t v)
{
	thaw_state_put_u32(o, (uint32_t)v);
	thaw_state_put_u32(o, (uint32_t)(v >> 32));
}

static inline void thaw_state_put_f32(struct thaw_state_out *o, float v)
{
	uint32_t u;
	memcpy(&u, &v, 4);
	thaw_state_put_u32(o, u);
}

static inline void thaw_state_put_f64(struct thaw_state_out *o, double v)
{
	uint64_t u;
	memcpy(&u, &v, 8);
	thaw_state_put_u64(o, u);
}

/* n elements of 1 or 4 bytes (uint8_t, int32_t, uint32_t, float). */
static inline void thaw_state_put_array(struct thaw_state_out *o, const void *a, size_t n,
					size_t size)
{
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
	thaw_state_put(o, a, n * size);
#else
	const uint8_t *p = a;
	for (size_t i = 0; i < n; i++, p += size) {
		uint32_t u = 0;
		memcpy(&u, p, size);
		if (size == 4)
			thaw_state_put_u32(o, u);
		else
			thaw_state_put(o, p, size);
	}
#endif
}

/** Whether n elements of size bytes are left to read (so a count read from
 *  the file is checked before anything is allocated for it). */
static inline int thaw_state_fits(const struct thaw_state_in *in, uint64_t n, size_t size)
{
	return in->off <= in->len && n <= (in->len - in->off) / size;
}

static inline void thaw_state_get(struct thaw_state_in *in, void *out, size_t n)
{
	if (!thaw_state_fits(in, n, 1)) {
		in->truncated = 1;
		in->off = in->len;
		memset(out, 0, n);
		return;
	}
	memcpy(out, in->data + in->off, n);
	in->off += n;
}

static inline uint32_t thaw_state_get_u32(struct thaw_state_in *in)
{
	uint8_t b[4];
	thaw_state_get(in, b, 4);
	return (uint32_t)b[0] | (uint32_t)b[1] << 8 | (uint32_t)b[2] << 16 | (uint32_t)b[3] << 24;
}

static inline uint64_t thaw_state_get_u64(struct thaw_state_in *in)
{
	uint64_t lo = thaw_state_get_u32(in);
	return lo | (uint64_t)thaw_state_get_u32(in) << 32;
}

static inline float thaw_state_get_f32(struct thaw_state_in *in)
{
	uint32_t u = thaw_state_get_u32(in);
	float v;
	memcpy(&v, &u, 4);
	return v;
}

static inline double thaw_state_get_f64(struct thaw_state_in *in)
{
	uint64_t u = thaw_state_get_u64(in);
	double v;
	memcpy(&v, &u, 8);
	return v;
}

/* n elements of 1 or 4 bytes into a; zeros past the end. */
static inline void thaw_state_get_array(struct thaw_state_in *in, void *a, size_t n, size_t size)
{
	if (!thaw_state_fits(in, n, size)) {
		in->truncated = 1;
		in->off = in->len;
		memset(a, 0, n * size);
		return;
	}
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
	thaw_state_get(in, a, n * size);
#else
	uint8_t *p = a;
	for (size_t i = 0; i < n; i++, p += size) {
		if (size == 4) {
			uint32_t u = thaw_state_get_u32(in);
			memcpy(p, &u, 4);
		} else {
			thaw_state_get(in, p, size);
		}
	}
#endif
}

/* ---- the stages' sections ---- */

struct thaw_ice;
struct thaw_water;

/* The thermal stage's state: the ice particles' arrays as they stand
 * between time steps (the stage keeps nothing else from one step to the
 * next: its scratch starts afresh each call, on both paths). */
struct thaw_thermal_state {
	uint32_t count, alive_count;
	int32_t dims[3];
	float h;
	float *temperature, *latent, *water; /* count each */
	uint8_t *alive;			     /* count */
	int32_t *nbr;			     /* 6 count */
};

/** The layout of the ice section, as its writer lays it out (part of the
 *  layout hash: change it whenever the writer changes). */
extern const char thaw_thermal_state_layout[];

/** Append ice's state (the host arrays: after thaw_thermal_cl_read on the
 *  CL path) to o. */
void thaw_thermal_state_write(const struct thaw_ice *ice, struct thaw_state_out *o);

/**
 * Read and check an ice section body from in into *s (allocated; release
 * with thaw_thermal_state_free, also on failure).  Needs no ice.
 * THAW_ERR_SYNTAX naming file for a body that is cut short, too long, or
 * holds what no run writes (counts past the limits, alive not 0 or 1, a
 * neighbour out of range, a value not finite); THAW_ERR_NOMEM.
 */
enum thaw_status thaw_thermal_state_read(struct thaw_state_in *in, struct thaw_thermal_state *s,
					 const char *file, struct thaw_error *err);

/** Copy s into ice, which must be the lattice s came from (count, dims,
 *  h); THAW_ERR_RANGE naming file otherwise, and ice is left as it was. */
enum thaw_status thaw_thermal_state_apply(const struct thaw_thermal_state *s, struct thaw_ice *ice,
					  const char *file, struct thaw_error *err);

/** Free s's arrays (not s); accepts a zeroed s. */
void thaw_thermal_state_free(struct thaw_thermal_state *s);

/* The water stage's state: the particles (live slots only: the slots past
 * count are never read before they are written), the virtual water of the
 * ice slots, the counters a call reads (calls seeds the drips, grid_fit
 * sizes the grid), and the neighbour grid of the last sort, which the next
 * call's drip pass reads. */
struct thaw_water_state {
	uint32_t capacity, ice_count;
	float quantum;
	int32_t nd;
	uint32_t count, calls, grid_fit;
	uint32_t cell_slots;  /* entries of cell_start kept: the last sort's table */
	float *pos, *vel;     /* 3 count each */
	uint32_t *vq, *tag;   /* count each */
	int32_t *ice_vq;      /* ice_count */
	float *ice_carry;     /* ice_count */
	uint32_t *cell_start; /* cell_slots */
	uint32_t solver;      /* enum thaw_water_solver; with DFSPH: */
	float dfsph_dt;	      /* its last step, s */
	float *pi, *pi_v;     /* count each: the warm starts */
};

extern const char thaw_water_state_layout[];

/** Append w's state (the host copy: after thaw_water_cl_read on the CL
 *  path) to o. */
void thaw_water_state_write(const struct thaw_water *w, struct thaw_state_out *o);

/** Read and check a water section body; as thaw_thermal_state_read. */
enum thaw_status thaw_water_state_read(struct thaw_state_in *in, struct thaw_water_state *s,
				       const char *file, struct thaw_error *err);

/** Copy s into w, which must have been made with the same ice and
 *  settings (capacity, ice slots, quantum, grid); THAW_ERR_RANGE naming
 *  file otherwise, and w is left as it was. */
enum thaw_status thaw_water_state_apply(const struct thaw_water_state *s, struct thaw_water *w,
					const char *file, struct thaw_error *err);

void thaw_water_state_free(struct thaw_water_state *s);

/* ---- the whole file (src/pipeline/state.c) ---- */

/* What a run keeps between frames beside the stages' state. */
struct thaw_state_sim {
	uint32_t first_step; /* the thermal stage's next step (the photons' jitter key) */
	double heat_in_air, water_released, heat_in_photons, photon_emitted, heat_taken,
		heat_residual, dt_limit; /* struct thaw_thermal_totals */
	uint32_t removed, ran_mask;
	uint64_t photons_emitted, photons_absorbed, steps, substeps;
	uint32_t water_particles; /* the last water call's */
	uint32_t triangles_first; /* frame 0's, for the report */
};

/* A state file, read and checked. */
struct thaw_state {
	uint32_t version;
	uint64_t layout_hash, settings_hash;
	uint32_t frames;  /* frames drawn before it was written: the next to draw */
	uint32_t physics; /* 0 the C twins, 1 OpenCL */
	struct thaw_state_sim sim;
	struct thaw_thermal_state ice;
	int has_water;
	struct thaw_water_state water;
};

/** This build's layout hash (FNV-1a 64 of every section's layout). */
uint64_t thaw_state_layout_hash(void);

/**
 * Read a whole state file from memory (data, size bytes; borrowed) and
 * check everything that needs no run: magic, format version, this build's
 * layout hash, sizes, the header's and the payload's CRC-32 (unless flags
 * has THAW_STATE_NO_CHECKSUM), every section's body.  name is the file
 * named in errors.  Caller owns *out (thaw_state_free).  THAW_ERR_SYNTAX
 * for anything wrong with the bytes, THAW_ERR_NOMEM.  Whether the state
 * is this scene's is thaw_state_check_scene's to say (src/pipeline).
 */
enum thaw_status thaw_state_read_mem(const void *data, size_t size, const char *name,
				     unsigned flags, struct thaw_state **out,
				     struct thaw_error *err);

/** thaw_state_read_mem on the file at path; THAW_ERR_IO when it cannot be
 *  read. */
enum thaw_status thaw_state_read_file(const char *path, struct thaw_state **out,
				      struct thaw_error *err);

/** Free a state; accepts NULL. */
void thaw_state_free(struct thaw_state *st);

#endif
