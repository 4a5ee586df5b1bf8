#include "eval/eval_recog.h"

#include <math.h>
#include <string.h>

/* What the helpers below read: the frame the camera gave, the world behind it. */
typedef struct {
    const ctl_cell *cell;
    const eval_world *world;
} judge;


/* The label seen at pixel (x, y) of the last render: only where the camera
 * had a depth reading, since the simulator reports (and logs) an error where
 * the pixel shows nothing. -1 when unknown or off the image. */
static int label_at(const judge *j, int x, int y)
{
    if (x < 0 || y < 0 || x >= j->cell->width || y >= j->cell->height)
        return -1;
    if (j->cell->depth_mm[(size_t)y * j->cell->width + x] == 0)
        return -1;
    sim_anchor a;
    if (sim_gt_anchor_at(j->world->sim, x, y, &a) != MV_OK)
        return -1;
    if (a.arm < 0)
        return SIM_LABEL_BACKGROUND;
    return SIM_LABEL_ARM0 + a.arm * SIM_LABEL_ARM_STRIDE + a.part;
}

static int pixel_is_ee(const judge *j, int arm, double u, double v)
{
    int l = label_at(j, (int)lround(u), (int)lround(v));
    return l >= 0 && sim_gt_label_is_ee(j->world->sim, arm, (uint8_t)l);
}

static int near_ee(const judge *j, int arm, double u, double v, int radius)
{
    int cx = (int)lround(u), cy = (int)lround(v);
    for (int dy = -radius; dy <= radius; dy++)
        for (int dx = -radius; dx <= radius; dx++)
            if (dx * dx + dy * dy <= radius * radius && pixel_is_ee(j, arm, cx + dx, cy + dy))
                return 1;
    return 0;
}

/* A particle is on the body when a pixel within EVAL_BODY_RADIUS_PX of its
 * position shows the arm: corners sit on silhouettes, half on the arm. */
static int near_body(const judge *j, int arm, double u, double v)
{
    int cx = (int)lround(u), cy = (int)lround(v), r = EVAL_BODY_RADIUS_PX;
    for (int dy = -r; dy <= r; dy++)
        for (int dx = -r; dx <= r; dx++) {
            if (dx * dx + dy * dy > r * r)
                continue;
            int l = label_at(j, cx + dx, cy + dy);
            if (l >= 0 && sim_gt_label_is_body(j->world->sim, arm, (uint8_t)l))
                return 1;
        }
    return 0;
}

/* An MRCP (u px, v px, depth mm) against the true end-effector ee: back-
 * projected with the simulated camera's pinhole model into cam (camera
 * frame, m), the 3-D distance in cm (NaN without depth) and the image
 * distance in px. */
static void point_error(const sim_camera_params *c, const double s[3], const sim_point *ee, double cam[3], double *cm,
                        double *px)
{
    const double z = s[2] * 1e-3;
    cam[0] = (s[0] - c->cx) * z / c->fx;
    cam[1] = (s[1] - c->cy) * z / c->fy;
    cam[2] = z;
    double e2 = 0;
    for (int d = 0; d < 3; d++)
        e2 += (cam[d] - ee->cam[d]) * (cam[d] - ee->cam[d]);
    *cm = z > 0 ? 100.0 * sqrt(e2) : NAN;
    *px = hypot(s[0] - ee->u, s[1] - ee->v);
}

mv_status eval_recog(const ctl_cell *cell, const eval_world *w, int arm, const recog_result *res,
                     eval_recog_result *out)
{
    if (!cell || !w || !res || !out)
        return MV_FAIL(MV_ERR_ARG, "need a cell, a world, a result and an output");
    const judge jj = {cell, w}, *j = &jj;
    memset(out, 0, sizeof *out);
    out->ee_error_cm = out->ee_error_px = out->body_precision = out->body_recall = NAN;
    if (!w->sim)
        return MV_FAIL(MV_ERR_UNSUPPORTED, "evaluation needs the simulator's ground truth");
    const sim_camera_params *c = &sim_get_params(w->sim)->camera;
    sim_point ee;
    mv_status s = sim_gt_ee(w->sim, arm, &ee);
    if (s != MV_OK)
        return s;
    out->ee_true[0] = ee.u;
    out->ee_true[1] = ee.v;
    out->ee_true[2] = ee.depth_m * 1e3;

    if (res->top_n > 0) {
        point_error(c, res->mrcp, &ee, out->mrcp_cam_m, &out->ee_error_cm, &out->ee_error_px);
        out->region_hit = near_ee(j, arm, res->mrcp[0], res->mrcp[1], EVAL_REGION_RADIUS_PX);
        int on = 0;
        for (int i = 0; i < res->top_n; i++)
            on += pixel_is_ee(j, arm, res->top[i].u_px, res->top[i].v_px);
        out->top_on_ee = (double)on / res->top_n;
    }

    int body = 0, ctrl = 0, ctrl_body = 0;
    for (int i = 0; i < res->particles_coarse; i++) {
        const recog_particle *p = &res->coarse[i];
        int on = near_body(j, arm, p->u_px, p->v_px);
        body += on;
        if (p->cluster >= 0) {
            ctrl++;
            ctrl_body += on;
        }
    }
    out->body_particles = body;
    if (ctrl > 0)
        out->body_precision = (double)ctrl_body / ctrl;
    if (body > 0)
        out->body_recall = (double)ctrl_body / body;
    return MV_OK;
}

void eval_recog_first(const eval_world *w, const sim_point *ee0, const recog_result *res, double *cm, double *px)
{
    *cm = *px = NAN;
    if (!w || !w->sim || !ee0 || !res || res->top_n < 1)
        return;
    double m[3];
    point_error(&sim_get_params(w->sim)->camera, res->mrcp0, ee0, m, cm, px);
}
