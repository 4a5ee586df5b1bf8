/* Many particles over a sequence: positions, depth and an alive flag per
 * particle per frame, as plain arrays the mutual-information scorer reads.
 *
 * Histories are particle-major: the value of particle i at frame t is
 * u[i * max_frames + t] (trackset_u(ts, i)[t]). Frames count from the first
 * frame the set saw (frame 0). A particle is alive while it has been tracked
 * in every frame since it was added; dead particles are no longer tracked and
 * keep the history they had (entries after death are 0).
 *
 * Exploration: add ~1000 corners at frame 0, advance through the stored
 * frames, use the particles alive at the end. Servo: add 15 points, advance
 * live, and trackset_keep_last() when the history is full. */
#ifndef MV_TRACK_TRACKSET_H
#define MV_TRACK_TRACKSET_H

#include <stdint.h>

#include "common/mv_image.h"
#include "common/mv_status.h"
#include "track/lk.h"
#include "track/pyramid.h"

typedef struct {
    int max_particles;  /* particles that may be added in all */
    int max_frames;     /* history length, frame 0 included */
} trackset_params;

typedef struct {
    trackset_params params;
    int n;              /* particles added */
    int frames;         /* frames in the histories so far (0 before the first add) */
    int n_alive;
    float *u, *v;       /* owned: [i * max_frames + t], px */
    float *depth_mm;    /* owned: same layout; 0 where there was no depth reading */
    uint8_t *alive;     /* owned: [i] */
    uint8_t *status;    /* owned: [i], lk_status that ended the track (LK_TRACKED while alive) */
    int *first_frame;   /* owned: [i], frame the particle was added at */
    int *lost_frame;    /* owned: [i], first frame it was lost in, -1 while alive */
    mv_image_u16 last_depth; /* the depth of the current frame, as given to the last trackset_add or
                                trackset_advance (data borrowed; NULL for none): the first image's
                                depth of the next advance, for lk's depth gate */
    /* owned scratch for one advance */
    int *idx;
    float *u0, *v0, *u1, *v1;
    uint8_t *st;
    void *mem;
} trackset;

/* Takes all memory. */
mv_status trackset_init(trackset *ts, const trackset_params *params);
void trackset_destroy(trackset *ts); /* accepts NULL */
/* Forgets every particle and the last depth (memory kept). */
void trackset_clear(trackset *ts);

/* Adds n particles at the current frame (frame 0 if no frame yet). depth may
 * be NULL (depth 0). MV_ERR_ARG when it would exceed max_particles or a point
 * lies outside the image size given by depth or by w, h (pass the image size).
 * A depth given is kept as the current frame's (last_depth, see
 * trackset_advance). */
mv_status trackset_add(trackset *ts, int n, const float *u, const float *v, int width, int height,
                       const mv_image_u16 *depth);

/* Tracks every alive particle from prev to next with lk (lk->max_points must
 * be at least the alive count) and appends one frame; depth (NULL for none)
 * is next's depth, sampled at each new position. MV_ERR_STATE when the
 * history is full. Allocates nothing.
 *
 * Depth gate (lk->params.depth_gate_mm > 0): LK gates on prev's depth, which
 * is the depth given with the previous frame (to the last trackset_add or
 * trackset_advance): the set keeps a view of it, not a copy, so that buffer
 * must still hold prev's depth now. A frame store keeping every frame (as
 * recognition's) does; a caller reading each frame into one depth buffer
 * must alternate two. A depth given in the same buffer as the previous one
 * means prev's is gone: that advance is not gated (as without depth). With
 * the gate off nothing of this matters and results are as before. */
mv_status trackset_advance(trackset *ts, lk_tracker *lk, const pyr *prev, const pyr *next,
                           const mv_image_u16 *depth);

/* trackset_advance with an initial guess per particle: particle i (index
 * in the set, du[i] for i < n) starts its search in next at its position in
 * prev plus (du[i], dv[i]) px, instead of at that position, so the pyramid
 * need not find a motion its coarse levels cannot see (a thin part a pixel
 * wide there). Entries of dead particles are not read. du, dv both NULL:
 * trackset_advance, to the bit. Allocates nothing. */
mv_status trackset_advance_guess(trackset *ts, lk_tracker *lk, const pyr *prev, const pyr *next,
                                 const mv_image_u16 *depth, const float *du, const float *dv);

/* Drops the history but the current frame, which becomes frame 0 (for live
 * tracking with a short history); its depth stays last_depth. */
void trackset_keep_last(trackset *ts);

static inline const float *trackset_u(const trackset *ts, int i) { return ts->u + (size_t)i * ts->params.max_frames; }
static inline const float *trackset_v(const trackset *ts, int i) { return ts->v + (size_t)i * ts->params.max_frames; }
static inline const float *trackset_depth_mm(const trackset *ts, int i)
{
    return ts->depth_mm + (size_t)i * ts->params.max_frames;
}

/* Depth at a subpixel position: bilinear over the non-zero readings of the
 * four neighbours (weights renormalised), 0 when all four are 0 or the
 * position is outside the image. */
float trackset_sample_depth_mm(const mv_image_u16 *depth, float u, float v);

#endif
