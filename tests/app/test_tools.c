/* The tools a person runs on a log afterwards (tools/log-summary,
 * tools/plot-run, tools/lcm-spy) and the generated Java classes, run on
 * logs this test records. */
#include "mv_test.h"

#include <dirent.h>
#include <signal.h>
#include <time.h>

#include <lcm/lcm.h>

#include "app/telemetry.h"
#include "mavric/mavric_servo_step_v1_t.h"
#include "test_telemetry_util.h"

static char dir[128];
static char rec_log[300]; /* a recognize run with --log-frames */

static int setup(void **state)
{
    setenv("MAVRIC_BUILD", tu_build(), 1); /* the tools find the generated classes there */
    tu_tmpdir(dir, sizeof dir, "tools");
    char cmd[900];
    snprintf(cmd, sizeof cmd, "%s recognize --scenario scenarios/default.ini --steps 20 --log-frames --no-pictures "
                              "--out %s/rec >/dev/null 2>&1", tu_bin(), dir);
    if (tu_sh(cmd) != 0)
        return -1;
    snprintf(rec_log, sizeof rec_log, "%s/rec/log.lcm", dir);
    return 0;
}

static int teardown(void **state)
{
    tu_rmdir(dir);
    return 0;
}

/* Runs cmd with stdout and stderr into dir/out.txt; returns the exit status. */
static int run(const char *fmt, const char *a, const char *b)
{
    char cmd[3400], line[3000];
    snprintf(line, sizeof line, fmt, a, b);
    snprintf(cmd, sizeof cmd, "%s >%s/out.txt 2>&1", line, dir);
    return tu_sh(cmd);
}

static int out_has(const char *needle)
{
    char path[300];
    snprintf(path, sizeof path, "%s/out.txt", dir);
    return tu_file_has(path, needle);
}

static void expect_out(const char *needle)
{
    if (!out_has(needle)) {
        char path[300];
        snprintf(path, sizeof path, "%s/out.txt", dir);
        char *s = tu_slurp(path, NULL);
        fail_msg("output lacks '%s':\n%s", needle, s ? s : "(none)");
    }
}

static int is_png(const char *path)
{
    long n;
    char *s = tu_slurp(path, &n);
    int ok = s && n > 1000 && memcmp(s, "\x89PNG", 4) == 0;
    free(s);
    return ok;
}

static void test_that_every_tool_answers_help(void **state)
{
    assert_int_equal(run("tools/log-summary --help%s%s", "", ""), 0);
    expect_out("usage: log-summary");
    assert_int_equal(run("tools/plot-run --help%s%s", "", ""), 0);
    expect_out("usage: plot-run");
    assert_int_equal(run("tools/lcm-spy --help%s%s", "", ""), 0);
    expect_out("lcm-spy");
}

/* The count column of `channel`'s row in log-summary's table, or -1. */
static int summary_count(const char *channel, char *type, size_t type_len)
{
    char path[300];
    snprintf(path, sizeof path, "%s/out.txt", dir);
    char *s = tu_slurp(path, NULL), *line = s;
    int count = -1;
    while (line && *line) {
        char ch[64], ty[64];
        int n;
        if (sscanf(line, "%63s %63s %d", ch, ty, &n) == 3 && !strcmp(ch, channel)) {
            snprintf(type, type_len, "%s", ty);
            count = n;
            break;
        }
        line = strchr(line, '\n');
        line = line ? line + 1 : NULL;
    }
    free(s);
    return count;
}

static void test_that_log_summary_lists_channels_counts_and_rates(void **state)
{
    char type[64];
    assert_int_equal(run("tools/log-summary %s%s", rec_log, ""), 0);
    assert_int_equal(summary_count("MAVRIC_ACTION", type, sizeof type), 20);
    assert_string_equal(type, "action_t");
    assert_int_equal(summary_count("MAVRIC_GREY", type, sizeof type), 21);
    assert_string_equal(type, "image_t");
    assert_int_equal(summary_count("MAVRIC_MRCP", type, sizeof type), 1);
    expect_out("rate_hz");
    expect_out("run time (the messages' utime): 0.000 to 4.000 s");
    expect_out("phases: explore");
}

static void test_that_plot_run_draws_a_recognize_run_and_says_what_it_skipped(void **state)
{
    char out[300], png[400];
    snprintf(out, sizeof out, "%s/plots", dir);
    assert_int_equal(run("tools/plot-run %s --out %s", rec_log, out), 0);
    const char *drawn[] = {"responsiveness.png", "mrcp.png", "actions.png"};
    for (int i = 0; i < 3; i++) {
        snprintf(png, sizeof png, "%s/%s", out, drawn[i]);
        if (!is_png(png))
            fail_msg("%s was not written", png);
    }
    expect_out("skipped servo.png: no MAVRIC_SERVO");
}

