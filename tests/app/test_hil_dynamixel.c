/* Hardware in the loop: `mavric recognize` and `mavric reach` with the real
 * Dynamixel driver code (protocol 1.0 through an ArbotiX-M, as the shipped
 * hardware/widowx.ini describes) talking to an emulated servo bus whose
 * servos move the simulated arm, on the simulated clock. The camera is the
 * simulator's. So the driver's velocity-to-goal integration, clamping and
 * ticking are what move the arm the controller sees. */
#include "mv_test.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <dirent.h>

#include "../drivers/emu_bus.h"
#include "hil_servos.h"
#include "cmd_run.h"
#include "test_telemetry_util.h"
#include "app/commands.h"
#include "app/log_reader.h"
#include "app/rig.h"
#include "drivers/dxl_config.h"
#include "drivers/dxl_proto.h"
#include "sim_ode/sim.h"

static char hil_ini[128];

/* This binary's run directory under /tmp (made before the tests, removed
 * after them), and paths in it. */
static char run_dir[64];
#define run_path(name) tu_path(run_dir, name)

typedef struct {
    sim_world *world;
    hil_servos servos;
    double now_s;
} hil_state;

static hil_state hil;
/* Watches the bus of the next run (installed after rig_open resets it). */
static emu_packet_fn hil_packet_fn;

static double hil_now(void *ctx) { return ((hil_state *)ctx)->now_s; }

/* Between ticks the servos move toward their goals: the sim arm is driven
 * at the velocity that gets there in dt (the sim clamps it to its bounds). */
static void hil_sleep(void *ctx, double dt)
{
    hil_state *h = ctx;
    if (!(dt > 0))
        return;
    double q[SIM_ARM_JOINTS], v[SIM_ARM_JOINTS];
    int dof = sim_arm_dof(h->world, 0);
    sim_get_joints(h->world, 0, q);
    for (int k = 0; k < dof; k++)
        v[k] = (h->servos.goal_rad[k] - q[k]) / dt;
    sim_set_velocity(h->world, 0, v);
    sim_step(h->world, dt);
    h->now_s += dt;
}

/* Overrides the program's no-op: the emulated servos start where the
 * simulated arm is, and the robot backend runs on the simulated clock. */
void rig_hil_hook(struct sim_world *world, mv_robot_config *rc, mv_camera_config *cc)
{
    (void)cc;
    hil.world = world;
    hil.now_s = 0;
    double q[SIM_ARM_JOINTS];
    sim_get_joints(world, 0, q);
    hil_servos_start(&hil.servos, hil_ini, q);
    emu_bus_on_packet(hil_packet_fn, NULL);
    rc->hardware_ini = hil_ini;
    rc->now_s = hil_now;
    rc->sleep_s = hil_sleep;
    rc->clock_ctx = &hil;
}

static void test_that_recognize_finds_the_end_effector_through_the_dynamixel_driver(void **state)
{
    hil_write_widowx_ini(hil_ini);
    char out[16384];
    char *argv[] = {"recognize", "--scenario", "scenarios/default.ini", "--steps", "40", "--hardware",
                    (char *)hil_ini, "--no-log", "--no-pictures", "--out", (char *)run_path("recog"), "--json"};
    int status = hil_run_command(out, sizeof out, NULL, 0, (int)(sizeof argv / sizeof *argv), argv);
    if (status != 0)
        fail_msg("recognize exit %d: %s", status, out);
    /* The driver really moved the arm: every step sent goals on the bus. */
    emu_stats st = emu_bus_stats();
    assert_true(st.sync_writes >= 40 * 5);
    assert_true(hil.servos.goals_seen > 0);
    assert_true(hil.now_s >= 40 * 0.2 - 1e-6);
    /* The MRCP lands on the end-effector region of the arm the driver moved. */
    if (!strstr(out, "\"region_hit\":true"))
        fail_msg("the MRCP missed the end-effector through the driver: %s", out);
}

static void test_that_reach_servoes_through_the_dynamixel_driver(void **state)
{
    hil_write_widowx_ini(hil_ini);
    char out[16384];
    char *argv[] = {"reach", "--scenario", "scenarios/default.ini", "--explore-steps", "40", "--goals", "2",
                    "--max-steps", "80", "--hardware", (char *)hil_ini, "--no-log", "--quiet",
                    "--out", (char *)run_path("reach"), "--json"};
    int status = hil_run_command(out, sizeof out, NULL, 0, (int)(sizeof argv / sizeof *argv), argv);
    if (status != 0)
        fail_msg("reach exit %d: %s", status, out);
    /* Every goal was reached in the image through the driver, and the 3-D
     * error is what self-recognition left (the MRCP's offset from the true
     * end-effector), not more. */
    assert_near(json_field(out, "etr"), 1.0, 1e-9);
    double err_cm = json_field(out, "median_error_cm"), recog_cm = json_field(out, "recog_ee_error_cm");
    if (!(err_cm < recog_cm + 1.5))
        fail_msg("median_error_cm %.2f, recognition %.2f, through the driver: %s", err_cm, recog_cm, out);
}

