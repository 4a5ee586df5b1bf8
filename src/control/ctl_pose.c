#include "control/ctl_pose.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "control/ctl_point.h"

ctl_pose_select_params ctl_pose_select_params_default(void)
{
    return (ctl_pose_select_params){
        .min_frac = 0.2,
        .min_score_rel = 0.9,
        .min_score_floor = 0.8,
        .max_bend_scales = 1.0,
        .n = 8,
        .min_n = 4,
        .radius_scales = 3.0};
}

ctl_pose_params ctl_pose_params_default(void)
{
    /* Each point within the paper's 5 px in the rms: |e| over both <= 5 sqrt 2 */
    return (ctl_pose_params){
        .m = CTL_POSE_M, .tol_px = 5.0 * M_SQRT2, .weight2 = 1.0, .depth2 = 1.0, .fit_length = 1, .reacquire = 1};
}

#define MAX_FRAMES 1024
#define REF_N 5
#define SCORE_STEP 0.05

/* The top K's mean on frame t of their tracks; 0 when none has a position. */
static int top_mean_at(const recog *rec, const recog_result *res, int t, double *u, double *v)
{
    double su = 0, sv = 0;
    int n = 0;
    for (int j = 0; j < res->top_n; j++) {
        const trackset *ts = recog_tracks(rec, res->top[j].stage);
        const int i = res->top[j].track;
        if (!ts || i < 0 || i >= ts->n || t >= ts->frames || ts->first_frame[i] > t)
            continue;
        if (ts->lost_frame[i] >= 0 && ts->lost_frame[i] <= t)
            continue;
        su += trackset_u(ts, i)[t];
        sv += trackset_v(ts, i)[t];
        n++;
    }
    if (n) {
        *u = su / n;
        *v = sv / n;
    }
    return n > 0;
}

/* What the selection works on: the tip's track (the top K's mean) and the
 * end part's turn about it on every frame. */
typedef struct {
    const recog_result *res;
    const trackset *ts;
    int frames;
    double cu[MAX_FRAMES], cv[MAX_FRAMES];
    unsigned char ok[MAX_FRAMES];
    double turn[MAX_FRAMES]; /* rad: the reference particles' median turn about the tip since frame 0 */
} sel_ctx;

/* The turn of coarse track i about the tip from frame 0 to t (rad), or NAN. */
static double turn_at(const sel_ctx *c, int i, int t)
{
    const trackset *ts = c->ts;
    if (i < 0 || i >= ts->n || ts->first_frame[i] != 0 || !c->ok[0] || !c->ok[t])
        return NAN;
    if (ts->lost_frame[i] >= 0 && ts->lost_frame[i] <= t)
        return NAN;
    const double x0 = trackset_u(ts, i)[0] - c->cu[0], y0 = trackset_v(ts, i)[0] - c->cv[0];
    const double x1 = trackset_u(ts, i)[t] - c->cu[t], y1 = trackset_v(ts, i)[t] - c->cv[t];
    return atan2(x0 * y1 - y0 * x1, x0 * x1 + y0 * y1);
}

/* How far coarse particle k strays from turning with the end part: the rms
 * over the exploration of its distance from the tip times the difference
 * of its turn from the reference turn, px. INFINITY when unknown. */
static double bend_px(const sel_ctx *c, int k)
{
    const recog_particle *q = &c->res->coarse[k];
    const double d = hypot(q->u0_px - c->cu[0], q->v0_px - c->cv[0]);
    double s2 = 0;
    int n = 0;
    for (int t = 1; t < c->frames; t++) {
        const double a = turn_at(c, q->track, t);
        if (!isfinite(a) || !isfinite(c->turn[t]))
            continue;
        double e = a - c->turn[t];
        e = atan2(sin(e), cos(e));
        s2 += (d * e) * (d * e);
        n++;
    }
    return n >= 3 ? sqrt(s2 / n) : INFINITY;
}

static int eligible_score(const recog_result *res, const ctl_pose_select_params *p, int k)
{
    return res->coarse[k].score >= p->min_score_rel * res->coarse[0].score;
}

/* Score, rigidity and distance from the tip (at least min_frac of length). */
static int qualifies(const sel_ctx *c, const ctl_pose_select_params *p, int k, double length, double max_bend)
{
    const recog_particle *q = &c->res->coarse[k];
    const double d = hypot(q->u0_px - c->res->mrcp0[0], q->v0_px - c->res->mrcp0[1]);
    return eligible_score(c->res, p, k) && d >= p->min_frac * length && d > 0 && bend_px(c, k) <= max_bend;
}

