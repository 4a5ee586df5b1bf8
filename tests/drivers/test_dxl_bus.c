/* The Dynamixel driver (bus transactions and the velocity-commanded robot)
 * against the emulated servo bus of emu_bus.c: servos answer like real ones,
 * directly or through an ArbotiX-M, and faults are injected. A fake clock
 * makes the ticks instant. */
#include "mv_test.h"

#include <fcntl.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "drivers/dxl_bus.h"
#include "drivers/dxl_config.h"
#include "drivers/dxl_proto.h"
#include "drivers/dxl_robot.h"
#include "emu_bus.h"

/* ---- fixtures ---- */
static double g_now;
static double fake_now(void *ctx) { (void)ctx; return g_now; }
static void fake_sleep(void *ctx, double s) { (void)ctx; g_now += s; }

static const char *write_ini(const char *text)
{
    static char path[64];
    snprintf(path, sizeof path, "/tmp/mv_test_dxl_%d.ini", (int)getpid());
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
    return path;
}

/* Two MX-64 control joints (ID 1, 2) and an AX-12A gripper held (ID 3). */
static const char *P1_DIRECT =
    "[hardware]\nport = /dev/emu0\nbaud = 1000000\nprotocol = 1\nbridge = direct\ntick_hz = 10\n"
    "max_step_deg = 10\nwatchdog_s = 0.5\n"
    "[joint.waist]\nid = 1\nmodel = MX-64\nzero_tick = 2048\nmin_deg = -90\nmax_deg = 90\nmax_speed_deg_s = 60\n"
    "[joint.shoulder]\nid = 2\nmodel = MX-64\nzero_tick = 2048\nsign = -1\nmin_deg = -30\nmax_deg = 30\n"
    "max_speed_deg_s = 60\n"
    "[joint.gripper]\nid = 3\nmodel = AX-12A\nmin_deg = -40\nmax_deg = 40\ncontrol = 0\n";

static dxl_robot_params params_from(const char *ini, int protocol, emu_bridge bridge)
{
    dxl_robot_params p;
    dxl_robot_params_default(&p);
    char err[300];
    assert_int_equal(dxl_config_load(write_ini(ini), &p.hw, err, sizeof err), MV_OK);
    p.now_s = fake_now;
    p.sleep_s = fake_sleep;
    emu_bus_reset(protocol, bridge);
    g_now = 100.0;
    return p;
}

static dxl_robot *open_p1(void)
{
    dxl_robot_params p = params_from(P1_DIRECT, 1, EMU_DIRECT);
    emu_bus_add(1, "MX-64", 2048);
    emu_bus_add(2, "MX-64", 2148);
    emu_bus_add(3, "AX-12A", 512);
    dxl_robot *r = NULL;
    assert_int_equal(dxl_robot_open(&p, &r), MV_OK);
    return r;
}

static uint32_t goal_of(int id)
{
    emu_servo *s = emu_bus_servo(id);
    return dxl_get_le(s->table + s->addr_goal, s->goal_len);
}

/* ---- opening ---- */
static void test_that_open_turns_torque_on_and_holds_the_pose_found(void **state)
{
    dxl_robot *r = open_p1();
    assert_int_equal(dxl_robot_dof(r), 2);
    for (int id = 1; id <= 3; id++)
        assert_int_equal(emu_bus_servo(id)->table[24], 1);
    assert_int_equal(goal_of(1), 2048);
    assert_int_equal(goal_of(2), 2148);
    assert_int_equal(goal_of(3), 512);
    assert_near(dxl_robot_vel_limit(r, 0), 60 * M_PI / 180, 1e-9);
    /* Shoulder is mounted inverted: tick 2148 is -100 ticks of angle. */
    assert_near(dxl_robot_goal_rad(r, 1), -100 * 2 * M_PI / 4096, 1e-9);
    dxl_robot_close(r);
    assert_int_equal(emu_bus_stats().open, 0);
    dxl_robot_close(NULL);
}

