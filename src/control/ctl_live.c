/* The live MRCP's core (control/ctl_live.h): create and destroy, the two
 * frames and their pyramids, S* over the tracked points with the carry that
 * keeps it continuous when points drop, the motion guess each search starts
 * from, the drops (depth jumps, points off the group's motion), the tip's
 * placement, ctl_live_track, which runs one frame through all of it and
 * through the second search (ctl_live_refind.c), the tip holds
 * (ctl_live_hold.c) and re-acquisition (ctl_live_seed.c), and the small
 * getters and setters. The struct: ctl_live_internal.h. */
#include "control/ctl_live.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "control/ctl_live_internal.h"
#include "control/ctl_tip.h"
#include "track/corners.h"
#include "track/pyramid.h"
#include "track/trackset.h"

/* Live history before trackset_keep_last: only the current frame matters to
 * the servo, so a short ring keeps the copy cheap. */
#define LIVE_FRAMES 32

lk_params ctl_live_lk(const recog_params *rp)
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

void ctl_live_destroy(ctl_live *lm)
{
    if (!lm)
        return;
    free(lm->grey[0]);
    free(lm->grey[1]);
    free(lm->depth[0]);
    free(lm->depth[1]);
    pyr_destroy(&lm->pyr[0]);
    pyr_destroy(&lm->pyr[1]);
    lk_destroy(&lm->lk);
    lk_destroy(&lm->lk_near);
    trackset_destroy(&lm->ts);
    ctl_tip_destroy(&lm->tip);
    corners_destroy(&lm->corners);
    free(lm->mask);
    free(lm);
}

mv_status ctl_live_create(const ctl_live_params *p, int width, int height, ctl_live **out)
{
    if (!p || !out || width < 1 || height < 1)
        return MV_FAIL(MV_ERR_ARG, "need parameters, a frame size (%dx%d) and an output", width, height);
    *out = NULL;
    ctl_live *lm = calloc(1, sizeof *lm);
    if (!lm)
        return MV_FAIL(MV_ERR_NOMEM, "no memory for the live MRCP");
    lm->width = width;
    lm->height = height;
    lm->held_walk = p->held_walk;
    size_t n = (size_t)width * (size_t)height;
    lk_params lkp = p->lk;
    /* lk's levels, and one more per doubling of the larger side over
     * CTL_LIVE_PYR_REF_SIDE_PX, recognition's rule: a servo step, like the
     * camera's shake, moves a point by a fraction of the image, so by more
     * pixels the more pixels the image has. */
    lkp.max_level = recog_levels_for_size(p->lk.max_level, CTL_LIVE_PYR_REF_SIDE_PX, width, height);
    pyr_params pp = pyr_params_default();
    pp.max_width = width;
    pp.max_height = height;
    if (pp.max_levels < lkp.max_level + 1)
        pp.max_levels = lkp.max_level + 1;
    trackset_params tp = {.max_particles = N_MAX, .max_frames = LIVE_FRAMES};
    lm->reacquire = p->reacquire != 0;
    lm->refind = p->refind != 0;
    mv_status s = MV_OK;
    if (!(lm->grey[0] = malloc(n)) || !(lm->grey[1] = malloc(n)) ||
        !(lm->depth[0] = calloc(n, sizeof *lm->depth[0])) || !(lm->depth[1] = calloc(n, sizeof *lm->depth[1])))
        s = MV_FAIL(MV_ERR_NOMEM, "no memory for %dx%d frames", width, height);
    if (s == MV_OK)
        s = pyr_init(&lm->pyr[0], &pp);
    if (s == MV_OK)
        s = pyr_init(&lm->pyr[1], &pp);
    if (s == MV_OK)
        s = lk_init(&lm->lk, &lkp, N_MAX);
    if (s == MV_OK && lm->refind) {
        lk_params near = p->lk;
        near.max_level = REFIND_MAX_LEVEL;
        s = lk_init(&lm->lk_near, &near, N_MAX);
    }
    if (s == MV_OK)
        s = trackset_init(&lm->ts, &tp);
    if (s == MV_OK)
        s = ctl_tip_init(&lm->tip, &p->tip, width, height);
    if (s == MV_OK && lm->reacquire) {
        corners_params cp = corners_params_default();
        cp.max_width = width;
        cp.max_height = height;
        cp.max_corners = N_MAX;
        cp.min_distance_px = REFILL_SEP_PX;
        s = corners_init(&lm->corners, &cp);
        if (s == MV_OK && !(lm->mask = malloc(n)))
            s = MV_FAIL(MV_ERR_NOMEM, "no memory for a %dx%d mask", width, height);
    }
    if (s != MV_OK) {
        ctl_live_destroy(lm);
        return s;
    }
    *out = lm;
    return MV_OK;
}

