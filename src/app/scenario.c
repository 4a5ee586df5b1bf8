#include "app/scenario.h"

#include "drivers/ini_file.h"

#include <errno.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef enum { K_INT, K_U64, K_DOUBLE, K_VEC2, K_VEC3, K_JOINTS, K_TOOL, K_BOOL, K_NAME } key_kind;

typedef struct {
    const char *section, *key;
    key_kind kind;
    size_t offset;   /* into mv_scenario */
    double lo, hi;   /* inclusive range for numbers (every element of a vector) */
    const char *const *names; /* K_NAME: the values, NULL-terminated; the index is stored (an int) */
} key_desc;

static const char *const profile_names[] = {"ideal", "sr300", "d435", NULL};
static const char *const servo_model_names[] = {"velocity", "position", NULL};
static const char *const look_names[] = {"textured", "real", NULL};

#define S(field) offsetof(mv_scenario, field)
static const key_desc keys[] = {
    {"scene", "seed", K_U64, S(sim.seed), 0, 0, NULL},
    {"scene", "clutter", K_INT, S(sim.clutter), 0, SIM_MAX_CLUTTER, NULL},
    {"scene", "light_dir", K_VEC3, S(sim.light_dir), -10, 10, NULL},
    {"scene", "ambient", K_DOUBLE, S(sim.ambient), 0, 1, NULL},
    {"scene", "physics_dt_s", K_DOUBLE, S(sim.physics_dt_s), 1e-4, 0.05, NULL},
    {"scene", "look", K_NAME, S(sim.look), 0, 0, look_names},
    {"scene", "shadows", K_BOOL, S(sim.shadows), 0, 1, NULL},
    {"camera", "width", K_INT, S(sim.camera.width), 16, 1920, NULL},
    {"camera", "height", K_INT, S(sim.camera.height), 16, 1080, NULL},
    {"camera", "fx", K_DOUBLE, S(sim.camera.fx), 1, 1e5, NULL},
    {"camera", "fy", K_DOUBLE, S(sim.camera.fy), 1, 1e5, NULL},
    {"camera", "cx", K_DOUBLE, S(sim.camera.cx), -1e4, 1e4, NULL},
    {"camera", "cy", K_DOUBLE, S(sim.camera.cy), -1e4, 1e4, NULL},
    {"camera", "eye", K_VEC3, S(sim.camera.eye), -100, 100, NULL},
    {"camera", "target", K_VEC3, S(sim.camera.target), -100, 100, NULL},
    {"camera", "up", K_VEC3, S(sim.camera.up), -1, 1, NULL},
    {"camera", "shake_rot_deg", K_DOUBLE, S(sim.camera.shake_rot_deg), 0, 10, NULL},
    {"camera", "shake_trans_mm", K_DOUBLE, S(sim.camera.shake_trans_mm), 0, 100, NULL},
    {"camera", "drift_rot_deg", K_DOUBLE, S(sim.camera.drift_rot_deg), 0, 10, NULL},
    {"camera", "drift_trans_mm", K_DOUBLE, S(sim.camera.drift_trans_mm), 0, 100, NULL},
    {"camera", "pixel_noise", K_DOUBLE, S(sim.camera.pixel_noise), 0, 64, NULL},
    {"camera", "depth_noise_mm", K_DOUBLE, S(sim.camera.depth_noise_mm), 0, 100, NULL},
    {"camera", "near", K_DOUBLE, S(sim.camera.near_m), 0.01, 10, NULL},
    {"camera", "far", K_DOUBLE, S(sim.camera.far_m), 0.1, 60, NULL},
    {"camera", "profile", K_NAME, S(sim.camera.profile), 0, 0, profile_names},
    {"camera", "depth_noise_per_m2", K_DOUBLE, S(sim.camera.depth_noise_per_m2), 0, 1000, NULL},
    {"camera", "depth_edge_px", K_DOUBLE, S(sim.camera.depth_edge_px), -64, 64, NULL},
    {"camera", "depth_min_width_px", K_DOUBLE, S(sim.camera.depth_min_width_px), 0, 64, NULL},
    {"camera", "depth_flying", K_DOUBLE, S(sim.camera.depth_flying), 0, 1, NULL},
    {"camera", "depth_dropout", K_DOUBLE, S(sim.camera.depth_dropout), 0, 1, NULL},
    {"camera", "depth_dark_loss", K_DOUBLE, S(sim.camera.depth_dark_loss), 0, 1, NULL},
    {"camera", "depth_offset_px", K_VEC2, S(sim.camera.depth_offset_px), -64, 64, NULL},
    {"camera", "fps", K_DOUBLE, S(sim.camera.fps), 0, 1000, NULL},
    {"camera", "latency_ms", K_DOUBLE, S(sim.camera.latency_ms), 0, 1000, NULL},
    {"camera", "exposure_ms", K_DOUBLE, S(sim.camera.exposure_ms), 0, 1000, NULL},
    {"camera", "rolling_shutter_ms", K_DOUBLE, S(sim.camera.rolling_shutter_ms), 0, 1000, NULL},
    {"camera", "drop_rate", K_DOUBLE, S(sim.camera.drop_rate), 0, 0.99, NULL},
    {"camera", "gain_flicker", K_DOUBLE, S(sim.camera.gain_flicker), 0, 1, NULL},
    {"camera", "vignetting", K_DOUBLE, S(sim.camera.vignetting), 0, 1, NULL},
    {"camera", "blur_samples", K_INT, S(sim.camera.blur_samples), 1, SIM_MAX_BLUR, NULL},
    {"robot", "base", K_VEC3, S(sim.arm.base), -10, 10, NULL},
    {"robot", "yaw_deg", K_DOUBLE, S(sim.arm.yaw_deg), -360, 360, NULL},
    {"robot", "joints", K_JOINTS, S(sim.arm.joints), -3.2, 3.2, NULL},
    {"robot", "tool", K_TOOL, S(sim.arm.tool), 0, 0, NULL},
    {"robot", "amputate", K_INT, S(sim.arm.amputate), 0, 2, NULL},
    {"robot", "tool_change_at_step", K_INT, S(tool_change_at_step), 0, 1000000, NULL},
    {"robot", "tool_after", K_TOOL, S(tool_after), 0, 0, NULL},
    {"robot", "act_noise", K_DOUBLE, S(sim.arm.act_noise), 0, 1, NULL},
    {"robot", "act_noise_abs", K_DOUBLE, S(sim.arm.act_noise_abs), 0, 1, NULL},
    {"robot", "servo_model", K_NAME, S(sim.arm.servo_model), 0, 0, servo_model_names},
    {"robot", "command_hz", K_DOUBLE, S(sim.arm.command_hz), 1, 1000, NULL},
    {"robot", "servo_gain", K_DOUBLE, S(sim.arm.servo_gain), 0.01, 1000, NULL},
    {"robot", "deadband_deg", K_DOUBLE, S(sim.arm.deadband_deg), 0, 10, NULL},
    {"robot", "backlash_deg", K_DOUBLE, S(sim.arm.backlash_deg), 0, 10, NULL},
    {"robot", "command_latency_ms", K_DOUBLE, S(sim.arm.command_latency_ms), 0, 1000, NULL},
    {"distractor", "enabled", K_BOOL, S(sim.distractor), 0, 1, NULL},
    {"distractor", "base", K_VEC3, S(sim.distractor_arm.base), -10, 10, NULL},
    {"distractor", "yaw_deg", K_DOUBLE, S(sim.distractor_arm.yaw_deg), -360, 360, NULL},
    {"distractor", "joints", K_JOINTS, S(sim.distractor_arm.joints), -3.2, 3.2, NULL},
    {"distractor", "tool", K_TOOL, S(sim.distractor_arm.tool), 0, 0, NULL},
    {"distractor", "seed", K_U64, S(sim.distractor_seed), 0, 0, NULL},
    {"distractor", "amplitude", K_DOUBLE, S(sim.distractor_amplitude), 0, 3, NULL},
    {"explore", "steps", K_INT, S(explore.steps), 0, 1000, NULL},
    {"explore", "step_s", K_DOUBLE, S(explore.step_s), 0.005, 10, NULL},
    {"explore", "amplitude", K_DOUBLE, S(explore.amplitude_rad_s), 0, 3, NULL},
    {"explore", "seed", K_U64, S(explore.seed), 0, 0, NULL},
    {"explore", "revert", K_DOUBLE, S(explore.revert), 0, 1, NULL},
};
#undef S

