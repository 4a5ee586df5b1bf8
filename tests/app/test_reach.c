/* mavric reach on the command line ($MAVRIC_BIN): goals outside the image or
 * the workspace, and bad flags. The loop itself is tested in
 * tests/control/test_servo_loop.c and tests/eval/test_reach.c. */
#include "mv_test.h"

#include <lcm/lcm.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cmd_run.h"
#include "tmp_file.h"
#include "mavric/mavric_goal_t.h"

/* One run directory for this binary's runs, removed at the end. */
static char run_dir[64];

static int make_run_dir(void **state)
{
    tu_tmpdir(run_dir, sizeof run_dir, "test-reach");
    return run_dir[0] ? 0 : -1;
}

static int remove_run_dir(void **state)
{
    tu_rmdir(run_dir);
    return 0;
}

static void test_that_a_goal_outside_the_image_is_refused_before_moving(void **state)
{
    cmd_result r;
    cmd_runf(&r, "reach --scenario scenarios/default.ini --method oracle --goal 2000,100,600 --no-log "
                 "--out %s/reach-out", run_dir);
    assert_int_equal(r.status, 2);
    assert_non_null(strstr(r.err, "--goal"));
    assert_non_null(strstr(r.err, "outside"));
}

static void test_that_a_goal_outside_the_workspace_ends_with_the_robot_stopped(void **state)
{
    cmd_result r;
    /* In the image, but 3 m deep: no pose of the arm is there. */
    cmd_runf(&r, "reach --scenario scenarios/default.ini --method oracle --goal 320,240,3000 --max-steps 25 "
                 "--quiet --no-log --out %s/reach-ws", run_dir);
    assert_int_equal(r.status, 1);
    assert_non_null(strstr(r.err, "not reached"));
    assert_non_null(strstr(r.err, "robot stopped"));
}

/* An image goal has no place in the world to measure a 3-D error against:
 * the report gives the image error, never "nan cm". */
static void test_that_an_image_goal_is_reported_in_pixels(void **state)
{
    cmd_result r;
    cmd_runf(&r, "reach --scenario scenarios/default.ini --method oracle --goal 300,250 --no-log "
                 "--out %s/reach-px", run_dir);
    assert_int_equal(r.status, 0);
    if (!strstr(r.out, "median image error") || !strstr(r.err, "px from it in the image"))
        fail_msg("no image error in: %s%s", r.out, r.err);
    if (strstr(r.out, "nan") || strstr(r.err, "nan"))
        fail_msg("a nan in the report: %s%s", r.out, r.err);
}

static void test_that_bad_reach_flags_name_the_flag(void **state)
{
    cmd_result r;
    cmd_run(&r, "reach --scenario scenarios/default.ini --method nope --no-log");
    assert_int_equal(r.status, 2);
    assert_non_null(strstr(r.err, "--method"));
    cmd_run(&r, "reach --scenario scenarios/default.ini --goal 1 --no-log");
    assert_int_equal(r.status, 2);
    assert_non_null(strstr(r.err, "--goal"));
}

/* Goals from outside: a log of MAVRIC_GOAL messages played to reach
 * --accept-goals (LCM's file provider, no network). The simulated camera has
 * depth, so the 3-D goal is taken and the image-plane one skipped, then the
 * stop message ends the run. */
static void test_that_accepted_goals_come_from_mavric_goal_and_only_with_the_flag(void **state)
{
    char url[128];
    snprintf(url, sizeof url, "file://%s/goals.lcm?mode=w", run_dir);
    lcm_t *lcm = lcm_create(url);
    assert_non_null(lcm);
    mavric_goal_t g3 = {.utime = 1, .u_px = 330, .v_px = 200, .depth_mm = 700};
    mavric_goal_t g2 = {.utime = 2, .u_px = 300, .v_px = 220, .depth_mm = 0};
    mavric_goal_t stop = {.utime = 3, .stop = 1};
    assert_int_equal(mavric_goal_t_publish(lcm, "MAVRIC_GOAL", &g3), 0);
    assert_int_equal(mavric_goal_t_publish(lcm, "MAVRIC_GOAL", &g2), 0);
    assert_int_equal(mavric_goal_t_publish(lcm, "MAVRIC_GOAL", &stop), 0);
    lcm_destroy(lcm);
    cmd_result r;
    cmd_runf(&r, "reach --scenario scenarios/default.ini --accept-goals "
                 "--goal-url 'file://%s/goals.lcm?speed=0' --explore-steps 20 --max-steps 5 "
                 "--goal-wait 5 --no-log --quiet --json --out %s/reach-accept",
             run_dir, run_dir);
    if (r.status != 0)
        fail_msg("exit %d: %s", r.status, r.err);
    assert_int_equal((int)json_field(r.out, "accepted"), 1);
    assert_int_equal((int)json_field(r.out, "skipped"), 1);
    assert_non_null(strstr(r.err, "it has no depth and this servo reaches in 3-D"));
    /* Opt-in: with the flag and no LCM to listen on, refused before anything opens. */
    cmd_run(&r, "reach --scenario scenarios/default.ini --accept-goals --no-log");
    if (!getenv("LCM_DEFAULT_URL")) {
        assert_int_equal(r.status, 2);
        assert_non_null(strstr(r.err, "--accept-goals needs an LCM network"));
    }
    cmd_run(&r, "reach --scenario scenarios/default.ini --accept-goals --goal 1,2 --no-log");
    assert_int_equal(r.status, 2);
    assert_non_null(strstr(r.err, "not with --goal"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_that_a_goal_outside_the_image_is_refused_before_moving),
        cmocka_unit_test(test_that_accepted_goals_come_from_mavric_goal_and_only_with_the_flag),
        cmocka_unit_test(test_that_a_goal_outside_the_workspace_ends_with_the_robot_stopped),
        cmocka_unit_test(test_that_an_image_goal_is_reported_in_pixels),
        cmocka_unit_test(test_that_bad_reach_flags_name_the_flag),
    };
    return cmocka_run_group_tests(tests, make_run_dir, remove_run_dir);
}
