/* The live MRCP's tip holds while drawing (ctl_live_hold_tip,
 * control/ctl_live.h): the rigid hold (CTL_LIVE_HOLD_RIGID: S* carried by
 * the similarity of the points from the hold's anchor, within bounds) and
 * the body holds (CTL_LIVE_HOLD_BODY, _BODY_SHIFT: one robust turn and
 * shift, or the shift alone, from pen down at the depth's scale, slid points
 * left out; the turn given up once the set was anchored again
 * BODY_TURN_MAX_RESTARTS times, and not taken while S* is within a tracker
 * window of the points). ctl_live_track (ctl_live.c) calls the carry
 * before it places the tip and the anchor's upkeep after re-acquisition;
 * the image hold (CTL_LIVE_HOLD_IMAGE) is ctl_tip's own (tip.held). */
#include <math.h>
#include <string.h>

#include "control/ctl_live_internal.h"

/* The body hold's robust first fit (body_robust) tries the pairs of the
 * first BODY_PAIR_POINTS used points (a live set holds 5-20 on the real
 * cell; this bounds the work at ~1100 pairs a frame). */
#define BODY_PAIR_POINTS 48

/* The rigid hold's anchor: the alive points and S* now. */
void ctl_live__anchor_hold(ctl_live *lm)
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
void ctl_live__carry_held_tip(ctl_live *lm)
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
    if (k < RIGID_HOLD_MIN || !ctl_live__fit_similarity(lm->hold_u, lm->hold_v, u1, v1, use, ts->n, m))
        return; /* the anchor is taken again after place_tip (ctl_live_track) */
    /* Points that slid (a residual past RIGID_HOLD_OUTLIER times the
     * median) are left out of the fit, as carry_motion leaves them out of
     * the frame's motion. */
    double res[N_MAX], rs[N_MAX];
    const double lim =
        RIGID_HOLD_OUTLIER * ctl_live__residual_median(m, lm->hold_u, lm->hold_v, u1, v1, use, ts->n, res, rs);
    int dropped = 0;
    for (int i = 0; i < ts->n; i++)
        if (use[i] && res[i] > lim && k - dropped > RIGID_HOLD_MIN) {
            use[i] = 0;
            dropped++;
        }
    if (dropped) {
        k -= dropped;
        ctl_live__fit_similarity(lm->hold_u, lm->hold_v, u1, v1, use, ts->n, m);
    }
    double e2 = 0;
    for (int i = 0; i < ts->n; i++)
        if (use[i]) {
            const double r = ctl_live__similarity_residual(m, lm->hold_u[i], lm->hold_v[i], u1[i], v1[i]);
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
/* CTL_LIVE_HOLD_BODY takes the turn from the points only until the step
 * bound (below) has taken the anchor again BODY_TURN_MAX_RESTARTS times
 * since pen down; from then on it holds the shift alone, as
 * CTL_LIVE_HOLD_BODY_SHIFT does. A set that has to be anchored again and
 * again is not moving as one body: its points slide on the dark arm and
 * are replaced, and each short anchor gives a turn of a few px of spread
 * seen 3-9 times farther away, which the step bound then freezes into the
 * offset. Traced on real/default, tuning seeds 1-10: the body hold's
 * anchors since pen down were 1-3 on seeds 1, 3, 7, 9, 10 (the points stay
 * on the hand, which turns 10-13 deg) and 16-40 on seeds 2, 4, 6, 8 (the
 * set slides and is replaced). A count, no length. Tried 1, 2 and 3 on
 * those seeds: following median 4.94, 5.01 and 4.84 px (the shift alone
 * 5.40, the turn always 5.63); docs/results/real-cell.md, eleventh
 * session. */
#define BODY_TURN_MAX_RESTARTS 3
/* Nor is the turn taken while S* is within BODY_TURN_NEAR_WINDOWS of the
 * live tracker's window side (21 px) from the kept points' centroid on the
 * anchor frame: the points are on the tip itself, a 10 deg turn moves S*
 * by under 0.2 of that distance (under 4 px) against their mean, and the
 * turn fit of a clump a few px wide cost more than it gave. Ideal cell,
 * tuning seeds 1-10 (the textured hand: points 8-10 px from S*): following
 * median 1.85 px with the shift alone, 2.49 with the turn until the third
 * start, 2.05 with half a window, 1.85 with one (every seed as the shift
 * alone); real/default (points 29-70 px from S*) 4.84 px with either. A
 * length in the tracker's own window, which the renderer's texture scale
 * set (docs/scale.md). */
#define BODY_TURN_NEAR_WINDOWS 1.0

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
    /* the held tip without the walks' correction (ctl_tip_place_held): the
     * hold carries its own tip, the correction stays on top of it */
    for (int k = 0; k < 3; k++)
        lm->body_S[k] = lm->S[k] - lm->tip.corr[k];
    lm->body_z = lm->S_points[2];
    lm->body_m[0] = 1, lm->body_m[1] = lm->body_m[2] = lm->body_m[3] = 0;
    lm->body_on = k >= BODY_MIN;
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
            const double med =
                ctl_live__residual_median(h, lm->body_ru, lm->body_rv, u1, v1, use, n, NULL, lm->body_tmp);
            if (med < best) {
                best = med;
                memcpy(m, h, sizeof h);
            }
        }
    if (!isfinite(best))
        ctl_live__fit_turn(lm->body_ru, lm->body_rv, u1, v1, use, n, scale, m);
}

