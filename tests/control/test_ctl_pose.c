/* The pose servo's step (control/ctl_pose.h, ctl_pose_fit and
 * ctl_pose_step): the tip and the tool's direction are servoed, not the
 * second point itself. On a synthetic 5-joint arm whose measured tip sits
 * 1.2 cm back along the tool from the true one (as the live MRCP does at
 * some poses), a goal taken from the true tip and second point cannot be
 * met by the measured pair (its length differs by the bias): the plain
 * stacked servo gives up, the fitted one converges with the tool's
 * direction within the acceptance's 5 degrees. The fit itself keeps the
 * tip and the measured direction and takes the goal pair's length; no step
 * allocates. */
#include "mv_test.h"

#include <math.h>
#include <string.h>

#include "common/mv_rng.h"
#include "control/ctl_pose.h"
#include "pose_arm.h"

enum { M = 6, D = 5 };

/* The synthetic arm (tests/support/pose_arm.h) seen with f = 1500 px: the
 * end part's 0.10 m lever some 150 px long, as the shipped scenes' second
 * point. */
static void features(const double *q, double bias, double *S, double dir[3]) { tu_pose_arm(q, 1500, bias, S, dir); }

/* The pose servo's core as ctl_pose_create sets it up: the paper's 150
 * steps, 5 px per point in the rms, bounded joint steps. */
static void init_core(servo *s)
{
    servo_params sp = servo_params_default();
    for (int j = 0; j < D; j++)
        sp.max_action[j] = 0.1;
    sp.tol_px = ctl_pose_params_default().tol_px;
    assert_int_equal(servo_init(s, &sp, M, D), MV_OK);
}

static servo_verdict reach(servo *s, int fit, double *q, const double *G, double bias, mv_rng *r)
{
    double S[M], a[MV_MAX_DOF];
    servo_verdict v = SERVO_GAVE_UP;
    for (int k = 0; k < 400; k++) {
        features(q, bias, S, NULL);
        for (int i = 0; i < M; i++)
            S[i] += 0.3 * mv_rng_gauss(r);
        assert_int_equal(ctl_pose_step(s, fit, S, G, NULL, a, &v), MV_OK);
        if (v == SERVO_CONVERGED || v == SERVO_GAVE_UP)
            return v;
        for (int j = 0; j < D; j++)
            q[j] += a[j];
    }
    fail_msg("servo neither converged nor gave up");
    return v;
}

static void test_that_the_fit_keeps_the_tip_and_direction_and_takes_the_goals_length(void **state)
{
    (void)state;
    servo s;
    init_core(&s);
    const double S[M] = {100, 200, 1000, 160, 120, 1040}, G[M] = {90, 210, 990, 0, 210, 990};
    double F[M];
    ctl_pose_fit(&s, S, G, F);
    for (int i = 0; i < 3; i++)
        assert_true(F[i] == S[i]);
    /* the goal pair 90 long (|W (G_2 - G_tip)|), the measured one 107.7: kept in its direction */
    double lf = 0, cr[3], a[3], b[3];
    for (int i = 0; i < 3; i++) {
        a[i] = s.p.weight[i] * (F[3 + i] - F[i]);
        b[i] = s.p.weight[i] * (S[3 + i] - S[i]);
        lf += a[i] * a[i];
    }
    assert_near(sqrt(lf), 90.0, 1e-9);
    cr[0] = a[1] * b[2] - a[2] * b[1];
    cr[1] = a[2] * b[0] - a[0] * b[2];
    cr[2] = a[0] * b[1] - a[1] * b[0];
    assert_near(cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2], 0.0, 1e-6);
    assert_true(a[0] * b[0] + a[1] * b[1] + a[2] * b[2] > 0);
    /* a pair under 1 px long is left as it is */
    const double S0[M] = {100, 200, 1000, 100.5, 200, 1000};
    ctl_pose_fit(&s, S0, G, F);
    assert_memory_equal(F, S0, sizeof F);
    /* the 4-D image servo (follow --keep-direction) keeps its points */
    servo s4;
    servo_params sp = servo_params_default();
    assert_int_equal(servo_init(&s4, &sp, 4, D), MV_OK);
    ctl_pose_fit(&s4, S, G, F);
    assert_memory_equal(F, S, 4 * sizeof(double));
}

static void test_that_a_biased_tip_reaches_tip_and_direction_with_the_fit_only(void **state)
{
    (void)state;
    const double q0[D] = {0.1, 0.6, -0.9, -0.4, 0.0}, bias = 0.012; /* 1.2 cm: 18 px at 1 m */
    mv_rng r;
    mv_rng_seed(&r, 71);
    servo s;
    init_core(&s);
    int plain_gave_up = 0;
    for (int g = 0; g < 4; g++) {
        double q[D], qg[D], G[M], S0[M], dg[3], d0[3], dn[3];
        for (int j = 0; j < D; j++)
            qg[j] = q0[j] + mv_rng_range(&r, -0.3, 0.3);
        features(qg, 0.0, G, dg); /* the goal: the true tip and second point there */
        features(q0, bias, S0, d0);
        /* the old servo: the measured pair onto the goal pair, which it does not fit */
        memcpy(q, q0, sizeof q);
        servo_restart(&s);
        plain_gave_up += reach(&s, 0, q, G, bias, &r) == SERVO_GAVE_UP;
        /* the fit: the tip onto its goal, the direction onto the goal's */
        memcpy(q, q0, sizeof q);
        servo_restart(&s);
        assert_int_equal(reach(&s, 1, q, G, bias, &r), SERVO_CONVERGED);
        double Sn[M];
        features(q, bias, Sn, dn);
        const double tip = hypot(Sn[0] - G[0], Sn[1] - G[1]);
        const double turned = tu_angle_deg(d0, dg), left = tu_angle_deg(dn, dg);
        print_message("goal %d: measured tip %.2f px from the goal, the tool turned %.1f deg, %.2f deg left\n", g,
                      tip, turned, left);
        assert_true(tip <= ctl_pose_params_default().tol_px + 1);
        assert_true(left < 5.0);
        assert_true(left < turned);
    }
    /* every goal is out of the plain servo's reach: the case is real */
    assert_int_equal(plain_gave_up, 4);
}

static void test_that_pose_steps_never_allocate(void **state)
{
    (void)state;
    const double q0[D] = {0.1, 0.6, -0.9, -0.4, 0.0}, qg[D] = {0.3, 0.5, -0.7, -0.6, 0.2};
    double G[M], q[D];
    features(qg, 0.0, G, NULL);
    mv_rng r;
    mv_rng_seed(&r, 72);
    servo s;
    init_core(&s);
    memcpy(q, q0, sizeof q);
    assert_int_equal(reach(&s, 1, q, G, 0.012, &r), SERVO_CONVERGED); /* warm up */
    const unsigned long before = alloc_count();
    for (int k = 0; k < 3; k++) {
        memcpy(q, q0, sizeof q);
        servo_restart(&s);
        assert_int_equal(reach(&s, 1, q, G, 0.012, &r), SERVO_CONVERGED);
    }
    assert_int_equal(alloc_count(), before);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_that_the_fit_keeps_the_tip_and_direction_and_takes_the_goals_length),
        cmocka_unit_test(test_that_a_biased_tip_reaches_tip_and_direction_with_the_fit_only),
        cmocka_unit_test(test_that_pose_steps_never_allocate),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
