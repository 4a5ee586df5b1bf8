/* One live servo step at 640x480, without the simulator: live LK of the
 * K = 15 top points onto a new frame (its pyramid included), S* from the
 * survivors, the batched Broyden update and the control law (paper, sec.
 * III-B). Two frames of the simulated cell, before and after a small arm
 * move, alternate as "new frames" so the points really move; only the
 * servo's work is timed. Prints {"bench":"servo_step","us":...}. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app/eval_world.h"
#include "app/rig.h"
#include "app/servo_run.h"
#include "common/mv_clock.h"

int main(int argc, char **argv)
{
    const char *scenario = argc > 1 ? argv[1] : "scenarios/default.ini";
    mv_log_set_level(MV_LOG_ERROR);
    rig_options o = {.scenario = scenario, .no_log = 1, .out_dir = "/tmp/mavric-bench-servo"};
    mv_rig rig;
    if (rig_open("bench", &o, &rig) != 0)
        return 1;
    servo_run_params p = servo_run_params_default();
    servo_run *sr = NULL;
    if (servo_run_create(&p, &rig, &sr) != MV_OK)
        return 1;
    const size_t n = (size_t)rig.width * rig.height;
    uint8_t *grey[2] = {malloc(n), malloc(n)};
    uint16_t *depth[2] = {malloc(2 * n), malloc(2 * n)};
    double vel[MV_MAX_DOF] = {0.25, -0.2, 0.15, 0.1, 0};
    rig_grab(&rig);
    memcpy(grey[0], rig.grey, n);
    memcpy(depth[0], rig.depth_mm, 2 * n);
    rig_act(&rig, 0, vel, 0.1);
    rig_grab(&rig);
    memcpy(grey[1], rig.grey, n);
    memcpy(depth[1], rig.depth_mm, 2 * n);

    sim_point ee;
    memcpy(rig.grey, grey[0], n);
    memcpy(rig.depth_mm, depth[0], 2 * n);
    eval_world_ee(&rig, &ee);
    float u[15], v[15];
    for (int i = 0; i < 15; i++) {
        u[i] = (float)(ee.u - 12 + 6 * (i % 5));
        v[i] = (float)(ee.v - 16 + 8 * (i / 5));
    }
    /* S* the tip of their surface (the default MAVRIC source), walked
     * along the image's +u axis: the step's cost includes the walk. */
    const double tip_dir[2] = {1.0, 0.0};
    servo_run_seed(sr, &rig, u, v, 15, tip_dir);
    double S[3], G[3] = {ee.u + 80, ee.v - 60, ee.depth_m * 1e3 + 30}, a[MV_MAX_DOF];
    servo_verdict verdict;
    const int iters = 2000;
    double best = 1e9, total = 0;
    for (int it = 0; it < iters; it++) {
        int f = (it + 1) & 1;
        memcpy(rig.grey, grey[f], n); /* the camera's delivery, not timed */
        memcpy(rig.depth_mm, depth[f], 2 * n);
        double t0 = mv_clock_now_s();
        servo_run_measure(sr, &rig, S, NULL);
        servo_step(servo_run_core(sr), S, G, a, &verdict);
        double us = 1e6 * (mv_clock_now_s() - t0);
        total += us;
        if (us < best)
            best = us;
        if (verdict == SERVO_CONVERGED || verdict == SERVO_GAVE_UP)
            servo_restart(servo_run_core(sr));
    }
    int alive;
    servo_run_last(sr, S, &alive);
    printf("{\"bench\":\"servo_step\",\"us\":%.1f,\"us_min\":%.1f,\"iters\":%d,\"points\":%d,\"width\":%d,"
           "\"height\":%d}\n", total / iters, best, iters, alive, rig.width, rig.height);
    servo_run_destroy(sr);
    rig_close(&rig);
    for (int i = 0; i < 2; i++) {
        free(grey[i]);
        free(depth[i]);
    }
    return 0;
}
