/* Noticing that the end-effector changed under the servo
 * (docs/results/any-point.md, a tool change): a person swaps the tool, and the controller
 * is not told. Two signs, checked on every servo step of a control move:
 *
 *  - the live points' responsiveness collapses: over the last `window`
 *    moves the image motion the Jacobian predicted for the actions sent
 *    (|J A| in u, v) adds up to at least min_pred motion scales, and the points moved
 *    less than `collapse` times that (they sit on what was behind the old
 *    tool, or on a surface that no longer follows the arm);
 *  - the tip's offset from the live points jumps and stays: on each of the
 *    last `stay` steps it is farther than `jump` motion scales and jump_rel times its
 *    length (before them, or the first offset's since the reset, the tool
 *    as recognised, if that is longer: a walk that shortens step by step
 *    on a thin tool does not make the bound shrink with it) from its value
 *    before them, and within that bound of its newest
 *    value; and that value before had stayed as long (the `stay` steps
 *    before agree with it: hysteresis, so that a walk coming back from a
 *    glitch of fewer than `stay` steps is not a jump); and (slide, with
 *    the frames' motion known: ctl_change_frame_motion) the walked tip
 *    left the arm's predicted motion by more than the points' S* did over
 *    the same frames: points that slid back along a thin tool make the
 *    offset jump while the tip still moves with the arm;
 *  - S* jumps: on one frame, after any action (a probe too: a goal's first
 *    actions are probes, and a change falls among them as often as not),
 *    S* moved farther in the image than `leap` motion scales. Nothing the
 *    arm is sent moves it that far: one 0.2 s action at the 0.3 rad/s cap
 *    moved S* at most 5.7 motion scales (36 px) on tuning seeds 1-10, with
 *    the marker and the pencil; when the tool goes, the live points left
 *    on the arm and those refound where the tool was carry S* to another
 *    surface in one frame (8.1-21.9 scales, 63-144 px, on 6 of tuning seeds
 *    1-10 at the swap; the other 3 lost their points there).
 *
 *    A leap of S* alone, with the live points' own mean moving as the arm
 *    moves them (ctl_change_frame_points), is the tip's offset leaping, not
 *    the tool: ctl_servo passes the points' motion when their number held.
 *
 * Losing the live points (ctl_servo's CTL_END_LOST) is the fourth sign and
 * is handled where it always was; a re-seed of the same points after it
 * must give the tip back where S* was (ctl_change_same_tip).
 *
 * Debounce, so that one change gives one re-recognition: the hysteresis of
 * the tip jump above; once a change is reported the monitor holds it
 * (latched) and reports nothing more until the next reset; and optionally
 * (holdoff > 0) the first `holdoff` moves after a reset (a new seed: a
 * recognition) are only watched, never judged; and (confirm) a collapse
 * stops the arm only after ctl_servo has probed every joint again and S*
 * did not follow the probes (ctl_change_collapse_confirmed): a Jacobian
 * that over-predicts near a goal looks, on control moves, like points left
 * behind, but the points follow a probe.
 * Nothing here allocates. */
#ifndef MV_CONTROL_CTL_CHANGE_H
#define MV_CONTROL_CTL_CHANGE_H

#include <stdio.h>

#define CTL_CHANGE_MAX_WINDOW 16

/* Lengths are in motion scales (px / px, scale-free): the motion scale is
 * recognition's own measure of how far its particles moved per exploration
 * step in this scene's image (recog_result.motion_px), set by
 * ctl_change_set_scale; the same arm seen from twice as far moves half as
 * many px and has half the scale. Before it is set the scale is 1 px. */
