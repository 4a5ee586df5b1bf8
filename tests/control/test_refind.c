/* The live set's second search (ctl_live_params.refind, control/ctl_live_refind.c)
 * and the tip gate giving way to agreeing walks (control/ctl_tip.c), on a
 * thin textured bar (a pencil's shaft, 5 px wide) at 700 mm over a textured
 * table at 1000 mm. A shift of the bar by 14 px in one frame, searched with
 * no guess, sends the full pyramid to the table (the bar is a blurred pixel
 * on its coarse levels): the points read the table's depth and are dropped.
 * The second search, started at the motion the servo expects, finds them on
 * the bar. Most of the bar gone at once (a tool taken off) loses the whole
 * set. The tip gate's depth (ctl_tip.gate_mm), the anchor's bias, and the
 * held tip's walks (ctl_tip_place_held). */
#include "mv_test.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "common/mv_rng.h"
#include "control/ctl_live.h"
#include "control/ctl_tip.h"
#include "../recog/synth_scene.h" /* syn_texture */

#define W 160
#define H 120
#define BAR_W 5
#define BAR_LEN 60
#define BAR_V0 30 /* the bar's top row */
#define N_PTS 8

static uint8_t table[W * H], bar_tex[BAR_W * BAR_LEN];
static uint8_t grey[W * H];
static uint16_t depth[W * H];

static void init_scene(void)
{
    mv_rng r;
    mv_rng_seed(&r, 11);
    syn_texture(&r, table, W, H);
    syn_texture(&r, bar_tex, BAR_W, BAR_LEN);
}

/* The bar's first `rows` rows with its left column at u0 (bar_u0 < 0: no bar). */
static void render_rows(int bar_u0, int rows)
{
    memcpy(grey, table, sizeof grey);
    for (int i = 0; i < W * H; i++)
        depth[i] = 1000;
    if (bar_u0 < 0)
        return;
    for (int y = 0; y < rows; y++)
        for (int x = 0; x < BAR_W; x++) {
            grey[(BAR_V0 + y) * W + bar_u0 + x] = bar_tex[y * BAR_W + x];
            depth[(BAR_V0 + y) * W + bar_u0 + x] = 700;
        }
}

static void render(int bar_u0) { render_rows(bar_u0, BAR_LEN); }

/* Seeded on the bar's axis at u0 = 40 (points 5 px apart down it), the next
 * frame with the bar at next_u0 (searched with no guess, as a probe's). */
static ctl_live *seeded_then_moved_rows(int refind, int next_u0, int rows, int expect)
{
    init_scene();
    render(40);
    float u[N_PTS], v[N_PTS];
    for (int i = 0; i < N_PTS; i++) {
        u[i] = 40.0f + BAR_W / 2;
        v[i] = (float)(BAR_V0 + 10 + 5 * i);
    }
    lk_params lk = lk_params_default();
    lk.depth_gate_mm = 20.0;
    ctl_live_params p = {.lk = lk, .tip = tip_params_default(), .refind = refind};
    ctl_live *lm = NULL;
    assert_int_equal(ctl_live_create(&p, W, H, &lm), MV_OK);
    assert_int_equal(ctl_live_seed(lm, grey, depth, u, v, N_PTS, NULL), MV_OK);
    render_rows(next_u0, rows);
    ctl_live_hint_motion(lm, CTL_LIVE_GUESS_NONE, 0, 0);
    if (expect)
        ctl_live_expect_motion(lm, next_u0 - 40, 0);
    assert_int_equal(ctl_live_track(lm, grey, depth), MV_OK);
    return lm;
}

static ctl_live *seeded_then_moved(int refind, int next_u0, int expect)
{
    return seeded_then_moved_rows(refind, next_u0, BAR_LEN, expect);
}

static void test_that_without_it_a_thin_bar_moved_far_is_lost(void **state)
{
    ctl_live *lm = seeded_then_moved(0, 54, 1);
    int n;
    ctl_live_get(lm, NULL, &n);
    printf("refind off: %d of %d points left\n", n, N_PTS);
    assert_true(n <= N_PTS / 2);
    assert_int_equal(ctl_live_refound(lm), 0);
    ctl_live_destroy(lm);
}

