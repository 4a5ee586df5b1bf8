/* The untimed camera's frame from a cached picture of the static scene.
 *
 * With the camera still, the table, the clutter and (look = real) the wall
 * look the same in every frame: nothing moves them, the light is fixed, and
 * without shadows the arms change nothing on them. So the static scene is
 * drawn once, alone, and kept (colour with its labels, and Mesa's z-buffer);
 * each frame draws only the arms, inside the image box they can cover
 * (each part's bounding sphere, sim_shapes_bound, projected), and takes each pixel of
 * that box from the static picture where its depth is less, else from the
 * arms (their clear colour and far depth where they drew nothing). That is
 * the pixel the whole scene drawn at once gives: sim_draw_scene draws the
 * arms first, and a static fragment replaces them only where it passes
 * GL_LESS; among the static fragments the one kept is the first of the
 * least depth either way. Outside the box the frame is the static picture.
 * Colour, labels and depth are bit for bit those of the full render
 * (test_cache compares them frame by frame).
 *
 * The picture is redrawn whenever the camera's pose changes: a handheld
 * camera moves every frame, so it takes the full render every frame, as
 * before (the picture is only drawn once the pose has held for two frames).
 * Not used with shadows (the arms' shadow falls on the static scene), with
 * camera timing or image composition (sim_timing.c), or with a 2-byte
 * z-buffer. */
#define GL_GLEXT_PROTOTYPES 1
#include "sim_ode/sim_internal.h"

#include <GL/glext.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#if defined(__x86_64__) && defined(__GNUC__)
#define SC_X86 1
#include <immintrin.h>
#define AVX2 __attribute__((target("avx2")))
#endif

int sim_cache_shadow_wanted(const sim_world *w);
static mv_status sim_cache_shadow_init(sim_world *w);

int sim_cache_wanted(const sim_world *w)
{
    return !w->p.shadows && !w->timed && !w->compose && w->zbytes == 4 && w->zmask == 0xffffffu;
}

mv_status sim_cache_init(sim_world *w)
{
    if (sim_cache_shadow_wanted(w))
        return sim_cache_shadow_init(w);
    if (!sim_cache_wanted(w))
        return MV_OK;
    size_t n = (size_t)w->p.camera.width * (size_t)w->p.camera.height;
    w->cache_rgba = malloc(4 * n);
    w->cache_frame = malloc(4 * n);
    w->cache_z = malloc(n * sizeof w->cache_z[0]);
    w->cache_zmix = malloc(n * sizeof w->cache_zmix[0]);
    w->cache_arm = malloc(4 * n);
    w->cache_armz = malloc(n * sizeof w->cache_armz[0]);
    if (!w->cache_rgba || !w->cache_frame || !w->cache_z || !w->cache_zmix || !w->cache_arm || !w->cache_armz)
        return MV_FAIL(MV_ERR_NOMEM, "no memory for the static scene's picture");
    w->cache_state = SIM_CACHE_NONE;
    return MV_OK;
}

void sim_cache_destroy(sim_world *w)
{
    free(w->cache_rgba);
    free(w->cache_frame);
    free(w->cache_z);
    free(w->cache_zmix);
    free(w->cache_arm);
    free(w->cache_armz);
    free(w->cache_uv);
    w->cache_uv = NULL;
    w->cache_rgba = w->cache_frame = w->cache_arm = NULL;
    w->cache_z = w->cache_zmix = w->cache_armz = NULL;
    w->cache_state = SIM_CACHE_NONE;
}

/* Draw the static scene alone in the window and keep its colour and depth;
 * the frame's buffers then hold it everywhere. */
static mv_status draw_static(sim_world *w)
{
    const size_t n = (size_t)w->p.camera.width * (size_t)w->p.camera.height;
    glDisable(GL_SCISSOR_TEST);
    w->draw_only = SIM_DRAW_STATIC;
    sim_render_draw(w);
    w->draw_only = 0;
    glFinish(); /* OSMesa copies the window's colour into w->rgba */
    GLint dw, dh, bytes;
    void *zb;
    if (!OSMesaGetDepthBuffer(w->gl, &dw, &dh, &bytes, &zb) || bytes != 4)
        return MV_FAIL(MV_ERR_DEVICE, "no OSMesa depth buffer");
    memcpy(w->cache_rgba, w->rgba, 4 * n);
    memcpy(w->cache_frame, w->rgba, 4 * n);
    memcpy(w->cache_z, zb, n * sizeof w->cache_z[0]);
    memcpy(w->cache_zmix, zb, n * sizeof w->cache_z[0]);
    w->cache_dirty[0] = w->cache_dirty[1] = w->cache_dirty[2] = w->cache_dirty[3] = 0;
    return MV_OK;
}

