/* The tip of the responsive part: where the MRCP's surface ends.
 *
 * Responsiveness grows with the distance from the joints that move a part
 * (paper, "Handling rigid objects": the far end of a rod is the most
 * responsive), so the most responsive point of the end link is its extreme
 * point away from the rest of the body. The particles cannot sit there: a
 * pencil's cone, a marker's felt tip or a fingertip is a few pixels of
 * nearly uniform colour against the table, and their tracks are lost (in
 * the simulator most fine-grid points within 12 px of a marker's tip end
 * "did not converge" within two frames). The mean of the particles that do
 * survive sits centimetres back along the part.
 *
 * tip_find walks the rest of the way on the depth image, which needs no
 * texture: it grows the region of pixels connected to the particles through
 * depth steps of at most step_mm between 4-neighbours (one surface; the
 * table behind a tool is centimetres away), within radius_px of the
 * particles' mean (less when it leaks, see leak_frac), and returns the mean position and median depth of the
 * region's pixels within band_px of its extreme point along `dir`, the
 * direction in which responsiveness grows (the caller's: from the body's
 * centre towards the particles at recognition, and from the particles'
 * mean towards the last tip while servoing).
 *
 * Memory: tip_init takes a visited mask and a queue for the largest image;
 * tip_find allocates nothing. */
#ifndef MV_RECOG_TIP_H
#define MV_RECOG_TIP_H

#include <stdint.h>

#include "common/mv_image.h"
#include "common/mv_status.h"

typedef struct {
    double step_mm;   /* neighbours join when their depths differ by at most this (6: four times the
                         simulated sensor's 1.5 mm noise, a fifth of a tool's height above the table) */
    double radius_px; /* the region stays within this of the particles' mean (160: a wrench's
                         survivors sit up to ~120 px back on its handle) */
    double band_px;   /* the tip: the mean of the region's pixels within this of the extreme
                         projection (8: the end of a blunt part is a face, and its centre is the
                         point to give; 10 seeds, median cm at 2 -> 8 px: amputated forearm
                         1.76 -> 0.87, wrench 0.57 -> 0.88, marker 0.21 -> 0.51, pencil 0.11
                         -> 0.45) */
    double seed_tol_mm; /* only particles within this of the particles' median depth seed the
                           region (15) */
    double leak_frac; /* a region filling more than this fraction of its disc has run onto a large
                         surface (the amputated arm's base joins the table): the walk is redone
                         with half the radius (0.5) */
    double min_radius_px; /* ... down to this radius (40) */
    double slope_steps; /* > 0: a neighbour beyond step_mm still joins when the pixel behind
                           predicts it within step_mm (an evenly sloping surface, a pencil seen
                           end-on) and that slope is at most slope_steps steps per pixel (steeper
                           is an edge); 0: steps alone (0; the recogniser sets 4) */
    int gap_px;         /* > 0: the walk crosses holes (pixels without a reading) of up to this many
                           pixels in a row, and diagonals where a pixel between is a hole; a
                           particle on a hole seeds from the nearest reading within it. 0: holes
                           stop the walk (0; the recogniser sets it from the holes it measures,
                           0 where every pixel has a reading, and the servo's live walk takes the
                           gap recognition's walk crossed: ctl_live_set_tip_gap) */
    double hop_frac;    /* > 0: when the surface ends, the walk may step once more from its forward
                           band (the pixels within band_px of its extreme) onto a neighbouring
                           surface farther along `dir` whose depth differs by more than step_mm but
                           by at most hop_frac times the typical depth step from the surface to its
                           surroundings in the disc (the median |depth - seeds' median| of the disc's
                           other pixels): a held tool or a gripper's fingers lie a few centimetres
                           behind or before the hand, the table and the wall behind it ten times as
                           far. A ratio of two depth steps measured in the image: no length
                           (0: off; the recogniser sets it, recog_params.tip_hop_frac) */
    int hops;           /* at most this many such steps, each followed by the walk on the surface
                           reached (0..TIP_MAX_HOPS; 0: off) */
    int far_turn;       /* 1: the extreme is taken along the direction from the particles' mean to
                           the region's pixel farthest from the particles through the region (the
                           walk's last breadth-first layer) among those ahead of the mean along
                           `dir`: a held tool leaves the hand at an angle to the direction from
                           the body's centre, and the plain extreme is then the hand's side (0:
                           off, the extreme along `dir`; recognition tries both, mrcp_tip.c) */
    double axis_ratio;  /* > 0: the extreme is taken along the region's own long axis (the principal
                           axis of its pixels' positions, signed to agree with `dir`) when the
                           region's second moments along and across that axis differ by at least
                           this ratio (a bar at least sqrt(axis_ratio) times as long as it is
                           wide); a ratio of two areas, no length. Not with far_turn (0: off, the
                           extreme along `dir`; the recogniser sets it, recog_params.tip_axis_ratio),
                           and only where the face's corner along `dir` lies more than band_px ahead
                           of its middle (half the region's width times the sine of the angle
                           between the axis and `dir`) */
    int axis_any;       /* 1: along the axis whenever the region is elongated, without that test */
    int face_turn;      /* 1: a blunt end's face (tip.c face_end): among the directions within
                           TIP_FACE_SPAN_DEG of the region's principal axis (signed to agree with
                           the walk's direction) whose band still holds the walk's extreme pixel,
                           the one whose band holds the most pixels is the face's normal; when that
                           band's mean lies more than band_px from the walk's own, the band is a
                           face (TIP_FACE_RATIO), holds TIP_FACE_RATIO times the walk's band and
                           lies within seed_tol_mm of its depth, tip_info.end is that mean at its
                           outline's median depth (end_front_mm: the band's median). The walk
                           itself (tip[], dir, the tests on it) is unchanged. 0: off; the
                           recogniser sets it (recog_params.tip_face_turn), the live walk not */
} tip_params;

