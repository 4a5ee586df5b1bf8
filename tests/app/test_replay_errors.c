/* mavric replay refuses every log it cannot replay faithfully with one line
 * that names the file and says why, and exit status 2: missing, empty, not a
 * log, truncated (in an event or in a header), corrupt, written with other
 * message types, recorded without --log-frames, without actions, or an
 * exploration cut short. Also the flags it cannot honour. */
#include "mv_test.h"

#include <lcm/eventlog.h>

#include "app/run_info.h"
#include "mavric/mavric_run_info_t.h"
#include "test_telemetry_util.h"

static char dir[128], good[300], noframes[300];

static int setup(void **state)
{
    tu_tmpdir(dir, sizeof dir, "replayerr");
    char cmd[900];
    snprintf(cmd, sizeof cmd, "%s render --scenario scenarios/default.ini --steps 6 --log-frames --out %s/g "
                              ">/dev/null 2>&1 && %s render --scenario scenarios/default.ini --steps 3 --out %s/n "
                              ">/dev/null 2>&1", tu_bin(), dir, tu_bin(), dir);
    if (tu_sh(cmd) != 0)
        return -1;
    snprintf(good, sizeof good, "%s/g/log.lcm", dir);
    snprintf(noframes, sizeof noframes, "%s/n/log.lcm", dir);
    return 0;
}

static int teardown(void **state)
{
    tu_rmdir(dir);
    return 0;
}

/* `mavric replay ARGS` must exit 2 with one stderr line containing each needle. */
static void expect_refused(const char *args, const char *needle1, const char *needle2)
{
    char cmd[1200], err[300];
    snprintf(err, sizeof err, "%s/err.txt", dir);
    snprintf(cmd, sizeof cmd, "%s replay %s --json >%s/out.txt 2>%s", tu_bin(), args, dir, err);
    int rc = tu_sh(cmd);
    char *s = tu_slurp(err, NULL);
    if (rc != 2 || !s || !strstr(s, needle1) || (needle2 && !strstr(s, needle2)))
        fail_msg("replay %s: exit %d, stderr '%s' (wanted '%s'%s%s)", args, rc, s ? s : "", needle1,
                 needle2 ? " and " : "", needle2 ? needle2 : "");
    int lines = 0;
    for (char *p = s; *p; p++)
        lines += *p == '\n';
    if (lines != 1)
        fail_msg("replay %s: %d lines on stderr, want one:\n%s", args, lines, s);
    free(s);
}

/* Byte offsets of the first `max` events of a log (from its headers). */
static int event_offsets(const char *bytes, long n, long *off, int max)
{
    int k = 0;
    long pos = 0;
    while (pos + 28 <= n && k < max) {
        const unsigned char *h = (const unsigned char *)bytes + pos;
        long ch = (long)h[20] << 24 | h[21] << 16 | h[22] << 8 | h[23];
        long dl = (long)h[24] << 24 | h[25] << 16 | h[26] << 8 | h[27];
        off[k++] = pos;
        pos += 28 + ch + dl;
    }
    return k;
}

/* Writes `name` as the good log changed by `edit`; returns its path. */
static const char *variant(const char *name, void (*edit)(char *bytes, long *n, const long *off, int nev))
{
    static char path[300];
    long n;
    char *s = tu_slurp(good, &n);
    assert_non_null(s);
    long off[64];
    int nev = event_offsets(s, n, off, 64);
    edit(s, &n, off, nev);
    snprintf(path, sizeof path, "%s/%s", dir, name);
    assert_true(tu_write(path, s, n));
    free(s);
    return path;
}

static void cut_in_event(char *b, long *n, const long *off, int nev) { *n = off[5] + 1000; }
static void cut_in_header(char *b, long *n, const long *off, int nev) { *n = off[9] + 11; }
static void garbage_at_event(char *b, long *n, const long *off, int nev) { memset(b + off[7], 0xAB, 16); }
static void bad_length(char *b, long *n, const long *off, int nev) { memset(b + off[3] + 24, 0xFF, 4); }
static void empty(char *b, long *n, const long *off, int nev) { *n = 0; }
/* Event 0 is the first phase_t: its phase string's length (after the
 * fingerprint and utime) made negative, and made longer than the message. */
