/* The servo loop (control/ctl_servo.h) on the simulated cell: points lost
 * mid-task, points sliding off in depth, the stop below the minimum, and no
 * allocation per servo step. */
#include "mv_test.h"

#include <math.h>
#include <string.h>

#include "control/ctl_servo.h"
#include "eval/eval_world.h"
#include "rig_fixture.h"

/* Fifteen points on the arm near the true end-effector, as self-recognition
 * would give: a grid around it, keeping the pixels that show arm 0 (ground
 * truth picks them; the servo loop never sees it). */
static float seed_u[15], seed_v[15]; /* where seed_near_ee put them */

static int seed_near_ee(ctl_servo *sr, mv_rig *rig, const double *tip_dir)
{
    sim_point ee;
    assert_int_equal(eval_world_ee(&rig->world, &ee), MV_OK);
    float *u = seed_u, *v = seed_v;
    int n = 0;
    for (int dy = -30; dy <= 30 && n < 15; dy += 5)
        for (int dx = -30; dx <= 30 && n < 15; dx += 5) {
            float x = (float)(ee.u + dx), y = (float)(ee.v + dy);
            if (sim_label_arm(sim_gt_label_at(rig->world.sim, x, y)) == 0) {
                u[n] = x;
                v[n] = y;
                n++;
            }
        }
    assert_int_equal(n, 15);
    return ctl_servo_seed(sr, &rig->cell, u, v, 15, tip_dir);
}

/* The default cell, a servo loop with the default parameters, one frame
 * grabbed and the live set seeded near the end-effector (seed_near_ee). */
static ctl_servo *open_seeded(mv_rig *rig, const double *tip_dir)
{
    assert_int_equal(fixture_open_rig(rig, "scenarios/default.ini"), 0);
    ctl_servo_params p = ctl_servo_params_default();
    ctl_servo *sr = NULL;
    assert_int_equal(ctl_servo_create(&p, &rig->cell, &sr), MV_OK);
    assert_int_equal(ctl_grab(&rig->cell), MV_OK);
    assert_int_equal(seed_near_ee(sr, rig, tip_dir), MV_OK);
    return sr;
}

static void test_that_a_lost_point_leaves_the_mrcp_on_the_survivors_without_a_jump(void **state)
{
    mv_rig rig;
    ctl_servo *sr = open_seeded(&rig, NULL);
    double S0[3], S1[3];
    int n;
    ctl_servo_last(sr, S0, &n);
    assert_int_equal(n, 15);
    /* The arm holds still; an occlusion takes five points. */
    for (int i = 0; i < 5; i++)
        ctl_servo_lose_point(sr, i);
    assert_int_equal(ctl_grab(&rig.cell), MV_OK);
    assert_int_equal(ctl_servo_measure(sr, &rig.cell, S1, &n), MV_OK);
    assert_int_equal(n, 10);
    /* The survivors' mean is not the full mean; S* does not jump. */
    assert_near(S1[0], S0[0], 0.5);
    assert_near(S1[1], S0[1], 0.5);
    ctl_servo_destroy(sr);
    rig_close(&rig);
}

/* A live point whose depth reading jumps by 100 mm between frames (as when
 * it slides off a thin tool onto the table) is dropped; the others stay. */
static void test_that_a_point_whose_depth_jumps_is_dropped(void **state)
{
    mv_rig rig;
    ctl_servo *sr = open_seeded(&rig, NULL);
    /* The arm holds still; on the next frame five of the points read
     * 100 mm deeper (a 7 x 7 patch around each). */
    assert_int_equal(ctl_grab(&rig.cell), MV_OK);
    for (int i = 0; i < 5; i++)
        for (int y = (int)seed_v[i] - 3; y <= (int)seed_v[i] + 3; y++)
            for (int x = (int)seed_u[i] - 3; x <= (int)seed_u[i] + 3; x++)
                rig.cell.depth_mm[(size_t)y * rig.cell.width + x] += 100;
    double S[3];
    int n = 0;
    ctl_servo_measure(sr, &rig.cell, S, &n);
    assert_int_equal(n, 10);
    ctl_servo_destroy(sr);
    rig_close(&rig);
}

