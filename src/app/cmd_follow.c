/* mavric follow: draw the letter C in the image with the MRCP (paper, sec.
 * IV-B "Trajectory following"). */
#include <stdio.h>
#include <string.h>

#include "app/args.h"
#include "app/commands.h"
#include "app/json.h"
#include "app/rig.h"
#include "drivers/cv_shim.h"
#include "eval/eval_follow.h"
#include "eval/eval_follow_pose.h"
#include "eval/eval_oracle.h"

static double g_path[EVAL_MAX_PATH][2];
static eval_draw g_draw;
static eval_follow_pose_result g_pose;

/* --keep-direction / --measure-direction: the tip and the second point of
 * reach --pose, judged on the tool's true direction (eval/eval_follow_pose.h). */
static int follow_direction(mv_rig *rig, ctl_task *t, int keep, double tol_px, int n, int json, int quiet)
{
    eval_follow_pose_options o = {.keep = keep, .tol_px = tol_px, .select = ctl_pose_select_params_default()};
    mv_status s = eval_follow_pose(t, &rig->cell, &rig->world, g_path, n, &o, &g_pose);
    if (s != MV_OK) {
        fprintf(stderr, "mavric: follow: %s: stopped: %s (robot stopped)\n", rig->sc.path, mv_status_str(s));
        return 1;
    }
    const eval_follow_pose_result *r = &g_pose;
    int status = 0;
    if (r->end == CTL_END_LOST || r->end == CTL_END_FAULT || r->end == CTL_END_ERROR) {
        fprintf(stderr, "mavric: follow: drawing ended early: %s (robot stopped)\n", ctl_end_str(r->end));
        status = 1;
    }
    if (!json || !quiet)
        printf("follow %s: %d waypoints, %d reached, %d steps: tip rms %.2f px, max %.2f px; the tool's direction "
               "turned by median %.2f deg, max %.2f deg from pen down\n", keep ? "keeping the direction" : "tip only",
               n, r->waypoints_reached + 1, r->steps, r->rms_px, r->max_px, r->median_dir_deg, r->max_dir_deg);
    if (json) {
        printf("{\"command\":\"follow\",\"scenario\":");
        json_string(stdout, rig->sc.path);
        printf(",\"seed\":%llu,\"method\":\"mavric\",\"shape\":\"C\",\"keep_direction\":%s,\"waypoints\":%d,"
               "\"reached\":%d,\"steps\":%d,\"rms_px\":", (unsigned long long)rig->sc.sim.seed,
               keep ? "true" : "false", n, r->waypoints_reached + 1, r->steps);
        json_number(stdout, r->rms_px);
        printf(",\"max_px\":");
        json_number(stdout, r->max_px);
        printf(",\"median_direction_error_deg\":");
        json_number(stdout, r->median_dir_deg);
        printf(",\"max_direction_error_deg\":");
        json_number(stdout, r->max_dir_deg);
        printf(",\"second_point\":{\"particles\":%d,\"anchored_on_arm\":%d,\"dist_px\":", r->second_n,
               r->anchored_on_arm);
        json_number(stdout, r->second_dist_px);
        printf("},\"end\":");
        json_string(stdout, ctl_end_str(r->end));
        printf("}\n");
    }
    return status;
}

