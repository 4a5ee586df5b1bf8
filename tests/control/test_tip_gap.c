/* The live tip crosses the holes recognition's walk crossed
 * (ctl_live_set_tip_gap): a bar with a band of pixels without depth, as a
 * glossy cap or a dark link gives on a structured-light camera. With no gap
 * the servo's tip stops where the holes begin; with recognition's gap it
 * reaches the bar's end, as recognition's own walk did. */
#include "mv_test.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "control/ctl_live.h"

#define W 160
#define H 120
#define BAR_U0 40
#define BAR_W 6
#define BAR_V0 20
#define BAR_LEN 70
#define HOLE_V0 (BAR_V0 + 45) /* the band without depth: rows HOLE_V0 .. HOLE_V0 + HOLE_ROWS - 1 */
#define HOLE_ROWS 4
#define N_PTS 6

#include "bar_scene.h"

static uint8_t grey[W * H];
static uint16_t depth[W * H];

/* S* of points seeded on the bar's top part, the tip walked down the bar,
 * with the live walk crossing holes of up to gap px. */
static void tip_with_gap(int gap, double S[3])
{
    bar_scene_render(grey, depth, 5, BAR_V0, BAR_LEN, HOLE_V0, HOLE_ROWS);
    float u[N_PTS], v[N_PTS];
    bar_scene_points(u, v, N_PTS, BAR_V0);
    ctl_live_params p = {.lk = lk_params_default(), .tip = tip_params_default()};
    ctl_live *lm = NULL;
    assert_int_equal(ctl_live_create(&p, W, H, &lm), MV_OK);
    ctl_live_set_tip_gap(lm, gap);
    const double dir[2] = {0, 1};
    assert_int_equal(ctl_live_seed(lm, grey, depth, u, v, N_PTS, dir), MV_OK);
    int n;
    ctl_live_get(lm, S, &n);
    assert_int_equal(n, N_PTS);
    ctl_live_destroy(lm);
}

static void test_that_without_a_gap_the_tip_stops_at_the_holes(void **state)
{
    double S[3];
    tip_with_gap(0, S);
    printf("gap 0: tip at v %.1f (holes from %d, end %d)\n", S[1], HOLE_V0, BAR_V0 + BAR_LEN - 1);
    assert_true(S[1] < HOLE_V0);
    assert_true(S[1] > HOLE_V0 - 10);
}

static void test_that_with_recognitions_gap_the_tip_reaches_the_end(void **state)
{
    double S[3];
    tip_with_gap(HOLE_ROWS + 1, S);
    printf("gap %d: tip at v %.1f, %.1f mm\n", HOLE_ROWS + 1, S[1], S[2]);
    assert_true(S[1] > BAR_V0 + BAR_LEN - 10);
    assert_near(S[0], BAR_U0 + (BAR_W - 1) / 2.0, 1.0);
    assert_near(S[2], BAR_DEPTH_MM, 1.0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_that_without_a_gap_the_tip_stops_at_the_holes),
        cmocka_unit_test(test_that_with_recognitions_gap_the_tip_reaches_the_end),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
