/* The live points found again from a reference frame (ctl_live_seed_tracked,
 * docs/between-goals.md, the return protocol) and a seed of one point
 * filled on its own frame (CTL_LIVE_SEED_FILL_BELOW), on the synthetic scene
 * of the recogniser's tests:
 *  - the reference's points are searched onto a frame where the arm is a
 *    little off the reference pose (backlash) and land where the part went;
 *  - where the part looks otherwise (the table in its place) none pass the
 *    check, MV_ERR_STATE, and the set goes on as it was; a set of one point
 *    filled on a reference that fails is left unseeded;
 *  - one point with re-acquisition on becomes a set of several around it,
 *    S* where the point is; without re-acquisition it stays one;
 *  - and neither allocates. */
#include "mv_test.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "alloc_count.h"
#include "live_grid.h"

static uint8_t grey[SYN_W * SYN_H], grey0[SYN_W * SYN_H];
static uint16_t depth[SYN_W * SYN_H], depth0[SYN_W * SYN_H];

#define N_PTS LIVE_GRID_N
static float pu[N_PTS], pv[N_PTS];

static ctl_live *make(int reacquire)
{
    ctl_live_params p = {.lk = ctl_live_lk(&(recog_params){.lk = lk_params_default()}), .tip = tip_params_default(),
                         .reacquire = reacquire};
    ctl_live *lm = NULL;
    assert_int_equal(ctl_live_create(&p, SYN_W, SYN_H, &lm), MV_OK);
    return lm;
}

static void test_that_the_reference_points_are_found_where_the_part_went(void **state)
{
    syn_scene s;
    ctl_live *lm = live_grid_seeded(&s, grey0, depth0, pu, pv); /* grey0: the reference */
    /* The arm back at the start within its backlash: 1.5, -0.6 px off. */
    const double a[SYN_DOF] = {0.04, -0.01, 0.04};
    double d[2];
    syn_arm_response(a, d);
    syn_step(&s, a);
    syn_render(&s, grey, depth);
    int kept = -1, n = 0;
    double S[3];
    const unsigned long before = alloc_count();
    assert_int_equal(ctl_live_seed_tracked(lm, grey0, depth0, pu, pv, N_PTS, grey, depth, NULL, 1.0, 20.0, 3, &kept),
                     MV_OK);
    assert_int_equal(alloc_count(), before);
    printf("kept %d of %d (the part moved %.2f, %.2f px)\n", kept, N_PTS, d[0], d[1]);
    assert_true(kept >= N_PTS - 2);
    assert_int_equal(ctl_live_seeded(lm), 1);
    ctl_live_get(lm, S, &n);
    assert_int_equal(n, kept);
    assert_near(S[0], 48.0 + d[0], 0.3);
    assert_near(S[1], 54.0 + d[1], 0.3);
    /* and the set tracks on from there */
    const double b[SYN_DOF] = {0.1, 0.0, 0.0}; /* 2.8, 0.8 px */
    syn_step(&s, b);
    syn_render(&s, grey, depth);
    assert_int_equal(ctl_live_track(lm, grey, depth), MV_OK);
    ctl_live_get(lm, S, &n);
    assert_near(S[0], 48.0 + d[0] + 2.8, 0.5);
    assert_near(S[1], 54.0 + d[1] + 0.8, 0.5);
    ctl_live_destroy(lm);
}

static void test_that_a_part_that_looks_otherwise_passes_nothing(void **state)
{
    syn_scene s;
    ctl_live *lm = live_grid_seeded(&s, grey0, depth0, pu, pv); /* tracked last on grey0, depth0 */
    double S[3], S1[3];
    int n = 0, n1 = 0, kept = -1;
    ctl_live_get(lm, S, &n);
    /* a reference where the table was in the part's place: 100 mm farther */
    for (int i = 0; i < SYN_W * SYN_H; i++)
        depth[i] = (uint16_t)(depth0[i] + 100);
    assert_int_equal(ctl_live_seed_tracked(lm, grey0, depth, pu, pv, N_PTS, grey0, depth0, NULL, 1.0, 20.0, 3, &kept),
                     MV_ERR_STATE);
    assert_int_equal(kept, 0);
    /* the set goes on as it was */
    assert_int_equal(ctl_live_seeded(lm), 1);
    ctl_live_get(lm, S1, &n1);
    assert_int_equal(n1, n);
    assert_memory_equal(S1, S, sizeof S);
    const double a[SYN_DOF] = {0.1, 0.05, 0.0}; /* 2.2, 2.0 px */
    syn_step(&s, a);
    syn_render(&s, grey, depth);
    assert_int_equal(ctl_live_track(lm, grey, depth), MV_OK);
    ctl_live_get(lm, S1, &n1);
    assert_int_equal(n1, n);
    assert_near(S1[0], 48.0 + 2.2, 0.5);
    assert_near(S1[1], 54.0 + 2.0, 0.5);
    ctl_live_destroy(lm);
}

