/* The batched Broyden update on synthetic linear maps dS = J_true A (+ noise). */
#include "mv_test.h"

#include <math.h>
#include <string.h>

#include "common/mv_rng.h"
#include "common/mv_status.h"
#include "servo/broyden.h"

enum { M = 3, D = 5 };

static void random_matrix(mv_rng *r, double *J, int n, double scale)
{
    for (int i = 0; i < n; i++)
        J[i] = scale * mv_rng_gauss(r);
}

static void apply(const double *J, const double *a, double *ds, int m, int d)
{
    for (int i = 0; i < m; i++) {
        ds[i] = 0.0;
        for (int j = 0; j < d; j++)
            ds[i] += J[i * d + j] * a[j];
    }
}

static double rel_err(const double *J, const double *Jt, int n)
{
    double num = 0.0, den = 0.0;
    for (int i = 0; i < n; i++) {
        num += (J[i] - Jt[i]) * (J[i] - Jt[i]);
        den += Jt[i] * Jt[i];
    }
    return sqrt(num / den);
}

/* One step of the linear plant: random action of ~0.05 per dimension (rad),
 * response through J_true [px per rad] plus Gaussian noise of sigma px. */
static void plant_step(mv_rng *r, const double *Jt, double sigma, double *a, double *ds)
{
    for (int j = 0; j < D; j++)
        a[j] = 0.05 * mv_rng_gauss(r);
    apply(Jt, a, ds, M, D);
    for (int i = 0; i < M; i++)
        ds[i] += sigma * mv_rng_gauss(r);
}

static void test_that_j_converges_to_the_true_jacobian_from_random_actions(void **state)
{
    mv_rng r;
    mv_rng_seed(&r, 11);
    double Jt[M * D], a[D], ds[M];
    random_matrix(&r, Jt, M * D, 300.0); /* px per rad */
    broyden b;
    broyden_params p = broyden_params_default();
    assert_int_equal(broyden_init(&b, &p, M, D), MV_OK);
    assert_near(rel_err(b.J, Jt, M * D), 1.0, 1e-12); /* starts at J = 0 */
    for (int t = 0; t < 60; t++) {
        plant_step(&r, Jt, 0.0, a, ds);
        assert_int_equal(broyden_update(&b, a, ds), MV_OK);
    }
    assert_true(rel_err(b.J, Jt, M * D) < 1e-6);
}

static void test_that_one_tuple_without_regularisation_is_the_papers_rule(void **state)
{
    /* T = 1, mu -> 0: J + (dS - J A) A^T / |A|^2 exactly. */
    mv_rng r;
    mv_rng_seed(&r, 12);
    double J0[M * D], a[D], ds[M], want[M * D];
    random_matrix(&r, J0, M * D, 100.0);
    random_matrix(&r, a, D, 0.05);
    random_matrix(&r, ds, M, 10.0);
    broyden b;
    broyden_params p = broyden_params_default();
    p.history_len = 1;
    p.reg_rel = 1e-9;
    assert_int_equal(broyden_init(&b, &p, M, D), MV_OK);
    assert_int_equal(broyden_set_jacobian(&b, J0), MV_OK);
    assert_int_equal(broyden_update(&b, a, ds), MV_OK);
    double pred[M], a2 = 0.0;
    apply(J0, a, pred, M, D);
    for (int j = 0; j < D; j++)
        a2 += a[j] * a[j];
    for (int i = 0; i < M; i++)
        for (int j = 0; j < D; j++)
            want[i * D + j] = J0[i * D + j] + (ds[i] - pred[i]) * a[j] / a2;
    /* relative to the size of J: mu = 1e-9 |A|^2 costs ~1e-9, rounding in
     * the near-singular solve ~1e-16 / 1e-9 */
    double scale = 0.0;
    for (int k = 0; k < M * D; k++)
        scale = fmax(scale, fabs(want[k]));
    for (int k = 0; k < M * D; k++)
        assert_near(b.J[k], want[k], 1e-6 * scale);
    /* and the fitted J reproduces the tuple */
    apply(b.J, a, pred, M, D);
    for (int i = 0; i < M; i++)
        assert_near(pred[i], ds[i], 1e-6);
}

