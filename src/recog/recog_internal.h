/* The recogniser's insides, shared by its files (not a public header):
 * recog.c (memory, the exploration record, recog_run), recog_params.c
 * (defaults, checks, pyramid levels), stage.c, rank.c, fine.c (the
 * stages), background.c and camera_motion.c (the static scene, the
 * camera's motion), mrcp_mean.c (the top K's mean), mrcp_tip.c (its walk
 * to the tip, with tip.c's surface walk and walk_rules.c's rules),
 * control_points.c and kmeans.c (control points and links). */
#ifndef MV_RECOG_INTERNAL_H
#define MV_RECOG_INTERNAL_H

#include "recog/camera_motion.h"
#include "recog/recog.h"

/* Position-history features for K-means: (u, v) at this many frames at most,
 * evenly spaced over the exploration. */
#define RECOG_FEATURE_FRAMES 32

struct recog {
    recog_params p;
    frame_store frames;
    double *action_ring;   /* capacity * max_dof: action of the frame in the same ring slot */
    int last_has_action;   /* the newest frame already has its action */
    int dof;               /* of the actions added (0 before the first) */
    double *actions;       /* max_steps * max_dof: the actions in order, step-major, for scoring */
    corners_detector corners;
    lk_tracker lk;         /* coarse stage */
    lk_tracker lk_fine;    /* fine stage: the same but its window, fine_win_px */
    trackset ts[2];        /* coarse, fine */
    int max_fine;          /* fine particles at most: candidates * grid_side^2 */
    int max_stage;         /* max(max_corners, max_fine) */
    float *seed_u, *seed_v, *seed_score; /* max_stage: seeds of a stage */
    int *fine_parent;      /* max_fine: coarse track (ts[0] index) of each fine seed's candidate */
    uint8_t *fine_behind;  /* max_fine: 1 where the seed lies on the static scene behind its candidate
                              (recog_params.fine_behind_noise) */
    float *guess_du, *guess_dv; /* max_fine: fine_guess's per-particle displacement of one frame pair */
    float *cu, *cv, *cd;   /* max_stage * frames: survivors' histories, particle-major */
    const float *su, *sv, *sd; /* the histories a stage scores: cu, cv, cd, or with compensate_camera
                              the camera-compensated ones in cam */
    cam_motion cam;        /* camera-motion models (fitted by the coarse stage) and compensated histories */
    int *survivor;         /* max_stage: trackset index of each survivor */
    double *score;         /* max_stage */
    double *score_acc;     /* max_stage: sum over noise draws */
    double motion_px;      /* motion scale of the current run (0 before the coarse stage) */
    int *order;            /* max_stage */
    recog_particle *coarse, *fine, *tmp; /* max_corners, max_fine, max_stage */
    uint8_t *grid_mask;    /* max_width * max_height: fine seeds already placed */
    float *features;       /* max_corners * 2 * RECOG_FEATURE_FRAMES */
    int *control;          /* max_corners: coarse index of each control point */
    int *labels;           /* max_corners */
    mv_arena arena;        /* the scorer's and k-means' workspace */
    resp_scorer resp;
    kmeans km;
    tip_finder tip;        /* tip_extend's surface walk (mrcp_tip.c) */
    double tip_move, top_move; /* the last walk_to_tip's (mrcp_tip.c; recog_result) */
    double tip_trend;          /* the last judged walk's motion trend (recog_result) */
    struct {                   /* the farthest walk judged since walk_to_tip_rim's start that ended on
                                  its disc's rim (seen), for the walk on from there (mrcp_tip.c) */
        int seen, gap_px, holes_unknown;
        double tip[3], dir[2], walk_dir[2], ru, rv, dl, tip_move;
    } tip_rim;
    double tip_walk_scale;     /* tip_max_walk's factor for the walks being judged (1; 2 past the rim) */
    recog_background bg;   /* the static scene's depth (bg_margin) */
    int bg_active;         /* the on-background test is on for this run */
    double bg_tol_mm;      /* this run's on-background tolerance, mm (0 with noise-free depth) */
    int bg_rejected[2];    /* per stage, the last run's */
    tip_params walk;       /* this run's walk: p.tip scaled to the scene (set_walk) */
    double walk_change_mm; /* this run's moving_frac threshold: a surface moved, mm (set_walk) */
    double seed_noise_mm;  /* the static scene's depth noise, for the fine seeds (fine_behind_noise) */
};

