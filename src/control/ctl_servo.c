#include "control/ctl_servo.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "recog/mrcp.h"

struct ctl_servo {
    ctl_servo_params p;
    servo core;
    int dof;
    int trace;
    ctl_live *live;       /* MAVRIC's source */
    ctl_measure_fn fn;    /* the other source (Oracle VS), when set */
    void *fn_ctx;
    double fn_S[3];       /* its last measurement */
    int fn_points;
    int point_kind, point_link; /* what S* is, for the reports */
    double offset[3];     /* added to the live S* (ctl_servo_set_offset); zero after a seed */
    ctl_change change;    /* detect_change's monitor */
    double last_action[MV_MAX_DOF]; /* the last action executed toward the goal (ctl_goal_result) */
    double S_held[3];     /* S* before the last action (the frame a loss's points are held from) */
    double pts_mean[2];   /* the live points' mean on the last frame watched, and their number (watch_change) */
    int pts_n;            /* 0: none known */
    double pts_S[3];      /* the live points' S* (ctl_live_points_S) on the last frame watched (watch_change) */
    int pts_S_ok;         /* 0: not known */
    int confirm_left;     /* a collapse being confirmed: probes still to see (0: none) */
    int confirm_probes;   /* and how many were sent */
    double confirm_px;    /* how far S* moved over those seen, u, v px */
    /* The last recognition (ctl_servo_set_scene): its top K at frame 0 and
     * at its last frame, and its MRCP on each, for ctl_servo_seed's anchor. */
    int rec_n0, rec_n1;
    float rec_u0[RECOG_MAX_TOP_K], rec_v0[RECOG_MAX_TOP_K], rec_u1[RECOG_MAX_TOP_K], rec_v1[RECOG_MAX_TOP_K];
    double rec_S0[3], rec_S1[3];
    /* The first recognition's top K at its frame 0 and its MRCP there: the
     * start pose's frame, which every goal after a reset seeds on again
     * (ctl_task_restart_at_first_frame) also after later recognitions. */
    int scenes, first_n;
    float first_u[RECOG_MAX_TOP_K], first_v[RECOG_MAX_TOP_K];
    double first_S[3];
};

ctl_servo_params ctl_servo_params_default(void)
{
    ctl_servo_params p;
    memset(&p, 0, sizeof p);
    recog_params rp = recog_params_default();
    p.live.lk = ctl_live_lk(&rp);
    p.live.tip = rp.tip;
    p.servo = servo_params_default();
    /* Tuned on the simulator (tools/eval-reach.sh): 0.5 halves the error per
     * step when J is right and still converges when J is off by up to a
     * factor of four, where the core's first guess 0.4 spent more of the
     * 150-step budget. */
    p.servo.eta = 0.5;
    /* eps e_i held for step_s: 0.3 rad/s x 0.2 s = 0.06 rad, a 10-20 px
     * response, well above the actuation noise (0.02 rad/s additive would be
     * 40% of the core's default 0.05 rad/s probe, and J0 would be noise). */
    p.servo.probe_eps = 0.3;
    /* Depth in mm weighs as px: at the cell's 0.6-0.7 m a millimetre across
     * the view is about one pixel, so the 5 px radius is a ball in the
     * RGB-D view (a nominal scale, not a calibration). */
    p.servo.weight[2] = 1.0;
    p.m = 3;
    p.step_s = 0.2;
    p.min_points = 3;
    /* Every joint at most 0.3 rad/s (the probe's size): one 0.2 s step then
     * moves the image ~10-15 px, which the live tracker follows on thin parts
     * (fingers) as well. Measured over 10 seeds x 9 goals against 0.5 rad/s:
     * no-tool 12.95 -> 3.64 cm (ETR 0.51 -> 0.78), pencil ETR 0.93 -> 0.99,
     * marker 2.68 -> 2.73 cm, pliers 3.85 -> 4.12 cm. */
    p.vel_cap_rad_s = 0.3;
    p.scene_tol = 1;
    p.rebase_recovery = 0;
    p.change = ctl_change_params_default();
    return p;
}