static void test_that_open_refuses_a_wrong_model_a_missing_servo_and_a_missing_port(void **state)
{
    dxl_robot_params p = params_from(P1_DIRECT, 1, EMU_DIRECT);
    emu_bus_add(1, "MX-64", 2048);
    emu_bus_add(2, "MX-28", 2048); /* the file says MX-64 */
    emu_bus_add(3, "AX-12A", 512);
    dxl_robot *r = NULL;
    assert_int_equal(dxl_robot_open(&p, &r), MV_ERR_ARG);
    assert_null(r);
    assert_int_equal(emu_bus_servo(1)->table[24], 0); /* nothing was powered */

    p = params_from(P1_DIRECT, 1, EMU_DIRECT);
    emu_bus_add(1, "MX-64", 2048);
    emu_bus_add(3, "AX-12A", 512);
    assert_int_equal(dxl_robot_open(&p, &r), MV_ERR_TIMEOUT);

    p = params_from(P1_DIRECT, 1, EMU_DIRECT);
    emu_bus_set_port_name("/dev/emu1");
    assert_int_equal(dxl_robot_open(&p, &r), MV_ERR_DEVICE);
}

static void test_that_open_refuses_a_pose_outside_the_limits(void **state)
{
    dxl_robot_params p = params_from(P1_DIRECT, 1, EMU_DIRECT);
    emu_bus_add(1, "MX-64", 2048 + 1100); /* about 97 degrees, limit 90 */
    emu_bus_add(2, "MX-64", 2048);
    emu_bus_add(3, "AX-12A", 512);
    dxl_robot *r = NULL;
    assert_int_equal(dxl_robot_open(&p, &r), MV_ERR_STATE);
    assert_int_equal(goal_of(1), 2048 + 1100);
}

/* ---- commands ---- */
static void test_that_velocity_is_integrated_into_goal_positions(void **state)
{
    dxl_robot *r = open_p1();
    emu_stats before = emu_bus_stats();
    const double v[2] = {0.5, 0.25};
    assert_int_equal(dxl_robot_act(r, v, 1.0), MV_OK);
    emu_stats after = emu_bus_stats();
    /* 10 Hz for 1 s: ten SYNC_WRITEs of goal and speed at address 30. */
    assert_int_equal(after.sync_writes - before.sync_writes, 10);
    assert_int_equal(after.last_sync_addr, 30);
    assert_int_equal(after.last_sync_len, 4);
    assert_near(g_now, 101.0, 1e-9);
    assert_near(dxl_robot_goal_rad(r, 0), 0.5, 2 * M_PI / 4096);
    assert_near(dxl_robot_goal_rad(r, 1), -100 * 2 * M_PI / 4096 + 0.25, 2 * M_PI / 4096);
    assert_int_equal(goal_of(1), 2048 + 326);       /* 0.5 rad = 325.9 ticks */
    assert_int_equal(goal_of(2), 2148 - 163);       /* inverted */
    assert_int_equal(goal_of(3), 512);              /* the gripper is held */
    /* Moving speed matches: 0.05 rad per 0.1 s tick = 28.6 deg/s, +20%, in 0.114 rpm units. */
    emu_servo *s = emu_bus_servo(1);
    int spd = (int)dxl_get_le(s->table + 32, 2);
    assert_in_range(spd, 49, 52);
    /* Present positions were read for telemetry. */
    assert_near(dxl_robot_present_rad(r, 0), dxl_robot_goal_rad(r, 0), 2 * M_PI / 4096);
    dxl_robot_close(r);
}

