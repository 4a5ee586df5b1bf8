#include "app/rig.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "app/telemetry_recog.h"
#include "drivers/dxl_config.h"
#include "sim_ode/sim.h"

int rig_is_hardware(void) { return strcmp(robot_backend(), "sim") && strcmp(camera_backend(), "sim"); }

mv_status rig_mkdirs(const char *path)
{
    char buf[512];
    if (snprintf(buf, sizeof buf, "%s", path) >= (int)sizeof buf)
        return MV_FAIL(MV_ERR_ARG, "path too long: %s", path);
    for (char *p = buf + 1; *p; p++) {
        if (*p != '/')
            continue;
        *p = '\0';
        if (mkdir(buf, 0755) != 0 && errno != EEXIST)
            return MV_FAIL(MV_ERR_IO, "cannot create %s: %s", buf, strerror(errno));
        *p = '/';
    }
    if (mkdir(buf, 0755) != 0 && errno != EEXIST)
        return MV_FAIL(MV_ERR_IO, "cannot create %s: %s", buf, strerror(errno));
    return MV_OK;
}

__attribute__((weak)) void rig_hil_hook(struct sim_world *world, mv_robot_config *rc, mv_camera_config *cc)
{
    (void)world;
    (void)rc;
    (void)cc;
}

/* Opens the robot (after the hardware-in-the-loop seam) and the camera on
 * rig->world.sim with rig->robot_cfg: the one path rig_open and rig_reset_world
 * share, so the two cannot drift apart. *robot_failed says which failed. */
static double sim_clock_s(void *ctx) { return sim_time_s(ctx); }
/* ctl_cell.wait_until: simulated time runs on, the arms under their last
 * commands, no frame rendered. */
static void sim_wait_until(void *ctx, double t_s)
{
    const double dt = sim_get_params(ctx)->physics_dt_s, T = sim_time_s(ctx);
    if (t_s > T)
        sim_step(ctx, ceil((t_s - T) / dt - 1e-9) * dt);
}

static mv_status open_backends(mv_rig *rig, int *robot_failed)
{
    rig->robot_cfg.world = rig->world.sim;
    mv_camera_config cc = rig->hardware ? camera_config_to_driver(&rig->camfile)
                                        : (mv_camera_config){.world = rig->world.sim};
    rig_hil_hook(rig->world.sim, &rig->robot_cfg, &cc);
    rig->camera_cfg = cc;
    *robot_failed = 1;
    mv_status s = robot_open(&rig->robot_cfg, &rig->cell.robot);
    if (s != MV_OK)
        return s;
    *robot_failed = 0;
    rig->cell.grabs = 0; /* a new camera numbers its frames anew (ctl_grab's freeze check) */
    s = camera_open(&cc, &rig->cell.camera);
    /* The controller reads action ends on the clock the camera stamps on. */
    rig->cell.now_s = cc.now_s;
    rig->cell.clock_ctx = cc.clock_ctx;
    /* The simulated camera stamps its frames on simulated time: action ends
     * are read on it too, so that ctl_grab takes a frame captured after the
     * action ended (with fps > 0 the newest delivered one is older). */
    rig->cell.wait_until = NULL;
    if (!rig->hardware && !cc.now_s) {
        rig->cell.now_s = sim_clock_s;
        rig->cell.clock_ctx = rig->world.sim;
        rig->cell.wait_until = sim_wait_until;
    }
    rig->cell.act_end_s = -HUGE_VAL;
    rig->cell.late_frames = rig->cell.have_timing = 0;
    return s;
}

/* The controller's telemetry sink: its reports, published as LCM
 * telemetry. ctx is the rig. */
static void sink_frame(void *ctx, double time_s, const mv_frame *f, int width, int height, int has_depth)
{
    const mv_rig *rig = ctx;
    telemetry_frame(rig->tel, time_s, f, width, height, has_depth, rig->log_frames);
}

static void sink_action(void *ctx, double time_s, int step, int robot, int dof, const double *vel_rad_s,
                        double step_s)
{
    telemetry_action(((const mv_rig *)ctx)->tel, time_s, step, robot, dof, vel_rad_s, step_s);
}

static void sink_phase(void *ctx, double time_s, const char *phase, const char *detail)
{
    telemetry_phase(((const mv_rig *)ctx)->tel, time_s, phase, detail);
}

static void sink_fault(void *ctx, double time_s, const char *source, const char *what)
{
    telemetry_fault(((const mv_rig *)ctx)->tel, time_s, source, what);
}

static void sink_recog(void *ctx, double time_s, const recog_params *p, const recog_result *res)
{
    telemetry_recog(((const mv_rig *)ctx)->tel, time_s, p, res);
}

static void sink_servo_step(void *ctx, double time_s, const ctl_servo_record *s)
{
    telemetry_servo_step(((const mv_rig *)ctx)->tel, time_s, s);
}

static const char *sink_failing(void *ctx) { return telemetry_failing(((const mv_rig *)ctx)->tel); }

static mv_status reset_world(void *ctx) { return rig_reset_world(ctx); }

