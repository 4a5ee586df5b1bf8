/* The run's outputs when the place they go fails (issue 16), on the mavric
 * binary: the telemetry log on a full disk (/dev/full refuses every write
 * with ENOSPC) or past a file-size limit (RLIMIT_FSIZE, SIGXFSZ ignored, as
 * a quota does), an LCM sink that refuses every message, and result files
 * that do not fit. Each is exit status 1 with one message naming what and
 * why, the arm stopped at the next action, no result printed as if the run
 * had succeeded, and no file half-written: a log ends with a whole event, a
 * result file is whole or absent and its temporary file is gone. The same
 * for a run interrupted by SIGINT (exit 130). */
#include "mv_test.h"

#include <dirent.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "app/log_reader.h"
#include "test_telemetry_util.h"

static char dir[128];

static int setup(void **state)
{
    tu_tmpdir(dir, sizeof dir, "faults-out");
    unsetenv("LCM_DEFAULT_URL");
    return dir[0] ? 0 : -1;
}

static int teardown(void **state)
{
    tu_rmdir(dir);
    return 0;
}

typedef struct {
    char out[300], err[300], run[300];
    int status;
} run;

/* Runs `mavric ARGS --out DIR/NAME` with stdout and stderr in files, under a
 * file-size limit of fsize_kib (0: none). */
static void mavric(run *r, const char *name, long fsize_kib, const char *args)
{
    snprintf(r->out, sizeof r->out, "%s/%s.out", dir, name);
    snprintf(r->err, sizeof r->err, "%s/%s.err", dir, name);
    snprintf(r->run, sizeof r->run, "%s/%s", dir, name);
    char cmd[1600];
    snprintf(cmd, sizeof cmd, "exec %s %s --out %s >%s 2>%s </dev/null", tu_bin(), args, r->run, r->out, r->err);
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        signal(SIGXFSZ, SIG_IGN); /* the write fails with EFBIG instead of killing */
        if (fsize_kib > 0) {
            struct rlimit rl = {(rlim_t)fsize_kib * 1024, (rlim_t)fsize_kib * 1024};
            setrlimit(RLIMIT_FSIZE, &rl);
        }
        execl("/bin/sh", "sh", "-c", cmd, (char *)NULL);
        _exit(127);
    }
    int st;
    assert_int_equal(waitpid(pid, &st, 0), pid);
    if (!WIFEXITED(st))
        fail_msg("%s: mavric was killed by signal %d", name, WTERMSIG(st));
    r->status = WEXITSTATUS(st);
}

static void expect_said(const run *r, const char *needle)
{
    char *s = tu_slurp(r->err, NULL);
    if (!s || !strstr(s, needle))
        fail_msg("stderr lacks '%s':\n%s", needle, s ? s : "");
    free(s);
}

/* Nothing on stdout that looks like a result. */
static void expect_no_result(const run *r)
{
    char *s = tu_slurp(r->out, NULL);
    if (s && strchr(s, '{'))
        fail_msg("a result was printed by a run that failed: %s", s);
    free(s);
}

/* No temporary file (".NAME.tmp-XXXXXX") left in the run directory. */
static void expect_no_temporaries(const char *run_dir)
{
    DIR *d = opendir(run_dir);
    if (!d)
        return; /* nothing was written at all */
    struct dirent *e;
    while ((e = readdir(d)))
        if (strstr(e->d_name, ".tmp-"))
            fail_msg("%s/%s: a temporary file was left behind", run_dir, e->d_name);
    closedir(d);
}

/* The log reads to its end: every event in it is whole. Returns the events. */
static int expect_whole_log(const char *path)
{
    log_reader *lr;
    char err[900];
    if (log_reader_open(path, &lr, err, sizeof err) != MV_OK)
        return 0; /* empty: not one event fitted */
    log_event ev;
    int rc, n = 0;
    while ((rc = log_reader_next(lr, &ev)) == 1)
        n++;
    if (rc != 0)
        fail_msg("the log does not read to its end (a half-written event?): %s", log_reader_error(lr));
    log_reader_close(lr);
    return n;
}

