#include "control/ctl_point.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common/mv_median.h"
#include "recog/mrcp.h"

int ctl_point_parse(const char *s, ctl_point_spec *out)
{
    if (!s || !out)
        return -1;
    char extra;
    if (!strcmp(s, "mrcp")) {
        *out = (ctl_point_spec){.kind = CTL_POINT_MRCP};
        return 0;
    }
    int n;
    if (!strncmp(s, "link:", 5)) {
        if (sscanf(s + 5, "%d%c", &n, &extra) != 1 || n <= -CTL_POINT_MAX_LINKS || n >= CTL_POINT_MAX_LINKS)
            return -1;
        *out = (ctl_point_spec){.kind = CTL_POINT_LINK, .link = n};
        return 0;
    }
    double u, v;
    if (sscanf(s, "%lf,%lf%c", &u, &v, &extra) != 2 || !isfinite(u) || !isfinite(v) || u < 0 || v < 0)
        return -1;
    *out = (ctl_point_spec){.kind = CTL_POINT_PIXEL, .u_px = u, .v_px = v};
    return 0;
}

void ctl_point_format(const ctl_point_spec *p, char *buf, size_t n)
{
    if (p->kind == CTL_POINT_LINK)
        snprintf(buf, n, "link:%d", p->link);
    else if (p->kind == CTL_POINT_PIXEL)
        snprintf(buf, n, "%.1f,%.1f", p->u_px, p->v_px);
    else
        snprintf(buf, n, "mrcp");
}

/* The best (rank order: res->coarse is best first) up to top_k particles of
 * cluster c, into set (their indices into res->coarse in idx). */
static int best_of_cluster(const recog_result *res, int c, int top_k, int *idx)
{
    int n = 0;
    for (int i = 0; i < res->particles_coarse && n < top_k; i++)
        if (res->coarse[i].cluster == c)
            idx[n++] = i;
    return n;
}

static int cmp_link(const void *a, const void *b)
{
    const ctl_link *x = a, *y = b;
    if (x->motion_px != y->motion_px)
        return x->motion_px < y->motion_px ? -1 : 1;
    return x->cluster - y->cluster;
}

int ctl_point_links(const recog_result *res, int top_k, ctl_link *links, int max)
{
    if (!res || !links || max < 1 || res->n_clusters < 1 || !res->coarse)
        return 0;
    if (top_k < 1 || top_k > RECOG_MAX_TOP_K)
        top_k = RECOG_MAX_TOP_K;
    int n = 0;
    /* the clusters' labels are 0..n_clusters-1 (kmeans' used count) */
    for (int c = 0; c < res->n_clusters && c < CTL_POINT_MAX_LINKS && n < max; c++) {
        /* the median variance over the cluster: a sort over a fixed buffer,
         * in chunks when the cluster is larger than it (then the median of
         * the first chunk's worth: clusters are a few dozen points) */
        double var[256];
        int members = 0;
        for (int i = 0; i < res->particles_coarse; i++)
            if (res->coarse[i].cluster == c) {
                if (members < 256)
                    var[members] = res->coarse[i].var_px2;
                members++;
            }
        if (members < CTL_POINT_MIN_PARTICLES)
            continue;
        ctl_link *l = &links[n++];
        l->cluster = c;
        l->n = members;
        l->motion_px = sqrt(mv_median_sort(var, members < 256 ? members : 256));
        int idx[RECOG_MAX_TOP_K];
        int k = best_of_cluster(res, c, top_k, idx);
        l->u0 = l->v0 = l->u = l->v = 0;
        for (int j = 0; j < k; j++) {
            const recog_particle *p = &res->coarse[idx[j]];
            l->u0 += p->u0_px / k;
            l->v0 += p->v0_px / k;
            l->u += p->u_px / k;
            l->v += p->v_px / k;
        }
    }
    qsort(links, (size_t)n, sizeof *links, cmp_link);
    return n;
}

static void take(ctl_point_set *out, const recog_particle *p)
{
    out->u0[out->n] = p->u0_px;
    out->v0[out->n] = p->v0_px;
    out->u[out->n] = p->u_px;
    out->v[out->n] = p->v_px;
    out->n++;
}

