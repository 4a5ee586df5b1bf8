/* Hardware in the loop, the whole real cell: `mavric recognize`, `reach`
 * and `camera-check` in a build whose robot is the Dynamixel driver and
 * whose camera is the OpenNI2 backend, with no scenario file. The servos are
 * the emulated bus (tests/drivers/emu_bus.c) and the RGB-D sensor the
 * emulated OpenNI2 device (tests/drivers/emu_oni.c); both are fed by a
 * simulated cell this test owns, on its clock: goals the driver writes move
 * the simulated arm, and the device captures the simulator's picture at each
 * frame time, delivers it 40 ms later, keeps two frames queued and loses one
 * frame in 25. The program sees only the driver and the device. */
#include "mv_test.h"

#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "../drivers/emu_bus.h"
#include "../drivers/emu_oni.h"
#include "cmd_run.h"
#include "hil_servos.h"
#include "tmp_file.h"
#include "app/commands.h"
#include "app/rig.h"
#include "app/scenario.h"
#include "drivers/dxl_config.h"
#include "eval/eval_goals.h"
#include "sim_ode/sim.h"

static char hil_ini[128];
static char cam_ini[128];

/* This binary's run directory under /tmp (made before the tests, removed
 * after them), and paths in it. */
static char run_dir[64];
#define run_path(name) tu_path(run_dir, name)
#define LATENCY_S 0.040

typedef struct {
    sim_world *world;
    hil_servos servos;
    double now_s;
    unsigned long frames_rendered;
    int has_depth;
} hil_state;

static hil_state hil;

static void write_files(int has_depth)
{
    hil_write_widowx_ini(hil_ini);
    FILE *out = fopen(cam_ini, "w");
    assert_non_null(out);
    fprintf(out, "[camera]\nbackend = openni2\ndevice = emu://oni0\nwidth = 640\nheight = 480\nfps = 30\n"
                 "depth = %s\nlatency_ms = %g\n", has_depth ? "on" : "auto", LATENCY_S * 1e3);
    fclose(out);
    hil.has_depth = has_depth;
}

/* A fresh simulated cell: the default scenario's arm and camera. */
static void new_world(void)
{
    sim_destroy(hil.world);
    hil.world = NULL;
    mv_scenario sc;
    char err[600];
    assert_int_equal(scenario_load("scenarios/default.ini", &sc, err, sizeof err), MV_OK);
    assert_int_equal(sim_create(&sc.sim, &hil.world), MV_OK);
    hil.now_s = 0;
    hil.servos.goals_seen = hil.frames_rendered = 0;
}

static double hil_now(void *ctx) { return ((hil_state *)ctx)->now_s; }

/* Time passes for everyone: the servos move toward their goals (arriving at
 * the end of the interval) and the sensor captures each frame that falls due,
 * of the world as it is at that moment. */
static void hil_sleep(void *ctx, double dt)
{
    hil_state *h = ctx;
    if (!(dt > 0))
        return;
    const double end = h->now_s + dt;
    for (;;) {
        const double next = emu_oni_next_capture_s();
        const double t = next < end ? next : end;
        if (t > h->now_s) {
            double q[SIM_ARM_JOINTS], v[SIM_ARM_JOINTS];
            int dof = sim_arm_dof(h->world, 0);
            sim_get_joints(h->world, 0, q);
            for (int k = 0; k < dof; k++)
                v[k] = (h->servos.goal_rad[k] - q[k]) / (end - h->now_s);
            sim_set_velocity(h->world, 0, v);
            sim_step(h->world, t - h->now_s);
            h->now_s = t;
        }
        emu_oni_advance();
        if (next >= end)
            break;
    }
}

/* The sensor's picture: the simulator's, as it is now; one frame in 25 is
 * then lost on the way. */
static void render(void *ctx, double capture_s, int index, uint8_t *rgb, uint16_t *depth_mm)
{
    hil_state *h = ctx;
    (void)capture_s;
    sim_frame f = {.rgb = rgb, .depth_mm = depth_mm};
    assert_int_equal(sim_render(h->world, &f), MV_OK);
    if (!h->has_depth)
        memset(depth_mm, 0, (size_t)EMU_ONI_MAX_W * EMU_ONI_MAX_H * sizeof *depth_mm);
    h->frames_rendered++;
    if (index % 25 == 24)
        emu_oni_lose_frames(1);
}