static void test_that_the_points_are_found_again_on_the_bar(void **state)
{
    ctl_live *lm = seeded_then_moved(1, 54, 1);
    int n;
    double S[3];
    ctl_live_get(lm, S, &n);
    printf("refind on: %d of %d points, %d found again, S* at %.2f, %.2f, %.1f mm\n", n, N_PTS,
           ctl_live_refound(lm), S[0], S[1], S[2]);
    assert_int_equal(n, N_PTS);
    assert_true(ctl_live_refound(lm) > 0);
    /* S* moved with the bar (14 px), and stays on it, not on the table */
    assert_near(S[0], 42.0 + 14.0, 0.5);
    assert_near(S[1], BAR_V0 + 10 + 17.5, 0.5);
    assert_near(S[2], 700.0, 1.0);
    ctl_live_destroy(lm);
}

/* Without any prediction but no motion (the first search's own), the
 * second search has nothing to start from and the points stay lost. */
static void test_that_it_needs_a_prediction(void **state)
{
    ctl_live *lm = seeded_then_moved(1, 54, 0);
    int n;
    ctl_live_get(lm, NULL, &n);
    assert_true(n < N_PTS);
    ctl_live_destroy(lm);
}

/* All but the bar's top (where points 0 and 1 sit) gone, as a tool taken
 * from the gripper: the first search keeps those two, nothing of the rest
 * is found on the table. Off, the two carry on; on, losing 6 of 8 in one
 * frame loses the whole set. */
static void test_that_losing_most_at_once_loses_the_whole_set(void **state)
{
    for (int refind = 0; refind <= 1; refind++) {
        ctl_live *lm = seeded_then_moved_rows(refind, 40, 18, 1);
        int n;
        ctl_live_get(lm, NULL, &n);
        printf("refind %d: %d points left\n", refind, n);
        assert_int_equal(n, refind ? 0 : 2);
        ctl_live_destroy(lm);
    }
}

static void test_that_searching_again_allocates_nothing(void **state)
{
    ctl_live *lm = seeded_then_moved(1, 54, 1);
    unsigned long before = alloc_count();
    for (int k = 1; k <= 40; k++) { /* back and forth by 14 px: every frame searched again */
        render(k % 2 ? 40 : 54);
        ctl_live_hint_motion(lm, CTL_LIVE_GUESS_NONE, 0, 0);
        ctl_live_expect_motion(lm, k % 2 ? -14 : 14, 0);
        assert_int_equal(ctl_live_track(lm, grey, depth), MV_OK);
    }
    assert_int_equal(alloc_count(), before);
    int n;
    ctl_live_get(lm, NULL, &n);
    assert_int_equal(n, N_PTS);
    ctl_live_destroy(lm);
}

/* ctl_tip_place_gated: the walk ends on the bar's end every frame, the
 * carried tip (pred) stays 20 px short of it. Five walks in a row that
 * agree with each other take over from the carried tip; before that the
 * carried one is used. */
static void test_that_the_tip_gate_gives_way_to_agreeing_walks(void **state)
{
    init_scene();
    render(40);
    tip_params tp = tip_params_default();
    ctl_tip t;
    assert_int_equal(ctl_tip_init(&t, &tp, W, H), MV_OK);
    float u[3] = {42, 42, 42}, v[3] = {BAR_V0 + 5, BAR_V0 + 8, BAR_V0 + 11};
    const double dir[2] = {0, 1};
    const double Sp[3] = {42, BAR_V0 + 8, 700};
    double S[3];
    mv_image_u16 dv = mv_image_u16_view(depth, W, H, W);
    ctl_tip_seed(&t, &dv, u, v, 3, dir, Sp, S);
    assert_true(t.on);
    const double tip_v = S[1];
    printf("tip at %.1f, %.1f\n", S[0], S[1]);
    assert_true(tip_v > BAR_V0 + BAR_LEN - 8); /* the band's mean, a few px in from the end */
    /* the carried tip says 20 px short of it, and the history holds it */
    const double pred[3] = {S[0], tip_v - 20, 700};
    for (int k = 0; k < CTL_TIP_HISTORY; k++)
        memcpy(t.hist[k], (double[3]){pred[0] - Sp[0], pred[1] - Sp[1], 0}, sizeof t.hist[k]);
    memcpy(t.offset, t.hist[0], sizeof t.offset);
    for (int k = 1; k < CTL_TIP_HISTORY; k++) {
        ctl_tip_place_gated(&t, &dv, u, v, 3, Sp, pred, 5.0, S);
        assert_near(S[1], tip_v - 20, 1e-9);
    }
    ctl_tip_place_gated(&t, &dv, u, v, 3, Sp, pred, 5.0, S);
    assert_near(S[1], tip_v, 1.0);
    assert_int_equal(t.recovered, 1);
    ctl_tip_destroy(&t);
}

