/* The recogniser's rules for a body the camera sees badly (walk_rules.c):
 * the gap a walk crosses, the body's responsive centre, the grid rule; and
 * the motion trend along a walk. */
#include "mv_test.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "common/mv_rng.h"
#include "recog/recog_internal.h"
#include "recog/tip.h"

#define W 64
#define H 48
#define W2 128
#define H2 96

static uint16_t depth[W * H];

/* Every reading there: no gap (the ideal camera). Half of the 9 x 9
 * around a point lost: 0.5^5 <= 5% < 0.5^4, a gap of 5. Nearly all lost:
 * the largest gap. A 9 x 9 cut by the border counts its pixels only. */
static void test_the_gap_follows_the_holes_around_a_point(void **state)
{
    (void)state;
    for (int i = 0; i < W * H; i++)
        depth[i] = 700;
    mv_image_u16 d = mv_image_u16_view(depth, W, H, W);
    assert_int_equal(recog_hole_gap_px(&d, 30, 20), 0);
    int holes = 0, n = 0;
    for (int y = 16; y <= 24; y++)
        for (int x = 26; x <= 34; x++, n++)
            if ((x + y) % 2 == 0) { /* 41 of 81: q = 0.506 */
                depth[y * W + x] = 0;
                holes++;
            }
    assert_int_equal(holes, 41);
    assert_int_equal(n, 81);
    assert_int_equal(recog_hole_gap_px(&d, 30, 20), 5);
    /* Rounded to the nearest pixel: (30.4, 19.6) is (30, 20). */
    assert_int_equal(recog_hole_gap_px(&d, 30.4, 19.6), 5);
    /* A few holes: q = 2/81, one pixel is enough (0.025 <= 5%). */
    for (int i = 0; i < W * H; i++)
        depth[i] = 700;
    depth[20 * W + 30] = depth[18 * W + 27] = 0;
    assert_int_equal(recog_hole_gap_px(&d, 30, 20), 1);
    /* All lost but one: at most TIP_MAX_GAP. */
    for (int y = 16; y <= 24; y++)
        for (int x = 26; x <= 34; x++)
            depth[y * W + x] = 0;
    depth[16 * W + 26] = 700;
    assert_int_equal(recog_hole_gap_px(&d, 30, 20), TIP_MAX_GAP);
    /* At the corner, 5 x 5 pixels are in the image; 3 of them lost:
     * q = 0.12, a gap of 2 (0.12^2 = 1.4%). */
    for (int i = 0; i < W * H; i++)
        depth[i] = 700;
    depth[0] = depth[1] = depth[W] = 0;
    assert_int_equal(recog_hole_gap_px(&d, 0, 0), 2);
}

/* A real cell's coarse stage: a few responsive particles on the end link
 * around (100, 60), many of the static scene (the table and clutter,
 * scoring near the median) spread to the right, and shadows on the table
 * scoring high but demoted (after `kept`). The responsive centre is on the
 * end link; the plain mean of the best 20 (the walk's body centre) is
 * pulled by the static ones, and without leaving out the demoted ones it
 * would be pulled by the shadows. */
