#include "control/ctl_task.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common/mv_clock.h"
#include "common/mv_stop.h"
#include "control/ctl_explore.h"
#include "recog/mrcp.h"

void ctl_task_params_default(ctl_task_params *p)
{
    memset(p, 0, sizeof *p);
    p->servo = ctl_servo_params_default();
    p->recog = recog_params_default();
    explore_params_default(&p->explore);
    /* Up to two self-recognitions per goal after its points are lost:
     * no-tool reaching, 20 seeds x 9 goals, ETR 0.917 with one, 0.978 with
     * two (the bare fingers lose their points on some high goals). */
    p->max_rerecog = 2;
    p->point_max_px = 8.0;
    /* A quarter of a point's grey: the same surface seen again after the
     * arm went back one action differs by the sensor's noise and a slight
     * turn of its shading; another surface (the table where a tool was, a
     * new tool: the cell's blue marker and yellow pencil differ by half)
     * by more. A ratio, so a darker or brighter cell scales both. */
    p->reseed_grey_rel = 0.25;
    /* 2: real/no-tool return, tuning seeds 1-10, 0.95 cm and ETR 0.94 over
     * the 90 goals (4.36 cm, 0.79 without the search): the points searched
     * from the fixed reference after every return do not drift from goal to
     * goal (seed 3: 3.79 -> 1.35 cm, where 1 searched only after a loss
     * left it at 3.79). */
    p->return_search = 2;
    /* The same pose seen again: Lucas-Kanade's own error on the sensor's
     * noise is a fraction of a pixel; a point that went to another surface
     * (the shadow, the table) comes back elsewhere. */
    p->return_fb_px = 1.0;
    /* Two more looks at most: on the real cell's tuning runs (seeds 1-10,
     * 21-30) the first recognition after the swap was implausible on 7 of
     * 20, and seed 2's first plausible look was its third
     * (docs/results/any-point.md, seventeenth session). */
    p->recheck = 2;
}

void ctl_task_destroy(ctl_task *t)
{
    if (!t)
        return;
    recog_destroy(t->rec);
    ctl_servo_destroy(t->sr);
    for (int r = 0; r < 2; r++) {
        free(t->ref[r].grey);
        free(t->ref[r].depth);
    }
    free(t);
}

mv_status ctl_task_create(const ctl_task_params *p, const ctl_cell *cell, ctl_task **out)
{
    if (!p || !cell || !out)
        return MV_FAIL(MV_ERR_ARG, "need parameters, a cell and an output");
    *out = NULL;
    ctl_task *t = calloc(1, sizeof *t);
    if (!t)
        return MV_FAIL(MV_ERR_NOMEM, "no memory for the task");
    t->p = *p;
    t->trace = getenv("MV_REACH_TRACE") != NULL; /* read once here, never per step */
    /* The live tracker takes recognition's depth gate. */
    if (!p->source)
        t->p.servo.live.lk = ctl_live_lk(&p->recog);
    mv_status s = ctl_servo_create(&t->p.servo, cell, &t->sr);
    if (s == MV_OK && !p->source) {
        t->p.recog.max_width = cell->width;
        t->p.recog.max_height = cell->height;
        t->p.recog.max_steps = p->explore.steps;
        t->p.recog.max_dof = cell->dof;
        s = recog_init(&t->p.recog, &t->rec);
    }
    t->width = cell->width;
    t->height = cell->height;
    if (s == MV_OK && !p->source && p->return_search) {
        const size_t n = (size_t)cell->width * (size_t)cell->height;
        for (int r = 0; r < 2 && s == MV_OK; r++)
            if (!(t->ref[r].grey = malloc(n)) || !(t->ref[r].depth = malloc(n * sizeof *t->ref[r].depth)))
                s = MV_FAIL(MV_ERR_NOMEM, "no memory for a %dx%d reference frame", cell->width, cell->height);
    }
    if (s != MV_OK) {
        ctl_task_destroy(t);
        return s;
    }
    *out = t;
    return MV_OK;
}

