/* The recogniser end to end on the synthetic scene (synth_scene.h): each
 * stage on its own, coarse to fine, the Max-motion baseline, no allocation
 * while running, and bad input reported as such. */
#include "mv_test.h"

#include <math.h>
#include <stdlib.h>

#include "recog/mrcp.h"
#include "recog/recog.h"
#include "synth_scene.h"

static uint8_t grey[SYN_W * SYN_H];
static uint16_t depth[SYN_W * SYN_H];

static recog_params small_params(void)
{
    recog_params p = syn_recog_params();
    p.control_threshold_nats = 0.3; /* 30 steps: lower scores than the 100-step default is set for */
    return p;
}

/* Explores the synthetic scene for `steps` actions, feeding the recogniser. */
static void explore(recog *r, syn_scene *s, int steps)
{
    double a[SYN_DOF];
    recog_reset(r);
    syn_render(s, grey, depth);
    assert_int_equal(recog_add_frame(r, grey, depth, SYN_W, SYN_H, 0.0), MV_OK);
    for (int t = 0; t < steps; t++) {
        explore_action(&s->ep, t, SYN_DOF, a);
        assert_int_equal(recog_add_action(r, a, SYN_DOF), MV_OK);
        syn_step(s, a);
        syn_render(s, grey, depth);
        assert_int_equal(recog_add_frame(r, grey, depth, SYN_W, SYN_H, 0.2 * (t + 1)), MV_OK);
    }
}

/* Background corners within the tracker's half-window of a patch edge are
 * dragged along with the patch: they move as the patch does. */
#define DRAG_PX 10.0

static int on_patch(const syn_scene *s, int p, double u, double v, double margin)
{
    return u >= s->pos[p][0] - margin && u <= s->pos[p][0] + SYN_PATCH - 1 + margin && v >= s->pos[p][1] - margin &&
           v <= s->pos[p][1] + SYN_PATCH - 1 + margin;
}

static void coarse_to_fine_on_the_patch(int fine_guess)
{
    recog *r = NULL;
    recog_params p = small_params();
    p.fine_guess = fine_guess;
    assert_int_equal(recog_init(&p, &r), MV_OK);
    syn_scene s;
    syn_init(&s, 7);
    explore(r, &s, 30);
    recog_result res;
    assert_int_equal(recog_run(r, &res), MV_OK);
    assert_int_equal(res.steps, 30);
    assert_true(res.particles_coarse > 20);
    assert_true(res.particles_fine > 20);
    assert_true(res.top_n >= 10 && res.top_n + res.top_trimmed == 15);
    /* MRCP at the last frame lies on the arm patch, not the decoy. */
    assert_true(on_patch(&s, 0, res.mrcp[0], res.mrcp[1], 1.0));
    if (!(res.mrcp[2] >= 800 - 1 && res.mrcp[2] < 950)) /* the patch is at 800 mm, the background at 1000 */
        fail_msg("MRCP depth %.1f mm; top-K depths %.0f %.0f %.0f %.0f %.0f", res.mrcp[2], res.top[0].depth_mm,
                 res.top[1].depth_mm, res.top[2].depth_mm, res.top[3].depth_mm, res.top[4].depth_mm);
    /* Every top-K particle is on the arm, and is a fine-stage particle. */
    for (int i = 0; i < res.top_n; i++) {
        assert_true(on_patch(&s, 0, res.top[i].u_px, res.top[i].v_px, DRAG_PX));
        assert_int_equal(res.top[i].stage, 2);
        if (i > 0)
            assert_true(res.top[i].score <= res.top[i - 1].score);
    }
    recog_destroy(r);
}

/* With the fine stage's guesses (the default) and without. */
static void test_coarse_to_fine_puts_the_mrcp_on_the_responsive_patch(void **state)
{
    coarse_to_fine_on_the_patch(1);
    coarse_to_fine_on_the_patch(0);
}

/* The fine stage's noise is scaled to the exploration's motion; with
 * noise_rel 0 it is the paper's fixed variance. */
static void test_fine_noise_follows_the_motion_scale(void **state)
{
    recog *r = NULL;
    recog_params p = small_params();
    assert_int_equal(recog_init(&p, &r), MV_OK);
    syn_scene s;
    syn_init(&s, 7);
    explore(r, &s, 30);
    recog_result res;
    assert_int_equal(recog_run(r, &res), MV_OK);
    assert_true(res.motion_px > 0.5);
    double sd = p.noise_rel * res.motion_px;
    assert_true(fabs(res.noise_var_px2 - sd * sd) < 1e-9);
    p.noise_rel = 0;
    assert_int_equal(recog_set_params(r, &p), MV_OK);
    assert_int_equal(recog_run(r, &res), MV_OK);
    assert_true(res.noise_var_px2 == p.resp.noise_var_px2);
    recog_destroy(r);
}

