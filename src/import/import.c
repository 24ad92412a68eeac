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
#include <strings.h>
#include <sys/stat.h>

#include <assimp/cfileio.h>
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

/*
 * PLY headers, checked before assimp sees the file.  assimp 5.2's PLY reader
 * loops for ever on a header with no end_header line, and reserves what an
 * element line claims before it reads a byte of the body (a header that
 * says 10^10 vertices asks for tens of GB).  So the header is read here
 * line by line: it must be text (assimp splits lines at a NUL or a form
 * feed too, and loses its place at a NUL), end in end_header, and every
 * element's count must fit in the bytes after it: at least 2 bytes a value
 * in ASCII ("0 "), a scalar's size (a list's count's size) in binary.  An
 * element name given twice ("element vertex 3" ... "element vertex 4") is
 * refused too: assimp 5.2's reader then writes past the end of its vertex
 * array (8 bytes after a 36-byte block, valgrind; glibc aborts in
 * aiReleaseImport), found by the model fuzzer.
 */
#define PLY_LINE_MAX	 1024
#define PLY_ELEMENTS_MAX 64 /* distinct element names remembered */

/* Bytes of one binary PLY scalar type, or 0 when the name is no type. */
static unsigned ply_type_size(const char *t)
{
	static const struct {
		const char *name;
		unsigned size;
	} types[] = {{"char", 1},  {"uchar", 1},   {"int8", 1},	  {"uint8", 1},
		     {"short", 2}, {"ushort", 2},  {"int16", 2},  {"uint16", 2},
		     {"int", 4},   {"uint", 4},	   {"int32", 4},  {"uint32", 4},
		     {"float", 4}, {"float32", 4}, {"double", 8}, {"float64", 8}};
	for (size_t i = 0; i < sizeof(types) / sizeof(types[0]); i++)
		if (!strcmp(t, types[i].name))
			return types[i].size;
	return 0;
}

/* The next header line into buf (cut at PLY_LINE_MAX - 1 bytes): 1, 0 at
 * the end of the file, -1 at a byte that is not printable ASCII, a tab or a
 * line end (*bad gets it).  A line ends in LF or CR LF; a CR alone is
 * refused, and so is any byte of 0x80 or more: assimp 5.2's header parser
 * loops for ever on either (model fuzzer, timeouts of over 120 s). */
static int ply_line(FILE *f, char *buf, long *consumed, int *bad)
{
	int c, n = 0;
	while ((c = getc(f)) != EOF) {
		++*consumed;
		if (c == '\r') {
			int d = getc(f);
			if (d == '\n') {
				++*consumed;
				c = d;
			} else {
				*bad = c;
				return -1;
			}
		}
		if (c == '\n')
			break;
		if ((c < 0x20 && c != '\t') || c >= 0x7f) {
			*bad = c;
			return -1;
		}
		if (n < PLY_LINE_MAX - 1)
			buf[n++] = (char)c;
	}
	buf[n] = '\0';
	return c != EOF || n > 0;
}

/* The current element of a PLY header: its name, its count, what one entry
 * takes at least. */
struct ply_element {
	char name[64];
	unsigned long long count;
	unsigned props, bytes; /* properties; binary bytes of one entry */
};

/* Add e's entries to *need; fails when they cannot fit in size bytes. */
static enum thaw_status ply_close(const struct ply_element *e, int ascii, long size,
				  unsigned long long *need, const char *path,
				  struct thaw_error *err)
{
	if (!e->name[0])
		return THAW_OK;
	/* An element with no property still costs a line (a byte) each. */
	unsigned long long per = ascii ? 2ull * e->props : e->bytes;
	if (!per)
		per = 1;
	unsigned long long room = (unsigned long long)size + 1 - *need;
	if (e->count > room / per)
		return thaw_error_set(err, THAW_ERR_MODEL, path, 0, 0, NULL,
				      "'%s': PLY element '%s' claims %llu entries, more than the "
				      "file's %ld bytes can hold",
				      path, e->name, e->count, size);
	*need += e->count * per;
	return THAW_OK;
}

/* f is at the start of a file that begins "ply": read its header up to
 * end_header and refuse it when assimp would hang or over-allocate. */
static enum thaw_status check_ply(FILE *f, const char *path, long size, struct thaw_error *err)
{
	char line[PLY_LINE_MAX];
	long consumed = 0;
	int ascii = 1;
	unsigned long long need = 0; /* body bytes the elements need at least */
	struct ply_element e;
	enum thaw_status s;
	char seen[PLY_ELEMENTS_MAX][64];
	int nseen = 0;

