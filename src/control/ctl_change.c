#include "control/ctl_change.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

ctl_change_params ctl_change_params_default(void)
{
    /* window, collapse, stay: first guesses, not tuned (four 0.2 s moves at
     * the 0.3 rad/s cap move a tool 40-60 px; a live set on the table moves
     * under 1 px). min_pred and jump: the first guesses' 8 px, in motion
     * scales (4.8-8.4 px on tuning seeds 1-10): 1. jump_rel 0.4 (a ratio of
     * the offset's length): on the tuning seeds' records the tip jumps that
     * were the change lengthened the offset by 0.49-0.74 of it, the false
     * ones (the walk on the thin pencil shortening) moved it by 0.26-0.48.
     * leap 7: between the largest ordinary frame (5.7 scales) and the
     * smallest swap (8.1), ctl_change.h. */
    return (ctl_change_params){.window = 4,
                               .collapse = 0.25,
                               .min_pred = 1.0,
                               .jump = 1.0,
                               .jump_rel = 0.4,
                               .stay = 3,
                               .holdoff = 0,
                               .leap = 7.0,
                               .collapse_abs = 1,
                               .slide = 1,
                               .confirm = 1,
                               .leap_unexplained = 4.0,
                               .unexplained_rel = 2.0};
}

void ctl_change_init(ctl_change *c, const ctl_change_params *p)
{
    memset(c, 0, sizeof *c);
    c->p = *p;
    c->scale_px = 1.0;
    c->ref_len = -1.0;
    /* Read once here, never per step; the file is left to the exit to close
     * (one monitor per run). */
    const char *rec = getenv("MV_CHANGE_RECORD");
    c->record = rec && *rec ? fopen(rec, "w") : NULL;
    if (c->p.window < 1)
        c->p.window = 1;
    if (c->p.window > CTL_CHANGE_MAX_WINDOW)
        c->p.window = CTL_CHANGE_MAX_WINDOW;
    if (c->p.stay < 1)
        c->p.stay = 1;
    if (2 * c->p.stay > CTL_CHANGE_MAX_WINDOW)
        c->p.stay = CTL_CHANGE_MAX_WINDOW / 2;
    if (c->p.holdoff < 0)
        c->p.holdoff = 0;
}

void ctl_change_reset(ctl_change *c)
{
    c->n = c->next = c->n_off = c->next_off = 0;
    c->since_reset = c->latched = 0;
    c->ref_len = -1.0;
    c->resid[0] = c->resid[1] = 0.0;
    c->unknown = 0;
    if (c->record)
        fprintf(c->record, "reset,%.6g\n", c->scale_px);
}

void ctl_change_set_scale(ctl_change *c, double motion_px)
{
    if (c && isfinite(motion_px) && motion_px > 0)
        c->scale_px = motion_px;
}

int ctl_change_frame(ctl_change *c, double moved_px) { return ctl_change_frame_motion(c, moved_px, NAN, NULL, NULL); }

int ctl_change_frame_points(ctl_change *c, double moved_px, double points_px)
{
    return ctl_change_frame_motion(c, moved_px, points_px, NULL, NULL);
}

