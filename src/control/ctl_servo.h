/* The servo loop (paper, sec. III-B "Visual Servoing in MRCP Coordinates"
 * and "Handling tracking failures"): each step measures S*, asks the servo
 * core (src/servo) for the next action, sends it to the robot and grabs the
 * next frame. S* comes from a measurement source:
 *
 *  - the live MRCP (MAVRIC, control/ctl_live.h), seeded with the top-K
 *    particles of self-recognition. Below min_points tracked points the
 *    robot is stopped and the goal ends with CTL_END_LOST (the task runner,
 *    control/ctl_task.h, runs self-recognition again or gives up);
 *  - any other source through ctl_measure_fn (Oracle VS: the true
 *    end-effector, src/eval/eval_oracle.c; never used by MAVRIC).
 *
 * Memory: ctl_servo_create takes everything; ctl_servo_seed,
 * ctl_servo_measure and ctl_servo_goal allocate nothing. The robot is never
 * left moving: every return from ctl_servo_goal has sent robot_stop. */
#ifndef MV_CONTROL_CTL_SERVO_H
#define MV_CONTROL_CTL_SERVO_H

#include "control/ctl_cell.h"
#include "control/ctl_change.h"
#include "control/ctl_live.h"
#include "servo/servo.h"

typedef struct {
    servo_params servo;  /* eta, probe eps, tolerance, patience, budget (see ctl_servo_params_default) */
    int m;               /* 3: (u, v, depth) for reaching; 2: (u, v) for drawing */
    double step_s;       /* how long each action is held, s (0.2, as exploration) */
    int min_points;      /* below this many tracked top-K points the robot stops (3) */
    double vel_cap_rad_s;/* extra bound on every joint below robot_vel_limit; <= 0: none (0.3) */
    ctl_live_params live;/* the live MRCP's tracker and tip walk */
    int trace;           /* 1: one line per step on stderr (also when MV_SERVO_TRACE is set at create) */
    int detect_change;   /* 1: a change of the end-effector (control/ctl_change.h) ends the goal with
                            CTL_END_CHANGED, robot stopped (0: off, the default) */
    ctl_change_params change;
    int hold_rigid;      /* 1: ctl_servo_hold_tip holds the tip rigidly with the points (CTL_LIVE_HOLD_RIGID);
                            2: as one body (CTL_LIVE_HOLD_BODY); 3: its shift alone (CTL_LIVE_HOLD_BODY_SHIFT);
                            0 (the zeroed default): in the image (CTL_LIVE_HOLD_IMAGE) */
    int scene_tol;       /* 1 (the default): with m = 3, ctl_servo_set_scene scales tol_px and weight[2] by the
                            motion scale recognition measured over its reference (ctl_servo.c says why) */
    int rebase_recovery; /* 1: when the tip's gate gives way (ctl_tip.h, the offset in use replaced at
                            once), the Jacobian's next update learns the motion without the offset's jump
                            (servo_shift_prev; ctl_servo.c says why); 0 (the default): with it (reach
                            --rebase-recovery; docs/results/any-point.md, thirteenth session) */
    int probe_no_guess;  /* 1: a probe's frame is searched without the last pair's motion as the guess
                            (ctl_servo.c says why); 0 (the default, the ideal cell's tables): with it */
} ctl_servo_params;

/* The tuned values (eta etc.; the comments in ctl_servo.c say why). */
ctl_servo_params ctl_servo_params_default(void);

/* A measurement: S (m values: u px, v px, depth mm) on the cell's current
 * frame, and how many points back it; MV_ERR_STATE when it cannot be had. */
typedef mv_status (*ctl_measure_fn)(void *ctx, const ctl_cell *cell, double S[3], int *n_points);

/* Called after every executed action, on the new frame (evaluation taps:
 * ground truth may be read there, never by the controller). */
typedef void (*ctl_step_fn)(void *ctx, const ctl_cell *cell, int step, const double S[3]);

typedef enum {
    CTL_END_CONVERGED = 0, /* within tol_px of the goal (early termination) */
    CTL_END_GAVE_UP,       /* step budget spent */
    CTL_END_LOST,          /* fewer than min_points tracked: robot stopped */
    CTL_END_FAULT,         /* robot or camera fault: robot stopped */
    CTL_END_ERROR,         /* the servo core failed (numeric): robot stopped */
    CTL_END_CHANGED,       /* the end-effector changed (detect_change): robot stopped */
} ctl_end;

const char *ctl_end_str(ctl_end e);

typedef struct {
    ctl_end end;
    int steps;           /* actions executed toward this goal, probes included */
    int reinits;
    double err_px;       /* |W (G - S*)| at the end */
    double S[3];         /* S* at the end */
    int points;          /* points tracked at the end */
    int change;          /* CTL_END_CHANGED: what was seen (CTL_CHANGE_*) */
    double last_action[MV_MAX_DOF]; /* the last action executed (rad/s for step_s; zero: none) */
} ctl_goal_result;

typedef struct ctl_servo ctl_servo;

/* For the cell's frame size and robot (its velocity bounds). */
mv_status ctl_servo_create(const ctl_servo_params *p, const ctl_cell *cell, ctl_servo **out);
void ctl_servo_destroy(ctl_servo *sr); /* accepts NULL */
const ctl_servo_params *ctl_servo_get_params(const ctl_servo *sr);
servo *ctl_servo_core(ctl_servo *sr);

/* MAVRIC's source: seeds the live MRCP (ctl_live_seed) on the cell's
 * current frame and starts the servo afresh. */
mv_status ctl_servo_seed(ctl_servo *sr, const ctl_cell *cell, const float *u, const float *v, int n,
                         const double *tip_dir);