static void test_the_responsive_centre_leaves_out_the_static_scene(void **state)
{
    (void)state;
    recog_particle c[40];
    memset(c, 0, sizeof c);
    int n = 0;
    for (int i = 0; i < 6; i++, n++) { /* the end link, 0.9 .. 0.4 nats */
        c[n].score = 0.9 - 0.1 * i;
        c[n].u_px = (float)(96 + 2 * i);
        c[n].v_px = (float)(58 + (i % 3) * 2);
        c[n].u0_px = c[n].u_px - 10;
        c[n].v0_px = c[n].v_px;
    }
    for (int i = 0; i < 28; i++, n++) { /* the static scene: 0.12 .. -0.015 nats */
        c[n].score = 0.12 - 0.005 * i;
        c[n].u_px = c[n].u0_px = (float)(300 + 7 * (i % 7));
        c[n].v_px = c[n].v0_px = (float)(40 + 20 * (i / 7));
    }
    const int kept = n;
    for (int i = 0; i < 6; i++, n++) { /* demoted shadows, 0.5 nats */
        c[n].score = 0.5;
        c[n].u_px = c[n].u0_px = (float)(400 + i);
        c[n].v_px = c[n].v0_px = 200;
    }
    double ctr[2];
    assert_int_equal(recog_responsive_centre(c, n, kept, 0, ctr), 1);
    /* The median score (c[20]) is 0.05 nats: the static particles above it
     * weigh at most 0.07 each against the end's 0.35-0.85. */
    if (!(ctr[0] < 140 && fabs(ctr[1] - 60) < 12))
        fail_msg("responsive centre (%.1f, %.1f), the end link is at about (101, 60)", ctr[0], ctr[1]);
    double mu = 0;
    for (int i = 0; i < 20; i++)
        mu += c[i].u_px;
    assert_true(mu / 20 > 200); /* the best 20's mean: on the static scene */
    /* Frame 0's positions. */
    double c0[2];
    assert_int_equal(recog_responsive_centre(c, n, kept, 1, c0), 1);
    assert_true(c0[0] < ctr[0] - 5);
    /* With the demoted ones counted, the shadows pull it away. */
    double all[2];
    assert_int_equal(recog_responsive_centre(c, n, n, 0, all), 1);
    assert_true(all[0] > ctr[0] + 40);
    /* No particle above the static scene's level: no centre. */
    for (int i = 0; i < n; i++)
        c[i].score = 0.1;
    assert_int_equal(recog_responsive_centre(c, n, kept, 0, ctr), 0);
    assert_int_equal(recog_responsive_centre(c, 0, 0, 0, ctr), 0);
    assert_int_equal(recog_responsive_centre(c, n, n + 1, 0, ctr), 0);
}

/* The grid rule: the best coarse particle (track 7) keeps fewer than 3 of
 * its fine grid's points, so the top K are it and the responsive coarse
 * particles within its grid's reach. */
static void test_a_lost_grid_gives_the_coarse_particles_near_the_best(void **state)
{
    (void)state;
    int parent[10] = {7, 7, 3, 3, 3, 3, 7, 5, 5, 5}; /* fine track -> coarse track */
    recog_particle fine[6];
    memset(fine, 0, sizeof fine);
    const int order[6] = {2, 3, 0, 4, 7, 1}; /* fine survivors, best first: two of track 7's */
    for (int i = 0; i < 6; i++)
        fine[i].track = order[i];
    assert_int_equal(recog_best_grid_lost(parent, fine, 6, 7), 1);
    fine[4].track = 6; /* a third of track 7's survives (in place of track 5's) */
    assert_int_equal(recog_best_grid_lost(parent, fine, 6, 7), 0);
    assert_int_equal(recog_best_grid_lost(parent, fine, 0, 7), 1);

    recog_particle coarse[6], top[6];
    memset(coarse, 0, sizeof coarse);
    const float u0[6] = {100, 108, 200, 95, 110, 101};
    const double sc[6] = {1.0, 0.9, 0.8, 0.7, 0.3, 0.2};
    for (int i = 0; i < 6; i++) {
        coarse[i].u0_px = u0[i];
        coarse[i].v0_px = 50;
        coarse[i].score = sc[i];
        coarse[i].track = 10 + i;
    }
    /* Within 14 px and at least half the best's score: 0, 1 and 3 (2 is
     * too far; 4 and 5 score too low, and the list stops at 4). */
    int m = recog_near_best(coarse, 6, 0, 15, 0.5, 14.0, top);
    assert_int_equal(m, 3);
    assert_int_equal(top[0].track, 10);
    assert_int_equal(top[1].track, 11);
    assert_int_equal(top[2].track, 13);
    /* At most k. */
    assert_int_equal(recog_near_best(coarse, 6, 0, 2, 0.5, 14.0, top), 2);
    /* rel 0: every score; 2 is still too far. */
    assert_int_equal(recog_near_best(coarse, 6, 0, 15, 0, 14.0, top), 5);
    /* The best alone when nothing is near. */
    assert_int_equal(recog_near_best(coarse, 6, 0, 15, 0.5, 1.0, top), 1);
}

