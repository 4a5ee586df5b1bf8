/* The servo step on simulated arms seen by an ideal camera: it must reach
 * goals using only its own (A, dS) measurements and the probe initialisation. */
#include "mv_test.h"

#include <math.h>
#include <string.h>

#include "common/mv_rng.h"
#include "common/mv_status.h"
#include "servo/servo.h"

/* ---- plants: joint angles [rad] -> features ------------------------------ */

typedef struct {
    int m, d;
    double q[MV_MAX_DOF];
    double noise_px; /* Gaussian noise on every feature */
    mv_rng rng;
    int stuck;       /* ignores every action (a jammed robot) */
} plant;

/* A 3-link planar arm (0.30, 0.25, 0.15 m) seen from above: 800 px per m,
 * base at pixel (320, 400), image v pointing down. */
static void planar_features(const double *q, double *S)
{
    const double L[3] = {0.30, 0.25, 0.15};
    double x = 0, y = 0, th = 0;
    for (int i = 0; i < 3; i++) {
        th += q[i];
        x += L[i] * cos(th);
        y += L[i] * sin(th);
    }
    S[0] = 320 + 800 * x;
    S[1] = 400 - 800 * y;
}

/* A 4-joint arm (base yaw, then three pitch joints of 0.30, 0.25, 0.10 m)
 * 1 m in front of a pinhole camera (f = 500 px, centre (320, 240)):
 * features u, v [px] and depth [mm]. */
static void spatial_features(const double *q, double *S)
{
    const double L[3] = {0.30, 0.25, 0.10};
    double r = 0, z = 0, th = 0;
    for (int i = 0; i < 3; i++) {
        th += q[i + 1];
        r += L[i] * cos(th);
        z += L[i] * sin(th);
    }
    const double x = r * cos(q[0]), y = r * sin(q[0]);
    const double depth_m = 1.0 + y;
    S[0] = 320 + 500 * x / depth_m;
    S[1] = 240 - 500 * (z - 0.1) / depth_m;
    S[2] = 1000 * depth_m;
}

static void features(const plant *p, const double *q, double *S)
{
    if (p->m == 2)
        planar_features(q, S);
    else
        spatial_features(q, S);
}

static void measure(plant *p, double *S)
{
    features(p, p->q, S);
    for (int i = 0; i < p->m; i++)
        S[i] += p->noise_px * mv_rng_gauss(&p->rng);
}

static void act(plant *p, const double *a)
{
    if (!p->stuck)
        for (int j = 0; j < p->d; j++)
            p->q[j] += a[j];
}

static plant make_plant(int m, const double *q0, double noise_px, uint64_t seed)
{
    plant p;
    memset(&p, 0, sizeof p);
    p.m = m;
    p.d = m == 2 ? 3 : 4;
    memcpy(p.q, q0, sizeof(double) * (size_t)p.d);
    p.noise_px = noise_px;
    mv_rng_seed(&p.rng, seed);
    return p;
}

/* The caller's loop of servo.h. Returns the verdict that ended it. */
static servo_verdict reach(servo *s, plant *p, const double *G, int *calls, int *probes)
{
    double S[3], a[MV_MAX_DOF];
    servo_verdict v;
    for (int k = 0; k < 1000; k++) {
        measure(p, S);
        assert_int_equal(servo_step(s, S, G, a, &v), MV_OK);
        if (calls)
            (*calls)++;
        if (probes && (v == SERVO_PROBE || v == SERVO_REINIT))
            (*probes)++;
        if (v == SERVO_CONVERGED || v == SERVO_GAVE_UP)
            return v;
        act(p, a);
    }
    fail_msg("servo neither converged nor gave up");
    return SERVO_GAVE_UP;
}

static double true_err_px(const plant *p, const double *G, const double *w)
{
    double S[3], e2 = 0;
    features(p, p->q, S);
    for (int i = 0; i < p->m; i++)
        e2 += w[i] * w[i] * (G[i] - S[i]) * (G[i] - S[i]);
    return sqrt(e2);
}

static servo_params arm_params(int d)
{
    servo_params sp = servo_params_default();
    for (int j = 0; j < d; j++)
        sp.max_action[j] = 0.1; /* rad per step */
    sp.weight[2] = 0.5;         /* px per mm at 1 m with f = 500 px */
    return sp;
}

/* ---- reaching --------------------------------------------------------------- */

