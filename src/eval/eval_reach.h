/* 3-D point reaching (paper, sec. IV-B, Table I): 9 goals around the
 * end-effector's initial position, with early
 * termination within 5 px of the goal and at most 150 steps. Measured: the
 * 3-D distance of the true end-effector point from the goal at the end
 * (cm), whether the run terminated early, and the steps taken.
 * Between goals (control/ctl_task.h, ctl_between): RESET puts the simulated
 * cell back to its first frame, so every goal starts bit-exactly from the
 * initial position (the ideal cell's tables); RETURN drives the arm back to
 * the start pose and tracks the live points through it; SEQUENCE runs the
 * goals one after the other from where the last ended. */
#ifndef MV_EVAL_EVAL_REACH_H
#define MV_EVAL_EVAL_REACH_H

#include "control/ctl_task.h"
#include "eval/eval_goals.h"
#include "eval/eval_recog.h"

#define EVAL_MAX_RECOGS 32 /* recognitions judged per run (1 + CTL_TASK_MAX_EVENTS would all fit) */

typedef struct {
    int goals;           /* 1..EVAL_MAX_GOALS (9) */
    double radius_m;     /* distance of the goals from the end-effector (0.15) */
    int has_goal;        /* 1: one explicit goal `goal` instead of the set */
    double goal[3];      /* u px, v px, depth mm (unused for an image-plane goal) */
    int goal_2d;         /* 1: `goal` is (u, v) only: an image-plane goal (the task servos m = 2) */
    ctl_between between; /* what happens before each goal (RESET: 0) */
} eval_reach_options;

typedef struct {
    int n;
    eval_goal goal[EVAL_MAX_GOALS];
    ctl_goal_result res[EVAL_MAX_GOALS];
    int return_steps[EVAL_MAX_GOALS];  /* RETURN: actions of the drive back before the goal (and re-explorations) */
    double start_error_cm[EVAL_MAX_GOALS]; /* RETURN: the true end-effector's distance from its initial position
                                            * when the goal began (NaN otherwise, or without a simulator) */
    double error_cm[EVAL_MAX_GOALS];   /* NaN when unknown (no simulator, or skipped) */
    /* Where the controller's S* was at the goal's end against the true
     * end-effector (simulator, set goals only; NaN otherwise): image
     * distance, px, and depth S* minus true, mm. */
    double s_off_px[EVAL_MAX_GOALS], s_off_depth_mm[EVAL_MAX_GOALS];
    /* The same split in 3-D (cm), S* back-projected with the simulated
     * camera's pinhole model as eval_recog does the MRCP (NaN as above):
     * s_off_cm, S* from the true end-effector (what recognition and the
     * live tracker got wrong); s_goal_cm, S* from the goal (what the servo
     * left). error_cm is at most their sum (for a fixed camera). */
    double s_off_cm[EVAL_MAX_GOALS], s_goal_cm[EVAL_MAX_GOALS];
    int in_image[EVAL_MAX_GOALS];
    double median_error_cm, etr;
    double ms;                         /* wall time of the whole run */
    eval_recog_result recog;           /* the first recognition against ground truth (MAVRIC, sim) */
    int have_recog;
    /* Every recognition in order (0: the first; the later ones after a tool
     * change or lost points: ctl_task.events[].recognition), judged when the
     * live points were seeded from it (MAVRIC, sim; NaN when not known):
     * its MRCP against the true end-effector then, the tool held then (cm,
     * and px in the image), and the live S* seeded from it against the same
     * (px); and where its MRCP came from (recog_result.mrcp_source, tip_reject). */
    int n_recogs;
    double recog_error_cm[EVAL_MAX_RECOGS], recog_error_px[EVAL_MAX_RECOGS], recog_s_off_px[EVAL_MAX_RECOGS];
    int recog_tip[EVAL_MAX_RECOGS], recog_tip_reject[EVAL_MAX_RECOGS];
    int first_recog_tip;               /* 1: that recognition's MRCP is its tip walk's (RECOG_MRCP_TIP) */
} eval_reach_result;

/* Runs every goal with the task's controller (ctl_task_begin is done here).
 * MV_ERR_ARG (reported) for an explicit goal outside the image; a robot or
 * camera fault ends the run with that status, robot stopped. */
mv_status eval_reach(ctl_task *t, ctl_cell *cell, eval_world *w, const eval_reach_options *o, eval_reach_result *r);

/* Median of the finite values of x[0..n-1] (NaN when none). */
double eval_median(const double *x, int n);

#endif
