/* The recogniser: memory, the exploration record, and the stages in order. */
#include "recog/recog.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "common/mv_limits.h"
#include "common/mv_median.h"
#include "recog/mrcp.h"
#include "recog/recog_internal.h"

recog_params recog_params_default(void)
{
    /* The exploration moves a point a few px per frame: three pyramid levels
     * and a 15 px window follow it at half the cost of the tracker's default
     * 21 px over four levels, which the 1 s budget for 100 frames needs. */
    lk_params lk = lk_params_default();
    lk.win_px = 15;
    /* Windows count only pixels within 20 mm of the point's depth (level 0):
     * on a thin tool or a fingertip the table behind is another surface.
     * Measured over seeds 1-4: amputated 3.4 -> 1.6 cm, marker 2.9 -> 2.0,
     * no-tool 3.6 -> 3.1, pliers 6.2 -> 5.6. */
    lk.depth_gate_mm = 20;
    lk.max_level = 2;
    lk.max_iter = 10;
    lk.eps_px = 0.03;
    recog_params p = {
        .max_width = 640,
        .max_height = 480,
        .max_steps = 100,
        .max_dof = MV_MAX_DOF,
        .max_corners = 1000,
        .method = RECOG_MAVRIC,
        .stages = 2,
        .top_k = 15,
        .top_rel = 0.5,
        .candidates = 8,
        .grid_side = 15,
        .grid_spacing_px = 2.0,
        .resp = resp_params_default(),
        .mrcp_trim = 3.0,
        .tip_extend = 1,
        .tip_ref = 60,
        .mrcp_axis = 1,
        .tip = tip_params_default(),
        .tip_slope_steps = 4.0,
        .tip_motion_ref_px = 7.0,
        .tip_noise_ref_mm = 1.5,
        .tip_max_walk = 22.0,
        .tip_min_move = 0.8,
        .tip_trend_sigmas = 2.0,
        .tip_hop_frac = 0.25,
        .tip_hops = 2,
        .tip_still_resp = 0.25,
        .tip_still_move = 0.5,
        /* Handheld camera (seeds 1-4): body recall 0.00 -> 0.34; the fixed-camera
         * scenarios' camera motion measures 0.007 px per step, below the
         * 0.5 px gate (camera_motion.h), so they are unchanged bit for bit. */
        .compensate_camera = 1,
        .bg_margin = 2.0,
        .max_action_lag = 1,
        .bg_reject = 0.9,
        /* The paper's 1.6 px^2 sits below this cell's actuation scatter (a few
         * px per step at the tool), so every body point scores at the same
         * ceiling and the rigid-link tie-break never acts: the noise is scaled
         * to the exploration's motion instead (--noise-var V for the paper's
         * fixed variant), averaged over noise_draws draws, and the fine grids are spread
         * over the moving parts. */
        .noise_rel = 0.7,
        .motion_rank = 0.01,
        /* The added noise is ours, so averaging more draws of it costs only
         * scoring: seeds 1-4, median cm 4 -> 16 draws: no-tool 2.48 -> 1.62,
         * pliers 3.59 -> 2.96, marker 2.62 -> 2.21, pencil 10.9 -> 9.4;
         * recognition 526 -> 534 ms. */
        .noise_draws = 16,
        .candidate_sep_px = 20.0,
        .corner_quality = 0.01,
        .corner_min_distance_px = 6.0,
        .lk = lk,
        .fine_win_px = 7,
        .fine_guess = 1,
        .control_threshold_nats = 0.7,
        .control_threshold_px = 20.0,
        .outlier_min_var_px2 = 4.0,
        .clusters = 10,
        .seed = 1,
        .pyr_ref_side_px = 640.0,
        .fine_behind_noise = 4.0,
    };
    return p;
}

/* How many of the n best particles (score order) score at least rel times
 * the best: responsiveness is zero nats for a point the actions do not
 * move, so the ratio is free of the scene's scale. n when rel <= 0 or the
 * best does not score above zero. */
