/* The MRCP's walk from the top K to the tip of their surface
 * (recog_params.tip_extend), and the tests that judge each walk. Three
 * files share the walk: tip.c is the surface walk itself (tip_finder: the
 * region grown on the depth image from the particles, and its extreme point
 * along a direction; the live servo walks with it too); walk_rules.c holds
 * the rules for a body the camera sees badly that the walk and the top K
 * use (the gap across lost readings, the responsive centre, the motion
 * trend along a walk, the grid rule); this file drives the walk at
 * recognition: its parameters scaled to the scene (set_walk), the
 * direction from the body's centre, the walk again across holes, in
 * reverse when the motion falls along it, and with hops from surface to
 * surface, and the judging of each walk (judge_walk: leak, turned back,
 * still, falling motion) before the MRCP moves to its end
 * (recog_extend_to_tip). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "common/mv_median.h"
#include "recog/recog_internal.h"

/* Responsiveness where a walk ended: the median score of the particles of
 * both stages nearest (u, v) at frame t among those within tol_mm of its
 * depth (on its surface, not the table beside a thin tip), as a fraction of the way from the
 * coarse particles' median score (most of them lie on the static scene) to
 * the top K's median. */
#define TIP_NEAR 8
static double resp_at(const recog_result *res, int first, double u, double v, double depth_mm, double tol_mm)
{
    double best_d[TIP_NEAR], best_s[TIP_NEAR];
    int nb = 0;
    for (int stage = 0; stage < 2; stage++) {
        const recog_particle *p = stage ? res->fine : res->coarse;
        const int n = stage ? res->particles_fine : res->particles_coarse;
        for (int i = 0; i < n; i++) {
            const double du = (first ? p[i].u0_px : p[i].u_px) - u, dv = (first ? p[i].v0_px : p[i].v_px) - v;
            const double d = du * du + dv * dv, z = first ? p[i].depth0_mm : p[i].depth_mm;
            if (!(fabs(z - depth_mm) <= tol_mm))
                continue;
            if (nb == TIP_NEAR && d >= best_d[nb - 1])
                continue;
            int k = nb < TIP_NEAR ? nb++ : nb - 1;
            for (; k > 0 && best_d[k - 1] > d; k--) {
                best_d[k] = best_d[k - 1];
                best_s[k] = best_s[k - 1];
            }
            best_d[k] = d;
            best_s[k] = p[i].score;
        }
    }
    if (nb == 0 || res->particles_coarse < 1 || res->top_n < 1)
        return 0;
    double top[RECOG_MAX_TOP_K];
    for (int i = 0; i < res->top_n; i++)
        top[i] = res->top[i].score;
    const double s_top = mv_median_sort(top, res->top_n);
    /* The coarse particles are in score order: the median is the middle one. */
    const double s_bg = res->coarse[res->particles_coarse / 2].score;
    const double s_near = mv_median_sort(best_s, nb);
    return s_top > s_bg ? (s_near - s_bg) / (s_top - s_bg) : 0;
}

/* How often the surface at (u, v) of frame t is elsewhere in the other
 * frames: the fraction of (pixel, frame) pairs over its 3 x 3 neighbourhood
 * whose depth differs from frame t's by more than change_mm. A part the
 * actions move leaves its pixels; the static scene and the body near the
 * base stay. A pixel without a reading in frame k counts as left, or with
 * holes_unknown (a walk across a dark body's lost readings, where about
 * half the pixels of the static base have none in any frame) is not
 * counted. */
static double moving_frac(const recog *r, int t, double u, double v, double change_mm, int holes_unknown)
{
    const int frames = frame_store_count(&r->frames), x0 = (int)lround(u), y0 = (int)lround(v);
    mv_image_u16 dt = frame_store_depth(&r->frames, t);
    int n = 0, moved = 0;
    for (int k = 0; k < frames; k++) {
        if (k == t)
            continue;
        /* Frame k pixel by pixel: a view would decode it for every point. */
        for (int y = y0 - 1; y <= y0 + 1; y++)
            for (int x = x0 - 1; x <= x0 + 1; x++) {
                if (x < 0 || y < 0 || x >= dt.width || y >= dt.height)
                    continue;
                const int a = dt.data[(size_t)y * dt.stride + x], b = frame_store_depth_at(&r->frames, k, x, y);
                if (a == 0 || (b == 0 && holes_unknown))
                    continue;
                n++;
                moved += b == 0 || abs(a - b) > change_mm;
            }
    }
    return n ? (double)moved / n : 0;
}

/* The tests of a walk from the top K (u[], v[], mean mrcp[]) that ended at
 * tip[] (info), walked along dir (length dl) from the body's centre (ru,
 * rv): RECOG_TIP_* reasons not to trust it (0: trusted); sets *resp, *gain,
 * dir_out[] and r's tip_move and top_move. holes_unknown: moving_frac's. */
