/* The simulated robot backend (DRIVER=sim): joint velocities go to an arm of
 * the ODE world. The world is shared with the sim camera and owned by the app.
 * With velocity servos (servo_model = velocity) the velocities go straight to
 * the joints. With position servos the driver does what the dynamixel
 * backend does: it integrates the commanded velocities into goal positions
 * and sends them at command_hz (rounded to whole physics steps); the servos
 * in the world follow them. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "drivers/robot.h"
#include "sim_ode/sim.h"

struct mv_robot {
    sim_world *world;
    int arm, dof;
    double limit_rad_s[MV_MAX_DOF];
    double clamped[MV_MAX_DOF];
    int position;               /* position servos */
    long cmd_steps;             /* physics steps between two goals */
    double dt_s;                /* physics step */
    double goal[MV_MAX_DOF];    /* the last goal sent, rad */
    long acts;                  /* actions since open */
    long tool_change_at;        /* the tool change before this action (0: none) */
    int tool_after;
    char fault[160];
};

const char *robot_backend(void) { return "sim"; }

mv_status robot_open(const mv_robot_config *cfg, mv_robot **out)
{
    if (!cfg || !out || !cfg->world)
        return MV_FAIL(MV_ERR_ARG, "the sim robot needs a simulated world");
    int dof = sim_arm_dof(cfg->world, cfg->arm);
    if (dof <= 0 || dof > MV_MAX_DOF)
        return MV_FAIL(MV_ERR_ARG, "the world has no arm %d", cfg->arm);
    mv_robot *r = calloc(1, sizeof *r);
    if (!r)
        return MV_FAIL(MV_ERR_NOMEM, "no memory for the robot");
    r->world = cfg->world;
    r->arm = cfg->arm;
    r->dof = dof;
    r->tool_change_at = cfg->tool_change_at_step;
    r->tool_after = cfg->tool_after;
    for (int i = 0; i < dof; i++)
        r->limit_rad_s[i] = sim_joint_vel_limit(cfg->world, cfg->arm, i);
    const sim_params *p = sim_get_params(cfg->world);
    const sim_arm_params *ap = cfg->arm == 0 ? &p->arm : &p->distractor_arm;
    r->position = ap->servo_model == SIM_SERVO_POSITION;
    r->dt_s = p->physics_dt_s;
    if (r->position) {
        long n = lround(1.0 / (ap->command_hz * p->physics_dt_s));
        r->cmd_steps = n < 1 ? 1 : n;
        sim_get_motor(cfg->world, cfg->arm, r->goal); /* a real driver starts from the present position */
    }
    *out = r;
    return MV_OK;
}

void robot_close(mv_robot *r)
{
    if (!r)
        return;
    robot_stop(r);
    free(r);
}

int robot_dof(const mv_robot *r) { return r->dof; }

double robot_vel_limit(const mv_robot *r, int i) { return i >= 0 && i < r->dof ? r->limit_rad_s[i] : 0.0; }

mv_status robot_act(mv_robot *r, const double *vel_rad_s, double step_s)
{
    if (!r || !vel_rad_s || !(step_s > 0))
        return MV_FAIL(MV_ERR_ARG, "need a robot, velocities and a positive step");
    r->fault[0] = '\0';
    for (int i = 0; i < r->dof; i++) {
        double v = vel_rad_s[i], lim = r->limit_rad_s[i];
        if (!(v == v)) { /* NaN: refuse, and leave the arm stopped */
            robot_stop(r);
            snprintf(r->fault, sizeof r->fault, "non-finite velocity on joint %d", i);
            return MV_FAIL(MV_ERR_ARG, "%s", r->fault);
        }
        r->clamped[i] = v > lim ? lim : v < -lim ? -lim : v;
    }
    mv_status s = MV_OK;
    /* The scenario's tool change, as a person would swap the tool: the
     * controller is not told. */
    if (++r->acts == r->tool_change_at && (s = sim_set_tool(r->world, r->arm, (sim_tool)r->tool_after)) != MV_OK) {
        snprintf(r->fault, sizeof r->fault, "simulator: the tool change failed: %s", mv_status_str(s));
        return s;
    }
    if (r->position) {
        long total = lround(step_s / r->dt_s);
        for (long done = 0; done < total && s == MV_OK; done += r->cmd_steps) {
            long k = total - done < r->cmd_steps ? total - done : r->cmd_steps;
            for (int i = 0; i < r->dof; i++)
                r->goal[i] += r->clamped[i] * (double)k * r->dt_s;
            s = sim_set_goal(r->world, r->arm, r->goal);
            if (s == MV_OK)
                s = sim_step(r->world, (double)k * r->dt_s);
        }
    } else {
        s = sim_set_velocity(r->world, r->arm, r->clamped);
        if (s == MV_OK)
            s = sim_step(r->world, step_s);
    }
    if (s != MV_OK)
        snprintf(r->fault, sizeof r->fault, "simulator: %s", mv_status_str(s));
    return s;
}

mv_status robot_stop(mv_robot *r)
{
    if (!r)
        return MV_FAIL(MV_ERR_ARG, "no robot");
    if (r->position) /* hold the last goal */
        return sim_set_goal(r->world, r->arm, r->goal);
    double zero[MV_MAX_DOF] = {0};
    return sim_set_velocity(r->world, r->arm, zero);
}

const char *robot_fault(const mv_robot *r) { return r ? r->fault : "no robot"; }
