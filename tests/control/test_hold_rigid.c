/* The tip held rigidly with the live points (ctl_live_hold_tip,
 * CTL_LIVE_HOLD_RIGID; docs/results/real-cell.md, "C following and imitation"): a textured bar
 * (depth 800 mm on a 1000 mm table) turns about a point near its base, where
 * the live points are; the tip is seeded at the bar's far end. Held in the
 * image, S* stays where the tip was while the tip swings away; held rigidly
 * it turns with the points and stays on the tip. A set that loses points
 * below three takes its anchor again without a jump; a turn too large for
 * one frame is refused; and tracking while held allocates nothing. */
#include "mv_test.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "../recog/synth_scene.h"
#include "alloc_count.h"
#include "control/ctl_live.h"
#include "control/ctl_tip.h" /* CTL_TIP_HISTORY */

#define W SYN_W
#define H SYN_H
/* The bar: from its pivot (50, 60) along +u, BAR_L long, BAR_HW each side
 * (wider than the tracker's window around the points, whose coarse levels
 * are not depth-gated: the table's edge would hold them back). */
#define PIV_U 50.0
#define PIV_V 60.0
#define BAR_L 50.0
#define BAR_HW 16.0

static uint8_t grey[W * H], bg[W * H], tex[W * H];
static uint16_t depth[W * H];

/* The bar turned by th (rad) about the pivot: texture sampled in the bar's
 * own frame (bilinear), the table's texture around it, slid down by
 * table_dv px (0 but in the test of points that are not one body). */
static int table_dv;
static void render(double th)
{
    const double c = cos(th), s = sin(th);
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            const double dx = x - PIV_U, dy = y - PIV_V;
            const double bu = c * dx + s * dy, bv = -s * dx + c * dy; /* in the bar's frame */
            const int i = y * W + x;
            if (bu >= -10 && bu <= BAR_L && fabs(bv) <= BAR_HW) {
                const double tu = bu + 20, tv = bv + 20;
                const int iu = (int)tu, iv = (int)tv;
                const double fu = tu - iu, fv = tv - iv;
                const double g = (1 - fu) * (1 - fv) * tex[iv * W + iu] + fu * (1 - fv) * tex[iv * W + iu + 1] +
                                 (1 - fu) * fv * tex[(iv + 1) * W + iu] + fu * fv * tex[(iv + 1) * W + iu + 1];
                grey[i] = (uint8_t)(g + 0.5);
                depth[i] = 800;
            } else {
                const int ys = y - table_dv < 0 ? 0 : y - table_dv;
                grey[i] = bg[ys * W + x];
                depth[i] = 1000;
            }
        }
}

/* ctl_live_params.held_walk for the sets seeded below (0 but in the held
 * walk's test). */
static int g_held_walk;

/* A live set with re-acquisition off, seeded on a 3 x 3 grid (8 px apart:
 * the tip within RIGID_HOLD_MAX_GAIN of their spread) near the pivot
 * with the tip direction +u: the tip found at the bar's far end. */
static ctl_live *seeded(float *pu, float *pv)
{
    mv_rng r;
    mv_rng_seed(&r, 3);
    syn_texture(&r, bg, W, H);
    for (int i = 0; i < W * H; i++)
        bg[i] = (uint8_t)(bg[i] * 2 / 3 + 20);
    syn_texture(&r, tex, W, H);
    render(0.0);
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++) {
            pu[3 * a + b] = (float)(PIV_U + 2.0 + 8.0 * b);
            pv[3 * a + b] = (float)(PIV_V - 8.0 + 8.0 * a);
        }
    /* recognition's depth gate keeps the windows off the table */
    recog_params rp = {.lk = lk_params_default()};
    rp.lk.depth_gate_mm = 20;
    ctl_live_params p = {.lk = ctl_live_lk(&rp), .tip = tip_params_default(), .held_walk = g_held_walk};
    ctl_live *lm = NULL;
    assert_int_equal(ctl_live_create(&p, W, H, &lm), MV_OK);
    const double dir[2] = {1.0, 0.0};
    assert_int_equal(ctl_live_seed(lm, grey, depth, pu, pv, 9, dir), MV_OK);
    return lm;
}

/* Turns the bar to th_end in steps of 1 degree with the hold given, and
 * returns S*'s distance from where the seed's tip has turned to. */
