#include "app/telemetry.h"

#include <errno.h>
#include <lcm/eventlog.h>
#include <lcm/lcm.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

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

enum { TEL_MAX_FEATURES = 6 }; /* u, v, depth, or two such points (reach --pose): servo_step_t.m */

/* The ring between the control loop and the publisher thread: room for
 * about 35 frames of 640x480 grey and depth with --log-frames. */
#define TELEMETRY_RING_BYTES ((size_t)32 << 20)

struct mv_telemetry {
    lcm_t *lcm;            /* any URL but a file:// log written */
    /* A file:// log written: LCM's own log writer (lcm/eventlog.h), not its
     * file provider, which buffers and drops write errors (a full disk went
     * unseen until the end). Unbuffered, every event is written whole or the
     * file is cut back to the last whole one, and the error is kept. */
    lcm_eventlog_t *log;
    long log_good;         /* bytes of whole events written */
    int log_dead;          /* a write failed (errno value): nothing more is written */
    tq *q;                 /* everything is published through it; NULL: publish nothing */
    char log_path[512];
    char why[700];         /* telemetry_failing's answer */
};

/* Whether any telemetry closed with messages lost (telemetry_lost_any). */
static int g_lost_any;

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

/* The file log's sink (publisher thread): one event, as LCM's file provider
 * would write it (the wall-clock receive time, us), then flushed. */
static int log_publish(void *ctx, const char *channel, const void *data, unsigned len)
{
    mv_telemetry *t = ctx;
    if (t->log_dead)
        return t->log_dead;
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    lcm_eventlog_event_t ev = {
        .timestamp = (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000,
        .channellen = (int32_t)strlen(channel),
        .datalen = (int32_t)len,
        .channel = (char *)channel,
        .data = (void *)data,
    };
    errno = 0;
    if (lcm_eventlog_write_event(t->log, &ev) == 0 && fflush(t->log->f) == 0) {
        t->log_good = ftell(t->log->f);
        return 0;
    }
    int e = errno ? errno : EIO;
    /* A part of an event is no event: the log ends with the last whole one. */
    clearerr(t->log->f);
    if (ftruncate(fileno(t->log->f), t->log_good) == 0)
        fseek(t->log->f, t->log_good, SEEK_SET);
    t->log_dead = e;
    return e;
}

mv_status telemetry_open(const char *url, mv_telemetry **out)
{
    if (!out)
        return MV_FAIL(MV_ERR_ARG, "no output pointer");
    char path[512];
    file_log_path(url, path, sizeof path);
    if (path[0]) {
        mv_telemetry *t = calloc(1, sizeof *t);
        if (!t)
            return MV_FAIL(MV_ERR_NOMEM, "no memory for telemetry");
        snprintf(t->log_path, sizeof t->log_path, "%s", path);
        errno = 0;
        t->log = lcm_eventlog_create(path, "w");
        if (!t->log) {
            int e = errno ? errno : EIO;
            free(t);
            return MV_FAIL(MV_ERR_IO, "the log %s cannot be created: %s", path, strerror(e));
        }
        setvbuf(t->log->f, NULL, _IONBF, 0); /* before any write: each event goes out whole, now */
        if (tq_open_sink(log_publish, t, TELEMETRY_RING_BYTES, &t->q) != MV_OK) {
            lcm_eventlog_destroy(t->log);
            free(t);
            return MV_FAIL(MV_ERR_NOMEM, "cannot start the telemetry publisher");
        }
        *out = t;
        return MV_OK;
    }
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
    int e = tq_sink_error(t->q);
    tq_close(t->q, &lost, &expected); /* publishes what is queued */
    if (t->lcm)
        lcm_destroy(t->lcm);
    int closed_ok = 1;
    if (t->log) {
        errno = 0;
        closed_ok = fflush(t->log->f) == 0;
        if (!closed_ok && !e)
            e = errno ? errno : EIO;
        lcm_eventlog_destroy(t->log);
    }
    if (lost && t->log)
        fprintf(stderr, "mavric: telemetry: the log %s lacks %lu messages: %s; it ends with a whole one\n",
                t->log_path, lost, e ? strerror(e) : "the queue was full");
    else if (lost)
        fprintf(stderr, "mavric: telemetry: %lu messages could not be published%s%s\n", lost, e ? ": " : "",
                e ? "the sink refused them" : " (the queue was full)");
    else if (!closed_ok)
        fprintf(stderr, "mavric: telemetry: the log %s could not be closed: %s\n", t->log_path, strerror(e));
    if (lost || !closed_ok)
        g_lost_any = 1;
    free(t);
}

unsigned long telemetry_failures(const mv_telemetry *t)
{
    return t && t->q ? tq_lost(t->q) : 0;
}

const char *telemetry_failing(mv_telemetry *t)
{
    unsigned long lost = telemetry_failures(t);
    if (!lost)
        return NULL;
    int e = tq_sink_error(t->q);
    if (t->log)
        snprintf(t->why, sizeof t->why, "the log %s cannot be written: %s (%lu messages lost)", t->log_path,
                 e ? strerror(e) : "the queue is full", lost);
    else
        snprintf(t->why, sizeof t->why, "%lu messages could not be published (%s)", lost,
                 e ? "the LCM sink refused them" : "the queue is full");
    return t->why;
}

int telemetry_lost_any(void) { return g_lost_any; }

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
    if (!t || !t->q)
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
    if (!t || !t->q)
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
    if (!t || !t->q)
        return;
    mavric_phase_t m = {.utime = telemetry_utime(time_s), .phase = (char *)phase, .detail = (char *)(detail ? detail : "")};
    PUBLISH(t, phase_t, "MAVRIC_PHASE", &m);
}

void telemetry_fault(mv_telemetry *t, double time_s, const char *source, const char *what)
{
    if (!t || !t->q)
        return;
    mavric_fault_t m = {.utime = telemetry_utime(time_s), .source = (char *)source, .what = (char *)what};
    PUBLISH(t, fault_t, "MAVRIC_FAULT", &m);
}

void telemetry_servo_step(mv_telemetry *t, double time_s, const telemetry_servo *s)
{
    if (!t || !t->q || !s || s->m < 1 || s->m > TEL_MAX_FEATURES || s->dof < 1 || s->dof > MV_MAX_DOF)
        return;
    /* LCM wants J as row pointers; m <= 6 rows live on the stack. */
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
    if (!t || !t->q || !command || !sc)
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
