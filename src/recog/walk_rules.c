/* The recogniser's rules for a body the camera sees badly (the real cell's
 * dark, holey links): the gap a walk crosses, the body's responsive
 * centre, and the grid rule; and the motion trend along a walk
 * (recog_internal.h). The walk itself is tip.c's; mrcp_tip.c drives it
 * from the top K with these rules, and recog_run's choice of the top K
 * applies the grid rule. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "recog/recog_internal.h"

int recog_hole_gap_px(const mv_image_u16 *d, double u, double v)
{
    const int x0 = (int)lround(u), y0 = (int)lround(v);
    int n = 0, holes = 0;
    for (int y = y0 - 4; y <= y0 + 4; y++)
        for (int x = x0 - 4; x <= x0 + 4; x++)
            if (x >= 0 && y >= 0 && x < d->width && y < d->height) {
                n++;
                holes += d->data[(size_t)y * d->stride + x] == 0;
            }
    if (n == 0 || holes == 0)
        return 0;
    const double q = (double)holes / n;
    const int g = q >= 0.9 ? TIP_MAX_GAP : (int)ceil(log(0.05) / log(q));
    return g < 1 ? 1 : g > TIP_MAX_GAP ? TIP_MAX_GAP : g;
}

int recog_responsive_centre(const recog_particle *coarse, int n, int kept, int first, double c[2])
{
    if (n < 1 || kept < 1 || kept > n)
        return 0;
    const double s_bg = coarse[n / 2].score;
    double sw = 0, su = 0, sv = 0;
    for (int i = 0; i < kept; i++) {
        const double w = coarse[i].score - s_bg;
        if (!(w > 0))
            continue;
        sw += w;
        su += w * (first ? coarse[i].u0_px : coarse[i].u_px);
        sv += w * (first ? coarse[i].v0_px : coarse[i].v_px);
    }
    if (!(sw > 0))
        return 0;
    c[0] = su / sw;
    c[1] = sv / sw;
    return 1;
}

int recog_best_grid_lost(const int *fine_parent, const recog_particle *fine, int n_fine, int best_track)
{
    int own = 0;
    for (int i = 0; i < n_fine && own < 3; i++)
        own += fine_parent[fine[i].track] == best_track;
    return own < 3;
}

int recog_near_best(const recog_particle *coarse, int n, int anchor, int k, double rel, double reach_px,
                    recog_particle *top)
{
    int m = 0;
    if (anchor < 0 || anchor >= n)
        anchor = 0;
    for (int i = 0; i < n && m < k; i++) {
        if (i > 0 && rel > 0 && !(coarse[i].score >= rel * coarse[0].score))
            break;
        if (hypot(coarse[i].u0_px - coarse[anchor].u0_px, coarse[i].v0_px - coarse[anchor].v0_px) <= reach_px)
            top[m++] = coarse[i];
    }
    return m;
}

int recog_reads_scene(const recog_particle *p, const recog_background *bg, double tol_mm)
{
    if (!bg)
        return 0;
    if (!(p->depth0_mm > 0 && p->depth_mm > 0))
        return 1;
    return bg_on_at(bg, (int)lround(p->u0_px), (int)lround(p->v0_px), (int)lround(p->depth0_mm), tol_mm) == 1 ||
           bg_on_at(bg, (int)lround(p->u_px), (int)lround(p->v_px), (int)lround(p->depth_mm), tol_mm) == 1;
}

int recog_far_anchor(const recog_particle *coarse, int n, double rel, double ratio, const recog_background *bg,
                     double tol_mm)
{
    int a = 0;
    const double floor_var = (ratio > 1 ? ratio : 1) * coarse[0].var_px2;
    for (int i = 1; i < n; i++) {
        if (rel > 0 && !(coarse[i].score >= rel * coarse[0].score))
            break;
        /* Its own reading at frame 0 or the last frame (where the MRCP's
         * walk starts from the top K's depth) is the static scene's: a
         * corner on the part's outline whose depth is the scene behind. Or
         * it has no reading there: an anchor that cannot be placed in depth
         * nor told from the scene behind (a point leaving the sensor's
         * range at the image's edge gave the top K no depth at all: the
         * MRCP had none). */
        if (!recog_reads_scene(&coarse[i], bg, tol_mm) && coarse[i].var_px2 > coarse[a].var_px2 &&
            coarse[i].var_px2 > floor_var)
            a = i;
    }
    return a;
}

