/* The on-background test (recog/background.h) and its use by the
 * recogniser: texture sliding over a static plane in step with the actions
 * (a shadow) is not taken for the body; a nearer patch moved by the same
 * actions is. */
#include "mv_test.h"

#include <math.h>
#include <string.h>

#include "common/mv_rng.h"
#include "recog/background.h"
#include "recog/recog.h"
#include "synth_scene.h"

static uint8_t grey[SYN_W * SYN_H];
static uint16_t depth[SYN_W * SYN_H];

#define PLANE_MM 1000
#define BODY_MM 800
#define NOISE_MM 2.0

/* The scene: a textured plane at PLANE_MM; a body patch at BODY_MM moved by
 * the arm's response to each action plus a random jitter (a real body's
 * motion is never exactly the linear response), and a shadow patch: a
 * darker texture painted ON the plane (its depth is the plane's), moved by
 * the exact response, so it scores at least as high as the body.
 * Depth has Gaussian noise of NOISE_MM. */
typedef struct {
    syn_scene s;         /* s.pos[0]: body, s.pos[1]: shadow; the background and textures */
    mv_rng noise;
    double jitter_px;
} shadow_scene;

static void shadow_init(shadow_scene *sc, uint64_t seed)
{
    syn_init(&sc->s, seed);
    mv_rng_seed(&sc->noise, seed + 100);
    syn_texture(&sc->s.rng, sc->s.tex[1], SYN_PATCH, SYN_PATCH); /* its own texture */
    sc->jitter_px = 1.5;
}

static void shadow_render(shadow_scene *sc)
{
    syn_render(&sc->s, grey, depth);
    for (int i = 0; i < SYN_W * SYN_H; i++) {
        const int x = i % SYN_W, y = i / SYN_W;
        const double bx = x - sc->s.pos[0][0], by = y - sc->s.pos[0][1];
        const int on_body = bx >= 0 && by >= 0 && bx < SYN_PATCH - 1 && by < SYN_PATCH - 1;
        const double z = (on_body ? BODY_MM : PLANE_MM) + NOISE_MM * mv_rng_gauss(&sc->noise);
        depth[i] = (uint16_t)lround(z);
    }
}

static void shadow_step(shadow_scene *sc, const double *a)
{
    double d[2];
    syn_arm_response(a, d);
    for (int k = 0; k < 2; k++) {
        sc->s.pos[0][k] += d[k] + mv_rng_range(&sc->noise, -sc->jitter_px, sc->jitter_px);
        sc->s.pos[1][k] += d[k];
    }
    sc->s.t++;
}

static recog_params small_params(void)
{
    recog_params p = syn_recog_params();
    p.tip_extend = 0; /* the MRCP is the top-K mean: this is about which particles win */
    p.max_action_lag = 0;
    return p;
}

static void explore(recog *r, shadow_scene *sc, int steps)
{
    double a[SYN_DOF];
    recog_reset(r);
    shadow_render(sc);
    assert_int_equal(recog_add_frame(r, grey, depth, SYN_W, SYN_H, 0.0), MV_OK);
    for (int t = 0; t < steps; t++) {
        explore_action(&sc->s.ep, t, SYN_DOF, a);
        assert_int_equal(recog_add_action(r, a, SYN_DOF), MV_OK);
        shadow_step(sc, a);
        shadow_render(sc);
        assert_int_equal(recog_add_frame(r, grey, depth, SYN_W, SYN_H, 0.2 * (t + 1)), MV_OK);
    }
}

static int on_patch(const syn_scene *s, int p, double u, double v, double margin)
{
    return u >= s->pos[p][0] - margin && u <= s->pos[p][0] + SYN_PATCH - 1 + margin && v >= s->pos[p][1] - margin &&
           v <= s->pos[p][1] + SYN_PATCH - 1 + margin;
}

/* How many of the top-K particles lie on patch p at the last frame. */
static int top_on(const recog_result *res, const syn_scene *s, int p)
{
    int n = 0;
    for (int i = 0; i < res->top_n; i++)
        n += on_patch(s, p, res->top[i].u_px, res->top[i].v_px, 2.0);
    return n;
}

