/* The uncalibrated visual servo's algorithm core (paper, "Visual Servoing in
 * MRCP Coordinates"): probe initialisation of J, batched Broyden updates,
 * the control law A = eta J^+ (G - S*), velocity clamping, convergence and
 * re-initialisation. No robot, camera or tracker: the caller (src/app)
 * measures S* and executes the actions this returns. All memory is inside
 * the struct; servo_step never allocates.
 *
 * The loop the caller drives, one call per measurement:
 *
 *     servo_init(&s, &p, m, d);
 *     for (;;) {
 *         measure S*;                           // u, v [px] (, depth)
 *         servo_step(&s, S, G, action, &verdict);
 *         if (verdict == SERVO_CONVERGED || verdict == SERVO_GAVE_UP) break;
 *         execute action;                       // probe or control move
 *     }
 *
 * servo_step attributes dS = S*(now) - S*(previous call) to the action it
 * returned on the previous call, so the caller never hands dS back itself.
 * The first calls after init (and after a re-initialisation) return the
 * probes eps * e_i, one per control dimension. */
#ifndef MV_SERVO_H
#define MV_SERVO_H

#include "common/mv_limits.h"
#include "common/mv_status.h"
#include "servo/broyden.h"
#include "servo/pinv.h"

typedef struct {
    /* Rate eta of A = eta J^+ (G - S*) (paper's rate hyperparameter).
     * Default 0.4, a first guess to be tuned on the simulator: < 1 so that
     * a wrong J costs a fraction of the error, not an overshoot. */
    double eta;
    /* Probe size eps for J0, in action units (e.g. rad per step). Column i
     * of J0 is dS / eps after executing eps * e_i. Default 0.05. */
    double probe_eps;
    /* Per-dimension bound on |A_i| in action units (e.g. rad per step);
     * entries <= 0 mean unbounded. Over-long actions are scaled down as a
     * whole, keeping their direction. Default: all unbounded. */
    double max_action[MV_MAX_DOF];
    /* Error weights per feature, turning (G - S*) into px-equivalent units:
     * 1 for u and v [px], px per depth unit for depth. Default all 1;
     * set weight[2] to e.g. 0.5 px/mm when depth is in mm. */
    double weight[BROYDEN_MAX_M];
    /* Converged when |W (G - S*)| <= tol_px. Paper: 5 px. Default 5. */
    double tol_px;
    /* Re-initialise J by probing when the error has not fallen below its
     * best since the last (re)initialisation for this many control steps.
     * Paper: 20. */
    int reinit_patience;
    /* Give up after this many calls toward one goal (probes included);
     * 0 = never. Paper: 150 steps per reach. Default 150. */
    int max_steps;
    broyden_params broyden;
    pinv_params pinv;
} servo_params;

typedef enum {
    SERVO_PROBE,     /* execute `action` (a probe eps * e_i for J0) */
    SERVO_REINIT,    /* no improvement for reinit_patience steps: the first
                        probe of a re-initialisation; execute `action` */
    SERVO_MOVE,      /* execute `action` (a control move) */
    SERVO_CONVERGED, /* within tol_px of the goal; action is zero */
    SERVO_GAVE_UP,   /* max_steps reached; action is zero */
} servo_verdict;

typedef enum { SERVO_PHASE_PROBING, SERVO_PHASE_MOVING } servo_phase;

typedef struct {
    servo_params p;
    int m, d;
    broyden jac;
    servo_phase phase;
    int probe_index;        /* next column of J0 to measure */
    double s_prev[BROYDEN_MAX_M];
    double a_prev[MV_MAX_DOF];
    int has_prev;           /* a_prev was returned and s_prev is its start */
    double goal_prev[BROYDEN_MAX_M];
    int has_goal;
    double best_err_px;     /* best |W (G - S*)| since the last (re)init */
    int stall_steps;        /* control steps without beating best_err_px */
    int steps;              /* calls toward the current goal */
    int reinits;            /* re-initialisations since init */
    double err_px;          /* |W (G - S*)| at the last call */
} servo;

servo_params servo_params_default(void);

/* Check p and set up for m features (2: u, v; 3: u, v, depth; up to
 * BROYDEN_MAX_M: two points stacked, a pose) and d control dimensions
 * (1 <= d <= MV_MAX_DOF). With m > d the control law is the least-squares
 * action (W J)^+ W (G - S*). The first step will probe. */
mv_status servo_init(servo *s, const servo_params *p, int m, int d);

/* Start over from probing at the next step (keeps params, zeroes counters). */
void servo_restart(servo *s);

/* Move the measurement the next step learns from (the last step's S) by
 * d (m values): S's definition changed between the two frames by d (its
 * tip's offset was replaced at once), so the next update sees the motion
 * the action caused, not the change of definition. Nothing when no step
 * is pending. */
void servo_shift_prev(servo *s, const double *d);

/* Use J (row-major m x d) instead of probing, e.g. from exploration. */
mv_status servo_set_jacobian(servo *s, const double *J);

/* One servo step from the measurement S (m values) toward goal G (m values):
 * updates J with the previous action's response, decides, and writes the
 * next action (d values) and verdict. A changed goal (trajectory following)
 * resets the step budget and the improvement count but keeps J. MV_ERR_ARG on NULL or
 * non-finite S or G. Never allocates. */
mv_status servo_step(servo *s, const double *S, const double *G, double *action,
                     servo_verdict *verdict);

/* Control law alone: action = clamp(eta * (W J)^+ W (G - S)). Exposed for
 * tests and benches; servo_step uses it. */
mv_status servo_control(const servo *s, const double *S, const double *G, double *action);

/* Scale a (n values) by one factor so that |a_i| <= max_action[i] for every
 * bounded i; returns the factor (1 when already within bounds). */
double servo_clamp_action(double *a, const double *max_action, int n);

#endif
