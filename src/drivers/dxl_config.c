/* Servo model table and the [hardware] INI loader. Every problem a user can
 * make in the file is found here, before a port is opened, and reported once
 * as FILE:LINE. Addresses and units: ROBOTIS e-Manual pages of the AX-12A,
 * MX-28 and MX-64 (Protocol 1.0 control tables) and XM430-W350/W210. */
#include "drivers/dxl_config.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>


#include "common/mv_limits.h"
#include "drivers/ini_file.h"

/* Protocol 1.0 servos share one control-table layout for what we use:
 * Torque Enable 24, Goal Position 30 (2), Moving Speed 32 (2), Present
 * Position 36 (2), Present Voltage 42, Present Temperature 43. The per-tick
 * write covers 30..33, goal then speed, in one SYNC_WRITE.
 * XM430 (2.0): Torque Enable 64, Profile Velocity 112 (4), Goal Position 116
 * (4), Present Position 132 (4), Present Input Voltage 144 (2), Present
 * Temperature 146; the per-tick write covers 112..119, speed then goal. */
#define P1_TABLE 24, 30, 30, 2, 32, 2, 36, 2, 42, 1, 43
#define P2_TABLE 64, 112, 116, 4, 112, 4, 132, 4, 144, 2, 146
static const dxl_model models[] = {
    /* 1024 ticks over 300 degrees: 1228.8 ticks per full turn. Speed unit 0.111 rpm. */
    {"AX-12A", 12, 1, 1228.8, 300.0, 1023, P1_TABLE, 0.111, 1023, 354.0},
    {"AX-18A", 18, 1, 1228.8, 300.0, 1023, P1_TABLE, 0.111, 1023, 582.0},
    {"MX-28", 29, 1, 4096, 360.0, 4095, P1_TABLE, 0.114, 1023, 330.0},
    {"MX-64", 310, 1, 4096, 360.0, 4095, P1_TABLE, 0.114, 1023, 378.0},
    {"MX-106", 320, 1, 4096, 360.0, 4095, P1_TABLE, 0.114, 1023, 270.0},
    /* Profile Velocity unit 0.229 rpm; the default Velocity Limit bounds it. */
    {"XM430-W350", 1020, 2, 4096, 360.0, 4095, P2_TABLE, 0.229, 1023, 276.0},
    {"XM430-W210", 1030, 2, 4096, 360.0, 4095, P2_TABLE, 0.229, 1023, 462.0},
};

const dxl_model *dxl_model_find(const char *name)
{
    for (size_t i = 0; i < sizeof models / sizeof models[0]; i++)
        if (strcasecmp(models[i].name, name) == 0)
            return &models[i];
    /* "AX-12" and "AX-12+" are the same servo as the AX-12A for our purposes. */
    if (strcasecmp(name, "AX-12") == 0 || strcasecmp(name, "AX-12+") == 0)
        return &models[0];
    return NULL;
}

const dxl_model *dxl_model_by_number(int model_number)
{
    for (size_t i = 0; i < sizeof models / sizeof models[0]; i++)
        if (models[i].model_number == model_number)
            return &models[i];
    return NULL;
}

double dxl_joint_rad_to_tick(const dxl_joint_cfg *j, double rad)
{
    return j->zero_tick + j->sign * rad * j->ticks_per_turn / (2.0 * M_PI);
}

double dxl_joint_tick_to_rad(const dxl_joint_cfg *j, double tick)
{
    return (tick - j->zero_tick) * j->sign * 2.0 * M_PI / j->ticks_per_turn;
}

/* ---- loading ---- */

/* Lines of the keys that later checks point at. */
typedef struct {
    int section, id, model, zero, min, max, speed, ticks;
    int has_id, has_model, has_zero, has_min, has_max, has_speed;
} joint_lines;

typedef struct {
    dxl_hw_config *cfg;
    ini_file *ini;              /* the file being read: its lines, the latest [section]'s, the first error */
    int hw_section, port_line, bridge_line, protocol_line, watchdog_line;
    int in_joint;             /* index of the [joint.*] being read, or -1 */
    joint_lines jl[DXL_MAX_JOINTS];
} load_ctx;

