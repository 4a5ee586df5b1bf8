/* The camera's timing is really in the frames: latency shows the world as it
 * was latency_ms ago, exposure blurs a moving edge over speed x exposure,
 * flicker moves the frame mean, vignetting darkens the corners, drops are
 * counted, and the same seed still gives the same bytes. */
#include "mv_test.h"

#include <math.h>

#include "sim_ode/sim_internal.h" /* w->simd, to take the portable kernels */
#include "sim_test_util.h"

static void timed(sim_params *p, double fps)
{
    sim_test_params(p, 2);
    p->camera.pixel_noise = 0;
    p->arm.act_noise = 0;
    p->arm.act_noise_abs = 0;
    p->camera.fps = fps;
}

static void test_latency_shows_the_world_as_it_was(void **state)
{
    sim_params p0, p1;
    timed(&p0, 50);
    p0.camera.latency_ms = 0;
    p1 = p0;
    p1.camera.latency_ms = 100;
    sim_fixture a, b;
    assert_int_equal(sim_fixture_open(&a, &p0), 0);
    assert_int_equal(sim_fixture_open(&b, &p1), 0);
    size_t n = (size_t)a.width * a.height;
    uint8_t *hist[8];
    double stamp[8];
    for (int k = 0; k < 8; k++)
        assert_non_null(hist[k] = malloc(n));
    double v[SIM_ARM_JOINTS] = {0.8, -0.4, 0.5, 0.3, 0};
    for (int i = 0; i < 30; i++) {
        assert_int_equal(sim_set_velocity(a.w, 0, v), MV_OK);
        assert_int_equal(sim_set_velocity(b.w, 0, v), MV_OK);
        assert_int_equal(sim_step(a.w, 0.02), MV_OK);
        assert_int_equal(sim_step(b.w, 0.02), MV_OK);
        if (i < 10) /* both cameras have delivered by now: no waiting */
            continue;
        assert_int_equal(sim_render(a.w, &a.f), MV_OK);
        memcpy(hist[i % 8], a.f.label, n);
        stamp[i % 8] = a.f.stamp_s;
    }
    assert_near(sim_time_s(a.w), sim_time_s(b.w), 1e-9);
    assert_int_equal(sim_render(b.w, &b.f), MV_OK);
    /* The late camera's frame is the prompt camera's of 100 ms (5 ticks) before. */
    assert_near(b.f.stamp_s, a.f.stamp_s - 0.1, 1e-9);
    int found = -1;
    for (int k = 0; k < 8; k++)
        if (fabs(stamp[k] - b.f.stamp_s) < 1e-9)
            found = k;
    assert_true(found >= 0);
    assert_memory_equal(b.f.label, hist[found], n);
    assert_memory_not_equal(b.f.label, a.f.label, n);
    sim_point ee_late, ee_now;
    assert_int_equal(sim_gt_ee_frame(b.w, 0, &ee_late), MV_OK);
    assert_int_equal(sim_gt_ee(b.w, 0, &ee_now), MV_OK);
    assert_true(hypot(ee_late.u - ee_now.u, ee_late.v - ee_now.v) > 3);
    for (int k = 0; k < 8; k++)
        free(hist[k]);
    sim_fixture_close(&a);
    sim_fixture_close(&b);
}