/* Explore where the arm is and recognise; seeds the live MRCP. */
static mv_status recognise_and_seed(ctl_task *t, ctl_cell *cell)
{
    explore_params ep = t->p.explore;
    ep.seed += (uint64_t)t->recognitions * 7919u; /* a new plan for a new look */
    ctl_explore_options eo = {.progress = t->p.progress};
    const int first = t->recognitions == 0 && t->ref[0].grey;
    memcpy(t->explore_from, cell->sent_rad, sizeof t->explore_from);
    if (first) {
        eo.grey_first = t->ref[0].grey;
        eo.depth_first = t->ref[0].depth;
    }
    mv_status s = ctl_explore(cell, &ep, t->rec, &eo);
    if (s != MV_OK)
        return s;
    ctl_report_phase(cell, "coarse");
    double t0 = mv_clock_now_s();
    s = recog_run(t->rec, &t->res);
    if (t->recognitions == 0)
        t->recog_ms = 1e3 * (mv_clock_now_s() - t0);
    t->recognitions++;
    if (s != MV_OK)
        return s;
    t->first_line = first;
    if (first) {
        ctl_task_ref *r = &t->ref[0];
        r->tip = t->p.point.kind == CTL_POINT_MRCP;
        r->dir[0] = t->res.tip_dir0[0];
        r->dir[1] = t->res.tip_dir0[1];
        r->n = mrcp_top_k(&t->res, r->u, r->v, NULL, NULL, NULL);
        /* Frame 0 stays the reference when it holds enough of the top-K;
         * else the first return that keeps the points gives it. */
        r->have = r->n >= ctl_servo_get_params(t->sr)->min_points;
        t->ref_gap = t->res.mrcp_source == RECOG_MRCP_TIP ? t->res.tip_walk.gap_px : 0;
    }
    if (cell->sink.recog)
        cell->sink.recog(cell->sink.ctx, ctl_time_s(cell), &t->p.recog, &t->res);
    ctl_servo_set_change_scale(t->sr, t->res.motion_px);
    if (t->p.point.kind != CTL_POINT_MRCP) {
        /* The first look takes the point asked for; a later one (the points
         * were lost) the particles nearest where the point was last seen,
         * which is where the new exploration began: link numbers may come
         * out differently from another pose. */
        ctl_point_spec spec = t->p.point;
        double max_px = t->p.point_max_px * t->res.motion_px;
        const int again = t->recognitions > 1;
        double S_last[3];
        if (again) {
            ctl_servo_last(t->sr, S_last, NULL);
            spec = (ctl_point_spec){.kind = CTL_POINT_PIXEL, .u_px = S_last[0], .v_px = S_last[1]};
            max_px = 0;
        }
        if ((s = ctl_point_select(&spec, &t->res, t->p.recog.top_k, max_px, &t->point)) != MV_OK)
            return s;
        ctl_servo_set_point(t->sr, t->p.point.kind, t->point.link);
        ctl_report_phase(cell, "servo");
        if ((s = ctl_servo_seed(t->sr, cell, t->point.u, t->point.v, t->point.n, NULL)) != MV_OK || !again)
            return s;
        /* The new particles' mean is near the point, not on it: S* goes on
         * from where the point was last seen (ctl_servo_set_offset). */
        double S_new[3], off[3];
        ctl_servo_last(t->sr, S_new, NULL);
        for (int k = 0; k < 3; k++)
            off[k] = S_last[k] - S_new[k];
        ctl_servo_set_offset(t->sr, off);
        return MV_OK;
    }
    float u[RECOG_MAX_TOP_K], v[RECOG_MAX_TOP_K];
    int n = mrcp_top_k(&t->res, NULL, NULL, u, v, NULL);
    if (t->trace) {
        double S_was[3];
        ctl_servo_last(t->sr, S_was, NULL);
        fprintf(stderr, "recog-trace result %d S_was %.1f %.1f mrcp0 %.1f %.1f mrcp %.1f %.1f mean0 %.1f %.1f mean %.1f "
                "%.1f motion %.2f source %d reject %d top_n %d stage %d\n", t->recognitions, S_was[0], S_was[1],
                t->res.mrcp0[0], t->res.mrcp0[1], t->res.mrcp[0], t->res.mrcp[1], t->res.mean0[0], t->res.mean0[1],
                t->res.mean[0], t->res.mean[1], t->res.motion_px, t->res.mrcp_source, t->res.tip_reject, t->res.top_n,
                t->res.top_stage);
    }
    if (t->trace)
        for (int i = 0; i < n; i++)
            fprintf(stderr, "recog-trace top %d u0 %.1f %.1f u %.1f %.1f\n", i, t->res.top[i].u0_px,
                    t->res.top[i].v0_px, u[i], v[i]);
    ctl_report_phase(cell, "servo");
    /* The live walk crosses the holes recognition's walk crossed to the tip
     * (a glossy cap, a dark link): else it stops where they begin, short of
     * the tip recognition found (real cell, marker tuning seeds 1-3). */
    if (t->p.servo.m == 3)
        ctl_servo_set_scene(t->sr, &t->p.recog, &t->res);
    else
        ctl_servo_set_tip_gap(t->sr, t->res.mrcp_source == RECOG_MRCP_TIP ? t->res.tip_walk.gap_px : 0);
    /* In the middle of a drawing (the tip held since pen down) the drawing's
     * point is S* as it was where the exploration began, not the new MRCP:
     * the new one may sit elsewhere on the part (the forearm, the wrist:
     * 50-100 px from the old S* on real/default with the turn hold, tuning
     * seeds 4 and 6), and the path would then be drawn with another point.
     * S* is the last one measured within the goal's reach (t->S_kept,
     * ctl_task_goal: not the loss frame's, which can leap as the last
     * points die), a step or a few before the frame the exploration began
     * on; it is carried from there to the last frame by the new MRCP's
     * motion (mrcp0 -> mrcp), and the hold is taken up again from there.
     * On the real cell those are two tip walks, one per frame, and they can
     * end on different things (real/default C following, seeds 22 and 29:
     * the walks 215 and 108 px apart while the top K's mean moved 5 and
     * 9 px, and S* jumped off the arm): then by the motion of the new top
     * K's mean (mean0 -> mean: the same particles, tracked through the
     * exploration). ctl_task_drawing_offset. */
    const int drawing = ctl_servo_tip_hold_asked(t->sr);
    double S_last[3];
    ctl_servo_last(t->sr, S_last, NULL);
    if (drawing && t->recognitions >= 2)
        memcpy(S_last, t->S_kept, sizeof S_last);
    s = ctl_servo_seed(t->sr, cell, u, v, n, t->res.tip_dir);
    if (s != MV_OK || !drawing || t->recognitions < 2)
        return s;
    double S_new[3], off[3];
    ctl_servo_last(t->sr, S_new, NULL);
    ctl_task_drawing_offset(S_last, &t->res, S_new, off);
    ctl_servo_set_offset(t->sr, off);
    ctl_servo_hold_tip(t->sr, 1);
    if (t->trace)
        fprintf(stderr, "recog-trace drawing: S* %.1f %.1f carried by %.1f %.1f px to the new MRCP's place "
                "(top-K mean %.1f %.1f -> %.1f %.1f, MRCP %.1f %.1f -> %.1f %.1f)\n", S_last[0], S_last[1], off[0],
                off[1], t->res.mean0[0], t->res.mean0[1], t->res.mean[0], t->res.mean[1], t->res.mrcp0[0],
                t->res.mrcp0[1], t->res.mrcp[0], t->res.mrcp[1]);
    return s;
}