static double turn(int hold, double th_end, double *S_out)
{
    float pu[9], pv[9];
    ctl_live *lm = seeded(pu, pv);
    double S0[3], S[3];
    int n;
    ctl_live_get(lm, S0, &n);
    assert_int_equal(n, 9);
    assert_true(S0[0] > PIV_U + BAR_L - 6.0); /* the tip: the bar's far end */
    ctl_live_hold_tip(lm, hold);
    const unsigned long before = alloc_count();
    const int steps = (int)lrint(th_end / (M_PI / 180.0));
    for (int k = 1; k <= steps; k++) {
        render(k * M_PI / 180.0);
        assert_int_equal(ctl_live_track(lm, grey, depth), MV_OK);
    }
    assert_int_equal(alloc_count(), before);
    ctl_live_get(lm, S, &n);
    const double c = cos(th_end), s = sin(th_end), du = S0[0] - PIV_U, dv = S0[1] - PIV_V;
    const double tu = PIV_U + c * du - s * dv, tv = PIV_V + s * du + c * dv;
    if (S_out)
        memcpy(S_out, S, sizeof S);
    ctl_live_destroy(lm);
    return hypot(S[0] - tu, S[1] - tv);
}

static void test_that_a_rigid_hold_turns_the_tip_with_the_points(void **state)
{
    const double th = 10.0 * M_PI / 180.0;
    const double off_image = turn(CTL_LIVE_HOLD_IMAGE, th, NULL);
    const double off_rigid = turn(CTL_LIVE_HOLD_RIGID, th, NULL);
    printf("after a 10 deg turn, S* from the turned tip: %.2f px held in the image, %.2f px held rigidly\n",
           off_image, off_rigid);
    assert_true(off_image > 5.0); /* ~ 0.17 x the tip's 45-50 px from the points */
    assert_true(off_rigid < 2.0);
}

/* A seed in the middle of a drawing (self-recognition again) ends the hold
 * itself, but ctl_task must still see that one was asked for, to take it up
 * again; ending the drawing ends that too. */
static void test_that_the_hold_asked_for_outlives_a_seed_but_not_its_end(void **state)
{
    float pu[9], pv[9];
    ctl_live *lm = seeded(pu, pv);
    assert_int_equal(ctl_live_hold_asked(lm), CTL_LIVE_HOLD_OFF);
    ctl_live_hold_tip(lm, CTL_LIVE_HOLD_BODY_SHIFT);
    assert_int_equal(ctl_live_hold_asked(lm), CTL_LIVE_HOLD_BODY_SHIFT);
    const double dir[2] = {1.0, 0.0};
    assert_int_equal(ctl_live_seed(lm, grey, depth, pu, pv, 9, dir), MV_OK);
    assert_int_equal(ctl_live_hold_asked(lm), CTL_LIVE_HOLD_BODY_SHIFT);
    ctl_live_hold_tip(lm, CTL_LIVE_HOLD_OFF);
    assert_int_equal(ctl_live_hold_asked(lm), CTL_LIVE_HOLD_OFF);
    assert_int_equal(ctl_live_hold_asked(NULL), CTL_LIVE_HOLD_OFF);
    ctl_live_destroy(lm);
}

static void test_that_a_rigid_hold_takes_its_anchor_again_without_a_jump(void **state)
{
    float pu[9], pv[9];
    ctl_live *lm = seeded(pu, pv);
    ctl_live_hold_tip(lm, CTL_LIVE_HOLD_RIGID);
    render(1.0 * M_PI / 180.0);
    assert_int_equal(ctl_live_track(lm, grey, depth), MV_OK);
    double S1[3], S2[3];
    int n;
    ctl_live_get(lm, S1, &n);
    for (int i = 0; i < 7; i++) /* 2 of the 9 left: below the anchor's 3 */
        ctl_live_lose_point(lm, i);
    assert_int_equal(ctl_live_track(lm, grey, depth), MV_OK); /* the same frame again: no motion */
    ctl_live_get(lm, S2, &n);
    assert_int_equal(n, 2);
    assert_near(S2[0], S1[0], 0.3);
    assert_near(S2[1], S1[1], 0.3);
    ctl_live_destroy(lm);
}

/* A turn of 8 degrees in one frame moves the rigid offset by ~6 px, more
 * than a drawing's step can turn the part: taken as points that slid, the
 * offset stays as it was (S* where the image hold puts it). */
