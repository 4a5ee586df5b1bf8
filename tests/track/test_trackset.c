#include "mv_test.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "synth.h"
#include "track/trackset.h"

#define W 240
#define H 180
#define FR 6

static void test_that_a_sequence_keeps_histories_depth_and_alive_flags(void **state)
{
    synth_texture t;
    synth_texture_init(&t, 21);
    uint8_t *img[FR];
    uint16_t *dep = malloc(sizeof(uint16_t) * W * H);
    for (int i = 0; i < W * H; i++)
        dep[i] = (uint16_t)(i % 7 == 0 ? 0 : 1000);
    for (int f = 0; f < FR; f++) {
        img[f] = malloc(W * H);
        synth_render(&t, img[f], W, H, 1.5 * f, -0.5 * f, 0, 1, 0);
    }
    pyr_params pp = pyr_params_default();
    pp.max_width = W;
    pp.max_height = H;
    pyr py[2];
    lk_params lp = lk_params_default();
    lk_tracker lk;
    trackset ts;
    trackset_params tp = {.max_particles = 10, .max_frames = FR};
    assert_int_equal(pyr_init(&py[0], &pp) | pyr_init(&py[1], &pp) | lk_init(&lk, &lp, 10) | trackset_init(&ts, &tp), MV_OK);
    /* Four points in texture, one about to leave on the right: it moves
     * 1.5 px a frame from 236, so it is on the last column (239) in frame 2
     * and past it in frame 3; its position follows the texture inside the
     * image across the edge, and that ends its track as "left the image". */
    float u[5] = {60, 120, 100, 150, 236}, v[5] = {60, 90, 120, 50, 90};
    mv_image_u16 d = mv_image_u16_view(dep, W, H, W);
    unsigned long before = 0;
    for (int f = 0; f < FR; f++) {
        mv_image_u8 im = mv_image_u8_view(img[f], W, H, W);
        assert_int_equal(pyr_build(&py[f & 1], &im), MV_OK);
        if (f == 0) {
            assert_int_equal(trackset_add(&ts, 5, u, v, W, H, &d), MV_OK);
            before = alloc_count();
        } else {
            assert_int_equal(trackset_advance(&ts, &lk, &py[(f - 1) & 1], &py[f & 1], &d), MV_OK);
        }
    }
    assert_int_equal(alloc_count(), before);
    assert_int_equal(ts.frames, FR);
    assert_int_equal(ts.n_alive, 4);
    assert_false(ts.alive[4]);
    assert_int_equal(ts.status[4], LK_LOST_BORDER);
    /* lost in frame 2, on the last column (an estimate a hair past it is
     * out), or in frame 3; tracked while its window overhangs the edge */
    assert_in_range(ts.lost_frame[4], 2, 3);
    assert_near(trackset_u(&ts, 4)[1], u[4] + 1.5, 0.2); /* its window 7 columns out, then 8 */
    assert_near(trackset_v(&ts, 4)[1], v[4] - 0.5, 0.2);
    for (int i = 0; i < 4; i++) {
        assert_true(ts.alive[i]);
        for (int f = 0; f < FR; f++) {
            assert_near(trackset_u(&ts, i)[f], u[i] + 1.5 * f, 0.05);
            assert_near(trackset_v(&ts, i)[f], v[i] - 0.5 * f, 0.05);
            assert_near(trackset_depth_mm(&ts, i)[f], 1000, 1e-3); /* zero readings ignored */
        }
    }
    assert_int_equal(trackset_advance(&ts, &lk, &py[0], &py[1], &d), MV_ERR_STATE); /* history full */
    trackset_keep_last(&ts);
    assert_int_equal(ts.frames, 1);
    assert_near(trackset_u(&ts, 0)[0], u[0] + 1.5 * (FR - 1), 0.05);
    float bad = W + 3;
    assert_int_equal(trackset_add(&ts, 1, &bad, v, W, H, NULL), MV_ERR_ARG);
    for (int f = 0; f < FR; f++)
        free(img[f]);
    free(dep);
    pyr_destroy(&py[0]);
    pyr_destroy(&py[1]);
    lk_destroy(&lk);
    trackset_destroy(&ts);
    trackset_destroy(NULL);
}

