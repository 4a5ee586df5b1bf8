/* Reaching as the evaluation runs it (eval/eval_reach.h): MAVRIC on a short
 * simulated run, and Oracle VS within a centimetre. */
#include "mv_test.h"

#include <math.h>

#include "eval/eval_oracle.h"
#include "eval/eval_reach.h"
#include "rig_fixture.h"

static void test_that_mavric_reaches_a_goal_on_a_short_run(void **state)
{
    mv_rig rig;
    assert_int_equal(fixture_open_rig(&rig, "scenarios/default.ini"), 0);
    ctl_task_params tp;
    rig_task_params(&rig, &tp);
    tp.explore.steps = 30;
    ctl_task *t = NULL;
    assert_int_equal(ctl_task_create(&tp, &rig.cell, &t), MV_OK);
    eval_reach_options ro = {.goals = 1, .radius_m = 0.08};
    eval_reach_result r;
    assert_int_equal(eval_reach(t, &rig.cell, &rig.world, &ro, &r), MV_OK);
    assert_int_equal(r.n, 1);
    assert_int_equal(t->recognitions, 1);
    assert_int_equal(r.res[0].end, CTL_END_CONVERGED);
    assert_true(r.res[0].err_px <= 5.0);
    assert_true(r.res[0].steps >= rig.cell.dof); /* the probes, then moves */
    assert_true(isfinite(r.error_cm[0]));
    assert_true(fixture_robot_stopped(&rig));
    ctl_task_destroy(t);
    rig_close(&rig);
}

static void test_that_oracle_reaches_within_a_centimetre(void **state)
{
    mv_rig rig;
    assert_int_equal(fixture_open_rig(&rig, "scenarios/pencil.ini"), 0);
    ctl_task_params tp;
    rig_task_params(&rig, &tp);
    tp.source = eval_oracle_measure;
    tp.source_ctx = &rig.world;
    ctl_task *t = NULL;
    assert_int_equal(ctl_task_create(&tp, &rig.cell, &t), MV_OK);
    eval_reach_options ro = {.goals = 3, .radius_m = 0.15};
    eval_reach_result r;
    assert_int_equal(eval_reach(t, &rig.cell, &rig.world, &ro, &r), MV_OK);
    assert_true(r.etr == 1.0);
    assert_true(r.median_error_cm < 1.0);
    ctl_task_destroy(t);
    rig_close(&rig);
}

/* Between goals on the real cell (position servos): the arm driven back by
 * the actions the controller sent, integrated and reversed, ends within the
 * servos' deadband and backlash of its start, and the live points come back
 * tracked through the return, not copied from frame 0. */
