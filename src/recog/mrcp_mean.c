/* The MRCP as the paper's mean of the top K ("Handling tracking failures"):
 * which of a stage's best particles are responsive enough to count, the
 * trim of those far from the others, and their mean position and depth at
 * frame 0 and the last frame. mrcp_tip.c moves that mean to the tip of its
 * surface; mrcp.c hands the top K's positions to the live MRCP
 * (src/control). */
#include <math.h>

#include "common/mv_median.h"
#include "recog/recog_internal.h"

/* How many of the n best particles (score order) score at least rel times
 * the best: responsiveness is zero nats for a point the actions do not
 * move, so the ratio is free of the scene's scale. n when rel <= 0 or the
 * best does not score above zero. */
int recog_responsive_count(const recog_particle *best, int n, double rel)
{
    if (!(rel > 0) || n < 1 || !(best[0].score > 0))
        return n;
    int k = 0;
    while (k < n && best[k].score >= rel * best[0].score)
        k++;
    return k;
}

/* Drops from top[] the particles far from the others: a rigid link ties
 * many particles at nearly the same score, and a few of them, far from the
 * rest, would pull the mean off the end-effector. Returns the count kept. */
int recog_trim_top(recog_particle *top, int n, double trim, int *trimmed)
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

/* The trim above keeps the majority's place, which is the most responsive
 * part's when the top K lie on one part. On a dark end (the real look's
 * matte black hand and fingers) few fine grid points last the exploration,
 * while the textured link behind it keeps many that score a little less:
 * the top K are then the end's few, the best among them, and the link's
 * many, and the trim around their median drops the best (real imitation
 * target, tuning seeds 2, 6, 24, 26, 28: the MRCP on the forearm, 170-200
 * px from the end). The best's group, the top K within one fine grid of
 * it (the reach its own grid was searched in), takes the top K's place
 * when it scores higher on average than what the trim kept: the group the
 * responsiveness ranks first, not the one with more points. A lone particle
 * is not a group (one track that slipped), nor is a point on the end's
 * outline whose depth is the scene behind it (recog_reads_scene, the far
 * anchor's test: on tuning seeds 26 and 28 the best's group was two such
 * points beside the fingers, 680 mm against the hand's 490, and the target
 * servo seeded on them drew 28.64 -> 91.26 and 30.53 -> 435.65 px). No
 * length but the grid's own; the comparison is in the scores' own nats,
 * the scene test in the background's noise-scaled tolerance. */
static int in_group(const recog_particle *all, int i, double reach_px, const recog_background *bg, double tol_mm)
{
    return hypot(all[i].u0_px - all[0].u0_px, all[i].v0_px - all[0].v0_px) <= reach_px &&
           !recog_reads_scene(&all[i], bg, tol_mm);
}

int recog_best_group(const recog_particle *all, int n_all, recog_particle *kept, int n_kept, double reach_px,
                     const recog_background *bg, double tol_mm, int *taken)
{
    *taken = 0;
    if (n_all < 2 || n_kept < 1 || kept[0].track == all[0].track)
        return n_kept;
    double s_kept = 0, s_group = 0;
    int m = 0;
    for (int i = 0; i < n_kept; i++)
        s_kept += kept[i].score;
    for (int i = 0; i < n_all; i++)
        if (in_group(all, i, reach_px, bg, tol_mm)) {
            s_group += all[i].score;
            m++;
        }
    if (m < 2 || !(s_group / m > s_kept / n_kept))
        return n_kept;
    int k = 0;
    for (int i = 0; i < n_all; i++)
        if (in_group(all, i, reach_px, bg, tol_mm))
            kept[k++] = all[i];
    *taken = 1;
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

void recog_mrcp_of(const recog_particle *top, int n, double first[3], double last[3], int median)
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