	memset(&e, 0, sizeof(e));
	int bad = 0, r = ply_line(f, line, &consumed, &bad); /* "ply" */
	for (;;) {
		if (r >= 0)
			r = ply_line(f, line, &consumed, &bad);
		if (r < 0)
			return thaw_error_set(
				err, THAW_ERR_MODEL, path, 0, 0, NULL,
				"'%s': the PLY header holds a byte that is not printable "
				"ASCII (0x%02x at byte %ld)",
				path, bad, consumed - 1);
		if (!r)
			return thaw_error_set(err, THAW_ERR_MODEL, path, 0, 0, NULL,
					      "'%s': the PLY header has no end_header line", path);
		char w[4][64] = {"", "", "", ""};
		int n = sscanf(line, " %63s %63s %63s %63s", w[0], w[1], w[2], w[3]);
		/* A header line is one of PLY's: assimp 5.2 loops for ever on
		 * others ("elex_in,ices"), on a malformed format line and on
		 * "element uchar int vertex" (model fuzzer, CI's runs). */
		if (n >= 1 && strcmp(w[0], "format") && strcmp(w[0], "comment") &&
		    strcmp(w[0], "obj_info") && strcmp(w[0], "element") &&
		    strcmp(w[0], "property") && strcmp(w[0], "end_header"))
			return thaw_error_set(err, THAW_ERR_MODEL, path, 0, 0, NULL,
					      "'%s': not a PLY header line: '%.100s'", path, line);
		if (!strcmp(w[0], "format") &&
		    (n != 3 || strcmp(w[2], "1.0") ||
		     (strcmp(w[1], "ascii") && strcmp(w[1], "binary_little_endian") &&
		      strcmp(w[1], "binary_big_endian"))))
			return thaw_error_set(
				err, THAW_ERR_MODEL, path, 0, 0, NULL,
				"'%s': a PLY format line is 'format ascii|"
				"binary_little_endian|binary_big_endian 1.0', got '%.100s'",
				path, line);
		/* "element NAME COUNT" and nothing else */
		if (!strcmp(w[0], "element") &&
		    (n != 3 || !w[2][0] || strspn(w[2], "0123456789") != strlen(w[2])))
			return thaw_error_set(err, THAW_ERR_MODEL, path, 0, 0, NULL,
					      "'%s': a PLY element line is 'element NAME COUNT', "
					      "got '%.100s'",
					      path, line);
		if (n < 1)
			continue;
		if (!strcmp(w[0], "end_header") || !strcmp(w[0], "element")) {
			if ((s = ply_close(&e, ascii, size, &need, path, err)))
				return s;
			memset(&e, 0, sizeof(e));
		}
		if (!strcmp(w[0], "end_header"))
			break;
		if (n >= 2 && !strcmp(w[0], "format")) {
			ascii = !strcmp(w[1], "ascii");
		} else if (n >= 3 && !strcmp(w[0], "element")) {
			for (int i = 0; i < nseen; i++)
				if (!strcmp(seen[i], w[1]))
					return thaw_error_set(
						err, THAW_ERR_MODEL, path, 0, 0, NULL,
						"'%s': the PLY header declares element "
						"'%s' twice",
						path, w[1]);
			if (nseen < PLY_ELEMENTS_MAX)
				snprintf(seen[nseen++], sizeof(seen[0]), "%s", w[1]);
			snprintf(e.name, sizeof(e.name), "%s", w[1]);
			e.count = strtoull(w[2], NULL, 10);
		} else if (n >= 3 && !strcmp(w[0], "property") && e.name[0]) {
			/* "property TYPE NAME", "property list COUNT_TYPE ITEM_TYPE
			 * NAME": an empty list is its count alone. */
			unsigned b = ply_type_size(strcmp(w[1], "list") ? w[1] : w[2]);
			e.props++;
			e.bytes += b ? b : 1;
		}
	}
	/* ASCII's last value needs no separator after it. */
	long body = size - consumed;
	if (need > (unsigned long long)(body > 0 ? body : 0) + (unsigned)ascii)
		return thaw_error_set(
			err, THAW_ERR_MODEL, path, 0, 0, NULL,
			"'%s': the PLY header claims at least %llu bytes of data, but "
			"%ld follow it",
			path, need, body);
	return THAW_OK;
}

/*
 * Binary STL: an 80-byte header, a uint32 triangle count, 50 bytes a
 * triangle.  assimp 5.2 reads a file named .stl as binary when the count
 * matches the size and as ASCII when it begins "solid", and refuses a
 * binary count past the file itself ("too small to hold all facets"); the
 * check here says so before assimp opens it, in thaw's words, for a file
 * that does not begin "solid" (an ASCII STL, or a binary one whose free
 * header starts with it, is assimp's to read).
 */