const char *ctl_end_str(ctl_end e)
{
    switch (e) {
    case CTL_END_CONVERGED: return "converged";
    case CTL_END_GAVE_UP: return "gave up";
    case CTL_END_LOST: return "tracking lost";
    case CTL_END_FAULT: return "fault";
    case CTL_END_ERROR: return "servo error";
    case CTL_END_CHANGED: return "end-effector changed";
    }
    return "?";
}

void ctl_servo_destroy(ctl_servo *sr)
{
    if (!sr)
        return;
    ctl_live_destroy(sr->live);
    free(sr);
}

mv_status ctl_servo_create(const ctl_servo_params *p, const ctl_cell *cell, ctl_servo **out)
{
    if (!p || !cell || !out || !cell->robot)
        return MV_FAIL(MV_ERR_ARG, "need parameters, an open cell and an output");
    if (p->m < 2 || p->m > 3 || !(p->step_s > 0) || p->min_points < 1 || p->min_points > RECOG_MAX_TOP_K)
        return MV_FAIL(MV_ERR_ARG, "m %d must be 2 or 3, step_s %g > 0, min_points %d in 1..%d", p->m, p->step_s,
                       p->min_points, RECOG_MAX_TOP_K);
    *out = NULL;
    ctl_servo *sr = calloc(1, sizeof *sr);
    if (!sr)
        return MV_FAIL(MV_ERR_NOMEM, "no memory for the servo loop");
    sr->p = *p;
    sr->dof = cell->dof;
    sr->point_link = -1;
    ctl_change_init(&sr->change, &p->change);
    /* Read once here, never per step. */
    sr->trace = p->trace || getenv("MV_SERVO_TRACE") != NULL;
    servo_params sp = p->servo;
    for (int i = 0; i < cell->dof; i++) {
        double lim = robot_vel_limit(cell->robot, i);
        if (p->vel_cap_rad_s > 0 && (lim <= 0 || p->vel_cap_rad_s < lim))
            lim = p->vel_cap_rad_s;
        sp.max_action[i] = lim;
    }
    sr->p.servo = sp;
    mv_status s = servo_init(&sr->core, &sp, p->m, cell->dof);
    if (s == MV_OK)
        s = ctl_live_create(&p->live, cell->width, cell->height, &sr->live);
    if (s != MV_OK) {
        ctl_servo_destroy(sr);
        return s;
    }
    *out = sr;
    return MV_OK;
}

const ctl_servo_params *ctl_servo_get_params(const ctl_servo *sr) { return &sr->p; }
servo *ctl_servo_core(ctl_servo *sr) { return &sr->core; }

/* 1 when (u, v) are exactly the n points (a, b) of m. */
static int same_points(const float *u, const float *v, int n, const float *a, const float *b, int m)
{
    if (n != m || n < 1 || !u || !v)
        return 0;
    for (int i = 0; i < n; i++)
        if (u[i] != a[i] || v[i] != b[i])
            return 0;
    return 1;
}

mv_status ctl_servo_seed(ctl_servo *sr, const ctl_cell *cell, const float *u, const float *v, int n,
                         const double *tip_dir)
{
    if (!sr || !cell)
        return MV_FAIL(MV_ERR_ARG, "need a servo loop and a cell");
    sr->fn = NULL;
    sr->offset[0] = sr->offset[1] = sr->offset[2] = 0.0;
    sr->pts_n = sr->pts_S_ok = 0;
    sr->confirm_left = 0;
    ctl_change_reset(&sr->change);
    /* The points of the last recognition on its frame 0 or its last frame:
     * S* starts on the MRCP it found there (the live walk from the same
     * points may end elsewhere: tuning draw 6, 18 px from it at 1280x720). */
    const double *anchor = same_points(u, v, n, sr->rec_u0, sr->rec_v0, sr->rec_n0)   ? sr->rec_S0
                           : same_points(u, v, n, sr->rec_u1, sr->rec_v1, sr->rec_n1) ? sr->rec_S1
                           : same_points(u, v, n, sr->first_u, sr->first_v, sr->first_n) ? sr->first_S
                                                                                          : NULL;
    ctl_live_anchor_next_seed(sr->live, tip_dir ? anchor : NULL);
    mv_status s = ctl_live_seed(sr->live, cell->grey, cell->depth_mm, u, v, n, tip_dir);
    if (s != MV_OK)
        return s;
    servo_restart(&sr->core);
    return MV_OK;
}

