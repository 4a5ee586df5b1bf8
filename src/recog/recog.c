/* The recogniser: memory, the exploration record (frames and actions), and
 * the stages in order (recog_run): the coarse stage with its action
 * pairing, the fine stage, the top K and the MRCP. The parameters are in
 * recog_params.c, the top K's mean in mrcp_mean.c, its walk to the tip in
 * mrcp_tip.c. */
#include "recog/recog.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "common/mv_limits.h"
#include "recog/recog_internal.h"

#define TAKE(ptr, count)                                                                  \
    do {                                                                                  \
        (ptr) = calloc((size_t)(count) > 0 ? (size_t)(count) : 1, sizeof *(ptr));        \
        if (!(ptr))                                                                       \
            goto nomem;                                                                   \
    } while (0)

mv_status recog_init(const recog_params *p, recog **out)
{
    if (!p || !out)
        return MV_FAIL(MV_ERR_ARG, "need parameters and an output pointer");
    *out = NULL;
    mv_status s = recog_check_sizes(p);
    if (s != MV_OK)
        return s;
    recog *r = calloc(1, sizeof *r);
    if (!r)
        return MV_FAIL(MV_ERR_NOMEM, "no memory for the recogniser");
    r->p = *p;
    const int frames = p->max_steps + 1;
    r->max_fine = p->candidates * p->grid_side * p->grid_side;
    r->max_stage = p->max_corners > r->max_fine ? p->max_corners : r->max_fine;

    frame_store_params fp = frame_store_params_default();
    fp.capacity = frames;
    fp.max_width = p->max_width;
    fp.max_height = p->max_height;
    lk_params lk = p->lk;
    lk.max_level = recog_lk_levels(p);
    fp.pyr_levels = lk.max_level + 1;
    if ((s = frame_store_init(&r->frames, &fp)) != MV_OK)
        goto fail;

    corners_params cp = corners_params_default();
    cp.max_width = p->max_width;
    cp.max_height = p->max_height;
    cp.max_corners = p->max_corners;
    cp.quality_level = p->corner_quality;
    cp.min_distance_px = p->corner_min_distance_px;
    if ((s = corners_init(&r->corners, &cp)) != MV_OK)
        goto fail;
    if ((s = lk_init(&r->lk, &lk, r->max_stage)) != MV_OK)
        goto fail;
    lk_params fine_lk = lk;
    if (p->fine_win_px > 0)
        fine_lk.win_px = p->fine_win_px;
    if ((s = lk_init(&r->lk_fine, &fine_lk, r->max_fine > 0 ? r->max_fine : 1)) != MV_OK)
        goto fail;
    trackset_params tp = {.max_particles = p->max_corners, .max_frames = frames};
    if ((s = trackset_init(&r->ts[0], &tp)) != MV_OK)
        goto fail;
    tp.max_particles = r->max_fine > 0 ? r->max_fine : 1;
    if ((s = trackset_init(&r->ts[1], &tp)) != MV_OK)
        goto fail;

    size_t hist = (size_t)r->max_stage * (size_t)frames;
    TAKE(r->action_ring, (size_t)frames * p->max_dof);
    TAKE(r->actions, (size_t)p->max_steps * p->max_dof);
    TAKE(r->seed_u, r->max_stage);
    TAKE(r->seed_v, r->max_stage);
    TAKE(r->seed_score, r->max_stage);
    TAKE(r->fine_parent, r->max_fine);
    TAKE(r->fine_behind, r->max_fine);
    TAKE(r->guess_du, r->max_fine);
    TAKE(r->guess_dv, r->max_fine);
    TAKE(r->cu, hist);
    TAKE(r->cv, hist);
    TAKE(r->cd, hist);
    TAKE(r->survivor, r->max_stage);
    TAKE(r->score, r->max_stage);
    TAKE(r->score_acc, r->max_stage);
    TAKE(r->order, r->max_stage);
    TAKE(r->coarse, p->max_corners);
    TAKE(r->fine, r->max_fine);
    TAKE(r->tmp, r->max_stage);
    TAKE(r->grid_mask, (size_t)p->max_width * p->max_height);
    TAKE(r->features, (size_t)p->max_corners * 2 * RECOG_FEATURE_FRAMES);
    TAKE(r->control, p->max_corners);
    TAKE(r->labels, p->max_corners);
    if ((s = bg_init(&r->bg, p->max_width, p->max_height)) != MV_OK)
        goto fail;
    if ((s = cam_motion_init(&r->cam, r->max_stage, frames)) != MV_OK)
        goto fail;
    /* The finder's queue is sized for the longest walk the scene's scale
     * can ask for: half the larger image side (tip_motion_ref_px). */
    tip_params tc = p->tip;
    const double half_side = 0.5 * (p->max_width > p->max_height ? p->max_width : p->max_height);
    if (p->tip_motion_ref_px > 0 && tc.radius_px < half_side)
        tc.radius_px = half_side;
    if ((s = tip_init(&r->tip, &tc, p->max_width, p->max_height)) != MV_OK)
        goto fail;

    resp_params rp = p->resp;
    rp.max_steps = p->max_steps > rp.k + 1 ? p->max_steps : rp.k + 1;
    rp.max_dof = p->max_dof;
    kmeans_params kp = {.max_points = p->max_corners, .max_dims = 2 * RECOG_FEATURE_FRAMES,
                        .max_k = p->clusters > 0 ? p->clusters : 1, .max_iter = 50};
    size_t bytes = resp_arena_bytes(&rp) + kmeans_arena_bytes(&kp) + 4096;
    if ((s = mv_arena_init(&r->arena, bytes)) != MV_OK)
        goto fail;
    if ((s = resp_init(&r->resp, &rp, &r->arena)) != MV_OK)
        goto fail;
    r->p.resp = rp;
    if ((s = kmeans_init(&r->km, &kp, &r->arena)) != MV_OK)
        goto fail;
    *out = r;
    return MV_OK;
nomem:
    s = MV_FAIL(MV_ERR_NOMEM, "no memory for %d frames and %d particles", frames, r->max_stage);
fail:
    recog_destroy(r);
    return s;
}

