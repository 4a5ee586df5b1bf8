/* The static scene's depth and the on-background test (recog/background.h). */
#include "recog/background.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

mv_status bg_init(recog_background *b, int max_width, int max_height)
{
    memset(b, 0, sizeof *b);
    b->far_mm = calloc((size_t)max_width * (size_t)max_height, sizeof *b->far_mm);
    if (!b->far_mm)
        return MV_FAIL(MV_ERR_NOMEM, "no memory for a %dx%d background depth image", max_width, max_height);
    b->max_width = max_width;
    b->max_height = max_height;
    return MV_OK;
}

void bg_destroy(recog_background *b)
{
    if (!b)
        return;
    free(b->far_mm);
    memset(b, 0, sizeof *b);
}

void bg_build(recog_background *b, const frame_store *fs)
{
    const int n = frame_store_count(fs);
    b->frames = 0;
    b->width = fs->width;
    b->height = fs->height;
    if (n == 0 || fs->width > b->max_width || fs->height > b->max_height)
        return;
    for (int y = 0; y < b->height; y++)
        memset(b->far_mm + (size_t)y * b->width, 0, (size_t)b->width * sizeof *b->far_mm);
    for (int t = 0; t < n; t++) {
        mv_image_u16 d = frame_store_depth(fs, t);
        if (!d.data)
            continue;
        for (int y = 0; y < b->height; y++) {
            const uint16_t *row = d.data + (size_t)y * d.stride;
            uint16_t *far = b->far_mm + (size_t)y * b->width;
            for (int x = 0; x < b->width; x++)
                if (row[x] > far[x])
                    far[x] = row[x];
        }
    }
    b->frames = n;
}

double bg_tolerance_mm(const recog_background *b, double noise_mm, double margin)
{
    const double n = b->frames > 1 ? b->frames : 2;
    return (sqrt(2.0 * log(n)) + sqrt(2.0 * log(9.0)) + margin) * noise_mm;
}

int bg_on_at(const recog_background *b, int x, int y, int z, double tol_mm)
{
    if (b->frames <= 0 || x < 0 || y < 0 || x >= b->width || y >= b->height)
        return -1;
    const int far = b->far_mm[(size_t)y * b->width + x];
    if (far == 0)
        return -1;
    return z >= far - tol_mm;
}

double bg_on_fraction(const recog_background *b, const frame_store *fs, const float *u, const float *v,
                      int frames, double tol_mm, int *counted)
{
    int n = 0, on = 0;
    /* Pixel by pixel (frame_store_depth_at): a view per frame would decode
     * every frame for every particle. */
    for (int t = 0; b->frames > 0 && t < frames && t < frame_store_count(fs); t++) {
        const int x0 = (int)lroundf(u[t]), y0 = (int)lroundf(v[t]);
        if (x0 < 0 || y0 < 0 || x0 >= b->width || y0 >= b->height)
            continue;
        int near = 0;
        for (int y = y0 - 1; y <= y0 + 1; y++)
            for (int x = x0 - 1; x <= x0 + 1; x++) {
                if (x < 0 || y < 0 || x >= b->width || y >= b->height)
                    continue;
                const int z = frame_store_depth_at(fs, t, x, y);
                if (z > 0 && (near == 0 || z < near))
                    near = z;
            }
        const int on_t = near ? bg_on_at(b, x0, y0, near, tol_mm) : -1;
        if (on_t < 0)
            continue;
        n++;
        on += on_t;
    }
    *counted = n;
    return n ? (double)on / n : 0;
}
