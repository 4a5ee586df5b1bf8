/* The recogniser's parameters: their defaults (and the measurements behind
 * them), the checks of every knob and size (recog_init, recog_set_params),
 * and the trackers' pyramid levels for the image size. */
#include <math.h>

#include "common/mv_limits.h"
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
        .body_corners = 1,
        .grid_far_anchor = 1,
        .grid_far_ratio = 1.0,
        .fallback_near = 1,
        .top_best_group = 0,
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
        .tip_end = 1,
        .tip_still_keep = 0.5,
        .tip_far_turn = 1,
        .tip_rim_grow = 1,
        .tip_hop_static = 1,
        .tip_noise_spatial = 1,
        .tip_axis_ratio = 4.0,
        .tip_face_turn = 1,
        .tip_first_carry = 1,
    };
    return p;
}

mv_status recog_check_knobs(const recog_params *p)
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
    if (p->tip_end != 0 && p->tip_end != 1)
        return MV_FAIL(MV_ERR_ARG, "tip_end must be 0 or 1, got %d", p->tip_end);
    if (!(p->tip_still_keep >= 0 && p->tip_still_keep <= 1))
        return MV_FAIL(MV_ERR_ARG, "tip_still_keep must be in [0, 1], got %g", p->tip_still_keep);
    if (!(p->tip_axis_ratio >= 0) || (p->tip_axis_any != 0 && p->tip_axis_any != 1))
        return MV_FAIL(MV_ERR_ARG, "tip_axis_ratio must be >= 0 and tip_axis_any 0 or 1, got %g and %d",
                       p->tip_axis_ratio, p->tip_axis_any);
    if (p->tip_face_turn != 0 && p->tip_face_turn != 1)
        return MV_FAIL(MV_ERR_ARG, "tip_face_turn must be 0 or 1, got %d", p->tip_face_turn);
    if (p->tip_first_carry != 0 && p->tip_first_carry != 1)
        return MV_FAIL(MV_ERR_ARG, "tip_first_carry must be 0 or 1, got %d", p->tip_first_carry);
    if (p->tip_far_turn != 0 && p->tip_far_turn != 1)
        return MV_FAIL(MV_ERR_ARG, "tip_far_turn must be 0 or 1, got %d", p->tip_far_turn);
    if ((p->tip_rim_grow != 0 && p->tip_rim_grow != 1) || (p->tip_hop_static != 0 && p->tip_hop_static != 1) ||
        (p->tip_noise_spatial != 0 && p->tip_noise_spatial != 1))
        return MV_FAIL(MV_ERR_ARG, "tip_rim_grow, tip_hop_static and tip_noise_spatial must be 0 or 1, got %d, %d and %d",
                       p->tip_rim_grow, p->tip_hop_static, p->tip_noise_spatial);
    if (p->max_action_lag < 0 || p->max_action_lag > 4)
        return MV_FAIL(MV_ERR_ARG, "max_action_lag must be in 0..4, got %d", p->max_action_lag);
    if (!(p->bg_margin >= 0 && p->bg_margin < 100) || !(p->bg_reject > 0 && p->bg_reject <= 1))
        return MV_FAIL(MV_ERR_ARG, "need 0 <= bg_margin < 100 and 0 < bg_reject <= 1 (%g, %g)", p->bg_margin,
                       p->bg_reject);
    if (p->body_corners != 0 && p->body_corners != 1)
        return MV_FAIL(MV_ERR_ARG, "body_corners must be 0 or 1, got %d", p->body_corners);
    if (!(p->grid_far_ratio >= 1 && p->grid_far_ratio < 100))
        return MV_FAIL(MV_ERR_ARG, "grid_far_ratio must be in [1, 100), got %g", p->grid_far_ratio);
    if (p->top_best_group != 0 && p->top_best_group != 1)
        return MV_FAIL(MV_ERR_ARG, "top_best_group must be 0 or 1, got %d", p->top_best_group);
    if ((p->grid_far_anchor != 0 && p->grid_far_anchor != 1) || (p->fallback_near != 0 && p->fallback_near != 1))
        return MV_FAIL(MV_ERR_ARG, "grid_far_anchor and fallback_near must be 0 or 1, got %d and %d",
                       p->grid_far_anchor, p->fallback_near);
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
    return recog_levels_for_size(p->lk.max_level, p->pyr_ref_side_px, p->max_width, p->max_height);
}

int recog_levels_for_size(int max_level, double ref_side_px, int width, int height)
{
    int level = max_level;
    const double side = width > height ? width : height;
    if (ref_side_px > 0 && side > ref_side_px)
        level += (int)ceil(log2(side / ref_side_px) - 1e-9);
    return level + 1 < PYR_MAX_LEVELS ? level : PYR_MAX_LEVELS - 1;
}

mv_status recog_check_sizes(const recog_params *p)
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
    return recog_check_knobs(p);
}
