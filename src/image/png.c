/* O_TMPFILE and linkat */
#define _GNU_SOURCE
#include "thaw/image.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <png.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* "<path>.tmp"; 0 if it does not fit (it must never collapse onto path). */
static int tmp_name(char *buf, size_t size, const char *path)
{
	int n = snprintf(buf, size, "%s.tmp", path);
	return n > 0 && (size_t)n < size;
}

/*
 * The file a frame is written into: an unnamed one in path's folder
 * (O_TMPFILE), so a run killed while writing leaves nothing behind; it gets
 * the name tmp only once whole (finish_atomic).  Where the file system has
 * no O_TMPFILE, tmp itself (*named = 1), which a kill can leave.
 */
static FILE *open_temp(const char *path, const char *tmp, int *named)
{
	char dir[PATH_MAX];
	snprintf(dir, sizeof(dir), "%s", path);
	char *slash = strrchr(dir, '/');
	if (slash)
		*(slash == dir ? slash + 1 : slash) = '\0';
	else
		snprintf(dir, sizeof(dir), ".");
	int fd = open(dir, O_TMPFILE | O_WRONLY | O_CLOEXEC, 0644);
	FILE *f = fd >= 0 ? fdopen(fd, "wb") : NULL;
	if (f) {
		*named = 0;
		return f;
	}
	if (fd >= 0)
		close(fd);
	*named = 1;
	return fopen(tmp, "wb");
}

/* Gives an unnamed file the name tmp (a stale tmp of a killed run goes). */
static int name_temp(FILE *f, const char *tmp)
{
	char self[64];
	snprintf(self, sizeof(self), "/proc/self/fd/%d", fileno(f));
	if (linkat(AT_FDCWD, self, AT_FDCWD, tmp, AT_SYMLINK_FOLLOW) == 0)
		return 0;
	if (errno != EEXIST || unlink(tmp) != 0)
		return -1;
	return linkat(AT_FDCWD, self, AT_FDCWD, tmp, AT_SYMLINK_FOLLOW);
}

static enum thaw_status finish_atomic(FILE *f, const char *tmp, int named, const char *path,
				      struct thaw_error *err)
{
	/* on disk before the name: a frame in place is a whole frame */
	int bad = fflush(f) != 0 || ferror(f) || fsync(fileno(f)) != 0;
	if (!bad && !named) {
		bad = name_temp(f, tmp) != 0;
		named = !bad;
	}
	bad |= fclose(f) != 0;
	if (bad) {
		int e = errno;
		if (named)
			remove(tmp);
		return thaw_error_set(err, THAW_ERR_WRITE, path, 0, 0, NULL, "write failed: %s",
				      strerror(e));
	}
	if (rename(tmp, path) != 0) {
		int e = errno;
		remove(tmp);
		return thaw_error_set(err, THAW_ERR_WRITE, path, 0, 0, NULL,
				      "cannot rename into place: %s", strerror(e));
	}
	return THAW_OK;
}

enum thaw_status thaw_image_write_file(const char *path, const void *data, size_t size,
				       struct thaw_error *err)
{
	char tmp[PATH_MAX];
	if (!tmp_name(tmp, sizeof(tmp), path))
		return thaw_error_set(err, THAW_ERR_IO, path, 0, 0, NULL, "path too long");
	int named;
	FILE *f = open_temp(path, tmp, &named);
	if (!f)
		return thaw_error_set(err, THAW_ERR_IO, path, 0, 0, NULL, "cannot create: %s",
				      strerror(errno));
	if (size && fwrite(data, 1, size, f) != size) {
		int e = errno;
		fclose(f);
		if (named)
			remove(tmp);
		return thaw_error_set(err, THAW_ERR_WRITE, path, 0, 0, NULL, "write failed: %s",
				      strerror(e));
	}
	return finish_atomic(f, tmp, named, path, err);
}

/* libpng reports through these instead of printing its own lines. */
struct png_failure {
	char message[256];
};