void recog_destroy(recog *r)
{
    if (!r)
        return;
    frame_store_destroy(&r->frames);
    corners_destroy(&r->corners);
    lk_destroy(&r->lk);
    lk_destroy(&r->lk_fine);
    trackset_destroy(&r->ts[0]);
    trackset_destroy(&r->ts[1]);
    mv_arena_destroy(&r->arena);
    cam_motion_destroy(&r->cam);
    bg_destroy(&r->bg);
    tip_destroy(&r->tip);
    free(r->action_ring);
    free(r->actions);
    free(r->seed_u);
    free(r->seed_v);
    free(r->seed_score);
    free(r->fine_parent);
    free(r->fine_behind);
    free(r->guess_du);
    free(r->guess_dv);
    free(r->cu);
    free(r->cv);
    free(r->cd);
    free(r->survivor);
    free(r->score);
    free(r->score_acc);
    free(r->order);
    free(r->coarse);
    free(r->fine);
    free(r->tmp);
    free(r->grid_mask);
    free(r->features);
    free(r->control);
    free(r->labels);
    free(r);
}

const recog_params *recog_get_params(const recog *r) { return r ? &r->p : NULL; }

mv_status recog_set_params(recog *r, const recog_params *p)
{
    if (!r || !p)
        return MV_FAIL(MV_ERR_ARG, "need a recogniser and parameters");
    const recog_params *o = &r->p;
    if (p->max_width != o->max_width || p->max_height != o->max_height || p->max_steps != o->max_steps ||
        p->max_dof != o->max_dof || p->max_corners != o->max_corners || p->candidates > o->candidates ||
        p->grid_side > o->grid_side || p->clusters > r->km.p.max_k || p->resp.k != o->resp.k ||
        p->resp.fast_float != o->resp.fast_float)
        return MV_FAIL(MV_ERR_ARG, "sizes (image, steps, dof, corners, candidates, grid, clusters, KSG k) "
                                   "cannot change after init");
    mv_status s = recog_check_knobs(p);
    if (s != MV_OK)
        return s;
    recog_params np = *p;
    np.resp.max_steps = o->resp.max_steps;
    np.resp.max_dof = o->resp.max_dof;
    np.lk = o->lk;        /* the trackers were set up at init */
    np.fine_win_px = o->fine_win_px;
    np.corner_quality = o->corner_quality;
    np.corner_min_distance_px = o->corner_min_distance_px;
    np.tip = o->tip; /* the finder was sized at init */
    r->p = np;
    r->resp.p.noise_var_px2 = np.resp.noise_var_px2;
    r->resp.p.seed = np.resp.seed;
    r->resp.p.use_depth = np.resp.use_depth;
    r->resp.p.depth_px_per_mm = np.resp.depth_px_per_mm;
    return MV_OK;
}