/* The grid rule's anchor (recog_far_anchor): among the responsive coarse
 * particles (at least half the best's score), the one whose position
 * spreads the most over the exploration, the arm's far end; not one whose
 * own frame-0 reading is the static scene's (a corner on the outline
 * reading the scene behind), nor one scoring under the level. The top K
 * are then the responsive particles within the grid's reach of it. */
static void test_the_lost_grid_is_anchored_on_the_responsive_particle_that_moved_farthest(void **state)
{
    (void)state;
    uint16_t far[W * H];
    for (int i = 0; i < W * H; i++)
        far[i] = 1200; /* the static scene, 1.2 m */
    recog_background bg = {.far_mm = far, .max_width = W, .max_height = H, .width = W, .height = H, .frames = 10};
    recog_particle coarse[6], top[6];
    memset(coarse, 0, sizeof coarse);
    /* 0 the best, a wrist point; 1 on the fingers, 40 px on, moved farther;
     * 2 beside 1; 3 an outline corner reading the scene (moved farthest
     * of all); 4 moved farther still but scores under half the best. */
    const float u0[6] = {10, 50, 56, 30, 60, 12};
    const double sc[6] = {1.0, 0.95, 0.8, 0.7, 0.4, 0.3}, var[6] = {200, 450, 300, 900, 2000, 100},
                 z[6] = {850, 860, 855, 1195, 850, 850};
    for (int i = 0; i < 6; i++) {
        coarse[i].u0_px = u0[i];
        coarse[i].v0_px = 16;
        coarse[i].depth0_mm = coarse[i].depth_mm = z[i];
        coarse[i].u_px = u0[i];
        coarse[i].v_px = 16;
        coarse[i].score = sc[i];
        coarse[i].var_px2 = var[i];
        coarse[i].track = 20 + i;
    }
    assert_int_equal(recog_far_anchor(coarse, 6, 0.5, 1.0, &bg, 30.0), 1);
    int m = recog_near_best(coarse, 6, 1, 15, 0.5, 14.0, top);
    assert_int_equal(m, 2);
    assert_int_equal(top[0].track, 21);
    assert_int_equal(top[1].track, 22);
    /* Without the background test the outline corner is taken. */
    assert_int_equal(recog_far_anchor(coarse, 6, 0.5, 1.0, NULL, 0), 3);
    /* With every level (rel 0) the low scorer that moved most. */
    assert_int_equal(recog_far_anchor(coarse, 6, 0, 1.0, &bg, 30.0), 4);
    /* With a ratio: 1 spreads 2.25 times the best's: kept at 2, not at 2.5. */
    assert_int_equal(recog_far_anchor(coarse, 6, 0.5, 2.0, &bg, 30.0), 1);
    assert_int_equal(recog_far_anchor(coarse, 6, 0.5, 2.5, &bg, 30.0), 0);
    /* An outline corner at the last frame is left out too. */
    coarse[1].depth_mm = 1190;
    coarse[1].u_px = 50;
    coarse[1].v_px = 16;
    assert_int_equal(recog_far_anchor(coarse, 6, 0.5, 1.0, &bg, 30.0), 2);
    /* And one without a reading at the last frame (or at frame 0), which
     * cannot be placed in depth. */
    coarse[1].depth_mm = 0;
    assert_int_equal(recog_far_anchor(coarse, 6, 0.5, 1.0, &bg, 30.0), 2);
    coarse[1].depth_mm = z[1];
    coarse[1].depth0_mm = 0;
    assert_int_equal(recog_far_anchor(coarse, 6, 0.5, 1.0, &bg, 30.0), 2);
    coarse[1].depth0_mm = z[1];
    assert_int_equal(recog_far_anchor(coarse, 6, 0.5, 1.0, &bg, 30.0), 1);
    /* The best when none of the responsive moved farther. */
    coarse[1].var_px2 = coarse[2].var_px2 = 100;
    assert_int_equal(recog_far_anchor(coarse, 6, 0.5, 1.0, &bg, 30.0), 0);
    /* An anchor out of range is the best's. */
    assert_int_equal(recog_near_best(coarse, 6, 9, 15, 0.5, 14.0, top), 1);
    assert_int_equal(top[0].track, 20);
}


