/* The live MRCP's insides (control/ctl_live.h), shared by its files and by
 * no one else: the struct, the constants more than one file uses, and the
 * functions one file calls in another (prefixed ctl_live__).
 *
 *  - ctl_live.c:        create/destroy, frames, S* over the points and its
 *                       carry, the motion guess, the depth-jump and
 *                       off-the-group drops, ctl_live_track, the getters;
 *  - ctl_live_fit.c:    the image motion fits of point sets (similarity,
 *                       turn and shift at a given scale, their residuals);
 *  - ctl_live_refind.c: the second search for the points a track lost, and
 *                       the loss of the whole set (p.refind);
 *  - ctl_live_hold.c:   the tip holds while drawing (rigid, body, shift);
 *  - ctl_live_seed.c:   seeding, re-seeding (held points, a tracked
 *                       reference), re-acquisition and compaction. */
#ifndef MV_CONTROL_CTL_LIVE_INTERNAL_H
#define MV_CONTROL_CTL_LIVE_INTERNAL_H

#include <stdint.h>

#include "common/mv_image.h"
#include "common/mv_status.h"
#include "control/ctl_live.h"
#include "control/ctl_tip.h"
#include "track/corners.h"
#include "track/lk.h"
#include "track/pyramid.h"
#include "track/trackset.h"

#define N_MAX CTL_LIVE_MAX_POINTS

/* See drop_depth_jumps (ctl_live.c): a servo step moves a part at most
 * ~30 mm in depth. */
#define DEPTH_JUMP_MM 50.0f

/* See carry_motion (ctl_live.c): a point is off the group's motion when its
 * residual exceeds RIGID_K times the median residual and RIGID_MIN_PX
 * (Lucas-Kanade's own error on a blurred frame is about a pixel); the body
 * hold (ctl_live_hold.c, body_step) takes the same test on the whole way
 * since its anchor. */
#define RIGID_K 4.0
#define RIGID_MIN_PX 3.0

/* Re-acquisition (ctl_live_seed.c): new points at least REFILL_SEP_PX from
 * the tracked ones and from each other (a quarter of the tracker's 21 px
 * window; also the corner detector's spacing, set at create). */
#define REFILL_SEP_PX 5.0

/* refind (ctl_live_refind.c) searches on the finest levels only, from its
 * predictions: the coarser ones, where a thin tool is a blurred pixel and
 * the table wins, pull a search that starts where the tool went back to
 * the table. 0: the full-resolution image alone, where the depth gate keeps
 * the window on the point's own surface. */
#define REFIND_MAX_LEVEL 0

/* The larger image side the live tracker's pyramid (lk_params_default's 4
 * levels) was set on: the shipped 640x480 cell. Larger images get one level
 * more per doubling (ctl_live.c, ctl_live_create), as recognition's trackers
 * do (recog_levels_for_size, recog_params.pyr_ref_side_px). */
#define CTL_LIVE_PYR_REF_SIDE_PX 640.0

struct ctl_live {
    /* --- frames and tracker (ctl_live.c) ---
     * two frames (the pyramids borrow the grey ones; the trackset's depth
     * gate borrows the previous depth), their pyramids, the tracker and the
     * live set */
    int width, height;
    uint8_t *grey[2];
    uint16_t *depth[2];
    pyr pyr[2];
    int cur;
    lk_tracker lk;
    lk_tracker lk_near;        /* refind's: the finest level only (REFIND_MAX_LEVEL) */
    trackset ts;
    int seeded;

    /* --- S* and its continuity (ctl_live.c, update_points) ---
     * S_points = the mean over the members + carry, where a member had a
     * value on the previous frame (prev_*) and has one now; u, v and depth
     * have members of their own, as a point may lose its depth reading and
     * keep its position. */
    float prev_u[N_MAX], prev_v[N_MAX], prev_depth[N_MAX];
    uint8_t member_uv[N_MAX], member_depth[N_MAX];
    double carry[3];
    double S_points[3];   /* S* of the points alone, before the tip */
    ctl_tip tip;
    double S[3];
    int n_points;
    double gate_px; /* the tip walk's gate (GATE_FRAC), set at the seed */
    int anchor_next;       /* ctl_live_anchor_next_seed: the next seed's S* is anchor (then cleared) */
    double anchor[3];

    /* --- the search's motion guess (ctl_live.c, predict_motion) --- */
    float guess_du[N_MAX], guess_dv[N_MAX]; /* predict_motion */
    double last_du, last_dv;   /* the last mean motion, for the frame after a compaction */
    int have_last;
    int hint;                  /* CTL_LIVE_GUESS_* for the next track */
    double hint_du, hint_dv;

    /* --- the second search (ctl_live_refind.c, p.refind) --- */
    int refind;                /* p.refind */
    int have_expect;           /* ctl_live_expect_motion for the next track */
    double expect_du, expect_dv;
    int refound;               /* points re-found since create (refind) */

    /* --- re-acquisition (ctl_live_seed.c, p.reacquire) --- */
    int reacquire;
    int n_seed;                /* points seeded */
    double seed_radius_px;     /* the seed cloud's largest distance from its mean */
    double seed_depth_mm;      /* the seed cloud's depth spread (max - min of the readings) */
    int reacquired;            /* points added since create */
    corners_detector corners;
    uint8_t *mask;             /* width x height */

