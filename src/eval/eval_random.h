/* Randomised scenes (issue 13): one documented distribution of cells that
 * nobody tuned on (scenarios/README.md, "Random scenes"), drawn from a seed.
 *
 * eval_random_draw fills one scene's parameters from a stream seeded by the
 * scene's seed; a draw whose end-effector is out of view or hidden at the
 * first frame (eval_random_visible, ground truth) is drawn again from the
 * same stream, so scene S is the same on every machine. The scene is handed
 * to the commands as an INI file (eval_random_write_ini) so that every run
 * is the program's own `recognize` or `reach`. */
#ifndef MV_EVAL_EVAL_RANDOM_H
#define MV_EVAL_EVAL_RANDOM_H

#include <stdint.h>
#include <stdio.h>

#include "common/mv_rng.h"
#include "common/mv_status.h"
#include "sim_ode/sim.h"

typedef struct {
    double azimuth_deg, elevation_deg, distance_m, roll_deg; /* the camera on its shell */
    double eye[3], target[3], up[3];                        /* m: the pose those give */
    int width, height;                                      /* px */
    double hfov_deg, f_px;                                  /* fx = fy from the field of view */
    const char *tool;                                       /* none, pencil, marker, wrench, pliers */
    int amputate;                                           /* 0, 1, 2 (then no tool) */
    double light[3], ambient;
    double pixel_noise, depth_noise_mm, act_noise;
    double shake_rot_deg, shake_trans_mm;
    int distractor;                                         /* 1 in a third of the scenes */
    const char *distractor_tool;
    int clutter, steps;
    /* The cell's realism (issue 14), drawn from a second stream of the seed
     * (eval_random_draw_cell) so that the scenes above stay the same: */
    const char *profile;                                    /* ideal, sr300, d435 */
    int real;                                               /* 1: look = real, shadows = 1, servo_model = position */
} eval_random_scene;

/* Which cells the draws are in: the ideal one (issue 13's acceptance), the
 * realistic one (every scene with look = real, shadows, position servos and
 * the SR300 or D435 profile, one in two), or either, one in two. */
typedef enum { EVAL_CELL_IDEAL, EVAL_CELL_REAL, EVAL_CELL_MIXED } eval_random_cell;

/* The centre of the camera's shell: between the arm's base and its
 * end-effector at the start pose (0.31, 0, 0.16) m. */
extern const double EVAL_RANDOM_CENTRE[3];
#define EVAL_RANDOM_VISIBLE_PX 4 /* the end-effector region must show within this of its projection */

/* One draw from the stream. */
void eval_random_draw(mv_rng *rng, eval_random_scene *s);
/* The realism of one scene, from its own stream (mv_rng_seed2(seed, 14)):
 * ideal leaves the scene as eval_random_draw made it. */
void eval_random_draw_cell(mv_rng *rng, eval_random_cell cell, eval_random_scene *s);
/* The scene as a scenario INI file ([scene] seed = seed). */
void eval_random_write_ini(FILE *f, uint64_t seed, const eval_random_scene *s);
/* Renders frame 0 of the cell `p` and says whether the driven arm's true
 * end-effector projects inside the image (EVAL_RANDOM_VISIBLE_PX from its
 * border, in front of the camera) with its region showing within
 * EVAL_RANDOM_VISIBLE_PX of it. A cell the simulator cannot build (no
 * place in view for its clutter) is not visible. */
mv_status eval_random_visible(const sim_params *p, int *visible);

#endif
