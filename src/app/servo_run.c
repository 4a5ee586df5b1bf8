#include "app/servo_run.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common/mv_median.h"
#include "recog/tip.h"
#include "track/lk.h"
#include "track/pyramid.h"
#include "track/trackset.h"

/* Live history before trackset_keep_last: only the current frame matters to
 * the servo, so a short ring keeps the copy cheap. */
#define LIVE_FRAMES 32

/* See drop_depth_jumps: a servo step moves a part at most ~30 mm in depth. */
#define DEPTH_JUMP_MM 50.0f

/* Offsets of the tip from Sm whose median is used (place_tip). */
#define TIP_HISTORY 5
/* The live walk's radius: 1.5 times the tip's distance from the points at
 * the seed plus this, at least twice this: close enough around a bare
 * gripper's fingertips that the wrist's far side stays out. */
#define TIP_RADIUS_MARGIN_PX 10.0

struct servo_run {
    servo_run_params p;
    servo core;
    int width, height, dof;
    /* MAVRIC's live MRCP: two grey frames (the pyramids borrow them), their
     * pyramids, the tracker and the live set. */
    uint8_t *grey[2];
    uint16_t *depth[2];   /* the frames' depth, kept so the depth gate sees the previous one */
    pyr pyr[2];
    int cur;
    lk_tracker lk;
    trackset ts;
    int seeded;
    /* Continuity of S* across dropped points: S = mean over `member` + off. */
    float pu[RECOG_MAX_TOP_K], pv[RECOG_MAX_TOP_K], pd[RECOG_MAX_TOP_K];
    uint8_t mem_uv[RECOG_MAX_TOP_K], mem_d[RECOG_MAX_TOP_K];
    double off[3];
    double Sm[3];         /* the members' mean + off: S* itself without the tip */
    /* tip (recog/tip.h): S* = Sm + the tip's offset from it, the walk's
     * tip found on every frame less Sm, as the median of the last
     * TIP_HISTORY offsets found: a frame whose walk ran onto another
     * surface does not move S*, and a part that turns moves it a few
     * frames late. The walk's direction is the offset's. */
    tip_finder tip;
    int tip_on, tip_held, n_off, next_off;
    double off_hist[TIP_HISTORY][3];
    double tip_off[3];     /* the median offset in use */
    double tip_radius;     /* the walk's radius (TIP_RADIUS_MARGIN_PX) */
    float guess_du[RECOG_MAX_TOP_K], guess_dv[RECOG_MAX_TOP_K]; /* predict_motion */
    /* the other source (Oracle VS) */
    servo_measure_fn fn;
    void *fn_ctx;
    double S[3];
    int n_points;
};

lk_params servo_run_live_lk(const recog_params *rp)
{
    /* Servo steps move the arm much farther per frame (up to ~20 px at the
     * velocity cap) than exploration does, so the live tracker keeps the
     * default window and pyramid (21 px, 4 levels) that can follow that, and
     * takes recognition's depth gate, which keeps thin parts' windows on
     * their own surface. (Recognition's 7 px, 3-level fine tracker lost every
     * point on fast servo steps.) */
    lk_params lk = lk_params_default();
    lk.depth_gate_mm = rp->lk.depth_gate_mm;
    return lk;
}

servo_run_params servo_run_params_default(void)
{
    servo_run_params p;
    memset(&p, 0, sizeof p);
    recog_params rp = recog_params_default();
    p.lk = servo_run_live_lk(&rp);
    p.tip = rp.tip;
    p.servo = servo_params_default();
    /* Tuned on the simulator (tools/eval-reach.sh): 0.5 halves the error per
     * step when J is right and still converges when J is off by up to a
     * factor of four, where the core's first guess 0.4 spent more of the
     * 150-step budget. */
    p.servo.eta = 0.5;
    /* eps e_i held for step_s: 0.3 rad/s x 0.2 s = 0.06 rad, a 10-20 px
     * response, well above the actuation noise (0.02 rad/s additive would be
     * 40% of the core's default 0.05 rad/s probe, and J0 would be noise). */
    p.servo.probe_eps = 0.3;
    /* Depth in mm weighs as px: at the cell's 0.6-0.7 m a millimetre across
     * the view is about one pixel, so the 5 px radius is a ball in the
     * RGB-D view (a nominal scale, not a calibration). */
    p.servo.weight[2] = 1.0;
    p.m = 3;
    p.step_s = 0.2;
    p.min_points = 3;
    /* Every joint at most 0.3 rad/s (the probe's size): one 0.2 s step then
     * moves the image ~10-15 px, which the live tracker follows on thin parts
     * (fingers) as well. Measured over 10 seeds x 9 goals against 0.5 rad/s:
     * no-tool 12.95 -> 3.64 cm (ETR 0.51 -> 0.78), pencil ETR 0.93 -> 0.99,
     * marker 2.68 -> 2.73 cm, pliers 3.85 -> 4.12 cm. */
    p.vel_cap_rad_s = 0.3;
    return p;
}

