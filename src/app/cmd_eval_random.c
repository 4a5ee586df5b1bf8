/* mavric eval --random: N scenes from the random distribution of
 * src/eval/eval_random.h, each written as a scenario INI file and run
 * through this binary's own recognize (or reach) command in parallel; one
 * CSV row per scene (what was drawn, and the result) and one summary JSON
 * line. The draws and their ground-truth visibility check are made here,
 * before any run; the method sees only its scenario, as any user's. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "app/eval_jobs.h"
#include "app/rig.h"
#include "app/scenario.h"
#include "common/mv_median.h"
#include "eval/eval_random.h"

#define RANDOM_MAX_REDRAWS 200 /* per scene: a draw with the end-effector in view is far likelier */

typedef struct {
    uint64_t seed;
    int redraws;
    eval_random_scene s;
} drawn;

/* The number after "key": in a one-line JSON object; NAN when absent or not
 * a number (a run with no depth at its MRCP writes "ee_error_cm":null, which
 * strtod alone would read as 0 cm: a perfect run). */
static double json_num(const char *json, const char *key)
{
    char pat[80];
    snprintf(pat, sizeof pat, "\"%s\":", key);
    const char *p = strstr(json, pat);
    if (!p)
        return NAN;
    char *end;
    const double x = strtod(p + strlen(pat), &end);
    return end == p + strlen(pat) ? NAN : x;
}

static int json_has(const char *json, const char *text) { return strstr(json, text) != NULL; }

/* The median of the numbers in "key":[...] (nulls and a missing key left
 * out); NAN when there are none. */
static double json_array_median(const char *json, const char *key)
{
    char pat[80];
    snprintf(pat, sizeof pat, "\"%s\":[", key);
    const char *p = strstr(json, pat);
    double v[64];
    int n = 0;
    for (p = p ? p + strlen(pat) : NULL; p && *p && *p != ']' && n < 64;) {
        char *end;
        double x = strtod(p, &end);
        if (end != p && isfinite(x))
            v[n++] = x;
        p = strpbrk(end != p ? end : p, ",]");
        if (p && *p == ',')
            p++;
    }
    return n ? mv_median_sort(v, n) : NAN; /* at most 9 goals */
}

/* How many entries of "key":[...] are the string "text". */
static int json_array_count(const char *json, const char *key, const char *text)
{
    char pat[80], item[80];
    snprintf(pat, sizeof pat, "\"%s\":[", key);
    snprintf(item, sizeof item, "\"%s\"", text);
    const char *p = strstr(json, pat), *end = p ? strchr(p, ']') : NULL;
    int n = 0;
    for (p = p ? strstr(p, item) : NULL; p && p < end; p = strstr(p + 1, item))
        n++;
    return n;
}