void recog_reset(recog *r)
{
    if (!r)
        return;
    frame_store_clear(&r->frames);
    r->last_has_action = 0;
    r->dof = 0;
}

mv_status recog_add_frame(recog *r, const uint8_t *grey, const uint16_t *depth_mm, int width, int height,
                          double stamp_s)
{
    if (!r || !grey)
        return MV_FAIL(MV_ERR_ARG, "need a recogniser and a grey frame");
    if (frame_store_count(&r->frames) > 0 && !r->last_has_action)
        return MV_FAIL(MV_ERR_STATE, "frame %d added before the action of frame %d", frame_store_count(&r->frames),
                       frame_store_count(&r->frames) - 1);
    mv_status s = frame_store_push(&r->frames, grey, depth_mm, width, height, stamp_s);
    if (s == MV_OK)
        r->last_has_action = 0;
    return s;
}

mv_status recog_add_action(recog *r, const double *vel_rad_s, int dof)
{
    if (!r || !vel_rad_s)
        return MV_FAIL(MV_ERR_ARG, "need a recogniser and velocities");
    if (dof < 1 || dof > r->p.max_dof || (r->dof && dof != r->dof))
        return MV_FAIL(MV_ERR_ARG, "dof %d: need 1..%d and the same for every action (%d so far)", dof,
                       r->p.max_dof, r->dof);
    int n = frame_store_count(&r->frames);
    if (n == 0 || r->last_has_action)
        return MV_FAIL(MV_ERR_STATE, "an action needs a new frame before it (frames %d)", n);
    int slot = (r->frames.head + n - 1) % r->frames.p.capacity;
    memcpy(r->action_ring + (size_t)slot * r->p.max_dof, vel_rad_s, (size_t)dof * sizeof *vel_rad_s);
    r->dof = dof;
    r->last_has_action = 1;
    return MV_OK;
}

/* The depth noise of the static scene, mm: the RMS difference of frames 0
 * and 1 over a grid of pixels, leaving out changes above 20 mm (the moving
 * arm, edges), divided by sqrt 2 (two readings). 0 with fewer than 2
 * frames or no depth. */
double recog_depth_noise_mm(const recog *r, int frames)
{
    if (frames < 2)
        return 0;
    mv_image_u16 a = frame_store_depth(&r->frames, 0), b = frame_store_depth(&r->frames, 1);
    if (!a.data || !b.data)
        return 0;
    double s2 = 0;
    long n = 0;
    for (int y = 0; y < a.height; y += 4)
        for (int x = 0; x < a.width; x += 4) {
            const int da = a.data[(size_t)y * a.stride + x], db = b.data[(size_t)y * b.stride + x];
            if (da == 0 || db == 0 || abs(da - db) > 20)
                continue;
            s2 += (double)(da - db) * (da - db);
            n++;
        }
    return n ? sqrt(s2 / n / 2.0) : 0;
}

/* The actions in scoring order: the motion of frame pair (t, t + 1) is
 * paired with action t - lag (the first `lag` pairs with action 0: a pair
 * without its cause adds one sample of noise, not a bias). */
