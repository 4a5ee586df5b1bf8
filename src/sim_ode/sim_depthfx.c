/* What a real RGB-D camera does to depth, on top of the z-buffer: noise that
 * grows with the square of the distance (triangulation), no depth in the
 * projector's shadow beside a depth step, none on structures too thin to
 * decode, flying pixels mixing the two sides of a silhouette, blobs of
 * dropout, loss on dark or specular surfaces, and depth misregistered
 * against colour. Runs only when the camera profile asks for one of them
 * (sim_world.depth_fx); the ideal camera keeps sim_postproc's path. Every
 * random draw comes from the world's own stream for this, so the frame is
 * the same for the same seed and the same calls. */
#include "sim_ode/sim_internal.h"

#include <math.h>
#include <string.h>

#include "common/mv_limits.h"

#if defined(__x86_64__) && defined(__GNUC__)
#define FX_X86 1
#include <immintrin.h>
#define AVX2 __attribute__((target("avx2")))
#endif

#define STEP_MM 20.0f     /* a depth step: the definition of a silhouette */
#define BLOB_R_PX 3       /* radius of one dropout blob */
#define DARK_GREY 40      /* clean grey at or below this: a dark surface */
#define SPECULAR_GREY 250 /* at or above: a specular highlight */

enum { NO_DEPTH = 1, FLYING = 2 };

