#include "eval/eval_follow_pose.h"

#include <math.h>
#include <string.h>

#include "eval/eval_point.h"
#include "eval/eval_pose.h"
#include "eval/eval_reach.h"

/* The true tip (projection and world) and direction now. */
static mv_status truth(const eval_world *w, const sim_anchor *a, int na, double tip_px[2], double dir[3])
{
    sim_point ee;
    mv_status s = eval_world_ee(w, &ee);
    if (s != MV_OK)
        return s;
    double sw[3], sc[3];
    eval_point_true(w, a, na, sw, sc);
    tip_px[0] = ee.u;
    tip_px[1] = ee.v;
    for (int k = 0; k < 3; k++)
        dir[k] = ee.world[k] - sw[k];
    return MV_OK;
}

mv_status eval_follow_pose(ctl_task *t, ctl_cell *cell, eval_world *w, double (*path)[2], int n_path,
                           const eval_follow_pose_options *o, eval_follow_pose_result *r)
{
    memset(r, 0, sizeof *r);
    if (!t || !cell || !w || !w->sim || !path || n_path < 1 || n_path > EVAL_MAX_PATH || !o)
        return MV_FAIL(MV_ERR_ARG, "need a begun task, a simulator, a path and options");
    r->n_path = n_path;
    ctl_pose_second sec;
    mv_status s = ctl_pose_select(t->rec, &t->res, &o->select, &sec);
    if (s != MV_OK)
        return s;
    r->second_n = sec.n;
    r->second_dist_px = sec.dist0_px;
    /* The second point's particles on the frame the arm is at (the last of
     * the exploration): anchored there, and seeded there. */
    sim_anchor a[RECOG_MAX_TOP_K];
    int na = 0;
    for (int i = 0; i < sec.n; i++)
        if (eval_point_anchor(w, sec.u[i], sec.v[i], &a[na]) == MV_OK && a[na].arm == 0)
            na++;
    r->anchored_on_arm = na;
    if (na == 0)
        return MV_FAIL(MV_ERR_STATE, "none of the second point's particles lies on the driven arm");
    ctl_pose *ps = NULL;
    ctl_pose_params pp = ctl_pose_params_default();
    pp.m = 4;
    pp.tol_px = o->tol_px * M_SQRT2; /* each point within tol_px in the rms */
    if (o->keep) {
        if ((s = ctl_pose_create(&pp, t->sr, cell, &ps)) != MV_OK)
            return s;
        if ((s = ctl_pose_seed(ps, cell, sec.u, sec.v, sec.n)) != MV_OK)
            goto out;
    }
    ctl_goal_result gr;
    double S[4], off[2] = {0, 0};
    if (o->keep) {
        /* Pen up: a short detour (the probes) and back, the tool as it is. */
        ctl_pose_last(ps, t->sr, S);
        off[0] = S[2] - S[0];
        off[1] = S[3] - S[1];
        const double detour[4] = {path[0][0] - 10, path[0][1] + 10, path[0][0] - 10 + off[0],
                                  path[0][1] + 10 + off[1]};
        const double start[4] = {path[0][0], path[0][1], path[0][0] + off[0], path[0][1] + off[1]};
        s = ctl_pose_goal(ps, t->sr, cell, detour, -1, &gr);
        if (s == MV_OK)
            s = ctl_pose_goal(ps, t->sr, cell, start, 0, &gr);
    } else {
        const double detour[2] = {path[0][0] - 10.0, path[0][1] + 10.0};
        s = ctl_task_goal(t, cell, detour, -1, NULL, NULL, &gr);
        if (s == MV_OK)
            s = ctl_task_goal(t, cell, path[0], 0, NULL, NULL, &gr);
    }
    if (s != MV_OK)
        goto out;
    r->end = gr.end;
    if (gr.end != CTL_END_CONVERGED && gr.end != CTL_END_GAVE_UP)
        goto out;
    /* Pen down: the offset of the true tip from the MRCP, and the direction. */
    double tip0[2], dir0[3], Sm[3];
    if ((s = truth(w, a, na, tip0, dir0)) != MV_OK)
        goto out;
    ctl_servo_last(t->sr, Sm, NULL);
    const double corr[2] = {tip0[0] - Sm[0], tip0[1] - Sm[1]};
    ctl_servo_hold_tip(t->sr, 1);
    double s2 = 0;
    int n = 0;
    for (int k = 1; k < n_path; k++) {
        if (o->keep) {
            const double G[4] = {path[k][0], path[k][1], path[k][0] + off[0], path[k][1] + off[1]};
            s = ctl_pose_goal(ps, t->sr, cell, G, k, &gr);
        } else {
            s = ctl_task_goal(t, cell, path[k], k, NULL, NULL, &gr);
        }
        if (s != MV_OK)
            break;
        r->steps += gr.steps;
        r->end = gr.end;
        if (gr.end == CTL_END_CONVERGED)
            r->waypoints_reached++;
        else if (gr.end != CTL_END_GAVE_UP)
            break;
        double tip[2], dir[3];
        if ((s = truth(w, a, na, tip, dir)) != MV_OK)
            break;
        const double p[2] = {tip[0] - corr[0], tip[1] - corr[1]};
        const double d = eval_path_distance((const double(*)[2])path, n_path, p);
        s2 += d * d;
        r->max_px = fmax(r->max_px, d);
        r->dir_deg[n++] = eval_pose_angle_deg(dir, dir0);
    }
    ctl_servo_hold_tip(t->sr, 0);
    if (s != MV_OK)
        goto out;
    r->rms_px = n ? sqrt(s2 / n) : NAN;
    for (int k = 0; k < n; k++)
        r->max_dir_deg = fmax(r->max_dir_deg, r->dir_deg[k]);
    r->median_dir_deg = n ? eval_median(r->dir_deg, n) : NAN;
out:
    ctl_pose_destroy(ps);
    return s;
}
