/* The reaching goals (paper, sec. IV-B "3D point reaching"): 9 points at
 * about 15 cm from the end-effector's initial position, 3 azimuths x 3
 * elevations, handed to the controller in camera coordinates (u px, v px,
 * depth mm) only. The 3-D points come from ground truth and stay with the
 * evaluation, which measures the final 3-D error against them. */
#ifndef MV_EVAL_EVAL_GOALS_H
#define MV_EVAL_EVAL_GOALS_H

#include "eval/eval_world.h"

#define EVAL_MAX_GOALS 9

typedef struct {
    double world[3];  /* m: the 3-D goal (evaluation only) */
    double cam[3];    /* what the controller gets: u px, v px, depth mm */
    double az_deg, el_deg;
} eval_goal;

/* Goal k (0..8) of the set around the true end-effector `ee` of the driven
 * arm, at radius_m. Azimuth is measured about the vertical from the
 * direction pointing from the end-effector back over the base (-45, 0, 45
 * deg), elevation from the horizontal (0, 30, 60 deg): the half-space of
 * points above the table and inside the arm's reach, which the camera, looking
 * down at the arm from the front, sees. Projected with the last render's
 * camera (sim_gt_project). */
void eval_goal_make(const eval_world *w, const sim_point *ee, int k, double radius_m, eval_goal *out);

/* Whether (u, v) lies inside a width x height image with margin_px to
 * spare, with a depth. */
int eval_goal_in_image(int width, int height, const double cam[3], double margin_px);

/* The distance between two 3-D points given in metres, in centimetres: how
 * every reaching evaluation states its errors. */
double eval_dist_cm(const double a[3], const double b[3]);

#endif
