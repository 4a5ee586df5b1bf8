/* A small synthetic exploration for the recogniser's tests, with no
 * simulator: a static textured background, a textured "arm" patch that moves
 * by a fixed linear response to each action (dS = J A, the responsive body),
 * and a "decoy" patch of the same look moving on its own random velocities,
 * larger ones, so that Max-motion prefers it and MAVRIC must not.
 * Deterministic from the seed. */
#ifndef MV_TEST_SYNTH_SCENE_H
#define MV_TEST_SYNTH_SCENE_H

#include <math.h>
#include <stdint.h>
#include <string.h>

#include "common/mv_rng.h"
#include "recog/explore.h"
#include "recog/recog.h"

#define SYN_W 160
#define SYN_H 120
#define SYN_PATCH 28
#define SYN_DOF 3

typedef struct {
    uint8_t bg[SYN_W * SYN_H];
    uint8_t tex[2][SYN_PATCH * SYN_PATCH];
    double pos[2][2];        /* top-left corner of each patch, px */
    double decoy_gain;       /* decoy speed relative to the arm */
    explore_params ep;
    mv_rng rng;
    int flat;                /* 1: a uniform image (no texture in view) */
    int blank_after_first;   /* 1: frames after the first are uniform (every track is lost) */
    int t;
} syn_scene;

/* The recogniser sized for this scene, as the recognition tests use it:
 * a few candidates and links, 40 steps at most; each test sets the rest. */
static inline recog_params syn_recog_params(void)
{
    recog_params p = recog_params_default();
    p.max_width = SYN_W;
    p.max_height = SYN_H;
    p.max_steps = 40;
    p.max_dof = SYN_DOF;
    p.max_corners = 300;
    p.candidates = 4;
    p.clusters = 3;
    return p;
}

/* Smooth random texture: noise blurred with a 3x3 box, stretched to 0..255. */
static inline void syn_texture(mv_rng *r, uint8_t *out, int w, int h)
{
    static float tmp[SYN_W * SYN_H];
    for (int i = 0; i < w * h; i++)
        tmp[i] = (float)mv_rng_uniform(r);
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            float s = 0;
            int c = 0;
            for (int dy = -1; dy <= 1; dy++)
                for (int dx = -1; dx <= 1; dx++) {
                    int xx = x + dx, yy = y + dy;
                    if (xx >= 0 && yy >= 0 && xx < w && yy < h) {
                        s += tmp[yy * w + xx];
                        c++;
                    }
                }
            float v = (s / c - 0.5f) * 3.0f * 255.0f + 128.0f;
            out[y * w + x] = (uint8_t)(v < 0 ? 0 : v > 255 ? 255 : v);
        }
}

static inline void syn_init(syn_scene *s, uint64_t seed)
{
    memset(s, 0, sizeof *s);
    mv_rng_seed(&s->rng, seed);
    syn_texture(&s->rng, s->bg, SYN_W, SYN_H);
    for (int i = 0; i < SYN_W * SYN_H; i++) /* a dimmer background: the patches stand out */
        s->bg[i] = (uint8_t)(s->bg[i] * 2 / 3 + 20);
    syn_texture(&s->rng, s->tex[0], SYN_PATCH, SYN_PATCH);
    memcpy(s->tex[1], s->tex[0], sizeof s->tex[0]); /* identical-looking decoy */
    s->pos[0][0] = 34;
    s->pos[0][1] = 45;
    s->pos[1][0] = 96;
    s->pos[1][1] = 45;
    s->decoy_gain = 1.3;
    explore_params_default(&s->ep);
    s->ep.steps = 30;
    s->ep.seed = seed;
}

/* The arm's response: px per (rad/s) over one 0.2 s step. */
static inline void syn_arm_response(const double *a, double d[2])
{
    d[0] = 28.0 * a[0] - 12.0 * a[1] + 6.0 * a[2];
    d[1] = 8.0 * a[0] + 24.0 * a[1] - 16.0 * a[2];
}

static inline void syn_render(const syn_scene *s, uint8_t *grey, uint16_t *depth)
{
    for (int y = 0; y < SYN_H; y++)
        for (int x = 0; x < SYN_W; x++) {
            int i = y * SYN_W + x;
            float g = s->flat ? 128.0f : s->bg[i];
            uint16_t d = 1000;
            if (!s->flat && !(s->blank_after_first && s->t > 0))
                for (int p = 0; p < 2; p++) {
                    double lx = x - s->pos[p][0], ly = y - s->pos[p][1];
                    if (lx < 0 || ly < 0 || lx >= SYN_PATCH - 1 || ly >= SYN_PATCH - 1)
                        continue;
                    int ix = (int)lx, iy = (int)ly;
                    double fx = lx - ix, fy = ly - iy;
                    const uint8_t *t = s->tex[p];
                    g = (float)((1 - fx) * (1 - fy) * t[iy * SYN_PATCH + ix] + fx * (1 - fy) * t[iy * SYN_PATCH + ix + 1] +
                                (1 - fx) * fy * t[(iy + 1) * SYN_PATCH + ix] + fx * fy * t[(iy + 1) * SYN_PATCH + ix + 1]);
                    d = p == 0 ? 800 : 820;
                }
            else if (s->blank_after_first && s->t > 0)
                g = 128.0f;
            grey[i] = (uint8_t)(g + 0.5f);
            depth[i] = d;
        }
}

/* Applies action a (SYN_DOF joint velocities) to the arm, and a random one
 * to the decoy. */
static inline void syn_step(syn_scene *s, const double *a)
{
    double d[2], b[SYN_DOF], e[2];
    syn_arm_response(a, d);
    for (int j = 0; j < SYN_DOF; j++)
        b[j] = mv_rng_range(&s->rng, -s->ep.amplitude_rad_s, s->ep.amplitude_rad_s) * s->decoy_gain;
    syn_arm_response(b, e);
    for (int k = 0; k < 2; k++) {
        s->pos[0][k] += d[k];
        s->pos[1][k] += e[k];
    }
    s->t++;
}

#endif
