/* Noticing a tool change (control/ctl_change.h, scenario [robot]
 * tool_change_at_step): the monitor's three signs on made-up steps, and on
 * the simulated cell a marker swapped for a pencil mid-goal is noticed
 * within ten steps, self-recognition runs again once, and the goal is
 * reached with the new tool. */
#include "mv_test.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "control/ctl_task.h"
#include "rig_fixture.h"

static void test_that_a_collapse_of_responsiveness_is_seen_and_normal_moves_are_not(void **state)
{
    ctl_change_params p = ctl_change_params_default();
    ctl_change c;
    ctl_change_init(&c, &p);
    ctl_change_set_scale(&c, 8.0); /* px per motion scale */
    const double off[2] = {40, 30};
    /* the points follow the predictions within 30% for 50 moves: nothing */
    for (int i = 0; i < 50; i++)
        assert_int_equal(ctl_change_step(&c, 10.0, 10.0 * (0.7 + 0.6 * (i % 2)), 1, off), CTL_CHANGE_NONE);
    /* converging: tiny predictions, tiny motions, any ratio: nothing */
    for (int i = 0; i < 10; i++)
        assert_int_equal(ctl_change_step(&c, 0.5, 0.0, 1, off), CTL_CHANGE_NONE);
    /* the points stop responding: seen once the window holds enough */
    int seen = 0, steps = 0;
    while (!seen && steps < 10) {
        seen = ctl_change_step(&c, 10.0, 0.3, 1, off) == CTL_CHANGE_COLLAPSE;
        steps++;
    }
    assert_true(seen);
    assert_true(steps <= p.window);
}

/* A Jacobian that learnt an S* leap as motion over-predicts for a while (tool-change tuning seed 2: 8.5-9.6 px
 * predicted a move, 1.0-3.9 px seen, 4.8-6.1 px per motion scale): the points still move, so no collapse; a set
 * left on the static scene moves by the tracker's noise and is one. */
static void test_that_an_over_predicting_jacobian_is_no_collapse_and_still_points_are(void **state)
{
    ctl_change_params p = ctl_change_params_default();
    ctl_change c;
    ctl_change_init(&c, &p);
    ctl_change_set_scale(&c, 6.0);
    const double off[2] = {20, 30};
    for (int i = 0; i < 20; i++)
        assert_int_equal(ctl_change_step(&c, 9.0, 2.0, 1, off), CTL_CHANGE_NONE);
    int seen = 0;
    for (int i = 0; i < p.window && !seen; i++)
        seen = ctl_change_step(&c, 9.0, 0.2, 1, off) == CTL_CHANGE_COLLAPSE;
    assert_true(seen);
    /* the ratio alone (collapse_abs 0) calls the first one a collapse */
    p.collapse_abs = 0;
    ctl_change_init(&c, &p);
    ctl_change_set_scale(&c, 6.0);
    seen = 0;
    for (int i = 0; i < 20 && !seen; i++)
        seen = ctl_change_step(&c, 9.0, 2.0, 1, off) == CTL_CHANGE_COLLAPSE;
    assert_true(seen);
}

/* The collapse confirmed by probes (params.confirm, ctl_servo): the real
 * cell's tuning seed 3 of the tool change, goal 6 (motion scale 4.47 px;
 * the moves below are its MV_CHANGE_RECORD lines): after S* came back 26 px
 * onto the tip in one frame, the Jacobian predicted 5.3-8.6 px a move near
 * the goal where S* moved 0.5-2.9 px, and the monitor called it a collapse.
 * Probing the 5 joints again, S* moved 41.6 px in all: the points follow
 * the arm, no change. Points left on the
 * table move by the tracker's noise and confirm it. After the unlatch the
 * monitor judges again: a leap among the probes is reported, and the
 * window the collapse was judged on is forgotten. */
