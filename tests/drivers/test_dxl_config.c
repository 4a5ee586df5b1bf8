/* The [hardware] INI loader: the shipped WidowX description loads, and each
 * mistake a user can make is one error naming FILE:LINE. */
#include "mv_test.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "drivers/dxl_config.h"
#include "tmp_file.h"

static const char *g_path;

static mv_status load_text(const char *text, dxl_hw_config *cfg, char *err, size_t n)
{
    g_path = tu_tmp_text(text);
    return dxl_config_load(g_path, cfg, err, n);
}

/* Asserts the load fails with "PATH:LINE: ..." containing `what`. */
static void expect_error(const char *text, int line, const char *what)
{
    dxl_hw_config cfg;
    char err[300], want[100];
    unsigned long errors = mv_log_error_count();
    assert_int_equal(load_text(text, &cfg, err, sizeof err), MV_ERR_ARG);
    assert_int_equal(mv_log_error_count(), errors + 1); /* reported once */
    snprintf(want, sizeof want, "%s:%d: ", g_path, line);
    if (strncmp(err, want, strlen(want)) != 0 || !strstr(err, what))
        fail_msg("got '%s', wanted '%s...%s'", err, want, what);
}

#define HW "[hardware]\nport = /dev/ttyUSB0\n"                      /* lines 1-2 */
#define J1 "[joint.a]\nid = 1\nmodel = MX-28\nmin_deg = -90\nmax_deg = 90\n" /* +5 lines */

static void test_that_the_widowx_description_loads(void **state)
{
    dxl_hw_config cfg;
    char err[300];
    assert_int_equal(dxl_config_load("hardware/widowx.ini", &cfg, err, sizeof err), MV_OK);
    assert_string_equal(cfg.port, "/dev/ttyUSB0");
    assert_int_equal(cfg.baud, 115200);
    assert_int_equal(cfg.protocol, 1);
    assert_int_equal(cfg.bridge, DXL_BRIDGE_ARBOTIX);
    assert_int_equal(cfg.n_joints, 6);
    int control = 0;
    for (int i = 0; i < cfg.n_joints; i++) {
        assert_int_equal(cfg.joints[i].id, i + 1);
        control += cfg.joints[i].control;
    }
    assert_int_equal(control, 5);
    assert_string_equal(cfg.joints[0].model->name, "MX-64");
    assert_string_equal(cfg.joints[2].model->name, "MX-28");
    assert_string_equal(cfg.joints[4].model->name, "AX-12A");
    assert_near(cfg.joints[4].ticks_per_turn, 1024.0 * 360 / 300, 1e-9);
    /* AX: 150 degrees from the middle is the end of the 0..1023 range. */
    assert_near(dxl_joint_rad_to_tick(&cfg.joints[4], 145 * M_PI / 180), 512 + 145 * 1024.0 / 300, 1e-9);
    assert_near(dxl_joint_tick_to_rad(&cfg.joints[0], 3072), M_PI / 2, 1e-12);
}

static void test_that_defaults_fill_what_is_not_given(void **state)
{
    dxl_hw_config cfg;
    char err[300];
    assert_int_equal(load_text(HW J1, &cfg, err, sizeof err), MV_OK);
    assert_int_equal(cfg.baud, 1000000);
    assert_int_equal(cfg.bridge, DXL_BRIDGE_DIRECT);
    assert_near(cfg.joints[0].zero_tick, 2048, 0);
    assert_int_equal(cfg.joints[0].sign, 1);
    assert_int_equal(cfg.joints[0].control, 1);
}

static void test_that_an_unknown_model_names_its_line(void **state)
{
    expect_error(HW "[joint.a]\nid = 1\nmodel = MX-99\n", 5, "unknown servo model 'MX-99'");
}

static void test_that_a_missing_port_names_the_section(void **state)
{
    expect_error("[hardware]\nbaud = 115200\n" J1, 1, "no port");
    expect_error(J1, 1, "no [hardware] section");
}

static void test_that_overlapping_ids_name_the_second_one(void **state)
{
    expect_error(HW J1 "[joint.b]\nmodel = MX-28\nid = 1\nmin_deg = -9\nmax_deg = 9\n", 10,
                 "1 is already used by joint a");
}