static const char *const tool_names[] = {"none", "pencil", "marker", "wrench", "pliers"};

void scenario_default(mv_scenario *sc)
{
    memset(sc, 0, sizeof *sc);
    sim_params_default(&sc->sim);
    explore_params_default(&sc->explore);
    sc->explore.seed = sc->sim.seed;
}

void scenario_set_seed(mv_scenario *sc, uint64_t seed)
{
    sc->sim.seed = seed;
    sc->explore.seed = seed;
}

typedef struct {
    mv_scenario *sc;
    int explore_seed_given;
} load_ctx;

static int set_key(const key_desc *k, const char *v, mv_scenario *sc, char *why, size_t wlen)
{
    void *dst = (char *)sc + k->offset;
    switch (k->kind) {
    case K_INT:
    case K_BOOL: {
        long x;
        if (!ini_file_long(v, &x)) {
            snprintf(why, wlen, "expected a whole number, got '%s'", v);
            return 0;
        }
        if (x < k->lo || x > k->hi) {
            snprintf(why, wlen, "%ld is outside [%g, %g]", x, k->lo, k->hi);
            return 0;
        }
        *(int *)dst = (int)x;
        return 1;
    }
    case K_U64: {
        char *end;
        errno = 0;
        unsigned long long x = strtoull(v, &end, 10);
        if (end == v || *end || errno || *v == '-') {
            snprintf(why, wlen, "expected a non-negative whole number, got '%s'", v);
            return 0;
        }
        *(uint64_t *)dst = (uint64_t)x;
        return 1;
    }
    case K_DOUBLE:
        return ini_file_doubles(v, (double *)dst, 1, k->lo, k->hi, why, wlen);
    case K_VEC2:
        return ini_file_doubles(v, (double *)dst, 2, k->lo, k->hi, why, wlen);
    case K_VEC3:
        return ini_file_doubles(v, (double *)dst, 3, k->lo, k->hi, why, wlen);
    case K_NAME: {
        char list[160] = "";
        for (int t = 0; k->names[t]; t++) {
            if (!strcmp(v, k->names[t])) {
                *(int *)dst = t;
                return 1;
            }
            snprintf(list + strlen(list), sizeof list - strlen(list), "%s%s", t ? ", " : "", k->names[t]);
        }
        snprintf(why, wlen, "unknown value '%s' (%s)", v, list);
        return 0;
    }
    case K_JOINTS:
        return ini_file_doubles(v, (double *)dst, SIM_ARM_JOINTS, k->lo, k->hi, why, wlen);
    case K_TOOL:
        for (int t = 0; t < (int)(sizeof tool_names / sizeof *tool_names); t++)
            if (!strcmp(v, tool_names[t])) {
                *(sim_tool *)dst = (sim_tool)t;
                return 1;
            }
        snprintf(why, wlen, "unknown tool '%s' (none, pencil, marker, wrench, pliers)", v);
        return 0;
    }
    return 0;
}