/* The two frames' tip walks are taken as one point when their motion
 * differs from the top K's by at most what a turn of the part by
 * DRAW_CARRY_MAX_TURN (radians, 15 deg) between the exploration's first and
 * last frames would give at the tip's distance from the top K: the
 * exploration ends near where it began (the top K's mean moved 1.5-9 px on
 * real/default, following seeds 4, 22 and 29). Seed 4: the walks' motion
 * 0.08 of their distance from the top K, which sits 150 px from S* (the
 * walk 60 px: its motion is S*'s); seeds 22 and 29: 1.03 and 1.93 (the
 * walks on different things). An angle: scale-free. */
#define DRAW_CARRY_MAX_TURN 0.26

void ctl_task_drawing_offset(const double S_kept[3], const recog_result *res, const double S_new[3], double off[3])
{
    const double dmu = res->mean[0] - res->mean0[0], dmv = res->mean[1] - res->mean0[1];
    const double dtu = res->mrcp[0] - res->mrcp0[0], dtv = res->mrcp[1] - res->mrcp0[1];
    const double arm = hypot(res->mrcp0[0] - res->mean0[0], res->mrcp0[1] - res->mean0[1]);
    const int walks_agree = hypot(dtu - dmu, dtv - dmv) <= DRAW_CARRY_MAX_TURN * arm;
    const double *a0 = walks_agree ? res->mrcp0 : res->mean0, *a1 = walks_agree ? res->mrcp : res->mean;
    for (int k = 0; k < 3; k++)
        off[k] = S_kept[k] - a0[k] + a1[k] - S_new[k];
    if (!(a0[2] > 0 && a1[2] > 0))
        off[2] = 0.0; /* no depth to carry */
}

double ctl_task_goal_reach_px(const double S0[2], const double G[2], double tol_px)
{
    return 2.0 * hypot(S0[0] - G[0], S0[1] - G[1]) + tol_px;
}

/* recognise_and_seed, then the caller's hook (t->on_recognised) on success. */
static mv_status recognise(ctl_task *t, ctl_cell *cell)
{
    const mv_status s = recognise_and_seed(t, cell);
    if (s == MV_OK && t->on_recognised)
        t->on_recognised(t->on_recognised_ctx, t, cell);
    return s;
}

mv_status ctl_task_begin(ctl_task *t, ctl_cell *cell)
{
    if (!t || !cell)
        return MV_FAIL(MV_ERR_ARG, "need a task and a cell");
    if (t->p.source) {
        ctl_servo_set_source(t->sr, t->p.source, t->p.source_ctx);
        if (ctl_grab(cell) != MV_OK)
            return MV_ERR_DEVICE;
        return ctl_servo_measure(t->sr, cell, NULL, NULL);
    }
    mv_status s = recognise(t, cell);
    if (s != MV_OK)
        return s;
    if (t->p.point.kind != CTL_POINT_MRCP) {
        t->point0 = t->point;
        t->n_top = t->point.n;
        memcpy(t->u0, t->point.u0, sizeof t->u0);
        memcpy(t->v0, t->point.v0, sizeof t->v0);
        memcpy(t->u1, t->point.u, sizeof t->u1);
        memcpy(t->v1, t->point.v, sizeof t->v1);
        return MV_OK;
    }
    t->n_top = t->res.top_n;
    for (int i = 0; i < t->n_top; i++) {
        t->u0[i] = t->res.top[i].u0_px;
        t->v0[i] = t->res.top[i].v0_px;
        t->u1[i] = t->res.top[i].u_px;
        t->v1[i] = t->res.top[i].v_px;
    }
    return MV_OK;
}