int ctl_change_frame_motion(ctl_change *c, double moved_px, double points_px, const double points_d[2],
                            const double pred_d[2])
{
    const int known = points_d && pred_d && isfinite(points_d[0]) && isfinite(points_d[1]) && isfinite(pred_d[0]) &&
                      isfinite(pred_d[1]);
    /* how far the points landed from where J A put them */
    const double r[2] = {known ? points_d[0] - pred_d[0] : 0.0, known ? points_d[1] - pred_d[1] : 0.0};
    if (known) {
        c->resid[0] += r[0];
        c->resid[1] += r[1];
    } else {
        c->unknown++;
    }
    const double bound = c->p.leap * c->scale_px;
    /* the unexplained leap: the points themselves carried away from where
     * the action should have put them (a ratio of motion scales, ctl_change.h) */
    const double ub = c->p.leap_unexplained * c->scale_px;
    const double miss = hypot(r[0], r[1]);
    const int unexplained = known && c->p.leap_unexplained > 0 && hypot(points_d[0], points_d[1]) > ub &&
                            miss > ub && miss > c->p.unexplained_rel * hypot(pred_d[0], pred_d[1]);
    const int leap =
        (c->p.leap > 0 && isfinite(moved_px) && moved_px > bound && !(points_px <= bound)) || unexplained;
    const int quiet = c->latched || c->since_reset < c->p.holdoff;
    if (c->record) {
        /* frame,moved,reported,points[,points_du,points_dv,pred_du,pred_dv when known] */
        fprintf(c->record, "frame,%.6g,%d,%.6g", moved_px, leap && !quiet ? CTL_CHANGE_LEAP : 0, points_px);
        if (known)
            fprintf(c->record, ",%.6g,%.6g,%.6g,%.6g", points_d[0], points_d[1], pred_d[0], pred_d[1]);
        fputc('\n', c->record);
    }
    if (quiet || !leap)
        return CTL_CHANGE_NONE;
    c->latched = 1;
    return CTL_CHANGE_LEAP;
}

const char *ctl_change_str(int why)
{
    switch (why) {
    case CTL_CHANGE_COLLAPSE: return "responsiveness collapsed";
    case CTL_CHANGE_TIP_JUMP: return "tip offset jumped";
    case CTL_CHANGE_LEAP: return "S* jumped";
    default: return "none";
    }
}

void ctl_change_unlatch(ctl_change *c)
{
    c->latched = 0;
    c->n = c->next = 0;
}

int ctl_change_collapse_confirmed(const ctl_change *c, double moved_px, int probes)
{
    if (probes < 1)
        return 1;
    return !(moved_px >= c->p.collapse * probes * c->scale_px);
}

double ctl_change_tip_bound(const ctl_change *c, double off_len)
{
    return fmax(c->p.jump * c->scale_px, c->p.jump_rel * fmax(off_len, c->ref_len));
}

int ctl_change_same_tip(const ctl_change *c, const double S_then[3], const double S_now[3], double off_len,
                        double gate_mm)
{
    if (!(hypot(S_now[0] - S_then[0], S_now[1] - S_then[1]) <= ctl_change_tip_bound(c, off_len)))
        return 0;
    return !(gate_mm > 0 && S_now[2] > 0 && S_then[2] > 0 && fabs(S_now[2] - S_then[2]) > gate_mm);
}

/* The ring index of the offset k steps back (0: the newest). */
static int off_index(const ctl_change *c, int k)
{
    return (c->next_off - 1 - k + 2 * CTL_CHANGE_MAX_WINDOW) % CTL_CHANGE_MAX_WINDOW;
}

/* The offset k steps back (0: the newest). */
static const double *off_back(const ctl_change *c, int k) { return c->off[off_index(c, k)]; }

static int judge(ctl_change *c, double pred_px, double obs_px, int tip_on, const double off[2]);
static const double *off_back(const ctl_change *c, int k);

int ctl_change_step(ctl_change *c, double pred_px, double obs_px, int tip_on, const double off[2])
{
    c->since_reset++;
    const int why = judge(c, pred_px, obs_px, tip_on, off);
    const int quiet = c->latched || c->since_reset <= c->p.holdoff;
    if (c->record) /* pred, obs, tip_on, off_u, off_v, what was reported; a reset is a line "reset" */
        fprintf(c->record, "%.6g,%.6g,%d,%.6g,%.6g,%d\n", pred_px, obs_px, tip_on && off ? 1 : 0,
                tip_on && off ? off[0] : 0.0, tip_on && off ? off[1] : 0.0, quiet ? 0 : why);
    if (quiet)
        return CTL_CHANGE_NONE;
    if (why != CTL_CHANGE_NONE)
        c->latched = 1;
    return why;
}

