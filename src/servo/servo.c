/* The servo step: probe initialisation, batched Broyden updates, control law,
 * convergence and re-initialisation (paper, "Visual Servoing in MRCP
 * Coordinates"; the 5 px early-termination radius and the 150-step budget
 * are from "Visually Guided Servoing"). */
#include "servo/servo.h"

#include <math.h>
#include <string.h>

#include "common/mv_finite.h"

servo_params servo_params_default(void)
{
    servo_params p;
    memset(&p, 0, sizeof p);
    p.eta = 0.4;
    p.probe_eps = 0.05;
    for (int i = 0; i < MV_MAX_DOF; i++)
        p.max_action[i] = 0.0; /* unbounded */
    for (int i = 0; i < BROYDEN_MAX_M; i++)
        p.weight[i] = 1.0;
    p.tol_px = 5.0;
    p.reinit_patience = 20;
    p.max_steps = 150;
    p.broyden = broyden_params_default();
    p.pinv = pinv_params_default();
    return p;
}

mv_status servo_init(servo *s, const servo_params *p, int m, int d)
{
    if (!s || !p)
        return MV_FAIL(MV_ERR_ARG, "NULL argument");
    if (m < 2 || m > BROYDEN_MAX_M || d < 1 || d > MV_MAX_DOF)
        return MV_FAIL(MV_ERR_ARG, "m = %d must be 2..%d, d = %d in 1..%d", m, BROYDEN_MAX_M, d, MV_MAX_DOF);
    if (!(p->eta > 0.0) || !isfinite(p->eta))
        return MV_FAIL(MV_ERR_ARG, "eta must be finite and > 0, got %g", p->eta);
    if (!(p->probe_eps > 0.0) || !isfinite(p->probe_eps))
        return MV_FAIL(MV_ERR_ARG, "probe_eps must be finite and > 0, got %g", p->probe_eps);
    for (int i = 0; i < d; i++) {
        if (!isfinite(p->max_action[i]))
            return MV_FAIL(MV_ERR_ARG, "max_action[%d] is not finite", i);
        if (p->max_action[i] > 0.0 && p->probe_eps > p->max_action[i])
            return MV_FAIL(MV_ERR_ARG, "probe_eps %g exceeds max_action[%d] = %g", p->probe_eps,
                           i, p->max_action[i]);
    }
    for (int i = 0; i < m; i++)
        if (!(p->weight[i] > 0.0) || !isfinite(p->weight[i]))
            return MV_FAIL(MV_ERR_ARG, "weight[%d] must be finite and > 0, got %g", i,
                           p->weight[i]);
    if (!(p->tol_px >= 0.0) || !isfinite(p->tol_px))
        return MV_FAIL(MV_ERR_ARG, "tol_px must be finite and >= 0, got %g", p->tol_px);
    if (p->reinit_patience < 1 || p->max_steps < 0)
        return MV_FAIL(MV_ERR_ARG, "reinit_patience %d must be >= 1, max_steps %d >= 0",
                       p->reinit_patience, p->max_steps);
    if (!(p->pinv.sing_rel >= 0.0) || !isfinite(p->pinv.sing_rel))
        return MV_FAIL(MV_ERR_ARG, "pinv.sing_rel must be finite and >= 0");
    memset(s, 0, sizeof *s);
    mv_status st = broyden_init(&s->jac, &p->broyden, m, d);
    if (st != MV_OK)
        return st;
    s->p = *p;
    s->m = m;
    s->d = d;
    servo_restart(s);
    return MV_OK;
}

/* Begin probing from the current pose: J0 is measured afresh, and the old
 * tuples are dropped since they describe J somewhere else. */
static void begin_probing(servo *s)
{
    s->phase = SERVO_PHASE_PROBING;
    s->probe_index = 0;
    s->stall_steps = 0;
    broyden_clear_history(&s->jac);
}

void servo_restart(servo *s)
{
    if (!s)
        return;
    begin_probing(s);
    s->has_prev = 0;
    s->has_goal = 0;
    s->steps = 0;
    s->reinits = 0;
    s->best_err_px = INFINITY;
    s->err_px = INFINITY;
}

mv_status servo_set_jacobian(servo *s, const double *J)
{
    if (!s || !J)
        return MV_FAIL(MV_ERR_ARG, "NULL argument");
    mv_status st = broyden_set_jacobian(&s->jac, J);
    if (st != MV_OK)
        return st;
    s->phase = SERVO_PHASE_MOVING;
    s->stall_steps = 0;
    s->best_err_px = INFINITY;
    return MV_OK;
}

double servo_clamp_action(double *a, const double *max_action, int n)
{
    /* One factor for the whole vector: J^+ e is the least-norm action whose
     * predicted image motion points at the goal; clipping components one by
     * one would bend that motion off the line to the goal (and, near a bound,
     * drive mostly the unclipped joints), while scaling only slows it. */
    double f = 1.0;
    for (int i = 0; i < n; i++) {
        const double b = max_action[i], x = fabs(a[i]);
        if (b > 0.0 && x > b && b / x < f)
            f = b / x;
    }
    if (f < 1.0)
        for (int i = 0; i < n; i++)
            a[i] *= f;
    return f;
}

static double weighted_err(const servo *s, const double *S, const double *G, double *e)
{
    double n2 = 0.0;
    for (int i = 0; i < s->m; i++) {
        e[i] = s->p.weight[i] * (G[i] - S[i]);
        n2 += e[i] * e[i];
    }
    return sqrt(n2);
}

