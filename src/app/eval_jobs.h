/* mavric eval's job runner, shared by its plans (cmd_eval.c, cmd_eval_random.c):
 * each job is this binary's own command, run in parallel, stdout to
 * DIR/json/<i>.json. */
#ifndef MV_APP_EVAL_JOBS_H
#define MV_APP_EVAL_JOBS_H

#include <stdint.h>

void eval_add_job(const char *experiment, const char *label, const char *x, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
/* Jobs planned so far. */
int eval_job_count(void);
/* DIR/jobs.tsv: index, experiment, label, x and arguments of every
 * planned job (what the plot scripts read beside DIR/json). 0 on success. */
int eval_write_jobs(const char *dir);
/* Runs every planned job, `jobs` at a time; returns how many failed. */
int eval_run_all(const char *self, const char *dir, int jobs);

/* mavric eval --random: N scenes from seed S on (cmd_eval_random.c). */
int eval_random_cmd(const char *self, const char *out, int n, uint64_t seed, const char *task, int tip,
                    const char *cell, int jobs);

/* mavric eval --robustness (cmd_eval_robust.c). */
int eval_robust_cmd(const char *self, const char *out, int quick, int seeds, int jobs);

#endif
