/* The simulated cell as the program opens it (src/app's rig), for tests of
 * the modules that drive it (control, eval). Header-only: it needs the app's
 * and the simulator's libraries, which not every test binary links. */
#ifndef MV_TEST_RIG_FIXTURE_H
#define MV_TEST_RIG_FIXTURE_H

#include <math.h>
#include <stdlib.h>

#include "tmp_file.h"

#include "app/rig.h"
#include "sim_ode/sim.h"

static char fixture_rig_dir[64];
static inline void fixture_remove_rig_dir(void) { tu_rmdir(fixture_rig_dir); }

/* Opens `scenario` with no telemetry, its run directory one of this test
 * binary's own under /tmp (made on the first call, removed at exit). */
static inline int fixture_open_rig(mv_rig *rig, const char *scenario)
{
    if (!fixture_rig_dir[0]) {
        tu_tmpdir(fixture_rig_dir, sizeof fixture_rig_dir, "test-rig");
        if (!fixture_rig_dir[0] || atexit(fixture_remove_rig_dir) != 0)
            return -1;
    }
    rig_options o = {.scenario = scenario, .no_log = 1, .out_dir = fixture_rig_dir};
    return rig_open("test", &o, rig);
}

/* Stopped: the last command was zero. The simulator draws its additive
 * actuation noise on every command, a zero one too, so "zero" is within
 * four of its standard deviations, far below any servo action (probes are
 * 0.3 rad/s). */
static inline int fixture_robot_stopped(const mv_rig *rig)
{
    double q[SIM_ARM_JOINTS];
    sim_get_applied_velocity(rig->world.sim, 0, q);
    const double floor = 4 * sim_get_params(rig->world.sim)->arm.act_noise_abs + 1e-9;
    for (int j = 0; j < rig->cell.dof; j++)
        if (fabs(q[j]) > floor)
            return 0;
    return 1;
}

#endif