static void test_that_commands_are_clamped_to_speed_step_and_limits(void **state)
{
    dxl_robot *r = open_p1();
    /* 10 rad/s is far above the 60 deg/s limit: 1.047 rad in 1 s. */
    const double fast[2] = {10.0, 0.0};
    assert_int_equal(dxl_robot_act(r, fast, 1.0), MV_OK);
    assert_near(dxl_robot_goal_rad(r, 0), 60 * M_PI / 180, 2 * M_PI / 4096);
    /* Keep going: the goal stops at the 90 degree limit. */
    assert_int_equal(dxl_robot_act(r, fast, 1.0), MV_OK);
    assert_near(dxl_robot_goal_rad(r, 0), M_PI / 2, 2 * M_PI / 4096);
    dxl_robot_stats st = dxl_robot_get_stats(r);
    assert_true(st.clamped_limit > 0);
    assert_true(st.clamped_step > 0);
    /* The shoulder's +-30 degrees, inverted: ticks stay within 2048 -+ 341. */
    const double down[2] = {0.0, -1.0};
    assert_int_equal(dxl_robot_act(r, down, 2.0), MV_OK);
    assert_near(dxl_robot_goal_rad(r, 1), -30 * M_PI / 180, 2 * M_PI / 4096);
    assert_in_range(goal_of(2), 2048, 2048 + 342);
    dxl_robot_close(r);

    /* One tick of 1 s at 60 deg/s is cut to max_step_deg = 10. */
    dxl_robot_params p = params_from(P1_DIRECT, 1, EMU_DIRECT);
    p.tick_hz = 1;
    emu_bus_add(1, "MX-64", 2048);
    emu_bus_add(2, "MX-64", 2048);
    emu_bus_add(3, "AX-12A", 512);
    assert_int_equal(dxl_robot_open(&p, &r), MV_OK);
    const double one[2] = {1.0, 0.0};
    assert_int_equal(dxl_robot_act(r, one, 1.0), MV_OK);
    assert_near(dxl_robot_goal_rad(r, 0), 10 * M_PI / 180, 2 * M_PI / 4096);
    /* NaN is refused and latches a fault. */
    const double bad[2] = {NAN, 0};
    assert_int_equal(dxl_robot_act(r, bad, 1.0), MV_ERR_ARG);
    assert_int_equal(dxl_robot_act(r, one, 1.0), MV_ERR_ARG);
    dxl_robot_close(r);
}

static void test_that_a_gap_longer_than_the_watchdog_resumes_from_the_hold(void **state)
{
    dxl_robot *r = open_p1();
    const double v[2] = {0.2, 0.0};
    assert_int_equal(dxl_robot_act(r, v, 0.5), MV_OK);
    double g = dxl_robot_goal_rad(r, 0);
    g_now += 10.0; /* the caller went away for 10 s */
    assert_int_equal(dxl_robot_act(r, v, 0.5), MV_OK);
    /* Only the 0.5 s commanded, not the 10 s gap, moved the goal. */
    assert_near(dxl_robot_goal_rad(r, 0) - g, 0.1, 2 * M_PI / 4096);
    assert_int_equal(dxl_robot_get_stats(r).watchdog_holds, 1);
    dxl_robot_close(r);
}

static void test_that_steady_state_commands_allocate_nothing(void **state)
{
    dxl_robot *r = open_p1();
    const double v[2] = {0.1, -0.1};
    assert_int_equal(dxl_robot_act(r, v, 0.2), MV_OK);
    unsigned long before = alloc_count();
    for (int i = 0; i < 50; i++) {
        const double w[2] = {0.1 * ((i % 3) - 1), 0.05};
        assert_int_equal(dxl_robot_act(r, w, 0.2), MV_OK);
    }
    assert_int_equal(alloc_count(), before);
    dxl_robot_close(r);
}

/* ---- the goal callback, for driving a simulated arm from the emulated servos ---- */
typedef struct { int calls; uint32_t last[8]; } goal_log;
static void on_goal(void *ctx, int id, uint32_t tick)
{
    goal_log *g = ctx;
    g->calls++;
    if (id >= 0 && id < 8)
        g->last[id] = tick;
}

static void test_that_the_emulated_bus_reports_goal_positions(void **state)
{
    dxl_robot *r = open_p1();
    goal_log g = {0};
    emu_bus_on_goal(on_goal, &g);
    const double v[2] = {0.5, 0.0};
    assert_int_equal(dxl_robot_act(r, v, 0.3), MV_OK);
    assert_int_equal(g.calls, 3 * 3); /* 3 ticks x 3 servos */
    assert_int_equal(g.last[1], goal_of(1));
    assert_int_equal(g.last[3], 512);
    dxl_robot_close(r);
}

/* ---- faults ---- */
static void test_that_a_servo_that_stops_answering_stops_the_arm(void **state)
{
    dxl_robot *r = open_p1();
    const double v[2] = {0.1, 0.1};
    emu_bus_drop_replies(-1);
    emu_stats before = emu_bus_stats();
    assert_int_equal(dxl_robot_act(r, v, 1.0), MV_ERR_TIMEOUT);
    emu_stats after = emu_bus_stats();
    assert_non_null(strstr(dxl_robot_fault(r), "no reply in 3 attempts"));
    assert_int_equal(after.reads - before.reads, 3);     /* the read, then 2 retries: no more */
    /* The hold went out after the fault, and nothing moves any more. */
    uint32_t held = goal_of(1);
    assert_int_equal(dxl_robot_act(r, v, 1.0), MV_ERR_TIMEOUT);
    assert_int_equal(goal_of(1), held);
    assert_int_equal(dxl_robot_stop(r), MV_ERR_TIMEOUT);
    dxl_robot_close(r);
}