static void test_that_a_collapse_the_probes_refute_is_no_change_and_a_still_set_is(void **state)
{
    ctl_change_params p = ctl_change_params_default();
    assert_int_equal(p.confirm, 1);
    ctl_change c;
    ctl_change_init(&c, &p);
    ctl_change_set_scale(&c, 4.47);
    const double off[2] = {89.6, 53.9};
    const double pred[] = {7.66, 8.65, 7.35, 6.66, 6.17, 5.51, 5.37, 5.29, 5.3, 5.3};
    const double obs[] = {2.52, 2.94, 1.57, 2.63, 1.32, 0.50, 0.57, 1.01, 1.0, 1.0};
    int why = CTL_CHANGE_NONE, k = 0;
    for (; k < 10 && why == CTL_CHANGE_NONE; k++)
        why = ctl_change_step(&c, pred[k], obs[k], 1, off);
    assert_int_equal(why, CTL_CHANGE_COLLAPSE);
    /* latched: nothing more, a leap neither */
    assert_int_equal(ctl_change_frame(&c, 100.0), CTL_CHANGE_NONE);
    ctl_change_unlatch(&c);
    /* the probes: 41.6 px over 5 (bound 0.25 x 5 x 4.47 = 5.6 px) refute it,
     * a set that moved 2.5 px confirms it */
    assert_false(ctl_change_collapse_confirmed(&c, 41.6, 5));
    assert_true(ctl_change_collapse_confirmed(&c, 2.5, 5));
    assert_false(ctl_change_collapse_confirmed(&c, 0.25 * 5 * 4.47 + 0.01, 5));
    assert_true(ctl_change_collapse_confirmed(&c, 0.25 * 5 * 4.47 - 0.01, 5));
    assert_true(ctl_change_collapse_confirmed(&c, 100.0, 0)); /* no probes: nothing refutes it */
    /* unlatched: the same window is forgotten (one more over-predicted move
     * is no collapse), and a leap is seen */
    assert_true(k < 10);
    assert_int_equal(ctl_change_step(&c, pred[k], obs[k], 1, off), CTL_CHANGE_NONE);
    assert_int_equal(ctl_change_frame(&c, 100.0), CTL_CHANGE_LEAP);
}

static void test_that_a_tip_offset_that_jumps_and_stays_is_seen_and_a_turning_one_is_not(void **state)
{
    ctl_change_params p = ctl_change_params_default();
    ctl_change c;
    ctl_change_init(&c, &p);
    ctl_change_set_scale(&c, 8.0);
    /* a part turning 2 degrees a step: the offset swings, no jump */
    for (int i = 0; i < 60; i++) {
        const double a = 0.035 * i, off[2] = {60 * cos(a), 60 * sin(a)};
        assert_int_equal(ctl_change_step(&c, 10, 10, 1, off), CTL_CHANGE_NONE);
    }
    /* a one-frame glitch that does not stay: nothing */
    ctl_change_reset(&c);
    const double base[2] = {60, 0}, glitch[2] = {100, 0}, longer[2] = {90, 10};
    for (int i = 0; i < 6; i++)
        assert_int_equal(ctl_change_step(&c, 10, 10, 1, base), CTL_CHANGE_NONE);
    assert_int_equal(ctl_change_step(&c, 10, 10, 1, glitch), CTL_CHANGE_NONE);
    for (int i = 0; i < 6; i++)
        assert_int_equal(ctl_change_step(&c, 10, 10, 1, base), CTL_CHANGE_NONE);
    /* a longer tool: seen after `stay` steps */
    int k = 0, why = CTL_CHANGE_NONE;
    while (why == CTL_CHANGE_NONE && k < 10) {
        why = ctl_change_step(&c, 10, 10, 1, longer);
        k++;
    }
    assert_int_equal(why, CTL_CHANGE_TIP_JUMP);
    assert_int_equal(k, p.stay);
}

/* The slide sign (ctl_change_frame_motion): the same jump of the offset
 * from 40 to 65 px along it, once with the points' S* moving as the
 * Jacobian predicts (a longer tool: the walked tip left the arm's motion),
 * once with the points falling 25 px back along the tool on the frame of
 * the jump while the arm moves 10 px a frame across, the walked tip moving
 * as predicted (the points slid: no change). Not known motion judges on
 * the offset alone, as before. */
