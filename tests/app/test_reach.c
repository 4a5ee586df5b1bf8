/* The servo tasks (paper, sec. III-B and IV-B): a reach on a short
 * simulated run, points lost mid-task, goals outside the image or the
 * workspace, and no allocation per servo step. In-process tests drive the
 * simulator through the rig; command tests run $MAVRIC_BIN. */
#include "mv_test.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app/eval_reach.h"
#include "app/eval_world.h"
#include "app/rig.h"
#include "app/servo_run.h"
#include "cmd_run.h"
#include "sim_ode/sim.h"

static int open_rig(mv_rig *rig, const char *scenario)
{
    rig_options o = {.scenario = scenario, .no_log = 1, .out_dir = "/tmp/mavric-test-reach"};
    return rig_open("reach", &o, rig);
}

/* 15 points on a small grid around the true end-effector: a stand-in for
 * the top-K of self-recognition (tracking costs the same). */
/* Fifteen points on the arm near the true end-effector, as self-recognition
 * would give: a grid around it, keeping the pixels that show arm 0. */
static float seed_u[15], seed_v[15]; /* where seed_near_ee put them */

static int seed_near_ee(servo_run *sr, mv_rig *rig, const double *tip_dir)
{
    sim_point ee;
    assert_int_equal(eval_world_ee(rig, &ee), MV_OK);
    float *u = seed_u, *v = seed_v;
    int n = 0;
    for (int dy = -30; dy <= 30 && n < 15; dy += 5)
        for (int dx = -30; dx <= 30 && n < 15; dx += 5) {
            float x = (float)(ee.u + dx), y = (float)(ee.v + dy);
            if (sim_label_arm(sim_gt_label_at(rig->world, x, y)) == 0) {
                u[n] = x;
                v[n] = y;
                n++;
            }
        }
    assert_int_equal(n, 15);
    return servo_run_seed(sr, rig, u, v, 15, tip_dir);
}

/* The default cell, a servo loop with the default parameters, one frame
 * grabbed and the live set seeded near the end-effector (seed_near_ee). */
static servo_run *open_seeded(mv_rig *rig, const double *tip_dir)
{
    assert_int_equal(open_rig(rig, "scenarios/default.ini"), 0);
    servo_run_params p = servo_run_params_default();
    servo_run *sr = NULL;
    assert_int_equal(servo_run_create(&p, rig, &sr), MV_OK);
    assert_int_equal(rig_grab(rig), MV_OK);
    assert_int_equal(seed_near_ee(sr, rig, tip_dir), MV_OK);
    return sr;
}

/* Stopped: the last command was zero. The simulator draws its additive
 * actuation noise on every command, a zero one too, so "zero" is within
 * four of its standard deviations, far below any servo action (probes are
 * 0.3 rad/s). */
static int robot_stopped(const mv_rig *rig)
{
    double q[SIM_ARM_JOINTS];
    sim_get_applied_velocity(rig->world, 0, q);
    const double floor = 4 * sim_get_params(rig->world)->arm.act_noise_abs + 1e-9;
    for (int j = 0; j < rig->dof; j++)
        if (fabs(q[j]) > floor)
            return 0;
    return 1;
}

static void test_that_mavric_reaches_a_goal_on_a_short_run(void **state)
{
    mv_rig rig;
    assert_int_equal(open_rig(&rig, "scenarios/default.ini"), 0);
    task_params tp;
    task_params_default(&rig, &tp);
    tp.explore.steps = 30;
    task *t = NULL;
    assert_int_equal(task_create(&tp, &rig, &t), MV_OK);
    eval_reach_options ro = {.goals = 1, .radius_m = 0.08};
    eval_reach_result r;
    assert_int_equal(eval_reach(t, &rig, &ro, &r), MV_OK);
    assert_int_equal(r.n, 1);
    assert_int_equal(t->recognitions, 1);
    assert_int_equal(r.res[0].end, SERVO_END_CONVERGED);
    assert_true(r.res[0].err_px <= 5.0);
    assert_true(r.res[0].steps >= rig.dof); /* the probes, then moves */
    assert_true(isfinite(r.error_cm[0]));
    assert_true(robot_stopped(&rig));
    task_destroy(t);
    rig_close(&rig);
}

static void test_that_oracle_reaches_within_a_centimetre(void **state)
{
    mv_rig rig;
    assert_int_equal(open_rig(&rig, "scenarios/pencil.ini"), 0);
    task_params tp;
    task_params_default(&rig, &tp);
    tp.method = TASK_ORACLE;
    task *t = NULL;
    assert_int_equal(task_create(&tp, &rig, &t), MV_OK);
    eval_reach_options ro = {.goals = 3, .radius_m = 0.15};
    eval_reach_result r;
    assert_int_equal(eval_reach(t, &rig, &ro, &r), MV_OK);
    assert_true(r.etr == 1.0);
    assert_true(r.median_error_cm < 1.0);
    task_destroy(t);
    rig_close(&rig);
}

static void test_that_a_lost_point_leaves_the_mrcp_on_the_survivors_without_a_jump(void **state)
{
    mv_rig rig;
    servo_run *sr = open_seeded(&rig, NULL);
    double S0[3], S1[3];
    int n;
    servo_run_last(sr, S0, &n);
    assert_int_equal(n, 15);
    /* The arm holds still; an occlusion takes five points. */
    for (int i = 0; i < 5; i++)
        servo_run_lose_point(sr, i);
    assert_int_equal(rig_grab(&rig), MV_OK);
    assert_int_equal(servo_run_measure(sr, &rig, S1, &n), MV_OK);
    assert_int_equal(n, 10);
    /* The survivors' mean is not the full mean; S* does not jump. */
    assert_near(S1[0], S0[0], 0.5);
    assert_near(S1[1], S0[1], 0.5);
    servo_run_destroy(sr);
    rig_close(&rig);
}

