/* mavric reach: 3-D point reaching with MAVRIC or Oracle VS (paper, sec.
 * IV-B, Table I). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app/args.h"
#include "app/commands.h"
#include "app/goal_listen.h"
#include "app/json.h"
#include "app/recog_pictures.h"
#include "app/rig.h"
#include "eval/eval_oracle.h"
#include "eval/eval_point.h"
#include "eval/eval_pose.h"
#include "eval/eval_reach.h"

/* Why and when each self-recognition after the first began (a tool
 * change, lost points): "actions" counts the robot actions sent before it;
 * with r (eval_reach, the simulator), that recognition's own errors against
 * the true end-effector then: its MRCP (cm, px) and the live S* seeded from
 * it (px), and where its MRCP came from (mrcp_source, tip_reject as recognize --json's). */
static void print_events(const mv_rig *rig, const ctl_task *t, const eval_reach_result *r)
{
    printf(",\"tool_change_at_step\":%d,\"rerecognitions_at\":[", rig->sc.tool_change_at_step);
    for (int i = 0; i < t->n_events; i++) {
        printf("%s{\"actions\":%ld,\"why\":\"%s\"", i ? "," : "", t->events[i].grabs - 1,
               t->events[i].why < 0 ? "points lost" : ctl_change_str(t->events[i].why));
        const int k = t->events[i].recognition;
        if (r && k >= 0 && k < r->n_recogs) {
            printf(",\"ee_error_cm\":");
            json_number(stdout, r->recog_error_cm[k]);
            printf(",\"ee_error_px\":");
            json_number(stdout, r->recog_error_px[k]);
            printf(",\"s_off_px\":");
            json_number(stdout, r->recog_s_off_px[k]);
            printf(",\"mrcp_source\":\"%s\",\"tip_reject\":%d", r->recog_tip[k] ? "tip" : "mean",
                   r->recog_tip_reject[k]);
        }
        /* the recognitions run again after it (p.recheck): the last is in use, or
         * the first frame of one of them (first_frame_of: 0 the event's own) */
        const int n = t->events[i].rechecks, ff = t->events[i].first_frame, u = k + n;
        printf(",\"rechecks\":%d", n);
        if (ff >= 0)
            printf(",\"first_frame_of\":%d", ff); /* seeded on that one's first frame: no error of its own */
        else if (n > 0 && r && u >= 0 && u < r->n_recogs) {
            printf(",\"used_ee_error_cm\":");
            json_number(stdout, r->recog_error_cm[u]);
        }
        printf("}");
    }
    printf("],\"reseeds\":%d,\"rechecks\":%d", t->reseeds, t->rechecks);
}

/* ,"steps":[...],"ends":[...],"final_err_px":[...] of the goals' results. */
static void print_outcomes(const ctl_goal_result *res, int n)
{
    printf(",\"steps\":[");
    for (int k = 0; k < n; k++)
        printf("%s%d", k ? "," : "", res[k].steps);
    printf("],\"ends\":[");
    for (int k = 0; k < n; k++) {
        printf(k ? "," : "");
        json_string(stdout, ctl_end_str(res[k].end));
    }
    printf("],\"final_err_px\":[");
    for (int k = 0; k < n; k++) {
        printf(k ? "," : "");
        json_number(stdout, res[k].err_px);
    }
    printf("]");
}

static void print_json(const mv_rig *rig, const char *method, const ctl_task *t, ctl_between between,
                       const eval_reach_result *r)
{
    printf("{\"command\":\"reach\",\"scenario\":");
    json_string(stdout, rig->sc.path);
    printf(",\"seed\":%llu,\"method\":\"%s\",\"goals\":%d,\"median_error_cm\":",
           (unsigned long long)rig->sc.sim.seed, method, r->n);
    json_number(stdout, r->median_error_cm);
    printf(",\"etr\":");
    json_number(stdout, r->etr);
    printf(",\"errors_cm\":");
    json_numbers(stdout, r->error_cm, r->n);
    print_outcomes(r->res, r->n);
    printf(",\"mrcp_off_px\":");
    json_numbers(stdout, r->s_off_px, r->n);
    printf(",\"mrcp_off_depth_mm\":");
    json_numbers(stdout, r->s_off_depth_mm, r->n);
    printf(",\"mrcp_off_cm\":");
    json_numbers(stdout, r->s_off_cm, r->n);
    printf(",\"servo_off_cm\":");
    json_numbers(stdout, r->s_goal_cm, r->n);
    printf(",\"recognitions\":%d,\"reacquired\":%d,\"return_found\":%d,\"recog_ee_error_cm\":", t->recognitions,
           ctl_servo_reacquired(t->sr), t->return_found);
    json_number(stdout, r->have_recog ? r->recog.ee_error_cm : NAN);
    printf(",\"recog_ee_error_px\":");
    json_number(stdout, r->have_recog ? r->recog.ee_error_px : NAN);
    if (r->have_recog)
        printf(",\"recog_region_hit\":%s,\"recog_mrcp_source\":\"%s\"", r->recog.region_hit ? "true" : "false",
               r->first_recog_tip ? "tip" : "mean");
    printf(",\"eta\":%g,\"out\":", t->p.servo.servo.eta);
    json_string(stdout, rig->run_dir);
    printf(",\"stale_frames\":%lu,\"dropped_frames\":%lu", rig->cell.stale, rig->cell.dropped);
    printf(",\"between\":\"%s\",\"return_steps\":[", ctl_between_str(between));
    for (int k = 0; k < r->n; k++)
        printf("%s%d", k ? "," : "", r->return_steps[k]);
    printf("],\"start_error_cm\":");
    json_numbers(stdout, r->start_error_cm, r->n);
    if (t->p.servo.detect_change || rig->sc.tool_change_at_step > 0)
        print_events(rig, t, r);
    printf(",\"ms\":%.1f}\n", r->ms);
}

