#include "control/ctl_live.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "common/mv_median.h"
#include "control/ctl_tip.h"
#include "track/corners.h"
#include "track/pyramid.h"
#include "track/trackset.h"

/* Live history before trackset_keep_last: only the current frame matters to
 * the servo, so a short ring keeps the copy cheap. */
#define LIVE_FRAMES 32

/* See drop_depth_jumps: a servo step moves a part at most ~30 mm in depth. */
#define DEPTH_JUMP_MM 50.0f

/* See carry_motion: a point is off the group's motion when its residual
 * exceeds RIGID_K times the median residual and RIGID_MIN_PX (Lucas-Kanade's
 * own error on a blurred frame is about a pixel); the tip walk is taken
 * when it ends within GATE_FRAC of the seed's tip offset (at least
 * GATE_MIN_PX) of where the points' motion carries the last tip. */
#define RIGID_K 4.0
#define RIGID_MIN_PX 3.0
#define GATE_FRAC 0.25
#define GATE_MIN_PX 3.0

/* Re-acquisition (ctl_live_track): new points at least REFILL_SEP_PX from
 * the tracked ones and from each other (a quarter of the tracker's 21 px
 * window), searched within the seed cloud's radius (at least
 * REFILL_MIN_RADIUS_PX) of where the seed cloud's centre is now (S_points,
 * which the carry keeps on it) and within the seed cloud's depth
 * spread of their median depth (at least REFILL_DEPTH_MIN_MM: the end
 * link's own relief, while the table behind it is farther). */
#define REFILL_SEP_PX 5.0
#define REFILL_MIN_RADIUS_PX 12.0
#define REFILL_DEPTH_MIN_MM 30.0
/* ... and with the same depth REFILL_EDGE_PX away on all four sides: a
 * corner on the silhouette holds the background in its window and lags. */
#define REFILL_EDGE_PX 3
#define N_MAX CTL_LIVE_MAX_POINTS
/* refind searches on the finest levels only, from its predictions: the
 * coarser ones, where a thin tool is a blurred pixel and the table wins,
 * pull a search that starts where the tool went back to the table. 0: the
 * full-resolution image alone, where the depth gate keeps the window on
 * the point's own surface. */
#define REFIND_MAX_LEVEL 0
/* The set is kept up to the seeded count, and to at least REFILL_FLOOR
 * points: a thin tool's recognition may seed only 3 or 4 (measured on the
 * real pencil, tuning seed 2: 3), and one lost point then ends the goal. */
#define REFILL_FLOOR 10

/* The body hold's robust first fit (body_robust) tries the pairs of the
 * first BODY_PAIR_POINTS used points (a live set holds 5-20 on the real
 * cell; this bounds the work at ~1100 pairs a frame). */
#define BODY_PAIR_POINTS 48

struct ctl_live {
    int width, height;
    /* two frames (the pyramids borrow the grey ones; the trackset's depth
     * gate borrows the previous depth), their pyramids, the tracker and the
     * live set */
    uint8_t *grey[2];
    uint16_t *depth[2];
    pyr pyr[2];
    int cur;
    lk_tracker lk;
    lk_tracker lk_near;        /* refind's: the finest level only (REFIND_MAX_LEVEL) */
    trackset ts;
    int seeded;
    /* Continuity of S* across dropped points: S_points = the mean over the
     * members + carry, where a member had a value on the previous frame
     * (prev_*) and has one now; u, v and depth have members of their own,
     * as a point may lose its depth reading and keep its position. */
    float prev_u[N_MAX], prev_v[N_MAX], prev_depth[N_MAX];
    uint8_t member_uv[N_MAX], member_depth[N_MAX];
    double carry[3];
    double S_points[3];   /* S* of the points alone, before the tip */
    ctl_tip tip;
    float guess_du[N_MAX], guess_dv[N_MAX]; /* predict_motion */
    double last_du, last_dv;   /* the last mean motion, for the frame after a compaction */
    int have_last;
    int hint;                  /* CTL_LIVE_GUESS_* for the next track */
    double hint_du, hint_dv;
    int have_expect;           /* ctl_live_expect_motion for the next track */
    double expect_du, expect_dv;
    int refound;               /* points re-found since create (refind) */
    double S[3];
    int n_points;
    double gate_px; /* the tip walk's gate (GATE_FRAC), set at the seed */
    /* re-acquisition (p.reacquire) */
    int reacquire;
    int refind;                /* p.refind */
    int n_seed;                /* points seeded */
    double seed_radius_px;     /* the seed cloud's largest distance from its mean */
    double seed_depth_mm;      /* the seed cloud's depth spread (max - min of the readings) */
    int reacquired;            /* points added since create */
    corners_detector corners;
    uint8_t *mask;             /* width x height */
    /* The frame before the last track (ctl_live_reseed_held): its alive
     * points, their depth and grey there, and the tip's direction. */
    int held_n;
    float held_u[RECOG_MAX_TOP_K], held_v[RECOG_MAX_TOP_K], held_depth[RECOG_MAX_TOP_K];
    uint8_t held_grey[RECOG_MAX_TOP_K];
    double held_dir[2];
    /* ctl_live_hold_tip(lm, CTL_LIVE_HOLD_RIGID): the points and S* when the
     * hold began (the anchor), by index; S* is the anchor's carried by the
     * similarity from the anchor's points to theirs now. */
    int hold_mode, hold_n, hold_stale;
    float hold_u[N_MAX], hold_v[N_MAX];
    uint8_t hold_use[N_MAX];
    double hold_S[3];
    /* CTL_LIVE_HOLD_BODY (body_step): every point's place on the anchor
     * frame (its position then, or for a point that joined later, its
     * position carried back by the fit of its first frame), S* and the
     * points' depth then, and the last fit (c, s, tu, tv: anchor -> now). */
    int body_on;
    float body_ru[N_MAX], body_rv[N_MAX];
    uint8_t body_has[N_MAX];
    double body_S[3], body_z, body_m[4];
    int body_restarts;         /* anchors taken again by the step bound since the hold began */
    double body_tmp[N_MAX];
};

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
    size_t n = (size_t)width * (size_t)height;
    pyr_params pp = pyr_params_default();
    pp.max_width = width;
    pp.max_height = height;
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
        s = lk_init(&lm->lk, &p->lk, N_MAX);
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