static void run_offset_jump(ctl_change *c, int slide, int known, int *why_out, int *k_out)
{
    const double arm[2] = {10.0, 0.0}, base[2] = {0.0, 40.0}, longer[2] = {0.0, 65.0};
    ctl_change_reset(c);
    for (int i = 0; i < 8; i++) {
        assert_int_equal(ctl_change_frame_motion(c, 10.0, 10.0, arm, arm), CTL_CHANGE_NONE);
        assert_int_equal(ctl_change_step(c, 10, 10, 1, base), CTL_CHANGE_NONE);
    }
    int k = 0, why = CTL_CHANGE_NONE;
    while (why == CTL_CHANGE_NONE && k < 10) {
        /* sliding: on the first frame the points' S* falls 25 px back along
         * the offset (the walk from them still ends on the tip), then moves
         * with the arm again */
        const double pts[2] = {arm[0], slide && k == 0 ? arm[1] - 25.0 : arm[1]};
        ctl_change_frame_motion(c, 10.0, 10.0, known ? pts : NULL, known ? arm : NULL);
        why = ctl_change_step(c, 10, 10, 1, longer);
        k++;
    }
    *why_out = why;
    *k_out = k;
}

static void test_that_a_tip_jump_of_points_sliding_along_the_tool_is_no_change(void **state)
{
    ctl_change_params p = ctl_change_params_default();
    assert_int_equal(p.slide, 1);
    ctl_change c;
    ctl_change_init(&c, &p);
    ctl_change_set_scale(&c, 8.0);
    int why, k;
    run_offset_jump(&c, 0, 1, &why, &k); /* a longer tool, the points with the arm */
    assert_int_equal(why, CTL_CHANGE_TIP_JUMP);
    assert_int_equal(k, p.stay);
    run_offset_jump(&c, 1, 1, &why, &k); /* the points slid: never */
    assert_int_equal(why, CTL_CHANGE_NONE);
    run_offset_jump(&c, 1, 0, &why, &k); /* the same without the motion: the offset alone */
    assert_int_equal(why, CTL_CHANGE_TIP_JUMP);
    p.slide = 0; /* the sign off: the slide is a jump */
    ctl_change_init(&c, &p);
    ctl_change_set_scale(&c, 8.0);
    run_offset_jump(&c, 1, 1, &why, &k);
    assert_int_equal(why, CTL_CHANGE_TIP_JUMP);
}

static void test_that_one_change_is_reported_once_and_a_glitch_coming_back_is_not_a_change(void **state)
{
    ctl_change_params p = ctl_change_params_default();
    p.holdoff = 6; /* off by default */
    ctl_change c;
    ctl_change_init(&c, &p);
    ctl_change_set_scale(&c, 8.0);
    const double base[2] = {60, 0}, glitch[2] = {30, 0}, longer[2] = {90, 10};
    /* a walk that slips to half the tool for stay - 1 steps and comes back:
     * before the hysteresis the return itself looked like a jump that stays */
    for (int i = 0; i < 8; i++)
        assert_int_equal(ctl_change_step(&c, 10, 10, 1, base), CTL_CHANGE_NONE);
    for (int i = 0; i < p.stay - 1; i++)
        assert_int_equal(ctl_change_step(&c, 10, 10, 1, glitch), CTL_CHANGE_NONE);
    for (int i = 0; i < 8; i++)
        assert_int_equal(ctl_change_step(&c, 10, 10, 1, base), CTL_CHANGE_NONE);
    /* a real change: reported once, then held until the next reset */
    int reports = 0;
    for (int i = 0; i < 20; i++)
        reports += ctl_change_step(&c, 10, 10, 1, longer) != CTL_CHANGE_NONE;
    for (int i = 0; i < 20; i++)
        reports += ctl_change_step(&c, 10, 0.1, 1, longer) != CTL_CHANGE_NONE; /* and a collapse after it */
    assert_int_equal(reports, 1);
    /* after a reset (the new recognition's seed) the first holdoff moves
     * are not judged, even a collapse */
    ctl_change_reset(&c);
    for (int i = 0; i < p.holdoff; i++)
        assert_int_equal(ctl_change_step(&c, 10, 0.1, 1, longer), CTL_CHANGE_NONE);
    assert_int_equal(ctl_change_step(&c, 10, 0.1, 1, longer), CTL_CHANGE_COLLAPSE);
}

