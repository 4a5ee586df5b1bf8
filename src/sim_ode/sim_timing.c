/* When the frame is taken, and how the image integrates it: the camera runs
 * on its own clock (fps, a random phase), delivers each frame latency_ms
 * after the middle of its exposure and loses some (drop_rate); a frame
 * integrates the moving scene over its exposure (blur_samples renders of
 * the arms at their recorded past poses), each row starting
 * rolling_shutter_ms * row / (rows - 1) after the first; the global gain
 * flickers from frame to frame and the corners fall off (vignetting). Depth
 * and labels are those of the render nearest the middle of the exposure. */
#define GL_GLEXT_PROTOTYPES 1
#include "sim_ode/sim_internal.h"

#include <GL/glext.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common/mv_limits.h"

#if defined(__x86_64__) && defined(__GNUC__)
#define TM_X86 1
#include <immintrin.h>
#define AVX2 __attribute__((target("avx2")))
#endif

static inline uint64_t mix(uint64_t z)
{
    z += 0x9e3779b97f4a7c15ULL;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

/* Whether the camera loses tick n: a function of the seed and n alone, so it
 * does not depend on when the caller grabs. */
static int lost(const sim_world *w, long long n)
{
    double u = (double)(mix(w->drop_seed ^ (uint64_t)n * 0xd1342543de82ef95ULL) >> 11) * 0x1.0p-53;
    return u < w->p.camera.drop_rate;
}

#define BODIES (SIM_MAX_ARMS * SIM_ARM_JOINTS)

static sim_pose *hist_at(const sim_world *w, long long step)
{
    long long oldest = w->steps - SIM_HIST_LEN + 1;
    if (step < oldest)
        step = oldest;
    if (step < 0)
        step = 0;
    if (step > w->steps)
        step = w->steps;
    return w->hist + (size_t)(step % SIM_HIST_LEN) * BODIES;
}

void sim_timing_record(sim_world *w)
{
    sim_pose *e = w->hist + (size_t)(w->steps % SIM_HIST_LEN) * BODIES;
    for (int a = 0; a < SIM_MAX_ARMS; a++)
        if (w->arm[a].enabled)
            sim_arm_body_poses(&w->arm[a], e + a * SIM_ARM_JOINTS);
}

static int blur_count(const sim_camera_params *c)
{
    return c->fps > 0 && c->exposure_ms + c->rolling_shutter_ms > 0 ? c->blur_samples : 1;
}

mv_status sim_timing_init(sim_world *w)
{
    const sim_camera_params *c = &w->p.camera;
    size_t n = (size_t)c->width * (size_t)c->height;
    mv_rng_seed2(&w->fx_rng, w->p.seed, 34);
    w->timed = c->fps > 0;
    w->compose = blur_count(c) > 1 || c->gain_flicker > 0 || c->vignetting > 0;
    w->last_tick = -1;
    if (w->timed) {
        w->phase_s = mv_rng_range(&w->fx_rng, 0, 1.0 / c->fps);
        w->drop_seed = mv_rng_u64(&w->fx_rng);
        w->hist = malloc(sizeof(sim_pose) * SIM_HIST_LEN * BODIES);
        if (!w->hist)
            return MV_FAIL(MV_ERR_NOMEM, "no memory for the pose history");
        sim_timing_record(w);
    }
    if (w->compose) {
        w->acc = malloc(4 * n * sizeof w->acc[0]);
        w->vig = malloc(n * sizeof w->vig[0]);
        if (!w->acc || !w->vig)
            return MV_FAIL(MV_ERR_NOMEM, "no memory for the exposure buffers");
        /* The renders other than the middle one draw into a framebuffer of
         * the window's size and formats, and only their box is read back
         * (the window would copy out all of its colour and depth at each
         * glFinish). Without a complete one they draw into the window. */
        if (blur_count(c) > 1) {
            w->blur_rgba = malloc(4 * n);
            w->stat_rgba = malloc(4 * n);
            w->blur_z = malloc(n * sizeof w->blur_z[0]);
            w->stat_z = malloc(n * sizeof w->stat_z[0]);
            if (!w->blur_rgba || !w->stat_rgba || !w->blur_z || !w->stat_z)
                return MV_FAIL(MV_ERR_NOMEM, "no memory for the exposure buffers");
            glGenFramebuffers(1, &w->blur_fbo);
            glGenRenderbuffers(2, w->blur_rb);
            glBindRenderbuffer(GL_RENDERBUFFER, w->blur_rb[0]);
            glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, c->width, c->height);
            glBindRenderbuffer(GL_RENDERBUFFER, w->blur_rb[1]);
            glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH24_STENCIL8, c->width, c->height);
            glBindRenderbuffer(GL_RENDERBUFFER, 0);
            glBindFramebuffer(GL_FRAMEBUFFER, w->blur_fbo);
            glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, w->blur_rb[0]);
            glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_STENCIL_ATTACHMENT, GL_RENDERBUFFER, w->blur_rb[1]);
            GLenum st = glCheckFramebufferStatus(GL_FRAMEBUFFER);
            glBindFramebuffer(GL_FRAMEBUFFER, 0);
            if (st != GL_FRAMEBUFFER_COMPLETE || glGetError() != GL_NO_ERROR) {
                glDeleteFramebuffers(1, &w->blur_fbo);
                glDeleteRenderbuffers(2, w->blur_rb);
                w->blur_fbo = w->blur_rb[0] = w->blur_rb[1] = 0;
            }
        }
        /* Fall-off with the square of the distance from the principal point,
         * reaching `vignetting` at the farthest corner. */
        double dx = fmax(c->cx, c->width - 1 - c->cx), dy = fmax(c->cy, c->height - 1 - c->cy);
        double r2max = dx * dx + dy * dy;
        for (int y = 0; y < c->height; y++)
            for (int x = 0; x < c->width; x++) {
                double r2 = (x - c->cx) * (x - c->cx) + (y - c->cy) * (y - c->cy);
                w->vig[(size_t)y * c->width + x] = (float)(1.0 - c->vignetting * r2 / r2max);
            }
    }
    w->depth_fx = c->depth_noise_per_m2 > 0 || c->depth_edge_px != 0 || c->depth_min_width_px > 1 ||
                  c->depth_flying > 0 || c->depth_dropout > 0 || c->depth_dark_loss > 0 ||
                  lround(c->depth_offset_px[0]) != 0 || lround(c->depth_offset_px[1]) != 0;
    if (w->depth_fx) {
        w->fx_z = malloc(n * sizeof w->fx_z[0]);
        w->fx_mask = malloc(n);
        size_t nu = SIM_DEPTH_TABLE + MV_MAX_WIDTH;
        w->fx_unit = malloc(nu * sizeof w->fx_unit[0]);
        if (!w->fx_z || !w->fx_mask || !w->fx_unit)
            return MV_FAIL(MV_ERR_NOMEM, "no memory for the depth artefacts");
        mv_rng r;
        mv_rng_seed2(&r, w->p.seed, 35);
        for (size_t i = 0; i < nu; i++)
            w->fx_unit[i] = (float)mv_rng_gauss(&r);
    }
    return MV_OK;
}

