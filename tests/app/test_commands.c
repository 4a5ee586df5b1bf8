/* Commands as a user runs them: every shipped scenario renders, and the
 * command-line estimators give the reference answers and refuse bad input
 * with exit status 2 and a message naming the file:line or flag. */
#include "mv_test.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cmd_run.h"
#include "tmp_file.h"

static const char *const scenarios[] = {"default", "no-tool", "pencil", "marker", "wrench",
                                        "pliers", "amputated", "handheld", "distractor"};

static void test_that_every_shipped_scenario_renders(void **state)
{
    for (size_t i = 0; i < sizeof scenarios / sizeof *scenarios; i++) {
        char args[256];
        snprintf(args, sizeof args, "render --scenario scenarios/%s.ini --steps 1 --no-log --out /tmp/mavric-test-sc-%s --json",
                 scenarios[i], scenarios[i]);
        cmd_result r;
        cmd_run(&r, args);
        if (r.status != 0 || !strstr(r.out, "\"frames\":2"))
            fail_msg("%s: exit %d: %s %s", scenarios[i], r.status, r.out, r.err);
    }
}

static void test_that_mi_gives_the_reference_estimate(void **state)
{
    /* tests/data/ksg_cases.txt: gauss_n50_k3 is 0.25890261264343112 nats (the Python reference). */
    cmd_result r;
    cmd_run(&r, "mi tests/data/ksg_gauss_n50_k3.csv --dx 1 --normalize none --base e --json");
    assert_int_equal(r.status, 0);
    const char *p = strstr(r.out, "\"mi_nats\":");
    assert_non_null(p);
    assert_near(strtod(p + 10, NULL), 0.25890261264343112, 1e-9);
}

/* r's stderr names path:line. */
static void assert_err_names(const cmd_result *r, const char *path, int line)
{
    char where[128];
    snprintf(where, sizeof where, "%s:%d", path, line);
    if (!strstr(r->err, where))
        fail_msg("stderr does not name %s: %s", where, r->err);
}

static void test_that_mi_refuses_bad_input_naming_the_line(void **state)
{
    cmd_result r;
    const char *csv = tu_tmp_text("1,2\n3,4\n5,x\n7,8\n9,10\n");
    cmd_runf(&r, "mi %s --dx 1", csv);
    assert_int_equal(r.status, 2);
    assert_err_names(&r, csv, 3);
    cmd_runf(&r, "mi %s --dx 1 --k 3", tu_tmp_text("1,2\n3,4\n"));
    assert_int_equal(r.status, 2);
    cmd_runf(&r, "mi %s --dx 1", tu_tmp_text("1,2\n3,4\n5,nan\n7,8\n9,10\n11,12\n"));
    assert_int_equal(r.status, 2);
    cmd_run(&r, "mi tests/data/ksg_gauss_n50_k3.csv");
    assert_int_equal(r.status, 2);
    assert_non_null(strstr(r.err, "--dx"));
    cmd_run(&r, "mi tests/data/ksg_gauss_n50_k3.csv --dx 1 --base 10");
    assert_int_equal(r.status, 2);
    assert_non_null(strstr(r.err, "--base"));
    cmd_run(&r, "mi /nonexistent.csv --dx 1");
    assert_int_equal(r.status, 2);
}

static void test_that_track_follows_a_rendered_sequence_and_refuses_bad_points(void **state)
{
    cmd_result r;
    char dir[64];
    tu_tmpdir(dir, sizeof dir, "test-trk");
    cmd_runf(&r, "render --scenario scenarios/default.ini --steps 3 --no-log --out %s", dir);
    assert_int_equal(r.status, 0);
    cmd_runf(&r, "track --frames %s --corners 50 --out %s/tracks.csv --json", dir, dir);
    if (r.status != 0)
        fail_msg("exit %d: %s", r.status, r.err);
    assert_non_null(strstr(r.out, "\"frames\":4"));
    const char *bad = tu_tmp_text("u,v\n100,100\n100;100\n");
    cmd_runf(&r, "track --frames %s --points %s", dir, bad);
    assert_int_equal(r.status, 2);
    assert_err_names(&r, bad, 3);
    cmd_runf(&r, "track --frames %s --points %s", dir, tu_tmp_text("u,v\n100,100\n9999,100\n"));
    assert_int_equal(r.status, 2);
    cmd_run(&r, "track --frames /nonexistent-dir --corners 10");
    assert_int_equal(r.status, 2);
    tu_rmdir(dir);
}

static void test_that_version_names_the_backends_and_refuses_flags(void **state)
{
    cmd_result r;
    cmd_run(&r, "version");
    assert_int_equal(r.status, 0);
    assert_non_null(strstr(r.out, "(driver "));
    assert_non_null(strstr(r.out, ", camera "));
    cmd_run(&r, "version --bogus");
    assert_int_equal(r.status, 2);
    assert_non_null(strstr(r.err, "--bogus"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_that_every_shipped_scenario_renders),
        cmocka_unit_test(test_that_mi_gives_the_reference_estimate),
        cmocka_unit_test(test_that_mi_refuses_bad_input_naming_the_line),
        cmocka_unit_test(test_that_track_follows_a_rendered_sequence_and_refuses_bad_points),
        cmocka_unit_test(test_that_version_names_the_backends_and_refuses_flags),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
