/* mavric eval: the simulated counterparts of the paper's experiments in one
 * command (sec. IV): the reaching table (MAVRIC and Oracle VS on every
 * tool), self-recognition across the shipped scenarios (MAVRIC and
 * Max-motion), the ablations (1 vs 2 stages, noise variance, K), error
 * against exploration length, and the control-point precision-recall curve
 * with and without outlier removal, and control of any point (link control
 * points, tip and direction, a tool change). Every run is this binary's own `reach`
 * or `recognize` command (so the numbers are those the commands print),
 * run in parallel; tools/plot-eval.py turns their JSON into Markdown tables
 * and PNG plots. */
#include <errno.h>
#include <stdarg.h>
#include <fcntl.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "app/args.h"
#include "app/commands.h"
#include "app/eval_jobs.h"
#include "app/rig.h"
#include "common/mv_outfile.h"

extern char **environ;

#define EVAL_MAX_JOBS 4096
#define EVAL_MAX_ARGS 40

typedef struct {
    char experiment[32], label[64], x[32];
    char args[512];
} eval_job;

static eval_job g_jobs[EVAL_MAX_JOBS];
static int g_njobs;

#define add_job eval_add_job
void eval_add_job(const char *experiment, const char *label, const char *x, const char *fmt, ...)
{
    if (g_njobs >= EVAL_MAX_JOBS)
        return;
    eval_job *j = &g_jobs[g_njobs++];
    snprintf(j->experiment, sizeof j->experiment, "%s", experiment);
    snprintf(j->label, sizeof j->label, "%s", label);
    snprintf(j->x, sizeof j->x, "%s", x);
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(j->args, sizeof j->args, fmt, ap);
    va_end(ap);
}

static const char *TOOLS[] = {"no-tool", "wrench", "pliers", "pencil", "marker"};
static const char *SCENARIOS[] = {"default", "no-tool", "pencil", "marker", "wrench", "pliers",
                                  "amputated", "handheld", "distractor"};

