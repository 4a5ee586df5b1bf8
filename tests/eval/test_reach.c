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
    /* S* is compared with the seeded points' frame-0 places below: no
     * re-acquired points (which have none) in it. */
    assert_int_equal(tp.servo.live.reacquire, 1); /* on by default for a cell that cannot be reset */
    tp.servo.live.reacquire = 0;
    /* ... and the points tracked back, not searched again from frame 0 at
     * the start pose (ctl_task_return's return_search, whose kept points are
     * numbered afresh). */
    tp.return_search = 0;
    ctl_task *t = NULL;
    assert_int_equal(ctl_task_create(&tp, &rig.cell, &t), MV_OK);
    ctl_cell_mark_start(&rig.cell);
    sim_point ee0, ee1;
    assert_int_equal(ctl_grab(&rig.cell), MV_OK); /* the camera's pose for the projection */
    assert_int_equal(eval_world_ee(&rig.world, &ee0), MV_OK);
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
    for (int j = 0; j < rig.cell.dof; j++)
        assert_true(fabs(q[j] - sp->arm.joints[j]) < tol);
    int n;
    double S[3];
    ctl_servo_last(t->sr, S, &n);
    assert_true(n >= tp.servo.min_points);
    assert_int_equal(t->recognitions, 1);
    /* Back at the start pose, the points tracked through exploration and
     * the return are where recognition saw them on frame 0 (S* is the mean
     * of those still tracked: tip_extend 0), moved as the servos' play left
     * the arm: by what the true end-effector moved in the image since then
     * (the joints may be off by the tolerance above, which alone is several
     * px at the gripper). The live points' rigid-motion check may have
     * dropped some: their frame-0 places are left out of the mean too.
     * Against the frame-0 mean alone a fixed 3 px failed on arm64 (3.68 px
     * there, 1.50 on x86-64) although the joints came back to the same
     * place on both CPUs: the servos' play, not the tracker, had moved the
     * gripper, so the end-effector's own motion is taken out first. */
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
    assert_int_equal(eval_world_ee(&rig.world, &ee1), MV_OK);
    const double du = S[0] - u0 - (ee1.u - ee0.u), dv = S[1] - v0 - (ee1.v - ee0.v);
    print_message("back at the start: S* %.2f px from the frame-0 mean of %d points, the end-effector %.2f px from "
                  "its start; S* off its motion by %.2f px\n", hypot(S[0] - u0, S[1] - v0), alive,
                  hypot(ee1.u - ee0.u, ee1.v - ee0.v), hypot(du, dv));
    assert_true(hypot(du, dv) < 3.0);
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