/* Sets up c: the tip's track, and the reference turn: the median turn of
 * the REF_N responsive control points nearest the tip at least 2 motion
 * scales from it (the end part's own, on a short lever). 0 when it cannot. */
static int sel_setup(sel_ctx *c, const recog *rec, const recog_result *res, const ctl_pose_select_params *p)
{
    c->res = res;
    c->ts = recog_tracks(rec, 1);
    if (!c->ts || res->particles_coarse < 1 || res->top_n < 1)
        return 0;
    c->frames = c->ts->frames < MAX_FRAMES ? c->ts->frames : MAX_FRAMES;
    for (int t = 0; t < c->frames; t++)
        c->ok[t] = (unsigned char)top_mean_at(rec, res, t, &c->cu[t], &c->cv[t]);
    if (c->frames < 4 || !c->ok[0])
        return 0;
    const double scale = res->motion_px > 0 ? res->motion_px : 5.0;
    int ref[REF_N], nr = 0;
    double refd[REF_N];
    for (int k = 0; k < res->particles_coarse; k++) {
        const recog_particle *q = &res->coarse[k];
        const double d = hypot(q->u0_px - c->cu[0], q->v0_px - c->cv[0]);
        if (!eligible_score(res, p, k) || d < 2 * scale || q->cluster < 0)
            continue;
        /* insertion into the nearest REF_N */
        int at = nr < REF_N ? nr++ : REF_N;
        while (at > 0 && refd[at - 1] > d) {
            if (at < REF_N) {
                ref[at] = ref[at - 1];
                refd[at] = refd[at - 1];
            }
            at--;
        }
        if (at < REF_N) {
            ref[at] = k;
            refd[at] = d;
        }
    }
    if (nr < 3)
        return 0;
    c->turn[0] = 0;
    for (int t = 1; t < c->frames; t++) {
        double a[REF_N];
        int na = 0;
        for (int j = 0; j < nr; j++) {
            const double x = turn_at(c, res->coarse[ref[j]].track, t);
            if (isfinite(x))
                a[na++] = x;
        }
        for (int i = 1; i < na; i++) /* the median of at most REF_N: insertion sort */
            for (int j = i; j > 0 && a[j - 1] > a[j]; j--) {
                const double x = a[j];
                a[j] = a[j - 1];
                a[j - 1] = x;
            }
        c->turn[t] = na == 0 ? NAN : na % 2 ? a[na / 2] : 0.5 * (a[na / 2 - 1] + a[na / 2]);
    }
    return 1;
}

/* 40 KB of per-frame tables; selection runs once per recognition, never in
 * the servo loop (not thread-safe). */
static sel_ctx g_sel;

double ctl_pose_bend(const recog *rec, const recog_result *res, int k)
{
    const ctl_pose_select_params p = ctl_pose_select_params_default();
    if (!rec || !res || k < 0 || k >= res->particles_coarse || !sel_setup(&g_sel, rec, res, &p))
        return INFINITY;
    return bend_px(&g_sel, k);
}