static void test_that_a_leap_of_s_star_is_seen_in_motion_scales_and_ordinary_frames_are_not(void **state)
{
    ctl_change_params p = ctl_change_params_default();
    ctl_change c;
    ctl_change_init(&c, &p);
    /* a scene whose exploration moved its particles 6 px a step: frames up
     * to the largest ordinary one measured (5.7 scales) are no leap */
    ctl_change_set_scale(&c, 6.0);
    for (int i = 0; i < 40; i++)
        assert_int_equal(ctl_change_frame(&c, 6.0 * 5.7 * (i % 5) / 4.0), CTL_CHANGE_NONE);
    assert_int_equal(ctl_change_frame(&c, 6.0 * (p.leap + 0.5)), CTL_CHANGE_LEAP);
    /* latched until the next reset */
    assert_int_equal(ctl_change_frame(&c, 500), CTL_CHANGE_NONE);
    ctl_change_reset(&c);
    /* the same image motion in a scene seen from twice as far (half the
     * scale) is twice as many scales: a leap there, none here */
    ctl_change_set_scale(&c, 12.0);
    assert_int_equal(ctl_change_frame(&c, 6.0 * (p.leap + 0.5)), CTL_CHANGE_NONE);
    ctl_change_set_scale(&c, 3.0);
    assert_int_equal(ctl_change_frame(&c, 6.0 * (p.leap - 0.5)), CTL_CHANGE_LEAP);
    /* a bad scale is ignored */
    ctl_change_reset(&c);
    ctl_change_set_scale(&c, NAN);
    ctl_change_set_scale(&c, -1.0);
    assert_int_equal(ctl_change_frame(&c, 3.0 * (p.leap - 0.5)), CTL_CHANGE_NONE);
    assert_int_equal(ctl_change_frame(&c, 3.0 * (p.leap + 0.5)), CTL_CHANGE_LEAP);
}

/* The unexplained leap (ctl_change_frame_motion, leap_unexplained): the
 * real cell's swap on tuning seed 4 moved the live points' S* (-37.7,
 * -23.5) px on a probe whose J A was (6.3, 6.9), 6.4 scales at 7.0 px, S*
 * 44.5 px: under the leap's 7 scales, a change all the same. A frame
 * whose points moved as far but as predicted, or as unpredicted but less
 * far, is none; without the vectors (the record's old runs) the leap alone
 * judges, as before. */
