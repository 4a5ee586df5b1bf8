/* Camera-motion compensation (recog/camera_motion.h): the trimmed affine fit
 * recovers a known global motion despite a minority of moving particles, a
 * still camera is left alone, and on the synthetic scene shaken by a random
 * global shift every frame, compensation restores the ranking (the MRCP back
 * on the responsive patch), allocating nothing while it runs. */
#include "mv_test.h"

#include <math.h>

#include "common/mv_rng.h"
#include "recog/camera_motion.h"
#include "recog/recog.h"
#include "synth_scene.h"

#define NP 200
#define NF 21

static float hu[NP * NF], hv[NP * NF], hd[NP * NF];

static void test_fit_recovers_the_affine_motion_of_the_static_majority(void **state)
{
    mv_rng g;
    mv_rng_seed(&g, 3);
    const int w = 640, h = 480;
    double truth[NF][6];
    for (int t = 0; t + 1 < NF; t++)
        for (int k = 0; k < 6; k++) /* shift up to 4 px, roll/zoom up to 0.01 (3 px at the border) */
            truth[t][k] = k % 3 == 0 ? mv_rng_range(&g, -4, 4) : mv_rng_range(&g, -0.01, 0.01);
    for (int i = 0; i < NP; i++) {
        float *u = hu + i * NF, *v = hv + i * NF, *d = hd + i * NF;
        u[0] = (float)mv_rng_range(&g, 20, w - 20);
        v[0] = (float)mv_rng_range(&g, 20, h - 20);
        d[0] = 700;
        const int moving = i % 10 < 3; /* 30 % on "the arm": their own large motion on top */
        for (int t = 0; t + 1 < NF; t++) {
            double x = u[t] - 0.5 * (w - 1), y = v[t] - 0.5 * (h - 1);
            double du = truth[t][0] + truth[t][1] * x + truth[t][2] * y;
            double dv = truth[t][3] + truth[t][4] * x + truth[t][5] * y;
            double dd = 2.0; /* the camera moved 2 mm away */
            if (moving) {
                du += mv_rng_range(&g, -12, 12);
                dv += mv_rng_range(&g, -12, 12);
                dd += mv_rng_range(&g, -15, 15);
            }
            du += mv_rng_range(&g, -0.05, 0.05); /* tracking noise */
            u[t + 1] = (float)(u[t] + du);
            v[t + 1] = (float)(v[t] + dv);
            d[t + 1] = (float)(d[t] + dd);
        }
    }
    cam_motion c;
    assert_int_equal(cam_motion_init(&c, NP, NF), MV_OK);
    cam_motion_fit(&c, hu, hv, hd, NP, NF, w, h);
    assert_true(c.active);
    for (int t = 0; t + 1 < NF; t++) {
        double g3[3];
        cam_motion_predict(&c, t, 600, 40, g3);
        double x = 600 - 0.5 * (w - 1), y = 40 - 0.5 * (h - 1);
        assert_near(g3[0], truth[t][0] + truth[t][1] * x + truth[t][2] * y, 0.1);
        assert_near(g3[1], truth[t][3] + truth[t][4] * x + truth[t][5] * y, 0.1);
        assert_near(g3[2], 2.0, 0.05);
    }
    /* Compensated, a static particle stays where it started. */
    cam_motion_apply(&c, hu, hv, hd, NP, NF);
    for (int i = 0; i < NP; i++)
        if (i % 10 >= 3) {
            assert_near(c.u[i * NF + NF - 1], hu[i * NF], 0.6); /* 20 steps of 0.05 px noise */
            assert_near(c.v[i * NF + NF - 1], hv[i * NF], 0.6);
            assert_near(c.d[i * NF + NF - 1], hd[i * NF], 0.3);
        }
    /* A still camera: the fit finds (almost) nothing and stays inactive. */
    for (int i = 0; i < NP; i++)
        for (int t = 1; t < NF; t++) {
            hu[i * NF + t] = hu[i * NF] + (i % 10 < 3 ? (float)mv_rng_range(&g, -10, 10) : 0.0f);
            hv[i * NF + t] = hv[i * NF];
        }
    cam_motion_fit(&c, hu, hv, hd, NP, NF, w, h);
    assert_false(c.active);
    assert_true(c.rms_px < 0.05);
    cam_motion_destroy(&c);
}

/* ---- the synthetic scene, shaken ---------------------------------------- */

static uint8_t grey[SYN_W * SYN_H], shaken[SYN_W * SYN_H];
static uint16_t depth[SYN_W * SYN_H], shaken_d[SYN_W * SYN_H];

/* The rendered frame seen by a camera shifted by (ox, oy) px: every pixel,
 * background and patches alike, moves by (-ox, -oy) (bilinear, border held). */