/* The 3-D error needs the goal's place in the world, which a goal given
 * with --goal/--goals-from does not have: those rows say "-" there, and
 * the summary gives the image error instead. */
static void print_table(const char *method, const eval_reach_result *r)
{
    double px[EVAL_MAX_GOALS];
    printf("goal  az_deg  el_deg   goal_u   goal_v  goal_mm  steps  end            error_cm  err_px\n");
    for (int k = 0; k < r->n; k++) {
        printf("%4d  %6.0f  %6.0f  %7.1f  %7.1f  %7.1f  %5d  %-13s", k, r->goal[k].az_deg, r->goal[k].el_deg,
               r->goal[k].cam[0], r->goal[k].cam[1], r->goal[k].cam[2], r->res[k].steps, ctl_end_str(r->res[k].end));
        if (isfinite(r->error_cm[k]))
            printf("  %8.2f", r->error_cm[k]);
        else
            printf("  %8s", "-");
        printf("  %6.1f\n", r->res[k].err_px);
        px[k] = r->res[k].err_px;
    }
    if (isfinite(r->median_error_cm))
        printf("%s: median error %.2f cm, ETR %.2f (%d goals)\n", method, r->median_error_cm, r->etr, r->n);
    else
        printf("%s: median image error %.1f px, ETR %.2f (%d goals)\n", method, eval_median(px, r->n), r->etr,
               r->n);
}

/* --point link:N or U,V: the goals are poses the point reached in the
 * simulator (eval/eval_point.h). */
static void print_point_json(const mv_rig *rig, const char *point, const ctl_task *t, const eval_point_result *r)
{
    printf("{\"command\":\"reach\",\"scenario\":");
    json_string(stdout, rig->sc.path);
    printf(",\"seed\":%llu,\"method\":\"mavric\",\"point\":", (unsigned long long)rig->sc.sim.seed);
    json_string(stdout, point);
    printf(",\"link\":%d,\"links\":%d,\"particles\":%d,\"anchored_on_arm\":%d,\"goals\":%d,\"median_error_cm\":",
           r->link, r->links, r->particles, r->anchored_on_arm, r->n);
    json_number(stdout, r->median_error_cm);
    printf(",\"etr\":");
    json_number(stdout, r->etr);
    printf(",\"errors_cm\":");
    json_numbers(stdout, r->error_cm, r->n);
    printf(",\"goal_dist_cm\":");
    json_numbers(stdout, r->goal_dist_cm, r->n);
    print_outcomes(r->res, r->n);
    printf(",\"recognitions\":%d,\"eta\":%g,\"between\":\"reset\",\"out\":", t->recognitions,
           t->p.servo.servo.eta);
    json_string(stdout, rig->run_dir);
    if (t->p.servo.detect_change || rig->sc.tool_change_at_step > 0)
        print_events(rig, t, NULL);
    printf(",\"ms\":%.1f}\n", r->ms);
}

static void print_point_table(const char *point, const eval_point_result *r)
{
    printf("goal  goal_u   goal_v  goal_mm  dist_cm  steps  end            error_cm\n");
    for (int k = 0; k < r->n; k++)
        printf("%4d  %7.1f  %7.1f  %7.1f  %7.2f  %5d  %-13s  %8.2f\n", k, r->goal[k].cam[0], r->goal[k].cam[1],
               r->goal[k].cam[2], r->goal_dist_cm[k], r->res[k].steps, ctl_end_str(r->res[k].end), r->error_cm[k]);
    printf("point %s (link %d of %d): median error %.2f cm, ETR %.2f (%d goals)\n", point, r->link, r->links,
           r->median_error_cm, r->etr, r->n);
}