/* The live set was seeded again on other points: the servo's offset, the
 * change monitor and the Jacobian's estimate start afresh. */
static void restart_on_new_points(ctl_servo *sr)
{
    sr->offset[0] = sr->offset[1] = sr->offset[2] = 0.0;
    sr->pts_n = sr->pts_S_ok = 0;
    sr->confirm_left = 0;
    ctl_change_reset(&sr->change);
    servo_restart(&sr->core);
}

mv_status ctl_servo_reseed_held(ctl_servo *sr, const ctl_cell *cell, double max_grey_rel, int *kept, int *held,
                                double S_then[3], double S_now[3])
{
    int n = 0, h = 0;
    if (kept)
        *kept = 0;
    if (held)
        *held = 0;
    if (!sr || !cell || sr->fn)
        return MV_FAIL(MV_ERR_ARG, "need a servo loop on the live points and a cell");
    if (S_then)
        memcpy(S_then, sr->S_held, sizeof sr->S_held);
    /* The tip's offset before the loss, for the jump's bound. */
    double off[3];
    const int tip = ctl_live_tip_walked(sr->live, off);
    mv_status s = ctl_live_reseed_held(sr->live, cell->grey, cell->depth_mm, sr->p.live.lk.depth_gate_mm,
                                       max_grey_rel, sr->p.min_points, &n, &h);
    if (kept)
        *kept = n;
    if (held)
        *held = h;
    double S[3];
    ctl_servo_last(sr, S, NULL);
    if (S_now)
        memcpy(S_now, S, sizeof S);
    if (s != MV_OK)
        return s;
    /* The same end-effector, the arm back where it was: its tip is found
     * where it was. Points kept on the gripper, or on a new tool where it
     * looks like the old one, walk to another tip (ctl_change_same_tip: the
     * monitor's tip-jump bound, the depth within the live tracker's depth
     * gate, the test each point passed). Such a set stays seeded and the
     * caller recognises again. Judged before the seed's reset of the
     * monitor, which keeps the offset's first length. Tuning seed 10 of the
     * tool change: at the swap 4 of 13 held points looked as they did, their
     * tip 10.0 px from S*, and the change showed 36 actions later; now 1
     * (seed 3's 5 of 13, 7.2 px, pass: noticed 6 actions later). */
    const int same = !tip || ctl_change_same_tip(&sr->change, sr->S_held, S, hypot(off[0], off[1]),
                                                 sr->p.live.lk.depth_gate_mm);
    restart_on_new_points(sr);
    if (!same)
        return MV_ERR_STATE;
    return MV_OK;
}

mv_status ctl_servo_seed_tracked(ctl_servo *sr, const ctl_cell *cell, const uint8_t *ref_grey,
                                 const uint16_t *ref_depth, const float *u0, const float *v0, int n,
                                 const double *tip_dir, double fb_max_px, int *kept)
{
    int k = 0;
    if (kept)
        *kept = 0;
    if (!sr || !cell || sr->fn)
        return MV_FAIL(MV_ERR_ARG, "need a servo loop on the live points and a cell");
    mv_status s = ctl_live_seed_tracked(sr->live, ref_grey, ref_depth, u0, v0, n, cell->grey, cell->depth_mm, tip_dir,
                                        fb_max_px, sr->p.live.lk.depth_gate_mm > 0 ? sr->p.live.lk.depth_gate_mm
                                                                                   : CTL_SEED_TRACKED_DEPTH_MM,
                                        sr->p.min_points, &k);
    if (kept)
        *kept = k;
    if (s == MV_OK)
        restart_on_new_points(sr);
    return s;
}

