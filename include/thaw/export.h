/*
 * thaw/export.h — a frame's results for other tools (issue 16): the ice
 * surface as a mesh file through assimp's exporters, the water particles as
 * a binary PLY point cloud.
 *
 *   struct thaw_mesh *m;                  // the frame's soup, welded
 *   thaw_surface_weld(soup, tris, &m, &err);
 *   thaw_export_mesh(m, THAW_EXPORT_MESH_PLY, "out/ice_0007.ply", &err);
 *   thaw_export_particles(&pts, "out/water_0007.ply", &err);
 *
 * Each file is written to "<path>.tmp" and renamed over path once whole, so
 * a reader never sees half a file; on failure the temporary is removed and
 * path is left as it was.  THAW_ERR_IO (the file cannot be created) or
 * THAW_ERR_WRITE (writing it failed; assimp's exporters say only that)
 * names path and the reason.
 */
#ifndef THAW_EXPORT_H
#define THAW_EXPORT_H

#include <stdint.h>

#include "thaw/common.h"
#include "thaw/mesh.h"

/* output.mesh: the format of the per-frame ice surface. */
enum thaw_export_mesh {
	THAW_EXPORT_MESH_NONE = 0,
	THAW_EXPORT_MESH_PLY,  /* binary little-endian PLY, assimp "plyb" */
	THAW_EXPORT_MESH_OBJ,  /* Wavefront OBJ without a material file, "objnomtl" */
	THAW_EXPORT_MESH_GLTF, /* binary glTF 2.0 (.glb), "glb2" */
};

/* The file name extension of a mesh format ("ply", "obj", "glb"). */
const char *thaw_export_mesh_ext(enum thaw_export_mesh format);

/** m (positions, normals if any, triangles) as one mesh in one file,
 *  through assimp's exporter for the format.  A mesh with no triangle
 *  writes a file with no mesh in it. */
enum thaw_status thaw_export_mesh(const struct thaw_mesh *m, enum thaw_export_mesh format,
				  const char *path, struct thaw_error *err);

/* Water particles for thaw_export_particles: count of each array. */
struct thaw_export_points {
	uint32_t count;
	const float *pos;    /* 3 * count, m */
	const float *vel;    /* 3 * count, m/s */
	const float *radius; /* count, m: the radius the tracer draws (a sphere's, or a
				metaball's equivalent radius r_eq) */
	const float *volume; /* count, m^3 of water */
};

/** Binary little-endian PLY, one vertex per particle with float properties
 *  x y z vx vy vz radius volume (as SPlisHSPlasH's and splashsurf's readers
 *  take them: x y z first). */
enum thaw_status thaw_export_particles(const struct thaw_export_points *p, const char *path,
				       struct thaw_error *err);

#endif