/* Pixels x0..n-1 of one row: the static picture's (s, and sz as Mesa's
 * z-buffer holds it: 24 bits from bit `shift`) where its depth is less than
 * the arms' (a, and az as glReadPixels gives GL_UNSIGNED_INT depth: the 24
 * bits on top), else the arms'; into out, and oz as Mesa's z-buffer. */
static void merge_c(uint8_t *out, uint32_t *oz, const uint8_t *s, const uint32_t *sz, const uint8_t *a,
                    const uint32_t *az, int x0, int n, int shift)
{
    for (int x = x0; x < n; x++) {
        uint32_t ds = sz[x] >> shift & 0xffffffu, da = az[x] >> 8;
        int st = ds < da;
        memcpy(out + 4 * x, (st ? s : a) + 4 * x, 4);
        oz[x] = st ? sz[x] : da << shift;
    }
}

#ifdef SC_X86
AVX2 static int merge_avx2(uint8_t *out, uint32_t *oz, const uint8_t *s, const uint32_t *sz, const uint8_t *a,
                           const uint32_t *az, int n, int shift)
{
    const __m128i sh = _mm_cvtsi32_si128(shift);
    const __m256i m = _mm256_set1_epi32(0xffffff);
    int x = 0;
    for (; x + 8 <= n; x += 8) {
        __m256i vs = _mm256_loadu_si256((const __m256i *)(sz + x));
        __m256i ds = _mm256_and_si256(_mm256_srl_epi32(vs, sh), m);
        __m256i da = _mm256_srli_epi32(_mm256_loadu_si256((const __m256i *)(az + x)), 8);
        __m256i st = _mm256_cmpgt_epi32(da, ds); /* both below 2^24: the signed compare is exact */
        __m256i c = _mm256_blendv_epi8(_mm256_loadu_si256((const __m256i *)(a + 4 * x)),
                                       _mm256_loadu_si256((const __m256i *)(s + 4 * x)), st);
        _mm256_storeu_si256((__m256i *)(out + 4 * x), c);
        _mm256_storeu_si256((__m256i *)(oz + x), _mm256_blendv_epi8(_mm256_sll_epi32(da, sh), vs, st));
    }
    return x;
}
#endif

void sim_cache_merge_row(uint8_t *out, uint32_t *oz, const uint8_t *s, const uint32_t *sz, const uint8_t *a,
                         const uint32_t *az, int n, int shift, int simd)
{
    int x = 0;
#ifdef SC_X86
    if (simd)
        x = merge_avx2(out, oz, s, sz, a, az, n, shift);
#endif
    merge_c(out, oz, s, sz, a, az, x, n, shift);
}

/* Grow b by the image extent of a sphere (centre c in the camera frame,
 * radius r): it lies inside the cube c +- r, whose u = fx x / z + cx (and v)
 * are extreme at its corners. 0 if the sphere reaches behind z = 1 cm. */
static int grow(const sim_camera_params *p, const double c[3], double r, double b[4])
{
    double z0 = c[2] - r, z1 = c[2] + r;
    if (z0 < 0.01)
        return 0;
    for (int k = 0; k < 2; k++) {
        double f = k ? p->fy : p->fx, o = k ? p->cy : p->cx, x0 = c[k] - r, x1 = c[k] + r;
        double lo = fmin(fmin(x0 / z0, x0 / z1), fmin(x1 / z0, x1 / z1));
        double hi = fmax(fmax(x0 / z0, x0 / z1), fmax(x1 / z0, x1 / z1));
        b[k] = fmin(b[k], f * lo + o);
        b[2 + k] = fmax(b[2 + k], f * hi + o);
    }
    return 1;
}

/* The bounding sphere of arm a's part as it is drawn now: its centre in the
 * world and its radius, with a millimetre for the rounding of the vertices
 * (and a pixel either way in sim_box_pixels for the rasteriser's). 0 if the
 * arm or the part is not drawn. */
static int part_sphere(const sim_world *w, int a, int part, double at[3], double *r)
{
    const sim_arm *arm = &w->arm[a];
    if (!arm->enabled || !arm->list[part] || arm->bound[part][3] < 0)
        return 0;
    sim_pose pose;
    sim_part_drawn_pose(w, a, part, &pose);
    sim_pose_apply(&pose, arm->bound[part], at);
    *r = arm->bound[part][3] + 1e-3;
    return 1;
}