const char *servo_end_str(servo_end e)
{
    switch (e) {
    case SERVO_END_CONVERGED: return "converged";
    case SERVO_END_GAVE_UP: return "gave up";
    case SERVO_END_LOST: return "tracking lost";
    case SERVO_END_FAULT: return "fault";
    case SERVO_END_ERROR: return "servo error";
    }
    return "?";
}

void servo_run_destroy(servo_run *sr)
{
    if (!sr)
        return;
    free(sr->grey[0]);
    free(sr->grey[1]);
    free(sr->depth[0]);
    free(sr->depth[1]);
    pyr_destroy(&sr->pyr[0]);
    pyr_destroy(&sr->pyr[1]);
    lk_destroy(&sr->lk);
    trackset_destroy(&sr->ts);
    tip_destroy(&sr->tip);
    free(sr);
}

mv_status servo_run_create(const servo_run_params *p, const mv_rig *rig, servo_run **out)
{
    if (!p || !rig || !out || !rig->robot)
        return MV_FAIL(MV_ERR_ARG, "need parameters, an open rig and an output");
    if (p->m < 2 || p->m > 3 || !(p->step_s > 0) || p->min_points < 1 || p->min_points > RECOG_MAX_TOP_K)
        return MV_FAIL(MV_ERR_ARG, "m %d must be 2 or 3, step_s %g > 0, min_points %d in 1..%d", p->m, p->step_s,
                       p->min_points, RECOG_MAX_TOP_K);
    *out = NULL;
    servo_run *sr = calloc(1, sizeof *sr);
    if (!sr)
        return MV_FAIL(MV_ERR_NOMEM, "no memory for the servo loop");
    sr->p = *p;
    sr->width = rig->width;
    sr->height = rig->height;
    sr->dof = rig->dof;
    servo_params sp = p->servo;
    for (int i = 0; i < rig->dof; i++) {
        double lim = robot_vel_limit(rig->robot, i);
        if (p->vel_cap_rad_s > 0 && (lim <= 0 || p->vel_cap_rad_s < lim))
            lim = p->vel_cap_rad_s;
        sp.max_action[i] = lim;
    }
    sr->p.servo = sp;
    mv_status s = servo_init(&sr->core, &sp, p->m, rig->dof);
    size_t n = (size_t)rig->width * (size_t)rig->height;
    pyr_params pp = pyr_params_default();
    pp.max_width = rig->width;
    pp.max_height = rig->height;
    trackset_params tp = {.max_particles = RECOG_MAX_TOP_K, .max_frames = LIVE_FRAMES};
    if (s == MV_OK && (!(sr->grey[0] = malloc(n)) || !(sr->grey[1] = malloc(n)) ||
                       !(sr->depth[0] = calloc(n, sizeof *sr->depth[0])) || !(sr->depth[1] = calloc(n, sizeof *sr->depth[1]))))
        s = MV_FAIL(MV_ERR_NOMEM, "no memory for %dx%d frames", rig->width, rig->height);
    if (s == MV_OK)
        s = pyr_init(&sr->pyr[0], &pp);
    if (s == MV_OK)
        s = pyr_init(&sr->pyr[1], &pp);
    if (s == MV_OK)
        s = lk_init(&sr->lk, &p->lk, RECOG_MAX_TOP_K);
    if (s == MV_OK)
        s = trackset_init(&sr->ts, &tp);
    if (s == MV_OK)
        s = tip_init(&sr->tip, &p->tip, rig->width, rig->height);
    if (s != MV_OK) {
        servo_run_destroy(sr);
        return s;
    }
    *out = sr;
    return MV_OK;
}

