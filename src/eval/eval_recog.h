/* Evaluation of self-recognition against the simulator's ground truth
 * (paper, sec. IV-A and Fig. 5): never on the control path, only after
 * recog_run, on the state of the last exploration frame.
 *
 *  ee_error_cm  3-D distance between the MRCP back-projected with the
 *               camera's pinhole model (its u, v and mean depth at the last
 *               frame) and the true end-effector point (sim_gt_ee), cm;
 *  region_hit   the MRCP is "inside" the true end-effector region: some
 *               pixel within region_radius_px (3) of the MRCP's (u, v) at
 *               the last frame shows the end-effector region of the driven
 *               arm (the whole tool; with no tool, hand and fingers; when
 *               amputated, the last link);
 *  body_precision, body_recall  of the control points against the driven
 *               arm's body: over the coarse particles, a particle is on the
 *               body when a pixel within EVAL_BODY_RADIUS_PX (2) of its
 *               last-frame position shows that arm (corners lie on
 *               silhouettes); precision = control points on the body / control
 *               points, recall = control points on the body / particles on
 *               the body. */
#ifndef MV_EVAL_EVAL_RECOG_H
#define MV_EVAL_EVAL_RECOG_H

#include "control/ctl_cell.h"
#include "eval/eval_world.h"
#include "recog/recog.h"

typedef struct {
    double ee_error_cm;
    double ee_error_px;       /* 2-D, at the last frame */
    int region_hit;
    double body_precision;    /* NaN when there are no control points */
    double body_recall;       /* NaN when no particle is on the body */
    int body_particles;       /* coarse particles on the driven arm */
    double ee_true[3];        /* u px, v px, depth mm of the true end-effector */
    double mrcp_cam_m[3];     /* the back-projected MRCP, camera frame, m */
    double top_on_ee;         /* fraction of the top-K particles on the end-effector region */
} eval_recog_result;

#define EVAL_REGION_RADIUS_PX 3
#define EVAL_BODY_RADIUS_PX 2

/* On the cell's current frame (its depth says where the camera saw
 * something). MV_ERR_UNSUPPORTED without a simulator. */
mv_status eval_recog(const ctl_cell *cell, const eval_world *w, int arm, const recog_result *res,
                     eval_recog_result *out);

/* The frame-0 MRCP (res->mrcp0, which every goal after a reset seeds the
 * live points on) against the true end-effector ee0 taken on the first
 * frame, before the exploration moved the arm: the 3-D distance, cm, and
 * the image distance, px (NaN without depth at mrcp0). */
void eval_recog_first(const eval_world *w, const sim_point *ee0, const recog_result *res, double *cm, double *px);

#endif