static void test_that_a_filled_reference_that_fails_leaves_the_set_unseeded(void **state)
{
    syn_scene s;
    syn_init(&s, 7);
    syn_render(&s, grey0, depth0);
    ctl_live *lm = make(1);
    const float u1[1] = {48.0f}, v1[1] = {54.0f};
    assert_int_equal(ctl_live_seed(lm, grey0, depth0, u1, v1, 1, NULL), MV_OK);
    int kept = -1, n = -1;
    memset(grey, 128, sizeof grey); /* nothing in view */
    for (int i = 0; i < SYN_W * SYN_H; i++)
        depth[i] = 1000;
    assert_int_equal(ctl_live_seed_tracked(lm, grey0, depth0, u1, v1, 1, grey, depth, NULL, 1.0, 20.0, 3, &kept),
                     MV_ERR_STATE);
    assert_true(kept < 3);
    assert_int_equal(ctl_live_seeded(lm), 0);
    ctl_live_get(lm, NULL, &n);
    assert_int_equal(n, 0);
    assert_int_equal(ctl_live_track(lm, grey, depth), MV_ERR_STATE); /* seed first */
    ctl_live_destroy(lm);
}

static void test_that_one_seeded_point_is_filled_around_it_with_reacquisition(void **state)
{
    syn_scene s;
    syn_init(&s, 7);
    syn_render(&s, grey, depth);
    const float u1[1] = {48.0f}, v1[1] = {54.0f}; /* the patch's middle */
    ctl_live *on = make(1), *off = make(0);
    int n_on = 0, n_off = 0;
    double S_on[3], S_off[3];
    const unsigned long before = alloc_count();
    assert_int_equal(ctl_live_seed(on, grey, depth, u1, v1, 1, NULL), MV_OK);
    assert_int_equal(alloc_count(), before);
    assert_int_equal(ctl_live_seed(off, grey, depth, u1, v1, 1, NULL), MV_OK);
    ctl_live_get(on, S_on, &n_on);
    ctl_live_get(off, S_off, &n_off);
    printf("one point seeded: %d with re-acquisition (%d added), %d without\n", n_on, ctl_live_reacquired(on), n_off);
    assert_int_equal(n_off, 1);
    assert_true(n_on >= 3);
    assert_int_equal(ctl_live_reacquired(on), n_on - 1);
    /* S* does not move: it is the point's own */
    assert_near(S_on[0], 48.0, 1e-6);
    assert_near(S_on[1], 54.0, 1e-6);
    assert_near(S_on[2], 800.0, 1e-6);
    /* the added ones are tracked points of the set */
    for (int i = 1; i < n_on; i++)
        assert_true(ctl_live_alive(on, i));
    /* the filled set follows the part */
    const double a[SYN_DOF] = {0.1, 0.05, 0.0}; /* 2.2, 2.0 px */
    syn_step(&s, a);
    syn_render(&s, grey, depth);
    assert_int_equal(ctl_live_track(on, grey, depth), MV_OK);
    ctl_live_get(on, S_on, &n_on);
    assert_true(n_on >= 3);
    assert_near(S_on[0], 48.0 + 2.2, 0.5);
    assert_near(S_on[1], 54.0 + 2.0, 0.5);
    ctl_live_destroy(on);
    ctl_live_destroy(off);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_that_the_reference_points_are_found_where_the_part_went),
        cmocka_unit_test(test_that_a_part_that_looks_otherwise_passes_nothing),
        cmocka_unit_test(test_that_a_filled_reference_that_fails_leaves_the_set_unseeded),
        cmocka_unit_test(test_that_one_seeded_point_is_filled_around_it_with_reacquisition),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