void sim_timing_destroy(sim_world *w)
{
    free(w->hist);
    free(w->acc);
    free(w->vig);
    free(w->blur_rgba); /* the framebuffer went with the GL context */
    free(w->stat_rgba);
    free(w->blur_z);
    free(w->stat_z);
    w->blur_rgba = w->stat_rgba = NULL;
    w->blur_z = w->stat_z = NULL;
    w->blur_fbo = w->blur_rb[0] = w->blur_rb[1] = 0;
    free(w->fx_z);
    free(w->fx_mask);
    free(w->fx_unit);
    w->hist = NULL;
    w->acc = NULL;
    w->vig = NULL;
    w->fx_z = NULL;
    w->fx_mask = NULL;
    w->fx_unit = NULL;
}

/* The newest tick delivered by now, waiting (running the world on) when
 * none has come since the last frame handed out. */
static mv_status next_tick(sim_world *w, double mid_off_s, long long *tick)
{
    const sim_camera_params *c = &w->p.camera;
    const double per = 1.0 / c->fps, lat = 1e-3 * c->latency_ms, dt = w->p.physics_dt_s;
    for (;;) {
        double T = sim_time_s(w);
        long long n = (long long)floor((T - w->phase_s - mid_off_s - lat) / per + 1e-9);
        while (n > w->last_tick && lost(w, n))
            n--;
        if (n > w->last_tick) {
            for (long long k = w->last_tick + 1; k <= n; k++)
                w->dropped += (uint64_t)lost(w, k);
            w->last_tick = n;
            *tick = n;
            return MV_OK;
        }
        long long m = w->last_tick + 1;
        while (lost(w, m))
            m++;
        double wait = w->phase_s + (double)m * per + mid_off_s + lat - T;
        double steps = ceil(wait / dt - 1e-9);
        mv_status s = sim_step(w, (steps < 1 ? 1 : steps) * dt);
        if (s != MV_OK)
            return s;
    }
}

/* acc += wgt * rgba over pixels x0..x1-1 of a row (set = 1: acc = wgt *
 * rgba). acc keeps the four channels of the colour buffer, so a span is one
 * run of bytes; the alpha sum is never read. */
#ifdef TM_X86
AVX2 static int span_avx2(uint16_t *acc, const uint8_t *rgba, int n, int wgt, int set)
{
    const __m256i k = _mm256_set1_epi16((short)wgt);
    int i = 0;
    for (; i + 16 <= 4 * n; i += 16) {
        __m256i v = _mm256_mullo_epi16(_mm256_cvtepu8_epi16(_mm_loadu_si128((const __m128i *)(rgba + i))), k);
        if (!set)
            v = _mm256_add_epi16(v, _mm256_loadu_si256((const __m256i *)(acc + i)));
        _mm256_storeu_si256((__m256i *)(acc + i), v);
    }
    return i;
}
#endif

