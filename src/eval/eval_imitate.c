#include "eval/eval_imitate.h"

#include <math.h>

double eval_imitate_scale(double reach_source_px, double reach_target_px)
{
    return isfinite(reach_source_px) && isfinite(reach_target_px) && reach_source_px > 0
               ? reach_target_px / reach_source_px
               : 1.0;
}

int eval_imitate_path(const double (*src)[2], int n, double spacing_px, double scale, const double T0[2],
                      double (*out)[2])
{
    const double min_px = spacing_px / (scale > 0 ? scale : 1.0);
    int m = 0;
    double last[2] = {0, 0}, first[2] = {0, 0};
    for (int i = 0; i < n; i++)
        if (m == 0 || hypot(src[i][0] - last[0], src[i][1] - last[1]) >= min_px || i == n - 1) {
            if (m == 0) {
                first[0] = src[i][0];
                first[1] = src[i][1];
            }
            last[0] = src[i][0];
            last[1] = src[i][1];
            out[m][0] = T0[0] + scale * (src[i][0] - first[0]);
            out[m][1] = T0[1] + scale * (src[i][1] - first[1]);
            m++;
        }
    return m;
}

/* The stage's ranked particles; *n: how many are not on the background
 * (those rank last). */
static const recog_particle *stage_list(const recog_result *res, int stage, int *n)
{
    const recog_particle *P = stage == 2 ? res->fine : res->coarse;
    int all = stage == 2 ? res->particles_fine : res->particles_coarse;
    int bg = res->bg_rejected[stage == 2 ? 1 : 0];
    *n = all - bg > 0 ? all - bg : 0;
    return P;
}

int eval_imitate_far_points(const recog_result *res, int stages, int top_k, double top_rel, double link_px,
                            double pad_px, int min_points, float *u, float *v, float *u0, float *v0)
{
    enum { MAXK = RECOG_MAX_TOP_K };
    if (!res || res->top_n < 1 || !(link_px > 0) || top_k < 1)
        return 0;
    /* the candidates: the top K of the MRCP's stage, or of both */
    const recog_particle *C[2 * MAXK];
    int k = 0;
    for (int st = 1; st <= 2; st++) {
        if (stages != 2 && st != res->top[0].stage)
            continue;
        int nq;
        const recog_particle *Q = stage_list(res, st, &nq);
        if (!Q || nq < 1)
            continue;
        const double qfloor = top_rel > 0 ? top_rel * Q[0].score : -INFINITY;
        for (int j = 0; j < nq && j < top_k && j < MAXK && Q[j].score >= qfloor; j++)
            C[k++] = &Q[j];
    }
    if (k < 2)
        return 0;
    /* single linkage on the last-frame places */
    int grp[2 * MAXK];
    for (int i = 0; i < k; i++)
        grp[i] = i;
    for (int i = 0; i < k; i++)
        for (int j = i + 1; j < k; j++)
            if (hypot(C[i]->u_px - C[j]->u_px, C[i]->v_px - C[j]->v_px) <= link_px) {
                const int a = grp[i], b = grp[j];
                if (a != b)
                    for (int m = 0; m < k; m++)
                        if (grp[m] == b)
                            grp[m] = a;
            }
    /* each group's reach (median sqrt var) and how many of res->top it holds */
    double best_reach = -1;
    int best_g = -1, mrcp_g = -1, mrcp_hold = 0;
    for (int g = 0; g < k; g++) {
        double r[2 * MAXK];
        int nr = 0, hold = 0;
        for (int i = 0; i < k; i++)
            if (grp[i] == g) {
                r[nr++] = sqrt(C[i]->var_px2 > 0 ? C[i]->var_px2 : 0);
                for (int t = 0; t < res->top_n; t++)
                    if (res->top[t].stage == C[i]->stage && res->top[t].track == C[i]->track)
                        hold++;
            }
        if (!nr)
            continue;
        for (int a = 1; a < nr; a++) /* insertion sort: nr <= 128 */
            for (int b = a; b > 0 && r[b] < r[b - 1]; b--) {
                double tmp = r[b];
                r[b] = r[b - 1];
                r[b - 1] = tmp;
            }
        const double med = nr % 2 ? r[nr / 2] : 0.5 * (r[nr / 2 - 1] + r[nr / 2]);
        if (med > best_reach) {
            best_reach = med;
            best_g = g;
        }
        if (hold > mrcp_hold) {
            mrcp_hold = hold;
            mrcp_g = g;
        }
    }
    if (best_g < 0 || best_g == mrcp_g)
        return 0;
    /* the far group's points: the particles of either stage near any of
     * its members (each stage's background ones left out, each scoring at
     * least top_rel of its stage's best) */
    int n = 0;
    for (int st = 1; st <= 2; st++) {
        int nq;
        const recog_particle *Q = stage_list(res, st, &nq);
        if (!Q || nq < 1)
            continue;
        const double qfloor = top_rel > 0 ? top_rel * Q[0].score : -INFINITY;
        for (int j = 0; j < nq && Q[j].score >= qfloor && n < MAXK; j++) {
            int near = 0;
            for (int i = 0; i < k && !near; i++)
                near = grp[i] == best_g && hypot(C[i]->u_px - Q[j].u_px, C[i]->v_px - Q[j].v_px) <= link_px;
            if (!near)
                continue;
            u[n] = Q[j].u_px;
            v[n] = Q[j].v_px;
            u0[n] = Q[j].u0_px;
            v0[n] = Q[j].v0_px;
            n++;
        }
    }
    /* Too few for the live set: each point's four neighbours at pad_px
     * (recognition's fine grid spacing) go with it, as the fine grid's
     * points around a candidate did. */
    if (n > 0 && n < min_points && pad_px > 0) {
        const int n0 = n;
        static const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
        for (int i = 0; i < n0; i++)
            for (int d = 0; d < 4 && n < MAXK; d++) {
                u[n] = u[i] + (float)(pad_px * du[d]);
                v[n] = v[i] + (float)(pad_px * dv[d]);
                u0[n] = u0[i] + (float)(pad_px * du[d]);
                v0[n] = v0[i] + (float)(pad_px * dv[d]);
                n++;
            }
    }
    return n >= min_points ? n : 0;
}