/* A part along u from a joint at u = 0: its points move in proportion to
 * their distance from it (amplitude u / 10 px). A walk from the mean at
 * u = 50 to u = 80 goes towards the part's end: the motion grows along it,
 * correlation +1; the same walk turned back to u = 20 falls, -1, which the
 * recogniser rejects (below -2 / sqrt(n)). Particles scoring below s_min
 * (the static scene, which does not move) and those beyond the radius are
 * left out; the fine stage's count with the coarse. */
static void test_the_motion_trend_says_which_way_the_part_ends(void **state)
{
    (void)state;
    recog_particle coarse[12], fine[4];
    memset(coarse, 0, sizeof coarse);
    memset(fine, 0, sizeof fine);
    for (int i = 0; i < 10; i++) {
        coarse[i].u_px = coarse[i].u0_px = 10.0f + 10.0f * i; /* 10..100 */
        coarse[i].v_px = coarse[i].v0_px = 40.0f + (i % 2); /* a little spread across */
        const double a = coarse[i].u_px / 10.0;
        coarse[i].var_px2 = (float)(a * a);
        coarse[i].score = 1.0;
    }
    /* The static scene beyond the end: not moving, scoring nothing. */
    coarse[10].u_px = coarse[10].u0_px = 95;
    coarse[11].u_px = coarse[11].u0_px = 99;
    coarse[10].v_px = coarse[11].v_px = 40;
    coarse[10].score = coarse[11].score = 0.01;
    for (int i = 0; i < 4; i++) {
        fine[i].u_px = fine[i].u0_px = 45.0f + 3.0f * i;
        fine[i].v_px = fine[i].v0_px = 42;
        const double a = fine[i].u_px / 10.0;
        fine[i].var_px2 = (float)(a * a);
        fine[i].score = 0.9;
    }
    const double mean[2] = {50, 40}, out[2] = {80, 40}, back[2] = {20, 40};
    int n = 0;
    double c = recog_motion_trend(coarse, 12, fine, 4, 0, mean, out, 1000, 0.5, &n);
    assert_int_equal(n, 14);
    assert_true(c > 0.99);
    c = recog_motion_trend(coarse, 12, fine, 4, 0, mean, back, 1000, 0.5, &n);
    assert_int_equal(n, 14);
    assert_true(c < -0.99);
    assert_true(c < -2.0 / sqrt((double)n));
    /* With the static particles let in (s_min 0) the trend still grows
     * towards the end but less cleanly: they sit there and do not move. */
    c = recog_motion_trend(coarse, 12, fine, 4, 0, mean, out, 1000, 0.0, &n);
    assert_int_equal(n, 16);
    assert_true(c < 0.99);
    /* Within 25 px of the mean: coarse 30..70 (5) and the 4 fine. */
    c = recog_motion_trend(coarse, 12, fine, 4, 1, mean, out, 25, 0.5, &n);
    assert_int_equal(n, 9);
    assert_true(c > 0.99);
    /* A walk of no length, or too few particles: no trend. */
    assert_true(recog_motion_trend(coarse, 12, fine, 4, 0, mean, mean, 1000, 0.5, &n) == 0);
    assert_int_equal(n, 0);
    assert_true(recog_motion_trend(coarse, 2, NULL, 0, 0, mean, out, 1000, 0.5, &n) == 0);
    assert_int_equal(n, 2);
}

/* The rule and the walk together (recog.c walk_to_tip): a rod 7 px thick
 * turning about a joint at (20, 30), its end at (100, 70), at 800 mm over
 * a table at 1000 mm. Its particles (20-50% of the way along) move in
 * proportion to their distance from the joint. Sent back towards the
 * joint (a body's centre beyond the end), the walk ends at the joint and
 * the motion falls along it, below -2 / sqrt(n): rejected. Walked the
 * other way, it ends at the rod's end, and the motion grows along it. */
