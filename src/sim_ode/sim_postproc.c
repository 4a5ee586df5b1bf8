/* From the GL buffers to a frame: the colour buffer's rgb with Gaussian pixel
 * noise, grey from the clean rgb with its own noise, the label from alpha,
 * and depth as camera z in whole millimetres with Gaussian noise (or, when
 * the camera profile has depth artefacts, sim_depthfx.c's depth). */
#include "sim_ode/sim_internal.h"

#include <math.h>

#include "common/mv_limits.h"
#include "sim_ode/sim_pixels.h"

/* splitmix64: cheap, good random bits for the noise table indices. */
static inline uint64_t mix_next(uint64_t *s)
{
    uint64_t z = (*s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

static inline uint32_t zraw(const sim_world *w, size_t i)
{
    if (w->zbytes == 2)
        return ((const uint16_t *)w->zbuf)[i];
    return (((const uint32_t *)w->zbuf)[i] >> w->zshift) & w->zmask;
}

double sim_render_depth_at(const sim_world *w, int x, int y)
{
    const sim_camera_params *c = &w->p.camera;
    if (!w->rendered || x < 0 || y < 0 || x >= c->width || y >= c->height)
        return 0.0;
    /* Mesa keeps the z-buffer bottom row first whatever OSMESA_Y_UP says. */
    double raw = zraw(w, (size_t)(c->height - 1 - y) * (size_t)c->width + (size_t)x);
    if (raw >= w->zmax)
        return 0.0;
    double n = c->near_m, f = c->far_m, M = w->zmax;
    /* Window depth d = raw / M maps to camera z = f n / (f - (f - n) d). */
    return f * n * M / (f * M - (f - n) * raw);
}

void sim_postproc(sim_world *w, sim_frame *fr)
{
    const sim_camera_params *c = &w->p.camera;
    const size_t W = (size_t)c->width, H = (size_t)c->height;
    const int simd = w->simd;
    /* Row noise windows start at random offsets; see sim_noise.c. */
    uint64_t s = mv_rng_u64(&w->noise.rng);
    /* The noise-free rows; rgb has the 4 bytes of slack sim_px_split_row needs. */
    uint8_t clean_rgb[3 * MV_MAX_WIDTH + 4], clean_grey[MV_MAX_WIDTH];

    for (size_t y = 0; y < H && (fr->rgb || fr->grey || fr->label); y++) {
        const uint8_t *q = w->frame + 4 * W * y;
        uint64_t r = fr->rgb || fr->grey ? mix_next(&s) : 0;
        sim_px_split_row(q, W, fr->rgb ? clean_rgb : NULL, fr->grey ? clean_grey : NULL,
                         fr->label ? fr->label + W * y : NULL, simd);
        if (fr->rgb)
            sim_px_add_noise_row(fr->rgb + 3 * W * y, clean_rgb, w->noise.pix + (r & (SIM_PIX_TABLE - 1)), 3 * W,
                                 simd);
        if (fr->grey)
            sim_px_add_noise_row(fr->grey + W * y, clean_grey, w->noise.pix + ((r >> 24) & (SIM_PIX_TABLE - 1)), W,
                                 simd);
    }
    if (fr->depth_mm && w->depth_fx) {
        sim_depth_artefacts(w, fr, mv_rng_u64(&w->fx_rng));
    } else if (fr->depth_mm) {
        const float n = (float)c->near_m, f = (float)c->far_m, M = (float)w->zmax;
        /* z_mm = A / (B - raw), the formula of sim_render_depth_at in mm. */
        sim_px_depth d = {1000.0f * f * n * M / (f - n), f * M / (f - n), (float)(uint32_t)w->zmax, w->zshift,
                          w->zmask};
        for (size_t y = 0; y < H; y++) {
            size_t zrow = (H - 1 - y) * W; /* z-buffer rows are bottom first */
            uint16_t *out = fr->depth_mm + y * W;
            const float *dn = w->noise.depth + (mix_next(&s) & (SIM_DEPTH_TABLE - 1));
            if (w->zbytes == 4 && w->zmask <= 0xffffffu) {
                sim_px_depth_row((const uint32_t *)w->zbuf + zrow, W, &d, dn, out, simd);
                continue;
            }
            for (size_t x = 0; x < W; x++) {
                float zf = (float)zraw(w, zrow + x);
                float z = d.A / (d.B - zf) + dn[x] + 0.5f;
                z = zf >= d.far_raw || z < 1.0f ? 0.0f : z > 65535.0f ? 65535.0f : z;
                out[x] = (uint16_t)(int)z;
            }
        }
    }
}
