/* The live MRCP's seeding and re-acquisition (control/ctl_live.h):
 * ctl_live_seed, the two re-seeds after a loss (ctl_live_reseed_held: the
 * points held from the frame before the last track; ctl_live_seed_tracked:
 * a reference frame's points searched onto the frame taken where it was),
 * re-acquisition of new points from the image when too few are left
 * (p.reacquire), and the compaction that makes room for them. */
#include <math.h>
#include <string.h>

#include "common/mv_median.h"
#include "control/ctl_live_internal.h"

/* The tip walk is taken when it ends within GATE_FRAC of the seed's tip
 * offset (at least GATE_MIN_PX) of where the points' motion carries the
 * last tip (ctl_live_track). */
#define GATE_FRAC 0.25
#define GATE_MIN_PX 3.0

/* Re-acquisition (ctl_live_track): new points at least REFILL_SEP_PX
 * (ctl_live_internal.h) from the tracked ones and from each other,
 * searched within the seed cloud's radius (at least REFILL_MIN_RADIUS_PX)
 * of where the seed cloud's centre is now (S_points, which the carry keeps
 * on it) and within the seed cloud's depth spread of their median depth (at
 * least REFILL_DEPTH_MIN_MM: the end link's own relief, while the table
 * behind it is farther). */
#define REFILL_MIN_RADIUS_PX 12.0
#define REFILL_DEPTH_MIN_MM 30.0
/* ... and with the same depth REFILL_EDGE_PX away on all four sides: a
 * corner on the silhouette holds the background in its window and lags. */
#define REFILL_EDGE_PX 3
/* The set is kept up to the seeded count, and to at least REFILL_FLOOR
 * points: a thin tool's recognition may seed only 3 or 4 (measured on the
 * real pencil, tuning seed 2: 3), and one lost point then ends the goal. */
#define REFILL_FLOOR 10

mv_status ctl_live_seed(ctl_live *lm, const uint8_t *grey, const uint16_t *depth_mm, const float *u, const float *v,
                        int n, const double *tip_dir)
{
    /* ctl_live_anchor_next_seed's anchor is this seed's alone, whatever
     * becomes of it */
    const int anchored = lm && lm->anchor_next;
    if (lm)
        lm->anchor_next = 0;
    if (!lm || !grey || !u || !v || n < 1 || n > RECOG_MAX_TOP_K)
        return MV_FAIL(MV_ERR_ARG, "need 1..%d points to seed, got %d", RECOG_MAX_TOP_K, n);
    lm->seeded = 0;
    lm->cur = 0;
    lm->body_on = 0; /* the set is numbered anew (and the seed ends any hold) */
    mv_status s = ctl_live__take_frame(lm, grey, depth_mm, 0);
    if (s != MV_OK)
        return s;
    mv_image_u16 dv = ctl_live__depth_view(lm, 0);
    trackset_clear(&lm->ts);
    if ((s = trackset_add(&lm->ts, n, u, v, lm->width, lm->height, &dv)) != MV_OK)
        return s;
    /* The plain mean at the seed: every point is a member, no carry. */
    double su = 0, sv = 0, sd = 0;
    int n_depth = 0;
    for (int i = 0; i < n; i++) {
        float d = trackset_depth_mm(&lm->ts, i)[0];
        lm->prev_u[i] = u[i];
        lm->prev_v[i] = v[i];
        lm->prev_depth[i] = d;
        lm->member_uv[i] = 1;
        lm->member_depth[i] = d > 0;
        su += u[i];
        sv += v[i];
        if (d > 0) {
            sd += d;
            n_depth++;
        }
    }
    lm->S_points[0] = su / n;
    lm->S_points[1] = sv / n;
    lm->S_points[2] = n_depth ? sd / n_depth : 0.0;
    lm->carry[0] = lm->carry[1] = lm->carry[2] = 0.0;
    memcpy(lm->S, lm->S_points, sizeof lm->S);
    ctl_tip_seed(&lm->tip, &dv, u, v, n, tip_dir, lm->S_points, lm->S);
    if (anchored)
        ctl_tip_anchor(&lm->tip, lm->anchor, lm->S_points, lm->S);
    lm->gate_px = fmax(GATE_FRAC * hypot(lm->tip.offset[0], lm->tip.offset[1]), GATE_MIN_PX);
    lm->n_points = n;
    lm->n_seed = n;
    lm->have_last = 0;
    double r = 0, dmin = INFINITY, dmax = -INFINITY;
    for (int i = 0; i < n; i++) {
        r = fmax(r, hypot(u[i] - lm->S_points[0], v[i] - lm->S_points[1]));
        float d = trackset_depth_mm(&lm->ts, i)[0];
        if (d > 0) {
            dmin = fmin(dmin, d);
            dmax = fmax(dmax, d);
        }
    }
    lm->seed_radius_px = r;
    lm->seed_depth_mm = dmax >= dmin ? dmax - dmin : 0.0;
    lm->seeded = 1;
    /* Fewer than CTL_LIVE_SEED_FILL_BELOW points: filled at once, around the
     * one or two there are (REFILL_MIN_RADIUS_PX, their depth). */
    if (lm->reacquire && n < CTL_LIVE_SEED_FILL_BELOW)
        return ctl_live__reacquire(lm, 0, 1);
    return MV_OK;
}