/* The two signs on the history, with this move added. */
static int judge(ctl_change *c, double pred_px, double obs_px, int tip_on, const double off[2])
{
    const int W = c->p.window;
    c->pred[c->next] = isfinite(pred_px) ? pred_px : 0.0;
    c->obs[c->next] = isfinite(obs_px) ? obs_px : 0.0;
    c->next = (c->next + 1) % W;
    if (c->n < W)
        c->n++;
    if (c->n == W) {
        double sp = 0, so = 0;
        for (int i = 0; i < W; i++) {
            sp += c->pred[i];
            so += c->obs[i];
        }
        /* and the points moved less than that fraction of a motion scale a
         * move: a set left on the static scene moves by the tracker's noise
         * whatever the Jacobian says, while one the Jacobian over-predicts
         * (it learnt an S* leap of the tip's walk as motion) still moves */
        if (sp >= c->p.min_pred * c->scale_px && so < c->p.collapse * sp &&
            !(c->p.collapse_abs && so >= c->p.collapse * W * c->scale_px))
            return CTL_CHANGE_COLLAPSE;
    }
    if (!tip_on || !off) {
        c->n_off = c->next_off = 0;
        return CTL_CHANGE_NONE;
    }
    if (c->n_off == 0 && c->ref_len < 0)
        c->ref_len = hypot(off[0], off[1]);
    c->off[c->next_off][0] = off[0];
    c->off[c->next_off][1] = off[1];
    c->off_resid[c->next_off][0] = c->resid[0];
    c->off_resid[c->next_off][1] = c->resid[1];
    c->off_unknown[c->next_off] = c->unknown;
    c->next_off = (c->next_off + 1) % CTL_CHANGE_MAX_WINDOW;
    if (c->n_off < CTL_CHANGE_MAX_WINDOW)
        c->n_off++;
    const int S = c->p.stay;
    if (c->n_off < 2 * S)
        return CTL_CHANGE_NONE;
    /* before: the offset S steps back, before the S newest, agreeing with
     * the S - 1 before it (it had stayed too: a return from a glitch of
     * fewer than S steps is no jump); the jump must be away from it on all
     * S newest, which agree with each other */
    const double *before = off_back(c, S), *now = off_back(c, 0);
    /* the length the fraction is of: the offset's before the jump, or the
     * first one judged since the reset (the tool as recognised) if longer */
    const double bound = ctl_change_tip_bound(c, hypot(before[0], before[1]));
    for (int k = S + 1; k < 2 * S; k++) {
        const double *e = off_back(c, k);
        if (hypot(e[0] - before[0], e[1] - before[1]) > bound)
            return CTL_CHANGE_NONE;
    }
    for (int k = 0; k < S; k++) {
        const double *o = off_back(c, k);
        if (hypot(o[0] - before[0], o[1] - before[1]) <= bound || hypot(o[0] - now[0], o[1] - now[1]) > bound)
            return CTL_CHANGE_NONE;
    }
    /* The slide sign: from `before` to `now` the points' S* left the arm's
     * predicted motion by r_p (u, v px, summed over every frame between,
     * probes too), and the walked tip (S* plus the offset) by r_p plus the
     * offset's jump. A new tool leaves the points moving with the arm and
     * puts its tip elsewhere: |r_tip| > |r_p|. Points that slid back along
     * the tool leave the tip the walk finds moving with the arm: |r_tip| <=
     * |r_p|, and the jump is theirs, not the tool's. Both residuals carry the
     * same error of the Jacobian, so the comparison needs no bound of its
     * own (a ratio of two lengths in the same image). Judged only when every
     * frame between was known. */
    const int kb = off_index(c, S), kn = off_index(c, 0);
    if (c->p.slide && c->off_unknown[kb] == c->off_unknown[kn]) {
        const double rp_u = c->off_resid[kn][0] - c->off_resid[kb][0];
        const double rp_v = c->off_resid[kn][1] - c->off_resid[kb][1];
        const double rt_u = rp_u + now[0] - before[0], rt_v = rp_v + now[1] - before[1];
        if (hypot(rt_u, rt_v) <= hypot(rp_u, rp_v))
            return CTL_CHANGE_NONE;
    }
    return CTL_CHANGE_TIP_JUMP;
}
