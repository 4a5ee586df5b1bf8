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
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "common/mv_limits.h"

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

static mv_status cache_init(sim_world *w);

mv_status sim_cache_init(sim_world *w)
{
    mv_status s = cache_init(w);
    if (s == MV_OK && w->cache_zmix && w->depth_fx) {
        /* the picture's depth in mm, for sim_depthfx.c (converted when first used) */
        w->fx_pic_z = malloc((size_t)w->p.camera.width * (size_t)w->p.camera.height * sizeof w->fx_pic_z[0]);
        if (!w->fx_pic_z)
            return MV_FAIL(MV_ERR_NOMEM, "no memory for the static scene's picture");
        w->fx_pic_gen = w->cache_gen - 1;
    }
    return s;
}

static mv_status cache_init(sim_world *w)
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
    free(w->cache_texel);
    free(w->fx_pic_z);
    w->fx_pic_z = NULL;
    free(w->cache_texel_rows);
    w->cache_texel_rows = NULL;
    free(w->cache_smap);
    free(w->cache_fmap);
    free(w->cache_kmap);
    free(w->cache_near);
    free(w->shade_rgba);
    free(w->shade_z);
    free(w->pic_z);
    free(w->pic_rgba);
    free(w->shade_win);
    w->pic_rgba = w->shade_win = NULL;
    w->cache_texel = NULL;
    w->cache_smap = w->cache_fmap = w->cache_kmap = w->shade_z = w->pic_z = NULL;
    w->cache_near = w->shade_rgba = NULL;
    w->smap_read = 0;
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
    w->cache_gen++;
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

/* ---- with shadows: the real camera's static scene ---------------------
 *
 * The arms' shadow falls on the static scene, so the picture cannot stand
 * in for it everywhere. It is drawn under the static scene's part of the
 * shadow map alone, which the frame's map equals except in the texels
 * where an arm is nearer the light (the map is the least depth of the
 * static part and the arms, sim_shade.c). Those texels are found each frame
 * by reading the frame's map back where the arms' bounding spheres can
 * reach, against the static part read back once. A static fragment's
 * shadow is filtered from the 2 x 2 texels about where it falls, so where
 * that is more than SHADE_MARGIN texels (one for the filter, the rest for
 * the rounding of where it falls) from every such texel, the static scene
 * alone under the frame's map is the picture. Where each pixel's static
 * surface falls in the map is found once, with the picture, from its
 * depth. The static scene as last drawn (shade_*) is kept with the map it
 * was drawn under (cache_kmap), and each frame it is drawn again only
 * inside the box of the pixels that fall near a texel where this frame's
 * map differs from that one: an arm at rest casts the same shadow frame
 * after frame, and nothing is drawn again. The arms are then drawn alone
 * and merged with it by depth (sim_timing.c), so no render of the exposure
 * draws the static scene outside that box. The picture is kept as the
 * window draws it (for the middle render, drawn there as the full render
 * is) and as the flipped exposure framebuffer draws it (for the others):
 * the two can differ in a few shadow-edge pixels. */

#define SHADE_MARGIN 3

int sim_cache_shadow_wanted(const sim_world *w)
{
    return w->p.shadows && w->prog && w->shadow_fbo && w->blur_fbo && w->zbytes == 4 && w->zmask == 0xffffffu;
}

static mv_status sim_cache_shadow_init(sim_world *w)
{
    size_t n = (size_t)w->p.camera.width * (size_t)w->p.camera.height;
    size_t m = (size_t)w->shadow_size * (size_t)w->shadow_size;
    w->cache_rgba = malloc(4 * n);
    w->cache_z = malloc(n * sizeof w->cache_z[0]);
    w->cache_zmix = malloc(n * sizeof w->cache_zmix[0]);
    w->cache_texel = malloc(n * sizeof w->cache_texel[0]);
    w->cache_texel_rows = malloc(2 * (size_t)w->p.camera.height * sizeof w->cache_texel_rows[0]);
    w->cache_frame = malloc(4 * n);
    w->cache_smap = malloc(m * sizeof w->cache_smap[0]);
    w->cache_fmap = malloc(m * sizeof w->cache_fmap[0]);
    w->cache_kmap = malloc(m * sizeof w->cache_kmap[0]);
    w->cache_near = calloc(2 * m, 1);
    w->shade_rgba = malloc(4 * n);
    w->shade_z = malloc(n * sizeof w->shade_z[0]);
    w->pic_rgba = malloc(4 * n);
    w->pic_z = malloc(n * sizeof w->pic_z[0]);
    w->shade_win = malloc(4 * n);
    w->cache_arm = malloc(4 * n);
    w->cache_armz = malloc(n * sizeof w->cache_armz[0]);
    if (!w->cache_rgba || !w->cache_z || !w->cache_zmix || !w->cache_texel || !w->cache_texel_rows || !w->cache_frame ||
        !w->cache_smap || !w->cache_fmap || !w->cache_kmap || !w->cache_near || !w->shade_rgba || !w->shade_z || !w->pic_rgba ||
        !w->pic_z || !w->shade_win || !w->cache_arm || !w->cache_armz)
        return MV_FAIL(MV_ERR_NOMEM, "no memory for the static scene's picture");
    w->cache_state = SIM_CACHE_NONE;
    w->smap_read = 0;
    return MV_OK;
}

