#include "thaw/image.h"

#include <errno.h>
#include <limits.h>
#include <png.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* "<path>.tmp"; 0 if it does not fit (it must never collapse onto path). */
static int tmp_name(char *buf, size_t size, const char *path)
{
	int n = snprintf(buf, size, "%s.tmp", path);
	return n > 0 && (size_t)n < size;
}

static enum thaw_status finish_atomic(FILE *f, const char *tmp, const char *path,
				      struct thaw_error *err)
{
	int bad = fflush(f) != 0 || ferror(f);
	bad |= fclose(f) != 0;
	if (bad) {
		remove(tmp);
		return thaw_error_set(err, THAW_ERR_WRITE, path, 0, 0, NULL, "write failed: %s",
				      strerror(errno));
	}
	if (rename(tmp, path) != 0) {
		int e = errno;
		remove(tmp);
		return thaw_error_set(err, THAW_ERR_WRITE, path, 0, 0, NULL,
				      "cannot rename into place: %s", strerror(e));
	}
	return THAW_OK;
}

enum thaw_status thaw_write_file_atomic(const char *path, const void *data, size_t size,
					struct thaw_error *err)
{
	char tmp[PATH_MAX];
	if (!tmp_name(tmp, sizeof(tmp), path))
		return thaw_error_set(err, THAW_ERR_IO, path, 0, 0, NULL, "path too long");
	FILE *f = fopen(tmp, "wb");
	if (!f)
		return thaw_error_set(err, THAW_ERR_IO, path, 0, 0, NULL, "cannot create: %s",
				      strerror(errno));
	if (size && fwrite(data, 1, size, f) != size) {
		fclose(f);
		remove(tmp);
		return thaw_error_set(err, THAW_ERR_WRITE, path, 0, 0, NULL, "write failed: %s",
				      strerror(errno));
	}
	return finish_atomic(f, tmp, path, err);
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
	FILE *f = fopen(tmp, "wb");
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
	return finish_atomic(f, tmp, path, err);

err_png:
	png_destroy_write_struct(&png, &info);
	free(rows);
	fclose(f);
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