/* The carry of S_points is set so that S_points over the members now is
 * what it was: new or renumbered members move nothing. Every alive point
 * becomes a member, with its current values as the previous ones. */
static void rebase_members(ctl_live *lm)
{
    const trackset *ts = &lm->ts;
    const int t = ts->frames - 1;
    double su = 0, sv = 0, sd = 0;
    int n_uv = 0, n_depth = 0;
    for (int i = 0; i < ts->n; i++) {
        const float d = trackset_depth_mm(ts, i)[t];
        lm->member_uv[i] = ts->alive[i];
        lm->member_depth[i] = ts->alive[i] && d > 0;
        lm->prev_u[i] = trackset_u(ts, i)[t];
        lm->prev_v[i] = trackset_v(ts, i)[t];
        lm->prev_depth[i] = d;
        if (lm->member_uv[i]) {
            su += lm->prev_u[i];
            sv += lm->prev_v[i];
            n_uv++;
        }
        if (lm->member_depth[i]) {
            sd += d;
            n_depth++;
        }
    }
    if (n_uv > 0) {
        lm->carry[0] = lm->S_points[0] - su / n_uv;
        lm->carry[1] = lm->S_points[1] - sv / n_uv;
    }
    if (n_depth > 0)
        lm->carry[2] = lm->S_points[2] - sd / n_depth;
    lm->n_points = ts->n_alive;
}

/* Drops the dead points' histories: the alive ones are added again on the
 * current frame (slot's depth) in their order. */
static mv_status compact(ctl_live *lm, int slot)
{
    trackset *ts = &lm->ts;
    float u[N_MAX], v[N_MAX];
    const int n = ctl_live__alive_at(ts, ts->frames - 1, u, v, N_MAX);
    /* the body hold's anchor places follow their points' new indices */
    int j = 0;
    for (int i = 0; i < ts->n; i++)
        if (ts->alive[i]) {
            lm->body_ru[j] = lm->body_ru[i];
            lm->body_rv[j] = lm->body_rv[i];
            lm->body_has[j++] = lm->body_has[i];
        }
    for (; j < N_MAX; j++)
        lm->body_has[j] = 0;
    mv_image_u16 dv = ctl_live__depth_view(lm, slot);
    trackset_clear(ts);
    mv_status s = trackset_add(ts, n, u, v, lm->width, lm->height, &dv);
    if (s == MV_OK)
        rebase_members(lm);
    lm->hold_stale = 1; /* renumbered */
    return s;
}

