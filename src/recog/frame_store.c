/* The frame store (recog/frame_store.h): a ring of frames coded against the
 * reference frame, and caches of decoded views and pyramids. */
#include "recog/frame_store.h"

#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>

/* How a slot keeps its frame, per kind (grey, depth). */
enum { SLOT_EMPTY = 0, SLOT_REF, SLOT_CODED, SLOT_RAW };
enum { GREY = 0, DEPTH = 1 };
/* A difference from the reference in -NIB_MAX..NIB_MAX is coded as
 * difference + NIB_ZERO in 4 bits; code 0 marks an exception. */
enum { NIB_MAX = 7, NIB_ZERO = 8 };

static const int sample_bytes[2] = {1, 2};

frame_store_params frame_store_params_default(void)
{
    frame_store_params p = {.capacity = 101, .max_width = 640, .max_height = 480, .pyr_levels = 4, .pyr_cache = 2};
    return p;
}

static size_t max_px(const frame_store *fs) { return (size_t)fs->p.max_width * (size_t)fs->p.max_height; }
static size_t frame_px(const frame_store *fs) { return (size_t)fs->width * (size_t)fs->height; }
/* Bytes of a frame's 4-bit codes, rounded up so the exception indices after them are aligned. */
static size_t nib_bytes(size_t px) { return ((px + 1) / 2 + 3) & ~(size_t)3; }

static uint8_t *slot_mem(const frame_store *fs, int kind, int slot)
{
    const size_t per = fs->slot_bytes[0] + fs->slot_bytes[1];
    return fs->coded + (size_t)slot * per + (kind == DEPTH ? fs->slot_bytes[0] : 0);
}

static mv_status cache_init(frame_store_cache *c, int n, size_t bytes)
{
    memset(c, 0, sizeof *c);
    c->buf = calloc((size_t)n, sizeof *c->buf);
    c->slot = malloc((size_t)n * sizeof *c->slot);
    c->used = calloc((size_t)n, sizeof *c->used);
    if (!c->buf || !c->slot || !c->used)
        return MV_ERR_NOMEM;
    c->n = n;
    for (int i = 0; i < n; i++) {
        c->slot[i] = -1;
        if (!(c->buf[i] = malloc(bytes)))
            return MV_ERR_NOMEM;
    }
    return MV_OK;
}

static void cache_destroy(frame_store_cache *c)
{
    if (c->buf)
        for (int i = 0; i < c->n; i++)
            free(c->buf[i]);
    free(c->buf);
    free(c->slot);
    free(c->used);
    memset(c, 0, sizeof *c);
}

/* Drops what the cache holds of ring slot `slot` (every slot: -1). */
static void cache_forget(frame_store_cache *c, int slot)
{
    for (int i = 0; c->slot && i < c->n; i++)
        if (slot < 0 || c->slot[i] == slot) {
            c->slot[i] = -1;
            c->used[i] = 0; /* free: taken before any filled one */
        }
}

/* The entry holding `slot`, *hit = 1; or the least recently used one, now
 * tagged empty, *hit = 0. Marks it used. */
static int cache_take(frame_store_cache *c, int slot, int *hit)
{
    int k = -1, lru = 0;
    for (int i = 0; i < c->n && k < 0; i++) {
        if (c->slot[i] == slot)
            k = i;
        else if (c->used[i] < c->used[lru])
            lru = i;
    }
    *hit = k >= 0;
    if (k < 0) {
        k = lru; /* an empty entry has used 0, the least of all */
        c->slot[k] = -1;
    }
    c->used[k] = ++c->uses;
    return k;
}