static void test_that_below_the_minimum_the_robot_stops_and_the_goal_reports_it(void **state)
{
    mv_rig rig;
    ctl_servo *sr = open_seeded(&rig, NULL);
    double S[3];
    ctl_servo_last(sr, S, NULL);
    double G[3] = {S[0] + 60, S[1] - 40, S[2]};
    /* Mid-task: all but two points go (minimum 3) before the first frame. */
    for (int i = 0; i < 13; i++)
        ctl_servo_lose_point(sr, i);
    ctl_goal_result r;
    assert_int_equal(ctl_servo_goal(sr, &rig.cell, G, 0, NULL, NULL, &r), MV_OK);
    assert_int_equal(r.end, CTL_END_LOST);
    assert_int_equal(r.steps, 1); /* one probe sent, then the loss was seen */
    assert_true(r.points < 3);
    assert_true(fixture_robot_stopped(&rig));
    ctl_servo_destroy(sr);
    rig_close(&rig);
}

static void test_that_a_servo_step_allocates_nothing(void **state)
{
    mv_rig rig;
    /* With a tip direction: S* is the walked tip, every step walks again. */
    const double down[2] = {0.0, 1.0};
    ctl_servo *sr = open_seeded(&rig, down);
    double S[3];
    ctl_servo_last(sr, S, NULL);
    double G[3] = {S[0] - 50, S[1] - 30, S[2] + 20};
    ctl_goal_result r;
    /* Warm up (first touches), then a whole goal: every step measures by
     * live LK on a new frame, computes S*, updates J and acts. */
    assert_int_equal(ctl_servo_goal(sr, &rig.cell, G, 0, NULL, NULL, &r), MV_OK);
    double G2[3] = {S[0], S[1], S[2]};
    unsigned long before = alloc_count();
    assert_int_equal(ctl_servo_goal(sr, &rig.cell, G2, 1, NULL, NULL, &r), MV_OK);
    unsigned long after = alloc_count();
    assert_true(r.steps >= 3);
    assert_int_equal(after - before, 0);
    ctl_servo_destroy(sr);
    rig_close(&rig);
}

/* The simulated SR300 delivers each frame 100 ms after its exposure: the
 * newest delivered frame when a 0.2 s action ends was taken during it.
 * ctl_grab must wait for one captured after the action ended (the
 * simulator's stamps are on simulated time, the clock the rig gives the
 * cell), as camera_grab_after does on a live camera. Once it has seen the
 * camera's period and delay it waits on the clock (ctl_cell.wait_until)
 * until that frame is due instead of taking every stale frame: none is
 * refused any more, the frame taken is still the first captured after the
 * action, and the wait ends when it was delivered (within a physics step). */
static void test_that_a_frame_is_captured_after_the_action_ended_on_the_real_cell(void **state)
{
    mv_rig rig;
    assert_int_equal(fixture_open_rig(&rig, "scenarios/real/no-tool.ini"), 0);
    assert_non_null(rig.cell.now_s);
    assert_non_null(rig.cell.wait_until);
    const sim_params *sp = sim_get_params(rig.world.sim);
    const double period = 1.0 / sp->camera.fps, latency = 1e-3 * sp->camera.latency_ms;
    assert_int_equal(ctl_grab(&rig.cell), MV_OK);
    const double vel[MV_MAX_DOF] = {0.15, -0.1, 0.1, 0.1, 0};
    int waited = 0;
    for (int k = 0; k < 8; k++) {
        const unsigned long stale = rig.cell.stale;
        assert_int_equal(ctl_act(&rig.cell, k, vel, 0.2), MV_OK);
        assert_int_equal(ctl_grab(&rig.cell), MV_OK);
        const double now = rig.cell.now_s(rig.cell.clock_ctx), stamp = rig.cell.frame.stamp_s;
        assert_true(stamp >= rig.cell.act_end_s);
        /* the first one after (a lost frame would allow the next) */
        assert_true(stamp - rig.cell.act_end_s < (sp->camera.drop_rate > 0 ? 3 : 1) * period + 1e-9);
        if (k == 0) {
            assert_true(rig.cell.stale > stale); /* the newest delivered frame was refused */
        } else if (k >= 2) {
            assert_int_equal(rig.cell.stale, stale);
            assert_true(now - stamp >= latency - 1e-9);
            /* late by the least delay's own granularity and the wait's */
            waited += now - stamp < latency + 2 * sp->physics_dt_s + 1e-9;
        }
    }
    assert_int_equal(waited, 6);
    rig_close(&rig);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_that_a_lost_point_leaves_the_mrcp_on_the_survivors_without_a_jump),
        cmocka_unit_test(test_that_a_point_whose_depth_jumps_is_dropped),
        cmocka_unit_test(test_that_below_the_minimum_the_robot_stops_and_the_goal_reports_it),
        cmocka_unit_test(test_that_a_servo_step_allocates_nothing),
        cmocka_unit_test(test_that_a_frame_is_captured_after_the_action_ended_on_the_real_cell),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