static void test_that_points_carried_away_from_the_prediction_are_a_change_and_predicted_motion_is_not(void **state)
{
    ctl_change_params p = ctl_change_params_default();
    ctl_change c;
    ctl_change_init(&c, &p);
    ctl_change_set_scale(&c, 7.0);
    const double swap[2] = {-37.7, -23.5}, pred[2] = {6.3, 6.9};
    /* predicted: the points moved 44.5 px where J A said they would */
    assert_int_equal(ctl_change_frame_motion(&c, 44.5, 44.5, swap, swap), CTL_CHANGE_NONE);
    /* unpredicted but short: 3 scales away from J A, 3 scales moved */
    const double short_move[2] = {-21.0, 0.0}, none[2] = {0.0, 0.0};
    assert_int_equal(ctl_change_frame_motion(&c, 21.0, 21.0, short_move, none), CTL_CHANGE_NONE);
    /* a Jacobian that over-predicts, the points still: no leap of theirs */
    const double big[2] = {-40.0, -30.0};
    assert_int_equal(ctl_change_frame_motion(&c, 1.0, 1.0, none, big), CTL_CHANGE_NONE);
    /* a Jacobian that under-predicts: 18 px predicted, 47 px moved the
     * same way, the miss 29 px (4.1 scales) is under twice the prediction */
    const double ahead[2] = {0.0, 47.0}, asked[2] = {0.0, 18.0};
    assert_int_equal(ctl_change_frame_motion(&c, 47.0, 47.0, ahead, asked), CTL_CHANGE_NONE);
    p.unexplained_rel = 1.0; /* the ratio lower: the same frame is a change */
    ctl_change_init(&c, &p);
    ctl_change_set_scale(&c, 7.0);
    assert_int_equal(ctl_change_frame_motion(&c, 47.0, 47.0, ahead, asked), CTL_CHANGE_LEAP);
    p = ctl_change_params_default();
    ctl_change_init(&c, &p);
    ctl_change_set_scale(&c, 7.0);
    /* the motion not known: the leap's bound alone (7 scales, 49 px) */
    assert_int_equal(ctl_change_frame_motion(&c, 44.5, 44.5, NULL, NULL), CTL_CHANGE_NONE);
    assert_int_equal(ctl_change_frame_motion(&c, 44.5, 44.5, swap, NULL), CTL_CHANGE_NONE);
    /* the swap's frame: a change, then latched */
    assert_int_equal(ctl_change_frame_motion(&c, 44.5, 44.5, swap, pred), CTL_CHANGE_LEAP);
    assert_int_equal(ctl_change_frame_motion(&c, 44.5, 44.5, swap, pred), CTL_CHANGE_NONE);
    /* off: none */
    p.leap_unexplained = 0.0;
    ctl_change_init(&c, &p);
    ctl_change_set_scale(&c, 7.0);
    assert_int_equal(ctl_change_frame_motion(&c, 44.5, 44.5, swap, pred), CTL_CHANGE_NONE);
}

static void test_that_a_leap_of_s_star_alone_is_the_tip_and_a_leap_of_the_points_is_a_change(void **state)
{
    ctl_change_params p = ctl_change_params_default();
    ctl_change c;
    ctl_change_init(&c, &p);
    ctl_change_set_scale(&c, 6.0);
    /* S* leaps 50 px (8.3 scales) while the points' own mean moved 8 px, as the arm
     * moves them: the tip's offset leapt (the gate giving way to the walks,
     * tuning seeds 2, 7 and 10): no change, not latched */
    assert_int_equal(ctl_change_frame_points(&c, 50.0, 8.0), CTL_CHANGE_NONE);
    assert_int_equal(ctl_change_frame_points(&c, 6.0 * (p.leap + 0.5), 6.0 * (p.leap - 0.5)), CTL_CHANGE_NONE);
    /* the points' mean not known (their set changed on the frame): judged
     * on S* alone, as ctl_change_frame */
    assert_int_equal(ctl_change_frame_points(&c, 50.0, NAN), CTL_CHANGE_LEAP);
    ctl_change_reset(&c);
    /* the points leapt with S*: a change */
    assert_int_equal(ctl_change_frame_points(&c, 50.0, 6.0 * (p.leap + 0.5)), CTL_CHANGE_LEAP);
    ctl_change_reset(&c);
    /* an ordinary frame is none, whatever the points did */
    assert_int_equal(ctl_change_frame_points(&c, 20.0, 60.0), CTL_CHANGE_NONE);
}