mv_status frame_store_init(frame_store *fs, const frame_store_params *p)
{
    if (!fs || !p)
        return MV_FAIL(MV_ERR_ARG, "need a store and parameters");
    memset(fs, 0, sizeof *fs);
    if (p->capacity < 2 || p->max_width < 1 || p->max_height < 1 || p->pyr_levels < 1 ||
        p->pyr_levels > PYR_MAX_LEVELS || p->pyr_cache < 1 || (double)p->max_width * p->max_height > 1e8)
        return MV_FAIL(MV_ERR_ARG, "need capacity >= 2, a positive size, 1..%d pyramid levels and a pyramid cache "
                       "(%d, %dx%d, %d, %d)", PYR_MAX_LEVELS, p->capacity, p->max_width, p->max_height,
                       p->pyr_levels, p->pyr_cache);
    fs->p = *p;
    fs->ref_slot = -1;
    const size_t px = max_px(fs), n = (size_t)p->capacity;
    /* A slot's room is its frame as it is: a frame is coded only when the
     * code is smaller. Rounded to keep every slot's start aligned. */
    for (int k = 0; k < 2; k++)
        fs->slot_bytes[k] = (px * (size_t)sample_bytes[k] + 63) & ~(size_t)63;
    fs->coded_len = n * (fs->slot_bytes[0] + fs->slot_bytes[1]);
    void *m = mmap(NULL, fs->coded_len, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE, -1, 0);
    fs->coded = m == MAP_FAILED ? NULL : m;
    fs->ref_grey = malloc(px);
    fs->ref_depth = malloc(px * sizeof *fs->ref_depth);
    fs->stamp_s = calloc(n, sizeof *fs->stamp_s);
    fs->pyrs = calloc((size_t)p->pyr_cache, sizeof *fs->pyrs);
    int ok = fs->coded && fs->ref_grey && fs->ref_depth && fs->stamp_s && fs->pyrs;
    for (int k = 0; k < 2; k++) {
        fs->mode[k] = calloc(n, 1);
        fs->n_exc[k] = calloc(n, sizeof *fs->n_exc[k]);
        ok = ok && fs->mode[k] && fs->n_exc[k];
    }
    ok = ok && cache_init(&fs->views[GREY], 2, px) == MV_OK && cache_init(&fs->views[DEPTH], 2, px * 2) == MV_OK &&
         cache_init(&fs->pyr_grey, p->pyr_cache, px) == MV_OK;
    if (!ok) {
        frame_store_destroy(fs);
        return MV_FAIL(MV_ERR_NOMEM, "no memory for %d frames of %dx%d", p->capacity, p->max_width, p->max_height);
    }
    pyr_params pp = pyr_params_default();
    pp.max_width = p->max_width;
    pp.max_height = p->max_height;
    pp.max_levels = p->pyr_levels;
    for (int i = 0; i < p->pyr_cache; i++) {
        mv_status s = pyr_init(&fs->pyrs[i], &pp);
        if (s != MV_OK) {
            frame_store_destroy(fs);
            return s;
        }
    }
    return MV_OK;
}

void frame_store_destroy(frame_store *fs)
{
    if (!fs)
        return;
    if (fs->pyrs)
        for (int i = 0; i < fs->p.pyr_cache; i++)
            pyr_destroy(&fs->pyrs[i]);
    free(fs->pyrs);
    if (fs->coded)
        munmap(fs->coded, fs->coded_len);
    free(fs->ref_grey);
    free(fs->ref_depth);
    free(fs->stamp_s);
    for (int k = 0; k < 2; k++) {
        free(fs->mode[k]);
        free(fs->n_exc[k]);
        cache_destroy(&fs->views[k]);
    }
    cache_destroy(&fs->pyr_grey);
    memset(fs, 0, sizeof *fs);
}

static void forget_slot(frame_store *fs, int slot)
{
    cache_forget(&fs->views[GREY], slot);
    cache_forget(&fs->views[DEPTH], slot);
    cache_forget(&fs->pyr_grey, slot);
}

void frame_store_clear(frame_store *fs)
{
    if (!fs)
        return;
    fs->count = fs->head = fs->width = fs->height = 0;
    fs->ref_slot = -1;
    if (fs->mode[0])
        for (int k = 0; k < 2; k++)
            memset(fs->mode[k], SLOT_EMPTY, (size_t)fs->p.capacity);
    forget_slot(fs, -1);
}

static int slot_of(const frame_store *fs, int t) { return (fs->head + t) % fs->p.capacity; }

/* Sample i of a frame of `kind` (a uint8_t or uint16_t array; NULL: no
 * reading, 0 everywhere). */
static inline int sample(const void *a, int kind, size_t i)
{
    return !a ? 0 : kind == GREY ? ((const uint8_t *)a)[i] : ((const uint16_t *)a)[i];
}

static inline int fits(int v, int r) { return v - r >= -NIB_MAX && v - r <= NIB_MAX; }
static inline unsigned code_at(const uint8_t *nib, size_t i) { return (nib[i / 2] >> (4 * (i & 1))) & 15; }

/* A coded slot: the 4-bit codes, one a pixel; per row, how many exceptions
 * come before it (height + 1 counts); the exceptions in raster order, one
 * byte each: grey, the value; depth, the difference from the reference if
 * within +-127, else BIG, and the value is in a list of uint16 after them,
 * with its own counts per row. No index is stored: an exception's place in
 * the lists is the count of exceptions before it, found from its row's count
 * and the codes before it in the row. */