/* S* less the tracked points' mean. */
static void s_less_mean(const ctl_live *lm, double d[2])
{
    double S[3];
    float u[9], v[9];
    ctl_live_get(lm, S, NULL);
    const int n = ctl_live_points(lm, u, v, 9, NULL);
    d[0] = S[0];
    d[1] = S[1];
    for (int i = 0; i < n; i++) {
        d[0] -= u[i] / n;
        d[1] -= v[i] / n;
    }
}

static void test_that_a_rigid_hold_turns_nothing_seen_by_points_too_close_together(void **state)
{
    float pu[9], pv[9];
    ctl_live *lm = seeded(pu, pv);
    /* the 3 points of the middle row (6.5 px rms from their mean): less
     * than a fifth of the tip's 36 px from them */
    for (int i = 0; i < 9; i++)
        if (i / 3 != 1)
            ctl_live_lose_point(lm, i);
    render(0.0);
    assert_int_equal(ctl_live_track(lm, grey, depth), MV_OK);
    double d0[2], d[2];
    s_less_mean(lm, d0);
    ctl_live_hold_tip(lm, CTL_LIVE_HOLD_RIGID);
    for (int k = 1; k <= 5; k++) {
        render(k * M_PI / 180.0);
        assert_int_equal(ctl_live_track(lm, grey, depth), MV_OK);
    }
    s_less_mean(lm, d);
    printf("3 points in a row, 5 deg: S* less their mean %.2f, %.2f at pen down, %.2f, %.2f now\n", d0[0], d0[1],
           d[0], d[1]);
    /* held as in the image: S* keeps its place from the points' mean */
    assert_near(d[0], d0[0], 1e-6);
    assert_near(d[1], d0[1], 1e-6);
    ctl_live_destroy(lm);
}

static void test_that_a_rigid_hold_refuses_a_turn_too_large_for_one_frame(void **state)
{
    float pu[9], pv[9];
    double S_img[3], S_rig[3];
    for (int hold = CTL_LIVE_HOLD_IMAGE; hold <= CTL_LIVE_HOLD_RIGID; hold++) {
        ctl_live *lm = seeded(pu, pv);
        ctl_live_hold_tip(lm, hold);
        render(8.0 * M_PI / 180.0);
        assert_int_equal(ctl_live_track(lm, grey, depth), MV_OK);
        ctl_live_get(lm, hold == CTL_LIVE_HOLD_RIGID ? S_rig : S_img, NULL);
        ctl_live_destroy(lm);
    }
    printf("8 deg in one frame: S* %.2f, %.2f held rigidly, %.2f, %.2f in the image\n", S_rig[0], S_rig[1],
           S_img[0], S_img[1]);
    assert_near(S_rig[0], S_img[0], 1e-6);
    assert_near(S_rig[1], S_img[1], 1e-6);
}

/* A live set not yet seeded, on seeded()'s scene and textures (which a
 * seeded() run sets up), with the depth gate at 20 mm. */
static ctl_live *unseeded_on_scene(void)
{
    float u[9], v[9];
    ctl_live *lm = seeded(u, v); /* the scene and its textures */
    ctl_live_destroy(lm);
    recog_params rp = {.lk = lk_params_default()};
    rp.lk.depth_gate_mm = 20;
    ctl_live_params p = {.lk = ctl_live_lk(&rp), .tip = tip_params_default()};
    assert_int_equal(ctl_live_create(&p, W, H, &lm), MV_OK);
    return lm;
}

/* The scene of the two tests below at pen down: five points on the bar and
 * four on the table below it, seeded on the unturned frame. */
static ctl_live *seeded_on_bar_and_table(void)
{
    static const float pu[9] = {52, 60, 68, 56, 64, 52, 60, 68, 76};
    static const float pv[9] = {56, 56, 56, 64, 64, 88, 88, 88, 88};
    ctl_live *lm = unseeded_on_scene();
    const double dir[2] = {1.0, 0.0};
    table_dv = 0;
    render(0.0);
    assert_int_equal(ctl_live_seed(lm, grey, depth, pu, pv, 9, dir), MV_OK);
    return lm;
}

/* Five points on the turning bar and four on the table below it, which
 * slides down 1 px a frame: the nine fit one rigid motion worse and worse
 * (the larger group is not far enough from the fit to leave the others
 * out as outliers). Once the fit's residual is past a twentieth of the
 * points' spread (after about 4 frames here), the turn is no longer taken
 * from them: S* keeps its place from the points' mean, as in the image
 * hold, while the bar turns on. */
