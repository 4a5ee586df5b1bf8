#include "eval/eval_reach.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common/mv_clock.h"
#include "eval/eval_goals.h"
#include "common/mv_median.h"

double eval_median(const double *x, int n)
{
    double tmp[256];
    int m = 0;
    for (int i = 0; i < n && m < 256; i++)
        if (isfinite(x[i]))
            tmp[m++] = x[i];
    return m ? mv_median_sort(tmp, m) : NAN;
}

/* MV_REACH_TRACE set (read once per run): one line per servo step on
 * stderr with S* against the true end-effector, for diagnosis. */
typedef struct {
    const eval_world *w;
    const ctl_task *t;
} trace_ctx;

static void trace_step(void *ctx, const ctl_cell *cell, int step, const double S[3])
{
    const trace_ctx *tc = ctx;
    sim_point ee;
    if (eval_world_ee(tc->w, &ee) != MV_OK)
        return;
    int n;
    ctl_servo_last(tc->t->sr, NULL, &n);
    fprintf(stderr, "reach-trace t %.3f step %d S %.1f %.1f %.0f ee %.1f %.1f %.0f off %.1f px %.0f mm points %d "
                    "reacquired %d\n", ctl_time_s(cell), step, S[0], S[1], S[2], ee.u, ee.v, 1e3 * ee.depth_m,
            hypot(S[0] - ee.u, S[1] - ee.v), S[2] - 1e3 * ee.depth_m, n, ctl_servo_reacquired(tc->t->sr));
}

/* ctl_task's hook after each recognition (t->on_recognised): the new MRCP
 * and the live S* seeded from it against the true end-effector on the same
 * frame, the tool it holds now. */
typedef struct {
    const eval_world *w;
    eval_reach_result *r;
} judge_ctx;

static void judge_recognition(void *ctx, const ctl_task *t, const ctl_cell *cell)
{
    judge_ctx *jc = ctx;
    eval_reach_result *r = jc->r;
    if (r->n_recogs >= EVAL_MAX_RECOGS)
        return;
    const int k = r->n_recogs++;
    r->recog_error_cm[k] = r->recog_error_px[k] = r->recog_s_off_px[k] = NAN;
    r->recog_tip[k] = t->res.mrcp_source == RECOG_MRCP_TIP;
    r->recog_tip_reject[k] = t->res.tip_reject;
    eval_recog_result e;
    if (eval_recog(cell, jc->w, 0, &t->res, &e) != MV_OK)
        return;
    r->recog_error_cm[k] = e.ee_error_cm;
    r->recog_error_px[k] = e.ee_error_px;
    double S[3];
    ctl_servo_last(t->sr, S, NULL);
    r->recog_s_off_px[k] = hypot(S[0] - e.ee_true[0], S[1] - e.ee_true[1]);
}

static mv_status eval_reach_goals(ctl_task *t, ctl_cell *cell, eval_world *w, const eval_reach_options *o,
                                  eval_reach_result *r, sim_point ee0, double t0);

/* (u px, v px, depth mm) back-projected with the simulated camera's
 * pinhole model, camera frame, m (evaluation only). */
static void back_project(const eval_world *w, const double s[3], double out[3])
{
    const sim_camera_params *c = &sim_get_params(w->sim)->camera;
    const double z = s[2] * 1e-3;
    out[0] = (s[0] - c->cx) * z / c->fx;
    out[1] = (s[1] - c->cy) * z / c->fy;
    out[2] = z;
}

/* Before goal k. RESET: to the first frame again, the cell as it was before
 * exploration (sim), or nothing to do (hardware: one explicit goal).
 * RETURN: back to the start pose through the robot. SEQUENCE: on from here.
 * *lost: the live points could not be had (the goal is not run). */
static mv_status before_goal(ctl_task *t, ctl_cell *cell, eval_world *w, const eval_reach_options *o, int k,
                             eval_reach_result *r, int *lost)
{
    *lost = 0;
    if (o->between == CTL_BETWEEN_RETURN) {
        mv_status s = ctl_task_return(t, cell, &r->return_steps[k]);
        if (s == MV_ERR_STATE) {
            *lost = 1;
            return MV_OK;
        }
        return s;
    }
    if (o->between == CTL_BETWEEN_SEQUENCE) {
        if (k == 0) /* ctl_task_begin left the live points seeded on this frame */
            return MV_OK;
        mv_status s = ctl_task_carry_on(t, cell);
        if (s == MV_ERR_STATE) {
            *lost = 1;
            return MV_OK;
        }
        return s;
    }
    if (!w->sim)
        return MV_OK;
    mv_status s = eval_world_reset(w);
    if (s == MV_OK) {
        ctl_cell_mark_start(cell);
        s = ctl_task_restart_at_first_frame(t, cell);
    }
    return s;
}

mv_status eval_reach(ctl_task *t, ctl_cell *cell, eval_world *w, const eval_reach_options *o, eval_reach_result *r)
{
    memset(r, 0, sizeof *r);
    double t0 = mv_clock_now_s();
    if (!o->has_goal && !w->sim)
        return MV_FAIL(MV_ERR_UNSUPPORTED, "the goal set is made from ground truth: give --goal U,V,DEPTH_MM");
    /* An image-plane goal has no depth to check: give it a nominal one. */
    const double probe[3] = {o->goal[0], o->goal[1], o->goal_2d ? 1.0 : o->goal[2]};
    if (o->has_goal && !eval_goal_in_image(cell->width, cell->height, probe, 0.0))
        return MV_FAIL(MV_ERR_ARG, "--goal %g,%g,%g lies outside the %dx%d image (or has no depth)", o->goal[0],
                       o->goal[1], o->goal[2], cell->width, cell->height);
    /* The pose the arm is in now is where every goal's set is made around,
     * and where RETURN goes back to. */
    ctl_cell_mark_start(cell);
    sim_point ee0 = {0};
    mv_status s;
    if (o->between != CTL_BETWEEN_RESET && w->sim && (s = eval_world_ee(w, &ee0)) != MV_OK)
        return s;
    judge_ctx jc = {w, r};
    if (!t->p.source && w->sim) {
        t->on_recognised = judge_recognition;
        t->on_recognised_ctx = &jc;
    }
    s = eval_reach_goals(t, cell, w, o, r, ee0, t0);
    t->on_recognised = NULL; /* jc is this call's */
    t->on_recognised_ctx = NULL;
    return s;
}