static mv_image_u16 depth_view(const ctl_live *lm, int slot)
{
    return mv_image_u16_view(lm->depth[slot], lm->width, lm->height, lm->width);
}

/* Copies the frame into the `slot` buffers and builds the grey pyramid. The
 * trackset borrows the previous slot's depth for the depth gate, so the two
 * slots alternate. */
static mv_status take_frame(ctl_live *lm, const uint8_t *grey, const uint16_t *depth_mm, int slot)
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
 * (u' = a u - b v + tu, v' = b u + a v + tv; least squares), fitted twice:
 * points whose residual is off the first fit by more than RIGID_K times the
 * median and RIGID_MIN_PX have slid off the part (a dark, blurred part
 * gives the tracker little to hold) and are dropped before the second.
 * 0 (nothing dropped, no fit) with fewer than 4 points. m = a, b, tu, tv. */
static int fit_similarity(const float *u0, const float *v0, const float *u1, const float *v1, const uint8_t *use,
                          int n, double m[4])
{
    double su0 = 0, sv0 = 0, su1 = 0, sv1 = 0;
    int k = 0;
    for (int i = 0; i < n; i++)
        if (use[i]) {
            su0 += u0[i];
            sv0 += v0[i];
            su1 += u1[i];
            sv1 += v1[i];
            k++;
        }
    if (k < 2)
        return 0;
    su0 /= k, sv0 /= k, su1 /= k, sv1 /= k;
    double sxx = 0, sa = 0, sb = 0;
    for (int i = 0; i < n; i++)
        if (use[i]) {
            double x = u0[i] - su0, y = v0[i] - sv0, X = u1[i] - su1, Y = v1[i] - sv1;
            sxx += x * x + y * y;
            sa += x * X + y * Y;
            sb += x * Y - y * X;
        }
    m[0] = sxx > 1e-9 ? sa / sxx : 1.0;
    m[1] = sxx > 1e-9 ? sb / sxx : 0.0;
    m[2] = su1 - (m[0] * su0 - m[1] * sv0);
    m[3] = sv1 - (m[1] * su0 + m[0] * sv0);
    return 1;
}

/* How far point (u1, v1) is from where similarity m carries (u0, v0). */
static double similarity_residual(const double m[4], float u0, float v0, float u1, float v1)
{
    return hypot(m[0] * u0 - m[1] * v0 + m[2] - u1, m[1] * u0 + m[0] * v0 + m[3] - v1);
}

static int carry_motion(ctl_live *lm, double m[4])
{
    trackset *ts = &lm->ts;
    const int t = ts->frames - 1;
    if (t < 1)
        return 0;
    float u0[N_MAX], v0[N_MAX], u1[N_MAX], v1[N_MAX];
    uint8_t use[N_MAX];
    int n = 0;
    for (int i = 0; i < ts->n; i++) {
        u0[i] = trackset_u(ts, i)[t - 1];
        v0[i] = trackset_v(ts, i)[t - 1];
        u1[i] = trackset_u(ts, i)[t];
        v1[i] = trackset_v(ts, i)[t];
        use[i] = ts->alive[i] && ts->first_frame[i] < t && isfinite(u0[i]) && isfinite(v0[i]);
        n += use[i];
    }
    if (n < 3 || !fit_similarity(u0, v0, u1, v1, use, ts->n, m))
        return 0;
    if (n < 4)
        return 1;
    double r[N_MAX], rs[N_MAX];
    int k = 0;
    for (int i = 0; i < ts->n; i++)
        if (use[i]) {
            r[i] = similarity_residual(m, u0[i], v0[i], u1[i], v1[i]);
            rs[k++] = r[i];
        }
    double med = mv_median_sort(rs, k), lim = fmax(RIGID_K * med, RIGID_MIN_PX);
    int dropped = 0;
    for (int i = 0; i < ts->n; i++)
        if (use[i] && r[i] > lim && n - dropped > 3) {
            ctl_live_lose_point(lm, i);
            use[i] = 0;
            dropped++;
        }
    if (dropped)
        fit_similarity(u0, v0, u1, v1, use, ts->n, m);
    return 1;
}

/* Whether point i's reading d1 on the new frame continues d0 on its part:
 * no depth jump (drop_depth_jumps' rule), and a point that had a reading
 * still has one. */
static int depth_continues(float d0, float d1)
{
    return d0 <= 0 || (d1 > 0 && fabsf(d1 - d0) <= DEPTH_JUMP_MM);
}

/* The kept points' motion from frame t - 1 to t as a similarity m (with 3
 * or more of them; with 1 or 2 their mean shift). 0 with none. */