/* Passes 1-3 at p's score threshold: the seed (-1 when none), out filled. */
static int select_at(const sel_ctx *c, const recog_result *res, const ctl_pose_select_params *p, ctl_pose_second *out)
{
    const int n_max = p->n < 1 ? 1 : p->n > RECOG_MAX_TOP_K ? RECOG_MAX_TOP_K : p->n;
    const double scale = res->motion_px > 0 ? res->motion_px : 5.0;
    const double tu = res->mrcp0[0], tv = res->mrcp0[1];
    const double max_bend = p->max_bend_scales * scale;
    memset(out, 0, sizeof *out);
    /* Pass 1: the end part's length, from the particles that pass score and rigidity. */
    double length = 0;
    int cand = 0;
    for (int k = 0; k < res->particles_coarse; k++) {
        const recog_particle *q = &res->coarse[k];
        if (!eligible_score(res, p, k) || bend_px(c, k) > max_bend)
            continue;
        cand++;
        length = fmax(length, hypot(q->u0_px - tu, q->v0_px - tv));
    }
    out->candidates = cand;
    out->length_px = length;
    out->score_rel = p->min_score_rel;
    /* Pass 2: the seed, farthest weighted by score, at least min_frac of the
     * length away, with at least min_n qualifying particles around it (a
     * lone corner is lost at its first miss). */
    const double r = fmax(1.0, p->radius_scales * scale);
    int seed = -1;
    double seed_w = -INFINITY, seed_bend = 0;
    for (int k = 0; k < res->particles_coarse; k++) {
        const recog_particle *q = &res->coarse[k];
        const double d = hypot(q->u0_px - tu, q->v0_px - tv);
        if (!qualifies(c, p, k, length, max_bend))
            continue;
        const double w = d * q->score;
        if (!(w > seed_w))
            continue;
        int around = 0;
        for (int j = 0; j < res->particles_coarse && around < p->min_n; j++)
            around += hypot(res->coarse[j].u0_px - q->u0_px, res->coarse[j].v0_px - q->v0_px) <= r &&
                      qualifies(c, p, j, length, max_bend);
        if (around < p->min_n)
            continue;
        seed_w = w;
        seed = k;
        seed_bend = bend_px(c, k);
    }
    if (getenv("MV_POSE_DEBUG"))
        fprintf(stderr, "pose-select score %.2f: %d candidates, length %.1f px, seed %d\n", p->min_score_rel, cand,
                length, seed);
    if (seed < 0)
        return -1;
    /* Pass 3: the qualifying particles around the seed, best first (rank order). */
    const recog_particle *sq = &res->coarse[seed];
    double su = 0, sv = 0;
    for (int k = 0; k < res->particles_coarse && out->n < n_max; k++) {
        const recog_particle *q = &res->coarse[k];
        if (hypot(q->u0_px - sq->u0_px, q->v0_px - sq->v0_px) > r || !qualifies(c, p, k, length, max_bend))
            continue;
        out->u0[out->n] = q->u0_px;
        out->v0[out->n] = q->v0_px;
        out->u[out->n] = q->u_px;
        out->v[out->n] = q->v_px;
        su += q->u0_px;
        sv += q->v0_px;
        out->n++;
    }
    out->dist0_px = hypot(su / out->n - tu, sv / out->n - tv);
    out->bend_px = seed_bend;
    return seed;
}

mv_status ctl_pose_select(const recog *rec, const recog_result *res, const ctl_pose_select_params *p,
                          ctl_pose_second *out)
{
    if (!rec || !res || !p || !out)
        return MV_FAIL(MV_ERR_ARG, "need a recognition, parameters and an output");
    memset(out, 0, sizeof *out);
    sel_ctx *c = &g_sel;
    if (!sel_setup(c, rec, res, p))
        return MV_FAIL(MV_ERR_STATE, "no second point: too few responsive control points near the tip to tell "
                                     "the end part's turn");
    /* The score threshold from min_score_rel down to min_score_floor in
     * steps of SCORE_STEP, the first that gives a point (the reference turn
     * stays min_score_rel's). */
    ctl_pose_select_params q = *p;
    const double floor_rel = fmin(p->min_score_floor, p->min_score_rel);
    for (int i = 0;; i++) {
        q.min_score_rel = p->min_score_rel - i * SCORE_STEP;
        if (q.min_score_rel < floor_rel - 1e-9)
            break;
        if (select_at(c, res, &q, out) >= 0)
            return MV_OK;
    }
    return MV_FAIL(MV_ERR_STATE,
                   "no second point: none of %d coarse particles scores within %.0f%% of the best, turns "
                   "with the tip and lies %.0f%% of the end part's length from it, with %d such around it",
                   res->particles_coarse, 100 * floor_rel, 100 * p->min_frac, p->min_n);
}

struct ctl_pose {
    ctl_pose_params p;
    servo core;
    ctl_live *live;
    int min_points;
    double step_s;
    int trace;
};

void ctl_pose_destroy(ctl_pose *ps)
{
    if (!ps)
        return;
    ctl_live_destroy(ps->live);
    free(ps);
}