static void run_scene(int bg_margin_on, recog_result *res, shadow_scene *sc)
{
    recog *r = NULL;
    recog_params p = small_params();
    p.bg_margin = bg_margin_on ? recog_params_default().bg_margin : 0;
    assert_int_equal(recog_init(&p, &r), MV_OK);
    shadow_init(sc, 7);
    explore(r, sc, 30);
    assert_int_equal(recog_run(r, res), MV_OK);
    recog_destroy(r);
}

/* Without the test the shadow's exact response wins the top K; with it the
 * shadow's particles rank last and the body's win. */
static void test_the_body_point_wins_over_a_sliding_shadow(void **state)
{
    recog_result res;
    shadow_scene sc;
    run_scene(0, &res, &sc);
    const int shadow_off = top_on(&res, &sc.s, 1), body_off = top_on(&res, &sc.s, 0);
    assert_int_equal(res.bg_rejected[0] + res.bg_rejected[1], 0);
    if (!(shadow_off > body_off))
        fail_msg("without the test the shadow should win: %d shadow, %d body of %d", shadow_off, body_off,
                 res.top_n);
    run_scene(1, &res, &sc);
    const int shadow_on = top_on(&res, &sc.s, 1), body_on = top_on(&res, &sc.s, 0);
    assert_true(res.bg_rejected[0] > 0);
    assert_true(res.bg_tol_mm > NOISE_MM && res.bg_tol_mm < 10 * NOISE_MM);
    print_message("rejected %d coarse, %d fine; tol %.2f mm\n", res.bg_rejected[0], res.bg_rejected[1], res.bg_tol_mm);
    if (!(shadow_on == 0 && body_on >= res.top_n / 2 && on_patch(&sc.s, 0, res.mrcp[0], res.mrcp[1], 1.0)))
        fail_msg("with the test: %d shadow, %d body of %d; MRCP (%.1f, %.1f)", shadow_on, body_on, res.top_n,
                 res.mrcp[0], res.mrcp[1]);
}

/* The test itself on a store: a track on the plane lies on it, one on the
 * nearer patch does not, and the tolerance is the farthest-of-N bias plus
 * the margin in noise units. */
static void test_on_fraction_separates_plane_and_body(void **state)
{
    frame_store fs;
    frame_store_params fp = frame_store_params_default();
    fp.capacity = 31;
    fp.max_width = SYN_W;
    fp.max_height = SYN_H;
    fp.pyr_levels = 1;
    assert_int_equal(frame_store_init(&fs, &fp), MV_OK);
    recog_background bg;
    assert_int_equal(bg_init(&bg, SYN_W, SYN_H), MV_OK);
    shadow_scene sc;
    shadow_init(&sc, 3);
    float bu[31], bv[31], pu[31], pv[31];
    double a[SYN_DOF];
    for (int t = 0; t <= 30; t++) {
        shadow_render(&sc);
        assert_int_equal(frame_store_push(&fs, grey, depth, SYN_W, SYN_H, 0.2 * t), MV_OK);
        bu[t] = (float)(sc.s.pos[0][0] + 2);
        bv[t] = (float)(sc.s.pos[0][1] + 2);
        pu[t] = (float)(sc.s.pos[1][0] + SYN_PATCH / 2);
        pv[t] = (float)(sc.s.pos[1][1] + SYN_PATCH / 2);
        explore_action(&sc.s.ep, t, SYN_DOF, a);
        shadow_step(&sc, a);
    }
    bg_build(&bg, &fs);
    const double tol = bg_tolerance_mm(&bg, NOISE_MM, 2.0);
    assert_near(tol, (sqrt(2.0 * log(31.0)) + sqrt(2.0 * log(9.0)) + 2.0) * NOISE_MM, 1e-9);
    int n_body = 0, n_plane = 0;
    const double body = bg_on_fraction(&bg, &fs, bu, bv, 31, tol, &n_body);
    const double plane = bg_on_fraction(&bg, &fs, pu, pv, 31, tol, &n_plane);
    assert_int_equal(n_plane, 31);
    assert_true(plane >= 0.9);
    /* A point near the body's corner: the plane is seen at its pixels in
     * the frames the body has moved off them; in its own frame it
     * occludes. (A pixel the body never leaves has no background to
     * compare with: its far reading is the body's own.) */
    if (!(n_body > 0 && body < 0.1))
        fail_msg("body track: %.3f of %d frames on the background; plane %.3f", body, n_body, plane);
    bg_destroy(&bg);
    frame_store_destroy(&fs);
}

