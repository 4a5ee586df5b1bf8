/* The task runner: the production sequence of a task that servos (reach,
 * follow, imitate). MAVRIC explores from where the arm is, recognises
 * itself (src/recog), seeds the live MRCP with the top-K and servos it to
 * each goal; when too few of the top-K points survive, the robot is
 * stopped, self-recognition runs again from where the arm is, and the goal
 * is carried on. Paper, sec. III-B and IV-B. With an external source
 * (Oracle VS, from src/eval) the same servo runs on that source instead and
 * nothing is recognised. */
#ifndef MV_CONTROL_CTL_TASK_H
#define MV_CONTROL_CTL_TASK_H

#include "control/ctl_cell.h"
#include "control/ctl_point.h"
#include "control/ctl_servo.h"
#include "recog/explore.h"
#include "recog/recog.h"

#define CTL_TASK_MAX_EVENTS 32
#define CTL_TASK_MAX_RECHECK 4 /* ctl_task_params.recheck at most */

typedef struct {
    ctl_servo_params servo;
    recog_params recog;    /* its sizes are set from the cell and the plan by ctl_task_create */
    explore_params explore;/* the self-recognition plan */
    int max_rerecog;       /* self-recognitions after losing the points, per goal (2) */
    int progress;          /* progress lines on stderr */
    ctl_measure_fn source; /* NULL: MAVRIC; else S* comes from here (Oracle VS) */
    void *source_ctx;
    ctl_point_spec point;  /* the point servoed (control/ctl_point.h); zeroed: the MRCP */
    double point_max_px;   /* a pixel point: a control point within this many motion scales of
                              the pixel (recog_result.motion_px) (8) */
    int reseed_lost;       /* live points lost toward a goal: up to this many times per goal the last
                              action is undone and the points held from the frame before the loss are
                              seeded again where they look as they did (ctl_servo_reseed_held), before
                              self-recognition runs again (0, the default: never) */
    double reseed_grey_rel;/* ... a point's grey within this fraction of its grey then (0.25) */
    int return_search;     /* ctl_task_return, at the start pose: the first recognition's frame-0 points are
                              searched from its frame 0 onto the frame there (ctl_servo_seed_tracked)
                              0: never; 1: when the live points were lost on the way back, before
                              self-recognition runs again; 2 (the default): also after every return that
                              kept them, in their place (the points tracked back stay when too few pass) */
    double return_fb_px;   /* ... a point kept when tracked back onto frame 0 within this (1 px) */
    int lost_return;       /* live points lost toward a goal: up to this many times per goal the arm is
                              driven back to the start pose (as ctl_task_return) and the points are searched
                              from the first recognition's frame 0 there, before self-recognition runs again
                              (0, the default: never; reach --between return sets 1) */
    int recheck;           /* with servo.detect_change: a self-recognition within a goal (a change, lost
                              points) whose tip is implausible (ctl_task_recog_implausible) is run again
                              from the pose it began at, up to this many times (CTL_TASK_MAX_RECHECK at
                              most), until one is plausible or two in a row find the same tip (2; 0: never) */
} ctl_task_params;

/* The recog and servo defaults, the default plan, two re-recognitions; the
 * caller sets the seeds and the plan of its scene. */
void ctl_task_params_default(ctl_task_params *p);

/* A frame at the start pose and the live points there (ctl_task.c). */
typedef struct {
    uint8_t *grey;      /* width x height */
    uint16_t *depth;    /* width x height */
    int have;           /* 1: holds min_points (ref[0] is then fixed) */
    int n, tip;
    float u[RECOG_MAX_TOP_K], v[RECOG_MAX_TOP_K];
    double dir[2];      /* the tip's direction there (tip 1) */
} ctl_task_ref;

