/* Telemetry: every message type goes through a file:// log and decodes with
 * the generated C types; lcm-logplayer replays a log into a file:// consumer
 * unchanged; a sink that fails every write (a full disk) does not slow a
 * control loop, and says that it fails (telemetry_failing: the controller
 * then stops the arm, tests/control/test_faults.c). */
#include "mv_test.h"

#include <lcm/lcm.h>
#include <math.h>
#include <time.h>
#include <unistd.h>

#include "app/log_reader.h"
#include "app/run_info.h"
#include "app/scenario.h"
#include "app/telemetry.h"
#include "common/mv_clock.h"
#include "mavric/mavric_action_t.h"
#include "mavric/mavric_fault_t.h"
#include "mavric/mavric_frame_header_t.h"
#include "mavric/mavric_image_t.h"
#include "mavric/mavric_phase_t.h"
#include "mavric/mavric_run_info_t.h"
#include "mavric/mavric_servo_step_t.h"
#include "test_telemetry_util.h"

enum { W = 32, H = 24 };

/* One of each message, with known values. */
static void publish_all(mv_telemetry *t, const mv_scenario *sc, const recog_params *rp)
{
    static uint8_t grey[W * H];
    static uint16_t depth[W * H];
    for (int i = 0; i < W * H; i++) {
        grey[i] = (uint8_t)(i * 7);
        depth[i] = (uint16_t)(500 + i);
    }
    char *argv[] = {"recognize", "--scenario", "scenarios/default.ini", "--top-k", "9"};
    telemetry_run_info(t, "recognize", 5, argv, sc, W, H, 5, 1, rp);
    telemetry_phase(t, 0.0, "explore", "default");
    mv_frame f = {.grey = grey, .depth_mm = depth, .stamp_s = 0.25, .seq = 7, .dropped = 1};
    telemetry_frame(t, 0.25, &f, W, H, 1, 1);
    double vel[5] = {0.1, -0.2, 0.3, -0.4, 0.5};
    telemetry_action(t, 0.25, 3, 0, 5, vel, 0.2);
    double G[3] = {320, 240, 600}, S[3] = {300.5, 250.25, 610}, J[3 * 2] = {1, 2, 3, 4, 5, 6}, a[2] = {0.01, -0.02};
    telemetry_servo s = {.step = 4, .goal_index = 1, .m = 3, .dof = 2, .goal = G, .mrcp = S, .err_px = 22.4,
                         .moved_px = 1.5, .jacobian = J, .vel_rad_s = a, .step_s = 0.2, .verdict = 2,
                         .reinits = 1, .points_tracked = 14};
    telemetry_servo_step(t, 0.5, &s);
    telemetry_fault(t, 0.75, "robot", "overload");
}

