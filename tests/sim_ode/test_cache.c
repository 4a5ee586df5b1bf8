/* The frames made with the static scene drawn once (sim_cache.c) are the
 * full render's, byte for byte: colour, depth, labels and the noise-free
 * depth, with the arm moving: the untimed camera for every tool,
 * amputation, the distractor and the real look without shadows, and the
 * real camera's exposure with shadows; a moving camera takes the full
 * render; the merge's vector kernel gives the portable one's bytes. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "common/mv_rng.h"
#include "sim_ode/sim_internal.h" /* cache_off, cache_state, the merge kernel */
#include "sim_ode/sim_pixels.h"
#include "sim_test_util.h"

/* Renders `frames` frames of a cached world and an uncached one, moving
 * the arms with random velocities between them (or, sweep = 1, leaning one
 * way for 3 frames of 0.25 s and back; sweep = 2, random velocities in
 * frames 0-2, 9-11, ..., and at rest in frames 3-8, 12-17, ...), and
 * compares every output. Returns how many frames the cached world took
 * from its picture; *still_frames (if not NULL), how many of those drew no
 * part of the static scene again. */
static int compare_runs_rest(const sim_params *p, int frames, int sweep, int *still_frames)
{
    sim_fixture f[2];
    for (int k = 0; k < 2; k++) {
        assert_int_equal(sim_fixture_open(&f[k], p), 0);
        f[k].w->cache_off = k == 1;
    }
    mv_rng r;
    mv_rng_seed(&r, 17);
    size_t n = (size_t)f[0].width * f[0].height;
    int cached = 0;
    for (int i = 0; i < frames; i++) {
        double v[SIM_ARM_JOINTS];
        static const double lean[SIM_ARM_JOINTS] = {0.6, 0.9, 0.8, 0.5, 0.7};
        for (int j = 0; j < SIM_ARM_JOINTS; j++)
            v[j] = sweep == 1 ? (i < 3 ? 1 : -1) * lean[j] : sweep == 2 && i % 9 >= 3 ? 0 : mv_rng_range(&r, -1.5, 1.5);
        for (int k = 0; k < 2; k++) {
            assert_int_equal(sim_set_velocity(f[k].w, 0, v), MV_OK);
            assert_int_equal(sim_step(f[k].w, sweep == 1 ? 0.25 : 0.1), MV_OK);
            assert_int_equal(sim_render(f[k].w, &f[k].f), MV_OK);
        }
        int took = f[0].w->zbuf == (const void *)f[0].w->cache_zmix;
        cached += took;
        if (still_frames && took && f[0].w->shade_redrawn_px == 0)
            ++*still_frames;
        assert_memory_equal(f[0].f.rgb, f[1].f.rgb, 3 * n);
        assert_memory_equal(f[0].f.grey, f[1].f.grey, n);
        assert_memory_equal(f[0].f.depth_mm, f[1].f.depth_mm, 2 * n);
        assert_memory_equal(f[0].f.label, f[1].f.label, n);
        for (int y = 0; y < f[0].height; y += 7)
            for (int x = 0; x < f[0].width; x += 5)
                assert_true(sim_render_depth_at(f[0].w, x, y) == sim_render_depth_at(f[1].w, x, y));
    }
    assert_false(f[1].w->zbuf == (const void *)f[1].w->cache_zmix);
    sim_fixture_close(&f[0]);
    sim_fixture_close(&f[1]);
    return cached;
}

static int compare_runs_moving(const sim_params *p, int frames, int sweep)
{
    return compare_runs_rest(p, frames, sweep, NULL);
}

static int compare_runs(const sim_params *p, int frames) { return compare_runs_moving(p, frames, 0); }

/* The real cell's camera: the SR300 profile, the real look, shadows. */
static void real_camera(sim_params *p)
{
    p->camera.profile = SIM_CAM_SR300;
    p->look = SIM_LOOK_REAL;
    p->shadows = 1;
}