enum { BIG = -128 };

typedef struct {
    uint8_t *nib;
    uint32_t *row_exc, *row_big; /* [height + 1]; row_big: depth only */
    int8_t *exc;
    uint16_t *big;
    size_t bytes;                /* of the whole code */
} coded_layout;

static coded_layout layout(const frame_store *fs, int kind, uint8_t *m, size_t n_exc, size_t n_big)
{
    const size_t px = frame_px(fs), rows = (size_t)fs->height + 1;
    coded_layout c = {.nib = m};
    size_t at = nib_bytes(px);
    c.row_exc = (uint32_t *)(void *)(m + at);
    at += rows * 4;
    if (kind == DEPTH) {
        c.row_big = (uint32_t *)(void *)(m + at);
        at += rows * 4;
    }
    c.exc = (int8_t *)(m + at);
    at += n_exc;
    if (kind == DEPTH) {
        at = (at + 1) & ~(size_t)1;
        c.big = (uint16_t *)(void *)(m + at);
        at += n_big * 2;
    }
    c.bytes = at;
    return c;
}

/* The exceptions of a frame against the reference: how many (n), and how
 * many of them are BIG (depth). Typed loops: this runs on every pixel of
 * every frame pushed. */
static void count_grey(const uint8_t *pix, const uint8_t *ref, size_t px, size_t *n)
{
    size_t k = 0;
    for (size_t i = 0; i < px; i++)
        k += (unsigned)(pix[i] - ref[i] + NIB_MAX) > 2 * NIB_MAX;
    *n = k;
}

static void count_depth(const uint16_t *pix, const uint16_t *ref, size_t px, size_t *n, size_t *nbig)
{
    size_t k = 0, g = 0;
    for (size_t i = 0; i < px; i++) {
        const int d = (pix ? pix[i] : 0) - ref[i];
        k += (unsigned)(d + NIB_MAX) > 2 * NIB_MAX;
        g += (unsigned)(d + 127) > 254;
    }
    *n = k;
    *nbig = g;
}

/* Keeps `pix` (px samples of `kind`, NULL: zeros) in `slot`: coded against
 * the reference, or as it is when that is not smaller. */
static void put_frame(frame_store *fs, int kind, int slot, const void *pix)
{
    const size_t px = frame_px(fs), b = (size_t)sample_bytes[kind], w = (size_t)fs->width;
    size_t n = 0, nbig = 0;
    if (kind == GREY)
        count_grey(pix, fs->ref_grey, px, &n);
    else
        count_depth(pix, fs->ref_depth, px, &n, &nbig);
    uint8_t *m = slot_mem(fs, kind, slot);
    coded_layout c = layout(fs, kind, m, n, nbig);
    fs->n_exc[kind][slot] = (int)n;
    if (c.bytes >= px * b) {
        if (pix)
            memcpy(m, pix, px * b);
        else
            memset(m, 0, px * b);
        fs->mode[kind][slot] = SLOT_RAW;
        return;
    }
    size_t e = 0, g = 0;
    for (size_t y = 0, i = 0; y < (size_t)fs->height; y++) {
        c.row_exc[y] = (uint32_t)e;
        if (kind == DEPTH)
            c.row_big[y] = (uint32_t)g;
        const size_t end = i + w;
        for (; i < end; i++) {
            const int v = sample(pix, kind, i), r = sample(kind == GREY ? (const void *)fs->ref_grey
                                                                       : (const void *)fs->ref_depth, kind, i);
            unsigned code = 0;
            if (fits(v, r))
                code = (unsigned)(v - r + NIB_ZERO);
            else if (kind == GREY)
                c.exc[e++] = (int8_t)(uint8_t)v;
            else if (v - r >= -127 && v - r <= 127)
                c.exc[e++] = (int8_t)(v - r);
            else {
                c.exc[e++] = BIG;
                c.big[g++] = (uint16_t)v;
            }
            if (i & 1)
                m[i / 2] = (uint8_t)(m[i / 2] | code << 4);
            else
                m[i / 2] = (uint8_t)code;
        }
    }
    c.row_exc[fs->height] = (uint32_t)e;
    if (kind == DEPTH)
        c.row_big[fs->height] = (uint32_t)g;
    fs->mode[kind][slot] = SLOT_CODED;
}

