/* The surface walk itself (tip.h): the region grown on the depth image
 * from the particles through small depth steps, and the mean of its pixels
 * at its extreme point along a direction. Recognition drives it from the
 * top K and judges its walks in mrcp_tip.c (with walk_rules.c's rules);
 * the live MRCP walks with it on every frame. */
#include "recog/tip.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "common/mv_median.h"

#define TIP_MAX_BAND 256 /* band pixels whose depths are kept for the median */
#define TIP_MAX_SEEDS 256
#define TIP_FACE_RATIO 2.0 /* tip_info.end: a band this many times wider than long is a face */

tip_params tip_params_default(void)
{
    return (tip_params){.step_mm = 6.0, .radius_px = 160.0, .band_px = 8.0, .seed_tol_mm = 15.0, .leak_frac = 0.5, .min_radius_px = 40.0,
                        .slope_steps = 0.0, .gap_px = 0, .hop_frac = 0.0, .hops = 0, .far_turn = 0, .axis_ratio = 0.0, .axis_any = 0};
}

mv_status tip_init(tip_finder *tf, const tip_params *p, int max_width, int max_height)
{
    if (!tf || !p)
        return MV_FAIL(MV_ERR_ARG, "need a tip finder and parameters");
    memset(tf, 0, sizeof *tf);
    if (!(p->step_mm > 0) || !(p->radius_px >= 1 && p->radius_px <= 1000) || !(p->band_px >= 0) || !(p->seed_tol_mm >= 0) ||
        !(p->leak_frac > 0 && p->leak_frac <= 1) || !(p->min_radius_px >= 1) || !(p->slope_steps >= 0) ||
        p->gap_px < 0 || p->gap_px > TIP_MAX_GAP || !(p->hop_frac >= 0 && p->hop_frac < 1) || p->hops < 0 ||
        p->hops > TIP_MAX_HOPS || !(p->axis_ratio >= 0))
        return MV_FAIL(MV_ERR_ARG, "tip: need step_mm > 0, radius_px in 1..1000, band_px >= 0, seed_tol_mm >= 0, "
                                   "leak_frac in (0, 1], min_radius_px >= 1, slope_steps >= 0, gap_px in 0..%d, "
                                   "hop_frac in [0, 1), hops in 0..%d, axis_ratio >= 0 (%g, %g, %g, %g, %g, %g, %g, %d, %g, %d, %g)",
                       TIP_MAX_GAP, TIP_MAX_HOPS, p->step_mm, p->radius_px, p->band_px, p->seed_tol_mm, p->leak_frac,
                       p->min_radius_px, p->slope_steps, p->gap_px, p->hop_frac, p->hops, p->axis_ratio);
    if (max_width < 1 || max_height < 1)
        return MV_FAIL(MV_ERR_ARG, "tip: image size %dx%d", max_width, max_height);
    int side = 2 * (int)ceil(p->radius_px) + 1;
    tf->p = *p;
    tf->max_width = max_width;
    tf->max_height = max_height;
    tf->queue_cap = side * side;
    tf->seen = calloc((size_t)max_width * (size_t)max_height, 1);
    tf->queue = malloc((size_t)tf->queue_cap * sizeof *tf->queue);
    if (!tf->seen || !tf->queue) {
        tip_destroy(tf);
        return MV_FAIL(MV_ERR_NOMEM, "no memory for the tip finder");
    }
    return MV_OK;
}

void tip_destroy(tip_finder *tf)
{
    if (!tf)
        return;
    free(tf->seen);
    free(tf->queue);
    memset(tf, 0, sizeof *tf);
}

void tip_set_background(tip_finder *tf, const uint16_t *far_mm, int width, int height, double tol_mm)
{
    tf->bg_far_mm = far_mm;
    tf->bg_width = width;
    tf->bg_height = height;
    tf->bg_tol_mm = tol_mm;
}

/* A hop's landing beyond hop_limit (tip_set_background): the reading D at
 * (x, y), dd from the surface left, lies off the static scene there and
 * nearer that surface than the static scene behind it. */
static int hop_off_static(const tip_finder *tf, int x, int y, int D, int dd)
{
    if (!tf->bg_far_mm || x >= tf->bg_width || y >= tf->bg_height)
        return 0;
    const int far = tf->bg_far_mm[(size_t)y * tf->bg_width + x];
    return far > 0 && D < far - tf->bg_tol_mm && dd < far - D;
}

