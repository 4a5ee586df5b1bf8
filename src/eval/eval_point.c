#include "eval/eval_point.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "common/mv_clock.h"
#include "eval/eval_goals.h"
#include "common/mv_rng.h"
#include "eval/eval_reach.h"
#include "eval/eval_recog.h"

/* The goal drive: the offset is covered in this long, well inside every
 * joint's velocity bound (0.3 rad / 2 s = 0.15 rad/s). */
#define DRIVE_S 2.0

void eval_point_options_default(eval_point_options *o)
{
    memset(o, 0, sizeof *o);
    o->goals = EVAL_MAX_GOALS;
    o->joint_rad = 0.3;
    o->min_dist_m = 0.03;
    o->seed = 1;
}

void eval_point_true(const eval_world *w, const sim_anchor *a, int n, double world[3], double cam[3])
{
    for (int k = 0; k < 3; k++)
        world[k] = cam[k] = 0;
    for (int i = 0; i < n; i++) {
        sim_point p;
        sim_gt_anchor_project(w->sim, &a[i], &p);
        for (int k = 0; k < 3; k++)
            world[k] += p.world[k] / n;
        cam[0] += p.u / n;
        cam[1] += p.v / n;
        cam[2] += 1e3 * p.depth_m / n;
    }
}

/* The surface a particle at (u, v) follows: a corner lies on a silhouette,
 * so when the pixel itself does not show the driven arm, the nearest pixel
 * within EVAL_BODY_RADIUS_PX that does (as eval_recog counts body points);
 * else what the pixel shows. */
mv_status eval_point_anchor(const eval_world *w, double u, double v, sim_anchor *out)
{
    if (sim_label_arm(sim_gt_label_at(w->sim, u, v)) != 0) {
        double best = INFINITY, bu = u, bv = v;
        for (int dy = -EVAL_BODY_RADIUS_PX; dy <= EVAL_BODY_RADIUS_PX; dy++)
            for (int dx = -EVAL_BODY_RADIUS_PX; dx <= EVAL_BODY_RADIUS_PX; dx++) {
                const double d = hypot(dx, dy);
                if (d <= EVAL_BODY_RADIUS_PX && d < best && sim_label_arm(sim_gt_label_at(w->sim, u + dx, v + dy)) == 0) {
                    best = d;
                    bu = u + dx;
                    bv = v + dy;
                }
            }
        u = bu;
        v = bv;
    }
    return sim_gt_anchor_at(w->sim, u, v, out);
}

/* Ground truth's render of the world as it is (no frame goes to the cell). */
mv_status eval_point_render(eval_world *w)
{
    sim_frame f;
    memset(&f, 0, sizeof f);
    return sim_render(w->sim, &f);
}

mv_status eval_point_drive(eval_world *w, const double *dq, int dof)
{
    mv_status s = eval_world_reset(w);
    if (s != MV_OK)
        return s;
    double vel[MV_MAX_DOF] = {0}, zero[MV_MAX_DOF] = {0};
    for (int j = 0; j < dof; j++)
        vel[j] = dq[j] / DRIVE_S;
    if ((s = sim_set_velocity(w->sim, 0, vel)) != MV_OK || (s = sim_step(w->sim, DRIVE_S)) != MV_OK ||
        (s = sim_set_velocity(w->sim, 0, zero)) != MV_OK)
        return s;
    return eval_point_render(w);
}

/* From the first frame, drives the arm by dq in the simulator and returns
 * the true point there. */
static mv_status drive_to(eval_world *w, const sim_anchor *a, int n, const double *dq, int dof, double world[3],
                          double cam[3])
{
    mv_status s = eval_point_drive(w, dq, dof);
    if (s != MV_OK)
        return s;
    eval_point_true(w, a, n, world, cam);
    return MV_OK;
}

