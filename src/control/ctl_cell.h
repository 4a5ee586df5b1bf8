/* The cell as the controller sees it: a robot to send actions to, a camera
 * to grab frames from, the frame buffers, and the sink its reports go to.
 * Nothing else: no scenario, no simulator, no ground truth. Whoever opens
 * the cell (src/app) fills this in and owns every member; the controller
 * borrows it for the length of a call and may keep no pointer into it
 * (the opener may reopen the robot and camera between calls). */
#ifndef MV_CONTROL_CTL_CELL_H
#define MV_CONTROL_CTL_CELL_H

#include <stdint.h>

#include "control/ctl_sink.h"
#include "drivers/camera.h"
#include "drivers/robot.h"

typedef struct {
    mv_robot *robot;
    mv_camera *camera;
    ctl_sink sink;
    const char *label;       /* names the run in phase reports (the scenario's name) */
    int arm;                 /* which robot the actions are reported for (0: the driven arm) */
    int width, height, dof;
    uint8_t *rgb, *grey;     /* width x height (x 3): the current frame */
    uint16_t *depth_mm;      /* width x height, 0 = no reading */
    mv_frame frame;          /* points at the buffers above */
    /* The clock the camera stamps frames on (NULL: mv_clock_now_s), read
     * when an action ends: the next frame must be captured after that, so
     * that an action is never paired with a frame from before it ended
     * (camera_grab_after; for a camera without live stamps ctl_grab makes
     * the same check itself when this is given: the opener says the stamps
     * are on this clock, as the simulator's are on simulated time). */
    double (*now_s)(void *ctx);
    void *clock_ctx;
    double act_end_s;        /* when the last action ended; -HUGE_VAL before the first */
    /* Optional (NULL: none; the simulator's opener gives it): lets the
     * cell's clock run on to t without a frame being taken, as sleeping on
     * a real cell does (the arm under its last command meanwhile). With it,
     * a camera whose frames come late (a frame was refused as captured
     * before its action ended) is waited on until the first frame captured
     * after the action should have been delivered, predicted from the
     * frames seen (their period and their delay from capture to hand-over),
     * instead of grabbing each stale frame in between; a prediction that
     * comes short only costs one more refused frame. */
    void (*wait_until)(void *ctx, double t_s);
    /* what ctl_grab learnt of the camera's timing (zeroed by the opener) */
    int late_frames;         /* 1 once a frame was refused as captured too early */
    int have_timing;
    double delay_s;          /* the least delay from capture stamp to hand-over seen */
    double period_s;         /* stamp step per frame number */
    double last_stamp_s;
    uint64_t last_seq;
    unsigned long stale;     /* frames refused since open as captured before their action ended */
    unsigned long dropped;   /* frames the camera captured and did not deliver, since open */
    long grabs;              /* frames grabbed through ctl_grab (0 when the opener fills the cell) */
    /* The controller's own record of where it sent the arm: the sum over
     * every action ctl_act sent since ctl_cell_mark_start of its velocity
     * (clamped to robot_vel_limit, as the robot clamps it) times its
     * duration, rad per control input. Nothing is read back: under position
     * servos (the driver integrates the same commands into its goals) minus
     * this is the goal that brings the arm back to the marked pose. */
    double sent_rad[MV_MAX_DOF];
} ctl_cell;

/* The arm's pose now is the start pose: zeroes sent_rad. */
void ctl_cell_mark_start(ctl_cell *cell);

/* The current frame's grey (width*height bytes) and depth (mm, 0 where the
 * camera has none) copied into grey and depth; either may be NULL. */
void ctl_cell_copy_frame(const ctl_cell *cell, uint8_t *grey, uint16_t *depth);

/* The longest a grab may wait for a frame before a burst of dropped frames
 * is a fault: the live backends' default camera_grab timeout (camera.h,
 * mv_camera_config.timeout_s 0: 1 s), so that a camera that loses frames is
 * judged the same on every backend. */
#define CTL_MAX_FRAME_WAIT_S 1.0

/* Grabs the next frame captured after the last action ended into
 * cell->frame and reports it. On a camera fault the robot is stopped and the
 * fault reported; a camera that hands out the frame it gave last time again
 * (the same frame number: frozen), and a depth camera whose frame has no
 * depth reading at all, are such faults (MV_ERR_DEVICE): servoing on an old
 * or flat picture would move the arm blind. So is a burst of dropped frames
 * that kept the grab waiting longer than CTL_MAX_FRAME_WAIT_S on the cell's
 * clock (MV_ERR_TIMEOUT); a shorter one is counted in dropped. */
mv_status ctl_grab(ctl_cell *cell);
/* Reports, then sends one action; on a robot fault stops the robot and
 * reports the fault (and says so on stderr). After a stop signal
 * (common/mv_stop.h) it sends nothing: it stops the robot, reports the
 * signal as a fault and returns MV_ERR_INTERRUPTED; nor when the sink says
 * it is failing (ctl_sink.failing): the robot stopped, the fault reported
 * from "telemetry", MV_ERR_IO. */
mv_status ctl_act(ctl_cell *cell, int step, const double *vel_rad_s, double step_s);
/* Time of the current frame, s. */
double ctl_time_s(const ctl_cell *cell);

/* The sink's calls, skipped where the sink has no such member. */
void ctl_report_phase(const ctl_cell *cell, const char *phase);
void ctl_report_fault(const ctl_cell *cell, const char *source, const char *what);

#endif
