#include "control/ctl_tip.h"

#include <math.h>
#include <string.h>

#include "common/mv_median.h"

/* The live walk's radius: 1.5 times the tip's distance from the points at
 * the seed plus this, at least twice this: close enough around a bare
 * gripper's fingertips that the wrist's far side stays out. Pixels on the
 * shipped cell's motion scale: ctl_tip_set_walk scales it as recognition
 * scales its walk's lengths. */
#define TIP_RADIUS_MARGIN_PX 10.0

mv_status ctl_tip_init(ctl_tip *t, const tip_params *p, int width, int height)
{
    memset(t, 0, sizeof *t);
    if (!p)
        return MV_FAIL(MV_ERR_ARG, "need the walk's parameters");
    /* The queue holds a walk as long as recognition's may be (half the
     * larger image side: its scaled radius's cap), so that the live walk
     * can take recognition's lengths (ctl_tip_set_walk). */
    tip_params q = *p;
    const double half_side = 0.5 * (width > height ? width : height);
    if (q.radius_px < half_side && half_side <= 1000)
        q.radius_px = half_side;
    t->walk = *p;
    t->max_radius_px = q.radius_px;
    t->margin_px = TIP_RADIUS_MARGIN_PX;
    return tip_init(&t->finder, &q, width, height);
}

void ctl_tip_set_walk(ctl_tip *t, const tip_params *walk, double scale)
{
    t->walk = *walk;
    if (t->walk.radius_px > t->max_radius_px)
        t->walk.radius_px = t->max_radius_px;
    if (t->walk.min_radius_px < 1)
        t->walk.min_radius_px = 1;
    t->margin_px = TIP_RADIUS_MARGIN_PX * (scale > 0 ? scale : 1.0);
}

/* The walk along dir within radius_px: the tip's position, and for its
 * depth the walk's axis depth (tip_info.axis_mm: the part's side outline,
 * as deep as its axis, where recognition's MRCP takes its depth too) rather
 * than its front (measured on tuning draw 2, a wrench at 1280x720: the
 * front sat 14-16 mm before the true end-effector at every goal's end). */
static mv_status walk_tip(ctl_tip *t, const mv_image_u16 *depth, const float *u, const float *v, int n,
                          const double *dir, double radius_px, double tip[3])
{
    tip_params p = t->walk;
    if (radius_px > 0 && radius_px < p.radius_px)
        p.radius_px = radius_px;
    tip_info info;
    mv_status s = tip_find_info(&t->finder, depth, u, v, n, dir, &p, tip, &info);
    if (s == MV_OK && t->rim_grow && info.at_rim && !info.leaked) {
        /* Recognition's walk on past its disc's rim (recog_params.tip_rim_grow,
         * mrcp_tip.c walk_to_tip_rim), live: the same walk seeded at its end
         * alone, in a disc of the same radius around it, along the direction
         * its extreme was taken; kept when its own extreme is off its rim (it
         * saw the part's end), it did not leak, and it ends more than the
         * tip band farther along that direction. Without it a live walk
         * from points 1.3-1.5 radii from recognition's MRCP (the real
         * pencil's top K on the wrist, tuning seeds 2, 8, 9) stops on its
         * rim every frame, and S* is that rim plus the anchor's difference,
         * which does not turn or stretch with the pencil. */
        const float su[1] = {(float)tip[0]}, sv[1] = {(float)tip[1]};
        const double d0[2] = {info.dir[0], info.dir[1]};
        double tip2[3];
        tip_info info2;
        if (tip_find_info(&t->finder, depth, su, sv, 1, d0, &p, tip2, &info2) == MV_OK && !info2.at_rim &&
            !info2.leaked && (tip2[0] - tip[0]) * d0[0] + (tip2[1] - tip[1]) * d0[1] > p.band_px) {
            memcpy(tip, tip2, sizeof tip2);
            info = info2;
            t->rim_walks++;
        }
    }
    if (s == MV_OK && info.axis_mm > 0)
        tip[2] = info.axis_mm;
    if (s == MV_OK)
        for (int k = 0; k < 3; k++)
            tip[k] += t->bias[k];
    return s;
}

void ctl_tip_anchor(ctl_tip *t, const double anchor[3], const double S_points[3], double S[3])
{
    if (!t->on || !anchor || !(anchor[2] > 0))
        return;
    /* A seed walk that ended at another depth than the anchor ran onto
     * another surface (the table behind a thin tool; tuning draw 39, after a
     * recognition again: 600 mm behind it, and every later walk was moved
     * 600 mm forward by the difference): no difference is carried from it,
     * and the gate (ctl_tip_place_gated, t->gate_mm) keeps such walks out. */
    const int same_surface = !(t->gate_mm > 0) || !(S[2] > 0) || fabs(S[2] - anchor[2]) <= t->gate_mm;
    for (int k = 0; k < 3; k++) {
        t->bias[k] = same_surface ? anchor[k] - S[k] : 0.0;
        t->offset[k] = t->hist[0][k] = t->walked[k] = t->walked_hist[0][k] = anchor[k] - S_points[k];
        S[k] = anchor[k];
    }
}