static void test_that_a_reseed_whose_tip_lies_elsewhere_is_not_the_same_end_effector(void **state)
{
    ctl_change_params p = ctl_change_params_default();
    ctl_change c;
    ctl_change_init(&c, &p);
    ctl_change_set_scale(&c, 6.0);
    const double then[3] = {283.3, 274.9, 681};
    /* the bound: the tip jump's, max(1 scale, 0.4 of the offset's length) */
    assert_near(ctl_change_tip_bound(&c, 10.0), 6.0, 1e-9);
    assert_near(ctl_change_tip_bound(&c, 30.0), 12.0, 1e-9);
    /* found again about where it was: the same */
    const double near[3] = {286.0, 279.0, 690};
    assert_true(ctl_change_same_tip(&c, then, near, 20.0, 20.0));
    /* 10 px off with a 20 px offset (bound 8): another tip */
    const double off10[3] = {289.7, 282.7, 682};
    assert_false(ctl_change_same_tip(&c, then, off10, 20.0, 20.0));
    assert_true(ctl_change_same_tip(&c, then, off10, 30.0, 20.0));
    /* in place in the image but 28 mm nearer, beyond the 20 mm gate */
    const double nearer[3] = {283.3, 274.9, 653};
    assert_false(ctl_change_same_tip(&c, then, nearer, 30.0, 20.0));
    assert_true(ctl_change_same_tip(&c, then, nearer, 30.0, 0.0)); /* no gate: not compared */
    const double nodepth[3] = {283.3, 274.9, 0};
    assert_true(ctl_change_same_tip(&c, then, nodepth, 30.0, 20.0));
}

/* A recorded run (MV_CHANGE_RECORD, ctl_change.h): the monitor's inputs on
 * every servo action of `reach --between sequence --detect-tool-change` on
 * scenarios/tool-change.ini, tuning seed SEED (see the file's first lines),
 * the marker swapped for a pencil at robot action 170: "reset,SCALE" at a
 * seed (the motion scale, px), "frame,MOVED,..." after every action,
 * "PRED,OBS,TIP,OFF_U,OFF_V,..." after a control move's frame. Replayed
 * through a fresh monitor with the default parameters: the change is
 * reported exactly once, within the 10 actions from the first frame after
 * the swap (marked "# swap" in the file), and never before it. */
/* A recognition result with only what ctl_task_recog_implausible reads. */
static recog_result recog_at(const double mrcp0[2], const double mrcp[2], const double mean0[2], const double mean[2],
                             double motion_px)
{
    recog_result r;
    memset(&r, 0, sizeof r);
    for (int k = 0; k < 2; k++) {
        r.mrcp0[k] = mrcp0[k];
        r.mrcp[k] = mrcp[k];
        r.mean0[k] = mean0[k];
        r.mean[k] = mean[k];
    }
    r.motion_px = motion_px;
    return r;
}

/* The real cell's tuning runs (MV_REACH_TRACE, docs/results/any-point.md,
 * seventeenth session): seed 3's recognition on the swap's frame found a
 * tip 35 motion scales from where S* was the frame before and 24 from where
 * it leapt to (16.4 cm off the pencil's tip); the one run again from the
 * same pose found it 1.8 scales from there (0.27 cm). Seed 4's first and
 * last frames' walks ended 25 scales apart (22.8 cm off). Seed 5's, 11
 * actions after the swap, lay 5.5-5.9 scales from S* (which still had the
 * marker's offset) and was right (0.23 cm). */
static void test_that_a_recognised_tip_far_from_the_old_one_or_split_is_implausible_and_a_near_one_is_not(void **state)
{
    (void)state;
    const double leap = ctl_change_params_default().leap;
    double far, split;
    const double S3[2] = {276.6, 291.9}, S3_stop[2] = {235.7, 265.2};
    const recog_result r3a = recog_at((double[]){191.5, 175.1}, (double[]){191.0, 175.5}, (double[]){169.4, 220.8},
                                      (double[]){167.9, 219.5}, 4.13);
    assert_true(ctl_task_recog_implausible(&r3a, S3_stop, S3, leap, &far, &split));
    assert_true(far > 20 && split < 1);
    const recog_result r3b = recog_at((double[]){267.3, 299.1}, (double[]){265.9, 298.7}, (double[]){172.7, 217.1},
                                      (double[]){172.5, 218.5}, 6.52);
    assert_false(ctl_task_recog_implausible(&r3b, S3_stop, S3, leap, &far, &split));
    assert_true(far < 2);
    /* the two looks from the same pose found different tips */
    assert_false(ctl_task_recogs_agree(&r3a, &r3b, leap));
    assert_true(ctl_task_recogs_agree(&r3b, &r3b, leap));
    /* seed 4: the first frame's walk on the tip, the last frame's elsewhere */
    const double S4[2] = {295.5, 266.3}, S4_stop[2] = {258.1, 242.4};
    const recog_result r4 = recog_at((double[]){304.3, 281.8}, (double[]){148.7, 142.9}, (double[]){219.0, 204.0},
                                     (double[]){213.6, 202.7}, 8.13);
    assert_true(ctl_task_recog_implausible(&r4, S4_stop, S4, leap, &far, &split));
    assert_true(far < 3 && split > 20);
    /* seed 5: near enough */
    const double S5[2] = {189.3, 289.0}, S5_stop[2] = {189.9, 291.4};
    const recog_result r5 = recog_at((double[]){206.6, 319.9}, (double[]){205.4, 329.0}, (double[]){202.0, 312.5},
                                     (double[]){200.5, 320.3}, 6.03);
    assert_false(ctl_task_recog_implausible(&r5, S5_stop, S5, leap, &far, &split));
    /* near the old tip or near where it went: either will do */
    assert_false(ctl_task_recog_implausible(&r3b, S3, S3_stop, leap, NULL, NULL));
    /* no S* known: implausible */
    const double nan2[2] = {NAN, NAN};
    assert_true(ctl_task_recog_implausible(&r5, nan2, nan2, leap, NULL, NULL));
}

