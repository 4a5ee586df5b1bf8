/* The bad-input battery (issue 16): every subcommand is run, as a new user
 * would, on empty, binary, truncated, enormous (a 1 GB sparse file), NaN and
 * infinite, negative and out-of-range inputs and flags. Each must end with
 * exit status 2 and one message line that names the file or the flag, and
 * nothing may crash (make asan runs this binary against the ASan build).
 * A library function's own diagnostic ("mavric: error: FUNC: ...", logged
 * once where the failure is found, DESIGN.md) may come before that line. */
#include "mv_test.h"

#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cmd_run.h"
#include "test_telemetry_util.h"

static char dir[128];

static void put(const char *name, const char *bytes, size_t n)
{
    char path[300];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    assert_true(tu_write(path, bytes, (long)n));
}

/* A 1 GB file of zeros that takes no disk: a hole. */
static void put_huge(const char *name)
{
    char path[300];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    int fd = open(path, O_CREAT | O_WRONLY | O_TRUNC, 0644);
    assert_true(fd >= 0);
    assert_int_equal(ftruncate(fd, 1L << 30), 0);
    close(fd);
}

#define PUT(name, text) put(name, text, sizeof text - 1)

static int setup(void **state)
{
    tu_tmpdir(dir, sizeof dir, "badinput");
    if (!dir[0])
        return -1;
    static const char binary[] = "\0\x7f" "ELF\x02\x01\x01\0\0\0\0\0\xff\xfe garbage \x01\x02\x03\n\x80\x81";
    /* scenarios */
    PUT("empty.ini", "");
    put("binary.ini", binary, sizeof binary - 1);
    PUT("truncated.ini", "[camera]\nwidth = 64\nhei");
    put_huge("huge.ini");
    PUT("nan.ini", "[camera]\nfx = nan\n");
    PUT("inf.ini", "[explore]\nstep_s = inf\n");
    PUT("negative.ini", "[explore]\nsteps = -5\n");
    PUT("range.ini", "[camera]\nwidth = 100000\n");
    PUT("tiny.ini", "[camera]\nwidth = 32\nheight = 24\nfx = 30\nfy = 30\ncx = 16\ncy = 12\n[explore]\nsteps = 4\n");
    /* CSV for mi and track */
    PUT("empty.csv", "");
    put("binary.csv", binary, sizeof binary - 1);
    PUT("truncated.csv", "1.5,2\n3.25,4\n5,");
    put_huge("huge.csv");
    PUT("nan.csv", "1,2\n3,nan\n5,6\n7,8\n9,1\n");
    PUT("inf.csv", "1,2\n3,inf\n5,6\n7,8\n9,1\n");
    PUT("negative.csv", "10,10\n-4,3\n");
    PUT("range.csv", "10,10\n1e9,3\n");
    PUT("overflow.csv", "1e300,1\n-1e300,2\n1e300,3\n-1e300,5\n1e300,7\n");
    PUT("nul.csv", "1,2\n3,4\0,5\n6,7\n8,9\n");
    /* logs */
    PUT("empty.lcm", "");
    put("binary.lcm", binary, sizeof binary - 1);
    put_huge("huge.lcm");
    /* hardware INI */
    PUT("empty.hw.ini", "");
    put("binary.hw.ini", binary, sizeof binary - 1);
    PUT("truncated.hw.ini", "[hardware]\nport = /dev/ttyUSB0\nprotocol = 1\n[joint.a]\nid = 1\nmod");
    put_huge("huge.hw.ini");
    PUT("nan.hw.ini", "[hardware]\nport = /dev/null\nprotocol = 1\n[joint.a]\nid = 1\nmodel = AX-12A\n"
                      "zero_tick = 512\nmin_deg = -10\nmax_deg = 10\nmax_speed_deg_s = nan\n");
    PUT("negative.hw.ini", "[hardware]\nport = /dev/null\nprotocol = 1\n[joint.a]\nid = -1\nmodel = AX-12A\n"
                           "zero_tick = 512\nmin_deg = -10\nmax_deg = 10\nmax_speed_deg_s = 30\n");
    PUT("range.hw.ini", "[hardware]\nport = /dev/null\nprotocol = 7\n[joint.a]\nid = 1\nmodel = AX-12A\n"
                        "zero_tick = 512\nmin_deg = -10\nmax_deg = 10\nmax_speed_deg_s = 30\n");
    /* A recorded exploration (frames for track, a log to cut short for replay). */
    char cmd[900];
    snprintf(cmd, sizeof cmd, "%s render --scenario %s/tiny.ini --steps 4 --log-frames --out %s/run >/dev/null 2>&1",
             tu_bin(), dir, dir);
    if (tu_sh(cmd) != 0)
        return -1;
    snprintf(cmd, sizeof cmd, "head -c 5000 %s/run/log.lcm >%s/truncated.lcm && mkdir %s/noframes && "
                              "cp %s/binary.csv %s/noframes/rgb_0000.png && mkdir %s/emptydir",
             dir, dir, dir, dir, dir, dir);
    return tu_sh(cmd) == 0 ? 0 : -1;
}

