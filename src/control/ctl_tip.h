/* The MRCP at the tip while servoing (docs/paper-differences.md, "The MRCP at the tip"): S* is
 * the live points' S* plus the tip's offset from it. The offset is walked
 * again on every frame's depth (recog/tip.h) along the offset in use, and
 * the median of the last CTL_TIP_HISTORY offsets is used: a frame whose walk
 * ran onto another surface does not move S*, and a part that turns moves it
 * a few frames late. During a drawing the offset may be held.
 *
 * Memory: ctl_tip_init takes the walk's buffers; the rest allocates
 * nothing. */
#ifndef MV_CONTROL_CTL_TIP_H
#define MV_CONTROL_CTL_TIP_H

#include "common/mv_image.h"
#include "recog/tip.h"

/* Offsets whose median is used. */
#define CTL_TIP_HISTORY 5

typedef struct {
    tip_finder finder;       /* its queue sized for walks up to max_radius_px */
    tip_params walk;         /* the walk's parameters (the init's; ctl_tip_set_walk) */
    double max_radius_px;    /* the finder's: half the image's larger side, at least the init's radius */
    double margin_px;        /* the live walk's radius margin (ctl_tip.c, TIP_RADIUS_MARGIN_PX, scaled) */
    double gate_mm;          /* ctl_tip_place_gated's gate in depth (0: the image's alone); set by the owner */
    int rim_grow;            /* 1: a walk that ends on its disc's rim is walked on from its end, as
                                recognition's (recog_params.tip_rim_grow; ctl_tip.c walk_tip); set by the owner */
    int rim_walks;           /* walks walked on past the rim and kept (rim_grow), since init */
    double bias[3];          /* added to every walk's end since the seed (ctl_tip_anchor; zero otherwise) */
    int on;                  /* 1: seeded with a direction and a tip was found */
    int held;                /* 1: the offset in use is kept, not walked again */
    int n_hist, next_hist;
    double hist[CTL_TIP_HISTORY][3];
    double offset[3];        /* the median offset in use (u px, v px, depth mm) */
    /* The same median over the walks as they ended, before any gate
     * (ctl_tip_place_gated): what a tool change shows in, as a jump that
     * stays (control/ctl_change.h). Equal to offset when nothing is gated. */
    double walked_hist[CTL_TIP_HISTORY][3];
    int n_walked, next_walked;
    double walked[3];
    double radius_px;        /* the live walk's radius (ctl_tip.c says why) */
    int rejected;            /* walks not taken by ctl_tip_place_gated since the seed */
    int run_rejected;        /* ... in a row, up to this frame */
    int recovered;           /* times the gate gave way to agreeing walks since the seed */
    /* While held (ctl_tip_place_held): the held tip's correction by the
     * walks, the median of the last CTL_TIP_HISTORY; zero otherwise. */
    double corr[3];
    double corr_hist[CTL_TIP_HISTORY][3];
    int n_corr, next_corr;
    int held_walks;          /* walks taken while held (ctl_tip_place_held) since init */
} ctl_tip;

mv_status ctl_tip_init(ctl_tip *t, const tip_params *p, int width, int height);

/* The walk's parameters from now on (the next seed's and every frame's):
 * recognition's own walk for the scene it measured, its pixel lengths
 * scaled by `scale` (the motion scale over its reference, as recognition's;
 * 1: none), which also scales the live radius's margin. The radius is at
 * most the finder's (max_radius_px). */
void ctl_tip_set_walk(ctl_tip *t, const tip_params *walk, double scale);
void ctl_tip_destroy(ctl_tip *t); /* accepts a zeroed one */

/* On the seed frame: the walk from the points u, v (n) along dir starts the
 * history; S_points is their S* (mean). On success S gets the tip itself
 * and t->on is 1; without a direction or a tip t->on stays 0 and S is left
 * alone. */
void ctl_tip_seed(ctl_tip *t, const mv_image_u16 *depth, const float *u, const float *v, int n, const double *dir,
                  const double S_points[3], double S[3]);

/* Right after a seed that found a tip (t->on): S* on the seed frame is
 * `anchor` (recognition's MRCP for that very frame and those points) rather
 * than where this walk ended, and every later walk's end is moved by the
 * same difference, so that the walks carry recognition's tip on, not their
 * own; by none when the walk ended more than t->gate_mm from the anchor in
 * depth (on another surface). S gets the anchor. Nothing without a tip. */
void ctl_tip_anchor(ctl_tip *t, const double anchor[3], const double S_points[3], double S[3]);

/* On a new frame: S = S_points, or with a tip S_points + the offset, walked
 * again first (from the alive points u, v, n) unless held. */
void ctl_tip_place(ctl_tip *t, const mv_image_u16 *depth, const float *u, const float *v, int n,
                   const double S_points[3], double S[3]);

/* As ctl_tip_place, with pred: where the tip is expected on this frame (the
 * last tip carried by the points' own motion). A walk ending more than
 * gate_px from pred in the image or more than t->gate_mm from it in depth
 * (when set), or no walk, puts pred's offset into the history instead: on a dark part with holes in its depth the walk leaks
 * onto another surface on many frames in a row, and the median would follow.
 * But when CTL_TIP_HISTORY walks in a row were not taken and they all end
 * within gate_px of their median (a leaking walk scatters; these agree),
 * the carried tip is what went astray (a thin tool turning about points
 * bunched near its base, whose similarity does not see the turn: tuning
 * seed 6 of the tool change, the walk ended on the true tip for 30 frames
 * while the carried tip was 65 px off): the offset in use becomes the
 * walks' median at once; unless (t->gate_mm set) they agree in depth too
 * and their median is within t->gate_mm of pred's depth: a turn moves the
 * tip across the image about the points, but walks that agree at another
 * depth stopped on, or ran onto, another surface. */
void ctl_tip_place_gated(ctl_tip *t, const mv_image_u16 *depth, const float *u, const float *v, int n,
                         const double S_points[3], const double pred[3], double gate_px, double S[3]);

/* While held (t->held): S = S_points + the offset the hold set for this
 * frame + a correction by the walks (t->corr): this frame's walk, when it
 * ends within gate_px of the corrected tip (and t->gate_mm in depth, when
 * set), gives its difference from the held tip, else the correction in use
 * does, and the correction is the median of the last CTL_TIP_HISTORY of
 * them. The hold's offset is not changed: a held offset drifts as the
 * points slide on the part, and the walk finds the part's end again on
 * every frame. No walk that left the gate takes over. Not held: as
 * ctl_tip_place. */
void ctl_tip_place_held(ctl_tip *t, const mv_image_u16 *depth, const float *u, const float *v, int n,
                        const double S_points[3], double gate_px, double S[3]);

/* The correction taken into the offset (and zeroed), where a hold ends or
 * begins: S* does not move. */
void ctl_tip_fold_correction(ctl_tip *t);

#endif