static const int NX8[8] = {1, -1, 0, 0, 1, 1, -1, -1}, NY8[8] = {0, 0, 1, -1, 1, -1, 1, -1};

/* The pixel a particle at (u, v) seeds the walk from: its own, or with
 * gap > 0 and no reading there (a hole of a dark surface), the nearest
 * pixel with one within gap px (rings of growing Chebyshev radius, in row
 * order within a ring). *x, *y stay on its own pixel when none has. */
static void seed_pixel(const mv_image_u16 *depth, int gap, double u, double v, int *x, int *y)
{
    const int x0 = (int)lround(u), y0 = (int)lround(v), w = depth->width, h = depth->height;
    *x = x0;
    *y = y0;
    if (gap < 1 || x0 < 0 || y0 < 0 || x0 >= w || y0 >= h || depth->data[(size_t)y0 * depth->stride + x0] > 0)
        return;
    for (int r = 1; r <= gap; r++)
        for (int Y = y0 - r; Y <= y0 + r; Y++)
            for (int X = x0 - r; X <= x0 + r; X++)
                if ((abs(X - x0) == r || abs(Y - y0) == r) && X >= 0 && Y >= 0 && X < w && Y < h &&
                    depth->data[(size_t)Y * depth->stride + X] > 0) {
                    *x = X;
                    *y = Y;
                    return;
                }
}

/* The largest depth step a hop may take (tip_params.hop_frac): hop_frac
 * times the median |depth - dmed| of the disc's pixels off the region (on
 * a grid of about 33 x 33 samples), the typical step from the part to what
 * lies around it. 0 when nothing around has a reading. */
#define TIP_HOP_GRID 16
static double hop_limit(const tip_finder *tf, const tip_params *P, const mv_image_u16 *depth, double cu, double cv,
                        double r, int dmed)
{
    uint16_t s[(2 * TIP_HOP_GRID + 1) * (2 * TIP_HOP_GRID + 1)];
    const int w = depth->width, h = depth->height;
    const double stride = r / TIP_HOP_GRID > 1 ? r / TIP_HOP_GRID : 1;
    int ns = 0;
    for (int j = -TIP_HOP_GRID; j <= TIP_HOP_GRID; j++)
        for (int i = -TIP_HOP_GRID; i <= TIP_HOP_GRID; i++) {
            if (i * i + j * j > TIP_HOP_GRID * TIP_HOP_GRID)
                continue;
            const int x = (int)lround(cu + i * stride), y = (int)lround(cv + j * stride);
            if (x < 0 || y < 0 || x >= w || y >= h || tf->seen[(size_t)y * w + x])
                continue;
            const int d = depth->data[(size_t)y * depth->stride + x];
            if (d == 0)
                continue;
            const int dd = abs(d - dmed);
            s[ns++] = (uint16_t)(dd > 65535 ? 65535 : dd);
        }
    if (ns == 0)
        return 0;
    mv_sort_u16(s, ns);
    return P->hop_frac * s[ns / 2];
}

/* The region of the surface the seeds are on, within radius r of (cu, cv),
 * into tf->queue[0..*count); every taken pixel is marked in tf->seen.
 * Where it ends, it may hop onto the next surface along g (tip_params.hops;
 * info->hopped, info->hop_mm). Returns 0 when it grew past `limit` pixels
 * (a leak: it stopped there). */