static enum thaw_status check_stl(FILE *f, const char *path, long size, struct thaw_error *err)
{
	unsigned char head[84];
	size_t got = fread(head, 1, sizeof(head), f);
	size_t i = 0;
	while (i < got && (head[i] == ' ' || head[i] == '\t' || head[i] == '\r' || head[i] == '\n'))
		i++;
	if (got - i >= 5 && !strncasecmp((const char *)head + i, "solid", 5))
		return THAW_OK;
	if (got < sizeof(head))
		return thaw_error_set(err, THAW_ERR_MODEL, path, 0, 0, NULL,
				      "'%s': a binary STL of %ld bytes, shorter than its 84-byte "
				      "header",
				      path, size);
	unsigned long long count =
		(unsigned long long)head[80] | (unsigned long long)head[81] << 8 |
		(unsigned long long)head[82] << 16 | (unsigned long long)head[83] << 24;
	unsigned long long body = (unsigned long long)size - 84;
	if (count * 50 != body)
		return thaw_error_set(err, THAW_ERR_MODEL, path, 0, 0, NULL,
				      "'%s': the binary STL header claims %llu triangles; its %ld "
				      "bytes hold %llu%s",
				      path, count, size, body / 50,
				      body % 50 ? " and a part of one" : "");
	return THAW_OK;
}

/*
 * OFF: "[ST][C][N][4][n]OFF" (the keyword may be left out), comments, then
 * "vertices faces edges".  assimp 5.2 reserves what the counts say (12 bytes
 * a vertex, 16 a face) and reads that many lines whether or not the file
 * holds them: a header claiming 10^9 vertices takes over 1.2 GB and 20 s
 * before it gives up.  So the header is read here as assimp reads it
 * (OFFImporter::InternReadFile): tokens separated by blanks, line ends and
 * comment lines, the prefixes, "OFF" with nothing needed after it (so
 * "OFF1" is the keyword and a 1), an optional dimension after "n", then the
 * counts, each read as assimp's strtoul10 does (decimal digits into an
 * unsigned 32-bit value, wrapping; no digit reads 0).  Each vertex then
 * takes at least one digit and a separator per coordinate, each face two
 * bytes, so the counts must fit in the bytes after them.
 */
#define OFF_HEAD_MAX 65536 /* bytes of the file the header is looked for in */

static void off_next_token(const char **car, const char *end)
{
	while (*car < end &&
	       (**car == ' ' || **car == '\t' || **car == '\n' || **car == '\r' || **car == '\f'))
		(*car)++;
	while (*car < end && **car == '#') {
		while (*car < end && **car != '\n' && **car != '\r')
			(*car)++;
		while (*car < end && (**car == ' ' || **car == '\t' || **car == '\n' ||
				      **car == '\r' || **car == '\f'))
			(*car)++;
	}
}

static uint32_t off_strtoul10(const char **car, const char *end)
{
	uint32_t v = 0;
	for (; *car < end && **car >= '0' && **car <= '9'; (*car)++)
		v = v * 10u + (uint32_t)(**car - '0');
	return v;
}

static enum thaw_status check_off(FILE *f, const char *path, long size, struct thaw_error *err)
{
	static char buf[OFF_HEAD_MAX];
	size_t got = fread(buf, 1, sizeof(buf), f);
	for (size_t i = 0; i < got; i++)
		if (buf[i] == '\0')
			return thaw_error_set(err, THAW_ERR_MODEL, path, 0, 0, NULL,
					      "'%s': the OFF header holds a control byte (0x00 at "
					      "byte %zu)",
					      path, i);
	const char *car = buf, *end = buf + got;
	off_next_token(&car, end);
	int dimension = 0;
	if (end - car > 2 && car[0] == 'S' && car[1] == 'T')
		car += 2;
	if (end - car > 1 && car[0] == 'C')
		car++;
	if (end - car > 1 && car[0] == 'N')
		car++;
	if (end - car > 1 && car[0] == '4')
		car++;
	if (end - car > 1 && car[0] == 'n')
		car++, dimension = 1;
	if (end - car > 3 && car[0] == 'O' && car[1] == 'F' && car[2] == 'F') {
		car += 3;
	} else {
		dimension = 0;
		off_next_token(&car, end);
		if (end - car < 2 || *car < '0' || *car > '9')
			return THAW_OK; /* assimp refuses the header itself */
	}
	off_next_token(&car, end);
	uint32_t dims = 3;
	if (dimension) {
		dims = off_strtoul10(&car, end);
		off_next_token(&car, end);
		if (dims > 3)
			return THAW_OK; /* refused by assimp */
	}
	off_next_token(&car, end);
	uint32_t nv = off_strtoul10(&car, end);
	off_next_token(&car, end);
	uint32_t nf = off_strtoul10(&car, end);
	long at = (long)(car - buf);
	unsigned long long body = (unsigned long long)(size > at ? size - at : 0) + 1;
	unsigned long long need = (unsigned long long)nv * 2u * (dims ? dims : 1) + 2ull * nf;
	if (need > body)
		return thaw_error_set(err, THAW_ERR_MODEL, path, 0, 0, NULL,
				      "'%s': the OFF header claims %u vertices and %u faces, more "
				      "than the %ld bytes after it can hold",
				      path, nv, nf, size - at);
	return THAW_OK;
}