typedef struct {
    int window;         /* moves the responsiveness is summed over (4) */
    double collapse;    /* observed / predicted motion below this: collapsed (0.25, a ratio) */
    double min_pred;    /* over at least this much predicted motion, motion scales (1) */
    double jump;        /* a tip offset jump: at least this far, motion scales (1) */
    double jump_rel;    /* and at least this fraction of the offset's length (0.4, a ratio: ctl_change.c) */
    int stay;           /* steps the jumped offset must stay (3) */
    int holdoff;        /* moves after a reset watched but not judged (0: off, the default: 10 made a
                           change 3 moves after a recognition go unseen, test_tool_change) */
    double leap;        /* S* moved farther than this in one frame: a jump, motion scales (7; 0: off) */
    int collapse_abs;   /* 1: a collapse also needs the points to have moved less than `collapse` motion
                           scales a move over the window (ctl_change.c; 0: the ratio alone) */
    int slide;          /* 1: a tip jump also needs the walked tip to have left the arm's predicted motion
                           by more than the points' S* did over the same frames (ctl_change_frame_motion;
                           0: the offset alone) */
    int confirm;        /* 1: a collapse is believed only when the arm's probes confirm it (ctl_servo probes
                           every joint again, ctl_change_collapse_confirmed; 0: at once) */
    double leap_unexplained; /* the live points' S* moved farther than this on one frame, and as far from where
                           the Jacobian predicted the action moves it: a jump too, motion scales (4; 0: off;
                           ctl_change_frame_motion, the frame's motion known) */
    double unexplained_rel; /* and that distance from the prediction is more than this many times the predicted
                           motion's own length (2, a ratio: a Jacobian that is merely wrong misses by a part of
                           what it predicts) */
} ctl_change_params;

ctl_change_params ctl_change_params_default(void);

enum { CTL_CHANGE_NONE = 0, CTL_CHANGE_COLLAPSE = 1, CTL_CHANGE_TIP_JUMP = 2, CTL_CHANGE_LEAP = 3 };

typedef struct {
    ctl_change_params p;
    double pred[CTL_CHANGE_MAX_WINDOW], obs[CTL_CHANGE_MAX_WINDOW];
    int n, next;
    double off[CTL_CHANGE_MAX_WINDOW][2]; /* the tip offsets of the last steps (u, v) */
    int n_off, next_off;
    int since_reset;    /* moves since the last reset */
    int latched;        /* a change was reported since the last reset */
    double scale_px;    /* the motion scale, px (ctl_change_set_scale; 1 until set) */
    double ref_len;     /* the first tip offset's length since the reset, px (-1: none yet) */
    double resid[2];    /* since the reset: the sum over frames of the points' S* motion minus the motion
                           the Jacobian predicted for the action (u, v px; ctl_change_frame_motion) */
    int unknown;        /* frames since the reset whose motion or prediction was not known */
    double off_resid[CTL_CHANGE_MAX_WINDOW][2]; /* resid when each offset of off[] was taken */
    int off_unknown[CTL_CHANGE_MAX_WINDOW];     /* unknown then */
    FILE *record;       /* MV_CHANGE_RECORD=FILE at init: every move's inputs and answer, one CSV line
                           (pred, obs, tip_on, off_u, off_v, reported), every frame's "frame,moved,reported,points" (points: the
                           live points' own motion, nan when not known),
                           and "reset,scale" lines: a recorded run for tests (tests/data/tool_change_*.csv);
                           NULL: none */
} ctl_change;

void ctl_change_init(ctl_change *c, const ctl_change_params *p);
/* Forget the history (a new seed). */
void ctl_change_reset(ctl_change *c);
/* The motion scale (px, > 0; recognition's motion_px) the lengths are in;
 * kept across resets. Ignored when not finite or not positive. */
void ctl_change_set_scale(ctl_change *c, double motion_px);
/* Any executed action's frame (probe or move), before ctl_change_step for
 * a move: moved_px = |dS| (u, v). Returns CTL_CHANGE_LEAP or NONE (as
 * ctl_change_step: quiet in the holdoff and once latched). */
int ctl_change_frame(ctl_change *c, double moved_px);
/* The same, knowing also how far the live points' own mean moved on that
 * frame (points_px; not finite: not known, their set changed): a leap of S*
 * counts only when the points leapt too (or are not known). S* is the
 * points plus the tip's offset; when they moved as the arm moves them and
 * S* leapt, the offset did: the tip gate giving way to the walks (ctl_tip.h,
 * S* coming back onto the tool's tip), which the tip jump judges. On tuning
 * seeds 1-10 every leap after the change's recognition (goals 6-8 of seeds
 * 2, 7, 10: S* 22-72 px off the true tip, then 3-14 px) was that one and ran
 * recognition again; judged with the points, none of them stopped the arm
 * (re-recognitions on those seeds 4, 3, 3 -> 3, 2, 2). */
