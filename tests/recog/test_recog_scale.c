/* The recogniser's trackers on images larger than the shipped 640 x 480:
 * the camera's shake moves the whole image by a fraction of its size, so a
 * 1280 x 720 frame moves twice the pixels a 640 x 480 one does, and the
 * pyramid needs one level more to follow it (recog_params.pyr_ref_side_px).
 * No simulator: a textured scene translated by an alternating shake, and a
 * responsive patch moving with the actions. */
#include "mv_test.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "common/mv_rng.h"
#include "recog/explore.h"
#include "recog/recog.h"

#define BIG_W 1280
#define BIG_H 720
#define SHAKE_PX 8 /* each axis, alternating sign: 16 px a frame pair, beyond what 3 levels follow here */
#define PAD 24
#define TEX_W (BIG_W + 2 * PAD)
#define TEX_H (BIG_H + 2 * PAD)
#define CELL 12 /* texture cells: detail that survives the coarse levels */
#define STEPS 10
#define DOF 3

static uint8_t tex[TEX_W * TEX_H];
static uint8_t grey[BIG_W * BIG_H];
static uint16_t depth[BIG_W * BIG_H];

/* Random values on a CELL grid, bilinear between them, plus fine noise. */
static void make_texture(uint64_t seed)
{
    mv_rng r;
    mv_rng_seed(&r, seed);
    const int gw = TEX_W / CELL + 2, gh = TEX_H / CELL + 2;
    static float g[(TEX_W / CELL + 2) * (TEX_H / CELL + 2)];
    for (int i = 0; i < gw * gh; i++)
        g[i] = (float)mv_rng_uniform(&r);
    for (int y = 0; y < TEX_H; y++)
        for (int x = 0; x < TEX_W; x++) {
            const int cx = x / CELL, cy = y / CELL;
            const float fx = (float)(x % CELL) / CELL, fy = (float)(y % CELL) / CELL;
            const float a = g[cy * gw + cx], b = g[cy * gw + cx + 1], c = g[(cy + 1) * gw + cx],
                        d = g[(cy + 1) * gw + cx + 1];
            const float v = (1 - fy) * ((1 - fx) * a + fx * b) + fy * ((1 - fx) * c + fx * d);
            const float n = (float)mv_rng_uniform(&r) * 0.15f;
            const float s = (v + n) * 220.0f + 10.0f;
            tex[y * TEX_W + x] = (uint8_t)(s > 255 ? 255 : s);
        }
}

/* Frame t: the scene shifted by the shake (+/- SHAKE_PX on both axes), a
 * 120 px patch of its own texture at (px, py) of the scene. */
static void render(int t, double px, double py)
{
    const int o = (t % 2 ? SHAKE_PX : -SHAKE_PX) + PAD;
    for (int y = 0; y < BIG_H; y++)
        for (int x = 0; x < BIG_W; x++) {
            const int sx = x + o, sy = y + o;
            uint8_t v = tex[sy * TEX_W + sx];
            uint16_t z = 1500;
            const int lx = (int)lround(sx - px), ly = (int)lround(sy - py);
            if (lx >= 0 && ly >= 0 && lx < 120 && ly < 120) {
                v = (uint8_t)(255 - tex[(ly + 3 * PAD) * TEX_W + lx + 5 * PAD]);
                z = 1300;
            }
            grey[y * BIG_W + x] = v;
            depth[y * BIG_W + x] = z;
        }
}

static recog_params big_params(void)
{
    recog_params p = recog_params_default();
    p.max_width = BIG_W;
    p.max_height = BIG_H;
    p.max_steps = STEPS;
    p.max_dof = DOF;
    p.max_corners = 400;
    p.candidates = 2;
    p.clusters = 2;
    p.tip_extend = 0;
    return p;
}

/* Explores; returns the coarse survivors, or -1 when the run found none. */
static int survivors(const recog_params *p, recog_result *res)
{
    recog *r = NULL;
    assert_int_equal(recog_init(p, &r), MV_OK);
    explore_params ep;
    explore_params_default(&ep);
    ep.seed = 7;
    double px = 600, py = 300, a[DOF];
    render(0, px, py);
    assert_int_equal(recog_add_frame(r, grey, depth, BIG_W, BIG_H, 0.0), MV_OK);
    for (int t = 0; t < STEPS; t++) {
        explore_action(&ep, t, DOF, a);
        assert_int_equal(recog_add_action(r, a, DOF), MV_OK);
        px += 40.0 * a[0] - 20.0 * a[1];
        py += 30.0 * a[1] + 20.0 * a[2];
        render(t + 1, px, py);
        assert_int_equal(recog_add_frame(r, grey, depth, BIG_W, BIG_H, 0.2 * (t + 1)), MV_OK);
    }
    const mv_status s = recog_run(r, res);
    const int n = s == MV_OK ? res->particles_coarse : -1;
    recog_destroy(r);
    return n;
}

static void test_levels_grow_with_the_image_side(void **state)
{
    (void)state;
    recog_params p = recog_params_default();
    const int base = p.lk.max_level;
    const int sizes[][3] = {{320, 240, 0}, {640, 480, 0}, {848, 480, 1}, {1280, 720, 1}, {1920, 1080, 2}};
    for (size_t i = 0; i < sizeof sizes / sizeof *sizes; i++) {
        p.max_width = sizes[i][0];
        p.max_height = sizes[i][1];
        assert_int_equal(recog_lk_levels(&p), base + sizes[i][2]);
    }
    p.pyr_ref_side_px = 0; /* off: the levels as given */
    assert_int_equal(recog_lk_levels(&p), base);
}

static void test_a_large_shaking_frame_keeps_its_tracks(void **state)
{
    (void)state;
    make_texture(3);
    recog_result res;
    recog_params p = big_params();
    const int with = survivors(&p, &res);
    const int corners = res.corners;
    p.pyr_ref_side_px = 0; /* the shipped cell's 3 levels */
    const int without = survivors(&p, &res);
    print_message("corners %d, survivors %d with, %d without\n", corners, with, without);
    assert_true(corners > 100);
    /* One level more follows the shake: nearly every corner lasts (371
     * of 400 when written); the shipped cell's three levels lose about
     * half of them (236). */
    assert_true(with >= corners * 9 / 10);
    assert_true(without < corners * 7 / 10);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_levels_grow_with_the_image_side),
        cmocka_unit_test(test_a_large_shaking_frame_keeps_its_tracks),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