/* Where each pixel's static surface falls in the shadow map (its texel, or
 * -1 where there is none or it falls more than SHADE_MARGIN texels outside
 * the map: no shadow there). */
static void picture_texels(sim_world *w)
{
    const sim_camera_params *c = &w->p.camera;
    const int W = c->width, H = c->height, S = w->shadow_size;
    sim_pose lp;
    double s;
    sim_shade_light_uv(w, &lp, &s);
    const double n = c->near_m, f = c->far_m, M = w->zmax;
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            size_t i = (size_t)W * y + x;
            uint32_t raw = w->cache_z[(size_t)W * (H - 1 - y) + x] >> w->zshift & w->zmask;
            w->cache_texel[i] = -1;
            if (raw >= w->zmask)
                continue;
            double z = f * n * M / (f * M - (f - n) * raw);
            double pc[3] = {(x - c->cx) / c->fx * z, (y - c->cy) / c->fy * z, z}, pw[3], pl[3];
            sim_pose_apply_inv(&w->cam.pose, pc, pw);
            sim_pose_apply(&lp, pw, pl);
            double tu = floor(S * (s * pl[0] + 0.5)), tv = floor(S * (s * pl[1] + 0.5));
            if (tu < -SHADE_MARGIN || tv < -SHADE_MARGIN || tu >= S + SHADE_MARGIN || tv >= S + SHADE_MARGIN)
                continue;
            int iu = (int)fmin(fmax(tu, 0), S - 1), iv = (int)fmin(fmax(tv, 0), S - 1);
            w->cache_texel[i] = iv * S + iu;
        }
    for (int y = 0; y < H; y++) { /* each row's least and greatest texel */
        int32_t a = INT32_MAX, b = -1;
        for (int x = 0; x < W; x++) {
            int32_t t = w->cache_texel[(size_t)W * y + x];
            if (t >= 0) {
                a = t < a ? t : a;
                b = t > b ? t : b;
            }
        }
        w->cache_texel_rows[2 * y] = a;
        w->cache_texel_rows[2 * y + 1] = b;
    }
}

void sim_cache_shadow_prepare(sim_world *w)
{
    if (!w->cache_texel || w->cache_off)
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
    /* The static scene alone under its own part of the shadow map, in the
     * window (for the exposure's middle render) and in the exposure
     * framebuffer (for the others): each as that render draws it. */
    const int W = w->p.camera.width, H = w->p.camera.height;
    const size_t n = (size_t)W * (size_t)H;
    glDisable(GL_SCISSOR_TEST);
    w->shadow_statics_only = 1;
    w->shadow_done = 0;
    w->draw_only = SIM_DRAW_STATIC;
    sim_render_draw(w);
    glFinish();
    GLint dw, dh, bytes;
    void *zb;
    int ok = OSMesaGetDepthBuffer(w->gl, &dw, &dh, &bytes, &zb) && bytes == 4;
    if (ok) {
        memcpy(w->cache_rgba, w->rgba, 4 * n);
        memcpy(w->cache_z, zb, n * sizeof w->cache_z[0]);
        sim_flipped_begin(w);
        sim_render_draw(w); /* the same static map: shadow_done */
        const int all[4] = {0, 0, W, H};
        glPixelStorei(GL_PACK_ROW_LENGTH, 0);
        glReadPixels(all[0], all[1], W, H, GL_RGBA, GL_UNSIGNED_BYTE, w->pic_rgba);
        glReadPixels(all[0], all[1], W, H, GL_DEPTH_STENCIL, GL_UNSIGNED_INT_24_8, w->pic_z);
        sim_flipped_end(w);
    }
    w->draw_only = 0;
    w->shadow_statics_only = 0;
    w->shadow_done = 0; /* the frame's own map is drawn next */
    if (!ok) {
        w->cache_state = SIM_CACHE_NONE;
        return;
    }
    picture_texels(w);
    memcpy(w->shade_rgba, w->pic_rgba, 4 * n);
    memcpy(w->shade_z, w->pic_z, n * sizeof w->shade_z[0]);
    memcpy(w->shade_win, w->cache_rgba, 4 * n);
    memcpy(w->cache_zmix, w->cache_z, n * sizeof w->cache_z[0]);
    memset(w->kmap_rect, 0, sizeof w->kmap_rect); /* shade_* are drawn under the static map */
    memset(w->cache_dirty, 0, sizeof w->cache_dirty);
    w->cache_gen++;
    w->cache_state = SIM_CACHE_DRAWN;
}