static int grow(tip_finder *tf, const tip_params *P, const mv_image_u16 *depth, const float *u, const float *v, int n, double cu,
                double cv, double r, int dmed, int limit, const double g[2], int *count, tip_info *info)
{
    const int w = depth->width, h = depth->height, step = (int)floor(P->step_mm);
    const int slope_max = (int)floor(P->slope_steps * P->step_mm);
    const double r2 = r * r;
#define DEPTH(x, y) depth->data[(size_t)(y) * depth->stride + (x)]
#define INSIDE(x, y) ((x) >= 0 && (y) >= 0 && (x) < w && (y) < h && ((x) - cu) * ((x) - cu) + ((y) - cv) * ((y) - cv) <= r2)
    int head = 0, tail = 0;
    const int gap = P->gap_px, nbrs = gap > 0 ? 8 : 4;
    for (int i = 0; i < n; i++) {
        int x, y;
        seed_pixel(depth, gap, u[i], v[i], &x, &y);
        if (!INSIDE(x, y) || DEPTH(x, y) == 0 || tf->seen[(size_t)y * w + x] ||
            abs((int)DEPTH(x, y) - dmed) > P->seed_tol_mm)
            continue;
        tf->seen[(size_t)y * w + x] = 1;
        tf->queue[tail++] = y * w + x;
    }
    /* Breadth first over 4-neighbours on one surface. With gap > 0 (a
     * camera that loses readings at random on a dark or shiny surface) also
     * over a diagonal neighbour when a pixel between (an elbow) has no
     * reading, and over up to gap holes in a row along any of the 8
     * directions, to the first pixel with a reading, which joins when it is
     * within a step of the pixel stepped from: a square lattice with about
     * half its sites missing is not crossed by 4-neighbours (site
     * percolation needs about 59% of them). Where every pixel has a reading
     * no elbow or neighbour is a hole and the walk is the 4-neighbour one. */
    const int *NX = NX8, *NY = NY8;
    int hops_left = P->hop_frac > 0 ? P->hops : 0;
    info->hopped = 0;
    info->hop_mm = 0;
    for (;;) {
        while (head < tail && tail <= limit) {
            const int at = tf->queue[head++], x = at % w, y = at / w;
            const int d = DEPTH(x, y);
            for (int k = 0; k < nbrs; k++) {
                const int X = x + NX[k], Y = y + NY[k];
                if (!INSIDE(X, Y) || tf->seen[(size_t)Y * w + X])
                    continue;
                if (k >= 4 && DEPTH(X, y) != 0 && DEPTH(x, Y) != 0)
                    continue; /* both elbows have readings: reached through them or not at all */
                const int D = DEPTH(X, Y);
                if (D == 0) {
                    int j = 2, JX = X, JY = Y, J = 0;
                    for (; j <= gap + 1 && J == 0; j++) {
                        JX = x + j * NX[k];
                        JY = y + j * NY[k];
                        if (!INSIDE(JX, JY) || tf->seen[(size_t)JY * w + JX])
                            break;
                        J = DEPTH(JX, JY);
                    }
                    if (J == 0 || abs(J - d) > step)
                        continue;
                    tf->seen[(size_t)JY * w + JX] = 1;
                    tf->queue[tail++] = JY * w + JX;
                    continue;
                }
                if (abs(D - d) > step) {
                    /* A surface seen obliquely (a pencil end-on) changes depth
                     * by more than a step per pixel, but evenly: the pixel
                     * behind along the same axis predicts the next one. A slope
                     * steeper than slope_steps steps per pixel is an edge. */
                    const int bx = x - NX[k], by = y - NY[k];
                    if (bx < 0 || by < 0 || bx >= w || by >= h)
                        continue;
                    const int B = DEPTH(bx, by);
                    if (B == 0 || abs(d - B) > slope_max || abs(D - 2 * d + B) > step)
                        continue;
                }
                tf->seen[(size_t)Y * w + X] = 1;
                tf->queue[tail++] = Y * w + X;
            }
        }
        /* The surface ended. A hop (tip_params.hop_frac): from its forward
         * band onto the next surface along g, a step deeper or nearer than
         * a step_mm but well within the step to the surroundings (a hand's
         * fingers, the tool they hold), then the walk on that surface. */
        if (hops_left <= 0 || tail > limit || tail == 0)
            break;
        if (info->hop_mm == 0)
            info->hop_mm = hop_limit(tf, P, depth, cu, cv, r, dmed);
        if (!(info->hop_mm > step) && !tf->bg_far_mm)
            break;
        double best = -INFINITY;
        for (int i = 0; i < tail; i++) {
            const double pr = (tf->queue[i] % w - cu) * g[0] + (tf->queue[i] / w - cv) * g[1];
            best = pr > best ? pr : best;
        }
        const int end = tail;
        for (int i = 0; i < end && tail <= limit; i++) {
            const int x = tf->queue[i] % w, y = tf->queue[i] / w, d = DEPTH(x, y);
            if ((x - cu) * g[0] + (y - cv) * g[1] < best - P->band_px)
                continue;
            for (int k = 0; k < 8; k++) {
                const int X = x + NX8[k], Y = y + NY8[k];
                if (NX8[k] * g[0] + NY8[k] * g[1] <= 0 || !INSIDE(X, Y) || tf->seen[(size_t)Y * w + X])
                    continue;
                const int D = DEPTH(X, Y), dd = abs(D - d);
                if (D == 0 || dd <= step || (dd > info->hop_mm && !hop_off_static(tf, X, Y, D, dd)))
                    continue;
                tf->seen[(size_t)Y * w + X] = 1;
                tf->queue[tail++] = Y * w + X;
            }
        }
        if (tail == end)
            break;
        hops_left--;
        info->hopped++;
    }
#undef INSIDE
#undef DEPTH
    *count = tail;
    return tail <= limit;
}