static void plan(int quick, int first, int seeds)
{
    const int ntools = 5, nsc = 9;
    const char *rsteps = quick ? " --steps 30" : "";
    char x[32];
    for (int s = first; s < first + seeds; s++) {
        for (int t = 0; t < ntools; t++) {
            add_job("reach", "mavric", TOOLS[t], "reach --scenario scenarios/%s.ini --method mavric --seed %d --json --quiet --no-log%s",
                    TOOLS[t], s, quick ? " --goals 3 --explore-steps 50" : "");
            add_job("reach", "oracle", TOOLS[t], "reach --scenario scenarios/%s.ini --method oracle --seed %d --json --quiet --no-log%s",
                    TOOLS[t], s, quick ? " --goals 3" : "");
        }
        for (int i = 0; i < nsc; i++)
            for (int m = 0; m < 2; m++)
                add_job("recog", m ? "maxmotion" : "mavric", SCENARIOS[i],
                        "recognize --scenario scenarios/%s.ini --method %s --seed %d --json --no-log --no-pictures%s",
                        SCENARIOS[i], m ? "maxmotion" : "mavric", s, rsteps);
        /* Ablations on the tool settings (quick: the marker only), the
         * paper's letters: A 1-stage, B-F noise 0..3.2, G/H K = 1, 5. */
        for (int t = quick ? 4 : 0; t < ntools; t++) {
            add_job("ablation", "stages", "1", "recognize --scenario scenarios/%s.ini --stages 1 --seed %d --json --no-log --no-pictures%s", TOOLS[t], s, rsteps);
            add_job("ablation", "stages", "2", "recognize --scenario scenarios/%s.ini --stages 2 --seed %d --json --no-log --no-pictures%s", TOOLS[t], s, rsteps);
            static const double NOISE[] = {0, 0.4, 0.8, 1.6, 3.2};
            for (int k = 0; k < 5; k++) {
                snprintf(x, sizeof x, "%g", NOISE[k]);
                add_job("ablation", "noise_var", x, "recognize --scenario scenarios/%s.ini --noise-var %g --seed %d --json --no-log --no-pictures%s",
                        TOOLS[t], NOISE[k], s, rsteps);
            }
            static const int K[] = {1, 5, 15};
            for (int k = 0; k < 3; k++) {
                snprintf(x, sizeof x, "%d", K[k]);
                add_job("ablation", "top_k", x, "recognize --scenario scenarios/%s.ini --top-k %d --seed %d --json --no-log --no-pictures%s",
                        TOOLS[t], K[k], s, rsteps);
            }
            static const int STEPS[] = {10, 20, 30, 50, 100};
            for (int k = 0; k < 5; k++) {
                snprintf(x, sizeof x, "%d", STEPS[k]);
                add_job("explore_len", TOOLS[t], x, "recognize --scenario scenarios/%s.ini --steps %d --seed %d --json --no-log --no-pictures",
                        TOOLS[t], STEPS[k], s);
            }
        }
        /* Control of any point (docs/results/any-point.md): the last
         * two links' control points, tip and direction against the tip
         * alone, and a tool change in the middle of a reach (quick: one
         * link and one pose run of 3 goals, no tool change). */
        static const char *POINT_TOOLS[] = {"no-tool", "pencil", "marker"};
        for (int t = quick ? 2 : 0; t < 3; t++)
            for (int l = 1; l <= (quick ? 1 : 2); l++) {
                snprintf(x, sizeof x, "link:-%d", l);
                add_job("point", x, POINT_TOOLS[t], "reach --scenario scenarios/%s.ini --point link:-%d --seed %d --json --quiet --no-log%s",
                        POINT_TOOLS[t], l, s, quick ? " --goals 3 --explore-steps 50" : "");
            }
        for (int t = 1; t < (quick ? 2 : 3); t++)
            for (int o = 0; o < (quick ? 1 : 2); o++)
                add_job("point", o ? "position-only" : "pose", POINT_TOOLS[t], "reach --scenario scenarios/%s.ini --pose%s --seed %d --json --quiet --no-log%s",
                        POINT_TOOLS[t], o ? " --position-only" : "", s, quick ? " --goals 3" : "");
        if (!quick)
            add_job("tool_change", "marker to pencil", "tool-change", "reach --scenario scenarios/tool-change.ini --between sequence --detect-tool-change --seed %d --json --quiet --no-log", s);
        /* Precision-recall of the control points: the threshold delta swept,
         * with the variance outlier test (default) and without (0 px^2). */
        static const double DELTA[] = {0.05, 0.1, 0.25, 0.5, 0.7, 1.0, 1.5, 2.0};
        for (int t = 0; t < (quick ? 1 : ntools); t++)
            for (int k = 0; k < 8; k++) {
                snprintf(x, sizeof x, "%g", DELTA[k]);
                add_job("pr", "with outlier removal", x, "recognize --scenario scenarios/%s.ini --threshold %g --seed %d --json --no-log --no-pictures%s",
                        TOOLS[t], DELTA[k], s, rsteps);
                add_job("pr", "without outlier removal", x, "recognize --scenario scenarios/%s.ini --threshold %g --outlier-var 0 --seed %d --json --no-log --no-pictures%s",
                        TOOLS[t], DELTA[k], s, rsteps);
            }
    }
}

/* Starts job i: this binary with its arguments, stdout to DIR/json/i.json,
 * stderr to DIR/json/i.err, its own run directory under DIR/runs. */
static pid_t start(const char *self, const char *dir, int i)
{
    static char buf[1024];
    snprintf(buf, sizeof buf, "%s --out %s/runs/%d", g_jobs[i].args, dir, i);
    char *argv[EVAL_MAX_ARGS + 2];
    int n = 0;
    argv[n++] = (char *)self;
    for (char *tok = strtok(buf, " "); tok && n < EVAL_MAX_ARGS; tok = strtok(NULL, " "))
        argv[n++] = tok;
    argv[n] = NULL;
    char out[700], err[700];
    snprintf(out, sizeof out, "%s/json/%d.json", dir, i);
    snprintf(err, sizeof err, "%s/json/%d.err", dir, i);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, out, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&fa, 2, err, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    pid_t pid = -1;
    if (posix_spawn(&pid, self, &fa, NULL, argv, environ) != 0)
        pid = -1;
    posix_spawn_file_actions_destroy(&fa);
    return pid;
}

int eval_job_count(void) { return g_njobs; }