static int judge_walk(recog *r, const recog_result *res, int t, const float *u, const float *v, const double mrcp[3],
                      const double tip[3], const tip_info *info, double ru, double rv, const double dir[2], double dl,
                      int holes_unknown, double dir_out[2], double *resp, double *gain)
{
    const int first = t == 0;
    r->tip_trend = 0;
    *resp = resp_at(res, first, tip[0], tip[1], tip[2], 2.0 * r->walk.seed_tol_mm);
    *gain = (hypot(tip[0] - ru, tip[1] - rv) - dl) / dl;
    /* How often the tip's pixels and the particles' own are left by their
     * surface over the exploration (moving_frac), with the noise-scaled
     * notion of another surface (set_walk). */
    const double change_mm = r->walk_change_mm;
    double mean_move = 0;
    for (int i = 0; i < res->top_n; i++)
        mean_move += moving_frac(r, t, u[i], v[i], change_mm, holes_unknown);
    mean_move /= res->top_n;
    const double tip_move = moving_frac(r, t, tip[0], tip[1], change_mm, holes_unknown);
    r->tip_move = tip_move;
    r->top_move = mean_move;
    /* The servo's direction: towards where the tip was found, or the
     * body's when the tip is the mean itself. */
    double moved = hypot(tip[0] - mrcp[0], tip[1] - mrcp[1]);
    dir_out[0] = moved > 1.0 ? (tip[0] - mrcp[0]) / moved : dir[0] / dl;
    dir_out[1] = moved > 1.0 ? (tip[1] - mrcp[1]) / moved : dir[1] / dl;
    int why = 0;
    /* Leaked: still filling its disc at the smallest radius, or longer
     * than any part of an arm (tip_max_walk motion scales). */
    if (info->leaked || (r->p.tip_max_walk > 0 && moved > r->p.tip_max_walk * r->tip_walk_scale * res->motion_px))
        why |= RECOG_TIP_LEAK;
    if (info->at_rim && !info->leaked &&
        (!r->tip_rim.seen || moved > hypot(r->tip_rim.tip[0] - mrcp[0], r->tip_rim.tip[1] - mrcp[1]))) {
        r->tip_rim.seen = 1;
        r->tip_rim.gap_px = info->gap_px;
        r->tip_rim.holes_unknown = holes_unknown;
        memcpy(r->tip_rim.tip, tip, sizeof r->tip_rim.tip);
        memcpy(r->tip_rim.dir, info->dir, sizeof r->tip_rim.dir);
        memcpy(r->tip_rim.walk_dir, dir, sizeof r->tip_rim.walk_dir);
        r->tip_rim.ru = ru;
        r->tip_rim.rv = rv;
        r->tip_rim.dl = dl;
        r->tip_rim.tip_move = tip_move;
    }
    /* Turned back: nearer the body's centre than the mean. */
    if (*gain < 0)
        why |= RECOG_TIP_BACK;
    /* Responsiveness grows along a moving part towards its end, so the end
     * leaves its pixels at least as often as the particles behind it do;
     * a walk onto the static body or scene does not. */
    /* ... unless the responsiveness map says the end moves (tip_still_keep:
     * its particles score at least halfway from the static scene's level to
     * the top K's, the trend test's level below). Where neither the end nor
     * the top K leave their pixels often the comparison says little: tuning
     * draw 27 (a pencil, resp 0.66, tip_move 0.07 against 0.10) lost a walk
     * ending 0.89 cm from the point to it (the mean: 17.97 cm). */
    if (tip_move < r->p.tip_min_move * mean_move && !(r->p.tip_still_keep > 0 && *resp >= r->p.tip_still_keep))
        why |= RECOG_TIP_STILL;
    /* Nothing moves where it ended: the particles there score near the
     * static scene's level and its surface mostly stays (tip_still_resp).
     * Not for a walk across holes (holes_unknown): on a dark body few
     * particles last and lost readings are not counted as motion, so both
     * measures are low wherever it ends (real cell, tuning seeds: amputated
     * 6 and handheld 2 lost their walks across holes, 1.31 -> 2.79 and
     * 0.81 -> 6.16 cm). */
    if (r->p.tip_still_resp > 0 && !holes_unknown && *resp < r->p.tip_still_resp && tip_move < r->p.tip_still_move)
        why |= RECOG_TIP_STILL;
    /* Turned back along the part: its points move more the farther they
     * are from its joints, so along a walk towards its end the responsive
     * particles' motion grows. A body's centre pulled aside by particles
     * on the static scene or another link can send the walk back along
     * the hand while still farther from that centre (tuning draws 1-60:
     * 8 walks over 2 cm worse than the mean, 5 of them with a correlation
     * below -2 / sqrt(n); none of the 25 walks over 2 cm better). */
    if (r->p.tip_trend_sigmas > 0 && res->particles_coarse > 0 && res->top_n > 0) {
        const double s_bg = res->coarse[res->particles_coarse / 2].score, s_top = res->top[0].score;
        int n = 0;
        const double c = recog_motion_trend(res->coarse, res->particles_coarse, res->fine, res->particles_fine,
                                            first, mrcp, tip, r->walk.radius_px, s_bg + 0.5 * (s_top - s_bg), &n);
        r->tip_trend = c;
        if (n >= 3 && c < -r->p.tip_trend_sigmas / sqrt((double)n))
            why |= RECOG_TIP_FALLS;
    }
    return why;
}

