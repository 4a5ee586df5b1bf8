/* The exploration frame store (paper, sec. III-A "Implementation details"):
 * every grey and depth frame of the exploration is kept so that the fine
 * stage can re-track the same video. A ring of `capacity` frames; pushing
 * more than that drops the oldest, so frame 0 is always the oldest frame
 * kept. Tracker pyramids are built on demand into a small cache of
 * `pyr_cache` pyramids, not one per stored frame: both stages walk the
 * frames in order and need only the pair (t - 1, t), so 2 is what a run
 * needs (at 640x480 and 101 frames, one pyramid per frame held 17.8 MB; two
 * hold 0.35 MB). A pyramid is a pure function of its frame, so building it
 * again for the second stage gives the same bytes.
 *
 * Frames are kept losslessly coded against the first frame pushed after a
 * clear, the reference: the camera is still and most of the scene is, so
 * most pixels differ from the reference by sensor noise only. A pixel whose
 * difference is within +-7 (grey levels, or mm of depth) takes 4 bits; any
 * other is an exception, one more byte (grey: its value; depth: its
 * difference within +-127, else 2 bytes more), found by counting (see
 * frame_store.c). A frame whose code would not be smaller than its pixels
 * is kept as it is. 101 frames at 640x480 are 93 MB as they are; a still
 * scene with noise and a moving bar (tests/recog/test_frame_store.c) takes
 * 37 MB (README.md, "Memory", for whole runs). Every slot's room is
 * reserved at init but taken from the system only as it is written (mmap,
 * MAP_NORESERVE: untouched pages are not resident), so a run holds what
 * its frames need.
 *
 * Views of frames other than the reference are decoded into small caches:
 * a grey or depth view stays valid until two views of other frames of the
 * same kind have been asked for; the reference's (frame 0, unless the ring
 * has dropped it) until the next clear. frame_store_depth_at reads one pixel
 * of any frame without a view, for loops across all frames at a point. */
#ifndef MV_RECOG_FRAME_STORE_H
#define MV_RECOG_FRAME_STORE_H

#include <stddef.h>
#include <stdint.h>

#include "common/mv_image.h"
#include "common/mv_status.h"
#include "track/pyramid.h"

typedef struct {
    int capacity;              /* frames kept, >= 2 (exploration steps + 1) */
    int max_width, max_height; /* px: the largest frame accepted */
    int pyr_levels;            /* tracker pyramid images per frame, level 0 included (4) */
    int pyr_cache;             /* pyramids kept at once, >= 1 (2: the frame pair being tracked) */
} frame_store_params;

frame_store_params frame_store_params_default(void);

/* Decoded frames of one kind (grey, depth, or the pyramids' level 0):
 * `n` buffers, each tagged with the ring slot it holds (-1: none). */
typedef struct {
    int n;
    void **buf;         /* owned: [n] buffers of max_width * max_height samples */
    int *slot;          /* [n] */
    unsigned *used;     /* [n] when each was last handed out (least recent is reused) */
    unsigned uses;
} frame_store_cache;

typedef struct {
    frame_store_params p;
    int width, height;  /* size of the frames held (set by the first push after a clear) */
    int count;          /* frames held, <= capacity */
    int head;           /* ring slot of frame 0 */
    int ref_slot;       /* ring slot holding the reference frame, -1: dropped (or none) */
    uint8_t *ref_grey;  /* owned: max_width * max_height, the reference frame */
    uint16_t *ref_depth;/* owned: same, 0 = no reading */
    uint8_t *coded;     /* owned (mmap): capacity slots of grey then depth code, slot_bytes each */
    size_t coded_len;   /* bytes of the mapping */
    size_t slot_bytes[2]; /* room per slot: [0] grey, [1] depth */
    unsigned char *mode[2]; /* owned: [capacity] per kind, how each slot's frame is kept (frame_store.c) */
    int *n_exc[2];      /* owned: [capacity] per kind, exceptions in each slot's code */
    double *stamp_s;    /* owned: [capacity] */
    frame_store_cache views[2]; /* decoded grey and depth views */
    frame_store_cache pyr_grey; /* level 0 of each cached pyramid, [pyr_cache] */
    pyr *pyrs;          /* owned: [pyr_cache]; level 0 is the reference or pyr_grey's buffer */
} frame_store;

/* Takes all memory. */
mv_status frame_store_init(frame_store *fs, const frame_store_params *p);
void frame_store_destroy(frame_store *fs); /* accepts NULL and a zeroed store */
/* Forgets every frame (memory kept). */
void frame_store_clear(frame_store *fs);

/* Copies one frame in (depth may be NULL: no reading). Every frame after a
 * clear must have the first one's size. Allocates nothing. */
mv_status frame_store_push(frame_store *fs, const uint8_t *grey, const uint16_t *depth_mm, int width,
                           int height, double stamp_s);

static inline int frame_store_count(const frame_store *fs) { return fs->count; }
/* Frame t, 0 = the oldest kept; t must be < count. Views borrow the store
 * (see above for how long they stay valid). Allocate nothing. */
mv_image_u8 frame_store_grey(const frame_store *fs, int t);
mv_image_u16 frame_store_depth(const frame_store *fs, int t);
/* Depth (mm, 0 = no reading) at pixel (x, y) of frame t, inside the frame. */
uint16_t frame_store_depth_at(const frame_store *fs, int t, int x, int y);
double frame_store_stamp_s(const frame_store *fs, int t);
/* The tracker pyramid of frame t, from the cache or built into its least
 * recently used entry; valid until pyr_cache - 1 other frames' pyramids have
 * been asked for since. Allocates nothing. */
mv_status frame_store_pyr(frame_store *fs, int t, const pyr **out);

/* Bytes the frames held take now: the reference, each slot's code or
 * pixels, and the stamps; and the bytes of the decode caches, fixed at init
 * (the pyramids' levels 1.. are not counted). */
size_t frame_store_frame_bytes(const frame_store *fs);
size_t frame_store_fixed_bytes(const frame_store *fs);

#endif