static void test_exposure_blurs_a_moving_edge_by_speed_times_exposure(void **state)
{
    /* Sharp and blurred cameras on the same clock: the blurred frame's
     * middle (tick start + 20 ms) is the sharp camera's next tick. */
    sim_params ps, pb;
    timed(&ps, 50);
    ps.clutter = 0;
    ps.camera.latency_ms = 0;
    pb = ps;
    pb.camera.exposure_ms = 40;
    pb.camera.blur_samples = 8;
    sim_fixture s, b;
    assert_int_equal(sim_fixture_open(&s, &ps), 0);
    assert_int_equal(sim_fixture_open(&b, &pb), 0);
    double v[SIM_ARM_JOINTS] = {1.0, 0, 0, 0, 0}; /* the waist: the hand sweeps across the image */
    sim_point e0 = {0}, e1 = {0};
    for (int i = 0; i < 12; i++) {
        assert_int_equal(sim_set_velocity(s.w, 0, v), MV_OK);
        assert_int_equal(sim_set_velocity(b.w, 0, v), MV_OK);
        assert_int_equal(sim_step(s.w, 0.02), MV_OK);
        assert_int_equal(sim_step(b.w, 0.02), MV_OK);
        if (i < 10)
            continue;
        e0 = e1;
        assert_int_equal(sim_render(s.w, &s.f), MV_OK);
        assert_int_equal(sim_gt_ee_frame(s.w, 0, &e1), MV_OK);
    }
    assert_int_equal(sim_render(b.w, &b.f), MV_OK);
    assert_near(b.f.stamp_s, s.f.stamp_s, 1e-9);
    double speed_px_s = hypot(e1.u - e0.u, e1.v - e0.v) / 0.02, expect = speed_px_s * 0.040;
    /* Background pixels near the hand that the blurred frame shows mixed with
     * the arm: the band the edges swept, leading and trailing, per row. */
    long changed = 0, rows = 0;
    for (int y = (int)e1.v - 3; y <= (int)e1.v + 3; y++) {
        int hit = 0;
        for (int x = (int)(e1.u - 4 * expect - 20); x <= (int)(e1.u + 4 * expect + 20); x++) {
            if (x < 0 || x >= s.width || y < 0 || y >= s.height)
                continue;
            size_t i = (size_t)y * s.width + x;
            if (sim_label_arm(s.f.label[i]) == 0)
                continue;
            int d = abs((int)b.f.grey[i] - (int)s.f.grey[i]);
            changed += d > 0;
            hit |= d > 0;
        }
        rows += hit;
    }
    double per_row = rows ? (double)changed / rows : 0;
    print_message("hand at %.0f px/s: %.1f px swept per row, speed x exposure %.1f px\n", speed_px_s, per_row,
                  expect);
    assert_true(expect > 4);
    assert_true(rows >= 4);
    assert_true(per_row > 0.5 * expect && per_row < 1.6 * expect);
    sim_fixture_close(&s);
    sim_fixture_close(&b);
}

/* Sum of |a - b| over rows y0..y1 of two grey images. */
static long row_diff(const uint8_t *a, const uint8_t *b, int w, int y0, int y1)
{
    long d = 0;
    for (int y = y0; y <= y1; y++)
        for (int x = 0; x < w; x++)
            d += abs((int)a[(size_t)y * w + x] - (int)b[(size_t)y * w + x]);
    return d;
}

