/* The live MRCP (control/ctl_live.h) on the synthetic scene of the
 * recogniser's tests (a textured patch that moves by a known response to
 * each action): it is the seeded points' mean, follows the part, does not
 * jump when points are lost, drops a point whose depth jumps, and allocates
 * nothing per frame. */
#include "mv_test.h"

#include <math.h>
#include <stdio.h>

#include "live_grid.h"

static uint8_t grey[SYN_W * SYN_H];
static uint16_t depth[SYN_W * SYN_H];

#define N_PTS LIVE_GRID_N
static float pu[N_PTS], pv[N_PTS];

/* The 5 x 3 grid on the arm patch, seeded (live_grid.h: point 5 r + c in row r, column c). */
static ctl_live *seeded(syn_scene *s) { return live_grid_seeded(s, grey, depth, pu, pv); }

static void test_that_at_the_seed_it_is_the_points_mean(void **state)
{
    syn_scene s;
    ctl_live *lm = seeded(&s);
    double S[3];
    int n;
    ctl_live_get(lm, S, &n);
    assert_int_equal(n, N_PTS);
    assert_near(S[0], 48.0, 1e-9);
    assert_near(S[1], 54.0, 1e-9);
    assert_near(S[2], 800.0, 1e-9);
    ctl_live_destroy(lm);
}

static void test_that_it_follows_the_part_as_it_moves(void **state)
{
    syn_scene s;
    ctl_live *lm = seeded(&s);
    const double a[SYN_DOF] = {0.1, 0.05, 0.0};
    double d[2], S[3];
    syn_arm_response(a, d); /* 2.2, 2.0 px */
    int n = 0;
    for (int k = 1; k <= 3; k++) {
        syn_step(&s, a);
        syn_render(&s, grey, depth);
        assert_int_equal(ctl_live_track(lm, grey, depth), MV_OK);
        ctl_live_get(lm, S, &n);
        assert_near(S[0], 48.0 + k * d[0], 0.5); /* of 2-3 px a step */
        assert_near(S[1], 54.0 + k * d[1], 0.5);
    }
    assert_int_equal(n, N_PTS);
    ctl_live_destroy(lm);
}

static void test_that_losing_points_does_not_move_it(void **state)
{
    syn_scene s;
    ctl_live *lm = seeded(&s);
    double S0[3], S1[3];
    ctl_live_get(lm, S0, NULL);
    /* Column 0 goes (as an occlusion would take it); nothing moves. */
    for (int r = 0; r < 3; r++)
        ctl_live_lose_point(lm, 5 * r);
    assert_int_equal(ctl_live_track(lm, grey, depth), MV_OK);
    int n;
    ctl_live_get(lm, S1, &n);
    assert_int_equal(n, N_PTS - 3);
    /* The survivors' plain mean lies 2.5 px to the right; S* stays. */
    double su = 0;
    for (int i = 0; i < N_PTS; i++)
        if (i % 5)
            su += pu[i];
    assert_true(su / (N_PTS - 3) - S0[0] > 2.0);
    assert_near(S1[0], S0[0], 0.05);
    assert_near(S1[1], S0[1], 0.05);
    assert_near(S1[2], S0[2], 1e-9);
    ctl_live_destroy(lm);
}

static void test_that_a_point_whose_depth_jumps_is_dropped(void **state)
{
    syn_scene s;
    ctl_live *lm = seeded(&s);
    /* The next frame reads 100 mm deeper around point 7 (a 5 x 5 patch). */
    for (int y = (int)pv[7] - 2; y <= (int)pv[7] + 2; y++)
        for (int x = (int)pu[7] - 2; x <= (int)pu[7] + 2; x++)
            depth[y * SYN_W + x] += 100;
    assert_int_equal(ctl_live_track(lm, grey, depth), MV_OK);
    int n;
    ctl_live_get(lm, NULL, &n);
    assert_int_equal(n, N_PTS - 1);
    ctl_live_destroy(lm);
}

/* With re-acquisition on: two thirds of the points gone, corners of the
 * part near the survivors (and at its depth, not the background's) take
 * their places; S* does not jump, and the new points follow the part. */
static void test_that_lost_points_are_reacquired_on_the_part(void **state)
{
    syn_scene s;
    syn_init(&s, 7);
    syn_render(&s, grey, depth);
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 5; c++) {
            pu[5 * r + c] = 38.0f + 5.0f * c;
            pv[5 * r + c] = 49.0f + 5.0f * r;
        }
    ctl_live_params p = {.lk = ctl_live_lk(&(recog_params){.lk = lk_params_default()}), .tip = tip_params_default(),
                         .reacquire = 1};
    ctl_live *lm = NULL;
    assert_int_equal(ctl_live_create(&p, SYN_W, SYN_H, &lm), MV_OK);
    assert_int_equal(ctl_live_seed(lm, grey, depth, pu, pv, N_PTS, NULL), MV_OK);
    double S0[3], S1[3], S[3];
    ctl_live_get(lm, S0, NULL);
    for (int i = 5; i < N_PTS; i++) /* rows 1 and 2 */
        ctl_live_lose_point(lm, i);
    assert_int_equal(ctl_live_track(lm, grey, depth), MV_OK);
    int n;
    ctl_live_get(lm, S1, &n);
    printf("re-acquired %d: %d points tracked\n", ctl_live_reacquired(lm), n);
    assert_true(n >= 10);
    assert_int_equal(ctl_live_reacquired(lm), n - 5);
    assert_near(S1[0], S0[0], 0.05);
    assert_near(S1[1], S0[1], 0.05);
    assert_near(S1[2], S0[2], 1e-9);
    /* The background (at 1000 mm, textured too) would stay behind. */
    const double a[SYN_DOF] = {0.1, 0.05, 0.0};
    double d[2];
    syn_arm_response(a, d);
    for (int k = 1; k <= 3; k++) {
        syn_step(&s, a);
        syn_render(&s, grey, depth);
        assert_int_equal(ctl_live_track(lm, grey, depth), MV_OK);
        ctl_live_get(lm, S, &n);
        assert_near(S[0], S0[0] + k * d[0], 0.5);
        assert_near(S[1], S0[1] + k * d[1], 0.5);
        assert_near(S[2], 800.0, 1e-3);
    }
    assert_true(n >= 10);
    ctl_live_destroy(lm);

    /* Off (the zeroed default): the set only shrinks. */
    p.reacquire = 0;
    syn_init(&s, 7);
    syn_render(&s, grey, depth);
    assert_int_equal(ctl_live_create(&p, SYN_W, SYN_H, &lm), MV_OK);
    assert_int_equal(ctl_live_seed(lm, grey, depth, pu, pv, N_PTS, NULL), MV_OK);
    for (int i = 5; i < N_PTS; i++)
        ctl_live_lose_point(lm, i);
    assert_int_equal(ctl_live_track(lm, grey, depth), MV_OK);
    ctl_live_get(lm, NULL, &n);
    assert_int_equal(n, 5);
    assert_int_equal(ctl_live_reacquired(lm), 0);
    ctl_live_destroy(lm);
}

