/* The live MRCP (paper, sec. III-B "Handling tracking failures"): the top-K
 * particles of self-recognition tracked with Lucas-Kanade on every new
 * frame, S* (u px, v px, depth mm) their mean.
 *
 *  - Continuity: when a point drops, the survivors' mean jumps by the
 *    dropped point's share; that jump is carried as an offset, so that
 *    neither the servo's Broyden update nor its error sees a motion the
 *    robot did not make.
 *  - Depth jumps: a point whose depth reading jumps by more than 50 mm in a
 *    frame has slid off its part onto what lies behind and is dropped.
 *  - Second search (p.refind): before that, the points a frame's search
 *    lost are searched again on the finest level from other predictions of
 *    their motion (ctl_live_refind.c); when more than CTL_LIVE_MASS_LOSS
 *    of them are still lost the whole set is.
 *  - Motion guess: every point starts its search at the points' mean motion
 *    over the last frame pair.
 *  - Off the group's motion: each frame pair's motion of the points is
 *    fitted as one image similarity; a point far off it (RIGID_K times the
 *    median residual, at least RIGID_MIN_PX) has slid and is dropped.
 *  - Tip (control/ctl_tip.h): seeded with recognition's tip direction, S*
 *    is the points' S* plus the tip's offset from it. The walk of each
 *    frame is gated: when it ends farther than GATE_FRAC of the seed's
 *    offset from the last S* carried by that similarity, the carried S*
 *    stands in for it (measured on the real cell, no-tool tuning seed 3:
 *    the walk on the dark arm's holey depth jumped 5-12 px on single frames
 *    and the median followed; the points' mean itself stayed on the arm).
 *
 * Frames are handed in as plain grey and depth arrays of the size given at
 * create; they are copied (the depth gate needs the previous frame's depth).
 * Memory: ctl_live_create takes everything; seed, track and the rest
 * allocate nothing.
 *
 * Files: ctl_live.c (create, track, S* and the getters), ctl_live_fit.c
 * (the motion fits), ctl_live_refind.c (the second search),
 * ctl_live_hold.c (the tip holds), ctl_live_seed.c (seeding and
 * re-acquisition); ctl_live_internal.h holds the struct they share. */
#ifndef MV_CONTROL_CTL_LIVE_H
#define MV_CONTROL_CTL_LIVE_H

#include <stdint.h>

#include "common/mv_status.h"
#include "recog/recog.h"
#include "recog/tip.h"
#include "track/lk.h"

typedef struct {
    lk_params lk;   /* the live tracker (ctl_live_lk) */
    tip_params tip; /* the surface walk when seeded with a tip direction (recognition's) */
    /* 1: live points are re-acquired from the image (ctl_live_track says
     * how) when fewer than CTL_LIVE_REFILL_FRAC of the seeded count are
     * left; 0 (the zeroed default): the set only shrinks. For cells whose
     * points live across goals (no reset to frame 0). */
    int reacquire;
    /* 1: the points a track's search loses (Lucas-Kanade gives up, or a
     * depth jump: it ended on the surface behind) are searched again from
     * other predictions of their motion (the kept points', the servo's
     * ctl_live_expect_motion, the last pair's, none) before they count as
     * lost (ctl_live_refind.c); 0 (the zeroed default): lost at once. */
    int refind;
    /* 1: while the tip is held by the body hold (CTL_LIVE_HOLD_BODY,
     * _BODY_SHIFT), the tip is still walked on every frame, and a walk that
     * ends within the tip gate of the held tip is taken (ctl_tip_place_held):
     * the held offset does not drift with points that slide on the part.
     * 0 (the zeroed default): the held offset alone. */
    int held_walk;
} ctl_live_params;

/* Points the live set holds in all (seeded and re-acquired); past it the
 * set is compacted to its alive points (indices then change). */
#define CTL_LIVE_MAX_POINTS 128
#define CTL_LIVE_REFILL_FRAC 0.67
/* With p.reacquire: a seed of fewer points than this is filled on its own
 * frame as a track's re-acquisition would (around them), not on the next
 * track: one or two points give no motion fit and fall below the servo's
 * min_points (3) at once (real no-tool, tuning seed 2: recognition, 0.40 cm
 * off, kept one particle, and the return lost it before its first step). */
#define CTL_LIVE_SEED_FILL_BELOW 3
/* With p.refind: more than this fraction of the points lost on one frame,
 * after the second search, loses the whole set (ctl_live_track). */
#define CTL_LIVE_MASS_LOSS 0.5

/* The live tracker for the top-K points recognition found with `rp`: the
 * default pyramid, which follows servo-sized motions, with rp's depth gate. */
lk_params ctl_live_lk(const recog_params *rp);

typedef struct ctl_live ctl_live;

mv_status ctl_live_create(const ctl_live_params *p, int width, int height, ctl_live **out);
void ctl_live_destroy(ctl_live *lm); /* accepts NULL */