static int kept_motion(const trackset *ts, const uint8_t *keep, int nk, double m[4])
{
    const int t = ts->frames - 1;
    m[0] = 1, m[1] = m[2] = m[3] = 0;
    if (nk >= 3) {
        float u0[N_MAX], v0[N_MAX], u1[N_MAX], v1[N_MAX];
        for (int i = 0; i < ts->n; i++) {
            u0[i] = trackset_u(ts, i)[t - 1];
            v0[i] = trackset_v(ts, i)[t - 1];
            u1[i] = trackset_u(ts, i)[t];
            v1[i] = trackset_v(ts, i)[t];
        }
        return fit_similarity(u0, v0, u1, v1, keep, ts->n, m);
    }
    if (nk < 1)
        return 0;
    for (int i = 0; i < ts->n; i++)
        if (keep[i]) {
            m[2] += (trackset_u(ts, i)[t] - trackset_u(ts, i)[t - 1]) / nk;
            m[3] += (trackset_v(ts, i)[t] - trackset_v(ts, i)[t - 1]) / nk;
        }
    return 1;
}

/* One search of the points lost[0..nl) from where they were on frame t - 1,
 * each started at m applied to its position, on the finest levels only
 * (lk_near). ok[k]: tracked and on its own surface (depth_continues), at
 * (u1, v1) with reading d1. Returns how many are ok, or -1 on a tracker
 * error (*err). */
static int search_from(ctl_live *lm, const int *lost, int nl, const double m[4], int prev_slot, int next_slot,
                       float *u1, float *v1, float *d1, uint8_t *ok, mv_status *err)
{
    const trackset *ts = &lm->ts;
    const int t = ts->frames - 1;
    float u0[N_MAX], v0[N_MAX];
    uint8_t st[N_MAX];
    for (int k = 0; k < nl; k++) {
        u0[k] = trackset_u(ts, lost[k])[t - 1];
        v0[k] = trackset_v(ts, lost[k])[t - 1];
        u1[k] = (float)(m[0] * u0[k] - m[1] * v0[k] + m[2]);
        v1[k] = (float)(m[1] * u0[k] + m[0] * v0[k] + m[3]);
    }
    const mv_image_u16 d_prev = depth_view(lm, prev_slot), d_next = depth_view(lm, next_slot);
    *err = lk_track_depth(&lm->lk_near, &lm->pyr[prev_slot], &lm->pyr[next_slot], &d_prev, &d_next, nl, u0, v0, u1,
                          v1, st, 1);
    if (*err != MV_OK)
        return -1;
    int n_ok = 0;
    for (int k = 0; k < nl; k++) {
        d1[k] = trackset_sample_depth_mm(&d_next, u1[k], v1[k]);
        ok[k] = st[k] == LK_TRACKED && depth_continues(trackset_depth_mm(ts, lost[k])[t - 1], d1[k]);
        n_ok += ok[k];
    }
    return n_ok;
}

/* Takes the ok results of search_from into the set (alive on frame t, as if
 * the first search had found them there) and keeps the rest in lost. */
static void take_found(ctl_live *lm, int *lost, int *nl, const float *u1, const float *v1, const float *d1,
                       const uint8_t *ok, uint8_t *keep, int *nk)
{
    trackset *ts = &lm->ts;
    const int t = ts->frames - 1, F = ts->params.max_frames;
    int left = 0;
    for (int k = 0; k < *nl; k++) {
        const int i = lost[k];
        if (!ok[k]) {
            lost[left++] = i;
            continue;
        }
        ts->u[(size_t)i * F + t] = u1[k];
        ts->v[(size_t)i * F + t] = v1[k];
        ts->depth_mm[(size_t)i * F + t] = d1[k];
        if (!ts->alive[i]) {
            ts->alive[i] = 1;
            ts->n_alive++;
            ts->status[i] = LK_TRACKED;
            ts->lost_frame[i] = -1;
        }
        keep[i] = 1;
        (*nk)++;
        lm->refound++;
    }
    *nl = left;
}

/* The second search (ctl_live_track): the points the first one lost on
 * this frame (Lucas-Kanade gave up, or it ended on another surface: a depth
 * jump) are searched again from where they were, on the finest pyramid
 * level only (REFIND_MAX_LEVEL), started at predictions of their motion; a
 * point is found when it ends tracked on its own surface (depth_continues):
 *   1. the motion of the points kept (with 3 or more their similarity at
 *      each point, else their mean shift);
 *   2. for those still lost, one shift for all, the one of these that finds
 *      the most: the motion the servo expects of S* for the action sent
 *      (ctl_live_expect_motion: its Jacobian times the action) times each
 *      of REFIND_SCALES, the last pair's mean motion where the first search
 *      did not start there, and no motion where it did;
 *   3. after 2 found some, 1 again with them among the kept.
 * A thin tool on a textured table is why: at the pyramid's coarse levels a
 * 6 px pencil is a blurred pixel and the table behind it wins, so a search
 * that starts far from where the pencil went ends on the table, and so does
 * one started at the right place, pulled back by those levels (tuning seeds
 * 1-4 of the pencil reached in sequence: the first probe of a goal,
 * searched with no guess, moved the tip 12-19 px and lost 9 of 11 points to
 * depth jumps, all 14 on seed 2). The Jacobian's prediction is a scale
 * off where its column is the last goal's (seed 2: 8 px predicted, 18
 * moved). Points found here are tested against the group's motion like the
 * rest (carry_motion). alive0: which points were alive before the first
 * search; guess_used: whether it started at the last pair's motion.
 * Allocates nothing. */
static const double REFIND_SCALES[] = {1.0, 0.5, 1.5, 2.0};
#define N_REFIND_SCALES ((int)(sizeof REFIND_SCALES / sizeof REFIND_SCALES[0]))