mv_status eval_point(ctl_task *t, ctl_cell *cell, eval_world *w, const eval_point_options *o, eval_point_result *r)
{
    memset(r, 0, sizeof *r);
    const double t0 = mv_clock_now_s();
    if (!w->sim || !w->reset)
        return MV_FAIL(MV_ERR_UNSUPPORTED, "reaching with a body point is evaluated on the simulator");
    if (o->goals < 1 || o->goals > EVAL_MAX_GOALS)
        return MV_FAIL(MV_ERR_ARG, "goals %d must be 1..%d", o->goals, EVAL_MAX_GOALS);
    ctl_cell_mark_start(cell);
    mv_status s = ctl_task_begin(t, cell);
    if (s != MV_OK)
        return s;
    if (o->recognised)
        o->recognised(o->ctx, t);
    r->link = t->point0.link;
    ctl_link links[CTL_POINT_MAX_LINKS];
    r->links = ctl_point_links(&t->res, t->p.recog.top_k, links, CTL_POINT_MAX_LINKS);

    /* Anchors where recognition saw the particles on the first frame. */
    if ((s = eval_world_reset(w)) != MV_OK || (s = eval_point_render(w)) != MV_OK)
        return s;
    sim_anchor a[RECOG_MAX_TOP_K];
    int na = 0;
    for (int i = 0; i < t->n_top; i++)
        if (eval_point_anchor(w, t->u0[i], t->v0[i], &a[na]) == MV_OK && a[na].arm == 0)
            na++;
    r->particles = t->n_top;
    r->anchored_on_arm = na;
    if (na == 0)
        return MV_FAIL(MV_ERR_STATE, "none of the point's %d particles lies on the driven arm on the first frame",
                       t->n_top);
    double start_world[3], start_cam[3];
    eval_point_true(w, a, na, start_world, start_cam);

    /* The goals, each a pose the arm reached. */
    mv_rng rng;
    mv_rng_seed2(&rng, o->seed, 0x706f696e74ull /* "point" */);
    r->n = o->goals;
    for (int k = 0; k < r->n; k++) {
        eval_goal *g = &r->goal[k];
        int ok = 0;
        for (int draw = 0; draw < EVAL_POINT_DRAWS && !ok; draw++) {
            double dq[MV_MAX_DOF];
            for (int j = 0; j < cell->dof; j++)
                dq[j] = mv_rng_range(&rng, -o->joint_rad, o->joint_rad);
            if ((s = drive_to(w, a, na, dq, cell->dof, g->world, g->cam)) != MV_OK)
                return s;
            ok = eval_dist_cm(g->world, start_world) >= 100.0 * o->min_dist_m &&
                 eval_goal_in_image(cell->width, cell->height, g->cam, 0.0);
        }
        if (!ok)
            return MV_FAIL(MV_ERR_STATE, "goal %d: no pose in %d draws moved the point %.0f cm in view", k,
                           EVAL_POINT_DRAWS, 100.0 * o->min_dist_m);
        r->goal_dist_cm[k] = eval_dist_cm(g->world, start_world);
    }

    for (int k = 0; k < r->n; k++) {
        r->error_cm[k] = NAN;
        if ((s = eval_world_reset(w)) != MV_OK)
            return s;
        ctl_cell_mark_start(cell);
        if ((s = ctl_task_restart_at_first_frame(t, cell)) != MV_OK)
            return s;
        if ((s = ctl_task_goal(t, cell, r->goal[k].cam, k, NULL, NULL, &r->res[k])) != MV_OK)
            return s;
        if (r->res[k].end == CTL_END_FAULT)
            return MV_ERR_DEVICE;
        double now_world[3], now_cam[3];
        eval_point_true(w, a, na, now_world, now_cam);
        r->error_cm[k] = eval_dist_cm(now_world, r->goal[k].world);
        if (t->p.progress)
            fprintf(stderr, "reach: point goal %d/%d (%.1f cm away): %s after %d steps, error %.2f cm\n", k + 1, r->n,
                    r->goal_dist_cm[k], ctl_end_str(r->res[k].end), r->res[k].steps, r->error_cm[k]);
    }
    int early = 0;
    for (int k = 0; k < r->n; k++)
        early += r->res[k].end == CTL_END_CONVERGED;
    r->etr = (double)early / r->n;
    r->median_error_cm = eval_median(r->error_cm, r->n);
    r->ms = 1e3 * (mv_clock_now_s() - t0);
    return MV_OK;
}