static void test_that_every_message_round_trips_through_a_file_log(void **state)
{
    char dir[128], path[256], url[300];
    tu_tmpdir(dir, sizeof dir, "tel");
    snprintf(path, sizeof path, "%s/all.lcm", dir);
    snprintf(url, sizeof url, "file://%s?mode=w", path);
    mv_scenario sc;
    assert_int_equal(scenario_load("scenarios/default.ini", &sc, NULL, 0), MV_OK);
    recog_params rp = recog_params_default();
    rp.top_k = 9;
    rp.resp.seed = 0xFEDCBA9876543210ull; /* beyond a double's 53 bits: must survive as text */
    rp.grid_spacing_px = 1.0 / 3.0;
    mv_telemetry *t;
    assert_int_equal(telemetry_open(url, &t), MV_OK);
    publish_all(t, &sc, &rp);
    assert_int_equal(telemetry_failures(t), 0);
    telemetry_close(t);

    char err[512];
    log_reader *r;
    assert_int_equal(log_reader_open(path, &r, err, sizeof err), MV_OK);
    const char *want[] = {"MAVRIC_RUN_INFO", "MAVRIC_PHASE", "MAVRIC_FRAME", "MAVRIC_GREY", "MAVRIC_DEPTH",
                          "MAVRIC_ACTION", "MAVRIC_SERVO", "MAVRIC_FAULT"};
    log_event ev;
    int n = 0;
    while (log_reader_next(r, &ev) == 1) {
        assert_true(n < 8);
        assert_string_equal(ev.channel, want[n]);
        if (n == 0) {
            mavric_run_info_t m;
            assert_int_equal(log_check_type(r, &ev, __mavric_run_info_t_get_hash(), "run_info_t"), MV_OK);
            assert_true(mavric_run_info_t_decode(ev.data, 0, ev.size, &m) == ev.size);
            assert_string_equal(m.command, "recognize");
            assert_int_equal(m.argc, 4); /* the command name itself is not repeated */
            assert_string_equal(m.argv[3], "9");
            assert_true(strstr(m.scenario_ini, "[") != NULL);
            assert_int_equal(m.width, W);
            recog_params back;
            assert_int_equal(run_info_to_recog(m.nparams, m.param_names, m.param_values, &back, err, sizeof err),
                             MV_OK);
            assert_int_equal(back.top_k, 9);
            assert_true(back.resp.seed == rp.resp.seed);
            assert_true(back.grid_spacing_px == rp.grid_spacing_px); /* bit for bit */
            assert_true(back.lk.min_eig == rp.lk.min_eig);
            /* A missing parameter is an error, never a silent default. */
            assert_int_equal(run_info_to_recog(m.nparams - 1, m.param_names, m.param_values, &back, err, sizeof err),
                             MV_ERR_ARG);
            assert_non_null(strstr(err, "does not record"));
            mavric_run_info_t_decode_cleanup(&m);
        } else if (n == 3 || n == 4) {
            mavric_image_t m;
            assert_true(mavric_image_t_decode(ev.data, 0, ev.size, &m) == ev.size);
            assert_int_equal(m.seq, 7);
            assert_int_equal(m.width, W);
            if (n == 3) {
                assert_int_equal(m.format, MAVRIC_IMAGE_T_FORMAT_GREY8);
                assert_int_equal(m.data[5], 35);
            } else {
                uint16_t d;
                memcpy(&d, m.data + 2 * 10, 2);
                assert_int_equal(m.format, MAVRIC_IMAGE_T_FORMAT_DEPTH16_MM);
                assert_int_equal(d, 510);
            }
            mavric_image_t_decode_cleanup(&m);
        } else if (n == 5) {
            mavric_action_t m;
            assert_true(mavric_action_t_decode(ev.data, 0, ev.size, &m) == ev.size);
            assert_int_equal(m.step, 3);
            assert_true(m.vel_rad_s[2] == 0.3);
            assert_int_equal(m.utime, 250000);
            mavric_action_t_decode_cleanup(&m);
        } else if (n == 6) {
            mavric_servo_step_t m;
            assert_true(mavric_servo_step_t_decode(ev.data, 0, ev.size, &m) == ev.size);
            assert_int_equal(m.m, 3);
            assert_int_equal(m.dof, 2);
            assert_true(m.mrcp[1] == 250.25);
            assert_true(m.jacobian[2][1] == 6.0);
            assert_int_equal(m.verdict, MAVRIC_SERVO_STEP_T_VERDICT_MOVE);
            assert_int_equal(m.points_tracked, 14);
            mavric_servo_step_t_decode_cleanup(&m);
        } else if (n == 7) {
            mavric_fault_t m;
            assert_true(mavric_fault_t_decode(ev.data, 0, ev.size, &m) == ev.size);
            assert_string_equal(m.what, "overload");
            mavric_fault_t_decode_cleanup(&m);
        }
        n++;
    }
    assert_int_equal(n, 8);
    log_reader_close(r);
    tu_rmdir(dir);
}

/* Decodes one event with the generated type its channel carries; 1 if it did. */
static int decodes(const log_event *ev)
{
#define TRY(ch, T)                                                                                 \
    if (!strcmp(ev->channel, ch)) {                                                                \
        T m;                                                                                       \
        int ok = T##_decode(ev->data, 0, ev->size, &m) == ev->size;                                \
        if (ok)                                                                                    \
            T##_decode_cleanup(&m);                                                                \
        return ok;                                                                                 \
    }
    TRY("MAVRIC_RUN_INFO", mavric_run_info_t)
    TRY("MAVRIC_PHASE", mavric_phase_t)
    TRY("MAVRIC_FRAME", mavric_frame_header_t)
    TRY("MAVRIC_GREY", mavric_image_t)
    TRY("MAVRIC_DEPTH", mavric_image_t)
    TRY("MAVRIC_ACTION", mavric_action_t)
    TRY("MAVRIC_SERVO", mavric_servo_step_t)
    TRY("MAVRIC_FAULT", mavric_fault_t)
#undef TRY
    return 0;
}