static void test_that_transient_trouble_is_retried_and_survived(void **state)
{
    dxl_robot *r = open_p1();
    const double v[2] = {0.1, 0.1};
    emu_bus_corrupt_replies(1);
    assert_int_equal(dxl_robot_act(r, v, 0.1), MV_OK);
    emu_bus_wrong_id_replies(1);
    assert_int_equal(dxl_robot_act(r, v, 0.1), MV_OK);
    emu_bus_drop_replies(2);
    assert_int_equal(dxl_robot_act(r, v, 0.1), MV_OK);
    emu_bus_short_reads(1);
    assert_int_equal(dxl_robot_act(r, v, 0.5), MV_OK);
    dxl_robot_stats st = dxl_robot_get_stats(r);
    assert_true(st.bus.corrupt >= 1);
    assert_true(st.bus.wrong_id >= 1);
    assert_true(st.bus.retries >= 3);
    assert_string_equal(dxl_robot_fault(r), "");
    dxl_robot_close(r);
}

static void test_that_repeated_corrupt_replies_are_a_device_fault(void **state)
{
    dxl_robot *r = open_p1();
    const double v[2] = {0.1, 0.1};
    emu_bus_corrupt_replies(-1);
    assert_int_equal(dxl_robot_act(r, v, 1.0), MV_ERR_DEVICE);
    assert_non_null(strstr(dxl_robot_fault(r), "corrupt"));
    dxl_robot_close(r);
}

static void test_that_an_overload_error_bit_stops_the_arm(void **state)
{
    dxl_robot *r = open_p1();
    const double v[2] = {0.1, 0.1};
    emu_bus_servo(2)->error = DXL1_ERR_OVERLOAD;
    assert_int_equal(dxl_robot_act(r, v, 1.0), MV_ERR_DEVICE);
    assert_non_null(strstr(dxl_robot_fault(r), "shoulder (ID 2) reports: overload"));
    dxl_robot_close(r);
}

static void test_that_a_joint_far_behind_its_goal_is_a_fault(void **state)
{
    dxl_robot *r = open_p1();
    emu_servo *s = emu_bus_servo(1);
    s->follow = 0; /* blocked: never moves */
    const double v[2] = {1.0, 0.0};
    assert_int_equal(dxl_robot_act(r, v, 1.0), MV_ERR_DEVICE);
    assert_non_null(strstr(dxl_robot_fault(r), "behind its goal"));
    dxl_robot_close(r);
}

static void test_that_a_vanished_port_fails_every_call_without_retrying_for_ever(void **state)
{
    dxl_robot *r = open_p1();
    const double v[2] = {0.1, 0.1};
    emu_bus_vanish_after(5);
    assert_int_equal(dxl_robot_act(r, v, 2.0), MV_ERR_DEVICE);
    assert_non_null(strstr(dxl_robot_fault(r), "failed"));
    assert_int_equal(dxl_robot_act(r, v, 2.0), MV_ERR_DEVICE);
    assert_int_equal(dxl_robot_stop(r), MV_ERR_DEVICE);
    dxl_robot_close(r);
}

/* ---- signals ---- */
static int g_raise_after = -1;
static void raise_on_sync_write(void *ctx, int id, int inst)
{
    (void)ctx;
    if (id == DXL_ID_BROADCAST && inst == DXL_INST_SYNC_WRITE && g_raise_after >= 0 && g_raise_after-- == 0)
        raise(SIGINT);
}