static void test_one_stage_uses_the_coarse_particles(void **state)
{
    recog *r = NULL;
    recog_params p = small_params();
    p.stages = 1;
    assert_int_equal(recog_init(&p, &r), MV_OK);
    syn_scene s;
    syn_init(&s, 8);
    explore(r, &s, 30);
    recog_result res;
    assert_int_equal(recog_run(r, &res), MV_OK);
    assert_int_equal(res.particles_fine, 0);
    assert_true(res.top_n > 0);
    for (int i = 0; i < res.top_n; i++)
        assert_int_equal(res.top[i].stage, 1);
    assert_true(on_patch(&s, 0, res.mrcp[0], res.mrcp[1], 1.0));
    recog_destroy(r);
}

static void test_control_points_are_on_the_arm_and_form_links(void **state)
{
    recog *r = NULL;
    recog_params p = small_params();
    assert_int_equal(recog_init(&p, &r), MV_OK);
    syn_scene s;
    syn_init(&s, 9);
    explore(r, &s, 30);
    recog_result res;
    assert_int_equal(recog_run(r, &res), MV_OK);
    assert_true(res.n_control > 3);
    int on = 0;
    for (int i = 0; i < res.particles_coarse; i++)
        if (res.coarse[i].cluster >= 0) {
            on += on_patch(&s, 0, res.coarse[i].u_px, res.coarse[i].v_px, DRAG_PX);
            assert_true(res.coarse[i].cluster < res.n_clusters);
        }
    assert_true(on >= 0.9 * res.n_control);
    assert_true(res.n_clusters >= 1 && res.n_clusters <= 3);
    recog_destroy(r);
}

static void test_maxmotion_prefers_the_faster_decoy(void **state)
{
    recog *r = NULL;
    recog_params p = small_params();
    p.method = RECOG_MAXMOTION;
    assert_int_equal(recog_init(&p, &r), MV_OK);
    syn_scene s;
    syn_init(&s, 7);
    explore(r, &s, 30);
    recog_result res;
    assert_int_equal(recog_run(r, &res), MV_OK);
    assert_true(on_patch(&s, 1, res.mrcp[0], res.mrcp[1], 1.0));
    /* Scores are path lengths in px, best first. */
    assert_true(res.top[0].score > 10.0);
    recog_destroy(r);
}

static void test_run_allocates_nothing(void **state)
{
    recog *r = NULL;
    recog_params p = small_params();
    assert_int_equal(recog_init(&p, &r), MV_OK);
    syn_scene s;
    syn_init(&s, 7);
    unsigned long before = alloc_count();
    explore(r, &s, 30);
    recog_result res;
    assert_int_equal(recog_run(r, &res), MV_OK);
    p.method = RECOG_MAXMOTION;
    assert_int_equal(recog_set_params(r, &p), MV_OK);
    assert_int_equal(recog_run(r, &res), MV_OK);
    assert_int_equal(alloc_count(), before);
    recog_destroy(r);
}

static void test_same_input_gives_the_same_answer(void **state)
{
    recog *r = NULL;
    recog_params p = small_params();
    assert_int_equal(recog_init(&p, &r), MV_OK);
    double m[2][3];
    for (int k = 0; k < 2; k++) {
        syn_scene s;
        syn_init(&s, 11);
        explore(r, &s, 30);
        recog_result res;
        assert_int_equal(recog_run(r, &res), MV_OK);
        for (int d = 0; d < 3; d++)
            m[k][d] = res.mrcp[d];
    }
    for (int d = 0; d < 3; d++)
        assert_true(m[0][d] == m[1][d]);
    recog_destroy(r);
}

/* The live MRCP seeds its tracker with these (tests/control/test_live_mrcp.c
 * tracks them). */
static void test_top_k_positions_are_the_top_particles(void **state)
{
    recog *r = NULL;
    recog_params p = small_params();
    assert_int_equal(recog_init(&p, &r), MV_OK);
    syn_scene s;
    syn_init(&s, 7);
    explore(r, &s, 30);
    recog_result res;
    assert_int_equal(recog_run(r, &res), MV_OK);
    float u0[RECOG_MAX_TOP_K], v1[RECOG_MAX_TOP_K];
    assert_int_equal(mrcp_top_k(&res, u0, NULL, NULL, v1, NULL), res.top_n);
    assert_true(res.top_n > 0);
    double su = 0, sv = 0;
    for (int i = 0; i < res.top_n; i++) {
        assert_near(u0[i], res.top[i].u0_px, 0);
        assert_near(v1[i], res.top[i].v_px, 0);
        su += res.top[i].u_px;
        sv += v1[i];
    }
    /* Their plain mean is the particles' mean (res.mean), which the tip
     * walk (res.mrcp) starts from. */
    assert_near(su / res.top_n, res.mean[0], 1e-3);
    assert_near(sv / res.top_n, res.mean[1], 1e-3);
    recog_destroy(r);
}

static void test_no_texture_in_view_is_reported(void **state)
{
    recog *r = NULL;
    recog_params p = small_params();
    assert_int_equal(recog_init(&p, &r), MV_OK);
    syn_scene s;
    syn_init(&s, 7);
    s.flat = 1;
    explore(r, &s, 10);
    recog_result res;
    unsigned long errs = mv_log_error_count();
    assert_int_equal(recog_run(r, &res), MV_ERR_STATE);
    assert_true(mv_log_error_count() > errs);
    assert_int_equal(res.corners, 0);
    recog_destroy(r);
}

