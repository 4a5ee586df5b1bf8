/* Self-recognition (paper, sec. III-A "Self-Recognition: Robot as Responsive
 * Particles" and "Implementation details"): from the frames of a short random
 * exploration and the actions that caused them, find the particles whose
 * motion is most responsive to the actions, and from them the most
 * responsive control point (MRCP), the body (control points) and its links.
 *
 * The caller drives the robot (src/control/ctl_explore.c) and hands in frames
 * (recog_add_frame) and actions (recog_add_action) alternately: frame 0,
 * action 0, frame 1, ..., action T-1, frame T. recog_run then does
 *   coarse stage: Shi-Tomasi corners on frame 0, tracked through every frame;
 *                 particles alive at the end are scored;
 *   fine stage:   a grid_side x grid_side grid around each of the best
 *                 `candidates` coarse particles, re-tracked on the same
 *                 stored frames and scored again;
 *   MRCP:         the mean (u, v, depth) of the top_k scored particles,
 *                 moved with tip_extend to the tip of the surface they are
 *                 on in the depth image (recog/tip.h);
 *   control points: coarse particles scoring above a threshold whose 2-D
 *                 position variance passes the outlier test; links: K-means
 *                 on their position histories.
 * Scores are responsiveness I(dS; A) in nats (mi/responsiveness.h) or, for
 * the Max-motion baseline, the distance moved (px), behind the same interface.
 *
 * Memory: recog_init takes everything, sized from recog_params; recog_add_*
 * and recog_run never allocate. Not thread-safe. */
#ifndef MV_RECOG_RECOG_H
#define MV_RECOG_RECOG_H

#include <stdint.h>

#include "common/mv_arena.h"
#include "common/mv_status.h"
#include "mi/responsiveness.h"
#include "recog/background.h"
#include "recog/frame_store.h"
#include "recog/kmeans.h"
#include "recog/tip.h"
#include "track/corners.h"
#include "track/lk.h"
#include "track/trackset.h"

#define RECOG_MAX_TOP_K 64
#define RECOG_MAX_GRID 31

typedef enum {
    RECOG_MAVRIC = 0,    /* responsiveness, the paper's method */
    RECOG_MAXMOTION = 1, /* the particles that moved the farthest (paper's baseline) */
} recog_method;

enum { RECOG_MRCP_MEAN = 0, RECOG_MRCP_TIP = 1 };
/* Why a tip walk was not used (recog_result.tip_reject bits). */
enum {
    RECOG_TIP_NO_WALK = 1, /* no depth at the particles, or no direction */
    RECOG_TIP_LEAK = 2,    /* the surface filled its disc even at the smallest radius */
    RECOG_TIP_RIM = 4,     /* the walk's extreme is on its disc's rim: the surface's end was not seen */
    RECOG_TIP_BACK = 8,    /* the tip is nearer the body's centre than the mean is */
    RECOG_TIP_STILL = 16,  /* the particles nearest the tip score like the static scene */
    RECOG_TIP_FALLS = 32,  /* the responsive particles move less the farther they lie along the walk */
};

