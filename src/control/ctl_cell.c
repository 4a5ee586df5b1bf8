#include "control/ctl_cell.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "common/mv_clock.h"
#include "common/mv_stop.h"

double ctl_time_s(const ctl_cell *cell) { return cell->frame.stamp_s; }

void ctl_cell_mark_start(ctl_cell *cell) { memset(cell->sent_rad, 0, sizeof cell->sent_rad); }

void ctl_cell_copy_frame(const ctl_cell *cell, uint8_t *grey, uint16_t *depth)
{
    const size_t n = (size_t)cell->width * (size_t)cell->height;
    if (grey)
        memcpy(grey, cell->grey, n);
    if (depth && cell->depth_mm)
        memcpy(depth, cell->depth_mm, n * sizeof *depth);
    else if (depth)
        memset(depth, 0, n * sizeof *depth);
}

/* What the robot will execute of the command: clamped to its bound. */
static void record_sent(ctl_cell *cell, const double *vel_rad_s, double step_s)
{
    for (int i = 0; i < cell->dof && i < MV_MAX_DOF; i++) {
        double v = vel_rad_s[i], lim = robot_vel_limit(cell->robot, i);
        if (lim > 0 && v > lim)
            v = lim;
        if (lim > 0 && v < -lim)
            v = -lim;
        cell->sent_rad[i] += v * step_s;
    }
}

void ctl_report_phase(const ctl_cell *cell, const char *phase)
{
    if (cell->sink.phase)
        cell->sink.phase(cell->sink.ctx, ctl_time_s(cell), phase, cell->label ? cell->label : "");
}

void ctl_report_fault(const ctl_cell *cell, const char *source, const char *what)
{
    if (cell->sink.fault)
        cell->sink.fault(cell->sink.ctx, ctl_time_s(cell), source, what);
}

/* Whether a depth camera's frame has any reading: every 61st pixel is
 * looked at (a prime step, so rows and columns are all visited across the
 * frame); a depth stream that died gives all zeros. */
static int depth_seen(const ctl_cell *cell)
{
    const size_t n = (size_t)cell->width * (size_t)cell->height;
    for (size_t i = 0; i < n; i += 61)
        if (cell->depth_mm[i])
            return 1;
    return 0;
}

static double cell_now_s(const ctl_cell *cell) { return cell->now_s ? cell->now_s(cell->clock_ctx) : mv_clock_now_s(); }

/* See ctl_cell.wait_until: the first frame number captured after the
 * action ended, handed over delay_s after its stamp. */
static void wait_for_fresh(ctl_cell *cell)
{
    if (!cell->wait_until || !cell->now_s || !cell->late_frames || cell->have_timing < 2 || !(cell->period_s > 0) ||
        !(cell->act_end_s > cell->last_stamp_s))
        return;
    const double k = floor((cell->act_end_s - cell->last_stamp_s) / cell->period_s) + 1.0;
    /* The least delay seen is never short of the camera's, so the frame is
     * there when the wait ends (late by at most the clock's granularity,
     * the simulator's physics step). */
    const double t = cell->last_stamp_s + k * cell->period_s + cell->delay_s;
    /* at most a second ahead: CTL_MAX_FRAME_WAIT_S */
    const double now = cell_now_s(cell);
    if (t > now && t - now < CTL_MAX_FRAME_WAIT_S)
        cell->wait_until(cell->clock_ctx, t);
}

/* The camera's period and hand-over delay, from the frame just grabbed. */
static void learn_timing(ctl_cell *cell)
{
    const double delay = cell_now_s(cell) - cell->frame.stamp_s;
    if (cell->have_timing && cell->frame.seq > cell->last_seq) {
        cell->period_s = (cell->frame.stamp_s - cell->last_stamp_s) / (double)(cell->frame.seq - cell->last_seq);
        cell->have_timing = 2;
    }
    if (!cell->have_timing || delay < cell->delay_s)
        cell->delay_s = delay;
    if (!cell->have_timing)
        cell->have_timing = 1;
    cell->last_stamp_s = cell->frame.stamp_s;
    cell->last_seq = cell->frame.seq;
}