/* The body's centre a walk's direction starts from: the mean of the best
 * tip_ref coarse particles at frame 0 (first) or the last frame (needs at
 * least one). */
static void body_centre(const recog *r, const recog_result *res, int first, double *ru, double *rv)
{
    const int nref = res->particles_coarse < r->p.tip_ref ? res->particles_coarse : r->p.tip_ref;
    double su = 0, sv = 0;
    for (int i = 0; i < nref; i++) {
        su += first ? res->coarse[i].u0_px : res->coarse[i].u_px;
        sv += first ? res->coarse[i].v0_px : res->coarse[i].v_px;
    }
    *ru = nref > 0 ? su / nref : 0;
    *rv = nref > 0 ? sv / nref : 0;
}

/* tip_extend at frame t (0 or the last): from the top-K particles' mean
 * along the direction from the best coarse particles' mean to it. Returns
 * RECOG_TIP_* reasons why the walk is not to be trusted (0: tip[] and
 * dir_out[] are set); mrcp[] is the mean. */
static int walk_to_tip_once(recog *r, const recog_result *res, int t, const double mrcp[3], double tip[3],
                            double dir_out[2], tip_info *info, double *resp, double *gain)
{
    memset(info, 0, sizeof *info);
    *resp = 0;
    *gain = 0;
    mv_image_u16 d = frame_store_depth(&r->frames, t);
    const int first = t == 0, nref = res->particles_coarse < r->p.tip_ref ? res->particles_coarse : r->p.tip_ref;
    if (!d.data || res->top_n < 1 || nref < 1)
        return RECOG_TIP_NO_WALK;
    double ru, rv;
    body_centre(r, res, first, &ru, &rv);
    float u[RECOG_MAX_TOP_K], v[RECOG_MAX_TOP_K];
    for (int i = 0; i < res->top_n; i++) {
        u[i] = first ? res->top[i].u0_px : res->top[i].u_px;
        v[i] = first ? res->top[i].v0_px : res->top[i].v_px;
    }
    const double dir[2] = {mrcp[0] - ru, mrcp[1] - rv};
    const double dl = hypot(dir[0], dir[1]);
    const int walked = dl >= 2.0 && tip_find_info(&r->tip, &d, u, v, res->top_n, dir, &r->walk, tip, info) == MV_OK;
    /* Where the walk stopped among holes (a dark end's lost readings, or
     * none at the particles), it is walked again across them
     * (recog_hole_gap_px). Across the holes it can run the length of the
     * dark links, so its direction then matters far more than on the few
     * pixels it reached: on such a body few particles last the
     * exploration, and most of the best tip_ref are the static scene's
     * (real cell, tuning seeds 1-5 of no-tool, marker and amputated: 30 of
     * the best 60 on the table, 15 on the clutter), which turn the
     * direction from the body's centre 21-132 degrees (median 65) off the
     * one from the top K to the true end. The centre is then
     * recog_responsive_centre's (weights in nats over the static scene's
     * level: no length): 2-54 degrees off (median 18) on the same 15 runs,
     * and 112 and 156 on two whose top K are off the end. The walk across
     * holes is kept when it ends more than the tip band beyond where the
     * plain walk ended (it crossed something) and passes the tests
     * (judge_walk, with lost readings not counted as motion: half the
     * static base's pixels have none); else the plain walk is judged as
     * before. */
    tip_params wg = r->walk;
    wg.gap_px = walked ? recog_hole_gap_px(&d, tip[0], tip[1]) : recog_hole_gap_px(&d, mrcp[0], mrcp[1]);
    const int kept = res->particles_coarse - r->bg_rejected[0];
    double c[2];
    if (wg.gap_px > 0 && kept > 0 && recog_responsive_centre(res->coarse, res->particles_coarse, kept, first, c)) {
        double tg[3], dg[2] = {mrcp[0] - c[0], mrcp[1] - c[1]}, rg, gg, og[2];
        tip_info ig;
        const double dlg = hypot(dg[0], dg[1]);
        if (dlg >= 2.0 && tip_find_info(&r->tip, &d, u, v, res->top_n, dg, &wg, tg, &ig) == MV_OK &&
            (!walked || hypot(tg[0] - tip[0], tg[1] - tip[1]) > r->walk.band_px) &&
            judge_walk(r, res, t, u, v, mrcp, tg, &ig, c[0], c[1], dg, dlg, 1, og, &rg, &gg) == 0) {
            memcpy(tip, tg, sizeof tg);
            memcpy(dir_out, og, sizeof og);
            *info = ig;
            *resp = rg;
            *gain = gg;
            return 0;
        }
    }
    if (!walked) {
        memset(info, 0, sizeof *info);
        return RECOG_TIP_NO_WALK;
    }
    const int why = judge_walk(r, res, t, u, v, mrcp, tip, info, ru, rv, dir, dl, 0, dir_out, resp, gain);
    if (!(why & RECOG_TIP_FALLS) || r->walk.far_turn) /* far_turn: walk_to_tip */
        return why;
    /* The motion falls along the walk: the part's end is the other way,
     * and the body's centre that set the direction is off (it drew the
     * walk back along the part). The surface is walked again in the
     * opposite direction and kept when it passes the other tests but
     * "turned back", which measures against that same centre. */
    double tr[3], rd[2] = {-dir[0], -dir[1]}, orr[2], rr, gr;
    const double kept_move[3] = {r->tip_move, r->top_move, r->tip_trend};
    tip_info ir;
    if (tip_find_info(&r->tip, &d, u, v, res->top_n, rd, &r->walk, tr, &ir) == MV_OK &&
        (judge_walk(r, res, t, u, v, mrcp, tr, &ir, ru, rv, rd, dl, 0, orr, &rr, &gr) & ~RECOG_TIP_BACK) == 0) {
        memcpy(tip, tr, sizeof tr);
        memcpy(dir_out, orr, sizeof orr);
        *info = ir;
        *resp = rr;
        *gain = gr;
        return 0;
    }
    r->tip_move = kept_move[0]; /* the forward walk's, which is the one rejected */
    r->top_move = kept_move[1];
    r->tip_trend = kept_move[2];
    return why;
}