void sim_arms_box_grow(const sim_world *w, double b[4])
{
    const sim_camera_params *c = &w->p.camera;
    for (int a = 0; a < SIM_MAX_ARMS; a++)
        for (int part = 0; part < SIM_PART_COUNT; part++) {
            double at[3], cam[3], r;
            if (!part_sphere(w, a, part, at, &r))
                continue;
            sim_pose_apply(&w->cam.pose, at, cam);
            if (!grow(c, cam, r, b)) {
                b[0] = b[1] = -1e9;
                b[2] = b[3] = 1e9;
                return;
            }
        }
}

void sim_box_pixels(const sim_world *w, const double b[4], int out[4])
{
    const sim_camera_params *c = &w->p.camera;
    out[0] = (int)fmax(0, floor(b[0]) - 1);
    out[1] = (int)fmax(0, floor(b[1]) - 1);
    out[2] = (int)fmin(c->width, ceil(b[2]) + 2);
    out[3] = (int)fmin(c->height, ceil(b[3]) + 2);
    if (out[2] <= out[0] || out[3] <= out[1])
        out[0] = out[1] = out[2] = out[3] = 0;
}

/* Put the static picture back over rows y0..y1-1, columns x0..x1-1. */
static void restore(sim_world *w, const int b[4])
{
    const size_t W = (size_t)w->p.camera.width, H = (size_t)w->p.camera.height;
    for (int y = b[1]; y < b[3]; y++) {
        size_t i = W * (size_t)y + (size_t)b[0], zi = W * (H - 1 - (size_t)y) + (size_t)b[0];
        size_t len = (size_t)(b[2] - b[0]);
        memcpy(w->cache_frame + 4 * i, w->cache_rgba + 4 * i, 4 * len);
        memcpy(w->cache_zmix + zi, w->cache_z + zi, len * sizeof w->cache_z[0]);
    }
}

int sim_cache_frame(sim_world *w)
{
    if (!w->cache_frame || w->cache_off)
        return 0;
    const int W = w->p.camera.width, H = w->p.camera.height;
    const sim_pose *pose = &w->cam.pose;
    if (w->cache_state != SIM_CACHE_DRAWN || memcmp(&w->cache_pose, pose, sizeof *pose) != 0) {
        /* The picture is drawn once the pose has held for a frame. */
        int held = w->cache_state != SIM_CACHE_NONE && memcmp(&w->cache_pose, pose, sizeof *pose) == 0;
        w->cache_pose = *pose;
        if (!held) {
            w->cache_state = SIM_CACHE_POSE;
            return 0;
        }
        if (draw_static(w) != MV_OK) {
            w->cache_state = SIM_CACHE_NONE;
            return 0;
        }
        w->cache_state = SIM_CACHE_DRAWN;
    } else {
        restore(w, w->cache_dirty);
    }
    int box[4];
    double bb[4] = {1e9, 1e9, -1e9, -1e9};
    sim_arms_box_grow(w, bb);
    sim_box_pixels(w, bb, box);
    memcpy(w->cache_dirty, box, sizeof box);
    w->zbuf = w->cache_zmix;
    w->frame = w->cache_frame;
    const int bw = box[2] - box[0], bh = box[3] - box[1];
    if (bw <= 0 || bh <= 0)
        return 1;
    /* The whole window is cleared: a scissored clear costs llvmpipe a
     * drawn quad, the whole one a flag per tile. The arms fall inside the
     * box. */
    glDisable(GL_SCISSOR_TEST);
    w->draw_only = SIM_DRAW_ARMS;
    sim_render_draw(w);
    w->draw_only = 0;
    /* Both read back through GL, which waits for the draw (Mesa's
     * z-buffer pointer alone may be read before the rasteriser is done). */
    glReadPixels(box[0], H - box[3], bw, bh, GL_RGBA, GL_UNSIGNED_BYTE, w->cache_arm); /* bottom row first */
    glReadPixels(box[0], H - box[3], bw, bh, GL_DEPTH_COMPONENT, GL_UNSIGNED_INT, w->cache_armz);
    for (int y = box[1]; y < box[3]; y++) {
        size_t i = (size_t)W * (size_t)y + (size_t)box[0];
        size_t zi = (size_t)W * (size_t)(H - 1 - y) + (size_t)box[0];
        size_t r = (size_t)bw * (size_t)(box[3] - 1 - y);
        sim_cache_merge_row(w->cache_frame + 4 * i, w->cache_zmix + zi, w->cache_rgba + 4 * i, w->cache_z + zi,
                            w->cache_arm + 4 * r, w->cache_armz + r, bw, w->zshift, w->simd);
    }
    return 1;
}

