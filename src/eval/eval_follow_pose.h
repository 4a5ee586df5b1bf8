/* Drawing the C while holding the tool's direction (follow --keep-direction,
 * docs/results/any-point.md): the tip (the MRCP) and the second point
 * of reach --pose (control/ctl_pose.h) are servoed together in the image
 * (m = 4): the tip through the waypoints, the second point through the same
 * waypoints shifted by its image offset from the tip at pen down, so that
 * the tool keeps the direction (and image length) it had there.
 *
 * Judged on ground truth at the end of every waypoint: the true direction
 * (the second point's anchored particles to the true end-effector, 3-D, as
 * eval_pose.h) against the one at pen down, degrees (median and max over
 * the waypoints), and the true tip's projection, offset-corrected as in
 * eval_follow.h, from the path (rms, max px). With keep = 0 the tip alone
 * is servoed (m = 2, the plain follow) and judged the same way. */
#ifndef MV_EVAL_EVAL_FOLLOW_POSE_H
#define MV_EVAL_EVAL_FOLLOW_POSE_H

#include "control/ctl_pose.h"
#include "control/ctl_task.h"
#include "eval/eval_follow.h"
#include "eval/eval_world.h"

typedef struct {
    int keep;             /* 1: hold the direction (m = 4); 0: the tip alone */
    double tol_px;        /* a waypoint reached within this, per point (the follow's --tol-px) */
    ctl_pose_select_params select;
} eval_follow_pose_options;

typedef struct {
    int n_path, waypoints_reached, steps;
    int second_n, anchored_on_arm;
    double second_dist_px;
    double rms_px, max_px;               /* the true tip's distance from the path at the waypoints' ends */
    double median_dir_deg, max_dir_deg;  /* the true direction's turn from pen down */
    double dir_deg[EVAL_MAX_PATH];
    ctl_end end;
} eval_follow_pose_result;

/* The task must have begun (ctl_task_begin) with servo m = 2 on a
 * simulator. */
mv_status eval_follow_pose(ctl_task *t, ctl_cell *cell, eval_world *w, double (*path)[2], int n_path,
                           const eval_follow_pose_options *o, eval_follow_pose_result *r);

#endif