int ctl_servo_points(const ctl_servo *sr, float *u, float *v, int max, double dir[2])
{
    if (dir)
        dir[0] = dir[1] = 0.0;
    return sr && !sr->fn ? ctl_live_points(sr->live, u, v, max, dir) : 0;
}

void ctl_servo_restart(ctl_servo *sr)
{
    if (sr)
        servo_restart(&sr->core);
}

void ctl_servo_set_source(ctl_servo *sr, ctl_measure_fn fn, void *ctx)
{
    sr->fn = fn;
    sr->fn_ctx = ctx;
    servo_restart(&sr->core);
}

mv_status ctl_servo_measure(ctl_servo *sr, const ctl_cell *cell, double S[3], int *n_points)
{
    if (!sr || !cell)
        return MV_FAIL(MV_ERR_ARG, "need a servo loop and a cell");
    mv_status s;
    if (sr->fn) {
        s = sr->fn(sr->fn_ctx, cell, sr->fn_S, &sr->fn_points);
    } else {
        if ((s = ctl_live_track(sr->live, cell->grey, cell->depth_mm)) != MV_OK)
            return s;
        int n;
        ctl_live_get(sr->live, NULL, &n);
        s = n >= sr->p.min_points ? MV_OK : MV_ERR_STATE;
    }
    ctl_servo_last(sr, S, n_points);
    return s;
}

int ctl_servo_point_alive(const ctl_servo *sr, int i)
{
    return sr && !sr->fn && ctl_live_alive(sr->live, i);
}

void ctl_servo_last(const ctl_servo *sr, double S[3], int *n_points)
{
    if (!sr->fn) {
        ctl_live_get(sr->live, S, n_points);
        if (S)
            for (int k = 0; k < 3; k++)
                S[k] += sr->offset[k];
        return;
    }
    if (S)
        memcpy(S, sr->fn_S, sizeof sr->fn_S);
    if (n_points)
        *n_points = sr->fn_points;
}

void ctl_servo_hold_tip(ctl_servo *sr, int hold)
{
    if (sr)
        ctl_live_hold_tip(sr->live, !hold                    ? CTL_LIVE_HOLD_OFF
                                    : sr->p.hold_rigid == 3 ? CTL_LIVE_HOLD_BODY_SHIFT
                                    : sr->p.hold_rigid == 2 ? CTL_LIVE_HOLD_BODY
                                    : sr->p.hold_rigid      ? CTL_LIVE_HOLD_RIGID
                                                            : CTL_LIVE_HOLD_IMAGE);
}

int ctl_servo_tip_hold_asked(const ctl_servo *sr)
{
    return sr && !sr->fn && ctl_live_hold_asked(sr->live) != CTL_LIVE_HOLD_OFF;
}

void ctl_servo_set_offset(ctl_servo *sr, const double offset[3])
{
    if (sr && offset)
        memcpy(sr->offset, offset, sizeof sr->offset);
}

void ctl_servo_set_tip_gap(ctl_servo *sr, int gap_px)
{
    if (sr)
        ctl_live_set_tip_gap(sr->live, gap_px);
}

