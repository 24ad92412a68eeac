/*
 * thaw/import.h — polygon models in, one world-space triangle mesh out
 * (the input of thesis 3.1).
 *
 *   struct thaw_mesh *m = NULL;
 *   struct thaw_mesh_report r;
 *   struct thaw_error err = {0};
 *   if (thaw_import_load("models/bun_zipper.ply", &m, &err)) {
 *           thaw_error_print(&err, stderr);
 *           ...
 *   }
 *   thaw_mesh_analyze(m, &r);      // r.closed == 0, r.holes == 5
 *   thaw_mesh_free(m);
 *
 *   // Or, for one ice body of a scene (model, box or sphere, transformed):
 *   thaw_import_scene_ice(&scene->ice[0], scene->path, &m, &r, &err);
 *
 * Every format assimp reads is accepted.  All meshes of a file are merged
 * into one, node transforms applied; points and lines are dropped; vertices
 * with identical positions are welded (across meshes too) and vertices no
 * triangle uses are dropped, so vertex_count counts used vertices only.
 * Normals are not imported (positions only: m->normals is NULL).
 */
#ifndef THAW_IMPORT_H
#define THAW_IMPORT_H

#include <stdint.h>

#include "thaw/common.h"
#include "thaw/mesh.h"
#include "thaw/scene.h"

/* Topology and extent of a mesh, as thaw_mesh_analyze measures them.  An
 * edge is an unordered pair of vertex indices. */
struct thaw_mesh_report {
	uint32_t vertices, triangles; /* vertices: those used by a triangle */
	uint32_t boundary_edges;      /* edges used by one triangle */
	uint32_t nonmanifold_edges;   /* edges used by more than two */
	uint32_t holes;		      /* boundary loops (connected parts of the boundary) */
	int closed;		      /* boundary_edges == 0 && nonmanifold_edges == 0 */
	float bmin[3], bmax[3];	      /* bounding box of the used vertices, m */
	double volume;		      /* signed, m^3, > 0 when triangles face out; each
					 hole counted as capped by a fan from its centroid */
};

/**
 * Load a model file with assimp.  Returns THAW_OK and a new mesh in *out
 * (caller owns it: thaw_mesh_free), THAW_ERR_IO if the file cannot be read,
 * THAW_ERR_MODEL if assimp rejects it or it holds no triangle; the message
 * names the path and, for assimp failures, assimp's own reason.  A PLY
 * file is checked before assimp reads it: a header with no end_header or
 * with control bytes, or an element claiming more entries than the file
 * can hold, is refused there (assimp would hang or ask for gigabytes);
 * faces with no vertex are refused before assimp's post-processing.
 */
enum thaw_status thaw_import_load(const char *path, struct thaw_mesh **out, struct thaw_error *err);

/** Measure m into *r.  Triangles with an index out of range are counted in
 *  r->triangles but ignored otherwise; an empty mesh gives an all-zero
 *  report (closed = 0). */
void thaw_mesh_analyze(const struct thaw_mesh *m, struct thaw_mesh_report *r);

/**
 * Build the world-space mesh of one scene ice body: the model (loaded), a
 * box (size = full edges) or a sphere (size[0] = radius; a 64 x 32 UV
 * sphere, closed, outward), then the transform of scene.h: scale (for a
 * model, fit > 0 overrides it), rotate about x, then y, then z, then place
 * the bounding box centred on translate in x and z with its bottom at
 * translate.y.  scene_path names the scene in error messages (may be NULL).
 * report may be NULL; if not, it describes the returned mesh.  Caller owns
 * *out.  Errors: those of thaw_import_load, THAW_ERR_RANGE for a
 * non-positive size or scale.
 */
enum thaw_status thaw_import_scene_ice(const struct thaw_scene_ice *ice, const char *scene_path,
				       struct thaw_mesh **out, struct thaw_mesh_report *report,
				       struct thaw_error *err);

/** A closed, outward axis-aligned box with full edge lengths size, centred
 *  on the origin (8 vertices, 12 triangles).  Caller owns *out. */
enum thaw_status thaw_import_box(const float size[3], struct thaw_mesh **out,
				 struct thaw_error *err);

/** A closed, outward UV sphere of the given radius centred on the origin,
 *  with `segments` around (>= 3) and `rings` from pole to pole (>= 2).
 *  Caller owns *out. */
enum thaw_status thaw_import_sphere(float radius, int segments, int rings, struct thaw_mesh **out,
				    struct thaw_error *err);

#endif
