/* mavric recognize: self-recognition on the robot (paper, sec. III-A): a
 * short random exploration, then the coarse-to-fine MRCP search, control
 * points and links; with the simulator, an evaluation against its ground
 * truth (src/eval/eval_recog.c; the recogniser never sees it). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app/args.h"
#include "app/commands.h"
#include "app/json.h"
#include "app/recog_pictures.h"
#include "app/rig.h"
#include "app/telemetry_recog.h"
#include "common/mv_clock.h"
#include "common/mv_outfile.h"
#include "control/ctl_explore.h"
#include "eval/eval_recog.h"
#include "sim_ode/sim.h"

typedef struct {
    const char *method, *control;
    int stages, top_k, candidates, grid, fine_win, fine_guess, steps, clusters, json, no_pictures, use_depth, noise_draws;
    double noise_var, noise_rel, grid_spacing, threshold, outlier_var, trim, candidate_sep;
    int steps_given, depth_given, noise_var_given, noise_rel_given;
    double depth_gate;
    int compensate_camera, tip, fallback_near, best_group;
    double tip_band, far_anchor;
} recognize_flags;

static void json_triple(const double v[3])
{
    printf("[");
    for (int d = 0; d < 3; d++) {
        if (d)
            printf(",");
        json_number(stdout, v[d]);
    }
    printf("]");
}

static void print_json(const mv_rig *rig, const recognize_flags *f, const recog_params *p, const recog_result *res,
                       const eval_recog_result *ev, int have_eval, const double err0[5], double explore_ms,
                       double compute_ms, int ok)
{
    printf("{\"command\":\"recognize\",\"scenario\":");
    json_string(stdout, rig->sc.path);
    printf(",\"seed\":%llu,\"method\":", (unsigned long long)rig->sc.sim.seed);
    json_string(stdout, p->method == RECOG_MAXMOTION ? "maxmotion" : "mavric");
    printf(",\"control\":");
    json_string(stdout, f->control);
    printf(",\"stages\":%d,\"noise_var\":", p->stages);
    json_number(stdout, ok ? res->noise_var_px2 : p->resp.noise_var_px2);
    printf(",\"noise_rel\":");
    json_number(stdout, p->noise_rel);
    printf(",\"motion_px\":");
    json_number(stdout, res->motion_px);
    printf(",\"noise_draws\":%d,\"fine_win\":%d,\"fine_guess\":%d", p->noise_draws, p->fine_win_px, p->fine_guess);
    printf(",\"compensate_camera\":%d,\"tip\":%d", p->compensate_camera, p->tip_extend);
    printf(",\"top_k\":%d,\"top_used\":%d,\"top_grouped\":%d,\"steps\":%d,\"mrcp\":", p->top_k, res->top_n,
           res->top_grouped, res->steps);
    json_triple(res->mrcp);
    printf(",\"mrcp0\":");
    json_triple(res->mrcp0);
    printf(",\"top_mean\":");
    json_triple(res->mean);
    /* Which the MRCP is: the tip walk's, or the top-K mean (no --tip, or the
     * walk leaked, turned back or ended where nothing moves: tip_reject's
     * RECOG_TIP_* bits). */
    printf(",\"mrcp_source\":\"%s\",\"tip_reject\":%d,\"depth_noise_mm\":", res->mrcp_source == RECOG_MRCP_TIP ? "tip" : "mean",
           res->tip_reject);
    json_number(stdout, res->depth_noise_mm);
    printf(",\"mrcp0_carried\":%d", res->mrcp0_carried);
    /* Particles ranked last as lying on the static scene (shadows sliding
     * over the table: recog_params.bg_margin). */
    printf(",\"bg_tol_mm\":");
    json_number(stdout, res->bg_tol_mm);
    printf(",\"bg_rejected\":[%d,%d],\"action_lag\":%d", res->bg_rejected[0], res->bg_rejected[1], res->action_lag);
    printf(",\"ee_error_cm\":");
    json_number(stdout, have_eval ? ev->ee_error_cm : NAN);
    printf(",\"ee_error_px\":");
    json_number(stdout, have_eval ? ev->ee_error_px : NAN);
    /* The frame-0 MRCP against the end-effector on the first frame. */
    printf(",\"ee0_error_cm\":");
    json_number(stdout, have_eval ? err0[0] : NAN);
    printf(",\"ee0_error_px\":");
    json_number(stdout, have_eval ? err0[1] : NAN);
    printf(",\"ee0_true\":");
    if (have_eval && isfinite(err0[0]))
        json_triple(err0 + 2);
    else
        printf("null");
    printf(",\"region_hit\":%s", have_eval ? (ev->region_hit ? "true" : "false") : "null");
    printf(",\"top_on_ee\":");
    json_number(stdout, have_eval ? ev->top_on_ee : NAN);
    printf(",\"ee_true\":");
    if (have_eval)
        json_triple(ev->ee_true);
    else
        printf("null");
    printf(",\"body_precision\":");
    json_number(stdout, have_eval ? ev->body_precision : NAN);
    printf(",\"body_recall\":");
    json_number(stdout, have_eval ? ev->body_recall : NAN);
    printf(",\"control_points\":%d,\"outliers\":%d,\"links\":%d,\"corners\":%d,\"particles_coarse\":%d,"
           "\"fine_seeded\":%d,\"particles_fine\":%d,\"explore_ms\":%.1f,\"compute_ms\":%.1f,\"out\":",
           res->n_control, res->outliers, res->n_clusters, res->corners, res->particles_coarse, res->fine_seeded,
           res->particles_fine, explore_ms, compute_ms);
    json_string(stdout, rig->run_dir);
    /* Frames refused as captured before their action ended, and frames the
     * camera captured but did not deliver (both 0 on the simulator). */
    printf(",\"stale_frames\":%lu,\"dropped_frames\":%lu", rig->cell.stale, rig->cell.dropped);
    printf(",\"ok\":%s}\n", ok ? "true" : "false");
}