static void test_that_a_rigid_hold_stops_turning_when_the_points_are_not_one_body(void **state)
{
    ctl_live *lm = seeded_on_bar_and_table();
    ctl_live_hold_tip(lm, CTL_LIVE_HOLD_RIGID);
    double d0[2], d2[2], d8[2], d12[2];
    s_less_mean(lm, d0);
    const unsigned long before = alloc_count();
    for (int k = 1; k <= 12; k++) {
        table_dv = k;
        render(k * M_PI / 180.0);
        assert_int_equal(ctl_live_track(lm, grey, depth), MV_OK);
        if (k == 2)
            s_less_mean(lm, d2);
        if (k == 8)
            s_less_mean(lm, d8);
    }
    assert_int_equal(alloc_count(), before);
    s_less_mean(lm, d12);
    int n;
    ctl_live_get(lm, NULL, &n);
    assert_int_equal(n, 9); /* the table's points are still tracked */
    ctl_live_destroy(lm);
    table_dv = 0;
    printf("bar turning, table sliding: S* less the points' mean %.3f, %.3f at pen down, %.3f, %.3f after 2 "
           "frames, %.3f, %.3f after 8, %.3f, %.3f after 12\n",
           d0[0], d0[1], d2[0], d2[1], d8[0], d8[1], d12[0], d12[1]);
    /* while the nine still fit, the turn is taken */
    assert_true(hypot(d2[0] - d0[0], d2[1] - d0[1]) > 0.2);
    /* then no more */
    assert_near(d12[0], d8[0], 1e-6);
    assert_near(d12[1], d8[1], 1e-6);
}

/* The body hold (CTL_LIVE_HOLD_BODY) on the same turn: S* turns with the
 * points, as the rigid hold's. */
static void test_that_a_body_hold_turns_the_tip_with_the_points(void **state)
{
    const double th = 10.0 * M_PI / 180.0;
    const double off_body = turn(CTL_LIVE_HOLD_BODY, th, NULL);
    printf("after a 10 deg turn, S* from the turned tip: %.2f px held as one body\n", off_body);
    assert_true(off_body < 2.0);
}

/* The scene of the test above (five points on the turning bar, four on the
 * table sliding down 1 px a frame), held as one body: the table's points
 * drift off the bar's motion since pen down and are left out of the fit
 * once they are RIGID_K times the median residual (and RIGID_MIN_PX) off
 * it (they stay tracked), and S* stays on the turned tip, where the rigid
 * hold (which stops turning) and the image hold leave it behind. */
static double slide_run(int hold, int *n_left)
{
    ctl_live *lm = seeded_on_bar_and_table();
    double S0[3], S[3];
    ctl_live_get(lm, S0, NULL);
    ctl_live_hold_tip(lm, hold);
    const int steps = 12;
    const unsigned long before = alloc_count();
    for (int k = 1; k <= steps; k++) {
        table_dv = k;
        render(k * M_PI / 180.0);
        assert_int_equal(ctl_live_track(lm, grey, depth), MV_OK);
    }
    assert_int_equal(alloc_count(), before);
    ctl_live_get(lm, S, n_left);
    ctl_live_destroy(lm);
    table_dv = 0;
    const double th = steps * M_PI / 180.0, c = cos(th), s = sin(th), du = S0[0] - PIV_U, dv = S0[1] - PIV_V;
    return hypot(S[0] - (PIV_U + c * du - s * dv), S[1] - (PIV_V + s * du + c * dv));
}

static void test_that_a_body_hold_leaves_out_the_points_that_slide_off_the_part(void **state)
{
    int n_body, n_rigid, n_image, n_shift;
    const double e_body = slide_run(CTL_LIVE_HOLD_BODY, &n_body);
    const double e_shift = slide_run(CTL_LIVE_HOLD_BODY_SHIFT, &n_shift);
    const double e_rigid = slide_run(CTL_LIVE_HOLD_RIGID, &n_rigid);
    const double e_image = slide_run(CTL_LIVE_HOLD_IMAGE, &n_image);
    printf("bar turning 12 deg, table sliding: S* from the turned tip %.2f px held as one body (%d points left), "
           "%.2f px rigidly (%d), %.2f px in the image (%d)\n", e_body, n_body, e_rigid, n_rigid, e_image, n_image);
    assert_int_equal(n_body, 9); /* left out of the fit, not out of the set */
    assert_true(e_body < 2.5);
    assert_true(e_rigid > 2 * e_body);
    assert_true(e_image > 2 * e_body);
    /* the shift alone follows the bar's points, not its turn: 12 deg at the
     * tip's ~36 px from them is ~7.5 px (the image hold's mean is pulled
     * down by the table, which happens to go the turn's way) */
    printf("the shift alone: %.2f px (%d points left)\n", e_shift, n_shift);
    assert_int_equal(n_shift, 9);
    assert_true(e_shift > 6.0 && e_shift < 9.0);
}