/* The last line of DIR/json/<i>.json into buf ("" when there is none). */
static void last_line(const char *dir, int i, char *buf, size_t n)
{
    char path[700];
    snprintf(path, sizeof path, "%s/json/%d.json", dir, i);
    buf[0] = '\0';
    FILE *f = fopen(path, "r");
    if (!f)
        return;
    char line[16384];
    while (fgets(line, sizeof line, f))
        if (line[0] == '{')
            snprintf(buf, n, "%s", line);
    fclose(f);
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* Linear interpolation between order statistics; v sorted, n > 0. */
static void summary_cm(const char *key, double x)
{
    if (isfinite(x))
        printf(",\"%s\":%.3f", key, x);
    else
        printf(",\"%s\":null", key);
}

static double quantile(const double *v, int n, double q)
{
    double k = q * (n - 1);
    int lo = (int)floor(k), hi = lo + 1 < n ? lo + 1 : n - 1;
    return k == lo ? v[lo] : v[lo] + (v[hi] - v[lo]) * (k - lo); /* no inf * 0 */
}

/* Draws scene `seed` until its end-effector is in view at frame 0. */
static int draw_visible(const char *dir, drawn *d, eval_random_cell cell, char *ini, size_t ini_len)
{
    mv_rng rng, cell_rng;
    mv_rng_seed2(&rng, d->seed, 13);
    mv_rng_seed2(&cell_rng, d->seed, 14);
    snprintf(ini, ini_len, "%s/ini/%llu.ini", dir, (unsigned long long)d->seed);
    for (d->redraws = 0; d->redraws <= RANDOM_MAX_REDRAWS; d->redraws++) {
        eval_random_draw(&rng, &d->s);
        eval_random_draw_cell(&cell_rng, cell, &d->s);
        FILE *f = fopen(ini, "w");
        if (!f) {
            fprintf(stderr, "mavric: eval: cannot write %s\n", ini);
            return 2;
        }
        eval_random_write_ini(f, d->seed, &d->s);
        fclose(f);
        mv_scenario sc;
        char err[600];
        scenario_default(&sc);
        if (scenario_load(ini, &sc, err, sizeof err) != MV_OK) {
            fprintf(stderr, "mavric: eval: a drawn scene does not load: %s\n", err);
            return 1;
        }
        int visible = 0;
        if (eval_random_visible(&sc.sim, &visible) != MV_OK) {
            fprintf(stderr, "mavric: eval: cannot render scene %llu\n", (unsigned long long)d->seed);
            return 1;
        }
        if (visible)
            return 0;
    }
    fprintf(stderr, "mavric: eval: scene %llu: no draw in %d with the end-effector in view\n",
            (unsigned long long)d->seed, RANDOM_MAX_REDRAWS);
    return 1;
}

int eval_random_cmd(const char *self, const char *out, int n, uint64_t seed, const char *task, int tip,
                    const char *cell_name, int jobs)
{
    const int reach = strcmp(task, "reach") == 0;
    const eval_random_cell cell = strcmp(cell_name, "real") == 0    ? EVAL_CELL_REAL
                                  : strcmp(cell_name, "mixed") == 0 ? EVAL_CELL_MIXED
                                                                    : EVAL_CELL_IDEAL;
    char path[700];
    snprintf(path, sizeof path, "%s/ini", out);
    if (rig_mkdirs(path) != MV_OK) {
        fprintf(stderr, "mavric: eval: --out %s: cannot create the directory\n", out);
        return 2;
    }
    drawn *d = calloc((size_t)n, sizeof *d);
    if (!d) {
        fprintf(stderr, "mavric: eval: no memory for %d scenes\n", n);
        return 1;
    }
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    int redraws = 0;
    for (int i = 0; i < n; i++) {
        char ini[800];
        d[i].seed = seed + (uint64_t)i;
        int s = draw_visible(out, &d[i], cell, ini, sizeof ini);
        if (s) {
            free(d);
            return s;
        }
        redraws += d[i].redraws;
        if (reach)
            eval_add_job("random", task, "", "reach --scenario %s --goals 9 --tip %d --json --quiet --no-log", ini, tip);
        else
            eval_add_job("random", task, "", "recognize --scenario %s --tip %d --json --no-log --no-pictures", ini, tip);
        fprintf(stderr, "\reval: drew %d/%d scenes (%d redrawn)", i + 1, n, redraws);
    }
    fputc('\n', stderr);
    if (eval_job_count() != n) {
        fprintf(stderr, "mavric: eval: too many scenes\n");
        free(d);
        return 2;
    }
    int failed = eval_run_all(self, out, jobs);
    clock_gettime(CLOCK_MONOTONIC, &t1);

    snprintf(path, sizeof path, "%s/random.csv", out);
    FILE *csv = fopen(path, "w");
    if (!csv) {
        fprintf(stderr, "mavric: eval: cannot write %s\n", path);
        free(d);
        return 2;
    }
    fprintf(csv, "seed,redraws,width,height,hfov_deg,azimuth_deg,elevation_deg,distance_m,roll_deg,tool,amputate,"
                 "ambient,pixel_noise,depth_noise_mm,act_noise,shake_rot_deg,shake_trans_mm,distractor,clutter,steps,"
                 "profile,real,ok,%s,tip\n",
            reach ? "median_error_cm,etr,ms,recog_error_cm,recog_error_px,region_hit,mrcp_source,mrcp_off_cm,"
                    "servo_off_cm,goals_lost,rerecognitions"
                  : "ee_error_cm,ee_error_px,region_hit,mrcp_source,compute_ms");
    double *err = malloc((size_t)n * sizeof *err), *ms = malloc((size_t)n * sizeof *ms), etr_sum = 0;
    int nerr = 0, nms = 0, hits = 0, tips = 0;
    char line[16384];
    for (int i = 0; i < n && err && ms; i++) {
        const eval_random_scene *s = &d[i].s;
        last_line(out, i, line, sizeof line);
        const int ok = json_has(line, "\"ok\":true") || (reach && line[0] == '{');
        fprintf(csv, "%llu,%d,%d,%d,%.3f,%.3f,%.3f,%.4f,%.3f,%s,%d,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%d,%d,%d,%s,%d,%d,",
                (unsigned long long)d[i].seed, d[i].redraws, s->width, s->height, s->hfov_deg, s->azimuth_deg,
                s->elevation_deg, s->distance_m, s->roll_deg, s->tool, s->amputate, s->ambient, s->pixel_noise,
                s->depth_noise_mm, s->act_noise, s->shake_rot_deg, s->shake_trans_mm, s->distractor, s->clutter,
                s->steps, s->profile, s->real, ok);
        if (reach) {
            const double e = json_num(line, "median_error_cm"), etr = json_num(line, "etr"), t = json_num(line, "ms");
            /* Recognition's part of the error (its MRCP against the true
             * end-effector after exploration) and the servo's: at each
             * goal's end S* against the true end-effector (mrcp_off: the
             * recognised point and the live tracker's drift from it) and
             * against the goal (servo_off), medians over the goals. */
            fprintf(csv, "%.4f,%.4f,%.1f,%.4f,%.4f,%d,%s,%.4f,%.4f,%d,%.0f,%d\n", e, etr, t,
                    json_num(line, "recog_ee_error_cm"), json_num(line, "recog_ee_error_px"),
                    json_has(line, "\"recog_region_hit\":true"),
                    json_has(line, "\"recog_mrcp_source\":\"tip\"") ? "tip" : "mean",
                    json_array_median(line, "mrcp_off_cm"), json_array_median(line, "servo_off_cm"),
                    json_array_count(line, "ends", "tracking lost"), json_num(line, "recognitions") - 1, tip);
            err[nerr++] = ok && isfinite(e) ? e : INFINITY;
            if (isfinite(etr))
                etr_sum += etr;
            if (isfinite(t))
                ms[nms++] = t;
        } else {
            const double e = json_num(line, "ee_error_cm"), px = json_num(line, "ee_error_px"),
                         t = json_num(line, "compute_ms");
            const int hit = json_has(line, "\"region_hit\":true"), at_tip = json_has(line, "\"mrcp_source\":\"tip\"");
            fprintf(csv, "%.4f,%.4f,%d,%s,%.1f,%d\n", e, px, hit, at_tip ? "tip" : "mean", t, tip);
            err[nerr++] = ok && isfinite(e) ? e : INFINITY; /* a failed run counts as a miss */
            hits += hit;
            tips += at_tip;
            if (isfinite(t))
                ms[nms++] = t;
        }
    }
    fclose(csv);
    if (!err || !ms) {
        fprintf(stderr, "mavric: eval: no memory for the summary\n");
        free(err);
        free(ms);
        free(d);
        return 1;
    }
    qsort(err, (size_t)nerr, sizeof *err, cmp_double);
    qsort(ms, (size_t)nms, sizeof *ms, cmp_double);
    const double wall_s = (t1.tv_sec - t0.tv_sec) + 1e-9 * (t1.tv_nsec - t0.tv_nsec);
    printf("{\"command\":\"eval\",\"random\":%d,\"first_seed\":%llu,\"task\":\"%s\",\"tip\":%d,\"cell\":\"%s\",\"redraws\":%d,"
           "\"failed\":%d",
           n, (unsigned long long)seed, task, tip, cell_name, redraws, failed);
    if (!reach)
        printf(",\"region_hit_rate\":%.4f,\"mrcp_tip\":%d", (double)hits / n, tips);
    else
        printf(",\"etr\":%.4f", etr_sum / n);
    /* A run without an error (failed, or no MRCP in depth) counts as a
     * miss at infinity: a quantile it reaches is null (JSON has no inf). */
    summary_cm("median_cm", quantile(err, nerr, 0.5));
    summary_cm("p90_cm", quantile(err, nerr, 0.9));
    summary_cm("max_cm", err[nerr - 1]);
    printf(",\"%s_median\":%.1f,\"wall_s\":%.1f,\"jobs\":%d,\"csv\":\"%s/random.csv\"}\n",
           reach ? "ms" : "compute_ms", nms ? quantile(ms, nms, 0.5) : NAN, wall_s, jobs, out);
    free(err);
    free(ms);
    free(d);
    return 0;
}
