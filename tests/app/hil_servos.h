/* The emulated servo bus both hardware-in-the-loop tests drive: the shipped
 * arm description (hardware/widowx.ini) moved to the emulated port, one
 * emulated servo per joint, and the goals the Dynamixel driver writes read
 * back as joint angles. Also runs a registered command in this process with
 * its output captured, since the emulated devices live in this process. */
#ifndef MV_TEST_HIL_SERVOS_H
#define MV_TEST_HIL_SERVOS_H

#include <stddef.h>

#include "drivers/dxl_config.h"
#include "sim_ode/sim.h"

typedef struct {
    dxl_hw_config hw;                /* the arm description, as the driver reads it */
    double goal_rad[SIM_ARM_JOINTS]; /* the newest goal of each simulated joint */
    unsigned long goals_seen;        /* goal writes to a controlled joint */
} hil_servos;

/* Writes hardware/widowx.ini to `path` with its port set to /dev/emu0. */
void hil_write_widowx_ini(const char *path);

/* Loads the arm description at `ini`, resets the emulated bus to its
 * protocol and bridge, adds each servo at joint angle q[i] (0 for servos
 * the sim arm has no joint for) and watches the goals written to them. */
void hil_servos_start(hil_servos *s, const char *ini, const double *q);

/* Runs the registered command argv[0] in this process: stdout goes to
 * out, stderr to err (or stays where it is when err is NULL). Returns its
 * exit status; fails the test if no command has that name. */
int hil_run_command(char *out, size_t out_len, char *err, size_t err_len, int argc, char **argv);

#endif