/* A second walk (hopped or turned) tried after the first: its outputs. */
typedef struct {
    double tip[3], dir[2], resp, gain;
    tip_info info;
} walk_try;

/* The second walk's outputs replace the first's when `better` (returns 0,
 * trusted); otherwise the first walk's motion measures, which the second
 * overwrote, are put back (`kept`) and its reasons `why` returned. */
static int take_better(recog *r, int better, const walk_try *w, const double kept[3], int why, double tip[3],
                       double dir_out[2], tip_info *info, double *resp, double *gain)
{
    if (better) {
        memcpy(tip, w->tip, sizeof w->tip);
        memcpy(dir_out, w->dir, sizeof w->dir);
        *info = w->info;
        *resp = w->resp;
        *gain = w->gain;
        return 0;
    }
    r->tip_move = kept[0];
    r->top_move = kept[1];
    r->tip_trend = kept[2];
    return why;
}

/* walk_to_tip_once, and with tip_hop_frac again allowing hops from one
 * surface to the next (tip_params.hop_frac). On a held tool the top K sit
 * on the hand, and the hand's surface ends in a depth step of 2-4 cm to its
 * fingers and from them to the tool (tuning draws 15 and 27, pencils: hand
 * 510-535 mm, fingers 560-590, the pencil 585-656 running on from them; the
 * table 270-1000 mm behind), where the plain walk stops: the MRCP was the
 * hand, 15-17 cm off. The hopped walk is kept when it passes the same tests
 * and ends more than the tip band farther from the top K's mean than the
 * plain walk (or the plain walk failed them): a hop that leaks onto the
 * table, turns back or ends where nothing moves changes nothing. */
static int walk_to_tip_hops(recog *r, const recog_result *res, int t, const double mrcp[3], double tip[3],
                            double dir_out[2], tip_info *info, double *resp, double *gain)
{
    const int why = walk_to_tip_once(r, res, t, mrcp, tip, dir_out, info, resp, gain);
    if (!(r->p.tip_hop_frac > 0) || r->p.tip_hops < 1)
        return why;
    const double kept[3] = {r->tip_move, r->top_move, r->tip_trend};
    walk_try h;
    r->walk.hop_frac = r->p.tip_hop_frac;
    r->walk.hops = r->p.tip_hops;
    /* tip_hop_static: a hop may also land on what is not the static scene
     * and lies nearer the hand than the scene behind it (tuning draw 69, a
     * wrench 96 mm behind the hand against a 62 mm bound, the table 165 mm
     * behind the wrench: 14.63 -> 1.27 cm). Only this walk: the servo's live
     * walk and the plain walks see no background. */
    if (r->p.tip_hop_static && r->bg_active)
        tip_set_background(&r->tip, r->bg.far_mm, r->bg.width, r->bg.height, r->bg_tol_mm);
    const int whyh = walk_to_tip_once(r, res, t, mrcp, h.tip, h.dir, &h.info, &h.resp, &h.gain);
    tip_set_background(&r->tip, NULL, 0, 0, 0);
    r->walk.hop_frac = 0;
    r->walk.hops = 0;
    const int better = whyh == 0 && h.info.hopped > 0 &&
                       (why != 0 || hypot(h.tip[0] - mrcp[0], h.tip[1] - mrcp[1]) >
                                        hypot(tip[0] - mrcp[0], tip[1] - mrcp[1]) + r->walk.band_px);
    return take_better(r, better, &h, kept, why, tip, dir_out, info, resp, gain);
}