static int parse_int(const char *v, int *out)
{
    long x;
    if (!ini_file_long(v, &x) || x < -1000000000L || x > 1000000000L)
        return 0;
    *out = (int)x;
    return 1;
}

static int on_hardware_key(load_ctx *c, const char *name, const char *value)
{
    dxl_hw_config *h = c->cfg;
    double d;
    int i;
    if (!strcmp(name, "port")) {
        if (!*value || strlen(value) >= sizeof h->port)
            return ini_file_fail(c->ini, c->ini->line, "[hardware] port: expected a device path, got '%s'", value);
        snprintf(h->port, sizeof h->port, "%s", value);
        c->port_line = c->ini->line;
    } else if (!strcmp(name, "baud")) {
        if (!parse_int(value, &i) || i < 9600 || i > 4500000)
            return ini_file_fail(c->ini, c->ini->line, "[hardware] baud: expected 9600..4500000, got '%s'", value);
        h->baud = i;
    } else if (!strcmp(name, "protocol")) {
        if (!strcmp(value, "1") || !strcmp(value, "1.0"))
            h->protocol = 1;
        else if (!strcmp(value, "2") || !strcmp(value, "2.0"))
            h->protocol = 2;
        else
            return ini_file_fail(c->ini, c->ini->line, "[hardware] protocol: expected 1 or 2, got '%s'", value);
        c->protocol_line = c->ini->line;
    } else if (!strcmp(name, "bridge")) {
        if (!strcmp(value, "arbotix"))
            h->bridge = DXL_BRIDGE_ARBOTIX;
        else if (!strcmp(value, "direct"))
            h->bridge = DXL_BRIDGE_DIRECT;
        else
            return ini_file_fail(c->ini, c->ini->line, "[hardware] bridge: expected arbotix or direct, got '%s'", value);
        c->bridge_line = c->ini->line;
    } else if (!strcmp(name, "tick_hz")) {
        if (!ini_file_double(value, &d) || d < 1 || d > 500)
            return ini_file_fail(c->ini, c->ini->line, "[hardware] tick_hz: expected 1..500, got '%s'", value);
        h->tick_hz = d;
    } else if (!strcmp(name, "reply_timeout_ms")) {
        if (!ini_file_double(value, &d) || d < 1 || d > 1000)
            return ini_file_fail(c->ini, c->ini->line, "[hardware] reply_timeout_ms: expected 1..1000, got '%s'", value);
        h->reply_timeout_s = d / 1000.0;
    } else if (!strcmp(name, "retries")) {
        if (!parse_int(value, &i) || i < 0 || i > 10)
            return ini_file_fail(c->ini, c->ini->line, "[hardware] retries: expected 0..10, got '%s'", value);
        h->retries = i;
    } else if (!strcmp(name, "watchdog_s")) {
        if (!ini_file_double(value, &d) || d <= 0 || d > 60)
            return ini_file_fail(c->ini, c->ini->line, "[hardware] watchdog_s: expected (0, 60], got '%s'", value);
        h->watchdog_s = d;
    } else if (!strcmp(name, "max_step_deg")) {
        if (!ini_file_double(value, &d) || d <= 0 || d > 45)
            return ini_file_fail(c->ini, c->ini->line, "[hardware] max_step_deg: expected (0, 45], got '%s'", value);
        h->max_step_deg = d;
    } else if (!strcmp(name, "max_lag_deg")) {
        if (!ini_file_double(value, &d) || d < 0 || d > 360)
            return ini_file_fail(c->ini, c->ini->line, "[hardware] max_lag_deg: expected 0..360, got '%s'", value);
        h->max_lag_deg = d;
    } else if (!strcmp(name, "torque_off_at_close")) {
        if (!parse_int(value, &i) || (i != 0 && i != 1))
            return ini_file_fail(c->ini, c->ini->line, "[hardware] torque_off_at_close: expected 0 or 1, got '%s'", value);
        h->torque_off_at_close = i;
    } else if (!strcmp(name, "bus_watchdog_ms")) {
        /* XM430 Bus Watchdog(98): 1..127 units of 20 ms, 0 off (e-Manual). */
        if (!ini_file_double(value, &d) || d < 0 || d > 2540)
            return ini_file_fail(c->ini, c->ini->line, "[hardware] bus_watchdog_ms: expected 0 (off) or 20..2540, got '%s'", value);
        if (d > 0 && d < 20)
            return ini_file_fail(c->ini, c->ini->line, "[hardware] bus_watchdog_ms: the servos count it in 20 ms steps, got '%s'",
                           value);
        h->bus_watchdog_s = d / 1000.0;
        c->watchdog_line = c->ini->line;
    } else {
        return ini_file_fail(c->ini, c->ini->line, "[hardware] %s: unknown key", name);
    }
    return 1;
}