static void test_that_sigint_holds_the_arm_and_fails_later_calls(void **state)
{
    /* Whatever the test was started with (a background job of a
     * non-interactive shell starts with SIGINT ignored). */
    struct sigaction was;
    sigaction(SIGINT, NULL, &was);
    dxl_robot *r = open_p1();
    g_raise_after = 3; /* during the fourth tick */
    emu_bus_on_packet(raise_on_sync_write, NULL);
    const double v[2] = {0.5, 0.0};
    emu_stats before = emu_bus_stats();
    assert_int_equal(dxl_robot_act(r, v, 1.0), MV_ERR_DEVICE);
    emu_stats after = emu_bus_stats();
    assert_non_null(strstr(dxl_robot_fault(r), "SIGINT"));
    /* Four ticks went out, then one hold of the same goals; not ten ticks. */
    assert_int_equal(after.sync_writes - before.sync_writes, 5);
    assert_near(dxl_robot_goal_rad(r, 0), 4 * 0.05, 2 * M_PI / 4096);
    assert_int_equal(goal_of(1), 2048 + (int)lround(4 * 0.05 * 4096 / (2 * M_PI)));
    assert_int_equal(dxl_robot_act(r, v, 1.0), MV_ERR_DEVICE);
    emu_bus_on_packet(NULL, NULL);
    dxl_robot_close(r);
    /* The previous SIGINT disposition is back after close. */
    struct sigaction sa;
    sigaction(SIGINT, NULL, &sa);
    assert_true(sa.sa_handler == was.sa_handler);
}

/* ---- other buses ---- */
static const char *P1_ARBOTIX =
    "[hardware]\nport = /dev/emu0\nbaud = 115200\nprotocol = 1\nbridge = arbotix\ntick_hz = 20\n"
    "[joint.a]\nid = 1\nmodel = MX-28\nmin_deg = -90\nmax_deg = 90\n"
    "[joint.b]\nid = 2\nmodel = AX-12A\nmin_deg = -90\nmax_deg = 90\n";

static void test_that_the_arbotix_bridge_is_driven_within_what_it_forwards(void **state)
{
    dxl_robot_params p = params_from(P1_ARBOTIX, 1, EMU_ARBOTIX);
    emu_bus_add(1, "MX-28", 2000);
    emu_bus_add(2, "AX-12A", 500);
    dxl_robot *r = NULL;
    assert_int_equal(dxl_robot_open(&p, &r), MV_OK);
    assert_int_equal(emu_bus_stats().pings, 0); /* the bridge does not forward PING */
    const double v[2] = {0.3, -0.3};
    assert_int_equal(dxl_robot_act(r, v, 0.5), MV_OK);
    assert_int_equal(emu_bus_stats().sync_writes, 1 + 10);
    assert_near(dxl_robot_goal_rad(r, 0) - dxl_joint_tick_to_rad(&p.hw.joints[0], 2000), 0.15, 0.002);
    dxl_robot_close(r);

    /* The combined read (0x84) gets both positions in one reply... */
    dxl_bus_params bp = {"/dev/emu0", 115200, 1, DXL_BRIDGE_ARBOTIX, 0.02, 1, NULL};
    dxl_bus *b = NULL;
    assert_int_equal(dxl_bus_open(&bp, &b), MV_OK);
    const uint8_t ids[2] = {1, 2};
    uint8_t pos[4];
    int answered[2];
    assert_int_equal(dxl_bus_sync_read(b, 36, 2, ids, 2, pos, answered, NULL), MV_OK);
    assert_int_equal(emu_bus_stats().arb_reads, 1);
    assert_int_equal(dxl_get_le(pos, 2), goal_of(1));
    assert_int_equal(dxl_get_le(pos + 2, 2), goal_of(2));
    /* ...and names a servo that is silent (FF bytes in the reply). */
    emu_bus_servo(2)->silent = 1;
    assert_int_equal(dxl_bus_sync_read(b, 36, 2, ids, 2, pos, answered, NULL), MV_ERR_TIMEOUT);
    assert_int_equal(answered[0], 1);
    assert_int_equal(answered[1], 0);
    assert_non_null(strstr(dxl_bus_fault(b), "ID 2"));
    /* Reads of more than two bytes are not forwarded by the bridge: refused here. */
    assert_int_equal(dxl_bus_read(b, 1, 36, 4, pos, NULL), MV_ERR_ARG);
    dxl_bus_close(b);
}

static const char *P2_DIRECT =
    "[hardware]\nport = /dev/emu0\nprotocol = 2\nbridge = direct\ntick_hz = 50\n"
    "[joint.a]\nid = 11\nmodel = XM430-W350\nmin_deg = -90\nmax_deg = 90\n"
    "[joint.b]\nid = 12\nmodel = XM430-W350\nmin_deg = -90\nmax_deg = 90\n";