static int fail_open(mv_rig *rig, int code)
{
    rig_close(rig);
    return code;
}

/* The scenario of a simulated cell, or the description of a real one (the
 * arm's --hardware file and its [camera]); the run directory. */
static int load_cell(const char *command, const rig_options *o, mv_rig *rig)
{
    char err[768];
    if (!rig->hardware) {
        if (!o->scenario) {
            fprintf(stderr, "mavric: %s: --scenario FILE is required\n", command);
            return 2;
        }
        if (o->camera) {
            fprintf(stderr, "mavric: %s: --camera describes a real camera; this mavric's camera is the "
                            "simulator's (make CAMERA=opencv or CAMERA=openni2 for a real one)\n", command);
            return 2;
        }
        if (scenario_load(o->scenario, &rig->sc, err, sizeof err) != MV_OK) {
            fprintf(stderr, "mavric: %s\n", err);
            return 2;
        }
    } else {
        if (o->scenario) {
            fprintf(stderr, "mavric: %s: --scenario describes a simulated cell; this mavric drives a real one "
                            "(DRIVER=%s CAMERA=%s): give --hardware FILE and --camera FILE instead "
                            "(hardware/README.md)\n", command, robot_backend(), camera_backend());
            return 2;
        }
        if (!o->hardware) {
            fprintf(stderr, "mavric: %s: --hardware FILE is required: the arm (hardware/README.md)\n", command);
            return 2;
        }
        const char *cam = o->camera;
        int in_arm_file = 0;
        if (!cam) {
            if (!camera_config_present(o->hardware)) {
                fprintf(stderr, "mavric: %s: --camera FILE is required (or a [camera] section in %s); see "
                                "hardware/camera.ini\n", command, o->hardware);
                return 2;
            }
            cam = o->hardware;
            in_arm_file = 1;
        }
        if (camera_config_load(cam, in_arm_file, &rig->camfile, err, sizeof err) != MV_OK) {
            fprintf(stderr, "mavric: %s\n", err);
            return 2;
        }
        /* No simulated scene: the defaults give the exploration plan and the
         * seeds; the run is named after the arm's file. */
        scenario_default(&rig->sc);
        snprintf(rig->sc.path, sizeof rig->sc.path, "%s", o->hardware);
        const char *base = strrchr(o->hardware, '/');
        snprintf(rig->sc.name, sizeof rig->sc.name, "%s", base ? base + 1 : o->hardware);
        char *dot = strrchr(rig->sc.name, '.');
        if (dot && !strcmp(dot, ".ini"))
            *dot = '\0';
    }
    if (o->seed_given)
        scenario_set_seed(&rig->sc, o->seed);
    if (o->out_dir)
        snprintf(rig->run_dir, sizeof rig->run_dir, "%s", o->out_dir);
    else
        snprintf(rig->run_dir, sizeof rig->run_dir, "runs/%s-%s-s%llu", command, rig->sc.name,
                 (unsigned long long)rig->sc.sim.seed);
    if (rig_mkdirs(rig->run_dir) != MV_OK) {
        fprintf(stderr, "mavric: --out %s: cannot create the run directory\n", rig->run_dir);
        return 2;
    }
    return 0;
}

/* Why a backend did not open, naming the device and the file that names it. */
static int open_failed(const char *command, const mv_rig *rig, int robot_failed, mv_status s)
{
    if (!rig->hardware) {
        fprintf(stderr, "mavric: cannot open the %s %s (%s)\n", robot_failed ? robot_backend() : camera_backend(),
                robot_failed ? "robot" : "camera", mv_status_str(s));
        return s == MV_ERR_ARG ? 2 : 1;
    }
    if (robot_failed) {
        static dxl_hw_config hw;
        const char *ini = rig->robot_cfg.hardware_ini;
        const char *port = ini && dxl_config_load(ini, &hw, NULL, 0) == MV_OK ? hw.port : "its port";
        fprintf(stderr, "mavric: %s: cannot open the arm of %s on %s: %s (mavric servo-check --hardware %s "
                        "says more)\n", command, ini ? ini : "--hardware", port, mv_status_str(s), ini ? ini : "FILE");
    } else {
        const mv_camera_file *cf = &rig->camfile;
        fprintf(stderr, "mavric: %s: cannot open the %s camera %s (%s:%d): %s\n", command, camera_backend(),
                cf->device[0] ? cf->device : "(the first found)", cf->path, cf->line, mv_status_str(s));
    }
    /* A device that is missing, refuses or does not answer is the user's to
     * fix (plug it in, the port, the file): like bad input. */
    return s == MV_ERR_NOMEM ? 1 : 2;
}

