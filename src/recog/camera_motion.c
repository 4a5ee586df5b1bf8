/* Camera-motion compensation: a trimmed least-squares affine model of the
 * static scene's image motion per frame pair (camera_motion.h). */
#include "recog/camera_motion.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "common/mv_median.h"

/* Scratch per particle: x, y, then the displacements du, dv, dd. */
enum { S_X, S_Y, S_DU, S_DV, S_DD, S_COUNT };

mv_status cam_motion_init(cam_motion *c, int max_particles, int max_frames)
{
    memset(c, 0, sizeof *c);
    if (max_particles < 1 || max_frames < 1)
        return MV_FAIL(MV_ERR_ARG, "camera motion: need particles and frames (%d, %d)", max_particles, max_frames);
    c->max_particles = max_particles;
    c->max_frames = max_frames;
    c->keep = 0.6;
    c->rounds = 4;
    c->min_rms_px = 0.5;
    c->perspective = 1;
    size_t hist = (size_t)max_particles * (size_t)max_frames;
    c->model = calloc((size_t)max_frames * CAM_MOTION_PARAMS, sizeof *c->model);
    c->res = calloc((size_t)max_particles * (2 + S_COUNT), sizeof *c->res);
    c->u = calloc(hist, sizeof *c->u);
    c->v = calloc(hist, sizeof *c->v);
    c->d = calloc(hist, sizeof *c->d);
    c->depth_ok = calloc((size_t)max_particles, 1);
    if (!c->model || !c->res || !c->u || !c->v || !c->d || !c->depth_ok) {
        cam_motion_destroy(c);
        return MV_FAIL(MV_ERR_NOMEM, "camera motion: no memory for %d particles x %d frames", max_particles,
                       max_frames);
    }
    c->sel = c->res + max_particles;
    return MV_OK;
}

void cam_motion_destroy(cam_motion *c)
{
    if (!c)
        return;
    free(c->model);
    free(c->res);
    free(c->u);
    free(c->v);
    free(c->d);
    free(c->depth_ok);
    memset(c, 0, sizeof *c);
}

static double *scratch(cam_motion *c, int which) { return c->res + (size_t)c->max_particles * (2 + which); }

static double median_of(cam_motion *c, const double *val, const unsigned char *ok, int n)
{
    int m = 0;
    for (int i = 0; i < n; i++)
        if (!ok || ok[i])
            c->sel[m++] = val[i];
    return m ? mv_select_kth(c->sel, m, m / 2) : 0.0;
}

/* Solves the 3x3 system A x = b (A symmetric positive semi-definite) by
 * Gaussian elimination with partial pivoting; 0 when it is near singular. */
static int solve3(double A[3][3], double b[3], double x[3])
{
    double scale = fabs(A[0][0]) + fabs(A[1][1]) + fabs(A[2][2]);
    for (int col = 0; col < 3; col++) {
        int piv = col;
        for (int r = col + 1; r < 3; r++)
            if (fabs(A[r][col]) > fabs(A[piv][col]))
                piv = r;
        if (!(fabs(A[piv][col]) > 1e-12 * scale))
            return 0;
        if (piv != col) {
            for (int k = 0; k < 3; k++) {
                double t = A[col][k];
                A[col][k] = A[piv][k];
                A[piv][k] = t;
            }
            double t = b[col];
            b[col] = b[piv];
            b[piv] = t;
        }
        for (int r = col + 1; r < 3; r++) {
            double f = A[r][col] / A[col][col];
            for (int k = col; k < 3; k++)
                A[r][k] -= f * A[col][k];
            b[r] -= f * b[col];
        }
    }
    for (int r = 2; r >= 0; r--) {
        double s = b[r];
        for (int k = r + 1; k < 3; k++)
            s -= A[r][k] * x[k];
        x[r] = s / A[r][r];
    }
    return 1;
}

/* Solves the n x n system A x = b (n <= CAM_QUAD_UNKNOWNS, row-major A)
 * by Gaussian elimination with partial pivoting; 0 when near singular. */
