/*
 * A frame's ice surface through assimp's exporters, its water particles as
 * a binary PLY (thaw/export.h).
 *
 * The mesh: assimp exports from an aiScene, which its C API has no builder
 * for, so one is laid out here on the stack and in two arrays (positions
 * and normals are the mesh's own arrays: aiVector3D is three floats), with
 * the one root node and one empty material every exporter expects.
 * aiExportScene copies the scene before it writes, so nothing here is
 * handed to assimp to free.
 *
 * The particles: assimp's PLY exporter writes positions, normals, colours
 * and texture coordinates only; velocity, radius and volume need properties
 * of their own, so that header (7 lines) and the float records are written
 * here with stdio.
 */
#include "thaw/export.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <assimp/cexport.h>
#include <assimp/cimport.h>
#include <assimp/scene.h>

_Static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
	       "the particles' PLY says binary_little_endian and writes floats as they are");

static const struct {
	const char *id, *ext;
} formats[] = {
	[THAW_EXPORT_MESH_NONE] = {NULL, ""},
	[THAW_EXPORT_MESH_PLY] = {"plyb", "ply"},
	[THAW_EXPORT_MESH_OBJ] = {"objnomtl", "obj"},
	[THAW_EXPORT_MESH_GLTF] = {"glb2", "glb"},
};

const char *thaw_export_mesh_ext(enum thaw_export_mesh format)
{
	return format > THAW_EXPORT_MESH_NONE && format <= THAW_EXPORT_MESH_GLTF
		       ? formats[format].ext
		       : "";
}

/* path + ".tmp" renamed over path; on failure the temporary is removed. */
static enum thaw_status finish(const char *tmp, const char *path, int ok, const char *why,
			       struct thaw_error *err)
{
	if (ok && rename(tmp, path) == 0)
		return THAW_OK;
	int e = errno;
	unlink(tmp);
	return thaw_error_set(err, THAW_ERR_WRITE, path, 0, 0, NULL, "cannot write: %s",
			      ok ? strerror(e) : why);
}

enum thaw_status thaw_export_mesh(const struct thaw_mesh *m, enum thaw_export_mesh format,
				  const char *path, struct thaw_error *err)
{
	if (!m || !path || format <= THAW_EXPORT_MESH_NONE || format > THAW_EXPORT_MESH_GLTF)
		return thaw_error_set(err, THAW_ERR_USAGE, NULL, 0, 0, NULL,
				      "thaw_export_mesh: no mesh, path or format");
	char tmp[4200];
	snprintf(tmp, sizeof(tmp), "%s.tmp", path);

	struct aiFace *faces = calloc(m->triangle_count ? m->triangle_count : 1, sizeof(*faces));
	if (!faces)
		return thaw_error_set(err, THAW_ERR_NOMEM, path, 0, 0, NULL, "out of memory");
	for (uint32_t t = 0; t < m->triangle_count; t++) {
		faces[t].mNumIndices = 3;
		faces[t].mIndices = m->indices + 3 * (size_t)t;
	}
	struct aiMesh mesh = {0};
	mesh.mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
	mesh.mNumVertices = m->vertex_count;
	mesh.mVertices = (struct aiVector3D *)m->positions;
	mesh.mNormals = (struct aiVector3D *)m->normals;
	mesh.mNumFaces = m->triangle_count;
	mesh.mFaces = faces;
	mesh.mName.length = 3;
	memcpy(mesh.mName.data, "ice", 4);
	struct aiMesh *meshes[1] = {&mesh};
	struct aiMaterial material = {0};
	struct aiMaterial *materials[1] = {&material};
	unsigned int mesh_index = 0;
	struct aiNode root = {0};
	root.mName.length = 4;
	memcpy(root.mName.data, "thaw", 5);
	for (int i = 0; i < 4; i++)
		(&root.mTransformation.a1)[5 * i] = 1.0f; /* identity: a1 b2 c3 d4 */
	int has_mesh = m->triangle_count > 0;
	root.mNumMeshes = has_mesh;
	root.mMeshes = has_mesh ? &mesh_index : NULL;
	struct aiScene scene = {0};
	scene.mRootNode = &root;
	scene.mNumMeshes = has_mesh;
	scene.mMeshes = has_mesh ? meshes : NULL;
	scene.mNumMaterials = 1;
	scene.mMaterials = materials;

	enum aiReturn rc = aiExportScene(&scene, formats[format].id, tmp, 0);
	free(faces);
	return finish(tmp, path, rc == aiReturn_SUCCESS, aiGetErrorString(), err);
}

enum thaw_status thaw_export_particles(const struct thaw_export_points *p, const char *path,
				       struct thaw_error *err)
{
	if (!p || !path || (p->count && (!p->pos || !p->vel || !p->radius || !p->volume)))
		return thaw_error_set(err, THAW_ERR_USAGE, NULL, 0, 0, NULL,
				      "thaw_export_particles: no points or path");
	char tmp[4200];
	snprintf(tmp, sizeof(tmp), "%s.tmp", path);
	FILE *f = fopen(tmp, "wb");
	if (!f)
		return thaw_error_set(err, THAW_ERR_IO, path, 0, 0, NULL, "cannot create: %s",
				      strerror(errno));
	int ok = fprintf(f,
			 "ply\nformat binary_little_endian 1.0\ncomment thaw water particles, SI "
			 "units\nelement vertex %u\nproperty float x\nproperty float y\nproperty "
			 "float z\nproperty float vx\nproperty float vy\nproperty float vz\n"
			 "property float radius\nproperty float volume\nend_header\n",
			 p->count) > 0;
	for (uint32_t i = 0; i < p->count && ok; i++) {
		float rec[8] = {p->pos[3 * i], p->pos[3 * i + 1], p->pos[3 * i + 2],
				p->vel[3 * i], p->vel[3 * i + 1], p->vel[3 * i + 2],
				p->radius[i],  p->volume[i]};
		ok = fwrite(rec, sizeof(rec), 1, f) == 1;
	}
	ok = fflush(f) == 0 && ok;
	ok = fclose(f) == 0 && ok;
	return finish(tmp, path, ok, "write failed", err);
}
