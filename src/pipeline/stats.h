/*
 * stats.h — <output.dir>/stats.jsonl, one JSON object per frame:
 *   {"frame":3,"sim_time_s":180,"particles":32768,"triangles":9216,
 *    "water_particles":12,"heat_in_air_J":12.5,"heat_in_photons_J":30.1,
 *    "sph_substeps":1000,"sph_time_s":0.02,"sph_ms":850.5,"water_coasted":3,
 *    "ran":["thermal.air","thermal.photons","water","surface","bvh","trace"],
 *    "ms":{"thermal":1.2,"surface":3.4,...}}
 * Each frame's line is appended with one write and fsync'd once the frame's
 * PNG is in place, so after a kill, a full disk or a failed stage the file
 * holds exactly the finished frames, every line whole; there is no
 * temporary file.
 */
#ifndef THAW_STATS_H
#define THAW_STATS_H

#include "thaw/common.h"

struct thaw_stats;

struct thaw_stats_frame {
	int frame;
	double sim_time;    /* s */
	uint32_t particles; /* ice particles alive */
	uint32_t triangles;
	double heat_in_air;	/* J, cumulative */
	double heat_in_photons; /* J, cumulative */
	uint32_t water_particles;
	int sph_substeps;     /* this frame */
	float sph_time;	      /* s of water motion this frame (< frame time: slow motion) */
	uint32_t coasted;     /* drop-calls this frame that coasted the time left */
	double sph_ms;	      /* wall ms this frame of SPH: substeps (grid build included)
				 and coasting; on CL, from the end of the virtual-water
				 passes to the end of each call */
	uint32_t thermal_ran; /* enum thaw_thermal_ran, cumulative */
	int water_ran;
	const double *ms; /* THAW_STAGE_COUNT entries */
};

enum thaw_status thaw_stats_open(struct thaw_stats **out, const char *dir, struct thaw_error *err);
/** Whole lines at the start of dir's stats.jsonl, counted up to `want`;
 *  -1 when it cannot be read.  Reads only. */
int thaw_stats_lines(const char *dir, int want);
/** Open dir's stats.jsonl to go on after its first `keep` lines (a resume
 *  from frame keep - 1): the lines after them are cut off.  THAW_ERR_IO
 *  naming the file when it holds fewer whole lines. */
enum thaw_status thaw_stats_resume(struct thaw_stats **out, const char *dir, int keep,
				   struct thaw_error *err);
enum thaw_status thaw_stats_write(struct thaw_stats *s, const struct thaw_stats_frame *f,
				  struct thaw_error *err);
/** Close; frees s. */
enum thaw_status thaw_stats_close(struct thaw_stats *s, struct thaw_error *err);
/** Close after a failure, keeping the finished frames' lines; frees s;
 *  accepts NULL. */
void thaw_stats_abort(struct thaw_stats *s);

#endif