void ctl_tip_destroy(ctl_tip *t)
{
    if (t)
        tip_destroy(&t->finder);
}

void ctl_tip_seed(ctl_tip *t, const mv_image_u16 *depth, const float *u, const float *v, int n, const double *dir,
                  const double S_points[3], double S[3])
{
    t->on = t->held = 0;
    t->bias[0] = t->bias[1] = t->bias[2] = 0.0;
    t->n_hist = t->next_hist = 0;
    t->rejected = t->run_rejected = t->recovered = 0;
    t->corr[0] = t->corr[1] = t->corr[2] = 0.0;
    t->n_corr = t->next_corr = 0;
    if (!dir || !(hypot(dir[0], dir[1]) > 0))
        return;
    double tip[3];
    if (walk_tip(t, depth, u, v, n, dir, 0, tip) != MV_OK)
        return;
    for (int k = 0; k < 3; k++)
        t->offset[k] = t->hist[0][k] = t->walked[k] = t->walked_hist[0][k] = tip[k] - S_points[k];
    t->n_hist = t->next_hist = t->n_walked = t->next_walked = 1;
    t->radius_px = fmin(fmax(1.5 * hypot(t->offset[0], t->offset[1]) + t->margin_px, 2 * t->margin_px),
                        t->walk.radius_px);
    memcpy(S, tip, sizeof tip);
    t->on = 1;
}

/* off: tip - S_points joins the ring hist (n, next), and med becomes the
 * ring's per-axis median. */
static void push_median(double hist[][3], int *n, int *next, const double tip[3], const double S_points[3],
                        double med[3])
{
    for (int k = 0; k < 3; k++)
        hist[*next][k] = tip[k] - S_points[k];
    *next = (*next + 1) % CTL_TIP_HISTORY;
    if (*n < CTL_TIP_HISTORY)
        (*n)++;
    for (int k = 0; k < 3; k++) {
        double x[CTL_TIP_HISTORY];
        for (int j = 0; j < *n; j++)
            x[j] = hist[j][k];
        med[k] = mv_median_sort(x, *n);
    }
}

/* 1 when the last CTL_TIP_HISTORY walks (offsets) all end within gate_px
 * of their median (t->walked) in the image, and within t->gate_mm of it in
 * depth (when set and read). */
static int walks_agree(const ctl_tip *t, double gate_px)
{
    if (t->n_walked < CTL_TIP_HISTORY)
        return 0;
    for (int j = 0; j < CTL_TIP_HISTORY; j++) {
        if (hypot(t->walked_hist[j][0] - t->walked[0], t->walked_hist[j][1] - t->walked[1]) > gate_px)
            return 0;
        if (t->gate_mm > 0 && fabs(t->walked_hist[j][2] - t->walked[2]) > t->gate_mm)
            return 0;
    }
    return 1;
}

/* 1 when the walk's end (tip) is off the carried tip (pred) by more than
 * gate_px in the image or, with t->gate_mm set and both depths read, by
 * more than that in depth: a walk that ran onto the table behind, or
 * stopped on the hand before a held tool, ends at another depth even where
 * the image puts it near the carried tip (tuning draws 29 and 39). */
static int off_pred(const ctl_tip *t, const double tip[3], const double pred[3], double gate_px)
{
    if (hypot(tip[0] - pred[0], tip[1] - pred[1]) > gate_px)
        return 1;
    return t->gate_mm > 0 && tip[2] > 0 && pred[2] > 0 && fabs(tip[2] - pred[2]) > t->gate_mm;
}

/* The walk on this frame's depth along the offset in use: its tip less
 * S_points joins the history, and the offset in use becomes the history's
 * median. Nothing changes when there is no tip. The walk as it ended also
 * joins the ungated history (t->walked). */