static int on_key(ini_file *ini, void *user, const char *section, const char *name, const char *value)
{
    load_ctx *ctx = user;
    char why[200];
    int known_section = 0;
    for (size_t i = 0; i < sizeof keys / sizeof *keys; i++) {
        if (strcmp(keys[i].section, section))
            continue;
        known_section = 1;
        if (strcmp(keys[i].key, name))
            continue;
        if (!set_key(&keys[i], value, ctx->sc, why, sizeof why))
            return ini_file_fail(ini, ini->line, "[%s] %s: %s", section, name, why);
        if (keys[i].offset == offsetof(mv_scenario, explore.seed))
            ctx->explore_seed_given = 1;
        return 1;
    }
    if (known_section)
        return ini_file_fail(ini, ini->line, "[%s] %s: unknown key", section, name);
    return ini_file_fail(ini, ini->line, "[%s]: unknown section", section);
}

mv_status scenario_load(const char *path, mv_scenario *sc, char *err, int err_len)
{
    if (err && err_len > 0)
        err[0] = '\0';
    if (!path || !sc)
        return MV_FAIL(MV_ERR_ARG, "need a path and a scenario");
    scenario_default(sc);
    snprintf(sc->path, sizeof sc->path, "%s", path);
    const char *base = strrchr(path, '/');
    snprintf(sc->name, sizeof sc->name, "%s", base ? base + 1 : path);
    char *dot = strrchr(sc->name, '.');
    if (dot && !strcmp(dot, ".ini"))
        *dot = '\0';

    load_ctx ctx = {.sc = sc};
    ini_file ini;
    size_t elen = err && err_len > 0 ? (size_t)err_len : 0;
    mv_status s = ini_file_read(path, "a scenario", on_key, &ctx, &ini, err, elen);
    if (s != MV_OK)
        return s;
    /* An empty file (a failed copy, the wrong file) is not "all defaults". */
    if (ini.keys == 0)
        return ini_file_error(err, elen, path, ini.line > 0 ? ini.line : 1,
                            "no key = value in the file: a scenario sets at least one key (scenarios/README.md)");
    if (!ctx.explore_seed_given)
        sc->explore.seed = sc->sim.seed;
    /* Cross-key checks the simulator would also refuse, said here with the file. */
    if (sc->sim.camera.near_m >= sc->sim.camera.far_m)
        return ini_file_error(err, elen, path, 0, "[camera] near must be less than far");
    if (sc->tool_change_at_step > 0 && sc->sim.arm.amputate)
        return ini_file_error(err, elen, path, 0, "[robot] tool_change_at_step: an amputated arm holds no tool");
    return MV_OK;
}
