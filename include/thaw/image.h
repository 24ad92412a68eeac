/*
 * thaw/image.h — PNG frames in and out (libpng).
 *
 *   thaw_image_write_png("out/frame_0000.png", w, h, rgb, &err);
 *
 * Writes go to "<path>.tmp" first and are renamed into place, so a crash
 * never leaves a half-written frame under the final name.
 */
#ifndef THAW_IMAGE_H
#define THAW_IMAGE_H

#include <stddef.h>
#include <stdint.h>

#include "thaw/common.h"

/** Write an 8-bit RGB image (row 0 at the top, w*h*3 bytes). */
enum thaw_status thaw_image_write_png(const char *path, int width, int height, const uint8_t *rgb,
				      struct thaw_error *err);

/** Write size bytes to path the way frames are written: into an unnamed
 *  file in path's folder (O_TMPFILE), on disk (fsync) before it is named,
 *  then renamed over path, so path is always the old file or the new one,
 *  whole.  THAW_ERR_IO when it cannot be created, THAW_ERR_WRITE. */
enum thaw_status thaw_image_write_file(const char *path, const void *data, size_t size,
				       struct thaw_error *err);

/** Read a PNG as 8-bit RGB (alpha dropped, palette/grey expanded).  Caller
 *  frees *rgb. */
enum thaw_status thaw_image_read_png(const char *path, int *width, int *height, uint8_t **rgb,
				     struct thaw_error *err);

/** Per-channel comparison: largest absolute difference and mean absolute
 *  difference over all channels. */
void thaw_image_diff(const uint8_t *a, const uint8_t *b, int width, int height, int *max_diff,
		     double *mean_diff);

#endif
