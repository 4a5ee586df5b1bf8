/* The live servo loop (paper, sec. III-B "Visual Servoing in MRCP
 * Coordinates" and "Handling tracking failures"): each step measures S*,
 * asks the servo core (src/servo) for the next action, sends it through the
 * rig and grabs the next frame. S* comes from a measurement source:
 *
 *  - the MRCP (MAVRIC): the top-K particles of self-recognition tracked
 *    live with Lucas-Kanade on every new frame, S* the mean of those still
 *    tracked. When a point drops, the survivors' mean jumps by the dropped
 *    point's share; that jump is carried as an offset so that neither the
 *    Broyden update nor the error see a motion the robot did not make. A
 *    point whose depth jumps by more than 50 mm in a frame has slid onto
 *    the background and is dropped. Seeded with recognition's tip
 *    direction, S* is instead that mean plus the tip's offset from it
 *    (recog/tip.h), walked again on every frame's depth and taken as the
 *    median of the last five offsets;
 *    Below min_points survivors the robot is stopped and the goal ends with
 *    SERVO_END_LOST (the caller re-runs self-recognition or gives up);
 *  - any other source through servo_measure_fn (Oracle VS: the true
 *    end-effector, src/app/eval_oracle.c; never used by MAVRIC).
 *
 * Memory: servo_run_create takes everything; servo_run_seed,
 * servo_run_measure and servo_run_goal allocate nothing. The robot is never
 * left moving: every return from servo_run_goal other than a step in
 * progress has sent robot_stop. */
#ifndef MV_APP_SERVO_RUN_H
#define MV_APP_SERVO_RUN_H

#include "app/rig.h"
#include "recog/recog.h"
#include "servo/servo.h"

typedef struct {
    servo_params servo;  /* eta, probe eps, tolerance, patience, budget (see servo_run_params_default) */
    int m;               /* 3: (u, v, depth) for reaching; 2: (u, v) for drawing */
    double step_s;       /* how long each action is held, s (0.2, as exploration) */
    int min_points;      /* below this many tracked top-K points the robot stops (3) */
    double vel_cap_rad_s;/* extra bound on every joint below robot_vel_limit; <= 0: none (0) */
    lk_params lk;        /* the live tracker (servo_run_live_lk) */
    tip_params tip;      /* the surface walk when seeded with a tip direction (recognition's) */
} servo_run_params;

/* The live tracker for the top-K points recognition found with `rp`: the
 * default pyramid, which follows servo-sized motions, with rp's depth gate. */
lk_params servo_run_live_lk(const recog_params *rp);

/* The tuned values (eta etc.; the comments in servo_run.c say why). */
servo_run_params servo_run_params_default(void);

/* A measurement: S (m values: u px, v px, depth mm) on the rig's current
 * frame, and how many points back it; MV_ERR_STATE when it cannot be had. */
typedef mv_status (*servo_measure_fn)(void *ctx, const mv_rig *rig, double S[3], int *n_points);

/* Called after every executed action, on the new frame (evaluation taps:
 * ground truth may be read here, never by the controller). */
typedef void (*servo_step_fn)(void *ctx, const mv_rig *rig, int step, const double S[3]);

typedef enum {
    SERVO_END_CONVERGED = 0, /* within tol_px of the goal (early termination) */
    SERVO_END_GAVE_UP,       /* step budget spent */
    SERVO_END_LOST,          /* fewer than min_points tracked: robot stopped */
    SERVO_END_FAULT,         /* robot or camera fault: robot stopped */
    SERVO_END_ERROR,         /* the servo core failed (numeric): robot stopped */
} servo_end;

const char *servo_end_str(servo_end e);

typedef struct {
    servo_end end;
    int steps;           /* actions executed toward this goal, probes included */
    int reinits;
    double err_px;       /* |W (G - S*)| at the end */
    double S[3];         /* S* at the end */
    int points;          /* points tracked at the end */
} servo_goal_result;

typedef struct servo_run servo_run;

/* For frames of width x height and dof control dimensions; the velocity
 * bounds come from the rig's robot. */
mv_status servo_run_create(const servo_run_params *p, const mv_rig *rig, servo_run **out);
void servo_run_destroy(servo_run *sr); /* accepts NULL */
const servo_run_params *servo_run_get_params(const servo_run *sr);
servo *servo_run_core(servo_run *sr);

/* MAVRIC's source: seed the live set with the top-K particles of `res` at
 * positions u, v (px, n of them; pass the result's last-frame positions
 * right after exploration, or its frame-0 positions in a world reset to
 * frame 0) on the rig's current frame. With tip_dir (recognition's
 * tip_dir0 or tip_dir for the same frame) S* is the tip of their surface
 * along it (recog/tip.h), carried on every frame; NULL or zero: their mean.
 * Also starts the servo afresh. */
mv_status servo_run_seed(servo_run *sr, const mv_rig *rig, const float *u, const float *v, int n,
                         const double *tip_dir);
/* Uses `fn` instead of the live MRCP (Oracle VS); starts the servo afresh. */
void servo_run_set_source(servo_run *sr, servo_measure_fn fn, void *ctx);

/* S* on the rig's current frame: tracks the live set onto it (MAVRIC) or
 * asks the source. Call once per grabbed frame. MV_ERR_STATE below
 * min_points. */
mv_status servo_run_measure(servo_run *sr, const mv_rig *rig, double S[3], int *n_points);
/* The last measurement (after seed or measure). */
void servo_run_last(const servo_run *sr, double S[3], int *n_points);

/* Servo S* to G (m values) from the current frame, which must have been
 * measured. step_fn (may be NULL) sees every new frame. goal_index only
 * labels telemetry. Returns MV_OK with out->end saying how it ended; an
 * error only for bad arguments. */
mv_status servo_run_goal(servo_run *sr, mv_rig *rig, const double *G, int goal_index, servo_step_fn step_fn,
                         void *step_ctx, servo_goal_result *out);

/* 1: the tip's offset from the points is held as it is (S* = their mean +
 * it) until 0 or the next seed; for short image-plane paths, where the part
 * hardly turns and a re-measured offset would only add its jitter. */
void servo_run_hold_tip(servo_run *sr, int hold);

/* Test hook: marks live point i as lost (as an occlusion would). */
void servo_run_lose_point(servo_run *sr, int i);

#endif