static int responsive_count(const recog_particle *best, int n, double rel)
{
    if (!(rel > 0) || n < 1 || !(best[0].score > 0))
        return n;
    int k = 0;
    while (k < n && best[k].score >= rel * best[0].score)
        k++;
    return k;
}

static mv_status check_knobs(const recog_params *p)
{
    if (p->method != RECOG_MAVRIC && p->method != RECOG_MAXMOTION)
        return MV_FAIL(MV_ERR_ARG, "unknown method %d", (int)p->method);
    if (p->stages != 1 && p->stages != 2)
        return MV_FAIL(MV_ERR_ARG, "stages must be 1 or 2, got %d", p->stages);
    if (p->top_k < 1 || p->top_k > RECOG_MAX_TOP_K)
        return MV_FAIL(MV_ERR_ARG, "top_k must be in 1..%d, got %d", RECOG_MAX_TOP_K, p->top_k);
    if (!(p->mrcp_trim >= 0))
        return MV_FAIL(MV_ERR_ARG, "mrcp_trim must be >= 0, got %g", p->mrcp_trim);
    if (!(p->top_rel >= 0 && p->top_rel < 1))
        return MV_FAIL(MV_ERR_ARG, "top_rel must be in [0, 1), got %g", p->top_rel);
    if (!(p->grid_spacing_px > 0 && p->grid_spacing_px < 100))
        return MV_FAIL(MV_ERR_ARG, "grid_spacing_px must be in (0, 100), got %g", p->grid_spacing_px);
    if (!(p->resp.noise_var_px2 >= 0 && p->resp.noise_var_px2 < 1e6))
        return MV_FAIL(MV_ERR_ARG, "noise variance must be >= 0 px^2, got %g", p->resp.noise_var_px2);
    if (!(p->noise_rel >= 0 && p->noise_rel < 100) || !(p->motion_rank >= 0 && p->motion_rank < 1) ||
        p->noise_draws < 1 || p->noise_draws > 64 || !(p->candidate_sep_px >= 0))
        return MV_FAIL(MV_ERR_ARG, "need 0 <= noise_rel < 100, 0 <= motion_rank < 1, 1..64 noise draws and "
                                   "candidate_sep_px >= 0 (%g, %g, %d, %g)",
                       p->noise_rel, p->motion_rank, p->noise_draws, p->candidate_sep_px);
    if (p->fine_guess != 0 && p->fine_guess != 1)
        return MV_FAIL(MV_ERR_ARG, "fine_guess must be 0 or 1, got %d", p->fine_guess);
    if (!(p->tip_motion_ref_px >= 0) || !(p->tip_noise_ref_mm >= 0) || !(p->tip_max_walk >= 0) ||
        !(p->tip_slope_steps >= 0) || !(p->tip_min_move >= 0) || !(p->tip_trend_sigmas >= 0))
        return MV_FAIL(MV_ERR_ARG, "need tip_motion_ref_px, tip_noise_ref_mm, tip_max_walk, tip_slope_steps, "
                                   "tip_min_move and tip_trend_sigmas >= 0 (%g, %g, %g, %g, %g, %g)",
                       p->tip_motion_ref_px, p->tip_noise_ref_mm, p->tip_max_walk, p->tip_slope_steps,
                       p->tip_min_move, p->tip_trend_sigmas);
    if ((p->tip_extend != 0 && p->tip_extend != 1) || p->tip_ref < 1 || (p->mrcp_axis != 0 && p->mrcp_axis != 1))
        return MV_FAIL(MV_ERR_ARG, "need tip_extend and mrcp_axis 0 or 1 and tip_ref >= 1 (%d, %d, %d)",
                       p->tip_extend, p->mrcp_axis, p->tip_ref);
    if (!(p->tip_still_resp >= 0 && p->tip_still_resp <= 1) || !(p->tip_still_move >= 0 && p->tip_still_move <= 1))
        return MV_FAIL(MV_ERR_ARG, "need tip_still_resp and tip_still_move in [0, 1] (%g, %g)", p->tip_still_resp,
                       p->tip_still_move);
    if (!(p->tip_hop_frac >= 0 && p->tip_hop_frac < 1) || p->tip_hops < 0 || p->tip_hops > TIP_MAX_HOPS)
        return MV_FAIL(MV_ERR_ARG, "need tip_hop_frac in [0, 1) and tip_hops in 0..%d (%g, %d)", TIP_MAX_HOPS,
                       p->tip_hop_frac, p->tip_hops);
    if (p->max_action_lag < 0 || p->max_action_lag > 4)
        return MV_FAIL(MV_ERR_ARG, "max_action_lag must be in 0..4, got %d", p->max_action_lag);
    if (!(p->bg_margin >= 0 && p->bg_margin < 100) || !(p->bg_reject > 0 && p->bg_reject <= 1))
        return MV_FAIL(MV_ERR_ARG, "need 0 <= bg_margin < 100 and 0 < bg_reject <= 1 (%g, %g)", p->bg_margin,
                       p->bg_reject);
    if (p->compensate_camera != 0 && p->compensate_camera != 1)
        return MV_FAIL(MV_ERR_ARG, "compensate_camera must be 0 or 1, got %d", p->compensate_camera);
    if (!(p->pyr_ref_side_px >= 0) || !(p->fine_behind_noise >= 0))
        return MV_FAIL(MV_ERR_ARG, "need pyr_ref_side_px and fine_behind_noise >= 0 (%g, %g)", p->pyr_ref_side_px,
                       p->fine_behind_noise);
    if (!(p->outlier_min_var_px2 >= 0) || p->clusters < 0 || p->clusters > KMEANS_MAX_K)
        return MV_FAIL(MV_ERR_ARG, "need outlier_min_var_px2 >= 0 and 0 <= clusters <= %d (%g, %d)",
                       KMEANS_MAX_K, p->outlier_min_var_px2, p->clusters);
    return MV_OK;
}

