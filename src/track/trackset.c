#include "track/trackset.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

mv_status trackset_init(trackset *ts, const trackset_params *params)
{
    if (!ts || !params)
        return MV_FAIL(MV_ERR_ARG, "need a track set and parameters");
    memset(ts, 0, sizeof *ts);
    if (params->max_particles < 1 || params->max_frames < 1 ||
        (double)params->max_particles * params->max_frames > 1e9)
        return MV_FAIL(MV_ERR_ARG, "bad sizes: %d particles, %d frames", params->max_particles, params->max_frames);
    ts->params = *params;
    const size_t np = (size_t)params->max_particles, hist = np * (size_t)params->max_frames;
    size_t bytes = 3 * hist * sizeof(float) + np * (2 + 1 + 4 * sizeof(float) + 3 * sizeof(int));
    ts->mem = malloc(bytes);
    if (!ts->mem)
        return MV_FAIL(MV_ERR_NOMEM, "cannot allocate %zu bytes", bytes);
    float *f = ts->mem;
    ts->u = f;
    ts->v = f + hist;
    ts->depth_mm = f + 2 * hist;
    ts->u0 = f + 3 * hist;
    ts->v0 = ts->u0 + np;
    ts->u1 = ts->v0 + np;
    ts->v1 = ts->u1 + np;
    int *i = (int *)(ts->v1 + np);
    ts->first_frame = i;
    ts->lost_frame = i + np;
    ts->idx = i + 2 * np;
    uint8_t *b = (uint8_t *)(i + 3 * np);
    ts->alive = b;
    ts->status = b + np;
    ts->st = b + 2 * np;
    trackset_clear(ts);
    return MV_OK;
}

void trackset_destroy(trackset *ts)
{
    if (!ts)
        return;
    free(ts->mem);
    memset(ts, 0, sizeof *ts);
}

void trackset_clear(trackset *ts)
{
    if (!ts || !ts->mem)
        return;
    ts->n = ts->frames = ts->n_alive = 0;
    memset(&ts->last_depth, 0, sizeof ts->last_depth);
    size_t hist = (size_t)ts->params.max_particles * (size_t)ts->params.max_frames;
    memset(ts->u, 0, 3 * hist * sizeof(float));
}

float trackset_sample_depth_mm(const mv_image_u16 *depth, float u, float v)
{
    if (!depth || !depth->data || !(u >= 0 && v >= 0 && u <= depth->width - 1 && v <= depth->height - 1))
        return 0;
    int x = (int)u, y = (int)v;
    int x1 = x + 1 < depth->width ? x + 1 : x, y1 = y + 1 < depth->height ? y + 1 : y;
    float a = u - (float)x, b = v - (float)y;
    const uint16_t *r0 = depth->data + (size_t)y * depth->stride, *r1 = depth->data + (size_t)y1 * depth->stride;
    float d[4] = {r0[x], r0[x1], r1[x], r1[x1]};
    float w[4] = {(1 - a) * (1 - b), a * (1 - b), (1 - a) * b, a * b};
    float sw = 0, s = 0;
    for (int k = 0; k < 4; k++)
        if (d[k] > 0) {
            sw += w[k];
            s += w[k] * d[k];
        }
    /* A reading only from a neighbour with a negligible weight is still a reading. */
    if (sw <= 0) {
        for (int k = 0; k < 4; k++)
            if (d[k] > 0)
                return d[k];
        return 0;
    }
    return s / sw;
}

mv_status trackset_add(trackset *ts, int n, const float *u, const float *v, int width, int height,
                       const mv_image_u16 *depth)
{
    if (!ts || !ts->mem || n < 0 || (n > 0 && (!u || !v)))
        return MV_FAIL(MV_ERR_ARG, "need an initialised track set and %d positions", n);
    if (n > ts->params.max_particles - ts->n)
        return MV_FAIL(MV_ERR_ARG, "%d more particles would exceed the %d the set holds (%d used)", n,
                       ts->params.max_particles, ts->n);
    if (depth && (depth->width != width || depth->height != height))
        return MV_FAIL(MV_ERR_ARG, "depth is %dx%d, the image %dx%d", depth->width, depth->height, width, height);
    for (int k = 0; k < n; k++)
        if (!(u[k] >= 0 && v[k] >= 0 && u[k] <= width - 1 && v[k] <= height - 1))
            return MV_FAIL(MV_ERR_ARG, "point %d (%g, %g) lies outside the %dx%d image", k, u[k], v[k], width, height);
    if (ts->frames == 0)
        ts->frames = 1;
    const int t = ts->frames - 1, F = ts->params.max_frames;
    for (int k = 0; k < n; k++) {
        int i = ts->n + k;
        ts->u[(size_t)i * F + t] = u[k];
        ts->v[(size_t)i * F + t] = v[k];
        ts->depth_mm[(size_t)i * F + t] = trackset_sample_depth_mm(depth, u[k], v[k]);
        ts->alive[i] = 1;
        ts->status[i] = LK_TRACKED;
        ts->first_frame[i] = t;
        ts->lost_frame[i] = -1;
    }
    ts->n += n;
    ts->n_alive += n;
    if (depth)
        ts->last_depth = *depth;
    return MV_OK;
}