mv_status ctl_task_restart_at_first_frame(ctl_task *t, ctl_cell *cell)
{
    if (!t || !cell)
        return MV_FAIL(MV_ERR_ARG, "need a task and a cell");
    mv_status s = ctl_grab(cell);
    if (s != MV_OK)
        return s;
    if (t->p.source) {
        ctl_servo_set_source(t->sr, t->p.source, t->p.source_ctx);
        return ctl_servo_measure(t->sr, cell, NULL, NULL);
    }
    if (t->n_top < 1)
        return MV_FAIL(MV_ERR_STATE, "no recognition to restart from");
    return ctl_servo_seed(t->sr, cell, t->u0, t->v0, t->n_top,
                          t->p.point.kind == CTL_POINT_MRCP ? t->res.tip_dir0 : NULL);
}

const char *ctl_between_str(ctl_between b)
{
    switch (b) {
    case CTL_BETWEEN_RESET: return "reset";
    case CTL_BETWEEN_RETURN: return "return";
    case CTL_BETWEEN_SEQUENCE: return "sequence";
    }
    return "?";
}

int ctl_between_parse(const char *s)
{
    for (int b = CTL_BETWEEN_RESET; b <= CTL_BETWEEN_SEQUENCE; b++)
        if (s && strcmp(s, ctl_between_str((ctl_between)b)) == 0)
            return b;
    return -1;
}

/* Whether the live set (or the source) gives S* on the current frame. */
static int points_held(const ctl_task *t)
{
    if (t->p.source)
        return 1;
    int n;
    ctl_servo_last(t->sr, NULL, &n);
    return n >= ctl_servo_get_params(t->sr)->min_points;
}

/* One drive to the pose where cell->sent_rad was `to` (NULL: the marked
 * pose, zero); *lost set when the live set fell below min_points on the way
 * (the drive goes on: it needs no image). measure 0: the live set is not
 * measured on the way (*lost then says only how it was at the start). */
static mv_status drive_to(ctl_task *t, ctl_cell *cell, const double *to, int measure, int *steps, int *lost)
{
    const ctl_servo_params *sp = ctl_servo_get_params(t->sr);
    double cap[MV_MAX_DOF], vel[MV_MAX_DOF];
    for (int i = 0; i < cell->dof; i++) {
        double lim = robot_vel_limit(cell->robot, i);
        cap[i] = sp->vel_cap_rad_s > 0 && (lim <= 0 || sp->vel_cap_rad_s < lim) ? sp->vel_cap_rad_s : lim;
    }
    *lost = !points_held(t);
    if (t->trace) {
        double S[3];
        int np;
        ctl_servo_last(t->sr, S, &np);
        fprintf(stderr, "return-trace start S %.1f %.1f %.0f points %d lost %d\n", S[0], S[1], S[2], np, *lost);
    }
    /* Each step covers at most cap x step_s on its slowest-to-finish joint;
     * the bound on steps only guards a robot whose bound is zero. */
    for (int step = 0; step < 1000; step++) {
        double need = 0;
        for (int i = 0; i < cell->dof; i++) {
            double n = fabs(cell->sent_rad[i] - (to ? to[i] : 0.0)) / (cap[i] * sp->step_s);
            if (n > need)
                need = n;
        }
        /* 1e-9 rad: what is left is rounding of the sums, far below the
         * servos' 0.29 deg (5e-3 rad) resolution. */
        int left = 0;
        for (int i = 0; i < cell->dof; i++)
            left |= fabs(cell->sent_rad[i] - (to ? to[i] : 0.0)) > 1e-9;
        if (!left)
            break;
        const double scale = need > 1 ? 1.0 / need : 1.0;
        for (int i = 0; i < cell->dof; i++)
            vel[i] = -(cell->sent_rad[i] - (to ? to[i] : 0.0)) / sp->step_s * scale;
        mv_status s = ctl_act(cell, step, vel, sp->step_s);
        if (s == MV_OK)
            s = ctl_grab(cell);
        if (s != MV_OK)
            return s;
        (*steps)++;
        if (measure && !*lost && ctl_servo_measure(t->sr, cell, NULL, NULL) != MV_OK)
            *lost = 1;
        if (t->trace && measure) {
            double S[3];
            int np;
            ctl_servo_last(t->sr, S, &np);
            fprintf(stderr, "return-trace step %d S %.1f %.1f %.0f points %d lost %d\n", step, S[0], S[1], S[2], np,
                    *lost);
        }
    }
    return robot_stop(cell->robot) == MV_OK ? MV_OK : MV_ERR_DEVICE;
}

