/* mavric eval --robustness: which of the real cell's artefacts costs what.
 * Each factor of scenarios/real/no-tool.ini (camera profile sr300, position
 * servos, look real, shadows) is set alone to off and to twice its value,
 * every other factor kept at the profile's; the profile itself is the
 * middle level, shared by every factor. Each variant is a scenario file
 * (the base file and one more section setting the one key: a later key
 * overrides), run through this binary's own recognize and reach (MAVRIC,
 * --between return) commands; tools/plot-robustness.py draws recognition
 * error and reaching ETR against the three levels. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app/eval_jobs.h"
#include "app/rig.h"
#include "app/scenario.h"
#include "common/mv_outfile.h"

#define ROBUST_BASE "scenarios/real/no-tool.ini"

/* The sr300 profile and the position servos' values, as scenarios/README.md
 * gives them with their sources; "off" is what the ideal cell has. A factor
 * with no "twice" (NULL) has only two levels. */
typedef struct {
    const char *section, *key, *off, *twice;
} robust_factor;

static const robust_factor FACTORS[] = {
    {"camera", "latency_ms", "0", "200"},
    {"camera", "exposure_ms", "0", "66"},
    {"camera", "rolling_shutter_ms", "0", "60"},
    {"camera", "drop_rate", "0", "0.02"},
    {"camera", "gain_flicker", "0", "0.02"},
    {"camera", "vignetting", "0", "0.3"},
    {"camera", "depth_noise_per_m2", "0", "5"},
    {"camera", "depth_edge_px", "0", "8"},
    {"camera", "depth_min_width_px", "0", "6"},
    {"camera", "depth_flying", "0", "0.4"},
    {"camera", "depth_dropout", "0", "0.02"},
    {"camera", "depth_dark_loss", "0", "1"},
    {"camera", "depth_offset_px", "0, 0", "2, 0"},
    {"robot", "backlash_deg", "0", "0.66"},
    {"robot", "deadband_deg", "0", "0.58"},
    {"robot", "command_latency_ms", "0", "8"},
    {"scene", "shadows", "0", NULL},
    {"scene", "look", "textured", NULL},
};
#define ROBUST_NFACTORS ((int)(sizeof FACTORS / sizeof FACTORS[0]))

/* Writes DIR/ini/<key>-<level>.ini: the base file, then the one key. The
 * variant is loaded as any run would load it, so a value out of range is
 * caught here, before anything runs. 0 on success. */
static int write_variant(const char *out, const robust_factor *f, const char *level, const char *value,
                         char *path, size_t n)
{
    snprintf(path, n, "%s/ini/%s-%s.ini", out, f->key, level);
    FILE *in = fopen(ROBUST_BASE, "r");
    if (!in) {
        fprintf(stderr, "mavric: eval: %s: cannot read it (run from the repository root)\n", ROBUST_BASE);
        return 1;
    }
    mv_outfile of;
    char err[700];
    if (mv_outfile_open(&of, path, err, sizeof err) != MV_OK) {
        fclose(in);
        fprintf(stderr, "mavric: eval: %s\n", err);
        return 1;
    }
    char line[512];
    while (fgets(line, sizeof line, in))
        fputs(line, of.f);
    fclose(in);
    fprintf(of.f, "\n; eval --robustness: %s alone at %s\n[%s]\n%s = %s\n", f->key, level, f->section, f->key, value);
    if (mv_outfile_commit(&of, err, sizeof err) != MV_OK) {
        fprintf(stderr, "mavric: eval: %s\n", err);
        return 1;
    }
    mv_scenario sc;
    if (scenario_load(path, &sc, err, (int)sizeof err) != MV_OK) {
        fprintf(stderr, "mavric: eval: robustness variant %s: %s\n", path, err);
        return 1;
    }
    return 0;
}

/* task 0: the recognition run of a variant, 1: its reaching run. */
static void add_run(int task, const char *factor, const char *level, const char *ini, int seed, int quick)
{
    if (task == 0)
        eval_add_job("robust_recog", factor, level, "recognize --scenario %s --seed %d --json --no-log --no-pictures",
                     ini, seed);
    else
        eval_add_job("robust_reach", factor, level, "reach --scenario %s --seed %d --between return --goals %d --json "
                     "--quiet --no-log", ini, seed, quick ? 3 : 9);
}

int eval_robust_cmd(const char *self, const char *out, int quick, int seeds, int jobs)
{
    char path[800];
    snprintf(path, sizeof path, "%s/ini", out);
    if (rig_mkdirs(path) != MV_OK) {
        fprintf(stderr, "mavric: eval: --out %s: cannot create the directory\n", out);
        return 2;
    }
    /* Reporting seeds 11.. (1-4 are the tuning seeds). Every recognition
     * run comes before the reaching runs (which take several times longer),
     * so that a sweep cut short still has the recognition panel whole. */
    for (int task = 0; task < 2; task++)
        for (int s = 11; s < 11 + seeds; s++) {
            add_run(task, "profile", "profile", ROBUST_BASE, s, quick);
            for (int i = 0; i < ROBUST_NFACTORS; i++) {
                const robust_factor *f = &FACTORS[i];
                if (write_variant(out, f, "off", f->off, path, sizeof path))
                    return 1;
                add_run(task, f->key, "off", path, s, quick);
                if (f->twice) {
                    if (write_variant(out, f, "twice", f->twice, path, sizeof path))
                        return 1;
                    add_run(task, f->key, "twice", path, s, quick);
                }
            }
        }
    if (eval_write_jobs(out))
        return 1;
    fprintf(stderr, "eval: robustness: %d runs (%s, seeds 11-%d), %d in parallel, results in %s\n", eval_job_count(),
            quick ? "quick: 3 goals" : "full: 9 goals", 10 + seeds, jobs, out);
    int failed = eval_run_all(self, out, jobs);
    char plot[1200];
    snprintf(plot, sizeof plot, "/usr/bin/python3 tools/plot-robustness.py '%s' docs/eval/robustness.png", out);
    if (system(plot) != 0) {
        fprintf(stderr, "mavric: eval: tools/plot-robustness.py failed (run it from the repository root)\n");
        return 1;
    }
    if (failed)
        fprintf(stderr, "eval: %d runs failed (their stderr is in %s/json/*.err)\n", failed, out);
    return 0;
}