/* --pose: tip and direction (eval/eval_pose.h). */
static void print_pose_json(const mv_rig *rig, const ctl_task *t, const eval_pose_options *po,
                            const eval_pose_result *r)
{
    printf("{\"command\":\"reach\",\"scenario\":");
    json_string(stdout, rig->sc.path);
    printf(",\"seed\":%llu,\"method\":\"mavric\",\"pose\":\"%s\",\"goals\":%d,\"median_error_cm\":",
           (unsigned long long)rig->sc.sim.seed, po->position_only ? "position-only" : "tip+direction", r->n);
    json_number(stdout, r->median_error_cm);
    printf(",\"median_direction_error_deg\":");
    json_number(stdout, r->median_direction_error_deg);
    printf(",\"etr\":");
    json_number(stdout, r->etr);
    printf(",\"errors_cm\":");
    json_numbers(stdout, r->error_cm, r->n);
    printf(",\"direction_errors_deg\":");
    json_numbers(stdout, r->dir_error_deg, r->n);
    printf(",\"goal_dist_cm\":");
    json_numbers(stdout, r->goal_dist_cm, r->n);
    printf(",\"goal_turn_deg\":");
    json_numbers(stdout, r->goal_turn_deg, r->n);
    print_outcomes(r->res, r->n);
    printf(",\"second_point\":{\"particles\":%d,\"anchored_on_arm\":%d,\"candidates\":%d,\"dist_px\":",
           r->second.n, r->anchored_on_arm, r->second.candidates);
    json_number(stdout, r->second.dist0_px);
    printf(",\"length_px\":");
    json_number(stdout, r->second.length_px);
    printf(",\"lever_cm\":");
    json_number(stdout, r->lever_cm);
    printf("},\"recognitions\":%d,\"eta\":%g,\"between\":\"reset\",\"out\":", t->recognitions,
           t->p.servo.servo.eta);
    json_string(stdout, rig->run_dir);
    printf(",\"ms\":%.1f}\n", r->ms);
}

static void print_pose_table(const eval_pose_options *po, const eval_pose_result *r)
{
    printf("goal  tip_u    tip_v  tip_mm  dist_cm  turn_deg  steps  end            tip_cm  dir_deg\n");
    for (int k = 0; k < r->n; k++)
        printf("%4d  %6.1f  %6.1f  %6.1f  %7.2f  %8.2f  %5d  %-13s  %6.2f  %7.2f\n", k, r->goal_tip_cam[k][0],
               r->goal_tip_cam[k][1], r->goal_tip_cam[k][2], r->goal_dist_cm[k], r->goal_turn_deg[k], r->res[k].steps,
               ctl_end_str(r->res[k].end), r->error_cm[k], r->dir_error_deg[k]);
    printf("pose (%s; second point %.0f px from the tip, %d particles): median tip error %.2f cm, direction %.2f deg, "
           "ETR %.2f (%d goals)\n", po->position_only ? "position only" : "tip and direction", r->second.dist0_px,
           r->second.n, r->median_error_cm, r->median_direction_error_deg, r->etr, r->n);
}

/* links.png in the run directory, on the first exploration frame (grey),
 * with the point's particles in red. */
typedef struct {
    const mv_rig *rig;
} links_ctx;

static void draw_links(void *ctx, const ctl_task *t)
{
    const mv_rig *rig = ((const links_ctx *)ctx)->rig;
    const int w = rig->cell.width, h = rig->cell.height;
    const frame_store *fs = recog_frames(t->rec);
    if (!fs || frame_store_count(fs) < 1)
        return;
    uint8_t *rgb = malloc((size_t)w * h * 3), *scratch = malloc((size_t)w * h * 3);
    mv_image_u8 g = frame_store_grey(fs, 0);
    if (rgb && scratch && g.width == w && g.height == h) {
        for (int y = 0; y < h; y++)
            for (int x = 0; x < w; x++)
                memset(rgb + 3 * ((size_t)y * w + x), g.data[(size_t)y * g.stride + x], 3);
        if (recog_links_picture(rig->run_dir, rgb, scratch, w, h, t->rec, &t->res, t->p.recog.top_k, &t->point0) !=
            MV_OK)
            fprintf(stderr, "mavric: reach: could not write links.png in %s\n", rig->run_dir);
    }
    free(rgb);
    free(scratch);
}

/* U,V (an image-plane goal) or U,V,MM (a 3-D one): the count of numbers, or 0. */
static int parse_goal(const char *s, double g[3])
{
    char extra;
    g[2] = 0;
    int n = s ? sscanf(s, "%lf,%lf,%lf%c", &g[0], &g[1], &g[2], &extra) : 0;
    if ((n != 2 && n != 3) || !isfinite(g[0]) || !isfinite(g[1]) || !isfinite(g[2]))
        return 0;
    if (n == 3 && !(g[2] > 0))
        return 0;
    return n;
}