static void phase_length(char *b, long off0, unsigned char top)
{
    long ch = (unsigned char)b[off0 + 23];
    unsigned char *len = (unsigned char *)b + off0 + 28 + ch + 16;
    len[0] = top;
    len[1] = len[2] = 0xFF;
}
static void negative_string(char *b, long *n, const long *off, int nev) { phase_length(b, off[0], 0xFF); }
static void long_string(char *b, long *n, const long *off, int nev) { phase_length(b, off[0], 0x7F); }
/* Event 4 is the first action (phase, header, grey, depth, action): flip its fingerprint. */
static void foreign_action(char *b, long *n, const long *off, int nev)
{
    long ch = (unsigned char)b[off[4] + 23];
    b[off[4] + 28 + ch + 3] ^= 0x5A;
}

static void test_that_missing_empty_and_non_log_files_are_refused(void **state)
{
    expect_refused("/nonexistent/run.lcm", "/nonexistent/run.lcm: cannot read the log", NULL);
    expect_refused(dir, "not a log file", NULL);
    expect_refused(variant("empty.lcm", empty), "the log is empty", NULL);
    expect_refused("scenarios/default.ini", "scenarios/default.ini: not an LCM log", NULL);
}

static void test_that_truncated_logs_are_refused_saying_where(void **state)
{
    expect_refused(variant("cut1.lcm", cut_in_event), "cut1.lcm: truncated at byte", "interrupted");
    expect_refused(variant("cut2.lcm", cut_in_header), "cut2.lcm: truncated at byte", "header is cut short");
}

static void test_that_corrupt_logs_are_refused_saying_where(void **state)
{
    char where[64];
    long n = 0, off[64];
    char *s = tu_slurp(good, &n);
    event_offsets(s, n, off, 64);
    free(s);
    snprintf(where, sizeof where, "corrupt at byte %ld", off[7]);
    expect_refused(variant("garbage.lcm", garbage_at_event), where, "no event starts there");
    expect_refused(variant("length.lcm", bad_length), "corrupt at byte", "impossible lengths");
}

static void test_that_a_log_of_other_message_types_is_refused_by_fingerprint(void **state)
{
    expect_refused(variant("foreign.lcm", foreign_action), "on MAVRIC_ACTION", "another version of the message types");
}

/* Writes `path`: the run info `ri` first (when given), then the events of
 * the good log that `keep` keeps. */
typedef int (*keep_fn)(const lcm_eventlog_event_t *e, void *ctx);
static void rewrite_good_log(const char *path, const mavric_run_info_t *ri, keep_fn keep, void *ctx)
{
    lcm_eventlog_t *in = lcm_eventlog_create(good, "r"), *out = lcm_eventlog_create(path, "w");
    assert_non_null(in);
    assert_non_null(out);
    if (ri) {
        int size = mavric_run_info_t_encoded_size(ri);
        char *buf = malloc((size_t)size);
        assert_true(mavric_run_info_t_encode(buf, 0, size, ri) == size);
        lcm_eventlog_event_t e = {.timestamp = 1, .channellen = 15, .datalen = size, .channel = "MAVRIC_RUN_INFO",
                                  .data = buf};
        assert_int_equal(lcm_eventlog_write_event(out, &e), 0);
        free(buf);
    }
    lcm_eventlog_event_t *e;
    while ((e = lcm_eventlog_read_next_event(in))) {
        if (keep(e, ctx))
            assert_int_equal(lcm_eventlog_write_event(out, e), 0);
        lcm_eventlog_free_event(e);
    }
    lcm_eventlog_destroy(in);
    lcm_eventlog_destroy(out);
}

/* Keeps the events not on channel ctx. */
static int other_channels(const lcm_eventlog_event_t *e, void *ctx) { return strcmp(e->channel, ctx) != 0; }

static void test_that_a_log_without_frames_or_actions_says_what_is_missing(void **state)
{
    expect_refused(noframes, "record the run with --log-frames", NULL);
    /* the good log without its MAVRIC_ACTION events */
    char path[300], err[400];
    snprintf(path, sizeof path, "%s/noactions.lcm", dir);
    rewrite_good_log(path, NULL, other_channels, "MAVRIC_ACTION");
    snprintf(err, sizeof err, "%s: has no MAVRIC_ACTION", path);
    expect_refused(path, err, NULL);
}

/* Issue 16, found by tests/fuzz/fuzz_log.c: LCM's decoders trusted a
 * message's string and array lengths, and a negative one crashed replay
 * (SIGSEGV in memcpy). */
static void test_that_impossible_lengths_inside_a_message_are_refused(void **state)
{
    expect_refused(variant("negstr.lcm", negative_string), "the phase_t message does not decode (corrupt)",
                   "MAVRIC_PHASE");
    expect_refused(variant("longstr.lcm", long_string), "the phase_t message does not decode (corrupt)", NULL);
}