static void set_actions(recog *r, int steps, int lag)
{
    for (int t = 0; t < steps; t++) {
        const int a = t >= lag ? t - lag : 0;
        int slot = (r->frames.head + a) % r->frames.p.capacity;
        memcpy(r->actions + (size_t)t * r->dof, r->action_ring + (size_t)slot * r->p.max_dof,
               (size_t)r->dof * sizeof(double));
    }
}

/* The mean score of the best top_k coarse particles: how responsive the
 * most responsive points are under one pairing of motions and actions. */
static double coarse_top_score(const recog *r, int n)
{
    const int k = n < r->p.top_k ? n : r->p.top_k;
    double s = 0;
    for (int i = 0; i < k; i++)
        s += r->coarse[i].score;
    return k ? s / k : -HUGE_VAL;
}

/* The coarse stage with the actions paired to the motion they caused. When
 * a camera's delivery latency and a position servo's lag add up to a large
 * part of a step, a frame pair shows mostly the previous action's motion
 * (issue 14: in the real cell the best coarse scores are 0.1-0.2 nats with
 * the plain pairing and the body's points score like the table). With
 * max_action_lag > 0 the stage is scored for every lag 0..max_action_lag
 * and the pairing whose most responsive points are the most responsive is
 * kept: a choice by the run's own data, in its own nats, no time constant.
 * The chosen lag is scored last so the stage's state is its own. */
static mv_status coarse_with_lag(recog *r, int nc, int steps, int *n_coarse, int *lag_out)
{
    int best = 0, lags = r->p.method == RECOG_MAVRIC ? r->p.max_action_lag : 0;
    if (lags > steps - r->resp.p.k - 1)
        lags = steps - r->resp.p.k - 1 > 0 ? steps - r->resp.p.k - 1 : 0;
    mv_status s = MV_OK;
    if (lags > 0) {
        double best_score = -HUGE_VAL;
        for (int lag = lags; lag >= 0 && s == MV_OK; lag--) {
            set_actions(r, steps, lag);
            s = recog_stage_run(r, 1, nc, r->coarse, n_coarse);
            const double sc = coarse_top_score(r, *n_coarse);
            if (s == MV_OK && sc > best_score) {
                best_score = sc;
                best = lag;
            }
        }
        if (s != MV_OK || best == 0) /* lag 0 was scored last */
            goto done;
    }
    set_actions(r, steps, best);
    s = recog_stage_run(r, 1, nc, r->coarse, n_coarse);
done:
    *lag_out = best;
    return s;
}

/* The moving body at frame 0, into r->grid_mask (the fine stage clears it
 * before its own use): the pixels whose nearest reading in their 3 x 3 is
 * nearer than the static scene's depth there by more than the
 * on-background tolerance (recog/background.h), i.e. something that left
 * that pixel during the exploration stood there at frame 0. The static
 * scene, shadows and textures on it included, is outside. Returns the
 * count of such pixels. */
static int body_mask(recog *r)
{
    const int w = r->frames.width, h = r->frames.height;
    mv_image_u16 d0 = frame_store_depth(&r->frames, 0);
    if (!d0.data)
        return 0;
    int n = 0;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            int near = 0;
            for (int yy = y - 1; yy <= y + 1; yy++)
                for (int xx = x - 1; xx <= x + 1; xx++) {
                    if (xx < 0 || yy < 0 || xx >= w || yy >= h)
                        continue;
                    const int z = d0.data[(size_t)yy * d0.stride + xx];
                    if (z > 0 && (near == 0 || z < near))
                        near = z;
                }
            const int on = near ? bg_on_at(&r->bg, x, y, near, r->bg_tol_mm) : -1;
            r->grid_mask[(size_t)y * w + x] = on == 0;
            n += on == 0;
        }
    return n;
}

/* recog_params.body_corners: a second corner pass inside the moving body
 * at frame 0, its quality level relative to the body's own strongest
 * corner. The first pass's level is relative to the image's strongest: in
 * the real cell (matte black brackets beside white labels and textured
 * clutter) the arm's end keeps no corner above it (amputated tuning seed 8:
 * no coarse particle on the forearm). The second pass's corners farther
 * than the minimum distance from every first-pass corner are appended, up
 * to max_corners. No new constant: the same quality fraction and distance. */
