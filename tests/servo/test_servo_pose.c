/* The stacked 6-D servo of reach --pose (control/ctl_pose.h): two points of
 * one end part, (u, v, depth) each, stacked into one feature vector and
 * servoed by one batched Broyden Jacobian (6 x 5). On a synthetic map the
 * Broyden fit recovers a linear 6-D map, the servo reaches reachable poses
 * from probes alone (tip and direction), and no step allocates. The 3-D
 * path (m <= 3) is left as it was: its tests are test_servo.c's. */
#include "mv_test.h"

#include <math.h>
#include <string.h>

#include "common/mv_rng.h"
#include "servo/servo.h"
#include "pose_arm.h"

enum { M = 6, D = 5 };

/* The synthetic arm (tests/support/pose_arm.h), seen with f = 500 px, its
 * tip measured where it is. */
static void pose_features(const double *q, double *S, double dir[3]) { tu_pose_arm(q, 500, 0.0, S, dir); }

static servo_params pose_params(void)
{
    servo_params sp = servo_params_default();
    for (int j = 0; j < D; j++)
        sp.max_action[j] = 0.1;
    sp.weight[2] = sp.weight[5] = 0.5; /* px per mm at 1 m with f = 500 px */
    sp.max_steps = 400;
    sp.tol_px = 2.0; /* a 50 px lever: 2 px is about 2 deg */
    return sp;
}

/* Servo from q (changed in place) to G with noise on every feature. */
static servo_verdict reach(servo *s, double *q, const double *G, double noise, mv_rng *r, int *calls)
{
    double S[M], a[MV_MAX_DOF];
    servo_verdict v = SERVO_GAVE_UP;
    for (int k = 0; k < 2000; k++) {
        pose_features(q, S, NULL);
        for (int i = 0; i < M; i++)
            S[i] += noise * mv_rng_gauss(r);
        assert_int_equal(servo_step(s, S, G, a, &v), MV_OK);
        if (calls)
            (*calls)++;
        if (v == SERVO_CONVERGED || v == SERVO_GAVE_UP)
            return v;
        for (int j = 0; j < D; j++)
            q[j] += a[j];
    }
    fail_msg("servo neither converged nor gave up");
    return v;
}

static void test_that_the_stacked_broyden_recovers_a_linear_6d_map(void **state)
{
    (void)state;
    double Jt[M * D];
    mv_rng r;
    mv_rng_seed(&r, 61);
    for (int k = 0; k < M * D; k++)
        Jt[k] = 50 * mv_rng_gauss(&r);
    broyden b;
    broyden_params bp = broyden_params_default();
    assert_int_equal(broyden_init(&b, &bp, M, D), MV_OK);
    double err0 = 0;
    for (int k = 0; k < M * D; k++)
        err0 += Jt[k] * Jt[k];
    for (int t = 0; t < 200; t++) {
        double a[D], ds[M];
        for (int j = 0; j < D; j++)
            a[j] = 0.05 * mv_rng_gauss(&r);
        for (int i = 0; i < M; i++) {
            ds[i] = 0.01 * mv_rng_gauss(&r); /* measurement noise, px */
            for (int j = 0; j < D; j++)
                ds[i] += Jt[i * D + j] * a[j];
        }
        assert_int_equal(broyden_update(&b, a, ds), MV_OK);
    }
    double err = 0;
    for (int k = 0; k < M * D; k++)
        err += (b.J[k] - Jt[k]) * (b.J[k] - Jt[k]);
    /* from J = 0 (relative error 1) to within 1% of the map */
    assert_true(sqrt(err / err0) < 0.01);
}

static void test_that_the_6d_servo_reaches_poses_tip_and_direction(void **state)
{
    (void)state;
    const double q0[D] = {0.1, 0.6, -0.9, -0.4, 0.0};
    mv_rng r;
    mv_rng_seed(&r, 62);
    servo s;
    servo_params sp = pose_params();
    assert_int_equal(servo_init(&s, &sp, M, D), MV_OK);
    for (int g = 0; g < 5; g++) {
        double q[D], qg[D], G[M], dg[3], d0[3], dn[3], Sn[M];
        for (int j = 0; j < D; j++) {
            q[j] = q0[j];
            qg[j] = q0[j] + mv_rng_range(&r, -0.3, 0.3);
        }
        pose_features(qg, G, dg);
        pose_features(q0, Sn, d0);
        servo_restart(&s);
        int calls = 0;
        assert_int_equal(reach(&s, q, G, 0.3, &r, &calls), SERVO_CONVERGED);
        pose_features(q, Sn, dn);
        double tip2 = 0;
        for (int i = 0; i < 2; i++)
            tip2 += (Sn[i] - G[i]) * (Sn[i] - G[i]);
        assert_true(sqrt(tip2) < sp.tol_px + 2);
        /* the direction: within 5 deg of the goal's (the acceptance bound), closer than it started */
        const double turned = tu_angle_deg(d0, dg), left = tu_angle_deg(dn, dg);
        print_message("goal %d: %d steps, the tool turned %.1f deg, %.2f deg left\n", g, calls, turned, left);
        assert_true(left < 5.0);
        assert_true(left < turned);
    }
    /* m above the limit is refused */
    servo t;
    assert_int_equal(servo_init(&t, &sp, BROYDEN_MAX_M + 1, D), MV_ERR_ARG);
}

static void test_that_6d_servo_steps_never_allocate(void **state)
{
    (void)state;
    const double q0[D] = {0.1, 0.6, -0.9, -0.4, 0.0}, qg[D] = {0.3, 0.5, -0.7, -0.6, 0.2};
    double G[M], q[D];
    pose_features(qg, G, NULL);
    mv_rng r;
    mv_rng_seed(&r, 63);
    servo s;
    servo_params sp = pose_params();
    assert_int_equal(servo_init(&s, &sp, M, D), MV_OK);
    memcpy(q, q0, sizeof q);
    assert_int_equal(reach(&s, q, G, 0.3, &r, NULL), SERVO_CONVERGED); /* warm up */
    const unsigned long before = alloc_count();
    for (int k = 0; k < 3; k++) {
        memcpy(q, q0, sizeof q);
        servo_restart(&s);
        assert_int_equal(reach(&s, q, G, 0.3, &r, NULL), SERVO_CONVERGED);
    }
    assert_int_equal(alloc_count(), before);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_that_the_stacked_broyden_recovers_a_linear_6d_map),
        cmocka_unit_test(test_that_the_6d_servo_reaches_poses_tip_and_direction),
        cmocka_unit_test(test_that_6d_servo_steps_never_allocate),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