/* Mean relative error of J over steps 100..999 of a noisy random plant. */
static double steady_error(int history_len, double reg_rel, double sigma)
{
    mv_rng r;
    mv_rng_seed(&r, 13);
    double Jt[M * D], a[D], ds[M];
    random_matrix(&r, Jt, M * D, 300.0);
    broyden b;
    broyden_params p = broyden_params_default();
    p.history_len = history_len;
    p.reg_rel = reg_rel;
    assert_int_equal(broyden_init(&b, &p, M, D), MV_OK);
    double sum = 0.0;
    for (int t = 0; t < 1000; t++) {
        plant_step(&r, Jt, sigma, a, ds);
        assert_int_equal(broyden_update(&b, a, ds), MV_OK);
        if (t >= 100)
            sum += rel_err(b.J, Jt, M * D);
    }
    return sum / 900;
}

static void test_that_the_batched_update_is_more_robust_to_noise_than_one_tuple(void **state)
{
    /* 1 px of tracking noise against ~20 px responses. */
    const double single = steady_error(1, 1e-9, 1.0);
    const double batched = steady_error(10, broyden_params_default().reg_rel, 1.0);
    print_message("mean |J - J_true| / |J_true|: single tuple %.4f, batched T=10 %.4f\n", single,
                  batched);
    assert_true(batched < 0.9 * single); /* measured 0.82 with seed 13 */
}

static void test_that_one_outlier_cannot_ruin_the_batched_estimate(void **state)
{
    /* Both estimators converge on clean data, then see one response off by
     * 200 px (a tracking glitch): the single-tuple rule fits it fully. */
    double after[2];
    for (int v = 0; v < 2; v++) {
        mv_rng r;
        mv_rng_seed(&r, 14);
        double Jt[M * D], a[D], ds[M];
        random_matrix(&r, Jt, M * D, 300.0);
        broyden b;
        broyden_params p = broyden_params_default();
        if (v == 0) {
            p.history_len = 1;
            p.reg_rel = 1e-9;
        }
        assert_int_equal(broyden_init(&b, &p, M, D), MV_OK);
        for (int t = 0; t < 200; t++) {
            plant_step(&r, Jt, 0.0, a, ds);
            if (t == 199)
                ds[0] += 200.0;
            assert_int_equal(broyden_update(&b, a, ds), MV_OK);
        }
        after[v] = rel_err(b.J, Jt, M * D);
    }
    print_message("error after one outlier: single %.4f, batched %.4f\n", after[0], after[1]);
    assert_true(after[1] < 0.35 * after[0]);
}

static void test_that_unexcited_directions_keep_the_previous_jacobian(void **state)
{
    /* Actions only along e_0 (as when servoing in a straight line) must not
     * change columns 1..d-1: the minimum-change property of Broyden. */
    mv_rng r;
    mv_rng_seed(&r, 15);
    double J0[M * D], Jt[M * D], a[D] = {0}, ds[M];
    random_matrix(&r, J0, M * D, 100.0);
    random_matrix(&r, Jt, M * D, 100.0);
    broyden b;
    broyden_params p = broyden_params_default();
    assert_int_equal(broyden_init(&b, &p, M, D), MV_OK);
    assert_int_equal(broyden_set_jacobian(&b, J0), MV_OK);
    for (int t = 0; t < 30; t++) {
        a[0] = 0.02 * (1 + t % 3);
        apply(Jt, a, ds, M, D);
        assert_int_equal(broyden_update(&b, a, ds), MV_OK);
    }
    for (int i = 0; i < M; i++) {
        assert_near(b.J[i * D], Jt[i * D], 1e-6 * fabs(Jt[i * D]) + 1e-9);
        for (int j = 1; j < D; j++)
            assert_near(b.J[i * D + j], J0[i * D + j], 1e-9);
    }
}