static void unmark(tip_finder *tf, int count)
{
    for (int i = 0; i < count; i++)
        tf->seen[tf->queue[i]] = 0;
}

/* The seeds' surface into tf->queue[0..*count) (marked in tf->seen; the
 * caller unmarks), with the leak rule; (cu, cv) is the particles' mean. */
static mv_status walk(tip_finder *tf, const tip_params *P, const mv_image_u16 *depth, const float *u,
                      const float *v, int n, const double g[2], double *cu_out, double *cv_out, int *count,
                      tip_info *info)
{
    *count = 0;
    const int w = depth->width, h = depth->height;
    double cu = 0, cv = 0;
    for (int i = 0; i < n; i++) {
        cu += u[i];
        cv += v[i];
    }
    cu /= n;
    cv /= n;
    *cu_out = cu;
    *cv_out = cv;
    /* Seeds: the particles on the surface most of them are on (within
     * seed_tol_mm of their median depth), so that one point drifted onto
     * the table does not walk the table. */
    uint16_t sd[TIP_MAX_SEEDS];
    int ns = 0;
    for (int i = 0; i < n && ns < TIP_MAX_SEEDS; i++) {
        int x, y;
        seed_pixel(depth, P->gap_px, u[i], v[i], &x, &y);
        if (x >= 0 && y >= 0 && x < w && y < h && depth->data[(size_t)y * depth->stride + x] > 0)
            sd[ns++] = depth->data[(size_t)y * depth->stride + x];
    }
    if (ns == 0)
        return MV_ERR_STATE;
    mv_sort_u16(sd, ns);
    const int dmed = sd[ns / 2];
    /* A region filling more than leak_frac of its disc has run onto a
     * large surface (the table, through the arm's base): halve the radius
     * and walk again, down to min_radius_px. */
    double r = P->radius_px;
    for (;;) {
        int limit = (int)(P->leak_frac * M_PI * r * r);
        if (limit > tf->queue_cap)
            limit = tf->queue_cap;
        int ok = grow(tf, P, depth, u, v, n, cu, cv, r, dmed, limit, g, count, info);
        info->radius_px = r;
        info->leaked = !ok;
        if (ok || r / 2 < P->min_radius_px)
            break;
        unmark(tf, *count);
        r /= 2;
    }
    return *count > 0 ? MV_OK : MV_ERR_STATE;
}

/* outline_px: the region pixel (x, y) lies on the part's side outline
 * along (gx, gy): a 4-neighbour across that direction is not of the region
 * (another surface, or none). With gap_px, a hole with the region again
 * within the gap beyond it is inside the part, not its outline. */
static int outline_px(const tip_finder *tf, const mv_image_u16 *depth, int x, int y, double gx, double gy,
                      int gap_px)
{
    const int w = depth->width, h = depth->height;
    int edge = 0;
    for (int k = 0; k < 4 && !edge; k++) {
        static const int EX[4] = {1, -1, 0, 0}, EY[4] = {0, 0, 1, -1};
        if (fabs(EX[k] * gx + EY[k] * gy) >= 0.75)
            continue;
        const int X = x + EX[k], Y = y + EY[k];
        edge = X < 0 || Y < 0 || X >= w || Y >= h || !tf->seen[(size_t)Y * w + X];
        for (int j = 2; edge && j <= gap_px + 1; j++) {
            const int JX = x + j * EX[k], JY = y + j * EY[k];
            if (JX < 0 || JY < 0 || JX >= w || JY >= h ||
                depth->data[(size_t)(y + (j - 1) * EY[k]) * depth->stride + x + (j - 1) * EX[k]] != 0)
                break;
            edge = !tf->seen[(size_t)JY * w + JX];
        }
    }
    return edge;
}

/* The median of n > 0 sorted readings. */
static double sorted_median_u16(const uint16_t *z, int n)
{
    return n % 2 ? z[n / 2] : 0.5 * (z[n / 2 - 1] + z[n / 2]);
}

/* region_moments: the second moments of the region grown (tf->queue's n
 * pixels in an image w wide): their eigenvalues l1 >= l2 and (ex, ey), an
 * eigenvector of l1, not normalised: (l1 - syy, sxy), or (sxy, l1 - sxx)
 * when that vanishes. 0 when the region has no spread (l1 not > 0). */