static void test_that_the_change_is_detected_once_on_a_recorded_run(void **state)
{
    FILE *f = fopen("tests/data/tool_change_recorded.csv", "r");
    assert_non_null(f);
    ctl_change_params p = ctl_change_params_default();
    ctl_change c;
    ctl_change_init(&c, &p);
    char line[256];
    int frame = 0, swap_at = -1, reports = 0, first_report = -1, moves = 0;
    while (fgets(line, sizeof line, f)) {
        if (!strncmp(line, "# swap", 6)) {
            swap_at = frame;
            continue;
        }
        if (line[0] == '#')
            continue;
        int why = CTL_CHANGE_NONE;
        double scale, moved;
        if (!strncmp(line, "reset", 5)) {
            assert_int_equal(sscanf(line, "reset,%lf", &scale), 1);
            ctl_change_set_scale(&c, scale);
            ctl_change_reset(&c);
            continue;
        }
        if (!strncmp(line, "frame", 5)) {
            assert_int_equal(sscanf(line, "frame,%lf", &moved), 1);
            why = ctl_change_frame(&c, moved);
            frame++;
        } else {
            double pred, obs, off[2];
            int tip, rec;
            assert_int_equal(sscanf(line, "%lf,%lf,%d,%lf,%lf,%d", &pred, &obs, &tip, &off[0], &off[1], &rec), 6);
            why = ctl_change_step(&c, pred, obs, tip, off);
            moves++;
        }
        if (why != CTL_CHANGE_NONE) {
            reports++;
            if (first_report < 0)
                first_report = frame - 1;
        }
    }
    fclose(f);
    print_message("recorded run: %d frames (%d control moves), the swap before frame %d, %d report(s), the first "
                  "at frame %d\n", frame, moves, swap_at, reports, first_report);
    assert_true(swap_at > 0);
    assert_int_equal(reports, 1);
    assert_true(first_report >= swap_at && first_report < swap_at + 10);
}

/* The marker scene with its tool swapped for a pencil at robot action
 * `at`, written next to the run's files. */
static const char *scenario_with_change(char *path, size_t n, int at)
{
    snprintf(path, n, "/tmp/mavric-test-toolchange-XXXXXX");
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    FILE *f = fdopen(fd, "w");
    assert_non_null(f);
    fprintf(f, "[scene]\nseed = 1\n\n[robot]\ntool = marker\ntool_change_at_step = %d\ntool_after = pencil\n", at);
    fclose(f);
    return path;
}

