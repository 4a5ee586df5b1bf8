#include "eval/eval_pose.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common/mv_clock.h"
#include "eval/eval_goals.h"
#include "common/mv_rng.h"
#include "eval/eval_point.h"
#include "eval/eval_reach.h"

void eval_pose_options_default(eval_pose_options *o)
{
    memset(o, 0, sizeof *o);
    o->goals = EVAL_MAX_GOALS;
    o->joint_rad = 0.3;
    o->min_dist_m = 0.03;
    o->min_turn_deg = 5.0;
    o->seed = 1;
    o->select = ctl_pose_select_params_default();
    o->pose = ctl_pose_params_default();
}

double eval_pose_angle_deg(const double a[3], const double b[3])
{
    const double na = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
    const double nb = sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
    if (!(na > 0) || !(nb > 0))
        return NAN;
    /* atan2 of |a x b| and a.b: accurate at small angles, where acos is not */
    const double cx = a[1] * b[2] - a[2] * b[1], cy = a[2] * b[0] - a[0] * b[2], cz = a[0] * b[1] - a[1] * b[0];
    const double dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    return atan2(sqrt(cx * cx + cy * cy + cz * cz), dot) * 180.0 / M_PI;
}

/* The true pose now: the tip (world m; cam u, v, depth mm), the second
 * point's, and the direction second -> tip. */
typedef struct {
    double tip_world[3], tip_cam[3], sec_world[3], sec_cam[3], dir[3];
} true_pose;

static mv_status pose_now(const eval_world *w, const sim_anchor *a, int n, true_pose *p)
{
    sim_point ee;
    mv_status s = eval_world_ee(w, &ee);
    if (s != MV_OK)
        return s;
    memcpy(p->tip_world, ee.world, sizeof p->tip_world);
    p->tip_cam[0] = ee.u;
    p->tip_cam[1] = ee.v;
    p->tip_cam[2] = 1e3 * ee.depth_m;
    eval_point_true(w, a, n, p->sec_world, p->sec_cam);
    for (int k = 0; k < 3; k++)
        p->dir[k] = p->tip_world[k] - p->sec_world[k];
    return MV_OK;
}

static mv_status drive_to(eval_world *w, const sim_anchor *a, int n, const double *dq, int dof, true_pose *p)
{
    mv_status s = eval_point_drive(w, dq, dof);
    return s != MV_OK ? s : pose_now(w, a, n, p);
}

static double median_of(const double *x, int n)
{
    double tmp[EVAL_MAX_GOALS];
    memcpy(tmp, x, sizeof(double) * (size_t)n);
    return eval_median(tmp, n);
}