/* Read a rectangle of a depth framebuffer's texels (GL_UNSIGNED_INT) into
 * map, a size*size array, at the same place. */
static void read_map(GLuint fbo, int S, const int r[4], uint32_t *map)
{
    GLint prev = 0;
    glGetIntegerv(GL_READ_FRAMEBUFFER_BINDING, &prev);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo);
    glPixelStorei(GL_PACK_ROW_LENGTH, S);
    glReadPixels(r[0], r[1], r[2] - r[0], r[3] - r[1], GL_DEPTH_COMPONENT, GL_UNSIGNED_INT,
                 map + (size_t)S * r[1] + r[0]);
    glPixelStorei(GL_PACK_ROW_LENGTH, 0);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, (GLuint)prev);
}

/* Whether r (texels, end exclusive) holds texel (u, v). */
static int in_rect(const int r[4], int u, int v) { return u >= r[0] && u < r[2] && v >= r[1] && v < r[3]; }

/* cache_near over rect t (texels, end exclusive, already grown by the
 * margin): 1 where a texel inside rect a of this frame's map (cache_fmap
 * inside ar, the static part's outside) differs from the map shade_* were
 * drawn under (cache_kmap inside kmap_rect, the static part's outside)
 * within SHADE_MARGIN texels either way. cache_near's second half holds the
 * changes spread along rows. */
static int near_changed(sim_world *w, const int ar[4], const int a[4], const int t[4])
{
    const int S = w->shadow_size;
    const int *kr = w->kmap_rect;
    uint8_t *row = w->cache_near + (size_t)S * S, *out = w->cache_near;
    int any = 0;
    for (int v = a[1]; v < a[3]; v++) {
        const size_t at = (size_t)S * v;
        const uint32_t *fm = w->cache_fmap + at, *km = w->cache_kmap + at, *sm = w->cache_smap + at;
        uint8_t *h = row + at;
        memset(h + t[0], 0, (size_t)(t[2] - t[0]));
        for (int u = a[0]; u < a[2]; u++) {
            uint32_t now = in_rect(ar, u, v) ? fm[u] : sm[u], was = in_rect(kr, u, v) ? km[u] : sm[u];
            if (now != was) {
                any = 1;
                int u0 = u - SHADE_MARGIN < t[0] ? t[0] : u - SHADE_MARGIN;
                int u1 = u + SHADE_MARGIN >= t[2] ? t[2] - 1 : u + SHADE_MARGIN;
                memset(h + u0, 1, (size_t)(u1 - u0 + 1));
            }
        }
    }
    for (int v = t[1]; v < t[3]; v++) {
        uint8_t *o = out + (size_t)S * v;
        memset(o + t[0], 0, (size_t)(t[2] - t[0]));
        int v0 = v - SHADE_MARGIN < a[1] ? a[1] : v - SHADE_MARGIN;
        int v1 = v + SHADE_MARGIN >= a[3] ? a[3] - 1 : v + SHADE_MARGIN;
        for (int k = v0; k <= v1; k++) {
            const uint8_t *h = row + (size_t)S * k;
            for (int u = t[0]; u < t[2]; u++)
                o[u] |= h[u];
        }
    }
    return any;
}

/* The first and last of pixels 0..n-1 whose texel t (in lo..hi-1) is
 * near a changed one; *x0 stays -1 if none is. */
static void near_span_c(const int32_t *t, int x, int n, int32_t lo, int32_t hi, const uint8_t *nr, int *x0, int *x1)
{
    for (; x < n; x++)
        if (t[x] >= lo && t[x] < hi && nr[t[x]]) {
            if (*x0 < 0)
                *x0 = x;
            *x1 = x;
        }
}

#ifdef SC_X86
/* Eight pixels at a time: their texels' flags gathered (four bytes from
 * each texel's: cache_near has room after its last). */