#define REACH "reach --scenario scenarios/default.ini --explore-steps 40 --goals 1 --quiet --json"

static void test_that_a_log_on_a_full_disk_stops_the_arm_and_exits_1(void **state)
{
    run r;
    mavric(&r, "full", 0, REACH " --lcm-url file:///dev/full?mode=w");
    assert_int_equal(r.status, 1);
    expect_said(&r, "telemetry fault: the log /dev/full cannot be written: No space left on device");
    expect_said(&r, "(robot stopped)");
    expect_no_result(&r);
}

/* The log grows past the limit during exploration (--log-frames: a frame is
 * 0.9 MB): the write that crosses it fails, the log is cut back to its last
 * whole event, and the run stops there. */
static void test_that_a_log_past_the_file_size_limit_stops_the_arm_and_ends_whole(void **state)
{
    run r;
    mavric(&r, "fsize", 4096, REACH " --log-frames");
    assert_int_equal(r.status, 1);
    expect_said(&r, "cannot be written: File too large");
    expect_said(&r, "(robot stopped)");
    expect_said(&r, "it ends with a whole one");
    expect_no_result(&r);
    char log[400];
    snprintf(log, sizeof log, "%s/log.lcm", r.run);
    assert_true(expect_whole_log(log) >= 2); /* what fitted is there */
    expect_no_temporaries(r.run);
}

/* LCM's TCP provider with no server: every publish is refused. */
static void test_that_an_lcm_sink_that_refuses_every_message_stops_the_arm(void **state)
{
    char args[400];
    snprintf(args, sizeof args, REACH " --lcm-url tcpq://127.0.0.1:%d", tu_closed_loopback_port());
    run r;
    mavric(&r, "refused", 0, args);
    assert_int_equal(r.status, 1);
    expect_said(&r, "telemetry fault:");
    expect_said(&r, "could not be published (the LCM sink refused them)");
    expect_said(&r, "(robot stopped)");
    expect_no_result(&r);
}

/* recognize's results under a 64 KiB limit: particles.csv (about 150 KB)
 * and the pictures (PNG, ~300 KB each at 640x480) do not fit. The old
 * particles.csv stays as it was, no picture is half-written (they were
 * written in place before), no temporary is left, the run says which file
 * and why and exits 1; the JSON line printed is whole and says ok false. */
static void test_that_results_that_do_not_fit_are_absent_not_half_written(void **state)
{
    run r;
    char old[400];
    snprintf(r.run, sizeof r.run, "%s/results", dir);
    assert_int_equal(mkdir(r.run, 0755), 0);
    snprintf(old, sizeof old, "%s/particles.csv", r.run);
    assert_true(tu_write(old, "old\n", 4));
    mavric(&r, "results", 64, "recognize --scenario scenarios/default.ini --steps 30 --no-log --json");
    assert_int_equal(r.status, 1);
    expect_said(&r, "particles.csv: cannot write: File too large");
    expect_said(&r, ".png: cannot write: File too large");
    expect_said(&r, "could not write the pictures");
    long n = 0;
    char *s = tu_slurp(old, &n);
    assert_non_null(s);
    assert_string_equal(s, "old\n");
    free(s);
    DIR *d = opendir(r.run);
    assert_non_null(d);
    struct dirent *e;
    char path[700];
    while ((e = readdir(d))) {
        if (!strstr(e->d_name, ".png"))
            continue;
        snprintf(path, sizeof path, "%s/%s", r.run, e->d_name);
        s = tu_slurp(path, &n);
        /* A PNG that is there is whole: it ends with its IEND chunk. */
        if (!s || n < 12 || memcmp(s + n - 8, "IEND", 4) != 0)
            fail_msg("%s is not a whole PNG (%ld bytes)", path, n);
        free(s);
    }
    closedir(d);
    expect_no_temporaries(r.run);
    s = tu_slurp(r.out, &n);
    assert_non_null(s);
    if (n < 2 || s[0] != '{' || strcmp(s + n - 2, "}\n") != 0 || !strstr(s, "\"ok\":false"))
        fail_msg("the JSON line is not whole, or says ok: %s", s);
    free(s);
}