typedef struct ctl_task {
    ctl_task_params p;
    recog *rec;
    recog_result res;
    ctl_servo *sr;
    /* the first recognition's particles of the point (the top-K for the
     * MRCP), at its frame 0 and its last frame */
    float u0[RECOG_MAX_TOP_K], v0[RECOG_MAX_TOP_K], u1[RECOG_MAX_TOP_K], v1[RECOG_MAX_TOP_K];
    int n_top;
    ctl_point_set point;          /* the last recognition's particles of the point */
    ctl_point_set point0;         /* the first recognition's */
    int recognitions;             /* self-recognitions run so far */
    /* Why each self-recognition after the first began, and when (frames
     * grabbed through the cell until then, cell->grabs): CTL_CHANGE_* of a
     * change the servo saw (control/ctl_change.h), or -1 for lost points. */
    int n_events;
    struct {
        long grabs;
        int why;
        int recognition;          /* the recognition it ran: its number, 0 the first */
        int rechecks;             /* recognitions run again after it (p.recheck); the last is in use */
        int first_frame;          /* >= 0: none was plausible, and the live points were seeded on the first
                                     frame of this one of them (0 the event's own recognition), back at the
                                     pose they began at: its first frame's tip was plausible; -1: not */
    } events[CTL_TASK_MAX_EVENTS];
    /* Called after every self-recognition, once the live points are seeded
     * from it (NULL: nothing): an evaluation judges each recognition there
     * against ground truth (eval_reach: the re-recognitions' own errors). */
    void (*on_recognised)(void *ctx, const struct ctl_task *t, const ctl_cell *cell);
    void *on_recognised_ctx;
    double recog_ms;              /* wall time of the first recog_run */
    int reseeds;                  /* lost points seeded again without recognition (reseed_lost) */
    int trace;                    /* MV_REACH_TRACE set: the return's steps on stderr */
    /* The start pose's references (return_search): ref[0], fixed, is the
     * first recognition's frame 0 and top-K when they are min_points or
     * more, else the first start-pose frame after a return that kept
     * min_points of the points descended from the first recognition
     * (first_line); ref[1] is the last such frame. */
    int width, height;
    ctl_task_ref ref[2];
    int ref_gap, first_line;
    int return_found;             /* returns whose points came from frame 0 (return_search) */
    /* The last S* measured toward the current goal that lay within the
     * goal's reach (ctl_task_goal: twice S*'s distance from the goal when
     * the servo started on it, plus the servo's tolerance); a drawing's
     * self-recognition carries its point from there, not from the frame the
     * points were lost on (their S* can leap as the set dies). */
    double S_kept[3];
    /* cell->sent_rad when the last exploration began (the pose a recheck
     * drives back to), and the recognition a recheck replaced */
    double explore_from[MV_MAX_DOF];
    recog_result cand[CTL_TASK_MAX_RECHECK + 1];
    int rechecks;                 /* recognitions run again, all goals (p.recheck) */
} ctl_task;

mv_status ctl_task_create(const ctl_task_params *p, const ctl_cell *cell, ctl_task **out);

/* A self-recognition in the middle of a drawing (the tip held since pen
 * down): the offset to add to the new live S* (S_new, on the exploration's
 * last frame) so that S* is S_kept (the last S* within the goal's reach,
 * on about the exploration's first frame) carried by the new MRCP's motion
 * over the exploration (res->mrcp0 -> res->mrcp), or, when those two
 * frames' tip walks moved unlike the top K by more than a 15 deg turn at
 * their distance from it would (they ended on different things), by the
 * top K's mean's (res->mean0 -> res->mean: tracked particles). Depth is
 * carried when both ends have one, else the new live S*'s is kept
 * (off[2] = 0). */
void ctl_task_drawing_offset(const double S_kept[3], const recog_result *res, const double S_new[3], double off[3]);

/* A goal's reach for t->S_kept: twice the distance from S* at the servo's
 * start (S0) to the goal G, plus the servo's tolerance tol_px (px). */
double ctl_task_goal_reach_px(const double S0[2], const double G[2], double tol_px);
void ctl_task_destroy(ctl_task *t); /* accepts NULL */

/* MAVRIC: explore from the current pose, recog_run, seed the live MRCP at
 * the top-K's last-frame positions on the current frame (or the particles
 * of p.point: ctl_point_select; a self-recognition run again later, after
 * the points were lost, takes the particles nearest where the point was
 * last seen, on the link nearest it, as the numbering may differ). External source:
 * grabs a frame and measures it. MV_ERR_STATE (reported) when recognition
 * finds nothing. */
mv_status ctl_task_begin(ctl_task *t, ctl_cell *cell);