static inline uint64_t mix_next(uint64_t *s)
{
    uint64_t z = (*s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

static inline double uniform(uint64_t *s) { return (double)(mix_next(s) >> 11) * 0x1.0p-53; }

/* A row of z-buffer words (bottom-first row zrow) into camera z in mm,
 * 0 where nothing is seen: z = A / (B - raw). Returns the pixels done; the
 * caller does the rest the portable way (same IEEE operations, same bytes). */
#ifdef FX_X86
AVX2 static int z_row_avx2(const uint32_t *zb, int n, int shift, uint32_t mask, float A, float B, float M,
                           float *out)
{
    const __m256 vA = _mm256_set1_ps(A), vB = _mm256_set1_ps(B), vM = _mm256_set1_ps(M);
    const __m256i vmask = _mm256_set1_epi32((int)mask);
    const __m128i sh = _mm_cvtsi32_si128(shift);
    int x = 0;
    for (; x + 8 <= n; x += 8) {
        __m256i raw = _mm256_and_si256(_mm256_srl_epi32(_mm256_loadu_si256((const __m256i *)(zb + x)), sh), vmask);
        __m256 zf = _mm256_cvtepi32_ps(raw);
        __m256 v = _mm256_div_ps(vA, _mm256_sub_ps(vB, zf));
        _mm256_storeu_ps(out + x, _mm256_andnot_ps(_mm256_cmp_ps(zf, vM, _CMP_GE_OQ), v));
    }
    return x;
}

/* out[x] = depth in whole mm of pixel z[x] with noise dn[x], over x0..x1-1:
 * 0 where z is 0 or masked NO_DEPTH; as the portable loop below. */
AVX2 static int noise_row_avx2(const float *z, const uint8_t *m, const float *dn, int n, float s0, float k2,
                               uint16_t *out)
{
    const __m256 vs0 = _mm256_set1_ps(s0), vk2 = _mm256_set1_ps(k2), half = _mm256_set1_ps(0.5f);
    const __m256 one = _mm256_set1_ps(1.0f), top = _mm256_set1_ps(65535.0f), zero = _mm256_setzero_ps();
    const __m256i nod = _mm256_set1_epi32(NO_DEPTH);
    int x = 0;
    for (; x + 8 <= n; x += 8) {
        __m256 zc = _mm256_loadu_ps(z + x);
        __m256i mk = _mm256_cvtepu8_epi32(_mm_loadl_epi64((const __m128i *)(m + x)));
        __m256 sd = _mm256_add_ps(vs0, _mm256_mul_ps(_mm256_mul_ps(vk2, zc), zc));
        __m256 v = _mm256_add_ps(_mm256_add_ps(zc, _mm256_mul_ps(_mm256_loadu_ps(dn + x), sd)), half);
        __m256 bad = _mm256_or_ps(_mm256_cmp_ps(zc, zero, _CMP_LE_OQ),
                                  _mm256_castsi256_ps(_mm256_cmpeq_epi32(_mm256_and_si256(mk, nod), nod)));
        bad = _mm256_or_ps(bad, _mm256_cmp_ps(v, one, _CMP_LT_OQ));
        v = _mm256_andnot_ps(bad, _mm256_min_ps(v, top));
        __m256i q = _mm256_cvttps_epi32(v);
        q = _mm256_permute4x64_epi64(_mm256_packus_epi32(q, q), 0x08);
        _mm_storeu_si128((__m128i *)(out + x), _mm256_castsi256_si128(q));
    }
    return x;
}

/* Which of the 8 pixels from a (with b the next ones along the line) may
 * start or end a run: a bit set wherever a - b or b - a exceeds STEP_MM
 * with the nearer side seen, or one side is 0 and the other not. Where a
 * bit is clear the scalar tests (edge band, thin runs) do nothing. */
AVX2 static inline int steps8(const float *a, const float *b)
{
    const __m256 zero = _mm256_setzero_ps(), st = _mm256_set1_ps(STEP_MM);
    __m256 va = _mm256_loadu_ps(a), vb = _mm256_loadu_ps(b);
    __m256 pa = _mm256_cmp_ps(va, zero, _CMP_GT_OQ), pb = _mm256_cmp_ps(vb, zero, _CMP_GT_OQ);
    __m256 big = _mm256_or_ps(_mm256_cmp_ps(_mm256_sub_ps(va, vb), st, _CMP_GT_OQ),
                              _mm256_cmp_ps(_mm256_sub_ps(vb, va), st, _CMP_GT_OQ));
    __m256 c = _mm256_or_ps(_mm256_and_ps(big, _mm256_or_ps(pa, pb)), _mm256_xor_ps(pa, pb));
    return _mm256_movemask_ps(c);
}

/* Flying-pixel candidates among 8 pixels at z: z > 0 and the farther of
 * the right and lower neighbours more than STEP_MM behind. */
AVX2 static inline int flying8(const float *z, int W)
{
    const __m256 zero = _mm256_setzero_ps(), st = _mm256_set1_ps(STEP_MM);
    __m256 v = _mm256_loadu_ps(z);
    __m256 far = _mm256_max_ps(_mm256_loadu_ps(z + 1), _mm256_loadu_ps(z + W));
    __m256 c = _mm256_and_ps(_mm256_cmp_ps(v, zero, _CMP_GT_OQ),
                             _mm256_cmp_ps(_mm256_sub_ps(far, v), st, _CMP_GT_OQ));
    return _mm256_movemask_ps(c);
}

/* Dark or specular among 8 rgba pixels: grey <= DARK_GREY or >= SPECULAR_GREY. */
AVX2 static inline int dark8(const uint8_t *q)
{
    __m256i v = _mm256_loadu_si256((const __m256i *)q), ff = _mm256_set1_epi32(0xff);
    __m256i r = _mm256_and_si256(v, ff), g = _mm256_and_si256(_mm256_srli_epi32(v, 8), ff),
            b = _mm256_and_si256(_mm256_srli_epi32(v, 16), ff);
    __m256i grey = _mm256_add_epi32(_mm256_add_epi32(_mm256_mullo_epi32(r, _mm256_set1_epi32(77)),
                                                     _mm256_mullo_epi32(g, _mm256_set1_epi32(150))),
                                    _mm256_add_epi32(_mm256_mullo_epi32(b, _mm256_set1_epi32(29)),
                                                     _mm256_set1_epi32(128)));
    grey = _mm256_srli_epi32(grey, 8);
    __m256i c = _mm256_or_si256(_mm256_cmpgt_epi32(_mm256_set1_epi32(DARK_GREY + 1), grey),
                                _mm256_cmpgt_epi32(grey, _mm256_set1_epi32(SPECULAR_GREY - 1)));
    return _mm256_movemask_ps(_mm256_castsi256_ps(c));
}
#endif

/* The first pixel at or after x (below n) the scalar test must look at:
 * 8 at a time with the vector test `kind` where it is there. */
enum { CAND_STEP, CAND_FLYING, CAND_DARK };
static inline int next_candidate(int kind, int simd, const float *z, const float *znext, const uint8_t *rgba,
                                 int W, int x, int n)
{
#ifdef FX_X86
    if (simd)
        while (x + 8 <= n) {
            int bits = kind == CAND_STEP     ? steps8(z + x, znext + x)
                       : kind == CAND_FLYING ? flying8(z + x, W)
                                             : dark8(rgba + 4 * (size_t)x);
            if (bits)
                return x + __builtin_ctz((unsigned)bits);
            x += 8;
        }
#endif
    return x;
}

/* Near runs narrower than min_w between two farther sides, along a row of
 * n pixels, lose their depth. */
static void thin_runs(const float *z, uint8_t *m, int n, int min_w, int simd)
{
    int start = -1;
    for (int i = 1; i < n; i++) {
        i = 1 + next_candidate(CAND_STEP, simd, z, z + 1, NULL, 0, i - 1, n - 1); /* pairs (i - 1, i) */
        if (i >= n)
            break;
        float a = z[i - 1], b = z[i];
        int rise_to_near = b > 0 && (a == 0 || a - b > STEP_MM);
        int fall_to_far = start >= 0 && a > 0 && (b == 0 || b - a > STEP_MM);
        if (fall_to_far) {
            if (i - start < min_w)
                for (int k = start; k < i; k++)
                    m[k] |= NO_DEPTH;
            start = -1;
        }
        if (rise_to_near)
            start = i;
    }
}

/* The same down the columns of a W x H image, a row at a time (what
 * thin_runs does along each column, with each column's run start kept in
 * start[]: the rows stay in cache). */
static void thin_runs_columns(const float *z, uint8_t *m, int W, int H, int min_w, int simd)
{
    int start[MV_MAX_WIDTH];
    for (int x = 0; x < W; x++)
        start[x] = -1;
    for (int i = 1; i < H; i++) {
        const float *za = z + (size_t)(i - 1) * W, *zb = za + W;
        for (int x = 0; x < W; x++) {
            x = next_candidate(CAND_STEP, simd, za, zb, NULL, 0, x, W);
            if (x >= W)
                break;
            float a = za[x], b = zb[x];
            int rise_to_near = b > 0 && (a == 0 || a - b > STEP_MM);
            if (start[x] >= 0 && a > 0 && (b == 0 || b - a > STEP_MM)) {
                if (i - start[x] < min_w)
                    for (int k = start[x]; k < i; k++)
                        m[(size_t)k * W + x] |= NO_DEPTH;
                start[x] = -1;
            }
            if (rise_to_near)
                start[x] = i;
        }
    }
}

/* Pixels x0..x1-1 of a z-buffer row (bottom-first row zrow) into camera z
 * in mm, 0 where nothing was drawn. */
static void z_span(const sim_world *w, const void *zrow, int x0, int x1, float A, float B, double M, float *zr)
{
    int x = x0;
#ifdef FX_X86
    if (w->simd && w->zbytes == 4 && w->zmask <= 0xffffffu)
        x = x0 + z_row_avx2((const uint32_t *)zrow + x0, x1 - x0, w->zshift, w->zmask, A, B, (float)M, zr + x0);
#endif
    for (; x < x1; x++) {
        uint32_t raw = w->zbytes == 2 ? ((const uint16_t *)zrow)[x] : (((const uint32_t *)zrow)[x] >> w->zshift) & w->zmask;
        zr[x] = (double)raw >= M ? 0.0f : A / (B - (float)raw);
    }
}

void sim_depth_artefacts(sim_world *w, sim_frame *fr, uint64_t seed)
{
    const sim_camera_params *c = &w->p.camera;
    const int W = c->width, H = c->height;
    float *z = w->fx_z;
    uint8_t *m = w->fx_mask;
    uint64_t s = seed;
    /* Noise-free camera z in mm (0: nothing seen): z = A / (B - raw), as in
     * sim_postproc; z-buffer rows are bottom first. */
    const double zn = c->near_m, zf = c->far_m, M = w->zmax;
    const float A = (float)(1000.0 * zf * zn * M / (zf - zn)), B = (float)(zf * M / (zf - zn));
    /* Where the frame's z-buffer is the kept picture's (sim_cache.c: all but
     * the box cache_dirty), its depth is the picture's, converted once. */
    const float *pic = NULL;
    const int *cd = w->cache_dirty;
    if (w->fx_pic_z && w->zbuf == (const void *)w->cache_zmix && w->cache_state == SIM_CACHE_DRAWN) {
        if (w->fx_pic_gen != w->cache_gen) {
            for (int y = 0; y < H; y++)
                z_span(w, w->cache_z + (size_t)(H - 1 - y) * W, 0, W, A, B, M, w->fx_pic_z + (size_t)y * W);
            w->fx_pic_gen = w->cache_gen;
        }
        pic = w->fx_pic_z;
    }
    for (int y = 0; y < H; y++) {
        const void *zrow = w->zbytes == 2 ? (const void *)((const uint16_t *)w->zbuf + (size_t)(H - 1 - y) * W)
                                          : (const void *)((const uint32_t *)w->zbuf + (size_t)(H - 1 - y) * W);
        float *zr = z + (size_t)y * W;
        if (!pic) {
            z_span(w, zrow, 0, W, A, B, M, zr);
            continue;
        }
        const float *pr = pic + (size_t)y * W;
        if (y < cd[1] || y >= cd[3] || cd[2] <= cd[0]) {
            memcpy(zr, pr, (size_t)W * sizeof zr[0]);
            continue;
        }
        memcpy(zr, pr, (size_t)cd[0] * sizeof zr[0]);
        z_span(w, zrow, cd[0], cd[2], A, B, M, zr);
        memcpy(zr + cd[2], pr + cd[2], (size_t)(W - cd[2]) * sizeof zr[0]);
    }
    memset(m, 0, (size_t)W * H);

    int edge = (int)lround(c->depth_edge_px);
    for (int y = 0; y < H && edge != 0; y++) {
        const float *zr = z + (size_t)y * W;
        uint8_t *mr = m + (size_t)y * W;
        for (int x = 0; x + 1 < W; x++) {
            x = next_candidate(CAND_STEP, w->simd, zr, zr + 1, NULL, 0, x, W - 1);
            if (x + 1 >= W)
                break;
            if (edge > 0 && zr[x] > 0 && zr[x + 1] - zr[x] > STEP_MM)
                for (int k = x + 1; k <= x + edge && k < W && zr[k] - zr[x] > STEP_MM; k++)
                    mr[k] |= NO_DEPTH;
            if (edge < 0 && zr[x + 1] > 0 && zr[x] - zr[x + 1] > STEP_MM)
                for (int k = x; k > x + edge && k >= 0 && zr[k] - zr[x + 1] > STEP_MM; k--)
                    mr[k] |= NO_DEPTH;
        }
    }
    int min_w = (int)ceil(c->depth_min_width_px);
    if (min_w > 1) {
        for (int y = 0; y < H; y++)
            thin_runs(z + (size_t)y * W, m + (size_t)y * W, W, min_w, w->simd);
        thin_runs_columns(z, m, W, H, min_w, w->simd);
    }
    /* Flying pixels: the near side of a step to the right or below takes a
     * depth between the two sides. */
    if (c->depth_flying > 0)
        for (int y = 0; y + 1 < H; y++)
            for (int x = 0; x + 1 < W; x++) {
                x = next_candidate(CAND_FLYING, w->simd, z + (size_t)y * W, NULL, NULL, W, x, W - 1);
                if (x + 1 >= W)
                    break;
                size_t i = (size_t)y * W + x;
                float far = z[i + 1] > z[i + W] ? z[i + 1] : z[i + W];
                if (z[i] > 0 && far - z[i] > STEP_MM && uniform(&s) < c->depth_flying) {
                    z[i] += (float)uniform(&s) * (far - z[i]);
                    m[i] |= FLYING;
                }
            }
    /* Dark or specular surfaces (seen in the colour the frame shows). */
    if (c->depth_dark_loss > 0)
        for (size_t i = 0; i < (size_t)W * H; i++) {
            i = (size_t)next_candidate(CAND_DARK, w->simd, NULL, NULL, w->frame, 0, (int)i, W * H);
            if (i >= (size_t)W * H)
                break;
            const uint8_t *q = w->frame + 4 * i;
            int grey = (77 * q[0] + 150 * q[1] + 29 * q[2] + 128) >> 8;
            if ((grey <= DARK_GREY || grey >= SPECULAR_GREY) && uniform(&s) < c->depth_dark_loss)
                m[i] |= NO_DEPTH;
        }
    if (c->depth_dropout > 0) {
        long blobs = lround(c->depth_dropout * W * H / (M_PI * BLOB_R_PX * BLOB_R_PX));
        for (long b = 0; b < blobs; b++) {
            int cx = (int)(uniform(&s) * W), cy = (int)(uniform(&s) * H);
            for (int dy = -BLOB_R_PX; dy <= BLOB_R_PX; dy++)
                for (int dx = -BLOB_R_PX; dx <= BLOB_R_PX; dx++)
                    if (dx * dx + dy * dy <= BLOB_R_PX * BLOB_R_PX && cx + dx >= 0 && cx + dx < W &&
                        cy + dy >= 0 && cy + dy < H)
                        m[(size_t)(cy + dy) * W + cx + dx] |= NO_DEPTH;
        }
    }
    /* Noise, quantisation and the shift against colour. */
    const float s0 = (float)c->depth_noise_mm, k2 = (float)(c->depth_noise_per_m2 * 1e-6);
    int du = (int)lround(c->depth_offset_px[0]), dv = (int)lround(c->depth_offset_px[1]);
    for (int y = 0; y < H; y++) {
        const float *dn = w->fx_unit + (mix_next(&s) & (SIM_DEPTH_TABLE - 1));
        uint16_t *out = fr->depth_mm + (size_t)y * W;
        int sy = y - dv;
        int x = 0;
#ifdef FX_X86
        /* The pixels whose source sx = x - du is in the image, 8 at a time. */
        if (w->simd && sy >= 0 && sy < H) {
            int xa = du > 0 ? du : 0, xb = du < 0 ? W + du : W;
            for (; x < xa; x++)
                out[x] = 0;
            if (xb > xa) {
                size_t i0 = (size_t)sy * W + (size_t)(xa - du);
                x = xa + noise_row_avx2(z + i0, m + i0, dn + xa, xb - xa, s0, k2, out + xa);
            }
        }
#endif
        for (; x < W; x++) {
            int sx = x - du;
            float v = 0;
            if (sy >= 0 && sy < H && sx >= 0 && sx < W) {
                size_t i = (size_t)sy * W + sx;
                float zc = z[i];
                if (zc > 0 && !(m[i] & NO_DEPTH)) {
                    v = zc + dn[x] * (s0 + k2 * zc * zc) + 0.5f;
                    v = v < 1.0f ? 0.0f : v > 65535.0f ? 65535.0f : v;
                }
            }
            out[x] = (uint16_t)(int)v;
        }
    }
}