static int cmd_follow(int argc, char **argv)
{
    rig_options o = {0};
    const char *shape = "C", *method = "mavric";
    int json = 0, quiet = 0, explore_steps = -1, max_steps = 30, keep = 0, measure = 0, reacquire = -1, hold_rigid = -1,
        reseed_lost = -1, held_walk = 1;
    double radius_px = 40.0, spacing_px = 4.0, tol_px = 2.0, step_s = 0.05;
    const arg_spec specs[] = {
        RIG_ARG_SPECS(o),
        {"--shape", ARG_STRING, &shape, "C", "the letter to draw (C)", 0, 0, 0},
        {"--method", ARG_STRING, &method, "M", "mavric or oracle (default mavric)", 0, 0, 0},
        {"--radius-px", ARG_DOUBLE, &radius_px, "R", "radius of the C, px (default 40)", 5, 200, 0},
        {"--spacing-px", ARG_DOUBLE, &spacing_px, "D", "distance between waypoints, px (default 4)", 0.5, 50, 0},
        {"--tol-px", ARG_DOUBLE, &tol_px, "T", "a waypoint is reached within this, px (default 2)", 0.1, 20, 0},
        {"--step-s", ARG_DOUBLE, &step_s, "S", "how long each servo action is held, s (default 0.05: actuation noise is per command, so short steps draw finer)", 0.005, 5, 0},
        {"--max-steps", ARG_INT, &max_steps, "N", "servo steps per waypoint at most (default 30)", 1, 1000, 0},
        {"--explore-steps", ARG_INT, &explore_steps, "N", "self-recognition actions (default: the scenario's)", 0, 1000, 0},
        {"--keep-direction", ARG_FLAG, &keep, 0, "hold the tool's direction while drawing: the tip and a second point along the end part (reach --pose's) are servoed together in the image; reports the true direction's turn from pen down (simulator)", 0, 0, 0},
        {"--measure-direction", ARG_FLAG, &measure, 0, "the plain drawing (the tip alone), judged as --keep-direction is: the comparison", 0, 0, 0},
        {"--reacquire", ARG_INT, &reacquire, "0|1", "as reach --reacquire (default 1 with position servos or on hardware, else 0)", 0, 1, 0},
        {"--hold-rigid", ARG_INT, &hold_rigid, "0..3", "how the tip is held while drawing: 0 its offset from the live points held in the image; 1 carried with the points as one rigid body while they fit one; 2 carried by one robust turn and shift of the points since pen down, points off it left out of the fit, the turn given up once the fit was started again three times and not taken with the tip within a tracker window of the points (the default; 0 with --keep-direction or --measure-direction); 3 the same, the shift alone throughout. Measured: docs/results/real-cell.md", 0, 3, 0},
        {"--held-walk", ARG_INT, &held_walk, "0|1", "1 (the default): while the tip is held (--hold-rigid 2 or 3) it is still walked on every frame, and a walk that ends within the tip gate of the held tip is taken, so that the held tip does not drift with points sliding on the part; 0: the held tip alone. Measured: docs/results/real-cell.md, fifteenth session", 0, 1, 0},
        {"--reseed-lost", ARG_INT, &reseed_lost, "N", "live points lost toward a waypoint: up to N times per waypoint undo the last action and seed those of them that look as they did before self-recognition runs again (as reach --reseed-lost; default 0)", 0, 10, 0},
        {"--quiet", ARG_FLAG, &quiet, 0, "no progress lines", 0, 0, 0},
        {"--json", ARG_FLAG, &json, 0, "print one JSON object with the results as the last line", 0, 0, 0},
        {0},
    };
    const arg_command cmd = {
        "mavric follow --scenario FILE --shape C [--json]",
        "Self-recognition, then the MRCP draws the letter C (an arc of 270 deg from its current\n"
        "position) through image-plane waypoints with the 2-D servo. Reports rms_px and max_px,\n"
        "the distance of the true end-effector's projection (offset to the MRCP at pen down\n"
        "removed) from the path, and writes follow.png in the run directory.",
        specs, 0, 0,
    };
    int r = args_parse(&cmd, argc, argv, NULL, NULL);
    if (r != ARGS_OK)
        return r == ARGS_HELP ? 0 : 2;
    if (strcmp(shape, "C") && strcmp(shape, "c")) {
        fprintf(stderr, "mavric: follow: --shape: only C is known, got '%s'\n", shape);
        return 2;
    }
    if (strcmp(method, "mavric") && strcmp(method, "oracle")) {
        fprintf(stderr, "mavric: follow: --method must be mavric or oracle, got '%s'\n", method);
        return 2;
    }
    if (!strcmp(method, "oracle") && rig_is_hardware()) {
        fprintf(stderr, "mavric: follow: --method oracle servos the simulator's true end-effector; there is none on "
                        "hardware\n");
        return 2;
    }
    if ((keep || measure) && (!strcmp(method, "oracle") || rig_is_hardware() || (keep && measure))) {
        fprintf(stderr, "mavric: follow: --%s: %s\n", keep ? "keep-direction" : "measure-direction",
                keep && measure ? "not with --measure-direction" : "MAVRIC on the simulator only (the direction is judged on ground truth)");
        return 2;
    }
    mv_rig rig;
    if ((r = rig_open("follow", &o, &rig)) != 0)
        return r;
    if ((keep || measure) && !rig.world.sim) {
        fprintf(stderr, "mavric: follow: --%s needs the simulator\n", keep ? "keep-direction" : "measure-direction");
        rig_close(&rig);
        return 2;
    }
    ctl_task_params tp;
    rig_task_params(&rig, &tp);
    const int oracle = !strcmp(method, "oracle");
    if (oracle) {
        tp.source = eval_oracle_measure;
        tp.source_ctx = &rig.world;
    }
    tp.progress = !quiet;
    tp.servo.m = 2;
    tp.servo.servo.tol_px = tol_px;
    tp.servo.servo.max_steps = max_steps;
    if (step_s > 0)
        tp.servo.step_s = step_s;
    if (explore_steps >= 0)
        tp.explore.steps = explore_steps;
    if (reacquire >= 0)
        tp.servo.live.reacquire = tp.servo.probe_no_guess = reacquire;
    /* The drawing's default: the body hold with the turn, given up for the
     * shift alone once the set had to be anchored again three times, and
     * not taken while the tip is within a tracker window of its points
     * (--hold-rigid 2; ctl_live_hold.c, BODY_TURN_MAX_RESTARTS,
     * BODY_TURN_NEAR_WINDOWS). Tuning seeds 1-10, real/default, median rms:
     * 4.84 px against 5.40 for the shift alone (3) and 5.69 for the image
     * hold (0); the ideal default 1.85 as the shift alone; docs/results/
     * real-cell.md, eleventh session. --keep-direction and
     * --measure-direction keep the image hold they were measured with. */
    if (hold_rigid < 0 && !keep && !measure)
        hold_rigid = 2;
    if (hold_rigid >= 0)
        tp.servo.hold_rigid = hold_rigid;
    if (reseed_lost >= 0)
        tp.reseed_lost = reseed_lost;
    tp.servo.live.held_walk = held_walk;
    telemetry_run_info(rig.tel, "follow", argc, argv, &rig.sc, rig.cell.width, rig.cell.height, rig.cell.dof,
                       rig.log_frames, oracle ? NULL : &tp.recog);
    ctl_task *t = NULL;
    mv_status s = ctl_task_create(&tp, &rig.cell, &t);
    if (s == MV_OK)
        s = ctl_task_begin(t, &rig.cell);
    int n = 0;
    if (s == MV_OK) {
        double S[3];
        ctl_servo_last(t->sr, S, NULL);
        n = eval_shape_c(S, radius_px, spacing_px, g_path, EVAL_MAX_PATH);
        if (keep || measure) {
            const int st = follow_direction(&rig, t, keep, tol_px, n, json, quiet);
            telemetry_phase(rig.tel, rig_time_s(&rig), "done", st ? "fault" : "ok");
            ctl_task_destroy(t);
            rig_close(&rig);
            return st;
        }
        s = eval_follow(t, &rig.cell, &rig.world, g_path, n, &g_draw);
    }
    int status = 0;
    if (s != MV_OK) {
        fprintf(stderr, "mavric: follow: %s: stopped: %s (robot stopped)\n", rig.sc.path, mv_status_str(s));
        status = 1;
    } else {
        if (g_draw.end == CTL_END_LOST || g_draw.end == CTL_END_FAULT || g_draw.end == CTL_END_ERROR) {
            fprintf(stderr, "mavric: follow: drawing ended early: %s (robot stopped)\n", ctl_end_str(g_draw.end));
            status = 1;
        }
        char path[700];
        snprintf(path, sizeof path, "%s/follow.png", rig.run_dir);
        eval_draw_overlay(rig.cell.rgb, rig.cell.width, rig.cell.height, &g_draw);
        cvshim_write_png8(path, rig.cell.rgb, rig.cell.width, rig.cell.height, 3);
        char csv[700];
        snprintf(csv, sizeof csv, "%s/follow.csv", rig.run_dir);
        if (eval_draw_write_csv(csv, &g_draw) != MV_OK)
            status = 1; /* said by eval_draw_write_csv */
        if (!json || !quiet)
            printf("follow %s: %d waypoints, %d reached, %d steps: rms %.2f px, max %.2f px (MRCP rms %.2f px, "
                   "uncorrected rms %.2f px)\n", method, n, g_draw.waypoints_reached + 1,
                   g_draw.steps, g_draw.rms_px, g_draw.max_px, g_draw.rms_mrcp_px, g_draw.rms_raw_px);
        if (json) {
            printf("{\"command\":\"follow\",\"scenario\":");
            json_string(stdout, rig.sc.path);
            printf(",\"seed\":%llu,\"method\":\"%s\",\"shape\":\"C\",\"waypoints\":%d,\"reached\":%d,\"steps\":%d,"
                   "\"rms_px\":", (unsigned long long)rig.sc.sim.seed, method, n,
                   g_draw.waypoints_reached + 1, g_draw.steps);
            json_number(stdout, g_draw.rms_px);
            printf(",\"max_px\":");
            json_number(stdout, g_draw.max_px);
            printf(",\"rms_mrcp_px\":");
            json_number(stdout, g_draw.rms_mrcp_px);
            printf(",\"rms_uncorrected_px\":");
            json_number(stdout, g_draw.rms_raw_px);
            printf(",\"end\":");
            json_string(stdout, ctl_end_str(g_draw.end));
            printf(",\"png\":");
            json_string(stdout, path);
            printf("}\n");
        }
    }
    telemetry_phase(rig.tel, rig_time_s(&rig), "done", status ? "fault" : "ok");
    ctl_task_destroy(t);
    rig_close(&rig);
    return status;
}

MV_COMMAND("follow", "draw the letter C in the image with the MRCP", cmd_follow);