int ctl_change_frame_points(ctl_change *c, double moved_px, double points_px);
/* The same, knowing also the frame's motion as vectors: points_d, how far
 * the live points' S* moved (u, v px; the live tracker's S* before the tip,
 * which its carry keeps continuous when members are lost or join), and
 * pred_d, what the Jacobian predicted the action moves S* by (J A, u, v
 * px); either NULL or not finite: not known (ctl_change_frame_points).
 * They tell a tool change from the points sliding along the tool (the
 * slide sign, ctl_change.c): the tip's offset from the points jumps either
 * way, but when the tool changed the points still move as the arm moves
 * them and the walked tip leaves that motion, while when the points slid
 * (the top K bunched at a thin tool's end slide back along it together,
 * and the group's similarity takes the slide for motion) the walked tip
 * still moves as the arm moves it and the points left that motion.
 *
 * Known, they also give the unexplained leap: the points' S* moved more
 * than leap_unexplained motion scales on the frame and ended as far from
 * where J A put it. A swap carries the points onto another surface in one
 * frame whatever the action was; on the real cell such a frame moved them
 * 4.7-10.3 scales away from J A (tuning seeds 1, 3, 4, 6-9, 21, 23; 2.5
 * and 2.8 on seeds 5 and 10), under the leap's 7 on four of them, and
 * 2.8-62 times as far as J A predicted. A Jacobian that is wrong misses
 * by a part of what it predicts: the one other frame of the tuning runs
 * (seeds 1-10 and 21-30 of both cells) past 4 scales both ways before a
 * change was noticed missed by 1.3 times its prediction (ideal seed 23,
 * a control move after the change's recognition); hence unexplained_rel
 * (docs/results/any-point.md, sixteenth session). */
int ctl_change_frame_motion(ctl_change *c, double moved_px, double points_px, const double points_d[2],
                            const double pred_d[2]);

/* One control move: pred_px = |J A| (u, v) predicted for the action sent,
 * obs_px = |dS| (u, v) seen; tip_on: off (u, v px) is the tip's offset in
 * use. Returns CTL_CHANGE_* (NONE while nothing is seen, in the holdoff,
 * and after a change was reported until the next reset). */
int ctl_change_step(ctl_change *c, double pred_px, double obs_px, int tip_on, const double off[2]);
const char *ctl_change_str(int why);
/* A collapse was reported and is to be confirmed (params.confirm): the
 * monitor is no longer latched and forgets the responsiveness window the
 * collapse was judged on (the tip offsets are kept), so that the frames of
 * the probes that confirm it are judged as any (a leap among them counts). */
void ctl_change_unlatch(ctl_change *c);
/* After a collapse, the arm probed each of its joints again (`probes`
 * actions of the probe's size) and S* moved moved_px in all (the sum of
 * |dS| u, v over them): 1 when that confirms the collapse, S* moving less
 * than `collapse` motion scales a probe (the bound collapse_abs puts on
 * control moves: 5.6-10.5 px for 5 probes at the tuning seeds' scales),
 * 0 when the points followed the probes, and what the collapse saw was
 * the Jacobian over-predicting (a goal's 5 probes moved S* 26 px or more
 * in all on tuning seeds 1-10 ideal, 20 px or more real, median 39 and 36;
 * points left on the table move by the tracker's noise). probes < 1: 1
 * (nothing refutes it). */
int ctl_change_collapse_confirmed(const ctl_change *c, double moved_px, int probes);
/* How far the tip may lie from where it was before it counts as jumped: the
 * tip jump's bound, max(jump motion scales, jump_rel times off_len or the
 * first offset's length since the reset if longer), px. */
double ctl_change_tip_bound(const ctl_change *c, double off_len);
/* After a loss, one action undone and the held points seeded again
 * (ctl_servo_reseed_held): 1 when S* (u, v px, depth mm; depth <= 0: none)
 * is found where it was before the loss, S_then, so that the re-seed is the
 * same end-effector: within ctl_change_tip_bound(c, off_len) in u, v (the
 * tip's offset then, off_len px) and within gate_mm in depth (gate_mm <= 0
 * or a depth missing: not compared); 0 when it jumped (CTL_CHANGE_TIP_JUMP's
 * sign, on one frame pair at the same pose). Call before the reset. */
int ctl_change_same_tip(const ctl_change *c, const double S_then[3], const double S_now[3], double off_len,
                        double gate_mm);

#endif
