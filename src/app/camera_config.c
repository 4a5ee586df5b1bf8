#include "app/camera_config.h"

#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "drivers/ini_file.h"

typedef enum { K_INT, K_DOUBLE, K_STRING, K_BACKEND, K_DEPTH } key_kind;

typedef struct {
    const char *key;
    key_kind kind;
    size_t offset, size;   /* into mv_camera_file; size for strings */
    double lo, hi;         /* inclusive range for numbers */
} key_desc;

#define F(field) offsetof(mv_camera_file, field), sizeof(((mv_camera_file *)0)->field)
static const key_desc keys[] = {
    {"backend", K_BACKEND, F(backend), 0, 0},
    {"device", K_STRING, F(device), 0, 0},
    {"depth_source", K_STRING, F(depth_source), 0, 0},
    {"width", K_INT, F(width), 16, 8192},
    {"height", K_INT, F(height), 16, 8192},
    {"fps", K_DOUBLE, F(fps), 1, 1000},
    {"depth", K_DEPTH, F(depth), 0, 0},
    {"exposure", K_DOUBLE, F(exposure), -1, 1e6},
    {"latency_ms", K_DOUBLE, F(latency_ms), 0, 2000},
    {"timeout_s", K_DOUBLE, F(timeout_s), 0.05, 60},
};
#undef F

static const char *const depth_names[] = {"auto", "off", "on"};

void camera_config_default(mv_camera_file *cf)
{
    memset(cf, 0, sizeof *cf);
    snprintf(cf->backend, sizeof cf->backend, "%s", camera_backend());
    cf->depth = MV_DEPTH_AUTO;
    cf->timeout_s = 1.0;
}

typedef struct {
    mv_camera_file *cf;
    int allow_other;
} load_ctx;

static int set_key(const key_desc *k, const char *v, mv_camera_file *cf, char *why, size_t wlen)
{
    void *dst = (char *)cf + k->offset;
    switch (k->kind) {
    case K_INT: {
        long x;
        if (!ini_file_long(v, &x)) {
            snprintf(why, wlen, "expected a whole number, got '%s'", v);
            return 0;
        }
        if (x != 0 && (x < k->lo || x > k->hi)) {
            snprintf(why, wlen, "%ld is outside [%g, %g] (0: the device's default)", x, k->lo, k->hi);
            return 0;
        }
        *(int *)dst = (int)x;
        return 1;
    }
    case K_DOUBLE: {
        double x;
        if (!ini_file_double(v, &x)) {
            snprintf(why, wlen, "expected a number, got '%s'", v);
            return 0;
        }
        if (x != 0 && (x < k->lo || x > k->hi)) {
            snprintf(why, wlen, "%g is outside [%g, %g]", x, k->lo, k->hi);
            return 0;
        }
        *(double *)dst = x;
        return 1;
    }
    case K_STRING:
        if (strlen(v) >= k->size) {
            snprintf(why, wlen, "longer than %zu characters", k->size - 1);
            return 0;
        }
        snprintf(dst, k->size, "%s", v);
        return 1;
    case K_BACKEND:
        if (strcmp(v, "opencv") && strcmp(v, "openni2") && strcmp(v, "sim")) {
            snprintf(why, wlen, "unknown backend '%s' (opencv, openni2)", v);
            return 0;
        }
        if (strcmp(v, camera_backend())) {
            snprintf(why, wlen, "'%s', but this mavric was built with CAMERA=%s (make CAMERA=%s)", v,
                     camera_backend(), v);
            return 0;
        }
        snprintf(dst, k->size, "%s", v);
        return 1;
    case K_DEPTH:
        for (int i = 0; i < 3; i++)
            if (!strcmp(v, depth_names[i])) {
                *(mv_depth_mode *)dst = (mv_depth_mode)i;
                return 1;
            }
        snprintf(why, wlen, "expected auto, off or on, got '%s'", v);
        return 0;
    }
    return 0;
}

static int on_key(ini_file *ini, void *user, const char *section, const char *name, const char *value)
{
    load_ctx *ctx = user;
    if (strcmp(section, "camera")) {
        if (ctx->allow_other)
            return 1;
        return ini_file_fail(ini, ini->line, "[%s]: unknown section (a camera file holds [camera] only)", section);
    }
    char why[240];
    for (size_t i = 0; i < sizeof keys / sizeof *keys; i++) {
        if (strcmp(keys[i].key, name))
            continue;
        if (set_key(&keys[i], value, ctx->cf, why, sizeof why))
            return 1;
        return ini_file_fail(ini, ini->line, "[camera] %s: %s", name, why);
    }
    return ini_file_fail(ini, ini->line, "[camera] %s: unknown key", name);
}

/* libinih calls this for every section header when INI_CALL_HANDLER_ON_NEW_SECTION
 * is set, which Debian's build does not: the section's line is found by
 * reading the file once more, for messages only. */
static int section_line(const char *path)
{
    FILE *f = fopen(path, "r");
    if (!f)
        return 0;
    char buf[600];
    int n = 0, found = 0;
    while (!found && fgets(buf, sizeof buf, f)) {
        n++;
        const char *p = buf;
        while (*p == ' ' || *p == '\t')
            p++;
        if (!strncmp(p, "[camera]", 8))
            found = n;
    }
    fclose(f);
    return found;
}

mv_status camera_config_load(const char *path, int allow_other_sections, mv_camera_file *cf, char *err,
                             int err_len)
{
    if (err && err_len > 0)
        err[0] = '\0';
    if (!path || !cf)
        return MV_FAIL(MV_ERR_ARG, "need a path and a camera description");
    camera_config_default(cf);
    snprintf(cf->path, sizeof cf->path, "%s", path);
    load_ctx ctx = {.cf = cf, .allow_other = allow_other_sections};
    ini_file ini;
    size_t elen = err && err_len > 0 ? (size_t)err_len : 0;
    mv_status s = ini_file_read(path, "a camera description", on_key, &ctx, &ini, err, elen);
    if (s != MV_OK)
        return s;
    cf->line = section_line(path);
    if (!cf->line)
        return ini_file_error(err, elen, path, 0, "no [camera] section");
    /* Cross-key checks, said with the section's line. */
    if ((cf->width == 0) != (cf->height == 0))
        return ini_file_error(err, elen, path, cf->line, "[camera] width and height go together (both, or neither)");
    if (!strcmp(cf->backend, "opencv") && !cf->device[0])
        return ini_file_error(err, elen, path, cf->line,
                            "[camera] device: required for the opencv backend (0, /dev/video0 or a video file)");
    if (!strcmp(cf->backend, "openni2") && cf->depth_source[0])
        return ini_file_error(err, elen, path, cf->line,
                            "[camera] depth_source: the openni2 backend takes depth from the device");
    return MV_OK;
}

int camera_config_present(const char *path) { return path && section_line(path) > 0; }

mv_camera_config camera_config_to_driver(const mv_camera_file *cf)
{
    return (mv_camera_config){
        .device = cf->device[0] ? cf->device : NULL,
        .depth_device = cf->depth_source[0] ? cf->depth_source : NULL,
        .timeout_s = cf->timeout_s,
        .width = cf->width,
        .height = cf->height,
        .fps = cf->fps,
        .depth = cf->depth,
        .exposure = cf->exposure,
        .latency_s = cf->latency_ms / 1000.0,
    };
}
