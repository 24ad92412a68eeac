/*
 * thaw/mesh.h — an indexed triangle mesh, as imported (thaw_import_load) and
 * as extracted by marching cubes (thaw_surface_extract).
 *
 * Triangles are counter-clockwise seen from outside (outward normals).
 * Transparent plain data; thaw_mesh_free releases it whole.
 */
#ifndef THAW_MESH_H
#define THAW_MESH_H

#include <stdint.h>

struct thaw_mesh {
	uint32_t vertex_count;
	uint32_t triangle_count;
	float *positions;  /* 3 * vertex_count, m */
	float *normals;	   /* 3 * vertex_count, unit; may be NULL */
	uint32_t *indices; /* 3 * triangle_count */
};

/** Free the arrays and the struct; accepts NULL. */
void thaw_mesh_free(struct thaw_mesh *m);

#endif