/* See above: after update_points, before place_tip (which keeps the
 * offset set here while held). */
void ctl_live__body_step(ctl_live *lm)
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
        ctl_live__fit_turn(lm->body_ru, lm->body_rv, u1, v1, use, ts->n, scale, m);
    if (k > BODY_MIN) {
        double r[N_MAX], rs[N_MAX];
        const double med = ctl_live__residual_median(m, lm->body_ru, lm->body_rv, u1, v1, use, ts->n, r, rs);
        const double lim = fmax(RIGID_K * med, RIGID_MIN_PX);
        int left = 0;
        for (int i = 0; i < ts->n; i++)
            if (use[i] && r[i] > lim)
                use[i] = 0;
            else
                left += use[i];
        if (left < BODY_MIN)
            return; /* no body to speak of this frame: the offset stays */
        ctl_live__fit_turn(lm->body_ru, lm->body_rv, u1, v1, use, ts->n, scale, m); /* least squares on the rest */
    }
    double c0u = 0, c0v = 0;
    int n0 = 0;
    for (int i = 0; i < ts->n; i++)
        if (use[i])
            c0u += lm->body_ru[i], c0v += lm->body_rv[i], n0++;
    const int near = n0 > 0 && hypot(lm->body_S[0] - c0u / n0, lm->body_S[1] - c0v / n0) <=
                                   BODY_TURN_NEAR_WINDOWS * lm->lk.params.win_px;
    /* the shift alone: the kept points' mean motion at the depth's scale */
    if (lm->hold_mode == CTL_LIVE_HOLD_BODY_SHIFT || lm->body_restarts >= BODY_TURN_MAX_RESTARTS || near)
        ctl_live__fit_shift(lm->body_ru, lm->body_rv, u1, v1, use, ts->n, scale, m);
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
void ctl_live__body_join(ctl_live *lm)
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
int ctl_live__hold_needs_anchor(const ctl_live *lm)
{
    if (lm->hold_stale)
        return 1;
    int k = 0;
    for (int i = 0; i < lm->ts.n && i < lm->hold_n; i++)
        k += lm->hold_use[i] && lm->ts.alive[i];
    return k < RIGID_HOLD_MIN;
}
int ctl_live_hold_asked(const ctl_live *lm) { return lm ? lm->hold_mode : CTL_LIVE_HOLD_OFF; }

void ctl_live_hold_tip(ctl_live *lm, int hold)
{
    if (!lm)
        return;
    ctl_tip_fold_correction(&lm->tip); /* S* stays where the last hold's walks put it */
    lm->tip.held = hold != 0;
    lm->hold_mode = hold;
    if (hold == CTL_LIVE_HOLD_RIGID)
        ctl_live__anchor_hold(lm);
    lm->body_on = 0;
    if (hold == CTL_LIVE_HOLD_BODY || hold == CTL_LIVE_HOLD_BODY_SHIFT) {
        lm->body_restarts = 0;
        body_anchor(lm);
    }
}