int rig_open(const char *command, const rig_options *o, mv_rig *rig)
{
    memset(rig, 0, sizeof *rig);
    rig->hardware = rig_is_hardware();
    int code = load_cell(command, o, rig);
    if (code)
        return code;
    mv_status s;
    if (!rig->hardware) {
        s = sim_create(&rig->sc.sim, &rig->world.sim);
        if (s != MV_OK) {
            fprintf(stderr, "mavric: %s: the simulator refused this scenario (%s)\n", o->scenario, mv_status_str(s));
            return fail_open(rig, s == MV_ERR_ARG ? 2 : 1);
        }
        rig->world.reset = reset_world;
        rig->world.reset_ctx = rig;
    }
    rig->cell.arm = o->arm;
    rig->cell.label = rig->sc.name;
    rig->cell.sink = (ctl_sink){.ctx = rig, .frame = sink_frame, .action = sink_action, .phase = sink_phase,
                                .fault = sink_fault, .recog = sink_recog, .servo_step = sink_servo_step,
                                .failing = sink_failing};
    rig->robot_cfg = (mv_robot_config){.arm = o->arm, .hardware_ini = o->hardware};
    if (!rig->hardware && o->arm == 0) {
        rig->robot_cfg.tool_change_at_step = rig->sc.tool_change_at_step;
        rig->robot_cfg.tool_after = (int)rig->sc.tool_after;
    }
    int robot_failed;
    s = open_backends(rig, &robot_failed);
    if (s != MV_OK)
        return fail_open(rig, open_failed(command, rig, robot_failed, s));

    ctl_cell *c = &rig->cell;
    const mv_camera_info *ci = camera_info(c->camera);
    c->width = ci->width;
    c->height = ci->height;
    c->dof = robot_dof(c->robot);
    size_t n = (size_t)c->width * (size_t)c->height;
    c->rgb = malloc(3 * n);
    c->grey = malloc(n);
    c->depth_mm = calloc(n, sizeof *c->depth_mm);
    if (!c->rgb || !c->grey || !c->depth_mm) {
        fprintf(stderr, "mavric: out of memory for %dx%d frames\n", c->width, c->height);
        return fail_open(rig, 1);
    }
    c->frame = (mv_frame){.grey = c->grey, .rgb = c->rgb, .depth_mm = c->depth_mm};

    rig->log_frames = o->log_frames;
    if (o->no_log) {
        rig->tel = telemetry_null();
    } else {
        char url[700];
        const char *env = getenv("LCM_DEFAULT_URL");
        if (o->lcm_url) {
            snprintf(url, sizeof url, "%s", o->lcm_url);
        } else if (env && *env) {
            snprintf(url, sizeof url, "%s", env);
        } else {
            snprintf(rig->log_path, sizeof rig->log_path, "%s/log.lcm", rig->run_dir);
            snprintf(url, sizeof url, "file://%s?mode=w", rig->log_path);
        }
        if (telemetry_open(url, &rig->tel) != MV_OK) {
            fprintf(stderr, "mavric: --lcm-url %s: LCM cannot publish there\n", url);
            return fail_open(rig, 2);
        }
    }
    return 0;
}

void rig_close(mv_rig *rig)
{
    if (!rig)
        return;
    robot_close(rig->cell.robot); /* stops the arm first */
    camera_close(rig->cell.camera);
    telemetry_close(rig->tel);
    sim_destroy(rig->world.sim);
    free(rig->cell.rgb);
    free(rig->cell.grey);
    free(rig->cell.depth_mm);
    memset(rig, 0, sizeof *rig);
}

mv_status rig_reset_world(mv_rig *rig)
{
    if (!rig || !rig->world.sim)
        return MV_FAIL(MV_ERR_UNSUPPORTED, "resetting the cell needs the simulator");
    robot_close(rig->cell.robot);
    camera_close(rig->cell.camera);
    sim_destroy(rig->world.sim);
    rig->cell.robot = NULL;
    rig->cell.camera = NULL;
    rig->world.sim = NULL;
    mv_status s = sim_create(&rig->sc.sim, &rig->world.sim);
    if (s != MV_OK)
        return MV_FAIL(s, "cannot re-create the simulated cell of %s", rig->sc.path);
    int robot_failed;
    s = open_backends(rig, &robot_failed);
    if (s != MV_OK)
        return MV_FAIL(s, "cannot reopen the %s %s on the new cell", robot_failed ? robot_backend() : camera_backend(),
                       robot_failed ? "robot" : "camera");
    return MV_OK;
}

double rig_time_s(const mv_rig *rig) { return ctl_time_s(&rig->cell); }

void rig_task_params(const mv_rig *rig, ctl_task_params *p)
{
    ctl_task_params_default(p);
    p->recog.resp.seed = rig->sc.sim.seed;
    p->recog.seed = rig->sc.sim.seed;
    p->explore = rig->sc.explore;
    /* A cell that cannot be put back to its first frame (position servos
     * stand for a real one) keeps its live points up from the image
     * (control/ctl_live.h); reach --reacquire overrides it. */
    p->servo.live.reacquire = rig->hardware || (rig->world.sim && rig->sc.sim.arm.servo_model == SIM_SERVO_POSITION);
    /* ... and searches a probe's frame without the last motion as a guess
     * (the ideal cell's tables were measured with it). */
    p->servo.probe_no_guess = p->servo.live.reacquire;
}