static int region_moments(const tip_finder *tf, int w, int n, double *l1, double *l2, double *ex, double *ey)
{
    double mx = 0, my = 0;
    for (int i = 0; i < n; i++) {
        mx += tf->queue[i] % w;
        my += tf->queue[i] / w;
    }
    mx /= n;
    my /= n;
    double sxx = 0, syy = 0, sxy = 0;
    for (int i = 0; i < n; i++) {
        const double dx = tf->queue[i] % w - mx, dy = tf->queue[i] / w - my;
        sxx += dx * dx;
        syy += dy * dy;
        sxy += dx * dy;
    }
    const double tr = sxx + syy, det = sxx * syy - sxy * sxy, disc = sqrt(fmax(tr * tr / 4 - det, 0));
    *l1 = tr / 2 + disc;
    *l2 = tr / 2 - disc;
    if (!(*l1 > 0))
        return 0;
    *ex = *l1 - syy;
    *ey = sxy;
    if (fabs(*ex) + fabs(*ey) < 1e-12 * *l1) {
        *ex = sxy;
        *ey = *l1 - sxx;
    }
    return 1;
}

/* region_axis: the principal axis of the region's pixels (queue[0..n)),
 * signed to agree with (*gx, *gy), replaces that direction when the
 * region's second moment along it is at least `ratio` times the one
 * across it. A blunt end's extreme along a direction oblique to its part
 * is a corner of its face; along the part's own axis, the face's middle.
 * The sums are over the region already grown: no allocation. */
static void region_axis(const tip_finder *tf, int w, int n, double ratio, double band_px, int any, double *gx,
                        double *gy)
{
    if (n < 3 || !(ratio > 0))
        return;
    double l1, l2, ex, ey;
    if (!region_moments(tf, w, n, &l1, &l2, &ex, &ey) || l1 < ratio * (l2 > 0 ? l2 : 0))
        return;
    const double el = hypot(ex, ey);
    if (!(el > 0))
        return;
    ex /= el;
    ey /= el;
    /* Only where it matters: the face's corner nearest along (gx, gy) lies
     * half the region's width (a uniform strip's, sqrt(12 l2 / n)) times
     * the sine of the angle between the two directions ahead of the face's
     * middle; within the band the band's mean is the face's middle anyway,
     * and the walk keeps its direction (both lengths in the image's pixels,
     * compared: no constant). */
    if (!any && band_px > 0 && !(0.5 * sqrt(12.0 * (l2 > 0 ? l2 : 0) / n) * fabs(ex * *gy - ey * *gx) > band_px))
        return;
    const double sgn = ex * *gx + ey * *gy < 0 ? -1.0 : 1.0;
    *gx = sgn * ex;
    *gy = sgn * ey;
}

/* face_end: a blunt end's face. Along a direction oblique to a bar, the
 * extreme of its end is a corner of the end's face, and the band's mean
 * sits by it (real amputated arm, tuning seeds 4, 5, 7: 17-19 px from the
 * end-effector across a face about 35 px wide). Along the face's normal the
 * whole face lies within the band, which then holds the most pixels of any
 * direction near the part's axis: the face is the widest band. Searched:
 * the region's principal axis (signed to agree with the walk's direction
 * g) turned by up to TIP_FACE_SPAN_DEG either way in steps of
 * TIP_FACE_STEP_DEG; a direction counts only when its band holds the
 * walk's own extreme pixel `at` (the corner is on the face; a hand's face
 * behind a thin tool's point does not hold the point). When the widest
 * band's mean lies more than the band from the walk's band mean m (where it
 * matters), the end is that mean at its outline's median depth (a rounded
 * part's axis, as tip_find_info's face; with fewer than 3 outline pixels
 * the band's median), *front_mm the band's median (real amputated seeds
 * 4-7, 9, 10: within 2.3 mm of the true point's depth, where the front
 * row's depth line and the outline's offset had put it up to 16 mm behind).
 * Returns 1 and sets end[3]; 0 leaves it. Angles only, no length
 * but the band (motion-scaled) and the region (the image's own): no
 * allocation, the sums over the region already grown. */