/* The gate in depth (ctl_tip.gate_mm): a walk that ends where the carried
 * tip is in the image but at another depth (a hand before a held tool's
 * end, the table behind a thin one) is not taken, and five such walks that
 * agree with each other do not take over from the carried tip either. */
static void test_that_the_tip_gate_keeps_walks_at_another_depth_out(void **state)
{
    init_scene();
    render(40);
    tip_params tp = tip_params_default();
    ctl_tip t;
    assert_int_equal(ctl_tip_init(&t, &tp, W, H), MV_OK);
    t.gate_mm = 50.0;
    float u[3] = {42, 42, 42}, v[3] = {BAR_V0 + 5, BAR_V0 + 8, BAR_V0 + 11};
    const double dir[2] = {0, 1};
    const double Sp[3] = {42, BAR_V0 + 8, 700};
    double S[3], tip[3];
    mv_image_u16 dv = mv_image_u16_view(depth, W, H, W);
    ctl_tip_seed(&t, &dv, u, v, 3, dir, Sp, tip);
    assert_true(t.on);
    printf("walk ends at %.1f, %.1f, %.1f mm\n", tip[0], tip[1], tip[2]);
    /* where the walk ends in the image, 20 mm off in depth: taken */
    double pred[3] = {tip[0], tip[1], tip[2] + 20};
    ctl_tip_place_gated(&t, &dv, u, v, 3, Sp, pred, 5.0, S);
    assert_int_equal(t.rejected, 0);
    /* 80 mm off: the carried tip's depth, every frame, and no take-over */
    pred[2] = tip[2] + 80;
    for (int k = 0; k < 3 * CTL_TIP_HISTORY; k++) {
        ctl_tip_place_gated(&t, &dv, u, v, 3, Sp, pred, 5.0, S);
        if (k >= CTL_TIP_HISTORY / 2) /* the median has turned to the carried tip's */
            assert_near(S[2], pred[2], 1e-9);
    }
    assert_int_equal(t.rejected, 3 * CTL_TIP_HISTORY);
    assert_int_equal(t.recovered, 0);
    ctl_tip_destroy(&t);
}

/* ctl_tip_place_held: a held offset 3 px short of the bar's end (within
 * the 5 px gate) is walked back to it within half the history, where the
 * held offset alone (ctl_tip_place) stays short; one 20 px short (past the
 * gate) is kept however long the walks agree with each other: under a hold
 * no walk that left it takes over (ctl_tip_place_gated's would, above). */
