#include "app/recog_pictures.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "drivers/cv_shim.h"

static const uint8_t WHITE[3] = {255, 255, 255}, RED[3] = {230, 20, 20}, GREEN[3] = {20, 230, 40},
                     CYAN[3] = {20, 220, 230};

/* Ten distinct link colours (Tableau 10). */
static const uint8_t LINK[10][3] = {
    {31, 119, 180}, {255, 127, 14}, {44, 160, 44}, {214, 39, 40}, {148, 103, 189},
    {140, 86, 75},  {227, 119, 194}, {127, 127, 127}, {188, 189, 34}, {23, 190, 207},
};

/* The frame, darkened so the overlays stand out. */
static void background(uint8_t *dst, const uint8_t *rgb0, int w, int h)
{
    for (size_t i = 0; i < (size_t)w * h * 3; i++)
        dst[i] = (uint8_t)(rgb0[i] * 0.6);
}

/* Blue (low) to green (high) through cyan. */
static void score_colour(double s, double lo, double hi, uint8_t c[3])
{
    double x = hi > lo ? (s - lo) / (hi - lo) : 1.0;
    x = x < 0 ? 0 : x > 1 ? 1 : x;
    c[0] = (uint8_t)(20 + 30 * x);
    c[1] = (uint8_t)(40 + 215 * x);
    c[2] = (uint8_t)(255 * (1 - x) + 40 * x);
}

static void track_line(uint8_t *img, int w, int h, const trackset *ts, int i, int frames, const uint8_t c[3])
{
    const float *u = trackset_u(ts, i), *v = trackset_v(ts, i);
    for (int t = 1; t < frames; t++)
        cvshim_draw_line(img, w, h, u[t - 1], v[t - 1], u[t], v[t], c, 1);
}

static mv_status save(const char *dir, const char *name, const uint8_t *img, int w, int h)
{
    char path[700];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    return cvshim_write_png8(path, img, w, h, 3);
}

static void minmax(const recog_particle *p, int n, double *lo, double *hi)
{
    *lo = n ? p[n - 1].score : 0; /* score order: best first */
    *hi = n ? p[0].score : 1;
}

mv_status recog_pictures(const char *dir, const uint8_t *rgb0, uint8_t *img, int w, int h, const recog *rec,
                         const recog_result *res)
{
    const int frames = res->frames;
    const trackset *ts1 = recog_tracks(rec, 1);
    double lo, hi;
    uint8_t c[3];
    mv_status s, first = MV_OK;

    /* coarse: every surviving track, the best drawn last (on top) */
    background(img, rgb0, w, h);
    minmax(res->coarse, res->particles_coarse, &lo, &hi);
    for (int i = res->particles_coarse - 1; i >= 0; i--) {
        const recog_particle *p = &res->coarse[i];
        score_colour(p->score, lo, hi, c);
        track_line(img, w, h, ts1, p->track, frames, c);
        cvshim_draw_circle(img, w, h, p->u0_px, p->v0_px, 2, c, 1);
    }
    cvshim_draw_text(img, w, h, 8, 20, "coarse: tracks by score (blue low, green high)", WHITE, 0.5);
    if ((s = save(dir, "coarse.png", img, w, h)) != MV_OK && first == MV_OK)
        first = s;

    /* fine: the grids at frame 0, coloured by score; candidates ringed */
    background(img, rgb0, w, h);
    minmax(res->fine, res->particles_fine, &lo, &hi);
    for (int i = res->particles_fine - 1; i >= 0; i--) {
        const recog_particle *p = &res->fine[i];
        score_colour(p->score, lo, hi, c);
        cvshim_draw_circle(img, w, h, p->u0_px, p->v0_px, 1, c, 1);
    }
    int cands = res->particles_coarse < recog_get_params(rec)->candidates ? res->particles_coarse
                                                                          : recog_get_params(rec)->candidates;
    for (int i = 0; res->particles_fine > 0 && i < cands; i++)
        cvshim_draw_circle(img, w, h, res->coarse[i].u0_px, res->coarse[i].v0_px, 6, WHITE, 0);
    cvshim_draw_text(img, w, h, 8, 20, "fine: grids around the best coarse particles", WHITE, 0.5);
    if ((s = save(dir, "fine.png", img, w, h)) != MV_OK && first == MV_OK)
        first = s;

    /* mrcp: top-K in green, the MRCP in red, and with the tip walk their
     * mean in cyan joined to it (frame 0 positions) */
    const int walked = res->tip_dir0[0] != 0 || res->tip_dir0[1] != 0;
    background(img, rgb0, w, h);
    for (int i = 0; i < res->top_n; i++)
        cvshim_draw_circle(img, w, h, res->top[i].u0_px, res->top[i].v0_px, 3, GREEN, 1);
    if (res->top_n > 0 && walked) {
        cvshim_draw_line(img, w, h, res->mean0[0], res->mean0[1], res->mrcp0[0], res->mrcp0[1], CYAN, 1);
        cvshim_draw_circle(img, w, h, res->mean0[0], res->mean0[1], 4, CYAN, 1);
    }
    if (res->top_n > 0)
        cvshim_draw_circle(img, w, h, res->mrcp0[0], res->mrcp0[1], 5, RED, 1);
    char text[96];
    if (walked)
        snprintf(text, sizeof text, "MRCP (red): tip of the surface of the top %d (green), mean (cyan)", res->top_n);
    else
        snprintf(text, sizeof text, "MRCP (red) = mean of the top %d (green)", res->top_n);
    cvshim_draw_text(img, w, h, 8, 20, text, WHITE, 0.5);
    if ((s = save(dir, "mrcp.png", img, w, h)) != MV_OK && first == MV_OK)
        first = s;

    /* mrcp_zoom: 4x around the MRCP, for the end-effector's detail */
    if (res->top_n > 0) {
        const int zoom = 4, cw = w / zoom, ch = h / zoom;
        int x0 = (int)lround(res->mrcp0[0]) - cw / 2, y0 = (int)lround(res->mrcp0[1]) - ch / 2;
        x0 = x0 < 0 ? 0 : x0 > w - cw ? w - cw : x0;
        y0 = y0 < 0 ? 0 : y0 > h - ch ? h - ch : y0;
        for (int y = 0; y < h; y++)
            for (int x = 0; x < w; x++)
                memcpy(img + 3 * ((size_t)y * w + x), rgb0 + 3 * ((size_t)(y0 + y / zoom) * w + (x0 + x / zoom)), 3);
        for (int i = 0; i < res->particles_fine; i++) {
            score_colour(res->fine[i].score, res->fine[res->particles_fine - 1].score, res->fine[0].score, c);
            cvshim_draw_circle(img, w, h, (res->fine[i].u0_px - x0 + 0.5) * zoom, (res->fine[i].v0_px - y0 + 0.5) * zoom, 1, c, 1);
        }
        for (int i = 0; i < res->top_n; i++)
            cvshim_draw_circle(img, w, h, (res->top[i].u0_px - x0 + 0.5) * zoom, (res->top[i].v0_px - y0 + 0.5) * zoom, 5, GREEN, 1);
        if (walked)
            cvshim_draw_circle(img, w, h, (res->mean0[0] - x0 + 0.5) * zoom, (res->mean0[1] - y0 + 0.5) * zoom, 6, CYAN, 1);
        cvshim_draw_circle(img, w, h, (res->mrcp0[0] - x0 + 0.5) * zoom, (res->mrcp0[1] - y0 + 0.5) * zoom, 8, RED, 1);
        snprintf(text, sizeof text, "x%d around the MRCP: fine particles, top %d (green)%s, MRCP (red)", zoom,
                 res->top_n, walked ? ", their mean (cyan)" : "");
        cvshim_draw_text(img, w, h, 8, 20, text, WHITE, 0.5);
        if ((s = save(dir, "mrcp_zoom.png", img, w, h)) != MV_OK && first == MV_OK)
            first = s;
    }

    if ((s = recog_links_picture(dir, rgb0, img, w, h, rec, res, recog_get_params(rec)->top_k, NULL)) != MV_OK &&
        first == MV_OK)
        first = s;
    return first;
}