static size_t n_big_of(const frame_store *fs, int slot)
{
    const coded_layout c = layout(fs, DEPTH, slot_mem(fs, DEPTH, slot), (size_t)fs->n_exc[DEPTH][slot], 0);
    return c.row_big[fs->height];
}

/* Decodes slot's frame of `kind` into out (frame_px samples). */
static void get_frame(const frame_store *fs, int kind, int slot, void *out)
{
    const size_t px = frame_px(fs), b = (size_t)sample_bytes[kind];
    uint8_t *m = slot_mem(fs, kind, slot);
    if (fs->mode[kind][slot] == SLOT_RAW) {
        memcpy(out, m, px * b);
        return;
    }
    const coded_layout c = layout(fs, kind, m, (size_t)fs->n_exc[kind][slot], 0);
    size_t e = 0, g = 0;
    if (kind == GREY) {
        uint8_t *o = out;
        const uint8_t *ref = fs->ref_grey;
        for (size_t i = 0; i < px; i++) {
            const unsigned code = code_at(m, i);
            /* modulo 256: the code is exact, so is the sum */
            o[i] = code ? (uint8_t)(ref[i] + code - NIB_ZERO) : (uint8_t)c.exc[e++];
        }
    } else {
        uint16_t *o = out;
        const uint16_t *ref = fs->ref_depth;
        for (size_t i = 0; i < px; i++) {
            const unsigned code = code_at(m, i);
            if (code)
                o[i] = (uint16_t)(ref[i] + (int)code - NIB_ZERO);
            else {
                const int d = c.exc[e++];
                o[i] = d != BIG ? (uint16_t)(ref[i] + d) : c.big[g++];
            }
        }
    }
}

mv_status frame_store_push(frame_store *fs, const uint8_t *grey, const uint16_t *depth_mm, int width,
                           int height, double stamp_s)
{
    if (!fs || !fs->coded || !grey)
        return MV_FAIL(MV_ERR_ARG, "need an initialised store and a grey frame");
    if (width < 1 || height < 1 || width > fs->p.max_width || height > fs->p.max_height)
        return MV_FAIL(MV_ERR_ARG, "frame %dx%d does not fit the store's %dx%d", width, height, fs->p.max_width,
                       fs->p.max_height);
    if (fs->count > 0 && (width != fs->width || height != fs->height))
        return MV_FAIL(MV_ERR_ARG, "frame %dx%d differs from the stored %dx%d", width, height, fs->width, fs->height);
    int slot;
    if (fs->count < fs->p.capacity) {
        slot = slot_of(fs, fs->count);
        fs->count++;
    } else { /* full: the oldest frame goes */
        slot = fs->head;
        fs->head = (fs->head + 1) % fs->p.capacity;
    }
    forget_slot(fs, slot); /* the slot holds another frame now */
    if (slot == fs->ref_slot)
        fs->ref_slot = -1; /* the reference stays, for coding, but is no frame of the ring now */
    const size_t n = (size_t)width * (size_t)height;
    if (fs->count == 1 && fs->head == 0) {
        /* The first frame after a clear: the reference. */
        fs->width = width;
        fs->height = height;
        memcpy(fs->ref_grey, grey, n);
        if (depth_mm)
            memcpy(fs->ref_depth, depth_mm, n * sizeof *fs->ref_depth);
        else
            memset(fs->ref_depth, 0, n * sizeof *fs->ref_depth);
        fs->ref_slot = slot;
        fs->mode[GREY][slot] = fs->mode[DEPTH][slot] = SLOT_REF;
    } else {
        put_frame(fs, GREY, slot, grey);
        put_frame(fs, DEPTH, slot, depth_mm);
    }
    fs->stamp_s[slot] = stamp_s;
    return MV_OK;
}

/* The decoded frame t of `kind`: the reference itself, or a view cache entry. */
static const void *view_of(const frame_store *fs, int kind, int t)
{
    assert(t >= 0 && t < fs->count);
    const int s = slot_of(fs, t);
    if (s == fs->ref_slot)
        return kind == GREY ? (const void *)fs->ref_grey : (const void *)fs->ref_depth;
    /* The caches are the store's scratch, not its contents: a view of a
     * const store may fill them. */
    frame_store_cache *c = (frame_store_cache *)&fs->views[kind];
    int hit;
    const int k = cache_take(c, s, &hit);
    if (!hit) {
        get_frame(fs, kind, s, c->buf[k]);
        c->slot[k] = s;
    }
    return c->buf[k];
}

