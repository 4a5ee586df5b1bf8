/* The start points of `mavric track` (app/track_points.h): a header line,
 * a malformed first line (an error naming file:1, not a header), and a
 * realloc that fails after the other one moved its block (nothing freed
 * twice, nothing lost). */
#include "mv_test.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app/track_points.h"
#include "tmp_file.h"

/* A points file of `first` (if any) and then n lines "u,v"; its path is valid
 * until the next call. */
static const char *write_points(const char *first, int n)
{
    static char text[16 * 4096];
    size_t len = (size_t)snprintf(text, sizeof text, "%s", first ? first : "");
    for (int i = 0; i < n; i++) {
        assert_true(len + 16 < sizeof text);
        len += (size_t)snprintf(text + len, sizeof text - len, "%d,%d\n", i % 600, i / 600);
    }
    return tu_tmp_file(text, len);
}

static void test_that_a_header_line_is_skipped(void **state)
{
    float *u = NULL, *v = NULL;
    int n = 0;
    assert_int_equal(track_read_points(write_points("u,v\n", 3), &u, &v, &n), 0);
    assert_int_equal(n, 3);
    assert_true(u[2] == 2.0f && v[2] == 0.0f);
    free(u);
    free(v);
}

static void test_that_a_malformed_first_line_is_an_error_not_a_header(void **state)
{
    float *u = NULL, *v = NULL;
    int n = 0;
    /* A first line that starts as a point but is not one: a damaged file,
     * which a header rule must not swallow. */
    assert_int_equal(track_read_points(write_points("12;40\n", 3), &u, &v, &n), 2);
    free(u);
    free(v);
    u = v = NULL;
    assert_int_equal(track_read_points(write_points("12,abc\n", 3), &u, &v, &n), 2);
    free(u);
    free(v);
}

/* 300 points need a second growth (256 -> 512): realloc #3 grows u (and
 * moves it: v sits right after it), #4 fails on v. */
static void test_that_a_failed_second_realloc_frees_nothing_twice(void **state)
{
    const char *path = write_points(NULL, 300);
    float *u = NULL, *v = NULL;
    int n = 0;
    alloc_fail_realloc(4);
    int r = track_read_points(path, &u, &v, &n);
    alloc_fail_realloc(0);
    assert_int_equal(r, 1);
    /* Both still owned by the caller, both valid: reading and freeing them
     * is what the command does next. */
    assert_non_null(u);
    assert_non_null(v);
    assert_true(u[255] == 255.0f && v[255] == 0.0f);
    free(u);
    free(v);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_that_a_header_line_is_skipped),
        cmocka_unit_test(test_that_a_malformed_first_line_is_an_error_not_a_header),
        cmocka_unit_test(test_that_a_failed_second_realloc_frees_nothing_twice),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
