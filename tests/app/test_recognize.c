/* mavric recognize end to end on short simulated runs (30 steps at 320x240):
 * the JSON line and its evaluation, the pictures and particles, the
 * baseline, --control distractor, and bad input as exit status 2 with one
 * message. Runs the binary ($MAVRIC_BIN, else build/mavric). */
#include "mv_test.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "cmd_run.h"

static char dir[256];
static char small_ini[300], distractor_ini[300];

static void write_ini(const char *path, const char *extra)
{
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    /* 320x240 with the default field of view: half the focal length and centre. */
    fprintf(f, "[scene]\nseed = 1\n[camera]\nwidth = 320\nheight = 240\nfx = 310.7\nfy = 310.7\ncx = 151.6\ncy = 119.05\n%s", extra);
    fclose(f);
}

static int setup(void **state)
{
    snprintf(dir, sizeof dir, "/tmp/mv-test-recognize-%d", (int)getpid());
    mkdir(dir, 0755);
    snprintf(small_ini, sizeof small_ini, "%s/small.ini", dir);
    snprintf(distractor_ini, sizeof distractor_ini, "%s/two.ini", dir);
    write_ini(small_ini, "[robot]\ntool = marker\n");
    write_ini(distractor_ini, "[distractor]\nenabled = 1\nseed = 1001\n");
    return 0;
}

static int teardown(void **state)
{
    char cmd[400];
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    return system(cmd) == 0 ? 0 : 0;
}

/* The number after "key": in a JSON line (no nesting needed here). */
static double json_num(const char *json, const char *key)
{
    char pat[64];
    snprintf(pat, sizeof pat, "\"%s\":", key);
    const char *p = strstr(json, pat);
    if (!p)
        fail_msg("no %s in %s", key, json);
    return atof(p + strlen(pat));
}

static int file_exists(const char *name)
{
    char path[400];
    struct stat st;
    snprintf(path, sizeof path, "%s/%s", dir, name);
    return stat(path, &st) == 0 && st.st_size > 0;
}

static void test_recognize_finds_the_tool_and_reports_json(void **state)
{
    cmd_result r;
    char args[1200];
    snprintf(args, sizeof args, "recognize --scenario %s --steps 30 --noise-var 20 --out %s/run --no-log --json", small_ini, dir);
    cmd_run(&r, args);
    assert_int_equal(r.status, 0);
    assert_non_null(strstr(r.out, "\"method\":\"mavric\""));
    assert_non_null(strstr(r.out, "\"mrcp\":["));
    assert_non_null(strstr(r.out, "\"region_hit\":true"));
    assert_int_equal((int)json_num(r.out, "steps"), 30);
    assert_true(json_num(r.out, "particles_coarse") > 50);
    assert_true(json_num(r.out, "particles_fine") > 50);
    assert_true(json_num(r.out, "ee_error_cm") < 10.0);
    assert_true(json_num(r.out, "compute_ms") > 0);
    assert_non_null(strstr(r.out, "\"body_precision\":"));
    assert_non_null(strstr(r.err, "explore: step 30/30"));
    assert_true(file_exists("run/coarse.png") && file_exists("run/fine.png") && file_exists("run/mrcp.png") &&
                file_exists("run/links.png") && file_exists("run/particles.csv"));
}

/* The tip walk (--tip 1, the default) brings the MRCP from the top-K
 * particles' mean, back on the marker's body, to its felt tip. */
static void test_the_tip_walk_brings_the_mrcp_to_the_tools_tip(void **state)
{
    cmd_result r;
    char args[1200];
    double err[2];
    for (int tip = 0; tip < 2; tip++) {
        snprintf(args, sizeof args, "recognize --scenario %s --steps 30 --tip %d --out %s/tip%d --no-log --no-pictures --json",
                 small_ini, tip, dir, tip);
        cmd_run(&r, args);
        assert_int_equal(r.status, 0);
        assert_int_equal((int)json_num(r.out, "tip"), tip);
        /* The marker's walk is trusted: the JSON says the MRCP is its end. */
        assert_non_null(strstr(r.out, tip ? "\"mrcp_source\":\"tip\",\"tip_reject\":0" : "\"mrcp_source\":\"mean\""));
        err[tip] = json_num(r.out, "ee_error_cm");
    }
    /* Measured: 3.17 cm for the mean, 1.09 cm at the tip. */
    if (!(err[1] < 1.5 && err[1] < 0.6 * err[0]))
        fail_msg("MRCP error %.2f cm with the tip walk, %.2f cm without", err[1], err[0]);
}

static void test_maxmotion_runs_behind_the_same_interface(void **state)
{
    cmd_result r;
    char args[1200];
    snprintf(args, sizeof args, "recognize --scenario %s --steps 30 --method maxmotion --stages 1 --out %s/mm --no-log --no-pictures --json", small_ini, dir);
    cmd_run(&r, args);
    assert_int_equal(r.status, 0);
    assert_non_null(strstr(r.out, "\"method\":\"maxmotion\""));
    assert_int_equal((int)json_num(r.out, "particles_fine"), 0);
}

static void test_control_distractor_evaluates_against_the_driven_arm(void **state)
{
    cmd_result r;
    char args[1200];
    snprintf(args, sizeof args, "recognize --scenario %s --steps 30 --control distractor --noise-var 20 --out %s/d --no-log --no-pictures --json", distractor_ini, dir);
    cmd_run(&r, args);
    assert_int_equal(r.status, 0);
    assert_non_null(strstr(r.out, "\"control\":\"distractor\""));
    /* The MRCP lies right of centre, where arm 1 stands. */
    const char *m = strstr(r.out, "\"mrcp\":[");
    assert_non_null(m);
    assert_true(atof(m + 8) > 160);
}