mv_status ctl_point_select(const ctl_point_spec *spec, const recog_result *res, int top_k, double max_px,
                           ctl_point_set *out)
{
    if (!spec || !res || !out)
        return MV_FAIL(MV_ERR_ARG, "need a point, a recognition and an output");
    if (top_k < 1 || top_k > RECOG_MAX_TOP_K)
        top_k = RECOG_MAX_TOP_K;
    memset(out, 0, sizeof *out);
    out->link = out->cluster = -1;
    if (spec->kind == CTL_POINT_MRCP) {
        out->n = mrcp_top_k(res, out->u0, out->v0, out->u, out->v, NULL);
        out->tip = 1;
        return out->n > 0 ? MV_OK : MV_FAIL(MV_ERR_STATE, "recognition found no MRCP");
    }
    ctl_link links[CTL_POINT_MAX_LINKS];
    const int nl = ctl_point_links(res, top_k, links, CTL_POINT_MAX_LINKS);
    if (nl == 0)
        return MV_FAIL(MV_ERR_STATE, "self-recognition found no links (no cluster of %d control points or more)",
                       CTL_POINT_MIN_PARTICLES);
    int link = -1;
    if (spec->kind == CTL_POINT_LINK) {
        link = spec->link < 0 ? nl + spec->link : spec->link;
        if (link < 0 || link >= nl)
            return MV_FAIL(MV_ERR_ARG, "link:%d: self-recognition found %d links (0..%d, or -1..-%d from the end)",
                           spec->link, nl, nl - 1, nl);
        int idx[RECOG_MAX_TOP_K];
        const int k = best_of_cluster(res, links[link].cluster, top_k, idx);
        for (int j = 0; j < k; j++)
            take(out, &res->coarse[idx[j]]);
    } else {
        /* the control point nearest the pixel on the first frame */
        int best = -1;
        double best_d2 = INFINITY;
        for (int i = 0; i < res->particles_coarse; i++) {
            const recog_particle *p = &res->coarse[i];
            if (p->cluster < 0)
                continue;
            int numbered = 0;
            for (int l = 0; l < nl && !numbered; l++)
                numbered = links[l].cluster == p->cluster;
            if (!numbered)
                continue;
            const double du = p->u0_px - spec->u_px, dv = p->v0_px - spec->v_px, d2 = du * du + dv * dv;
            if (d2 < best_d2) {
                best_d2 = d2;
                best = i;
            }
        }
        if (best < 0 || (max_px > 0 && best_d2 > max_px * max_px))
            return MV_FAIL(MV_ERR_ARG, "pixel %.1f,%.1f: no control point of a link within %.0f px of it on the "
                                       "first frame (the nearest is %.0f px away)",
                           spec->u_px, spec->v_px, max_px, sqrt(best_d2));
        const int c = res->coarse[best].cluster;
        for (int l = 0; l < nl; l++)
            if (links[l].cluster == c)
                link = l;
        /* that link's particles nearest the pixel: a selection of the
         * top_k smallest distances (clusters are small) */
        int chosen[RECOG_MAX_TOP_K];
        int n = 0;
        for (int i = 0; i < res->particles_coarse; i++) {
            const recog_particle *p = &res->coarse[i];
            if (p->cluster != c)
                continue;
            const double d2 = (p->u0_px - spec->u_px) * (p->u0_px - spec->u_px) +
                              (p->v0_px - spec->v_px) * (p->v0_px - spec->v_px);
            int at = n < top_k ? n++ : top_k;
            /* insertion into the sorted list of the nearest */
            while (at > 0) {
                const recog_particle *q = &res->coarse[chosen[at - 1]];
                const double e2 = (q->u0_px - spec->u_px) * (q->u0_px - spec->u_px) +
                                  (q->v0_px - spec->v_px) * (q->v0_px - spec->v_px);
                if (e2 <= d2)
                    break;
                if (at < top_k)
                    chosen[at] = chosen[at - 1];
                at--;
            }
            if (at < top_k)
                chosen[at] = i;
        }
        for (int j = 0; j < n; j++)
            take(out, &res->coarse[chosen[j]]);
    }
    out->link = link;
    out->cluster = links[link].cluster;
    return MV_OK;
}