static void test_rolling_shutter_shows_lower_rows_later(void **state)
{
    /* A 300 ms rolling shutter (so that the arm's rows span several
     * physics steps) against a camera showing the world as it is, recorded
     * every 5 ms: each band of rows of the rolling frame should match the
     * world at its own time, t0 + 300 ms * row / (rows - 1), within the
     * 37.5 ms spacing of the renders it is made of. */
    sim_params pi, pr;
    timed(&pi, 0);
    pi.clutter = 0;
    pr = pi;
    pr.camera.fps = 3;
    pr.camera.latency_ms = 0;
    pr.camera.rolling_shutter_ms = 300;
    pr.camera.blur_samples = 8;
    sim_fixture id, r;
    assert_int_equal(sim_fixture_open(&id, &pi), 0);
    assert_int_equal(sim_fixture_open(&r, &pr), 0);
    size_t n = (size_t)id.width * id.height;
    enum { KEEP = 200 };
    uint8_t *ring = malloc(KEEP * n);
    double ts[KEEP];
    assert_non_null(ring);
    double v[SIM_ARM_JOINTS] = {0.6, 0, 0, 0, 0};
    for (int k = 0; k < 2; k++)
        assert_int_equal(sim_set_velocity(k ? r.w : id.w, 0, v), MV_OK);
    for (int i = 0; i < KEEP; i++) {
        assert_int_equal(sim_step(id.w, 0.005), MV_OK);
        assert_int_equal(sim_step(r.w, 0.005), MV_OK);
        assert_int_equal(sim_render(id.w, &id.f), MV_OK);
        memcpy(ring + (size_t)i * n, id.f.grey, n);
        ts[i] = id.f.stamp_s;
    }
    assert_int_equal(sim_render(r.w, &r.f), MV_OK); /* no wait: a tick was delivered within the last 333 ms */
    double t0 = r.f.stamp_s - 0.15;
    assert_true(t0 >= ts[0] && t0 + 0.3 <= ts[KEEP - 1] + 1e-9);
    int H = id.height, ymin = H, ymax = -1;
    for (size_t i = 0; i < n; i++)
        if (sim_label_arm(r.f.label[i]) == 0) {
            int y = (int)(i / id.width);
            ymin = y < ymin ? y : ymin;
            ymax = y > ymax ? y : ymax;
        }
    double tmin = 1e9, tmax = -1e9;
    int bands = 0;
    /* The lowest quarter of the arm is its base and the round shoulder,
     * which look the same as they turn: no time can be read there. */
    for (int y = ymin + 2; y <= ymin + 3 * (ymax - ymin) / 4; y += 6) {
        double ty = t0 + 0.3 * y / (H - 1), best_t = 0;
        long best = -1, worst = 0;
        for (int k = 0; k < KEEP; k++) {
            long d = row_diff(r.f.grey, ring + (size_t)k * n, id.width, y - 2, y + 2);
            worst = d > worst ? d : worst;
            if (best < 0 || d < best) {
                best = d;
                best_t = ts[k];
            }
        }
        if (worst < 100)
            continue; /* nothing moves in these rows */
        print_message("rows %d-%d: row time %+.1f ms, best match %+.1f ms\n", y - 2, y + 2, 1e3 * (ty - t0),
                      1e3 * (best_t - t0));
        assert_true(fabs(best_t - ty) <= 0.025);
        tmin = fmin(tmin, ty);
        tmax = fmax(tmax, ty);
        bands++;
    }
    assert_true(bands >= 4);
    assert_true(tmax - tmin > 0.05);
    free(ring);
    sim_fixture_close(&id);
    sim_fixture_close(&r);
}

static void test_a_still_scene_is_not_blurred(void **state)
{
    /* Blur comes from motion only: with the arm still, the blurred camera's
     * frame (its extra renders drawn only where the arms and shadows could
     * move) is the sharp camera's, byte for byte, in the real look with
     * shadows too. */
    for (int look = 0; look < 2; look++) {
        sim_params ps, pb;
        timed(&ps, 50);
        ps.look = look ? SIM_LOOK_REAL : SIM_LOOK_TEXTURED;
        ps.shadows = look;
        ps.camera.latency_ms = 0;
        pb = ps;
        pb.camera.exposure_ms = 40;
        pb.camera.blur_samples = 8;
        sim_fixture s, b;
        assert_int_equal(sim_fixture_open(&s, &ps), 0);
        assert_int_equal(sim_fixture_open(&b, &pb), 0);
        assert_int_equal(sim_step(s.w, 0.22), MV_OK);
        assert_int_equal(sim_step(b.w, 0.22), MV_OK);
        assert_int_equal(sim_render(s.w, &s.f), MV_OK);
        assert_int_equal(sim_render(b.w, &b.f), MV_OK);
        size_t n = (size_t)s.width * s.height;
        assert_memory_equal(s.f.rgb, b.f.rgb, 3 * n);
        assert_memory_equal(s.f.label, b.f.label, n);
        sim_fixture_close(&s);
        sim_fixture_close(&b);
    }
}