int eval_write_jobs(const char *dir)
{
    char path[700], err[700];
    snprintf(path, sizeof path, "%s/jobs.tsv", dir);
    mv_outfile jobs_of;
    if (mv_outfile_open(&jobs_of, path, err, sizeof err) != MV_OK) {
        fprintf(stderr, "mavric: eval: %s\n", err);
        return 1;
    }
    fprintf(jobs_of.f, "index\texperiment\tlabel\tx\targs\n");
    for (int i = 0; i < g_njobs; i++)
        fprintf(jobs_of.f, "%d\t%s\t%s\t%s\t%s\n", i, g_jobs[i].experiment, g_jobs[i].label, g_jobs[i].x,
                g_jobs[i].args);
    if (mv_outfile_commit(&jobs_of, err, sizeof err) != MV_OK) {
        fprintf(stderr, "mavric: eval: %s\n", err);
        return 1;
    }
    return 0;
}

int eval_run_all(const char *self, const char *dir, int jobs)
{
    int next = 0, running = 0, done = 0, failed = 0;
    while (done < g_njobs) {
        while (running < jobs && next < g_njobs) {
            if (start(self, dir, next) < 0) {
                failed++;
                done++;
            } else {
                running++;
            }
            next++;
        }
        int st;
        pid_t p = wait(&st);
        if (p < 0) {
            if (errno == EINTR)
                continue;
            break;
        }
        running--;
        done++;
        failed += !(WIFEXITED(st) && WEXITSTATUS(st) == 0);
        fprintf(stderr, "\reval: %d/%d runs done (%d failed)", done, g_njobs, failed);
    }
    fputc('\n', stderr);
    return failed;
}

