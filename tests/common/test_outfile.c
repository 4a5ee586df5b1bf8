/* Output files are whole or absent (common/mv_outfile.h): a commit renames a
 * file whose every byte was written; a write that fails (here a file-size
 * limit, which fails write(2) with EFBIG just as a full disk fails it with
 * ENOSPC) leaves the old file, or none, no temporary file, and one line
 * naming the file. Also mavric's stdout: a --json line that cannot be written
 * is exit 1 with a message, not a silent 0 (issue 16). */
#include "mv_test.h"

#include <dirent.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include "cmd_run.h"
#include "common/mv_outfile.h"
#include "common/mv_stop.h"

static char dir[64];

static int setup(void **state)
{
    snprintf(dir, sizeof dir, "/tmp/mavric-outfile-XXXXXX");
    return mkdtemp(dir) ? 0 : -1;
}

static int teardown(void **state)
{
    char cmd[128];
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    return system(cmd) == 0 ? 0 : -1;
}

/* Entries in dir other than . and .. */
static int entries(void)
{
    DIR *d = opendir(dir);
    assert_non_null(d);
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d)))
        n += strcmp(e->d_name, ".") && strcmp(e->d_name, "..");
    closedir(d);
    return n;
}

static char *slurp(const char *path)
{
    FILE *f = fopen(path, "r");
    if (!f)
        return NULL;
    static char buf[4096];
    size_t n = fread(buf, 1, sizeof buf - 1, f);
    buf[n] = '\0';
    fclose(f);
    return buf;
}

static void test_that_a_committed_file_has_every_line_and_no_temporary_remains(void **state)
{
    char path[128], err[256];
    snprintf(path, sizeof path, "%s/a.csv", dir);
    mv_outfile o;
    assert_int_equal(mv_outfile_open(&o, path, err, sizeof err), MV_OK);
    assert_null(slurp(path)); /* nothing under the final name while writing */
    fprintf(o.f, "x,y\n1,2\n");
    assert_int_equal(mv_outfile_commit(&o, err, sizeof err), MV_OK);
    assert_string_equal(slurp(path), "x,y\n1,2\n");
    assert_int_equal(entries(), 1);
    unlink(path);
}

static void test_that_a_failed_write_keeps_the_old_file_and_says_which(void **state)
{
    char path[128], err[256];
    snprintf(path, sizeof path, "%s/b.csv", dir);
    FILE *old = fopen(path, "w");
    fputs("old\n", old);
    fclose(old);

    /* A 64 KiB file-size limit; SIGXFSZ ignored so write(2) fails with EFBIG. */
    struct rlimit saved, lim;
    getrlimit(RLIMIT_FSIZE, &saved);
    lim = saved;
    lim.rlim_cur = 64 * 1024;
    void (*prev)(int) = signal(SIGXFSZ, SIG_IGN);
    assert_int_equal(setrlimit(RLIMIT_FSIZE, &lim), 0);
    mv_outfile o;
    mv_status opened = mv_outfile_open(&o, path, err, sizeof err);
    for (int i = 0; opened == MV_OK && i < 20000; i++)
        fprintf(o.f, "%d,0.123456789\n", i);
    mv_status committed = opened == MV_OK ? mv_outfile_commit(&o, err, sizeof err) : opened;
    setrlimit(RLIMIT_FSIZE, &saved);
    signal(SIGXFSZ, prev);

    assert_int_equal(opened, MV_OK);
    assert_int_equal(committed, MV_ERR_IO);
    char want[200];
    snprintf(want, sizeof want, "%s: cannot write: File too large", path);
    assert_string_equal(err, want);
    assert_string_equal(slurp(path), "old\n");
    assert_int_equal(entries(), 1);
    unlink(path);
}

static void test_that_an_unwritable_place_is_refused_naming_it(void **state)
{
    char err[256];
    mv_outfile o;
    assert_int_equal(mv_outfile_open(&o, "/nonexistent-dir/c.csv", err, sizeof err), MV_ERR_IO);
    assert_null(o.f);
    assert_string_equal(err, "/nonexistent-dir/c.csv: cannot write: No such file or directory");
    assert_int_equal(mv_outfile_commit(&o, err, sizeof err), MV_ERR_IO);
}

static void test_that_mavric_reports_a_stdout_it_cannot_write(void **state)
{
    char cmd[600], errpath[128];
    snprintf(errpath, sizeof errpath, "%s/err.txt", dir);
    snprintf(cmd, sizeof cmd, "%s mi tests/data/ksg_gauss_n50_k3.csv --dx 1 --json >/dev/full 2>%s", cmd_bin(),
             errpath);
    int s = system(cmd);
    assert_true(WIFEXITED(s));
    assert_int_equal(WEXITSTATUS(s), 1);
    assert_string_equal(slurp(errpath), "mavric: mi: cannot write the output to stdout: No space left on device\n");
    cmd_result r;
    cmd_run(&r, "mi tests/data/ksg_gauss_n50_k3.csv --dx 1 --json");
    assert_int_equal(r.status, 0);
    unlink(errpath);
}

/* A second signal exits at once (common/mv_stop.c), in the middle of
 * whatever was being written: the file being written is left absent, not
 * as a temporary beside its name; one already committed stays. */
static void test_that_a_second_signal_leaves_no_temporary(void **state)
{
    char done[128], busy[128], err[256];
    snprintf(done, sizeof done, "%s/done.csv", dir);
    snprintf(busy, sizeof busy, "%s/busy.csv", dir);
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        mv_stop_install();
        mv_outfile a, b;
        if (mv_outfile_open(&a, done, err, sizeof err) != MV_OK)
            _exit(3);
        fprintf(a.f, "x\n1\n");
        if (mv_outfile_commit(&a, err, sizeof err) != MV_OK || mv_outfile_open(&b, busy, err, sizeof err) != MV_OK)
            _exit(3);
        fprintf(b.f, "x\n");
        fflush(b.f); /* half of it on disk, in the temporary */
        raise(SIGINT);
        raise(SIGINT); /* the user insists */
        _exit(4);
    }
    int st;
    assert_int_equal(waitpid(pid, &st, 0), pid);
    assert_true(WIFEXITED(st));
    assert_int_equal(WEXITSTATUS(st), 130);
    assert_string_equal(slurp(done), "x\n1\n");
    assert_null(slurp(busy));
    assert_int_equal(entries(), 1); /* done.csv, and no .busy.csv.tmp-* */
    unlink(done);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_that_a_committed_file_has_every_line_and_no_temporary_remains),
        cmocka_unit_test(test_that_a_second_signal_leaves_no_temporary),
        cmocka_unit_test(test_that_a_failed_write_keeps_the_old_file_and_says_which),
        cmocka_unit_test(test_that_an_unwritable_place_is_refused_naming_it),
        cmocka_unit_test(test_that_mavric_reports_a_stdout_it_cannot_write),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