/* ---- interrupted: whole outputs or none ----
 * SIGINT during recognize's exploration and during its search: exit 130,
 * stdout holds whole JSON lines only, the run directory no temporary and no
 * half-written CSV, and the log reads to its end. */
static void expect_whole_lines(const char *path)
{
    long n = 0;
    char *s = tu_slurp(path, &n);
    assert_non_null(s);
    for (char *line = s; *line;) {
        char *nl = strchr(line, '\n');
        if (!nl || line[0] != '{' || nl[-1] != '}')
            fail_msg("%s: a line that is not a whole JSON object: %.80s", path, line);
        line = nl + 1;
    }
    free(s);
}

static void expect_whole_csvs(const char *run_dir)
{
    DIR *d = opendir(run_dir);
    assert_non_null(d);
    struct dirent *e;
    char path[700];
    while ((e = readdir(d))) {
        if (!strstr(e->d_name, ".csv"))
            continue;
        snprintf(path, sizeof path, "%s/%s", run_dir, e->d_name);
        long n = 0;
        char *s = tu_slurp(path, &n);
        if (!s || n == 0 || s[n - 1] != '\n')
            fail_msg("%s is not whole (%ld bytes, no final newline)", path, n);
        free(s);
    }
    closedir(d);
}

static void interrupt_recognize(const char *name, const char *marker)
{
    char out[300], err[300], run_dir[300], cmd[1200];
    snprintf(out, sizeof out, "%s/%s.out", dir, name);
    snprintf(err, sizeof err, "%s/%s.err", dir, name);
    snprintf(run_dir, sizeof run_dir, "%s/%s", dir, name);
    snprintf(cmd, sizeof cmd, "exec %s recognize --scenario scenarios/default.ini --steps 40 --json --out %s "
                              ">%s 2>%s </dev/null", tu_bin(), run_dir, out, err);
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        execl("/bin/sh", "sh", "-c", cmd, (char *)NULL);
        _exit(127);
    }
    for (int i = 0;; i++) { /* a bound against a hang, not a timing */
        char *s = tu_slurp(err, NULL);
        int hit = s && strstr(s, marker);
        free(s);
        if (hit)
            break;
        int st;
        if (waitpid(pid, &st, WNOHANG) == pid)
            fail_msg("mavric ended before printing '%s'", marker);
        if (i == 12000) {
            kill(pid, SIGKILL);
            fail_msg("no '%s' from mavric in two minutes", marker);
        }
        usleep(10000);
    }
    kill(pid, SIGINT);
    int st;
    assert_int_equal(waitpid(pid, &st, 0), pid);
    assert_true(WIFEXITED(st));
    assert_int_equal(WEXITSTATUS(st), 130);
    expect_whole_lines(out);
    expect_no_temporaries(run_dir);
    expect_whole_csvs(run_dir);
    char log[400];
    snprintf(log, sizeof log, "%s/log.lcm", run_dir);
    assert_true(expect_whole_log(log) > 0);
    char *s = tu_slurp(err, NULL);
    assert_null(strstr(s, "no answer")); /* an interrupt is not a failed recognition */
    free(s);
}

static void test_that_sigint_while_exploring_leaves_whole_outputs(void **state)
{
    interrupt_recognize("int-explore", "explore: step 20/");
}

static void test_that_sigint_while_searching_leaves_whole_outputs(void **state)
{
    interrupt_recognize("int-search", "explore: step 40/40");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_that_a_log_on_a_full_disk_stops_the_arm_and_exits_1),
        cmocka_unit_test(test_that_a_log_past_the_file_size_limit_stops_the_arm_and_ends_whole),
        cmocka_unit_test(test_that_an_lcm_sink_that_refuses_every_message_stops_the_arm),
        cmocka_unit_test(test_that_results_that_do_not_fit_are_absent_not_half_written),
        cmocka_unit_test(test_that_sigint_while_exploring_leaves_whole_outputs),
        cmocka_unit_test(test_that_sigint_while_searching_leaves_whole_outputs),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