static void test_a_walk_turned_back_along_the_part_falls_and_the_reverse_reaches_the_end(void **state)
{
    (void)state;
    const double x0 = 20, y0 = 30, x1 = 100, y1 = 70, len = hypot(x1 - x0, y1 - y0);
    const double ux = (x1 - x0) / len, uy = (y1 - y0) / len;
    static uint16_t rod[W2 * H2];
    for (int y = 0; y < H2; y++)
        for (int x = 0; x < W2; x++) {
            const double along = (x - x0) * ux + (y - y0) * uy, across = -(x - x0) * uy + (y - y0) * ux;
            rod[y * W2 + x] = along >= 0 && along <= len && fabs(across) <= 3.5 ? 800 : 1000;
        }
    recog_particle coarse[12];
    memset(coarse, 0, sizeof coarse);
    float u[12], v[12];
    double mean[2] = {0, 0};
    for (int i = 0; i < 12; i++) {
        const double t = 0.2 + 0.3 * i / 11.0, across = (i % 3) - 1.0;
        coarse[i].u_px = u[i] = (float)(x0 + t * (x1 - x0) - across * uy);
        coarse[i].v_px = v[i] = (float)(y0 + t * (y1 - y0) + across * ux);
        const double a = 0.05 * t * len; /* px of motion per px from the joint */
        coarse[i].var_px2 = (float)(a * a);
        coarse[i].score = 1.0;
        mean[0] += u[i] / 12.0;
        mean[1] += v[i] / 12.0;
    }
    tip_finder tf;
    tip_params p = tip_params_default();
    p.band_px = 2;
    assert_int_equal(tip_init(&tf, &p, W2, H2), MV_OK);
    mv_image_u16 d = mv_image_u16_view(rod, W2, H2, W2);
    const double back[2] = {-ux, -uy}, fwd[2] = {ux, uy};
    double tip[3];
    tip_info info;
    assert_int_equal(tip_find_info(&tf, &d, u, v, 12, back, NULL, tip, &info), MV_OK);
    assert_true(hypot(tip[0] - x0, tip[1] - y0) <= 3.0);
    int n = 0;
    double c = recog_motion_trend(coarse, 12, NULL, 0, 0, mean, tip, 1000, 0.5, &n);
    assert_int_equal(n, 12);
    assert_true(c < -2.0 / sqrt((double)n));
    assert_int_equal(tip_find_info(&tf, &d, u, v, 12, fwd, NULL, tip, &info), MV_OK);
    assert_true(hypot(tip[0] - x1, tip[1] - y1) <= 3.0);
    c = recog_motion_trend(coarse, 12, NULL, 0, 0, mean, tip, 1000, 0.5, &n);
    assert_true(c > 2.0 / sqrt((double)n));
    tip_destroy(&tf);
}

/* A walk kept on its disc's rim whose walk-on saw the surface run on
 * (recog_rim_end_unseen, walk_to_tip_rim's RECOG_TIP_RIM): a bar 7 px
 * wide, 200 mm before the table, walked from particles near its left end
 * in a disc of 40 px. Where the bar runs on to x = 120 the walk stops on
 * its rim, and the walk-on from that end (one seed there, the same disc)
 * runs on to its own rim: no end seen, 1. Where the bar ends 2 px past the
 * rim, the walk-on ends there, off its rim, within the tip band of the
 * walk's end: 0. */
static int rim_walk(int bar_end, double *d_walk, double *d_on)
{
    static uint16_t img[W2 * H2];
    for (int y = 0; y < H2; y++)
        for (int x = 0; x < W2; x++)
            img[y * W2 + x] = x >= 5 && x <= bar_end && abs(y - 48) <= 3 ? 800 : 1000;
    float u[9], v[9];
    for (int i = 0; i < 9; i++) {
        u[i] = (float)(11 + i);
        v[i] = (float)(47 + i % 3);
    }
    tip_finder tf;
    tip_params p = tip_params_default();
    p.radius_px = 40;
    p.min_radius_px = 40;
    p.band_px = 4;
    assert_int_equal(tip_init(&tf, &p, W2, H2), MV_OK);
    mv_image_u16 d = mv_image_u16_view(img, W2, H2, W2);
    const double dir[2] = {1, 0};
    double tip[3], on[3];
    tip_info info, info_on;
    assert_int_equal(tip_find_info(&tf, &d, u, v, 9, dir, NULL, tip, &info), MV_OK);
    assert_int_equal(info.leaked, 0);
    assert_int_equal(info.at_rim, 1);
    const float su[1] = {(float)tip[0]}, sv[1] = {(float)tip[1]};
    assert_int_equal(tip_find_info(&tf, &d, su, sv, 1, info.dir, NULL, on, &info_on), MV_OK);
    tip_destroy(&tf);
    *d_walk = hypot(tip[0] - info.mean[0], tip[1] - info.mean[1]);
    *d_on = hypot(on[0] - info.mean[0], on[1] - info.mean[1]);
    return recog_rim_end_unseen(&info, &info_on);
}