static void shake(double ox, double oy)
{
    for (int y = 0; y < SYN_H; y++)
        for (int x = 0; x < SYN_W; x++) {
            double sx = x + ox, sy = y + oy;
            sx = sx < 0 ? 0 : sx > SYN_W - 1.001 ? SYN_W - 1.001 : sx;
            sy = sy < 0 ? 0 : sy > SYN_H - 1.001 ? SYN_H - 1.001 : sy;
            int ix = (int)sx, iy = (int)sy;
            double fx = sx - ix, fy = sy - iy;
            const uint8_t *g = grey + iy * SYN_W + ix;
            double val = (1 - fx) * (1 - fy) * g[0] + fx * (1 - fy) * g[1] + (1 - fx) * fy * g[SYN_W] +
                         fx * fy * g[SYN_W + 1];
            shaken[y * SYN_W + x] = (uint8_t)(val + 0.5);
            shaken_d[y * SYN_W + x] = depth[(int)(sy + 0.5) * SYN_W + (int)(sx + 0.5)];
        }
}

static recog_params small_params(int compensate)
{
    recog_params p = syn_recog_params();
    p.control_threshold_nats = 0.3;
    p.compensate_camera = compensate;
    return p;
}

/* The exploration of synth_scene.h, each frame shifted by a random global
 * offset of up to `amp` px per axis (a new one every frame: jitter). The
 * camera offset of the last frame is returned in last[2]. */
static void explore_shaken(recog *r, syn_scene *s, int steps, double amp, uint64_t seed, double last[2])
{
    mv_rng g;
    mv_rng_seed(&g, seed);
    double a[SYN_DOF], ox = 0, oy = 0;
    recog_reset(r);
    syn_render(s, grey, depth);
    shake(0, 0);
    assert_int_equal(recog_add_frame(r, shaken, shaken_d, SYN_W, SYN_H, 0.0), MV_OK);
    for (int t = 0; t < steps; t++) {
        explore_action(&s->ep, t, SYN_DOF, a);
        assert_int_equal(recog_add_action(r, a, SYN_DOF), MV_OK);
        syn_step(s, a);
        syn_render(s, grey, depth);
        ox = mv_rng_range(&g, -amp, amp);
        oy = mv_rng_range(&g, -amp, amp);
        shake(ox, oy);
        assert_int_equal(recog_add_frame(r, shaken, shaken_d, SYN_W, SYN_H, 0.2 * (t + 1)), MV_OK);
    }
    last[0] = ox;
    last[1] = oy;
}

/* Top-K coarse particles on the arm patch (frame 0, where every track starts). */
static int coarse_top_on_arm(const recog_result *res, double ax, double ay, int k)
{
    int n = 0;
    for (int i = 0; i < k && i < res->particles_coarse; i++) {
        double u = res->coarse[i].u0_px, v = res->coarse[i].v0_px;
        n += u >= ax - 4 && u <= ax + SYN_PATCH + 3 && v >= ay - 4 && v <= ay + SYN_PATCH + 3;
    }
    return n;
}

/* A camera turning by a small rotation each frame (a handheld shake) moves a
 * static point at (x, y) from the image centre, focal length f, by exactly
 *   du = (x y / f) wx - (f + x^2 / f) wy + y wz,  dv = (f + y^2 / f) wx - (x y / f) wy - x wz
 * to first order in the angles: quadratic at the edges of a wide lens. The
 * fit (which never sees f) predicts it within 0.1 px at a corner, where the
 * affine terms alone would be off by more than 1 px. */
