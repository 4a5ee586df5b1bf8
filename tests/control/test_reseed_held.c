/* Seeding the same live points again after a loss (ctl_live_reseed_held,
 * docs/results/any-point.md, a tool change): on the synthetic scene of
 * the recogniser's tests, the points held from the frame before a track are
 * seeded again where the arm is back there and looks the same; where the
 * part looks otherwise (another tool, the table where it was) none are, the
 * set stays as it was; and nothing is allocated. */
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

/* The grid seeded (live_grid.h), then one frame tracked after an action:
 * the held points are the seed's. */
static ctl_live *seeded_and_moved(syn_scene *s)
{
    ctl_live *lm = live_grid_seeded(s, grey0, depth0, pu, pv);
    const double a[SYN_DOF] = {0.1, 0.05, 0.0}; /* 2.2, 2.0 px */
    syn_step(s, a);
    syn_render(s, grey, depth);
    assert_int_equal(ctl_live_track(lm, grey, depth), MV_OK);
    return lm;
}

static void test_that_the_same_points_are_seeded_again_where_the_arm_is_back(void **state)
{
    syn_scene s;
    ctl_live *lm = seeded_and_moved(&s);
    double S[3];
    int n = 0, kept = -1;
    ctl_live_get(lm, S, &n);
    assert_int_equal(n, N_PTS);
    assert_near(S[0], 48.0 + 2.2, 0.5); /* the part moved */
    assert_near(S[1], 54.0 + 2.0, 0.5);
    /* the arm back where the held frame was: the seed frame again */
    const unsigned long before = alloc_count();
    int held = -1;
    assert_int_equal(ctl_live_reseed_held(lm, grey0, depth0, 20.0, 0.25, 3, &kept, &held), MV_OK);
    assert_int_equal(alloc_count(), before);
    assert_int_equal(kept, N_PTS);
    assert_int_equal(held, N_PTS);
    ctl_live_get(lm, S, &n);
    assert_int_equal(n, N_PTS);
    assert_near(S[0], 48.0, 1e-6); /* the seed's points, where they were */
    assert_near(S[1], 54.0, 1e-6);
    ctl_live_destroy(lm);
}

static void test_that_a_part_that_looks_otherwise_is_not_seeded_and_the_set_is_kept(void **state)
{
    syn_scene s;
    ctl_live *lm = seeded_and_moved(&s);
    double S[3], S1[3];
    int n = 0, n1 = 0, kept = -1;
    ctl_live_get(lm, S, &n);
    /* another surface where the part was: half as bright (the cell's blue
     * marker where its yellow pencil was) */
    for (int i = 0; i < SYN_W * SYN_H; i++)
        grey[i] = (uint8_t)(grey0[i] / 2);
    assert_int_equal(ctl_live_reseed_held(lm, grey, depth0, 20.0, 0.25, 3, &kept, NULL), MV_ERR_STATE);
    assert_true(kept < 3);
    /* the table where the part was: its depth 100 mm off */
    for (int i = 0; i < SYN_W * SYN_H; i++)
        depth[i] = (uint16_t)(depth0[i] + 100);
    assert_int_equal(ctl_live_reseed_held(lm, grey0, depth, 20.0, 0.25, 3, &kept, NULL), MV_ERR_STATE);
    assert_int_equal(kept, 0);
    /* nothing seeded: the set as it was */
    ctl_live_get(lm, S1, &n1);
    assert_int_equal(n1, n);
    assert_memory_equal(S1, S, sizeof S);
    ctl_live_destroy(lm);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_that_the_same_points_are_seeded_again_where_the_arm_is_back),
        cmocka_unit_test(test_that_a_part_that_looks_otherwise_is_not_seeded_and_the_set_is_kept),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
