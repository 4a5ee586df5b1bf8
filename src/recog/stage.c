/* One stage of the MRCP search (paper, "Implementation details"): seed
 * particles on frame 0, track them with pyramidal Lucas-Kanade through every
 * stored frame, keep only those that last the whole exploration, and score
 * each by its method. The coarse and fine stages differ only in their seeds. */
#include <math.h>
#include <string.h>

#include "common/mv_stop.h"
#include "recog/recog_internal.h"

static mv_status track_all(recog *r, lk_tracker *lk, trackset *ts, int frames)
{
    mv_image_u16 d0 = frame_store_depth(&r->frames, 0);
    const pyr *prev = NULL, *next = NULL;
    mv_status s = frame_store_pyr(&r->frames, 0, &prev);
    for (int t = 1; s == MV_OK && t < frames && ts->n_alive > 0; t++) {
        if (mv_stop_signal())
            return MV_ERR_INTERRUPTED; /* the arm is still: end the run now, not after the search */
        mv_image_u16 d = frame_store_depth(&r->frames, t);
        s = frame_store_pyr(&r->frames, t, &next);
        if (s == MV_OK)
            s = trackset_advance(ts, lk, prev, next, &d);
        prev = next;
    }
    (void)d0;
    return s;
}

/* Copies survivor i's history into the compact arrays. A depth of 0 means no
 * reading (out of range, or a hole): it is held at the last valid reading
 * (the first valid one before any), so a missing reading is not mistaken for
 * a jump of the particle towards the camera. */
static void gather(recog *r, const trackset *ts, int i, int j, int frames)
{
    const float *u = trackset_u(ts, i), *v = trackset_v(ts, i), *d = trackset_depth_mm(ts, i);
    float *cu = r->cu + (size_t)j * frames, *cv = r->cv + (size_t)j * frames, *cd = r->cd + (size_t)j * frames;
    memcpy(cu, u, (size_t)frames * sizeof *cu);
    memcpy(cv, v, (size_t)frames * sizeof *cv);
    float first = 0;
    for (int t = 0; t < frames && first == 0; t++)
        first = d[t] > 0 ? d[t] : 0;
    float last = first;
    for (int t = 0; t < frames; t++) {
        if (d[t] > 0)
            last = d[t];
        cd[t] = last;
    }
}

static float position_var_px2(const float *u, const float *v, int frames)
{
    double su = 0, sv = 0, suu = 0, svv = 0;
    for (int t = 0; t < frames; t++) {
        su += u[t];
        sv += v[t];
        suu += (double)u[t] * u[t];
        svv += (double)v[t] * v[t];
    }
    double mu = su / frames, mv = sv / frames;
    double var = suu / frames - mu * mu + svv / frames - mv * mv;
    return (float)(var > 0 ? var : 0);
}

double recog_motion_scale_px(recog *r, int m, int frames)
{
    for (int j = 0; j < m; j++) {
        const float *u = r->su + (size_t)j * frames, *v = r->sv + (size_t)j * frames;
        double s2 = 0;
        for (int t = 0; t + 1 < frames; t++) {
            double du = u[t + 1] - u[t], dv = v[t + 1] - v[t];
            s2 += du * du + dv * dv;
        }
        r->score[j] = frames > 1 ? sqrt(s2 / (frames - 1)) : 0;
    }
    recog_rank(r->score, m, r->order);
    int k = (int)(r->p.motion_rank * m);
    return r->score[r->order[k < m ? k : m - 1]];
}

/* Responsiveness of the m survivors into r->score: the mean over
 * noise_draws independent draws of the added noise, each draw its own seed
 * stream. The noise only lowers precision; averaging its draws lowers the
 * variance it adds to the ranking. */
static mv_status score_draws(recog *r, int m, int frames, int noise_draws)
{
    resp_tracks tr = resp_tracks_particle_major(r->su, r->sv, r->sd, m, frames);
    resp_actions ac = {r->actions, frames - 1, r->dof};
    const int draws = r->resp.p.noise_var_px2 > 0 ? noise_draws : 1;
    const uint64_t seed = r->resp.p.seed;
    mv_status s = MV_OK;
    for (int d = 0; d < draws && s == MV_OK; d++) {
        r->resp.p.seed = seed + (uint64_t)d * 0x9e3779b97f4a7c15ULL;
        s = resp_score(&r->resp, &tr, &ac, d == 0 ? r->score_acc : r->score);
        if (s == MV_OK && d > 0)
            for (int j = 0; j < m; j++)
                r->score_acc[j] += r->score[j];
    }
    r->resp.p.seed = seed;
    for (int j = 0; s == MV_OK && j < m; j++)
        r->score[j] = r->score_acc[j] / draws;
    return s;
}

/* The ranking keys of the m survivors into key[]: their scores, but the
 * particles lying on the static scene's depth in nearly all their frames
 * (recog/background.h: a shadow or texture sliding over the table) rank
 * after every other, so they are neither fine candidates, top-K particles
 * nor part of the body's centre; their scores are kept (the control points
 * are judged by score, and a body point whose pixels were never uncovered
 * looks like background here). Their raw image positions are tested
 * (r->cu, r->cv): the depth frames are not camera-compensated. Returns the
 * number demoted. */