#define CAM_QUAD_UNKNOWNS 8
static int solve_n(double *A, double *b, double *x, int n)
{
    double scale = 0;
    for (int i = 0; i < n; i++)
        scale += fabs(A[i * n + i]);
    for (int col = 0; col < n; col++) {
        int piv = col;
        for (int r = col + 1; r < n; r++)
            if (fabs(A[r * n + col]) > fabs(A[piv * n + col]))
                piv = r;
        if (!(fabs(A[piv * n + col]) > 1e-12 * scale))
            return 0;
        if (piv != col) {
            for (int k = 0; k < n; k++) {
                double t = A[col * n + k];
                A[col * n + k] = A[piv * n + k];
                A[piv * n + k] = t;
            }
            double t = b[col];
            b[col] = b[piv];
            b[piv] = t;
        }
        for (int r = col + 1; r < n; r++) {
            double f = A[r * n + col] / A[col * n + col];
            for (int k = col; k < n; k++)
                A[r * n + k] -= f * A[col * n + k];
            b[r] -= f * b[col];
        }
    }
    for (int r = n - 1; r >= 0; r--) {
        double sum = b[r];
        for (int k = r + 1; k < n; k++)
            sum -= A[r * n + k] * x[k];
        x[r] = sum / A[r * n + r];
    }
    return 1;
}

/* The 2-D model's displacement at (x, y): affine par[0..5] and the shared
 * perspective terms q[0..1] (in units of the scale s: x / s, y / s). */
static void model_uv(const double *par, const double *q, double s, double x, double y, double *pu, double *pv)
{
    const double xs = x / s, ys = y / s;
    *pu = par[0] + par[1] * x + par[2] * y + s * (q[0] * xs * xs + q[1] * xs * ys);
    *pv = par[3] + par[4] * x + par[5] * y + s * (q[0] * xs * ys + q[1] * ys * ys);
}

/* Refits the image model par[0..5], q[0..1] jointly, the eight parameters
 * of the small-motion projective ("pseudo-perspective") flow
 *   du = a0 + a1 x + a2 y + q0 x^2 + q1 x y,  dv = b0 + b1 x + b2 y + q0 x y + q1 y^2
 * (x, y in units of s), trimmed like fit_trimmed and started from its
 * affine fit. A camera's rotation moves the image by exactly such a flow
 * whatever its focal length: in a wide lens the quadratic part is several
 * pixels at the image's edges for a shake of half a degree, which an affine
 * model leaves in every static particle's track. */
static void fit_quad(cam_motion *c, const double *x, const double *y, const double *du, const double *dv, int n,
                     double s, double *par, double *q)
{
    q[0] = q[1] = 0;
    if (n < 16)
        return;
    int keep = (int)ceil(c->keep * n);
    for (int round = 0; round < c->rounds; round++) {
        for (int i = 0; i < n; i++) {
            double pu, pv;
            model_uv(par, q, s, x[i], y[i], &pu, &pv);
            c->res[i] = (du[i] - pu) * (du[i] - pu) + (dv[i] - pv) * (dv[i] - pv);
            c->sel[i] = c->res[i];
        }
        double limit = mv_select_kth(c->sel, n, keep - 1);
        double A[CAM_QUAD_UNKNOWNS * CAM_QUAD_UNKNOWNS] = {0}, b[CAM_QUAD_UNKNOWNS] = {0}, sol[CAM_QUAD_UNKNOWNS];
        int used = 0;
        for (int i = 0; i < n && used < keep; i++) {
            if (c->res[i] > limit)
                continue;
            const double xs = x[i] / s, ys = y[i] / s;
            /* Unknowns: a0, a1 s, a2 s, b0, b1 s, b2 s, q0 s, q1 s (all px). */
            const double fu[CAM_QUAD_UNKNOWNS] = {1, xs, ys, 0, 0, 0, xs * xs, xs * ys};
            const double fv[CAM_QUAD_UNKNOWNS] = {0, 0, 0, 1, xs, ys, xs * ys, ys * ys};
            for (int a = 0; a < CAM_QUAD_UNKNOWNS; a++) {
                for (int bb = 0; bb < CAM_QUAD_UNKNOWNS; bb++)
                    A[a * CAM_QUAD_UNKNOWNS + bb] += fu[a] * fu[bb] + fv[a] * fv[bb];
                b[a] += fu[a] * du[i] + fv[a] * dv[i];
            }
            used++;
        }
        if (!solve_n(A, b, sol, CAM_QUAD_UNKNOWNS))
            return; /* degenerate layout: the affine fit stays, no perspective terms */
        par[0] = sol[0];
        par[1] = sol[1] / s;
        par[2] = sol[2] / s;
        par[3] = sol[3];
        par[4] = sol[4] / s;
        par[5] = sol[5] / s;
        q[0] = sol[6] / s;
        q[1] = sol[7] / s;
    }
}