static void test_that_protocol2_servos_get_profile_velocity_and_goal_in_one_sync_write(void **state)
{
    dxl_robot_params p = params_from(P2_DIRECT, 2, EMU_DIRECT);
    emu_bus_add(11, "XM430-W350", 2048);
    emu_bus_add(12, "XM430-W350", 1500);
    dxl_robot *r = NULL;
    assert_int_equal(dxl_robot_open(&p, &r), MV_OK);
    assert_int_equal(emu_bus_servo(11)->table[64], 1);
    assert_int_equal(emu_bus_stats().pings, 2);
    const double v[2] = {-0.4, 0.4};
    assert_int_equal(dxl_robot_act(r, v, 0.2), MV_OK);
    emu_stats st = emu_bus_stats();
    assert_int_equal(st.last_sync_addr, 112);
    assert_int_equal(st.last_sync_len, 8);
    assert_int_equal(goal_of(11), 2048 - (int)lround(0.08 * 4096 / (2 * M_PI)));
    assert_true(dxl_get_le(emu_bus_servo(11)->table + 112, 4) > 0); /* never 0 (= unlimited) */
    dxl_robot_close(r);

    dxl_bus_params bp = {"/dev/emu0", 1000000, 2, DXL_BRIDGE_DIRECT, 0.02, 1, NULL};
    dxl_bus *b = NULL;
    assert_int_equal(dxl_bus_open(&bp, &b), MV_OK);
    const uint8_t ids[2] = {11, 12};
    uint8_t pos[8];
    assert_int_equal(dxl_bus_sync_read(b, 132, 4, ids, 2, pos, NULL, NULL), MV_OK);
    assert_int_equal(dxl_get_le(pos + 4, 4), goal_of(12));
    int model = 0;
    assert_int_equal(dxl_bus_ping(b, 12, &model, NULL), MV_OK);
    assert_int_equal(model, 1020);
    dxl_bus_close(b);
}

static dxl_robot *open_p2(void)
{
    dxl_robot_params p = params_from(P2_DIRECT, 2, EMU_DIRECT);
    emu_bus_add(11, "XM430-W350", 2048);
    emu_bus_add(12, "XM430-W350", 1500);
    dxl_robot *r = NULL;
    assert_int_equal(dxl_robot_open(&p, &r), MV_OK);
    return r;
}

static void test_that_protocol2_reads_every_present_position_with_one_sync_read(void **state)
{
    dxl_robot *r = open_p2();
    unsigned long reads = emu_bus_stats().reads, sync = emu_bus_stats().sync_reads;
    const double v[2] = {0.2, -0.2};
    assert_int_equal(dxl_robot_act(r, v, 0.2), MV_OK); /* 10 ticks at 50 Hz */
    emu_stats st = emu_bus_stats();
    assert_int_equal(st.sync_reads - sync, 10);
    assert_int_equal(st.reads - reads, 0);
    assert_int_equal(dxl_robot_get_stats(r).sync_reads, 10);
    /* Both joints' present positions known after the first tick. */
    assert_false(isnan(dxl_robot_present_rad(r, 0)));
    assert_false(isnan(dxl_robot_present_rad(r, 1)));
    dxl_robot_close(r);
}

static void test_that_the_bus_watchdog_is_armed_and_rearmed_after_a_silence(void **state)
{
    dxl_robot *r = open_p2();
    /* 100 ms by default: 5 units of 20 ms, in every servo, torque on. */
    assert_int_equal(emu_bus_servo(11)->table[98], 5);
    assert_int_equal(emu_bus_servo(12)->table[98], 5);
    const double v[2] = {0.3, 0.3};
    assert_int_equal(dxl_robot_act(r, v, 0.1), MV_OK);
    assert_int_equal(dxl_robot_get_stats(r).watchdog_rearms, 0);
    /* The controller thinks for 2 s: the servos stop by themselves. */
    g_now += 2.0;
    emu_bus_watchdog_expire();
    uint32_t before = goal_of(11);
    assert_int_equal(dxl_robot_act(r, v, 0.1), MV_OK);
    /* Cleared and armed again before the first goal: the goals are taken. */
    assert_int_equal(dxl_robot_get_stats(r).watchdog_rearms, 1);
    assert_int_equal(emu_bus_stats().refused_goals, 0);
    assert_true(goal_of(11) > before);
    assert_int_equal(emu_bus_servo(11)->table[98], 5);
    dxl_robot_close(r);
    /* A clean exit leaves it off. */
    assert_int_equal(emu_bus_servo(11)->table[98], 0);
    /* Protocol 1.0 servos have no such register: nothing written there. */
    r = open_p1();
    assert_int_equal(emu_bus_servo(1)->table[98], 0);
    dxl_robot_close(r);
}

