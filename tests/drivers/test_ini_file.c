/* drivers/ini_file: the INI framing every reader shares. One message per file,
 * naming the first problem's line; a binary file refused, not read as empty;
 * section headers' lines known; numbers taken whole. */
#include "mv_test.h"

#include <string.h>

#include "drivers/ini_file.h"
#include "tmp_file.h"

typedef struct {
    int keys, last_section_line, last_line;
    const char *refuse; /* a key name the handler refuses */
} seen;

static int on_key(ini_file *ini, void *user, const char *section, const char *name, const char *value)
{
    seen *s = user;
    s->keys++;
    s->last_section_line = ini->section_line;
    s->last_line = ini->line;
    if (s->refuse && !strcmp(name, s->refuse))
        return ini_file_fail(ini, ini->line, "[%s] %s: refused '%s'", section, name, value);
    return 1;
}

static void test_that_keys_come_with_their_line_and_their_sections(void **state)
{
    const char *path = tu_tmp_text("; comment\n\n[a]\nx = 1\n[b]\ny = 2\nz = 3\n");
    seen s = {0};
    ini_file ini;
    char err[200];
    assert_int_equal(ini_file_read(path, "a test file", on_key, &s, &ini, err, sizeof err), MV_OK);
    assert_string_equal(err, "");
    assert_int_equal(s.keys, 3);
    assert_int_equal(ini.keys, 3);
    assert_int_equal(s.last_line, 7);
    assert_int_equal(s.last_section_line, 5);
    assert_int_equal(ini.line, 7);

    /* An indented line after a key is inih's continuation of its value, not a
     * header; an indented header before any key of its section is one. */
    path = tu_tmp_text("[a]\nx = 1\n  [b]\n  [c]\ny = 2\n");
    s = (seen){0};
    assert_int_equal(ini_file_read(path, "a test file", on_key, &s, &ini, err, sizeof err), MV_OK);
    assert_int_equal(s.last_section_line, 1);
    path = tu_tmp_text("[a]\n  [b]\ny = 2\n");
    s = (seen){0};
    assert_int_equal(ini_file_read(path, "a test file", on_key, &s, &ini, err, sizeof err), MV_OK);
    assert_int_equal(s.last_section_line, 2);
}

static void test_that_the_first_refused_key_is_the_one_said(void **state)
{
    const char *path = tu_tmp_text("[a]\nx = 1\nbad = one\nbad = two\n");
    seen s = {.refuse = "bad"};
    ini_file ini;
    char err[300], want[200];
    assert_int_equal(ini_file_read(path, "a test file", on_key, &s, &ini, err, sizeof err), MV_ERR_ARG);
    snprintf(want, sizeof want, "%s:3: [a] bad: refused 'one'", path);
    assert_string_equal(err, want);
    assert_int_equal(s.keys, 2); /* nothing after the first error reaches the handler */
}

static void test_that_a_malformed_line_is_named(void **state)
{
    const char *path = tu_tmp_text("[a]\nx = 1\nno equals sign\n");
    seen s = {0};
    ini_file ini;
    char err[300], want[200];
    assert_int_equal(ini_file_read(path, "a test file", on_key, &s, &ini, err, sizeof err), MV_ERR_ARG);
    snprintf(want, sizeof want, "%s:3: malformed line", path);
    assert_int_equal(strncmp(err, want, strlen(want)), 0);
}

static void test_that_a_binary_file_is_refused_at_its_first_binary_byte(void **state)
{
    static const char bytes[] = "[a]\nx = 1\ny = 2\0garbage\n";
    const char *path = tu_tmp_file(bytes, sizeof bytes - 1);
    seen s = {0};
    ini_file ini;
    char err[300], want[200];
    assert_int_equal(ini_file_read(path, "a test file", on_key, &s, &ini, err, sizeof err), MV_ERR_ARG);
    snprintf(want, sizeof want, "%s:3: not a text file (a NUL or control byte): a test file is an INI text", path);
    assert_string_equal(err, want);
    assert_int_equal(s.keys, 1); /* y = 2, cut by the NUL, is not handed on */
}

static void test_that_a_missing_file_and_a_directory_are_io_errors(void **state)
{
    seen s = {0};
    ini_file ini;
    char err[300];
    assert_int_equal(ini_file_read("/nonexistent/x.ini", "a test file", on_key, &s, &ini, err, sizeof err), MV_ERR_IO);
    assert_non_null(strstr(err, "/nonexistent/x.ini: cannot open: "));
    assert_int_equal(ini_file_read("/tmp", "a test file", on_key, &s, &ini, err, sizeof err), MV_ERR_IO);
    assert_non_null(strstr(err, "/tmp: cannot read: "));
    assert_int_equal(ini_file_read("/tmp", "a test file", on_key, &s, &ini, NULL, 0), MV_ERR_IO);
}

static void test_that_numbers_are_taken_whole(void **state)
{
    long l;
    double d, v[3];
    char why[120];
    assert_true(ini_file_long("-42", &l) && l == -42);
    assert_false(ini_file_long("42x", &l));
    assert_false(ini_file_long("", &l));
    assert_false(ini_file_long("99999999999999999999999", &l));
    assert_true(ini_file_double("2.5e-3", &d) && d == 2.5e-3);
    assert_false(ini_file_double("inf", &d));
    assert_false(ini_file_double("nan", &d));
    assert_false(ini_file_double("1.0 m", &d));
    assert_true(ini_file_doubles(" 1, -2 ,3.5 ", v, 3, -5, 5, why, sizeof why));
    assert_true(v[0] == 1 && v[1] == -2 && v[2] == 3.5);
    assert_false(ini_file_doubles("1, 2", v, 3, 0, 0, why, sizeof why));
    assert_string_equal(why, "expected 3 numbers separated by commas, got '1, 2'");
    assert_false(ini_file_doubles("1, 2, 3, 4", v, 3, 0, 0, why, sizeof why));
    assert_string_equal(why, "expected 3 numbers, got more: '1, 2, 3, 4'");
    assert_false(ini_file_doubles("1, 9, 3", v, 3, -5, 5, why, sizeof why));
    assert_string_equal(why, "9 is outside [-5, 5]");
    assert_false(ini_file_doubles("fast", v, 1, 0, 0, why, sizeof why));
    assert_string_equal(why, "expected a number, got 'fast'");
}

static void test_that_a_check_after_reading_names_file_and_line(void **state)
{
    char err[100];
    assert_int_equal(ini_file_error(err, sizeof err, "f.ini", 4, "[x] %s", "y"), MV_ERR_ARG);
    assert_string_equal(err, "f.ini:4: [x] y");
    assert_int_equal(ini_file_error(err, sizeof err, "f.ini", 0, "whole file"), MV_ERR_ARG);
    assert_string_equal(err, "f.ini: whole file");
    assert_int_equal(ini_file_error(NULL, 0, "f.ini", 0, "nowhere"), MV_ERR_ARG);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_that_keys_come_with_their_line_and_their_sections),
        cmocka_unit_test(test_that_the_first_refused_key_is_the_one_said),
        cmocka_unit_test(test_that_a_malformed_line_is_named),
        cmocka_unit_test(test_that_a_binary_file_is_refused_at_its_first_binary_byte),
        cmocka_unit_test(test_that_a_missing_file_and_a_directory_are_io_errors),
        cmocka_unit_test(test_that_numbers_are_taken_whole),
        cmocka_unit_test(test_that_a_check_after_reading_names_file_and_line),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