static void test_that_limits_outside_the_servo_range_name_their_line(void **state)
{
    /* AX-12A: 300 degrees, so +-150 about the middle at most. */
    expect_error(HW "[joint.a]\nid = 1\nmodel = AX-12A\nmin_deg = -160\nmax_deg = 90\n", 6, "min_deg: -160 is goal position");
    expect_error(HW "[joint.a]\nid = 1\nmodel = MX-28\nzero_tick = 3000\nmin_deg = -10\nmax_deg = 100\n", 8,
                 "max_deg");
    expect_error(HW "[joint.a]\nid = 1\nmodel = MX-28\nmin_deg = 10\nmax_deg = -10\n", 7, "must be above min_deg");
    expect_error(HW "[joint.a]\nid = 1\nmodel = MX-28\nmin_deg = 10\n", 3, "needs min_deg and max_deg");
    expect_error(HW J1 "max_speed_deg_s = 900\n", 8, "faster than the MX-28");
}

static void test_that_unknown_keys_and_sections_are_errors(void **state)
{
    expect_error(HW "speed = 3\n" J1, 3, "[hardware] speed: unknown key");
    expect_error(HW J1 "offset = 3\n", 8, "[joint.a] offset: unknown key");
    expect_error(HW J1 "[camrea]\nfps = 3\n", 8, "unknown section");
    expect_error(HW "bus_watchdog_ms = 100\n" J1, 3, "X-series (protocol 2.0) servos only");
    expect_error(HW "protocol = 2\nbus_watchdog_ms = 10\n" J1, 4, "20 ms steps");
    /* The cell's camera may sit in the arm's file: read by camera_config, skipped here. */
    dxl_hw_config cfg;
    assert_int_equal(load_text(HW J1 "[camera]\nfps = 3\n", &cfg, NULL, 0), MV_OK);
    assert_int_equal(cfg.n_joints, 1);
    expect_error(HW "this is not ini\n", 3, "malformed line");
}

static void test_that_bad_values_name_their_line(void **state)
{
    expect_error(HW "protocol = 3\n" J1, 3, "expected 1 or 2");
    expect_error(HW "bridge = usb2dxl\n" J1, 3, "expected arbotix or direct");
    expect_error(HW J1 "sign = 0\n", 8, "sign: expected 1 or -1");
    expect_error(HW "[joint.a]\nid = 300\n", 4, "id: expected 0..252");
    expect_error(HW "protocol = 2\nbridge = arbotix\n" J1, 4, "protocol 1.0 only");
    expect_error(HW "protocol = 2\n" J1, 6, "MX-28 speaks protocol 1");
}

static void test_that_an_unreadable_file_is_an_io_error(void **state)
{
    dxl_hw_config cfg;
    char err[300];
    assert_int_equal(dxl_config_load("/nonexistent/hw.ini", &cfg, err, sizeof err), MV_ERR_IO);
    assert_non_null(strstr(err, "/nonexistent/hw.ini"));
    /* A directory opens, then fails to read: said, not taken as an empty file. */
    assert_int_equal(dxl_config_load("/tmp", &cfg, err, sizeof err), MV_ERR_IO);
    assert_non_null(strstr(err, "/tmp: cannot read"));
}

/* fgets stops at a NUL without a word: "port = /dev/x", NUL, garbage used to
 * load as port /dev/x, and a file that is all binary after its first line as
 * that line alone. */
static void test_that_a_nul_byte_names_its_line(void **state)
{
    static const char text[] = HW "baud = 1000000\0garbage\n" J1;
    g_path = tu_tmp_file(text, sizeof text - 1);
    dxl_hw_config cfg;
    char err[300], want[100];
    assert_int_equal(dxl_config_load(g_path, &cfg, err, sizeof err), MV_ERR_ARG);
    snprintf(want, sizeof want, "%s:3: not a text file", g_path);
    if (strncmp(err, want, strlen(want)) != 0)
        fail_msg("got '%s', wanted '%s...'", err, want);
    expect_error(HW "\x01\x02\n" J1, 3, "NUL or control byte");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_that_the_widowx_description_loads),
        cmocka_unit_test(test_that_defaults_fill_what_is_not_given),
        cmocka_unit_test(test_that_an_unknown_model_names_its_line),
        cmocka_unit_test(test_that_a_missing_port_names_the_section),
        cmocka_unit_test(test_that_overlapping_ids_name_the_second_one),
        cmocka_unit_test(test_that_limits_outside_the_servo_range_name_their_line),
        cmocka_unit_test(test_that_unknown_keys_and_sections_are_errors),
        cmocka_unit_test(test_that_bad_values_name_their_line),
        cmocka_unit_test(test_that_an_unreadable_file_is_an_io_error),
        cmocka_unit_test(test_that_a_nul_byte_names_its_line),
    };
    mv_log_set_level(MV_LOG_ERROR);
    return cmocka_run_group_tests(tests, NULL, NULL);
}