static void test_the_vector_kernels_give_the_portable_bytes(void **state)
{
    /* The real camera's frame (the exposure's sums and merges, the depth
     * artefacts, the pixel kernels) with the arm moving: the same bytes
     * whether the vector kernels run or the portable ones, which are what
     * a CPU without them (arm64) takes. Nothing to compare without AVX2. */
    sim_params p;
    sim_test_params(&p, 2);
    p.camera.profile = SIM_CAM_SR300;
    p.look = SIM_LOOK_REAL;
    p.shadows = 1;
    p.camera.depth_dark_loss = 0.5; /* many candidates for the vector pre-tests */
    p.camera.depth_flying = 0.5;
    sim_fixture f[2];
    for (int k = 0; k < 2; k++) {
        assert_int_equal(sim_fixture_open(&f[k], &p), 0);
        f[k].w->simd = k == 0 && f[k].w->simd;
    }
    if (!f[0].w->simd)
        print_message("no vector kernels here: both worlds are portable\n");
    const double v[SIM_ARM_JOINTS] = {0.8, -0.6, 0.7, 0.9, 0.5};
    size_t n = (size_t)f[0].width * f[0].height;
    for (int i = 0; i < 4; i++)
        for (int k = 0; k < 2; k++) {
            assert_int_equal(sim_set_velocity(f[k].w, 0, v), MV_OK);
            assert_int_equal(sim_render(f[k].w, &f[k].f), MV_OK);
            if (k == 1) {
                assert_memory_equal(f[0].f.rgb, f[1].f.rgb, 3 * n);
                assert_memory_equal(f[0].f.depth_mm, f[1].f.depth_mm, 2 * n);
                assert_memory_equal(f[0].f.label, f[1].f.label, n);
            }
        }
    sim_fixture_close(&f[0]);
    sim_fixture_close(&f[1]);
}

static double frame_mean(const sim_fixture *f)
{
    double m = 0;
    for (long i = 0; i < (long)f->width * f->height; i++)
        m += f->f.grey[i];
    return m / ((double)f->width * f->height);
}

static void test_flicker_changes_the_frame_mean(void **state)
{
    double sd[2];
    for (int k = 0; k < 2; k++) {
        sim_params p;
        timed(&p, 0);
        p.camera.gain_flicker = k ? 0.05 : 0;
        sim_fixture f;
        assert_int_equal(sim_fixture_open(&f, &p), 0);
        double s = 0, s2 = 0;
        for (int i = 0; i < 12; i++) {
            assert_int_equal(sim_render(f.w, &f.f), MV_OK);
            double m = frame_mean(&f);
            s += m;
            s2 += m * m;
        }
        double mean = s / 12;
        sd[k] = sqrt(fmax(0, s2 / 12 - mean * mean)) / mean;
        sim_fixture_close(&f);
    }
    print_message("relative std of the frame mean: %.4f without flicker, %.4f with 0.05\n", sd[0], sd[1]);
    assert_true(sd[0] < 1e-6);
    assert_true(sd[1] > 0.02 && sd[1] < 0.09);
}

static void test_vignetting_darkens_the_corners(void **state)
{
    sim_params p0, p1;
    timed(&p0, 0);
    p1 = p0;
    p1.camera.vignetting = 0.3;
    sim_fixture a, b;
    assert_int_equal(sim_fixture_open(&a, &p0), 0);
    assert_int_equal(sim_fixture_open(&b, &p1), 0);
    assert_int_equal(sim_render(a.w, &a.f), MV_OK);
    assert_int_equal(sim_render(b.w, &b.f), MV_OK);
    double ca = 0, cb = 0, ma = 0, mb = 0;
    for (int y = 0; y < 8; y++)
        for (int x = 0; x < 8; x++) {
            ca += a.f.grey[(size_t)(a.height - 1 - y) * a.width + a.width - 1 - x];
            cb += b.f.grey[(size_t)(a.height - 1 - y) * a.width + a.width - 1 - x];
            ma += a.f.grey[(size_t)(a.height / 2 + y) * a.width + a.width / 2 + x];
            mb += b.f.grey[(size_t)(a.height / 2 + y) * a.width + a.width / 2 + x];
        }
    assert_true(ca > 100);
    assert_near(cb / ca, 0.72, 0.05); /* 8 px in from the corner: a little under the full 0.3 */
    assert_near(mb / ma, 1.0, 0.02);
    sim_fixture_close(&a);
    sim_fixture_close(&b);
}

