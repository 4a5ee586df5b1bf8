/* Reaching with any point of the body (docs/results/any-point.md): the
 * servo brings the point the task was given (ctl_task_params.point: a
 * link's control point, or the particles nearest a pixel) to goals that
 * the point can reach, and the evaluation measures how far the true point
 * ends from them. Simulator only, goals reset to the first frame.
 *
 * The true point: each particle of the point is anchored to the surface it
 * shows on the first frame (sim_gt_anchor_at, where recognition saw it at
 * frame 0; a corner on the arm's silhouette whose pixel shows what lies
 * behind is anchored on the arm's nearest pixel within EVAL_BODY_RADIUS_PX);
 * the point is the mean of those anchored surface points on the driven arm,
 * as S* is the mean of the tracked particles. A particle on no part of the
 * arm within that radius (a corner of the table the arm's edge dragged
 * along) is no point of the body and is left out of the truth (counted:
 * particles - anchored_on_arm).
 *
 * The goals: from the first frame, the arm is driven in the simulator
 * (ground truth's hands, never the controller's) by a joint offset drawn
 * uniformly in [-joint_rad, joint_rad] per joint from the options' seed;
 * the anchored points' mean there is the goal (world, m), handed to the
 * controller as the mean of their (u, v, depth) in the camera. A draw whose
 * goal lies within min_dist_m of the start, or outside the image, is drawn
 * again (at most EVAL_POINT_DRAWS times). The cell is then reset to the
 * first frame, and every goal starts from there. */
#ifndef MV_EVAL_EVAL_POINT_H
#define MV_EVAL_EVAL_POINT_H

#include <stdint.h>

#include "control/ctl_task.h"
#include "eval/eval_goals.h"
#include "eval/eval_world.h"

#define EVAL_POINT_DRAWS 20

typedef struct {
    int goals;          /* 1..EVAL_MAX_GOALS */
    double joint_rad;   /* the goal poses' joint offsets at most (0.3) */
    double min_dist_m;  /* a goal at least this far from the point's start (0.03) */
    uint64_t seed;      /* the draws */
    /* Called once after the first recognition (may be NULL): pictures. */
    void (*recognised)(void *ctx, const ctl_task *t);
    void *ctx;
} eval_point_options;

void eval_point_options_default(eval_point_options *o);

typedef struct {
    int n;
    int link;                          /* the point's link (ctl_point_set.link) */
    int links;                         /* links recognition numbered */
    int particles, anchored_on_arm;    /* the point's particles, and how many are on the driven arm (the truth) */
    eval_goal goal[EVAL_MAX_GOALS];    /* world: the true point's goal; cam: what the controller got */
    double goal_dist_cm[EVAL_MAX_GOALS]; /* the goal's distance from the point's start */
    ctl_goal_result res[EVAL_MAX_GOALS];
    double error_cm[EVAL_MAX_GOALS];   /* the true point's distance from the goal at the end */
    double median_error_cm, etr;
    double ms;
} eval_point_result;

/* Runs ctl_task_begin (exploration, recognition, the point's particles) and
 * every goal. MV_ERR_UNSUPPORTED without a simulator or a reset; a robot or
 * camera fault ends the run with that status, robot stopped. */
mv_status eval_point(ctl_task *t, ctl_cell *cell, eval_world *w, const eval_point_options *o, eval_point_result *r);

/* The true point of `n` anchors now: the mean of their world positions and
 * of their (u, v, depth mm) in the last render's camera. */
void eval_point_true(const eval_world *w, const sim_anchor *a, int n, double world[3], double cam[3]);

/* The surface a particle seen at (u, v) follows (see above: a silhouette
 * corner goes to the driven arm's nearest pixel within EVAL_BODY_RADIUS_PX),
 * on the last render. */
mv_status eval_point_anchor(const eval_world *w, double u, double v, sim_anchor *out);

/* Ground truth's render of the world as it is (no frame goes to the cell). */
mv_status eval_point_render(eval_world *w);
/* From the first frame (a reset world), drives the simulated arm by joint
 * offsets dq over 2 s, stops it and renders it there: a goal pose, reached
 * by ground truth's hands, never the controller's. */
mv_status eval_point_drive(eval_world *w, const double *dq, int dof);

#endif