/* ---- with shadows: the real camera's middle render --------------------
 *
 * The arms' shadow falls on the static scene, so the picture cannot stand
 * in for it everywhere. It is drawn with the static scene's part of the
 * shadow map alone, which the frame's map equals except in the texels the
 * arms cover (the map is the least depth of the static part and the arms,
 * sim_shade.c). A static fragment's shadow is filtered from the 2 x 2
 * texels about where it falls in the map; so where that is more than a
 * texel from every texel the arms can cover, and no arm covers the pixel,
 * the middle render's pixel is the picture's. Where each pixel's static
 * surface falls in the map is found once, with the picture, from its depth;
 * each frame takes the box of the pixels that fall within three texels of
 * the arms' bounding spheres seen from the light, with the arms' own box,
 * and draws the whole scene inside it only. */

int sim_cache_shadow_wanted(const sim_world *w)
{
    return w->p.shadows && w->prog && w->shadow_fbo && w->blur_fbo && w->zbytes == 4 && w->zmask == 0xffffffu;
}

static mv_status sim_cache_shadow_init(sim_world *w)
{
    size_t n = (size_t)w->p.camera.width * (size_t)w->p.camera.height;
    w->cache_rgba = malloc(4 * n);
    w->cache_z = malloc(n * sizeof w->cache_z[0]);
    w->cache_zmix = malloc(n * sizeof w->cache_zmix[0]);
    w->cache_uv = malloc(2 * n * sizeof w->cache_uv[0]);
    w->cache_frame = malloc(4 * n);
    if (!w->cache_rgba || !w->cache_z || !w->cache_zmix || !w->cache_uv || !w->cache_frame)
        return MV_FAIL(MV_ERR_NOMEM, "no memory for the static scene's picture");
    w->cache_state = SIM_CACHE_NONE;
    return MV_OK;
}

static void picture_uv(sim_world *w)
{
    const sim_camera_params *c = &w->p.camera;
    const int W = c->width, H = c->height;
    sim_pose lp;
    double s;
    sim_shade_light_uv(w, &lp, &s);
    const double n = c->near_m, f = c->far_m, M = w->zmax;
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            float *uv = w->cache_uv + 2 * ((size_t)W * y + x);
            uint32_t raw = w->cache_z[(size_t)W * (H - 1 - y) + x] >> w->zshift & w->zmask;
            if (raw >= w->zmask) {
                uv[0] = uv[1] = NAN;
                continue;
            }
            double z = f * n * M / (f * M - (f - n) * raw);
            double pc[3] = {(x - c->cx) / c->fx * z, (y - c->cy) / c->fy * z, z}, pw[3], pl[3];
            sim_pose_apply_inv(&w->cam.pose, pc, pw);
            sim_pose_apply(&lp, pw, pl);
            uv[0] = (float)(s * pl[0] + 0.5);
            uv[1] = (float)(s * pl[1] + 0.5);
        }
}

void sim_cache_shadow_prepare(sim_world *w)
{
    if (!w->cache_uv || w->cache_off)
        return;
    const sim_pose *pose = &w->cam.pose;
    int same = memcmp(&w->cache_pose, pose, sizeof *pose) == 0;
    if (w->cache_state == SIM_CACHE_DRAWN && same)
        return;
    if (w->cache_state == SIM_CACHE_NONE || !same) {
        w->cache_pose = *pose;
        w->cache_state = SIM_CACHE_POSE;
        return;
    }
    /* The static scene alone under its own part of the shadow map. */
    const size_t n = (size_t)w->p.camera.width * (size_t)w->p.camera.height;
    glDisable(GL_SCISSOR_TEST);
    w->shadow_statics_only = 1;
    w->shadow_done = 0;
    w->draw_only = SIM_DRAW_STATIC;
    sim_render_draw(w);
    w->draw_only = 0;
    w->shadow_statics_only = 0;
    w->shadow_done = 0; /* the frame's own map is drawn next */
    glFinish();
    GLint dw, dh, bytes;
    void *zb;
    if (!OSMesaGetDepthBuffer(w->gl, &dw, &dh, &bytes, &zb) || bytes != 4) {
        w->cache_state = SIM_CACHE_NONE;
        return;
    }
    memcpy(w->cache_rgba, w->rgba, 4 * n);
    memcpy(w->cache_z, zb, n * sizeof w->cache_z[0]);
    picture_uv(w);
    w->cache_state = SIM_CACHE_DRAWN;
}