mv_image_u16 ctl_live__depth_view(const ctl_live *lm, int slot)
{
    return mv_image_u16_view(lm->depth[slot], lm->width, lm->height, lm->width);
}

/* The trackset borrows the previous slot's depth for the depth gate, so the two
 * slots alternate. */
mv_status ctl_live__take_frame(ctl_live *lm, const uint8_t *grey, const uint16_t *depth_mm, int slot)
{
    const size_t n = (size_t)lm->width * (size_t)lm->height;
    memcpy(lm->grey[slot], grey, n);
    if (depth_mm)
        memcpy(lm->depth[slot], depth_mm, n * sizeof *lm->depth[slot]);
    else
        memset(lm->depth[slot], 0, n * sizeof *lm->depth[slot]);
    mv_image_u8 im = mv_image_u8_view(lm->grey[slot], lm->width, lm->height, lm->width);
    return pyr_build(&lm->pyr[slot], &im);
}

/* S_points = mean over the members + carry. When the members change (a
 * point lost, or its depth reading gone), carry is reset so that S_points
 * computed over the new members on the previous frame equals the S_points
 * reported then: the jump is not mistaken for motion. Members need a value
 * both now and before. */
static void update_points(ctl_live *lm)
{
    const trackset *ts = &lm->ts;
    const int t = ts->frames - 1;
    uint8_t now_uv[N_MAX], now_depth[N_MAX];
    int changed_uv = 0, changed_depth = 0, n = 0;
    for (int i = 0; i < ts->n; i++) {
        float d = trackset_depth_mm(ts, i)[t];
        now_uv[i] = ts->alive[i] && lm->member_uv[i];
        now_depth[i] = now_uv[i] && d > 0 && lm->member_depth[i];
        changed_uv |= now_uv[i] != lm->member_uv[i];
        changed_depth |= now_depth[i] != lm->member_depth[i];
        n += ts->alive[i];
    }
    /* sums over the members now (s*) and on the previous frame (prev_s*) */
    double su = 0, sv = 0, sd = 0, prev_su = 0, prev_sv = 0, prev_sd = 0;
    int n_uv = 0, n_depth = 0;
    for (int i = 0; i < ts->n; i++) {
        if (now_uv[i]) {
            su += trackset_u(ts, i)[t];
            sv += trackset_v(ts, i)[t];
            prev_su += lm->prev_u[i];
            prev_sv += lm->prev_v[i];
            n_uv++;
        }
        if (now_depth[i]) {
            sd += trackset_depth_mm(ts, i)[t];
            prev_sd += lm->prev_depth[i];
            n_depth++;
        }
    }
    if (n_uv > 0) {
        if (changed_uv) {
            lm->carry[0] = lm->S_points[0] - prev_su / n_uv;
            lm->carry[1] = lm->S_points[1] - prev_sv / n_uv;
        }
        lm->S_points[0] = su / n_uv + lm->carry[0];
        lm->S_points[1] = sv / n_uv + lm->carry[1];
    }
    if (n_depth > 0) {
        if (changed_depth)
            lm->carry[2] = lm->S_points[2] - prev_sd / n_depth;
        lm->S_points[2] = sd / n_depth + lm->carry[2];
    }
    /* A point whose depth came back rejoins at the next change. */
    for (int i = 0; i < ts->n; i++) {
        float d = trackset_depth_mm(ts, i)[t];
        lm->member_uv[i] = now_uv[i];
        lm->member_depth[i] = now_depth[i] || (n_depth == 0 && ts->alive[i] && d > 0);
        lm->prev_u[i] = trackset_u(ts, i)[t];
        lm->prev_v[i] = trackset_v(ts, i)[t];
        lm->prev_depth[i] = d;
    }
    lm->n_points = n;
}

