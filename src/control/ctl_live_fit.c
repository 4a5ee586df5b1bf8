/* The image motion fits of the live MRCP's point sets (ctl_live_internal.h):
 * the least-squares similarity (a frame pair's motion, the kept points'
 * motion, the rigid hold), the turn and shift at a scale the depth gives
 * (the body hold), and the residuals both are tested by. m = a, b, tu, tv:
 * u' = a u - b v + tu, v' = b u + a v + tv. */
#include <math.h>

#include "common/mv_median.h"
#include "control/ctl_live_internal.h"

/* The used points' centroids on both sides and the centred sums the two
 * fits share: sxx = sum |x|^2, sa = sum x.X, sb = sum x^X (x from the
 * first centroid, X from the second). Returns how many are used. */
typedef struct {
    double su0, sv0, su1, sv1;
    double sxx, sa, sb;
} centred_sums;

static int sum_centred(const float *u0, const float *v0, const float *u1, const float *v1, const uint8_t *use, int n,
                       centred_sums *c)
{
    double su0 = 0, sv0 = 0, su1 = 0, sv1 = 0;
    int k = 0;
    for (int i = 0; i < n; i++)
        if (use[i]) {
            su0 += u0[i];
            sv0 += v0[i];
            su1 += u1[i];
            sv1 += v1[i];
            k++;
        }
    if (k < 2)
        return k;
    su0 /= k, sv0 /= k, su1 /= k, sv1 /= k;
    double sxx = 0, sa = 0, sb = 0;
    for (int i = 0; i < n; i++)
        if (use[i]) {
            const double x = u0[i] - su0, y = v0[i] - sv0, X = u1[i] - su1, Y = v1[i] - sv1;
            sxx += x * x + y * y;
            sa += x * X + y * Y;
            sb += x * Y - y * X;
        }
    *c = (centred_sums){su0, sv0, su1, sv1, sxx, sa, sb};
    return k;
}

/* The shift that carries the first centroid onto the second under m's
 * turn and scale. */
static void shift_centroid(const centred_sums *c, double m[4])
{
    m[2] = c->su1 - (m[0] * c->su0 - m[1] * c->sv0);
    m[3] = c->sv1 - (m[1] * c->su0 + m[0] * c->sv0);
}

int ctl_live__fit_similarity(const float *u0, const float *v0, const float *u1, const float *v1, const uint8_t *use,
                             int n, double m[4])
{
    centred_sums c;
    if (sum_centred(u0, v0, u1, v1, use, n, &c) < 2)
        return 0;
    m[0] = c.sxx > 1e-9 ? c.sa / c.sxx : 1.0;
    m[1] = c.sxx > 1e-9 ? c.sb / c.sxx : 0.0;
    shift_centroid(&c, m);
    return 1;
}

int ctl_live__fit_turn(const float *u0, const float *v0, const float *u1, const float *v1, const uint8_t *use, int n,
                       double scale, double m[4])
{
    centred_sums c;
    if (sum_centred(u0, v0, u1, v1, use, n, &c) < 2)
        return 0;
    const double th = c.sa != 0 || c.sb != 0 ? atan2(c.sb, c.sa) : 0.0;
    m[0] = scale * cos(th);
    m[1] = scale * sin(th);
    shift_centroid(&c, m);
    return 1;
}

int ctl_live__fit_shift(const float *u0, const float *v0, const float *u1, const float *v1, const uint8_t *use,
                        int n, double scale, double m[4])
{
    centred_sums c;
    if (sum_centred(u0, v0, u1, v1, use, n, &c) < 2)
        return 0;
    m[0] = scale;
    m[1] = 0.0;
    shift_centroid(&c, m);
    return 1;
}

double ctl_live__similarity_residual(const double m[4], float u0, float v0, float u1, float v1)
{
    return hypot(m[0] * u0 - m[1] * v0 + m[2] - u1, m[1] * u0 + m[0] * v0 + m[3] - v1);
}

double ctl_live__residual_median(const double m[4], const float *u0, const float *v0, const float *u1,
                                 const float *v1, const uint8_t *use, int n, double *r, double *scratch)
{
    int k = 0;
    for (int i = 0; i < n; i++)
        if (use[i]) {
            const double e = ctl_live__similarity_residual(m, u0[i], v0[i], u1[i], v1[i]);
            if (r)
                r[i] = e;
            scratch[k++] = e;
        }
    return mv_median_sort(scratch, k);
}
