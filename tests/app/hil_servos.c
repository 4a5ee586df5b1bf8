#include "mv_test.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "../drivers/emu_bus.h"
#include "app/commands.h"
#include "hil_servos.h"

void hil_write_widowx_ini(const char *path)
{
    FILE *in = fopen("hardware/widowx.ini", "r");
    FILE *out = fopen(path, "w");
    assert_non_null(in);
    assert_non_null(out);
    char line[512];
    while (fgets(line, sizeof line, in))
        fputs(strncmp(line, "port", 4) == 0 ? "port = /dev/emu0\n" : line, out);
    fclose(in);
    fclose(out);
}

/* A goal written to servo `id`: the joint of the same index in the sim arm. */
static void on_goal(void *ctx, int id, uint32_t goal_tick)
{
    hil_servos *s = ctx;
    for (int k = 0; k < s->hw.n_joints && k < SIM_ARM_JOINTS; k++) {
        const dxl_joint_cfg *j = &s->hw.joints[k];
        if (j->id == id && j->control) {
            s->goal_rad[k] = dxl_joint_tick_to_rad(j, goal_tick);
            s->goals_seen++;
            return;
        }
    }
}

void hil_servos_start(hil_servos *s, const char *ini, const double *q)
{
    assert_int_equal(dxl_config_load(ini, &s->hw, NULL, 0), MV_OK);
    emu_bus_reset(s->hw.protocol, s->hw.bridge == DXL_BRIDGE_ARBOTIX ? EMU_ARBOTIX : EMU_DIRECT);
    for (int i = 0; i < s->hw.n_joints; i++) {
        const dxl_joint_cfg *j = &s->hw.joints[i];
        double rad = j->control && i < SIM_ARM_JOINTS ? q[i] : 0.0;
        if (i < SIM_ARM_JOINTS)
            s->goal_rad[i] = rad;
        emu_bus_add(j->id, j->model->name, (uint32_t)lround(dxl_joint_rad_to_tick(j, rad)));
    }
    emu_bus_on_goal(on_goal, s);
}

/* Points fd `to` at a fresh temporary file; returns that file, keeps the old. */
static int capture(int to, char *path, int *saved)
{
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    *saved = dup(to);
    dup2(fd, to);
    return fd;
}

/* Puts fd `to` back and reads what the temporary file got into buf. */
static void release(int to, int fd, int saved, char *path, char *buf, size_t len)
{
    dup2(saved, to);
    close(saved);
    lseek(fd, 0, SEEK_SET);
    ssize_t n = read(fd, buf, len - 1);
    buf[n > 0 ? n : 0] = '\0';
    close(fd);
    unlink(path);
}

int hil_run_command(char *out, size_t out_len, char *err, size_t err_len, int argc, char **argv)
{
    const mv_command *c = __start_mv_commands;
    while (c < __stop_mv_commands && strcmp(c->name, argv[0]))
        c++;
    if (c == __stop_mv_commands)
        fail_msg("no command %s", argv[0]);
    char po[] = "/tmp/mavric-hil-out-XXXXXX", pe[] = "/tmp/mavric-hil-err-XXXXXX";
    int so, se = -1, fe = -1;
    fflush(stdout);
    fflush(stderr);
    int fo = capture(1, po, &so);
    if (err)
        fe = capture(2, pe, &se);
    int status = c->run(argc, argv);
    fflush(stdout);
    fflush(stderr);
    release(1, fo, so, po, out, out_len);
    if (err)
        release(2, fe, se, pe, err, err_len);
    return status;
}