/* The live points' mean motion over the last frame pair, as every point's
 * initial guess for the next (servo steps change little from one to the
 * next): a thin part that moved 15 px is then looked for where it went, not
 * where it was, which the table behind it would win at the coarse levels.
 * 0 when there is no last pair. */
static int predict_motion(ctl_live *lm)
{
    const int hint = lm->hint;
    lm->hint = CTL_LIVE_GUESS_LAST;
    if (hint == CTL_LIVE_GUESS_NONE)
        return 0;
    if (hint == CTL_LIVE_GUESS_GIVEN) {
        for (int i = 0; i < lm->ts.n; i++) {
            lm->guess_du[i] = (float)lm->hint_du;
            lm->guess_dv[i] = (float)lm->hint_dv;
        }
        return 1;
    }
    const trackset *ts = &lm->ts;
    const int t = ts->frames - 1;
    double du = 0, dv = 0;
    int n = 0;
    for (int i = 0; t >= 1 && i < ts->n; i++)
        if (ts->alive[i] && ts->first_frame[i] < t) {
            du += trackset_u(ts, i)[t] - trackset_u(ts, i)[t - 1];
            dv += trackset_v(ts, i)[t] - trackset_v(ts, i)[t - 1];
            n++;
        }
    if (n > 0) {
        lm->last_du = du / n;
        lm->last_dv = dv / n;
        lm->have_last = 1;
    } else if (t >= 1 || !lm->have_last) {
        return 0; /* after a compaction (t = 0) the last pair's motion stands */
    }
    for (int i = 0; i < ts->n; i++) {
        lm->guess_du[i] = (float)lm->last_du;
        lm->guess_dv[i] = (float)lm->last_dv;
    }
    return 1;
}

/* A live point whose depth reading jumped by more than DEPTH_JUMP_MM in
 * one frame has slid off its part onto what lies behind (a thin tool near
 * the camera moves tens of px a step): it is dropped as lost, so that
 * neither S* nor the tip walk follows the table. */
static void drop_depth_jumps(ctl_live *lm)
{
    trackset *ts = &lm->ts;
    const int t = ts->frames - 1;
    if (t < 1)
        return;
    for (int i = 0; i < ts->n; i++) {
        if (ts->first_frame[i] >= t)
            continue;
        const float d1 = trackset_depth_mm(ts, i)[t], d0 = trackset_depth_mm(ts, i)[t - 1];
        if (ts->alive[i] && d1 > 0 && d0 > 0 && fabsf(d1 - d0) > DEPTH_JUMP_MM)
            ctl_live_lose_point(lm, i);
    }
}

/* The live points' motion over the last frame pair as one similarity
 * (ctl_live__fit_similarity), fitted twice: points whose residual is off
 * the first fit by more than RIGID_K times the median and RIGID_MIN_PX have
 * slid off the part (a dark, blurred part gives the tracker little to hold)
 * and are dropped before the second. 0 (no fit) with fewer than 3 points;
 * nothing is dropped with fewer than 4. m = a, b, tu, tv. */