void ctl_servo_set_scene(ctl_servo *sr, const recog_params *rp, const recog_result *res)
{
    if (!sr || !rp || !res)
        return;
    ctl_live_set_scene(sr->live, rp, res);
    sr->rec_n0 = sr->rec_n1 = 0;
    if (res->mrcp_source == RECOG_MRCP_TIP) {
        sr->rec_n0 = res->top_n < RECOG_MAX_TOP_K ? res->top_n : RECOG_MAX_TOP_K;
        for (int i = 0; i < sr->rec_n0; i++) {
            sr->rec_u0[i] = res->top[i].u0_px;
            sr->rec_v0[i] = res->top[i].v0_px;
        }
        sr->rec_n1 = mrcp_top_k(res, NULL, NULL, sr->rec_u1, sr->rec_v1, NULL);
        memcpy(sr->rec_S0, res->mrcp0, sizeof sr->rec_S0);
        memcpy(sr->rec_S1, res->mrcp, sizeof sr->rec_S1);
    }
    /* A goal after a reset seeds on the first recognition's frame-0 points
     * again: without its anchor the walk there took the latest
     * recognition's lengths and ended elsewhere at each goal (tuning draw
     * 25: 8 recognitions, the walks on the same frame and points ended up
     * to 30 px apart). */
    if (sr->scenes++ == 0) {
        sr->first_n = sr->rec_n0;
        memcpy(sr->first_u, sr->rec_u0, sizeof sr->first_u);
        memcpy(sr->first_v, sr->rec_v0, sizeof sr->first_v);
        memcpy(sr->first_S, sr->rec_S0, sizeof sr->first_S);
    }
    /* 3-D reaching: the convergence ball is tol_px in the image and
     * tol_px / weight[2] mm in depth on the cell the weights were set on;
     * on another camera a pixel is another length, so the image's part
     * scales with the motion scale recognition measured (as its walk's
     * lengths do) and the depth weight with it: the same ball in the world
     * (docs/scale.md). */
    const double k = rp->tip_motion_ref_px > 0 && res->motion_px > 0 ? res->motion_px / rp->tip_motion_ref_px : 1.0;
    if (sr->p.m == 3 && sr->p.scene_tol) {
        sr->core.p.tol_px = sr->p.servo.tol_px * k;
        sr->core.p.weight[2] = sr->p.servo.weight[2] * k;
    }
}

void ctl_servo_set_point(ctl_servo *sr, int kind, int link)
{
    if (sr) {
        sr->point_kind = kind;
        sr->point_link = link;
    }
}

int ctl_servo_reacquired(const ctl_servo *sr) { return sr ? ctl_live_reacquired(sr->live) : 0; }

void ctl_servo_set_change_scale(ctl_servo *sr, double motion_px)
{
    if (sr)
        ctl_change_set_scale(&sr->change, motion_px);
}

void ctl_servo_lose_point(ctl_servo *sr, int i)
{
    if (sr)
        ctl_live_lose_point(sr->live, i);
}

ctl_servo_record ctl_servo_record_of(const servo *c, int step, int goal_index, const double *G, const double *S,
                                     const double *S_prev, const double *action, double step_s, servo_verdict v,
                                     int n_points)
{
    return (ctl_servo_record){
        .step = step,
        .goal_index = goal_index,
        .m = c->m,
        .dof = c->d,
        .goal = G,
        .mrcp = S,
        .err_px = c->err_px,
        .moved_px = S_prev ? hypot(S[0] - S_prev[0], S[1] - S_prev[1]) : 0.0,
        .jacobian = c->jac.J,
        .vel_rad_s = action,
        .step_s = step_s,
        .verdict = (int)v,
        .reinits = c->reinits,
        .points_tracked = n_points,
        .point_kind = 0,
        .point_link = -1,
    };
}

static void report(const ctl_cell *cell, const ctl_servo *sr, int step, int goal_index, const double *G,
                   const double *S, const double *S_prev, const double *action, servo_verdict v)
{
    const servo *c = &sr->core;
    int n_points;
    ctl_servo_last(sr, NULL, &n_points);
    if (sr->trace) {
        fprintf(stderr, "trace g%d s%d v%d S %.1f %.1f %.1f G %.1f %.1f %.1f err %.2f a", goal_index, step, (int)v,
                S[0], S[1], S[2], G[0], G[1], c->m > 2 ? G[2] : 0, c->err_px);
        for (int j = 0; j < c->d; j++)
            fprintf(stderr, " %.3f", action[j]);
        fputc('\n', stderr);
    }
    if (!cell->sink.servo_step)
        return;
    ctl_servo_record r = ctl_servo_record_of(c, step, goal_index, G, S, S_prev, action, sr->p.step_s, v, n_points);
    r.point_kind = sr->point_kind;
    r.point_link = sr->point_link;
    cell->sink.servo_step(cell->sink.ctx, ctl_time_s(cell), &r);
}