/* A servo log made here: two goals, the error shrinking, one re-initialisation. */
static void test_that_plot_run_draws_servo_error_and_step_per_goal(void **state)
{
    char path[300], url[320], out[300], png[400];
    snprintf(path, sizeof path, "%s/servo.lcm", dir);
    snprintf(url, sizeof url, "file://%s?mode=w", path);
    mv_telemetry *t;
    assert_int_equal(telemetry_open(url, &t), MV_OK);
    double vel[2] = {0.01, -0.01}, J[4] = {100, 0, 0, 100};
    for (int g = 0; g < 2; g++)
        for (int k = 0; k < 30; k++) {
            double err = 80.0 * (k < 10 ? 1.0 : 0.9 - 0.028 * (k - 10)) + 1, G[2] = {300 + 40 * g, 200},
                   S[2] = {G[0] - err, 200};
            telemetry_servo s = {.step = k, .goal_index = g, .m = 2, .dof = 2, .goal = G, .mrcp = S,
                                 .err_px = err, .moved_px = 2.0, .jacobian = J, .vel_rad_s = vel, .step_s = 0.2,
                                 .verdict = k == 5 ? 1 : (k == 29 ? 3 : 2), .points_tracked = 15};
            telemetry_servo_step(t, 0.2 * (30 * g + k), &s);
            telemetry_action(t, 0.2 * (30 * g + k), k, 0, 2, vel, 0.2);
        }
    telemetry_close(t);
    snprintf(out, sizeof out, "%s/servo-plots", dir);
    assert_int_equal(run("tools/plot-run %s --out %s", path, out), 0);
    snprintf(png, sizeof png, "%s/servo.png", out);
    assert_true(is_png(png));
    snprintf(png, sizeof png, "%s/mrcp.png", out);
    assert_true(is_png(png));
    expect_out("skipped responsiveness.png");
}

static void test_that_the_tools_refuse_a_truncated_or_foreign_log(void **state)
{
    long n = 0;
    char *s = tu_slurp(rec_log, &n);
    assert_non_null(s);
    char cut[300];
    snprintf(cut, sizeof cut, "%s/cut.lcm", dir);
    assert_true(tu_write(cut, s, n - 1000));
    free(s);
    assert_int_equal(run("tools/log-summary %s%s", cut, ""), 2);
    expect_out("truncated");
    assert_int_equal(run("tools/plot-run %s%s", cut, ""), 2);
    expect_out("truncated");
    assert_int_equal(run("tools/log-summary %s%s", "scenarios/default.ini", ""), 2);
    expect_out("not an LCM log");
}

/* The Java classes load and decode a real log: a tiny program compiled against
 * BUILD/mavric_types.jar decodes every MAVRIC event with its class. */
static void test_that_the_java_classes_load_and_decode_a_log(void **state)
{
    char src[300], jar[600], cp[800], cmd[2600];
    snprintf(src, sizeof src, "%s/Decode.java", dir);
    const char *java =
        "import java.io.*;\n"
        "public class Decode {\n"
        "  public static void main(String[] a) throws Exception {\n"
        "    lcm.logging.Log log = new lcm.logging.Log(a[0], \"r\");\n"
        "    java.util.Map<String, String> types = java.util.Map.of(\"MAVRIC_ACTION\", \"action_t\",\n"
        "      \"MAVRIC_FRAME\", \"frame_header_t\", \"MAVRIC_GREY\", \"image_t\", \"MAVRIC_DEPTH\", \"image_t\",\n"
        "      \"MAVRIC_PHASE\", \"phase_t\", \"MAVRIC_MRCP\", \"mrcp_t\", \"MAVRIC_RECOG_COARSE\", \"recog_particles_t\",\n"
        "      \"MAVRIC_RECOG_FINE\", \"recog_particles_t\", \"MAVRIC_CONTROL_POINTS\", \"control_points_t\");\n"
        "    int n = 0, skipped = 0;\n"
        "    while (true) {\n"
        "      lcm.logging.Log.Event e;\n"
        "      try { e = log.readNext(); } catch (EOFException x) { break; }\n"
        "      String t = types.get(e.channel);\n"
        "      if (t == null) { skipped++; continue; }\n"
        "      Class<?> c = Class.forName(\"mavric.\" + t);\n"
        "      c.getConstructor(byte[].class).newInstance((Object) e.data);\n"
        "      n++;\n"
        "    }\n"
        "    System.out.println(\"decoded \" + n + \" skipped \" + skipped);\n"
        "  }\n"
        "}\n";
    assert_true(tu_write(src, java, (long)strlen(java)));
    snprintf(jar, sizeof jar, "%s/mavric_types.jar", tu_build());
    snprintf(cp, sizeof cp, "%s:/usr/share/java/lcm.jar", jar);
    snprintf(cmd, sizeof cmd, "javac -nowarn -cp %s -d %s %s && java -cp %s:%s Decode %s", cp, dir, src, cp, dir,
             rec_log);
    assert_int_equal(run("%s%s", cmd, ""), 0);
    /* 3 phases, 21 x (header, grey, depth), 20 actions, coarse, fine, MRCP, control points */
    expect_out("decoded 90 skipped ");
}

