/* The recogniser's rules for a body the camera sees badly (the real cell's
 * dark, holey links): the gap a walk crosses, the body's responsive
 * centre, and the grid rule (recog_internal.h). */
#include <math.h>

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

int recog_near_best(const recog_particle *coarse, int n, int k, double rel, double reach_px, recog_particle *top)
{
    int m = 0;
    for (int i = 0; i < n && m < k; i++) {
        if (i > 0 && rel > 0 && !(coarse[i].score >= rel * coarse[0].score))
            break;
        if (hypot(coarse[i].u0_px - coarse[0].u0_px, coarse[i].v0_px - coarse[0].v0_px) <= reach_px)
            top[m++] = coarse[i];
    }
    return m;
}
