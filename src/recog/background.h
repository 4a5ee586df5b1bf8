/* The static scene's depth, for telling a body point from texture that
 * slides over the static scene (issue 14: the gripper's moving shadow on
 * the table, a highlight, a reflection).
 *
 * The arm only ever hides the background by being nearer than it, so the
 * farthest reading a pixel gives over the stored exploration frames is the
 * static scene's depth there (wherever the background was seen at least
 * once). A shadow or any texture sliding over a static surface lies ON that
 * surface: at the pixel where its particle is in frame t, frame t's depth
 * is the background's, within the sensor's noise. A body point occludes:
 * it is nearer than the background by more than the noise.
 *
 * The test is scale-free: the tolerance is a multiple of the depth noise
 * measured on the run's own static pixels (recog_result.depth_noise_mm),
 * so another sensor, another distance or another unit of depth moves the
 * noise and the tolerance alike, and what is counted is a fraction of the
 * particle's own frames. The multiple is the bias of the farthest of N
 * Gaussian readings (about sqrt(2 ln N) noise deviations, N the frames),
 * that of the nearest of the 9 readings the test takes (sqrt(2 ln 9)), and
 * `margin` deviations more.
 *
 * Memory: bg_init takes one depth image; bg_build, bg_on_at and
 * bg_on_fraction allocate nothing. */
#ifndef MV_RECOG_BACKGROUND_H
#define MV_RECOG_BACKGROUND_H

#include <stdint.h>

#include "common/mv_status.h"
#include "recog/frame_store.h"

typedef struct {
    uint16_t *far_mm;  /* owned: max_width * max_height, the farthest reading (0: never a reading) */
    int max_width, max_height;
    int width, height; /* of the frames it was built from */
    int frames;        /* frames it was built from (0: not built) */
} recog_background;

mv_status bg_init(recog_background *b, int max_width, int max_height);
void bg_destroy(recog_background *b); /* accepts NULL and a zeroed one */

/* The farthest non-zero reading of every pixel over the store's frames. */
void bg_build(recog_background *b, const frame_store *fs);

/* The tolerance, mm, within which a reading lies on the background:
 * (sqrt(2 ln frames) + sqrt(2 ln 9) + margin) times noise_mm. */
double bg_tolerance_mm(const recog_background *b, double noise_mm, double margin);

/* Whether a reading z (mm, > 0) at pixel (x, y) lies on the static scene
 * there: no nearer than the farthest reading less tol_mm. 1: on it; 0:
 * nearer (a body point occludes it); -1: no background known there (outside
 * the frames it was built from, or never a reading). */
int bg_on_at(const recog_background *b, int x, int y, int z, double tol_mm);

/* The fraction of the track's frames (u[t], v[t] in px, t < frames) at
 * which it lies on the background: the nearest reading within 1 px of it
 * in frame t is no nearer than the background there less tol_mm. The
 * nearest of the 3 x 3 readings, so a body point on its silhouette (the
 * depth image is registered to a pixel or so) still counts as the body.
 * Frames without a reading or without background there are not counted;
 * *counted gets how many were. */
double bg_on_fraction(const recog_background *b, const frame_store *fs, const float *u, const float *v,
                      int frames, double tol_mm, int *counted);

#endif