/* A log written before MAVRIC_SERVO carried the servoed point
 * (servo_step_v1_t, no point_kind / point_link) still reads: as the MRCP. */
static void test_that_a_servo_log_from_before_the_point_fields_still_reads(void **state)
{
    char path[300], url[400];
    snprintf(path, sizeof path, "%s/servo-v1.lcm", dir);
    snprintf(url, sizeof url, "file://%s?mode=w", path);
    lcm_t *l = lcm_create(url);
    assert_non_null(l);
    double G[2] = {300, 200}, S[2] = {290, 200}, r0[2] = {1, 0}, r1[2] = {0, 1}, *J[2] = {r0, r1}, vel[2] = {0.1, 0};
    for (int k = 0; k < 5; k++) {
        mavric_servo_step_v1_t m = {.utime = 200000 * k, .step = k, .m = 2, .dof = 2, .goal = G, .mrcp = S,
                                    .err_px = 10, .jacobian = J, .vel_rad_s = vel, .step_s = 0.2, .verdict = 2,
                                    .points_tracked = 15};
        assert_int_equal(mavric_servo_step_v1_t_publish(l, "MAVRIC_SERVO", &m), 0);
    }
    lcm_destroy(l);
    assert_int_equal(run("tools/log-summary %s%s", path, ""), 0);
    expect_out("MAVRIC_SERVO             servo_step_t");
    expect_out("5 events");
}

static int count_lcmtypes(void)
{
    DIR *d = opendir("lcmtypes");
    int n = 0;
    struct dirent *e;
    while (d && (e = readdir(d)))
        n += strstr(e->d_name, ".lcm") != NULL;
    if (d)
        closedir(d);
    return n;
}

/* lcm-spy under Xvfb, reading the recorded log through Java LCM's file://
 * provider (no network): it starts, finds every MAVRIC type, stays up. */
static void test_that_lcm_spy_starts_headless_and_finds_every_mavric_type(void **state)
{
    char cmd[1600], out[300];
    snprintf(out, sizeof out, "%s/spy.txt", dir);
    snprintf(cmd, sizeof cmd,
             /* its own process group, so that stopping it stops Xvfb and java with it, and nothing else */
             "setsid xvfb-run -a -s '-screen 0 1024x768x24' tools/lcm-spy --lcm-url='file://%s' >%s 2>&1 & pid=$!; "
             /* up to 20 s for the JVM to start (a loaded machine), then it must stay up 2 s */
             "for i in $(seq 40); do grep -q 'LCM types' %s && break; sleep 0.5; done; sleep 2; "
             "if kill -0 $pid 2>/dev/null; then up=0; else up=1; fi; "
             "{ /bin/kill -TERM -- -$pid || kill -TERM -$pid; } 2>/dev/null; wait $pid 2>/dev/null; exit $up",
             rec_log, out, out);
    assert_int_equal(tu_sh(cmd), 0);
    char *s = tu_slurp(out, NULL);
    assert_non_null(s);
    char *found = strstr(s, "Found ");
    int types = found ? atoi(found + 6) : -1;
    if (types < count_lcmtypes())
        fail_msg("lcm-spy found %d LCM types, lcmtypes/ has %d:\n%s", types, count_lcmtypes(), s);
    free(s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_that_every_tool_answers_help),
        cmocka_unit_test(test_that_log_summary_lists_channels_counts_and_rates),
        cmocka_unit_test(test_that_plot_run_draws_a_recognize_run_and_says_what_it_skipped),
        cmocka_unit_test(test_that_plot_run_draws_servo_error_and_step_per_goal),
        cmocka_unit_test(test_that_the_tools_refuse_a_truncated_or_foreign_log),
        cmocka_unit_test(test_that_a_servo_log_from_before_the_point_fields_still_reads),
        cmocka_unit_test(test_that_the_java_classes_load_and_decode_a_log),
        cmocka_unit_test(test_that_lcm_spy_starts_headless_and_finds_every_mavric_type),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
