/* The robot as MAVRIC sees it: d control inputs (joint velocities), nothing
 * read back. One backend is linked in, chosen by `make DRIVER=sim|dynamixel`;
 * each implements these functions over its own `struct mv_robot`.
 *
 * Real servos are position-controlled: the dynamixel backend integrates the
 * commanded velocity into goal positions at tick_hz (10-100 Hz). Faults
 * (timeouts, error bits, a vanished port) stop the arm, holding its pose, and
 * are returned as MV_ERR_TIMEOUT or MV_ERR_DEVICE with robot_fault() saying why. */
#ifndef MV_ROBOT_H
#define MV_ROBOT_H

#include "common/mv_limits.h"
#include "common/mv_status.h"

struct sim_world;

typedef struct {
    struct sim_world *world;   /* sim backend: the world to drive (borrowed) */
    int arm;                   /* sim backend: which arm (0 or 1) */
    /* sim backend: before action number tool_change_at_step (counted from 1
     * since open; 0: never) the arm's tool becomes tool_after (a sim_tool):
     * scenario keys [robot] tool_change_at_step, tool_after. */
    long tool_change_at_step;
    int tool_after;
    const char *hardware_ini;  /* dynamixel backend: the [hardware] description */
    double tick_hz;            /* dynamixel backend: goal-position update rate (0: from the INI) */
    /* dynamixel backend: the clock it paces its ticks by; NULL for the
     * monotonic clock. Hardware-in-the-loop tests give a simulated one. */
    double (*now_s)(void *ctx);
    void (*sleep_s)(void *ctx, double s);
    void *clock_ctx;
} mv_robot_config;

typedef struct mv_robot mv_robot;

mv_status robot_open(const mv_robot_config *cfg, mv_robot **out);
/* Stops the arm (holding its pose) and releases it. Accepts NULL. */
void robot_close(mv_robot *r);
int robot_dof(const mv_robot *r);
/* Bound on |velocity| of control dimension i, rad/s; commands are clamped to it. */
double robot_vel_limit(const mv_robot *r, int i);
/* Execute joint velocities for step_s seconds and return when done. */
mv_status robot_act(mv_robot *r, const double *vel_rad_s, double step_s);
/* Zero velocity, holding the current pose. Safe to call after a fault. */
mv_status robot_stop(mv_robot *r);
/* Why the last call failed ("" if it did not). */
const char *robot_fault(const mv_robot *r);
/* Name of the backend: "sim", "dynamixel". */
const char *robot_backend(void);

#endif