static int teardown(void **state)
{
    tu_rmdir(dir);
    return 0;
}

/* Like cmd_run, but a run that should have been refused and went ahead
 * instead is killed after a minute (it shows as a crash, status 137). Under
 * an emulator (MV_TEST_RUNNER set, make test-arm64) a refusal itself can take
 * longer than that, so the bound is twenty minutes there. */
static void run_bounded(cmd_result *r, const char *args)
{
    char out[300], err[300], cmd[2000];
    const char *runner = getenv("MV_TEST_RUNNER");
    const int limit_s = runner && *runner ? 1200 : 60;
    snprintf(out, sizeof out, "%s/stdout.txt", dir);
    snprintf(err, sizeof err, "%s/stderr.txt", dir);
    snprintf(cmd, sizeof cmd, "timeout -s KILL %d %s %s >%s 2>%s </dev/null", limit_s, cmd_bin(), args, out, err);
    int s = system(cmd);
    r->status = WIFEXITED(s) ? WEXITSTATUS(s) : -1;
    long n;
    char *text = tu_slurp(err, &n);
    snprintf(r->err, sizeof r->err, "%s", text ? text : "");
    free(text);
}

/* Runs `mavric ARGS` (with @ replaced by the fixture directory) and checks
 * the rules; appends what broke them to fails. */
static void expect_bad(const char *args_at, const char *needle, char *fails, size_t cap)
{
    char args[1200], want[400];
    size_t o = 0;
    for (const char *p = args_at; *p && o + 200 < sizeof args; p++) {
        if (*p == '@')
            o += (size_t)snprintf(args + o, sizeof args - o, "%s", dir);
        else
            args[o++] = *p;
    }
    args[o] = '\0';
    o = 0;
    for (const char *p = needle; *p && o + 200 < sizeof want; p++) {
        if (*p == '@')
            o += (size_t)snprintf(want + o, sizeof want - o, "%s", dir);
        else
            want[o++] = *p;
    }
    want[o] = '\0';
    static cmd_result r;
    run_bounded(&r, args);
    /* One line in all, or one line of the command's own after library
     * diagnostics; that line names the file or flag. */
    int lines = 0, own = 0, named = 0, own_named = 0;
    for (char *line = r.err; *line;) {
        char *nl = strchr(line, '\n');
        char *copy = strndup(line, nl ? (size_t)(nl - line) : strlen(line));
        int hit = strstr(copy, want) != NULL;
        free(copy);
        lines++;
        named |= hit;
        if (strncmp(line, "mavric: error: ", 15) && strncmp(line, "mavric: warning: ", 17)) {
            own++;
            own_named |= hit;
        }
        if (!nl)
            break;
        line = nl + 1;
    }
    int one_message = (lines == 1 && named) || (own == 1 && own_named);
    int crashed = r.status < 0 || r.status > 128 || strstr(r.err, "AddressSanitizer") || strstr(r.err, "runtime error");
    if (r.status != 2 || !one_message || crashed) {
        size_t at = strlen(fails);
        snprintf(fails + at, cap - at, "\n  mavric %s\n    exit %d, %d lines (%d not diagnostics)%s%s, stderr: %.600s",
                 args_at, r.status, lines, own, named ? "" : ", none names ", named ? "" : needle, r.err);
    }
}

typedef struct {
    const char *args, *needle;
} bad_case;

static void run_cases(const bad_case *c, int n)
{
    static char fails[1 << 16];
    fails[0] = '\0';
    for (int i = 0; i < n; i++)
        expect_bad(c[i].args, c[i].needle, fails, sizeof fails);
    if (fails[0])
        fail_msg("%s", fails);
}

#define RUN(cases) run_cases(cases, (int)(sizeof cases / sizeof *cases))

