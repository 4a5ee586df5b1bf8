/* The OpenCV shim: the only C++ that touches OpenCV outside the benchmarks
 * and the OpenCV camera. PNG files go through libpng (cv_shim_png.c) and the
 * video writer through libjpeg (cv_shim_video.c): the program links OpenCV's
 * core and imgproc only, unless CAMERA=opencv. Plain C in and out; images are row-major, tightly packed unless a stride
 * (in bytes) is given. Every call returns MV_OK or an error it has logged. */
#ifndef MV_CV_SHIM_H
#define MV_CV_SHIM_H

#include <stdint.h>

#include "common/mv_status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* channels: 1 (grey) or 3 (RGB order in memory). */
mv_status cvshim_write_png8(const char *path, const uint8_t *pix, int width, int height, int channels);
mv_status cvshim_write_png16(const char *path, const uint16_t *pix, int width, int height);
/* Reads the image's size without decoding it into caller memory. */
mv_status cvshim_png_size(const char *path, int *width, int *height, int *channels, int *bits);
/* Decodes into caller memory of width*height (grey: converted from colour if
 * needed), width*height*3 (rgb) or width*height uint16 (depth); the file's
 * size must equal the given one. */
mv_status cvshim_read_png_grey(const char *path, uint8_t *grey, int width, int height);
mv_status cvshim_read_png_rgb(const char *path, uint8_t *rgb, int width, int height);
mv_status cvshim_read_png16(const char *path, uint16_t *pix, int width, int height);

/* Drawing on an RGB buffer, for the pictures the commands write. */
void cvshim_draw_circle(uint8_t *rgb, int width, int height, double u, double v, int radius_px,
                        const uint8_t color[3], int filled);
void cvshim_draw_line(uint8_t *rgb, int width, int height, double u0, double v0, double u1, double v1,
                      const uint8_t color[3], int thickness_px);
void cvshim_draw_text(uint8_t *rgb, int width, int height, int u, int v, const char *text,
                      const uint8_t color[3], double scale);

/* Video: a writer for recorded simulator runs (Motion-JPEG in AVI, which the
 * OpenCV camera backend reads back). An opaque handle; close accepts NULL
 * and reports a failed finish (the file is then incomplete). */
typedef struct cvshim_video_writer cvshim_video_writer;
mv_status cvshim_video_writer_open(const char *path, int width, int height, double fps,
                                   cvshim_video_writer **out);
mv_status cvshim_video_writer_add_rgb(cvshim_video_writer *w, const uint8_t *rgb);
void cvshim_video_writer_close(cvshim_video_writer *w);

#ifdef __cplusplus
}
#endif

#endif
