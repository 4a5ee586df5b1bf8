/* The live point set of the control tests on the recogniser's synthetic
 * scene (../recog/synth_scene.h): a 5 x 3 grid on the arm patch (which
 * starts at 34, 45 and is 28 px wide), row by row: point 5 r + c is in row
 * r, column c. */
#ifndef MV_TEST_LIVE_GRID_H
#define MV_TEST_LIVE_GRID_H

#include "../recog/synth_scene.h"
#include "control/ctl_live.h"
#include "mv_test.h"

#define LIVE_GRID_N 15

/* Starts scene s (seed 7), renders its first frame into grey and depth, and
 * returns a live set seeded there on the grid, whose points are pu, pv. */
static inline ctl_live *live_grid_seeded(syn_scene *s, uint8_t *grey, uint16_t *depth, float *pu, float *pv)
{
    syn_init(s, 7);
    syn_render(s, grey, depth);
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 5; c++) {
            pu[5 * r + c] = 38.0f + 5.0f * c;
            pv[5 * r + c] = 49.0f + 5.0f * r;
        }
    ctl_live_params p = {.lk = ctl_live_lk(&(recog_params){.lk = lk_params_default()}), .tip = tip_params_default()};
    ctl_live *lm = NULL;
    assert_int_equal(ctl_live_create(&p, SYN_W, SYN_H, &lm), MV_OK);
    assert_int_equal(ctl_live_seed(lm, grey, depth, pu, pv, LIVE_GRID_N, NULL), MV_OK);
    return lm;
}

#endif
