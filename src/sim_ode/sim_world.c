/* The world's life cycle and its physical face: create, command, step. */
#include "sim_ode/sim_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* ODE wants one global initialisation; worlds may come and go. */
static int ode_users;

static void ode_acquire(void)
{
    if (ode_users++ == 0)
        dInitODE2(0);
}

static void ode_release(void)
{
    if (--ode_users == 0)
        dCloseODE();
}

mv_status sim_world_compile_part(sim_world *w, int a, int part)
{
    sim_arm *arm = &w->arm[a];
    if (!sim_arm_part_present(arm, part))
        return MV_OK;
    sim_shape_list l;
    sim_geom_part(part, arm->p.amputate ? SIM_TOOL_NONE : arm->p.tool, &l);
    if (l.n == 0)
        return MV_OK;
    if (w->p.look == SIM_LOOK_REAL)
        sim_look_part(part, arm->p.tool, &l);
    double com[3];
    sim_arm_part_com(arm, part, com);
    arm->list[part] = glGenLists(1);
    if (!arm->list[part])
        return MV_FAIL(MV_ERR_DEVICE, "glGenLists failed");
    uint8_t label = (uint8_t)(SIM_LABEL_ARM0 + a * SIM_LABEL_ARM_STRIDE + part);
    sim_render_compile_shapes(w, &l, com, label, arm->list[part]);
    sim_shapes_bound(&l, com, arm->bound[part]);
    return MV_OK;
}

static mv_status compile_arm(sim_world *w, int a)
{
    for (int part = 0; part < SIM_PART_COUNT; part++) {
        mv_status s = sim_world_compile_part(w, a, part);
        if (s != MV_OK)
            return s;
    }
    return MV_OK;
}

mv_status sim_create(const sim_params *p, sim_world **out)
{
    if (!p || !out)
        return MV_FAIL(MV_ERR_ARG, "NULL parameters or output");
    *out = NULL;
    sim_params rp = *p;
    sim_params_resolve(&rp);
    mv_status s = sim_params_check(&rp);
    if (s != MV_OK)
        return s;
    sim_world *w = calloc(1, sizeof *w);
    if (!w)
        return MV_FAIL(MV_ERR_NOMEM, "no memory for the world");
    w->p = rp;
    p = &w->p;
    ode_acquire();
    w->world = dWorldCreate();
    dWorldSetGravity(w->world, 0, 0, -9.81);
    if ((s = sim_arm_build(&w->arm[0], w->world, &p->arm, p->seed)) != MV_OK)
        goto fail;
    if (p->distractor) {
        if ((s = sim_arm_build(&w->arm[1], w->world, &p->distractor_arm, p->distractor_seed ^ 0xd15ull)) != MV_OK)
            goto fail;
        sim_set_autonomous(w, 1, p->distractor_amplitude);
    }
    sim_camera_init(&w->cam, &p->camera, p->seed);
    if ((s = sim_noise_init(&w->noise, p->camera.pixel_noise, p->camera.depth_noise_mm, p->seed)) != MV_OK)
        goto fail;
    if ((s = sim_render_init(w)) != MV_OK || (s = sim_texture_make(w)) != MV_OK)
        goto fail;
    if (p->look == SIM_LOOK_REAL && (s = sim_look_textures(w)) != MV_OK)
        goto fail;
    if ((p->look == SIM_LOOK_REAL || p->shadows) && (s = sim_shade_init(w)) != MV_OK)
        goto fail;
    if ((s = sim_scene_build(w)) != MV_OK)
        goto fail;
    for (int a = 0; a < SIM_MAX_ARMS; a++)
        if (w->arm[a].enabled && (s = compile_arm(w, a)) != MV_OK)
            goto fail;
    for (int a = 0; a < SIM_MAX_ARMS; a++)
        if (w->arm[a].enabled && w->arm[a].p.servo_model == SIM_SERVO_POSITION)
            sim_servo_init(&w->arm[a]);
    if ((s = sim_timing_init(w)) != MV_OK || (s = sim_cache_init(w)) != MV_OK)
        goto fail;
    *out = w;
    return MV_OK;
fail:
    sim_destroy(w);
    return s;
}

void sim_destroy(sim_world *w)
{
    if (!w)
        return;
    sim_render_destroy(w);
    sim_timing_destroy(w);
    sim_cache_destroy(w);
    sim_noise_destroy(&w->noise);
    if (w->world) {
        dWorldDestroy(w->world);
        ode_release();
    }
    free(w);
}

const sim_params *sim_get_params(const sim_world *w) { return &w->p; }

static int arm_ok(const sim_world *w, int arm) { return w && arm >= 0 && arm < SIM_MAX_ARMS && w->arm[arm].enabled; }

int sim_arm_dof(const sim_world *w, int arm) { return arm_ok(w, arm) ? w->arm[arm].dof : 0; }

double sim_joint_vel_limit(const sim_world *w, int arm, int j)
{
    return arm_ok(w, arm) && j >= 0 && j < w->arm[arm].dof ? w->arm[arm].vel_limit[j] : 0.0;
}