const servo_run_params *servo_run_get_params(const servo_run *sr) { return &sr->p; }
servo *servo_run_core(servo_run *sr) { return &sr->core; }

static mv_image_u16 depth_view(const servo_run *sr, int slot)
{
    return mv_image_u16_view(sr->depth[slot], sr->width, sr->height, sr->width);
}

/* Takes the rig's current grey and depth frame into the `slot` buffers and
 * builds the grey pyramid. The trackset borrows the previous slot's depth
 * for the depth gate, so the two slots alternate. */
static mv_status take_frame(servo_run *sr, const mv_rig *rig, int slot)
{
    memcpy(sr->grey[slot], rig->grey, (size_t)sr->width * (size_t)sr->height);
    memcpy(sr->depth[slot], rig->depth_mm, (size_t)sr->width * (size_t)sr->height * sizeof *sr->depth[slot]);
    mv_image_u8 im = mv_image_u8_view(sr->grey[slot], sr->width, sr->height, sr->width);
    return pyr_build(&sr->pyr[slot], &im);
}

/* S* = mean over the members + off. When the members change (a point lost,
 * or its depth reading gone), off is reset so that S* computed over the new
 * members on the previous frame equals the S* reported then: the jump is
 * not mistaken for motion. Members need a value both now and before. */
static void update_mrcp(servo_run *sr)
{
    const trackset *ts = &sr->ts;
    const int t = ts->frames - 1;
    uint8_t nuv[RECOG_MAX_TOP_K], nd[RECOG_MAX_TOP_K];
    int changed_uv = 0, changed_d = 0, n = 0;
    for (int i = 0; i < ts->n; i++) {
        float d = trackset_depth_mm(ts, i)[t];
        nuv[i] = ts->alive[i] && sr->mem_uv[i];
        nd[i] = nuv[i] && d > 0 && sr->mem_d[i];
        changed_uv |= nuv[i] != sr->mem_uv[i];
        changed_d |= nd[i] != sr->mem_d[i];
        n += ts->alive[i];
    }
    double su = 0, sv = 0, sd = 0, pu = 0, pv = 0, pd = 0;
    int cu = 0, cd = 0;
    for (int i = 0; i < ts->n; i++) {
        if (nuv[i]) {
            su += trackset_u(ts, i)[t];
            sv += trackset_v(ts, i)[t];
            pu += sr->pu[i];
            pv += sr->pv[i];
            cu++;
        }
        if (nd[i]) {
            sd += trackset_depth_mm(ts, i)[t];
            pd += sr->pd[i];
            cd++;
        }
    }
    if (cu > 0) {
        if (changed_uv) {
            sr->off[0] = sr->Sm[0] - pu / cu;
            sr->off[1] = sr->Sm[1] - pv / cu;
        }
        sr->Sm[0] = su / cu + sr->off[0];
        sr->Sm[1] = sv / cu + sr->off[1];
    }
    if (cd > 0) {
        if (changed_d)
            sr->off[2] = sr->Sm[2] - pd / cd;
        sr->Sm[2] = sd / cd + sr->off[2];
    }
    /* A point whose depth came back rejoins at the next change. */
    for (int i = 0; i < ts->n; i++) {
        float d = trackset_depth_mm(ts, i)[t];
        sr->mem_uv[i] = nuv[i];
        sr->mem_d[i] = nd[i] || (cd == 0 && ts->alive[i] && d > 0);
        sr->pu[i] = trackset_u(ts, i)[t];
        sr->pv[i] = trackset_v(ts, i)[t];
        sr->pd[i] = d;
    }
    sr->n_points = n;
}

/* A live point whose depth reading jumped by more than DEPTH_JUMP_MM in
 * one frame has slid off its part onto what lies behind (a thin tool near
 * the camera moves tens of px a step): it is dropped as lost, so that
 * neither S* nor the tip walk follows the table. */