/* eval_reach from ctl_task_begin on. */
static mv_status eval_reach_goals(ctl_task *t, ctl_cell *cell, eval_world *w, const eval_reach_options *o,
                                  eval_reach_result *r, sim_point ee0, double t0)
{
    mv_status s = ctl_task_begin(t, cell);
    if (s != MV_OK)
        return s;
    /* Right after exploration, before anything moves or resets. */
    if (!t->p.source && w->sim)
        r->have_recog = eval_recog(cell, w, 0, &t->res, &r->recog) == MV_OK;
    r->first_recog_tip = !t->p.source && t->res.mrcp_source == RECOG_MRCP_TIP;
    r->n = o->has_goal ? 1 : o->goals;
    trace_ctx tc = {w, t};
    const int trace = w->sim && getenv("MV_REACH_TRACE") != NULL;
    for (int k = 0; k < r->n; k++) {
        /* RESET and RETURN: every goal from the initial position; MAVRIC
         * explored from there, so the first goal starts from it too. */
        int lost;
        r->start_error_cm[k] = NAN;
        if ((s = before_goal(t, cell, w, o, k, r, &lost)) != MV_OK)
            return s;
        if (k == 0 && o->between == CTL_BETWEEN_RESET && w->sim && (s = eval_world_ee(w, &ee0)) != MV_OK)
            return s;
        sim_point here;
        if (o->between == CTL_BETWEEN_RETURN && w->sim && eval_world_ee(w, &here) == MV_OK)
            r->start_error_cm[k] = eval_dist_cm(here.world, ee0.world);
        eval_goal *g = &r->goal[k];
        if (o->has_goal) {
            memset(g, 0, sizeof *g);
            memcpy(g->cam, o->goal, sizeof g->cam);
        } else {
            eval_goal_make(w, &ee0, k, o->radius_m, g);
        }
        r->error_cm[k] = r->s_off_px[k] = r->s_off_depth_mm[k] = r->s_off_cm[k] = r->s_goal_cm[k] = NAN;
        r->in_image[k] = o->has_goal ? 1 : eval_goal_in_image(cell->width, cell->height, g->cam, 0.0);
        if (!r->in_image[k]) {
            fprintf(stderr, "mavric: reach: goal %d (%.0f, %.0f) lies outside the image: skipped\n", k, g->cam[0],
                    g->cam[1]);
            r->res[k].end = CTL_END_GAVE_UP;
            continue;
        }
        if (lost) {
            fprintf(stderr, "mavric: reach: goal %d: the live points are lost: not run\n", k);
            r->res[k].end = CTL_END_LOST;
        } else if ((s = ctl_task_goal(t, cell, g->cam, k, trace ? trace_step : NULL, trace ? &tc : NULL,
                                      &r->res[k])) != MV_OK) {
            return s;
        }
        if (r->res[k].end == CTL_END_FAULT)
            return MV_ERR_DEVICE;
        sim_point ee;
        r->s_off_px[k] = r->s_off_depth_mm[k] = NAN;
        if (w->sim && !o->has_goal && eval_world_ee(w, &ee) == MV_OK) {
            r->error_cm[k] = eval_dist_cm(ee.world, g->world);
            if (r->res[k].end != CTL_END_LOST) {
                r->s_off_px[k] = hypot(r->res[k].S[0] - ee.u, r->res[k].S[1] - ee.v);
                r->s_off_depth_mm[k] = r->res[k].S[2] - 1e3 * ee.depth_m;
                double S_cam[3], G_cam[3];
                if (r->res[k].S[2] > 0 && g->cam[2] > 0) {
                    back_project(w, r->res[k].S, S_cam);
                    back_project(w, g->cam, G_cam);
                    r->s_off_cm[k] = eval_dist_cm(S_cam, ee.cam);
                    r->s_goal_cm[k] = eval_dist_cm(S_cam, G_cam);
                }
            }
        }
        if (t->p.progress && isfinite(r->error_cm[k]))
            fprintf(stderr, "reach: goal %d/%d: %s after %d steps, error %.2f cm\n", k + 1, r->n,
                    ctl_end_str(r->res[k].end), r->res[k].steps, r->error_cm[k]);
        else if (t->p.progress) /* a given goal: where it is in the world is not known */
            fprintf(stderr, "reach: goal %d/%d: %s after %d steps, %.1f px from it in the image\n", k + 1, r->n,
                    ctl_end_str(r->res[k].end), r->res[k].steps, r->res[k].err_px);
    }
    int early = 0;
    for (int k = 0; k < r->n; k++)
        early += r->res[k].end == CTL_END_CONVERGED;
    r->etr = r->n ? (double)early / r->n : NAN;
    r->median_error_cm = eval_median(r->error_cm, r->n);
    r->ms = 1e3 * (mv_clock_now_s() - t0);
    return MV_OK;
}
