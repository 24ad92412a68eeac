/*
 * Model files through assimp, merged into one indexed triangle mesh.
 *
 * assimp is asked for positions only (every other vertex component is
 * removed before JoinIdenticalVertices runs, otherwise per-face normals such
 * as the sphere OBJ's "f v//vn" keep every corner apart and a closed mesh
 * looks like a soup of loose triangles).  Vertices are then welded again by
 * exact position across all meshes of the file, which also drops vertices
 * that no triangle uses (the bunny PLY lists 1,113 of them).
 */
#include "thaw/import.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <assimp/cimport.h>
#include <assimp/config.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

/* Open-addressing table from an exact position to its new vertex index. */
struct weld {
	uint32_t *slot; /* new index + 1; 0 = empty */
	uint32_t mask;
	float *pos; /* 3 * count, the welded positions */
	uint32_t count;
};

static uint32_t hash_pos(const float *p)
{
	uint32_t h = 2166136261u, w[3];
	memcpy(w, p, sizeof(w));
	for (int i = 0; i < 3; i++) {
		h ^= w[i];
		h *= 16777619u;
		h ^= h >> 15;
	}
	return h;
}

/* Index of position p (a fresh one if unseen); -0 and +0 are one value. */
static uint32_t weld_add(struct weld *w, const float *p_in)
{
	float p[3] = {p_in[0] + 0.0f, p_in[1] + 0.0f, p_in[2] + 0.0f};
	uint32_t i = hash_pos(p) & w->mask;
	for (;; i = (i + 1) & w->mask) {
		uint32_t s = w->slot[i];
		if (!s)
			break;
		if (!memcmp(w->pos + 3 * (size_t)(s - 1), p, sizeof(p)))
			return s - 1;
	}
	memcpy(w->pos + 3 * (size_t)w->count, p, sizeof(p));
	w->slot[i] = ++w->count;
	return w->count - 1;
}

static enum thaw_status merge_scene(const struct aiScene *sc, const char *path,
				    struct thaw_mesh **out, struct thaw_error *err)
{
	size_t tris = 0;
	for (unsigned mi = 0; mi < sc->mNumMeshes; mi++) {
		const struct aiMesh *am = sc->mMeshes[mi];
		for (unsigned f = 0; f < am->mNumFaces; f++)
			tris += am->mFaces[f].mNumIndices == 3;
	}
	if (!tris)
		return thaw_error_set(err, THAW_ERR_MODEL, path, 0, 0, NULL,
				      "'%s' holds no triangles", path);
	/* The weld table keeps at least half its slots free, in 2^31 at most. */
	if (tris > (1u << 28))
		return thaw_error_set(err, THAW_ERR_MODEL, path, 0, 0, NULL,
				      "'%s' has too many triangles (%zu)", path, tris);

	enum thaw_status s = THAW_OK;
	struct thaw_mesh *m = calloc(1, sizeof(*m));
	struct weld w = {0};
	uint32_t cap = 16;
	while (cap < 2 * 3 * tris)
		cap <<= 1;
	w.mask = cap - 1;
	w.slot = calloc(cap, sizeof(*w.slot));
	w.pos = malloc(sizeof(float) * 9 * tris);
	if (m)
		m->indices = malloc(sizeof(uint32_t) * 3 * tris);
	if (!m || !w.slot || !w.pos || !m->indices) {
		s = thaw_error_set(err, THAW_ERR_NOMEM, path, 0, 0, NULL,
				   "out of memory merging '%s'", path);
		goto err_free;
	}