/* At the start pose: the points of the references (the fixed one first,
 * then the last) searched from there onto this frame (p.return_search). 1
 * when enough passed (the live set seeded with them); 0 when not (the live
 * set then goes on as it was when it had 3 points or more, else it is not
 * seeded). */
static int search_from_reference(ctl_task *t, ctl_cell *cell)
{
    for (int k = 0; k < 2; k++) {
        const ctl_task_ref *r = &t->ref[k];
        if (!r->have)
            continue;
        int kept = 0;
        ctl_servo_set_tip_gap(t->sr, t->ref_gap);
        const mv_status s = ctl_servo_seed_tracked(t->sr, cell, r->grey, r->depth, r->u, r->v, r->n,
                                                   r->tip ? r->dir : NULL, t->p.return_fb_px, &kept);
        if (t->trace) {
            double S[3];
            int np;
            ctl_servo_last(t->sr, S, &np);
            fprintf(stderr, "return-trace search from reference %d: %d of %d kept, S %.1f %.1f %.0f\n", k, kept,
                    r->n, S[0], S[1], S[2]);
        }
        if (s == MV_OK) {
            t->return_found++;
            t->first_line = 1;
            return 1;
        }
    }
    return 0;
}

/* At the start pose with the live points held: this frame and those points
 * become the last reference (and the fixed one, when it has none yet), while
 * they descend from the first recognition. */
static void keep_reference(ctl_task *t, const ctl_cell *cell)
{
    if (!t->ref[1].grey || !t->first_line)
        return;
    const int min_n = ctl_servo_get_params(t->sr)->min_points;
    for (int k = t->ref[0].have ? 1 : 0; k < 2; k++) {
        ctl_task_ref *r = &t->ref[k];
        double dir[2];
        const int n = ctl_servo_points(t->sr, r->u, r->v, RECOG_MAX_TOP_K, dir);
        ctl_cell_copy_frame(cell, r->grey, r->depth);
        r->n = n;
        r->tip = dir[0] != 0.0 || dir[1] != 0.0;
        r->dir[0] = dir[0];
        r->dir[1] = dir[1];
        r->have = n >= min_n;
    }
}

mv_status ctl_task_return(ctl_task *t, ctl_cell *cell, int *steps)
{
    if (!t || !cell)
        return MV_FAIL(MV_ERR_ARG, "need a task and a cell");
    int n = 0, lost = 0;
    mv_status s = MV_OK;
    ctl_report_phase(cell, "return");
    for (int tries = 0;; tries++) {
        s = drive_to(t, cell, NULL, 1, &n, &lost);
        if (s != MV_OK || t->p.source)
            break;
        if ((lost && t->p.return_search >= 1) || (t->p.return_search == 2 && t->ref[0].have)) {
            if (search_from_reference(t, cell)) {
                if (lost)
                    fprintf(stderr, "mavric: the live points were lost on the way back to the start: found again "
                                    "from the start pose's reference frame\n");
                lost = 0;
                break;
            }
            lost = !points_held(t); /* a failed search keeps a set of 3 or more as it was */
        }
        if (!lost || tries >= t->p.max_rerecog)
            break;
        fprintf(stderr, "mavric: the live points were lost on the way back to the start: robot stopped, "
                        "running self-recognition again\n");
        ctl_report_fault(cell, "servo", "tracking lost on the return: self-recognition again");
        if ((s = recognise(t, cell)) != MV_OK)
            break;
        n += t->p.explore.steps;
    }
    if (steps)
        *steps = n;
    if (s != MV_OK)
        return s;
    if (lost && !t->p.source)
        return MV_ERR_STATE;
    if (!t->p.source)
        keep_reference(t, cell);
    if (t->p.source)
        ctl_servo_set_source(t->sr, t->p.source, t->p.source_ctx);
    else
        ctl_servo_restart(t->sr);
    ctl_report_phase(cell, "servo");
    return MV_OK;
}

mv_status ctl_task_carry_on(ctl_task *t, ctl_cell *cell)
{
    if (!t || !cell)
        return MV_FAIL(MV_ERR_ARG, "need a task and a cell");
    if (t->p.source) {
        ctl_servo_set_source(t->sr, t->p.source, t->p.source_ctx);
        return MV_OK;
    }
    if (!points_held(t)) {
        fprintf(stderr, "mavric: the last goal lost the live points: running self-recognition again\n");
        return recognise(t, cell);
    }
    ctl_servo_restart(t->sr);
    return MV_OK;
}