/* The trackers' coarsest pyramid level for images of at most max_width x
 * max_height (recog_params.pyr_ref_side_px), within the pyramid's limit. */
int recog_lk_levels(const recog_params *p)
{
    int level = p->lk.max_level;
    const double side = p->max_width > p->max_height ? p->max_width : p->max_height;
    if (p->pyr_ref_side_px > 0 && side > p->pyr_ref_side_px)
        level += (int)ceil(log2(side / p->pyr_ref_side_px) - 1e-9);
    return level + 1 < PYR_MAX_LEVELS ? level : PYR_MAX_LEVELS - 1;
}

static mv_status check_sizes(const recog_params *p)
{
    if (p->max_width < 16 || p->max_height < 16 || p->max_width > MV_MAX_WIDTH || p->max_height > MV_MAX_HEIGHT)
        return MV_FAIL(MV_ERR_ARG, "image size %dx%d outside 16x16..%dx%d", p->max_width, p->max_height,
                       MV_MAX_WIDTH, MV_MAX_HEIGHT);
    if (p->max_steps < 1 || p->max_steps > MV_MAX_STEPS || p->max_steps > MV_MAX_SAMPLES)
        return MV_FAIL(MV_ERR_ARG, "max_steps must be in 1..%d, got %d", MV_MAX_STEPS, p->max_steps);
    if (p->max_dof < 1 || p->max_dof > MV_MAX_DOF)
        return MV_FAIL(MV_ERR_ARG, "max_dof must be in 1..%d, got %d", MV_MAX_DOF, p->max_dof);
    if (p->fine_win_px != 0 && (p->fine_win_px < 3 || p->fine_win_px > LK_MAX_WIN || p->fine_win_px % 2 == 0))
        return MV_FAIL(MV_ERR_ARG, "fine_win_px must be 0 or odd in 3..%d, got %d", LK_MAX_WIN, p->fine_win_px);
    if (p->max_corners < 1 || p->candidates < 0 || p->grid_side < 1 || p->grid_side > RECOG_MAX_GRID ||
        p->grid_side % 2 == 0)
        return MV_FAIL(MV_ERR_ARG, "need max_corners >= 1, candidates >= 0, an odd grid side in 1..%d (%d, %d, %d)",
                       RECOG_MAX_GRID, p->max_corners, p->candidates, p->grid_side);
    long fine = (long)p->candidates * p->grid_side * p->grid_side;
    if (p->max_corners > MV_MAX_PARTICLES || fine > MV_MAX_PARTICLES)
        return MV_FAIL(MV_ERR_ARG, "at most %d particles a stage (corners %d, fine %ld)", MV_MAX_PARTICLES,
                       p->max_corners, fine);
    return check_knobs(p);
}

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
    mv_status s = check_sizes(p);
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
    mv_status s = check_knobs(p);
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