AVX2 static int near_span_avx2(const int32_t *t, int n, int32_t lo, int32_t hi, const uint8_t *nr, int *x0, int *x1)
{
    const __m256i vlo = _mm256_set1_epi32(lo - 1), vhi = _mm256_set1_epi32(hi), byte = _mm256_set1_epi32(0xff);
    int x = 0;
    for (; x + 8 <= n; x += 8) {
        __m256i v = _mm256_loadu_si256((const __m256i *)(t + x));
        __m256i in = _mm256_and_si256(_mm256_cmpgt_epi32(v, vlo), _mm256_cmpgt_epi32(vhi, v));
        if (_mm256_testz_si256(in, in))
            continue;
        __m256i g = _mm256_mask_i32gather_epi32(_mm256_setzero_si256(), (const int *)nr, v, in, 1);
        g = _mm256_and_si256(_mm256_and_si256(g, byte), in);
        int hit = _mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpgt_epi32(g, _mm256_setzero_si256())));
        if (!hit)
            continue;
        if (*x0 < 0)
            *x0 = x + __builtin_ctz((unsigned)hit);
        *x1 = x + 31 - __builtin_clz((unsigned)hit);
    }
    return x;
}
#endif

static void near_span(const int32_t *t, int n, int32_t lo, int32_t hi, const uint8_t *nr, int simd, int *x0, int *x1)
{
    int x = 0;
#ifdef SC_X86
    if (simd)
        x = near_span_avx2(t, n, lo, hi, nr, x0, x1);
#endif
    near_span_c(t, x, n, lo, hi, nr, x0, x1);
}

/* The union of boxes a and b (x0, y0, x1, y1, end exclusive; x1 <= x0:
 * empty) into out; its area. */
static long box_union(const int a[4], const int b[4], int out[4])
{
    if (a[2] <= a[0] || b[2] <= b[0]) {
        memcpy(out, a[2] > a[0] ? a : b, 4 * sizeof out[0]);
    } else {
        for (int k = 0; k < 2; k++) {
            out[k] = a[k] < b[k] ? a[k] : b[k];
            out[2 + k] = a[2 + k] > b[2 + k] ? a[2 + k] : b[2 + k];
        }
    }
    return out[2] > out[0] ? (long)(out[2] - out[0]) * (out[3] - out[1]) : 0;
}

/* The bands of REDRAW_BAND rows whose pixels to draw (spans: each row's
 * first and last, -1: none) become one box each, at most SIM_REDRAW_BOXES
 * of them, for the least drawn area plus REDRAW_COST_PX a box: a moving
 * arm's shadow runs across the picture, and its pixels fill about a third
 * of their bounding box (bench_sim_render, moving frames). Every pixel of a
 * box is the static scene drawn under this frame's map, whatever box it is
 * drawn in, so the choice changes no byte, only the time. */
#define REDRAW_BAND 16
#define REDRAW_COST_PX 8000 /* one more draw of the static scene: ~0.2 ms in bench_sim_render, the time
                             * of about 8000 of its pixels */
static int redraw_boxes(const int *spans, int H, int out[SIM_REDRAW_BOXES][4])
{
    enum { MAXB = MV_MAX_HEIGHT / REDRAW_BAND + 1 };
    const int nb = (H + REDRAW_BAND - 1) / REDRAW_BAND;
    int band[MAXB][4];
    for (int i = 0; i < nb; i++) {
        int *b = band[i];
        b[0] = b[1] = b[2] = b[3] = 0;
        for (int y = i * REDRAW_BAND; y < H && y < (i + 1) * REDRAW_BAND; y++) {
            if (spans[2 * y] < 0)
                continue;
            const int row[4] = {spans[2 * y], y, spans[2 * y + 1] + 1, y + 1};
            box_union(b, row, b);
        }
    }
    /* cost[k][j]: the least cost of bands 0..j-1 in k boxes (-1: none);
     * from[k][j]: the first band of the last of them. */
    long cost[SIM_REDRAW_BOXES + 1][MAXB + 1];
    int from[SIM_REDRAW_BOXES + 1][MAXB + 1];
    for (int k = 0; k <= SIM_REDRAW_BOXES; k++)
        for (int j = 0; j <= nb; j++)
            cost[k][j] = k == 0 && j == 0 ? 0 : -1;
    for (int k = 1; k <= SIM_REDRAW_BOXES; k++)
        for (int i = 0; i < nb; i++) {
            if (cost[k - 1][i] < 0)
                continue;
            int u[4] = {0, 0, 0, 0};
            for (int j = i + 1; j <= nb; j++) {
                long a = box_union(u, band[j - 1], u);
                long c = cost[k - 1][i] + a + (a > 0 ? REDRAW_COST_PX : 0);
                if (cost[k][j] < 0 || c < cost[k][j]) {
                    cost[k][j] = c;
                    from[k][j] = i;
                }
            }
        }
    int best = 1;
    for (int k = 2; k <= SIM_REDRAW_BOXES; k++)
        if (cost[k][nb] >= 0 && cost[k][nb] < cost[best][nb])
            best = k;
    int n = 0;
    for (int k = best, j = nb; k > 0; k--) {
        int i = from[k][j], u[4] = {0, 0, 0, 0};
        for (int m = i; m < j; m++)
            box_union(u, band[m], u);
        if (u[2] > u[0])
            memcpy(out[n++], u, sizeof u);
        j = i;
    }
    return n;
}

