/* PNG files through libpng, for the OpenCV shim (cv_shim.cpp): what
 * cv::imread(IMREAD_UNCHANGED) and cv::imwrite did, without OpenCV's
 * imgcodecs, whose dependencies (GDAL, Poppler, GDCM, ...) took ~40 MB of
 * resident memory at start-up. Pixels are in memory order R, G, B(, A);
 * 16-bit samples in host order. */
#ifndef MV_CV_SHIM_PNG_H
#define MV_CV_SHIM_PNG_H

#include <stdint.h>

#include "common/mv_status.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    int width, height;
    int channels;  /* 1 (grey), 3 (RGB) or 4 (RGBA: grey+alpha, palette or RGB with transparency) */
    int bits;      /* 8 or 16 (1-, 2- and 4-bit grey and palettes come out as 8) */
    void *pix;     /* owned: height * width * channels samples, tightly packed; NULL: header only */
} cvshim_png;

/* Reads `path`; header_only: size, channels and bits, no pixels. Logs and
 * returns MV_ERR_IO for a missing or unreadable file. */
mv_status cvshim_png_load(const char *path, int header_only, cvshim_png *out);
void cvshim_png_free(cvshim_png *img); /* accepts NULL and a zeroed image */
/* Writes channels 1 or 3 at 8 bits, or 1 at 16; a write or close error is
 * reported and the file removed. */
mv_status cvshim_png_save(const char *path, const void *pix, int width, int height, int channels, int bits);

#ifdef __cplusplus
}
#endif

#endif