/* Drops from top[] the particles far from the others: a rigid link ties
 * many particles at nearly the same score, and a few of them, far from the
 * rest, would pull the mean off the end-effector. Returns the count kept. */
static int trim_top(recog_particle *top, int n, double trim, int *trimmed)
{
    *trimmed = 0;
    if (!(trim > 0) || n < 3)
        return n;
    double a[RECOG_MAX_TOP_K], b[RECOG_MAX_TOP_K], dist[RECOG_MAX_TOP_K];
    for (int i = 0; i < n; i++) {
        a[i] = top[i].u_px;
        b[i] = top[i].v_px;
    }
    double mu = mv_median_sort(a, n), mv = mv_median_sort(b, n);
    for (int i = 0; i < n; i++)
        a[i] = dist[i] = hypot(top[i].u_px - mu, top[i].v_px - mv);
    double md = mv_median_sort(a, n), limit = trim * md > 3.0 ? trim * md : 3.0;
    int k = 0;
    for (int i = 0; i < n; i++)
        if (dist[i] <= limit)
            top[k++] = top[i];
    *trimmed = n - k;
    return k;
}

/* The median of the positive depths among the top K (0 when none). */
static double median_depth(const recog_particle *top, int n, int first)
{
    double z[RECOG_MAX_TOP_K];
    int m = 0;
    for (int i = 0; i < n; i++) {
        const double d = first ? top[i].depth0_mm : top[i].depth_mm;
        if (d > 0)
            z[m++] = d;
    }
    return m ? mv_median_sort(z, m) : 0;
}