/* The live points' mean motion over the last frame pair, as every point's
 * initial guess for the next (servo steps change little from one to the
 * next): a thin part that moved 15 px is then looked for where it went, not
 * where it was, which the table behind it would win at the coarse levels.
 * 0 when there is no last pair. */
static int predict_motion(servo_run *sr)
{
    const trackset *ts = &sr->ts;
    const int t = ts->frames - 1;
    if (t < 1)
        return 0;
    double du = 0, dv = 0;
    int n = 0;
    for (int i = 0; i < ts->n; i++)
        if (ts->alive[i]) {
            du += trackset_u(ts, i)[t] - trackset_u(ts, i)[t - 1];
            dv += trackset_v(ts, i)[t] - trackset_v(ts, i)[t - 1];
            n++;
        }
    if (n == 0)
        return 0;
    for (int i = 0; i < ts->n; i++) {
        sr->guess_du[i] = (float)(du / n);
        sr->guess_dv[i] = (float)(dv / n);
    }
    return 1;
}

static void drop_depth_jumps(servo_run *sr)
{
    trackset *ts = &sr->ts;
    const int t = ts->frames - 1;
    if (t < 1)
        return;
    for (int i = 0; i < ts->n; i++) {
        const float d1 = trackset_depth_mm(ts, i)[t], d0 = trackset_depth_mm(ts, i)[t - 1];
        if (ts->alive[i] && d1 > 0 && d0 > 0 && fabsf(d1 - d0) > DEPTH_JUMP_MM)
            servo_run_lose_point(sr, i);
    }
}

/* The walk on this frame's depth along the offset in use: its tip - Sm
 * joins the history, and the offset in use becomes the history's median. */
static void walk_offset(servo_run *sr, int slot)
{
    const trackset *ts = &sr->ts;
    const int t = ts->frames - 1;
    float u[RECOG_MAX_TOP_K], v[RECOG_MAX_TOP_K];
    int n = 0;
    for (int i = 0; t >= 0 && i < ts->n; i++)
        if (ts->alive[i]) {
            u[n] = trackset_u(ts, i)[t];
            v[n] = trackset_v(ts, i)[t];
            n++;
        }
    mv_image_u16 dv = depth_view(sr, slot);
    double tip[3];
    if (n == 0 || tip_find(&sr->tip, &dv, u, v, n, sr->tip_off, sr->tip_radius, tip, NULL) != MV_OK)
        return;
    for (int k = 0; k < 3; k++)
        sr->off_hist[sr->next_off][k] = tip[k] - sr->Sm[k];
    sr->next_off = (sr->next_off + 1) % TIP_HISTORY;
    if (sr->n_off < TIP_HISTORY)
        sr->n_off++;
    for (int k = 0; k < 3; k++) {
        double x[TIP_HISTORY];
        for (int j = 0; j < sr->n_off; j++)
            x[j] = sr->off_hist[j][k];
        sr->tip_off[k] = mv_median_sort(x, sr->n_off);
    }
}

/* S* = Sm, or with tip_on Sm + the tip's offset, walked again unless held. */
static void place_tip(servo_run *sr, int slot)
{
    memcpy(sr->S, sr->Sm, sizeof sr->S);
    if (!sr->tip_on)
        return;
    if (!sr->tip_held)
        walk_offset(sr, slot);
    for (int k = 0; k < 3; k++)
        sr->S[k] = sr->Sm[k] + sr->tip_off[k];
}

/* At the seed: the tip on the seed frame by the walk along dir starts the
 * history. tip_on stays 0 when there is no direction or no tip. */
static void seed_tip(servo_run *sr, const float *u, const float *v, int n, const double *dir)
{
    sr->tip_on = sr->tip_held = 0;
    sr->n_off = sr->next_off = 0;
    if (!dir || !(hypot(dir[0], dir[1]) > 0))
        return;
    mv_image_u16 dv = depth_view(sr, 0);
    double tip[3];
    if (tip_find(&sr->tip, &dv, u, v, n, dir, 0, tip, NULL) != MV_OK)
        return;
    for (int k = 0; k < 3; k++)
        sr->tip_off[k] = sr->off_hist[0][k] = tip[k] - sr->Sm[k];
    sr->n_off = sr->next_off = 1;
    sr->tip_radius = fmin(fmax(1.5 * hypot(sr->tip_off[0], sr->tip_off[1]) + TIP_RADIUS_MARGIN_PX, 2 * TIP_RADIUS_MARGIN_PX),
                          sr->tip.p.radius_px);
    memcpy(sr->S, tip, sizeof tip);
    sr->tip_on = 1;
}

