/* mavric render, run as a user runs it: what it writes, and how it refuses
 * bad input. */
#include "mv_test.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cmd_run.h"
#include "tmp_file.h"

static int count_lines(const char *path)
{
    FILE *f = fopen(path, "r");
    if (!f)
        return -1;
    int n = 0, c;
    while ((c = fgetc(f)) != EOF)
        n += c == '\n';
    fclose(f);
    return n;
}

static int file_size(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 ? (int)st.st_size : -1;
}

static void test_that_render_writes_frames_actions_ground_truth_and_a_log(void **state)
{
    cmd_result r;
    char dir[64], p[128];
    tu_tmpdir(dir, sizeof dir, "test-render");
    cmd_runf(&r, "render --scenario scenarios/pencil.ini --steps 3 --out %s --json", dir);
    if (r.status != 0)
        fail_msg("exit %d: %s", r.status, r.err);
    assert_non_null(strstr(r.out, "\"command\":\"render\""));
    assert_non_null(strstr(r.out, "\"frames\":4"));
    for (int t = 0; t <= 3; t++) {
        snprintf(p, sizeof p, "%s/rgb_%04d.png", dir, t);
        assert_true(file_size(p) > 1000);
        snprintf(p, sizeof p, "%s/depth_%04d.png", dir, t);
        assert_true(file_size(p) > 1000);
    }
    snprintf(p, sizeof p, "%s/actions.csv", dir);
    assert_int_equal(count_lines(p), 1 + 3);
    snprintf(p, sizeof p, "%s/groundtruth.csv", dir);
    assert_int_equal(count_lines(p), 1 + 4);
    snprintf(p, sizeof p, "%s/log.lcm", dir);
    assert_true(file_size(p) > 0);
    tu_rmdir(dir);
}

static void test_that_the_same_seed_renders_the_same_bytes(void **state)
{
    cmd_result r;
    char a[64], b[64], cmp[512];
    tu_tmpdir(a, sizeof a, "test-seed-a");
    tu_tmpdir(b, sizeof b, "test-seed-b");
    cmd_runf(&r, "render --scenario scenarios/default.ini --steps 2 --seed 9 --out %s --no-log", a);
    assert_int_equal(r.status, 0);
    cmd_runf(&r, "render --scenario scenarios/default.ini --steps 2 --seed 9 --out %s --no-log", b);
    assert_int_equal(r.status, 0);
    snprintf(cmp, sizeof cmp,
             "cmp -s %s/rgb_0002.png %s/rgb_0002.png && cmp -s %s/depth_0002.png %s/depth_0002.png && "
             "cmp -s %s/actions.csv %s/actions.csv",
             a, b, a, b, a, b);
    assert_int_equal(system(cmp), 0);
    tu_rmdir(a);
    tu_rmdir(b);
}

static void test_that_a_bad_scenario_is_exit_2_naming_file_and_line(void **state)
{
    const char *ini = tu_tmp_text("[robot]\ntool = pencil\ntoool = marker\n");
    char where[96], dir[64];
    tu_tmpdir(dir, sizeof dir, "test-bad");
    cmd_result r;
    cmd_runf(&r, "render --scenario %s --steps 1 --out %s", ini, dir);
    assert_int_equal(r.status, 2);
    snprintf(where, sizeof where, "%s:3:", ini);
    assert_non_null(strstr(r.err, where));
    assert_non_null(strstr(r.err, "toool"));
    tu_rmdir(dir);
}

static void test_that_bad_flags_are_exit_2_naming_the_flag(void **state)
{
    cmd_result r;
    cmd_run(&r, "render --scenario scenarios/default.ini --steps many");
    assert_int_equal(r.status, 2);
    assert_non_null(strstr(r.err, "--steps"));
    cmd_run(&r, "render --scenario scenarios/default.ini --stesp 3");
    assert_int_equal(r.status, 2);
    assert_non_null(strstr(r.err, "--stesp"));
    cmd_run(&r, "render --steps 3");
    assert_int_equal(r.status, 2);
    assert_non_null(strstr(r.err, "--scenario"));
    cmd_run(&r, "render --scenario /nonexistent.ini");
    assert_int_equal(r.status, 2);
    assert_non_null(strstr(r.err, "/nonexistent.ini"));
    cmd_run(&r, "no-such-command");
    assert_int_equal(r.status, 2);
}

static void test_that_every_command_answers_help(void **state)
{
    cmd_result r;
    cmd_run(&r, "--help");
    assert_int_equal(r.status, 0);
    /* Every command listed in the top-level help answers --help with exit 0. */
    char list[16384];
    snprintf(list, sizeof list, "%s", r.out);
    char *p = strstr(list, "commands:");
    assert_non_null(p);
    int n = 0;
    for (char *line = strtok(p, "\n"); line; line = strtok(NULL, "\n")) {
        char name[64];
        if (sscanf(line, "  %63s", name) != 1 || line[0] != ' ')
            continue;
        char args[128];
        snprintf(args, sizeof args, "%s --help", name);
        cmd_result h;
        cmd_run(&h, args);
        if (h.status != 0 || !strstr(h.out, "usage:"))
            fail_msg("'%s' exit %d, stdout '%.200s'", args, h.status, h.out);
        n++;
    }
    assert_true(n >= 2);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_that_render_writes_frames_actions_ground_truth_and_a_log),
        cmocka_unit_test(test_that_the_same_seed_renders_the_same_bytes),
        cmocka_unit_test(test_that_a_bad_scenario_is_exit_2_naming_file_and_line),
        cmocka_unit_test(test_that_bad_flags_are_exit_2_naming_the_flag),
        cmocka_unit_test(test_that_every_command_answers_help),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