static mv_status add_body_corners(recog *r, const mv_image_u8 *g0, int *nc)
{
    if (!r->p.body_corners || !r->bg_active || *nc >= r->p.max_corners)
        return MV_OK;
    if (body_mask(r) == 0)
        return MV_OK;
    const int w = r->frames.width, h = r->frames.height;
    mv_image_u8 mask = {w, h, w, r->grid_mask};
    int nb = 0;
    float *bu = r->seed_u + *nc, *bv = r->seed_v + *nc;
    mv_status s = corners_detect(&r->corners, g0, &mask, bu, bv, NULL, r->p.max_corners - *nc, &nb);
    if (s != MV_OK)
        return s;
    const double md2 = r->p.corner_min_distance_px * r->p.corner_min_distance_px;
    const int first = *nc;
    int m = first;
    for (int i = 0; i < nb; i++) {
        const float u = bu[i], v = bv[i];
        int clear = 1;
        for (int j = 0; j < first && clear; j++) {
            const double du = r->seed_u[j] - u, dv = r->seed_v[j] - v;
            clear = du * du + dv * dv >= md2;
        }
        if (clear) {
            r->seed_u[m] = u;
            r->seed_v[m] = v;
            m++;
        }
    }
    *nc = m;
    return MV_OK;
}

/* Half the side of a fine grid, px: how far the fine stage looks around a
 * candidate. */
static double grid_reach_px(const recog *r) { return (r->p.grid_side / 2) * r->p.grid_spacing_px; }

/* The MRCP from out->top: their mean, moved to the tip (tip_extend). */
static void mrcp_from_top(recog *r, recog_result *out, int frames)
{
    recog_mrcp_of(out->top, out->top_n, out->mean0, out->mean, r->p.mrcp_axis);
    memcpy(out->mrcp0, out->mean0, sizeof out->mrcp0);
    memcpy(out->mrcp, out->mean, sizeof out->mrcp);
    out->mrcp_source = RECOG_MRCP_MEAN;
    out->mrcp0_carried = 0;
    out->tip_reject = 0;
    out->tip_dir0[0] = out->tip_dir0[1] = out->tip_dir[0] = out->tip_dir[1] = 0.0;
    if (r->p.tip_extend)
        recog_extend_to_tip(r, out, frames);
}

