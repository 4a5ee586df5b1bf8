/* Faults injected under the real control paths (issue 16): the backend calls
 * the controller makes, camera_grab and robot_act, are wrapped at link time
 * (src/control/module.mk) so that from a chosen call on the camera vanishes,
 * freezes (hands out the same frame again), loses its depth or drops a burst
 * of frames (the world runs on meanwhile, as a blocking grab waits), or the robot
 * reports a fault (as a servo's error bit or a bus timeout makes robot_act
 * fail), or the telemetry sink says it is losing the run's record. Mid-goal,
 * each must end the goal as a fault with the robot stopped,
 * the fault reported to the sink (MAVRIC_FAULT in the program), and no action
 * sent after it. */
#include "mv_test.h"

#include <stdio.h>
#include <string.h>

#include "control/ctl_servo.h"
#include "eval/eval_world.h"
#include "rig_fixture.h"

enum { F_NONE, F_VANISH, F_FREEZE, F_NO_DEPTH, F_ROBOT, F_DROP, F_SINK };
static int fault_kind;
static long calls, fault_at, acts_after_fault, faults_reported;
static char fault_text[128];
/* F_DROP: the burst, frames lost at the simulated SR300's 30 fps (Intel
 * RealSense SR300 datasheet: 640x480 colour and depth at 30 fps). */
static const double burst_fps = 30;
static int burst_frames;
static uint64_t seq_offset;     /* the device's frame counter jumped over the burst */
static sim_world *fault_world;

mv_status __real_camera_grab(mv_camera *c, mv_frame *f);
mv_status __real_robot_act(mv_robot *r, const double *vel_rad_s, double step_s);

mv_status __wrap_camera_grab(mv_camera *c, mv_frame *f)
{
    int on = fault_kind != F_NONE && ++calls >= fault_at;
    if (on && fault_kind == F_VANISH)
        return MV_ERR_DEVICE; /* unplugged */
    if (on && fault_kind == F_FREEZE)
        return MV_OK;         /* the last frame, its number and stamp, again */
    if (fault_kind == F_DROP && calls == fault_at) {
        /* No frame delivered for the burst: simulated time runs on, the arm
         * under its last command, as while a live grab blocks. */
        assert_int_equal(sim_step(fault_world, burst_frames / burst_fps), MV_OK);
        seq_offset += (uint64_t)burst_frames;
    }
    mv_status s = __real_camera_grab(c, f);
    if (s == MV_OK && fault_kind == F_DROP) {
        f->seq += seq_offset;
        if (calls == fault_at)
            f->dropped += (uint32_t)burst_frames;
    }
    if (s == MV_OK && on && fault_kind == F_NO_DEPTH && f->depth_mm)
        memset(f->depth_mm, 0, (size_t)camera_info(c)->width * (size_t)camera_info(c)->height * sizeof *f->depth_mm);
    return s;
}

/* F_SINK: the telemetry sink says it lost reports (a full disk under the log)
 * from its 4th question on. */
static const char *sink_failing(void *ctx)
{
    return fault_kind == F_SINK && ++calls >= fault_at ? "the log /x/log.lcm cannot be written: No space left"
                                                      : NULL;
}

mv_status __wrap_robot_act(mv_robot *r, const double *vel_rad_s, double step_s)
{
    if (faults_reported)
        acts_after_fault++;
    if (fault_kind == F_ROBOT && ++calls >= fault_at)
        return MV_ERR_DEVICE;
    return __real_robot_act(r, vel_rad_s, step_s);
}

static void count_fault(void *ctx, double time_s, const char *source, const char *what)
{
    faults_reported++;
    snprintf(fault_text, sizeof fault_text, "%s: %s", source, what);
}

static void seed_near_ee(ctl_servo *sr, mv_rig *rig)
{
    sim_point ee;
    assert_int_equal(eval_world_ee(&rig->world, &ee), MV_OK);
    float u[15], v[15];
    int n = 0;
    for (int dy = -30; dy <= 30 && n < 15; dy += 5)
        for (int dx = -30; dx <= 30 && n < 15; dx += 5)
            if (sim_label_arm(sim_gt_label_at(rig->world.sim, (float)(ee.u + dx), (float)(ee.v + dy))) == 0) {
                u[n] = (float)(ee.u + dx);
                v[n] = (float)(ee.v + dy);
                n++;
            }
    assert_int_equal(n, 15);
    assert_int_equal(ctl_servo_seed(sr, &rig->cell, u, v, 15, NULL), MV_OK);
}