mv_status ctl_pose_create(const ctl_pose_params *p, const ctl_servo *sr, const ctl_cell *cell, ctl_pose **out)
{
    if (!p || !sr || !cell || !out)
        return MV_FAIL(MV_ERR_ARG, "need parameters, a servo loop, a cell and an output");
    if ((p->m != 4 && p->m != 6) || !(p->tol_px >= 0) || !(p->weight2 > 0) || !isfinite(p->weight2) ||
        !(p->depth2 > 0) || !isfinite(p->depth2))
        return MV_FAIL(MV_ERR_ARG, "m %d must be 4 or 6, tol_px %g >= 0, weight2 %g > 0", p->m, p->tol_px,
                       p->weight2);
    *out = NULL;
    ctl_pose *ps = calloc(1, sizeof *ps);
    if (!ps)
        return MV_FAIL(MV_ERR_NOMEM, "no memory for the pose servo");
    const ctl_servo_params *sp = ctl_servo_get_params(sr);
    ps->p = *p;
    ps->min_points = sp->min_points;
    ps->step_s = sp->step_s;
    ps->trace = sp->trace || getenv("MV_SERVO_TRACE") != NULL;
    /* The tip's servo parameters (velocity bounds included), on 6 features:
     * the second point weighs as the tip, times weight2. */
    servo_params core = sp->servo;
    const int h = p->m / 2; /* features per point */
    for (int i = 0; i < h; i++)
        core.weight[h + i] = p->weight2 * core.weight[i] * (i == 2 ? p->depth2 : 1.0);
    core.tol_px = p->tol_px;
    mv_status s = servo_init(&ps->core, &core, p->m, cell->dof);
    ctl_live_params lp = sp->live;
    if (p->m == CTL_POSE_M) /* follow --keep-direction (m = 4) keeps the tip's */
        lp.reacquire = p->reacquire;
    if (s == MV_OK)
        s = ctl_live_create(&lp, cell->width, cell->height, &ps->live);
    if (s != MV_OK) {
        ctl_pose_destroy(ps);
        return s;
    }
    *out = ps;
    return MV_OK;
}

servo *ctl_pose_core(ctl_pose *ps) { return &ps->core; }

mv_status ctl_pose_seed(ctl_pose *ps, const ctl_cell *cell, const float *u, const float *v, int n)
{
    if (!ps || !cell)
        return MV_FAIL(MV_ERR_ARG, "need a pose servo and a cell");
    mv_status s = ctl_live_seed(ps->live, cell->grey, cell->depth_mm, u, v, n, NULL);
    if (s != MV_OK)
        return s;
    servo_restart(&ps->core);
    return MV_OK;
}

void ctl_pose_second_last(const ctl_pose *ps, double S2[3], int *n_points)
{
    ctl_live_get(ps->live, S2, n_points);
}

/* S (m) from both live sets as they were last measured; the fewer points. */
static int stacked(const ctl_pose *ps, const ctl_servo *sr, double *S)
{
    int n1, n2;
    double a[3], b[3];
    ctl_servo_last(sr, a, &n1);
    ctl_live_get(ps->live, b, &n2);
    const int h = ps->p.m / 2;
    for (int i = 0; i < h; i++) {
        S[i] = a[i];
        S[h + i] = b[i];
    }
    return n1 < n2 ? n1 : n2;
}

int ctl_pose_last(const ctl_pose *ps, const ctl_servo *sr, double *S)
{
    return stacked(ps, sr, S);
}

void ctl_pose_fit(const servo *core, const double *S, const double *G, double *out)
{
    const int m = core->m;
    memmove(out, S, sizeof(double) * (size_t)m);
    if (m != CTL_POSE_M)
        return;
    double ls = 0, lg = 0;
    for (int i = 0; i < 3; i++) {
        const double w = core->p.weight[i], a = w * (S[3 + i] - S[i]), b = w * (G[3 + i] - G[i]);
        ls += a * a;
        lg += b * b;
    }
    ls = sqrt(ls);
    lg = sqrt(lg);
    if (!(ls >= 1.0) || !(lg >= 1.0) || !isfinite(ls) || !isfinite(lg))
        return;
    const double f = lg / ls;
    for (int i = 0; i < 3; i++)
        out[3 + i] = S[i] + f * (S[3 + i] - S[i]);
}

mv_status ctl_pose_step(servo *core, int fit, const double *S, const double *G, double *Sfit, double *action,
                        servo_verdict *verdict)
{
    if (!core || !S || !G || !action || !verdict)
        return MV_FAIL(MV_ERR_ARG, "NULL argument");
    double F[BROYDEN_MAX_M];
    if (fit)
        ctl_pose_fit(core, S, G, F);
    else
        memcpy(F, S, sizeof(double) * (size_t)core->m);
    if (Sfit)
        memcpy(Sfit, F, sizeof(double) * (size_t)core->m);
    return servo_step(core, F, G, action, verdict);
}

