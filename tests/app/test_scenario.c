/* Scenario files: every shipped one loads; bad ones are refused with one
 * message naming file:line and the key. */
#include "mv_test.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app/scenario.h"
#include "tmp_file.h"

static const char *const shipped[] = {
    "scenarios/default.ini", "scenarios/no-tool.ini", "scenarios/pencil.ini",
    "scenarios/marker.ini", "scenarios/wrench.ini", "scenarios/pliers.ini",
    "scenarios/amputated.ini", "scenarios/handheld.ini", "scenarios/distractor.ini",
};

/* Loads text and expects MV_ERR_ARG with an error that contains ":LINE:" and `needle`. */
static void expect_error(const char *text, int line, const char *needle)
{
    mv_scenario sc;
    char err[512];
    const char *path = tu_tmp_text(text);
    assert_int_equal(scenario_load(path, &sc, err, sizeof err), MV_ERR_ARG);
    char where[96];
    snprintf(where, sizeof where, "%s:%d:", path, line);
    if (!strstr(err, where) || !strstr(err, needle))
        fail_msg("error '%s' lacks '%s' or '%s'", err, where, needle);
}

static void test_that_every_shipped_scenario_loads(void **state)
{
    for (size_t i = 0; i < sizeof shipped / sizeof *shipped; i++) {
        mv_scenario sc;
        char err[512];
        if (scenario_load(shipped[i], &sc, err, sizeof err) != MV_OK)
            fail_msg("%s: %s", shipped[i], err);
    }
}

static void test_that_shipped_scenarios_set_what_their_names_say(void **state)
{
    mv_scenario sc;
    assert_int_equal(scenario_load("scenarios/pencil.ini", &sc, NULL, 0), MV_OK);
    assert_int_equal(sc.sim.arm.tool, SIM_TOOL_PENCIL);
    assert_string_equal(sc.name, "pencil");
    assert_int_equal(scenario_load("scenarios/amputated.ini", &sc, NULL, 0), MV_OK);
    assert_true(sc.sim.arm.amputate > 0);
    assert_int_equal(scenario_load("scenarios/distractor.ini", &sc, NULL, 0), MV_OK);
    assert_int_equal(sc.sim.distractor, 1);
    assert_int_equal(scenario_load("scenarios/handheld.ini", &sc, NULL, 0), MV_OK);
    assert_true(sc.sim.camera.shake_rot_deg > 0);
}

static void test_that_missing_keys_keep_their_defaults(void **state)
{
    mv_scenario def, sc;
    scenario_default(&def);
    assert_int_equal(scenario_load(tu_tmp_text("[robot]\ntool = wrench\n"), &sc, NULL, 0), MV_OK);
    assert_int_equal(sc.sim.camera.width, 640);
    assert_int_equal(sc.sim.camera.height, 480);
    assert_near(sc.sim.camera.fx, 621.4, 1e-9);
    assert_near(sc.sim.camera.cy, 238.1, 1e-9);
    assert_near(sc.sim.camera.pixel_noise, 2.0, 1e-9);
    assert_near(sc.sim.camera.depth_noise_mm, 1.5, 1e-9);
    assert_near(sc.sim.arm.act_noise, 0.10, 1e-9);
    assert_near(sc.sim.arm.act_noise_abs, 0.02, 1e-9);
    assert_int_equal(sc.explore.steps, 100);
    assert_near(sc.explore.step_s, 0.2, 1e-9);
    assert_near(sc.sim.camera.eye[0], def.sim.camera.eye[0], 0);
}

static void test_that_values_are_parsed(void **state)
{
    mv_scenario sc;
    const char *path = tu_tmp_text("; a comment\n[scene]\nseed = 77\nclutter = 3\n[camera]\neye = 0.5, -0.25, 0.75\n"
                                 "[robot]\njoints = 0.1, 0.2, -0.3, 0.4, 0\n[explore]\nsteps = 30\n");
    assert_int_equal(scenario_load(path, &sc, NULL, 0), MV_OK);
    assert_int_equal(sc.sim.seed, 77);
    assert_int_equal(sc.explore.seed, 77); /* the exploration follows the scene seed */
    assert_int_equal(sc.sim.clutter, 3);
    assert_near(sc.sim.camera.eye[1], -0.25, 0);
    assert_near(sc.sim.arm.joints[2], -0.3, 0);
    assert_int_equal(sc.explore.steps, 30);
}

