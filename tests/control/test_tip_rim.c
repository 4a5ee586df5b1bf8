/* The live tip walks on past its disc's rim as recognition's walk does
 * (ctl_live_set_tip_rim, recog_params.tip_rim_grow): a bar whose end lies
 * farther from the points than the walk's radius, as the real pencil's
 * point lies 1.3-1.5 radii from the top K on the wrist (tuning seeds 2, 8,
 * 9). Without the rule the servo's tip stops on the rim, short of the end
 * recognition found; with it the tip is the bar's end. */
#include "mv_test.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "control/ctl_live.h"

#define W 160
#define H 120
#define BAR_U0 40
#define BAR_W 6
#define BAR_V0 10
#define BAR_LEN 90
#define N_PTS 6
#define RADIUS_PX 40.0 /* the walk's disc: the bar's end is ~1.6 radii from the points' mean */

#include "bar_scene.h"

static uint8_t grey[W * H];
static uint16_t depth[W * H];

/* S* of points seeded on the bar's top part, the tip walked down the bar
 * in a disc of RADIUS_PX, walking on past the rim or not; *walks: the
 * walks kept past the rim. */
static void tip_with_rim(int rim, double S[3], int *walks)
{
    bar_scene_render(grey, depth, 7, BAR_V0, BAR_LEN, 0, 0);
    float u[N_PTS], v[N_PTS];
    bar_scene_points(u, v, N_PTS, BAR_V0);
    ctl_live_params p = {.lk = lk_params_default(), .tip = tip_params_default()};
    p.tip.radius_px = RADIUS_PX;
    p.tip.min_radius_px = RADIUS_PX / 2;
    ctl_live *lm = NULL;
    assert_int_equal(ctl_live_create(&p, W, H, &lm), MV_OK);
    ctl_live_set_tip_rim(lm, rim);
    const double dir[2] = {0, 1};
    assert_int_equal(ctl_live_seed(lm, grey, depth, u, v, N_PTS, dir), MV_OK);
    int n;
    ctl_live_get(lm, S, &n);
    assert_int_equal(n, N_PTS);
    *walks = ctl_live_tip_rim_walks(lm);
    ctl_live_destroy(lm);
}

static void test_that_without_the_rule_the_tip_stops_at_the_rim(void **state)
{
    double S[3];
    int walks;
    tip_with_rim(0, S, &walks);
    printf("rim off: tip at v %.1f (points' mean %d, radius %.0f, end %d)\n", S[1], BAR_V0 + 15, RADIUS_PX,
           BAR_V0 + BAR_LEN - 1);
    assert_int_equal(walks, 0);
    assert_true(S[1] < BAR_V0 + 15 + RADIUS_PX + 1);
    assert_true(S[1] < BAR_V0 + BAR_LEN - 15);
}

static void test_that_with_the_rule_the_tip_reaches_the_end(void **state)
{
    double S[3];
    int walks;
    tip_with_rim(1, S, &walks);
    printf("rim on: tip at v %.1f, u %.1f, %.1f mm, %d walked on\n", S[1], S[0], S[2], walks);
    assert_int_equal(walks, 1);
    assert_true(S[1] > BAR_V0 + BAR_LEN - 10);
    assert_near(S[0], BAR_U0 + (BAR_W - 1) / 2.0, 1.0);
    assert_near(S[2], BAR_DEPTH_MM, 1.0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_that_without_the_rule_the_tip_stops_at_the_rim),
        cmocka_unit_test(test_that_with_the_rule_the_tip_reaches_the_end),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