static void test_a_walk_on_its_rim_whose_surface_runs_on_saw_no_end(void **state)
{
    (void)state;
    double dw, don;
    assert_int_equal(rim_walk(120, &dw, &don), 1);
    assert_true(don > dw + 20);
    assert_int_equal(rim_walk(57, &dw, &don), 0);
    assert_true(don > dw && don < dw + 4);
}

/* The sensor's noise from one depth image (recog_sensor_noise_mm): a plane
 * sloping 3 mm a pixel across and 1 down, a box 80 mm nearer on a quarter
 * of it (edges) and a tenth of the readings lost, with Gaussian noise of
 * 0.7, 1.5 and 4 mm rounded to whole mm as a camera gives them: read within
 * 6% each time (without the rounding's 1/12 mm^2 taken off, 0.7 reads 0.76).
 * One image, so a camera's motion between frames cannot add to it. No
 * noise reads 0, and so do too few readings. */
static void test_the_sensor_noise_is_read_off_one_image(void **state)
{
    (void)state;
    static uint16_t img[W2 * H2];
    const double sig[3] = {0.7, 1.5, 4.0};
    for (int k = 0; k < 3; k++) {
        mv_rng rng;
        mv_rng_seed(&rng, 11 + k);
        for (int y = 0; y < H2; y++)
            for (int x = 0; x < W2; x++) {
                double z = 600 + 3.0 * x + 1.0 * y;
                if (x > W2 / 2 && y > H2 / 2)
                    z -= 80;
                z += sig[k] * mv_rng_gauss(&rng);
                img[y * W2 + x] = (uint16_t)lround(z);
                if (mv_rng_gauss(&rng) > 1.2816) /* 10% */
                    img[y * W2 + x] = 0;
            }
        mv_image_u16 d = mv_image_u16_view(img, W2, H2, W2);
        const double got = recog_sensor_noise_mm(&d);
        assert_true(fabs(got - sig[k]) <= 0.06 * sig[k]);
    }
    for (int y = 0; y < H2; y++)
        for (int x = 0; x < W2; x++)
            img[y * W2 + x] = (uint16_t)(600 + 3 * x + y);
    mv_image_u16 d = mv_image_u16_view(img, W2, H2, W2);
    assert_true(recog_sensor_noise_mm(&d) == 0);
    mv_image_u16 tiny = mv_image_u16_view(img, 4, 4, W2);
    assert_true(recog_sensor_noise_mm(&tiny) == 0);
}

/* The best's group (recog_best_group): a dark end keeps 3 grid points, the
 * best of the top K, and the textured link behind it 9 that score a little
 * less, 100 px back. The trim around the top K's median keeps the link's 9
 * and drops the end; the best's group (within the 14 px grid reach at frame
 * 0) scores higher on average and replaces them, and the mean is the end's.
 * Unchanged when the group scores lower, when the best is alone in its
 * reach, or when the trim kept the best. */
static void make_end_and_link(recog_particle *all, int *n)
{
    memset(all, 0, 12 * sizeof *all);
    for (int i = 0; i < 12; i++) {
        const int end = i < 3;
        all[i].u0_px = end ? 20.0f + 3 * i : 120.0f + (i % 3);
        all[i].v0_px = end ? 30.0f : 30.0f + (i % 4);
        all[i].u_px = all[i].u0_px + 5;
        all[i].v_px = all[i].v0_px;
        all[i].depth0_mm = all[i].depth_mm = 500;
        all[i].score = end ? 0.39 - 0.02 * i : 0.26 - 0.005 * i;
        all[i].track = 100 + i;
        all[i].stage = 2;
    }
    *n = 12;
}