static void test_that_an_unknown_key_names_file_line_and_key(void **state)
{
    expect_error("[scene]\nseed = 1\nsede = 2\n", 3, "[scene] sede: unknown key");
}

static void test_that_an_unknown_section_is_refused(void **state)
{
    expect_error("[scene]\nseed = 1\n\n[camrea]\nwidth = 3\n", 5, "[camrea]: unknown section");
}

static void test_that_malformed_values_are_refused(void **state)
{
    expect_error("[camera]\nwidth = wide\n", 2, "[camera] width: expected a whole number");
    expect_error("[camera]\neye = 1, 2\n", 2, "expected 3 numbers");
    expect_error("[robot]\ntool = hammer\n", 2, "unknown tool 'hammer'");
    expect_error("[robot]\njoints = 0, 0, 0, 0, 0, 0\n", 2, "expected 5 numbers, got more");
    expect_error("[explore]\nsteps = -4\n", 2, "outside");
    expect_error("[camera]\nfx = nan\n", 2, "[camera] fx");
}

static void test_that_a_line_that_is_not_ini_is_refused(void **state)
{
    expect_error("[scene]\nthis is not a key\n", 2, "malformed line");
}

static void test_that_a_missing_file_is_an_io_error(void **state)
{
    mv_scenario sc;
    char err[512];
    assert_int_equal(scenario_load("/nonexistent/x.ini", &sc, err, sizeof err), MV_ERR_IO);
    assert_non_null(strstr(err, "/nonexistent/x.ini"));
}

/* Issue 16: a NUL byte then garbage was read as an empty scenario (exit 0). */
static void test_that_a_binary_file_is_refused_naming_its_line(void **state)
{
    static const char bytes[] = "[scene]\nseed = 4\n\0\x01\x02\xff garbage\n";
    const char *path = tu_tmp_file(bytes, sizeof bytes - 1);
    mv_scenario sc;
    char err[512], where[96];
    assert_int_equal(scenario_load(path, &sc, err, sizeof err), MV_ERR_ARG);
    snprintf(where, sizeof where, "%s:3:", path);
    if (!strstr(err, where) || !strstr(err, "not a text file"))
        fail_msg("error '%s' lacks '%s' or 'not a text file'", err, where);
    /* A NUL at the very start, as in a compiled program or an image. */
    path = tu_tmp_file("\0ELF garbage", 12);
    assert_int_equal(scenario_load(path, &sc, err, sizeof err), MV_ERR_ARG);
    snprintf(where, sizeof where, "%s:1:", path);
    assert_non_null(strstr(err, where));
}

static void test_that_a_file_that_sets_nothing_is_refused(void **state)
{
    expect_error("", 1, "no key = value in the file");
    expect_error("; only a comment\n\n", 2, "no key = value in the file");
}

static void test_that_a_directory_is_an_io_error(void **state)
{
    mv_scenario sc;
    char err[512];
    assert_int_equal(scenario_load("scenarios", &sc, err, sizeof err), MV_ERR_IO);
    assert_non_null(strstr(err, "scenarios: cannot read"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_that_every_shipped_scenario_loads),
        cmocka_unit_test(test_that_shipped_scenarios_set_what_their_names_say),
        cmocka_unit_test(test_that_missing_keys_keep_their_defaults),
        cmocka_unit_test(test_that_values_are_parsed),
        cmocka_unit_test(test_that_an_unknown_key_names_file_line_and_key),
        cmocka_unit_test(test_that_an_unknown_section_is_refused),
        cmocka_unit_test(test_that_malformed_values_are_refused),
        cmocka_unit_test(test_that_a_line_that_is_not_ini_is_refused),
        cmocka_unit_test(test_that_a_missing_file_is_an_io_error),
        cmocka_unit_test(test_that_a_binary_file_is_refused_naming_its_line),
        cmocka_unit_test(test_that_a_directory_is_an_io_error),
        cmocka_unit_test(test_that_a_file_that_sets_nothing_is_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
