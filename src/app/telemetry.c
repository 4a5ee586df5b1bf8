#include "app/telemetry.h"

#include <lcm/lcm.h>
#include <stdio.h>
#include <sys/stat.h>
#include <stdlib.h>
#include <string.h>

#include "mavric/mavric_action_t.h"
#include "mavric/mavric_fault_t.h"
#include "mavric/mavric_frame_header_t.h"
#include "mavric/mavric_image_t.h"
#include "mavric/mavric_phase_t.h"
#include "mavric/mavric_run_info_t.h"
#include "mavric/mavric_servo_step_t.h"

#include "app/run_info.h"
#include "app/telemetry_queue.h"
#include "common/mv_limits.h"

enum { TEL_MAX_FEATURES = 3 }; /* u, v, depth: servo_step_t.m */

/* The ring between the control loop and the publisher thread: room for
 * about 35 frames of 640x480 grey and depth with --log-frames. */
#define TELEMETRY_RING_BYTES ((size_t)32 << 20)

struct mv_telemetry {
    lcm_t *lcm;            /* NULL: publish nothing */
    tq *q;                 /* everything is published through it */
    /* A file:// log: where it is. LCM's file provider reports no write
     * errors, so telemetry_close compares its size with what LCM accepted. */
    char log_path[512];
};

/* The path of a file:// URL opened for writing, or "" for anything else. */
static void file_log_path(const char *url, char *path, size_t len)
{
    path[0] = '\0';
    if (!url || strncmp(url, "file://", 7) != 0)
        return;
    const char *q = strchr(url + 7, '?');
    if (!q || !strstr(q, "mode=w"))
        return;
    snprintf(path, len, "%.*s", (int)(q - (url + 7)), url + 7);
}

static mv_telemetry null_telemetry;

mv_status telemetry_open(const char *url, mv_telemetry **out)
{
    if (!out)
        return MV_FAIL(MV_ERR_ARG, "no output pointer");
    lcm_t *lcm = lcm_create(url);
    if (!lcm)
        return MV_FAIL(MV_ERR_IO, "LCM could not start with URL '%s'", url ? url : "(default)");
    mv_telemetry *t = calloc(1, sizeof *t);
    if (!t) {
        lcm_destroy(lcm);
        return MV_FAIL(MV_ERR_NOMEM, "no memory for telemetry");
    }
    t->lcm = lcm;
    if (tq_open(lcm, TELEMETRY_RING_BYTES, &t->q) != MV_OK) {
        lcm_destroy(lcm);
        free(t);
        return MV_FAIL(MV_ERR_NOMEM, "cannot start the telemetry publisher");
    }
    file_log_path(url, t->log_path, sizeof t->log_path);
    *out = t;
    return MV_OK;
}

mv_telemetry *telemetry_null(void) { return &null_telemetry; }

void telemetry_close(mv_telemetry *t)
{
    if (!t || t == &null_telemetry)
        return;
    unsigned long lost = 0;
    unsigned long long expected = 0;
    tq_close(t->q, &lost, &expected); /* publishes what is queued */
    lcm_destroy(t->lcm);              /* flushes and closes a file log */
    if (lost)
        fprintf(stderr, "mavric: telemetry: %lu messages could not be published\n", lost);
    if (t->log_path[0]) {
        struct stat st;
        unsigned long long have = stat(t->log_path, &st) == 0 && S_ISREG(st.st_mode) ? (unsigned long long)st.st_size : 0;
        if (have < expected)
            fprintf(stderr, "mavric: telemetry: the log %s holds %llu of the %llu bytes published: "
                            "the rest could not be written (disk full?)\n",
                    t->log_path, have, expected);
    }
    free(t);
}

unsigned long telemetry_failures(const mv_telemetry *t)
{
    return t && t->q ? tq_lost(t->q) : 0;
}

void telemetry_put(mv_telemetry *t, const char *channel, int encoded_size,
                   int (*encode)(void *buf, int offset, int maxlen, const void *msg), const void *msg)
{
    if (t && t->q)
        tq_put(t->q, channel, encoded_size, encode, msg);
}

#define PUBLISH(t, type, channel, msg) TELEMETRY_PUBLISH(t, type, channel, msg)

void telemetry_action(mv_telemetry *t, double time_s, int step, int robot, int dof,
                      const double *vel_rad_s, double step_s)
{
    if (!t || !t->lcm)
        return;
    mavric_action_t m = {
        .utime = telemetry_utime(time_s),
        .step = step,
        .robot = (int8_t)robot,
        .dof = (int8_t)dof,
        .vel_rad_s = (double *)vel_rad_s,
        .step_s = step_s,
    };
    PUBLISH(t, action_t, "MAVRIC_ACTION", &m);
}

static void publish_image(mv_telemetry *t, double time_s, int64_t seq, int8_t format, int width,
                          int height, int bytes_per_pixel, const void *data)
{
    int stride = width * bytes_per_pixel;
    mavric_image_t im = {
        .utime = telemetry_utime(time_s),
        .seq = seq,
        .format = format,
        .width = width,
        .height = height,
        .stride_bytes = stride,
        .size = stride * height,
        .data = (uint8_t *)data,
    };
    const char *channel = format == MAVRIC_IMAGE_T_FORMAT_DEPTH16_MM ? "MAVRIC_DEPTH" : "MAVRIC_GREY";
    PUBLISH(t, image_t, channel, &im);
}

