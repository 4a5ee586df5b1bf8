/* The evaluation's geometry, without a simulator: the letter C's
 * waypoints, a point's distance from a path, goals inside the image, and
 * imitation's mapping of one view's path into another's. */
#include "mv_test.h"

#include <math.h>
#include <string.h>

#include "eval/eval_follow.h"
#include "eval/eval_goals.h"
#include "eval/eval_imitate.h"

static void test_that_the_c_is_a_270_degree_arc_from_its_start(void **state)
{
    double wp[EVAL_MAX_PATH][2];
    const double start[2] = {300, 200}, R = 40, spacing = 4;
    int n = eval_shape_c(start, R, spacing, wp, EVAL_MAX_PATH);
    /* 270 deg of a 40 px circle is 188.5 px: 48 steps of at most 4 px. */
    assert_int_equal(n, 49);
    assert_near(wp[0][0], start[0], 1e-9);
    assert_near(wp[0][1], start[1], 1e-9);
    /* Every waypoint on one circle, the centre left of and below the start. */
    const double cu = start[0] - R * cos(M_PI / 4), cv = start[1] + R * sin(M_PI / 4);
    for (int k = 0; k < n; k++) {
        assert_near(hypot(wp[k][0] - cu, wp[k][1] - cv), R, 1e-9);
        if (k > 0)
            assert_true(hypot(wp[k][0] - wp[k - 1][0], wp[k][1] - wp[k - 1][1]) <= spacing);
    }
    /* It ends at 315 deg: right of the centre and below it (v grows down). */
    assert_true(wp[n - 1][0] > cu && wp[n - 1][1] > cv);
    /* The opening is on the right: no waypoint right of the centre between them. */
    for (int k = 1; k < n - 1; k++)
        assert_true(!(wp[k][0] > cu + R * 0.75));
    assert_int_equal(eval_shape_c(start, R, spacing, wp, 10), 10);
}

static void test_that_the_distance_from_a_path_is_to_its_nearest_segment(void **state)
{
    const double path[3][2] = {{0, 0}, {10, 0}, {10, 10}};
    assert_near(eval_path_distance(path, 3, (double[2]){5, 3}), 3.0, 1e-12);
    assert_near(eval_path_distance(path, 3, (double[2]){13, 5}), 3.0, 1e-12);
    assert_near(eval_path_distance(path, 3, (double[2]){-3, -4}), 5.0, 1e-12); /* past the first end */
    assert_near(eval_path_distance(path, 1, (double[2]){3, 4}), 5.0, 1e-12);   /* one point */
}

static void test_that_a_goal_needs_the_image_and_a_depth(void **state)
{
    assert_true(eval_goal_in_image(640, 480, (double[3]){0, 0, 600}, 0));
    assert_true(eval_goal_in_image(640, 480, (double[3]){639, 479, 600}, 0));
    assert_false(eval_goal_in_image(640, 480, (double[3]){640, 100, 600}, 0));
    assert_false(eval_goal_in_image(640, 480, (double[3]){5, 100, 600}, 10));
    assert_false(eval_goal_in_image(640, 480, (double[3]){320, 240, 0}, 0));
}

/* A scene as the real imitate-target's tuning seed 2 gave it: the fine
 * stage's top K hold one particle on the hand, which reaches farthest, and
 * a majority on the upper arm, which recognition's trim kept as the MRCP. */
static int fill_far_scene(recog_particle *fine, recog_particle *coarse, recog_result *res)
{
    memset(res, 0, sizeof *res);
    int n = 0;
    /* the hand: one particle reaching 10.7 px, scoring 0.35 */
    fine[n++] = (recog_particle){.u0_px = 270, .v0_px = 358, .u_px = 279, .v_px = 353, .score = 0.35,
                                 .var_px2 = 114, .track = 0, .stage = 2};
    /* the upper arm: nine particles within a few px, reaching 7.3 px */
    for (int i = 0; i < 9; i++)
        fine[n] = (recog_particle){.u0_px = 331 + i, .v0_px = 141, .u_px = 336 + i, .v_px = 134 + (i % 3),
                                   .score = 0.26 - 0.005 * i, .var_px2 = 53, .track = n, .stage = 2}, n++;
    /* a particle on the background, ranked last: never a point */
    fine[n] = (recog_particle){.u_px = 281, .v_px = 352, .score = 0.34, .var_px2 = 400, .track = n, .stage = 2};
    n++;
    /* the coarse stage: one hand particle, one on the upper arm */
    coarse[0] = (recog_particle){.u0_px = 269, .v0_px = 358, .u_px = 280, .v_px = 354, .score = 0.66, .var_px2 = 110,
                                 .stage = 1};
    coarse[1] = (recog_particle){.u0_px = 333, .v0_px = 157, .u_px = 339, .v_px = 145, .score = 0.75, .var_px2 = 68,
                                 .track = 1, .stage = 1};
    res->fine = fine;
    res->particles_fine = n;
    res->bg_rejected[1] = 1;
    res->coarse = coarse;
    res->particles_coarse = 2;
    res->top_stage = 2;
    res->motion_px = 6.0;
    /* the MRCP's particles: the upper arm's nine */
    for (int i = 0; i < 9; i++)
        res->top[i] = fine[1 + i];
    res->top_n = 9;
    return n;
}