static void span(uint16_t *acc, const uint8_t *rgba, int x0, int x1, int wgt, int set, int simd)
{
    if ((wgt == 0 && !set) || x1 <= x0)
        return;
    acc += 4 * (size_t)x0;
    rgba += 4 * (size_t)x0;
    int i = 0, n = 4 * (x1 - x0);
#ifdef TM_X86
    if (simd)
        i = span_avx2(acc, rgba, x1 - x0, wgt, set);
#endif
    if (set)
        for (; i < n; i++)
            acc[i] = (uint16_t)(wgt * rgba[i]);
    else
        for (; i < n; i++)
            acc[i] += (uint16_t)(wgt * rgba[i]);
}

/* acc += one render's pixels over n pixels, from the arms drawn alone (arm,
 * its depth az) and the static scene drawn alone (st, sz): the static
 * scene's pixel where it is nearer or the arms drew nothing (where neither
 * drew, the static scene's is the clear colour, so the arms' colour buffer
 * need not be cleared), else the arms'. That is the pixel the whole scene drawn at once gives: the
 * arms are drawn first there and a static fragment replaces them only if
 * it passes GL_LESS, and among the static fragments the one kept is the
 * first of the least depth either way. Depth is in the top 24 bits. */
#ifdef TM_X86
AVX2 static int merge_avx2(uint16_t *acc, const uint8_t *arm, const uint32_t *az, const uint8_t *st,
                           const uint32_t *sz, int n)
{
    const __m256i far = _mm256_set1_epi32(0xffffff);
    int x = 0;
    for (; x + 8 <= n; x += 8) {
        __m256i za = _mm256_srli_epi32(_mm256_loadu_si256((const __m256i *)(az + x)), 8);
        __m256i zs = _mm256_srli_epi32(_mm256_loadu_si256((const __m256i *)(sz + x)), 8);
        __m256i nearer = _mm256_or_si256(_mm256_cmpgt_epi32(za, zs), /* both below 2^24: signed compare is exact */
                                         _mm256_cmpeq_epi32(za, far));
        __m256i v = _mm256_blendv_epi8(_mm256_loadu_si256((const __m256i *)(arm + 4 * x)),
                                       _mm256_loadu_si256((const __m256i *)(st + 4 * x)), nearer);
        __m256i lo = _mm256_cvtepu8_epi16(_mm256_castsi256_si128(v)),
                hi = _mm256_cvtepu8_epi16(_mm256_extracti128_si256(v, 1));
        uint16_t *a = acc + 4 * x;
        _mm256_storeu_si256((__m256i *)a, _mm256_add_epi16(lo, _mm256_loadu_si256((const __m256i *)a)));
        _mm256_storeu_si256((__m256i *)(a + 16), _mm256_add_epi16(hi, _mm256_loadu_si256((const __m256i *)(a + 16))));
    }
    return x;
}
#endif

static void span_merge(uint16_t *acc, const uint8_t *arm, const uint32_t *az, const uint8_t *st, const uint32_t *sz,
                       int n, int simd)
{
    int x = 0;
#ifdef TM_X86
    if (simd)
        x = merge_avx2(acc, arm, az, st, sz, n);
#endif
    for (; x < n; x++) {
        const uint8_t *q = sz[x] >> 8 < az[x] >> 8 || az[x] >> 8 == 0xffffffu ? st + 4 * x : arm + 4 * x;
        for (int ch = 0; ch < 4; ch++)
            acc[4 * x + ch] += q[ch];
    }
}

/* A row of the frame from its sums: rgb = clamp(acc * g * vig + 0.5, 0, 255)
 * truncated, alpha (the label) left as it is; with cnt > 0 the sums are
 * cnt times the row's own pixels (where every render is the middle one),
 * taken from q without being stored. The vector code does the same IEEE
 * operations in the same order, so the bytes are the same. */
#ifdef TM_X86
AVX2 static int compose_avx2(uint8_t *q, const uint16_t *acc, int cnt, const float *vig, float g, int n)
{
    const __m256i vcnt = _mm256_set1_epi32(cnt);
    const __m256 vg = _mm256_set1_ps(g), half = _mm256_set1_ps(0.5f), lo = _mm256_setzero_ps(),
                 hi = _mm256_set1_ps(255.0f);
    const __m256i alpha = _mm256_set1_epi32((int)0xff000000u), order = _mm256_setr_epi32(0, 4, 1, 5, 2, 6, 3, 7);
    __m256i pair[4];
    for (int k = 0; k < 4; k++)
        pair[k] = _mm256_setr_epi32(2 * k, 2 * k, 2 * k, 2 * k, 2 * k + 1, 2 * k + 1, 2 * k + 1, 2 * k + 1);
    int x = 0;
    for (; x + 8 <= n; x += 8) {
        __m256 gx = _mm256_mul_ps(vg, _mm256_loadu_ps(vig + x));
        __m256i m[4];
        for (int k = 0; k < 4; k++) { /* pixels x + 2k, x + 2k + 1 */
            __m256i sum = cnt ? _mm256_mullo_epi32(_mm256_cvtepu8_epi32(_mm_loadl_epi64((const __m128i *)(q + 4 * x + 8 * k))), vcnt)
                              : _mm256_cvtepu16_epi32(_mm_loadu_si128((const __m128i *)(acc + 4 * x + 8 * k)));
            __m256 a = _mm256_cvtepi32_ps(sum);
            __m256 v = _mm256_add_ps(_mm256_mul_ps(a, _mm256_permutevar8x32_ps(gx, pair[k])), half);
            m[k] = _mm256_cvttps_epi32(_mm256_min_ps(_mm256_max_ps(v, lo), hi));
        }
        __m256i b = _mm256_packus_epi16(_mm256_packus_epi32(m[0], m[1]), _mm256_packus_epi32(m[2], m[3]));
        b = _mm256_permutevar8x32_epi32(b, order);
        __m256i old = _mm256_loadu_si256((const __m256i *)(q + 4 * x));
        _mm256_storeu_si256((__m256i *)(q + 4 * x), _mm256_blendv_epi8(b, old, alpha));
    }
    return x;
}
#endif