static void test_that_servo_check_reports_every_servo_and_a_missing_one(void **state)
{
    hil_write_widowx_ini(hil_ini);
    double q[SIM_ARM_JOINTS] = {0.1, -0.2, 0.3, 0, 0};
    hil_servos_start(&hil.servos, hil_ini, q);
    char out[16384];
    char *argv[] = {"servo-check", "--hardware", (char *)hil_ini, "--json"};
    int status = hil_run_command(out, sizeof out, NULL, 0, 4, argv);
    if (status != 0)
        fail_msg("servo-check exit %d: %s", status, out);
    for (int i = 0; i < hil.servos.hw.n_joints; i++)
        if (!strstr(out, hil.servos.hw.joints[i].name))
            fail_msg("no line for %s in: %s", hil.servos.hw.joints[i].name, out);
    unsigned long writes_before = emu_bus_stats().sync_writes;
    emu_bus_servo(hil.servos.hw.joints[2].id)->silent = 1;
    status = hil_run_command(out, sizeof out, NULL, 0, 4, argv);
    assert_int_equal(status, 1);
    assert_int_equal(emu_bus_stats().sync_writes, writes_before); /* it moved nothing */
}

/* ---- faults through the bus, mid-reach ----
 * The emulated bus turns bad at a chosen goal write (SYNC_WRITE) while
 * `reach` servoes: its replies stop, arrive corrupt (checksum, another ID,
 * cut short), or a servo sets its overload bit. Each must end the run with
 * exit status 1, the fault in the log on MAVRIC_FAULT, no result printed
 * and no file left half-written, and the arm held: from one control period
 * (the ticks of one action) after the fault began, no goal moves. */
enum { INJECT_AT = 30 };           /* the 30th goal write: 5 actions into the servo */
static void (*inject_fn)(void);
static unsigned long sync_seen, last_move_at;
static double last_goals[SIM_ARM_JOINTS];

static void watch_packets(void *ctx, int id, int inst)
{
    (void)ctx;
    (void)id;
    if (inst != DXL_INST_SYNC_WRITE)
        return;
    sync_seen++;
    if (memcmp(last_goals, hil.servos.goal_rad, sizeof last_goals)) {
        memcpy(last_goals, hil.servos.goal_rad, sizeof last_goals);
        last_move_at = sync_seen;
    }
    if (sync_seen == INJECT_AT && inject_fn)
        inject_fn();
}

static void inject_timeout(void) { emu_bus_drop_replies(-1); }
static void inject_checksum(void) { emu_bus_corrupt_replies(-1); }
static void inject_wrong_id(void) { emu_bus_wrong_id_replies(-1); }
static void inject_truncated(void) { emu_bus_truncate_replies(-1); }
/* Protocol 1.0 error byte, bit 5: Overload Error (e-Manual, "Status Packet"). */
static void inject_overload(void) { emu_bus_servo(hil.servos.hw.joints[1].id)->error = 0x20; }

/* Whether the log at `path` reads to its end with a MAVRIC_FAULT from
 * `source` saying `want`, and no MAVRIC_ACTION after the first MAVRIC_FAULT. */
static void expect_fault_logged(const char *path, const char *source, const char *want)
{
    log_reader *lr;
    char err[900];
    if (log_reader_open(path, &lr, err, sizeof err) != MV_OK)
        fail_msg("the log does not open: %s", err);
    log_event ev;
    int rc, faults = 0, after = 0, from_source = 0, said = 0;
    while ((rc = log_reader_next(lr, &ev)) == 1) {
        if (!strcmp(ev.channel, "MAVRIC_FAULT")) {
            faults++;
            /* mavric_fault_t: utime (8), then source as an LCM string (4-byte length, bytes, NUL). */
            from_source |= ev.size > 12 && memmem(ev.data, (size_t)ev.size, source, strlen(source)) != NULL;
            said |= memmem(ev.data, (size_t)ev.size, want, strlen(want)) != NULL;
        }
        after += faults && !strcmp(ev.channel, "MAVRIC_ACTION");
    }
    if (rc != 0)
        fail_msg("the log does not read to its end: %s", log_reader_error(lr));
    log_reader_close(lr);
    if (!faults || !from_source || !said)
        fail_msg("%d MAVRIC_FAULT messages in the log, none from '%s' saying '%s'", faults, source, want);
    if (after)
        fail_msg("%d actions were sent after the fault was reported", after);
}