/* reseed_lost: the live points were lost on the last action's frame. The
 * action is undone (the arm goes back to where they were last tracked) and
 * those of them that look as they did there are seeded again: the same
 * points on the same end-effector, no exploration. 1 when seeded (S* on
 * the new frame measured); 0 when too few look the same (a tool taken off
 * leaves the table or another tool there), when the tip they walk to lies elsewhere than S*
 * before the loss (ctl_servo_reseed_held), or the undo failed: the caller
 * recognises again. */
static int reseed(ctl_task *t, ctl_cell *cell, const ctl_goal_result *out, int *steps)
{
    const ctl_servo_params *sp = ctl_servo_get_params(t->sr);
    double back[MV_MAX_DOF] = {0};
    int any = 0;
    for (int j = 0; j < cell->dof; j++) {
        back[j] = -out->last_action[j];
        any |= back[j] != 0.0;
    }
    if (any) {
        const mv_status s = ctl_act(cell, *steps, back, sp->step_s);
        if (s == MV_OK)
            (*steps)++;
        if (s != MV_OK || ctl_grab(cell) != MV_OK || robot_stop(cell->robot) != MV_OK)
            return 0;
    }
    int kept = 0, held = 0;
    double S0[3], S1[3];
    const mv_status rs =
        ctl_servo_reseed_held(t->sr, cell, t->p.reseed_grey_rel, &kept, &held, S0, S1);
    if (t->trace)
        fprintf(stderr, "reseed-trace held %d kept %d S_then %.1f %.1f %.0f S_now %.1f %.1f %.0f moved %.1f ok %d\n",
                held, kept, S0[0], S0[1], S0[2], S1[0], S1[1], S1[2], hypot(S1[0] - S0[0], S1[1] - S0[1]),
                rs == MV_OK);
    if (rs != MV_OK) {
        const int enough = kept >= sp->min_points;
        fprintf(stderr, "mavric: the live points were lost: one action undone, %d of %d of them look as they did: "
                        "%s\n", kept, held, enough ? "their tip lies elsewhere" : "too few");
        return 0;
    }
    t->reseeds++;
    fprintf(stderr, "mavric: the live points were lost: one action undone, %d of %d of them seeded again where "
                    "they were\n", kept, held);
    return 1;
}

/* The servo's steps toward one goal, seen by ctl_task_goal: S* kept
 * (t->S_kept) while it lies within the goal's reach, then the caller's
 * step function. The servo moves S* toward the goal: a step that leaves it
 * more than twice as far as it began (plus the tolerance it converges
 * within) is not the arm's motion but the measurement leaping (real/default
 * C following, seeds 22 and 29: 55-75 px in one frame while the last
 * points died, the goal 5 px away). A ratio of the goal's own distance. */
typedef struct {
    ctl_task *t;
    ctl_step_fn fn;
    void *ctx;
    const double *G;
    double reach_px;
    double S1[3], S2[3]; /* S* on the last frame and on the one before it */
} kept_step;

static void keep_step(void *ctx, const ctl_cell *cell, int step, const double S[3])
{
    kept_step *k = ctx;
    memcpy(k->S2, k->S1, sizeof k->S2);
    memcpy(k->S1, S, sizeof k->S1);
    if (hypot(S[0] - k->G[0], S[1] - k->G[1]) <= k->reach_px)
        memcpy(k->t->S_kept, S, sizeof k->t->S_kept);
    if (k->fn)
        k->fn(k->ctx, cell, step, S);
}

int ctl_task_recog_implausible(const recog_result *res, const double S_stop[2], const double S_before[2],
                               double bound, double *far_sc, double *split_sc)
{
    const double sc = res->motion_px > 0 ? res->motion_px : 1.0;
    const double d0 = hypot(res->mrcp0[0] - S_stop[0], res->mrcp0[1] - S_stop[1]) / sc;
    const double d1 = hypot(res->mrcp0[0] - S_before[0], res->mrcp0[1] - S_before[1]) / sc;
    const double far = fmin(d0, d1); /* NaN only when neither is known */
    const double split = hypot(res->mrcp[0] - res->mrcp0[0] - (res->mean[0] - res->mean0[0]),
                               res->mrcp[1] - res->mrcp0[1] - (res->mean[1] - res->mean0[1])) / sc;
    if (far_sc)
        *far_sc = far;
    if (split_sc)
        *split_sc = split;
    return !(far <= bound) || !(split <= bound);
}

int ctl_task_recogs_agree(const recog_result *a, const recog_result *b, double bound)
{
    const double sc = b->motion_px > 0 ? b->motion_px : 1.0;
    return hypot(a->mrcp0[0] - b->mrcp0[0], a->mrcp0[1] - b->mrcp0[1]) <= bound * sc;
}