/*
 * The files assimp may open.  For an OBJ (or a file assimp reads by its
 * content, which may be one), the model file alone: an OBJ's other
 * files are material libraries, thaw reads geometry only, and assimp 5.2's
 * MTL parser, handed a file that is no MTL ("mtllib m1" naming a binary
 * that happens to sit beside the model), writes through a wild pointer and
 * crashes the process (model fuzzer).  A refused open is a missing
 * material library to assimp: a warning, and the default material.  Other
 * formats may read the files they name (a glTF's .bin holds its geometry).
 * The rest is stdio.
 */
struct io_policy {
	int alone; /* an OBJ, or read by content: nothing but itself */
	dev_t dev; /* the model file's identity */
	ino_t ino;
};

static size_t io_read(struct aiFile *f, char *buf, size_t size, size_t count)
{
	return fread(buf, size, count, (FILE *)f->UserData);
}

static size_t io_write(struct aiFile *f, const char *buf, size_t size, size_t count)
{
	(void)f, (void)buf, (void)size, (void)count;
	return 0; /* imports only read */
}

static size_t io_tell(struct aiFile *f)
{
	long at = ftell((FILE *)f->UserData);
	return at < 0 ? 0 : (size_t)at;
}

static size_t io_size(struct aiFile *f)
{
	struct stat st;
	return fstat(fileno((FILE *)f->UserData), &st) == 0 ? (size_t)st.st_size : 0;
}

static enum aiReturn io_seek(struct aiFile *f, size_t offset, enum aiOrigin origin)
{
	int whence = origin == aiOrigin_CUR   ? SEEK_CUR
		     : origin == aiOrigin_END ? SEEK_END
					      : SEEK_SET;
	return fseek((FILE *)f->UserData, (long)offset, whence) == 0 ? aiReturn_SUCCESS
								     : aiReturn_FAILURE;
}

static void io_flush(struct aiFile *f)
{
	(void)f;
}

static struct aiFile *io_open(struct aiFileIO *io, const char *path, const char *mode)
{
	const struct io_policy *pol = (const struct io_policy *)io->UserData;
	if (strchr(mode, 'w') || strchr(mode, 'a'))
		return NULL;
	FILE *fp = fopen(path, "rb");
	struct stat st;
	if (fp && pol->alone &&
	    (fstat(fileno(fp), &st) != 0 || st.st_dev != pol->dev || st.st_ino != pol->ino)) {
		fclose(fp);
		return NULL;
	}
	struct aiFile *f = fp ? calloc(1, sizeof(*f)) : NULL;
	if (!f) {
		if (fp)
			fclose(fp);
		return NULL;
	}
	*f = (struct aiFile){io_read, io_write, io_tell, io_size, io_seek, io_flush, (char *)fp};
	return f;
}

static void io_close(struct aiFileIO *io, struct aiFile *f)
{
	(void)io;
	if (f) {
		fclose((FILE *)f->UserData);
		free(f);
	}
}

/*
 * Before the post-processing steps: each mesh's primitive types, set again
 * from its faces, and a scene with no face of three corners or more
 * refused.  assimp's readers may flag a type no face has and pass a face of
 * no corner (PLY: a face line "0" among triangles), and Triangulate
 * asserts, which aborts the process, on a mesh flagged as polygons with no
 * face of more than three corners.  A face of no corner is refused.
 */
