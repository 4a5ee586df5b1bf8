/* Reaching a pose: the tool's tip and its direction (docs/results/any-point.md,
 * control/ctl_pose.h). Simulator only, every goal from the first
 * frame (a reset).
 *
 * The goals are poses the arm reached: from the first frame the arm is
 * driven in the simulator (ground truth's hands, never the controller's) by
 * a joint offset drawn uniformly in [-joint_rad, joint_rad] per joint; a
 * draw is kept when the tip moved at least min_dist_m, the tool turned at
 * least min_turn_deg and both points stay in the image (at most
 * EVAL_POINT_DRAWS draws). The controller gets the true tip's (u, v, depth)
 * there and the second point's: the mean of its particles' surface anchors
 * (eval_point_anchor, where recognition saw them on the first frame).
 *
 * Judged on ground truth: the tip error is the true end-effector's distance
 * from the goal's (cm); the direction is the unit vector from the second
 * point's true position to the true tip, and its error the angle between it
 * at the end and at the goal (degrees). Position-only reaching (the tip
 * servoed in 3-D alone, ctl_task_goal) runs on the same goals and is judged
 * the same way, for comparison. */
#ifndef MV_EVAL_EVAL_POSE_H
#define MV_EVAL_EVAL_POSE_H

#include <stdint.h>

#include "control/ctl_pose.h"
#include "control/ctl_task.h"
#include "eval/eval_goals.h"
#include "eval/eval_world.h"

typedef struct {
    int goals;            /* 1..EVAL_MAX_GOALS */
    double joint_rad;     /* the goal poses' joint offsets at most (0.3) */
    double min_dist_m;    /* the tip at least this far from its start (0.03) */
    double min_turn_deg;  /* the tool turned at least this much (5) */
    uint64_t seed;        /* the draws */
    int position_only;    /* 1: servo the tip alone (the comparison) */
    ctl_pose_select_params select;
    ctl_pose_params pose;
} eval_pose_options;

void eval_pose_options_default(eval_pose_options *o);

typedef struct {
    int n;
    ctl_pose_second second;             /* the second point recognition gave */
    int anchored_on_arm;                /* of its particles, on the driven arm on the first frame */
    double lever_cm;                    /* the true distance between tip and second point, first frame */
    double goal_tip_cam[EVAL_MAX_GOALS][3], goal_second_cam[EVAL_MAX_GOALS][3];
    double goal_dist_cm[EVAL_MAX_GOALS];  /* the tip's goal from its start */
    double goal_turn_deg[EVAL_MAX_GOALS]; /* the goal direction from the start's */
    ctl_goal_result res[EVAL_MAX_GOALS];
    double error_cm[EVAL_MAX_GOALS];      /* the true tip from the goal's at the end */
    double dir_error_deg[EVAL_MAX_GOALS]; /* the true direction from the goal's at the end */
    double median_error_cm, median_direction_error_deg, etr;
    double ms;
} eval_pose_result;

/* Runs ctl_task_begin (exploration, recognition), chooses the second point,
 * draws the goals and runs each. MV_ERR_UNSUPPORTED without a simulator or
 * a reset; MV_ERR_STATE when no second point qualifies or lies on the arm;
 * a robot or camera fault ends the run, robot stopped. */
mv_status eval_pose(ctl_task *t, ctl_cell *cell, eval_world *w, const eval_pose_options *o, eval_pose_result *r);

/* The angle between two 3-D directions, degrees (NaN for a zero vector). */
double eval_pose_angle_deg(const double a[3], const double b[3]);

#endif