static void emu_camera(int refuse_open)
{
    emu_oni_params p;
    emu_oni_params_default(&p);
    const sim_params *sp = sim_get_params(hil.world);
    p.width = sp->camera.width;
    p.height = sp->camera.height;
    p.fps = 30;
    p.latency_s = LATENCY_S;
    p.queue = 2;
    p.has_depth = hil.has_depth; /* no depth: a colour-only device, which depth = auto accepts */
    p.refuse_open = refuse_open;
    emu_oni_set_clock(hil_now, hil_sleep, &hil);
    emu_oni_on_render(render, &hil);
    emu_oni_reset(&p);
}

static int g_refuse_camera;

/* Overrides the program's no-op: on hardware there is no simulated world
 * in the rig (world is NULL); the servos start where this test's arm is, and
 * robot and camera run on its clock. */
void rig_hil_hook(struct sim_world *world, mv_robot_config *rc, mv_camera_config *cc)
{
    assert_null(world);
    double q[SIM_ARM_JOINTS];
    sim_get_joints(hil.world, 0, q);
    hil_servos_start(&hil.servos, hil_ini, q);
    emu_camera(g_refuse_camera);
    rc->now_s = hil_now;
    rc->sleep_s = hil_sleep;
    rc->clock_ctx = &hil;
    cc->now_s = hil_now;
    cc->clock_ctx = &hil;
}

/* The MRCP the command printed, on the last frame, against the labels of
 * the world as it is now: some pixel within 3 px shows the end-effector. */
static int mrcp_on_ee(const char *json)
{
    const char *p = strstr(json, "\"mrcp\":[");
    assert_non_null(p);
    double u = 0, v = 0;
    assert_int_equal(sscanf(p + 8, "%lf,%lf", &u, &v), 2);
    static uint8_t label[640 * 480];
    sim_frame f = {.label = label};
    assert_int_equal(sim_render(hil.world, &f), MV_OK);
    for (int dy = -3; dy <= 3; dy++)
        for (int dx = -3; dx <= 3; dx++)
            if (sim_gt_label_is_ee(hil.world, 0, sim_gt_label_at(hil.world, u + dx, v + dy)))
                return 1;
    return 0;
}

static char g_out[32768], g_err[32768];

static void test_that_recognize_runs_on_the_real_cell_with_no_scenario(void **state)
{
    write_files(1);
    new_world();
    char *argv[] = {"recognize", "--hardware", (char *)hil_ini, "--camera", (char *)cam_ini, "--steps", "40",
                    "--no-log", "--no-pictures", "--out", (char *)run_path("recog"), "--json"};
    int status = hil_run_command(g_out, sizeof g_out, g_err, sizeof g_err, (int)(sizeof argv / sizeof *argv), argv);
    if (status != 0)
        fail_msg("recognize exit %d: %s\n%s", status, g_out, g_err);
    /* Both drivers really carried the run. */
    assert_true(emu_bus_stats().sync_writes >= 40 * 5);
    assert_true(hil.servos.goals_seen > 0);
    assert_true(hil.frames_rendered >= 40 * 6); /* 0.2 s steps at 30 fps */
    /* The latency made frames stale that were refused, and lost ones were
     * counted; the MRCP still lands on the end-effector. */
    assert_true(json_field(g_out, "stale_frames") > 0);
    assert_true(json_field(g_out, "dropped_frames") > 0);
    if (!mrcp_on_ee(g_out))
        fail_msg("the MRCP missed the end-effector on the real-cell path: %s", g_out);
}