/* walk_to_tip_hops, and again with the extreme taken towards the region's
 * farthest pixel through it (tip_params.far_turn, tip_far_turn). The
 * direction from the body's centre to the top K is the hand's, and a tool
 * held in it leaves at an angle: on tuning draws 10 (a pencil) and 19 (a
 * wrench) the walk's region held the hand and the tool, but its extreme
 * along that direction was the hand's side, 14.6 and 19.3 cm from the
 * point. The turned walk is kept when it passes the same tests and ends
 * farther from the body's centre (body_centre: the plain walk's, for both
 * walks, which may have been judged against the responsive centre across
 * holes) than the other by more than the tip band. Farther from the top
 * K's mean instead, as a hop is judged, lost tuning draw 27 (0.89 -> 14.35
 * cm: a turned walk back along the pencil's hand) and 6, 97, 98 (0.7-1.2
 * -> 1.9-2.1 cm). It must also end more than RECOG_FAR_TURN_BANDS tip
 * bands farther from the top K's mean than the plain walk: on the real
 * cell's arm without a tool (tuning seeds 2, 7, 8) the turned walks ended
 * 0.45-1.0 bands farther, on the gripper's own corner (0.17-0.91 -> 5.05-
 * 5.30 cm without this), and on held tools 6.6-7.6 bands farther (real
 * pencil seeds 3 and 4, draw 10). It is tried only after a trusted walk (a rejected one keeps the
 * mean: after a rejected walk it changed none of the nine tuning draws
 * whose walk missed the held tool), and never reversed when its motion falls (it
 * chose its own direction; reversed, it gave tuning draw 61 a walk along
 * the wrong link, 1.14 -> 2.22 cm). */
#define RECOG_FAR_TURN_BANDS 2.0
static int walk_to_tip(recog *r, const recog_result *res, int t, const double mrcp[3], double tip[3],
                       double dir_out[2], tip_info *info, double *resp, double *gain)
{
    const int why = walk_to_tip_hops(r, res, t, mrcp, tip, dir_out, info, resp, gain);
    if (!r->p.tip_far_turn || why != 0)
        return why;
    const double kept[3] = {r->tip_move, r->top_move, r->tip_trend};
    walk_try f;
    r->walk.far_turn = 1;
    const int whyf = walk_to_tip_hops(r, res, t, mrcp, f.tip, f.dir, &f.info, &f.resp, &f.gain);
    r->walk.far_turn = 0;
    double ru, rv;
    body_centre(r, res, t == 0, &ru, &rv);
    const int better = whyf == 0 && hypot(f.tip[0] - ru, f.tip[1] - rv) > hypot(tip[0] - ru, tip[1] - rv) + r->walk.band_px &&
                       hypot(f.tip[0] - mrcp[0], f.tip[1] - mrcp[1]) >
                           hypot(tip[0] - mrcp[0], tip[1] - mrcp[1]) + RECOG_FAR_TURN_BANDS * r->walk.band_px;
    return take_better(r, better, &f, kept, why, tip, dir_out, info, resp, gain);
}

int recog_rim_end_unseen(const tip_info *walk, const tip_info *walk_on)
{
    return walk->at_rim && !walk->leaked && walk_on->at_rim && !walk_on->leaked;
}

/* walk_to_tip, and on past its disc's rim (tip_rim_grow). The disc (160
 * px at the reference motion scale: 22.9 scales) and the longest walk
 * (tip_max_walk, 22 scales) are nearly one length, so a walk whose surface
 * runs on past the rim is rejected as too long, or kept partway along the
 * part: on the real pencil (tuning seeds 2, 8, 9: the top K on the wrist,
 * the pencil's point 1.3-1.5 radii from their mean) the walks across holes
 * ran to the rim (tip_info.at_rim) and were rejected as too long by 1-2 px
 * (8, 9: the mean kept, 13.10 cm; another walk, 10.35 cm) or kept there
 * (2, 8.14 cm). The farthest walk that ended on its rim (judge_walk keeps
 * it, with its gap, direction and centre) is walked on from its end: the
 * same walk seeded at that end alone, in a disc of the same radius around
 * it, along the direction its extreme was taken. It is judged as that walk
 * (its centre, its holes) with the longest walk twice as long (the two
 * discs end to end) and kept when it passes every test, its own extreme is
 * off its rim (it saw the part's end), and it ends more than the tip band
 * farther from the top K's mean than the walk kept so far (or that one
 * failed). A larger disc around the mean instead leaked on seeds 2 and 9
 * (the table, 130-260 px from the mean) and was halved back. Past the
 * longest walk only the responsiveness map vouches for the part: the
 * walked-on end's particles must score at least RECOG_RIM_RESP of the way
 * from the static scene's level to the top K's (tip_still_keep's level,
 * the end moves). Without it tuning draw 63 (no tool, 1280x720, a walk
 * that had run over the wall to its rim) walked on to the image's edge,
 * where the particles score -0.03 (7.67 -> 165.16 cm); the pencil's
 * walked-on ends score 0.76-1.39. No new length: the disc and the band,
 * already scaled. */