static void test_that_a_planar_arm_reaches_its_goal_from_probes_alone(void **state)
{
    const double q0[3] = {0.3, 0.6, 0.4}, qg[3] = {0.9, 0.2, -0.3};
    plant p = make_plant(2, q0, 0.0, 1);
    double G[2];
    planar_features(qg, G);
    servo s;
    servo_params sp = arm_params(3);
    assert_int_equal(servo_init(&s, &sp, 2, 3), MV_OK);
    int calls = 0, probes = 0;
    assert_int_equal(reach(&s, &p, G, &calls, &probes), SERVO_CONVERGED);
    print_message("planar: %d calls, %d probes, start error %.0f px\n", calls, probes,
                  hypot(G[0] - 320 - 800 * 0, G[1]));
    assert_int_equal(probes, 3);
    assert_int_equal(s.reinits, 0);
    assert_true(true_err_px(&p, G, sp.weight) <= sp.tol_px);
    assert_true(calls <= 60);
}

static void test_that_a_spatial_arm_reaches_nine_goals_in_u_v_depth_under_noise(void **state)
{
    /* The paper's protocol in miniature: goals around the start, 150 steps
     * each, 0.5 px (and 0.5 mm) of measurement noise. */
    const double q0[4] = {0.2, 0.5, 0.6, 0.3};
    mv_rng r;
    mv_rng_seed(&r, 2);
    int worst = 0;
    for (int g = 0; g < 9; g++) {
        double qg[4], G[3];
        for (int j = 0; j < 4; j++)
            qg[j] = q0[j] + mv_rng_range(&r, -0.4, 0.4);
        spatial_features(qg, G);
        plant p = make_plant(3, q0, 0.5, 100 + g);
        servo s;
        servo_params sp = arm_params(4);
        assert_int_equal(servo_init(&s, &sp, 3, 4), MV_OK);
        int calls = 0;
        assert_int_equal(reach(&s, &p, G, &calls, NULL), SERVO_CONVERGED);
        assert_true(true_err_px(&p, G, sp.weight) <= sp.tol_px + 2.0); /* noise margin */
        if (calls > worst)
            worst = calls;
    }
    print_message("spatial: worst reach took %d calls\n", worst);
}

static void test_that_trajectory_following_keeps_j_across_goals(void **state)
{
    /* Following a curve (goals made reachable by construction from a curve in
     * joint space): after the first goal the servo re-uses J, no probes. */
    const double q0[3] = {0.3, 0.6, 0.4};
    plant p = make_plant(2, q0, 0.0, 3);
    servo s;
    servo_params sp = arm_params(3);
    sp.tol_px = 2.0;
    assert_int_equal(servo_init(&s, &sp, 2, 3), MV_OK);
    int probes = 0;
    for (int k = 1; k <= 12; k++) {
        const double qk[3] = {q0[0] + 0.05 * k, q0[1] - 0.3 * sin(0.3 * k), q0[2] + 0.02 * k};
        double G[2];
        planar_features(qk, G);
        int calls = 0;
        assert_int_equal(reach(&s, &p, G, &calls, &probes), SERVO_CONVERGED);
    }
    assert_int_equal(probes, 3);
}

/* ---- re-initialisation ------------------------------------------------------ */

static void test_that_no_improvement_for_the_patience_triggers_a_reinit(void **state)
{
    /* A jammed robot: the probes measure J = 0, every action is zero, the
     * error never improves. With d = 3: calls 1-3 probe, call 4 is the first
     * control step (sets the best error), calls 5..4+N do not improve, and
     * call 4+N starts the re-initialisation. */
    for (int patience = 1; patience <= 20; patience += 19) {
        const double q0[3] = {0.3, 0.6, 0.4}, G[2] = {100, 100};
        plant p = make_plant(2, q0, 0.0, 4);
        p.stuck = 1;
        servo s;
        servo_params sp = arm_params(3);
        sp.reinit_patience = patience;
        sp.max_steps = 0;
        assert_int_equal(servo_init(&s, &sp, 2, 3), MV_OK);
        double S[2], a[3];
        servo_verdict v;
        int first_reinit = 0;
        for (int call = 1; call <= 100 && !first_reinit; call++) {
            measure(&p, S);
            assert_int_equal(servo_step(&s, S, G, a, &v), MV_OK);
            if (call <= 3)
                assert_int_equal(v, SERVO_PROBE);
            if (v == SERVO_REINIT)
                first_reinit = call;
            act(&p, a);
        }
        assert_int_equal(first_reinit, 4 + patience);
        assert_int_equal(s.reinits, 1);
        assert_int_equal(s.phase, SERVO_PHASE_PROBING);
        assert_int_equal(s.jac.count, 0); /* old tuples dropped */
    }
}