/* A goal 60 px away (many steps); the fault begins at the kind's 4th call.
 * want NULL: the fault is to be ridden out (the goal converges, no report). */
static void expect_fault(int kind, const char *want)
{
    fault_kind = F_NONE;
    calls = acts_after_fault = faults_reported = 0;
    seq_offset = 0;
    fault_text[0] = '\0';
    mv_rig rig;
    assert_int_equal(fixture_open_rig(&rig, "scenarios/default.ini"), 0);
    fault_world = rig.world.sim;
    rig.cell.sink.fault = count_fault;
    rig.cell.sink.failing = sink_failing;
    ctl_servo_params p = ctl_servo_params_default();
    ctl_servo *sr = NULL;
    assert_int_equal(ctl_servo_create(&p, &rig.cell, &sr), MV_OK);
    assert_int_equal(ctl_grab(&rig.cell), MV_OK);
    seed_near_ee(sr, &rig);
    double S[3];
    ctl_servo_last(sr, S, NULL);
    double G[3] = {S[0] + 60, S[1] - 40, S[2]};
    fault_kind = kind;
    fault_at = 4;
    ctl_goal_result r;
    assert_int_equal(ctl_servo_goal(sr, &rig.cell, G, 0, NULL, NULL, &r), MV_OK);
    if (!want) {
        if (r.end != CTL_END_CONVERGED || faults_reported)
            fail_msg("fault %d: the goal ended '%s' after %d steps (%ld faults: %s), not converged", kind,
                     ctl_end_str(r.end), r.steps, faults_reported, fault_text);
        assert_true(calls >= fault_at); /* the burst came, mid-goal */
        assert_true(rig.cell.dropped >= (unsigned long)burst_frames); /* counted, not hidden */
        fault_kind = F_NONE;
        ctl_servo_destroy(sr);
        rig_close(&rig);
        return;
    }
    if (r.end != CTL_END_FAULT)
        fail_msg("fault %d: the goal ended '%s' after %d steps, not as a fault", kind, ctl_end_str(r.end), r.steps);
    assert_true(fixture_robot_stopped(&rig));
    assert_true(faults_reported >= 1);
    if (!strstr(fault_text, want))
        fail_msg("fault reported as '%s', wanted '%s'", fault_text, want);
    assert_int_equal(acts_after_fault, 0);
    fault_kind = F_NONE;
    ctl_servo_destroy(sr);
    rig_close(&rig);
}

static void test_that_a_camera_that_vanishes_stops_the_arm(void **state) { expect_fault(F_VANISH, "camera: device fault"); }
static void test_that_a_frozen_camera_stops_the_arm(void **state) { expect_fault(F_FREEZE, "camera: frozen"); }
static void test_that_lost_depth_stops_the_arm(void **state) { expect_fault(F_NO_DEPTH, "camera: depth lost"); }
static void test_that_a_robot_fault_stops_the_arm(void **state) { expect_fault(F_ROBOT, "robot"); }
static void test_that_a_failing_telemetry_sink_stops_the_arm(void **state)
{
    expect_fault(F_SINK, "telemetry: the log /x/log.lcm cannot be written");
}
/* 6 frames (0.2 s, one action's length) lost: the next frame serves. */
static void test_that_a_short_burst_of_dropped_frames_is_ridden_out(void **state)
{
    burst_frames = 6;
    expect_fault(F_DROP, NULL);
}
/* 45 frames (1.5 s): longer than CTL_MAX_FRAME_WAIT_S, the arm was blind. */
static void test_that_a_long_burst_of_dropped_frames_stops_the_arm(void **state)
{
    burst_frames = 45;
    expect_fault(F_DROP, "camera: frames dropped: none delivered for 1.50 s");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_that_a_camera_that_vanishes_stops_the_arm),
        cmocka_unit_test(test_that_a_frozen_camera_stops_the_arm),
        cmocka_unit_test(test_that_lost_depth_stops_the_arm),
        cmocka_unit_test(test_that_a_robot_fault_stops_the_arm),
        cmocka_unit_test(test_that_a_failing_telemetry_sink_stops_the_arm),
        cmocka_unit_test(test_that_a_short_burst_of_dropped_frames_is_ridden_out),
        cmocka_unit_test(test_that_a_long_burst_of_dropped_frames_stops_the_arm),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