static int cmd_eval(int argc, char **argv)
{
    int quick = 0, seeds = 0, first = 1, jobs = 0, random = 0, robustness = 0, tip = -1;
    uint64_t seed = 1;
    const char *out = NULL, *task = "recognize", *cell = NULL;
    const arg_spec specs[] = {
        {"--quick", ARG_FLAG, &quick, 0, "one seed, short explorations, 3 goals: under 2 minutes", 0, 0, 0},
        {"--out", ARG_STRING, &out, "DIR", "where results, tables.md and the plots go (default runs/eval)", 0, 0, 0},
        {"--seeds", ARG_INT, &seeds, "N", "seeds 1..N (default 10; --quick: 1)", 1, 100, 0},
        {"--first-seed", ARG_INT, &first, "F", "the tables' seeds start at F instead: F..F+N-1 (11 with the default 10 gives the README's reporting seeds; 1-10 are the tuning seeds)", 1, 1000000, 0},
        {"--jobs", ARG_INT, &jobs, "J", "runs in parallel (default: the processors online)", 1, 256, 0},
        {"--random", ARG_INT, &random, "N", "instead: N scenes drawn from the documented random distribution (scenarios/README.md), one CSV row each and a summary JSON line", 1, 10000, 0},
        {"--seed", ARG_U64, &seed, "S", "with --random: the first scene's seed (default 1; tuning 1-100, reporting 1001-1200)", 0, 0, 0},
        {"--robustness", ARG_FLAG, &robustness, 0, "instead: each artefact of the real cell alone at off, the profile's value and twice it, against recognition error and reaching ETR (docs/eval/robustness.png); --quick: seed 11 only and 3 goals", 0, 0, 0},
        {"--task", ARG_STRING, &task, "T", "with --random: recognize (default) or reach (9 goals per scene)", 0, 0, 0},
        {"--cell", ARG_STRING, &cell, "C", "with --random: ideal (default: issue 13's cell), real (every scene in the realistic cell of scenarios/real: look real, shadows, position servos, the SR300 or D435 profile) or mixed (either, one in two)", 0, 0, 0},
        {"--tip", ARG_INT, &tip, "0|1", "with --random: every run's --tip (default 1: the tip walk; 0: the paper's top-K mean)", 0, 1, 0},
        {0},
    };
    const arg_command cmd = {
        "mavric eval [--quick] [--out DIR] | mavric eval --robustness [--quick] [--seeds N] | mavric eval --random N [--seed S] [--task recognize|reach] [--cell ideal|real|mixed] [--tip 0|1] [--out DIR]",
        "Runs the simulated counterparts of the paper's experiments: the reaching table (MAVRIC\n"
        "and Oracle VS on no-tool, wrench, pliers, pencil, marker: median error and ETR), the\n"
        "self-recognition table on every shipped scenario (MAVRIC and Max-motion), the ablations\n"
        "(1 vs 2 stages; noise variance 0, 0.4, 0.8, 1.6, 3.2; K 1, 5, 15), error against\n"
        "exploration length (10, 20, 30, 50, 100 steps) and the control-point precision-recall\n"
        "curve with and without outlier removal, and control of any point (the last two links'\n"
        "control points; tip and direction against the tip alone; a tool change mid-reach).\n"
        "Writes DIR/jobs.tsv, DIR/json/*.json (one per run), and, through tools/plot-eval.py,\n"
        "DIR/tables.md and DIR/*.png.\n"
        "With --random N: N scenes drawn from seeds S..S+N-1 (camera anywhere on a shell around\n"
        "the arm, five image sizes, every tool and amputation, light, noise, shake, distractor,\n"
        "clutter and exploration length; draws whose end-effector is out of view or hidden at\n"
        "the first frame are redrawn and counted), each run through recognize (or reach):\n"
        "DIR/random.csv (one row per scene: what was drawn and the result) and one summary JSON\n"
        "line on stdout (region hit rate, median, 90th percentile and max error, compute).",
        specs, 0, 0,
    };
    int r = args_parse(&cmd, argc, argv, NULL, NULL);
    if (r != ARGS_OK)
        return r == ARGS_HELP ? 0 : 2;
    if (!seeds)
        seeds = quick ? 1 : 10;
    if (!jobs) {
        long n = sysconf(_SC_NPROCESSORS_ONLN);
        jobs = n > 0 ? (int)n : 1;
    }
    if (random && robustness) {
        fprintf(stderr, "mavric: eval: --random and --robustness are two different plans: give one\n");
        return 2;
    }
    if (first != 1 && (random || robustness)) {
        fprintf(stderr, "mavric: eval: --first-seed is for the tables' plan (--random takes --seed; --robustness its own seeds)\n");
        return 2;
    }
    if ((tip >= 0 || cell) && !random) {
        fprintf(stderr, "mavric: eval: --tip and --cell are for --random (the tables' plans set their own)\n");
        return 2;
    }
    if (cell && strcmp(cell, "ideal") != 0 && strcmp(cell, "real") != 0 && strcmp(cell, "mixed") != 0) {
        fprintf(stderr, "mavric: eval: --cell %s: need ideal, real or mixed\n", cell);
        return 2;
    }
    if (strcmp(task, "recognize") != 0 && strcmp(task, "reach") != 0) {
        fprintf(stderr, "mavric: eval: --task %s: need recognize or reach\n", task);
        return 2;
    }
    if (!out)
        out = random ? "runs/eval-random" : robustness ? "runs/eval-robustness" : "runs/eval";
    char path[700];
    snprintf(path, sizeof path, "%s/json", out);
    if (rig_mkdirs(path) != MV_OK) {
        fprintf(stderr, "mavric: eval: --out %s: cannot create the directory\n", out);
        return 2;
    }
    char self[512];
    ssize_t n = readlink("/proc/self/exe", self, sizeof self - 1);
    if (n <= 0) {
        fprintf(stderr, "mavric: eval: cannot find this program's path\n");
        return 1;
    }
    self[n] = '\0';
    g_njobs = 0;
    if (random)
        return eval_random_cmd(self, out, random, seed, task, tip < 0 ? 1 : tip, cell ? cell : "ideal", jobs);
    if (robustness)
        return eval_robust_cmd(self, out, quick, seeds, jobs);
    plan(quick, first, seeds);
    if (eval_write_jobs(out))
        return 1;
    FILE *f;
    fprintf(stderr, "eval: %d runs (%s, %d seed%s), %d in parallel, results in %s\n", g_njobs,
            quick ? "quick" : "full", seeds, seeds > 1 ? "s" : "", jobs, out);
    int failed = eval_run_all(self, out, jobs);
    char plot[1200];
    snprintf(plot, sizeof plot, "/usr/bin/python3 tools/plot-eval.py '%s'", out);
    int ps = system(plot);
    if (ps != 0) {
        fprintf(stderr, "mavric: eval: tools/plot-eval.py failed (run it from the repository root)\n");
        return 1;
    }
    snprintf(path, sizeof path, "%s/tables.md", out);
    if ((f = fopen(path, "r"))) {
        char line[1024];
        while (fgets(line, sizeof line, f))
            fputs(line, stdout);
        fclose(f);
    }
    if (failed)
        fprintf(stderr, "eval: %d runs failed (their stderr is in %s/json/*.err)\n", failed, out);
    return 0;
}

MV_COMMAND("eval", "run the paper's experiments on the simulator: tables and plots", cmd_eval);