static void test_that_bad_scenario_files_are_refused_by_every_command(void **state)
{
    static const char *const kinds[] = {"empty", "binary", "truncated", "huge", "nan", "inf", "negative", "range"};
    static const char *const cmds[] = {"recognize --no-log --scenario", "reach --no-log --scenario",
                                       "follow --no-log --shape C --scenario", "render --no-log --scenario",
                                       "imitate --no-log --target scenarios/imitate-target.ini --source",
                                       "imitate --no-log --source scenarios/default.ini --target"};
    bad_case cases[sizeof kinds / sizeof *kinds * sizeof cmds / sizeof *cmds];
    static char text[sizeof cases / sizeof *cases][2][300];
    int n = 0;
    for (size_t c = 0; c < sizeof cmds / sizeof *cmds; c++)
        for (size_t k = 0; k < sizeof kinds / sizeof *kinds; k++, n++) {
            snprintf(text[n][0], sizeof text[n][0], "%s @/%s.ini --out @/out", cmds[c], kinds[k]);
            snprintf(text[n][1], sizeof text[n][1], "@/%s.ini", kinds[k]);
            cases[n] = (bad_case){text[n][0], text[n][1]};
        }
    run_cases(cases, n);
}

static void test_that_bad_csv_files_are_refused_by_mi_and_track(void **state)
{
    static const bad_case cases[] = {
        {"mi @/empty.csv --dx 1", "@/empty.csv"},
        {"mi @/binary.csv --dx 1", "@/binary.csv"},
        {"mi @/truncated.csv --dx 1", "@/truncated.csv"},
        {"mi @/huge.csv --dx 1", "@/huge.csv"},
        {"mi @/nan.csv --dx 1", "@/nan.csv"},
        {"mi @/inf.csv --dx 1", "@/inf.csv"},
        {"mi @/nope.csv --dx 1", "@/nope.csv"},
        {"mi @/overflow.csv --dx 1", "@/overflow.csv"},
        {"mi @/nul.csv --dx 1", "@/nul.csv:2"},
        {"mi @ --dx 1", "@"},
        {"track --frames @/run --points @/empty.csv", "@/empty.csv"},
        {"track --frames @/run --points @/binary.csv", "@/binary.csv"},
        {"track --frames @/run --points @/truncated.csv", "@/truncated.csv"},
        {"track --frames @/run --points @/huge.csv", "@/huge.csv"},
        {"track --frames @/run --points @/nan.csv", "@/nan.csv"},
        {"track --frames @/run --points @/inf.csv", "@/inf.csv"},
        {"track --frames @/run --points @/negative.csv", "@/negative.csv"},
        {"track --frames @/run --points @/range.csv", "@/range.csv"},
        {"track --frames @/emptydir --corners 5", "@/emptydir"},
        {"track --frames @/noframes --corners 5", "@/noframes"},
    };
    RUN(cases);
}

static void test_that_bad_logs_are_refused_by_replay(void **state)
{
    static const bad_case cases[] = {
        {"replay @/empty.lcm", "@/empty.lcm"},
        {"replay @/binary.lcm", "@/binary.lcm"},
        {"replay @/truncated.lcm", "@/truncated.lcm"},
        {"replay @/huge.lcm", "@/huge.lcm"},
        {"replay @/nope.lcm", "@/nope.lcm"},
        {"replay @", "@"},
        {"replay --side-by-side @/run/log.lcm @/binary.lcm --actions-of A", "@/binary.lcm"},
    };
    RUN(cases);
}

static void test_that_bad_hardware_files_are_refused_by_servo_check(void **state)
{
    static const bad_case cases[] = {
        {"servo-check --hardware @/empty.hw.ini", "@/empty.hw.ini"},
        {"servo-check --hardware @/binary.hw.ini", "@/binary.hw.ini"},
        {"servo-check --hardware @/truncated.hw.ini", "@/truncated.hw.ini"},
        {"servo-check --hardware @/huge.hw.ini", "@/huge.hw.ini"},
        {"servo-check --hardware @/nan.hw.ini", "@/nan.hw.ini"},
        {"servo-check --hardware @/negative.hw.ini", "@/negative.hw.ini"},
        {"servo-check --hardware @/range.hw.ini", "@/range.hw.ini"},
        {"servo-check --hardware @/nope.hw.ini", "@/nope.hw.ini"},
    };
    RUN(cases);
}

