/* The live MRCP's second search (ctl_live_params.refind, control/ctl_live.h):
 * the points a track's search lost are searched again on the finest level
 * from other predictions of their motion (the kept points', the servo's
 * expected one, the last pair's, none) before they count as lost, and the
 * whole set is lost when most of it was (CTL_LIVE_MASS_LOSS). Called from
 * ctl_live_track (ctl_live.c). */
#include <math.h>

#include "control/ctl_live_internal.h"

/* Whether point i's reading d1 on the new frame continues d0 on its part:
 * no depth jump (ctl_live.c, drop_depth_jumps' rule), and a point that had a
 * reading still has one. */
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
        ctl_live__pair_at(ts, t, u0, v0, u1, v1);
        return ctl_live__fit_similarity(u0, v0, u1, v1, keep, ts->n, m);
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
    const mv_image_u16 d_prev = ctl_live__depth_view(lm, prev_slot), d_next = ctl_live__depth_view(lm, next_slot);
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

mv_status ctl_live__refind(ctl_live *lm, const uint8_t *alive0, int guess_used, int prev_slot, int next_slot)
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
int ctl_live__lost_most(ctl_live *lm, const uint8_t *alive0)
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