/* The image motion (u, v px) the Jacobian in use predicts for `action`
 * (J A, its first two rows). Returns 0 when those rows are all zero: no
 * estimate yet. */
static int predicted_motion(const servo *c, const double *action, double *pu, double *pv)
{
    int any = 0;
    *pu = *pv = 0;
    for (int j = 0; j < c->d; j++) {
        *pu += c->jac.J[j] * action[j];
        *pv += c->jac.J[c->d + j] * action[j];
        any |= c->jac.J[j] != 0.0 || c->jac.J[c->d + j] != 0.0;
    }
    return any;
}

/* The live points' mean on the last frame (m, u v px); returns how many. */
static int points_mean(const ctl_servo *sr, double m[2])
{
    float u[CTL_LIVE_MAX_POINTS], v[CTL_LIVE_MAX_POINTS];
    const int n = ctl_live_points(sr->live, u, v, CTL_LIVE_MAX_POINTS, NULL);
    m[0] = m[1] = 0.0;
    for (int i = 0; i < n; i++) {
        m[0] += u[i] / n;
        m[1] += v[i] / n;
    }
    return n;
}

/* detect_change: after any action, how far S* moved in the image (a leap,
 * ctl_change_frame_points, with how far the points' own mean moved when
 * their number is the one before); after a control move also what it
 * should have moved the image (|J A| in u, v, with the J that chose it)
 * against what it did, and the tip's offset. */
static int watch_change(ctl_servo *sr, servo_verdict v, const double *action, const double *S, const double *S_prev)
{
    if (!sr->p.detect_change || sr->fn)
        return CTL_CHANGE_NONE;
    const double moved = hypot(S[0] - S_prev[0], S[1] - S_prev[1]);
    double m[2];
    const int n = points_mean(sr, m);
    const double pts = n > 0 && n == sr->pts_n ? hypot(m[0] - sr->pts_mean[0], m[1] - sr->pts_mean[1]) : NAN;
    memcpy(sr->pts_mean, m, sizeof m);
    sr->pts_n = n;
    /* The frame's motion as vectors, for the slide sign: the points' S*
     * (its carry keeps it continuous when members change) and J A */
    double pu, pv, Sp[3] = {NAN, NAN, NAN}, dp[2] = {NAN, NAN};
    const int have_pred = predicted_motion(&sr->core, action, &pu, &pv);
    const double pred[2] = {pu, pv};
    const int have_sp = ctl_live_points_S(sr->live, Sp);
    if (have_sp && sr->pts_S_ok) {
        dp[0] = Sp[0] - sr->pts_S[0];
        dp[1] = Sp[1] - sr->pts_S[1];
    }
    if (have_sp)
        memcpy(sr->pts_S, Sp, sizeof Sp);
    sr->pts_S_ok = have_sp;
    const int leap = ctl_change_frame_motion(&sr->change, moved, pts, dp, have_pred ? pred : NULL);
    if (sr->trace) {
        double w[3] = {0, 0, 0};
        const int tp = ctl_live_tip_walked(sr->live, w);
        fprintf(stderr, "chg-trace v%d S %.1f %.1f P %.1f %.1f n %d W %d %.1f %.1f %.0f pred %.1f %.1f\n", (int)v, S[0],
                S[1], Sp[0], Sp[1], n, tp, w[0], w[1], w[2], pu, pv);
    }
    if (leap != CTL_CHANGE_NONE || v != SERVO_MOVE)
        return leap;
    double off[3];
    const int tip = ctl_live_tip_walked(sr->live, off);
    return ctl_change_step(&sr->change, hypot(pu, pv), moved, tip, off);
}