/* A live point whose depth reading jumps by 100 mm between frames (as when
 * it slides off a thin tool onto the table) is dropped; the others stay. */
static void test_that_a_point_whose_depth_jumps_is_dropped(void **state)
{
    mv_rig rig;
    servo_run *sr = open_seeded(&rig, NULL);
    /* The arm holds still; on the next frame five of the points read
     * 100 mm deeper (a 7 x 7 patch around each). */
    assert_int_equal(rig_grab(&rig), MV_OK);
    for (int i = 0; i < 5; i++)
        for (int y = (int)seed_v[i] - 3; y <= (int)seed_v[i] + 3; y++)
            for (int x = (int)seed_u[i] - 3; x <= (int)seed_u[i] + 3; x++)
                rig.depth_mm[(size_t)y * rig.width + x] += 100;
    double S[3];
    int n = 0;
    servo_run_measure(sr, &rig, S, &n);
    assert_int_equal(n, 10);
    servo_run_destroy(sr);
    rig_close(&rig);
}

static void test_that_below_the_minimum_the_robot_stops_and_the_goal_reports_it(void **state)
{
    mv_rig rig;
    servo_run *sr = open_seeded(&rig, NULL);
    double S[3];
    servo_run_last(sr, S, NULL);
    double G[3] = {S[0] + 60, S[1] - 40, S[2]};
    /* Mid-task: all but two points go (minimum 3) before the first frame. */
    for (int i = 0; i < 13; i++)
        servo_run_lose_point(sr, i);
    servo_goal_result r;
    assert_int_equal(servo_run_goal(sr, &rig, G, 0, NULL, NULL, &r), MV_OK);
    assert_int_equal(r.end, SERVO_END_LOST);
    assert_int_equal(r.steps, 1); /* one probe sent, then the loss was seen */
    assert_true(r.points < 3);
    assert_true(robot_stopped(&rig));
    servo_run_destroy(sr);
    rig_close(&rig);
}

static void test_that_a_servo_step_allocates_nothing(void **state)
{
    mv_rig rig;
    /* With a tip direction: S* is the walked tip, every step walks again. */
    const double down[2] = {0.0, 1.0};
    servo_run *sr = open_seeded(&rig, down);
    double S[3];
    servo_run_last(sr, S, NULL);
    double G[3] = {S[0] - 50, S[1] - 30, S[2] + 20};
    servo_goal_result r;
    /* Warm up (first touches), then a whole goal: every step measures by
     * live LK on a new frame, computes S*, updates J and acts. */
    assert_int_equal(servo_run_goal(sr, &rig, G, 0, NULL, NULL, &r), MV_OK);
    double G2[3] = {S[0], S[1], S[2]};
    unsigned long before = alloc_count();
    assert_int_equal(servo_run_goal(sr, &rig, G2, 1, NULL, NULL, &r), MV_OK);
    unsigned long after = alloc_count();
    assert_true(r.steps >= 3);
    assert_int_equal(after - before, 0);
    servo_run_destroy(sr);
    rig_close(&rig);
}

static void test_that_a_goal_outside_the_image_is_refused_before_moving(void **state)
{
    cmd_result r;
    cmd_run(&r, "reach --scenario scenarios/default.ini --method oracle --goal 2000,100,600 --no-log "
                "--out /tmp/mavric-test-reach-out");
    assert_int_equal(r.status, 2);
    assert_non_null(strstr(r.err, "--goal"));
    assert_non_null(strstr(r.err, "outside"));
}

static void test_that_a_goal_outside_the_workspace_ends_with_the_robot_stopped(void **state)
{
    cmd_result r;
    /* In the image, but 3 m deep: no pose of the arm is there. */
    cmd_run(&r, "reach --scenario scenarios/default.ini --method oracle --goal 320,240,3000 --max-steps 25 "
                "--quiet --no-log --out /tmp/mavric-test-reach-ws");
    assert_int_equal(r.status, 1);
    assert_non_null(strstr(r.err, "not reached"));
    assert_non_null(strstr(r.err, "robot stopped"));
}

static void test_that_bad_reach_flags_name_the_flag(void **state)
{
    cmd_result r;
    cmd_run(&r, "reach --scenario scenarios/default.ini --method nope --no-log");
    assert_int_equal(r.status, 2);
    assert_non_null(strstr(r.err, "--method"));
    cmd_run(&r, "reach --scenario scenarios/default.ini --goal 1,2 --no-log");
    assert_int_equal(r.status, 2);
    assert_non_null(strstr(r.err, "--goal"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_that_mavric_reaches_a_goal_on_a_short_run),
        cmocka_unit_test(test_that_oracle_reaches_within_a_centimetre),
        cmocka_unit_test(test_that_a_lost_point_leaves_the_mrcp_on_the_survivors_without_a_jump),
        cmocka_unit_test(test_that_a_point_whose_depth_jumps_is_dropped),
        cmocka_unit_test(test_that_below_the_minimum_the_robot_stops_and_the_goal_reports_it),
        cmocka_unit_test(test_that_a_servo_step_allocates_nothing),
        cmocka_unit_test(test_that_a_goal_outside_the_image_is_refused_before_moving),
        cmocka_unit_test(test_that_a_goal_outside_the_workspace_ends_with_the_robot_stopped),
        cmocka_unit_test(test_that_bad_reach_flags_name_the_flag),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
