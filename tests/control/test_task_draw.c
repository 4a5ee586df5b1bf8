/* A self-recognition in the middle of a drawing (control/ctl_task.h):
 * the drawing's point is carried from the last S* within the goal's reach
 * by the new MRCP's motion over the exploration, or by the top K's tracked
 * motion where the two frames' tip walks ended on different things, and a
 * leap of the measurement is not kept. */
#include "mv_test.h"

#include <math.h>
#include <string.h>

#include "control/ctl_task.h"

/* A recognition's result with only the four positions the carry reads. */
static recog_result result_of(const double mrcp0[3], const double mrcp[3],
                              const double mean0[3], const double mean[3])
{
    recog_result res;
    memset(&res, 0, sizeof res);
    memcpy(res.mrcp0, mrcp0, sizeof res.mrcp0);
    memcpy(res.mrcp, mrcp, sizeof res.mrcp);
    memcpy(res.mean0, mean0, sizeof res.mean0);
    memcpy(res.mean, mean, sizeof res.mean);
    return res;
}

/* Real/default C following, seed 22, waypoint 35 (docs/results/real-cell.md,
 * thirteenth session): the first frame's tip walk ended at the image's left
 * edge, the last frame's 215 px from it, while the top K's mean moved
 * (1.6, -4.5) px. */
static void test_that_the_drawing_point_moves_with_the_top_k_not_the_tip_walks(void **state)
{
    (void)state;
    const double mrcp0[3] = {2.6, 470.1, 710}, mrcp[3] = {216.9, 479.6, 654};
    const double mean0[3] = {175.1, 355.2, 700}, mean[3] = {176.7, 350.7, 690};
    recog_result res = result_of(mrcp0, mrcp, mean0, mean);
    const double S_kept[3] = {163.3, 401.0, 694}, S_new[3] = {216.6, 476.0, 650};
    double off[3];
    ctl_task_drawing_offset(S_kept, &res, S_new, off);
    /* S* = S_new + off: the kept point moved as the top K did. */
    assert_near(S_new[0] + off[0], 163.3 + 1.6, 1e-9);
    assert_near(S_new[1] + off[1], 401.0 - 4.5, 1e-9);
    assert_near(S_new[2] + off[2], 694 - 10, 1e-9);
    /* Within a few px of where it was, not the walks' 215 px away. */
    assert_true(hypot(S_new[0] + off[0] - S_kept[0], S_new[1] + off[1] - S_kept[1]) < 5.0);
}

/* Seed 4, waypoint 26: the walks moved (-8.3, -4.7) px, the top K 150 px
 * from S* (-1.5, -4.3): the walk, 60 px from S*, is taken. */
static void test_that_walks_that_agree_with_the_top_k_carry_the_drawing_point(void **state)
{
    (void)state;
    const double mrcp0[3] = {94.0, 342.1, 600}, mrcp[3] = {85.7, 337.4, 605};
    const double mean0[3] = {83.0, 253.0, 640}, mean[3] = {81.5, 248.7, 641};
    recog_result res = result_of(mrcp0, mrcp, mean0, mean);
    const double S_kept[3] = {152.8, 380.3, 590}, S_new[3] = {141.8, 388.4, 595};
    double off[3];
    ctl_task_drawing_offset(S_kept, &res, S_new, off);
    assert_near(S_new[0] + off[0], 152.8 - 8.3, 1e-9);
    assert_near(S_new[1] + off[1], 380.3 - 4.7, 1e-9);
    assert_near(S_new[2] + off[2], 590 + 5, 1e-9);
    /* Recognition's MRCP the top K's mean (no walk): the same motion. */
    memcpy(res.mrcp0, mean0, sizeof mean0);
    memcpy(res.mrcp, mean, sizeof mean);
    ctl_task_drawing_offset(S_kept, &res, S_new, off);
    assert_near(S_new[0] + off[0], 152.8 - 1.5, 1e-9);
    assert_near(S_new[1] + off[1], 380.3 - 4.3, 1e-9);
}

static void test_that_no_depth_on_a_mean_keeps_the_new_depth(void **state)
{
    (void)state;
    const double mean0[3] = {100, 200, 0}, mean[3] = {110, 190, 650};
    /* No walk: the MRCP is the top K's mean. */
    recog_result res = result_of(mean0, mean, mean0, mean);
    const double S_kept[3] = {120, 260, 700}, S_new[3] = {90, 240, 640};
    double off[3];
    ctl_task_drawing_offset(S_kept, &res, S_new, off);
    assert_near(S_new[0] + off[0], 130, 1e-9);
    assert_near(S_new[1] + off[1], 250, 1e-9);
    assert_near(off[2], 0.0, 1e-12);
}

/* Seed 29, waypoint 11: the goal 5.4 px away when the servo began, S* then
 * leapt 55 px in one frame as the last points died. */
static void test_that_a_goal_reach_keeps_the_servo_motion_and_drops_a_leap(void **state)
{
    (void)state;
    const double S0[2] = {187.7, 317.0}, G[2] = {182.4, 318.2};
    const double reach = ctl_task_goal_reach_px(S0, G, 2.0);
    assert_near(reach, 2.0 * hypot(5.3, -1.2) + 2.0, 1e-9);
    const double near[2] = {188.1, 316.9}, overshoot[2] = {177.0, 320.0}, leap[2] = {208.7, 372.3};
    assert_true(hypot(near[0] - G[0], near[1] - G[1]) <= reach);
    assert_true(hypot(overshoot[0] - G[0], overshoot[1] - G[1]) <= reach);
    assert_true(hypot(leap[0] - G[0], leap[1] - G[1]) > reach);
    /* At the goal the reach is the tolerance. */
    assert_near(ctl_task_goal_reach_px(G, G, 2.0), 2.0, 1e-12);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_that_the_drawing_point_moves_with_the_top_k_not_the_tip_walks),
        cmocka_unit_test(test_that_walks_that_agree_with_the_top_k_carry_the_drawing_point),
        cmocka_unit_test(test_that_no_depth_on_a_mean_keeps_the_new_depth),
        cmocka_unit_test(test_that_a_goal_reach_keeps_the_servo_motion_and_drops_a_leap),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