/* Fits `ch` channels (1 or 2) of val[ch][i] = p0 + p1 x + p2 y, trimmed:
 * starts at the channels' medians (a pure shift), then `rounds` times keeps
 * the `keep` fraction of the particles with the smallest squared residual
 * (summed over the channels) and refits by least squares. ok[i] = 0 leaves
 * particle i out (NULL: all in). Writes ch * 3 parameters. */
static void fit_trimmed(cam_motion *c, const double *x, const double *y, const double *const *val, int ch,
                        const unsigned char *ok, int n, double *par)
{
    int m = 0;
    for (int i = 0; i < n; i++)
        m += !ok || ok[i];
    for (int k = 0; k < ch; k++) {
        par[3 * k] = median_of(c, val[k], ok, n);
        par[3 * k + 1] = par[3 * k + 2] = 0;
    }
    if (m < 8) /* too few for a model: the median shift */
        return;
    int keep = (int)ceil(c->keep * m);
    if (keep < 6)
        keep = m < 6 ? m : 6;
    for (int round = 0; round < c->rounds; round++) {
        int s = 0;
        for (int i = 0; i < n; i++) {
            double r2 = 0;
            for (int k = 0; k < ch; k++) {
                double e = val[k][i] - (par[3 * k] + par[3 * k + 1] * x[i] + par[3 * k + 2] * y[i]);
                r2 += e * e;
            }
            c->res[i] = r2;
            if (!ok || ok[i])
                c->sel[s++] = r2;
        }
        double limit = mv_select_kth(c->sel, s, keep - 1);
        double A[3][3] = {{0}}, b[2][3] = {{0}};
        int used = 0;
        for (int i = 0; i < n && used < keep; i++) {
            if ((ok && !ok[i]) || c->res[i] > limit)
                continue;
            const double f[3] = {1.0, x[i], y[i]};
            for (int a = 0; a < 3; a++) {
                for (int bb = 0; bb < 3; bb++)
                    A[a][bb] += f[a] * f[bb];
                for (int k = 0; k < ch; k++)
                    b[k][a] += f[a] * val[k][i];
            }
            used++;
        }
        for (int k = 0; k < ch; k++) {
            double Ak[3][3], bk[3], xk[3];
            memcpy(Ak, A, sizeof A);
            memcpy(bk, b[k], sizeof bk);
            if (solve3(Ak, bk, xk)) {
                par[3 * k] = xk[0];
                par[3 * k + 1] = xk[1];
                par[3 * k + 2] = xk[2];
            } else { /* degenerate layout (collinear): the inliers' mean shift */
                par[3 * k] = used ? b[k][0] / used : par[3 * k];
                par[3 * k + 1] = par[3 * k + 2] = 0;
            }
        }
    }
}

