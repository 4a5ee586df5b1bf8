/* The random scene distribution (eval/eval_random.h): the same seed gives
 * the same scene, every drawn value lies in the documented range, each
 * written INI loads back to what was drawn, and the visibility check tells a
 * camera that sees the end-effector from one that looks away. */
#include "mv_test.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "app/scenario.h"
#include "eval/eval_random.h"

/* Writes drawn scene s (seed) as the INI the commands get and loads it back
 * into sc, as a run would. */
static void write_and_load(uint64_t seed, const eval_random_scene *s, mv_scenario *sc)
{
    char path[] = "/tmp/mv-test-random-XXXXXX";
    const int fd = mkstemp(path);
    assert_true(fd >= 0);
    FILE *f = fdopen(fd, "w");
    assert_non_null(f);
    eval_random_write_ini(f, seed, s);
    assert_int_equal(fclose(f), 0);
    char err[600];
    scenario_default(sc);
    const mv_status st = scenario_load(path, sc, err, sizeof err);
    unlink(path);
    if (st != MV_OK)
        fail_msg("%s", err);
}

static void test_the_same_seed_draws_the_same_scene(void **state)
{
    mv_rng a, b;
    mv_rng_seed2(&a, 1001, 13);
    mv_rng_seed2(&b, 1001, 13);
    eval_random_scene x, y;
    eval_random_draw(&a, &x);
    eval_random_draw(&b, &y);
    assert_true(memcmp(&x, &y, sizeof x) == 0);
    eval_random_draw(&a, &x); /* the next draw (a redraw) differs */
    assert_true(x.azimuth_deg != y.azimuth_deg);
}

static void test_draws_stay_in_the_documented_ranges(void **state)
{
    mv_rng r;
    mv_rng_seed2(&r, 7, 13);
    int sizes[5] = {0}, morph[7] = {0}, distractors = 0;
    const int n = 2000;
    for (int i = 0; i < n; i++) {
        eval_random_scene s;
        eval_random_draw(&r, &s);
        assert_true(s.elevation_deg >= 10 && s.elevation_deg < 80);
        assert_true(s.distance_m >= 0.45 && s.distance_m < 1.5);
        assert_true(fabs(s.roll_deg) <= 15);
        assert_true(s.hfov_deg >= 50 && s.hfov_deg < 90);
        /* fx from the field of view, not a tuned focal length */
        assert_near(2 * atan(0.5 * s.width / s.f_px) * 180 / M_PI, s.hfov_deg, 1e-9);
        const double d = sqrt(pow(s.eye[0] - EVAL_RANDOM_CENTRE[0], 2) + pow(s.eye[1] - EVAL_RANDOM_CENTRE[1], 2) +
                              pow(s.eye[2] - EVAL_RANDOM_CENTRE[2], 2));
        assert_near(d, s.distance_m, 1e-9);
        for (int k = 0; k < 3; k++)
            assert_true(fabs(s.target[k] - EVAL_RANDOM_CENTRE[k]) <= 0.10);
        assert_true(s.ambient >= 0.1 && s.ambient < 0.5);
        assert_true(s.pixel_noise >= 1 && s.pixel_noise < 5);
        assert_true(s.depth_noise_mm >= 0.5 && s.depth_noise_mm < 4);
        assert_true(s.act_noise >= 0.05 && s.act_noise < 0.25);
        assert_true(s.shake_rot_deg >= 0 && s.shake_rot_deg < 0.5 && s.shake_trans_mm >= 0 && s.shake_trans_mm < 3);
        assert_true(s.clutter >= 0 && s.clutter <= 16 && s.steps >= 30 && s.steps <= 150);
        const int w[5] = {320, 424, 640, 848, 1280};
        for (int k = 0; k < 5; k++)
            sizes[k] += s.width == w[k];
        const char *t[5] = {"none", "pencil", "marker", "wrench", "pliers"};
        for (int k = 0; k < 5; k++)
            morph[k] += s.amputate == 0 && strcmp(s.tool, t[k]) == 0;
        morph[5] += s.amputate == 1;
        morph[6] += s.amputate == 2;
        distractors += s.distractor;
    }
    for (int k = 0; k < 5; k++)
        assert_true(sizes[k] > n / 5 - 100 && sizes[k] < n / 5 + 100);
    for (int k = 0; k < 7; k++)
        assert_true(morph[k] > n / 7 - 100 && morph[k] < n / 7 + 100);
    assert_true(distractors > n / 3 - 100 && distractors < n / 3 + 100);
}