#define RECOG_RIM_RESP 0.5
static int walk_to_tip_rim(recog *r, const recog_result *res, int t, const double mrcp[3], double tip[3],
                           double dir_out[2], tip_info *info, double *resp, double *gain)
{
    r->tip_rim.seen = 0;
    r->tip_walk_scale = 1;
    const int why = walk_to_tip(r, res, t, mrcp, tip, dir_out, info, resp, gain);
    if (!r->p.tip_rim_grow || !r->tip_rim.seen)
        return why;
    const double kept[3] = {r->tip_move, r->top_move, r->tip_trend};
    /* The walk kept is the one walked on (judging the walk-on below may record it instead). */
    const int same = why == 0 && info->at_rim && memcmp(r->tip_rim.tip, tip, sizeof r->tip_rim.tip) == 0;
    const int first = t == 0;
    float u[RECOG_MAX_TOP_K], v[RECOG_MAX_TOP_K];
    for (int i = 0; i < res->top_n; i++) {
        u[i] = first ? res->top[i].u0_px : res->top[i].u_px;
        v[i] = first ? res->top[i].v0_px : res->top[i].v_px;
    }
    mv_image_u16 d = frame_store_depth(&r->frames, t);
    const float su[1] = {(float)r->tip_rim.tip[0]}, sv[1] = {(float)r->tip_rim.tip[1]};
    tip_params w = r->walk;
    w.gap_px = r->tip_rim.gap_px;
    walk_try e;
    int whye = RECOG_TIP_NO_WALK;
    if (tip_find_info(&r->tip, &d, su, sv, 1, r->tip_rim.dir, &w, e.tip, &e.info) == MV_OK) {
        r->tip_walk_scale = 2;
        whye = judge_walk(r, res, t, u, v, mrcp, e.tip, &e.info, r->tip_rim.ru, r->tip_rim.rv, r->tip_rim.walk_dir,
                          r->tip_rim.dl, r->tip_rim.holes_unknown, e.dir, &e.resp, &e.gain);
        r->tip_walk_scale = 1;
    }
    const int better = whye == 0 && !e.info.at_rim && e.resp >= RECOG_RIM_RESP &&
                       (why != 0 || hypot(e.tip[0] - mrcp[0], e.tip[1] - mrcp[1]) >
                                        hypot(tip[0] - mrcp[0], tip[1] - mrcp[1]) + r->walk.band_px);
    /* The walk kept ended on its rim (its surface goes on past the disc),
     * and its walk-on, not trusted, ended on its own rim too
     * (recog_rim_end_unseen): the surface runs on past both discs, the
     * walk stopped partway along a part whose end neither walk saw, and it
     * falls back to the mean (RECOG_TIP_RIM). A walk-on that ended off its
     * rim saw an end and leaves the walk kept. Tuning draw 96 (a pencil,
     * 1280x720, the top K 21 cm before the end-effector): the walk kept on
     * its rim, 69 px from the mean in a 76 px disc, 37.29 cm off; its
     * walk-on ran to 128 px, on its rim again, where the particles score
     * 0.43 of the way to the top K's (RECOG_RIM_RESP 0.5); the mean 26.95
     * cm. Draws 24, 62 (0.68, 1.84 cm; the mean 14.38, 11.63) keep their
     * walks: their walk-ons ended off their rims. "More than the tip band
     * farther than the walk" instead of "on its rim" also sent draws 78 and
     * 89's axis walks to the directions as given (1.98 -> 1.98, 2.89 ->
     * 2.70 cm), 89's by 0.5 px over the band, where the mean is a 19.33 cm
     * miss. No length at all: the rims are the walks' own discs. */
    if (!better && same && whye != RECOG_TIP_NO_WALK && recog_rim_end_unseen(info, &e.info)) {
        take_better(r, 0, &e, kept, why, tip, dir_out, info, resp, gain);
        return RECOG_TIP_RIM;
    }
    return take_better(r, better, &e, kept, why, tip, dir_out, info, resp, gain);
}

/* walk_to_tip_rim with the extreme along each region's long axis
 * (tip_axis_ratio), and when that fails its tests, again along the
 * directions as given: the axis of a hand and the tool it holds is neither
 * the hand's nor the tool's, and walked on along it past its rim the walk
 * can leak (real pencil, tuning seed 7: 0.60 cm, rejected as a leak with
 * the axis alone, the mean 14.30 cm). The walk along the axis is kept
 * whenever it passes them. */