/* Re-acquiring again and again (past CTL_LIVE_MAX_POINTS, so the set is
 * compacted) allocates nothing and keeps S* where a twin set that lost
 * nothing puts it (both drift alike on the patch's edge). */
static void test_that_reacquiring_allocates_nothing(void **state)
{
    syn_scene s;
    syn_init(&s, 7);
    syn_render(&s, grey, depth);
    ctl_live_params p = {.lk = ctl_live_lk(&(recog_params){.lk = lk_params_default()}), .tip = tip_params_default(),
                         .reacquire = 1};
    ctl_live *lm = NULL, *twin = NULL;
    assert_int_equal(ctl_live_create(&p, SYN_W, SYN_H, &lm), MV_OK);
    assert_int_equal(ctl_live_create(&p, SYN_W, SYN_H, &twin), MV_OK);
    assert_int_equal(ctl_live_seed(lm, grey, depth, pu, pv, N_PTS, NULL), MV_OK);
    assert_int_equal(ctl_live_seed(twin, grey, depth, pu, pv, N_PTS, NULL), MV_OK);
    const double a[SYN_DOF] = {0.02, -0.02, 0.0};
    unsigned long before = alloc_count();
    for (int k = 1; k <= 40; k++) {
        for (int i = 0, c = 0; i < CTL_LIVE_MAX_POINTS; i++) /* every other alive point goes */
            if (ctl_live_alive(lm, i) && c++ % 2 == 0)
                ctl_live_lose_point(lm, i);
        syn_step(&s, a);
        syn_render(&s, grey, depth);
        assert_int_equal(ctl_live_track(lm, grey, depth), MV_OK);
        assert_int_equal(ctl_live_track(twin, grey, depth), MV_OK);
    }
    assert_int_equal(alloc_count(), before);
    int n;
    double S[3], T[3];
    ctl_live_get(lm, S, &n);
    ctl_live_get(twin, T, NULL);
    printf("after 40 frames: %d re-acquired, %d tracked, S* %.2f, %.2f px from the twin's\n",
           ctl_live_reacquired(lm), n, S[0] - T[0], S[1] - T[1]);
    assert_true(ctl_live_reacquired(lm) > CTL_LIVE_MAX_POINTS);
    assert_true(n >= 3);
    assert_near(S[0], T[0], 1.5);
    assert_near(S[1], T[1], 1.5);
    ctl_live_destroy(lm);
    ctl_live_destroy(twin);
}

static void test_that_tracking_allocates_nothing_and_needs_a_seed(void **state)
{
    syn_scene s;
    ctl_live *lm = seeded(&s);
    const double a[SYN_DOF] = {0.05, -0.05, 0.05};
    syn_step(&s, a);
    syn_render(&s, grey, depth);
    assert_int_equal(ctl_live_track(lm, grey, depth), MV_OK); /* first touches */
    unsigned long before = alloc_count();
    for (int k = 0; k < 40; k++) { /* past the live history's length */
        syn_step(&s, a);
        syn_render(&s, grey, depth);
        assert_int_equal(ctl_live_track(lm, grey, depth), MV_OK);
    }
    assert_int_equal(alloc_count(), before);
    ctl_live_destroy(lm);

    ctl_live_params p = {.lk = lk_params_default(), .tip = tip_params_default()};
    assert_int_equal(ctl_live_create(&p, SYN_W, SYN_H, &lm), MV_OK);
    assert_int_equal(ctl_live_track(lm, grey, depth), MV_ERR_STATE);
    assert_int_equal(ctl_live_seed(lm, grey, depth, pu, pv, 0, NULL), MV_ERR_ARG);
    ctl_live_destroy(lm);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_that_at_the_seed_it_is_the_points_mean),
        cmocka_unit_test(test_that_it_follows_the_part_as_it_moves),
        cmocka_unit_test(test_that_losing_points_does_not_move_it),
        cmocka_unit_test(test_that_lost_points_are_reacquired_on_the_part),
        cmocka_unit_test(test_that_reacquiring_allocates_nothing),
        cmocka_unit_test(test_that_a_point_whose_depth_jumps_is_dropped),
        cmocka_unit_test(test_that_tracking_allocates_nothing_and_needs_a_seed),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