mv_status servo_run_seed(servo_run *sr, const mv_rig *rig, const float *u, const float *v, int n,
                         const double *tip_dir)
{
    if (!sr || !rig || !u || !v || n < 1 || n > RECOG_MAX_TOP_K)
        return MV_FAIL(MV_ERR_ARG, "need 1..%d points to seed, got %d", RECOG_MAX_TOP_K, n);
    sr->fn = NULL;
    sr->seeded = 0;
    sr->cur = 0;
    mv_status s = take_frame(sr, rig, 0);
    if (s != MV_OK)
        return s;
    mv_image_u16 dv = depth_view(sr, 0);
    trackset_clear(&sr->ts);
    if ((s = trackset_add(&sr->ts, n, u, v, rig->width, rig->height, &dv)) != MV_OK)
        return s;
    /* The plain mean at the seed: every point is a member, no offset. */
    double su = 0, sv = 0, sd = 0;
    int cd = 0;
    for (int i = 0; i < n; i++) {
        float d = trackset_depth_mm(&sr->ts, i)[0];
        sr->pu[i] = u[i];
        sr->pv[i] = v[i];
        sr->pd[i] = d;
        sr->mem_uv[i] = 1;
        sr->mem_d[i] = d > 0;
        su += u[i];
        sv += v[i];
        if (d > 0) {
            sd += d;
            cd++;
        }
    }
    sr->Sm[0] = su / n;
    sr->Sm[1] = sv / n;
    sr->Sm[2] = cd ? sd / cd : 0.0;
    sr->off[0] = sr->off[1] = sr->off[2] = 0.0;
    memcpy(sr->S, sr->Sm, sizeof sr->S);
    seed_tip(sr, u, v, n, tip_dir);
    sr->n_points = n;
    sr->seeded = 1;
    servo_restart(&sr->core);
    return MV_OK;
}

void servo_run_set_source(servo_run *sr, servo_measure_fn fn, void *ctx)
{
    sr->fn = fn;
    sr->fn_ctx = ctx;
    sr->seeded = 0;
    servo_restart(&sr->core);
}

mv_status servo_run_measure(servo_run *sr, const mv_rig *rig, double S[3], int *n_points)
{
    if (!sr || !rig)
        return MV_FAIL(MV_ERR_ARG, "need a servo loop and a rig");
    mv_status s;
    if (sr->fn) {
        s = sr->fn(sr->fn_ctx, rig, sr->S, &sr->n_points);
    } else if (!sr->seeded) {
        return MV_FAIL(MV_ERR_STATE, "no live MRCP: seed it from self-recognition first");
    } else {
        const int nxt = sr->cur ^ 1;
        if ((s = take_frame(sr, rig, nxt)) != MV_OK)
            return s;
        const int guess = predict_motion(sr);
        if (sr->ts.frames >= LIVE_FRAMES)
            trackset_keep_last(&sr->ts);
        mv_image_u16 dv = depth_view(sr, nxt);
        if ((s = trackset_advance_guess(&sr->ts, &sr->lk, &sr->pyr[sr->cur], &sr->pyr[nxt], &dv,
                                        guess ? sr->guess_du : NULL, guess ? sr->guess_dv : NULL)) != MV_OK)
            return s;
        sr->cur = nxt;
        drop_depth_jumps(sr);
        update_mrcp(sr);
        place_tip(sr, nxt);
        s = sr->n_points >= sr->p.min_points ? MV_OK : MV_ERR_STATE;
    }
    servo_run_last(sr, S, n_points);
    return s;
}

void servo_run_last(const servo_run *sr, double S[3], int *n_points)
{
    if (S)
        memcpy(S, sr->S, sizeof sr->S);
    if (n_points)
        *n_points = sr->n_points;
}