static void test_drops_are_counted(void **state)
{
    sim_params p;
    timed(&p, 30);
    p.camera.drop_rate = 0.3;
    sim_fixture f;
    assert_int_equal(sim_fixture_open(&f, &p), 0);
    uint64_t prev = 0, gaps = 0;
    for (int i = 0; i < 150; i++) {
        assert_int_equal(sim_step(f.w, 1.0 / 30), MV_OK);
        assert_int_equal(sim_render(f.w, &f.f), MV_OK);
        if (i > 0) {
            assert_true(f.f.seq > prev);
            gaps += f.f.seq - prev - 1;
        }
        prev = f.f.seq;
    }
    double rate = (double)sim_frames_dropped(f.w) / (double)(prev + 1);
    print_message("dropped %llu of %llu ticks (%.3f), %llu gaps in seq\n",
                  (unsigned long long)sim_frames_dropped(f.w), (unsigned long long)prev + 1, rate,
                  (unsigned long long)gaps);
    assert_true(rate > 0.2 && rate < 0.4);
    assert_true(gaps + 2 >= sim_frames_dropped(f.w));
    sim_fixture_close(&f);
}

static void test_the_real_camera_is_deterministic_per_seed(void **state)
{
    sim_fixture f[2];
    for (int k = 0; k < 2; k++) {
        sim_params p;
        sim_test_params(&p, 2);
        p.camera.profile = SIM_CAM_SR300;
        p.arm.servo_model = SIM_SERVO_POSITION;
        p.arm.tool = SIM_TOOL_PENCIL;
        assert_int_equal(sim_fixture_open(&f[k], &p), 0);
        double goal[SIM_ARM_JOINTS] = {0.1, 0.05, 0.25, 0.3, 0.1};
        assert_int_equal(sim_set_goal(f[k].w, 0, goal), MV_OK);
        assert_int_equal(sim_step(f[k].w, 0.3), MV_OK);
        assert_int_equal(sim_render(f[k].w, &f[k].f), MV_OK);
        assert_int_equal(sim_render(f[k].w, &f[k].f), MV_OK);
    }
    size_t n = (size_t)f[0].width * f[0].height;
    assert_memory_equal(f[0].f.rgb, f[1].f.rgb, 3 * n);
    assert_memory_equal(f[0].f.depth_mm, f[1].f.depth_mm, 2 * n);
    assert_near(f[0].f.stamp_s, f[1].f.stamp_s, 0);
    sim_fixture_close(&f[0]);
    sim_fixture_close(&f[1]);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_latency_shows_the_world_as_it_was),
        cmocka_unit_test(test_exposure_blurs_a_moving_edge_by_speed_times_exposure),
        cmocka_unit_test(test_rolling_shutter_shows_lower_rows_later),
        cmocka_unit_test(test_a_still_scene_is_not_blurred),
        cmocka_unit_test(test_the_vector_kernels_give_the_portable_bytes),
        cmocka_unit_test(test_flicker_changes_the_frame_mean),
        cmocka_unit_test(test_vignetting_darkens_the_corners),
        cmocka_unit_test(test_drops_are_counted),
        cmocka_unit_test(test_the_real_camera_is_deterministic_per_seed),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