static double clampd(double x, double lim) { return x > lim ? lim : x < -lim ? -lim : x; }

mv_status sim_set_velocity(sim_world *w, int arm, const double *vel_rad_s)
{
    if (!arm_ok(w, arm) || !vel_rad_s)
        return MV_FAIL(MV_ERR_ARG, "no arm %d in this world, or NULL velocities", arm);
    sim_arm *a = &w->arm[arm];
    if (a->p.servo_model == SIM_SERVO_POSITION)
        return MV_FAIL(MV_ERR_STATE, "arm %d has position servos: send goals (sim_set_goal)", arm);
    for (int j = 0; j < a->dof; j++)
        if (!isfinite(vel_rad_s[j]))
            return MV_FAIL(MV_ERR_ARG, "velocity %d of arm %d is not finite", j, arm);
    a->autonomous = 0;
    for (int j = 0; j < a->dof; j++) {
        /* Imprecise actuation: a gain error and an offset, drawn once per command. */
        double v = clampd(vel_rad_s[j], a->vel_limit[j]);
        double g = mv_rng_gauss(&a->act_rng), o = mv_rng_gauss(&a->act_rng);
        v = v * (1.0 + g * a->p.act_noise) + o * a->p.act_noise_abs;
        a->applied[j] = clampd(v, a->vel_limit[j]);
    }
    return MV_OK;
}

mv_status sim_set_autonomous(sim_world *w, int arm, double amplitude_rad_s)
{
    if (!arm_ok(w, arm) || !(amplitude_rad_s >= 0 && amplitude_rad_s <= 10))
        return MV_FAIL(MV_ERR_ARG, "no arm %d, or amplitude %g outside [0, 10] rad/s", arm, amplitude_rad_s);
    sim_arm *a = &w->arm[arm];
    a->autonomous = 1;
    a->auto_amp = amplitude_rad_s;
    /* The same seed for the same arm whatever happened before: its moves
     * depend on nothing but distractor_seed (arm 1) or seed (arm 0). */
    mv_rng_seed2(&a->auto_rng, arm == 1 ? w->p.distractor_seed : w->p.seed, 51 + (uint64_t)arm);
    return MV_OK;
}

static void autonomous_pick(sim_arm *a)
{
    double q[SIM_ARM_JOINTS];
    sim_arm_get_joints(a, q);
    for (int j = 0; j < a->dof; j++) {
        /* Uniform in [-amp, amp], nudged back toward the start pose so the
         * arm wanders about it instead of drifting to its joint stops. */
        double v = mv_rng_range(&a->auto_rng, -a->auto_amp, a->auto_amp) - 0.3 * (q[j] - a->q0[j]);
        a->applied[j] = clampd(clampd(v, a->auto_amp), a->vel_limit[j]);
    }
}

mv_status sim_step(sim_world *w, double step_s)
{
    if (!w || !(step_s >= 0 && step_s <= 60))
        return MV_FAIL(MV_ERR_ARG, "step_s must be in [0, 60] s, got %g", step_s);
    long n = lround(step_s / w->p.physics_dt_s);
    int servos = 0;
    for (int a = 0; a < SIM_MAX_ARMS; a++) {
        if (!w->arm[a].enabled)
            continue;
        if (w->arm[a].p.servo_model == SIM_SERVO_POSITION) {
            servos = 1;
            continue;
        }
        if (w->arm[a].autonomous)
            autonomous_pick(&w->arm[a]);
        sim_arm_apply(&w->arm[a]);
    }
    for (long i = 0; i < n; i++) {
        /* Position servos close their loop every physics step. */
        for (int a = 0; servos && a < SIM_MAX_ARMS; a++)
            if (w->arm[a].enabled && w->arm[a].p.servo_model == SIM_SERVO_POSITION)
                sim_servo_step(&w->arm[a], sim_time_s(w), w->p.physics_dt_s);
        dWorldStep(w->world, w->p.physics_dt_s);
        w->steps++;
        if (w->timed)
            sim_timing_record(w);
    }
    return MV_OK;
}

uint64_t sim_frames_dropped(const sim_world *w) { return w ? w->dropped : 0; }

double sim_time_s(const sim_world *w) { return (double)w->steps * w->p.physics_dt_s; }

void sim_get_joints(const sim_world *w, int arm, double *q_rad)
{
    if (arm_ok(w, arm)) {
        double q[SIM_ARM_JOINTS];
        sim_arm_get_joints(&w->arm[arm], q);
        memcpy(q_rad, q, (size_t)w->arm[arm].dof * sizeof q_rad[0]);
    }
}

void sim_get_applied_velocity(const sim_world *w, int arm, double *vel_rad_s)
{
    if (arm_ok(w, arm))
        memcpy(vel_rad_s, w->arm[arm].applied, (size_t)w->arm[arm].dof * sizeof vel_rad_s[0]);
}