void cam_motion_fit(cam_motion *c, const float *u, const float *v, const float *d, int n, int frames, int width,
                    int height)
{
    if (n > c->max_particles)
        n = c->max_particles;
    if (frames > c->max_frames)
        frames = c->max_frames;
    c->cx = 0.5 * (width - 1);
    c->cy = 0.5 * (height - 1);
    c->scale = c->cx > c->cy ? c->cx : c->cy;
    if (!(c->scale > 0))
        c->scale = 1;
    c->steps = frames > 1 ? frames - 1 : 0;
    double *x = scratch(c, S_X), *y = scratch(c, S_Y), *du = scratch(c, S_DU), *dv = scratch(c, S_DV),
           *dd = scratch(c, S_DD);
    unsigned char *ok = c->depth_ok;
    double s2 = 0;
    for (int t = 0; t < c->steps; t++) {
        int nd = 0;
        for (int i = 0; i < n; i++) {
            const size_t a = (size_t)i * frames + t;
            x[i] = u[a] - c->cx;
            y[i] = v[a] - c->cy;
            du[i] = (double)u[a + 1] - u[a];
            dv[i] = (double)v[a + 1] - v[a];
            ok[i] = d && d[a] > 0 && d[a + 1] > 0;
            dd[i] = ok[i] ? (double)d[a + 1] - d[a] : 0.0;
            nd += ok[i];
        }
        double *m = c->model + (size_t)t * CAM_MOTION_PARAMS;
        const double *uv[2] = {du, dv}, *z[1] = {dd};
        fit_trimmed(c, x, y, uv, 2, NULL, n, m);
        m[9] = m[10] = 0;
        if (c->perspective)
            fit_quad(c, x, y, du, dv, n, c->scale, m, m + 9);
        if (nd > 0)
            fit_trimmed(c, x, y, z, 1, ok, n, m + 6);
        else
            m[6] = m[7] = m[8] = 0;
        for (int i = 0; i < n; i++) {
            double pu, pv;
            model_uv(m, m + 9, c->scale, x[i], y[i], &pu, &pv);
            s2 += pu * pu + pv * pv;
        }
    }
    c->rms_px = n > 0 && c->steps > 0 ? sqrt(s2 / ((double)n * c->steps)) : 0.0;
    c->active = c->rms_px >= c->min_rms_px;
}

void cam_motion_predict(const cam_motion *c, int t, double u, double v, double out[3])
{
    const double *m = c->model + (size_t)t * CAM_MOTION_PARAMS;
    const double x = u - c->cx, y = v - c->cy;
    model_uv(m, m + 9, c->scale, x, y, &out[0], &out[1]);
    out[2] = m[6] + m[7] * x + m[8] * y;
}

void cam_motion_apply(cam_motion *c, const float *u, const float *v, const float *d, int n, int frames)
{
    if (n > c->max_particles)
        n = c->max_particles;
    const int steps = frames - 1 < c->steps ? frames - 1 : c->steps;
    for (int i = 0; i < n; i++) {
        const size_t o = (size_t)i * frames;
        const float *pu = u + o, *pv = v + o, *pd = d ? d + o : NULL;
        float *qu = c->u + o, *qv = c->v + o, *qd = c->d + o;
        double su = pu[0], sv = pv[0], sd = pd ? pd[0] : 0;
        qu[0] = pu[0];
        qv[0] = pv[0];
        qd[0] = (float)sd;
        for (int t = 0; t < frames - 1; t++) {
            double g[3] = {0, 0, 0};
            if (t < steps)
                cam_motion_predict(c, t, pu[t], pv[t], g);
            su += (double)pu[t + 1] - pu[t] - g[0];
            sv += (double)pv[t + 1] - pv[t] - g[1];
            if (pd && pd[t] > 0 && pd[t + 1] > 0)
                sd += (double)pd[t + 1] - pd[t] - g[2];
            qu[t + 1] = (float)su;
            qv[t + 1] = (float)sv;
            qd[t + 1] = pd ? (pd[t + 1] > 0 ? (float)sd : 0.0f) : 0.0f;
        }
    }
}