mv_status ctl_grab(ctl_cell *cell)
{
    uint64_t prev_seq = cell->frame.seq;
    wait_for_fresh(cell);
    const double t0 = cell_now_s(cell);
    mv_status s = camera_grab_after(cell->camera, &cell->frame, cell->act_end_s);
    cell->stale += cell->frame.stale;
    cell->dropped += cell->frame.dropped;
    /* A backend that does not call its stamps live (the simulator) while
     * the opener named the clock they are on: the same check here. Without
     * it the simulated SR300 (100 ms latency) hands over the newest
     * delivered frame, captured in the middle of the 0.2 s action, and
     * every action is paired with a part of its motion. */
    for (int k = 0; s == MV_OK && cell->now_s && !camera_info(cell->camera)->live &&
                    cell->frame.stamp_s < cell->act_end_s;
         k++) {
        if (k == CAMERA_MAX_STALE) {
            s = MV_FAIL(MV_ERR_TIMEOUT, "%d frames in a row were captured before the action ended at %.3f s",
                        CAMERA_MAX_STALE, cell->act_end_s);
            break;
        }
        const uint64_t refused = cell->frame.seq;
        cell->stale++;
        cell->late_frames = 1;
        s = camera_grab(cell->camera, &cell->frame);
        if (s == MV_OK)
            cell->dropped += cell->frame.dropped;
        if (s == MV_OK && cell->frame.seq == refused)
            break; /* the same frame again: frozen, said below */
    }
    if (s == MV_OK && cell->grabs > 0 && cell->frame.seq == prev_seq) {
        robot_stop(cell->robot);
        ctl_report_fault(cell, "camera", "frozen: the same frame again");
        fprintf(stderr, "mavric: camera fault: frame %llu again: the camera froze (robot stopped)\n",
                (unsigned long long)prev_seq);
        return MV_ERR_DEVICE;
    }
    if (s != MV_OK) {
        robot_stop(cell->robot);
        ctl_report_fault(cell, "camera", mv_status_str(s));
        fprintf(stderr, "mavric: camera fault: %s (robot stopped)\n", mv_status_str(s));
        return s;
    }
    /* A burst of frames lost makes the grab wait (a live grab blocks until
     * the next delivered frame, the simulator runs the world on until one),
     * the arm going on blind under its last command meanwhile. A short burst
     * is only counted (dropped); one that kept the grab waiting longer than
     * CTL_MAX_FRAME_WAIT_S is a fault, as a live camera's timeout is. */
    const double waited = cell_now_s(cell) - t0;
    if (cell->grabs > 0 && waited > CTL_MAX_FRAME_WAIT_S) {
        robot_stop(cell->robot);
        char what[120];
        snprintf(what, sizeof what, "frames dropped: none delivered for %.2f s (%u lost)", waited,
                 (unsigned)cell->frame.dropped);
        ctl_report_fault(cell, "camera", what);
        fprintf(stderr, "mavric: camera fault: %s (robot stopped)\n", what);
        return MV_ERR_TIMEOUT;
    }
    if (camera_info(cell->camera)->has_depth && !depth_seen(cell)) {
        robot_stop(cell->robot);
        ctl_report_fault(cell, "camera", "depth lost: no reading in the frame");
        fprintf(stderr, "mavric: camera fault: frame %llu has no depth reading at all (robot stopped)\n",
                (unsigned long long)cell->frame.seq);
        return MV_ERR_DEVICE;
    }
    cell->grabs++;
    if (cell->wait_until && cell->now_s)
        learn_timing(cell);
    if (cell->sink.frame)
        cell->sink.frame(cell->sink.ctx, cell->frame.stamp_s, &cell->frame, cell->width, cell->height,
                         camera_info(cell->camera)->has_depth);
    return MV_OK;
}

mv_status ctl_act(ctl_cell *cell, int step, const double *vel_rad_s, double step_s)
{
    /* Every action passes here: after a stop signal none is sent. */
    int sig = mv_stop_signal();
    if (sig) {
        robot_stop(cell->robot);
        ctl_report_fault(cell, "signal", mv_stop_name(sig));
        return MV_ERR_INTERRUPTED;
    }
    /* Nor after the run's record began to be lost (a full disk, a dead sink). */
    const char *lost = cell->sink.failing ? cell->sink.failing(cell->sink.ctx) : NULL;
    if (lost) {
        robot_stop(cell->robot);
        ctl_report_fault(cell, "telemetry", lost);
        fprintf(stderr, "mavric: telemetry fault: %s (robot stopped)\n", lost);
        return MV_ERR_IO;
    }
    if (cell->sink.action)
        cell->sink.action(cell->sink.ctx, ctl_time_s(cell), step, cell->arm, cell->dof, vel_rad_s, step_s);
    mv_status s = robot_act(cell->robot, vel_rad_s, step_s);
    if (s == MV_OK)
        record_sent(cell, vel_rad_s, step_s);
    cell->act_end_s = cell->now_s ? cell->now_s(cell->clock_ctx) : mv_clock_now_s();
    if (s != MV_OK) {
        robot_stop(cell->robot);
        ctl_report_fault(cell, "robot", robot_fault(cell->robot));
        fprintf(stderr, "mavric: robot fault at step %d: %s (robot stopped)\n", step, robot_fault(cell->robot));
    }
    return s;
}