/* --accept-goals: after self-recognition, each goal that comes on
 * MAVRIC_GOAL is reached from wherever the arm is, until a stop message, a
 * log that ends, or wait_s without a goal. The servo's dimension is the
 * camera's: 3-D goals with depth, image-plane goals without; a goal of the
 * other kind is skipped with a message. Returns an exit status. */
static int accept_goals(mv_rig *rig, ctl_task *t, goal_listener *gl, double wait_s, int json)
{
    const int m = t->p.servo.m;
    mv_status s = ctl_task_begin(t, &rig->cell);
    if (s != MV_OK) {
        fprintf(stderr, "mavric: reach: self-recognition failed: %s (robot stopped)\n", mv_status_str(s));
        return 1;
    }
    fprintf(stderr, "reach: listening for goals on MAVRIC_GOAL (%s; %.0f s without one ends the run)\n",
            m == 3 ? "u, v and depth" : "u, v: the camera has no depth", wait_s);
    int taken = 0, reached = 0, skipped = 0, status = 0;
    for (;;) {
        listened_goal g;
        s = goal_listener_next(gl, wait_s, &g);
        if (s == MV_ERR_TIMEOUT) {
            fprintf(stderr, "reach: no goal for %.0f s: done\n", wait_s);
            break;
        }
        if (s != MV_OK || g.stop)
            break;
        const double G[3] = {g.u_px, g.v_px, g.depth_mm};
        const double probe[3] = {g.u_px, g.v_px, 1.0};
        if (!eval_goal_in_image(rig->cell.width, rig->cell.height, probe, 0.0) || (m == 3) != (g.depth_mm > 0)) {
            fprintf(stderr, "mavric: reach: goal (%.1f, %.1f, %.0f) skipped: %s\n", g.u_px, g.v_px, g.depth_mm,
                    m == 3 && g.depth_mm <= 0 ? "it has no depth and this servo reaches in 3-D"
                    : m == 2 && g.depth_mm > 0 ? "a 3-D goal, and the camera gives no depth"
                                               : "outside the image");
            skipped++;
            continue;
        }
        ctl_goal_result res;
        s = ctl_task_goal(t, &rig->cell, G, taken, NULL, NULL, &res);
        taken++;
        if (s != MV_OK || res.end == CTL_END_FAULT) {
            fprintf(stderr, "mavric: reach: stopped: %s (robot stopped)\n", mv_status_str(s != MV_OK ? s : MV_ERR_DEVICE));
            status = 1;
            break;
        }
        reached += res.end == CTL_END_CONVERGED;
        fprintf(stderr, "reach: goal %d (%.1f, %.1f%s): %s after %d steps, %.1f px away\n", taken, g.u_px, g.v_px,
                m == 3 ? ", depth" : "", ctl_end_str(res.end), res.steps, res.err_px);
    }
    if (json)
        printf("{\"command\":\"reach\",\"accepted\":%d,\"reached\":%d,\"skipped\":%d,\"stale_frames\":%lu,"
               "\"dropped_frames\":%lu,\"ok\":%s}\n",
               taken, reached, skipped, rig->cell.stale, rig->cell.dropped, status ? "false" : "true");
    return status;
}