static void test_that_bad_flags_are_refused_naming_the_flag(void **state)
{
    static const bad_case cases[] = {
        {"recognize --scenario scenarios/default.ini --steps -1", "--steps"},
        {"recognize --scenario scenarios/default.ini --steps 1e9", "--steps"},
        {"recognize --scenario scenarios/default.ini --top-k 0", "--top-k"},
        {"recognize --scenario scenarios/default.ini --noise-var nan", "--noise-var"},
        {"recognize --scenario scenarios/default.ini --noise-var inf", "--noise-var"},
        {"recognize --scenario scenarios/default.ini --noise-var -1", "--noise-var"},
        {"recognize --scenario scenarios/default.ini --seed -3", "--seed"},
        {"recognize --scenario scenarios/default.ini --seed nan", "--seed"},
        {"recognize --scenario scenarios/default.ini --stages 3", "--stages"},
        {"recognize --scenario scenarios/default.ini --method nope", "--method"},
        {"recognize --scenario scenarios/default.ini --grid 4", "--grid"},
        {"recognize --scenario scenarios/default.ini --far-anchor 0.5", "--far-anchor"},
        {"recognize --scenario scenarios/default.ini --far-anchor -1", "--far-anchor"},
        {"recognize --scenario scenarios/default.ini --fallback-near 2", "--fallback-near"},
        {"recognize --scenario", "--scenario"},
        {"recognize --scenario scenarios/default.ini --bogus", "--bogus"},
        {"reach --scenario scenarios/default.ini --goals 0", "--goals"},
        {"reach --scenario scenarios/default.ini --goals 1000", "--goals"},
        {"reach --scenario scenarios/default.ini --max-steps -5", "--max-steps"},
        {"reach --scenario scenarios/default.ini --eta nan", "--eta"},
        {"reach --scenario scenarios/default.ini --eta inf", "--eta"},
        {"reach --scenario scenarios/default.ini --radius-cm -15", "--radius-cm"},
        {"reach --scenario scenarios/default.ini --goal 1", "--goal"},
        {"reach --scenario scenarios/default.ini --goal 1,2,3,4", "--goal"},
        {"reach --scenario scenarios/default.ini --goal nan,2,3", "--goal"},
        {"reach --scenario scenarios/default.ini --method nope", "--method"},
        {"reach --scenario scenarios/default.ini --position-only", "--position-only"},
        {"reach --scenario scenarios/default.ini --pose --point link:-1", "--pose"},
        {"reach --scenario scenarios/default.ini --pose --pose-tol nan", "--pose-tol"},
        {"follow --scenario scenarios/default.ini --shape C --keep-direction --measure-direction", "--keep-direction"},
        {"follow --scenario scenarios/default.ini --shape C --keep-direction --method oracle", "--keep-direction"},
        {"follow --scenario scenarios/default.ini --shape Q", "--shape"},
        {"follow --scenario scenarios/default.ini --shape C --radius-px nan", "--radius-px"},
        {"follow --scenario scenarios/default.ini --shape C --spacing-px 0", "--spacing-px"},
        {"follow --scenario scenarios/default.ini --shape C --step-s -1", "--step-s"},
        {"imitate --source scenarios/default.ini --target scenarios/imitate-target.ini --step-s inf", "--step-s"},
        {"render --scenario scenarios/default.ini --steps -2", "--steps"},
        {"render --scenario scenarios/default.ini --steps 99999999999", "--steps"},
        {"eval --seeds 0", "--seeds"},
        {"eval --jobs -1", "--jobs"},
        {"eval --first-seed 0", "--first-seed"},
        {"eval --random 3 --first-seed 11", "--first-seed"},
        {"track --frames @/run --corners 0", "--corners"},
        {"track --frames @/run --corners 5 --win 4", "--win"},
        {"track --frames @/run --corners 5 --levels 99", "--levels"},
        {"track --frames @/run --corners 5 --fb nan", "--fb"},
        {"track --frames @/run --corners 5 --fb -1", "--fb"},
        {"mi tests/data/ksg_gauss_n50_k3.csv --dx 0", "--dx"},
        {"mi tests/data/ksg_gauss_n50_k3.csv --dx 1 --k -3", "--k"},
        {"mi tests/data/ksg_gauss_n50_k3.csv --dx 1 --base 10", "--base"},
        {"mi tests/data/ksg_gauss_n50_k3.csv", "--dx"},
        {"replay --frames-to", "--frames-to"},
        {"version --bogus", "--bogus"},
        {"nosuchcommand", "nosuchcommand"},
    };
    RUN(cases);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_that_bad_scenario_files_are_refused_by_every_command),
        cmocka_unit_test(test_that_bad_csv_files_are_refused_by_mi_and_track),
        cmocka_unit_test(test_that_bad_logs_are_refused_by_replay),
        cmocka_unit_test(test_that_bad_hardware_files_are_refused_by_servo_check),
        cmocka_unit_test(test_that_bad_flags_are_refused_naming_the_flag),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
