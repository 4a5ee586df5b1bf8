/* Where the fine stage seeds its grids (recog/fine.c): on the candidate's
 * surface, not on the scene behind it (recog_params.fine_behind_noise).
 * A grid around a candidate near a depth step reaches the surface behind. */
#include "mv_test.h"

#include <math.h>
#include <stdlib.h>

#include "recog/recog.h"
#include "recog/recog_internal.h"
#include "synth_scene.h"

static uint8_t grey[SYN_W * SYN_H];
static uint16_t depth[SYN_W * SYN_H];

static recog_params params(double behind)
{
    recog_params p = recog_params_default();
    p.max_width = SYN_W;
    p.max_height = SYN_H;
    p.max_steps = 40;
    p.max_dof = SYN_DOF;
    p.max_corners = 300;
    p.candidates = 4;
    p.clusters = 3;
    p.tip_extend = 0;
    p.fine_behind_noise = behind;
    return p;
}

/* One frame: the left half at 800 mm, the right half 200 mm behind it; a
 * candidate on each side of the step, 4 px from it. */
static int seeds_right_of_step(double behind, double noise_mm, int far_candidate, int *n_out)
{
    recog *r = NULL;
    recog_params p = params(behind);
    p.candidate_sep_px = 0;
    assert_int_equal(recog_init(&p, &r), MV_OK);
    for (int y = 0; y < SYN_H; y++)
        for (int x = 0; x < SYN_W; x++) {
            grey[y * SYN_W + x] = (uint8_t)((x * 7 + y * 13) % 200);
            depth[y * SYN_W + x] = x < 80 ? 800 : 1000;
        }
    assert_int_equal(recog_add_frame(r, grey, depth, SYN_W, SYN_H, 0.0), MV_OK);
    r->seed_noise_mm = noise_mm;
    recog_particle c = {.u0_px = far_candidate ? 84 : 75, .v0_px = 60, .depth0_mm = far_candidate ? 1000 : 800,
                        .track = 0, .stage = 1};
    const int n = recog_fine_seeds(r, &c, 1);
    int right = 0;
    for (int i = 0; i < n; i++)
        right += r->seed_u[i] >= 79.5;
    recog_destroy(r);
    *n_out = n;
    return right;
}

static void test_grid_points_behind_the_candidate_are_not_seeded(void **state)
{
    (void)state;
    int n_all, n_gated;
    /* A 15 x 15 grid at 2 px from u = 75 reaches u = 89: 5 of its columns
     * are on the far side. */
    assert_int_equal(seeds_right_of_step(0, 0, 0, &n_all), 5 * 15);
    assert_int_equal(n_all, 15 * 15);
    assert_int_equal(seeds_right_of_step(4.0, 0, 0, &n_gated), 0);
    assert_int_equal(n_gated, 10 * 15);
    /* The tolerance grows with the measured noise: 20 mm + 4 x 50 mm keeps
     * a 200 mm step. */
    assert_int_equal(seeds_right_of_step(4.0, 50.0, 0, &n_gated), 5 * 15);
    /* Points in front of a candidate are kept: another face of its part. */
    assert_int_equal(seeds_right_of_step(4.0, 0, 1, &n_gated), 10 * 15);
    assert_int_equal(n_gated, 15 * 15);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_grid_points_behind_the_candidate_are_not_seeded),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
