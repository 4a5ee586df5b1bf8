/* One task's controller, as the task commands (reach, follow, imitate, eval)
 * run it: MAVRIC (self-recognition, then the servo on the live MRCP, with
 * self-recognition run again from where the arm is when too few of the
 * top-K points survive) or Oracle VS (the same servo on the true
 * end-effector). Paper, sec. III-B and IV-B. */
#ifndef MV_APP_EVAL_TASK_H
#define MV_APP_EVAL_TASK_H

#include "app/eval_recog.h"
#include "app/rig.h"
#include "app/servo_run.h"
#include "recog/recog.h"

typedef enum { TASK_MAVRIC = 0, TASK_ORACLE = 1 } task_method;

typedef struct {
    task_method method;
    servo_run_params servo;
    recog_params recog;    /* its sizes are set from the rig and the plan by task_create */
    explore_params explore;/* the self-recognition plan (the scenario's by default) */
    int max_rerecog;       /* self-recognitions after losing the points, per goal (2) */
    int progress;          /* progress lines on stderr */
} task_params;

/* Defaults for this rig: the scenario's exploration plan, recog and servo
 * defaults. */
void task_params_default(const mv_rig *rig, task_params *p);

typedef struct {
    task_params p;
    recog *rec;
    recog_result res;
    servo_run *sr;
    /* the first recognition's top-K, at its frame 0 and its last frame */
    float u0[RECOG_MAX_TOP_K], v0[RECOG_MAX_TOP_K], u1[RECOG_MAX_TOP_K], v1[RECOG_MAX_TOP_K];
    int n_top;
    eval_recog_result recog_eval; /* against ground truth at the end of exploration (sim only) */
    int have_recog_eval;
    int recognitions;             /* self-recognitions run so far */
    double recog_ms;              /* wall time of the first recog_run */
} task;

mv_status task_create(const task_params *p, const mv_rig *rig, task **out);
void task_destroy(task *t); /* accepts NULL */

/* MAVRIC: explore from the current pose, recog_run, seed the live MRCP at
 * the top-K's last-frame positions on the current frame. Oracle: sets the
 * source. MV_ERR_STATE (reported) when recognition finds nothing. */
mv_status task_begin(task *t, mv_rig *rig);

/* After eval_world_reset: grabs the first frame again and seeds the live
 * MRCP at the first recognition's frame-0 positions (that frame is the same
 * image), or restarts the Oracle. */
mv_status task_restart_at_first_frame(task *t, mv_rig *rig);

/* Servo to G; on SERVO_END_LOST stops (servo_run did), re-runs
 * self-recognition where the arm is (at most max_rerecog times) and carries
 * on toward G. out->steps counts every servo action sent. */
mv_status task_goal(task *t, mv_rig *rig, const double *G, int goal_index, servo_step_fn fn, void *ctx,
                    servo_goal_result *out);

const char *task_method_str(task_method m);

/* The MRCP's image-space reach during the first exploration: the rms
 * distance of the per-frame mean of the top-K from its average, px. Both
 * robots explore with the same plan, so the ratio of two reaches maps one
 * view's displacements into the other's (imitation). NaN without one. */
double task_explore_reach_px(const task *t);

#endif