static int walk_to_tip_axis(recog *r, const recog_result *res, int t, const double mrcp[3], double tip[3],
                            double dir_out[2], tip_info *info, double *resp, double *gain)
{
    const int why = walk_to_tip_rim(r, res, t, mrcp, tip, dir_out, info, resp, gain);
    const double ratio = r->walk.axis_ratio;
    if (why == 0 || !(ratio > 0))
        return why;
    const double kept[3] = {r->tip_move, r->top_move, r->tip_trend};
    walk_try a;
    r->walk.axis_ratio = 0;
    const int whya = walk_to_tip_rim(r, res, t, mrcp, a.tip, a.dir, &a.info, &a.resp, &a.gain);
    r->walk.axis_ratio = ratio;
    return take_better(r, whya == 0, &a, kept, why, tip, dir_out, info, resp, gain);
}

/* How much the walk's depth tolerances grow with the measured depth noise:
 * its ratio to the noise they were set for, when above it; else 1. */
static double walk_noise_scale(const recog_params *p, double depth_noise_mm)
{
    return p->tip_noise_ref_mm > 0 && depth_noise_mm > p->tip_noise_ref_mm ? depth_noise_mm / p->tip_noise_ref_mm
                                                                           : 1.0;
}

/* The walk's parameters for this scene: its pixel lengths (radius, the
 * smallest radius, the band) scaled by the exploration's motion scale
 * against the cell they were set in, its depth tolerances (step, seed
 * tolerance) by the measured depth noise when it is above the noise they
 * were set for. */
tip_params recog_scene_walk(const recog_params *p, double motion_px, double depth_noise_mm, double *scale)
{
    tip_params w = p->tip;
    double k = 1.0;
    if (p->tip_motion_ref_px > 0 && motion_px > 0) {
        k = motion_px / p->tip_motion_ref_px;
        w.radius_px *= k;
        w.min_radius_px *= k;
        w.band_px *= k;
        if (w.min_radius_px < 1)
            w.min_radius_px = 1;
        if (w.radius_px < w.min_radius_px)
            w.radius_px = w.min_radius_px;
    }
    const double kn = walk_noise_scale(p, depth_noise_mm);
    w.step_mm *= kn;
    w.seed_tol_mm *= kn;
    if (scale)
        *scale = k;
    return w;
}

static void set_walk(recog *r, recog_result *out, int frames)
{
    out->depth_noise_mm = recog_depth_noise_mm(r, frames);
    tip_params w = recog_scene_walk(&r->p, out->motion_px, out->depth_noise_mm, NULL);
    /* moving_frac's notion of a moved surface: the tracker's depth gate, 20
     * mm at the reference noise (13 of its deviations), grown as the walk's
     * depth tolerances are (walk_noise_scale), with the sensor's own noise
     * (recog_sensor_noise_mm) when tip_noise_spatial, else with the frames'. The frames 0-1 difference the step is scaled by also
     * measures a shaking camera's motion (tuning draws 1-47: 1.0-12 times
     * the drawn noise, about 1 only where the shake is under 0.06 deg), and
     * the moved-surface threshold grew with it to 40-80 mm: more than a
     * thin tool's motion between frames, so a walk that reached a pencil's
     * point was judged still (draw 87: 0.43 cm rejected, the mean 13.98 cm).
     * The end's and the top K's pixels are compared under the same shake,
     * so the shake needs no allowance of its own; the sensor's noise does. */
    double change_noise_mm = out->depth_noise_mm;
    if (r->p.tip_noise_spatial) {
        mv_image_u16 d0 = frame_store_depth(&r->frames, 0);
        change_noise_mm = frames > 0 ? recog_sensor_noise_mm(&d0) : 0;
    }
    r->walk_change_mm = 20.0 * walk_noise_scale(&r->p, change_noise_mm);
    if (w.radius_px > r->tip.p.radius_px)
        w.radius_px = r->tip.p.radius_px;
    w.slope_steps = r->p.tip_slope_steps;
    w.hop_frac = 0; /* the plain walk; walk_to_tip adds the hops (tip_hop_frac) */
    w.hops = 0;
    w.far_turn = 0; /* walk_to_tip adds the turned walk (tip_far_turn) */
    w.axis_ratio = r->p.tip_axis_ratio; /* recognition's walks only: recog_scene_walk (the live walk's) keeps 0 */
    w.axis_any = r->p.tip_axis_any;
    w.face_turn = r->p.tip_face_turn; /* recognition's walks only, as axis_ratio */
    r->walk = w;
}