static void test_bad_input_exits_2_with_one_message(void **state)
{
    cmd_result r;
    char args[1200];
    snprintf(args, sizeof args, "recognize --scenario %s --steps 0 --out %s/z --no-log", small_ini, dir);
    cmd_run(&r, args);
    assert_int_equal(r.status, 2);
    assert_non_null(strstr(r.err, "exploration too short"));
    snprintf(args, sizeof args, "recognize --scenario %s --method magic --no-log", small_ini);
    cmd_run(&r, args);
    assert_int_equal(r.status, 2);
    assert_non_null(strstr(r.err, "--method"));
    snprintf(args, sizeof args, "recognize --scenario %s --control distractor --no-log", small_ini);
    cmd_run(&r, args);
    assert_int_equal(r.status, 2);
    assert_non_null(strstr(r.err, "distractor"));
    cmd_run(&r, "recognize --scenario /nonexistent.ini --no-log");
    assert_int_equal(r.status, 2);
    cmd_run(&r, "recognize --help");
    assert_int_equal(r.status, 0);
    assert_non_null(strstr(r.out, "--noise-var"));
    assert_non_null(strstr(r.out, "--control"));
}

/* Tuning draws 14 and 7 of `mavric eval --random` (scenarios/README.md),
 * as eval writes them. */
static const char draw14_ini[] =
    "[scene]\n"
    "seed = 14\n"
    "clutter = 2\n"
    "light_dir = -0.793066, -0.600694, 0.101057\n"
    "ambient = 0.3942\n"
    "[camera]\n"
    "width = 424\n"
    "height = 240\n"
    "fx = 360.9310\n"
    "fy = 360.9310\n"
    "cx = 212.0\n"
    "cy = 120.0\n"
    "eye = -0.052728, -0.055308, 0.746323\n"
    "target = 0.283643, 0.019872, 0.241461\n"
    "up = 0.799071, 0.209440, 0.563578\n"
    "shake_rot_deg = 0.4602\n"
    "shake_trans_mm = 1.4037\n"
    "pixel_noise = 3.6936\n"
    "depth_noise_mm = 3.4593\n"
    "[robot]\n"
    "tool = none\n"
    "amputate = 2\n"
    "act_noise = 0.1663\n"
    "[explore]\n"
    "steps = 82\n";
static const char draw7_ini[] =
    "[scene]\n"
    "seed = 7\n"
    "clutter = 6\n"
    "light_dir = 0.515988, -0.581492, -0.628987\n"
    "ambient = 0.2526\n"
    "[camera]\n"
    "width = 424\n"
    "height = 240\n"
    "fx = 431.8567\n"
    "fy = 431.8567\n"
    "cx = 212.0\n"
    "cy = 120.0\n"
    "eye = 0.476558, 0.307150, 1.027509\n"
    "target = 0.185467, -0.067658, 0.146685\n"
    "up = -0.581439, -0.661511, 0.473637\n"
    "shake_rot_deg = 0.2279\n"
    "shake_trans_mm = 2.4803\n"
    "pixel_noise = 2.0013\n"
    "depth_noise_mm = 1.3451\n"
    "[robot]\n"
    "tool = none\n"
    "amputate = 0\n"
    "act_noise = 0.2086\n"
    "[explore]\n"
    "steps = 48\n";

/* The frame-0 MRCP (mrcp0: every reaching goal after a reset seeds on it)
 * judged as the last frame's is: against the end-effector on the first
 * frame (ee0_error_cm). Draw 14 (an amputated arm, 424x240): frame 0's
 * walk ran 72 px past the top K onto another surface, 13.36 cm from the
 * end-effector, where the last frame's MRCP is 1.29 cm off; the last
 * frame's MRCP carried back by the top K (recog_params.tip_first_carry)
 * replaces it. Draw 7 (no tool): frame 0's walk agrees with the carried
 * point and is kept. */
static void test_the_frame0_mrcp_is_as_good_as_the_last_frames(void **state)
{
    const char *inis[2] = {draw14_ini, draw7_ini};
    const int carried[2] = {1, 0};
    const double bound_cm[2] = {3.0, 2.0}; /* measured: 1.40 (13.36 without the carry) and 1.27 */
    for (int k = 0; k < 2; k++) {
        char path[400], args[1200];
        snprintf(path, sizeof path, "%s/draw%d.ini", dir, k);
        FILE *f = fopen(path, "w");
        assert_non_null(f);
        fputs(inis[k], f);
        fclose(f);
        cmd_result r;
        snprintf(args, sizeof args, "recognize --scenario %s --tip 1 --json --no-log --no-pictures --out %s/first%d", path,
                 dir, k);
        cmd_run(&r, args);
        assert_int_equal(r.status, 0);
        const double e0 = json_num(r.out, "ee0_error_cm"), e = json_num(r.out, "ee_error_cm");
        if ((int)json_num(r.out, "mrcp0_carried") != carried[k] || !(e0 < bound_cm[k]))
            fail_msg("draw %s: mrcp0 %.2f cm from the first frame's end-effector (carried %d), the MRCP %.2f cm",
                     k ? "7" : "14", e0, (int)json_num(r.out, "mrcp0_carried"), e);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_recognize_finds_the_tool_and_reports_json),
        cmocka_unit_test(test_the_tip_walk_brings_the_mrcp_to_the_tools_tip),
        cmocka_unit_test(test_the_frame0_mrcp_is_as_good_as_the_last_frames),
        cmocka_unit_test(test_maxmotion_runs_behind_the_same_interface),
        cmocka_unit_test(test_control_distractor_evaluates_against_the_driven_arm),
        cmocka_unit_test(test_bad_input_exits_2_with_one_message),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