typedef struct {
    /* sizes, fixed at init */
    int max_width, max_height; /* px (640 x 480) */
    int max_steps;             /* exploration actions at most; frames kept = max_steps + 1 (100) */
    int max_dof;               /* action dimensions at most (MV_MAX_DOF) */
    int max_corners;           /* coarse particles at most (1000) */

    /* the method and the knobs the paper varies */
    recog_method method;
    int stages;                /* 1: coarse only, 2: coarse to fine (2) */
    int top_k;                 /* particles averaged into the MRCP (15), <= RECOG_MAX_TOP_K */
    int candidates;            /* coarse particles the fine stage searches around (8) */
    int grid_side;             /* fine grid is grid_side x grid_side points (15), odd, <= RECOG_MAX_GRID */
    double grid_spacing_px;    /* between neighbouring fine grid points (2) */
    resp_params resp;          /* responsiveness: noise_var_px2 (1.6), depth scale, KSG k, seed */
    double noise_rel;          /* > 0: the noise added to dS ("Handling rigid objects") has standard
                                  deviation noise_rel times the exploration's motion scale (the RMS
                                  per-step displacement of the most-moving coarse particles, see
                                  motion_rank), one value for every particle of both stages, and
                                  resp.noise_var_px2 is ignored; 0: the paper's fixed variance
                                  resp.noise_var_px2 (0.7) */
    double motion_rank;        /* motion scale: the coarse survivor at this fraction of the way from
                                  the most-moving (0.01: the 1st percentile from the top) */
    int noise_draws;           /* scores are the mean over this many independent noise draws (16) */
    double candidate_sep_px;   /* fine-stage candidates are the best coarse particles at least this
                                  far apart at frame 0, so the grids spread over the moving parts
                                  instead of piling on one (20; 0: the plain top `candidates`) */
    double top_rel;            /* the top K keep only particles scoring at least this fraction of the
                                  stage's best; with fewer than 3 such fine particles, the coarse
                                  stage's are used (0.5; the shipped scenes' 15th scores 0.91-0.97 of
                                  the best; 0: the plain top K; MAVRIC only) */
    double mrcp_trim;          /* top-K particles farther from their median (last frame) than
                                  mrcp_trim times the median such distance (at least 3 px) are
                                  left out of the MRCP (3; 0: the paper's plain mean) */
    int tip_extend;            /* 1: the MRCP is moved from the top-K particles' mean to the tip of
                                  their surface on the depth image, in the direction from the body's
                                  centre (the mean of the best tip_ref coarse particles) towards
                                  them (recog/tip.h); 0: the paper's mean (1) */
    int tip_ref;               /* coarse particles whose mean is the body's centre (60) */
    int mrcp_axis;             /* 1: the MRCP's depth is the part's axis, not its skin: the top-K
                                  particles' median depth, and a tip's outline depth (tip_info.axis_mm);
                                  0: the top-K mean depth and the tip band's median (1) */
    tip_params tip;            /* the surface walk (tip_params_default): its lengths as set for
                                  the reference cell below (the live servo walks with it as given) */
    double tip_slope_steps;    /* the recognition walk's tip.slope_steps (4: a pencil seen end-on
                                  changes depth by more than 6 mm a pixel; the table's edge behind
                                  a tool, by centimetres) */
    double tip_motion_ref_px;  /* > 0: the walk's pixel lengths (tip.radius_px, min_radius_px,
                                  band_px) are for an exploration whose motion scale (motion_px) is
                                  this, and scale with the run's (7.0: the shipped 640x480 cell at
                                  0.65 m measures 5.1-7.1 px); the camera's distance and
                                  resolution change both alike; 0: as given */
    double tip_max_walk;       /* > 0: a walk from the mean longer than this many motion scales
                                  (motion_px) ran to the rim of its disc (22.9 scales: 160 px at the
                                  reference 7 px) without seeing the part's end, or leaked along the
                                  body or the scene: the MRCP stays the mean (22: within one scale
                                  of the rim; the pencil's tuning seeds 1-10 walk up to 19.5) */
    double tip_min_move;       /* the walk's end must leave its pixels (depth change) at least this
                                  fraction as often as the top K's own pixels do over the
                                  exploration, or the MRCP stays the mean (0.8: measured on tuning
                                  draws 1-60, walks onto the static scene score 0.07-0.49) */
    double tip_trend_sigmas;   /* > 0: a walk along which the responsive particles' motion falls is not
                                  used: the correlation, over the particles of both stages scoring at
                                  least halfway from the static scene's level to the best and lying
                                  within the walk's radius, of their position along the walk with their
                                  motion (the square root of their position variance) below this many
                                  standard errors of a correlation of that many points, -k / sqrt(n).
                                  A part's points move more the farther they are from its joints, so
                                  the end the walk must reach moves most (2; 0: off) */
    double tip_noise_ref_mm;   /* > 0: the walk's depth tolerances (tip.step_mm, seed_tol_mm) are
                                  for this depth noise and grow with the measured one above it
                                  (1.5: the shipped sensor's); 0: as given */
    double bg_margin;          /* > 0: particles that lie on the static scene's depth (recog/background.h)
                                  in at least bg_reject of their frames rank after all others in both
                                  stages (their scores kept): a shadow or texture sliding over the
                                  table, not a body point; the tolerance is (sqrt(2 ln frames) +
                                  sqrt(2 ln 9) + bg_margin) times the measured depth noise (2); 0: off */
    int max_action_lag;        /* > 0: the coarse stage is scored with each frame pair's motion paired to
                                  action t - lag for lag 0..max_action_lag and the lag whose best top_k
                                  coarse particles score highest is used by both stages (a camera's
                                  latency plus a position servo's lag can make a pair show mostly the
                                  previous action's motion) (1); 0: action t */
    double bg_reject;          /* fraction of a particle's frames on the background that rejects it (0.9) */
    int compensate_camera;     /* 1: before scoring, both stages' displacements are taken relative to
                                  the static scene's image motion, a robust affine model per frame
                                  pair fitted to the coarse tracks (recog/camera_motion.h), for a
                                  moving camera; a still one (< 0.5 px per step) is left as it
                                  is (1); 0: as tracked */

    /* tracking */
    double corner_quality;     /* Shi-Tomasi quality level (0.01) */
    double corner_min_distance_px; /* (6) */
    int body_corners;          /* 1: a second corner pass on frame 0 inside the moving body (the pixels
                                  nearer than the static scene's depth, bg_margin's test), its quality
                                  level relative to the body's strongest corner, the corners farther
                                  than corner_min_distance_px from the first pass's added (a dark,
                                  nearly featureless arm beside bright labels and clutter keeps no
                                  corner above 1% of the image's strongest); needs bg_margin > 0 (1);
                                  0: one pass */
    int grid_far_anchor;       /* 1: the far anchor, the responsive coarse particle whose image position
                                  spreads the most over the exploration (not one whose own reading at
                                  frame 0 or the last frame is the static scene's, or missing): among
                                  points the ranking scores alike, the arm's far end moves farthest.
                                  When the grid rule takes the top K from the coarse stage (the best
                                  coarse particle's fine grid was lost) it is a second choice: the top K
                                  are the responsive coarse particles within the best one's grid, and
                                  within the far anchor's only when the walk to the tip from the first
                                  was rejected and the walk from the second is not (with tip_extend;
                                  without, the far anchor's at once). With fallback_near it is that
                                  rule's anchor. 0: the best one's (1; recog16's far anchor taken at
                                  once made real following worse on its tuning seeds,
                                  docs/results/real-cell.md, seventeenth session) */
    double grid_far_ratio;     /* the far anchor must spread more than this times the best particle's
                                  position variance (1: any more; >= 1) */
    int fallback_near;         /* 1: when fewer than 3 fine particles are responsive (the fine stage lost
                                  the part) the top K are the responsive coarse particles within one
                                  fine grid of the far anchor (grid_far_anchor; else of the best one)
                                  rather than the coarse ranking's top K, trimmed; 0: the coarse
                                  ranking's (1) */
    int top_best_group;        /* 1: when the trim (mrcp_trim) drops the stage's best particle, the top K
                                  are the best's group instead (the top-K particles within one fine
                                  grid of it at frame 0, at least 2) if that group scores higher on
                                  average than the particles the trim kept: a dark end keeps a few
                                  grid points, the textured link behind it many, and the trim around
                                  their median kept the link (real imitation target, tuning seeds 2,
                                  6, 24, 26, 28; docs/results/real-cell.md, seventeenth session); 0 by default:
                                  on ideal random tuning draws 25 and 33 it took the top K off the end
                                  (0.98 -> 75.9 cm, 0.27 -> 38.9 cm) */
    lk_params lk;              /* tracker: 15 px window, levels 0..2, 10 iterations, 0.03 px */
    int fine_win_px;           /* the fine stage's LK window side, odd, 3..LK_MAX_WIN: its grids sit on
                                  the end-effector, often a thin part, where a smaller window holds
                                  less of the background (7: on the amputated arm a 15 px window
                                  let the plain table beside the forearm's end be dragged along and
                                  won the MRCP; 0: lk.win_px) */
    int fine_guess;            /* 1: each fine grid point starts every frame pair at its position plus
                                  its candidate's coarse displacement in that pair, so a thin tool's
                                  motion the coarse pyramid levels cannot see need not be found from
                                  zero at level 0; 0: from its position, plain LK (1) */

    /* body: control points and links (paper, "Evaluating control points") */
    double control_threshold_nats; /* delta: control points score above this (MAVRIC) (0.7) */
    double control_threshold_px;   /* the same for Max-motion: distance moved, px (20) */
    double outlier_min_var_px2;    /* tracks whose 2-D position variance is below this are
                                      discarded as outliers (4) */
    int clusters;                  /* K-means links (10) */
    uint64_t seed;                 /* K-means seeding (1) */

    /* added by the region work (issue 13): where the top K land */
    double pyr_ref_side_px;        /* > 0: lk.max_level is for images whose larger side is this; an image
                                      larger than it gets one pyramid level more per doubling (rounded
                                      up), so the coarsest level's window covers the same fraction of the
                                      image: the camera's shake and the arm's step move a point by a
                                      fraction of the image, more pixels the more it has (tuning draws
                                      1-100, 848 and 1280 px wide: most corners, the table's too, were
                                      lost as "did not converge" at the frames with the largest shake).
                                      Never fewer levels than lk.max_level (640: the shipped cell's
                                      side; 0: lk.max_level as given) */
    double fine_behind_noise;      /* > 0: a fine grid point whose frame-0 depth is more than lk.depth_gate_mm
                                      plus this many times the measured depth noise behind its candidate's, and
                                      on the static scene's depth there (recog/background.h; so never with
                                      bg_margin 0), ranks after the others, as the on-background ones do (its
                                      score kept, counted in bg_rejected[1]): it is the scene behind the
                                      candidate's part, which the part drags along when it passes over it and
                                      which then scores like the part (tuning draw 99, a hand 50 cm before the
                                      table: 8 of the fine top 15 were table points seeded beside it). A part
                                      receding from the camera (a pencil end-on) is behind its candidate but
                                      not on the static scene. 4: about 3 standard deviations of a difference
                                      of two readings; 0: off */

    /* tip walk (tip8): across the steps between a hand, its fingers and a held tool */
    double tip_hop_frac;           /* > 0: where the surface walked from the top K ends, the walk is
                                      redone allowing up to tip_hops steps onto the next surface along
                                      the walk (tip_params.hop_frac: a depth step above the walk's
                                      step_mm but at most this fraction of the typical step from the
                                      part to its surroundings), and its tip is used when it passes the
                                      walk's tests and ends more than the tip band beyond the plain
                                      walk's (or the plain walk failed them) (0.25; 0: off) */
    int tip_hops;                  /* (2: the hand to its fingers, the fingers to the tool) */
    double tip_still_resp;         /* > 0: a walk is also "still" (RECOG_TIP_STILL) when the particles
                                      nearest its end score less than this fraction of the way from the
                                      static scene's level to the top K's (recog_result.tip_resp) AND its
                                      surface leaves its pixels in fewer than tip_still_move of the
                                      (pixel, frame) pairs (tip_move): neither the responsiveness map nor
                                      the depth says anything moves there. Tuning draws 1-100: the 4 walks
                                      more than 2 cm worse than the plain mean end at resp 0.00-0.23 and
                                      tip_move 0.01-0.37 (the top K already on the end, and the walk ran
                                      back along a link); of the 47 walks more than 2 cm better, 11 end at
                                      resp below 0.25 (a held tool's end has no particles of its own) but
                                      10 of those at tip_move 0.56-1.00. Not applied to a walk across
                                      holes (see judge_walk): draw 78's, one of the 4 (its top K off the
                                      end, 34.6 cm with the mean, 42.1 with the walk), stays (0.25; 0: off) */
    double tip_still_move;         /* (0.5: a moving end leaves its pixels in most frames) */
    /* tip walk (tip9): where on the tip band the MRCP is */
    int tip_end;                   /* 1: a trusted walk's MRCP is the part's end (tip_info.end: the band's
                                      front row along the walk, its centre across it, its depth line at
                                      the end); 0: the band's mean and median depth (tip[]), which sit
                                      half a band back (1) */
    double tip_still_keep;         /* > 0: a walk whose end scores at least this of the way from the static
                                      scene's level to the top K's (tip_resp) is not "still" for leaving
                                      its pixels less often than the top K (tip_min_move) (0.5: the trend
                                      test's level; tuning draws 1-100: draw 27 kept, 17.97 -> 0.89 cm; draw
                                      19 kept, a miss either way, 15.70 -> 19.34; 0: off) */
    /* tip walk (walk10): a held tool at an angle to the direction from the body's centre */
    int tip_far_turn;              /* 1: each walk is also taken along the direction to its region's
                                      farthest pixel through the region (tip_params.far_turn), and
                                      kept when it passes the tests and ends farther from the body's
                                      centre than the walk along that direction by more than the tip
                                      band (1; 0: off) */
    /* tip walk (walk11): past the disc's rim, and a hop onto what is not the static scene */
    int tip_rim_grow;              /* 1: the farthest walk whose extreme lies on its disc's rim (the
                                      surface goes on: tip_info.at_rim) is walked on from its end, in a
                                      disc of the same radius around it, judged with tip_max_walk twice as
                                      long, and kept when it passes the tests, ends off its own rim and
                                      more than the tip band farther from the top K's mean than the walk
                                      kept (mrcp_tip.c walk_to_tip_rim; 1, the default; the servo's live
                                      walk walks on past its rim too, control/ctl_tip.c: real pencil
                                      tuning seeds 1-10 recognition 7/10 -> 10/10, reaching 1.50 cm, ETR
                                      0.91 -> 0.84 cm, 0.94; 0: off) */
    int tip_hop_static;            /* 1: a hop (tip_hop_frac) also lands beyond its bound on a pixel off
                                      the static scene there (recog/background.h) whose depth is nearer
                                      the surface it leaves than the static scene behind it
                                      (tip_set_background; 1; 0: off) */
    int tip_noise_spatial;         /* 1: the walk's test of a moved surface (moving_frac, the "still"
                                      tests) scales with the sensor's own noise, read off frame 0's row
                                      second differences (recog_sensor_noise_mm); 0: with the
                                      walk's step, i.e. the difference of frames 0 and 1
                                      (recog_depth_noise_mm), which grows with a shaking camera's
                                      motion (1) */
    /* tip walk (walk13): the extreme along the end link's own axis */
    double tip_axis_ratio;         /* > 0: each recognition walk takes its extreme along its region's
                                      principal axis (signed to agree with the direction from the
                                      body's centre) when the region's second moment along that axis
                                      is at least this many times the one across it (tip_params.
                                      axis_ratio: 4, a part at least twice as long as it is wide, the
                                      factor TIP_FACE_RATIO calls a face's band; a ratio, no length);
                                      only where the face's corner along the walk's direction lies
                                      more than the tip band ahead of the face's middle (tip.c
                                      region_axis); the servo's live walk keeps its direction (0: off) */
    int tip_axis_any;              /* 1: along the axis whenever the region is elongated, without the
                                      corner test (ideal tuning draws better, but scenarios/default.ini's
                                      MRCP moves 0.04 px and `make run` goes 0.66 -> 0.88 cm; 0, the
                                      default) */
    int tip_face_turn;             /* 1 (amputated15): a trusted recognition walk's end (tip_info.end,
                                      the MRCP with tip_end) is the middle of a blunt end's face, the
                                      widest tip band near the region's axis that holds the walk's
                                      extreme, at its outline's median depth (tip_params.face_turn,
                                      tip.c face_end: only a face on the walk's surface); the walk
                                      and its tests are as without; 0: off */
    int tip_first_carry;           /* 1 (reach17): the frame-0 MRCP (mrcp0, which every reaching
                                      goal after a reset seeds on) is the last frame's trusted MRCP
                                      carried back by the top K's mean motion when frame 0's walk
                                      ends on another surface than that point (their depths more
                                      than walk_change_mm apart; mrcp_tip.c first_from_last); 0:
                                      frame 0's walk as it ended */
} recog_params;