static void test_that_reach_gets_to_a_3d_and_an_image_goal_on_the_real_cell(void **state)
{
    for (int depth = 1; depth >= 0; depth--) {
        write_files(depth);
        new_world();
        /* A goal 10 cm from the end-effector, toward the base and up (the
         * evaluation's goal 4 of its 3 x 3 set), given as pixels (and depth). */
        sim_frame f = {0};
        assert_int_equal(sim_render(hil.world, &f), MV_OK);
        sim_point ee;
        assert_int_equal(sim_gt_ee(hil.world, 0, &ee), MV_OK);
        eval_world w = {.sim = hil.world};
        eval_goal g;
        eval_goal_make(&w, &ee, 4, 0.10, &g);
        char goal[96];
        if (depth)
            snprintf(goal, sizeof goal, "%.1f,%.1f,%.0f", g.cam[0], g.cam[1], g.cam[2]);
        else
            snprintf(goal, sizeof goal, "%.1f,%.1f", g.cam[0], g.cam[1]);
        char *argv[] = {"reach", "--hardware", (char *)hil_ini, "--camera", (char *)cam_ini, "--goal", goal,
                        "--explore-steps", "40", "--max-steps", "100", "--no-log", "--quiet", "--out",
                        (char *)run_path("reach"), "--json"};
        int status = hil_run_command(g_out, sizeof g_out, g_err, sizeof g_err, (int)(sizeof argv / sizeof *argv), argv);
        if (status != 0)
            fail_msg("reach --goal %s (depth %d) exit %d: %s\n%s", goal, depth, status, g_out, g_err);
        assert_near(json_field(g_out, "etr"), 1.0, 1e-9);
        assert_true(json_field(g_out, "stale_frames") > 0);
        /* Where the true end-effector ended, against the goal. */
        assert_int_equal(sim_render(hil.world, &f), MV_OK);
        assert_int_equal(sim_gt_ee(hil.world, 0, &ee), MV_OK);
        double du = ee.u - g.cam[0], dv = ee.v - g.cam[1];
        double d3 = sqrt((ee.world[0] - g.world[0]) * (ee.world[0] - g.world[0]) +
                         (ee.world[1] - g.world[1]) * (ee.world[1] - g.world[1]) +
                         (ee.world[2] - g.world[2]) * (ee.world[2] - g.world[2]));
        fprintf(stderr, "reach on the real-cell path, %s goal: true end-effector %.1f px, %.2f cm from it\n",
                depth ? "3-D" : "image", hypot(du, dv), 100 * d3);
        /* The controller servoed its MRCP to within 5 px of the goal. With
         * depth the MRCP is moved to the tip of the end-effector, and the
         * true point ends near the 3-D goal (0.64 cm when written). Without
         * depth the MRCP stays the top-K particles' mean, on the end-effector
         * but short of its tip (36.5 px then): only convergence is asked. */
        assert_true(json_field(g_out, "final_err_px") <= 5.0);
        if (depth)
            assert_true(d3 < 0.03);
    }
}

static void test_that_a_3d_goal_without_depth_is_refused_before_moving(void **state)
{
    write_files(0);
    new_world();
    /* The emulated device has depth, but the cell says none is used. */
    FILE *out = fopen(cam_ini, "w");
    fprintf(out, "[camera]\nbackend = openni2\ndevice = emu://oni0\ndepth = off\n");
    fclose(out);
    char *argv[] = {"reach", "--hardware", (char *)hil_ini, "--camera", (char *)cam_ini, "--goal", "320,240,600",
                    "--no-log", "--out", (char *)run_path("reach3")};
    int status = hil_run_command(g_out, sizeof g_out, g_err, sizeof g_err, (int)(sizeof argv / sizeof *argv), argv);
    assert_int_equal(status, 2);
    if (!strstr(g_err, "3-D goal and the camera gives no depth"))
        fail_msg("%s", g_err);
    /* Only the open's and the close's holds went on the bus: nothing moved. */
    assert_true(emu_bus_stats().sync_writes <= 2);
    double q[SIM_ARM_JOINTS];
    sim_get_joints(hil.world, 0, q);
    for (int k = 0; k < sim_arm_dof(hil.world, 0); k++)
        assert_near(q[k], hil.servos.goal_rad[k], 1e-3); /* held: 0.06 degrees */
}

static void test_that_a_missing_port_or_camera_is_exit_2_naming_it(void **state)
{
    write_files(1);
    new_world();
    /* The arm's port is not there: the rig gets that far and says so. */
    char *argv[] = {"recognize", "--hardware", (char *)hil_ini, "--camera", (char *)cam_ini, "--no-log", "--out",
                    (char *)run_path("noport")};
    char moved[128];
    snprintf(moved, sizeof moved, "%s", run_path("moved.ini"));
    FILE *in = fopen(hil_ini, "r"), *out = fopen(moved, "w");
    char line[512];
    while (fgets(line, sizeof line, in))
        fputs(strncmp(line, "port", 4) == 0 ? "port = /dev/ttyUSB7\n" : line, out);
    fclose(in);
    fclose(out);
    argv[2] = moved;
    int status = hil_run_command(g_out, sizeof g_out, g_err, sizeof g_err, (int)(sizeof argv / sizeof *argv), argv);
    assert_int_equal(status, 2);
    if (!strstr(g_err, "/dev/ttyUSB7"))
        fail_msg("the message does not name the port: %s", g_err);
    /* No scenario and simulator flags: refused, naming them. */
    char *sc[] = {"recognize", "--scenario", "scenarios/default.ini", "--hardware", (char *)hil_ini, "--no-log"};
    assert_int_equal(hil_run_command(g_out, sizeof g_out, g_err, sizeof g_err, 6, sc), 2);
    assert_non_null(strstr(g_err, "--scenario describes a simulated cell"));
    char *goals[] = {"reach", "--hardware", (char *)hil_ini, "--camera", (char *)cam_ini, "--goals", "3", "--no-log"};
    assert_int_equal(hil_run_command(g_out, sizeof g_out, g_err, sizeof g_err, 8, goals), 2);
    assert_non_null(strstr(g_err, "--goals needs the simulator"));
    /* camera-check on a device that is not plugged in. */
    g_refuse_camera = 1;
    char *cc[] = {"camera-check", "--camera", (char *)cam_ini, "--out", (char *)run_path("cc")};
    status = hil_run_command(g_out, sizeof g_out, g_err, sizeof g_err, 5, cc);
    g_refuse_camera = 0;
    assert_int_equal(status, 2);
    if (!strstr(g_err, "emu://oni0"))
        fail_msg("the message does not name the device: %s", g_err);
}