static void mrcp_of(const recog_particle *top, int n, double first[3], double last[3], int median)
{
    double s0[3] = {0}, s1[3] = {0};
    int d0 = 0, d1 = 0;
    for (int i = 0; i < n; i++) {
        s0[0] += top[i].u0_px;
        s0[1] += top[i].v0_px;
        s1[0] += top[i].u_px;
        s1[1] += top[i].v_px;
        if (top[i].depth0_mm > 0) {
            s0[2] += top[i].depth0_mm;
            d0++;
        }
        if (top[i].depth_mm > 0) {
            s1[2] += top[i].depth_mm;
            d1++;
        }
    }
    first[0] = s0[0] / n;
    first[1] = s0[1] / n;
    first[2] = d0 ? s0[2] / d0 : 0;
    last[0] = s1[0] / n;
    last[1] = s1[1] / n;
    last[2] = d1 ? s1[2] / d1 : 0;
    /* A particle near a thin part's edge can read the surface behind it
     * (centimetres deeper); the median keeps the part's own depth. */
    if (median) {
        first[2] = median_depth(top, n, 1);
        last[2] = median_depth(top, n, 0);
    }
}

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
     * surface over the exploration (moving_frac), with the walk's noise-scaled
     * notion of another surface: 20 mm at the reference noise, the
     * tracker's depth gate. */
    const double change_mm = 20.0 * r->walk.step_mm / r->p.tip.step_mm;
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
    if (info->leaked || (r->p.tip_max_walk > 0 && moved > r->p.tip_max_walk * res->motion_px))
        why |= RECOG_TIP_LEAK;
    /* Turned back: nearer the body's centre than the mean. */
    if (*gain < 0)
        why |= RECOG_TIP_BACK;
    /* Responsiveness grows along a moving part towards its end, so the end
     * leaves its pixels at least as often as the particles behind it do;
     * a walk onto the static body or scene does not. */
    if (tip_move < r->p.tip_min_move * mean_move)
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
    double ru = 0, rv = 0;
    for (int i = 0; i < nref; i++) {
        ru += first ? res->coarse[i].u0_px : res->coarse[i].u_px;
        rv += first ? res->coarse[i].v0_px : res->coarse[i].v_px;
    }
    ru /= nref;
    rv /= nref;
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
    if (!(why & RECOG_TIP_FALLS))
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
static int walk_to_tip(recog *r, const recog_result *res, int t, const double mrcp[3], double tip[3],
                       double dir_out[2], tip_info *info, double *resp, double *gain)
{
    const int why = walk_to_tip_once(r, res, t, mrcp, tip, dir_out, info, resp, gain);
    if (!(r->p.tip_hop_frac > 0) || r->p.tip_hops < 1)
        return why;
    const double kept[3] = {r->tip_move, r->top_move, r->tip_trend};
    double th[3], dh[2], rh, gh;
    tip_info ih;
    r->walk.hop_frac = r->p.tip_hop_frac;
    r->walk.hops = r->p.tip_hops;
    const int whyh = walk_to_tip_once(r, res, t, mrcp, th, dh, &ih, &rh, &gh);
    r->walk.hop_frac = 0;
    r->walk.hops = 0;
    if (whyh == 0 && ih.hopped > 0 &&
        (why != 0 || hypot(th[0] - mrcp[0], th[1] - mrcp[1]) > hypot(tip[0] - mrcp[0], tip[1] - mrcp[1]) + r->walk.band_px)) {
        memcpy(tip, th, sizeof th);
        memcpy(dir_out, dh, sizeof dh);
        *info = ih;
        *resp = rh;
        *gain = gh;
        return 0;
    }
    r->tip_move = kept[0];
    r->top_move = kept[1];
    r->tip_trend = kept[2];
    return why;
}

/* The depth noise of the static scene, mm: the RMS difference of frames 0
 * and 1 over a grid of pixels, leaving out changes above 20 mm (the moving
 * arm, edges), divided by sqrt 2 (two readings). 0 with fewer than 2
 * frames or no depth. */
static double depth_noise_mm(const recog *r, int frames)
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

/* The walk's parameters for this scene: its pixel lengths (radius, the
 * smallest radius, the band) scaled by the exploration's motion scale
 * against the cell they were set in, its depth tolerances (step, seed
 * tolerance) by the measured depth noise when it is above the noise they
 * were set for. */
static void set_walk(recog *r, recog_result *out, int frames)
{
    tip_params w = r->p.tip;
    w.slope_steps = r->p.tip_slope_steps;
    w.hop_frac = 0; /* the plain walk; walk_to_tip adds the hops (tip_hop_frac) */
    w.hops = 0;
    out->depth_noise_mm = depth_noise_mm(r, frames);
    if (r->p.tip_motion_ref_px > 0 && out->motion_px > 0) {
        const double k = out->motion_px / r->p.tip_motion_ref_px;
        w.radius_px *= k;
        w.min_radius_px *= k;
        w.band_px *= k;
        if (w.min_radius_px < 1)
            w.min_radius_px = 1;
        if (w.radius_px < w.min_radius_px)
            w.radius_px = w.min_radius_px;
        if (w.radius_px > r->tip.p.radius_px)
            w.radius_px = r->tip.p.radius_px;
    }
    if (r->p.tip_noise_ref_mm > 0 && out->depth_noise_mm > r->p.tip_noise_ref_mm) {
        const double k = out->depth_noise_mm / r->p.tip_noise_ref_mm;
        w.step_mm *= k;
        w.seed_tol_mm *= k;
    }
    r->walk = w;
}