/* Telemetry carries S as measured; the trace adds what was servoed (F). */
static void report(const ctl_cell *cell, const ctl_pose *ps, int step, int goal_index, const double *G,
                   const double *S, const double *F, const double *S_prev, const double *action, servo_verdict v,
                   int n_points)
{
    const servo *c = &ps->core;
    if (ps->trace) {
        fprintf(stderr, "trace pose g%d s%d v%d S", goal_index, step, (int)v);
        for (int i = 0; i < c->m; i++)
            fprintf(stderr, " %.1f", S[i]);
        fprintf(stderr, " F");
        for (int i = c->m / 2; i < c->m; i++)
            fprintf(stderr, " %.1f", F[i]);
        fprintf(stderr, " G");
        for (int i = 0; i < c->m; i++)
            fprintf(stderr, " %.1f", G[i]);
        double b[3];
        int n2;
        ctl_live_get(ps->live, b, &n2);
        fprintf(stderr, " n %d/%d err %.2f a", n_points, n2, c->err_px);
        for (int j = 0; j < c->d; j++)
            fprintf(stderr, " %.3f", action[j]);
        fputc('\n', stderr);
    }
    if (!cell->sink.servo_step)
        return;
    ctl_servo_record r = ctl_servo_record_of(c, step, goal_index, G, S, S_prev, action, ps->step_s, v, n_points);
    r.point_kind = CTL_POINT_POSE;
    cell->sink.servo_step(cell->sink.ctx, ctl_time_s(cell), &r);
}

static void finish(ctl_cell *cell, const ctl_pose *ps, const ctl_servo *sr, ctl_end end, int steps,
                   ctl_goal_result *out)
{
    robot_stop(cell->robot);
    out->end = end;
    out->steps = steps;
    out->reinits = ps->core.reinits;
    out->err_px = ps->core.err_px;
    ctl_servo_last(sr, out->S, &out->points);
}

mv_status ctl_pose_goal(ctl_pose *ps, ctl_servo *sr, ctl_cell *cell, const double *G, int goal_index,
                        ctl_goal_result *out)
{
    if (!ps || !sr || !cell || !G || !out)
        return MV_FAIL(MV_ERR_ARG, "need a pose servo, a servo loop, a cell, a goal and an output");
    memset(out, 0, sizeof *out);
    double S[CTL_POSE_M], F[CTL_POSE_M], S_prev[CTL_POSE_M], action[MV_MAX_DOF];
    int n_points = stacked(ps, sr, S);
    int steps = 0, have_prev = 0;
    for (;;) {
        servo_verdict v;
        if (ctl_pose_step(&ps->core, ps->p.fit_length, S, G, F, action, &v) != MV_OK) {
            memset(action, 0, sizeof action);
            report(cell, ps, steps, goal_index, G, S, F, have_prev ? S_prev : NULL, action, SERVO_GAVE_UP, n_points);
            finish(cell, ps, sr, CTL_END_ERROR, steps, out);
            return MV_OK;
        }
        report(cell, ps, steps, goal_index, G, S, F, have_prev ? S_prev : NULL, action, v, n_points);
        if (v == SERVO_CONVERGED || v == SERVO_GAVE_UP) {
            finish(cell, ps, sr, v == SERVO_CONVERGED ? CTL_END_CONVERGED : CTL_END_GAVE_UP, steps, out);
            return MV_OK;
        }
        if (ctl_act(cell, steps, action, ps->step_s) != MV_OK || ctl_grab(cell) != MV_OK) {
            finish(cell, ps, sr, CTL_END_FAULT, steps + 1, out);
            return MV_OK;
        }
        steps++;
        memcpy(S_prev, S, sizeof S);
        have_prev = 1;
        mv_status s = ctl_servo_measure(sr, cell, NULL, NULL);
        mv_status s2 = ctl_live_track(ps->live, cell->grey, cell->depth_mm);
        n_points = stacked(ps, sr, S);
        if (s == MV_OK && s2 == MV_OK && n_points < ps->min_points)
            s2 = MV_ERR_STATE;
        if (s != MV_OK || s2 != MV_OK) {
            /* Never left moving on an unknown S: stop before anything else. */
            const mv_status e = s != MV_OK ? s : s2;
            finish(cell, ps, sr, e == MV_ERR_STATE ? CTL_END_LOST : CTL_END_ERROR, steps, out);
            return MV_OK;
        }
    }
}