mv_status recog_run(recog *r, recog_result *out)
{
    if (!r || !out)
        return MV_FAIL(MV_ERR_ARG, "need a recogniser and a result");
    memset(out, 0, sizeof *out);
    const int frames = frame_store_count(&r->frames);
    const int steps = frames - 1;
    if (frames == 0)
        return MV_FAIL(MV_ERR_STATE, "no frames: run an exploration first");
    if (r->last_has_action)
        return MV_FAIL(MV_ERR_STATE, "the last action has no frame after it (%d frames)", frames);
    /* KSG needs more samples than neighbours; Max-motion needs one step. */
    int min_steps = r->p.method == RECOG_MAVRIC ? r->resp.p.k + 1 : 1;
    if (steps < min_steps)
        return MV_FAIL(MV_ERR_STATE, "exploration too short: %d steps, %s needs at least %d", steps,
                       r->p.method == RECOG_MAVRIC ? "the responsiveness estimate" : "Max-motion", min_steps);
    set_actions(r, steps, 0);
    out->frames = frames;
    out->steps = steps;
    out->dof = r->dof;

    /* The paper's fixed noise variance, unless the coarse stage sets a
     * motion-relative one (recog_params.noise_rel). */
    r->resp.p.noise_var_px2 = r->p.resp.noise_var_px2;
    r->motion_px = 0;

    /* The static scene's depth and the tolerance of lying on it, for the
     * stages' on-background test (recog/background.h). */
    r->bg_tol_mm = 0;
    r->bg_active = 0;
    r->bg_rejected[0] = r->bg_rejected[1] = 0;
    if (r->p.bg_margin > 0) {
        const double noise = recog_depth_noise_mm(r, frames);
        bg_build(&r->bg, &r->frames);
        r->bg_active = r->bg.frames > 0;
        r->bg_tol_mm = bg_tolerance_mm(&r->bg, noise, r->p.bg_margin);
    }
    out->bg_tol_mm = r->bg_tol_mm;

    /* Coarse stage: Shi-Tomasi corners on frame 0. */
    mv_image_u8 g0 = frame_store_grey(&r->frames, 0);
    int nc = 0;
    mv_status s = corners_detect(&r->corners, &g0, NULL, r->seed_u, r->seed_v, NULL, r->p.max_corners, &nc);
    if (s != MV_OK)
        return s;
    if ((s = add_body_corners(r, &g0, &nc)) != MV_OK)
        return s;
    out->corners = nc;
    if (nc == 0)
        return MV_FAIL(MV_ERR_STATE, "no corners on the first frame: nothing with texture in view");
    int n_coarse = 0;
    if ((s = coarse_with_lag(r, nc, steps, &n_coarse, &out->action_lag)) != MV_OK)
        return s;
    out->particles_coarse = n_coarse;
    out->motion_px = r->motion_px;
    out->coarse = r->coarse;
    if (n_coarse == 0)
        return MV_FAIL(MV_ERR_STATE, "all %d particles were lost before the end of the exploration", nc);

    /* Fine stage: grids around the best candidates, on the same frames. */
    const recog_particle *last = r->coarse;
    int n_last = n_coarse;
    out->fine = r->fine;
    if (r->p.stages == 2 && r->p.candidates > 0) {
        r->seed_noise_mm = recog_depth_noise_mm(r, frames);
        int nf = recog_fine_seeds(r, r->coarse, n_coarse);
        out->fine_seeded = nf;
        int n_fine = 0;
        if ((s = recog_stage_run(r, 2, nf, r->fine, &n_fine)) != MV_OK)
            return s;
        out->particles_fine = n_fine;
        if (n_fine > 0) {
            last = r->fine;
            n_last = n_fine;
            out->top_stage = 2;
        } else {
            MV_WARN("every fine-stage particle was lost: the MRCP comes from the coarse stage");
        }
    }

    out->noise_var_px2 = r->resp.p.noise_var_px2; /* the last stage's */
    out->bg_rejected[0] = r->bg_rejected[0];
    out->bg_rejected[1] = r->bg_rejected[1];

    /* The top K are the stage's responsive particles only: when nearly
     * every fine particle around the best candidates was lost (a dark or
     * textureless part), the rest of the K would be the static scene's,
     * scoring near zero nats. With fewer than 3 left the fine stage has
     * lost the part and the coarse stage's own ranking is used (MAVRIC's
     * nats only: Max-motion's scores are path lengths). */
    const double rel = r->p.method == RECOG_MAVRIC ? r->p.top_rel : 0;
    int n_resp = recog_responsive_count(last, n_last < r->p.top_k ? n_last : r->p.top_k, rel);
    int fell_back = 0;
    if (n_resp < 3 && last == r->fine && n_coarse > 0) {
        last = r->coarse;
        n_last = n_coarse;
        n_resp = recog_responsive_count(last, n_last < r->p.top_k ? n_last : r->p.top_k, rel);
        out->top_stage = 1;
        fell_back = 1;
    }
    if (n_resp >= 1 && n_resp < n_last)
        n_last = n_resp;
    /* MRCP: the mean of the top K (paper, "Handling tracking failures"). */
    /* The grid's survivors counted are the fine particles off the static
     * scene only: those demoted as lying on it (or seeded behind their
     * candidate, fine.c) rank last, and a thin tool's grid keeps the table
     * beside it (real pencil tuning seed 4: its best grid's survivors were
     * the table's, and the top K two scattered points on the arm). */
    const int fine_kept = out->particles_fine - r->bg_rejected[1];
    /* The most responsive coarse particle's own grid was lost: on a dark,
     * nearly featureless end link (the real look's black brackets) no 2 px
     * grid point there lasts the exploration, and the fine survivors are
     * the other candidates', farther back on the arm. Or every fine grid
     * lost the part (fewer than 3 responsive fine particles, fallback_near):
     * the coarse ranking's top K over the whole arm mix the end's few
     * corners with its outline's, which read the scene behind, and with
     * other links' (real distractor arm, tuning seeds 22 and 25: the trim
     * left out the best particle, on the end, or the median depth was the
     * wall's). Either way the top K are the responsive coarse particles
     * within one grid of the best one, or (grid_far_anchor) of the
     * responsive one that moved the farthest. */
    const int grid_lost = r->p.method == RECOG_MAVRIC && last == r->fine &&
                          recog_best_grid_lost(r->fine_parent, r->fine, fine_kept, r->coarse[0].track);
    const int near_rule = grid_lost || (fell_back && r->p.fallback_near);
    const int far = near_rule && r->p.grid_far_anchor ? recog_far_anchor(r->coarse, n_coarse, rel, r->p.grid_far_ratio,
                                                                          r->bg_active ? &r->bg : NULL, r->bg_tol_mm)
                                                      : 0;
    /* The grid rule's far anchor is its second choice when there is a walk
     * to judge the first by: the top K near the best particle first, and
     * the far anchor's only when the walk from those was rejected and the
     * walk from the far anchor's is not. Where the best's walk reaches an
     * end the far anchor moves the top K onto another point of the same
     * part, or off it: a point that moved a little more because the
     * tracker slid on the dark link or because it is a corner of the
     * outline against the table (real C following, tuning seeds 6 and 8:
     * the best on the right finger, the far anchor on the wrist and on the
     * hand at variance ratios of 1.14 and 1.08; seed 6's recognition went
     * 0.90 -> 14.07 cm, seed 8's kept its MRCP but the servo then tracked
     * the hand's point and followed 3.50 -> 16.63 px rms). The fallback
     * (fallback_near) takes the far anchor at once: its first choice, the
     * coarse ranking's top K over the whole arm, is what it replaces. */
    const int second = grid_lost && r->p.tip_extend && far != 0;
    if (near_rule) {
        out->top_n = recog_near_best(r->coarse, n_coarse, second ? 0 : far, r->p.top_k, rel, grid_reach_px(r),
                                     out->top);
        out->top_stage = 1;
    } else {
        out->top_n = n_last < r->p.top_k ? n_last : r->p.top_k;
        memcpy(out->top, last, (size_t)out->top_n * sizeof *out->top);
        const int n_all = out->top_n;
        out->top_n = recog_trim_top(out->top, out->top_n, r->p.mrcp_trim, &out->top_trimmed);
        /* The best's group when the trim dropped the best (top_best_group;
         * `last` still holds the top K before the trim, in score order). */
        if (r->p.top_best_group && r->p.method == RECOG_MAVRIC)
            out->top_n = recog_best_group(last, n_all, out->top, out->top_n, grid_reach_px(r),
                                          r->bg_active ? &r->bg : NULL, r->bg_tol_mm, &out->top_grouped);
    }
    mrcp_from_top(r, out, frames);
    if (second && out->mrcp_source != RECOG_MRCP_TIP) {
        /* On the stack, no allocation; the first choice is kept unless the
         * far anchor's walk is accepted. */
        recog_result first = *out;
        out->top_n = recog_near_best(r->coarse, n_coarse, far, r->p.top_k, rel, grid_reach_px(r), out->top);
        mrcp_from_top(r, out, frames);
        if (out->mrcp_source != RECOG_MRCP_TIP)
            *out = first;
    }

    return recog_control_points(r, r->coarse, n_coarse, out);
}

const frame_store *recog_frames(const recog *r) { return r ? &r->frames : NULL; }

const trackset *recog_tracks(const recog *r, int stage)
{
    return r && (stage == 1 || stage == 2) ? &r->ts[stage - 1] : NULL;
}

const double *recog_actions(const recog *r, int *steps, int *dof)
{
    if (steps)
        *steps = r ? frame_store_count(&r->frames) - 1 : 0;
    if (dof)
        *dof = r ? r->dof : 0;
    return r ? r->actions : NULL;
}