/* A self-recognition within a goal, judged by what the run knew before it:
 * S* on the frame before the one that stopped the arm (S_before) is where
 * the old tip was at the pose the exploration began at, S* on that frame
 * (S_stop) where the monitor saw it go (a leap, a jump); a new tool is held
 * where the old one was. A tip found farther from both than a leap of
 * S* (ctl_change_params.leap motion scales: what the monitor takes for a
 * jump of the end-effector), or whose walk ended on different things on
 * the exploration's first and last frames, is looked at again: the arm is
 * driven back to the pose the exploration began at and recognition runs
 * again with the next plan, until one is plausible, two in a row found the
 * same tip there (the tool is another: its tip is where it is), or
 * p.recheck more have run. The last one is in use (the live points are
 * seeded from it), unless none was plausible and one of them had its first
 * frame's tip near S* (its last frame's walk ended elsewhere): the arm is
 * then driven back once more and the live points are seeded from that
 * one's first frame, where its tip was plausible (*first_frame: its index,
 * else -1). Returns the recognitions run again; *steps counts the drives. */
static int recheck(ctl_task *t, ctl_cell *cell, const double S_stop[3], const double S_before[3], int *steps,
                   int *first_frame, mv_status *st)
{
    const double bound = t->p.servo.change.leap;
    const int most = t->p.recheck < CTL_TASK_MAX_RECHECK ? t->p.recheck : CTL_TASK_MAX_RECHECK;
    double far_of[CTL_TASK_MAX_RECHECK + 1];
    int n = 0;
    *st = MV_OK;
    *first_frame = -1;
    for (;;) {
        double far, split;
        const int bad = ctl_task_recog_implausible(&t->res, S_stop, S_before, bound, &far, &split);
        const int agree = n > 0 && ctl_task_recogs_agree(&t->cand[n - 1], &t->res, bound);
        t->cand[n] = t->res;
        far_of[n] = far;
        if (t->trace)
            fprintf(stderr, "recheck-trace %d: S_stop %.1f %.1f S_before %.1f %.1f mrcp0 %.1f %.1f far %.1f split %.1f "
                    "scales (bound %.1f)%s%s\n", n, S_stop[0], S_stop[1], S_before[0], S_before[1], t->res.mrcp0[0],
                    t->res.mrcp0[1], far, split, bound, bad ? " implausible" : "",
                    agree ? ", the same tip as the last" : "");
        if (!bad)
            return n;
        if (agree || n >= most)
            break;
        int k = 0, lost = 0;
        if ((*st = drive_to(t, cell, t->explore_from, 0, &k, &lost)) != MV_OK)
            return n;
        *steps += k;
        fprintf(stderr, "mavric: the tip recognised lies %.1f motion scales from where S* was (its walks "
                        "%.1f apart): back %d actions, self-recognition again\n", far, split, k);
        if ((*st = recognise(t, cell)) != MV_OK)
            return n;
        n++;
        t->rechecks++;
    }
    /* none plausible: the one whose first frame's tip lay nearest S*, if within the bound */
    int best = -1;
    for (int i = 0; i <= n; i++)
        if (far_of[i] <= bound && (best < 0 || far_of[i] < far_of[best]))
            best = i;
    if (best < 0)
        return n;
    int k = 0, lost = 0;
    if ((*st = drive_to(t, cell, t->explore_from, 0, &k, &lost)) != MV_OK || (*st = ctl_grab(cell)) != MV_OK)
        return n;
    *steps += k;
    t->res = t->cand[best];
    float u0[RECOG_MAX_TOP_K], v0[RECOG_MAX_TOP_K];
    const int m = mrcp_top_k(&t->res, u0, v0, NULL, NULL, NULL);
    ctl_servo_set_change_scale(t->sr, t->res.motion_px);
    if (t->p.servo.m == 3)
        ctl_servo_set_scene(t->sr, &t->p.recog, &t->res);
    else
        ctl_servo_set_tip_gap(t->sr, t->res.mrcp_source == RECOG_MRCP_TIP ? t->res.tip_walk.gap_px : 0);
    if ((*st = ctl_servo_seed(t->sr, cell, u0, v0, m, t->res.tip_dir0)) != MV_OK)
        return n;
    *first_frame = best;
    double S[3];
    ctl_servo_last(t->sr, S, NULL);
    fprintf(stderr, "mavric: none of the %d tips recognised is plausible: back %d actions, the live points seeded "
                    "on the first frame of recognition %d of them (its tip %.1f motion scales from where S* was)\n",
            n + 1, k, best + 1, far_of[best]);
    if (t->trace)
        fprintf(stderr, "recheck-trace first frame of %d: S* seeded %.1f %.1f (its mrcp0 %.1f %.1f)\n", best, S[0],
                S[1], t->res.mrcp0[0], t->res.mrcp0[1]);
    return n;
}