static mv_status advance(trackset *ts, lk_tracker *lk, const pyr *prev, const pyr *next,
                         const mv_image_u16 *depth, const float *du, const float *dv)
{
    if (!ts || !ts->mem || !lk || !prev || !next)
        return MV_FAIL(MV_ERR_ARG, "need a track set, a tracker and two pyramids");
    if (ts->frames == 0)
        return MV_FAIL(MV_ERR_STATE, "no particles added yet");
    if (ts->frames >= ts->params.max_frames)
        return MV_FAIL(MV_ERR_STATE, "the history of %d frames is full", ts->params.max_frames);
    if (ts->n_alive > lk->max_points)
        return MV_FAIL(MV_ERR_ARG, "%d alive particles, the tracker takes %d", ts->n_alive, lk->max_points);
    if (depth && (depth->width != next->level[0].width || depth->height != next->level[0].height))
        return MV_FAIL(MV_ERR_ARG, "depth is %dx%d, the frame %dx%d", depth->width, depth->height,
                       next->level[0].width, next->level[0].height);
    const int t = ts->frames, F = ts->params.max_frames;
    int m = 0;
    for (int i = 0; i < ts->n; i++)
        if (ts->alive[i]) {
            ts->idx[m] = i;
            ts->u0[m] = ts->u[(size_t)i * F + t - 1];
            ts->v0[m] = ts->v[(size_t)i * F + t - 1];
            if (du) {
                ts->u1[m] = ts->u0[m] + du[i];
                ts->v1[m] = ts->v0[m] + dv[i];
            }
            m++;
        }
    /* prev's depth for the gate: the one kept from the previous frame, unless
     * its buffer has since been overwritten with next's or is of another size */
    const mv_image_u16 *d0 = ts->last_depth.data ? &ts->last_depth : NULL;
    if (d0 && ((depth && depth->data == d0->data) || d0->width != next->level[0].width ||
               d0->height != next->level[0].height))
        d0 = NULL;
    mv_status s = lk_track_depth(lk, prev, next, d0, depth, m, ts->u0, ts->v0, ts->u1, ts->v1, ts->st, du != NULL);
    if (s != MV_OK)
        return s;
    if (depth)
        ts->last_depth = *depth;
    else
        memset(&ts->last_depth, 0, sizeof ts->last_depth);
    for (int k = 0; k < m; k++) {
        int i = ts->idx[k];
        if (ts->st[k] != LK_TRACKED) {
            ts->alive[i] = 0;
            ts->status[i] = ts->st[k];
            ts->lost_frame[i] = t;
            ts->n_alive--;
            continue;
        }
        ts->u[(size_t)i * F + t] = ts->u1[k];
        ts->v[(size_t)i * F + t] = ts->v1[k];
        ts->depth_mm[(size_t)i * F + t] = trackset_sample_depth_mm(depth, ts->u1[k], ts->v1[k]);
    }
    ts->frames++;
    return MV_OK;
}

mv_status trackset_advance(trackset *ts, lk_tracker *lk, const pyr *prev, const pyr *next,
                           const mv_image_u16 *depth)
{
    return advance(ts, lk, prev, next, depth, NULL, NULL);
}

mv_status trackset_advance_guess(trackset *ts, lk_tracker *lk, const pyr *prev, const pyr *next,
                                 const mv_image_u16 *depth, const float *du, const float *dv)
{
    if ((du == NULL) != (dv == NULL))
        return MV_FAIL(MV_ERR_ARG, "need both guess displacements or neither");
    return advance(ts, lk, prev, next, depth, du, dv);
}

void trackset_keep_last(trackset *ts)
{
    if (!ts || !ts->mem || ts->frames <= 1)
        return;
    const int t = ts->frames - 1, F = ts->params.max_frames;
    for (int i = 0; i < ts->n; i++) {
        float *u = ts->u + (size_t)i * F, *v = ts->v + (size_t)i * F, *d = ts->depth_mm + (size_t)i * F;
        u[0] = u[t];
        v[0] = v[t];
        d[0] = d[t];
        memset(u + 1, 0, (size_t)t * sizeof *u);
        memset(v + 1, 0, (size_t)t * sizeof *v);
        memset(d + 1, 0, (size_t)t * sizeof *d);
        ts->first_frame[i] = 0;
        if (ts->lost_frame[i] >= 0)
            ts->lost_frame[i] = 0;
    }
    ts->frames = 1;
}
