/* Ground truth for evaluation and tests: the true end-effector, label
 * predicates, projection with the last render's camera, back-projection
 * from the noise-free z-buffer, anchors and part poses. */
#include "sim_ode/sim_internal.h"

#include <math.h>
#include <string.h>

static int arm_ok(const sim_world *w, int arm) { return w && arm >= 0 && arm < SIM_MAX_ARMS && w->arm[arm].enabled; }

void sim_gt_project(const sim_world *w, const double world[3], sim_point *out)
{
    sim_camera_project(&w->cam.pose, &w->p.camera, world, out);
}

mv_status sim_gt_ee(const sim_world *w, int arm, sim_point *out)
{
    if (!arm_ok(w, arm) || !out)
        return MV_FAIL(MV_ERR_ARG, "no arm %d, or NULL output", arm);
    const sim_arm *a = &w->arm[arm];
    sim_pose pose;
    sim_arm_part_pose(a, a->ee_part, &pose);
    double p[3];
    sim_pose_apply(&pose, a->ee_local, p);
    sim_gt_project(w, p, out);
    return MV_OK;
}

int sim_gt_label_is_ee(const sim_world *w, int arm, uint8_t label)
{
    if (!arm_ok(w, arm) || sim_label_arm(label) != arm)
        return 0;
    const sim_arm *a = &w->arm[arm];
    int part = sim_label_part(label);
    if (a->p.amputate == 1)
        return part == SIM_PART_WRIST;
    if (a->p.amputate == 2)
        return part == SIM_PART_FOREARM;
    if (a->p.tool != SIM_TOOL_NONE)
        return part == SIM_PART_TOOL;
    return part == SIM_PART_HAND || part == SIM_PART_FINGER_L || part == SIM_PART_FINGER_R;
}

int sim_gt_label_is_body(const sim_world *w, int arm, uint8_t label)
{
    return arm_ok(w, arm) && sim_label_arm(label) == arm && sim_arm_part_present(&w->arm[arm], sim_label_part(label));
}

static mv_status pixel_of(const sim_world *w, double u, double v, int *x, int *y)
{
    const sim_camera_params *c = &w->p.camera;
    *x = (int)lround(u);
    *y = (int)lround(v);
    if (!w->rendered)
        return MV_FAIL(MV_ERR_STATE, "nothing rendered yet");
    if (*x < 0 || *y < 0 || *x >= c->width || *y >= c->height)
        return MV_FAIL(MV_ERR_ARG, "pixel (%g, %g) outside the image", u, v);
    return MV_OK;
}

mv_status sim_gt_backproject(const sim_world *w, double u, double v, double world[3])
{
    if (!w || !world)
        return MV_FAIL(MV_ERR_ARG, "NULL world or output");
    int x, y;
    mv_status s = pixel_of(w, u, v, &x, &y);
    if (s != MV_OK)
        return s;
    double z = sim_render_depth_at(w, x, y);
    if (z <= 0)
        return MV_ERR_STATE; /* nothing there: an expected answer, not logged */
    const sim_camera_params *c = &w->p.camera;
    double cam[3] = {(u - c->cx) / c->fx * z, (v - c->cy) / c->fy * z, z};
    sim_pose_apply_inv(&w->cam.pose, cam, world);
    return MV_OK;
}

mv_status sim_gt_anchor_at(const sim_world *w, double u, double v, sim_anchor *out)
{
    if (!out)
        return MV_FAIL(MV_ERR_ARG, "NULL output");
    double p[3];
    mv_status s = sim_gt_backproject(w, u, v, p);
    if (s != MV_OK)
        return s;
    int x = (int)lround(u), y = (int)lround(v);
    uint8_t label = w->frame[4 * ((size_t)y * (size_t)w->p.camera.width + (size_t)x) + 3];
    out->arm = sim_label_arm(label);
    out->part = sim_label_part(label);
    if (out->arm < 0) {
        out->part = -1;
        memcpy(out->local, p, sizeof out->local);
        return MV_OK;
    }
    sim_pose pose;
    sim_arm_part_pose(&w->arm[out->arm], out->part, &pose);
    sim_pose_apply_inv(&pose, p, out->local);
    return MV_OK;
}

void sim_gt_anchor_project(const sim_world *w, const sim_anchor *a, sim_point *out)
{
    double p[3];
    if (a->arm < 0 || !arm_ok(w, a->arm)) {
        memcpy(p, a->local, sizeof p);
    } else {
        sim_pose pose;
        sim_arm_part_pose(&w->arm[a->arm], a->part, &pose);
        sim_pose_apply(&pose, a->local, p);
    }
    sim_gt_project(w, p, out);
}

mv_status sim_gt_part_pose(const sim_world *w, int arm, int part, double pos[3], double rot[9])
{
    /* Asking whether a part exists is a normal query: not logged. */
    if (!arm_ok(w, arm) || !sim_arm_part_present(&w->arm[arm], part))
        return MV_ERR_ARG;
    sim_pose pose;
    sim_arm_part_pose(&w->arm[arm], part, &pose);
    if (pos)
        memcpy(pos, pose.p, sizeof pose.p);
    if (rot)
        memcpy(rot, pose.R, sizeof pose.R);
    return MV_OK;
}

uint8_t sim_gt_label_at(const sim_world *w, double u, double v)
{
    int x = (int)lround(u), y = (int)lround(v);
    if (x < 0 || y < 0 || x >= w->p.camera.width || y >= w->p.camera.height)
        return SIM_LABEL_BACKGROUND;
    return w->frame[4 * ((size_t)y * (size_t)w->p.camera.width + (size_t)x) + 3];
}

mv_status sim_gt_labels(const sim_world *w, uint8_t *label)
{
    if (!w || !label)
        return MV_FAIL(MV_ERR_ARG, "need a world and a label buffer");
    size_t n = (size_t)w->p.camera.width * (size_t)w->p.camera.height;
    for (size_t i = 0; i < n; i++)
        label[i] = w->frame[4 * i + 3];
    return MV_OK;
}