static void compose_span(uint8_t *q, const uint16_t *acc, int cnt, const float *vig, float g, int x0, int x1,
                         int simd)
{
    if (x1 <= x0)
        return;
    q += 4 * (size_t)x0;
    acc += 4 * (size_t)x0;
    vig += x0;
    int x = 0, n = x1 - x0;
#ifdef TM_X86
    if (simd)
        x = compose_avx2(q, acc, cnt, vig, g, n);
#endif
    for (; x < n; x++) {
        float gx = g * vig[x];
        for (int ch = 0; ch < 3; ch++) {
            float v = (float)(cnt ? cnt * q[4 * x + ch] : acc[4 * x + ch]) * gx + 0.5f;
            q[4 * x + ch] = (uint8_t)(v > 255.0f ? 255 : v < 0.0f ? 0 : (int)v);
        }
    }
}

/* Grow box (x0, y0, x1, y1; pixels, end exclusive) by a world point seen
 * with a pad of pad_m around it. */
static void grow(const sim_world *w, const double P[3], double pad_m, double b[4])
{
    const sim_camera_params *c = &w->p.camera;
    sim_point pt;
    sim_camera_project(&w->cam.pose, c, P, &pt);
    if (pt.depth_m < 0.05) { /* at or behind the camera: the whole image */
        b[0] = b[1] = -1e9;
        b[2] = b[3] = 1e9;
        return;
    }
    double r = c->fx * pad_m / pt.depth_m;
    b[0] = fmin(b[0], pt.u - r);
    b[1] = fmin(b[1], pt.v - r);
    b[2] = fmax(b[2], pt.u + r);
    b[3] = fmax(b[3], pt.v + r);
}

/* How far each moving body's surfaces reach from its frame (its centre of
 * mass): the shoulder, upper arm, forearm, wrist and hand (the tool is
 * covered by the end-effector point, with END_REACH_M about it; the box
 * spans the hand to it). Generous by a centimetre or two. */
static const double BODY_REACH_M[SIM_ARM_JOINTS] = {0.09, 0.10, 0.09, 0.06, 0.07};
#define END_REACH_M 0.03

/* The image box the arms cover at the given physics steps. Their shadows
 * need no room of their own: the shadow map is drawn once a frame
 * (sim_shade.c) and every render of the exposure reads the same one, so a
 * table pixel no arm covers in either of two renders is the same in both,
 * shadowed or not. (If the map were drawn per render, the box would have to
 * cover where each shadow falls too.) */
static void moving_box(const sim_world *w, const long long *steps, int n, int out[4])
{
    const sim_camera_params *c = &w->p.camera;
    double b[4] = {1e9, 1e9, -1e9, -1e9};
    for (int k = 0; k < n; k++)
        for (int a = 0; a < SIM_MAX_ARMS; a++) {
            const sim_arm *arm = &w->arm[a];
            if (!arm->enabled)
                continue;
            const sim_pose *bodies = hist_at(w, steps[k]) + a * SIM_ARM_JOINTS;
            for (int j = 0; j < arm->n_bodies; j++)
                grow(w, bodies[j].p, BODY_REACH_M[j], b);
            sim_pose ee;
            double tip[3];
            sim_arm_part_pose_from(arm, bodies, arm->ee_part, &ee);
            sim_pose_apply(&ee, arm->ee_local, tip);
            grow(w, tip, END_REACH_M, b);
        }
    out[0] = (int)fmax(0, floor(b[0]));
    out[1] = (int)fmax(0, floor(b[1]));
    out[2] = (int)fmin(c->width, ceil(b[2]) + 1);
    out[3] = (int)fmin(c->height, ceil(b[3]) + 1);
    if (out[2] <= out[0] || out[3] <= out[1])
        out[0] = out[1] = out[2] = out[3] = 0;
}

/* Draw into the exposure framebuffer. Mesa draws a window's framebuffer
 * upside down against a framebuffer object, so the projection is flipped
 * in y (and with it which side of a triangle is its front): the pixels then
 * come out the same as in the window, bit for bit, only with rows top down. */