/* The gap (tip_params.gap_px) a walk crosses at (u, v) of depth image d: a
 * camera that loses readings at random on a dark or shiny surface leaves a
 * fraction q of the 9 x 9 pixels around it without depth, and with holes
 * independent a run of g or more of them has probability q^g. The smallest
 * g making that 5% or less (1..TIP_MAX_GAP; q of 90% or more gives
 * TIP_MAX_GAP), 0 when every pixel there has a reading (the ideal camera).
 * Pixel counts only: a sensor's run of lost pixels does not scale with the
 * scene (docs/scale.md). */
int recog_hole_gap_px(const mv_image_u16 *d, double u, double v);

/* The body's responsive centre at frame 0 (first) or the last, into c[]:
 * the mean of coarse[0..kept) (score order; the rest, demoted as lying on
 * the static scene, are left out) weighted by how far each one's score is
 * above the static scene's level, the score of coarse[n / 2] (most coarse
 * particles lie on the static scene). 0 when none is above it. */
int recog_responsive_centre(const recog_particle *coarse, int n, int kept, int first, double c[2]);

/* Whether motion grows along a walk from mean[] to tip[] at frame 0 (first)
 * or the last: the correlation of the responsive particles' position along
 * the walk with their motion amplitude (sqrt var_px2), over the particles of
 * coarse[0..n_coarse) and fine[0..n_fine) scoring at least s_min and within
 * radius_px of mean[]. Writes the count used to *n (the correlation is 0
 * with fewer than 3, or no spread). No length: a correlation. */
double recog_motion_trend(const recog_particle *coarse, int n_coarse, const recog_particle *fine, int n_fine,
                          int first, const double mean[2], const double tip[2], double radius_px, double s_min,
                          int *n);

/* The grid rule. recog_best_grid_lost: whether fewer than 3 of the fine
 * survivors fine[0..n_fine) come from the grid of coarse track best_track
 * (fine_parent: each fine track's coarse track). recog_near_best: the
 * responsive coarse particles (score at least rel times the best's) within
 * reach_px of coarse[anchor] at frame 0 (anchor 0: the best; out of range:
 * 0), in score order, at most k, into top[]; returns the count (at least 1
 * when n >= 1 and the anchor is among the responsive). recog_far_anchor: of
 * the responsive coarse particles, the index of the one whose image
 * position spreads the most over the exploration (var_px2) and more than
 * ratio (at least 1) times the best's, leaving out those whose own reading
 * at frame 0 or the last frame lies on the static scene of bg (within
 * tol_mm) or is missing (bg NULL: none left out); 0 when none does. */
int recog_best_grid_lost(const int *fine_parent, const recog_particle *fine, int n_fine, int best_track);
int recog_near_best(const recog_particle *coarse, int n, int anchor, int k, double rel, double reach_px,
                    recog_particle *top);
int recog_far_anchor(const recog_particle *coarse, int n, double rel, double ratio, const recog_background *bg,
                     double tol_mm);

/* Orders n indices by score, best first (ties: lower index first). */
void recog_rank(const double *score, int n, int *order);

/* Seeds stage `stage` (1 or 2) with n points at frame 0, tracks them through
 * every stored frame, scores the survivors with the recogniser's method and
 * writes them to out[0..*n_out) best first. */
mv_status recog_stage_run(recog *r, int stage, int n, recog_particle *out, int *n_out);

/* Max-motion scores: the path length of each survivor's 2-D track, px. */
void maxmotion_score(const float *u, const float *v, int particles, int frames, double *score_px);

/* The motion scale (recog_params.noise_rel) of the survivors' scored
 * histories r->su, r->sv (m particles, particle-major): uses r->score and
 * r->order. */
double recog_motion_scale_px(recog *r, int m, int frames);

/* Seeds of the fine stage around the best `candidates` coarse particles;
 * returns how many (duplicates within half a spacing removed). */
int recog_fine_seeds(recog *r, const recog_particle *coarse, int n_coarse);

/* Tracks the fine stage's set ts (seeded by recog_fine_seeds, frame 0)
 * through the stored frames with lk, each particle starting every frame pair
 * at its position plus its candidate's coarse displacement in that pair
 * (recog_params.fine_guess). Allocates nothing. */