static int on_joint_key(load_ctx *c, const char *name, const char *value)
{
    dxl_joint_cfg *j = &c->cfg->joints[c->in_joint];
    joint_lines *l = &c->jl[c->in_joint];
    double d;
    int i;
    if (!strcmp(name, "id")) {
        if (!parse_int(value, &i) || i < 0 || i > 252)
            return ini_file_fail(c->ini, c->ini->line, "[joint.%s] id: expected 0..252, got '%s'", j->name, value);
        j->id = i;
        l->id = c->ini->line;
        l->has_id = 1;
    } else if (!strcmp(name, "model")) {
        j->model = dxl_model_find(value);
        if (!j->model)
            return ini_file_fail(c->ini, c->ini->line,
                           "[joint.%s] model: unknown servo model '%s' (known: AX-12A, AX-18A, MX-28, MX-64, "
                           "MX-106, XM430-W350, XM430-W210)", j->name, value);
        l->model = c->ini->line;
        l->has_model = 1;
    } else if (!strcmp(name, "ticks_per_turn")) {
        if (!ini_file_double(value, &d) || d < 256 || d > 1048576)
            return ini_file_fail(c->ini, c->ini->line, "[joint.%s] ticks_per_turn: expected 256..1048576, got '%s'", j->name, value);
        j->ticks_per_turn = d;
        l->ticks = c->ini->line;
    } else if (!strcmp(name, "zero_tick")) {
        if (!ini_file_double(value, &d))
            return ini_file_fail(c->ini, c->ini->line, "[joint.%s] zero_tick: expected a number, got '%s'", j->name, value);
        j->zero_tick = d;
        l->zero = c->ini->line;
        l->has_zero = 1;
    } else if (!strcmp(name, "sign")) {
        if (!parse_int(value, &i) || (i != 1 && i != -1))
            return ini_file_fail(c->ini, c->ini->line, "[joint.%s] sign: expected 1 or -1, got '%s'", j->name, value);
        j->sign = i;
    } else if (!strcmp(name, "min_deg") || !strcmp(name, "max_deg")) {
        if (!ini_file_double(value, &d))
            return ini_file_fail(c->ini, c->ini->line, "[joint.%s] %s: expected degrees", j->name, name);
        if (name[1] == 'i') {
            j->min_deg = d;
            l->min = c->ini->line;
            l->has_min = 1;
        } else {
            j->max_deg = d;
            l->max = c->ini->line;
            l->has_max = 1;
        }
    } else if (!strcmp(name, "max_speed_deg_s")) {
        if (!ini_file_double(value, &d) || d <= 0)
            return ini_file_fail(c->ini, c->ini->line, "[joint.%s] max_speed_deg_s: expected a positive number, got '%s'", j->name,
                           value);
        j->max_speed_deg_s = d;
        l->speed = c->ini->line;
        l->has_speed = 1;
    } else if (!strcmp(name, "control")) {
        if (!parse_int(value, &i) || (i != 0 && i != 1))
            return ini_file_fail(c->ini, c->ini->line, "[joint.%s] control: expected 0 or 1, got '%s'", j->name, value);
        j->control = i;
    } else {
        return ini_file_fail(c->ini, c->ini->line, "[joint.%s] %s: unknown key", j->name, name);
    }
    return 1;
}