static void test_that_depth_sampling_ignores_zero_readings(void **state)
{
    uint16_t px[4] = {0, 2000, 0, 0};
    mv_image_u16 d = mv_image_u16_view(px, 2, 2, 2);
    assert_near(trackset_sample_depth_mm(&d, 0.5f, 0.5f), 2000, 1e-3);
    px[1] = 0;
    assert_near(trackset_sample_depth_mm(&d, 0.5f, 0.5f), 0, 0);
    assert_near(trackset_sample_depth_mm(&d, 5.f, 0.5f), 0, 0);
}

/* A guess per particle: a step of 9 px seen with one pyramid level and a
 * 7 px window is out of LK's reach from zero, and within it from a guess
 * 1 px off; NULL guesses are trackset_advance to the bit. */
static void test_that_guesses_start_each_particle_near_its_motion(void **state)
{
    synth_texture t;
    synth_texture_init(&t, 5);
    uint8_t *img[2] = {malloc(W * H), malloc(W * H)};
    synth_render(&t, img[0], W, H, 0, 0, 0, 1, 0);
    synth_render(&t, img[1], W, H, 9, -3, 0, 1, 0);
    pyr_params pp = pyr_params_default();
    pp.max_width = W;
    pp.max_height = H;
    pyr py[2];
    lk_params lp = lk_params_default();
    lp.win_px = 7;
    lp.max_level = 0;
    lk_tracker lk;
    trackset ts[3];
    trackset_params tp = {.max_particles = 4, .max_frames = 2};
    assert_int_equal(pyr_init(&py[0], &pp) | pyr_init(&py[1], &pp) | lk_init(&lk, &lp, 4), MV_OK);
    for (int k = 0; k < 3; k++)
        assert_int_equal(trackset_init(&ts[k], &tp), MV_OK);
    for (int f = 0; f < 2; f++) {
        mv_image_u8 im = mv_image_u8_view(img[f], W, H, W);
        assert_int_equal(pyr_build(&py[f], &im), MV_OK);
    }
    float u[4] = {60, 120, 100, 150}, v[4] = {60, 90, 120, 50};
    float du[4] = {8.5f, 9.6f, 8.8f, 9.3f}, dv[4] = {-2.4f, -3.5f, -3.0f, -2.6f};
    for (int k = 0; k < 3; k++)
        assert_int_equal(trackset_add(&ts[k], 4, u, v, W, H, NULL), MV_OK);
    assert_int_equal(trackset_advance_guess(&ts[0], &lk, &py[0], &py[1], NULL, du, NULL), MV_ERR_ARG);
    unsigned long before = alloc_count();
    assert_int_equal(trackset_advance(&ts[0], &lk, &py[0], &py[1], NULL), MV_OK);
    assert_int_equal(trackset_advance_guess(&ts[1], &lk, &py[0], &py[1], NULL, NULL, NULL), MV_OK);
    assert_int_equal(trackset_advance_guess(&ts[2], &lk, &py[0], &py[1], NULL, du, dv), MV_OK);
    assert_int_equal(alloc_count(), before);
    int far = 0;
    for (int i = 0; i < 4; i++) {
        /* no guess: the same, bit for bit; some lost or short of the motion */
        assert_int_equal(ts[0].alive[i], ts[1].alive[i]);
        assert_memory_equal(&trackset_u(&ts[0], i)[1], &trackset_u(&ts[1], i)[1], sizeof(float));
        assert_memory_equal(&trackset_v(&ts[0], i)[1], &trackset_v(&ts[1], i)[1], sizeof(float));
        far += !ts[0].alive[i] || fabsf(trackset_u(&ts[0], i)[1] - (u[i] + 9)) > 1;
        /* the guess: on the motion */
        assert_true(ts[2].alive[i]);
        assert_near(trackset_u(&ts[2], i)[1], u[i] + 9, 0.1);
        assert_near(trackset_v(&ts[2], i)[1], v[i] - 3, 0.1);
    }
    assert_true(far >= 1); /* 3 of the 4 are found anyway on this smooth texture */
    for (int k = 0; k < 3; k++)
        trackset_destroy(&ts[k]);
    pyr_destroy(&py[0]);
    pyr_destroy(&py[1]);
    lk_destroy(&lk);
    free(img[0]);
    free(img[1]);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_that_a_sequence_keeps_histories_depth_and_alive_flags),
        cmocka_unit_test(test_that_depth_sampling_ignores_zero_readings),
        cmocka_unit_test(test_that_guesses_start_each_particle_near_its_motion),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