static void test_that_the_imitation_target_draws_with_its_farthest_reaching_group(void **state)
{
    (void)state;
    recog_particle fine[16], coarse[2];
    recog_result res;
    fill_far_scene(fine, coarse, &res);
    float u[RECOG_MAX_TOP_K], v[RECOG_MAX_TOP_K], u0[RECOG_MAX_TOP_K], v0[RECOG_MAX_TOP_K];
    const double link = 3 * res.motion_px;
    int n = eval_imitate_far_points(&res, 1, 15, 0.5, link, 2.0, 3, u, v, u0, v0);
    /* the hand's fine and coarse particles, each with its four neighbours
     * 2 px away (two alone are too few for a live set of 3) */
    assert_int_equal(n, 10);
    double mu = 0, mv = 0;
    for (int i = 0; i < n; i++) {
        assert_true(hypot(u[i] - 279.5, v[i] - 353.5) < 4.0);
        mu += u[i] / n;
        mv += v[i] / n;
    }
    assert_near(mu, 279.5, 1e-4);
    assert_near(mv, 353.5, 1e-4);
    /* frame-0 places go with them: the coarse stage's first, then the fine */
    assert_near(u0[0], 269, 0);
    assert_near(u0[1], 270, 0);
    assert_near(v0[1], 358, 0);
    /* Without the padding the two are too few: recognition's MRCP stays. */
    assert_int_equal(eval_imitate_far_points(&res, 1, 15, 0.5, link, 0.0, 3, u, v, u0, v0), 0);
    /* The MRCP on the hand: nothing changes. */
    res.top[0] = fine[0];
    res.top_n = 1;
    assert_int_equal(eval_imitate_far_points(&res, 1, 15, 0.5, link, 2.0, 3, u, v, u0, v0), 0);
    /* The upper arm reaching farther than the hand: the MRCP stays. */
    fill_far_scene(fine, coarse, &res);
    for (int i = 1; i < 10; i++)
        fine[i].var_px2 = 150;
    assert_int_equal(eval_imitate_far_points(&res, 1, 15, 0.5, link, 2.0, 3, u, v, u0, v0), 0);
    /* The hand scoring under half the best (top_rel): not in the top K. */
    fill_far_scene(fine, coarse, &res);
    fine[0].score = 0.12;
    fine[0].var_px2 = 114;
    /* keep the rank order: the hand goes after the upper arm */
    recog_particle hand = fine[0];
    for (int i = 0; i < 9; i++)
        fine[i] = fine[i + 1];
    fine[9] = hand;
    assert_int_equal(eval_imitate_far_points(&res, 1, 15, 0.5, link, 2.0, 3, u, v, u0, v0), 0);
}

static void test_that_imitation_maps_displacements_scaled_from_the_target_start(void **state)
{
    assert_near(eval_imitate_scale(20, 30), 1.5, 1e-12);
    assert_near(eval_imitate_scale(0, 30), 1.0, 0);
    assert_near(eval_imitate_scale(NAN, 30), 1.0, 0);
    /* A source path of 1 px steps along u, then one step up. */
    double src[12][2], out[12][2];
    for (int i = 0; i < 11; i++) {
        src[i][0] = 100 + i;
        src[i][1] = 50;
    }
    src[11][0] = 110;
    src[11][1] = 49;
    const double T0[2] = {300, 200};
    /* 3 px apart in the target at scale 1.5: 2 px in the source. */
    int m = eval_imitate_path((const double(*)[2])src, 12, 3.0, 1.5, T0, out);
    assert_int_equal(m, 7); /* 0, 2, 4, 6, 8, 10, and the last */
    assert_near(out[0][0], 300, 1e-12);
    assert_near(out[0][1], 200, 1e-12);
    assert_near(out[1][0], 303, 1e-12);
    assert_near(out[5][0], 315, 1e-12);
    assert_near(out[6][0], 315, 1e-12);
    assert_near(out[6][1], 198.5, 1e-12);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_that_the_c_is_a_270_degree_arc_from_its_start),
        cmocka_unit_test(test_that_the_distance_from_a_path_is_to_its_nearest_segment),
        cmocka_unit_test(test_that_a_goal_needs_the_image_and_a_depth),
        cmocka_unit_test(test_that_imitation_maps_displacements_scaled_from_the_target_start),
        cmocka_unit_test(test_that_the_imitation_target_draws_with_its_farthest_reaching_group),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