static int on_key(ini_file *ini, void *user, const char *section, const char *name, const char *value)
{
    load_ctx *c = user;
    (void)ini; /* c->ini */
    dxl_hw_config *h = c->cfg;
    if (!strcmp(section, "hardware")) {
        if (!c->hw_section)
            c->hw_section = c->ini->section_line;
        c->in_joint = -1;
        return name ? on_hardware_key(c, name, value) : 1;
    }
    if (!strcmp(section, "camera")) {
        /* The cell's camera, read by the app's camera_config (hardware/README.md). */
        c->in_joint = -1;
        return 1;
    }
    if (!strncmp(section, "joint.", 6) && section[6]) {
        const char *jn = section + 6;
        int k = -1;
        for (int i = 0; i < h->n_joints; i++)
            if (!strcmp(h->joints[i].name, jn))
                k = i;
        if (k < 0) {
            if (h->n_joints == DXL_MAX_JOINTS)
                return ini_file_fail(c->ini, c->ini->line, "[%s]: more than 8 joints", section);
            if (strlen(jn) >= sizeof h->joints[0].name)
                return ini_file_fail(c->ini, c->ini->line, "[%s]: joint name too long", section);
            k = h->n_joints++;
            dxl_joint_cfg *j = &h->joints[k];
            snprintf(j->name, sizeof j->name, "%s", jn);
            j->sign = 1;
            j->control = 1;
            j->line = c->ini->section_line;
            c->jl[k].section = c->ini->section_line;
        } else if (c->in_joint != k) {
            return ini_file_fail(c->ini, c->ini->line, "[%s]: section given twice", section);
        }
        c->in_joint = k;
        return name ? on_joint_key(c, name, value) : 1;
    }
    return ini_file_fail(c->ini, c->ini->section_line, "[%s]: unknown section (expected [hardware], [joint.NAME] or [camera])", section);
}

static void set_defaults(dxl_hw_config *h)
{
    memset(h, 0, sizeof *h);
    h->baud = 1000000;
    h->protocol = 1;
    h->bridge = DXL_BRIDGE_DIRECT;
    h->tick_hz = 30;
    h->reply_timeout_s = 0.02;
    h->retries = 2;
    h->watchdog_s = 0.5;
    h->max_step_deg = 5;
    h->max_lag_deg = 30;
    h->bus_watchdog_s = 0.1;
}