mv_status ctl_task_goal(ctl_task *t, ctl_cell *cell, const double *G, int goal_index, ctl_step_fn fn, void *ctx,
                        ctl_goal_result *out)
{
    int steps = 0, rerecog = 0, changed = 0, reseeds = 0, returns = 0;
    kept_step ks = {.t = t, .fn = fn, .ctx = ctx, .G = G};
    for (;;) {
        ctl_servo_last(t->sr, t->S_kept, NULL);
        memcpy(ks.S1, t->S_kept, sizeof ks.S1);
        memcpy(ks.S2, t->S_kept, sizeof ks.S2);
        ks.reach_px = ctl_task_goal_reach_px(t->S_kept, G, t->p.servo.servo.tol_px);
        mv_status s = ctl_servo_goal(t->sr, cell, G, goal_index, keep_step, &ks, out);
        if (s != MV_OK)
            return s;
        if (mv_stop_signal())
            return MV_ERR_INTERRUPTED; /* the arm was stopped by ctl_act; no more goals */
        steps += out->steps;
        out->steps = steps;
        if (t->p.source)
            return MV_OK;
        if (out->end == CTL_END_CHANGED && !changed) {
            changed = 1;
            fprintf(stderr, "mavric: goal %d: the end-effector changed (%s): robot stopped, running "
                            "self-recognition again\n", goal_index, ctl_change_str(out->change));
            ctl_report_fault(cell, "servo", "end-effector changed: self-recognition again");
        } else if (out->end == CTL_END_LOST && reseeds < t->p.reseed_lost && t->p.point.kind == CTL_POINT_MRCP &&
                   reseed(t, cell, out, &steps)) {
            reseeds++;
            continue;
        } else if (out->end == CTL_END_LOST && returns < t->p.lost_return && (t->ref[0].have || t->ref[1].have) &&
                   t->p.point.kind == CTL_POINT_MRCP) {
            returns++;
            int n = 0, lost = 0;
            fprintf(stderr, "mavric: goal %d: only %d of the top-K points still tracked: robot stopped, back to the "
                            "start to find them again from its reference frame\n", goal_index,
                    out->points);
            ctl_report_phase(cell, "return");
            if ((s = drive_to(t, cell, NULL, 1, &n, &lost)) != MV_OK)
                return s;
            steps += n;
            ctl_report_phase(cell, "servo");
            if (search_from_reference(t, cell))
                continue;
            fprintf(stderr, "mavric: goal %d: too few found again at the start\n", goal_index);
            if (rerecog >= t->p.max_rerecog)
                return MV_OK;
            rerecog++;
        } else if (out->end == CTL_END_LOST && rerecog < t->p.max_rerecog) {
            rerecog++;
            fprintf(stderr, "mavric: goal %d: only %d of the top-K points still tracked: robot stopped, "
                            "running self-recognition again\n", goal_index, out->points);
            ctl_report_fault(cell, "servo", "tracking lost: self-recognition again");
        } else {
            return MV_OK;
        }
        const int ev = t->n_events < CTL_TASK_MAX_EVENTS ? t->n_events : -1;
        if (ev >= 0) {
            t->events[ev].grabs = cell->grabs;
            t->events[ev].why = out->end == CTL_END_CHANGED ? out->change : -1;
            t->events[ev].recognition = t->recognitions;
            t->events[ev].rechecks = 0;
            t->events[ev].first_frame = -1;
            t->n_events++;
        }
        /* S* on the frame that stopped the arm and on the one before it */
        double S_stop[3], S_before[3];
        memcpy(S_stop, ks.S1, sizeof S_stop);
        memcpy(S_before, ks.S2, sizeof S_before);
        if ((s = recognise(t, cell)) != MV_OK) {
            robot_stop(cell->robot);
            return MV_OK; /* out still says LOST */
        }
        if (t->p.recheck > 0 && t->p.servo.detect_change && t->p.point.kind == CTL_POINT_MRCP) {
            int ff = -1;
            const int n = recheck(t, cell, S_stop, S_before, &steps, &ff, &s);
            if (ev >= 0) {
                t->events[ev].rechecks = n;
                t->events[ev].first_frame = ff;
            }
            if (s != MV_OK) {
                robot_stop(cell->robot);
                return MV_OK;
            }
        }
    }
}

double ctl_task_explore_reach_px(const ctl_task *t)
{
    if (!t || !t->rec || t->n_top < 1)
        return NAN;
    const trackset *ts = recog_tracks(t->rec, t->res.top[0].stage);
    if (!ts || ts->frames < 2)
        return NAN;
    double mu = 0, mv = 0, s2 = 0;
    const int T = ts->frames;
    for (int pass = 0; pass < 2; pass++) {
        for (int f = 0; f < T; f++) {
            double u = 0, v = 0;
            for (int i = 0; i < t->res.top_n; i++) {
                u += trackset_u(ts, t->res.top[i].track)[f];
                v += trackset_v(ts, t->res.top[i].track)[f];
            }
            u /= t->res.top_n;
            v /= t->res.top_n;
            if (pass == 0) {
                mu += u / T;
                mv += v / T;
            } else {
                s2 += ((u - mu) * (u - mu) + (v - mv) * (v - mv)) / T;
            }
        }
    }
    return sqrt(s2);
}
