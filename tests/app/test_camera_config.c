/* The [camera] description of a hardware cell: keys onto the driver's open
 * parameters, and every mistake as one FILE:LINE: why. */
#include "mv_test.h"

#include <stdio.h>
#include <string.h>

#include "app/camera_config.h"
#include "tmp_file.h"

static void test_that_every_key_reaches_the_driver_parameters(void **state)
{
    const char *path = tu_tmp_text("; a camera\n[camera]\ndevice = /dev/video2\nwidth = 320\nheight = 240\n"
                                 "fps = 15\ndepth = on\nexposure = 120\nlatency_ms = 45\ntimeout_s = 2\n"
                                 "depth_source = run/depth_%04d.png\n");
    mv_camera_file cf;
    char err[400];
    assert_int_equal(camera_config_load(path, 0, &cf, err, sizeof err), MV_OK);
    assert_int_equal(cf.line, 2);
    mv_camera_config cc = camera_config_to_driver(&cf);
    assert_string_equal(cc.device, "/dev/video2");
    assert_string_equal(cc.depth_device, "run/depth_%04d.png");
    assert_int_equal(cc.width, 320);
    assert_int_equal(cc.height, 240);
    assert_near(cc.fps, 15, 0);
    assert_int_equal(cc.depth, MV_DEPTH_ON);
    assert_near(cc.exposure, 120, 0);
    assert_near(cc.latency_s, 0.045, 1e-12);
    assert_near(cc.timeout_s, 2, 0);
    assert_null(cc.world);
}

static void test_that_defaults_leave_the_device_as_it_is(void **state)
{
    const char *path = tu_tmp_text("[camera]\n");
    mv_camera_file cf;
    assert_int_equal(camera_config_load(path, 0, &cf, NULL, 0), MV_OK);
    mv_camera_config cc = camera_config_to_driver(&cf);
    assert_null(cc.device);
    assert_null(cc.depth_device);
    assert_int_equal(cc.width, 0);
    assert_int_equal(cc.depth, MV_DEPTH_AUTO);
    assert_near(cc.latency_s, 0, 0);
    assert_near(cc.timeout_s, 1, 0);
    assert_string_equal(cf.backend, camera_backend());
}

static void expect_error(const char *text, int allow_other, const char *want)
{
    const char *path = tu_tmp_text(text);
    mv_camera_file cf;
    char err[400];
    assert_int_equal(camera_config_load(path, allow_other, &cf, err, sizeof err), MV_ERR_ARG);
    char full[500];
    snprintf(full, sizeof full, "%s:%s", path, want);
    if (strncmp(err, full, strlen(full)) != 0)
        fail_msg("got '%s', expected it to start with '%s'", err, full);
}

static void test_that_mistakes_name_the_file_and_line(void **state)
{
    expect_error("[camera]\nwidth = 640\nheight = 48O\n", 0, "3: [camera] height: expected a whole number");
    expect_error("[camera]\nwidth = 8\nheight = 8\n", 0, "2: [camera] width: 8 is outside [16, 8192]");
    expect_error("[camera]\nfps = fast\n", 0, "2: [camera] fps: expected a number");
    expect_error("[camera]\ndepth = maybe\n", 0, "2: [camera] depth: expected auto, off or on");
    expect_error("[camera]\nzoom = 2\n", 0, "2: [camera] zoom: unknown key");
    expect_error("[camera]\nbackend = kinect\n", 0, "2: [camera] backend: unknown backend 'kinect'");
    expect_error("[camera]\nlatency_ms = -3\n", 0, "2: [camera] latency_ms: -3 is outside [0, 2000]");
    expect_error("[camera]\nwidth = 640\n", 0, "1: [camera] width and height go together");
    expect_error("[hardware]\nport = /dev/ttyUSB0\n", 0, "2: [hardware]: unknown section");
    expect_error("garbage\n", 0, "1: malformed line");
    /* A backend this build does not have is said with the make command. */
    const char *other = strcmp(camera_backend(), "openni2") ? "openni2" : "opencv";
    char text[80], want[120];
    snprintf(text, sizeof text, "[camera]\nbackend = %s\n", other);
    snprintf(want, sizeof want, "2: [camera] backend: '%s', but this mavric was built with CAMERA=%s", other,
             camera_backend());
    expect_error(text, 0, want);
}

static void test_that_the_section_can_sit_in_the_arms_file(void **state)
{
    const char *path = tu_tmp_text("[hardware]\nport = /dev/ttyUSB0\n\n[camera]\nfps = 30\n[joint.waist]\nid = 1\n");
    assert_true(camera_config_present(path));
    mv_camera_file cf;
    assert_int_equal(camera_config_load(path, 1, &cf, NULL, 0), MV_OK);
    assert_int_equal(cf.line, 4);
    assert_near(cf.fps, 30, 0);
    const char *none = tu_tmp_text("[hardware]\nport = /dev/ttyUSB0\n");
    assert_false(camera_config_present(none));
    char err[400];
    assert_int_equal(camera_config_load(none, 1, &cf, err, sizeof err), MV_ERR_ARG);
    assert_non_null(strstr(err, "no [camera] section"));
    assert_int_equal(camera_config_load("/nonexistent/camera.ini", 0, &cf, err, sizeof err), MV_ERR_IO);
    assert_non_null(strstr(err, "/nonexistent/camera.ini: cannot open"));
}

static void test_that_the_shipped_examples_parse_in_their_builds(void **state)
{
    /* Each example names its backend: it loads in the build that has it and
     * is refused with the make command in the others. */
    const char *files[] = {"hardware/camera.ini", "hardware/camera-usb.ini"};
    const char *backends[] = {"openni2", "opencv"};
    for (int i = 0; i < 2; i++) {
        mv_camera_file cf;
        char err[400];
        mv_status s = camera_config_load(files[i], 0, &cf, err, sizeof err);
        if (!strcmp(camera_backend(), backends[i]))
            assert_int_equal(s, MV_OK);
        else
            assert_non_null(strstr(err, "but this mavric was built with CAMERA="));
    }
}

/* A NUL byte (a binary file, or a stray one) is refused at its line, not read
 * as the end of that line (fgets) and the rest ignored. */
static void test_that_a_nul_byte_names_its_line(void **state)
{
    static const char text[] = "[camera]\nwidth = 640\0junk\nheight = 480\n";
    const char *path = tu_tmp_file(text, sizeof text - 1);
    mv_camera_file cf;
    char err[400], want[120];
    assert_int_equal(camera_config_load(path, 0, &cf, err, sizeof err), MV_ERR_ARG);
    snprintf(want, sizeof want, "%s:2: not a text file", path);
    if (strncmp(err, want, strlen(want)) != 0)
        fail_msg("got '%s', wanted '%s...'", err, want);
    assert_int_equal(camera_config_load("/tmp", 0, &cf, err, sizeof err), MV_ERR_IO);
    assert_non_null(strstr(err, "/tmp: cannot read"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_that_every_key_reaches_the_driver_parameters),
        cmocka_unit_test(test_that_defaults_leave_the_device_as_it_is),
        cmocka_unit_test(test_that_mistakes_name_the_file_and_line),
        cmocka_unit_test(test_that_the_section_can_sit_in_the_arms_file),
        cmocka_unit_test(test_that_the_shipped_examples_parse_in_their_builds),
        cmocka_unit_test(test_that_a_nul_byte_names_its_line),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