    /* --- the held points (ctl_live_seed.c, ctl_live_reseed_held) ---
     * The frame before the last track: its alive points, their depth and
     * grey there, and the tip's direction. */
    int held_n;
    float held_u[RECOG_MAX_TOP_K], held_v[RECOG_MAX_TOP_K], held_depth[RECOG_MAX_TOP_K];
    uint8_t held_grey[RECOG_MAX_TOP_K];
    double held_dir[2];

    /* --- the rigid tip hold (ctl_live_hold.c, CTL_LIVE_HOLD_RIGID) ---
     * The points and S* when the hold began (the anchor), by index; S* is
     * the anchor's carried by the similarity from the anchor's points to
     * theirs now. */
    int hold_mode, hold_n, hold_stale;
    float hold_u[N_MAX], hold_v[N_MAX];
    uint8_t hold_use[N_MAX];
    double hold_S[3];

    /* --- the body tip hold (ctl_live_hold.c, CTL_LIVE_HOLD_BODY, body_step) ---
     * Every point's place on the anchor frame (its position then, or for a
     * point that joined later, its position carried back by the fit of its
     * first frame), S* and the points' depth then, and the last fit (c, s,
     * tu, tv: anchor -> now). */
    int body_on;
    float body_ru[N_MAX], body_rv[N_MAX];
    uint8_t body_has[N_MAX];
    double body_S[3], body_z, body_m[4];
    int body_restarts;         /* anchors taken again by the step bound since the hold began */
    double body_tmp[N_MAX];
    int held_walk;             /* p.held_walk: the body hold's tip checked by a walk every frame (ctl_tip_place_held) */
};

/* ctl_live.c */
/* The depth frame of `slot` as an image. */
mv_image_u16 ctl_live__depth_view(const ctl_live *lm, int slot);
/* Copies the frame into the `slot` buffers and builds the grey pyramid. */
mv_status ctl_live__take_frame(ctl_live *lm, const uint8_t *grey, const uint16_t *depth_mm, int slot);
/* The alive points' positions on frame t (none when t < 0), at most max,
 * into u, v; returns how many. */
int ctl_live__alive_at(const trackset *ts, int t, float *u, float *v, int max);
/* Every point's positions on frames t - 1 (u0, v0) and t (u1, v1), t >= 1:
 * the frame pair the motion fits take. */
void ctl_live__pair_at(const trackset *ts, int t, float *u0, float *v0, float *u1, float *v1);

/* ctl_live_fit.c: m = a, b, tu, tv of u' = a u - b v + tu, v' = b u + a v + tv */
/* The similarity carrying the used points (u0, v0) onto (u1, v1), least
 * squares. 0 with fewer than 2. */
int ctl_live__fit_similarity(const float *u0, const float *v0, const float *u1, const float *v1, const uint8_t *use,
                             int n, double m[4]);
/* The same with a turn and shift alone at the given scale (a^2 + b^2 =
 * scale^2). 0 with fewer than 2. */
int ctl_live__fit_turn(const float *u0, const float *v0, const float *u1, const float *v1, const uint8_t *use, int n,
                       double scale, double m[4]);
/* The shift alone at that scale (no turn): m = {scale, 0, the shift that
 * carries the used points' first centroid onto their second}. */
int ctl_live__fit_shift(const float *u0, const float *v0, const float *u1, const float *v1, const uint8_t *use,
                        int n, double scale, double m[4]);
/* How far point (u1, v1) is from where similarity m carries (u0, v0). */
double ctl_live__similarity_residual(const double m[4], float u0, float v0, float u1, float v1);
/* The used points' residuals under m into r[i] (r may be NULL) and, in
 * their order, into scratch (N_MAX); returns their median (scratch is
 * sorted). */
double ctl_live__residual_median(const double m[4], const float *u0, const float *v0, const float *u1,
                                 const float *v1, const uint8_t *use, int n, double *r, double *scratch);

/* ctl_live_refind.c */
/* The second search of the points this frame's search lost (p.refind). */
mv_status ctl_live__refind(ctl_live *lm, const uint8_t *alive0, int guess_used, int prev_slot, int next_slot);
/* The whole set lost when more than CTL_LIVE_MASS_LOSS of the points alive
 * before this frame (alive0) were. 1 when so. */
int ctl_live__lost_most(ctl_live *lm, const uint8_t *alive0);

/* ctl_live_hold.c: ctl_live_track calls, while the tip is held, the carry
 * (rigid or body) after update_points and before the tip is placed, and
 * the anchor's upkeep after re-acquisition. */
void ctl_live__anchor_hold(ctl_live *lm);
void ctl_live__carry_held_tip(ctl_live *lm);
int ctl_live__hold_needs_anchor(const ctl_live *lm);
void ctl_live__body_step(ctl_live *lm);
void ctl_live__body_join(ctl_live *lm);

/* ctl_live_seed.c */
/* Re-acquisition (ctl_live_track says how) on `slot`, when at least
 * min_alive points are alive. */
mv_status ctl_live__reacquire(ctl_live *lm, int slot, int min_alive);
/* Holds the alive points of the current frame for ctl_live_reseed_held. */
void ctl_live__hold_last(ctl_live *lm);

#endif