static void test_that_the_servo_gives_up_after_max_steps(void **state)
{
    const double q0[3] = {0.3, 0.6, 0.4}, G[2] = {100, 100};
    plant p = make_plant(2, q0, 0.0, 5);
    p.stuck = 1;
    servo s;
    servo_params sp = arm_params(3);
    sp.max_steps = 150;
    assert_int_equal(servo_init(&s, &sp, 2, 3), MV_OK);
    int calls = 0;
    assert_int_equal(reach(&s, &p, G, &calls, NULL), SERVO_GAVE_UP);
    assert_int_equal(calls, 151);
    assert_true(s.reinits >= 6); /* 150 steps / (3 probes + 21) */
}

/* ---- singular Jacobians ----------------------------------------------------- */

static void assert_bounded_action(const double *J, int m, int d)
{
    servo s;
    servo_params sp = servo_params_default(); /* unbounded actions */
    assert_int_equal(servo_init(&s, &sp, m, d), MV_OK);
    assert_int_equal(servo_set_jacobian(&s, J), MV_OK);
    const double S[3] = {100, 200, 900}, G[3] = {400, 50, 1000};
    double a[MV_MAX_DOF], e2 = 0, j2 = 0, a2 = 0;
    assert_int_equal(servo_control(&s, S, G, a), MV_OK);
    for (int i = 0; i < m; i++)
        e2 += (G[i] - S[i]) * (G[i] - S[i]);
    for (int k = 0; k < m * d; k++)
        j2 += J[k] * J[k];
    for (int j = 0; j < d; j++) {
        assert_true(isfinite(a[j]));
        a2 += a[j] * a[j];
    }
    /* |J^+| <= 1 / (sing_rel s_max) under the damping rule, and
     * s_max >= |J|_F / sqrt(min(m, d)). */
    if (j2 > 0) {
        const double bound = sp.eta * sqrt(e2) * sqrt((double)(m < d ? m : d)) /
                             (sp.pinv.sing_rel * sqrt(j2));
        assert_true(sqrt(a2) <= bound * (1 + 1e-9));
    } else {
        assert_true(a2 == 0.0);
    }
}

static void test_that_singular_jacobians_give_finite_bounded_actions(void **state)
{
    enum { M = 3, D = 5 };
    double J[M * D];
    mv_rng r;
    mv_rng_seed(&r, 6);
    for (int k = 0; k < M * D; k++)
        J[k] = 100 * mv_rng_gauss(&r);
    assert_bounded_action(J, M, D); /* regular */

    double Jz[M * D]; /* a zero column: that joint does not move the point */
    memcpy(Jz, J, sizeof J);
    for (int i = 0; i < M; i++)
        Jz[i * D + 2] = 0.0;
    assert_bounded_action(Jz, M, D);
    {
        servo s;
        servo_params sp = servo_params_default();
        assert_int_equal(servo_init(&s, &sp, M, D), MV_OK);
        assert_int_equal(servo_set_jacobian(&s, Jz), MV_OK);
        const double S[3] = {0, 0, 0}, G[3] = {50, 50, 50};
        double a[D];
        assert_int_equal(servo_control(&s, S, G, a), MV_OK);
        assert_near(a[2], 0.0, 1e-12); /* no effort wasted on it */
    }

    double Jr[M * D]; /* rank 1: every row a multiple of the first */
    for (int i = 0; i < M; i++)
        for (int j = 0; j < D; j++)
            Jr[i * D + j] = (i + 1.0) * J[j];
    assert_bounded_action(Jr, M, D);

    double Jn[M * D]; /* nearly rank 2: row 2 = row 0 + 1e-9 */
    memcpy(Jn, J, sizeof J);
    for (int j = 0; j < D; j++)
        Jn[2 * D + j] = J[j] + 1e-9 * mv_rng_gauss(&r);
    assert_bounded_action(Jn, M, D);

    double J0[M * D] = {0};
    assert_bounded_action(J0, M, D);
}

/* ---- clamping and weighting ------------------------------------------------- */

