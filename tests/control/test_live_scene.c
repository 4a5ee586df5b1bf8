/* The live tip as recognition found it (ctl_live_set_scene,
 * ctl_live_anchor_next_seed, ctl_tip.c):
 *  - its depth is the part's axis (the side outline's depth), as
 *    recognition's MRCP's is, not its front: a rounded bar whose front is
 *    700 mm and whose sides are 710 mm gives a tip near 710;
 *  - a seed anchored on recognition's MRCP starts S* there, and the walks of
 *    later frames carry that point on with the part (the bar moved 3 px:
 *    S* moves 3 px, and keeps its difference from the plain walk's end);
 *  - the walk's band scales with the motion scale recognition measured: on
 *    a bar twice as wide and long, seen as if by a camera with twice the
 *    pixels, the tip lies at the same place along the bar in bar widths. */
#include "mv_test.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "control/ctl_live.h"
#include "../recog/synth_scene.h" /* syn_texture */

#define W 160 /* syn_texture's largest */
#define H 120
#define N_PTS 6

static uint8_t grey[W * H];
static uint16_t depth[W * H];

/* A textured bar s times the base size (6 px wide, 40 long) from (u0, 20)
 * down, rounded: its depth grows from 700 mm on its centre line by
 * 4 mm / s per px to the side (one surface at the walk's 6 mm step). */
static void render(int s, int u0)
{
    const int bw = 6 * s, len = 40 * s;
    static uint8_t bar[12 * 80];
    mv_rng r;
    mv_rng_seed(&r, 5);
    syn_texture(&r, grey, W, H);
    syn_texture(&r, bar, bw, len);
    for (int i = 0; i < W * H; i++)
        depth[i] = 1000;
    for (int y = 0; y < len && 20 + y < H; y++)
        for (int x = 0; x < bw; x++) {
            const int at = (20 + y) * W + u0 + x;
            grey[at] = bar[y * bw + x];
            depth[at] = (uint16_t)lround(700 + 4.0 / s * fabs(x - (bw - 1) / 2.0));
        }
}

static ctl_live *seeded(int s, int u0, const double *anchor, double S[3])
{
    render(s, u0);
    float u[N_PTS], v[N_PTS];
    for (int i = 0; i < N_PTS; i++) {
        u[i] = (float)(u0 + 3 * s);
        v[i] = (float)(20 + s * (4 + 3 * i));
    }
    ctl_live_params p = {.lk = lk_params_default(), .tip = tip_params_default()};
    ctl_live *lm = NULL;
    assert_int_equal(ctl_live_create(&p, W, H, &lm), MV_OK);
    recog_params rp = recog_params_default();
    static recog_result res; /* large */
    memset(&res, 0, sizeof res);
    res.motion_px = rp.tip_motion_ref_px * s;
    res.depth_noise_mm = 1.0;
    res.mrcp_source = RECOG_MRCP_TIP;
    ctl_live_set_scene(lm, &rp, &res);
    ctl_live_anchor_next_seed(lm, anchor);
    const double dir[2] = {0, 1};
    assert_int_equal(ctl_live_seed(lm, grey, depth, u, v, N_PTS, dir), MV_OK);
    int n;
    ctl_live_get(lm, S, &n);
    assert_int_equal(n, N_PTS);
    return lm;
}

static void test_that_the_tip_takes_the_axis_depth(void **state)
{
    double S[3];
    ctl_live_destroy(seeded(1, 40, NULL, S));
    printf("tip at %.1f, %.1f, %.1f mm (front 700, sides 710)\n", S[0], S[1], S[2]);
    assert_true(S[1] > 20 + 40 - 10);
    assert_true(S[2] > 708.0); /* the band's median would be 706 */
}

static void test_that_an_anchored_seed_is_carried_with_the_part(void **state)
{
    double plain[3], S[3], anchor[3];
    ctl_live_destroy(seeded(1, 40, NULL, plain));
    const double d[3] = {2.0, -6.0, 5.0}; /* recognition's tip, off the plain walk's end */
    for (int k = 0; k < 3; k++)
        anchor[k] = plain[k] + d[k];
    ctl_live *lm = seeded(1, 40, anchor, S);
    for (int k = 0; k < 3; k++)
        assert_near(S[k], anchor[k], 1e-9);
    render(1, 43); /* the bar 3 px to the right */
    for (int f = 0; f < 3; f++)
        assert_int_equal(ctl_live_track(lm, grey, depth), MV_OK);
    ctl_live_get(lm, S, NULL);
    printf("anchor %.1f %.1f %.1f, after the move %.1f %.1f %.1f\n", anchor[0], anchor[1], anchor[2], S[0], S[1],
           S[2]);
    assert_near(S[0], anchor[0] + 3.0, 1.0);
    assert_near(S[1], anchor[1], 1.0);
    assert_near(S[2], anchor[2], 2.0);
    ctl_live_destroy(lm);
}

static void test_that_the_band_scales_with_the_motion_scale(void **state)
{
    double S1[3], S2[3];
    ctl_live_destroy(seeded(1, 40, NULL, S1));
    ctl_live_destroy(seeded(2, 40, NULL, S2));
    const double end1 = 20 + 40 - 1, end2 = 20 + 80 - 1;
    printf("tip %.1f px from the end at scale 1, %.1f at scale 2\n", end1 - S1[1], end2 - S2[1]);
    assert_near((end2 - S2[1]) / 2.0, end1 - S1[1], 1.0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_that_the_tip_takes_the_axis_depth),
        cmocka_unit_test(test_that_an_anchored_seed_is_carried_with_the_part),
        cmocka_unit_test(test_that_the_band_scales_with_the_motion_scale),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