/* After the cell was put back to its first frame (an evaluation's reset):
 * grabs the first frame again and seeds the live MRCP at the first
 * recognition's frame-0 positions (that frame is the same image), or
 * restarts the external source. */
mv_status ctl_task_restart_at_first_frame(ctl_task *t, ctl_cell *cell);

/* What happens between two goals of a task.
 *  - RESET: the evaluation puts the simulated cell back to its first frame
 *    (bit-exact) and ctl_task_restart_at_first_frame re-seeds the live
 *    points at recognition's frame-0 positions. Only a simulator can do
 *    it; the ideal cell's tables use it.
 *  - RETURN: ctl_task_return drives the arm back to the start pose through
 *    the robot interface and tracks the live points through the return.
 *  - SEQUENCE: the next goal starts where the last one ended, with the live
 *    points carried over (ctl_task_carry_on). */
typedef enum { CTL_BETWEEN_RESET = 0, CTL_BETWEEN_RETURN, CTL_BETWEEN_SEQUENCE } ctl_between;
const char *ctl_between_str(ctl_between b);
/* "reset", "return" or "sequence"; -1 for anything else. */
int ctl_between_parse(const char *s);

/* Drives the arm back to the pose ctl_cell_mark_start marked, the way a
 * real cell goes back: it commands minus cell->sent_rad (the actions it
 * sent, integrated) in steps of the servo's step_s at most its velocity cap
 * per joint, along a straight line in joint space; under position servos
 * the driver's goals come back to the start goals exactly and the servos
 * settle within their deadband and backlash. The live points are tracked
 * on every frame of the return (never copied from frame 0); when fewer than
 * min_points survive it (or always, p.return_search 2), the first
 * recognition's top-K are searched from its frame 0 onto the frame at the
 * start pose (p.return_search, ctl_servo_seed_tracked); when fewer than
 * min_points pass that too, self-recognition runs again from the start pose
 * and the arm returns again (at most max_rerecog times), and MV_ERR_STATE
 * says the points are still lost. *steps (may be NULL) counts the actions
 * of every return and exploration. Starts the servo afresh. A robot or
 * camera fault is returned (robot stopped). */
mv_status ctl_task_return(ctl_task *t, ctl_cell *cell, int *steps);

/* The next goal from where the arm is: starts the servo afresh and keeps
 * the live points; when fewer than min_points of them are left (the last
 * goal lost them) self-recognition runs again where the arm is. */
mv_status ctl_task_carry_on(ctl_task *t, ctl_cell *cell);

/* Servo to G; on CTL_END_LOST (the robot is stopped) re-runs
 * self-recognition where the arm is (at most max_rerecog times) and carries
 * on toward G; on CTL_END_CHANGED (servo.detect_change: the end-effector
 * changed) the same, once per goal. out->steps counts every servo action
 * sent. */
mv_status ctl_task_goal(ctl_task *t, ctl_cell *cell, const double *G, int goal_index, ctl_step_fn fn, void *ctx,
                        ctl_goal_result *out);

/* The MRCP's image-space reach during the first exploration: the rms
 * distance of the per-frame mean of the top-K from its average, px. Both
 * robots explore with the same plan, so the ratio of two reaches maps one
 * view's displacements into the other's (imitation). NaN without one. */
double ctl_task_explore_reach_px(const ctl_task *t);

/* Whether a self-recognition begun where the arm stopped gives an
 * implausible tip: its MRCP on the exploration's first frame lies more than
 * `bound` motion scales (res->motion_px) from both S_stop and S_before (S*
 * on the frame that stopped the arm and on the one before it: where the
 * monitor saw the tip go, and where the old tip was), or its tip moved
 * against its top K's mean over the exploration by more than `bound` motion
 * scales (the two frames' walks ended on different things). far_sc,
 * split_sc (NULL: not wanted): the nearer of the two distances and the
 * split, in motion scales. */
int ctl_task_recog_implausible(const recog_result *res, const double S_stop[2], const double S_before[2],
                               double bound, double *far_sc, double *split_sc);

/* Whether two recognitions begun at the same pose found the same tip: their
 * first frames' MRCPs within `bound` motion scales (b->motion_px). */
int ctl_task_recogs_agree(const recog_result *a, const recog_result *b, double bound);

#endif