recog_params recog_params_default(void);
/* The coarsest pyramid level the trackers use for p's image size
 * (lk.max_level, and more for images larger than pyr_ref_side_px). */
int recog_lk_levels(const recog_params *p);
/* The tip walk's parameters (p->tip) for a scene whose measured motion
 * scale is motion_px and depth noise depth_noise_mm: the pixel lengths
 * (radius, smallest radius, band) times motion_px / tip_motion_ref_px, the
 * smallest radius at least 1 px and the radius at least that; the depth
 * step and seed tolerance times the noise over tip_noise_ref_mm when it is
 * larger (docs/scale.md). *scale (may be NULL) gets the motion factor (1:
 * none). Recognition's walk (mrcp_tip.c) and the servo's live walk
 * (control/ctl_live.c) both start from it. */
tip_params recog_scene_walk(const recog_params *p, double motion_px, double depth_noise_mm, double *scale);
/* The rule itself: max_level for images whose larger side is ref_side_px
 * (0: any), one level more per doubling of a width x height image's larger
 * side over it (rounded up), within the pyramid's limit. The live tracker
 * takes it too (control/ctl_live.c). */
int recog_levels_for_size(int max_level, double ref_side_px, int width, int height);

/* One scored particle. Positions in px (pixel centres at integers), depth in
 * mm (0: no reading). */