/* The live search's guess for the frame after `action` (verdict v): a
 * probe moves one joint, unlike the step before it (the last probe moved
 * another), so its frame is searched with no guess; a control move keeps
 * the last pair's motion (control moves change little from one to the
 * next). Measured on the real wrench, tuning seed 3, goal 0: with the last
 * probe's motion as the guess the second probe's frame lost 11 of 12
 * points (self-recognition ran 3 times for the goal), without it none
 * (once). Guessing J times the action for control moves gave the same
 * result as the last pair's motion there (1.044 cm either way). */
static void hint_motion(ctl_servo *sr, servo_verdict v, const double *action)
{
    if (sr->fn)
        return;
    if (sr->p.probe_no_guess && v != SERVO_MOVE)
        ctl_live_hint_motion(sr->live, CTL_LIVE_GUESS_NONE, 0, 0);
    /* What the Jacobian says the action moves S* by, for the points the
     * live search loses (ctl_live_expect_motion): a probe's column still
     * holds the last estimate (the last goal's, from nearby) until the
     * probe measures it again. Nothing before any estimate. */
    double pu, pv;
    if (predicted_motion(&sr->core, action, &pu, &pv))
        ctl_live_expect_motion(sr->live, pu, pv);
}

/* The tip's gate gave way on this frame (ctl_tip.h: the walks agreed with
 * each other and not with the carried tip, and the offset in use became
 * theirs at once): S* moved by the points' motion plus the offset's jump.
 * The jump is the tip coming back onto the tool, not motion the action
 * caused, and a Broyden update that learns it predicts it again on the next
 * moves. Tool change, tuning seeds 2 and 10 of scenarios/tool-change.ini:
 * S* came back 22-26 px in one frame, the Jacobian then predicted 2-4 px a
 * move where the tip moved under 1 (a false collapse, seed 2) or +12-15 px
 * in v where it moved -11 to +4 (seed 10). The next update learns from
 * the last S shifted by the jump (servo_shift_prev): what S*'s points
 * moved, with the offset that held before and after. */
static void rebase_on_recovery(ctl_servo *sr, int rec0, const double Sp0[3], const double S_prev[3],
                               const double S[3])
{
    double Sp1[3], d[3];
    if (!sr->p.rebase_recovery || ctl_live_tip_recovered(sr->live) == rec0 || !ctl_live_points_S(sr->live, Sp1))
        return;
    for (int k = 0; k < 3; k++)
        d[k] = (S[k] - Sp1[k]) - (S_prev[k] - Sp0[k]);
    servo_shift_prev(&sr->core, d);
}

static void finish(ctl_cell *cell, ctl_servo *sr, ctl_end end, int steps, ctl_goal_result *out)
{
    robot_stop(cell->robot);
    memcpy(out->last_action, sr->last_action, sizeof out->last_action);
    out->end = end;
    out->steps = steps;
    out->reinits = sr->core.reinits;
    out->err_px = sr->core.err_px;
    ctl_servo_last(sr, out->S, &out->points);
}