static mv_status refind(ctl_live *lm, const uint8_t *alive0, int guess_used, int prev_slot, int next_slot)
{
    trackset *ts = &lm->ts;
    const int t = ts->frames - 1;
    if (t < 1)
        return MV_OK;
    int lost[N_MAX], nl = 0, nk = 0;
    uint8_t keep[N_MAX];
    for (int i = 0; i < ts->n; i++) {
        keep[i] = 0;
        if (!alive0[i] || ts->first_frame[i] >= t)
            continue;
        if (ts->alive[i] && depth_continues(trackset_depth_mm(ts, i)[t - 1], trackset_depth_mm(ts, i)[t])) {
            keep[i] = 1;
            nk++;
        } else {
            lost[nl++] = i;
        }
    }
    float u1[N_MAX], v1[N_MAX], d1[N_MAX];
    uint8_t ok[N_MAX];
    mv_status err = MV_OK;
    double m[4];
    if (nl > 0 && kept_motion(ts, keep, nk, m)) {
        if (search_from(lm, lost, nl, m, prev_slot, next_slot, u1, v1, d1, ok, &err) < 0)
            return err;
        take_found(lm, lost, &nl, u1, v1, d1, ok, keep, &nk);
    }
    if (nl == 0)
        return MV_OK;
    /* one shift for all: the one that finds the most */
    double shift[N_REFIND_SCALES + 1][2];
    int nh = 0;
    for (int k = 0; lm->have_expect && k < N_REFIND_SCALES; k++) {
        shift[nh][0] = REFIND_SCALES[k] * lm->expect_du;
        shift[nh][1] = REFIND_SCALES[k] * lm->expect_dv;
        nh++;
    }
    if (!guess_used && lm->have_last) {
        shift[nh][0] = lm->last_du;
        shift[nh][1] = lm->last_dv;
        nh++;
    } else if (guess_used) {
        shift[nh][0] = shift[nh][1] = 0.0;
        nh++;
    }
    int best = -1, best_n = 0;
    for (int h = 0; h < nh; h++) {
        const double mh[4] = {1, 0, shift[h][0], shift[h][1]};
        const int n_ok = search_from(lm, lost, nl, mh, prev_slot, next_slot, u1, v1, d1, ok, &err);
        if (n_ok < 0)
            return err;
        if (n_ok > best_n) {
            best = h;
            best_n = n_ok;
        }
    }
    if (best < 0)
        return MV_OK;
    const double mb[4] = {1, 0, shift[best][0], shift[best][1]};
    if (search_from(lm, lost, nl, mb, prev_slot, next_slot, u1, v1, d1, ok, &err) < 0)
        return err;
    take_found(lm, lost, &nl, u1, v1, d1, ok, keep, &nk);
    if (nl > 0 && kept_motion(ts, keep, nk, m)) {
        if (search_from(lm, lost, nl, m, prev_slot, next_slot, u1, v1, d1, ok, &err) < 0)
            return err;
        take_found(lm, lost, &nl, u1, v1, d1, ok, keep, &nk);
    }
    return MV_OK;
}

/* With refind: when even the second search lost more than
 * CTL_LIVE_MASS_LOSS of the points alive before this frame, the few left
 * are no sign of where the part went (the marker swapped for a pencil,
 * tuning seed 5 of the tool change: 11 of 15 lost, 2 of the 4 left
 * 49 and 74 px off the others' motion, carrying S* 28 px off the new tip
 * with nothing noticed): the whole set is lost (n_points 0, S* as it was),
 * and the caller's loss handling takes over. 1 when so. */
static int lost_most(ctl_live *lm, const uint8_t *alive0)
{
    trackset *ts = &lm->ts;
    int before = 0, left = 0;
    for (int i = 0; i < ts->n; i++) {
        before += alive0[i];
        left += alive0[i] && ts->alive[i];
    }
    if (before == 0 || before - left <= CTL_LIVE_MASS_LOSS * before)
        return 0;
    for (int i = 0; i < ts->n; i++)
        ctl_live_lose_point(lm, i);
    lm->n_points = 0;
    return 1;
}

static mv_status reacquire(ctl_live *lm, int slot, int min_alive);

/* The alive points' positions on frame t (none when t < 0), at most max,
 * into u, v; returns how many. */
static int alive_at(const trackset *ts, int t, float *u, float *v, int max)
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
static void place_tip(ctl_live *lm, int slot, const double *pred)
{
    float u[N_MAX], v[N_MAX];
    const int n = alive_at(&lm->ts, lm->ts.frames - 1, u, v, N_MAX);
    mv_image_u16 dv = depth_view(lm, slot);
    if (pred)
        ctl_tip_place_gated(&lm->tip, &dv, u, v, n, lm->S_points, pred, lm->gate_px, lm->S);
    else
        ctl_tip_place(&lm->tip, &dv, u, v, n, lm->S_points, lm->S);
}

/* The rigid hold's anchor: the alive points and S* now. */
static void anchor_hold(ctl_live *lm)
{
    const trackset *ts = &lm->ts;
    const int t = ts->frames - 1;
    for (int i = 0; i < ts->n; i++) {
        lm->hold_use[i] = t >= 0 && ts->alive[i];
        lm->hold_u[i] = lm->hold_use[i] ? trackset_u(ts, i)[t] : 0.0f;
        lm->hold_v[i] = lm->hold_use[i] ? trackset_v(ts, i)[t] : 0.0f;
    }
    lm->hold_n = ts->n;
    memcpy(lm->hold_S, lm->S, sizeof lm->hold_S);
    lm->hold_stale = 0;
}

/* With the rigid hold: the tip's offset in use set so that S* is the
 * anchor's S* carried by the similarity from the anchor's points (those
 * still tracked, RIGID_HOLD_MIN at least) to where they are now; the depth
 * offset is kept. With fewer (or the set renumbered) the anchor is taken
 * again where S* is: it does not jump. */