/* See ctl_live_track; at least min_alive points must be alive. Allocates
 * nothing. */
mv_status ctl_live__reacquire(ctl_live *lm, int slot, int min_alive)
{
    trackset *ts = &lm->ts;
    const int t = ts->frames - 1;
    const int alive = ts->n_alive;
    const int target = lm->n_seed > REFILL_FLOOR ? lm->n_seed : REFILL_FLOOR;
    if (alive < min_alive || alive >= CTL_LIVE_REFILL_FRAC * target)
        return MV_OK;
    const double cu = lm->S_points[0], cv = lm->S_points[1];
    double dep[N_MAX];
    int nd = 0;
    for (int i = 0; i < ts->n; i++)
        if (ts->alive[i]) {
            float d = trackset_depth_mm(ts, i)[t];
            if (d > 0)
                dep[nd++] = d;
        }
    const double depth_mid = nd ? mv_median_sort(dep, nd) : 0.0;
    const double depth_tol = fmax(lm->seed_depth_mm, REFILL_DEPTH_MIN_MM);
    const double rad = fmax(lm->seed_radius_px, REFILL_MIN_RADIUS_PX);
    const int W = lm->width, H = lm->height;
    const int x0 = (int)fmax(0, floor(cu - rad)), x1 = (int)fmin(W - 1, ceil(cu + rad));
    const int y0 = (int)fmax(0, floor(cv - rad)), y1 = (int)fmin(H - 1, ceil(cv + rad));
    if (x0 > x1 || y0 > y1)
        return MV_OK;
    const uint16_t *depth = lm->depth[slot];
    memset(lm->mask, 0, (size_t)W * H);
    int any = 0;
    const int e = REFILL_EDGE_PX;
#define ON_PART(xx, yy)                                                                                         \
    ((xx) >= 0 && (yy) >= 0 && (xx) < W && (yy) < H && depth[(size_t)(yy) * W + (xx)] > 0 &&                 \
     fabs(depth[(size_t)(yy) * W + (xx)] - depth_mid) <= depth_tol)
    for (int y = y0; y <= y1; y++)
        for (int x = x0; x <= x1; x++) {
            if ((x - cu) * (x - cu) + (y - cv) * (y - cv) > rad * rad)
                continue;
            if (nd && !(ON_PART(x, y) && ON_PART(x - e, y) && ON_PART(x + e, y) && ON_PART(x, y - e) &&
                        ON_PART(x, y + e)))
                continue;
            lm->mask[(size_t)y * W + x] = 1;
            any = 1;
        }
#undef ON_PART
    if (!any)
        return MV_OK;
    float cu_[N_MAX], cv_[N_MAX];
    int nc = 0;
    mv_image_u8 im = mv_image_u8_view(lm->grey[slot], W, H, W);
    mv_image_u8 mk = mv_image_u8_view(lm->mask, W, H, W);
    mv_status s = corners_detect(&lm->corners, &im, &mk, cu_, cv_, NULL, N_MAX, &nc);
    if (s != MV_OK)
        return s;
    float nu[N_MAX], nv[N_MAX];
    int nn = 0;
    const int want = target - alive;
    for (int k = 0; k < nc && nn < want; k++) {
        int near = 0;
        for (int i = 0; i < ts->n && !near; i++)
            near = ts->alive[i] &&
                   hypot(cu_[k] - trackset_u(ts, i)[t], cv_[k] - trackset_v(ts, i)[t]) < REFILL_SEP_PX;
        if (!near) {
            nu[nn] = cu_[k];
            nv[nn] = cv_[k];
            nn++;
        }
    }
    if (nn == 0)
        return MV_OK;
    if (ts->n + nn > N_MAX && (s = compact(lm, slot)) != MV_OK)
        return s;
    if (ts->n + nn > N_MAX)
        nn = N_MAX - ts->n;
    mv_image_u16 dv = ctl_live__depth_view(lm, slot);
    if ((s = trackset_add(ts, nn, nu, nv, W, H, &dv)) != MV_OK)
        return s;
    lm->reacquired += nn;
    rebase_members(lm);
    return MV_OK;
}