/* Seeds the live set with the points u, v (px, n of them, 1..RECOG_MAX_TOP_K)
 * on the frame grey, depth_mm (may be NULL: no depth): pass recognition's
 * last-frame positions right after exploration, or its frame-0 positions in
 * a cell reset to frame 0. With tip_dir (recognition's tip_dir0 or tip_dir
 * for the same frame) S* is the tip of their surface along it, carried on
 * every frame; NULL or zero: their mean. */
mv_status ctl_live_seed(ctl_live *lm, const uint8_t *grey, const uint16_t *depth_mm, const float *u, const float *v,
                        int n, const double *tip_dir);

/* Tracks the live set onto the next frame and updates S*. MV_ERR_STATE when
 * not seeded (logged); an error of the tracker otherwise.
 * Re-acquisition (p.reacquire): when fewer than CTL_LIVE_REFILL_FRAC of the
 * seeded count (or of 10, when fewer were seeded) are still tracked (and
 * at least 2), Shi-Tomasi corners of
 * this frame are searched within the seed cloud's radius of where its
 * centre is now (the points' S*, which the carry keeps there) and, with
 * depth, within the seed cloud's depth spread
 * (REFILL_DEPTH_MIN_MM at least) of their median depth, and at least
 * REFILL_SEP_PX from every tracked point; the strongest join the set, up
 * to that count. S* does not jump (the carry takes the new members'
 * mean) and they are tracked and tested against the group's motion from
 * the next frame on like the rest. */
mv_status ctl_live_track(ctl_live *lm, const uint8_t *grey, const uint16_t *depth_mm);

/* The next ctl_live_track's search guess (it starts every point at its
 * position plus this motion): CTL_LIVE_GUESS_LAST, the points' mean motion
 * over the last frame pair (the default, and what every track goes back
 * to); CTL_LIVE_GUESS_GIVEN, (du, dv) px (what the action sent should move
 * the point by); CTL_LIVE_GUESS_NONE, no motion (a probe moves a joint the
 * last pair did not: its motion would send the search astray). */
enum { CTL_LIVE_GUESS_LAST = 0, CTL_LIVE_GUESS_GIVEN, CTL_LIVE_GUESS_NONE };
void ctl_live_hint_motion(ctl_live *lm, int mode, double du, double dv);

/* S* and the points still tracked, after seed or track. */
void ctl_live_get(const ctl_live *lm, double S[3], int *n_points);
int ctl_live_seeded(const ctl_live *lm);

/* The tracked points on the last frame (up to max, into u, v) and, in dir
 * (may be NULL), the unit direction of the tip's offset in use ((0, 0)
 * without a tip). Returns how many; 0 when not seeded. */
int ctl_live_points(const ctl_live *lm, float *u, float *v, int max, double dir[2]);

/* The tip's offset from the points' S* (u px, v px, depth mm) as the walks
 * ended, before the gate that keeps a leaking walk out of S* (the median of
 * the last CTL_TIP_HISTORY walks): a tool change shows in it as a jump that
 * stays, where the offset in use holds on to the old tip. Returns 0 (and
 * leaves off alone) when S* is the points' mean, without a tip. */
int ctl_live_tip_walked(const ctl_live *lm, double off[3]);
/* The points' S* (u px, v px, depth mm), before the tip's offset: the mean
 * over the members plus the carry that keeps it continuous when members
 * are lost or join. Returns 0 (S left alone) when not seeded. */
int ctl_live_points_S(const ctl_live *lm, double S[3]);
/* How many times since the seed the tip's gate gave way to agreeing walks
 * and the offset in use was replaced at once (ctl_tip.h, recovered). */
int ctl_live_tip_recovered(const ctl_live *lm);

/* CTL_LIVE_HOLD_IMAGE (1): the tip's offset is held as it is in the image
 * until 0 or the next seed. CTL_LIVE_HOLD_RIGID (2): it is not walked
 * again either, but carried with the points as one rigid body: S* is where
 * it was when the hold began, moved by the similarity from the points
 * tracked then to where they are now (a part that turns turns its tip with
 * it; when fewer than 3 of those points are left, or the set is renumbered,
 * the points and S* of that frame are taken as the start again). */
/* CTL_LIVE_HOLD_BODY (3): S* is carried with the points as one rigid part
 * too, but by one turn and shift from the hold's start to now, at the scale
 * their depth gives, fitted robustly (least median of squares over pairs):
 * a point farther off it than the rest (it slid on its part) is left out
 * of the fit; points that join are placed on the start's frame by the fit
 * they join under; a fit that moves S* more in one frame than a drawing's
 * step turns the part takes its start again (ctl_live_hold.c, body_step);
 * after three such starts the turn is given up for the shift alone, and
 * no turn is taken while S* is within a tracker window of the points.
 * CTL_LIVE_HOLD_BODY_SHIFT (4): the same with the shift alone (no turn):
 * the slid points left out, the offset otherwise held in the image. */
enum {
    CTL_LIVE_HOLD_OFF = 0,
    CTL_LIVE_HOLD_IMAGE = 1,
    CTL_LIVE_HOLD_RIGID = 2,
    CTL_LIVE_HOLD_BODY = 3,
    CTL_LIVE_HOLD_BODY_SHIFT = 4
};
void ctl_live_hold_tip(ctl_live *lm, int hold);
/* The hold asked for by the last ctl_live_hold_tip (CTL_LIVE_HOLD_OFF when
 * none). A seed ends the hold itself but not this: a drawing that seeds the
 * set again in its middle can take the hold up again (ctl_task). */