static void test_that_half_duplex_echoes_are_skipped_in_both_protocols(void **state)
{
    for (int protocol = 1; protocol <= 2; protocol++) {
        dxl_robot *r;
        if (protocol == 1) {
            dxl_robot_params p = params_from(P1_DIRECT, 1, EMU_DIRECT);
            emu_bus_echo(1);
            emu_bus_add(1, "MX-64", 2048);
            emu_bus_add(2, "MX-64", 2148);
            emu_bus_add(3, "AX-12A", 512);
            r = NULL;
            assert_int_equal(dxl_robot_open(&p, &r), MV_OK);
        } else {
            dxl_robot_params p = params_from(P2_DIRECT, 2, EMU_DIRECT);
            emu_bus_echo(1);
            emu_bus_add(11, "XM430-W350", 2048);
            emu_bus_add(12, "XM430-W350", 1500);
            r = NULL;
            assert_int_equal(dxl_robot_open(&p, &r), MV_OK);
        }
        const double v[2] = {0.2, 0.1};
        assert_int_equal(dxl_robot_act(r, v, 0.3), MV_OK);
        dxl_robot_stats st = dxl_robot_get_stats(r);
        assert_int_equal(st.bus.timeouts, 0);
        assert_int_equal(st.bus.corrupt, 0);
        assert_int_equal(st.bus.retries, 0);
        assert_false(isnan(dxl_robot_present_rad(r, 0)));
        dxl_robot_close(r);
        emu_bus_echo(0);
    }
}

static void test_that_reboot_is_offered_on_protocol2_and_never_sent_on_its_own(void **state)
{
    dxl_robot *r = open_p2();
    const double v[2] = {0.2, 0.1};
    assert_int_equal(dxl_robot_act(r, v, 0.3), MV_OK);
    dxl_robot_close(r);
    assert_int_equal(emu_bus_stats().reboots, 0);
    dxl_bus_params bp = {"/dev/emu0", 1000000, 2, DXL_BRIDGE_DIRECT, 0.02, 1, NULL};
    dxl_bus *b = NULL;
    assert_int_equal(dxl_bus_open(&bp, &b), MV_OK);
    emu_bus_servo(12)->error = DXL2_ERR_ALERT; /* a hardware-error shutdown */
    uint8_t e = 0xFF;
    assert_int_equal(dxl_bus_reboot(b, 12, &e), MV_OK);
    assert_int_equal(e, 0);
    assert_int_equal(emu_bus_servo(12)->reboots, 1);
    assert_int_equal(emu_bus_servo(12)->error, 0);
    assert_int_equal(emu_bus_servo(11)->reboots, 0);
    dxl_bus_close(b);
    /* Protocol 1.0 has no REBOOT: refused before anything is sent. */
    emu_bus_reset(1, EMU_DIRECT);
    emu_bus_add(1, "MX-64", 2048);
    dxl_bus_params b1 = {"/dev/emu0", 1000000, 1, DXL_BRIDGE_DIRECT, 0.02, 1, NULL};
    assert_int_equal(dxl_bus_open(&b1, &b), MV_OK);
    unsigned long sent = emu_bus_stats().packets;
    assert_int_equal(dxl_bus_reboot(b, 1, NULL), MV_ERR_UNSUPPORTED);
    assert_int_equal(emu_bus_stats().packets, sent);
    dxl_bus_close(b);
}

static void write_file(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
}