/* particles.csv: every scored particle of both stages, for plots and replay;
 * whole or absent (mv_outfile). 0 after saying why when it cannot be written. */
static int write_particles_csv(const char *dir, const recog_result *res)
{
    char path[700], err[700];
    snprintf(path, sizeof path, "%s/particles.csv", dir);
    mv_outfile of;
    if (mv_outfile_open(&of, path, err, sizeof err) != MV_OK) {
        fprintf(stderr, "mavric: recognize: %s\n", err);
        return 0;
    }
    FILE *out = of.f;
    fprintf(out, "stage,rank,u0_px,v0_px,depth0_mm,u_px,v_px,depth_mm,score,var_px2,link\n");
    for (int stage = 1; stage <= 2; stage++) {
        const recog_particle *p = stage == 1 ? res->coarse : res->fine;
        int n = stage == 1 ? res->particles_coarse : res->particles_fine;
        for (int i = 0; i < n; i++)
            fprintf(out, "%d,%d,%.3f,%.3f,%.1f,%.3f,%.3f,%.1f,%.6f,%.3f,%d\n", stage, i, p[i].u0_px, p[i].v0_px,
                    p[i].depth0_mm, p[i].u_px, p[i].v_px, p[i].depth_mm, p[i].score, p[i].var_px2, p[i].cluster);
    }
    if (mv_outfile_commit(&of, err, sizeof err) != MV_OK) {
        fprintf(stderr, "mavric: recognize: %s\n", err);
        return 0;
    }
    return 1;
}

static int bad(const char *msg, const char *val)
{
    fprintf(stderr, "mavric: recognize: %s '%s'\n", msg, val);
    return 2;
}