int sim_cache_shaded(sim_world *w, const sim_pose *const shadow_views[SIM_MAX_ARMS],
                     int redraw[SIM_REDRAW_BOXES][4], int *n_redraw)
{
    if (!w->cache_texel || w->cache_off || w->cache_state != SIM_CACHE_DRAWN ||
        memcmp(&w->cache_pose, &w->cam.pose, sizeof w->cam.pose) != 0)
        return 0;
    const sim_camera_params *c = &w->p.camera;
    const int W = c->width, H = c->height, S = w->shadow_size;
    if (!w->smap_read) {
        const int all[4] = {0, 0, S, S};
        read_map(w->static_fbo, S, all, w->cache_smap);
        w->smap_read = 1;
    }
    *n_redraw = 0;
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
    /* A texel is covered when its centre is; two texels more for safety. */
    int ar[4], ur[4], tr[4];
    for (int k = 0; k < 2; k++) {
        ar[k] = (int)fmax(0, floor(S * d[k]) - 2);
        ar[2 + k] = (int)fmin(S, ceil(S * d[2 + k]) + 3);
    }
    if (ar[2] <= ar[0] || ar[3] <= ar[1])
        ar[0] = ar[1] = ar[2] = ar[3] = 0;
    else
        read_map(w->shadow_fbo, S, ar, w->cache_fmap);
    /* The map can have changed since shade_* were drawn where the arms
     * reach now and where they reached then. */
    const int *kr = w->kmap_rect;
    int has_a = ar[2] > ar[0], has_k = kr[2] > kr[0];
    if (!has_a && !has_k)
        return 1;
    box_union(ar, kr, ur);
    for (int k = 0; k < 2; k++) {
        tr[k] = ur[k] - SHADE_MARGIN < 0 ? 0 : ur[k] - SHADE_MARGIN;
        tr[2 + k] = ur[2 + k] + SHADE_MARGIN > S ? S : ur[2 + k] + SHADE_MARGIN;
    }
    int any = near_changed(w, ar, ur, tr);
    /* From here shade_* are (or, redrawn in redraw, will be) the static
     * scene under this frame's map: it is kept as theirs. */
    uint32_t *was = w->cache_kmap;
    w->cache_kmap = w->cache_fmap;
    w->cache_fmap = was;
    memcpy(w->kmap_rect, ar, sizeof ar);
    if (!any) {
        for (int v = tr[1]; v < tr[3]; v++)
            memset(w->cache_near + (size_t)S * v + tr[0], 0, (size_t)(tr[2] - tr[0]));
        return 1;
    }
    /* The pixels whose static surface falls near a changed texel (rows
     * whose pixels all fall in other rows of the map are skipped): each
     * row's first and last. */
    const int32_t lo = tr[1] * S, hi = (tr[3] - 1) * S + S;
    const uint8_t *nr = w->cache_near;
    int spans[2 * MV_MAX_HEIGHT], any_px = 0;
    for (int y = 0; y < H; y++) {
        spans[2 * y] = spans[2 * y + 1] = -1;
        if (w->cache_texel_rows[2 * y + 1] < lo || w->cache_texel_rows[2 * y] >= hi)
            continue;
        near_span(w->cache_texel + (size_t)W * y, W, lo, hi, nr, w->simd, &spans[2 * y], &spans[2 * y + 1]);
        any_px |= spans[2 * y] >= 0;
    }
    for (int v = tr[1]; v < tr[3]; v++) /* cache_near is 0 outside the rectangle in use */
        memset(w->cache_near + (size_t)S * v + tr[0], 0, (size_t)(tr[2] - tr[0]));
    if (any_px)
        *n_redraw = redraw_boxes(spans, H, redraw);
    return 1;
}
