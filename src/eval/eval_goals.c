#include "eval/eval_goals.h"

#include <math.h>

void eval_goal_make(const eval_world *w, const sim_point *ee, int k, double radius_m, eval_goal *out)
{
    static const double AZ_DEG[3] = {-45.0, 0.0, 45.0};
    static const double EL_DEG[3] = {0.0, 30.0, 60.0};
    const double az = AZ_DEG[k % 3] * M_PI / 180.0, el = EL_DEG[(k / 3) % 3] * M_PI / 180.0;
    /* Inward: from the end-effector horizontally toward the base (the arm's
     * base is the world origin); left: inward turned 90 deg about z. */
    const sim_params *sp = sim_get_params(w->sim);
    double in[2] = {sp->arm.base[0] - ee->world[0], sp->arm.base[1] - ee->world[1]};
    double n = hypot(in[0], in[1]);
    if (n < 1e-9) {
        in[0] = -1.0;
        in[1] = 0.0;
    } else {
        in[0] /= n;
        in[1] /= n;
    }
    const double left[2] = {-in[1], in[0]};
    const double h = cos(el) * radius_m;
    out->world[0] = ee->world[0] + h * (cos(az) * in[0] + sin(az) * left[0]);
    out->world[1] = ee->world[1] + h * (cos(az) * in[1] + sin(az) * left[1]);
    out->world[2] = ee->world[2] + sin(el) * radius_m;
    out->az_deg = AZ_DEG[k % 3];
    out->el_deg = EL_DEG[(k / 3) % 3];
    sim_point p;
    sim_gt_project(w->sim, out->world, &p);
    out->cam[0] = p.u;
    out->cam[1] = p.v;
    out->cam[2] = p.depth_m * 1e3;
}

int eval_goal_in_image(int width, int height, const double cam[3], double margin_px)
{
    return cam[0] >= margin_px && cam[1] >= margin_px && cam[0] <= width - 1 - margin_px &&
           cam[1] <= height - 1 - margin_px && cam[2] > 0;
}

double eval_dist_cm(const double a[3], const double b[3])
{
    return 100.0 * sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
}
