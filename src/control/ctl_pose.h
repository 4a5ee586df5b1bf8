/* Servoing the tool's pose (docs/results/any-point.md, tip and
 * direction): the tip (the live MRCP of control/ctl_servo.h) and a second
 * point along the end part, stacked into one 6-D feature vector
 *     S = (u_tip, v_tip, depth_tip, u_2, v_2, depth_2)
 * and servoed by one batched Broyden Jacobian (6 x d, src/servo), so that a
 * goal fixes where the tip is and which way the tool points: with 5 joints,
 * the tip's position and a 2-D direction. The second point is not asked to
 * be at its goal, only along the goal direction: each step the measured
 * pair is stretched to the goal pair's length (ctl_pose_fit), so a measured
 * tip off the true one along the tool does not leave a residual no action
 * removes.
 *
 * The second point (ctl_pose_select) is chosen from self-recognition's
 * coarse particles, no model and no calibration:
 *  - highly responsive: its score at least min_score_rel of the best coarse
 *    score (when no particle passes all the tests, the threshold is lowered
 *    in steps of 0.05 down to min_score_floor);
 *  - on the end part: it turned about the tip with the end part during the
 *    exploration (ctl_pose_bend below, at most max_bend_scales motion
 *    scales): a point of another link turns otherwise when the joints
 *    between bend. (Its distance to the tip is no test: a forearm nearly
 *    in line with the tool keeps it to first order while the wrist bends.)
 *  - far enough for a direction: at least min_frac of the end part's image
 *    length (the farthest such particle from the tip on frame 0) from the
 *    tip. Among those with at least min_n such particles within
 *    radius_scales motion scales, the one farthest from the tip weighted by
 *    its score (dist x score) is the seed, and those particles (at most n)
 *    are the point; S_2 is their live mean.
 *  - well tracked: the live tracker follows them as it does the MRCP, and
 *    the goal ends CTL_END_LOST below the servo's min_points.
 *
 * Memory: ctl_pose_create takes everything; seed, goal and select allocate
 * nothing. */
#ifndef MV_CONTROL_CTL_POSE_H
#define MV_CONTROL_CTL_POSE_H

#include "control/ctl_servo.h"
#include "recog/recog.h"

#define CTL_POSE_M 6

typedef struct {
    double min_frac;      /* at least this fraction of the end part's image length from the tip (0.2) */
    double min_score_rel; /* score at least this fraction of the best coarse score (0.9) */
    double min_score_floor; /* when none qualifies, min_score_rel is lowered in steps of 0.05 down to this */
    double max_bend_scales; /* turns with the end part: ctl_pose_bend at most this many motion scales (1) */
    int n;                /* particles in the second point at most (8) */
    int min_n;            /* and at least (4) */
    double radius_scales; /* around the seed, in motion scales (recog_result.motion_px) (3) */
} ctl_pose_select_params;

ctl_pose_select_params ctl_pose_select_params_default(void);

typedef struct {
    int n;
    float u0[RECOG_MAX_TOP_K], v0[RECOG_MAX_TOP_K]; /* first exploration frame */
    float u[RECOG_MAX_TOP_K], v[RECOG_MAX_TOP_K];   /* last exploration frame */
    double dist0_px;   /* the point's mean from the tip on frame 0 */
    double length_px;  /* the end part's image length (see above) */
    double bend_px;    /* the seed's bend (see ctl_pose_bend) */
    int candidates;    /* particles that passed the score and rigidity tests */
    double score_rel;  /* the score threshold it was found at (min_score_rel, or lower) */
} ctl_pose_second;

/* The second point from recognition `res` of `rec` (its coarse tracks and
 * its top K). MV_ERR_STATE (logged) when no particle qualifies. */
mv_status ctl_pose_select(const recog *rec, const recog_result *res, const ctl_pose_select_params *p,
                          ctl_pose_second *out);