static enum thaw_status check_faces(const struct aiScene *sc, const char *path,
				    struct thaw_error *err)
{
	size_t faces = 0;
	for (unsigned mi = 0; mi < sc->mNumMeshes; mi++) {
		struct aiMesh *am = sc->mMeshes[mi];
		unsigned types = 0;
		for (unsigned f = 0; f < am->mNumFaces; f++) {
			unsigned n = am->mFaces[f].mNumIndices;
			if (!n)
				return thaw_error_set(err, THAW_ERR_MODEL, path, 0, 0, NULL,
						      "'%s': face %u of mesh %u has no vertex",
						      path, f, mi);
			types |= n == 1	  ? aiPrimitiveType_POINT
				 : n == 2 ? aiPrimitiveType_LINE
				 : n == 3 ? aiPrimitiveType_TRIANGLE
					  : aiPrimitiveType_POLYGON;
			faces += n >= 3;
		}
		am->mPrimitiveTypes = types;
	}
	if (!faces)
		return thaw_error_set(err, THAW_ERR_MODEL, path, 0, 0, NULL,
				      "'%s' holds no triangles", path);
	return THAW_OK;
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
	/* assimp reads a file with PLY's reader when it ends in .ply, or when
	 * no reader claims its extension and its content looks like PLY; that
	 * reader takes a file that begins "ply" in any case. */
	const char *base = strrchr(path, '/'), *ext = strrchr(base ? base : path, '.');
	int as_ply = !ext || !strcasecmp(ext, ".ply") || !aiIsExtensionSupported(ext);
	char magic[3] = {0};
	enum thaw_status s = THAW_OK;
	if (as_ply && fread(magic, 1, 3, f) == 3 && (magic[0] | 0x20) == 'p' &&
	    (magic[1] | 0x20) == 'l' && (magic[2] | 0x20) == 'y') {
		rewind(f);
		s = check_ply(f, path, (long)st.st_size, err);
	} else if (ext && !strcasecmp(ext, ".stl")) {
		rewind(f);
		s = check_stl(f, path, (long)st.st_size, err);
	} else if ((ext && !strcasecmp(ext, ".off")) || !ext || !aiIsExtensionSupported(ext)) {
		/* assimp's OFF reader also takes, by content, a file whose
		 * extension no reader claims: its header is read as OFF's (a
		 * head that does not parse as one passes untouched) */
		rewind(f);
		s = check_off(f, path, (long)st.st_size, err);
	}
	fclose(f);
	if (s)
		return s;

	struct aiPropertyStore *props = aiCreatePropertyStore();
	if (!props)
		return thaw_error_set(err, THAW_ERR_NOMEM, path, 0, 0, NULL, "out of memory");
	aiSetImportPropertyInteger(props, AI_CONFIG_PP_RVC_FLAGS,
				   aiComponent_NORMALS | aiComponent_TANGENTS_AND_BITANGENTS |
					   aiComponent_COLORS | aiComponent_TEXCOORDS |
					   aiComponent_BONEWEIGHTS | aiComponent_ANIMATIONS |
					   aiComponent_TEXTURES | aiComponent_LIGHTS |
					   aiComponent_CAMERAS | aiComponent_MATERIALS);
	/* Read and validate first (ValidateDataStructure: broken files fail
	 * here, not later); the properties stay with the import for the steps
	 * after check_faces. */
	struct io_policy pol = {!ext || !strcasecmp(ext, ".obj") || !aiIsExtensionSupported(ext),
				st.st_dev, st.st_ino};
	struct aiFileIO io = {io_open, io_close, (char *)&pol};
	const struct aiScene *sc =
		aiImportFileExWithProperties(path, aiProcess_ValidateDataStructure, &io, props);
	aiReleasePropertyStore(props);
	if (!sc)
		return thaw_error_set(err, THAW_ERR_MODEL, path, 0, 0, NULL,
				      "assimp cannot read '%s': %s", path, aiGetErrorString());
	if ((s = check_faces(sc, path, err))) {
		aiReleaseImport(sc);
		return s;
	}
	/* Triangulate + JoinIdenticalVertices: an indexed triangle mesh.
	 * RemoveComponent: positions only (see the top of this file).
	 * PreTransformVertices: a model's parts sit where its node graph puts
	 * them.  Points and lines stay; merge_scene takes triangles only.  No
	 * step here may fail: assimp 5.2's aiApplyPostProcessing releases a
	 * scene that a failed step has already deleted (a use after free), so
	 * SortByPType, which fails when it removes every mesh, is not used. */
	sc = aiApplyPostProcessing(sc, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
					       aiProcess_RemoveComponent |
					       aiProcess_PreTransformVertices);
	if (!sc)
		return thaw_error_set(err, THAW_ERR_MODEL, path, 0, 0, NULL,
				      "assimp cannot read '%s': %s", path, aiGetErrorString());

	s = merge_scene(sc, path, out, err);
	aiReleaseImport(sc);
	return s;
}