static void test_that_a_tool_change_mid_goal_is_noticed_and_the_goal_reached_with_the_new_tool(void **state)
{
    enum { EXPLORE = 40, AFTER = 8 }; /* the change: the 8th servo action of the goal */
    char path[64];
    mv_rig rig;
    assert_int_equal(fixture_open_rig(&rig, scenario_with_change(path, sizeof path, EXPLORE + AFTER)), 0);
    unlink(path);
    ctl_task_params tp;
    rig_task_params(&rig, &tp);
    tp.explore.steps = EXPLORE;
    tp.servo.detect_change = 1;
    ctl_task *t = NULL;
    assert_int_equal(ctl_task_create(&tp, &rig.cell, &t), MV_OK);
    assert_int_equal(ctl_task_begin(t, &rig.cell), MV_OK);
    assert_int_equal(sim_get_params(rig.world.sim)->arm.tool, SIM_TOOL_MARKER);
    /* a goal 8 cm toward the base and up, in the camera */
    sim_point ee, g;
    assert_int_equal(sim_gt_ee(rig.world.sim, 0, &ee), MV_OK);
    const double gw[3] = {ee.world[0] - 0.05, ee.world[1], ee.world[2] + 0.06};
    sim_gt_project(rig.world.sim, gw, &g);
    const double G[3] = {g.u, g.v, 1e3 * g.depth_m};
    ctl_goal_result r;
    assert_int_equal(ctl_task_goal(t, &rig.cell, G, 0, NULL, NULL, &r), MV_OK);
    assert_int_equal(sim_get_params(rig.world.sim)->arm.tool, SIM_TOOL_PENCIL);
    /* noticed (points lost or a change seen) within 10 actions of it; the
     * points seeded by the new recognition may be lost again once before the
     * goal (docs/results/any-point.md: 1-5 re-recognitions measured) */
    assert_true(t->recognitions >= 2);
    assert_true(t->n_events >= 1 && t->recognitions == 1 + t->n_events + t->rechecks);
    const long after = t->events[0].grabs - 1 - (EXPLORE + AFTER); /* actions with the new tool before it */
    print_message("tool change noticed after %ld actions (%s); goal %s, %.1f px\n", after + 1,
                  t->events[0].why < 0 ? "points lost" : ctl_change_str(t->events[0].why), ctl_end_str(r.end),
                  r.err_px);
    assert_true(after >= 0 && after < 10);
    assert_int_equal(r.end, CTL_END_CONVERGED);
    /* the new tool's tip near the goal */
    assert_int_equal(sim_gt_ee(rig.world.sim, 0, &ee), MV_OK);
    assert_true(hypot(ee.u - G[0], ee.v - G[1]) < 40);
    ctl_task_destroy(t);
    rig_close(&rig);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_that_a_collapse_of_responsiveness_is_seen_and_normal_moves_are_not),
        cmocka_unit_test(test_that_an_over_predicting_jacobian_is_no_collapse_and_still_points_are),
        cmocka_unit_test(test_that_a_collapse_the_probes_refute_is_no_change_and_a_still_set_is),
        cmocka_unit_test(test_that_a_tip_offset_that_jumps_and_stays_is_seen_and_a_turning_one_is_not),
        cmocka_unit_test(test_that_a_tip_jump_of_points_sliding_along_the_tool_is_no_change),
        cmocka_unit_test(test_that_one_change_is_reported_once_and_a_glitch_coming_back_is_not_a_change),
        cmocka_unit_test(test_that_a_leap_of_s_star_is_seen_in_motion_scales_and_ordinary_frames_are_not),
        cmocka_unit_test(test_that_a_leap_of_s_star_alone_is_the_tip_and_a_leap_of_the_points_is_a_change),
        cmocka_unit_test(test_that_points_carried_away_from_the_prediction_are_a_change_and_predicted_motion_is_not),
        cmocka_unit_test(test_that_a_reseed_whose_tip_lies_elsewhere_is_not_the_same_end_effector),
        cmocka_unit_test(test_that_a_recognised_tip_far_from_the_old_one_or_split_is_implausible_and_a_near_one_is_not),
        cmocka_unit_test(test_that_the_change_is_detected_once_on_a_recorded_run),
        cmocka_unit_test(test_that_a_tool_change_mid_goal_is_noticed_and_the_goal_reached_with_the_new_tool),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