#define RIGID_HOLD_MIN 3
/* A fit that moves the offset by more than RIGID_HOLD_STEP_FRAC of the
 * offset's length or of the points' spread (whichever is longer) in one
 * frame, or scales by more than RIGID_HOLD_MAX_SCALE, is not a turn of the
 * part (a drawing's steps turn it by well under a degree a frame) but
 * points sliding or a few points close together (real/default C following,
 * tuning seed 2: four points a few px apart, S* 45 px off in a few frames):
 * the offset stays. Both bounds are fractions of lengths the image
 * measures, not pixels. Before the fit is used, points whose residual is
 * past RIGID_HOLD_OUTLIER times the median are left out, and a fit whose
 * residual rms is past RIGID_HOLD_MAX_RESID of the points' spread is not
 * used at all (traced on real/default, tuning seeds 1-10: on seed 1, where
 * the rigid hold helps, it stays at 0.004-0.074 while the wrist turns
 * 10 deg; on seeds 2, 4, 6 and 8 it is 0.1-0.6 for most of the drawing,
 * the points not moving as one body). */
#define RIGID_HOLD_STEP_FRAC 0.05
#define RIGID_HOLD_MAX_SCALE 0.2
#define RIGID_HOLD_MAX_GAIN 5.0
#define RIGID_HOLD_OUTLIER 3.0
#define RIGID_HOLD_MAX_RESID 0.05
static void carry_held_tip(ctl_live *lm)
{
    const trackset *ts = &lm->ts;
    const int t = ts->frames - 1;
    float u1[N_MAX], v1[N_MAX];
    uint8_t use[N_MAX];
    int k = 0;
    for (int i = 0; i < ts->n; i++) {
        use[i] = !lm->hold_stale && i < lm->hold_n && lm->hold_use[i] && ts->alive[i];
        u1[i] = trackset_u(ts, i)[t];
        v1[i] = trackset_v(ts, i)[t];
        k += use[i];
    }
    double m[4];
    if (k < RIGID_HOLD_MIN || !fit_similarity(lm->hold_u, lm->hold_v, u1, v1, use, ts->n, m))
        return; /* the anchor is taken again after place_tip (ctl_live_track) */
    /* Points that slid (a residual past RIGID_HOLD_OUTLIER times the
     * median) are left out of the fit, as carry_motion leaves them out of
     * the frame's motion. */
    double res[N_MAX], rs[N_MAX];
    int nr = 0;
    for (int i = 0; i < ts->n; i++)
        if (use[i]) {
            res[i] = similarity_residual(m, lm->hold_u[i], lm->hold_v[i], u1[i], v1[i]);
            rs[nr++] = res[i];
        }
    const double lim = RIGID_HOLD_OUTLIER * mv_median_sort(rs, nr);
    int dropped = 0;
    for (int i = 0; i < ts->n; i++)
        if (use[i] && res[i] > lim && k - dropped > RIGID_HOLD_MIN) {
            use[i] = 0;
            dropped++;
        }
    if (dropped) {
        k -= dropped;
        fit_similarity(lm->hold_u, lm->hold_v, u1, v1, use, ts->n, m);
    }
    double e2 = 0;
    for (int i = 0; i < ts->n; i++)
        if (use[i]) {
            const double r = similarity_residual(m, lm->hold_u[i], lm->hold_v[i], u1[i], v1[i]);
            e2 += r * r / k;
        }
    /* The turn is seen at the points' spread and used at the tip's distance:
     * past RIGID_HOLD_MAX_GAIN times the spread, the fit's noise would move
     * S* more than the turn does, and the offset is held as in the image. */
    double cu = 0, cv = 0, cu1 = 0, cv1 = 0, r2 = 0;
    for (int i = 0; i < ts->n; i++)
        if (use[i]) {
            cu += lm->hold_u[i] / k;
            cv += lm->hold_v[i] / k;
            cu1 += u1[i] / k;
            cv1 += v1[i] / k;
        }
    for (int i = 0; i < ts->n; i++)
        if (use[i])
            r2 += ((lm->hold_u[i] - cu) * (lm->hold_u[i] - cu) + (lm->hold_v[i] - cv) * (lm->hold_v[i] - cv)) / k;
    const double spread = sqrt(r2), scale = hypot(m[0], m[1]);
    if (hypot(lm->hold_S[0] - cu, lm->hold_S[1] - cv) > RIGID_HOLD_MAX_GAIN * spread)
        return;
    /* Points that do not move as one rigid body (the fit's residual rms
     * past RIGID_HOLD_MAX_RESID of their spread: points on two links, or
     * sliding on the dark arm) do not say how the part turned: the offset
     * stays as in the image, and the anchor is kept. */
    if (sqrt(e2) > RIGID_HOLD_MAX_RESID * spread)
        return;
    const double c = m[0], sn = m[1];
    const double du = lm->hold_S[0] - cu, dv = lm->hold_S[1] - cv;
    const double su = cu1 + c * du - sn * dv;
    const double sv = cv1 + sn * du + c * dv;
    const double ou = su - lm->S_points[0], ov = sv - lm->S_points[1];
    const double len = hypot(lm->tip.offset[0], lm->tip.offset[1]);
    if (hypot(ou - lm->tip.offset[0], ov - lm->tip.offset[1]) > RIGID_HOLD_STEP_FRAC * fmax(len, spread) ||
        fabs(scale - 1.0) > RIGID_HOLD_MAX_SCALE) {
        lm->hold_stale = 1; /* the offset stays; the anchor is taken again where S* is */
        return;
    }
    lm->tip.offset[0] = ou;
    lm->tip.offset[1] = ov;
}