static void test_that_the_adapters_latency_timer_is_read_from_sysfs(void **state)
{
    char root[64], dir[160], file[200], cmd[200];
    snprintf(root, sizeof root, "/tmp/mv_test_sysfs_%d", (int)getpid());
    snprintf(dir, sizeof dir, "%s/bus/usb-serial/devices/emu0", root);
    snprintf(cmd, sizeof cmd, "mkdir -p %s", dir);
    assert_int_equal(system(cmd), 0);
    snprintf(file, sizeof file, "%s/latency_timer", dir);
    emu_bus_reset(2, EMU_DIRECT);
    dxl_bus_params bp = {"/dev/emu0", 1000000, 2, DXL_BRIDGE_DIRECT, 0.02, 1, root};
    dxl_bus *b = NULL;
    /* FTDI's default: read, and warned about with the command that fixes it. */
    write_file(file, "16\n");
    char errpath[96];
    snprintf(errpath, sizeof errpath, "%s/stderr", root);
    fflush(stderr);
    int saved = dup(2), fd = open(errpath, O_CREAT | O_TRUNC | O_WRONLY, 0644);
    mv_log_level level = mv_log_get_level();
    mv_log_set_level(MV_LOG_WARN);
    dup2(fd, 2);
    mv_status st = dxl_bus_open(&bp, &b);
    fflush(stderr);
    dup2(saved, 2);
    close(saved);
    close(fd);
    mv_log_set_level(level);
    assert_int_equal(st, MV_OK);
    assert_int_equal(dxl_bus_latency_timer_ms(b), 16);
    dxl_bus_close(b);
    char said[1024] = "", want[300];
    FILE *f = fopen(errpath, "r");
    assert_non_null(f);
    size_t n = fread(said, 1, sizeof said - 1, f);
    said[n] = '\0';
    fclose(f);
    snprintf(want, sizeof want, "echo 1 | sudo tee %s", file);
    if (!strstr(said, "latency timer is 16 ms") || !strstr(said, want))
        fail_msg("the warning does not say what to do: %s", said);
    write_file(file, "1\n");
    assert_int_equal(dxl_bus_open(&bp, &b), MV_OK);
    assert_int_equal(dxl_bus_latency_timer_ms(b), 1);
    dxl_bus_close(b);
    /* Not a USB-serial adapter: nothing to say. */
    remove(file);
    assert_int_equal(dxl_bus_open(&bp, &b), MV_OK);
    assert_int_equal(dxl_bus_latency_timer_ms(b), -1);
    dxl_bus_close(b);
    snprintf(cmd, sizeof cmd, "rm -rf %s", root);
    assert_int_equal(system(cmd), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_that_open_turns_torque_on_and_holds_the_pose_found),
        cmocka_unit_test(test_that_open_refuses_a_wrong_model_a_missing_servo_and_a_missing_port),
        cmocka_unit_test(test_that_open_refuses_a_pose_outside_the_limits),
        cmocka_unit_test(test_that_velocity_is_integrated_into_goal_positions),
        cmocka_unit_test(test_that_commands_are_clamped_to_speed_step_and_limits),
        cmocka_unit_test(test_that_a_gap_longer_than_the_watchdog_resumes_from_the_hold),
        cmocka_unit_test(test_that_steady_state_commands_allocate_nothing),
        cmocka_unit_test(test_that_the_emulated_bus_reports_goal_positions),
        cmocka_unit_test(test_that_a_servo_that_stops_answering_stops_the_arm),
        cmocka_unit_test(test_that_transient_trouble_is_retried_and_survived),
        cmocka_unit_test(test_that_repeated_corrupt_replies_are_a_device_fault),
        cmocka_unit_test(test_that_an_overload_error_bit_stops_the_arm),
        cmocka_unit_test(test_that_a_joint_far_behind_its_goal_is_a_fault),
        cmocka_unit_test(test_that_a_vanished_port_fails_every_call_without_retrying_for_ever),
        cmocka_unit_test(test_that_sigint_holds_the_arm_and_fails_later_calls),
        cmocka_unit_test(test_that_the_arbotix_bridge_is_driven_within_what_it_forwards),
        cmocka_unit_test(test_that_protocol2_servos_get_profile_velocity_and_goal_in_one_sync_write),
        cmocka_unit_test(test_that_protocol2_reads_every_present_position_with_one_sync_read),
        cmocka_unit_test(test_that_the_bus_watchdog_is_armed_and_rearmed_after_a_silence),
        cmocka_unit_test(test_that_half_duplex_echoes_are_skipped_in_both_protocols),
        cmocka_unit_test(test_that_reboot_is_offered_on_protocol2_and_never_sent_on_its_own),
        cmocka_unit_test(test_that_the_adapters_latency_timer_is_read_from_sysfs),
    };
    mv_log_set_level(MV_LOG_ERROR);
    return cmocka_run_group_tests(tests, NULL, NULL);
}