static void test_a_written_scene_loads_back_and_its_visibility_is_judged(void **state)
{
    mv_rng r;
    mv_rng_seed2(&r, 3, 13);
    eval_random_scene s;
    eval_random_draw(&r, &s);
    /* Looking at the arm from 0.8 m in front, bare gripper: it is in view. */
    s.distance_m = 0.8;
    const double eye[3] = {1.05, 0.0, 0.5}, target[3] = {0.31, 0.0, 0.16}, up[3] = {0, 0, 1};
    memcpy(s.eye, eye, sizeof eye);
    memcpy(s.target, target, sizeof target);
    memcpy(s.up, up, sizeof up);
    s.tool = "none";
    s.amputate = 0;
    s.distractor = 0;
    s.width = 320;
    s.height = 240;
    s.f_px = 300;
    mv_scenario sc;
    write_and_load(3, &s, &sc);
    assert_int_equal(sc.sim.camera.width, 320);
    assert_near(sc.sim.camera.fx, 300, 1e-3);
    assert_near(sc.sim.camera.cx, 160, 1e-9);
    assert_int_equal(sc.sim.clutter, s.clutter);
    assert_int_equal(sc.explore.steps, s.steps);
    int visible = 0;
    assert_int_equal(eval_random_visible(&sc.sim, &visible), MV_OK);
    assert_int_equal(visible, 1);
    /* The same camera turned to look away from the arm. */
    const double away[3] = {2.0, 0.0, 0.5};
    memcpy(sc.sim.camera.target, away, sizeof away);
    sc.sim.clutter = 0; /* no clutter to place in that view */
    assert_int_equal(eval_random_visible(&sc.sim, &visible), MV_OK);
    assert_int_equal(visible, 0);
    /* With clutter it cannot place there, the cell is no scene at all. */
    sc.sim.clutter = 16;
    assert_int_equal(eval_random_visible(&sc.sim, &visible), MV_OK);
    assert_int_equal(visible, 0);
}

/* --cell (issue 14): the realistic cell's keys are written and load back;
 * the ideal cell leaves a scene as drawn, and the realism comes from its own
 * stream, so the ideal draws stay the scenes they were. */
static void test_the_realistic_cell_is_drawn_and_written(void **state)
{
    mv_rng a, b, c;
    mv_rng_seed2(&a, 5, 13);
    mv_rng_seed2(&b, 5, 13);
    eval_random_scene x, y;
    eval_random_draw(&a, &x);
    eval_random_draw(&b, &y);
    mv_rng_seed2(&c, 5, 14);
    eval_random_draw_cell(&c, EVAL_CELL_IDEAL, &y);
    assert_true(memcmp(&x, &y, sizeof x) == 0);
    int real = 0, sr300 = 0, mixed = 0;
    for (int i = 0; i < 400; i++) {
        eval_random_draw_cell(&c, EVAL_CELL_REAL, &y);
        real += y.real;
        sr300 += strcmp(y.profile, "sr300") == 0;
        assert_true(strcmp(y.profile, "sr300") == 0 || strcmp(y.profile, "d435") == 0);
        eval_random_draw_cell(&c, EVAL_CELL_MIXED, &y);
        mixed += y.real;
        assert_true(y.real == (strcmp(y.profile, "ideal") != 0));
    }
    assert_int_equal(real, 400);
    assert_true(sr300 > 150 && sr300 < 250 && mixed > 150 && mixed < 250);
    eval_random_draw_cell(&c, EVAL_CELL_REAL, &x);
    mv_scenario sc;
    write_and_load(5, &x, &sc);
    assert_int_equal((int)sc.sim.camera.profile, strcmp(x.profile, "sr300") == 0 ? SIM_CAM_SR300 : SIM_CAM_D435);
    assert_int_equal((int)sc.sim.look, SIM_LOOK_REAL);
    assert_int_equal(sc.sim.shadows, 1);
    assert_int_equal((int)sc.sim.arm.servo_model, SIM_SERVO_POSITION);
    assert_near(sc.sim.camera.depth_noise_mm, x.depth_noise_mm, 1e-3); /* the drawn key stays over the profile */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_the_same_seed_draws_the_same_scene),
        cmocka_unit_test(test_draws_stay_in_the_documented_ranges),
        cmocka_unit_test(test_a_written_scene_loads_back_and_its_visibility_is_judged),
        cmocka_unit_test(test_the_realistic_cell_is_drawn_and_written),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