/* The body hold takes its anchor again when one frame's fit moves S* more
 * than a drawing's step turns the part (an 8 deg jump, as above). After
 * `jumps` such frames (8 deg there and back) the bar turns 10 deg in steps
 * of 1; returns S* less the points' mean, before and after the turn. */
static void jumps_then_turn(int hold, int jumps, double d_before[2], double d_after[2])
{
    float pu[9], pv[9];
    ctl_live *lm = seeded(pu, pv);
    ctl_live_hold_tip(lm, hold);
    double th = 0.0;
    for (int j = 0; j < jumps; j++) {
        th = th > 0 ? 0.0 : 8.0 * M_PI / 180.0;
        render(th);
        assert_int_equal(ctl_live_track(lm, grey, depth), MV_OK);
    }
    s_less_mean(lm, d_before);
    for (int k = 1; k <= 10; k++) {
        render(th + k * M_PI / 180.0);
        assert_int_equal(ctl_live_track(lm, grey, depth), MV_OK);
    }
    s_less_mean(lm, d_after);
    int n;
    ctl_live_get(lm, NULL, &n);
    assert_int_equal(n, 9);
    ctl_live_destroy(lm);
}

/* A set anchored again and again is not one body: after three restarts
 * (BODY_TURN_MAX_RESTARTS) the body hold holds the shift alone, as
 * CTL_LIVE_HOLD_BODY_SHIFT does, so a turn after them moves S* with the
 * points' mean only; after two it still turns S* with the points. */
static void test_that_a_body_hold_gives_up_the_turn_after_three_restarts(void **state)
{
    double b2[2], a2[2], b3[2], a3[2], bs[2], as[2];
    jumps_then_turn(CTL_LIVE_HOLD_BODY, 2, b2, a2);
    jumps_then_turn(CTL_LIVE_HOLD_BODY, 3, b3, a3);
    jumps_then_turn(CTL_LIVE_HOLD_BODY_SHIFT, 3, bs, as);
    const double turned2 = hypot(a2[0] - b2[0], a2[1] - b2[1]), turned3 = hypot(a3[0] - b3[0], a3[1] - b3[1]);
    printf("10 deg after 2 restarts: S* less the points' mean moved %.2f px; after 3: %.2f px (the shift alone: "
           "%.2f px)\n", turned2, turned3, hypot(as[0] - bs[0], as[1] - bs[1]));
    assert_true(turned2 > 4.0); /* ~ 0.17 x the tip's ~36 px from the points' mean */
    assert_true(turned3 < 0.5);
    assert_near(a3[0], as[0], 1e-6);
    assert_near(a3[1], as[1], 1e-6);
}

/* Nine points on the bar's far part, the tip within a tracker window (21
 * px) of their centroid: the body hold takes no turn there
 * (BODY_TURN_NEAR_WINDOWS) and holds the shift alone, to the bit. */
static void near_run(int hold, double S[3], double *dist)
{
    static const float pu[9] = {80, 86, 92, 80, 86, 92, 80, 86, 92};
    static const float pv[9] = {54, 54, 54, 60, 60, 60, 66, 66, 66};
    ctl_live *lm = unseeded_on_scene();
    const double dir[2] = {1.0, 0.0};
    render(0.0);
    assert_int_equal(ctl_live_seed(lm, grey, depth, pu, pv, 9, dir), MV_OK);
    double S0[3];
    ctl_live_get(lm, S0, NULL);
    *dist = hypot(S0[0] - 86.0, S0[1] - 60.0);
    ctl_live_hold_tip(lm, hold);
    for (int k = 1; k <= 10; k++) {
        render(k * M_PI / 180.0);
        assert_int_equal(ctl_live_track(lm, grey, depth), MV_OK);
    }
    int n;
    ctl_live_get(lm, S, &n);
    assert_int_equal(n, 9);
    ctl_live_destroy(lm);
}

