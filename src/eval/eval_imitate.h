/* Robot-to-robot imitation's mapping (paper, sec. IV-B): the source MRCP's
 * observed path, in the source camera's pixels, turned into waypoints for
 * the target arm in its own view. Relative displacements from each MRCP's
 * start are scaled by the ratio of the two MRCPs' image-space reach during
 * exploration (the same plan on both arms, so the ratio says how many
 * target pixels a source pixel of motion is worth):
 *     target_k = T0 + scale (source_k - source_0),  scale = reach_t / reach_s.
 * Neither calibration nor either camera's pose is used. */
#ifndef MV_EVAL_EVAL_IMITATE_H
#define MV_EVAL_EVAL_IMITATE_H

#include "recog/recog.h"

/* The scale from the two reaches (ctl_task_explore_reach_px); 1 when either
 * is unknown or the source's is not positive. */
double eval_imitate_scale(double reach_source_px, double reach_target_px);

/* The source samples src[0..n), thinned to at least spacing_px / scale
 * apart in the source view (the first and the last are kept), mapped to
 * start at T0 in the target view. Writes at most n waypoints into out and
 * returns their count. */
int eval_imitate_path(const double (*src)[2], int n, double spacing_px, double scale, const double T0[2],
                      double (*out)[2]);

/* The target arm's points, when its self-recognition's MRCP is not on the
 * part that moves the most (real cell, imitate-target, tuning seeds 2 and
 * 6: the top K hold one particle or a few on the hand and a majority on the
 * upper arm, and recognition's trim keeps the majority). The top K of the
 * MRCP's stage (stages 1; of both stages with stages 2), each stage's
 * particles ranked on the background left out and each scoring at least
 * top_rel of its stage's best, are grouped by single linkage at link_px
 * (their last-frame places); each group's reach is the median over its
 * particles of the square root of their position variance over the
 * exploration. When the group that reaches farthest is not the one that
 * holds the most of the MRCP's particles (res->top), its points are every
 * particle of either stage within link_px of the group's members (with the
 * same two conditions): their last-frame places into u, v, their frame-0
 * places into u0, v0 (at most RECOG_MAX_TOP_K). Fewer than min_points:
 * each point's four neighbours at pad_px go with it (pad_px 0: none).
 * Returns their count, or 0 (keep recognition's MRCP) when the MRCP's
 * group reaches farthest or fewer than min_points are left. The rule: the
 * target must draw with the arm's far end, and among equally responsive
 * particles the far end is the one the plan moves farthest. */
int eval_imitate_far_points(const recog_result *res, int stages, int top_k, double top_rel, double link_px,
                            double pad_px, int min_points, float *u, float *v, float *u0, float *v0);

#endif