static void test_that_zero_actions_are_ignored(void **state)
{
    broyden b;
    broyden_params p = broyden_params_default();
    assert_int_equal(broyden_init(&b, &p, 2, 3), MV_OK);
    const double a[3] = {0, 0, 0}, ds[2] = {5, 5};
    assert_int_equal(broyden_update(&b, a, ds), MV_OK);
    assert_int_equal(b.count, 0);
    for (int k = 0; k < 6; k++)
        assert_true(b.J[k] == 0.0);
}

static void test_that_the_window_holds_the_last_t_tuples(void **state)
{
    broyden b;
    broyden_params p = broyden_params_default();
    p.history_len = 4;
    assert_int_equal(broyden_init(&b, &p, 2, 2), MV_OK);
    for (int t = 0; t < 7; t++) {
        const double a[2] = {t + 1.0, 0}, ds[2] = {0, 0};
        assert_int_equal(broyden_push(&b, a, ds), MV_OK);
    }
    assert_int_equal(b.count, 4);
    double seen = 0;
    for (int k = 0; k < 4; k++)
        seen += b.a[k][0];
    assert_near(seen, 4 + 5 + 6 + 7, 0); /* tuples 4..7 */
    broyden_clear_history(&b);
    assert_int_equal(b.count, 0);
}

static void test_that_bad_arguments_are_refused_and_logged(void **state)
{
    broyden b;
    broyden_params p = broyden_params_default();
    unsigned long errs = mv_log_error_count();
    assert_int_equal(broyden_init(&b, &p, BROYDEN_MAX_M + 1, 3), MV_ERR_ARG);
    assert_int_equal(broyden_init(&b, &p, 3, MV_MAX_DOF + 1), MV_ERR_ARG);
    p.history_len = BROYDEN_MAX_HISTORY + 1;
    assert_int_equal(broyden_init(&b, &p, 3, 3), MV_ERR_ARG);
    p = broyden_params_default();
    p.reg_rel = 0.0;
    assert_int_equal(broyden_init(&b, &p, 3, 3), MV_ERR_ARG);
    p = broyden_params_default();
    assert_int_equal(broyden_init(&b, &p, 3, 3), MV_OK);
    const double a[3] = {1, NAN, 0}, ds[3] = {0};
    assert_int_equal(broyden_update(&b, a, ds), MV_ERR_ARG);
    assert_int_equal(broyden_set_column(&b, 3, ds, 0.1), MV_ERR_ARG);
    assert_int_equal(mv_log_error_count(), errs + 6);
}

static void test_that_updates_never_allocate(void **state)
{
    mv_rng r;
    mv_rng_seed(&r, 16);
    double Jt[M * D], a[D], ds[M];
    random_matrix(&r, Jt, M * D, 300.0);
    broyden b;
    broyden_params p = broyden_params_default();
    assert_int_equal(broyden_init(&b, &p, M, D), MV_OK);
    unsigned long before = alloc_count();
    for (int t = 0; t < 1000; t++) {
        plant_step(&r, Jt, 1.0, a, ds);
        assert_int_equal(broyden_update(&b, a, ds), MV_OK);
    }
    assert_int_equal(alloc_count(), before);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_that_j_converges_to_the_true_jacobian_from_random_actions),
        cmocka_unit_test(test_that_one_tuple_without_regularisation_is_the_papers_rule),
        cmocka_unit_test(test_that_the_batched_update_is_more_robust_to_noise_than_one_tuple),
        cmocka_unit_test(test_that_one_outlier_cannot_ruin_the_batched_estimate),
        cmocka_unit_test(test_that_unexcited_directions_keep_the_previous_jacobian),
        cmocka_unit_test(test_that_zero_actions_are_ignored),
        cmocka_unit_test(test_that_the_window_holds_the_last_t_tuples),
        cmocka_unit_test(test_that_bad_arguments_are_refused_and_logged),
        cmocka_unit_test(test_that_updates_never_allocate),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
