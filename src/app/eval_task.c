#include "app/eval_task.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app/eval_world.h"
#include "app/explore_run.h"
#include "app/telemetry_recog.h"
#include "common/mv_clock.h"
#include "recog/mrcp.h"

const char *task_method_str(task_method m) { return m == TASK_ORACLE ? "oracle" : "mavric"; }

void task_params_default(const mv_rig *rig, task_params *p)
{
    memset(p, 0, sizeof *p);
    p->method = TASK_MAVRIC;
    p->servo = servo_run_params_default();
    p->recog = recog_params_default();
    /* As `mavric recognize` seeds them: from the scene. */
    p->recog.resp.seed = rig->sc.sim.seed;
    p->recog.seed = rig->sc.sim.seed;
    p->explore = rig->sc.explore;
    /* Up to two self-recognitions per goal after its points are lost:
     * no-tool reaching, 20 seeds x 9 goals, ETR 0.917 with one, 0.978 with
     * two (the bare fingers lose their points on some high goals). */
    p->max_rerecog = 2;
}

void task_destroy(task *t)
{
    if (!t)
        return;
    recog_destroy(t->rec);
    servo_run_destroy(t->sr);
    free(t);
}

mv_status task_create(const task_params *p, const mv_rig *rig, task **out)
{
    if (!p || !rig || !out)
        return MV_FAIL(MV_ERR_ARG, "need parameters, a rig and an output");
    *out = NULL;
    task *t = calloc(1, sizeof *t);
    if (!t)
        return MV_FAIL(MV_ERR_NOMEM, "no memory for the task");
    t->p = *p;
    /* The live tracker takes recognition's depth gate. */
    if (p->method == TASK_MAVRIC)
        t->p.servo.lk = servo_run_live_lk(&p->recog);
    mv_status s = servo_run_create(&t->p.servo, rig, &t->sr);
    if (s == MV_OK && p->method == TASK_MAVRIC) {
        t->p.recog.max_width = rig->width;
        t->p.recog.max_height = rig->height;
        t->p.recog.max_steps = p->explore.steps;
        t->p.recog.max_dof = rig->dof;
        s = recog_init(&t->p.recog, &t->rec);
    }
    if (s != MV_OK) {
        task_destroy(t);
        return s;
    }
    *out = t;
    return MV_OK;
}

/* Explore where the arm is and recognise; seeds the live MRCP. */
static mv_status recognise(task *t, mv_rig *rig)
{
    explore_params ep = t->p.explore;
    ep.seed += (uint64_t)t->recognitions * 7919u; /* a new plan for a new look */
    explore_run_options eo = {.progress = t->p.progress};
    mv_status s = explore_run(rig, &ep, t->rec, &eo);
    if (s != MV_OK)
        return s;
    telemetry_phase(rig->tel, rig_time_s(rig), "coarse", rig->sc.name);
    double t0 = mv_clock_now_s();
    s = recog_run(t->rec, &t->res);
    if (t->recognitions == 0)
        t->recog_ms = 1e3 * (mv_clock_now_s() - t0);
    t->recognitions++;
    if (s != MV_OK)
        return s;
    telemetry_recog(rig->tel, rig_time_s(rig), &t->p.recog, &t->res);
    float u[RECOG_MAX_TOP_K], v[RECOG_MAX_TOP_K];
    int n = mrcp_top_k(&t->res, NULL, NULL, u, v, NULL);
    telemetry_phase(rig->tel, rig_time_s(rig), "servo", rig->sc.name);
    return servo_run_seed(t->sr, rig, u, v, n, t->res.tip_dir);
}

mv_status task_begin(task *t, mv_rig *rig)
{
    if (!t || !rig)
        return MV_FAIL(MV_ERR_ARG, "need a task and a rig");
    if (t->p.method == TASK_ORACLE) {
        if (!rig->world)
            return MV_FAIL(MV_ERR_UNSUPPORTED, "Oracle VS needs the simulator's true end-effector");
        servo_run_set_source(t->sr, eval_oracle_measure, NULL);
        if (rig_grab(rig) != MV_OK)
            return MV_ERR_DEVICE;
        return servo_run_measure(t->sr, rig, NULL, NULL);
    }
    mv_status s = recognise(t, rig);
    if (s != MV_OK)
        return s;
    t->n_top = t->res.top_n;
    for (int i = 0; i < t->n_top; i++) {
        t->u0[i] = t->res.top[i].u0_px;
        t->v0[i] = t->res.top[i].v0_px;
        t->u1[i] = t->res.top[i].u_px;
        t->v1[i] = t->res.top[i].v_px;
    }
    if (rig->world)
        t->have_recog_eval = eval_recog(rig, 0, &t->res, &t->recog_eval) == MV_OK;
    return MV_OK;
}

mv_status task_restart_at_first_frame(task *t, mv_rig *rig)
{
    if (!t || !rig)
        return MV_FAIL(MV_ERR_ARG, "need a task and a rig");
    mv_status s = rig_grab(rig);
    if (s != MV_OK)
        return s;
    if (t->p.method == TASK_ORACLE) {
        servo_run_set_source(t->sr, eval_oracle_measure, NULL);
        return servo_run_measure(t->sr, rig, NULL, NULL);
    }
    if (t->n_top < 1)
        return MV_FAIL(MV_ERR_STATE, "no recognition to restart from");
    return servo_run_seed(t->sr, rig, t->u0, t->v0, t->n_top, t->res.tip_dir0);
}

mv_status task_goal(task *t, mv_rig *rig, const double *G, int goal_index, servo_step_fn fn, void *ctx,
                    servo_goal_result *out)
{
    int steps = 0, rerecog = 0;
    for (;;) {
        mv_status s = servo_run_goal(t->sr, rig, G, goal_index, fn, ctx, out);
        if (s != MV_OK)
            return s;
        steps += out->steps;
        out->steps = steps;
        if (out->end != SERVO_END_LOST || t->p.method != TASK_MAVRIC || rerecog >= t->p.max_rerecog)
            return MV_OK;
        rerecog++;
        fprintf(stderr, "mavric: goal %d: only %d of the top-K points still tracked: robot stopped, "
                        "running self-recognition again\n", goal_index, out->points);
        telemetry_fault(rig->tel, rig_time_s(rig), "servo", "tracking lost: self-recognition again");
        if ((s = recognise(t, rig)) != MV_OK) {
            robot_stop(rig->robot);
            return MV_OK; /* out still says LOST */
        }
    }
}

double task_explore_reach_px(const task *t)
{
    if (!t || !t->rec || t->n_top < 1)
        return NAN;
    const trackset *ts = recog_tracks(t->rec, t->res.top[0].stage);
    if (!ts || ts->frames < 2)
        return NAN;
    double mu = 0, mv = 0, s2 = 0;
    const int T = ts->frames;
    for (int pass = 0; pass < 2; pass++) {
        for (int f = 0; f < T; f++) {
            double u = 0, v = 0;
            for (int i = 0; i < t->res.top_n; i++) {
                u += trackset_u(ts, t->res.top[i].track)[f];
                v += trackset_v(ts, t->res.top[i].track)[f];
            }
            u /= t->res.top_n;
            v /= t->res.top_n;
            if (pass == 0) {
                mu += u / T;
                mv += v / T;
            } else {
                s2 += ((u - mu) * (u - mu) + (v - mv) * (v - mv)) / T;
            }
        }
    }
    return sqrt(s2);
}