/* The rigidity test for coarse particle k of res: the rms over the
 * exploration of its distance from the tip times the difference between
 * its turn about the tip since frame 0 and the end part's (the median turn
 * of the 5 responsive control points nearest the tip, at least 2 motion
 * scales out), px. A point of the end part turns with it (only tracking
 * noise and out-of-plane turns remain); a point beyond a joint that bent
 * during the exploration does not. INFINITY when it cannot be told. */
double ctl_pose_bend(const recog *rec, const recog_result *res, int k);

typedef struct {
    int m;               /* 6: (u, v, depth) of each point (reach --pose); 4: (u, v) of each, in the
                            image (follow --keep-direction) (6) */
    double tol_px;       /* converged when |W (G - S)| over all 6 features (S as fitted, fit_length) is
                            at most this: 5 sqrt 2, the paper's 5 px for each point in the rms (7.07) */
    double weight2;      /* the second point's weight against the tip's (1) */
    double depth2;       /* and its depth's, further (1) */
    int fit_length;      /* m = 6: servo the tip and the direction, not the second point itself: the
                            measured pair is stretched to the goal pair's length (ctl_pose_fit) before
                            each step, so a tip measured off the true one along the tool (the live
                            MRCP's bias) does not leave a residual no action removes (1) */
    int reacquire;       /* the second point's live set re-acquires points from the image when it thins
                            out (ctl_live_params.reacquire; it holds 4-8 points, the tip's more) (1) */
} ctl_pose_params;

ctl_pose_params ctl_pose_params_default(void);

typedef struct ctl_pose ctl_pose;

/* For the servo loop sr of this cell (its servo parameters, velocity
 * bounds, live tracker and min_points). */
mv_status ctl_pose_create(const ctl_pose_params *p, const ctl_servo *sr, const ctl_cell *cell, ctl_pose **out);
void ctl_pose_destroy(ctl_pose *ps); /* accepts NULL */
servo *ctl_pose_core(ctl_pose *ps);

/* Seeds the second point's live set on the cell's current frame (the one
 * sr's tip was seeded on) and starts the 6-D servo afresh. */
mv_status ctl_pose_seed(ctl_pose *ps, const ctl_cell *cell, const float *u, const float *v, int n);

/* The second point's S (u px, v px, depth mm) and its points tracked. */
void ctl_pose_second_last(const ctl_pose *ps, double S2[3], int *n_points);

/* Servos (tip, second) to G (m values: the tip's, then the second
 * point's) from the current frame: each step
 * tracks both live sets (ctl_servo_measure for the tip). Returns MV_OK with
 * out->end saying how it ended (S in out is the tip's); an error only for
 * bad arguments. The robot is stopped on every return. */
mv_status ctl_pose_goal(ctl_pose *ps, ctl_servo *sr, ctl_cell *cell, const double *G, int goal_index,
                        ctl_goal_result *out);

/* The measurement the 6-D servo sees (m = 6; m = 4 is copied as it is):
 * the tip as measured, and the second point moved along the measured
 * direction to the goal pair's distance from the tip,
 *     S2' = S_tip + (|W (G_2 - G_tip)| / |W (S_2 - S_tip)|) (S_2 - S_tip),
 * W the tip's feature weights (u, v px; depth px per mm), so only the tip's
 * position and the tool's direction are asked for: |W (G - S')| is the
 * tip's error and the second point's from its goal re-placed at the goal's
 * length, both px. S as it is when either length is under 1 px. */
void ctl_pose_fit(const servo *core, const double *S, const double *G, double *out);

/* One step of the pose servo: servo_step(core) on ctl_pose_fit's S when
 * fit is set, on S itself when not; Sfit (m values, may be NULL) gets what
 * was servoed. Never allocates. */
mv_status ctl_pose_step(servo *core, int fit, const double *S, const double *G, double *Sfit, double *action,
                        servo_verdict *verdict);

/* The last stacked measurement (m values) and the fewer points tracked of the two. */
int ctl_pose_last(const ctl_pose *ps, const ctl_servo *sr, double *S);

#endif