static int carry_motion(ctl_live *lm, double m[4])
{
    trackset *ts = &lm->ts;
    const int t = ts->frames - 1;
    if (t < 1)
        return 0;
    float u0[N_MAX], v0[N_MAX], u1[N_MAX], v1[N_MAX];
    uint8_t use[N_MAX];
    int n = 0;
    ctl_live__pair_at(ts, t, u0, v0, u1, v1);
    for (int i = 0; i < ts->n; i++) {
        use[i] = ts->alive[i] && ts->first_frame[i] < t && isfinite(u0[i]) && isfinite(v0[i]);
        n += use[i];
    }
    if (n < 3 || !ctl_live__fit_similarity(u0, v0, u1, v1, use, ts->n, m))
        return 0;
    if (n < 4)
        return 1;
    double r[N_MAX], rs[N_MAX];
    const double med = ctl_live__residual_median(m, u0, v0, u1, v1, use, ts->n, r, rs);
    const double lim = fmax(RIGID_K * med, RIGID_MIN_PX);
    int dropped = 0;
    for (int i = 0; i < ts->n; i++)
        if (use[i] && r[i] > lim && n - dropped > 3) {
            ctl_live_lose_point(lm, i);
            use[i] = 0;
            dropped++;
        }
    if (dropped)
        ctl_live__fit_similarity(u0, v0, u1, v1, use, ts->n, m);
    return 1;
}

void ctl_live__pair_at(const trackset *ts, int t, float *u0, float *v0, float *u1, float *v1)
{
    for (int i = 0; i < ts->n; i++) {
        u0[i] = trackset_u(ts, i)[t - 1];
        v0[i] = trackset_v(ts, i)[t - 1];
        u1[i] = trackset_u(ts, i)[t];
        v1[i] = trackset_v(ts, i)[t];
    }
}

int ctl_live__alive_at(const trackset *ts, int t, float *u, float *v, int max)
{
    int n = 0;
    for (int i = 0; t >= 0 && i < ts->n && n < max; i++)
        if (ts->alive[i]) {
            u[n] = trackset_u(ts, i)[t];
            v[n] = trackset_v(ts, i)[t];
            n++;
        }
    return n;
}

/* S* from S_points and the tip, walked from the alive points on `slot`. */
static void place_tip(ctl_live *lm, int slot, const double *pred, int held_walk)
{
    float u[N_MAX], v[N_MAX];
    const int n = ctl_live__alive_at(&lm->ts, lm->ts.frames - 1, u, v, N_MAX);
    mv_image_u16 dv = ctl_live__depth_view(lm, slot);
    if (held_walk)
        ctl_tip_place_held(&lm->tip, &dv, u, v, n, lm->S_points, lm->gate_px, lm->S);
    else if (pred)
        ctl_tip_place_gated(&lm->tip, &dv, u, v, n, lm->S_points, pred, lm->gate_px, lm->S);
    else
        ctl_tip_place(&lm->tip, &dv, u, v, n, lm->S_points, lm->S);
}