double recog_motion_trend(const recog_particle *coarse, int n_coarse, const recog_particle *fine, int n_fine,
                          int first, const double mean[2], const double tip[2], double radius_px, double s_min,
                          int *n)
{
    *n = 0;
    double w0 = tip[0] - mean[0], w1 = tip[1] - mean[1];
    const double len = hypot(w0, w1);
    if (!(len > 0))
        return 0;
    w0 /= len;
    w1 /= len;
    /* Sums about the walk's start, for the correlation of position along
     * the walk (s) with motion amplitude (a). */
    double ss = 0, s2 = 0, sa = 0, a2 = 0, sx = 0;
    int m = 0;
    for (int stage = 0; stage < 2; stage++) {
        const recog_particle *p = stage ? fine : coarse;
        const int np = stage ? n_fine : n_coarse;
        for (int i = 0; i < np; i++) {
            if (!(p[i].score >= s_min))
                continue;
            const double du = (first ? p[i].u0_px : p[i].u_px) - mean[0];
            const double dv = (first ? p[i].v0_px : p[i].v_px) - mean[1];
            if (!(hypot(du, dv) <= radius_px))
                continue;
            const double s = du * w0 + dv * w1, a = sqrt(p[i].var_px2 > 0 ? p[i].var_px2 : 0);
            ss += s;
            s2 += s * s;
            sa += a;
            a2 += a * a;
            sx += s * a;
            m++;
        }
    }
    *n = m;
    if (m < 3)
        return 0;
    const double vs = s2 / m - (ss / m) * (ss / m), va = a2 / m - (sa / m) * (sa / m);
    if (!(vs > 0 && va > 0))
        return 0;
    return (sx / m - (ss / m) * (sa / m)) / sqrt(vs * va);
}

/* The depth sensor's own noise, mm, from one image: the second difference
 * along each row, d(x-1) - 2 d(x) + d(x+1), over the triples with three
 * readings, has a standard deviation of sqrt 6 times a pixel's independent
 * noise, and cancels the surface's depth and slope; edges and the far tail
 * are left out by taking its median absolute value (the integer readings'
 * histogram read with each value spread over its unit, less the readings'
 * quantisation, 1/12 mm^2 a pixel). Unlike recog_depth_noise_mm's
 * difference of frames 0 and 1 it does not grow with a shaking camera's
 * motion (tuning draws 87, 8, 2: 0.81, 3.47, 0.74 mm read for 0.79, 3.39,
 * 0.72 drawn; the frames' difference 5.84, 3.57, 8.66). Every other row;
 * the histogram is on the stack, no allocation. */
#define WALK_NOISE_BINS 512
double recog_sensor_noise_mm(const mv_image_u16 *d)
{
    if (!d->data || d->width < 3)
        return 0;
    uint32_t hist[WALK_NOISE_BINS];
    memset(hist, 0, sizeof hist);
    uint64_t n = 0;
    for (int y = 0; y < d->height; y += 2) {
        const uint16_t *row = d->data + (size_t)y * d->stride;
        for (int x = 1; x + 1 < d->width; x++) {
            const int a = row[x - 1], b = row[x], c = row[x + 1];
            if (a == 0 || b == 0 || c == 0)
                continue;
            const int e = abs(a - 2 * b + c);
            hist[e < WALK_NOISE_BINS ? e : WALK_NOISE_BINS - 1]++;
            n++;
        }
    }
    if (n < 100)
        return 0;
    /* The median of |e|, value k spread over [k - 1/2, k + 1/2) (0 over [0, 1/2)). */
    const double half = 0.5 * (double)n;
    double below = 0, med = 0;
    for (int k = 0; k < WALK_NOISE_BINS; k++) {
        if (below + hist[k] >= half) {
            const double lo = k ? k - 0.5 : 0, wd = k ? 1.0 : 0.5;
            med = lo + wd * (half - below) / hist[k];
            break;
        }
        below += hist[k];
    }
    const double se = med / 0.6745, var = se * se / 6.0 - 1.0 / 12.0;
    return var > 0 ? sqrt(var) : 0;
}
