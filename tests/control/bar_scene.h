/* A textured bar at 700 mm on a textured ground at 1000 mm, the scene of
 * the live tip's walk tests (test_tip_gap, test_tip_rim): the bar is
 * BAR_W px wide from column BAR_U0, rows v0 .. v0 + len - 1, with rows
 * hole_v0 .. hole_v0 + hole_rows - 1 of it without depth (hole_rows 0:
 * none). The includer defines W, H, BAR_U0 and BAR_W. */
#ifndef MV_TEST_BAR_SCENE_H
#define MV_TEST_BAR_SCENE_H

#include <stdint.h>
#include <stdlib.h>

#include "../recog/synth_scene.h" /* syn_texture */

#define BAR_DEPTH_MM 700
#define BAR_GROUND_MM 1000

static void bar_scene_render(uint8_t *grey, uint16_t *depth, uint64_t seed, int v0, int len, int hole_v0,
                             int hole_rows)
{
    uint8_t *bar = malloc((size_t)BAR_W * len);
    assert_non_null(bar);
    mv_rng r;
    mv_rng_seed(&r, seed);
    syn_texture(&r, grey, W, H);
    syn_texture(&r, bar, BAR_W, len);
    for (int i = 0; i < W * H; i++)
        depth[i] = BAR_GROUND_MM;
    for (int y = 0; y < len; y++)
        for (int x = 0; x < BAR_W; x++) {
            const int at = (v0 + y) * W + BAR_U0 + x;
            grey[at] = bar[y * BAR_W + x];
            depth[at] = v0 + y >= hole_v0 && v0 + y < hole_v0 + hole_rows ? 0 : BAR_DEPTH_MM;
        }
    free(bar);
}

/* n points down the bar's middle from row v0 + 5, 4 px apart. */
static void bar_scene_points(float *u, float *v, int n, int v0)
{
    for (int i = 0; i < n; i++) {
        u[i] = BAR_U0 + BAR_W / 2.0f;
        v[i] = (float)(v0 + 5 + 4 * i);
    }
}

#endif