/* CTL_LIVE_HOLD_BODY. The live points' motion since the anchor (pen down)
 * as one rigid motion of the part in the image: a turn and a shift, at the
 * scale the points' depth gives (z then / z now: a part that comes closer
 * looks larger by that ratio, so the scale is measured, not fitted; a
 * fitted scale drifted to 0.90-0.93 on tuning seed 2 with points sliding).
 * Measured on real/default (tuning seeds 2 and 6, each live point against
 * the true surface point it started on): points slide 5-30 px on the dark
 * arm during a drawing, slowly (under the frame-to-frame test's
 * RIGID_MIN_PX a frame), and the mean carries that slide into S*; the hand
 * turns by about 10 deg, which moves the tip 5-7 px against the points'
 * mean. So the fit from the anchor is robust: a point farther from it than
 * RIGID_K times the median residual and RIGID_MIN_PX (carry_motion's test,
 * on the whole way since the anchor rather than one frame pair) has slid
 * and is left out of the fit (not out of the set: dropping them left too
 * few points on tuning seeds 4 and 6, and self-recognition ran again in the
 * middle of the drawing); S* is the anchor's S* carried by the fit of the
 * rest. A point that joins (re-acquisition) is placed on the anchor frame
 * by the inverse of the fit it joins under. With fewer than BODY_MIN points
 * the offset stays as in the image and the anchor is taken again once
 * there are. */
#define BODY_MIN 3

static void body_anchor(ctl_live *lm)
{
    const trackset *ts = &lm->ts;
    const int t = ts->frames - 1;
    int k = 0;
    for (int i = 0; i < ts->n; i++) {
        lm->body_has[i] = t >= 0 && ts->alive[i];
        lm->body_ru[i] = lm->body_has[i] ? trackset_u(ts, i)[t] : 0.0f;
        lm->body_rv[i] = lm->body_has[i] ? trackset_v(ts, i)[t] : 0.0f;
        k += lm->body_has[i];
    }
    for (int i = ts->n; i < N_MAX; i++)
        lm->body_has[i] = 0;
    memcpy(lm->body_S, lm->S, sizeof lm->body_S);
    lm->body_z = lm->S_points[2];
    lm->body_m[0] = 1, lm->body_m[1] = lm->body_m[2] = lm->body_m[3] = 0;
    lm->body_on = k >= BODY_MIN;
}

/* The turn and shift (m = c, s, tu, tv with c^2 + s^2 = scale^2) carrying
 * the used points' anchor places onto their places now at the given scale.
 * 0 with fewer than 2. */
static int fit_turn(const float *u0, const float *v0, const float *u1, const float *v1, const uint8_t *use, int n,
                    double scale, double m[4])
{
    double su0 = 0, sv0 = 0, su1 = 0, sv1 = 0;
    int k = 0;
    for (int i = 0; i < n; i++)
        if (use[i]) {
            su0 += u0[i], sv0 += v0[i], su1 += u1[i], sv1 += v1[i];
            k++;
        }
    if (k < 2)
        return 0;
    su0 /= k, sv0 /= k, su1 /= k, sv1 /= k;
    double sa = 0, sb = 0;
    for (int i = 0; i < n; i++)
        if (use[i]) {
            const double x = u0[i] - su0, y = v0[i] - sv0, X = u1[i] - su1, Y = v1[i] - sv1;
            sa += x * X + y * Y;
            sb += x * Y - y * X;
        }
    const double th = sa != 0 || sb != 0 ? atan2(sb, sa) : 0.0;
    m[0] = scale * cos(th);
    m[1] = scale * sin(th);
    m[2] = su1 - (m[0] * su0 - m[1] * sv0);
    m[3] = sv1 - (m[1] * su0 + m[0] * sv0);
    return 1;
}

/* A first fit that points far off do not pull (a least-squares turn of
 * points a few px apart is swung by one that jumped 15 px: tuning seed 2,
 * two of seven points jumped on one frame and S* moved 21 px): least median
 * of squares over the turns and shifts that carry a pair of the points
 * exactly (the first BODY_PAIR_POINTS used ones: every pair), the one whose
 * median residual over all of them is least. Up to half of the points may
 * be off the part's motion. */
static void body_robust(ctl_live *lm, const float *u1, const float *v1, const uint8_t *use, int n, double scale,
                        double m[4])
{
    int idx[BODY_PAIR_POINTS], k = 0;
    for (int i = 0; i < n && k < BODY_PAIR_POINTS; i++)
        if (use[i])
            idx[k++] = i;
    double best = INFINITY;
    for (int a = 0; a < k; a++)
        for (int b = a + 1; b < k; b++) {
            const int i = idx[a], j = idx[b];
            const double x = lm->body_ru[j] - lm->body_ru[i], y = lm->body_rv[j] - lm->body_rv[i];
            const double X = u1[j] - u1[i], Y = v1[j] - v1[i];
            if (!(hypot(x, y) > 0) || !(hypot(X, Y) > 0))
                continue;
            const double th = atan2(x * Y - y * X, x * X + y * Y);
            double h[4] = {scale * cos(th), scale * sin(th), 0, 0};
            const double mu = 0.5 * (lm->body_ru[i] + lm->body_ru[j]), mv = 0.5 * (lm->body_rv[i] + lm->body_rv[j]);
            h[2] = 0.5 * (u1[i] + u1[j]) - (h[0] * mu - h[1] * mv);
            h[3] = 0.5 * (v1[i] + v1[j]) - (h[1] * mu + h[0] * mv);
            int nr = 0;
            for (int q = 0; q < n; q++)
                if (use[q])
                    lm->body_tmp[nr++] = similarity_residual(h, lm->body_ru[q], lm->body_rv[q], u1[q], v1[q]);
            const double med = mv_median_sort(lm->body_tmp, nr);
            if (med < best) {
                best = med;
                memcpy(m, h, sizeof h);
            }
        }
    if (!isfinite(best))
        fit_turn(lm->body_ru, lm->body_rv, u1, v1, use, n, scale, m);
}

/* See above: after update_points, before place_tip (which keeps the
 * offset set here while held). */