mv_status servo_control(const servo *s, const double *S, const double *G, double *action)
{
    if (!s || !S || !G || !action)
        return MV_FAIL(MV_ERR_ARG, "NULL argument");
    const int m = s->m, d = s->d;
    double e[BROYDEN_MAX_M];
    weighted_err(s, S, G, e);
    /* A = eta (W J)^+ W (G - S*). For a full-rank J with m <= d the weights
     * cancel (the least-norm exact solution), but they decide the trade-off
     * when J is rank-deficient or damped, and they make the relative damping
     * threshold compare px with px rather than px with mm. */
    double WJ[BROYDEN_MAX_M * MV_MAX_DOF], P[MV_MAX_DOF * BROYDEN_MAX_M];
    for (int i = 0; i < m; i++)
        for (int j = 0; j < d; j++)
            WJ[i * d + j] = s->p.weight[i] * s->jac.J[i * d + j];
    mv_status st = pinv_damped(WJ, m, d, &s->p.pinv, P, NULL);
    if (st != MV_OK)
        return st;
    for (int j = 0; j < d; j++) {
        double t = 0.0;
        for (int i = 0; i < m; i++)
            t += P[j * m + i] * e[i];
        action[j] = s->p.eta * t;
    }
    servo_clamp_action(action, s->p.max_action, d);
    if (!mv_all_finite(action, d))
        return MV_FAIL(MV_ERR_NUMERIC, "non-finite action");
    return MV_OK;
}

static void set_zero(double *a, int n)
{
    for (int i = 0; i < n; i++)
        a[i] = 0.0;
}

void servo_shift_prev(servo *s, const double *d)
{
    if (!s || !d || !s->has_prev || !mv_all_finite(d, s->m))
        return;
    for (int i = 0; i < s->m; i++)
        s->s_prev[i] += d[i];
}

mv_status servo_step(servo *s, const double *S, const double *G, double *action,
                     servo_verdict *verdict)
{
    if (!s || !S || !G || !action || !verdict)
        return MV_FAIL(MV_ERR_ARG, "NULL argument");
    const int m = s->m, d = s->d;
    if (!mv_all_finite(S, m) || !mv_all_finite(G, m))
        return MV_FAIL(MV_ERR_ARG, "non-finite measurement or goal");

    /* 1. Learn from the response to the action returned last time. */
    if (s->has_prev) {
        double ds[BROYDEN_MAX_M];
        for (int i = 0; i < m; i++)
            ds[i] = S[i] - s->s_prev[i];
        mv_status st;
        if (s->phase == SERVO_PHASE_PROBING) {
            /* J0 column = response / eps (paper); the probe is also a tuple
             * for the window, so the first batched fits agree with J0. */
            st = broyden_set_column(&s->jac, s->probe_index, ds, s->p.probe_eps);
            if (st == MV_OK)
                st = broyden_push(&s->jac, s->a_prev, ds);
            s->probe_index++;
            if (s->probe_index >= d) {
                s->phase = SERVO_PHASE_MOVING;
                s->stall_steps = 0;
                s->best_err_px = INFINITY;
            }
        } else {
            st = broyden_update(&s->jac, s->a_prev, ds);
        }
        if (st != MV_OK)
            return st;
        s->has_prev = 0;
    }

    /* A new goal (trajectory following) starts a new reach with the same J:
     * a fresh step budget and improvement count. */
    if (!s->has_goal || memcmp(G, s->goal_prev, sizeof(double) * (size_t)m) != 0) {
        memcpy(s->goal_prev, G, sizeof(double) * (size_t)m);
        s->has_goal = 1;
        s->steps = 0;
        s->best_err_px = INFINITY;
        s->stall_steps = 0;
    }

    double e[BROYDEN_MAX_M];
    s->err_px = weighted_err(s, S, G, e);
    s->steps++;
    set_zero(action, d);

    /* 2. Stop? (paper: early termination within 5 px; 150 steps at most) */
    if (s->err_px <= s->p.tol_px) {
        *verdict = SERVO_CONVERGED;
        return MV_OK;
    }
    if (s->p.max_steps > 0 && s->steps > s->p.max_steps) {
        *verdict = SERVO_GAVE_UP;
        return MV_OK;
    }

    /* 3. Re-initialise when the error has not beaten its best for
     *    reinit_patience control steps (paper: 20). */
    servo_verdict v = SERVO_PROBE;
    if (s->phase == SERVO_PHASE_MOVING) {
        if (s->err_px < s->best_err_px) {
            s->best_err_px = s->err_px;
            s->stall_steps = 0;
        } else if (++s->stall_steps >= s->p.reinit_patience) {
            begin_probing(s);
            s->reinits++;
            v = SERVO_REINIT;
        }
    }

    /* 4. The next action: a probe eps * e_i, or the control law. */
    if (s->phase == SERVO_PHASE_PROBING) {
        action[s->probe_index] = s->p.probe_eps;
        *verdict = v;
    } else {
        mv_status st = servo_control(s, S, G, action);
        if (st != MV_OK) {
            set_zero(action, d);
            return st;
        }
        *verdict = SERVO_MOVE;
    }
    memcpy(s->a_prev, action, sizeof(double) * (size_t)d);
    memcpy(s->s_prev, S, sizeof(double) * (size_t)m);
    s->has_prev = 1;
    return MV_OK;
}