mv_status ctl_live_track(ctl_live *lm, const uint8_t *grey, const uint16_t *depth_mm)
{
    if (!lm || !grey)
        return MV_FAIL(MV_ERR_ARG, "need a live MRCP and a frame");
    if (!lm->seeded)
        return MV_FAIL(MV_ERR_STATE, "no live MRCP: seed it from self-recognition first");
    ctl_live__hold_last(lm);
    const int nxt = lm->cur ^ 1;
    mv_status s = ctl_live__take_frame(lm, grey, depth_mm, nxt);
    if (s != MV_OK)
        return s;
    const int guess = predict_motion(lm);
    if (lm->ts.frames >= LIVE_FRAMES)
        trackset_keep_last(&lm->ts);
    mv_image_u16 dv = ctl_live__depth_view(lm, nxt);
    uint8_t alive0[N_MAX];
    memcpy(alive0, lm->ts.alive, (size_t)lm->ts.n);
    if ((s = trackset_advance_guess(&lm->ts, &lm->lk, &lm->pyr[lm->cur], &lm->pyr[nxt], &dv,
                                    guess ? lm->guess_du : NULL, guess ? lm->guess_dv : NULL)) != MV_OK)
        return s;
    if (lm->refind && (s = ctl_live__refind(lm, alive0, guess, lm->cur, nxt)) != MV_OK)
        return s;
    lm->have_expect = 0;
    lm->cur = nxt;
    drop_depth_jumps(lm);
    /* The last S* carried by the points' own motion: the tip walk's gate. */
    double m[4], pred[3], prev_S[3], prev_Sp = lm->S_points[2];
    memcpy(prev_S, lm->S, sizeof prev_S);
    int carried = carry_motion(lm, m);
    if (lm->refind && ctl_live__lost_most(lm, alive0))
        return MV_OK;
    update_points(lm);
    if (carried) {
        pred[0] = m[0] * prev_S[0] - m[1] * prev_S[1] + m[2];
        pred[1] = m[1] * prev_S[0] + m[0] * prev_S[1] + m[3];
        pred[2] = prev_S[2] + (lm->S_points[2] - prev_Sp);
    }
    const int rigid = lm->tip.on && lm->tip.held && lm->hold_mode == CTL_LIVE_HOLD_RIGID;
    const int body = lm->tip.on && lm->tip.held &&
                     (lm->hold_mode == CTL_LIVE_HOLD_BODY || lm->hold_mode == CTL_LIVE_HOLD_BODY_SHIFT);
    if (rigid)
        ctl_live__carry_held_tip(lm);
    if (body)
        ctl_live__body_step(lm);
    place_tip(lm, nxt, carried ? pred : NULL, body && lm->held_walk);
    s = lm->reacquire ? ctl_live__reacquire(lm, nxt, 2) : MV_OK;
    if (rigid && ctl_live__hold_needs_anchor(lm))
        ctl_live__anchor_hold(lm);
    if (body)
        ctl_live__body_join(lm);
    return s;
}

void ctl_live_get(const ctl_live *lm, double S[3], int *n_points)
{
    if (S)
        memcpy(S, lm->S, sizeof lm->S);
    if (n_points)
        *n_points = lm->n_points;
}

int ctl_live_seeded(const ctl_live *lm) { return lm && lm->seeded; }

int ctl_live_points(const ctl_live *lm, float *u, float *v, int max, double dir[2])
{
    if (dir)
        dir[0] = dir[1] = 0.0;
    if (!lm || !lm->seeded)
        return 0;
    const int n = ctl_live__alive_at(&lm->ts, lm->ts.frames - 1, u, v, max);
    const double len = lm->tip.on ? hypot(lm->tip.offset[0], lm->tip.offset[1]) : 0.0;
    if (dir && len > 0) {
        dir[0] = lm->tip.offset[0] / len;
        dir[1] = lm->tip.offset[1] / len;
    }
    return n;
}

int ctl_live_tip_walked(const ctl_live *lm, double off[3])
{
    if (!lm || !lm->tip.on)
        return 0;
    memcpy(off, lm->tip.walked, sizeof lm->tip.walked);
    return 1;
}

int ctl_live_points_S(const ctl_live *lm, double S[3])
{
    if (!lm || !lm->seeded)
        return 0;
    memcpy(S, lm->S_points, sizeof lm->S_points);
    return 1;
}

int ctl_live_tip_recovered(const ctl_live *lm) { return lm && lm->tip.on ? lm->tip.recovered : 0; }

void ctl_live_hint_motion(ctl_live *lm, int mode, double du, double dv)
{
    if (!lm)
        return;
    lm->hint = mode == CTL_LIVE_GUESS_GIVEN && isfinite(du) && isfinite(dv) ? mode
               : mode == CTL_LIVE_GUESS_NONE                                 ? mode
                                                                             : CTL_LIVE_GUESS_LAST;
    lm->hint_du = du;
    lm->hint_dv = dv;
}