static void test_cached_frames_are_the_full_renders(void **state)
{
    static const struct {
        sim_tool tool;
        int amputate, distractor;
        sim_look look;
    } cases[] = {
        {SIM_TOOL_NONE, 0, 0, SIM_LOOK_TEXTURED},   {SIM_TOOL_MARKER, 0, 1, SIM_LOOK_TEXTURED},
        {SIM_TOOL_PENCIL, 0, 0, SIM_LOOK_TEXTURED}, {SIM_TOOL_WRENCH, 0, 0, SIM_LOOK_TEXTURED},
        {SIM_TOOL_PLIERS, 0, 0, SIM_LOOK_TEXTURED}, {SIM_TOOL_NONE, 2, 0, SIM_LOOK_TEXTURED},
        {SIM_TOOL_PLIERS, 0, 1, SIM_LOOK_REAL},     {SIM_TOOL_PENCIL, 0, 0, SIM_LOOK_REAL},
    };
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        sim_params p;
        sim_test_params(&p, 2);
        p.arm.tool = cases[c].tool;
        p.arm.amputate = cases[c].amputate;
        p.distractor = cases[c].distractor;
        p.look = cases[c].look;
        /* The first frame is the full render, and so is the second's check. */
        assert_int_equal(compare_runs(&p, 10), 9);
    }
    /* Once at the full size, where the arm's box is widest in pixels. */
    sim_params p;
    sim_test_params(&p, 1);
    p.arm.tool = SIM_TOOL_MARKER;
    assert_int_equal(compare_runs(&p, 6), 5);
}

static void test_a_moving_camera_takes_the_full_render(void **state)
{
    sim_params p;
    sim_test_params(&p, 2);
    p.camera.shake_rot_deg = 0.2;
    p.camera.shake_trans_mm = 1.0;
    assert_int_equal(compare_runs(&p, 5), 0);
}

static void test_the_real_camera_with_shadows_keeps_its_bytes(void **state)
{
    /* The middle render of the real camera's exposure, drawn only where
     * the arms and their shadow can change it, the rest from the picture
     * drawn under the static scene's part of the shadow map. */
    static const sim_tool tools[] = {SIM_TOOL_PENCIL, SIM_TOOL_WRENCH};
    for (int t = 0; t < 2; t++) {
        sim_params p;
        sim_test_params(&p, 2);
        real_camera(&p);
        p.arm.tool = tools[t];
        p.distractor = t;
        assert_int_equal(compare_runs(&p, 8), 7);
    }
    /* At the full size, the arm leaning far enough that its shadow falls
     * outside its own box (without the shadow's box, frame 7 differs in
     * 103 bytes). */
    sim_params p;
    sim_test_params(&p, 1);
    real_camera(&p);
    p.arm.tool = SIM_TOOL_PENCIL;
    assert_int_equal(compare_runs_moving(&p, 7, 1), 6);
    /* scenarios/real/imitate-target.ini's cell: the light from the other
     * side. The exposure framebuffer (drawn flipped) and the window give
     * a few shadow-edge pixels differently here, so the middle render's
     * static scene must be the window's (taking the framebuffer's, frames
     * differ in 4-17 rgb pixels and one depth pixel). */
    sim_test_params(&p, 1);
    real_camera(&p);
    p.seed = 3;
    p.clutter = 5;
    const double light[3] = {-0.5, 0.3, 1}, eye[3] = {0.55, 0.25, 0.6}, target[3] = {0.15, 0.05, 0.08};
    memcpy(p.light_dir, light, sizeof light);
    memcpy(p.camera.eye, eye, sizeof eye);
    memcpy(p.camera.target, target, sizeof target);
    p.ambient = 0.5;
    p.arm.base[0] = 0.03;
    p.arm.base[1] = 0.04;
    p.arm.yaw_deg = 15;
    p.arm.tool = SIM_TOOL_NONE;
    assert_int_equal(compare_runs(&p, 4), 3);
}

static void test_an_arm_at_rest_keeps_the_static_scene_drawn(void **state)
{
    /* The static scene under the shadow map is kept as last drawn, and drawn
     * again only where the map changed since: an arm at rest casts the same
     * shadow frame after frame, and its frames must be the full renders
     * still, before, during and after the rests (with the distractor's
     * shadow too). */
    for (int t = 0; t < 2; t++) {
        sim_params p;
        sim_test_params(&p, 2);
        real_camera(&p);
        p.arm.tool = SIM_TOOL_PENCIL;
        p.distractor = t;
        p.arm.act_noise_abs = 0; /* a zero command holds the arm still */
        int still = 0;
        assert_int_equal(compare_runs_rest(&p, 18, 2, &still), 17);
        if (!t) /* the distractor never rests */
            assert_true(still >= 2);
    }
}