static void body_step(ctl_live *lm)
{
    const trackset *ts = &lm->ts;
    const int t = ts->frames - 1;
    if (!lm->body_on)
        return;
    float u1[N_MAX], v1[N_MAX];
    uint8_t use[N_MAX];
    int k = 0;
    for (int i = 0; i < ts->n; i++) {
        use[i] = lm->body_has[i] && ts->alive[i];
        u1[i] = trackset_u(ts, i)[t];
        v1[i] = trackset_v(ts, i)[t];
        k += use[i];
    }
    if (k < BODY_MIN) {
        lm->body_on = 0; /* taken again after re-acquisition (ctl_live_track) */
        return;
    }
    const double scale = lm->body_z > 0 && lm->S_points[2] > 0 ? lm->body_z / lm->S_points[2] : 1.0;
    double m[4];
    if (k > BODY_MIN)
        body_robust(lm, u1, v1, use, ts->n, scale, m);
    else
        fit_turn(lm->body_ru, lm->body_rv, u1, v1, use, ts->n, scale, m);
    if (k > BODY_MIN) {
        double r[N_MAX], rs[N_MAX];
        int nr = 0;
        for (int i = 0; i < ts->n; i++)
            if (use[i]) {
                r[i] = similarity_residual(m, lm->body_ru[i], lm->body_rv[i], u1[i], v1[i]);
                rs[nr++] = r[i];
            }
        const double lim = fmax(RIGID_K * mv_median_sort(rs, nr), RIGID_MIN_PX);
        int left = 0;
        for (int i = 0; i < ts->n; i++)
            if (use[i] && r[i] > lim)
                use[i] = 0;
            else
                left += use[i];
        if (left < BODY_MIN)
            return; /* no body to speak of this frame: the offset stays */
        fit_turn(lm->body_ru, lm->body_rv, u1, v1, use, ts->n, scale, m); /* least squares on the rest */
    }
    if (lm->hold_mode == CTL_LIVE_HOLD_BODY_SHIFT) {
        /* the shift alone: the kept points' mean motion at the depth's scale */
        double c0u = 0, c0v = 0, c1u = 0, c1v = 0;
        int kk = 0;
        for (int i = 0; i < ts->n; i++)
            if (use[i])
                c0u += lm->body_ru[i], c0v += lm->body_rv[i], c1u += u1[i], c1v += v1[i], kk++;
        c0u /= kk, c0v /= kk, c1u /= kk, c1v /= kk;
        m[0] = scale, m[1] = 0;
        m[2] = c1u - scale * c0u;
        m[3] = c1v - scale * c0v;
    }
    const double su = m[0] * lm->body_S[0] - m[1] * lm->body_S[1] + m[2];
    const double sv = m[1] * lm->body_S[0] + m[0] * lm->body_S[1] + m[3];
    const double ou = su - lm->S_points[0], ov = sv - lm->S_points[1];
    /* The step bound of the rigid hold (RIGID_HOLD_STEP_FRAC of the longer
     * of the offset and the points' spread a frame): a drawing's step turns
     * the part by well under a degree, so a fit that moves S* farther than
     * that from where the image hold puts it has changed its mind about
     * which points are the part. The offset stays and the anchor is taken
     * again here. */
    double cu = 0, cv = 0, r2 = 0;
    int nu = 0;
    for (int i = 0; i < ts->n; i++)
        if (use[i])
            cu += u1[i], cv += v1[i], nu++;
    cu /= nu, cv /= nu;
    for (int i = 0; i < ts->n; i++)
        if (use[i])
            r2 += ((u1[i] - cu) * (u1[i] - cu) + (v1[i] - cv) * (v1[i] - cv)) / nu;
    const double len = hypot(lm->tip.offset[0], lm->tip.offset[1]);
    if (hypot(ou - lm->tip.offset[0], ov - lm->tip.offset[1]) > RIGID_HOLD_STEP_FRAC * fmax(len, sqrt(r2))) {
        lm->body_restarts++;
        lm->body_on = 0; /* taken again after place_tip (body_join) */
        return;
    }
    memcpy(lm->body_m, m, sizeof m);
    lm->tip.offset[0] = ou;
    lm->tip.offset[1] = ov;
}

/* Points alive without an anchor place (joined by re-acquisition) get the
 * last fit's inverse of where they are; with no anchor, it is taken. */
static void body_join(ctl_live *lm)
{
    const trackset *ts = &lm->ts;
    const int t = ts->frames - 1;
    if (!lm->body_on) {
        body_anchor(lm);
        return;
    }
    const double *m = lm->body_m, d = m[0] * m[0] + m[1] * m[1];
    for (int i = 0; i < ts->n; i++)
        if (ts->alive[i] && !lm->body_has[i] && d > 0) {
            const double x = trackset_u(ts, i)[t] - m[2], y = trackset_v(ts, i)[t] - m[3];
            lm->body_ru[i] = (float)((m[0] * x + m[1] * y) / d);
            lm->body_rv[i] = (float)((-m[1] * x + m[0] * y) / d);
            lm->body_has[i] = 1;
        }
}

/* 1 when the rigid hold's anchor has fewer than RIGID_HOLD_MIN points
 * still tracked (or the set was renumbered). */
static int hold_needs_anchor(const ctl_live *lm)
{
    if (lm->hold_stale)
        return 1;
    int k = 0;
    for (int i = 0; i < lm->ts.n && i < lm->hold_n; i++)
        k += lm->hold_use[i] && lm->ts.alive[i];
    return k < RIGID_HOLD_MIN;
}

