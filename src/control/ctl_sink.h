/* What the controller reports, and to whom: a sink of function pointers that
 * the program fills in (src/app encodes them as LCM telemetry). The
 * controller knows nothing of the encoding; a NULL member, or the whole
 * sink zeroed, drops that report. Every call is best-effort: a sink may
 * lose a report, never block. But the reports are the run's record: a sink
 * that has lost some says so through `failing`, and the controller stops the
 * arm with a fault before the next action. Times are the frame's or the
 * step's (s), never the wall clock, so a seed gives the same reports. */
#ifndef MV_CONTROL_CTL_SINK_H
#define MV_CONTROL_CTL_SINK_H

#include "drivers/camera.h"
#include "recog/recog.h"

/* One servo step toward a goal (what MAVRIC_SERVO carries). */
typedef struct {
    int step;                /* servo step toward this goal, probes included */
    int goal_index;          /* which goal or waypoint of the task */
    int m, dof;              /* features (2: u, v; 3: u, v, depth) and control dimensions */
    const double *goal;      /* G, m values: u px, v px (, depth mm) */
    const double *mrcp;      /* S*, m values */
    double err_px;           /* |W (G - S*)| */
    double moved_px;         /* |S*(t) - S*(t-1)| in u, v */
    const double *jacobian;  /* J, m x dof row-major, or NULL (reported as zeros) */
    const double *vel_rad_s; /* the action sent, dof values */
    double step_s;
    int verdict;             /* servo_verdict (src/servo/servo.h) */
    int reinits;
    int points_tracked;
    int point_kind;          /* which point S* is: ctl_point_kind (control/ctl_point.h), 0 the MRCP */
    int point_link;          /* its link's number, -1 for the MRCP */
} ctl_servo_record;

typedef struct {
    void *ctx; /* handed back to every call */
    /* A frame was grabbed (the images are in f for a sink that keeps them). */
    void (*frame)(void *ctx, double time_s, const mv_frame *f, int width, int height, int has_depth);
    /* An action is about to be sent to robot `robot` (the arm driven). */
    void (*action)(void *ctx, double time_s, int step, int robot, int dof, const double *vel_rad_s, double step_s);
    /* A phase begins: "explore", "coarse", "fine", "servo", "done". */
    void (*phase)(void *ctx, double time_s, const char *phase, const char *detail);
    /* A fault (the robot has been stopped): source "robot", "camera", "servo". */
    void (*fault)(void *ctx, double time_s, const char *source, const char *what);
    /* Self-recognition finished with `res` under parameters `p`. */
    void (*recog)(void *ctx, double time_s, const recog_params *p, const recog_result *res);
    void (*servo_step)(void *ctx, double time_s, const ctl_servo_record *s);
    /* NULL while every report so far was taken; else why not (one line).
     * Asked before every action; must not block. */
    const char *(*failing)(void *ctx);
} ctl_sink;

#endif