static void test_rejection_allocates_nothing_and_repeats(void **state)
{
    recog *r = NULL;
    recog_params p = small_params();
    assert_int_equal(recog_init(&p, &r), MV_OK);
    shadow_scene sc;
    shadow_init(&sc, 7);
    unsigned long before = alloc_count();
    explore(r, &sc, 30);
    recog_result a, b;
    assert_int_equal(recog_run(r, &a), MV_OK);
    assert_int_equal(recog_run(r, &b), MV_OK);
    assert_int_equal(alloc_count(), before);
    assert_int_equal(a.bg_rejected[0], b.bg_rejected[0]);
    assert_int_equal(a.bg_rejected[1], b.bg_rejected[1]);
    assert_memory_equal(a.mrcp, b.mrcp, sizeof a.mrcp);
    recog_destroy(r);
}

/* recog_params.body_corners: a dark, faint body (its texture at 1/8 of
 * the contrast) beside a bright textured plane and a full-contrast patch
 * keeps no corner inside it above 1% of the image's strongest; the second
 * pass inside what moved in front of the plane finds corners there, and
 * they are tracked and scored like the rest. The shadow patch is still. */
static int coarse_inside_body(const recog_result *res, const syn_scene *s, double inset)
{
    int n = 0;
    for (int i = 0; i < res->particles_coarse; i++) {
        const double u = res->coarse[i].u0_px - s->pos[0][0], v = res->coarse[i].v0_px - s->pos[0][1];
        n += u >= inset && v >= inset && u <= SYN_PATCH - 1 - inset && v <= SYN_PATCH - 1 - inset;
    }
    return n;
}

/* The corners found, and the coarse particles inside the body at frame 0,
 * read before recog_destroy frees the particles res points into. */
static void run_dark_body(int body_corners, int *corners, int *inside)
{
    recog *r = NULL;
    recog_result result, *res = &result;
    shadow_scene scene, *sc = &scene;
    recog_params p = small_params();
    p.body_corners = body_corners;
    p.max_corners = 800; /* room for both passes: the plane alone gives about 290 */
    assert_int_equal(recog_init(&p, &r), MV_OK);
    shadow_init(sc, 7);
    for (int i = 0; i < SYN_PATCH * SYN_PATCH; i++) {
        sc->s.tex[0][i] = (uint8_t)(24 + sc->s.tex[0][i] / 8); /* dark and faint */
        sc->s.tex[1][i] = (uint8_t)(sc->s.tex[1][i] < 128 ? 0 : 255); /* the strongest corners */
    }
    double a[SYN_DOF];
    recog_reset(r);
    shadow_render(sc);
    assert_int_equal(recog_add_frame(r, grey, depth, SYN_W, SYN_H, 0.0), MV_OK);
    for (int t = 0; t < 30; t++) {
        explore_action(&sc->s.ep, t, SYN_DOF, a);
        assert_int_equal(recog_add_action(r, a, SYN_DOF), MV_OK);
        double d[2];
        syn_arm_response(a, d);
        sc->s.pos[0][0] += d[0];
        sc->s.pos[0][1] += d[1];
        sc->s.t++;
        shadow_render(sc);
        assert_int_equal(recog_add_frame(r, grey, depth, SYN_W, SYN_H, 0.2 * (t + 1)), MV_OK);
    }
    assert_int_equal(recog_run(r, res), MV_OK);
    *corners = res->corners;
    shadow_init(sc, 7); /* the body's frame-0 position again */
    *inside = coarse_inside_body(res, &sc->s, 3.0);
    recog_destroy(r);
}

static void test_body_corners_find_a_dark_moving_body(void **state)
{
    (void)state;
    int c0 = 0, c1 = 0, in0 = 0, in1 = 0;
    run_dark_body(0, &c0, &in0);
    run_dark_body(1, &c1, &in1);
    print_message("corners %d -> %d; coarse particles inside the body %d -> %d\n", c0, c1, in0, in1);
    assert_true(c1 > c0);
    if (!(in0 == 0 && in1 >= 3))
        fail_msg("inside the dark body: %d coarse particles with one pass, %d with the body's", in0, in1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_on_fraction_separates_plane_and_body),
        cmocka_unit_test(test_the_body_point_wins_over_a_sliding_shadow),
        cmocka_unit_test(test_rejection_allocates_nothing_and_repeats),
        cmocka_unit_test(test_body_corners_find_a_dark_moving_body),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