static void test_that_clamping_scales_the_whole_action_and_keeps_its_direction(void **state)
{
    double a[4] = {0.3, -0.1, 0.05, 5.0};
    const double bound[4] = {0.1, 0.1, 0.1, 0.0}; /* last one unbounded */
    const double f = servo_clamp_action(a, bound, 3);
    assert_near(f, 1.0 / 3, 1e-15);
    assert_near(a[0], 0.1, 1e-15);
    assert_near(a[1], -0.1 / 3, 1e-15);
    assert_near(a[2], 0.05 / 3, 1e-15);
    double b[4] = {0.3, -0.1, 0.05, 5.0};
    assert_near(servo_clamp_action(b, bound, 4), 1.0 / 3, 1e-15);
    assert_near(b[3], 5.0 / 3, 1e-15); /* unbounded entries scale too */
    double c[2] = {0.05, -0.02};
    assert_near(servo_clamp_action(c, bound, 2), 1.0, 0);
    assert_near(c[0], 0.05, 0);

    /* and inside the control law: bounded = unbounded * one factor */
    servo s, u;
    servo_params sp = servo_params_default();
    assert_int_equal(servo_init(&u, &sp, 2, 3), MV_OK);
    sp.probe_eps = 0.005;
    for (int j = 0; j < 3; j++)
        sp.max_action[j] = 0.01;
    assert_int_equal(servo_init(&s, &sp, 2, 3), MV_OK);
    const double J[6] = {300, 10, -50, 20, 250, 80};
    assert_int_equal(servo_set_jacobian(&s, J), MV_OK);
    assert_int_equal(servo_set_jacobian(&u, J), MV_OK);
    const double S[2] = {0, 0}, G[2] = {200, -150};
    double as[3], au[3], dot = 0, ns = 0, nu = 0, amax = 0;
    assert_int_equal(servo_control(&s, S, G, as), MV_OK);
    assert_int_equal(servo_control(&u, S, G, au), MV_OK);
    for (int j = 0; j < 3; j++) {
        dot += as[j] * au[j];
        ns += as[j] * as[j];
        nu += au[j] * au[j];
        amax = fmax(amax, fabs(as[j]));
    }
    assert_near(dot / sqrt(ns * nu), 1.0, 1e-12);
    assert_near(amax, 0.01, 1e-15);
}

static void test_that_the_weights_turn_depth_into_pixels_for_convergence(void **state)
{
    /* 20 mm of depth error: 2 px at 0.1 px/mm (converged), 20 px at 1. */
    const double S[3] = {100, 100, 1000}, G[3] = {100, 100, 1020};
    double a[4];
    servo_verdict v;
    servo s;
    servo_params sp = servo_params_default();
    sp.weight[2] = 0.1;
    assert_int_equal(servo_init(&s, &sp, 3, 4), MV_OK);
    assert_int_equal(servo_step(&s, S, G, a, &v), MV_OK);
    assert_int_equal(v, SERVO_CONVERGED);
    assert_near(s.err_px, 2.0, 1e-12);
    sp.weight[2] = 1.0;
    assert_int_equal(servo_init(&s, &sp, 3, 4), MV_OK);
    assert_int_equal(servo_step(&s, S, G, a, &v), MV_OK);
    assert_int_equal(v, SERVO_PROBE);
    assert_near(a[0], sp.probe_eps, 0);
    assert_near(s.err_px, 20.0, 1e-12);
}

/* servo_shift_prev: S's definition moved by d between two frames (a tip's
 * offset replaced at once); the probe's column learns the action's own
 * response, not the jump; unshifted it learns the jump too. */