/* The frame-0 MRCP judged against the last frame's, which recognition's
 * tests and error are on. Every reaching goal after a reset seeds the live
 * points on frame 0 anchored on mrcp0, and frame 0's walk is a walk of its
 * own from the same top K on another image: it can end on another surface
 * or another part (tuning draws 1-50: draw 14, an amputated arm, walked 72
 * px past the top K where the last frame's walk stayed on them, 75 px from
 * the end-effector; draw 27, a pencil, stopped on the hand 115 mm in front
 * of the point the last frame's walk had hopped to; draw 5 ended 18 px from
 * it). The last frame's MRCP carried back by the top K's mean motion (their
 * mean at frame 0 plus the MRCP's offset from their mean at the last
 * frame, in u, v and depth: the same particles tracked through the
 * exploration, which ends near where it began) is a second measure of the
 * point on frame 0: on draws 1-50 it lay a median 6.0 px from the true
 * point in the image and within 25 mm in depth but on draws 18 (33) and
 * 26 (111: recognition's own MRCP 11 cm off there).
 * Frame 0's walk is kept unless it ends on another surface than the
 * carried point: their depths differ by more than walk_change_mm
 * (moving_frac's notion of a moved surface, the tracker's depth gate grown
 * with the sensor's noise); then mrcp0 is the carried point. On draws 1-50
 * that is 14 and 27 (91 and 115 mm) and 11 (23 mm, the walk 22 mm in front
 * of the point, the carried one 1 mm); the next differences are 20 mm and
 * less. A similarity fitted to the top K's two positions instead (turn and
 * scale) carried the point worse (median 7.6 px; 23-43 px off on draws 36
 * and 38, where the compact top K made the turn up). Replacing also the
 * walks that end more than 3 tip bands from the carried point in the image
 * (draws 5 and 39: 18 and 9 px off, the carried point 3.6 and 11 px) gave
 * draw 5 a better seed, 5.8 px off instead of 13, which the live walks
 * then left: five of them in a row agreed 32 px away and the servo took
 * theirs (ctl_tip walk_offset), reach 2.47 -> 5.44 cm; the image test was
 * taken out (docs/results/random-scenes.md, seventeenth session). No
 * length of its own: the walk's depth gate, already scaled. */
static void first_from_last(recog *r, recog_result *out)
{
    out->mrcp0_carried = 0;
    if (!r->p.tip_first_carry || out->mrcp_source != RECOG_MRCP_TIP)
        return;
    double c[3];
    for (int k = 0; k < 3; k++)
        c[k] = out->mean0[k] + out->mrcp[k] - out->mean[k];
    /* Without a depth at either end there is no surface to compare: the walk stays. */
    const int depth_ok = out->mrcp0[2] > 0 && out->mean0[2] > 0 && out->mean[2] > 0 && out->mrcp[2] > 0;
    if (!depth_ok || !(fabs(out->mrcp0[2] - c[2]) > r->walk_change_mm))
        return;
    memcpy(out->mrcp0, c, sizeof c);
    memcpy(out->tip_dir0, out->tip_dir, sizeof out->tip_dir0);
    out->mrcp0_carried = 1;
}

/* The MRCP at frame 0 and the last frame from the tip walks, or the mean at
 * both when the last frame's walk is not to be trusted (the MRCP the
 * result is judged by, and the one the servo carries on); frame 0 keeps
 * its mean when its own walk found nothing. */
void recog_extend_to_tip(recog *r, recog_result *out, int frames)
{
    set_walk(r, out, frames);
    double tip0[3], tip1[3], dir0[2], dir1[2], resp0, gain0;
    tip_info info0;
    int why0 = walk_to_tip_axis(r, out, 0, out->mean0, tip0, dir0, &info0, &resp0, &gain0);
    out->tip_reject = walk_to_tip_axis(r, out, frames - 1, out->mean, tip1, dir1, &out->tip_walk, &out->tip_resp,
                                  &out->tip_gain);
    out->tip_move = r->tip_move;
    out->top_move = r->top_move;
    out->tip_trend = r->tip_trend;
    if (out->tip_reject)
        return;
    if (r->p.mrcp_axis) {
        tip0[2] = info0.axis_mm;
        tip1[2] = out->tip_walk.axis_mm;
    }
    /* The part's end rather than the band's mean (tip_info.end, with the
     * outline's offset when mrcp_axis; end_front without): tuning draws
     * 1-100, on the walks that hit the region the band's mean sat a median
     * 0.95 cm short of the end-effector point along the end link, 2.6 px of
     * it in the image (the band's half), the rest in depth. */
    if (r->p.tip_end) {
        memcpy(tip0, info0.end, sizeof tip0);
        memcpy(tip1, out->tip_walk.end, sizeof tip1);
        if (!r->p.mrcp_axis) {
            tip0[2] = info0.end_front_mm;
            tip1[2] = out->tip_walk.end_front_mm;
        }
    }
    if (!(why0 & RECOG_TIP_NO_WALK)) {
        memcpy(out->mrcp0, tip0, sizeof tip0);
        memcpy(out->tip_dir0, dir0, sizeof dir0);
    }
    memcpy(out->mrcp, tip1, sizeof tip1);
    memcpy(out->tip_dir, dir1, sizeof dir1);
    out->mrcp_source = RECOG_MRCP_TIP;
    first_from_last(r, out);
}