void servo_run_hold_tip(servo_run *sr, int hold)
{
    if (sr)
        sr->tip_held = hold != 0;
}

void servo_run_lose_point(servo_run *sr, int i)
{
    if (sr && i >= 0 && i < sr->ts.n && sr->ts.alive[i]) {
        sr->ts.alive[i] = 0;
        sr->ts.n_alive--;
    }
}

static void publish(mv_rig *rig, const servo_run *sr, int step, int goal_index, const double *G, const double *S,
                    const double *S_prev, const double *action, servo_verdict v)
{
    const servo *c = &sr->core;
    telemetry_servo ts = {
        .step = step,
        .goal_index = goal_index,
        .m = c->m,
        .dof = c->d,
        .goal = G,
        .mrcp = S,
        .err_px = c->err_px,
        .moved_px = S_prev ? hypot(S[0] - S_prev[0], S[1] - S_prev[1]) : 0.0,
        .jacobian = c->jac.J,
        .vel_rad_s = action,
        .step_s = sr->p.step_s,
        .verdict = (int)v,
        .reinits = c->reinits,
        .points_tracked = sr->n_points,
    };
    telemetry_servo_step(rig->tel, rig_time_s(rig), &ts);
}

static void finish(mv_rig *rig, servo_run *sr, servo_end end, int steps, servo_goal_result *out)
{
    robot_stop(rig->robot);
    out->end = end;
    out->steps = steps;
    out->reinits = sr->core.reinits;
    out->err_px = sr->core.err_px;
    servo_run_last(sr, out->S, &out->points);
}

mv_status servo_run_goal(servo_run *sr, mv_rig *rig, const double *G, int goal_index, servo_step_fn step_fn,
                         void *step_ctx, servo_goal_result *out)
{
    if (!sr || !rig || !G || !out)
        return MV_FAIL(MV_ERR_ARG, "need a servo loop, a rig, a goal and an output");
    memset(out, 0, sizeof *out);
    double S[3], S_prev[3], action[MV_MAX_DOF];
    servo_run_last(sr, S, NULL);
    int steps = 0, have_prev = 0;
    for (;;) {
        servo_verdict v;
        if (servo_step(&sr->core, S, G, action, &v) != MV_OK) {
            memset(action, 0, sizeof action);
            publish(rig, sr, steps, goal_index, G, S, have_prev ? S_prev : NULL, action, SERVO_GAVE_UP);
            finish(rig, sr, SERVO_END_ERROR, steps, out);
            return MV_OK;
        }
        publish(rig, sr, steps, goal_index, G, S, have_prev ? S_prev : NULL, action, v);
        if (getenv("MV_SERVO_TRACE"))
            fprintf(stderr, "trace g%d s%d v%d S %.1f %.1f %.1f G %.1f %.1f %.1f err %.2f a %.3f %.3f %.3f %.3f %.3f\n",
                    goal_index, steps, (int)v, S[0], S[1], S[2], G[0], G[1], sr->p.m > 2 ? G[2] : 0, sr->core.err_px,
                    action[0], action[1], action[2], action[3], sr->dof > 4 ? action[4] : 0);
        if (v == SERVO_CONVERGED || v == SERVO_GAVE_UP) {
            finish(rig, sr, v == SERVO_CONVERGED ? SERVO_END_CONVERGED : SERVO_END_GAVE_UP, steps, out);
            return MV_OK;
        }
        if (rig_act(rig, steps, action, sr->p.step_s) != MV_OK || rig_grab(rig) != MV_OK) {
            finish(rig, sr, SERVO_END_FAULT, steps + 1, out);
            return MV_OK;
        }
        steps++;
        memcpy(S_prev, S, sizeof S);
        have_prev = 1;
        mv_status s = servo_run_measure(sr, rig, S, NULL);
        if (step_fn)
            step_fn(step_ctx, rig, steps, S);
        if (s != MV_OK) {
            /* Never left moving on an unknown S*: stop before anything else. */
            finish(rig, sr, s == MV_ERR_STATE ? SERVO_END_LOST : SERVO_END_ERROR, steps, out);
            return MV_OK;
        }
    }
}