static void test_fit_follows_a_rotating_wide_lens(void **state)
{
    (void)state;
    mv_rng g;
    mv_rng_seed(&g, 5);
    const int w = 1280, h = 720;
    const double f = 640.0; /* a 90 deg horizontal field of view */
    double rot[NF][3];
    for (int t = 0; t + 1 < NF; t++)
        for (int k = 0; k < 3; k++)
            rot[t][k] = mv_rng_range(&g, -0.5, 0.5) * M_PI / 180.0;
    for (int i = 0; i < NP; i++) {
        float *u = hu + i * NF, *v = hv + i * NF, *d = hd + i * NF;
        u[0] = (float)mv_rng_range(&g, 10, w - 10);
        v[0] = (float)mv_rng_range(&g, 10, h - 10);
        d[0] = 900;
        for (int t = 0; t + 1 < NF; t++) {
            const double x = u[t] - 0.5 * (w - 1), y = v[t] - 0.5 * (h - 1);
            const double *o = rot[t];
            const double du = x * y / f * o[0] - (f + x * x / f) * o[1] + y * o[2];
            const double dv = (f + y * y / f) * o[0] - x * y / f * o[1] - x * o[2];
            u[t + 1] = (float)(u[t] + du + mv_rng_range(&g, -0.05, 0.05));
            v[t + 1] = (float)(v[t] + dv + mv_rng_range(&g, -0.05, 0.05));
            d[t + 1] = d[t];
        }
    }
    cam_motion c;
    assert_int_equal(cam_motion_init(&c, NP, NF), MV_OK);
    double worst_affine = 0;
    for (int persp = 1; persp >= 0; persp--) {
        c.perspective = persp;
        cam_motion_fit(&c, hu, hv, hd, NP, NF, w, h);
        assert_true(c.active);
        double worst = 0;
        for (int t = 0; t + 1 < NF; t++) {
            const double u0 = 1270, v0 = 10, x = u0 - 0.5 * (w - 1), y = v0 - 0.5 * (h - 1);
            const double *o = rot[t];
            const double du = x * y / f * o[0] - (f + x * x / f) * o[1] + y * o[2];
            const double dv = (f + y * y / f) * o[0] - x * y / f * o[1] - x * o[2];
            double g3[3];
            cam_motion_predict(&c, t, u0, v0, g3);
            const double e = hypot(g3[0] - du, g3[1] - dv);
            worst = e > worst ? e : worst;
        }
        if (persp)
            assert_true(worst < 0.1);
        else
            worst_affine = worst;
    }
    assert_true(worst_affine > 1.0);
    cam_motion_destroy(&c);
}

static void test_compensation_restores_the_ranking_under_a_global_shake(void **state)
{
    int on_arm[2] = {0, 0}, mrcp_on_arm[2] = {0, 0};
    for (int comp = 0; comp < 2; comp++) {
        recog *r = NULL;
        recog_params p = small_params(comp);
        assert_int_equal(recog_init(&p, &r), MV_OK);
        for (uint64_t seed = 1; seed <= 3; seed++) {
            syn_scene s;
            syn_init(&s, 6 + seed);
            const double ax = s.pos[0][0], ay = s.pos[0][1];
            double off[2];
            explore_shaken(r, &s, 30, 4.0, 100 + seed, off);
            recog_result res;
            unsigned long before = alloc_count();
            assert_int_equal(recog_run(r, &res), MV_OK);
            assert_int_equal(alloc_count(), before); /* compensation included */
            on_arm[comp] += coarse_top_on_arm(&res, ax, ay, 10);
            /* The MRCP is in the last frame's image: the patch is seen at pos - offset. */
            double u = res.mrcp[0] + off[0], v = res.mrcp[1] + off[1];
            mrcp_on_arm[comp] += u >= s.pos[0][0] - 2 && u <= s.pos[0][0] + SYN_PATCH + 1 && v >= s.pos[0][1] - 2 &&
                                 v <= s.pos[0][1] + SYN_PATCH + 1;
        }
        recog_destroy(r);
    }
    print_message("coarse top-10 on the arm (3 seeds): %d without, %d with; MRCP on the arm: %d, %d\n", on_arm[0],
                  on_arm[1], mrcp_on_arm[0], mrcp_on_arm[1]);
    assert_true(on_arm[1] >= 27);
    assert_true(on_arm[1] > on_arm[0] + 5);
    assert_int_equal(mrcp_on_arm[1], 3);
}

static void test_a_still_camera_is_scored_as_tracked(void **state)
{
    /* compensate_camera = 1 on an unshaken scene gives the same answer, bit for bit. */
    recog_result res[2];
    for (int comp = 0; comp < 2; comp++) {
        recog *r = NULL;
        recog_params p = small_params(comp);
        assert_int_equal(recog_init(&p, &r), MV_OK);
        syn_scene s;
        syn_init(&s, 7);
        double off[2];
        explore_shaken(r, &s, 30, 0.0, 1, off);
        assert_int_equal(recog_run(r, &res[comp]), MV_OK);
        recog_destroy(r); /* res keeps mrcp and top[] by value */
    }
    for (int k = 0; k < 3; k++)
        assert_true(res[0].mrcp[k] == res[1].mrcp[k]);
    assert_int_equal(res[0].top_n, res[1].top_n);
    for (int i = 0; i < res[0].top_n; i++)
        assert_true(res[0].top[i].score == res[1].top[i].score);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fit_recovers_the_affine_motion_of_the_static_majority),
        cmocka_unit_test(test_fit_follows_a_rotating_wide_lens),
        cmocka_unit_test(test_compensation_restores_the_ranking_under_a_global_shake),
        cmocka_unit_test(test_a_still_camera_is_scored_as_tracked),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
