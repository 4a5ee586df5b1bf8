/* mavric imitate: robot-to-robot imitation (paper, sec. IV-B): a source
 * arm draws the C with MAVRIC; a target arm, with another base pose, camera
 * pose and lighting and its own self-recognition, servos its MRCP along the
 * source MRCP's observed trajectory mapped into its own view
 * (eval/eval_imitate.h says how, without calibration). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app/args.h"
#include "app/commands.h"
#include "app/json.h"
#include "app/rig.h"
#include "app/scenario.h"
#include "drivers/cv_shim.h"
#include "eval/eval_follow.h"
#include "eval/eval_imitate.h"
#include "recog/mrcp.h"

static double g_src_path[EVAL_MAX_PATH][2], g_tgt_path[EVAL_MAX_PATH][2];
static eval_draw g_src, g_tgt;

typedef struct {
    double step_s, tol_px;
    int max_steps, explore_steps, quiet, hold_rigid, far_points, reseed_lost, held_walk;
} imitate_opts;

/* Opens one arm's rig and task (MAVRIC, 2-D servo) and recognises. */
static int open_arm(const char *role, const char *scenario, const rig_options *base, const char *out_root,
                    const imitate_opts *io, mv_rig *rig, ctl_task **t, int argc, char **argv)
{
    rig_options o = *base;
    char dir[600];
    o.scenario = scenario;
    snprintf(dir, sizeof dir, "%s/%s", out_root, role);
    o.out_dir = dir;
    int r = rig_open("imitate", &o, rig);
    if (r != 0)
        return r;
    if (!rig->world.sim) {
        fprintf(stderr, "mavric: imitate: needs the simulator (ground truth measures the result)\n");
        rig_close(rig);
        return 2;
    }
    ctl_task_params tp;
    rig_task_params(rig, &tp);
    tp.servo.m = 2;
    tp.servo.step_s = io->step_s;
    tp.servo.servo.tol_px = io->tol_px;
    tp.servo.servo.max_steps = io->max_steps;
    /* follow's default (cmd_follow.c says why) */
    tp.servo.hold_rigid = io->hold_rigid >= 0 ? io->hold_rigid : 2;
    tp.servo.live.held_walk = io->held_walk;
    if (io->reseed_lost >= 0)
        tp.reseed_lost = io->reseed_lost;
    tp.progress = !io->quiet;
    if (io->explore_steps >= 0)
        tp.explore.steps = io->explore_steps;
    telemetry_run_info(rig->tel, "imitate", argc, argv, &rig->sc, rig->cell.width, rig->cell.height, rig->cell.dof,
                       rig->log_frames, &tp.recog);
    mv_status s = ctl_task_create(&tp, &rig->cell, t);
    if (s == MV_OK)
        s = ctl_task_begin(*t, &rig->cell);
    if (s != MV_OK) {
        fprintf(stderr, "mavric: imitate: %s arm (%s): self-recognition failed: %s (robot stopped)\n", role,
                scenario, mv_status_str(s));
        ctl_task_destroy(*t);
        *t = NULL;
        rig_close(rig);
        return 1;
    }
    return 0;
}

/* The far group's grouping distance, in motion scales (recog_result.
 * motion_px): three, one tracker window (21 px) at the reference cell's
 * 7 px (docs/scale.md). */
#define FAR_LINK_MOTIONS 3.0

/* The target's far points (eval_imitate_far_points) seeded in place of its
 * MRCP's, S* their mean. Returns how many (0: the MRCP's kept). */
static int target_far_points(ctl_task *t, ctl_cell *cell, int far)
{
    float u[RECOG_MAX_TOP_K], v[RECOG_MAX_TOP_K], u0[RECOG_MAX_TOP_K], v0[RECOG_MAX_TOP_K];
    const int n = eval_imitate_far_points(&t->res, far, t->p.recog.top_k, t->p.recog.top_rel,
                                          FAR_LINK_MOTIONS * t->res.motion_px, t->p.recog.grid_spacing_px,
                                          ctl_servo_get_params(t->sr)->min_points, u, v, u0, v0);
    if (n < 1)
        return 0;
    ctl_servo_set_tip_gap(t->sr, 0);
    if (ctl_servo_seed(t->sr, cell, u, v, n, NULL) != MV_OK) {
        /* too few tracked: back to the MRCP's own points */
        float mu[RECOG_MAX_TOP_K], mv[RECOG_MAX_TOP_K];
        const int m = mrcp_top_k(&t->res, NULL, NULL, mu, mv, NULL);
        ctl_servo_set_tip_gap(t->sr, t->res.mrcp_source == RECOG_MRCP_TIP ? t->res.tip_walk.gap_px : 0);
        (void)ctl_servo_seed(t->sr, cell, mu, mv, m, t->res.tip_dir);
        return 0;
    }
    t->n_top = n;
    for (int i = 0; i < n; i++) {
        t->u0[i] = u0[i];
        t->v0[i] = v0[i];
        t->u1[i] = u[i];
        t->v1[i] = v[i];
    }
    return n;
}