static int cmd_recognize(int argc, char **argv)
{
    rig_options o = {0};
    recog_params rp = recog_params_default();
    recognize_flags f = {
        .method = "mavric", .control = "arm", .stages = rp.stages, .top_k = rp.top_k, .candidates = rp.candidates,
        .grid = rp.grid_side, .clusters = rp.clusters, .noise_var = rp.resp.noise_var_px2, .noise_rel = rp.noise_rel, .noise_draws = rp.noise_draws,
        .candidate_sep = rp.candidate_sep_px, .fine_win = rp.fine_win_px, .fine_guess = rp.fine_guess, .depth_gate = rp.lk.depth_gate_mm,
        .grid_spacing = rp.grid_spacing_px, .threshold = NAN, .outlier_var = rp.outlier_min_var_px2, .trim = rp.mrcp_trim,
        .use_depth = rp.resp.use_depth,
        .compensate_camera = rp.compensate_camera, .tip = rp.tip_extend, .tip_band = rp.tip.band_px,
        .far_anchor = rp.grid_far_anchor ? rp.grid_far_ratio : 0, .fallback_near = rp.fallback_near,
        .best_group = rp.top_best_group,
    };
    const arg_spec specs[] = {
        RIG_ARG_SPECS(o),
        {"--method", ARG_STRING, &f.method, "M", "mavric (responsiveness, default) or maxmotion (the baseline: the particles that moved the farthest)", 0, 0, 0},
        {"--stages", ARG_INT, &f.stages, "1|2", "1: coarse only; 2: coarse to fine (default 2)", 1, 2, 0},
        {"--noise-var", ARG_DOUBLE, &f.noise_var, "V", "variance of the noise added to each displacement before scoring, px^2, with --noise-rel 0 (the paper's fixed variant; default 1.6; given alone, it sets --noise-rel 0)", 0, 1e4, &f.noise_var_given},
        {"--noise-rel", ARG_DOUBLE, &f.noise_rel, "F", "> 0: the noise std is F times the exploration's motion scale (RMS per-step displacement of the most-moving coarse particles), ignoring --noise-var (default 0.7); 0: the paper's fixed --noise-var", 0, 99, &f.noise_rel_given},
        {"--noise-draws", ARG_INT, &f.noise_draws, "N", "average the scores over N independent noise draws (default 16)", 1, 64, 0},
        {"--far-anchor", ARG_DOUBLE, &f.far_anchor, "R", "when the fine grids lost the end, the top K may be anchored on the responsive coarse particle that moved farthest, by more than R times the best's position variance: when the best's own grid was lost, only if the walk from the best's top K was rejected and the walk from the anchor's is not; with --fallback-near 1, when every grid lost it, at once (R >= 1; default 1; 0: on the best; docs/results/real-cell.md, sixteenth and seventeenth sessions)", 0, 99, 0},
        {"--fallback-near", ARG_INT, &f.fallback_near, "0|1", "1: when fewer than 3 fine particles are responsive, the top K are the coarse particles within one grid of that anchor (default 1); 0: the coarse ranking's top K, trimmed", 0, 1, 0},
        {"--best-group", ARG_INT, &f.best_group, "0|1", "1: when the trim drops the best particle, the top K are its group (the top K within one fine grid of it) if that group scores higher on average than what the trim kept; 0: as trimmed (default 0: it took ideal random tuning draws 25 and 33 from 0.98 and 0.27 cm to 75.9 and 38.9 cm; docs/results/real-cell.md, seventeenth session)", 0, 1, 0},
        {"--candidate-sep", ARG_DOUBLE, &f.candidate_sep, "PX", "fine-stage candidates at least this far apart at frame 0 (default 20; 0: the plain top N)", 0, 1000, 0},
        {"--top-k", ARG_INT, &f.top_k, "K", "particles averaged into the MRCP (default 15)", 1, RECOG_MAX_TOP_K, 0},
        {"--candidates", ARG_INT, &f.candidates, "N", "coarse particles the fine stage searches around (default 8)", 1, 64, 0},
        {"--grid", ARG_INT, &f.grid, "N", "fine grid side, odd (default 15: 15x15 points)", 1, RECOG_MAX_GRID, 0},
        {"--depth-gate", ARG_DOUBLE, &f.depth_gate, "MM", "Lucas-Kanade windows count only pixels within MM of the point's depth (level 0, both stages; default 20; 0: off)", 0, 1000, 0},
        {"--fine-win", ARG_INT, &f.fine_win, "PX", "the fine stage's Lucas-Kanade window side, odd, px (default 7; the coarse stage keeps 15)", 3, LK_MAX_WIN, 0},
        {"--fine-guess", ARG_INT, &f.fine_guess, "0|1", "1: each fine grid point starts every frame pair at its position plus its candidate's coarse displacement (default 1); 0: at its position", 0, 1, 0},
        {"--grid-spacing", ARG_DOUBLE, &f.grid_spacing, "PX", "spacing of the fine grid, px (default 2)", 0.25, 50, 0},
        {"--steps", ARG_INT, &f.steps, "N", "exploration actions (default: the scenario's [explore] steps, 100)", 0, MV_MAX_STEPS, &f.steps_given},
        {"--threshold", ARG_DOUBLE, &f.threshold, "T", "control-point threshold delta: nats for mavric (default 0.7), px moved for maxmotion (default 20)", 0, 1e6, 0},
        {"--outlier-var", ARG_DOUBLE, &f.outlier_var, "PX2", "control points need a 2-D position variance over the exploration of at least this, px^2 (default 4)", 0, 1e6, 0},
        {"--mrcp-trim", ARG_DOUBLE, &f.trim, "X", "leave out of the MRCP the top-K particles farther from their median than X times the median distance (default 3; 0: the paper's plain mean)", 0, 100, 0},
        {"--tip", ARG_INT, &f.tip, "0|1", "1: move the MRCP from the top-K particles' mean to the tip of their surface on the depth image, away from the body's centre (default 1); 0: the paper's mean", 0, 1, 0},
        {"--tip-band", ARG_DOUBLE, &f.tip_band, "PX", "the tip is the mean of the surface's pixels within PX of its extreme along the walk (default 8)", 0, 100, 0},
        {"--clusters", ARG_INT, &f.clusters, "K", "links: K-means clusters of the control points (default 10; 0: none)", 0, 64, 0},
        {"--compensate-camera", ARG_INT, &f.compensate_camera, "0|1", "1: score displacements relative to the static scene's image motion, a robust affine model per frame pair fitted to the coarse tracks, for a moving (handheld) camera; used only when that motion is at least 0.5 px per step; 0: as tracked (default 1)", 0, 1, 0},
        {"--use-depth", ARG_INT, &f.use_depth, "0|1", "score (du, dv, ddepth) (1, default) or (du, dv) (0)", 0, 1, &f.depth_given},
        {"--control", ARG_STRING, &f.control, "WHO", "arm (default): drive arm 0; distractor: drive arm 1 while arm 0 moves on its own", 0, 0, 0},
        {"--no-pictures", ARG_FLAG, &f.no_pictures, 0, "do not write the PNG pictures", 0, 0, 0},
        {"--json", ARG_FLAG, &f.json, 0, "print one JSON object with the result and its evaluation as the last line", 0, 0, 0},
        {0},
    };
    const arg_command cmd = {
        "mavric recognize --scenario FILE [--method mavric|maxmotion] [--stages 1|2] [--noise-var V]\n"
        "                 [--top-k K] [--steps N] [--seed S] [--out DIR] [--control arm|distractor] [--json]",
        "Self-recognition (paper, sec. III-A): N small random joint-velocity actions, every frame\n"
        "kept; Shi-Tomasi corners on frame 0 tracked through all frames and scored by their\n"
        "responsiveness I(dS; A) (coarse stage); 15x15 grids around the best re-tracked and\n"
        "scored (fine stage); the MRCP is the mean (u, v, depth) of the top K, moved to the tip\n"
        "of their surface on the depth image (--tip; the particles cannot sit on a thin or\n"
        "untextured tip, but the surface they are on reaches it). Control points\n"
        "are the coarse particles above the threshold that pass the position-variance outlier\n"
        "test, clustered into links by K-means on their position histories.\n"
        "With the simulator the result is evaluated against ground truth the method never\n"
        "sees: ee_error_cm (3-D distance of the back-projected MRCP from the true end-effector\n"
        "point, at the last frame), ee0_error_cm (the same for the frame-0 MRCP, mrcp0, against\n"
        "the end-effector on the first frame), region_hit (a pixel within 3 px of the MRCP shows the\n"
        "end-effector region), body_precision and body_recall of the control points.\n"
        "Writes coarse.png, fine.png, mrcp.png and links.png (drawn on frame 0) and\n"
        "particles.csv (every scored particle) in the run directory, and publishes MAVRIC_RECOG_COARSE, MAVRIC_RECOG_FINE, MAVRIC_MRCP and\n"
        "MAVRIC_CONTROL_POINTS. Exit status 2 when the exploration cannot give an answer\n"
        "(no texture in view, every particle lost, too few steps).",
        specs, 0, 0,
    };
    int r = args_parse(&cmd, argc, argv, NULL, NULL);
    if (r != ARGS_OK)
        return r == ARGS_HELP ? 0 : 2;
    if (strcmp(f.method, "mavric") == 0)
        rp.method = RECOG_MAVRIC;
    else if (strcmp(f.method, "maxmotion") == 0)
        rp.method = RECOG_MAXMOTION;
    else
        return bad("--method must be mavric or maxmotion, not", f.method);
    int distractor = 0;
    if (strcmp(f.control, "distractor") == 0)
        distractor = 1;
    else if (strcmp(f.control, "arm") != 0)
        return bad("--control must be arm or distractor, not", f.control);
    if (f.grid % 2 == 0) {
        fprintf(stderr, "mavric: recognize: --grid must be odd, not %d\n", f.grid);
        return 2;
    }
    if (f.far_anchor > 0 && f.far_anchor < 1) {
        fprintf(stderr, "mavric: recognize: --far-anchor must be 0 (off) or at least 1, not %g\n", f.far_anchor);
        return 2;
    }
    if (distractor && rig_is_hardware()) {
        fprintf(stderr, "mavric: recognize: --control distractor drives the simulator's second arm; there is none "
                        "on hardware\n");
        return 2;
    }
    if (distractor && o.scenario) {
        mv_scenario sc;
        char err[768];
        if (scenario_load(o.scenario, &sc, err, sizeof err) == MV_OK && !sc.sim.distractor) {
            fprintf(stderr, "mavric: recognize: --control distractor needs a scenario with a distractor arm "
                            "([distractor] enabled = 1); %s has none\n", o.scenario);
            return 2;
        }
    }
    o.arm = distractor;

    mv_rig rig;
    if ((r = rig_open("recognize", &o, &rig)) != 0)
        return r;
    if (f.steps_given)
        rig.sc.explore.steps = f.steps;
    const explore_params *ep = &rig.sc.explore;
    if (distractor && sim_set_autonomous(rig.world.sim, 0, rig.sc.sim.distractor_amplitude) != MV_OK) {
        rig_close(&rig);
        return 1;
    }

    rp.max_width = rig.cell.width;
    rp.max_height = rig.cell.height;
    rp.max_steps = ep->steps > 0 ? ep->steps : 1;
    rp.max_dof = rig.cell.dof;
    rp.stages = f.stages;
    rp.top_k = f.top_k;
    rp.candidates = f.candidates;
    rp.grid_side = f.grid;
    rp.grid_spacing_px = f.grid_spacing;
    rp.fine_win_px = f.fine_win;
    rp.fine_guess = f.fine_guess;
    rp.lk.depth_gate_mm = f.depth_gate;
    rp.resp.noise_var_px2 = f.noise_var;
    rp.noise_rel = f.noise_var_given && !f.noise_rel_given ? 0.0 : f.noise_rel;
    rp.noise_draws = f.noise_draws;
    rp.candidate_sep_px = f.candidate_sep;
    rp.grid_far_anchor = f.far_anchor > 0;
    rp.fallback_near = f.fallback_near;
    rp.top_best_group = f.best_group;
    if (f.far_anchor > 0)
        rp.grid_far_ratio = f.far_anchor;
    rp.resp.use_depth = f.use_depth;
    if (!camera_info(rig.cell.camera)->has_depth) {
        /* No depth is a mode: (du, dv) only, and the MRCP stays in the image. */
        if (f.depth_given && f.use_depth) {
            fprintf(stderr, "mavric: recognize: --use-depth 1 needs a camera with depth; this one has none\n");
            rig_close(&rig);
            return 2;
        }
        rp.resp.use_depth = 0;
    }
    rp.compensate_camera = f.compensate_camera;
    rp.resp.seed = rig.sc.sim.seed;
    rp.seed = rig.sc.sim.seed;
    rp.clusters = f.clusters;
    rp.mrcp_trim = f.trim;
    rp.tip_extend = f.tip;
    rp.tip.band_px = f.tip_band;
    rp.outlier_min_var_px2 = f.outlier_var;
    if (isfinite(f.threshold)) {
        rp.control_threshold_nats = f.threshold;
        rp.control_threshold_px = f.threshold;
    }
    recog *rec = NULL;
    size_t npx = (size_t)rig.cell.width * rig.cell.height * 3;
    uint8_t *rgb0 = malloc(npx), *scratch = malloc(npx);
    if (!rgb0 || !scratch || recog_init(&rp, &rec) != MV_OK) {
        fprintf(stderr, "mavric: recognize: cannot set up the recogniser for %dx%d, %d steps\n", rig.cell.width,
                rig.cell.height, ep->steps);
        free(rgb0);
        free(scratch);
        rig_close(&rig);
        return 1;
    }

    /* Everything a replay needs to run the same recognition on the log. */
    telemetry_run_info(rig.tel, "recognize", argc, argv, &rig.sc, rig.cell.width, rig.cell.height, rig.cell.dof,
                       rig.log_frames, &rp);
    int status = 0;
    double t0 = mv_clock_now_s();
    ctl_explore_options eo = {.progress = 1, .rgb_first = rgb0};
    sim_point ee0;
    const int have_ee0 = rig.world.sim && sim_gt_ee(rig.world.sim, rig.cell.arm, &ee0) == MV_OK;
    double err0[5] = {NAN, NAN, NAN, NAN, NAN};
    mv_status s = ctl_explore(&rig.cell, ep, rec, &eo);
    double t1 = mv_clock_now_s();
    recog_result res;
    memset(&res, 0, sizeof res);
    eval_recog_result ev;
    int have_eval = 0;
    double compute_ms = 0;
    if (s != MV_OK) {
        status = 1;
    } else {
        telemetry_phase(rig.tel, rig_time_s(&rig), "coarse", rp.method == RECOG_MAXMOTION ? "maxmotion" : "mavric");
        s = recog_run(rec, &res);
        compute_ms = 1e3 * (mv_clock_now_s() - t1);
        if (s == MV_ERR_INTERRUPTED) {
            status = 1; /* main says which signal and exits 128 + it */
        } else if (s != MV_OK) {
            status = s == MV_ERR_STATE ? 2 : 1;
            fprintf(stderr, "mavric: recognize: no answer from this %d-step exploration of %s\n", ep->steps,
                    rig.sc.path);
        } else {
            fprintf(stderr, "recognize: %d corners, %d coarse and %d fine particles scored in %.0f ms; "
                            "MRCP (%.1f, %.1f) px, %.0f mm\n",
                    res.corners, res.particles_coarse, res.particles_fine, compute_ms, res.mrcp[0], res.mrcp[1],
                    res.mrcp[2]);
            telemetry_recog(rig.tel, rig_time_s(&rig), &rp, &res);
            if (!write_particles_csv(rig.run_dir, &res))
                status = 1;
            if (rig.world.sim)
                have_eval = eval_recog(&rig.cell, &rig.world, rig.cell.arm, &res, &ev) == MV_OK;
            if (have_eval && have_ee0)
                eval_recog_first(&rig.world, &ee0, &res, &err0[0], &err0[1]);
            if (have_eval && have_ee0) {
                err0[2] = ee0.u;
                err0[3] = ee0.v;
                err0[4] = 1e3 * ee0.depth_m;
            }
            if (!f.no_pictures &&
                recog_pictures(rig.run_dir, rgb0, scratch, rig.cell.width, rig.cell.height, rec, &res) != MV_OK) {
                fprintf(stderr, "mavric: recognize: could not write the pictures in %s\n", rig.run_dir);
                status = 1; /* a result lost: not a success */
            }
        }
    }
    telemetry_phase(rig.tel, rig_time_s(&rig), "done", status ? "fault" : "ok");
    if (f.json)
        print_json(&rig, &f, &rp, &res, &ev, have_eval, err0, 1e3 * (t1 - t0), compute_ms, status == 0);
    recog_destroy(rec);
    free(rgb0);
    free(scratch);
    rig_close(&rig);
    return status;
}

MV_COMMAND("recognize", "self-recognition: find the robot's body and end-effector (MRCP) by exploration", cmd_recognize);