static void test_that_a_body_hold_takes_no_turn_with_the_tip_among_its_points(void **state)
{
    double Sb[3], Ss[3], dist;
    near_run(CTL_LIVE_HOLD_BODY_SHIFT, Ss, &dist);
    near_run(CTL_LIVE_HOLD_BODY, Sb, &dist);
    printf("tip %.1f px from the points' centroid, 10 deg: S* %.3f, %.3f held as one body, %.3f, %.3f by the "
           "shift alone\n", dist, Sb[0], Sb[1], Ss[0], Ss[1]);
    assert_true(dist > 5.0 && dist < 21.0);
    assert_near(Sb[0], Ss[0], 1e-6);
    assert_near(Sb[1], Ss[1], 1e-6);
}

/* The held walk (ctl_live_params.held_walk, ctl_tip_place_held): the shift
 * alone (CTL_LIVE_HOLD_BODY_SHIFT) does not see the bar's 10 deg turn and
 * leaves S* behind the turned tip by what the turn moves the tip about the
 * points (~0.17 of its ~36 px). With the walks' correction (each walk ends
 * within the tip gate, a quarter of the seed's tip offset, of the corrected
 * tip) S* is back at the walk's tip at the bar's end once the bar has
 * stood still for the correction's history (its median is a few frames late
 * on a turn of 1 deg a frame). A turn the hold misses and points that slide move the held tip
 * the same way: off the part's end, which the walk finds on every frame.
 * Allocation-free, as the holds. Returns S*'s distance from the turned tip. */
static double turn_then_stand(int held_walk)
{
    float pu[9], pv[9];
    g_held_walk = held_walk;
    ctl_live *lm = seeded(pu, pv);
    g_held_walk = 0;
    double S0[3], S[3];
    ctl_live_get(lm, S0, NULL);
    ctl_live_hold_tip(lm, CTL_LIVE_HOLD_BODY_SHIFT);
    const unsigned long before = alloc_count();
    const int steps = 10;
    for (int k = 1; k <= steps + CTL_TIP_HISTORY; k++) {
        render((k < steps ? k : steps) * M_PI / 180.0);
        assert_int_equal(ctl_live_track(lm, grey, depth), MV_OK);
    }
    assert_int_equal(alloc_count(), before);
    int n;
    ctl_live_get(lm, S, &n);
    assert_int_equal(n, 9);
    ctl_live_destroy(lm);
    const double th = steps * M_PI / 180.0, c = cos(th), s = sin(th), du = S0[0] - PIV_U, dv = S0[1] - PIV_V;
    return hypot(S[0] - (PIV_U + c * du - s * dv), S[1] - (PIV_V + s * du + c * dv));
}

static void test_that_a_held_walk_keeps_the_held_tip_on_the_part_s_end(void **state)
{
    const double e_shift = turn_then_stand(0), e_walk = turn_then_stand(1);
    printf("a 10 deg turn, then still: S* from the turned tip %.2f px by the shift alone, %.2f px with the held "
           "walk\n", e_shift, e_walk);
    assert_true(e_shift > 4.0);
    /* the walk's tip is the band at the bar's extreme along the offset: on
     * a bar 32 px wide turned 10 deg that band is nearer one corner than the
     * axis's end (~2.7 px here) */
    assert_true(e_walk < 0.5 * e_shift);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_that_a_rigid_hold_turns_the_tip_with_the_points),
        cmocka_unit_test(test_that_a_rigid_hold_takes_its_anchor_again_without_a_jump),
        cmocka_unit_test(test_that_the_hold_asked_for_outlives_a_seed_but_not_its_end),
        cmocka_unit_test(test_that_a_rigid_hold_refuses_a_turn_too_large_for_one_frame),
        cmocka_unit_test(test_that_a_rigid_hold_turns_nothing_seen_by_points_too_close_together),
        cmocka_unit_test(test_that_a_rigid_hold_stops_turning_when_the_points_are_not_one_body),
        cmocka_unit_test(test_that_a_body_hold_turns_the_tip_with_the_points),
        cmocka_unit_test(test_that_a_body_hold_leaves_out_the_points_that_slide_off_the_part),
        cmocka_unit_test(test_that_a_body_hold_gives_up_the_turn_after_three_restarts),
        cmocka_unit_test(test_that_a_body_hold_takes_no_turn_with_the_tip_among_its_points),
        cmocka_unit_test(test_that_a_held_walk_keeps_the_held_tip_on_the_part_s_end),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