#define TIP_FACE_SPAN_DEG 45.0
#define TIP_FACE_STEP_DEG 2.5
static int face_end(const tip_finder *tf, const mv_image_u16 *depth, int n, double cu, double cv, double band_px,
                    double gx, double gy, int at, const double m[3], int nb, double tol_mm, double end[3],
                    double *front_mm)
{
    const int w = depth->width;
    if (n < 3 || !(band_px > 0))
        return 0;
    /* The region's principal axis. */
    double l1, l2, ex, ey;
    if (!region_moments(tf, w, n, &l1, &l2, &ex, &ey) || !(hypot(ex, ey) > 0))
        return 0;
    if (ex * gx + ey * gy < 0) {
        ex = -ex;
        ey = -ey;
    }
    const double a0 = atan2(ey, ex), ax = at % w - cu, ay = at / w - cv;
    const int steps = (int)lround(TIP_FACE_SPAN_DEG / TIP_FACE_STEP_DEG);
    int most = 0;
    double fx = 0, fy = 0, fb = 0;
    for (int k = -steps; k <= steps; k++) {
        const double a = a0 + k * TIP_FACE_STEP_DEG * M_PI / 180.0, cx = cos(a), cy = sin(a);
        double b = -INFINITY;
        for (int i = 0; i < n; i++) {
            const double pr = (tf->queue[i] % w - cu) * cx + (tf->queue[i] / w - cv) * cy;
            if (pr > b)
                b = pr;
        }
        if (ax * cx + ay * cy < b - band_px) /* the walk's extreme is not in this band */
            continue;
        int c = 0;
        for (int i = 0; i < n; i++)
            c += (tf->queue[i] % w - cu) * cx + (tf->queue[i] / w - cv) * cy >= b - band_px;
        if (c > most) {
            most = c;
            fx = cx;
            fy = cy;
            fb = b;
        }
    }
    if (most == 0)
        return 0;
    /* The face's band: its mean, its readings, and its outline's (a pixel
     * with a 4-neighbour across the face's normal that is not of the region,
     * as tip_find_info's rim). */
    uint16_t z[TIP_MAX_BAND], rim[TIP_MAX_BAND];
    int nz = 0, nr = 0, c = 0;
    double su = 0, sv = 0;
    for (int i = 0; i < n; i++) {
        const int x = tf->queue[i] % w, y = tf->queue[i] / w;
        if ((x - cu) * fx + (y - cv) * fy < fb - band_px)
            continue;
        su += x;
        sv += y;
        c++;
        const uint16_t d = depth->data[(size_t)y * depth->stride + x];
        if (d > 0 && nz < TIP_MAX_BAND)
            z[nz++] = d;
        if (d > 0 && nr < TIP_MAX_BAND && outline_px(tf, depth, x, y, fx, fy, 0))
            rim[nr++] = d;
    }
    /* A face: its band more than TIP_FACE_RATIO times wider than it is long
     * (tip_find_info's notion; pixels over its rows). A thin tool's point
     * and the hand's top behind it in one band are not (ideal tuning draw
     * 1, a wrench: 306 px over 14.9 rows, 20.5 against 27.8; the end moved
     * 1.37 -> 5.97 cm without this). */
    /* ... and a corner's band: the face holds at least TIP_FACE_RATIO times
     * the walk's own band's nb pixels (a corner's triangle along a direction
     * theta off the face's normal holds band^2 / sin 2 theta of the face's
     * width x band: the further off, the fewer). Real amputated seeds 4-7:
     * 2.7-3.7 times; ideal tuning draws 7 and 11 (grippers, the walk's band
     * on the end-effector already, a side 40 degrees off taken for a face)
     * 1.5 and 1.7 (0.45 -> 1.83 and 1.23 -> 2.63 cm without this). */
    if (!(hypot(su / c - m[0], sv / c - m[1]) > band_px) || nz == 0 || c / (band_px + 1) < TIP_FACE_RATIO * band_px ||
        c < TIP_FACE_RATIO * nb)
        return 0;
    mv_sort_u16(z, nz);
    /* ... and on the walk's own surface: the face's median depth within the
     * walk's seed tolerance (tip_params.seed_tol_mm, noise-scaled) of its
     * band's m[2]. Ideal tuning draw 9: a pencil's point in the band of the
     * hand's top, 96 mm nearer (1.81 -> 13.87 cm, a miss, without this);
     * the real amputated arms' faces 2-6 mm from their corners' bands. */
    const double fz = sorted_median_u16(z, nz);
    if (fabs(fz - m[2]) > tol_mm)
        return 0;
    end[0] = su / c;
    end[1] = sv / c;
    *front_mm = fz;
    end[2] = *front_mm;
    if (nr >= 3) {
        mv_sort_u16(rim, nr);
        end[2] = sorted_median_u16(rim, nr);
    }
    return 1;
}

