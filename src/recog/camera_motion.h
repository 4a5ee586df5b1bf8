/* Camera-motion compensation from the tracks alone (no ground truth, no
 * calibration). A handheld or shaking camera moves every particle by the
 * image motion of the static scene, a component common to all of them and
 * independent of the actions; it lowers every responsiveness score and blurs
 * the ranking. Most coarse particles lie on the static table and clutter, so
 * per frame pair t -> t+1 a robust global model of that motion is fitted to
 * the coarse survivors:
 *   du = a0 + a1 x + a2 y,  dv = b0 + b1 x + b2 y   (2-D affine: shift, roll,
 *        zoom and the first-order perspective of a near-planar scene),
 *        plus q0 (x^2, x y) and q1 (x y, y^2), the second-order terms a
 *        rotating camera's flow has whatever its focal length (the 8-parameter
 *        pseudo-perspective flow; a 0.5 deg shake in a 90 deg lens moves the
 *        edges ~5 px more than the centre, which an affine model leaves in),
 *   dd = c0 + c1 x + c2 y                              (depth, mm: the camera's
 *        translation along and rotation about its axes, seen on the table),
 * with (x, y) the particle's position at frame t less the image centre. The
 * fit is trimmed least squares: started at the median displacement, then a
 * few rounds that keep the `keep` fraction of particles nearest the current
 * model (the moving arm, tracking failures and parallax outliers fall out)
 * and refit. A shift alone (the median) misses roll: 0.3 deg about the
 * optical axis moves the image corners ~1.5 px against each other, as much as
 * the arm's small actions.
 *
 * cam_motion_apply then rewrites any stage's histories as
 *   S'(0) = S(0),  S'(t+1) = S'(t) + dS(t) - model_t(S(t)),
 * so the scorer sees each particle's motion relative to the static scene.
 * The fine stage's particles sit mostly on the arm: it reuses the coarse
 * stage's models. A camera found still (rms_px below min_rms_px) is left
 * alone: the tracks are scored as they are, bit for bit. Memory: everything at init; fit and apply never allocate. */
#ifndef MV_RECOG_CAMERA_MOTION_H
#define MV_RECOG_CAMERA_MOTION_H

#include "common/mv_status.h"

#define CAM_MOTION_PARAMS 11 /* a0..a2, b0..b2, c0..c2, q0, q1 */

typedef struct {
    int max_particles, max_frames;
    double keep;         /* fraction of particles kept by each trimming round (0.6) */
    int rounds;          /* trimming rounds after the median start (4) */
    double cx, cy;       /* image centre the model's (x, y) are taken from */
    double scale;        /* px: the perspective terms' unit (half the larger image side) */
    int perspective;     /* 1: the image model also has the pseudo-perspective terms q0, q1
                            (a rotating wide lens's flow is quadratic at the edges); 0: affine (1) */
    int steps;           /* models fitted (frames - 1), 0 before the first fit */
    double rms_px;       /* RMS of the models' predicted 2-D displacement over the fitted
                            particles and steps: the camera's own image motion, px per step */
    double min_rms_px;   /* the models are used only when rms_px reaches this (0.5): measured
                            0.006-0.007 px on the fixed-camera scenarios (tracking noise), 7.7 on
                            handheld.ini, so a fixed camera's tracks are scored as they are */
    int active;          /* the last fit's rms_px >= min_rms_px */
    double *model;       /* max_frames * CAM_MOTION_PARAMS */
    double *res, *sel;   /* max_particles: residuals, and a scratch copy for the selection */
    float *u, *v, *d;    /* max_particles * max_frames: compensated histories, particle-major */
    unsigned char *depth_ok; /* max_particles: the step's depth pair is valid */
} cam_motion;

mv_status cam_motion_init(cam_motion *c, int max_particles, int max_frames);
void cam_motion_destroy(cam_motion *c); /* accepts a zeroed one */

/* Fits one model per step to n particle-major histories (frames each; depth
 * 0 = no reading, left out of the depth fit). width, height: the image's. */
void cam_motion_fit(cam_motion *c, const float *u, const float *v, const float *d, int n, int frames, int width,
                    int height);

/* Writes the compensated histories of n particles into c->u, c->v, c->d,
 * using the fitted models (frames must equal the fit's). Depth 0 stays 0. */
void cam_motion_apply(cam_motion *c, const float *u, const float *v, const float *d, int n, int frames);

/* The model's predicted displacement at (u, v) for step t. */
void cam_motion_predict(const cam_motion *c, int t, double u, double v, double out[3]);

#endif
