#include "app/run_info.h"

#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef enum { F_INT, F_DOUBLE, F_U64, F_ENUM } field_kind;

typedef struct {
    const char *name;
    field_kind kind;
    size_t offset;
} field;

#define F(name, kind, member) {name, kind, offsetof(recog_params, member)}

/* Every field of recog_params (recog/recog.h), with nested resp and lk. A
 * field added there and not here makes the live run and its replay differ:
 * test_replay checks that a replay reproduces the live MRCP. */
static const field fields[] = {
    F("max-width", F_INT, max_width),
    F("max-height", F_INT, max_height),
    F("max-steps", F_INT, max_steps),
    F("max-dof", F_INT, max_dof),
    F("max-corners", F_INT, max_corners),
    F("method", F_ENUM, method),
    F("stages", F_INT, stages),
    F("top-k", F_INT, top_k),
    F("candidates", F_INT, candidates),
    F("grid-side", F_INT, grid_side),
    F("grid-spacing-px", F_DOUBLE, grid_spacing_px),
    F("noise-rel", F_DOUBLE, noise_rel),
    F("motion-rank", F_DOUBLE, motion_rank),
    F("noise-draws", F_INT, noise_draws),
    F("candidate-sep-px", F_DOUBLE, candidate_sep_px),
    F("mrcp-trim", F_DOUBLE, mrcp_trim),
    F("top-best-group", F_INT, top_best_group),
    F("tip-extend", F_INT, tip_extend),
    F("tip-ref", F_INT, tip_ref),
    F("tip.step-mm", F_DOUBLE, tip.step_mm),
    F("tip.radius-px", F_DOUBLE, tip.radius_px),
    F("tip.band-px", F_DOUBLE, tip.band_px),
    F("tip.seed-tol-mm", F_DOUBLE, tip.seed_tol_mm),
    F("tip.leak-frac", F_DOUBLE, tip.leak_frac),
    F("tip.min-radius-px", F_DOUBLE, tip.min_radius_px),
    F("compensate-camera", F_INT, compensate_camera),
    F("fine-win-px", F_INT, fine_win_px),
    F("fine-guess", F_INT, fine_guess),
    F("resp.k", F_INT, resp.k),
    F("resp.noise-var-px2", F_DOUBLE, resp.noise_var_px2),
    F("resp.use-depth", F_INT, resp.use_depth),
    F("resp.depth-px-per-mm", F_DOUBLE, resp.depth_px_per_mm),
    F("resp.fast-float", F_INT, resp.fast_float),
    F("resp.seed", F_U64, resp.seed),
    F("resp.max-steps", F_INT, resp.max_steps),
    F("resp.max-dof", F_INT, resp.max_dof),
    F("corner-quality", F_DOUBLE, corner_quality),
    F("corner-min-distance-px", F_DOUBLE, corner_min_distance_px),
    F("lk.win-px", F_INT, lk.win_px),
    F("lk.max-level", F_INT, lk.max_level),
    F("lk.max-iter", F_INT, lk.max_iter),
    F("lk.eps-px", F_DOUBLE, lk.eps_px),
    F("lk.min-eig", F_DOUBLE, lk.min_eig),
    F("lk.diverge-px", F_DOUBLE, lk.diverge_px),
    F("lk.fb-max-px", F_DOUBLE, lk.fb_max_px),
    F("lk.offset", F_INT, lk.offset),
    F("lk.depth-gate-mm", F_DOUBLE, lk.depth_gate_mm),
    F("control-threshold-nats", F_DOUBLE, control_threshold_nats),
    F("control-threshold-px", F_DOUBLE, control_threshold_px),
    F("outlier-min-var-px2", F_DOUBLE, outlier_min_var_px2),
    F("clusters", F_INT, clusters),
    F("seed", F_U64, seed),
};
#define NFIELDS ((int)(sizeof fields / sizeof *fields))
_Static_assert(sizeof fields / sizeof *fields <= RUN_INFO_MAX_PARAMS, "raise RUN_INFO_MAX_PARAMS");

int run_info_from_recog(const recog_params *p, run_info_param out[RUN_INFO_MAX_PARAMS])
{
    const char *base = (const char *)p;
    for (int i = 0; i < NFIELDS; i++) {
        const void *v = base + fields[i].offset;
        snprintf(out[i].name, sizeof out[i].name, "%s", fields[i].name);
        switch (fields[i].kind) {
        case F_INT: snprintf(out[i].value, sizeof out[i].value, "%d", *(const int *)v); break;
        case F_ENUM: snprintf(out[i].value, sizeof out[i].value, "%d", (int)*(const recog_method *)v); break;
        case F_DOUBLE: snprintf(out[i].value, sizeof out[i].value, "%.17g", *(const double *)v); break;
        case F_U64: snprintf(out[i].value, sizeof out[i].value, "%" PRIu64, *(const uint64_t *)v); break;
        }
    }
    return NFIELDS;
}

static int parse_value(const field *f, const char *text, void *dst)
{
    char *end;
    errno = 0;
    if (f->kind == F_DOUBLE) {
        double d = strtod(text, &end);
        /* mavric never records NaN or infinity: such a value is damage. */
        if (end == text || *end || errno || !isfinite(d))
            return 0;
        *(double *)dst = d;
    } else if (f->kind == F_U64) {
        unsigned long long u = strtoull(text, &end, 10);
        if (end == text || *end || errno || *text == '-')
            return 0;
        *(uint64_t *)dst = (uint64_t)u;
    } else {
        long l = strtol(text, &end, 10);
        if (end == text || *end || errno || l < -2147483647L || l > 2147483647L)
            return 0;
        if (f->kind == F_ENUM)
            *(recog_method *)dst = (recog_method)l;
        else
            *(int *)dst = (int)l;
    }
    return 1;
}

/* Text from a log, fit for a one-line message: at most 48 characters, any
 * byte that is not printable ASCII (a newline, say) as '?'. */
static const char *printable(const char *s, char *buf, size_t cap)
{
    size_t i = 0;
    for (; s[i] && i + 1 < cap && i < 48; i++)
        buf[i] = s[i] >= 0x20 && s[i] < 0x7f ? s[i] : '?';
    buf[i] = '\0';
    return buf;
}

mv_status run_info_to_recog(int n, char *const *names, char *const *values, recog_params *p,
                            char *err, int err_len)
{
    char pn[64], pv[64];
    char seen[NFIELDS];
    memset(seen, 0, sizeof seen);
    *p = recog_params_default();
    char *base = (char *)p;
    for (int i = 0; i < n; i++) {
        int j = 0;
        while (j < NFIELDS && strcmp(fields[j].name, names[i]) != 0)
            j++;
        if (j == NFIELDS) {
            snprintf(err, (size_t)err_len, "recorded parameter '%s' is unknown to this mavric",
                     printable(names[i], pn, sizeof pn));
            return MV_ERR_ARG;
        }
        if (!parse_value(&fields[j], values[i], base + fields[j].offset)) {
            snprintf(err, (size_t)err_len, "recorded parameter %s = '%s' is not a finite number", names[i],
                     printable(values[i], pv, sizeof pv));
            return MV_ERR_ARG;
        }
        seen[j] = 1;
    }
    for (int j = 0; j < NFIELDS; j++)
        if (!seen[j]) {
            snprintf(err, (size_t)err_len, "the log does not record parameter '%s' (made by another mavric version?)",
                     fields[j].name);
            return MV_ERR_ARG;
        }
    return MV_OK;
}