static void png_on_error(png_structp png, png_const_charp msg)
{
	struct png_failure *pf = png_get_error_ptr(png);
	snprintf(pf->message, sizeof(pf->message), "%s%s%s", msg, errno ? ": " : "",
		 errno ? strerror(errno) : "");
	png_longjmp(png, 1);
}

static void png_on_warning(png_structp png, png_const_charp msg) {}

enum thaw_status thaw_image_write_png(const char *path, int width, int height, const uint8_t *rgb,
				      struct thaw_error *err)
{
	char tmp[PATH_MAX];
	if (!tmp_name(tmp, sizeof(tmp), path))
		return thaw_error_set(err, THAW_ERR_IO, path, 0, 0, NULL, "path too long");
	struct png_failure pf = {"out of memory"};
	png_structp png =
		png_create_write_struct(PNG_LIBPNG_VER_STRING, &pf, png_on_error, png_on_warning);
	png_infop info = png ? png_create_info_struct(png) : NULL;
	png_bytep *rows = calloc((size_t)height, sizeof(*rows));
	if (!png || !info || !rows) {
		png_destroy_write_struct(&png, &info);
		free(rows);
		return thaw_error_set(err, THAW_ERR_NOMEM, path, 0, 0, NULL, "out of memory");
	}
	int named;
	FILE *f = open_temp(path, tmp, &named);
	if (!f) {
		png_destroy_write_struct(&png, &info);
		free(rows);
		return thaw_error_set(err, THAW_ERR_IO, path, 0, 0, NULL, "cannot create: %s",
				      strerror(errno));
	}
	errno = 0;
	if (setjmp(png_jmpbuf(png)))
		goto err_png;
	png_init_io(png, f);
	png_set_IHDR(png, info, (png_uint_32)width, (png_uint_32)height, 8, PNG_COLOR_TYPE_RGB,
		     PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
	png_set_sRGB(png, info, PNG_sRGB_INTENT_PERCEPTUAL);
	for (int y = 0; y < height; y++)
		rows[y] = (png_bytep)(rgb + (size_t)y * width * 3);
	png_write_info(png, info);
	png_write_image(png, rows);
	png_write_end(png, info);
	png_destroy_write_struct(&png, &info);
	free(rows);
	return finish_atomic(f, tmp, named, path, err);

err_png:
	png_destroy_write_struct(&png, &info);
	free(rows);
	fclose(f);
	if (named)
		remove(tmp);
	return thaw_error_set(err, THAW_ERR_WRITE, path, 0, 0, NULL, "PNG write failed: %s",
			      pf.message);
}

enum thaw_status thaw_image_read_png(const char *path, int *width, int *height, uint8_t **rgb,
				     struct thaw_error *err)
{
	png_image img;
	memset(&img, 0, sizeof(img));
	img.version = PNG_IMAGE_VERSION;
	if (!png_image_begin_read_from_file(&img, path))
		return thaw_error_set(err, THAW_ERR_IO, path, 0, 0, NULL, "cannot read PNG: %s",
				      img.message);
	img.format = PNG_FORMAT_RGB;
	size_t size = PNG_IMAGE_SIZE(img);
	uint8_t *buf = malloc(size);
	if (!buf) {
		png_image_free(&img);
		return thaw_error_set(err, THAW_ERR_NOMEM, path, 0, 0, NULL, "out of memory");
	}
	if (!png_image_finish_read(&img, NULL, buf, 0, NULL)) {
		free(buf);
		return thaw_error_set(err, THAW_ERR_IO, path, 0, 0, NULL, "cannot decode PNG: %s",
				      img.message);
	}
	*width = (int)img.width;
	*height = (int)img.height;
	*rgb = buf;
	return THAW_OK;
}

void thaw_image_diff(const uint8_t *a, const uint8_t *b, int width, int height, int *max_diff,
		     double *mean_diff)
{
	size_t n = (size_t)width * height * 3;
	int mx = 0;
	double sum = 0;
	for (size_t i = 0; i < n; i++) {
		int d = abs((int)a[i] - (int)b[i]);
		mx = d > mx ? d : mx;
		sum += d;
	}
	*max_diff = mx;
	*mean_diff = n ? sum / n : 0.0;
}