void sim_flipped_begin(sim_world *w)
{
    double m[16];
    sim_camera_gl_projection(&w->p.camera, m);
    for (int c = 0; c < 4; c++)
        m[4 * c + 1] = -m[4 * c + 1];
    glBindFramebuffer(GL_FRAMEBUFFER, w->blur_fbo);
    glMatrixMode(GL_PROJECTION);
    glLoadMatrixd(m);
    glMatrixMode(GL_MODELVIEW);
    glFrontFace(GL_CW);
}

void sim_flipped_end(sim_world *w)
{
    double m[16];
    sim_camera_gl_projection(&w->p.camera, m);
    glFrontFace(GL_CCW);
    glMatrixMode(GL_PROJECTION);
    glLoadMatrixd(m);
    glMatrixMode(GL_MODELVIEW);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

static void set_views(sim_world *w, long long step)
{
    for (int a = 0; a < SIM_MAX_ARMS; a++)
        w->view[a] = w->timed && w->arm[a].enabled ? hist_at(w, step) + a * SIM_ARM_JOINTS : NULL;
}

/* The exposure's renders drawn in the window, the middle one last (its
 * depth and labels stay): the sums of each row's renders into w->acc, the
 * others drawn inside the box only. */
static void exposure_in_window(sim_world *w, int S, int mid, const long long *step, const uint8_t *rows,
                               const int box[4], int sums[4])
{
    const int W = w->p.camera.width, H = w->p.camera.height;
    sums[0] = sums[1] = 0; /* every pixel's sum is in w->acc */
    sums[2] = W;
    sums[3] = H;
    if (!w->compose) { /* one render, taken as it is */
        set_views(w, step[mid]);
        glDisable(GL_SCISSOR_TEST);
        sim_render_draw(w);
        return;
    }
    /* Only the box gets sums from more than one render: the rest is set by
     * the middle one. */
    for (int y = box[1]; y < box[3]; y++)
        memset(w->acc + 4 * ((size_t)W * y + box[0]), 0, 4 * (size_t)(box[2] - box[0]) * sizeof w->acc[0]);
    for (int k = 0; k < S; k++) {
        int i = k < S - 1 ? (k < mid ? k : k + 1) : mid;
        set_views(w, step[i]);
        if (i != mid) {
            glEnable(GL_SCISSOR_TEST);
            glScissor(box[0], H - box[3], box[2] - box[0], box[3] - box[1]); /* window rows run bottom up */
        } else {
            glDisable(GL_SCISSOR_TEST);
        }
        sim_render_draw(w);
        for (int y = 0; y < H; y++) {
            int in_rows = y >= box[1] && y < box[3], cnt = __builtin_popcount(rows[y]);
            int mine = rows[y] >> i & 1;
            const uint8_t *q = w->rgba + 4 * (size_t)W * y;
            uint16_t *acc = w->acc + 4 * (size_t)W * y;
            if (i != mid) {
                if (mine && in_rows)
                    span(acc, q, box[0], box[2], 1, 0, w->simd);
            } else if (!in_rows) {
                span(acc, q, 0, W, cnt, 1, w->simd);
            } else {
                span(acc, q, 0, box[0], cnt, 1, w->simd);
                span(acc, q, box[0], box[2], mine, 0, w->simd);
                span(acc, q, box[2], W, cnt, 1, w->simd);
            }
        }
    }
}

/* The part of box (its columns, the rows between the first and the last
 * whose exposure integrates render i) that render i is needed in, in rb;
 * 0 if none. With a rolling shutter the first and last renders of an
 * exposure reach only the top or the bottom of the image. */
static int rows_of(const uint8_t *rows, int i, const int box[4], int rb[4])
{
    int y0 = box[1], y1 = box[3];
    while (y0 < y1 && !(rows[y0] >> i & 1))
        y0++;
    while (y1 > y0 && !(rows[y1 - 1] >> i & 1))
        y1--;
    rb[0] = box[0];
    rb[1] = y0;
    rb[2] = box[2];
    rb[3] = y1;
    return y1 > y0 && box[2] > box[0];
}

/* One render's box from the exposure framebuffer: colour and depth. */
static void read_box(const int box[4], uint8_t *rgba, uint32_t *z)
{
    const int bw = box[2] - box[0], bh = box[3] - box[1];
    glReadPixels(box[0], box[1], bw, bh, GL_RGBA, GL_UNSIGNED_BYTE, rgba);
    glReadPixels(box[0], box[1], bw, bh, GL_DEPTH_STENCIL, GL_UNSIGNED_INT_24_8, z);
}

/* One box of the exposure framebuffer read back into full-frame buffers
 * (rows of W pixels, top first) at the same place. */
static void read_into(const int b[4], int W, uint8_t *rgba, uint32_t *z)
{
    const int bw = b[2] - b[0], bh = b[3] - b[1];
    size_t at = (size_t)W * b[1] + b[0];
    glPixelStorei(GL_PACK_ROW_LENGTH, W);
    glReadPixels(b[0], b[1], bw, bh, GL_RGBA, GL_UNSIGNED_BYTE, rgba + 4 * at);
    glReadPixels(b[0], b[1], bw, bh, GL_DEPTH_STENCIL, GL_UNSIGNED_INT_24_8, z + at);
    glPixelStorei(GL_PACK_ROW_LENGTH, 0);
}

static void scissor(const int b[4]) { glScissor(b[0], b[1], b[2] - b[0], b[3] - b[1]); }

/* Every render of the exposure but the middle one, the arms alone in the
 * exposure framebuffer (flipped), each over the rows of box whose exposure
 * integrates it, merged by depth with the static scene into the sums:
 * st_rgba, st_z are the static scene's pixel at box's first row and
 * column, rows st_stride pixels apart. */
static void merge_other_renders(sim_world *w, int S, int mid, const long long *step, const uint8_t *rows,
                                const int box[4], const uint8_t *st_rgba, const uint32_t *st_z, int st_stride)
{
    const int W = w->p.camera.width, bw = box[2] - box[0];
    for (int i = 0; i < S; i++) {
        int rb[4];
        if (i == mid || !rows_of(rows, i, box, rb))
            continue;
        set_views(w, step[i]);
        scissor(rb);
        sim_render_draw(w);
        read_box(rb, w->blur_rgba, w->blur_z);
        for (int y = rb[1]; y < rb[3]; y++)
            if (rows[y] >> i & 1) {
                size_t r = (size_t)bw * (size_t)(y - rb[1]), q = (size_t)st_stride * (size_t)(y - box[1]);
                span_merge(w->acc + 4 * ((size_t)W * y + box[0]), w->blur_rgba + 4 * r, w->blur_z + r,
                           st_rgba + 4 * q, st_z + q, bw, w->simd);
            }
    }
}

/* The exposure with the kept picture (sim_cache.c): the static scene alone
 * under the frame's shadow map is shade_* (as last drawn) except in
 * `redraw`, where it is drawn again; every render, the middle one too, draws the arms alone
 * in the exposure framebuffer and is merged with it by depth, the middle
 * inside the arms' own box into the frame (w->cache_frame) and its
 * z-buffer (w->cache_zmix), the others inside the moving box into the
 * sums. Nothing draws the static scene outside `redraw`. */
static void exposure_cached(sim_world *w, int S, int mid, const long long *step, const uint8_t *rows,
                            const int box[4], const int redraw[][4], int n_redraw, int sums[4])
{
    const int W = w->p.camera.width, H = w->p.camera.height, bw = box[2] - box[0], bh = box[3] - box[1];
    glEnable(GL_SCISSOR_TEST);
    /* The middle render, in the window as the full render draws it: the
     * static scene there (the window's picture, drawn again in redraw),
     * with the arms drawn alone in their box and merged by depth (as
     * sim_cache_frame does). */
    w->shade_redrawn_px = 0;
    w->draw_only = SIM_DRAW_STATIC;
    for (int k = 0; k < n_redraw; k++) {
        const int *r = redraw[k], rw = r[2] - r[0], rh = r[3] - r[1];
        w->shade_redrawn_px += (long)rw * rh;
        glScissor(r[0], H - r[3], rw, rh); /* window rows run bottom up */
        sim_render_draw(w);
        glReadPixels(r[0], H - r[3], rw, rh, GL_RGBA, GL_UNSIGNED_BYTE, w->blur_rgba); /* bottom row first */
        for (int y = r[1]; y < r[3]; y++)
            memcpy(w->shade_win + 4 * ((size_t)W * y + r[0]), w->blur_rgba + 4 * (size_t)rw * (r[3] - 1 - y),
                   4 * (size_t)rw);
    }
    w->draw_only = SIM_DRAW_ARMS;
    set_views(w, step[mid]);
    double bb[4] = {1e9, 1e9, -1e9, -1e9};
    int mb[4];
    sim_arms_box_grow(w, bb);
    sim_box_pixels(w, bb, mb);
    const int *cd = w->cache_dirty;
    for (int y = cd[1]; y < cd[3]; y++) {
        size_t zi = (size_t)W * (H - 1 - y) + cd[0];
        memcpy(w->cache_zmix + zi, w->cache_z + zi, (size_t)(cd[2] - cd[0]) * sizeof w->cache_z[0]);
    }
    memcpy(w->cache_dirty, mb, sizeof mb);
    memcpy(w->cache_frame, w->shade_win, 4 * (size_t)W * (size_t)H);
    const int mw = mb[2] - mb[0], mh = mb[3] - mb[1];
    if (mw > 0 && mh > 0) {
        glScissor(mb[0], H - mb[3], mw, mh);
        sim_render_draw(w);
        glReadPixels(mb[0], H - mb[3], mw, mh, GL_RGBA, GL_UNSIGNED_BYTE, w->cache_arm); /* bottom row first */
        glReadPixels(mb[0], H - mb[3], mw, mh, GL_DEPTH_COMPONENT, GL_UNSIGNED_INT, w->cache_armz);
        for (int y = mb[1]; y < mb[3]; y++) {
            size_t i = (size_t)W * y + mb[0], zi = (size_t)W * (H - 1 - y) + mb[0];
            size_t r = (size_t)mw * (size_t)(mb[3] - 1 - y);
            sim_cache_merge_row(w->cache_frame + 4 * i, w->cache_zmix + zi, w->shade_win + 4 * i, w->cache_z + zi,
                                w->cache_arm + 4 * r, w->cache_armz + r, mw, w->zshift, w->simd);
        }
    }
    /* The other renders, in the exposure framebuffer (flipped), as the full
     * exposure draws them: the static scene there (its own picture, drawn
     * again in redraw) and the arms alone, merged by depth. */
    sim_flipped_begin(w);
    w->draw_only = SIM_DRAW_STATIC;
    for (int k = 0; k < n_redraw; k++) {
        scissor(redraw[k]);
        sim_render_draw(w);
        read_into(redraw[k], W, w->shade_rgba, w->shade_z);
    }
    w->draw_only = SIM_DRAW_ARMS;
    w->clear_depth_only = 1; /* the merges read no colour where the arms drew nothing */
    /* The others, inside the moving box; outside it the sums are the
     * middle render times the row's count, taken from the frame. */
    for (int i = 0; i < 4; i++)
        sums[i] = bw > 0 && bh > 0 ? box[i] : 0;
    if (bw > 0 && bh > 0) {
        for (int y = box[1]; y < box[3]; y++)
            span(w->acc + 4 * (size_t)W * y, w->cache_frame + 4 * (size_t)W * y, box[0], box[2], rows[y] >> mid & 1,
                 1, w->simd);
        scissor(box);
        const size_t at = (size_t)W * box[1] + box[0];
        merge_other_renders(w, S, mid, step, rows, box, w->shade_rgba + 4 * at, w->shade_z + at, W);
    }
    w->draw_only = 0;
    w->clear_depth_only = 0;
    sim_flipped_end(w);
    glDisable(GL_SCISSOR_TEST);
}

/* The same sums with the middle render drawn first, in the window, and the
 * others in the box only, in the exposure framebuffer (flipped like the
 * window: bit-equal pixels). Outside the box every render is the middle
 * one, since nothing else moves and every render reads the same shadow
 * map. Inside it the static scene is the same in every render, so it is
 * drawn once, alone, and each other render draws only the arms; the two
 * are merged pixel by pixel by depth (span_merge). The shadow map is drawn
 * first, at the first render's poses, as the in-window order does. With
 * the kept picture (sim_cache.c) exposure_cached does it instead, and
 * *cached says so: the frame is then w->cache_frame. */
static void exposure_offscreen(sim_world *w, int S, int mid, const long long *step, const uint8_t *rows,
                               const int box[4], int sums[4], int *cached)
{
    const int W = w->p.camera.width, bw = box[2] - box[0], bh = box[3] - box[1];
    sim_cache_shadow_prepare(w);
    if (w->prog && w->p.shadows) {
        set_views(w, step[0]);
        sim_shade_begin(w);
        sim_shade_end(w);
    }
    const sim_pose *shadow_views[SIM_MAX_ARMS];
    memcpy(shadow_views, w->view, sizeof shadow_views);
    int redraw[SIM_REDRAW_BOXES][4], n_redraw = 0;
    *cached = w->p.shadows && sim_cache_shaded(w, shadow_views, redraw, &n_redraw);
    if (*cached) {
        exposure_cached(w, S, mid, step, rows, box, redraw, n_redraw, sums);
        return;
    }
    set_views(w, step[mid]);
    glDisable(GL_SCISSOR_TEST);
    sim_render_draw(w);
    /* Outside the box the sums are the middle render times the row's count:
     * the composition takes them from the frame (sums[] is where w->acc
     * holds them). */
    for (int i = 0; i < 4; i++)
        sums[i] = bw > 0 && bh > 0 ? box[i] : 0;
    if (bw <= 0 || bh <= 0)
        return;
    for (int y = box[1]; y < box[3]; y++)
        span(w->acc + 4 * (size_t)W * y, w->rgba + 4 * (size_t)W * y, box[0], box[2], rows[y] >> mid & 1, 1, w->simd);
    glEnable(GL_SCISSOR_TEST);
    glScissor(box[0], box[1], bw, bh); /* the framebuffer's rows, drawn flipped, run top down */
    sim_flipped_begin(w);
    w->draw_only = SIM_DRAW_STATIC;
    sim_render_draw(w);
    read_box(box, w->stat_rgba, w->stat_z);
    w->draw_only = SIM_DRAW_ARMS;
    merge_other_renders(w, S, mid, step, rows, box, w->stat_rgba, w->stat_z, bw);
    w->draw_only = 0;
    sim_flipped_end(w);
    glDisable(GL_SCISSOR_TEST);
}

mv_status sim_timing_frame(sim_world *w, sim_frame *f)
{
    const sim_camera_params *c = &w->p.camera;
    const int W = c->width, H = c->height;
    const double dt = w->p.physics_dt_s;
    double exp_s = w->timed ? 1e-3 * c->exposure_ms : 0, rs_s = w->timed ? 1e-3 * c->rolling_shutter_ms : 0;
    double mid_off = 0.5 * (rs_s + exp_s), t0 = sim_time_s(w);
    long long tick = 0;
    if (w->timed) {
        mv_status s = next_tick(w, mid_off, &tick);
        if (s != MV_OK)
            return s;
        t0 = w->phase_s + (double)tick / c->fps;
    }
    const int S = blur_count(c), mid = S / 2;
    double t[SIM_MAX_BLUR];
    long long step[SIM_MAX_BLUR];
    for (int i = 0; i < S; i++) {
        t[i] = t0 + (i + 0.5) * (rs_s + exp_s) / S;
        step[i] = llround(t[i] / dt);
    }
    /* Which renders each row integrates: those inside its exposure, or the
     * nearest one when the exposure falls between two. */
    uint8_t rows[MV_MAX_HEIGHT];
    for (int y = 0; y < H; y++) {
        double r0 = t0 + (H > 1 ? rs_s * y / (H - 1) : 0), r1 = r0 + exp_s;
        int bits = 0, best = 0;
        for (int i = 0; i < S; i++) {
            if (t[i] >= r0 - 1e-9 && t[i] <= r1 + 1e-9)
                bits |= 1 << i;
            if (fabs(t[i] - 0.5 * (r0 + r1)) < fabs(t[best] - 0.5 * (r0 + r1)))
                best = i;
        }
        rows[y] = (uint8_t)(bits ? bits : 1 << best);
    }
    sim_camera_next(&w->cam, c);
    /* Outside the box where the arms move during the exposure every
     * render is the middle one, so the others are drawn
     * inside it only (an exact shortcut: the camera's pose is fixed within a
     * frame and nothing else moves). */
    int box[4] = {0, 0, W, H};
    if (S > 1)
        moving_box(w, step, S, box);

    int sums[4], cached = 0;
    if (w->blur_fbo)
        exposure_offscreen(w, S, mid, step, rows, box, sums, &cached);
    else
        exposure_in_window(w, S, mid, step, rows, box, sums);
    uint8_t *img = cached ? w->cache_frame : w->rgba;
    for (int a = 0; a < SIM_MAX_ARMS; a++)
        w->view[a] = NULL;
    if (w->compose) {
        float gain = (float)(1.0 + mv_rng_gauss(&w->fx_rng) * c->gain_flicker);
        for (int y = 0; y < H; y++) {
            int cnt = __builtin_popcount(rows[y]);
            float g = gain / (float)cnt;
            uint8_t *q = img + 4 * (size_t)W * y;
            const uint16_t *acc = w->acc + 4 * (size_t)W * y;
            const float *vig = w->vig + (size_t)W * y;
            if (y < sums[1] || y >= sums[3]) {
                compose_span(q, acc, cnt, vig, g, 0, W, w->simd);
            } else {
                compose_span(q, acc, cnt, vig, g, 0, sums[0], w->simd);
                compose_span(q, acc, 0, vig, g, sums[0], sums[2], w->simd);
                compose_span(q, acc, cnt, vig, g, sums[2], W, w->simd);
            }
        }
    }
    GLint dw, dh, bytes;
    void *zb;
    if (!OSMesaGetDepthBuffer(w->gl, &dw, &dh, &bytes, &zb))
        return MV_FAIL(MV_ERR_DEVICE, "no OSMesa depth buffer");
    /* With the kept picture the window is not drawn: OSMesa copies it
     * into w->rgba when this context is made current again, so the frame
     * is kept apart (see sim_cache.c). */
    w->zbuf = cached ? (const void *)w->cache_zmix : zb;
    w->frame = img;
    w->rendered = 1;
    w->frame_step = w->timed ? step[mid] : w->steps;
    if (w->frame_step > w->steps)
        w->frame_step = w->steps;
    f->stamp_s = w->timed ? t0 + mid_off : sim_time_s(w);
    f->seq = w->timed ? (uint64_t)tick : w->seq++;
    sim_postproc(w, f);
    return MV_OK;
}

mv_status sim_gt_ee_frame(const sim_world *w, int arm, sim_point *out)
{
    if (!w || arm < 0 || arm >= SIM_MAX_ARMS || !w->arm[arm].enabled || !out)
        return MV_FAIL(MV_ERR_ARG, "no arm %d, or NULL output", arm);
    if (!w->timed || w->frame_step == w->steps)
        return sim_gt_ee(w, arm, out);
    const sim_arm *a = &w->arm[arm];
    sim_pose pose;
    sim_arm_part_pose_from(a, hist_at(w, w->frame_step) + arm * SIM_ARM_JOINTS, a->ee_part, &pose);
    double p[3];
    sim_pose_apply(&pose, a->ee_local, p);
    sim_gt_project(w, p, out);
    return MV_OK;
}