mv_status tip_find(tip_finder *tf, const mv_image_u16 *depth, const float *u, const float *v, int n,
                   const double dir[2], double radius_px, double tip[3], int *region_px)
{
    tip_info info;
    tip_params p = tf ? tf->p : tip_params_default();
    if (radius_px > 0 && radius_px < p.radius_px)
        p.radius_px = radius_px;
    mv_status s = tip_find_info(tf, depth, u, v, n, dir, &p, tip, &info);
    if (region_px)
        *region_px = info.region_px;
    return s;
}

mv_status tip_find_info(tip_finder *tf, const mv_image_u16 *depth, const float *u, const float *v, int n,
                        const double dir[2], const tip_params *p, double tip[3], tip_info *info)
{
    if (!info)
        return MV_FAIL(MV_ERR_ARG, "tip: need an info");
    memset(info, 0, sizeof *info);
    if (tf && !p)
        p = &tf->p;
    if (p)
        info->gap_px = p->gap_px;
    if (tf && p && !(p->radius_px >= 1 && p->radius_px <= tf->p.radius_px && p->step_mm > 0 && p->band_px >= 0 &&
                     p->leak_frac > 0 && p->leak_frac <= 1 && p->min_radius_px >= 1 && p->slope_steps >= 0 &&
                     p->gap_px >= 0 && p->gap_px <= TIP_MAX_GAP && p->hop_frac >= 0 && p->hop_frac < 1 &&
                     p->hops >= 0 && p->hops <= TIP_MAX_HOPS && p->axis_ratio >= 0))
        return MV_FAIL(MV_ERR_ARG, "tip: a walk's radius must be in 1..%g px (the finder's) and its other "
                                   "parameters as tip_init's (radius %g)", tf->p.radius_px, p->radius_px);
    if (!tf || !tf->seen || !depth || !depth->data || !u || !v || !dir || !tip || depth->width > tf->max_width ||
        depth->height > tf->max_height)
        return MV_FAIL(MV_ERR_ARG, "tip: need a finder, a depth image within its size, particles and outputs");
    const double dn = hypot(dir[0], dir[1]);
    if (n < 1 || !(dn > 0))
        return MV_ERR_STATE;
    double gx = dir[0] / dn, gy = dir[1] / dn;
    const double g0x = gx, g0y = gy; /* far_turn keeps its extreme ahead of the mean along dir */
    const int w = depth->width;
    double cu, cv;
    int tail = 0;
    const double g[2] = {gx, gy};
    mv_status s = walk(tf, p, depth, u, v, n, g, &cu, &cv, &tail, info);
    info->mean[0] = cu;
    info->mean[1] = cv;
    /* far_turn: the queue is in breadth-first order from the seeds (a hop's
     * or a gap's pixels come after the surface they left), so its last pixel
     * ahead of the mean is the farthest through the region. */
    if (s == MV_OK && p->far_turn) {
        for (int i = tail - 1; i >= 0; i--) {
            const double du = tf->queue[i] % w - cu, dv = tf->queue[i] / w - cv, l = hypot(du, dv);
            if (du * gx + dv * gy > 0 && l >= 1.0) {
                gx = du / l;
                gy = dv / l;
                break;
            }
        }
    }
    if (s == MV_OK && p->axis_ratio > 0 && !p->far_turn)
        region_axis(tf, w, tail, p->axis_ratio, p->band_px, p->axis_any, &gx, &gy);
    info->dir[0] = gx;
    info->dir[1] = gy;
    if (s == MV_OK) {
        double best = -INFINITY;
        int at = 0;
        for (int i = 0; i < tail; i++) {
            const double pr = (tf->queue[i] % w - cu) * gx + (tf->queue[i] / w - cv) * gy;
            if (p->far_turn && (tf->queue[i] % w - cu) * g0x + (tf->queue[i] / w - cv) * g0y < 0)
                continue;
            if (pr > best) {
                best = pr;
                at = tf->queue[i];
            }
        }
        /* On the rim: within 1.5 px (a pixel's diagonal) of the disc's edge. */
        info->at_rim = hypot(at % w - cu, at / w - cv) >= info->radius_px - 1.5;
        uint16_t band[TIP_MAX_BAND], rim[TIP_MAX_BAND];
        int nb = 0, nd = 0, nr = 0;
        double su = 0, sv = 0, sq = 0;
        /* The end (tip_info.end): the front row's position along the walk,
         * and sums for the band's depth line against it (positions from
         * the extreme). */
        double nf = 0, sf = 0, zn = 0, zs = 0, zs2 = 0, zz = 0, zsz = 0;
        for (int i = 0; i < tail; i++) {
            const int x = tf->queue[i] % w, y = tf->queue[i] / w;
            if ((x - cu) * gx + (y - cv) * gy < best - p->band_px ||
                (p->far_turn && (x - cu) * g0x + (y - cv) * g0y < 0))
                continue;
            su += x;
            sv += y;
            nb++;
            const uint16_t z = depth->data[(size_t)y * depth->stride + x];
            const double ps = (x - cu) * gx + (y - cv) * gy - best;
            sq += -(x - cu) * gy + (y - cv) * gx;
            if (ps >= -1.0) {
                nf++;
                sf += ps;
            }
            if (z > 0) {
                zn++;
                zs += ps;
                zs2 += ps * ps;
                zz += z;
                zsz += ps * z;
            }
            if (nd < TIP_MAX_BAND)
                band[nd++] = z;
            /* The part's side outline: a region pixel with a 4-neighbour
             * across the walk's direction that is not of the region
             * (another surface, or none); the end's own face, along the
             * direction, is the part's front. */
            const int edge = outline_px(tf, depth, x, y, gx, gy, p->gap_px);
            if (edge && nr < TIP_MAX_BAND)
                rim[nr++] = z;
        }
        if (nd == 0) { /* not reached: the extreme pixel is in its own band */
            s = MV_ERR_STATE;
        } else {
            mv_sort_u16(band, nd);
            tip[0] = su / nb;
            tip[1] = sv / nb;
            tip[2] = sorted_median_u16(band, nd);
            /* A rounded part's surface turns away from the camera at its
             * outline, where it is as deep as the part's axis: the median
             * outline depth is the axis's (the band's own when the outline
             * has fewer than 3 pixels). */
            info->axis_mm = tip[2];
            if (nr >= 3) {
                mv_sort_u16(rim, nr);
                info->axis_mm = sorted_median_u16(rim, nr);
            }
            /* The end: the front row (pixels within 1 px of the extreme,
             * the pixel itself) along the walk, the band's centre across
             * it, and the band's depth line (least squares over its
             * readings) at the front row, shifted by the outline's offset
             * from the band's median. A band of one position along the
             * walk has no line: its median. */
            /* A blunt end's face (a bar's, a box's) reaches past its centre
             * by up to its half-width times the cosine of the angle between
             * the part and the view, which is 1/2 on average over
             * directions: the end is taken a quarter of the band's mean
             * width (pixels over its rows) back from the front row, at most
             * to the band's mean. A thin tool's point is a pixel or two. */
            const double mean_pr = (su / nb - cu) * gx + (sv / nb - cv) * gy;
            double front = best + sf / nf - 0.25 * nb / (p->band_px + 1);
            if (front < mean_pr)
                front = mean_pr;
            const double across = sq / nb;
            info->end[0] = cu + front * gx - across * gy;
            info->end[1] = cv + front * gy + across * gx;
            const double den = zn * zs2 - zs * zs;
            double zend = tip[2];
            if (zn >= 2 && den > 1e-9 * zn * zn) {
                const double b = (zn * zsz - zs * zz) / den, a = (zz - b * zs) / zn;
                zend = a + b * (sf / nf);
            }
            info->end_front_mm = zend;
            info->end[2] = zend + (info->axis_mm - tip[2]);
            /* A band more than TIP_FACE_RATIO times wider than it is long is
             * the face of a thick part (an amputated arm's bar, 34 mm
             * across): its centre is the band's mean, at the outline's
             * depth, as before (on tuning draws 1-100 the end moved the
             * amputated arms' walks 0.3-1 cm farther from the point). */
            if (nb / (p->band_px + 1) >= TIP_FACE_RATIO * p->band_px) {
                info->end[0] = tip[0];
                info->end[1] = tip[1];
                info->end[2] = info->axis_mm;
                info->end_front_mm = tip[2];
            }
            double fe[3], ff;
            if (p->face_turn && face_end(tf, depth, tail, cu, cv, p->band_px, gx, gy, at, tip, nb, p->seed_tol_mm, fe, &ff)) {
                memcpy(info->end, fe, sizeof fe);
                info->end_front_mm = ff;
            }
        }
    }
    unmark(tf, tail);
    info->region_px = tail;
    return s;
}
