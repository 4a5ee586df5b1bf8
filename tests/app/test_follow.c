/* mavric follow and mavric imitate, run as a user runs them (paper, sec.
 * IV-B): the C drawn by the servo, the imitation through a second arm's
 * view, and bad input refused with the flag named. */
#include "mv_test.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cmd_run.h"
#include "tmp_file.h"

static int file_size(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 ? (int)st.st_size : -1;
}

static void test_that_the_oracle_draws_the_c_within_three_pixels(void **state)
{
    cmd_result r;
    char dir[64], png[96];
    tu_tmpdir(dir, sizeof dir, "test-follow");
    cmd_runf(&r, "follow --scenario scenarios/default.ini --shape C --method oracle --json --quiet --no-log "
                 "--out %s", dir);
    if (r.status != 0)
        fail_msg("exit %d: %s", r.status, r.err);
    assert_non_null(strstr(r.out, "\"command\":\"follow\""));
    double rms = json_field(r.out, "rms_px"), mx = json_field(r.out, "max_px");
    assert_true(rms >= 0 && rms <= 3.0);
    assert_true(mx >= rms);
    assert_true(json_field(r.out, "waypoints") > 10);
    snprintf(png, sizeof png, "%s/follow.png", dir);
    assert_true(file_size(png) > 1000);
    tu_rmdir(dir);
}

static void test_that_imitation_follows_the_source_path_in_the_target_view(void **state)
{
    cmd_result r;
    char dir[64], png[96];
    tu_tmpdir(dir, sizeof dir, "test-imitate");
    cmd_runf(&r, "imitate --source scenarios/default.ini --target scenarios/imitate-target.ini --explore-steps 30 "
                 "--json --quiet --no-log --out %s", dir);
    if (r.status != 0)
        fail_msg("exit %d: %s", r.status, r.err);
    assert_non_null(strstr(r.out, "\"command\":\"imitate\""));
    assert_true(json_field(r.out, "scale") > 0);
    assert_true(json_field(r.out, "waypoints") > 10);
    /* The target's MRCP follows what it was commanded. */
    double mrcp = json_field(r.out, "rms_mrcp_px");
    assert_true(mrcp >= 0 && mrcp <= 5.0);
    snprintf(png, sizeof png, "%s/imitate.png", dir);
    assert_true(file_size(png) > 1000);
    /* Each arm's samples: a header and one row per sample. */
    for (int a = 0; a < 2; a++) {
        snprintf(png, sizeof png, "%s/%s.csv", dir, a ? "target" : "source");
        assert_true(file_size(png) > 100);
    }
    tu_rmdir(dir);
}

static void test_that_bad_follow_imitate_and_eval_flags_are_named(void **state)
{
    cmd_result r;
    cmd_run(&r, "follow --scenario scenarios/default.ini --shape Q --no-log");
    assert_int_equal(r.status, 2);
    assert_non_null(strstr(r.err, "--shape"));
    cmd_run(&r, "imitate --source scenarios/default.ini --no-log");
    assert_int_equal(r.status, 2);
    assert_non_null(strstr(r.err, "--target"));
    cmd_run(&r, "eval --seeds 0");
    assert_int_equal(r.status, 2);
    assert_non_null(strstr(r.err, "--seeds"));
    cmd_run(&r, "eval --help");
    assert_int_equal(r.status, 0);
    assert_non_null(strstr(r.out, "--quick"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_that_the_oracle_draws_the_c_within_three_pixels),
        cmocka_unit_test(test_that_imitation_follows_the_source_path_in_the_target_view),
        cmocka_unit_test(test_that_bad_follow_imitate_and_eval_flags_are_named),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