mv_status ctl_live_seed(ctl_live *lm, const uint8_t *grey, const uint16_t *depth_mm, const float *u, const float *v,
                        int n, const double *tip_dir)
{
    if (!lm || !grey || !u || !v || n < 1 || n > RECOG_MAX_TOP_K)
        return MV_FAIL(MV_ERR_ARG, "need 1..%d points to seed, got %d", RECOG_MAX_TOP_K, n);
    lm->seeded = 0;
    lm->cur = 0;
    lm->body_on = 0; /* the set is numbered anew (and the seed ends any hold) */
    mv_status s = take_frame(lm, grey, depth_mm, 0);
    if (s != MV_OK)
        return s;
    mv_image_u16 dv = depth_view(lm, 0);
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
        return reacquire(lm, 0, 1);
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
    const int n = alive_at(ts, ts->frames - 1, u, v, N_MAX);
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
    mv_image_u16 dv = depth_view(lm, slot);
    trackset_clear(ts);
    mv_status s = trackset_add(ts, n, u, v, lm->width, lm->height, &dv);
    if (s == MV_OK)
        rebase_members(lm);
    lm->hold_stale = 1; /* renumbered */
    return s;
}

/* See ctl_live_track; at least min_alive points must be alive. Allocates
 * nothing. */
static mv_status reacquire(ctl_live *lm, int slot, int min_alive)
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
    mv_image_u16 dv = depth_view(lm, slot);
    if ((s = trackset_add(ts, nn, nu, nv, W, H, &dv)) != MV_OK)
        return s;
    lm->reacquired += nn;
    rebase_members(lm);
    return MV_OK;
}

/* The alive points of the current (last tracked) frame, before the next
 * track may lose them: up to RECOG_MAX_TOP_K, with their depth and grey,
 * and the tip's direction in use. */
static void hold_last(ctl_live *lm)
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
        n = alive_at(&lm->ts, 0, ur, vr, RECOG_MAX_TOP_K);
        u0 = ur;
        v0 = vr;
    }
    const int keep_set = lm->seeded && was_seeded;
    /* The reference in slot 1, the current frame in slot 0 (where
     * ctl_live_seed puts it again; the next track's frame goes to slot 1). */
    mv_status s = take_frame(lm, ref_grey, ref_depth, 1);
    if (s == MV_OK)
        s = take_frame(lm, grey, depth_mm, 0);
    if (s != MV_OK) {
        lm->seeded = lm->n_points = 0;
        return s;
    }
    const mv_image_u16 d_ref = depth_view(lm, 1), d_cur = depth_view(lm, 0);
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
        if (keep_set && (s = take_frame(lm, grey, depth_mm, lm->cur)) != MV_OK)
            lm->seeded = lm->n_points = 0;
        else if (!keep_set)
            lm->seeded = lm->n_points = 0;
        return s != MV_OK ? s : MV_ERR_STATE;
    }
    return ctl_live_seed(lm, grey, depth_mm, u, v, k, tip_dir);
}

mv_status ctl_live_track(ctl_live *lm, const uint8_t *grey, const uint16_t *depth_mm)
{
    if (!lm || !grey)
        return MV_FAIL(MV_ERR_ARG, "need a live MRCP and a frame");
    if (!lm->seeded)
        return MV_FAIL(MV_ERR_STATE, "no live MRCP: seed it from self-recognition first");
    hold_last(lm);
    const int nxt = lm->cur ^ 1;
    mv_status s = take_frame(lm, grey, depth_mm, nxt);
    if (s != MV_OK)
        return s;
    const int guess = predict_motion(lm);
    if (lm->ts.frames >= LIVE_FRAMES)
        trackset_keep_last(&lm->ts);
    mv_image_u16 dv = depth_view(lm, nxt);
    uint8_t alive0[N_MAX];
    memcpy(alive0, lm->ts.alive, (size_t)lm->ts.n);
    if ((s = trackset_advance_guess(&lm->ts, &lm->lk, &lm->pyr[lm->cur], &lm->pyr[nxt], &dv,
                                    guess ? lm->guess_du : NULL, guess ? lm->guess_dv : NULL)) != MV_OK)
        return s;
    if (lm->refind && (s = refind(lm, alive0, guess, lm->cur, nxt)) != MV_OK)
        return s;
    lm->have_expect = 0;
    lm->cur = nxt;
    drop_depth_jumps(lm);
    /* The last S* carried by the points' own motion: the tip walk's gate. */
    double m[4], pred[3], prev_S[3], prev_Sp = lm->S_points[2];
    memcpy(prev_S, lm->S, sizeof prev_S);
    int carried = carry_motion(lm, m);
    if (lm->refind && lost_most(lm, alive0))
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
        carry_held_tip(lm);
    if (body)
        body_step(lm);
    place_tip(lm, nxt, carried ? pred : NULL);
    s = lm->reacquire ? reacquire(lm, nxt, 2) : MV_OK;
    if (rigid && hold_needs_anchor(lm))
        anchor_hold(lm);
    if (body)
        body_join(lm);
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
    const int n = alive_at(&lm->ts, lm->ts.frames - 1, u, v, max);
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

void ctl_live_hold_tip(ctl_live *lm, int hold)
{
    if (!lm)
        return;
    lm->tip.held = hold != 0;
    lm->hold_mode = hold;
    if (hold == CTL_LIVE_HOLD_RIGID)
        anchor_hold(lm);
    lm->body_on = 0;
    if (hold == CTL_LIVE_HOLD_BODY || hold == CTL_LIVE_HOLD_BODY_SHIFT) {
        lm->body_restarts = 0;
        body_anchor(lm);
    }
}

void ctl_live_set_tip_gap(ctl_live *lm, int gap_px)
{
    if (lm)
        lm->tip.finder.p.gap_px = gap_px < 0 ? 0 : gap_px > TIP_MAX_GAP ? TIP_MAX_GAP : gap_px;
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
