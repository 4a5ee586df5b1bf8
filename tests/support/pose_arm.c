#include "pose_arm.h"

#include <math.h>

static void project(const double p[3], double f_px, double *S)
{
    const double depth = 1.0 + p[1];
    S[0] = 320 + f_px * p[0] / depth;
    S[1] = 240 - f_px * (p[2] - 0.1) / depth;
    S[2] = 1000 * depth;
}

void tu_pose_arm(const double q[5], double f_px, double bias_m, double S[6], double dir[3])
{
    const double L[2] = {0.30, 0.25}, E = 0.15, back = 0.10, off = 0.02;
    double r = 0, z = 0, th = 0;
    for (int i = 0; i < 2; i++) {
        th += q[i + 1];
        r += L[i] * cos(th);
        z += L[i] * sin(th);
    }
    th += q[3];
    const double c0 = cos(q[0]), s0 = sin(q[0]);
    /* the end part's axis, and a unit normal in the arm's plane, rolled by q[4] about the axis */
    const double ax[3] = {cos(th) * c0, cos(th) * s0, sin(th)};
    const double n1[3] = {-sin(th) * c0, -sin(th) * s0, cos(th)}, n2[3] = {-s0, c0, 0};
    const double w[3] = {r * c0, r * s0, z}; /* the wrist */
    double tip[3], seen[3], sec[3];
    for (int k = 0; k < 3; k++) {
        tip[k] = w[k] + E * ax[k];
        seen[k] = tip[k] - bias_m * ax[k];
        sec[k] = tip[k] - back * ax[k] + off * (cos(q[4]) * n1[k] + sin(q[4]) * n2[k]);
        if (dir)
            dir[k] = tip[k] - sec[k];
    }
    project(seen, f_px, S);
    project(sec, f_px, S + 3);
}

double tu_angle_deg(const double a[3], const double b[3])
{
    const double cx = a[1] * b[2] - a[2] * b[1], cy = a[2] * b[0] - a[0] * b[2], cz = a[0] * b[1] - a[1] * b[0];
    return atan2(sqrt(cx * cx + cy * cy + cz * cz), a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) * 180 / M_PI;
}