/* Whole-file checks, each pointing at the line that made it fail. */
static void check(load_ctx *c)
{
    dxl_hw_config *h = c->cfg;
    if (!c->hw_section) {
        ini_file_fail(c->ini, 1, "no [hardware] section");
        return;
    }
    if (!h->port[0]) {
        ini_file_fail(c->ini, c->hw_section, "[hardware]: no port (e.g. port = /dev/ttyUSB0)");
        return;
    }
    if (c->watchdog_line && h->protocol != 2 && h->bus_watchdog_s > 0) {
        ini_file_fail(c->ini, c->watchdog_line, "[hardware] bus_watchdog_ms: a register of X-series (protocol 2.0) servos only");
        return;
    }
    if (h->bridge == DXL_BRIDGE_ARBOTIX && h->protocol != 1) {
        ini_file_fail(c->ini, c->bridge_line, "[hardware] bridge: the ArbotiX-M speaks protocol 1.0 only");
        return;
    }
    if (h->n_joints == 0) {
        ini_file_fail(c->ini, c->hw_section, "no [joint.NAME] sections");
        return;
    }
    int n_control = 0;
    for (int i = 0; i < h->n_joints; i++) {
        dxl_joint_cfg *j = &h->joints[i];
        joint_lines *l = &c->jl[i];
        char a[96], b[128];
        if (!l->has_id || !l->has_model) {
            ini_file_fail(c->ini, l->section, "[joint.%s]: needs %s", j->name, !l->has_id ? "an id" : "a model");
            return;
        }
        for (int k = 0; k < i; k++)
            if (h->joints[k].id == j->id) {
                ini_file_fail(c->ini, l->id, "[joint.%s] id: %d is already used by joint %s", j->name, j->id,
                            h->joints[k].name);
                return;
            }
        if (j->model->protocol != h->protocol) {
            snprintf(a, sizeof a, "%s speaks protocol %d", j->model->name, j->model->protocol);
            ini_file_fail(c->ini, l->model, "[joint.%s] model: %s, the bus is set to the other one", j->name, a);
            return;
        }
        if (j->ticks_per_turn == 0)
            j->ticks_per_turn = j->model->ticks_per_turn;
        if (!l->has_zero)
            j->zero_tick = (j->model->max_tick + 1) / 2.0;
        if (j->zero_tick < 0 || j->zero_tick > j->model->max_tick) {
            snprintf(a, sizeof a, "%g is outside the servo's 0..%d", j->zero_tick, j->model->max_tick);
            ini_file_fail(c->ini, l->zero, "[joint.%s] zero_tick: %s", j->name, a);
            return;
        }
        if (!l->has_min || !l->has_max) {
            ini_file_fail(c->ini, l->section, "[joint.%s]: needs min_deg and max_deg", j->name);
            return;
        }
        if (!(j->min_deg < j->max_deg)) {
            ini_file_fail(c->ini, l->max, "[joint.%s] max_deg: must be above min_deg", j->name);
            return;
        }
        /* Both limits must map to goal positions the servo accepts. */
        const double lim[2] = {j->min_deg, j->max_deg};
        for (int e = 0; e < 2; e++) {
            double t = dxl_joint_rad_to_tick(j, lim[e] * M_PI / 180.0);
            if (t < 0 || t > j->model->max_tick) {
                snprintf(b, sizeof b, "%g is goal position %.0f, outside the %s's 0..%d", lim[e], t,
                         j->model->name, j->model->max_tick);
                ini_file_fail(c->ini, e ? l->max : l->min, e ? "[joint.%s] max_deg: %s" : "[joint.%s] min_deg: %s", j->name, b);
                return;
            }
        }
        if (!l->has_speed)
            j->max_speed_deg_s = 60;
        if (j->max_speed_deg_s > j->model->max_speed_deg_s) {
            snprintf(a, sizeof a, "%g is faster than the %s's %g deg/s", j->max_speed_deg_s, j->model->name,
                     j->model->max_speed_deg_s);
            ini_file_fail(c->ini, l->speed, "[joint.%s] max_speed_deg_s: %s", j->name, a);
            return;
        }
        n_control += j->control;
    }
    if (n_control == 0 || n_control > MV_MAX_DOF)
        ini_file_fail(c->ini, c->hw_section, "between 1 and 8 joints must have control = 1");
}

mv_status dxl_config_load(const char *path, dxl_hw_config *cfg, char *err, size_t err_len)
{
    char own[sizeof ((ini_file *)0)->why + 300];
    if (!err || !err_len) {
        err = own;
        err_len = sizeof own;
    }
    err[0] = '\0';
    if (!path || !cfg)
        return MV_FAIL(MV_ERR_ARG, "need a path and a config");
    set_defaults(cfg);
    snprintf(cfg->path, sizeof cfg->path, "%s", path);
    ini_file ini;
    load_ctx c = {.cfg = cfg, .ini = &ini, .in_joint = -1};
    mv_status s = ini_file_read(path, "a hardware description", on_key, &c, &ini, err, err_len);
    if (s == MV_OK) {
        check(&c);
        if (ini.error_line)
            s = ini_file_error(err, err_len, path, ini.error_line, "%s", ini.why);
    }
    if (s != MV_OK)
        return MV_FAIL(s, "%s", err);
    return MV_OK;
}