static void test_a_trim_that_drops_the_best_gives_the_top_k_to_the_best_s_group(void **state)
{
    (void)state;
    recog_particle all[12], top[12];
    int n, trimmed, taken;
    make_end_and_link(all, &n);
    memcpy(top, all, sizeof all);
    int k = recog_trim_top(top, n, 3.0, &trimmed);
    assert_int_equal(k, 9); /* the trim alone: the link */
    assert_int_equal(top[0].track, 103);
    k = recog_best_group(all, n, top, k, 14.0, NULL, 0, &taken);
    assert_int_equal(k, 3);
    assert_int_equal(taken, 1);
    double m0[3], m1[3];
    recog_mrcp_of(top, k, m0, m1, 0);
    assert_true(fabs(m0[0] - 23.0) < 1e-6 && fabs(m0[1] - 30.0) < 1e-6);
    /* The end's points reading the scene behind (an outline beside a
     * finger): not a group. One of the three on the scene leaves two. */
    uint16_t far[W * H];
    for (int i = 0; i < W * H; i++)
        far[i] = 700; /* the static scene, 0.7 m; the arm at 0.5 m */
    recog_background bg = {.far_mm = far, .max_width = W, .max_height = H, .width = W, .height = H, .frames = 10};
    make_end_and_link(all, &n);
    for (int i = 0; i < 12; i++)
        all[i].u0_px -= 10, all[i].u_px -= 10; /* inside the 64 px background */
    for (int i = 0; i < 3; i++)
        all[i].depth0_mm = all[i].depth_mm = 695;
    memcpy(top, all, sizeof all);
    k = recog_trim_top(top, n, 3.0, &trimmed);
    assert_int_equal(recog_best_group(all, n, top, k, 14.0, &bg, 30.0, &taken), 9);
    assert_int_equal(top[0].track, 103);
    all[1].depth0_mm = all[1].depth_mm = all[2].depth0_mm = all[2].depth_mm = 500;
    assert_int_equal(recog_best_group(all, n, top, k, 14.0, &bg, 30.0, &taken), 2);
    assert_int_equal(top[0].track, 101);
    assert_int_equal(top[1].track, 102);
    /* The group scoring lower than what the trim kept: the trim's. */
    make_end_and_link(all, &n);
    all[1].score = all[2].score = 0.1;
    memcpy(top, all, sizeof all);
    k = recog_trim_top(top, n, 3.0, &trimmed);
    assert_int_equal(recog_best_group(all, n, top, k, 14.0, NULL, 0, &taken), 9);
    assert_int_equal(top[0].track, 103);
    /* The best alone within its reach: not a group. */
    make_end_and_link(all, &n);
    all[1].u0_px = all[2].u0_px = 60;
    memcpy(top, all, sizeof all);
    k = recog_trim_top(top, n, 3.0, &trimmed);
    assert_int_equal(recog_best_group(all, n, top, k, 14.0, NULL, 0, &taken), k);
    assert_int_equal(top[0].track, 103);
    /* The trim kept the best: nothing to do. */
    make_end_and_link(all, &n);
    memcpy(top, all, sizeof all);
    assert_int_equal(recog_best_group(all, n, top, n, 14.0, NULL, 0, &taken), n);
    assert_int_equal(top[0].track, 100);
    assert_int_equal(taken, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_the_gap_follows_the_holes_around_a_point),
        cmocka_unit_test(test_the_sensor_noise_is_read_off_one_image),
        cmocka_unit_test(test_the_responsive_centre_leaves_out_the_static_scene),
        cmocka_unit_test(test_a_lost_grid_gives_the_coarse_particles_near_the_best),
        cmocka_unit_test(test_the_lost_grid_is_anchored_on_the_responsive_particle_that_moved_farthest),
        cmocka_unit_test(test_a_trim_that_drops_the_best_gives_the_top_k_to_the_best_s_group),
        cmocka_unit_test(test_the_motion_trend_says_which_way_the_part_ends),
        cmocka_unit_test(test_a_walk_turned_back_along_the_part_falls_and_the_reverse_reaches_the_end),
        cmocka_unit_test(test_a_walk_on_its_rim_whose_surface_runs_on_saw_no_end),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