int sim_cache_middle(sim_world *w, const sim_pose *const shadow_views[SIM_MAX_ARMS], const uint32_t **zmix)
{
    if (!w->cache_uv || w->cache_off || w->cache_state != SIM_CACHE_DRAWN ||
        memcmp(&w->cache_pose, &w->cam.pose, sizeof w->cam.pose) != 0)
        return 0;
    const sim_camera_params *c = &w->p.camera;
    const int W = c->width, H = c->height;
    /* The texels the arms can cover in this frame's map. */
    const sim_pose *mid[SIM_MAX_ARMS];
    memcpy(mid, w->view, sizeof mid);
    memcpy(w->view, shadow_views, sizeof mid);
    sim_pose lp;
    double s, d[4] = {1e9, 1e9, -1e9, -1e9};
    sim_shade_light_uv(w, &lp, &s);
    for (int a = 0; a < SIM_MAX_ARMS; a++)
        for (int part = 0; part < SIM_PART_COUNT; part++) {
            double at[3], pl[3], r;
            if (!part_sphere(w, a, part, at, &r))
                continue;
            sim_pose_apply(&lp, at, pl);
            for (int k = 0; k < 2; k++) {
                d[k] = fmin(d[k], s * (pl[k] - r) + 0.5);
                d[2 + k] = fmax(d[2 + k], s * (pl[k] + r) + 0.5);
            }
        }
    memcpy(w->view, mid, sizeof mid);
    const double margin = 3.0 / w->shadow_size;
    const float u0 = (float)(d[0] - margin), v0 = (float)(d[1] - margin), u1 = (float)(d[2] + margin),
                v1 = (float)(d[3] + margin);
    /* Its pixels, and the arms' own. */
    double b[4] = {1e9, 1e9, -1e9, -1e9};
    for (int y = 0; y < H; y++) {
        const float *uv = w->cache_uv + 2 * (size_t)W * y;
        int x0 = -1, x1 = -1;
        for (int x = 0; x < W; x++)
            if (uv[2 * x] >= u0 && uv[2 * x] <= u1 && uv[2 * x + 1] >= v0 && uv[2 * x + 1] <= v1) {
                if (x0 < 0)
                    x0 = x;
                x1 = x;
            }
        if (x0 >= 0) {
            b[0] = fmin(b[0], x0);
            b[2] = fmax(b[2], x1);
            b[1] = fmin(b[1], y);
            b[3] = fmax(b[3], y);
        }
    }
    sim_arms_box_grow(w, b);
    int box[4];
    sim_box_pixels(w, b, box);
    const int bw = box[2] - box[0], bh = box[3] - box[1];
    if (bw > 0 && bh > 0) {
        glEnable(GL_SCISSOR_TEST);
        glScissor(box[0], H - box[3], bw, bh); /* window rows run bottom up */
        sim_render_draw(w);
        glDisable(GL_SCISSOR_TEST);
    } else {
        box[0] = box[1] = box[2] = box[3] = 0;
    }
    GLint dw, dh, bytes;
    void *zb;
    if (!OSMesaGetDepthBuffer(w->gl, &dw, &dh, &bytes, &zb) || bytes != 4)
        return 0; /* cannot happen once the picture was drawn */
    const uint32_t *wz = zb;
    for (int y = 0; y < H; y++) {
        size_t i = (size_t)W * y, zi = (size_t)W * (H - 1 - y);
        if (y < box[1] || y >= box[3]) {
            memcpy(w->rgba + 4 * i, w->cache_rgba + 4 * i, 4 * (size_t)W);
            memcpy(w->cache_zmix + zi, w->cache_z + zi, sizeof w->cache_z[0] * (size_t)W);
            continue;
        }
        memcpy(w->rgba + 4 * i, w->cache_rgba + 4 * i, 4 * (size_t)box[0]);
        memcpy(w->rgba + 4 * (i + box[2]), w->cache_rgba + 4 * (i + box[2]), 4 * (size_t)(W - box[2]));
        memcpy(w->cache_zmix + zi, w->cache_z + zi, sizeof w->cache_z[0] * (size_t)box[0]);
        memcpy(w->cache_zmix + zi + box[0], wz + zi + box[0], sizeof w->cache_z[0] * (size_t)bw);
        memcpy(w->cache_zmix + zi + box[2], w->cache_z + zi + box[2], sizeof w->cache_z[0] * (size_t)(W - box[2]));
    }
    *zmix = w->cache_zmix;
    return 1;
}