static int cmd_imitate(int argc, char **argv)
{
    rig_options o = {0};
    const char *source = NULL, *target = NULL;
    imitate_opts io = {.step_s = 0.05, .tol_px = 2.0, .max_steps = 30, .explore_steps = -1, .hold_rigid = -1,
                       .far_points = 0, .reseed_lost = -1, .held_walk = 0};
    double radius_px = 40.0, spacing_px = 4.0;
    int json = 0;
    const arg_spec specs[] = {
        {"--source", ARG_STRING, &source, "FILE", "scenario of the source arm (required)", 0, 0, 0},
        {"--target", ARG_STRING, &target, "FILE", "scenario of the target arm (required)", 0, 0, 0},
        {"--seed", ARG_U64, &o.seed, "S", "seed of both scenes (default: the scenarios')", 0, 0, &o.seed_given},
        {"--out", ARG_STRING, &o.out_dir, "DIR", "run directory (default runs/imitate)", 0, 0, 0},
        {"--no-log", ARG_FLAG, &o.no_log, 0, "publish no telemetry", 0, 0, 0},
        {"--radius-px", ARG_DOUBLE, &radius_px, "R", "radius of the source's C, px (default 40)", 5, 200, 0},
        {"--spacing-px", ARG_DOUBLE, &spacing_px, "D", "distance between waypoints, px (default 4)", 0.5, 50, 0},
        {"--step-s", ARG_DOUBLE, &io.step_s, "S", "how long each servo action is held, s (default 0.05)", 0.005, 5, 0},
        {"--explore-steps", ARG_INT, &io.explore_steps, "N", "self-recognition actions (default: the scenarios')", 0, 1000, 0},
        {"--hold-rigid", ARG_INT, &io.hold_rigid, "0..3", "as follow --hold-rigid, on both arms (default 2)", 0, 3, 0},
        {"--far-points", ARG_INT, &io.far_points, "0..2", "the target draws with the group of its top K that reaches farthest when its MRCP is on another: 1 the top K of the MRCP's stage, 2 of both stages; 0 (the default): with its MRCP (1 was the default for one session: better on tuning seeds 1-10, worse on reporting seeds 11-20 and fresh seeds 21-30)", 0, 2, 0},
        {"--held-walk", ARG_INT, &io.held_walk, "0|1", "as follow --held-walk, on both arms (default 0: with 1 ideal tuning seed 3 gave up, 2.13 -> 21.43 px, though the real cell went 19.05 -> 16.84; docs/results/real-cell.md, fifteenth session)", 0, 1, 0},
        {"--reseed-lost", ARG_INT, &io.reseed_lost, "N", "as follow --reseed-lost, on both arms (default 0)", 0, 10, 0},
        {"--quiet", ARG_FLAG, &io.quiet, 0, "no progress lines", 0, 0, 0},
        {"--json", ARG_FLAG, &json, 0, "print one JSON object with the results as the last line", 0, 0, 0},
        {0},
    };
    const arg_command cmd = {
        "mavric imitate --source FILE --target FILE [--json]",
        "The source arm recognises itself and draws the letter C with its MRCP; the target arm\n"
        "(its own scene, camera and lighting) recognises itself and follows the source MRCP's\n"
        "observed path, mapped into its view by displacements from each MRCP's start scaled by\n"
        "the ratio of their image-space reach during exploration. When the target's MRCP\n"
        "particles are not the group of its top K that reaches farthest over the exploration,\n"
        "with --far-points 1 the target draws with that group instead. Reports rms_px between the\n"
        "commanded and the achieved path (true end-effector, offset at the start removed) and\n"
        "writes imitate.png (source | target), source.csv and target.csv (each arm's samples, as\n"
        "follow.csv) in the run directory.",
        specs, 0, 0,
    };
    int r = args_parse(&cmd, argc, argv, NULL, NULL);
    if (r != ARGS_OK)
        return r == ARGS_HELP ? 0 : 2;
    if (!source || !target) {
        fprintf(stderr, "mavric: imitate: --source FILE and --target FILE are required\n");
        return 2;
    }
    const char *root = o.out_dir ? o.out_dir : "runs/imitate";
    if (rig_mkdirs(root) != MV_OK) {
        fprintf(stderr, "mavric: imitate: --out %s: cannot create the run directory\n", root);
        return 2;
    }

    /* Both scenarios are read before either arm moves: a bad --target is bad
     * input (exit 2), not something found after the source has run. */
    const char *files[2] = {source, target}, *flags[2] = {"--source", "--target"};
    for (int i = 0; i < 2; i++) {
        static mv_scenario sc;
        char err[700];
        if (scenario_load(files[i], &sc, err, sizeof err) != MV_OK) {
            fprintf(stderr, "mavric: imitate: %s %s\n", flags[i], err);
            return 2;
        }
    }

    /* 1. The source draws the C. */
    mv_rig rig;
    ctl_task *t = NULL;
    if ((r = open_arm("source", source, &o, root, &io, &rig, &t, argc, argv)) != 0)
        return r;
    double S0[3];
    ctl_servo_last(t->sr, S0, NULL);
    int n = eval_shape_c(S0, radius_px, spacing_px, g_src_path, EVAL_MAX_PATH);
    mv_status s = eval_follow(t, &rig.cell, &rig.world, g_src_path, n, &g_src);
    double reach_s = ctl_task_explore_reach_px(t);
    const int w = rig.cell.width, h = rig.cell.height;
    uint8_t *pic = calloc((size_t)2 * w * h * 3, 1);
    if (s == MV_OK && pic) {
        eval_draw_overlay(rig.cell.rgb, w, h, &g_src);
        for (int y = 0; y < h; y++)
            memcpy(pic + (size_t)y * 2 * w * 3, rig.cell.rgb + (size_t)y * w * 3, (size_t)w * 3);
    }
    int src_n = g_src.n;
    ctl_task_destroy(t);
    rig_close(&rig);
    if (s != MV_OK || !pic || src_n < 2) {
        fprintf(stderr, "mavric: imitate: the source arm could not draw (%s)\n", s != MV_OK ? mv_status_str(s) : "no path");
        free(pic);
        return 1;
    }

    /* 2. The target follows the source MRCP's path, mapped into its view. */
    if ((r = open_arm("target", target, &o, root, &io, &rig, &t, argc, argv)) != 0) {
        free(pic);
        return r;
    }
    if (rig.cell.width != w || rig.cell.height != h) {
        fprintf(stderr, "mavric: imitate: --target %s: the two cameras must have the same image size\n", target);
        ctl_task_destroy(t);
        rig_close(&rig);
        free(pic);
        return 2;
    }
    const int far_n = io.far_points ? target_far_points(t, &rig.cell, io.far_points) : 0;
    double T0[3];
    ctl_servo_last(t->sr, T0, NULL);
    double reach_t = ctl_task_explore_reach_px(t);
    double scale = eval_imitate_scale(reach_s, reach_t);
    int m = eval_imitate_path((const double(*)[2])g_src.mrcp, src_n, spacing_px, scale, T0, g_tgt_path);
    s = eval_follow(t, &rig.cell, &rig.world, g_tgt_path, m, &g_tgt);
    int status = 0;
    if (s != MV_OK) {
        fprintf(stderr, "mavric: imitate: the target arm stopped: %s (robot stopped)\n", mv_status_str(s));
        status = 1;
    } else {
        eval_draw_overlay(rig.cell.rgb, w, h, &g_tgt);
        for (int y = 0; y < h; y++)
            memcpy(pic + ((size_t)y * 2 * w + w) * 3, rig.cell.rgb + (size_t)y * w * 3, (size_t)w * 3);
        char png[700];
        snprintf(png, sizeof png, "%s/imitate.png", root);
        cvshim_write_png8(png, pic, 2 * w, h, 3);
        /* Each arm's samples (true end-effector and MRCP against its own
         * path), as follow.csv: where a target's rms comes from. */
        const eval_draw *arms[2] = {&g_src, &g_tgt};
        const char *names[2] = {"source", "target"};
        for (int a = 0; a < 2; a++) {
            char csv[700];
            snprintf(csv, sizeof csv, "%s/%s.csv", root, names[a]);
            if (eval_draw_write_csv(csv, arms[a]) != MV_OK)
                status = 1; /* said by eval_draw_write_csv */
        }
        if (!json || !io.quiet)
            printf("imitate: source C %d waypoints (rms %.2f px); target %d waypoints, scale %.3f: rms %.2f px, "
                   "max %.2f px (MRCP rms %.2f px)\n", n, g_src.rms_px, m, scale, g_tgt.rms_px, g_tgt.max_px,
                   g_tgt.rms_mrcp_px);
        if (json) {
            printf("{\"command\":\"imitate\",\"source\":");
            json_string(stdout, source);
            printf(",\"target\":");
            json_string(stdout, target);
            printf(",\"scale\":");
            json_number(stdout, scale);
            printf(",\"source_rms_px\":");
            json_number(stdout, g_src.rms_px);
            printf(",\"waypoints\":%d,\"rms_px\":", m);
            json_number(stdout, g_tgt.rms_px);
            printf(",\"max_px\":");
            json_number(stdout, g_tgt.max_px);
            printf(",\"rms_mrcp_px\":");
            json_number(stdout, g_tgt.rms_mrcp_px);
            printf(",\"far_points\":%d", far_n);
            printf(",\"end\":");
            json_string(stdout, ctl_end_str(g_tgt.end));
            printf(",\"png\":");
            json_string(stdout, png);
            printf("}\n");
        }
    }
    ctl_task_destroy(t);
    rig_close(&rig);
    free(pic);
    return status;
}

MV_COMMAND("imitate", "a target arm follows the MRCP path a source arm drew", cmd_imitate);