int ctl_live_hold_asked(const ctl_live *lm);

/* The holes (px without a depth reading) the live walk crosses from now on
 * (tip_params.gap_px, 0..TIP_MAX_GAP): the gap recognition's own walk
 * crossed to the tip (recog_result.tip_walk.gap_px), so that the servo's tip
 * is the one recognition found. 0 (the default) stops the walk at holes. */
void ctl_live_set_tip_gap(ctl_live *lm, int gap_px);

/* 1: the live walk walks on past its disc's rim as recognition's does
 * (recog_params.tip_rim_grow; control/ctl_tip.c walk_tip), so that it reaches
 * a tip recognition found past the disc around the points. 0 (the
 * default): it stops at the rim. ctl_live_set_scene sets it from
 * recognition's parameters. */
void ctl_live_set_tip_rim(ctl_live *lm, int on);
/* The live walks walked on past their rim and kept, since create. */
int ctl_live_tip_rim_walks(const ctl_live *lm);

/* The live walk's lengths for the scene recognition measured (res, found
 * with rp): recognition's walk scaled as it scales its own (the motion
 * scale, the depth noise; docs/scale.md), its holes and its hops onto a
 * held tool's surface; and the tip gate in depth (DEPTH_JUMP_MM,
 * ctl_tip.gate_mm). From the next seed on. */
void ctl_live_set_scene(ctl_live *lm, const recog_params *rp, const recog_result *res);

/* The next ctl_live_seed's S* (only it): S (u px, v px, depth mm), the
 * MRCP recognition found for that frame and those points, which the tip's
 * later walks carry on (ctl_tip_anchor). NULL: none. */
void ctl_live_anchor_next_seed(ctl_live *lm, const double S[3]);

/* The same points again, where they were (control/ctl_task.c, after a loss
 * and one action undone, the arm back where they were last tracked): every
 * track first holds the alive points of the frame it starts from (up to
 * RECOG_MAX_TOP_K, with their depth and grey there, and the tip's direction
 * in use); this seeds the live set on the frame grey, depth_mm with those
 * of them that look as they did there: depth within max_depth_mm (or none
 * then and now) and grey within max_grey_rel of their grey then (a ratio:
 * a lighting change scales both). *kept: how many, *held: of how many held
 * (either may be NULL); MV_ERR_STATE (nothing seeded, the set as it was)
 * when fewer than min_n (at least 1). */
mv_status ctl_live_reseed_held(ctl_live *lm, const uint8_t *grey, const uint16_t *depth_mm, double max_depth_mm,
                               double max_grey_rel, int min_n, int *kept, int *held);

/* The points again on a frame taken where a reference frame was (the arm
 * driven back to the start pose of recognition's frame 0, control/ctl_task.c):
 * the points u0, v0 (n, 1..RECOG_MAX_TOP_K) of ref_grey, ref_depth are
 * searched with the live tracker on grey, depth_mm from where they were (no
 * motion guess), tracked back onto the reference, and kept when both
 * searches tracked, the way back ends within fb_max_px of where they began,
 * and their depth there matches the reference's within max_depth_mm (or
 * none on both). The kept ones seed the live set on grey, depth_mm (with
 * tip_dir as ctl_live_seed). With p.reacquire, fewer than
 * CTL_LIVE_SEED_FILL_BELOW points are filled on the reference first (as
 * ctl_live_seed does) and those are searched. *kept: how many passed;
 * MV_ERR_STATE when fewer than min_n (at least 1): a set seeded before goes
 * on as it was, with grey, depth_mm as its frame (it must be the frame it
 * was last tracked on), unless the reference was filled: then, as on any
 * other error, the set is not seeded until the next seed. Allocates
 * nothing. */
mv_status ctl_live_seed_tracked(ctl_live *lm, const uint8_t *ref_grey, const uint16_t *ref_depth, const float *u0,
                                const float *v0, int n, const uint8_t *grey, const uint16_t *depth_mm,
                                const double *tip_dir, double fb_max_px, double max_depth_mm, int min_n, int *kept);

/* Points re-acquired since create. */
int ctl_live_reacquired(const ctl_live *lm);

/* Points re-found by the second search (p.refind) since create. */
int ctl_live_refound(const ctl_live *lm);

/* The image motion (du, dv px) the caller expects S* to make on the next
 * track's frame (the servo: its Jacobian times the action sent): with
 * p.refind, one of the predictions lost points are searched again from.
 * Holds for the next ctl_live_track only. */
void ctl_live_expect_motion(ctl_live *lm, double du, double dv);

/* Marks point i as lost (a depth jump, or a test's occlusion). */
void ctl_live_lose_point(ctl_live *lm, int i);
/* 1 when point i (in the order ctl_live_seed was given them, then the
 * re-acquired ones; a compaction renumbers them) is still tracked; 0 when
 * it was lost or dropped, or i is out of range. */
int ctl_live_alive(const ctl_live *lm, int i);

#endif