static void test_labels_survive_another_world_rendering(void **state)
{
    /* OSMesa copies its window into a world's colour buffer when that
     * world's context is made current again (here by a tool change after
     * another world rendered); the frame's labels must not change. */
    for (int real = 0; real < 2; real++) {
        sim_params p;
        sim_test_params(&p, 2);
        if (real) {
            real_camera(&p);
        }
        sim_fixture f[2];
        for (int k = 0; k < 2; k++) {
            assert_int_equal(sim_fixture_open(&f[k], &p), 0);
            f[k].w->cache_off = k == 1;
        }
        const double v[SIM_ARM_JOINTS] = {0.5, -0.4, 0.6, 0.3, 0.2};
        size_t n = (size_t)f[0].width * f[0].height;
        uint8_t *a = malloc(n), *b = malloc(n);
        for (int i = 0; i < 4; i++)
            for (int k = 0; k < 2; k++) {
                assert_int_equal(sim_set_velocity(f[k].w, 0, v), MV_OK);
                assert_int_equal(sim_step(f[k].w, 0.1), MV_OK);
                assert_int_equal(sim_render(f[k].w, &f[k].f), MV_OK);
            }
        assert_true(f[0].w->zbuf == (const void *)f[0].w->cache_zmix); /* the kept picture was used */
        assert_int_equal(sim_set_tool(f[0].w, 0, SIM_TOOL_MARKER), MV_OK);
        assert_int_equal(sim_gt_labels(f[0].w, a), MV_OK);
        assert_int_equal(sim_gt_labels(f[1].w, b), MV_OK);
        assert_memory_equal(a, b, n);
        free(a);
        free(b);
        sim_fixture_close(&f[0]);
        sim_fixture_close(&f[1]);
    }
}

static void test_what_takes_the_full_render(void **state)
{
    sim_params p;
    sim_test_params(&p, 4);
    p.shadows = 1; /* the ideal camera: no exposure renders */
    sim_world *w;
    assert_int_equal(sim_create(&p, &w), MV_OK);
    assert_false(sim_cache_wanted(w));
    assert_false(sim_cache_shadow_wanted(w));
    assert_null(w->cache_rgba);
    sim_destroy(w);
    sim_test_params(&p, 4);
    p.camera.profile = SIM_CAM_SR300; /* timed, without shadows */
    assert_int_equal(sim_create(&p, &w), MV_OK);
    assert_null(w->cache_rgba);
    sim_destroy(w);
}

static void test_the_vector_merge_gives_the_portable_bytes(void **state)
{
    enum { N = 203 };
    uint8_t s[4 * N], a[4 * N], out[2][4 * N];
    uint32_t sz[N], az[N], oz[2][N];
    mv_rng r;
    mv_rng_seed(&r, 5);
    for (int shift = 0; shift <= 8; shift += 8) {
        for (int i = 0; i < N; i++) {
            uint32_t d = (uint32_t)mv_rng_below(&r, 1u << 24);
            /* ties, the far plane, and either side nearer */
            uint32_t e = i % 5 == 0 ? d : i % 7 == 0 ? 0xffffffu : (uint32_t)mv_rng_below(&r, 1u << 24);
            sz[i] = d << shift | (shift ? 0 : (uint32_t)mv_rng_below(&r, 256) << 24);
            az[i] = e << 8 | e >> 16;
            for (int c = 0; c < 4; c++) {
                s[4 * i + c] = (uint8_t)mv_rng_below(&r, 256);
                a[4 * i + c] = (uint8_t)mv_rng_below(&r, 256);
            }
        }
        for (int k = 0; k < 2; k++)
            sim_cache_merge_row(out[k], oz[k], s, sz, a, az, N, shift, k == 0 && sim_px_simd_available());
        assert_memory_equal(out[0], out[1], sizeof out[0]);
        assert_memory_equal(oz[0], oz[1], sizeof oz[0]);
        for (int i = 0; i < N; i++) {
            int st = (sz[i] >> shift & 0xffffffu) < az[i] >> 8;
            assert_memory_equal(out[1] + 4 * i, (st ? s : a) + 4 * i, 4);
            assert_int_equal(oz[1][i], st ? sz[i] : (az[i] >> 8) << shift);
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_cached_frames_are_the_full_renders),
        cmocka_unit_test(test_a_moving_camera_takes_the_full_render),
        cmocka_unit_test(test_the_real_camera_with_shadows_keeps_its_bytes),
        cmocka_unit_test(test_an_arm_at_rest_keeps_the_static_scene_drawn),
        cmocka_unit_test(test_labels_survive_another_world_rendering),
        cmocka_unit_test(test_what_takes_the_full_render),
        cmocka_unit_test(test_the_vector_merge_gives_the_portable_bytes),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