#define TIP_MAX_GAP 8
#define TIP_MAX_HOPS 4

tip_params tip_params_default(void);

typedef struct {
    tip_params p;
    int max_width, max_height;
    uint8_t *seen;   /* owned: max_width * max_height, all zero between calls */
    int32_t *queue;  /* owned: the region's pixels, (2 radius + 1)^2 at most */
    int queue_cap;
    /* The static scene's farthest reading per pixel (recog/background.h) and the tolerance of lying
     * on it, for hops (tip_set_background): NULL (the default, and the servo's live walk) for none. */
    const uint16_t *bg_far_mm;
    int bg_width, bg_height;
    double bg_tol_mm;
} tip_finder;

mv_status tip_init(tip_finder *tf, const tip_params *p, int max_width, int max_height);
void tip_destroy(tip_finder *tf); /* accepts NULL and a zeroed finder */

/* The static scene behind the walk's hops (far_mm: width x height, row-major, 0 where never a
 * reading; NULL: none). With it a hop (tip_params.hop_frac) also lands on a pixel off the static
 * scene there (nearer than its farthest reading by more than tol_mm) whose depth is nearer the
 * surface the hop leaves than the static scene behind it: a held tool 9-10 cm behind the hand,
 * with the table 15-30 cm behind both. Not owned: it must outlive the walks. */
void tip_set_background(tip_finder *tf, const uint16_t *far_mm, int width, int height, double tol_mm);

/* tip[0..2] = u px, v px, depth mm of the region's extreme along dir (any
 * length but zero), walking at most radius_px from the particles' mean
 * (<= 0 or above the params': the params'). *region_px, when given, is the
 * region's size.
 * MV_ERR_STATE (not logged: the servo calls this every step) when no
 * particle has a depth reading or dir is zero. */
mv_status tip_find(tip_finder *tf, const mv_image_u16 *depth, const float *u, const float *v, int n,
                   const double dir[2], double radius_px, double tip[3], int *region_px);

/* What a walk saw, for the caller to judge whether it found a tip. */
typedef struct {
    int region_px;     /* pixels of the surface walked */
    double radius_px;  /* the disc it ended in (after the leak rule's halvings) */
    int leaked;        /* it still filled more than leak_frac of that disc: a large surface, no tip */
    int at_rim;        /* its extreme lies on the disc's rim: the surface goes on past the walk */
    double mean[2];    /* the particles' mean the walk was centred on, px */
    double axis_mm;    /* the median depth of the region's side outline within the tip band (its
                          pixels with a neighbour off the region across the walk's direction):
                          where a rounded part's surface turns away it is as deep as the part's
                          axis (tip[2] is its front); tip[2] when the outline is under 3 px */
    int gap_px;        /* the holes the walk could cross (its parameters' gap_px) */
    int hopped;        /* the steps onto another surface it took (tip_params.hops) */
    double hop_mm;     /* the largest depth step such a step could take (0: none allowed) */
    double end[3];     /* the part's end, u px, v px, depth mm: along the walk, the mean position
                          of the band's front row (its pixels within 1 px of the extreme) less a
                          quarter of the band's mean width (a blunt face reaches past its centre
                          by half its width times a cosine, 1/2 on average), at most back to the
                          band's mean; across it, the band's centre; in depth, the line fitted to
                          the band's depths against their position along the walk, read at the
                          front row, plus axis_mm - tip[2] (the outline's offset from the front).
                          tip[] is the band's mean, about half a band back from the end; a
                          surface receding along the walk is that much nearer there. A band
                          wider than twice its length is a thick part's face: end[] is then
                          tip[] at axis_mm, its centre */
    double end_front_mm; /* the depth line at the front row alone (end[2] less the outline's offset) */
    double dir[2];      /* the unit direction the extreme was taken along (dir, or far_turn's) */
} tip_info;

/* tip_find with the walk's parameters p (NULL: the finder's; radius_px at
 * most the finder's, which sized its queue), also filling *info (not NULL):
 * the recogniser scales the walk's lengths to the scene it measures. */
mv_status tip_find_info(tip_finder *tf, const mv_image_u16 *depth, const float *u, const float *v, int n,
                        const double dir[2], const tip_params *p, double tip[3], tip_info *info);

#endif