mv_image_u8 frame_store_grey(const frame_store *fs, int t)
{
    return mv_image_u8_view((uint8_t *)view_of(fs, GREY, t), fs->width, fs->height, fs->width);
}

mv_image_u16 frame_store_depth(const frame_store *fs, int t)
{
    return mv_image_u16_view((uint16_t *)view_of(fs, DEPTH, t), fs->width, fs->height, fs->width);
}

uint16_t frame_store_depth_at(const frame_store *fs, int t, int x, int y)
{
    assert(t >= 0 && t < fs->count && x >= 0 && y >= 0 && x < fs->width && y < fs->height);
    const int s = slot_of(fs, t);
    const size_t row = (size_t)y * (size_t)fs->width, i = row + (size_t)x;
    if (s == fs->ref_slot)
        return fs->ref_depth[i];
    uint8_t *m = slot_mem(fs, DEPTH, s);
    uint16_t v;
    if (fs->mode[DEPTH][s] == SLOT_RAW) {
        memcpy(&v, m + 2 * i, 2);
        return v;
    }
    const unsigned code = code_at(m, i);
    if (code)
        return (uint16_t)(fs->ref_depth[i] + (int)code - NIB_ZERO);
    /* An exception: the row's count plus the exceptions before it in the row. */
    const coded_layout c = layout(fs, DEPTH, m, (size_t)fs->n_exc[DEPTH][s], n_big_of(fs, s));
    size_t e = c.row_exc[y], j = row;
    if (j & 1 && j < i)
        e += code_at(m, j++) == 0;
    for (; j + 1 < i; j += 2) /* a byte (two codes) at a time */
        e += ((m[j / 2] & 15) == 0) + ((m[j / 2] >> 4) == 0);
    if (j < i)
        e += code_at(m, j) == 0;
    const int d = c.exc[e];
    if (d != BIG)
        return (uint16_t)(fs->ref_depth[i] + d);
    size_t g = c.row_big[y];
    for (size_t k = c.row_exc[y]; k < e; k++)
        g += c.exc[k] == BIG;
    return c.big[g];
}

double frame_store_stamp_s(const frame_store *fs, int t)
{
    assert(t >= 0 && t < fs->count);
    return fs->stamp_s[slot_of(fs, t)];
}

mv_status frame_store_pyr(frame_store *fs, int t, const pyr **out)
{
    if (!fs || !out || t < 0 || t >= fs->count)
        return MV_FAIL(MV_ERR_ARG, "frame %d of %d", t, fs ? fs->count : 0);
    const int s = slot_of(fs, t);
    int hit;
    const int k = cache_take(&fs->pyr_grey, s, &hit);
    if (!hit) {
        uint8_t *g = fs->ref_grey;
        if (s != fs->ref_slot)
            get_frame(fs, GREY, s, g = fs->pyr_grey.buf[k]);
        mv_image_u8 img = mv_image_u8_view(g, fs->width, fs->height, fs->width);
        mv_status st = pyr_build(&fs->pyrs[k], &img);
        if (st != MV_OK)
            return st;
        fs->pyr_grey.slot[k] = s;
    }
    *out = &fs->pyrs[k];
    return MV_OK;
}

static size_t slot_frame_bytes(const frame_store *fs, int kind, int slot)
{
    const size_t px = frame_px(fs), b = (size_t)sample_bytes[kind];
    switch (fs->mode[kind][slot]) {
    case SLOT_RAW: return px * b;
    case SLOT_CODED:
        return layout(fs, kind, slot_mem(fs, kind, slot), (size_t)fs->n_exc[kind][slot],
                      kind == DEPTH ? n_big_of(fs, slot) : 0).bytes;
    default: return 0;
    }
}

size_t frame_store_frame_bytes(const frame_store *fs)
{
    if (!fs || !fs->coded)
        return 0;
    size_t sum = (size_t)fs->p.capacity * sizeof *fs->stamp_s;
    if (fs->count > 0)
        sum += frame_px(fs) * 3; /* the reference, kept while frames are */
    for (int s = 0; s < fs->p.capacity; s++)
        sum += slot_frame_bytes(fs, GREY, s) + slot_frame_bytes(fs, DEPTH, s);
    return sum;
}

size_t frame_store_fixed_bytes(const frame_store *fs)
{
    if (!fs || !fs->coded)
        return 0;
    const size_t px = max_px(fs);
    return (size_t)(fs->views[GREY].n + fs->pyr_grey.n) * px + (size_t)fs->views[DEPTH].n * px * 2;
}