static void test_that_lcm_logplayer_replays_a_log_into_a_file_consumer_unchanged(void **state)
{
    char dir[128], in[256], out[256], cmd[900], err[512];
    tu_tmpdir(dir, sizeof dir, "tel");
    snprintf(in, sizeof in, "%s/in.lcm", dir);
    snprintf(out, sizeof out, "%s/out.lcm", dir);
    snprintf(cmd, sizeof cmd, "file://%s?mode=w", in);
    mv_scenario sc;
    assert_int_equal(scenario_load("scenarios/default.ini", &sc, NULL, 0), MV_OK);
    recog_params rp = recog_params_default();
    mv_telemetry *t;
    assert_int_equal(telemetry_open(cmd, &t), MV_OK);
    for (int i = 0; i < 3; i++)
        publish_all(t, &sc, &rp);
    telemetry_close(t);

    /* -s 1000: the log spans milliseconds; the consumer is a file, never the network. */
    snprintf(cmd, sizeof cmd, "lcm-logplayer -s 1000 --lcm-url='file://%s?mode=w' '%s' >%s/player.txt 2>&1", out, in,
             dir);
    assert_int_equal(tu_sh(cmd), 0);

    log_reader *a, *b;
    assert_int_equal(log_reader_open(in, &a, err, sizeof err), MV_OK);
    assert_int_equal(log_reader_open(out, &b, err, sizeof err), MV_OK);
    log_event ea, eb;
    int n = 0, ra, rb;
    while ((ra = log_reader_next(a, &ea)) == 1) {
        rb = log_reader_next(b, &eb);
        assert_int_equal(rb, 1);
        assert_string_equal(ea.channel, eb.channel);
        assert_int_equal(ea.size, eb.size);
        assert_memory_equal(ea.data, eb.data, (size_t)ea.size);
        if (!decodes(&eb))
            fail_msg("event %d on %s did not decode after playback", n, eb.channel);
        n++;
    }
    assert_int_equal(ra, 0);
    assert_int_equal(log_reader_next(b, &eb), 0);
    assert_int_equal(n, 24);
    log_reader_close(a);
    log_reader_close(b);
    tu_rmdir(dir);
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* A 100 Hz loop publishing a 320x240 frame (grey and depth), an action and a
 * servo step per tick. Returns the 90th percentile of the time spent
 * publishing in one tick (the odd preempted tick of a busy 2-core machine is
 * not the sink's doing) and the loop's total time. */
static void control_loop(mv_telemetry *t, int ticks, double *p90_s, double *total_s)
{
    enum { VW = 320, VH = 240 };
    static uint8_t grey[VW * VH];
    static uint16_t depth[VW * VH];
    mv_frame f = {.grey = grey, .depth_mm = depth};
    double vel[5] = {0.1, 0.1, 0.1, 0.1, 0.1}, G[2] = {1, 2}, S[2] = {3, 4};
    telemetry_servo s = {.m = 2, .dof = 5, .goal = G, .mrcp = S, .vel_rad_s = vel, .step_s = 0.01};
    const double period_s = 0.01;
    double t0 = now_s(), spent_s[100];
    assert_true(ticks <= 100);
    for (int i = 0; i < ticks; i++) {
        double a = now_s();
        f.seq = (uint64_t)i;
        telemetry_frame(t, i * period_s, &f, VW, VH, 1, 1);
        telemetry_action(t, i * period_s, i, 0, 5, vel, period_s);
        s.step = i;
        telemetry_servo_step(t, i * period_s, &s);
        spent_s[i] = now_s() - a;
        /* Sleep to the next tick, as a control loop does. */
        double next = t0 + (i + 1) * period_s, left = next - now_s();
        if (left > 0) {
            struct timespec ts = {0, (long)(left * 1e9)};
            nanosleep(&ts, NULL);
        }
    }
    *total_s = now_s() - t0;
    qsort(spent_s, (size_t)ticks, sizeof *spent_s, cmp_double);
    *p90_s = spent_s[(ticks * 9) / 10];
}

/* A failing sink must cost the loop nothing: /dev/full accepts the open and refuses
 * every write with ENOSPC, a full disk on any Linux, with no network and
 * nothing outside the machine involved (no multicast, not even ttl=0). A
 * slow or failing write on the publishing thread would show here at once. */
static void test_that_a_full_disk_neither_stops_nor_slows_a_control_loop(void **state)
{
    mv_telemetry *t;
    double p90_ok, total_ok, p90, total;
    /* A busy machine's scheduler can stretch one loop's ticks (a shared
     * 2-core machine gave 2.84 ms against 0.18 ms once): the pair is
     * measured again, up to three times, until the comparison holds. A
     * sink that slows the loop does so every time. */
    for (int attempt = 0; attempt < 3; attempt++) {
        /* The same loop into a working file log, for comparison. */
        char dir[64], url[128];
        tu_tmpdir(dir, sizeof dir, "telemetry-ok");
        snprintf(url, sizeof url, "file://%s/ok.lcm?mode=w", dir);
        assert_int_equal(telemetry_open(url, &t), MV_OK);
        control_loop(t, 100, &p90_ok, &total_ok);
        telemetry_close(t);
        tu_rmdir(dir);

        assert_int_equal(telemetry_open("file:///dev/full?mode=w", &t), MV_OK);
        control_loop(t, 100, &p90, &total);
        const char *why = telemetry_failing(t);
        if (!why || !strstr(why, "/dev/full cannot be written: No space left on device"))
            fail_msg("a log on a full disk is not said to fail: %s", why ? why : "(NULL)");
        telemetry_close(t); /* reports the lost log on stderr */
        print_message("full disk: 90%% of ticks published in %.2f ms (working log: %.2f ms), 100 ticks in %.3f s\n",
                      1e3 * p90, 1e3 * p90_ok, total);
        if (p90 <= 1.5 * p90_ok + 0.001 && total < 1.0 * 1.1)
            break;
    }
    /* Every write(2) fails with ENOSPC and is seen at once (the log is
     * written event by event, not through LCM's file provider, which drops
     * write errors). The failing sink costs no more than a working one and
     * the loop kept its 100 Hz. */
    assert_true(p90 <= 1.5 * p90_ok + 0.001);
    assert_true(p90 < 0.010);
    assert_true(total < 1.0 * 1.1);
}

/* An unreachable LCM URL: LCM's TCP provider on a loopback port with no
 * server. Every publish is refused; the loop keeps its rate because the
 * publisher thread, not the loop, meets the sink; the losses are counted. */
static void test_that_an_unreachable_lcm_url_neither_stops_nor_slows_a_control_loop(void **state)
{
    /* The same loop into a working in-process sink, for comparison (a fixed
     * 2 ms failed under qemu, where the working sink is slower too). */
    mv_telemetry *t;
    double p90_ok, total_ok, p90, total;
    unsigned long lost = 0;
    /* Measured again up to three times, as the full disk's test is. */
    for (int attempt = 0; attempt < 3; attempt++) {
        assert_int_equal(telemetry_open("memq://", &t), MV_OK);
        control_loop(t, 100, &p90_ok, &total_ok);
        telemetry_close(t);

        char url[64];
        snprintf(url, sizeof url, "tcpq://127.0.0.1:%d", tu_closed_loopback_port());
        assert_int_equal(telemetry_open(url, &t), MV_OK);
        control_loop(t, 100, &p90, &total);
        lost = telemetry_failures(t);
        assert_non_null(telemetry_failing(t));
        telemetry_close(t);
        print_message("unreachable %s: 90%% of ticks published in %.2f ms (working sink: %.2f ms), 100 ticks in "
                      "%.3f s, %lu lost\n", url, 1e3 * p90, 1e3 * p90_ok, total, lost);
        if (lost > 0 && p90 <= 1.5 * p90_ok + 0.001 && total < 1.0 * 1.1)
            break;
    }
    assert_true(lost > 0);                    /* not silent */
    assert_true(p90 <= 1.5 * p90_ok + 0.001); /* the loop only queues, as with a working sink */
    assert_true(p90 < 0.010);
    assert_true(total < 1.0 * 1.1);
}

static void test_that_a_null_telemetry_publishes_nothing_and_never_fails(void **state)
{
    mv_telemetry *t = telemetry_null();
    double p90, total;
    control_loop(t, 10, &p90, &total);
    assert_int_equal(telemetry_failures(t), 0);
    telemetry_close(t);
}

static void test_that_a_url_lcm_cannot_open_is_refused_at_open(void **state)
{
    mv_telemetry *t = NULL;
    assert_int_equal(telemetry_open("file:///nonexistent-dir/x.lcm?mode=w", &t), MV_ERR_IO);
    assert_null(t);
    assert_int_equal(telemetry_open("nosuchprovider://", &t), MV_ERR_IO);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_that_every_message_round_trips_through_a_file_log),
        cmocka_unit_test(test_that_lcm_logplayer_replays_a_log_into_a_file_consumer_unchanged),
        cmocka_unit_test(test_that_a_full_disk_neither_stops_nor_slows_a_control_loop),
        cmocka_unit_test(test_that_an_unreachable_lcm_url_neither_stops_nor_slows_a_control_loop),
        cmocka_unit_test(test_that_a_null_telemetry_publishes_nothing_and_never_fails),
        cmocka_unit_test(test_that_a_url_lcm_cannot_open_is_refused_at_open),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