/* Keeps the events up to the third frame, without its action or any phase. */
static int first_three_frames(const lcm_eventlog_event_t *e, void *ctx)
{
    int *greys = ctx;
    *greys += !strcmp(e->channel, "MAVRIC_GREY");
    return *greys <= 3 && strcmp(e->channel, "MAVRIC_PHASE") != 0 &&
           !(*greys == 3 && !strcmp(e->channel, "MAVRIC_ACTION"));
}

/* A run info announcing 6 steps, then only the first 3 frames of them. */
static void test_that_an_exploration_cut_short_is_refused(void **state)
{
    char path[300];
    snprintf(path, sizeof path, "%s/short.lcm", dir);
    char *argv[] = {"--scenario", "scenarios/default.ini"};
    mavric_run_info_t info = {.command = "render", .argc = 2, .argv = argv, .scenario_path = "scenarios/default.ini",
                              .scenario_ini = "", .seed = 1, .width = 640, .height = 480, .dof = 5,
                              .explore_steps = 6, .explore_step_s = 0.2, .log_frames = 1};
    int greys = 0;
    rewrite_good_log(path, &info, first_three_frames, &greys);
    expect_refused(path, "has 3 of the 7 exploration frames its run info announces", "cut short");
}

/* Issue 16: run_info.c accepted NaN and infinity as recorded parameters, and
 * the replay went on with them. A log whose run info records noise-rel = nan
 * (or lk.eps-px = -inf) before the good log's events is refused naming it. */
static void refuse_recorded_value(const char *name, const char *value)
{
    char path[300];
    snprintf(path, sizeof path, "%s/nonfinite.lcm", dir);
    run_info_param t[RUN_INFO_MAX_PARAMS];
    recog_params rp = recog_params_default();
    int n = run_info_from_recog(&rp, t), hit = 0;
    char *names[RUN_INFO_MAX_PARAMS], *values[RUN_INFO_MAX_PARAMS];
    for (int i = 0; i < n; i++) {
        names[i] = t[i].name;
        values[i] = t[i].value;
        if (!strcmp(t[i].name, name)) {
            snprintf(t[i].value, sizeof t[i].value, "%s", value);
            hit = 1;
        }
    }
    assert_true(hit);
    char *argv[] = {"--scenario", "scenarios/default.ini"};
    mavric_run_info_t info = {.command = "recognize", .argc = 2, .argv = argv,
                              .scenario_path = "scenarios/default.ini", .scenario_ini = "", .seed = 1, .width = 640,
                              .height = 480, .dof = 5, .explore_steps = 6, .explore_step_s = 0.2, .log_frames = 1,
                              .nparams = n, .param_names = names, .param_values = values};
    rewrite_good_log(path, &info, other_channels, "MAVRIC_RUN_INFO");
    char needle[120];
    snprintf(needle, sizeof needle, "recorded parameter %s = '%s' is not a finite number", name, value);
    expect_refused(path, needle, path);
}

static void test_that_a_recorded_nan_or_infinity_is_refused(void **state)
{
    refuse_recorded_value("noise-rel", "nan");
    refuse_recorded_value("lk.eps-px", "-inf");
    refuse_recorded_value("mrcp-trim", "1e999");
}

static void test_that_flags_replay_cannot_honour_are_refused(void **state)
{
    char args[800];
    snprintf(args, sizeof args, "%s --from-stage coarse", good);
    expect_refused(args, "--from-stage coarse: only 'explore'", NULL);
    snprintf(args, sizeof args, "--side-by-side %s", good);
    expect_refused(args, "--side-by-side needs two logs", NULL);
    snprintf(args, sizeof args, "--side-by-side %s %s --actions-of C", good, good);
    expect_refused(args, "--actions-of must be A or B", NULL);
    snprintf(args, sizeof args, "%s %s", good, good);
    expect_refused(args, "add --side-by-side", NULL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_that_missing_empty_and_non_log_files_are_refused),
        cmocka_unit_test(test_that_truncated_logs_are_refused_saying_where),
        cmocka_unit_test(test_that_corrupt_logs_are_refused_saying_where),
        cmocka_unit_test(test_that_a_log_of_other_message_types_is_refused_by_fingerprint),
        cmocka_unit_test(test_that_a_log_without_frames_or_actions_says_what_is_missing),
        cmocka_unit_test(test_that_an_exploration_cut_short_is_refused),
        cmocka_unit_test(test_that_impossible_lengths_inside_a_message_are_refused),
        cmocka_unit_test(test_that_a_recorded_nan_or_infinity_is_refused),
        cmocka_unit_test(test_that_flags_replay_cannot_honour_are_refused),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