static void test_that_a_held_tip_takes_the_walks_within_its_gate_only(void **state)
{
    init_scene();
    render(40);
    tip_params tp = tip_params_default();
    float u[3] = {42, 42, 42}, v[3] = {BAR_V0 + 5, BAR_V0 + 8, BAR_V0 + 11};
    const double dir[2] = {0, 1};
    const double Sp[3] = {42, BAR_V0 + 8, 700};
    mv_image_u16 dv = mv_image_u16_view(depth, W, H, W);
    for (int far = 0; far <= 1; far++) {
        ctl_tip t;
        assert_int_equal(ctl_tip_init(&t, &tp, W, H), MV_OK);
        double S[3];
        ctl_tip_seed(&t, &dv, u, v, 3, dir, Sp, S);
        assert_true(t.on);
        const double tip_v = S[1], short_px = far ? 20.0 : 3.0;
        t.offset[1] -= short_px; /* the hold's drift */
        for (int k = 0; k < CTL_TIP_HISTORY; k++)
            memcpy(t.hist[k], t.offset, sizeof t.offset);
        t.n_hist = CTL_TIP_HISTORY;
        t.held = 1;
        ctl_tip_place(&t, &dv, u, v, 3, Sp, S);
        assert_near(S[1], tip_v - short_px, 1e-9);
        for (int k = 0; k < 3 * CTL_TIP_HISTORY; k++) {
            ctl_tip_place_held(&t, &dv, u, v, 3, Sp, 5.0, S);
            if (!far && k >= CTL_TIP_HISTORY / 2)
                assert_near(S[1], tip_v, 1.0);
            if (far)
                assert_near(S[1], tip_v - short_px, 1e-9);
        }
        printf("held %.0f px short of the end: S* %.1f px from it after %d frames, %d walks taken, %d not\n", short_px,
               tip_v - S[1], 3 * CTL_TIP_HISTORY, t.held_walks, t.rejected);
        assert_int_equal(t.held_walks, far ? 0 : 3 * CTL_TIP_HISTORY);
        assert_int_equal(t.recovered, 0);
        ctl_tip_destroy(&t);
    }
}

/* ctl_tip_anchor: recognition's MRCP a few px and mm off the seed walk's
 * end is carried on as the walks' bias; one 100 mm off it in depth (the
 * walk ran onto another surface) starts S* there but gives no bias. */
static void test_that_an_anchor_at_another_depth_gives_no_bias(void **state)
{
    init_scene();
    render(40);
    tip_params tp = tip_params_default();
    float u[3] = {42, 42, 42}, v[3] = {BAR_V0 + 5, BAR_V0 + 8, BAR_V0 + 11};
    const double dir[2] = {0, 1};
    const double Sp[3] = {42, BAR_V0 + 8, 700};
    mv_image_u16 dv = mv_image_u16_view(depth, W, H, W);
    for (int far = 0; far <= 1; far++) {
        ctl_tip t;
        assert_int_equal(ctl_tip_init(&t, &tp, W, H), MV_OK);
        t.gate_mm = 50.0;
        double S[3];
        ctl_tip_seed(&t, &dv, u, v, 3, dir, Sp, S);
        assert_true(t.on);
        const double anchor[3] = {S[0] + 2, S[1] - 3, S[2] + (far ? 100 : 5)};
        ctl_tip_anchor(&t, anchor, Sp, S);
        for (int k = 0; k < 3; k++)
            assert_near(S[k], anchor[k], 1e-9);
        printf("anchor %d mm off: bias %.1f %.1f %.1f\n", far ? 100 : 5, t.bias[0], t.bias[1], t.bias[2]);
        assert_near(t.bias[0], far ? 0.0 : 2.0, 1e-9);
        assert_near(t.bias[1], far ? 0.0 : -3.0, 1e-9);
        assert_near(t.bias[2], far ? 0.0 : 5.0, 1e-9);
        ctl_tip_destroy(&t);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_that_without_it_a_thin_bar_moved_far_is_lost),
        cmocka_unit_test(test_that_the_points_are_found_again_on_the_bar),
        cmocka_unit_test(test_that_it_needs_a_prediction),
        cmocka_unit_test(test_that_losing_most_at_once_loses_the_whole_set),
        cmocka_unit_test(test_that_searching_again_allocates_nothing),
        cmocka_unit_test(test_that_the_tip_gate_gives_way_to_agreeing_walks),
        cmocka_unit_test(test_that_the_tip_gate_keeps_walks_at_another_depth_out),
        cmocka_unit_test(test_that_a_held_tip_takes_the_walks_within_its_gate_only),
        cmocka_unit_test(test_that_an_anchor_at_another_depth_gives_no_bias),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
