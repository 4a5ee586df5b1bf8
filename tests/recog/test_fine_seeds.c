/* The fine stage's grids (recog/fine.c): the points seeded on the static
 * scene behind their candidate are flagged, to rank after the others
 * (recog_params.fine_behind_noise), and a run ranks them so.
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
    recog_params p = syn_recog_params();
    p.tip_extend = 0;
    p.fine_behind_noise = behind;
    return p;
}

/* The left half at 800 mm, the right half 200 mm behind it; a candidate on
 * either side of the step, 4-5 px from it. With `background` the static
 * scene's depth is built from the frames (recog/background.h): one frame,
 * or with `uncovered` a second whose right half shows 1100 mm, so that
 * frame 0's right half is a part before the static scene. Returns how
 * many seeds right of the step are flagged as behind; *n_out the seeds. */
static int flagged_right(double behind, double noise_mm, int far_candidate, int background, int uncovered,
                         int *n_out)
{
    recog *r = NULL;
    recog_params p = params(behind);
    p.candidate_sep_px = 0;
    assert_int_equal(recog_init(&p, &r), MV_OK);
    for (int f = 0; f < 1 + uncovered; f++) {
        for (int y = 0; y < SYN_H; y++)
            for (int x = 0; x < SYN_W; x++) {
                grey[y * SYN_W + x] = (uint8_t)((x * 7 + y * 13) % 200);
                depth[y * SYN_W + x] = x < 80 ? 800 : f == 0 ? 1000 : 1100;
            }
        if (f > 0) {
            const double a[SYN_DOF] = {0.1, 0, 0};
            assert_int_equal(recog_add_action(r, a, SYN_DOF), MV_OK);
        }
        assert_int_equal(recog_add_frame(r, grey, depth, SYN_W, SYN_H, 0.2 * f), MV_OK);
    }
    r->seed_noise_mm = noise_mm;
    if (background) {
        bg_build(&r->bg, &r->frames);
        r->bg_active = 1;
        r->bg_tol_mm = 0;
    }
    recog_particle c = {.u0_px = far_candidate ? 84 : 75, .v0_px = 60, .depth0_mm = far_candidate ? 1000 : 800,
                        .track = 0, .stage = 1};
    const int n = recog_fine_seeds(r, &c, 1);
    int right = 0;
    for (int i = 0; i < n; i++)
        right += r->seed_u[i] >= 79.5 && r->fine_behind[i];
    recog_destroy(r);
    *n_out = n;
    return right;
}

static void test_grid_points_behind_the_candidate_are_flagged(void **state)
{
    (void)state;
    int n;
    /* A 15 x 15 grid at 2 px from u = 75 reaches u = 89: 5 of its columns
     * are on the far side, the static scene (one frame: nothing was ever
     * behind it). Every point is seeded either way. */
    assert_int_equal(flagged_right(0, 0, 0, 1, 0, &n), 0);
    assert_int_equal(n, 15 * 15);
    assert_int_equal(flagged_right(4.0, 0, 0, 1, 0, &n), 5 * 15);
    assert_int_equal(n, 15 * 15);
    /* The tolerance grows with the measured noise: 20 mm + 4 x 50 mm takes
     * in a 200 mm step. */
    assert_int_equal(flagged_right(4.0, 50.0, 0, 1, 0, &n), 0);
    /* Points in front of a candidate are kept: another face of its part. */
    assert_int_equal(flagged_right(4.0, 0, 1, 1, 0, &n), 0);
    /* Without the static scene's depth (bg_margin 0) nothing is flagged. */
    assert_int_equal(flagged_right(4.0, 0, 0, 0, 0, &n), 0);
}

static void test_a_receding_part_is_not_the_scene_behind(void **state)
{
    (void)state;
    int n;
    assert_int_equal(flagged_right(4.0, 0, 0, 1, 0, &n), 5 * 15);
    /* The far side moved and showed the scene 100 mm behind it: it is a
     * part (a pencil receding from the camera), not the scene. */
    assert_int_equal(flagged_right(4.0, 0, 0, 1, 1, &n), 0);
}

/* A run ranks the flagged fine particles after every other (stage.c), and
 * the top K are none of them. */
static void test_a_run_ranks_them_last(void **state)
{
    (void)state;
    recog *r = NULL;
    recog_params p = params(4.0);
    assert_int_equal(recog_init(&p, &r), MV_OK);
    syn_scene s;
    syn_init(&s, 5);
    double a[SYN_DOF];
    syn_render(&s, grey, depth);
    assert_int_equal(recog_add_frame(r, grey, depth, SYN_W, SYN_H, 0.0), MV_OK);
    for (int t = 0; t < s.ep.steps; t++) {
        explore_action(&s.ep, t, SYN_DOF, a);
        assert_int_equal(recog_add_action(r, a, SYN_DOF), MV_OK);
        syn_step(&s, a);
        syn_render(&s, grey, depth);
        assert_int_equal(recog_add_frame(r, grey, depth, SYN_W, SYN_H, 0.2 * (t + 1)), MV_OK);
    }
    recog_result res;
    assert_int_equal(recog_run(r, &res), MV_OK);
    /* The demoted (flagged, or on the background by their tracks) are the
     * last bg_rejected[1]. */
    int flagged = 0;
    const int first_demoted = res.particles_fine - res.bg_rejected[1];
    for (int i = 0; i < res.particles_fine; i++)
        if (r->fine_behind[res.fine[i].track]) {
            flagged++;
            assert_true(i >= first_demoted);
        }
    assert_true(flagged > 0);
    for (int i = 0; i < res.top_n; i++)
        if (res.top[i].stage == 2)
            assert_int_equal(r->fine_behind[res.top[i].track], 0);
    recog_destroy(r);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_grid_points_behind_the_candidate_are_flagged),
        cmocka_unit_test(test_a_receding_part_is_not_the_scene_behind),
        cmocka_unit_test(test_a_run_ranks_them_last),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