static void test_all_particles_lost_is_reported(void **state)
{
    recog *r = NULL;
    recog_params p = small_params();
    assert_int_equal(recog_init(&p, &r), MV_OK);
    syn_scene s;
    syn_init(&s, 7);
    s.blank_after_first = 1; /* after frame 0, every pixel (background too) is flat grey */
    explore(r, &s, 10);
    recog_result res;
    mv_status st = recog_run(r, &res);
    assert_int_equal(st, MV_ERR_STATE);
    assert_true(res.corners > 0);
    assert_int_equal(res.particles_coarse, 0);
    recog_destroy(r);
}

static void test_too_short_an_exploration_is_reported(void **state)
{
    recog *r = NULL;
    recog_params p = small_params();
    assert_int_equal(recog_init(&p, &r), MV_OK);
    syn_scene s;
    syn_init(&s, 7);
    recog_result res;
    assert_int_equal(recog_run(r, &res), MV_ERR_STATE); /* nothing added */
    explore(r, &s, 0);
    assert_int_equal(recog_run(r, &res), MV_ERR_STATE); /* zero steps */
    explore(r, &s, 3);
    assert_int_equal(recog_run(r, &res), MV_ERR_STATE); /* KSG needs more than k = 3 samples */
    recog_destroy(r);
}

static void test_frames_and_actions_out_of_step_are_refused(void **state)
{
    recog *r = NULL;
    recog_params p = small_params();
    assert_int_equal(recog_init(&p, &r), MV_OK);
    double a[SYN_DOF] = {0};
    assert_int_equal(recog_add_action(r, a, SYN_DOF), MV_ERR_STATE);
    assert_int_equal(recog_add_frame(r, grey, depth, SYN_W, SYN_H, 0), MV_OK);
    assert_int_equal(recog_add_frame(r, grey, depth, SYN_W, SYN_H, 0), MV_ERR_STATE);
    assert_int_equal(recog_add_action(r, a, SYN_DOF), MV_OK);
    recog_result res;
    assert_int_equal(recog_run(r, &res), MV_ERR_STATE); /* the action has no frame after it */
    assert_int_equal(recog_add_frame(r, grey, depth, SYN_W / 2, SYN_H, 0), MV_ERR_ARG);
    assert_int_equal(recog_add_action(r, a, SYN_DOF + 1), MV_ERR_ARG);
    recog_destroy(r);
}

static void test_bad_parameters_are_refused(void **state)
{
    recog *r = (recog *)1;
    recog_params p = small_params();
    p.stages = 3;
    assert_int_equal(recog_init(&p, &r), MV_ERR_ARG);
    assert_null(r);
    p = small_params();
    p.grid_side = 14;
    assert_int_equal(recog_init(&p, &r), MV_ERR_ARG);
    p = small_params();
    p.top_k = 0;
    assert_int_equal(recog_init(&p, &r), MV_ERR_ARG);
    p = small_params();
    p.resp.noise_var_px2 = -1;
    assert_int_equal(recog_init(&p, &r), MV_ERR_ARG);
    p = small_params();
    p.noise_draws = 0;
    assert_int_equal(recog_init(&p, &r), MV_ERR_ARG);
    p = small_params();
    p.noise_rel = -0.5;
    assert_int_equal(recog_init(&p, &r), MV_ERR_ARG);
    p = small_params();
    p.fine_win_px = 8; /* the fine window must be odd */
    assert_int_equal(recog_init(&p, &r), MV_ERR_ARG);
    p.fine_win_px = LK_MAX_WIN + 2;
    assert_int_equal(recog_init(&p, &r), MV_ERR_ARG);
    p = small_params();
    p.fine_guess = 2;
    assert_int_equal(recog_init(&p, &r), MV_ERR_ARG);
    assert_int_equal(recog_init(NULL, &r), MV_ERR_ARG);
    recog_destroy(NULL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_coarse_to_fine_puts_the_mrcp_on_the_responsive_patch),
        cmocka_unit_test(test_one_stage_uses_the_coarse_particles),
        cmocka_unit_test(test_fine_noise_follows_the_motion_scale),
        cmocka_unit_test(test_control_points_are_on_the_arm_and_form_links),
        cmocka_unit_test(test_maxmotion_prefers_the_faster_decoy),
        cmocka_unit_test(test_run_allocates_nothing),
        cmocka_unit_test(test_same_input_gives_the_same_answer),
        cmocka_unit_test(test_top_k_positions_are_the_top_particles),
        cmocka_unit_test(test_no_texture_in_view_is_reported),
        cmocka_unit_test(test_all_particles_lost_is_reported),
        cmocka_unit_test(test_too_short_an_exploration_is_reported),
        cmocka_unit_test(test_frames_and_actions_out_of_step_are_refused),
        cmocka_unit_test(test_bad_parameters_are_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