static void test_that_camera_check_reports_rate_depth_and_latency(void **state)
{
    write_files(1);
    new_world();
    char *argv[] = {"camera-check", "--camera", (char *)cam_ini, "--hardware", (char *)hil_ini, "--frames", "50",
                    "--out", (char *)run_path("cc"), "--json"};
    int status = hil_run_command(g_out, sizeof g_out, g_err, sizeof g_err, (int)(sizeof argv / sizeof *argv), argv);
    if (status != 0)
        fail_msg("camera-check exit %d: %s\n%s", status, g_out, g_err);
    /* 30 fps from the capture stamps, lost frames included in the count. */
    assert_near(json_field(g_out, "fps"), 30.0, 0.5);
    assert_true(json_field(g_out, "dropped") >= 1);
    double cov = json_field(g_out, "depth_coverage");
    assert_true(cov > 0.5 && cov <= 1.0);
    /* The motion shows in a frame captured after the command, and arrives
     * the device's latency after its capture (or later). */
    double lat = json_field(g_out, "latency_ms"), arr = json_field(g_out, "arrival_ms");
    fprintf(stderr, "camera-check on the real-cell path: motion captured %.0f ms, delivered %.0f ms after the command\n",
            lat, arr);
    /* A 30 Hz tick to start the servo and a 30 fps frame to show it: under
     * 100 ms (27 ms when written). */
    assert_true(lat > 0 && lat < 100);
    assert_true(arr >= lat + LATENCY_S * 1e3 - 1);
    assert_int_equal(access(run_path("cc/colour.png"), R_OK), 0);
    assert_int_equal(access(run_path("cc/depth.png"), R_OK), 0);
}

static void test_that_servo_check_offers_reboot_only_where_it_exists(void **state)
{
    write_files(1);
    new_world();
    double q[SIM_ARM_JOINTS] = {0};
    hil_servos_start(&hil.servos, hil_ini, q);
    char *argv[] = {"servo-check", "--hardware", (char *)hil_ini, "--reboot", "3"};
    int status = hil_run_command(g_out, sizeof g_out, g_err, sizeof g_err, 5, argv);
    /* The WidowX is protocol 1.0 behind an ArbotiX-M: no REBOOT there. */
    assert_int_equal(status, 2);
    assert_non_null(strstr(g_err, "REBOOT is a protocol 2.0 instruction"));
    assert_int_equal(emu_bus_stats().reboots, 0);
}

static int setup(void **state)
{
    (void)state;
    tu_tmpdir(run_dir, sizeof run_dir, "hil-ni");
    if (!run_dir[0])
        return -1;
    snprintf(hil_ini, sizeof hil_ini, "%s", run_path("widowx.ini"));
    snprintf(cam_ini, sizeof cam_ini, "%s", run_path("camera.ini"));
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    sim_destroy(hil.world);
    hil.world = NULL;
    tu_rmdir(run_dir);
    return 0;
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_that_recognize_runs_on_the_real_cell_with_no_scenario),
        cmocka_unit_test(test_that_reach_gets_to_a_3d_and_an_image_goal_on_the_real_cell),
        cmocka_unit_test(test_that_a_3d_goal_without_depth_is_refused_before_moving),
        cmocka_unit_test(test_that_a_missing_port_or_camera_is_exit_2_naming_it),
        cmocka_unit_test(test_that_camera_check_reports_rate_depth_and_latency),
        cmocka_unit_test(test_that_servo_check_offers_reboot_only_where_it_exists),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
