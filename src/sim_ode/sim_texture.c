/* Procedural textures, seeded: random discs, squares and strokes of random
 * brightness over fine grain. Their many sharp-edged blobs of a few
 * millimetres give Shi-Tomasi corners and Lucas-Kanade something to hold on
 * to everywhere. Luminance only (r = g = b, alpha 1): GL modulates each
 * surface's colour with it and leaves alpha (the label) alone. The texels are
 * stored as RGBA8 rather than LUMINANCE8: llvmpipe samples 4-byte texels with
 * fewer instructions (about a fifth less GL work a frame) and the result is
 * the same bytes. Mipmaps are built here by 2x2 box filtering, so minified
 * surfaces do not alias. */
#include "sim_ode/sim_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define TEX_N SIM_TEX_N

/* `shapes` discs, squares and strokes of radius rmin..rmin+rspan-1 texels
 * and brightness lo..hi. */
static void paint(float *t, mv_rng *r, int shapes, int rmin, int rspan, double lo, double hi)
{
    for (int k = 0; k < shapes; k++) {
        int kind = (int)mv_rng_below(r, 3);
        int cx = (int)mv_rng_below(r, TEX_N), cy = (int)mv_rng_below(r, TEX_N);
        int rad = rmin + (int)mv_rng_below(r, (uint64_t)rspan);
        float val = (float)mv_rng_range(r, lo, hi);
        double ang = mv_rng_range(r, 0, M_PI), ca = cos(ang), sa = sin(ang);
        for (int dy = -2 * rad; dy <= 2 * rad; dy++) {
            for (int dx = -2 * rad; dx <= 2 * rad; dx++) {
                int in;
                if (kind == 0)
                    in = dx * dx + dy * dy <= rad * rad;
                else if (kind == 1)
                    in = abs(dx) <= rad && abs(dy) <= rad;
                else { /* a short stroke */
                    double along = dx * ca + dy * sa, across = -dx * sa + dy * ca;
                    in = fabs(along) <= 2 * rad && fabs(across) <= 1.0;
                }
                if (in)
                    t[((cy + dy) & (TEX_N - 1)) * TEX_N + ((cx + dx) & (TEX_N - 1))] = val;
            }
        }
    }
}

void sim_texture_upload(GLuint tex, float *t, uint8_t *level)
{
    glBindTexture(GL_TEXTURE_2D, tex);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    int n = TEX_N;
    for (int lev = 0;; lev++) {
        for (int i = 0; i < n * n; i++) {
            float v = t[i] < 0 ? 0 : t[i] > 1 ? 1 : t[i];
            level[4 * i] = level[4 * i + 1] = level[4 * i + 2] = (uint8_t)lrintf(255.0f * v);
            level[4 * i + 3] = 255;
        }
        glTexImage2D(GL_TEXTURE_2D, lev, GL_RGBA8, n, n, 0, GL_RGBA, GL_UNSIGNED_BYTE, level);
        if (n == 1)
            break;
        int m = n / 2;
        for (int y = 0; y < m; y++)
            for (int x = 0; x < m; x++)
                t[y * m + x] = 0.25f * (t[2 * y * n + 2 * x] + t[2 * y * n + 2 * x + 1] + t[(2 * y + 1) * n + 2 * x] +
                                        t[(2 * y + 1) * n + 2 * x + 1]);
        n = m;
    }
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_REPEAT);
}

mv_status sim_texture_make(sim_world *w)
{
    float *t = malloc(sizeof(float) * TEX_N * TEX_N);
    uint8_t *level = malloc(4 * TEX_N * TEX_N);
    if (!t || !level) {
        free(t);
        free(level);
        return MV_FAIL(MV_ERR_NOMEM, "no memory for textures");
    }
    glGenTextures(SIM_TEX_COUNT, w->tex);
    for (int k = 0; k < SIM_TEX_COUNT; k++) {
        mv_rng r;
        mv_rng_seed2(&r, w->p.seed, 100 + (uint64_t)k);
        double base = mv_rng_range(&r, 0.6, 0.8), grain = 0.04;
        for (int i = 0; i < TEX_N * TEX_N; i++)
            t[i] = (float)base;
        if (k == SIM_TEX_TOOL) {
            /* Tools are small: a printed, knurled look of dense
             * marks one to three millimetres across at full contrast, so a
             * part a few pixels wide still has corners of its own. */
            paint(t, &r, 2600, 1, 3, 0.15, 1.0);
            paint(t, &r, 1400, 1, 2, 0.25, 1.0);
            grain = 0.06;
        } else if (k == SIM_TEX_TABLE) {
            /* A worktop: a fine, low-contrast grain (a plain surface as in
             * the real cell), trackable but fainter than the robot. */
            paint(t, &r, 1600, 1, 4, base - 0.12, base + 0.12);
            grain = 0.05;
        } else {
            paint(t, &r, 900, 2, 6, 0.35, 1.0);
            paint(t, &r, 500, 2, 6, 0.45, 0.95);
        }
        for (int i = 0; i < TEX_N * TEX_N; i++) {
            float v = t[i] + (float)mv_rng_range(&r, -grain, grain);
            t[i] = v < 0 ? 0 : v > 1 ? 1 : v;
        }
        sim_texture_upload(w->tex[k], t, level);
    }
    free(t);
    free(level);
    return glGetError() == GL_NO_ERROR ? MV_OK : MV_FAIL(MV_ERR_DEVICE, "GL error making textures");
}