mv_status recog_links_picture(const char *dir, const uint8_t *rgb0, uint8_t *img, int w, int h, const recog *rec,
                              const recog_result *res, int top_k, const ctl_point_set *chosen)
{
    const trackset *ts1 = recog_tracks(rec, 1);
    ctl_link links[CTL_POINT_MAX_LINKS];
    const int nl = ctl_point_links(res, top_k, links, CTL_POINT_MAX_LINKS);
    /* control points and their tracks, a colour per link (by its number;
     * grey: a cluster too small to be numbered) */
    background(img, rgb0, w, h);
    static const uint8_t SMALL[3] = {90, 90, 90};
    for (int i = 0; i < res->particles_coarse; i++) {
        const recog_particle *p = &res->coarse[i];
        if (p->cluster < 0)
            continue;
        const uint8_t *lc = SMALL;
        for (int l = 0; l < nl; l++)
            if (links[l].cluster == p->cluster)
                lc = LINK[l % 10];
        track_line(img, w, h, ts1, p->track, res->frames, lc);
        cvshim_draw_circle(img, w, h, p->u0_px, p->v0_px, 3, lc, 1);
    }
    /* each link's control point ringed in white with its number */
    char text[128];
    for (int l = 0; l < nl; l++) {
        cvshim_draw_circle(img, w, h, links[l].u0, links[l].v0, 6, WHITE, 0);
        snprintf(text, sizeof text, "%d", l);
        cvshim_draw_text(img, w, h, (int)lround(links[l].u0) + 8, (int)lround(links[l].v0) - 6, text, WHITE, 0.5);
    }
    if (chosen && chosen->n > 0) {
        double u = 0, v = 0;
        for (int i = 0; i < chosen->n; i++) {
            cvshim_draw_circle(img, w, h, chosen->u0[i], chosen->v0[i], 2, RED, 1);
            u += chosen->u0[i] / chosen->n;
            v += chosen->v0[i] / chosen->n;
        }
        cvshim_draw_circle(img, w, h, u, v, 9, RED, 0);
        snprintf(text, sizeof text, "%d links, numbered from the base (0) to the end (%d); servoed: link %d (red)", nl,
                 nl - 1, chosen->link);
    } else {
        snprintf(text, sizeof text, "%d control points in %d links, numbered from the base (0) to the end (%d)",
                 res->n_control, nl, nl - 1);
    }
    cvshim_draw_text(img, w, h, 8, 20, text, WHITE, 0.5);
    return save(dir, "links.png", img, w, h);
}