mv_status eval_pose(ctl_task *t, ctl_cell *cell, eval_world *w, const eval_pose_options *o, eval_pose_result *r)
{
    memset(r, 0, sizeof *r);
    const double t0 = mv_clock_now_s();
    if (!w->sim || !w->reset)
        return MV_FAIL(MV_ERR_UNSUPPORTED, "pose reaching is evaluated on the simulator");
    if (o->goals < 1 || o->goals > EVAL_MAX_GOALS)
        return MV_FAIL(MV_ERR_ARG, "goals %d must be 1..%d", o->goals, EVAL_MAX_GOALS);
    if (t->p.source || t->p.point.kind != CTL_POINT_MRCP)
        return MV_FAIL(MV_ERR_ARG, "pose reaching servos MAVRIC's MRCP as the tip");
    ctl_cell_mark_start(cell);
    mv_status s = ctl_task_begin(t, cell);
    if (s != MV_OK)
        return s;
    if ((s = ctl_pose_select(t->rec, &t->res, &o->select, &r->second)) != MV_OK)
        return s;
    ctl_pose *ps = NULL;
    if (!o->position_only && (s = ctl_pose_create(&o->pose, t->sr, cell, &ps)) != MV_OK)
        return s;

    /* The second point's anchors where recognition saw it on the first frame. */
    sim_anchor a[RECOG_MAX_TOP_K];
    int na = 0;
    if ((s = eval_world_reset(w)) != MV_OK || (s = eval_point_render(w)) != MV_OK)
        goto out;
    for (int i = 0; i < r->second.n; i++)
        if (eval_point_anchor(w, r->second.u0[i], r->second.v0[i], &a[na]) == MV_OK && a[na].arm == 0)
            na++;
    r->anchored_on_arm = na;
    /* MV_POSE_DEBUG: which parts (ground truth's labels) the second point lies on, for diagnosis */
    if (getenv("MV_POSE_DEBUG")) {
        fprintf(stderr, "pose-debug motion_px %.2f second d %.1f L %.1f parts", t->res.motion_px, r->second.dist0_px,
                r->second.length_px);
        for (int i = 0; i < r->second.n; i++)
            fprintf(stderr, " %d", sim_label_part(sim_gt_label_at(w->sim, r->second.u0[i], r->second.v0[i])));
        fprintf(stderr, "\n");
    }
    if (na == 0) {
        s = MV_FAIL(MV_ERR_STATE, "none of the second point's %d particles lies on the driven arm", r->second.n);
        goto out;
    }
    true_pose start;
    if ((s = pose_now(w, a, na, &start)) != MV_OK)
        goto out;
    r->lever_cm = eval_dist_cm(start.tip_world, start.sec_world);

    /* The goals, each a pose the arm reached. */
    true_pose goal[EVAL_MAX_GOALS];
    mv_rng rng;
    mv_rng_seed2(&rng, o->seed, 0x706f7365ull /* "pose" */);
    r->n = o->goals;
    for (int k = 0; k < r->n; k++) {
        int ok = 0;
        for (int draw = 0; draw < EVAL_POINT_DRAWS && !ok; draw++) {
            double dq[MV_MAX_DOF];
            for (int j = 0; j < cell->dof; j++)
                dq[j] = mv_rng_range(&rng, -o->joint_rad, o->joint_rad);
            if ((s = drive_to(w, a, na, dq, cell->dof, &goal[k])) != MV_OK)
                goto out;
            ok = eval_dist_cm(goal[k].tip_world, start.tip_world) >= 100.0 * o->min_dist_m &&
                 eval_pose_angle_deg(goal[k].dir, start.dir) >= o->min_turn_deg &&
                 eval_goal_in_image(cell->width, cell->height, goal[k].tip_cam, 0.0) &&
                 eval_goal_in_image(cell->width, cell->height, goal[k].sec_cam, 0.0);
        }
        if (!ok) {
            s = MV_FAIL(MV_ERR_STATE, "goal %d: no pose in %d draws moved the tip %.0f cm and turned the tool %.0f deg "
                                      "in view", k, EVAL_POINT_DRAWS, 100.0 * o->min_dist_m, o->min_turn_deg);
            goto out;
        }
        memcpy(r->goal_tip_cam[k], goal[k].tip_cam, sizeof goal[k].tip_cam);
        memcpy(r->goal_second_cam[k], goal[k].sec_cam, sizeof goal[k].sec_cam);
        r->goal_dist_cm[k] = eval_dist_cm(goal[k].tip_world, start.tip_world);
        r->goal_turn_deg[k] = eval_pose_angle_deg(goal[k].dir, start.dir);
    }

    for (int k = 0; k < r->n; k++) {
        r->error_cm[k] = r->dir_error_deg[k] = NAN;
        if ((s = eval_world_reset(w)) != MV_OK)
            goto out;
        ctl_cell_mark_start(cell);
        if ((s = ctl_task_restart_at_first_frame(t, cell)) != MV_OK)
            goto out;
        if (o->position_only) {
            s = ctl_task_goal(t, cell, goal[k].tip_cam, k, NULL, NULL, &r->res[k]);
        } else {
            double G[CTL_POSE_M];
            memcpy(G, goal[k].tip_cam, 3 * sizeof(double));
            memcpy(G + 3, goal[k].sec_cam, 3 * sizeof(double));
            s = ctl_pose_seed(ps, cell, r->second.u0, r->second.v0, r->second.n);
            if (s == MV_OK)
                s = ctl_pose_goal(ps, t->sr, cell, G, k, &r->res[k]);
        }
        if (s != MV_OK)
            goto out;
        if (r->res[k].end == CTL_END_FAULT) {
            s = MV_ERR_DEVICE;
            goto out;
        }
        true_pose now;
        if ((s = pose_now(w, a, na, &now)) != MV_OK)
            goto out;
        r->error_cm[k] = eval_dist_cm(now.tip_world, goal[k].tip_world);
        r->dir_error_deg[k] = eval_pose_angle_deg(now.dir, goal[k].dir);
        if (t->p.progress)
            fprintf(stderr, "reach: pose goal %d/%d (%.1f cm, %.1f deg away): %s after %d steps, tip %.2f cm, "
                            "direction %.2f deg\n", k + 1, r->n, r->goal_dist_cm[k], r->goal_turn_deg[k],
                    ctl_end_str(r->res[k].end), r->res[k].steps, r->error_cm[k], r->dir_error_deg[k]);
    }
    int early = 0;
    for (int k = 0; k < r->n; k++)
        early += r->res[k].end == CTL_END_CONVERGED;
    r->etr = (double)early / r->n;
    r->median_error_cm = median_of(r->error_cm, r->n);
    r->median_direction_error_deg = median_of(r->dir_error_deg, r->n);
    r->ms = 1e3 * (mv_clock_now_s() - t0);
out:
    ctl_pose_destroy(ps);
    return s;
}
