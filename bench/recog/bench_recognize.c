/* Compute of self-recognition: coarse plus fine stage (pyramids, tracking,
 * scoring, control points and links) over 100 stored 640x480 frames of the
 * simulated no-tool exploration, on one core. Prints one JSON line:
 *   {"bench":"recognize", "steps":100, "ms":..., "particles":...}
 * ms is the median of the repeats (pyramids rebuilt each time, so they are
 * counted); particles counts coarse + fine scored. That recog_run allocates
 * nothing is asserted by tests/recog/test_recog_synth.c (malloc wrapped). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common/mv_clock.h"
#include "mi/ksg_batch.h"
#include "recog/explore.h"
#include "recog/recog.h"
#include "sim_ode/sim.h"
#include "track/lk.h"

#define REPEATS 5

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int main(void)
{
    sim_params sp;
    sim_params_default(&sp);
    sim_world *w = NULL;
    if (sim_create(&sp, &w) != MV_OK)
        return 1;
    const int W = sp.camera.width, H = sp.camera.height, dof = sim_arm_dof(w, 0), steps = 100;
    recog_params rp = recog_params_default();
    rp.max_width = W;
    rp.max_height = H;
    rp.max_steps = steps;
    rp.max_dof = dof;
    recog *r = NULL;
    if (recog_init(&rp, &r) != MV_OK)
        return 1;
    uint8_t *grey = malloc((size_t)W * H);
    uint16_t *depth = malloc((size_t)W * H * sizeof *depth);
    explore_params ep;
    explore_params_default(&ep);
    double vel[8];
    for (int t = 0; t <= steps; t++) {
        sim_frame f = {.grey = grey, .depth_mm = depth};
        if (sim_render(w, &f) != MV_OK || recog_add_frame(r, grey, depth, W, H, f.stamp_s) != MV_OK)
            return 1;
        if (t == steps)
            break;
        explore_action(&ep, t, dof, vel);
        recog_add_action(r, vel, dof);
        sim_set_velocity(w, 0, vel);
        sim_step(w, ep.step_s);
    }
    double ms[REPEATS];
    recog_result res;
    for (int k = 0; k < REPEATS; k++) {
        /* Every repeat builds the pyramids again: the store caches only the
         * frame pair being tracked (frame_store.h). */
        double t0 = mv_clock_now_s();
        if (recog_run(r, &res) != MV_OK)
            return 1;
        ms[k] = 1e3 * (mv_clock_now_s() - t0);
    }
    qsort(ms, REPEATS, sizeof *ms, cmp_double);
    printf("{\"bench\":\"recognize\", \"steps\":%d, \"ms\":%.1f, \"particles\":%d, \"coarse\":%d, \"fine\":%d, "
           "\"width\":%d, \"height\":%d, \"lk_kernels\":\"%s\", \"ksg_kernels\":\"%s\"}\n",
           res.steps, ms[REPEATS / 2], res.particles_coarse + res.particles_fine, res.particles_coarse,
           res.particles_fine, W, H, lk_kernels(NULL), ksg_batch_kernels(NULL));
    recog_destroy(r);
    free(grey);
    free(depth);
    sim_destroy(w);
    return 0;
}