typedef struct {
    float u0_px, v0_px, depth0_mm; /* at frame 0 */
    float u_px, v_px, depth_mm;    /* at the last frame */
    double score;                  /* nats (MAVRIC) or px moved (Max-motion) */
    float var_px2;                 /* 2-D position variance over the exploration */
    int track;                     /* index in its stage's trackset */
    int stage;                     /* 1 coarse, 2 fine */
    int cluster;                   /* link, or -1 when not a control point */
} recog_particle;

typedef struct {
    int frames, steps, dof;        /* what was used */
    int corners;                   /* detected on frame 0 */
    int particles_coarse;          /* coarse particles alive at the end, all scored */
    int particles_fine;            /* fine particles alive at the end, all scored */
    int fine_seeded;               /* fine particles seeded (grids, duplicates removed) */
    const recog_particle *coarse;  /* [particles_coarse], rank order (best first: score order, the
                                      bg_rejected ones after the rest); borrowed */
    const recog_particle *fine;    /* [particles_fine], rank order; borrowed */
    recog_particle top[RECOG_MAX_TOP_K]; /* the MRCP's particles, best first: the best top_k of
                                      the last stage, less the spatial outliers (mrcp_trim) */
    int top_n;                     /* how many */
    int top_trimmed;               /* top-K particles left out as spatial outliers */
    int top_grouped;               /* 1: the top K are the best's group (recog_params.top_best_group) */
    int top_stage;                 /* the stage the top K come from: 2 fine, 1 coarse (top_rel), 0
                                      with one stage */
    double motion_px;              /* motion scale of the exploration (noise_rel), px per step */
    double depth_noise_mm;         /* the static scene's depth noise, measured on frames 0 and 1 */
    double noise_var_px2;          /* noise variance the scores were computed with, px^2 */
    double mrcp0[3];               /* MRCP at frame 0: u px, v px, depth mm (mean of non-zero readings) */
    double mrcp[3];                /* MRCP at the last frame */
    double mean0[3], mean[3];      /* the top-K particles' mean at frame 0 and the last frame: the
                                      MRCP itself without tip_extend */
    double tip_dir0[2], tip_dir[2]; /* frame 0 and the last frame: unit direction from the mean
                                      towards the MRCP (the servo carries it on); zero when the MRCP
                                      is the mean (no tip_extend, or no surface found) */
    int mrcp_source;               /* RECOG_MRCP_TIP: mrcp and mrcp0 are the tip walk's; RECOG_MRCP_MEAN:
                                      the top-K mean (no tip_extend, no depth, or the walk failed) */
    int tip_reject;                /* why the walk was not used: RECOG_TIP_* bits, 0 when it was */
    int mrcp0_carried;             /* 1: mrcp0 is the last frame's MRCP carried back to frame 0
                                      (tip_first_carry), not frame 0's own walk */
    tip_info tip_walk;             /* the last frame's walk */
    double tip_resp;               /* responsiveness where the last frame's walk ended, from the
                                      particles nearest it: 0 the coarse particles' median (the static
                                      scene), 1 the top K's */
    double tip_gain;               /* how much farther from the body's centre the tip is than the
                                      mean, in units of the mean's distance (< 0: it turned back) */
    double tip_move, top_move;     /* how often the last frame's walk end and the top K's pixels are
                                      left by their surface over the exploration (0..1) */
    double tip_trend;              /* the last frame's walk: the correlation of the responsive particles'
                                      position along it with their motion (recog_params.tip_trend_sigmas) */
    int action_lag;                /* the pairing used: motion (t, t + 1) with action t - action_lag */
    int bg_rejected[2];            /* coarse, fine particles ranked last as lying on the background */
    double bg_tol_mm;              /* the on-background tolerance used, mm (0: off, or noise-free depth) */
    int n_control;                 /* control points: coarse particles with cluster >= 0 */
    int n_clusters;                /* links found */
    int outliers;                  /* above the threshold but discarded by the variance test */
} recog_result;