/* The alive points of the current (last tracked) frame, before the next
 * track may lose them: up to RECOG_MAX_TOP_K, with their depth and grey,
 * and the tip's direction in use. */
void ctl_live__hold_last(ctl_live *lm)
{
    const trackset *ts = &lm->ts;
    const int t = ts->frames - 1;
    const uint8_t *g = lm->grey[lm->cur];
    int n = 0;
    for (int i = 0; t >= 0 && i < ts->n && n < RECOG_MAX_TOP_K; i++) {
        if (!ts->alive[i])
            continue;
        const float u = trackset_u(ts, i)[t], v = trackset_v(ts, i)[t];
        const int x = (int)lrintf(u), y = (int)lrintf(v);
        if (!isfinite(u) || !isfinite(v) || x < 0 || y < 0 || x >= lm->width || y >= lm->height)
            continue;
        lm->held_u[n] = u;
        lm->held_v[n] = v;
        lm->held_depth[n] = trackset_depth_mm(ts, i)[t];
        lm->held_grey[n] = g[(size_t)y * (size_t)lm->width + (size_t)x];
        n++;
    }
    lm->held_n = n;
    const double len = lm->tip.on ? hypot(lm->tip.offset[0], lm->tip.offset[1]) : 0.0;
    lm->held_dir[0] = len > 0 ? lm->tip.offset[0] / len : 0.0;
    lm->held_dir[1] = len > 0 ? lm->tip.offset[1] / len : 0.0;
}

mv_status ctl_live_reseed_held(ctl_live *lm, const uint8_t *grey, const uint16_t *depth_mm, double max_depth_mm,
                               double max_grey_rel, int min_n, int *kept, int *held)
{
    if (kept)
        *kept = 0;
    if (held)
        *held = lm ? lm->held_n : 0;
    if (!lm || !grey)
        return MV_FAIL(MV_ERR_ARG, "need a live MRCP and a frame");
    float u[RECOG_MAX_TOP_K], v[RECOG_MAX_TOP_K];
    int n = 0;
    for (int i = 0; i < lm->held_n; i++) {
        const size_t at = (size_t)lrintf(lm->held_v[i]) * (size_t)lm->width + (size_t)lrintf(lm->held_u[i]);
        const double g0 = lm->held_grey[i], g1 = grey[at];
        if (fabs(g1 - g0) > max_grey_rel * fmax(g0, 1.0))
            continue;
        const double d0 = lm->held_depth[i], d1 = depth_mm ? depth_mm[at] : 0.0;
        if ((d0 > 0) != (d1 > 0) || (d0 > 0 && fabs(d1 - d0) > max_depth_mm))
            continue;
        u[n] = lm->held_u[i];
        v[n] = lm->held_v[i];
        n++;
    }
    if (kept)
        *kept = n;
    if (n < 1 || n < min_n)
        return MV_ERR_STATE;
    const int tip = lm->held_dir[0] != 0.0 || lm->held_dir[1] != 0.0;
    const double dir[2] = {lm->held_dir[0], lm->held_dir[1]};
    return ctl_live_seed(lm, grey, depth_mm, u, v, n, tip ? dir : NULL);
}