/* The MRCP at frame 0 and the last frame from the tip walks, or the mean at
 * both when the last frame's walk is not to be trusted (the MRCP the
 * result is judged by, and the one the servo carries on); frame 0 keeps
 * its mean when its own walk found nothing. */
static void extend_to_tip(recog *r, recog_result *out, int frames)
{
    set_walk(r, out, frames);
    double tip0[3], tip1[3], dir0[2], dir1[2], resp0, gain0;
    tip_info info0;
    int why0 = walk_to_tip(r, out, 0, out->mean0, tip0, dir0, &info0, &resp0, &gain0);
    out->tip_reject = walk_to_tip(r, out, frames - 1, out->mean, tip1, dir1, &out->tip_walk, &out->tip_resp,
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
    if (!(why0 & RECOG_TIP_NO_WALK)) {
        memcpy(out->mrcp0, tip0, sizeof tip0);
        memcpy(out->tip_dir0, dir0, sizeof dir0);
    }
    memcpy(out->mrcp, tip1, sizeof tip1);
    memcpy(out->tip_dir, dir1, sizeof dir1);
    out->mrcp_source = RECOG_MRCP_TIP;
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

/* Half the side of a fine grid, px: how far the fine stage looks around a
 * candidate. */
static double grid_reach_px(const recog *r) { return (r->p.grid_side / 2) * r->p.grid_spacing_px; }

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
        const double noise = depth_noise_mm(r, frames);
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
        r->seed_noise_mm = depth_noise_mm(r, frames);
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
    int n_resp = responsive_count(last, n_last < r->p.top_k ? n_last : r->p.top_k, rel);
    if (n_resp < 3 && last == r->fine && n_coarse > 0) {
        last = r->coarse;
        n_last = n_coarse;
        n_resp = responsive_count(last, n_last < r->p.top_k ? n_last : r->p.top_k, rel);
        out->top_stage = 1;
    }
    if (n_resp >= 1 && n_resp < n_last)
        n_last = n_resp;
    /* MRCP: the mean of the top K (paper, "Handling tracking failures"). */
    if (r->p.method == RECOG_MAVRIC && last == r->fine && recog_best_grid_lost(r->fine_parent, r->fine, out->particles_fine, r->coarse[0].track)) {
        /* The most responsive coarse particle's own grid was lost: on a
         * dark, nearly featureless end link (the real look's black
         * brackets) no 2 px grid point there lasts the exploration, and
         * the fine survivors are the other candidates', farther back on
         * the arm. The top K are then that particle and the responsive
         * coarse ones within its grid. */
        out->top_n = recog_near_best(r->coarse, n_coarse, r->p.top_k, rel, grid_reach_px(r), out->top);
        out->top_stage = 1;
    } else {
        out->top_n = n_last < r->p.top_k ? n_last : r->p.top_k;
        memcpy(out->top, last, (size_t)out->top_n * sizeof *out->top);
        out->top_n = trim_top(out->top, out->top_n, r->p.mrcp_trim, &out->top_trimmed);
    }
    mrcp_of(out->top, out->top_n, out->mean0, out->mean, r->p.mrcp_axis);
    memcpy(out->mrcp0, out->mean0, sizeof out->mrcp0);
    memcpy(out->mrcp, out->mean, sizeof out->mrcp);
    out->mrcp_source = RECOG_MRCP_MEAN;
    if (r->p.tip_extend)
        extend_to_tip(r, out, frames);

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