static void walk_offset(ctl_tip *t, const mv_image_u16 *depth, const float *u, const float *v, int n,
                        const double S_points[3], const double *pred, double gate_px)
{
    double tip[3];
    if (n == 0 || walk_tip(t, depth, u, v, n, t->offset, t->radius_px, tip) != MV_OK) {
        if (!pred)
            return;
        memcpy(tip, pred, sizeof tip);
    } else {
        push_median(t->walked_hist, &t->n_walked, &t->next_walked, tip, S_points, t->walked);
        if (pred && off_pred(t, tip, pred, gate_px)) {
            t->rejected++;
            /* The walks' median as a tip, against the carried one in depth:
             * a turn the carry misses moves the tip across the image, while
             * the carried depth follows the points' own readings; walks that
             * agree at another depth have all stopped on, or run onto,
             * another surface (tuning draw 29: five walks in a row on the
             * hand, 110 mm before the held wrench's end). */
            const int same_depth = !(t->gate_mm > 0) || !(pred[2] > 0) ||
                                   fabs(S_points[2] + t->walked[2] - pred[2]) <= t->gate_mm;
            if (++t->run_rejected >= CTL_TIP_HISTORY && same_depth && walks_agree(t, gate_px)) {
                /* The walks agree with each other, not with the carried tip:
                 * the carry is what went astray. The offset in use becomes
                 * theirs at once. */
                for (int j = 0; j < CTL_TIP_HISTORY; j++)
                    memcpy(t->hist[j], t->walked, sizeof t->walked);
                t->n_hist = CTL_TIP_HISTORY;
                memcpy(t->offset, t->walked, sizeof t->walked);
                t->run_rejected = 0;
                t->recovered++;
                return;
            }
            memcpy(tip, pred, sizeof tip); /* the walk ran elsewhere: the carried tip instead */
        } else {
            t->run_rejected = 0;
        }
    }
    push_median(t->hist, &t->n_hist, &t->next_hist, tip, S_points, t->offset);
}

/* The held tip (t->held: S_points + the offset the hold set for this
 * frame) corrected by the walks: a walk that ends within gate_px (and
 * t->gate_mm) of the corrected tip gives its difference from the held tip,
 * else the correction in use does, and the correction becomes the median of
 * the last CTL_TIP_HISTORY. The hold itself is left as it is: the
 * correction follows a hold that drifts slowly as its points slide (a walk
 * finds the part's end again on every frame), not one that jumps past the
 * gate, and no walks that left the tip take over (on real/default tuning
 * seed 4 the walks ran onto the wrist, 30-40 px off, for 20 frames). */
static void walk_held(ctl_tip *t, const mv_image_u16 *depth, const float *u, const float *v, int n,
                      const double S_points[3], double gate_px)
{
    double held[3], pred[3], tip[3];
    for (int k = 0; k < 3; k++) {
        held[k] = S_points[k] + t->offset[k];
        pred[k] = held[k] + t->corr[k];
    }
    if (n > 0 && walk_tip(t, depth, u, v, n, t->offset, t->radius_px, tip) == MV_OK) {
        push_median(t->walked_hist, &t->n_walked, &t->next_walked, tip, S_points, t->walked);
        if (!off_pred(t, tip, pred, gate_px)) {
            push_median(t->corr_hist, &t->n_corr, &t->next_corr, tip, held, t->corr);
            t->held_walks++;
            return;
        }
        t->rejected++;
    }
    push_median(t->corr_hist, &t->n_corr, &t->next_corr, pred, held, t->corr);
}

void ctl_tip_place_held(ctl_tip *t, const mv_image_u16 *depth, const float *u, const float *v, int n,
                        const double S_points[3], double gate_px, double S[3])
{
    memcpy(S, S_points, 3 * sizeof *S);
    if (!t->on)
        return;
    if (t->held)
        walk_held(t, depth, u, v, n, S_points, gate_px);
    else
        walk_offset(t, depth, u, v, n, S_points, NULL, gate_px);
    for (int k = 0; k < 3; k++)
        S[k] = S_points[k] + t->offset[k] + (t->held ? t->corr[k] : 0.0);
}

void ctl_tip_fold_correction(ctl_tip *t)
{
    for (int k = 0; k < 3; k++) {
        t->offset[k] += t->corr[k];
        t->corr[k] = 0.0;
    }
    t->n_corr = t->next_corr = 0;
}

void ctl_tip_place(ctl_tip *t, const mv_image_u16 *depth, const float *u, const float *v, int n,
                   const double S_points[3], double S[3])
{
    memcpy(S, S_points, 3 * sizeof *S);
    if (!t->on)
        return;
    if (!t->held)
        walk_offset(t, depth, u, v, n, S_points, NULL, 0);
    for (int k = 0; k < 3; k++)
        S[k] = S_points[k] + t->offset[k];
}

void ctl_tip_place_gated(ctl_tip *t, const mv_image_u16 *depth, const float *u, const float *v, int n,
                         const double S_points[3], const double pred[3], double gate_px, double S[3])
{
    memcpy(S, S_points, 3 * sizeof *S);
    if (!t->on)
        return;
    if (!t->held)
        walk_offset(t, depth, u, v, n, S_points, pred, gate_px);
    for (int k = 0; k < 3; k++)
        S[k] = S_points[k] + t->offset[k];
}