mv_status recog_fine_track(recog *r, lk_tracker *lk, trackset *ts, int frames);

/* The checks of recog_params: recog_check_knobs the knobs that may change
 * after init (recog_set_params), recog_check_sizes the sizes fixed at init
 * and then the knobs. MV_OK or MV_ERR_ARG with the offending value. */
mv_status recog_check_knobs(const recog_params *p);
mv_status recog_check_sizes(const recog_params *p);

/* The depth noise of the static scene, mm: the RMS difference of frames 0
 * and 1 over a grid of pixels, leaving out changes above 20 mm (the moving
 * arm, edges), divided by sqrt 2 (two readings). 0 with fewer than 2
 * frames or no depth. */
double recog_depth_noise_mm(const recog *r, int frames);
/* The depth sensor's own noise in one depth image, mm, from its rows' second differences (walk_rules.c;
 * 0 with under 100 triples of readings): no frame pair, so a moving camera does not add to it. */
double recog_sensor_noise_mm(const mv_image_u16 *d);

/* A walk kept on its disc's rim (tip_info.at_rim) whose walk-on from that end (mrcp_tip.c
 * walk_to_tip_rim) was not trusted: 1 when the walk-on ended on its own rim too (neither leaked),
 * so that the surface runs on past both discs, no end was seen, and the walk falls back to the mean
 * (RECOG_TIP_RIM); 0 when the walk-on ended off its rim (it saw an end) or either leaked. */
int recog_rim_end_unseen(const tip_info *walk, const tip_info *walk_on);

/* The top K (mrcp_mean.c). recog_responsive_count: how many of the n best
 * particles best[] (score order) score at least rel times the best (n when
 * rel <= 0 or the best does not score above zero). recog_trim_top: drops
 * from top[0..n) the particles farther than trim times the median distance
 * (at least 3 px) from the median position, keeps the order, returns the
 * count kept and writes the count dropped to *trimmed (none with trim <= 0
 * or n < 3). recog_mrcp_of: the mean (u, v, depth) of top[0..n) at frame 0
 * into first[] and at the last frame into last[] (depth: the mean of the
 * positive depths, or with median their median; 0 without any).
 * recog_best_group (recog_params.top_best_group): all[0..n_all) the top K
 * before the trim (score order), kept[0..n_kept) after it; when the trim
 * dropped all[0], the particles of all[] within reach_px of it at frame 0
 * replace kept[] if there are at least 2 and their mean score is above
 * kept[]'s; with bg, members whose own reading at frame 0 or the last frame
 * is the static scene's or missing (recog_reads_scene) are not counted.
 * Returns the count in kept[] (n_kept when nothing changed; *taken 1 when
 * the group replaced them).
 * recog_reads_scene: 1 when bg is given and p has no reading at frame 0 or
 * at the last frame, or either reading lies on the static scene (bg_on_at
 * with tol_mm); 0 without bg. */
int recog_best_group(const recog_particle *all, int n_all, recog_particle *kept, int n_kept, double reach_px,
                     const recog_background *bg, double tol_mm, int *taken);
int recog_reads_scene(const recog_particle *p, const recog_background *bg, double tol_mm);
int recog_responsive_count(const recog_particle *best, int n, double rel);
int recog_trim_top(recog_particle *top, int n, double trim, int *trimmed);
void recog_mrcp_of(const recog_particle *top, int n, double first[3], double last[3], int median);

/* The MRCP moved to the tip of the top K's surface (mrcp_tip.c): walks at
 * frame 0 and the last frame from out->mean0 and out->mean (set by
 * recog_run, with out's particles and top K), judges the walks and, when
 * the last frame's is trusted, sets out->mrcp, mrcp0, tip_dir, tip_dir0 and
 * mrcp_source; always sets out's depth_noise_mm, tip_reject, tip_walk,
 * tip_resp, tip_gain, tip_move, top_move and tip_trend. */
void recog_extend_to_tip(recog *r, recog_result *out, int frames);

/* Control points and links among the coarse particles (modifies their
 * cluster fields); fills n_control, n_clusters, outliers. */
mv_status recog_control_points(recog *r, recog_particle *coarse, int n_coarse, recog_result *res);

#endif