typedef struct recog recog;

/* Takes all memory for these sizes. */
mv_status recog_init(const recog_params *p, recog **out);
void recog_destroy(recog *r); /* accepts NULL */
const recog_params *recog_get_params(const recog *r);
/* Changes the knobs that need no memory (method, stages, top_k <= the init
 * value's ceiling, noise, thresholds, seeds); sizes must equal the init's. */
mv_status recog_set_params(recog *r, const recog_params *p);

/* Forgets the frames and actions (start a new exploration). */
void recog_reset(recog *r);
/* Frame t of the exploration (grey required, depth may be NULL). */
mv_status recog_add_frame(recog *r, const uint8_t *grey, const uint16_t *depth_mm, int width, int height,
                          double stamp_s);
/* Action t: the joint velocities that moved frame t to frame t+1. */
mv_status recog_add_action(recog *r, const double *vel_rad_s, int dof);

/* Runs the stages on what was added. MV_ERR_STATE (logged, with the reason)
 * when the data cannot give an answer: too few steps for the estimator, no
 * corners on frame 0 (no texture in view), every particle lost, frames and
 * actions out of step. Allocates nothing. */
mv_status recog_run(recog *r, recog_result *out);

/* The frame store and stage track sets, for pictures and tests (borrowed). */
const frame_store *recog_frames(const recog *r);
const trackset *recog_tracks(const recog *r, int stage);
/* The actions, step-major [t * dof + j] (borrowed). */
const double *recog_actions(const recog *r, int *steps, int *dof);

#endif