void telemetry_frame(mv_telemetry *t, double time_s, const mv_frame *f, int width, int height,
                     int has_depth, int with_images)
{
    if (!t || !t->lcm)
        return;
    mavric_frame_header_t h = {
        .utime = telemetry_utime(time_s),
        .seq = (int64_t)f->seq,
        .width = width,
        .height = height,
        .has_depth = has_depth,
        .dropped = (int32_t)f->dropped,
    };
    PUBLISH(t, frame_header_t, "MAVRIC_FRAME", &h);
    if (!with_images)
        return;
    publish_image(t, time_s, (int64_t)f->seq, MAVRIC_IMAGE_T_FORMAT_GREY8, width, height, 1, f->grey);
    if (has_depth && f->depth_mm)
        publish_image(t, time_s, (int64_t)f->seq, MAVRIC_IMAGE_T_FORMAT_DEPTH16_MM, width, height, 2, f->depth_mm);
}

void telemetry_phase(mv_telemetry *t, double time_s, const char *phase, const char *detail)
{
    if (!t || !t->lcm)
        return;
    mavric_phase_t m = {.utime = telemetry_utime(time_s), .phase = (char *)phase, .detail = (char *)(detail ? detail : "")};
    PUBLISH(t, phase_t, "MAVRIC_PHASE", &m);
}

void telemetry_fault(mv_telemetry *t, double time_s, const char *source, const char *what)
{
    if (!t || !t->lcm)
        return;
    mavric_fault_t m = {.utime = telemetry_utime(time_s), .source = (char *)source, .what = (char *)what};
    PUBLISH(t, fault_t, "MAVRIC_FAULT", &m);
}

void telemetry_servo_step(mv_telemetry *t, double time_s, const telemetry_servo *s)
{
    if (!t || !t->lcm || !s || s->m < 1 || s->m > TEL_MAX_FEATURES || s->dof < 1 || s->dof > MV_MAX_DOF)
        return;
    /* LCM wants J as row pointers; m <= 3 rows live on the stack. */
    double zeros[MV_MAX_DOF] = {0};
    double *rows[TEL_MAX_FEATURES];
    for (int i = 0; i < s->m; i++)
        rows[i] = s->jacobian ? (double *)s->jacobian + (size_t)i * (size_t)s->dof : zeros;
    mavric_servo_step_t m = {
        .utime = telemetry_utime(time_s),
        .step = s->step,
        .goal_index = s->goal_index,
        .m = (int8_t)s->m,
        .dof = (int8_t)s->dof,
        .goal = (double *)s->goal,
        .mrcp = (double *)s->mrcp,
        .err_px = s->err_px,
        .moved_px = s->moved_px,
        .jacobian = rows,
        .vel_rad_s = (double *)s->vel_rad_s,
        .step_s = s->step_s,
        .verdict = (int8_t)s->verdict,
        .reinits = s->reinits,
        .points_tracked = s->points_tracked,
        .point_kind = (int8_t)s->point_kind,
        .point_link = s->point_link,
    };
    PUBLISH(t, servo_step_t, "MAVRIC_SERVO", &m);
}

/* The scenario file's text, so that a replay does not depend on the file
 * still being there unchanged. At most 64 KiB (scenarios are a few lines). */
static char *read_text(const char *path)
{
    FILE *f = path && *path ? fopen(path, "rb") : NULL;
    if (!f)
        return NULL;
    enum { MAX_TEXT = 64 * 1024 };
    char *text = malloc(MAX_TEXT + 1);
    size_t n = text ? fread(text, 1, MAX_TEXT, f) : 0;
    fclose(f);
    if (text)
        text[n] = '\0';
    return text;
}

void telemetry_run_info(mv_telemetry *t, const char *command, int argc, char *const *argv,
                        const mv_scenario *sc, int width, int height, int dof, int log_frames,
                        const recog_params *rp)
{
    if (!t || !t->lcm || !command || !sc)
        return;
    if (argc > 0 && argv && argv[0] && strcmp(argv[0], command) == 0) {
        argc--;
        argv++;
    }
    static run_info_param params[RUN_INFO_MAX_PARAMS]; /* start-up only; keeps the stack small */
    char *names[RUN_INFO_MAX_PARAMS], *values[RUN_INFO_MAX_PARAMS];
    int n = rp ? run_info_from_recog(rp, params) : 0;
    for (int i = 0; i < n; i++) {
        names[i] = params[i].name;
        values[i] = params[i].value;
    }
    char *ini = read_text(sc->path);
    mavric_run_info_t m = {
        .utime = 0,
        .command = (char *)command,
        .argc = argc > 0 ? argc : 0,
        .argv = (char **)argv,
        .scenario_path = (char *)sc->path,
        .scenario_ini = ini ? ini : "",
        .seed = (int64_t)sc->sim.seed,
        .width = width,
        .height = height,
        .dof = (int8_t)dof,
        .explore_steps = sc->explore.steps,
        .explore_step_s = sc->explore.step_s,
        .explore_amplitude_rad_s = sc->explore.amplitude_rad_s,
        .explore_seed = (int64_t)sc->explore.seed,
        .log_frames = log_frames ? 1 : 0,
        .nparams = n,
        .param_names = names,
        .param_values = values,
    };
    PUBLISH(t, run_info_t, "MAVRIC_RUN_INFO", &m);
    free(ini);
}