mv_status ctl_servo_goal(ctl_servo *sr, ctl_cell *cell, const double *G, int goal_index, ctl_step_fn step_fn,
                         void *step_ctx, ctl_goal_result *out)
{
    if (!sr || !cell || !G || !out)
        return MV_FAIL(MV_ERR_ARG, "need a servo loop, a cell, a goal and an output");
    memset(out, 0, sizeof *out);
    memset(sr->last_action, 0, sizeof sr->last_action);
    double S[3], S_prev[3], action[MV_MAX_DOF] = {0};
    ctl_servo_last(sr, S, NULL);
    sr->pts_n = sr->p.detect_change && !sr->fn ? points_mean(sr, sr->pts_mean) : 0; /* the goal's first frame */
    sr->pts_S_ok = sr->p.detect_change && !sr->fn && ctl_live_points_S(sr->live, sr->pts_S);
    sr->confirm_left = 0; /* a confirmation is the goal's own: an earlier goal's end drops it */
    int steps = 0, have_prev = 0;
    for (;;) {
        servo_verdict v;
        if (servo_step(&sr->core, S, G, action, &v) != MV_OK) {
            memset(action, 0, sizeof action);
            report(cell, sr, steps, goal_index, G, S, have_prev ? S_prev : NULL, action, SERVO_GAVE_UP);
            finish(cell, sr, CTL_END_ERROR, steps, out);
            return MV_OK;
        }
        report(cell, sr, steps, goal_index, G, S, have_prev ? S_prev : NULL, action, v);
        if (v == SERVO_CONVERGED || v == SERVO_GAVE_UP) {
            finish(cell, sr, v == SERVO_CONVERGED ? CTL_END_CONVERGED : CTL_END_GAVE_UP, steps, out);
            return MV_OK;
        }
        memcpy(sr->last_action, action, sizeof sr->last_action);
        if (ctl_act(cell, steps, action, sr->p.step_s) != MV_OK || ctl_grab(cell) != MV_OK) {
            finish(cell, sr, CTL_END_FAULT, steps + 1, out);
            return MV_OK;
        }
        steps++;
        memcpy(S_prev, S, sizeof S);
        memcpy(sr->S_held, S, sizeof S);
        have_prev = 1;
        hint_motion(sr, v, action);
        double Sp0[3];
        const int rec0 = ctl_live_tip_recovered(sr->live), have_sp0 = !sr->fn && ctl_live_points_S(sr->live, Sp0);
        mv_status s = ctl_servo_measure(sr, cell, S, NULL);
        if (s == MV_OK && have_sp0)
            rebase_on_recovery(sr, rec0, Sp0, S_prev, S);
        if (step_fn)
            step_fn(step_ctx, cell, steps, S);
        if (s != MV_OK) {
            /* Never left moving on an unknown S*: stop before anything else. */
            finish(cell, sr, s == MV_ERR_STATE ? CTL_END_LOST : CTL_END_ERROR, steps, out);
            return MV_OK;
        }
        int why = watch_change(sr, v, action, S, S_prev);
        if (why == CTL_CHANGE_NONE && sr->confirm_left > 0 && v == SERVO_PROBE) {
            /* a probe sent to confirm a collapse: did S* follow it? */
            sr->confirm_px += hypot(S[0] - S_prev[0], S[1] - S_prev[1]);
            if (--sr->confirm_left == 0) {
                const int still = ctl_change_collapse_confirmed(&sr->change, sr->confirm_px, sr->confirm_probes);
                if (sr->trace)
                    fprintf(stderr, "chg-confirm probes %d moved %.1f px scale %.2f: %s\n", sr->confirm_probes,
                            sr->confirm_px, sr->change.scale_px, still ? "collapsed" : "followed");
                if (still)
                    why = CTL_CHANGE_COLLAPSE;
            }
        } else if (why == CTL_CHANGE_COLLAPSE && sr->p.change.confirm && !sr->fn) {
            /* Before the arm stops for a recognition: probe every joint
             * again (a fresh J0, servo_restart) and see whether the points
             * follow. A Jacobian that learnt S* coming back onto the tip
             * (the walks' median, the tip gate) over-predicts near a goal,
             * and the points that still move with the arm then look as
             * collapsed as points left on the table (tuning seeds 2 ideal
             * and 3 real, docs/results/any-point.md, fifteenth session). */
            ctl_change_unlatch(&sr->change);
            servo_restart(&sr->core);
            sr->confirm_left = sr->confirm_probes = sr->dof;
            sr->confirm_px = 0.0;
            why = CTL_CHANGE_NONE;
        }
        if (why != CTL_CHANGE_NONE) {
            finish(cell, sr, CTL_END_CHANGED, steps, out);
            out->change = why;
            return MV_OK;
        }
    }
}