static int background_keys(recog *r, int stage, int m, int frames, double *key)
{
    memcpy(key, r->score, (size_t)m * sizeof *key);
    const int behind = stage == 2 && r->p.fine_behind_noise > 0;
    if ((!r->bg_active && !behind) || m < 1)
        return 0;
    double low = r->score[0], high = r->score[0];
    for (int j = 1; j < m; j++) {
        low = r->score[j] < low ? r->score[j] : low;
        high = r->score[j] > high ? r->score[j] : high;
    }
    int demoted = 0;
    for (int j = 0; j < m; j++) {
        int counted = 0;
        /* A fine seed on the static scene behind its candidate (fine.c) is
         * that scene, whatever it did later: dragged along by the part
         * passing over it, it moves like the part. */
        const int seeded_behind = behind && r->fine_behind[r->survivor[j]];
        const double on = seeded_behind || !r->bg_active
                              ? 0
                              : bg_on_fraction(&r->bg, &r->frames, r->cu + (size_t)j * frames,
                                               r->cv + (size_t)j * frames, frames, r->bg_tol_mm, &counted);
        if (seeded_behind || (counted > 0 && on >= r->p.bg_reject)) {
            key[j] = r->score[j] - (high - low) - 1.0; /* below every kept one, in its own order */
            demoted++;
        }
    }
    return demoted;
}

mv_status recog_stage_run(recog *r, int stage, int n, recog_particle *out, int *n_out)
{
    *n_out = 0;
    trackset *ts = &r->ts[stage - 1];
    const int frames = frame_store_count(&r->frames), w = r->frames.width, h = r->frames.height;
    trackset_clear(ts);
    if (n == 0)
        return MV_OK;
    mv_image_u16 d0 = frame_store_depth(&r->frames, 0);
    mv_status s = trackset_add(ts, n, r->seed_u, r->seed_v, w, h, &d0);
    if (s == MV_OK)
        s = stage == 2 && r->p.fine_guess ? recog_fine_track(r, &r->lk_fine, ts, frames)
                                          : track_all(r, stage == 1 ? &r->lk : &r->lk_fine, ts, frames);
    if (s != MV_OK)
        return s;

    int m = 0;
    for (int i = 0; i < ts->n; i++)
        if (ts->alive[i] && ts->frames == frames) {
            gather(r, ts, i, m, frames);
            r->survivor[m++] = i;
        }
    if (m == 0)
        return MV_OK;

    /* What is scored: the tracks as they are, or relative to the static
     * scene's image motion, fitted to the coarse survivors (most of them on
     * the table and clutter) and reused by the fine stage; a still camera's
     * tracks are left as they are. */
    r->su = r->cu;
    r->sv = r->cv;
    r->sd = r->cd;
    if (r->p.compensate_camera && stage == 1)
        cam_motion_fit(&r->cam, r->cu, r->cv, r->cd, m, frames, w, h);
    if (r->p.compensate_camera && r->cam.active) {
        cam_motion_apply(&r->cam, r->cu, r->cv, r->cd, m, frames);
        r->su = r->cam.u;
        r->sv = r->cam.v;
        r->sd = r->cam.d;
    }

    if (r->p.method == RECOG_MAXMOTION) {
        maxmotion_score(r->su, r->sv, m, frames, r->score);
    } else {
        /* The coarse stage keeps the paper's fixed variance: the body
         * threshold is in its nats. The fine stage, which ranks the MRCP,
         * uses the motion-relative noise (recog_params.noise_rel). */
        if (stage == 1 && r->p.noise_rel > 0)
            r->motion_px = recog_motion_scale_px(r, m, frames);
        if (stage == 2 && r->p.noise_rel > 0) {
            double sd = r->p.noise_rel * r->motion_px;
            r->resp.p.noise_var_px2 = sd * sd;
        }
        s = score_draws(r, m, frames, stage == 2 ? r->p.noise_draws : 1);
        if (s != MV_OK)
            return s;
    }

    r->bg_rejected[stage - 1] = background_keys(r, stage, m, frames, r->score_acc);
    recog_rank(r->score_acc, m, r->order);
    for (int k = 0; k < m; k++) {
        int j = r->order[k];
        const float *u = r->cu + (size_t)j * frames, *v = r->cv + (size_t)j * frames,
                    *d = r->cd + (size_t)j * frames;
        out[k] = (recog_particle){
            .u0_px = u[0], .v0_px = v[0], .depth0_mm = d[0],
            .u_px = u[frames - 1], .v_px = v[frames - 1], .depth_mm = d[frames - 1],
            .score = r->score[j],
            .var_px2 = position_var_px2(r->su + (size_t)j * frames, r->sv + (size_t)j * frames, frames),
            .track = r->survivor[j],
            .stage = stage,
            .cluster = -1,
        };
    }
    *n_out = m;
    return MV_OK;
}