	size_t t = 0;
	for (unsigned mi = 0; mi < sc->mNumMeshes; mi++) {
		const struct aiMesh *am = sc->mMeshes[mi];
		for (unsigned f = 0; f < am->mNumFaces; f++) {
			const struct aiFace *face = &am->mFaces[f];
			if (face->mNumIndices != 3)
				continue;
			for (int k = 0; k < 3; k++) {
				const struct aiVector3D *v = &am->mVertices[face->mIndices[k]];
				float p[3] = {v->x, v->y, v->z};
				if (!isfinite(p[0]) || !isfinite(p[1]) || !isfinite(p[2])) {
					s = thaw_error_set(
						err, THAW_ERR_MODEL, path, 0, 0, NULL,
						"'%s': vertex %u of mesh %u is not finite", path,
						face->mIndices[k], mi);
					goto err_free;
				}
				m->indices[3 * t + k] = weld_add(&w, p);
			}
			t++;
		}
	}
	m->triangle_count = (uint32_t)tris;
	m->vertex_count = w.count;
	/* Shrink to the welded size; if that fails the larger block still serves. */
	float *shrunk = realloc(w.pos, sizeof(float) * 3 * w.count);
	m->positions = shrunk ? shrunk : w.pos;
	free(w.slot);
	*out = m;
	return THAW_OK;

err_free:
	thaw_mesh_free(m);
	free(w.slot);
	free(w.pos);
	return s;
}

enum thaw_status thaw_import_load(const char *path, struct thaw_mesh **out, struct thaw_error *err)
{
	struct stat st;

	*out = NULL;
	if (!path || !path[0])
		return thaw_error_set(err, THAW_ERR_IO, NULL, 0, 0, NULL, "no model path given");
	/* assimp's message for a missing file is vague; say why ourselves. */
	if (stat(path, &st) != 0)
		return thaw_error_set(err, THAW_ERR_IO, path, 0, 0, NULL, "cannot open '%s': %s",
				      path, strerror(errno));
	if (S_ISDIR(st.st_mode))
		return thaw_error_set(err, THAW_ERR_IO, path, 0, 0, NULL, "'%s' is a folder", path);
	FILE *f = fopen(path, "rb");
	if (!f)
		return thaw_error_set(err, THAW_ERR_IO, path, 0, 0, NULL, "cannot read '%s': %s",
				      path, strerror(errno));
	fclose(f);

	struct aiPropertyStore *props = aiCreatePropertyStore();
	if (!props)
		return thaw_error_set(err, THAW_ERR_NOMEM, path, 0, 0, NULL, "out of memory");
	aiSetImportPropertyInteger(props, AI_CONFIG_PP_RVC_FLAGS,
				   aiComponent_NORMALS | aiComponent_TANGENTS_AND_BITANGENTS |
					   aiComponent_COLORS | aiComponent_TEXCOORDS |
					   aiComponent_BONEWEIGHTS | aiComponent_ANIMATIONS |
					   aiComponent_TEXTURES | aiComponent_LIGHTS |
					   aiComponent_CAMERAS | aiComponent_MATERIALS);
	aiSetImportPropertyInteger(props, AI_CONFIG_PP_SBP_REMOVE,
				   aiPrimitiveType_POINT | aiPrimitiveType_LINE);
	/* Triangulate + JoinIdenticalVertices: an indexed triangle mesh.
	 * RemoveComponent: positions only (see the top of this file).
	 * PreTransformVertices: a model's parts sit where its node graph puts
	 * them.  SortByPType: points and lines fall away (a volume needs
	 * faces).  ValidateDataStructure: broken files fail here, not later. */
	const unsigned flags = aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
			       aiProcess_RemoveComponent | aiProcess_PreTransformVertices |
			       aiProcess_SortByPType | aiProcess_ValidateDataStructure;
	const struct aiScene *sc = aiImportFileExWithProperties(path, flags, NULL, props);
	aiReleasePropertyStore(props);
	if (!sc)
		return thaw_error_set(err, THAW_ERR_MODEL, path, 0, 0, NULL,
				      "assimp cannot read '%s': %s", path, aiGetErrorString());

	enum thaw_status s = merge_scene(sc, path, out, err);
	aiReleaseImport(sc);
	return s;
}