static int cmd_reach(int argc, char **argv)
{
    rig_options o = {0};
    const char *method = "mavric", *goal = NULL, *between = NULL, *point = "mrcp";
    int goals = 9, max_steps = 150, explore_steps = -1, json = 0, quiet = 0, tip = 1, rerecog = -1;
    int goals_given = 0, radius_given = 0, accept = 0, detect_change = 0, pose = 0, position_only = 0;
    int reacquire = -1, reseed_lost = -1, refind = -1, return_search = -1, lost_return = 1, rebase_recovery = 0;
    int recheck = -1;
    double pose_tol = -1, pose_depth2 = -1;
    const char *goal_url = NULL;
    double goal_wait_s = 60;
    double radius_cm = 15.0, eta = 0.0;
    const arg_spec specs[] = {
        RIG_ARG_SPECS(o),
        {"--method", ARG_STRING, &method, "M", "mavric (self-recognition + servo) or oracle (servo on the true end-effector); default mavric", 0, 0, 0},
        {"--between", ARG_STRING, &between, "B", "before each goal: reset (the simulated cell back to its first frame; the default with velocity servos, refused with position servos and on hardware), return (the arm driven back to its start pose, the live points tracked through it; the default with position servos) or sequence (on from where the last goal ended; the default on hardware)", 0, 0, 0},
        {"--goals", ARG_INT, &goals, "N", "goals of the 3 x 3 set to run (default 9; the simulator only)", 1, 9, &goals_given},
        {"--max-steps", ARG_INT, &max_steps, "N", "servo steps per goal at most (default 150)", 1, 10000, 0},
        {"--radius-cm", ARG_DOUBLE, &radius_cm, "R", "distance of the goals from the end-effector, cm (default 15; the simulator only)", 0.5, 100, &radius_given},
        {"--goal", ARG_STRING, &goal, "U,V[,MM]", "one goal in the camera instead of the set: pixels, and depth in mm for a 3-D goal", 0, 0, 0},
        {"--explore-steps", ARG_INT, &explore_steps, "N", "self-recognition actions (default: the scenario's)", 0, 1000, 0},
        {"--eta", ARG_DOUBLE, &eta, "X", "servo rate eta (default 0.5)", 0.001, 2, 0},
        {"--point", ARG_STRING, &point, "P", "the point servoed: mrcp (default), link:N (the control point of discovered link N, numbered from the base 0 to the end; negative from the end: link:-1 is the last) or U,V (the particles nearest that pixel of the first frame); see links.png in the run directory", 0, 0, 0},
        {"--pose", ARG_FLAG, &pose, 0, "servo the tool's pose: the tip and a second point along the end part, one 6-D feature vector; the goals are poses the arm reaches in the simulator; reports tip error (cm) and direction error (deg)", 0, 0, 0},
        {"--position-only", ARG_FLAG, &position_only, 0, "with --pose: the same goals reached by the tip alone (3-D), judged the same way: the comparison", 0, 0, 0},
        {"--pose-tol", ARG_DOUBLE, &pose_tol, "PX", "with --pose: converged when the 6-D error is at most PX (default 7.07: 5 px for each point in the rms)", 0, 100, 0},
        {"--pose-depth-weight", ARG_DOUBLE, &pose_depth2, "W", "with --pose: the second point's depth error weighs W times the tip's (default 1)", 0.01, 10, 0},
        {"--detect-tool-change", ARG_FLAG, &detect_change, 0, "stop, recognise again and carry on when the servo sees the end-effector change: the live points stop responding to the actions, the tip's offset jumps and stays, or S* leaps (off by default)", 0, 0, 0},
        {"--rebase-recovery", ARG_FLAG, &rebase_recovery, 0, "when the live tip's gate gives way (the offset in use replaced at once), the Jacobian's next update learns the motion without the offset's jump (control/ctl_servo.h; off by default: docs/results/any-point.md, thirteenth session)", 0, 0, 0},
        {"--reseed-lost", ARG_INT, &reseed_lost, "N", "live points lost toward a goal: up to N times per goal undo the last action and seed those of them that look as they did before self-recognition runs again (control/ctl_task.h; default 2 with --detect-tool-change, else 0)", 0, 10, 0},
        {"--tip", ARG_INT, &tip, "0|1", "1: the MRCP is the tip of the top-K particles' surface, found again on every frame (default 1); 0: their mean (the paper's)", 0, 1, 0},
        {"--reacquire", ARG_INT, &reacquire, "0|1", "1: live points lost while servoing are replaced by corners found near the tracked ones (control/ctl_live.h), and a probe's frame is searched without the last motion as a guess; default 1 with --between return or sequence, 0 with reset (the ideal cell's tables)", 0, 1, 0},
        {"--refind", ARG_INT, &refind, "0|1", "1: live points a frame's search loses (Lucas-Kanade gives up, or it ends on the surface behind) are searched again from the kept points' motion and the servo's prediction before they count as lost (control/ctl_live.h); default as --reacquire", 0, 1, 0},
        {"--return-search", ARG_INT, &return_search, "0|1|2", "with --between return, at the start pose: the first recognition's points searched from its frame 0 onto the frame there (control/ctl_task.h): 0 never, 1 when the live points were lost on the way back, before self-recognition runs again, 2 after every return (the default)", 0, 2, 0},
        {"--lost-return", ARG_INT, &lost_return, "0|1", "with --between return and --return-search 1 or 2: live points lost toward a goal send the arm back to the start pose, where they are searched from the first recognition's frame 0, before self-recognition runs again (default 1)", 0, 1, 0},
        {"--recheck", ARG_INT, &recheck, "N", "with --detect-tool-change: a self-recognition within a goal whose tip lies farther from where the old one was than a leap of S*, or whose walks end on different things, runs again from the pose it began at, up to N times, until one is plausible or two find the same tip (control/ctl_task.h; default 2, 0 never)", 0, 10, 0},
        {"--rerecog", ARG_INT, &rerecog, "N", "self-recognitions per goal after the tracked points are lost (default 2)", 0, 10, 0},
        {"--accept-goals", ARG_FLAG, &accept, 0, "after self-recognition, reach each goal sent on MAVRIC_GOAL (off by default: nothing listens without it)", 0, 0, 0},
        {"--goal-url", ARG_STRING, &goal_url, "URL", "LCM URL the goals come on (default: --lcm-url, else LCM_DEFAULT_URL)", 0, 0, 0},
        {"--goal-wait", ARG_DOUBLE, &goal_wait_s, "S", "with --accept-goals: end after S seconds without a goal (default 60)", 0.01, 86400, 0},
        {"--quiet", ARG_FLAG, &quiet, 0, "no progress lines", 0, 0, 0},
        {"--json", ARG_FLAG, &json, 0, "print one JSON object with the results as the last line", 0, 0, 0},
        {0},
    };
    const arg_command cmd = {
        "mavric reach --scenario FILE [--method mavric|oracle] [--goals 9] [--max-steps 150] [--json]\n"
        "       mavric reach --hardware FILE [--camera FILE] --goal U,V[,MM] [--json]",
        "Reaches 9 goals at about 15 cm from the end-effector's initial position (3 azimuths x 3\n"
        "elevations), given to the controller as (u, v, depth) in the camera. MAVRIC explores,\n"
        "recognises its MRCP and servos it; oracle servos the true end-effector. Each goal starts\n"
        "from the initial position (--between: the simulated cell is reset, or the arm driven\n"
        "back), or from where the last one ended (--between sequence). Reports the 3-D error of the\n"
        "true end-effector from the goal (median, cm) and the early-termination rate (within 5 px).\n"
        "On hardware (no simulator) one goal is given: U,V in pixels for a goal in the image (no\n"
        "depth needed), U,V,MM for a 3-D one (needs a depth camera).",
        specs, 0, 0,
    };
    int r = args_parse(&cmd, argc, argv, NULL, NULL);
    if (r != ARGS_OK)
        return r == ARGS_HELP ? 0 : 2;
    const int oracle = !strcmp(method, "oracle");
    if (!oracle && strcmp(method, "mavric")) {
        fprintf(stderr, "mavric: reach: --method must be mavric or oracle, got '%s'\n", method);
        return 2;
    }
    ctl_point_spec pspec;
    if (ctl_point_parse(point, &pspec) != 0) {
        fprintf(stderr, "mavric: reach: --point must be mrcp, link:N (an integer) or U,V (pixels), got '%s'\n", point);
        return 2;
    }
    const int any_point = pspec.kind != CTL_POINT_MRCP;
    if ((position_only || pose_tol >= 0 || pose_depth2 > 0) && !pose) {
        fprintf(stderr, "mavric: reach: %s goes with --pose\n", position_only ? "--position-only"
                        : pose_tol >= 0 ? "--pose-tol" : "--pose-depth-weight");
        return 2;
    }
    if (pose && (any_point || oracle || goal || radius_given || accept)) {
        fprintf(stderr, "mavric: reach: --pose servos the MRCP and a second point to poses the arm reaches in the "
                        "simulator: not with %s\n", any_point ? "--point" : oracle ? "--method oracle" : goal ? "--goal"
                        : radius_given ? "--radius-cm" : "--accept-goals");
        return 2;
    }
    if (any_point && oracle) {
        fprintf(stderr, "mavric: reach: --point %s: Oracle VS servos the true end-effector only\n", point);
        return 2;
    }
    if (any_point && radius_given) {
        fprintf(stderr, "mavric: reach: --point %s: the goals are poses the point reaches, not a radius: no "
                        "--radius-cm\n", point);
        return 2;
    }
    eval_reach_options ro = {.goals = goals, .radius_m = radius_cm / 100.0};
    int between_given = -1;
    if (between && (between_given = ctl_between_parse(between)) < 0) {
        fprintf(stderr, "mavric: reach: --between must be reset, return or sequence, got '%s'\n", between);
        return 2;
    }
    if (goal) {
        int n = parse_goal(goal, ro.goal);
        if (!n) {
            fprintf(stderr, "mavric: reach: --goal wants U,V (pixels) or U,V,DEPTH_MM (depth > 0), got '%s'\n", goal);
            return 2;
        }
        ro.has_goal = 1;
        ro.goal_2d = n == 2;
    }
    if (accept && (goal || goals_given || oracle)) {
        fprintf(stderr, "mavric: reach: --accept-goals takes its goals from MAVRIC_GOAL: not with %s\n",
                goal ? "--goal" : goals_given ? "--goals" : "--method oracle");
        return 2;
    }
    if (accept && !goal_url) {
        const char *env = getenv("LCM_DEFAULT_URL");
        goal_url = o.lcm_url ? o.lcm_url : env && *env ? env : NULL;
        if (!goal_url) {
            fprintf(stderr, "mavric: reach: --accept-goals needs an LCM network to listen on: --goal-url URL, "
                            "--lcm-url URL or LCM_DEFAULT_URL (e.g. udpm://239.255.76.67:7667?ttl=0)\n");
            return 2;
        }
    }
    if (rig_is_hardware()) {
        /* These come from the simulator's ground truth. */
        const char *flag = goals_given ? "--goals" : radius_given ? "--radius-cm" : oracle ? "--method oracle" : NULL;
        if (flag) {
            fprintf(stderr, "mavric: reach: %s needs the simulator's ground truth; on hardware give --goal U,V[,MM]\n",
                    flag);
            return 2;
        }
        if (!goal && !accept) {
            fprintf(stderr, "mavric: reach: on hardware the goal is given: --goal U,V (image) or U,V,MM (3-D)\n");
            return 2;
        }
    }

    goal_listener *gl = NULL;
    if (accept && goal_listener_open(goal_url, &gl) != MV_OK) {
        fprintf(stderr, "mavric: reach: --goal-url %s: LCM cannot listen there\n", goal_url);
        return 2;
    }
    mv_rig rig;
    if ((r = rig_open("reach", &o, &rig)) != 0) {
        goal_listener_close(gl);
        return r;
    }
    if (ro.has_goal && !ro.goal_2d && !camera_info(rig.cell.camera)->has_depth) {
        fprintf(stderr, "mavric: reach: --goal %s is a 3-D goal and the camera gives no depth: give U,V for a goal "
                        "in the image, or a depth camera (robot not moved)\n", goal);
        rig_close(&rig);
        return 2;
    }
    /* A real cell cannot be put back bit-exactly: the reset is for the
     * simulated ideal cell (velocity servos) only. */
    const int position = rig.world.sim && rig.sc.sim.arm.servo_model == SIM_SERVO_POSITION;
    ro.between = !rig.world.sim ? CTL_BETWEEN_SEQUENCE : position ? CTL_BETWEEN_RETURN : CTL_BETWEEN_RESET;
    if (between_given == CTL_BETWEEN_RESET && (position || !rig.world.sim)) {
        fprintf(stderr, "mavric: reach: --between reset: %s cannot be reset to its first frame (%s); use return or "
                        "sequence\n", rig.world.sim ? rig.sc.path : "a real cell",
                rig.world.sim ? "servo_model = position stands for a real cell" : "no simulator");
        rig_close(&rig);
        return 2;
    }
    if (between_given >= 0)
        ro.between = (ctl_between)between_given;
    /* The point's goal set is made by driving the simulated arm and
     * resetting it: the ideal cell only. */
    const int point_set = any_point && !ro.has_goal && !accept;
    if (pose && (ro.between != CTL_BETWEEN_RESET || !rig.world.sim)) {
        fprintf(stderr, "mavric: reach: --pose: its goal set is evaluated with --between reset on the simulated ideal "
                        "cell (velocity servos)\n");
        rig_close(&rig);
        return 2;
    }
    if (point_set && ro.between != CTL_BETWEEN_RESET) {
        fprintf(stderr, "mavric: reach: --point %s: its goal set is evaluated with --between reset on the simulated "
                        "ideal cell (velocity servos); give --goal U,V[,MM] otherwise\n", point);
        rig_close(&rig);
        return 2;
    }
    const double probe[3] = {ro.goal[0], ro.goal[1], ro.goal_2d ? 1.0 : ro.goal[2]};
    if (ro.has_goal && !eval_goal_in_image(rig.cell.width, rig.cell.height, probe, 0.0)) {
        fprintf(stderr, "mavric: reach: --goal %s lies outside the %dx%d image or has no depth (robot not moved)\n",
                goal, rig.cell.width, rig.cell.height);
        rig_close(&rig);
        return 2;
    }
    if (!ro.has_goal && !rig.world.sim) {
        fprintf(stderr, "mavric: reach: the goal set needs the simulator's ground truth; give --goal U,V,MM\n");
        rig_close(&rig);
        return 2;
    }
    ctl_task_params tp;
    rig_task_params(&rig, &tp);
    if (oracle) {
        tp.source = eval_oracle_measure;
        tp.source_ctx = &rig.world;
    }
    tp.progress = !quiet;
    if (ro.goal_2d)
        tp.servo.m = 2;
    tp.servo.servo.max_steps = max_steps;
    if (eta > 0)
        tp.servo.servo.eta = eta;
    if (explore_steps >= 0)
        tp.explore.steps = explore_steps;
    tp.recog.tip_extend = tip;
    if (rerecog >= 0)
        tp.max_rerecog = rerecog;
    tp.point = pspec;
    tp.servo.detect_change = detect_change;
    tp.servo.rebase_recovery = rebase_recovery;
    tp.reseed_lost = reseed_lost >= 0 ? reseed_lost : detect_change ? 2 : 0;
    if (recheck >= 0)
        tp.recheck = recheck;
    if (return_search >= 0)
        tp.return_search = return_search;
    tp.lost_return = ro.between == CTL_BETWEEN_RETURN && tp.return_search > 0 && lost_return;
    /* Points that live across goals (no reset) are kept up from the image. */
    tp.servo.live.reacquire = reacquire >= 0 ? reacquire : ro.between != CTL_BETWEEN_RESET || accept;
    tp.servo.probe_no_guess = tp.servo.live.reacquire;
    tp.servo.live.refind = refind >= 0 ? refind : tp.servo.live.reacquire;
    telemetry_run_info(rig.tel, "reach", argc, argv, &rig.sc, rig.cell.width, rig.cell.height, rig.cell.dof,
                       rig.log_frames, oracle ? NULL : &tp.recog);
    if (accept)
        tp.servo.m = camera_info(rig.cell.camera)->has_depth ? 3 : 2;
    ctl_task *t = NULL;
    eval_reach_result res;
    mv_status s = ctl_task_create(&tp, &rig.cell, &t);
    if (accept) {
        int st = s == MV_OK ? accept_goals(&rig, t, gl, goal_wait_s, json) : 1;
        telemetry_phase(rig.tel, rig_time_s(&rig), "done", st ? "fault" : "ok");
        ctl_task_destroy(t);
        goal_listener_close(gl);
        rig_close(&rig);
        return st;
    }
    if (pose) {
        eval_pose_options po;
        eval_pose_options_default(&po);
        po.goals = goals;
        po.seed = rig.sc.sim.seed;
        po.position_only = position_only;
        if (pose_tol >= 0)
            po.pose.tol_px = pose_tol;
        if (pose_depth2 > 0)
            po.pose.depth2 = pose_depth2;
        eval_pose_result pr;
        if (s == MV_OK)
            s = eval_pose(t, &rig.cell, &rig.world, &po, &pr);
        int status = 0;
        if (s != MV_OK) {
            fprintf(stderr, "mavric: reach: --pose: stopped: %s (robot stopped)\n", mv_status_str(s));
            status = 1;
        } else {
            if (!json || !quiet)
                print_pose_table(&po, &pr);
            if (json)
                print_pose_json(&rig, t, &po, &pr);
        }
        telemetry_phase(rig.tel, rig_time_s(&rig), "done", status ? "fault" : "ok");
        ctl_task_destroy(t);
        rig_close(&rig);
        return status;
    }
    if (point_set) {
        eval_point_options po;
        eval_point_options_default(&po);
        po.goals = goals;
        po.seed = rig.sc.sim.seed;
        links_ctx lc = {&rig};
        po.recognised = draw_links;
        po.ctx = &lc;
        eval_point_result pr;
        if (s == MV_OK)
            s = eval_point(t, &rig.cell, &rig.world, &po, &pr);
        int status = 0;
        if (s != MV_OK) {
            fprintf(stderr, "mavric: reach: --point %s: stopped: %s (robot stopped)\n", point, mv_status_str(s));
            status = s == MV_ERR_ARG ? 2 : 1;
        } else {
            if (!json || !quiet)
                print_point_table(point, &pr);
            if (json)
                print_point_json(&rig, point, t, &pr);
        }
        telemetry_phase(rig.tel, rig_time_s(&rig), "done", status ? "fault" : "ok");
        ctl_task_destroy(t);
        rig_close(&rig);
        return status;
    }
    if (s == MV_OK)
        s = eval_reach(t, &rig.cell, &rig.world, &ro, &res);
    int status = 0;
    if (s == MV_ERR_STATE) {
        fprintf(stderr, "mavric: reach: %s: self-recognition found no control point (robot stopped)\n", rig.sc.path);
        status = 1;
    } else if (s != MV_OK) {
        fprintf(stderr, "mavric: reach: stopped: %s (robot stopped)\n", mv_status_str(s));
        status = 1;
    } else {
        if (ro.has_goal && res.res[0].end != CTL_END_CONVERGED) {
            fprintf(stderr, "mavric: reach: goal %s not reached (%s after %d steps, %.1f px away%s); robot stopped\n",
                    goal, ctl_end_str(res.res[0].end), res.res[0].steps, res.res[0].err_px,
                    res.res[0].end == CTL_END_GAVE_UP ? ": outside the workspace?" : "");
            status = 1;
        }
        if (!json || !quiet)
            print_table(method, &res);
        if (json)
            print_json(&rig, method, t, ro.between, &res);
    }
    telemetry_phase(rig.tel, rig_time_s(&rig), "done", status ? "fault" : "ok");
    ctl_task_destroy(t);
    rig_close(&rig);
    return status;
}

MV_COMMAND("reach", "reach 9 goals around the end-effector with MAVRIC or Oracle VS", cmd_reach);