/* MAVRIC's source, after a loss: seeds the live set again with the points
 * held from the frame before it (ctl_live_reseed_held: those that look as
 * they did there, depth within the live tracker's depth gate, grey within
 * max_grey_rel; at least min_points of them) on the cell's current frame and starts the servo afresh. MV_ERR_STATE when
 * too few do (nothing changed), or when the tip they give lies elsewhere
 * than S* before the loss (ctl_change_same_tip: another end-effector; the
 * set is then seeded and the caller recognises again). *kept, *held: the
 * counts; S_then: S* on the held frame, S_now: S* after (NULL: not wanted). */
mv_status ctl_servo_reseed_held(ctl_servo *sr, const ctl_cell *cell, double max_grey_rel, int *kept, int *held,
                                double S_then[3], double S_now[3]);
/* The live points again from a reference frame taken where the arm is now
 * (ctl_live_seed_tracked: searched from ref_grey, ref_depth at u0, v0 onto
 * the cell's current frame, tracked back within fb_max_px, depth within the
 * live tracker's depth gate, or CTL_SEED_TRACKED_DEPTH_MM without one);
 * the servo starts afresh. MV_ERR_STATE when fewer than min_points pass
 * (*kept says how many): the live set is then not seeded. */
#define CTL_SEED_TRACKED_DEPTH_MM 30.0
mv_status ctl_servo_seed_tracked(ctl_servo *sr, const ctl_cell *cell, const uint8_t *ref_grey,
                                 const uint16_t *ref_depth, const float *u0, const float *v0, int n,
                                 const double *tip_dir, double fb_max_px, int *kept);
/* The live points on the last frame and the tip's direction
 * (ctl_live_points); 0 with an external source. */
int ctl_servo_points(const ctl_servo *sr, float *u, float *v, int max, double dir[2]);
/* Starts the servo afresh (a new Jacobian for a new goal) and keeps the
 * live points as they are. */
void ctl_servo_restart(ctl_servo *sr);
/* Uses `fn` instead of the live MRCP (Oracle VS); starts the servo afresh. */
void ctl_servo_set_source(ctl_servo *sr, ctl_measure_fn fn, void *ctx);

/* S* on the cell's current frame: tracks the live set onto it (MAVRIC) or
 * asks the source. Call once per grabbed frame. MV_ERR_STATE below
 * min_points. */
mv_status ctl_servo_measure(ctl_servo *sr, const ctl_cell *cell, double S[3], int *n_points);
/* The last measurement (after seed or measure). */
void ctl_servo_last(const ctl_servo *sr, double S[3], int *n_points);
/* MAVRIC's source: 1 when seeded point i is still among those S* is the
 * mean of (ctl_live_alive); 0 with another source. */
int ctl_servo_point_alive(const ctl_servo *sr, int i);

/* Servo S* to G (m values) from the current frame, which must have been
 * measured. step_fn (may be NULL) sees every new frame. goal_index only
 * labels the reports. Returns MV_OK with out->end saying how it ended; an
 * error only for bad arguments. */
mv_status ctl_servo_goal(ctl_servo *sr, ctl_cell *cell, const double *G, int goal_index, ctl_step_fn step_fn,
                         void *step_ctx, ctl_goal_result *out);

/* 1: the tip's offset from the points is held as it is (S* = their S* +
 * it) until 0 or the next seed; for short image-plane paths, where the part
 * hardly turns and a re-measured offset would only add its jitter. */
void ctl_servo_hold_tip(ctl_servo *sr, int hold);
/* 1 while a ctl_servo_hold_tip(sr, 1) is in force (a seed since does not end it). */
int ctl_servo_tip_hold_asked(const ctl_servo *sr);

/* S* is the live points' S* plus `offset` (u px, v px, depth mm) until
 * the next seed: a point re-found on new particles after its old ones were
 * lost carries on from where it was last seen, without a jump. */
void ctl_servo_set_offset(ctl_servo *sr, const double offset[3]);

/* The holes the live tip's walk crosses (ctl_live_set_tip_gap). */
void ctl_servo_set_tip_gap(ctl_servo *sr, int gap_px);

/* The live walk's lengths for the scene a recognition measured
 * (ctl_live_set_scene); call before ctl_servo_seed. */
void ctl_servo_set_scene(ctl_servo *sr, const recog_params *rp, const recog_result *res);

/* Names the point S* is for the reports (ctl_point_kind, link number or
 * -1); the MRCP (0, -1) until set. */
void ctl_servo_set_point(ctl_servo *sr, int kind, int link);

/* One step's report for the cell's sink: the servo core c's features,
 * Jacobian, error and re-initialisations with the goal G, the measured S
 * (S_prev the step before, or NULL), the action sent and the points
 * tracked; the point is the MRCP (kind 0, link -1) for the caller to
 * rename. ctl_servo and ctl_pose both report through it. */
ctl_servo_record ctl_servo_record_of(const servo *c, int step, int goal_index, const double *G, const double *S,
                                     const double *S_prev, const double *action, double step_s, servo_verdict v,
                                     int n_points);

/* The motion scale (px: recognition's motion_px) the change monitor's
 * lengths are in (ctl_change_set_scale); call before ctl_servo_seed. */
void ctl_servo_set_change_scale(ctl_servo *sr, double motion_px);

/* Live points re-acquired from the image since create (ctl_live.h). */
int ctl_servo_reacquired(const ctl_servo *sr);

/* Test hook: marks live point i as lost (as an occlusion would). */
void ctl_servo_lose_point(ctl_servo *sr, int i);

#endif