mv_status ctl_live_seed_tracked(ctl_live *lm, const uint8_t *ref_grey, const uint16_t *ref_depth, const float *u0,
                                const float *v0, int n, const uint8_t *grey, const uint16_t *depth_mm,
                                const double *tip_dir, double fb_max_px, double max_depth_mm, int min_n, int *kept)
{
    if (kept)
        *kept = 0;
    if (!lm || !ref_grey || !grey || !u0 || !v0 || n < 1 || n > RECOG_MAX_TOP_K)
        return MV_FAIL(MV_ERR_ARG, "need a live MRCP, two frames and 1..%d points, got %d", RECOG_MAX_TOP_K, n);
    /* A seed of one or two points is filled on the reference first, as
     * ctl_live_seed fills it, and those points are searched; the set as it
     * was is then gone. With more, the set is kept until the search passes. */
    const int was_seeded = lm->seeded;
    float ur[RECOG_MAX_TOP_K], vr[RECOG_MAX_TOP_K];
    if (lm->reacquire && n < CTL_LIVE_SEED_FILL_BELOW) {
        mv_status s0 = ctl_live_seed(lm, ref_grey, ref_depth, u0, v0, n, NULL);
        lm->seeded = lm->n_points = 0;
        if (s0 != MV_OK)
            return s0;
        n = ctl_live__alive_at(&lm->ts, 0, ur, vr, RECOG_MAX_TOP_K);
        u0 = ur;
        v0 = vr;
    }
    const int keep_set = lm->seeded && was_seeded;
    /* The reference in slot 1, the current frame in slot 0 (where
     * ctl_live_seed puts it again; the next track's frame goes to slot 1). */
    mv_status s = ctl_live__take_frame(lm, ref_grey, ref_depth, 1);
    if (s == MV_OK)
        s = ctl_live__take_frame(lm, grey, depth_mm, 0);
    if (s != MV_OK) {
        lm->seeded = lm->n_points = 0;
        return s;
    }
    const mv_image_u16 d_ref = ctl_live__depth_view(lm, 1), d_cur = ctl_live__depth_view(lm, 0);
    float u1[RECOG_MAX_TOP_K], v1[RECOG_MAX_TOP_K], ub[RECOG_MAX_TOP_K], vb[RECOG_MAX_TOP_K];
    uint8_t st[RECOG_MAX_TOP_K], stb[RECOG_MAX_TOP_K];
    /* No guess: the arm is back where the reference was taken. */
    if ((s = lk_track_depth(&lm->lk, &lm->pyr[1], &lm->pyr[0], &d_ref, &d_cur, n, u0, v0, u1, v1, st, 0)) != MV_OK ||
        (s = lk_track_depth(&lm->lk, &lm->pyr[0], &lm->pyr[1], &d_cur, &d_ref, n, u1, v1, ub, vb, stb, 0)) != MV_OK) {
        lm->seeded = lm->n_points = 0;
        return s;
    }
    float u[RECOG_MAX_TOP_K], v[RECOG_MAX_TOP_K];
    int k = 0;
    for (int i = 0; i < n; i++) {
        if (st[i] != LK_TRACKED || stb[i] != LK_TRACKED || !(hypot(ub[i] - u0[i], vb[i] - v0[i]) <= fb_max_px))
            continue;
        if (u1[i] < 0 || v1[i] < 0 || u1[i] > lm->width - 1 || v1[i] > lm->height - 1)
            continue;
        const float d0 = trackset_sample_depth_mm(&d_ref, u0[i], v0[i]);
        const float d1 = trackset_sample_depth_mm(&d_cur, u1[i], v1[i]);
        if ((d0 > 0) != (d1 > 0) || (d0 > 0 && fabsf(d1 - d0) > max_depth_mm))
            continue;
        u[k] = u1[i];
        v[k] = v1[i];
        k++;
    }
    if (kept)
        *kept = k;
    if (k < 1 || k < min_n) {
        /* The set goes on from this frame (the one it was last tracked on,
         * the caller says), taken again into its slot. */
        if (keep_set && (s = ctl_live__take_frame(lm, grey, depth_mm, lm->cur)) != MV_OK)
            lm->seeded = lm->n_points = 0;
        else if (!keep_set)
            lm->seeded = lm->n_points = 0;
        return s != MV_OK ? s : MV_ERR_STATE;
    }
    return ctl_live_seed(lm, grey, depth_mm, u, v, k, tip_dir);
}