int ctl_live_reacquired(const ctl_live *lm) { return lm ? lm->reacquired : 0; }

int ctl_live_refound(const ctl_live *lm) { return lm ? lm->refound : 0; }

void ctl_live_expect_motion(ctl_live *lm, double du, double dv)
{
    if (!lm)
        return;
    lm->have_expect = isfinite(du) && isfinite(dv);
    lm->expect_du = du;
    lm->expect_dv = dv;
}

void ctl_live_set_tip_gap(ctl_live *lm, int gap_px)
{
    if (lm)
        lm->tip.walk.gap_px = gap_px < 0 ? 0 : gap_px > TIP_MAX_GAP ? TIP_MAX_GAP : gap_px;
}

void ctl_live_set_tip_rim(ctl_live *lm, int on)
{
    if (lm)
        lm->tip.rim_grow = on != 0;
}

int ctl_live_tip_rim_walks(const ctl_live *lm)
{
    return lm ? lm->tip.rim_walks : 0;
}

void ctl_live_anchor_next_seed(ctl_live *lm, const double S[3])
{
    if (!lm)
        return;
    lm->anchor_next = S && isfinite(S[0]) && isfinite(S[1]) && S[2] > 0;
    if (lm->anchor_next)
        memcpy(lm->anchor, S, sizeof lm->anchor);
}

void ctl_live_set_scene(ctl_live *lm, const recog_params *rp, const recog_result *res)
{
    if (!lm || !rp || !res)
        return;
    /* recognition's own rule (recog_scene_walk; docs/scale.md): the pixel
     * lengths by the motion scale over its reference, the depth tolerances
     * by the measured noise over the sensor's nominal. The slope rule stays
     * off (tip_params' 0, not recognition's tip_slope_steps): its 4 steps a
     * pixel let the live walk run on along the shipped pencil's end-on
     * surface, a frame at a time (tuning seed 3: 1.03 -> 5.67 cm with it,
     * 1.04 without). */
    double k;
    tip_params w = recog_scene_walk(rp, res->motion_px, res->depth_noise_mm, &k);
    const int tip = res->mrcp_source == RECOG_MRCP_TIP;
    w.gap_px = tip ? res->tip_walk.gap_px : 0;
    /* A walk that reached the tip across surfaces (the hand to a held
     * tool) does so live too, over as many. */
    w.hops = tip && res->tip_walk.hopped > 0 && res->tip_walk.hopped <= TIP_MAX_HOPS ? res->tip_walk.hopped : 0;
    w.hop_frac = w.hops ? rp->tip_hop_frac : 0.0;
    ctl_tip_set_walk(&lm->tip, &w, k);
    /* Recognition's walk on past the rim, live too, for a tip it found so. */
    lm->tip.rim_grow = tip && rp->tip_rim_grow;
    /* The tip gate in depth, what a servo step moves a part by at most
     * (DEPTH_JUMP_MM, as for the points' own readings; ctl_tip.h). Set with
     * the scene, so for 3-D reaching alone: drawing keeps its former live
     * walk (docs/results, real-cell.md). The take-over is not also held to
     * the carried tip's distance from the points: that distance moves by
     * more than the gate from frame to frame (make run's goal 4: 4.9-13.0 px
     * over five frames, the walks 4.8 px), so such a rule kept out a
     * take-over that was right there (docs/results/random-scenes.md,
     * twelfth session). */
    lm->tip.gate_mm = DEPTH_JUMP_MM;
}

void ctl_live_lose_point(ctl_live *lm, int i)
{
    if (lm && i >= 0 && i < lm->ts.n && lm->ts.alive[i]) {
        lm->ts.alive[i] = 0;
        lm->ts.n_alive--;
    }
}

int ctl_live_alive(const ctl_live *lm, int i)
{
    return lm && i >= 0 && i < lm->ts.n && lm->ts.alive[i];
}