static void test_that_a_shifted_measurement_is_learnt_without_the_shift(void **state)
{
    const double Jt[4] = {120.0, -40.0, 30.0, 90.0}; /* row-major 2 x 2, px/rad */
    for (int shifted = 0; shifted < 2; shifted++) {
        servo s;
        servo_params sp = servo_params_default();
        assert_int_equal(servo_init(&s, &sp, 2, 2), MV_OK);
        double q[2] = {0, 0}, S[2], a[2];
        const double G[2] = {500, 500}, jump[2] = {25.0, -10.0};
        servo_verdict v;
        S[0] = Jt[0] * q[0] + Jt[1] * q[1];
        S[1] = Jt[2] * q[0] + Jt[3] * q[1];
        assert_int_equal(servo_step(&s, S, G, a, &v), MV_OK);
        assert_int_equal(v, SERVO_PROBE);
        q[0] += a[0];
        q[1] += a[1];
        S[0] = Jt[0] * q[0] + Jt[1] * q[1] + jump[0];
        S[1] = Jt[2] * q[0] + Jt[3] * q[1] + jump[1];
        if (shifted)
            servo_shift_prev(&s, jump);
        assert_int_equal(servo_step(&s, S, G, a, &v), MV_OK);
        const double col0[2] = {s.jac.J[0], s.jac.J[2]};
        if (shifted) {
            assert_near(col0[0], Jt[0], 1e-6);
            assert_near(col0[1], Jt[2], 1e-6);
        } else {
            assert_near(col0[0], Jt[0] + jump[0] / sp.probe_eps, 1e-6);
            assert_near(col0[1], Jt[2] + jump[1] / sp.probe_eps, 1e-6);
        }
    }
}

/* ---- arguments and allocation ----------------------------------------------- */

static void test_that_bad_arguments_are_refused_and_logged(void **state)
{
    servo s;
    servo_params sp = servo_params_default();
    unsigned long errs = mv_log_error_count();
    assert_int_equal(servo_init(&s, &sp, 1, 3), MV_ERR_ARG);
    assert_int_equal(servo_init(&s, &sp, 3, MV_MAX_DOF + 1), MV_ERR_ARG);
    sp.max_action[0] = 0.01; /* smaller than the probe */
    assert_int_equal(servo_init(&s, &sp, 3, 3), MV_ERR_ARG);
    sp = servo_params_default();
    sp.eta = 0;
    assert_int_equal(servo_init(&s, &sp, 3, 3), MV_ERR_ARG);
    sp = servo_params_default();
    assert_int_equal(servo_init(&s, &sp, 3, 3), MV_OK);
    const double S[3] = {1, NAN, 3}, G[3] = {0, 0, 0};
    double a[3];
    servo_verdict v;
    assert_int_equal(servo_step(&s, S, G, a, &v), MV_ERR_ARG);
    assert_int_equal(servo_step(&s, G, G, NULL, &v), MV_ERR_ARG);
    assert_int_equal(mv_log_error_count(), errs + 6);
}

static void test_that_servo_steps_never_allocate(void **state)
{
    /* Warm up once (probes, moves), then count across whole reaches,
     * including a jammed robot that re-initialises and gives up. */
    const double q0[4] = {0.2, 0.5, 0.6, 0.3}, qg[4] = {0.5, 0.3, 0.8, 0.1};
    double G[3];
    spatial_features(qg, G);
    servo s;
    servo_params sp = arm_params(4);
    assert_int_equal(servo_init(&s, &sp, 3, 4), MV_OK);
    plant p = make_plant(3, q0, 0.5, 7);
    assert_int_equal(reach(&s, &p, G, NULL, NULL), SERVO_CONVERGED);
    const unsigned long before = alloc_count();
    for (int k = 0; k < 5; k++) {
        p = make_plant(3, q0, 0.5, 8 + k);
        servo_restart(&s);
        assert_int_equal(reach(&s, &p, G, NULL, NULL), SERVO_CONVERGED);
    }
    p.stuck = 1;
    servo_restart(&s);
    assert_int_equal(reach(&s, &p, (const double[3]){0, 0, 500}, NULL, NULL), SERVO_GAVE_UP);
    assert_int_equal(alloc_count(), before);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_that_a_planar_arm_reaches_its_goal_from_probes_alone),
        cmocka_unit_test(test_that_a_spatial_arm_reaches_nine_goals_in_u_v_depth_under_noise),
        cmocka_unit_test(test_that_trajectory_following_keeps_j_across_goals),
        cmocka_unit_test(test_that_no_improvement_for_the_patience_triggers_a_reinit),
        cmocka_unit_test(test_that_the_servo_gives_up_after_max_steps),
        cmocka_unit_test(test_that_singular_jacobians_give_finite_bounded_actions),
        cmocka_unit_test(test_that_clamping_scales_the_whole_action_and_keeps_its_direction),
        cmocka_unit_test(test_that_the_weights_turn_depth_into_pixels_for_convergence),
        cmocka_unit_test(test_that_a_shifted_measurement_is_learnt_without_the_shift),
        cmocka_unit_test(test_that_bad_arguments_are_refused_and_logged),
        cmocka_unit_test(test_that_servo_steps_never_allocate),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