/* No temporary (".NAME.tmp-") or other stray file beside the log. */
static void expect_only_the_log(const char *dir)
{
    DIR *d = opendir(dir);
    assert_non_null(d);
    struct dirent *e;
    while ((e = readdir(d)))
        if (strcmp(e->d_name, ".") && strcmp(e->d_name, "..") && strcmp(e->d_name, "log.lcm"))
            fail_msg("%s/%s was left by a run that faulted", dir, e->d_name);
    closedir(d);
}

static void expect_bus_fault(void (*inject)(void), const char *what, const char *want)
{
    hil_write_widowx_ini(hil_ini);
    char dir[128], log_path[256], url[300];
    tu_tmpdir(dir, sizeof dir, "hil-fault");
    assert_true(dir[0] != '\0');
    snprintf(log_path, sizeof log_path, "%s/log.lcm", dir);
    snprintf(url, sizeof url, "file://%s?mode=w", log_path);
    inject_fn = inject;
    sync_seen = last_move_at = 0;
    memset(last_goals, 0, sizeof last_goals);
    char out[16384];
    /* The oracle servoes from the first action on (no exploration to wait through). */
    char *argv[] = {"reach", "--scenario", "scenarios/default.ini", "--method", "oracle", "--goals", "1",
                    "--max-steps", "60", "--hardware", (char *)hil_ini, "--lcm-url", url, "--quiet",
                    "--out", dir, "--json"};
    int n = (int)(sizeof argv / sizeof *argv);
    hil_packet_fn = watch_packets; /* rig_hil_hook installs it on the bus it resets */
    int status = hil_run_command(out, sizeof out, NULL, 0, n, argv);
    inject_fn = NULL;
    hil_packet_fn = NULL;
    emu_bus_on_packet(NULL, NULL);
    if (sync_seen < INJECT_AT)
        fail_msg("%s: the run ended after %lu goal writes, before the fault was injected (exit %d)", what,
                 sync_seen, status);
    if (status != 1)
        fail_msg("%s: exit %d, not 1: %s", what, status, out);
    assert_null(strchr(out, '{')); /* no result, not even part of one */
    /* The arm was held: the ticks of one action (step 0.2 s at tick_hz) at most
     * after the fault, then every goal write repeats the last goal. */
    unsigned long period_ticks = (unsigned long)lround(0.2 * hil.servos.hw.tick_hz);
    print_message("%s: fault from goal write %d; the last goal that moved was write %lu; %lu writes in all\n", what,
                  INJECT_AT, last_move_at, sync_seen);
    if (last_move_at > INJECT_AT + period_ticks)
        fail_msg("%s: a goal moved at write %lu, %lu after the fault began", what, last_move_at,
                 last_move_at - INJECT_AT);
    assert_true(sync_seen - INJECT_AT <= period_ticks + 3); /* a hold or two, not a servo going on */
    expect_fault_logged(log_path, "robot", want);
    expect_only_the_log(dir);
    tu_rmdir(dir);
}

static void test_that_replies_that_time_out_mid_reach_stop_the_arm(void **state)
{
    expect_bus_fault(inject_timeout, "timeout", "no reply in 3 attempts");
}
static void test_that_replies_with_a_bad_checksum_mid_reach_stop_the_arm(void **state)
{
    expect_bus_fault(inject_checksum, "checksum", "3 corrupt");
}
static void test_that_replies_from_the_wrong_id_mid_reach_stop_the_arm(void **state)
{
    expect_bus_fault(inject_wrong_id, "wrong id", "packets from other IDs");
}
static void test_that_truncated_replies_mid_reach_stop_the_arm(void **state)
{
    expect_bus_fault(inject_truncated, "truncated", "3 cut short");
}
static void test_that_an_overload_bit_mid_reach_stops_the_arm(void **state)
{
    expect_bus_fault(inject_overload, "overload", "reports: overload");
}

static int setup(void **state)
{
    (void)state;
    tu_tmpdir(run_dir, sizeof run_dir, "hil");
    if (!run_dir[0])
        return -1;
    snprintf(hil_ini, sizeof hil_ini, "%s", run_path("widowx.ini"));
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    tu_rmdir(run_dir);
    return 0;
}

int main(void)
{
    unsetenv("LCM_DEFAULT_URL");
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_that_recognize_finds_the_end_effector_through_the_dynamixel_driver),
        cmocka_unit_test(test_that_reach_servoes_through_the_dynamixel_driver),
        cmocka_unit_test(test_that_servo_check_reports_every_servo_and_a_missing_one),
        cmocka_unit_test(test_that_replies_that_time_out_mid_reach_stop_the_arm),
        cmocka_unit_test(test_that_replies_with_a_bad_checksum_mid_reach_stop_the_arm),
        cmocka_unit_test(test_that_replies_from_the_wrong_id_mid_reach_stop_the_arm),
        cmocka_unit_test(test_that_truncated_replies_mid_reach_stop_the_arm),
        cmocka_unit_test(test_that_an_overload_bit_mid_reach_stops_the_arm),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