static void test_that_the_return_brings_the_arm_back_within_deadband_and_backlash(void **state)
{
    mv_rig rig;
    assert_int_equal(fixture_open_rig(&rig, "scenarios/real/no-tool.ini"), 0);
    const sim_params *sp = sim_get_params(rig.world.sim);
    assert_int_equal(sp->arm.servo_model, SIM_SERVO_POSITION);
    ctl_task_params tp;
    rig_task_params(&rig, &tp);
    tp.explore.steps = 30;
    tp.recog.tip_extend = 0;
    ctl_task *t = NULL;
    assert_int_equal(ctl_task_create(&tp, &rig.cell, &t), MV_OK);
    ctl_cell_mark_start(&rig.cell);
    assert_int_equal(ctl_task_begin(t, &rig.cell), MV_OK);
    double q[SIM_ARM_JOINTS], away = 0;
    sim_get_joints(rig.world.sim, 0, q);
    for (int j = 0; j < rig.cell.dof; j++)
        away = fmax(away, fabs(q[j] - sp->arm.joints[j]));
    assert_true(away > 0.02); /* exploration left the start */
    int steps = 0;
    const long grabs = rig.cell.grabs;
    assert_int_equal(ctl_task_return(t, &rig.cell, &steps), MV_OK);
    assert_true(steps >= 1);
    assert_true(rig.cell.grabs - grabs == steps); /* one frame per return step, each tracked */
    for (int j = 0; j < rig.cell.dof; j++)
        assert_true(fabs(rig.cell.sent_rad[j]) < 1e-9);
    /* A physics step of settling is left after the last action: allow the
     * play (deadband + backlash, 0.62 deg) and a degree for gravity's sag
     * and the last step's residual motion. */
    const double tol = (sp->arm.deadband_deg + sp->arm.backlash_deg + 1.0) * M_PI / 180.0;
    sim_get_joints(rig.world.sim, 0, q);
    print_message("back at the start: joints off by");
    for (int j = 0; j < rig.cell.dof; j++) {
        print_message(" %.3f", (q[j] - sp->arm.joints[j]) * 180.0 / M_PI);
        assert_true(fabs(q[j] - sp->arm.joints[j]) < tol);
    }
    print_message(" deg (tolerance %.2f)\n", tol * 180.0 / M_PI);
    int n;
    double S[3];
    ctl_servo_last(t->sr, S, &n);
    assert_true(n >= tp.servo.min_points);
    assert_int_equal(t->recognitions, 1);
    /* Back at the start pose, the points tracked through exploration and
     * the return are where recognition saw them on frame 0 (S* is the mean
     * of those still tracked: tip_extend 0). The live points' rigid-motion
     * check may have dropped some: their frame-0 places are left out of the
     * mean too. */
    double u0 = 0, v0 = 0;
    int alive = 0;
    for (int i = 0; i < t->n_top; i++)
        if (ctl_servo_point_alive(t->sr, i)) {
            u0 += t->u0[i];
            v0 += t->v0[i];
            alive++;
        }
    assert_int_equal(alive, n);
    u0 /= alive;
    v0 /= alive;
    const double back_px = hypot(S[0] - u0, S[1] - v0);
    /* How far S* may be from there follows from how far the joints may be
     * from the start (tol above) and how far S* moves in the image when a
     * joint moves, measured here at the start pose: each joint in turn is
     * moved by about tol and back, and k_j = |dS*| / |dq_j| in px per rad
     * (from the joint the simulator reports, since the servos' play makes
     * the motion differ from the command). To first order a pose with every
     * |q_j - q0_j| < tol puts S* within sum_j k_j tol of its frame-0 place.
     * A fixed 3 px was tighter than that: measured 1.50 px on x86-64 and
     * 3.68 px on arm64 under qemu (bound 17.14 and 17.50 px), the joints
     * back at the same place on both to 0.001 deg; what differs is where
     * the tracked points ended, through frames that differ between the
     * CPUs' renderers (issue 17, README). */
    const double step_s = ctl_servo_get_params(t->sr)->step_s;
    double bound_px = 0, vel[MV_MAX_DOF] = {0};
    for (int j = 0; j < rig.cell.dof; j++) {
        double q_at[SIM_ARM_JOINTS], q_moved[SIM_ARM_JOINTS], S_at[3], S_moved[3];
        sim_get_joints(rig.world.sim, 0, q_at);
        ctl_servo_last(t->sr, S_at, NULL);
        for (int sign = 1; sign >= -1; sign -= 2) { /* out by tol, then back */
            vel[j] = sign * tol / step_s;
            assert_int_equal(ctl_act(&rig.cell, 0, vel, step_s), MV_OK);
            assert_int_equal(ctl_grab(&rig.cell), MV_OK);
            assert_int_equal(ctl_servo_measure(t->sr, &rig.cell, sign > 0 ? S_moved : NULL, NULL), MV_OK);
            if (sign > 0)
                sim_get_joints(rig.world.sim, 0, q_moved);
        }
        vel[j] = 0;
        const double dq = fabs(q_moved[j] - q_at[j]);
        assert_true(dq > 0.25 * tol); /* the probe moved the joint past its play */
        bound_px += hypot(S_moved[0] - S_at[0], S_moved[1] - S_at[1]) / dq * tol;
    }
    print_message("back at the start: S* %.2f px from the frame-0 mean of %d points; the joints' tolerance "
                  "allows %.2f px\n", back_px, alive, bound_px);
    assert_true(back_px < bound_px);
    /* Sequence: the next goal keeps the live points; no recognition. */
    assert_int_equal(ctl_task_carry_on(t, &rig.cell), MV_OK);
    assert_int_equal(t->recognitions, 1);
    ctl_task_destroy(t);
    rig_close(&rig);
}

static void test_that_the_between_protocols_parse(void **state)
{
    assert_int_equal(ctl_between_parse("reset"), CTL_BETWEEN_RESET);
    assert_int_equal(ctl_between_parse("return"), CTL_BETWEEN_RETURN);
    assert_int_equal(ctl_between_parse("sequence"), CTL_BETWEEN_SEQUENCE);
    assert_int_equal(ctl_between_parse("rest"), -1);
    assert_int_equal(ctl_between_parse(NULL), -1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_that_mavric_reaches_a_goal_on_a_short_run),
        cmocka_unit_test(test_that_oracle_reaches_within_a_centimetre),
        cmocka_unit_test(test_that_the_return_brings_the_arm_back_within_deadband_and_backlash),
        cmocka_unit_test(test_that_the_between_protocols_parse),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
