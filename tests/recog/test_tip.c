/* The tip walk on synthetic depth images: a rod above a table. */
#include "mv_test.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "recog/tip.h"

#define W 240
#define H 180

static uint16_t depth[W * H];

/* A table sloping away from 1000 mm, and a rod 7 px thick from (x0, y0) to
 * (x1, y1) at 800 mm rising 0.2 mm per px along it: it ends at (x1, y1). */
static void scene(double x0, double y0, double x1, double y1)
{
    const double len = hypot(x1 - x0, y1 - y0), ux = (x1 - x0) / len, uy = (y1 - y0) / len;
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            double along = (x - x0) * ux + (y - y0) * uy, across = -(x - x0) * uy + (y - y0) * ux;
            int on = along >= 0 && along <= len && fabs(across) <= 3.5;
            depth[y * W + x] = (uint16_t)(on ? 800 - 0.2 * along : 1000 + 0.5 * y);
        }
}

static void particles_on_rod(double x0, double y0, double x1, double y1, float *u, float *v, int n)
{
    for (int i = 0; i < n; i++) { /* spread over 20..50% of its length */
        double t = 0.2 + 0.3 * i / (n - 1);
        u[i] = (float)(x0 + t * (x1 - x0));
        v[i] = (float)(y0 + t * (y1 - y0));
    }
}

static void test_the_walk_ends_at_the_rods_far_end(void **state)
{
    tip_finder tf;
    tip_params p = tip_params_default();
    p.band_px = 2; /* the extreme itself (the default band averages the end's last 8 px) */
    assert_int_equal(tip_init(&tf, &p, W, H), MV_OK);
    const double x0 = 30, y0 = 40, x1 = 190, y1 = 130;
    scene(x0, y0, x1, y1);
    float u[15], v[15];
    particles_on_rod(x0, y0, x1, y1, u, v, 15);
    mv_image_u16 d = mv_image_u16_view(depth, W, H, W);
    /* Roughly towards the far end (20 degrees off): the rod's end is still
     * its extreme. */
    const double a = atan2(y1 - y0, x1 - x0) + 20 * M_PI / 180, dir[2] = {cos(a), sin(a)};
    double tip[3];
    int region = 0;
    unsigned long before = alloc_count();
    assert_int_equal(tip_find(&tf, &d, u, v, 15, dir, 0, tip, &region), MV_OK);
    assert_int_equal(alloc_count(), before);
    if (!(hypot(tip[0] - x1, tip[1] - y1) <= 3.0))
        fail_msg("tip at (%.1f, %.1f), the rod ends at (%.0f, %.0f)", tip[0], tip[1], x1, y1);
    const double len = hypot(x1 - x0, y1 - y0);
    assert_near(tip[2], 800 - 0.2 * len, 2.0);
    assert_true(region > 500 && region < 2000); /* the rod (about 7 x 160 px), not the table */
    /* The default band: the centre of the rod's last 8 px, on its axis. */
    tip_destroy(&tf);
    p = tip_params_default();
    assert_int_equal(tip_init(&tf, &p, W, H), MV_OK);
    assert_int_equal(tip_find(&tf, &d, u, v, 15, dir, 0, tip, NULL), MV_OK);
    const double ux = (x1 - x0) / len, uy = (y1 - y0) / len;
    const double back_px = (x1 - tip[0]) * ux + (y1 - tip[1]) * uy, off_axis = fabs(-(tip[0] - x1) * uy + (tip[1] - y1) * ux);
    if (!(back_px > 0 && back_px <= 6.0 && off_axis <= 2.5))
        fail_msg("band tip %.1f px back from the end, %.1f px off the axis", back_px, off_axis);
    /* Towards the near end instead: the walk goes the other way. */
    const double back[2] = {-dir[0], -dir[1]};
    assert_int_equal(tip_find(&tf, &d, u, v, 15, back, 0, tip, NULL), MV_OK);
    assert_true(hypot(tip[0] - x0, tip[1] - y0) <= 6.0);
    /* The same again: the visited mask was cleared. */
    double again[3];
    assert_int_equal(tip_find(&tf, &d, u, v, 15, back, 0, again, NULL), MV_OK);
    assert_true(memcmp(tip, again, sizeof tip) == 0);
    tip_destroy(&tf);
}

static void test_a_point_drifted_onto_the_table_does_not_walk_it(void **state)
{
    tip_finder tf;
    tip_params p = tip_params_default();
    assert_int_equal(tip_init(&tf, &p, W, H), MV_OK);
    const double x0 = 30, y0 = 90, x1 = 200, y1 = 90;
    scene(x0, y0, x1, y1);
    float u[15], v[15];
    particles_on_rod(x0, y0, x1, y1, u, v, 15);
    v[3] += 12; /* on the table beside the rod */
    mv_image_u16 d = mv_image_u16_view(depth, W, H, W);
    const double dir[2] = {1, 0};
    double tip[3];
    int region = 0;
    assert_int_equal(tip_find(&tf, &d, u, v, 15, dir, 0, tip, &region), MV_OK);
    assert_true(hypot(tip[0] - x1, tip[1] - y1) <= 5.0); /* the last 8 px' centre */
    assert_true(region < 2000);
    tip_destroy(&tf);
}

static void test_a_region_filling_its_disc_is_walked_again_smaller(void **state)
{
    tip_finder tf;
    tip_params p = tip_params_default();
    p.radius_px = 80;
    p.min_radius_px = 20;
    assert_int_equal(tip_init(&tf, &p, W, H), MV_OK);
    for (int i = 0; i < W * H; i++) /* one flat surface: every walk leaks */
        depth[i] = 900;
    float u[3] = {120, 121, 122}, v[3] = {90, 90, 90};
    mv_image_u16 d = mv_image_u16_view(depth, W, H, W);
    const double dir[2] = {1, 0};
    double tip[3];
    int region = 0;
    assert_int_equal(tip_find(&tf, &d, u, v, 3, dir, 0, tip, &region), MV_OK);
    /* 80 -> 40 -> 20 px: stopped at the 20 px disc's leak limit. */
    assert_true(region <= (int)(p.leak_frac * M_PI * 20 * 20) + 4); /* + one pixel's neighbours */
    assert_true(tip[0] > 121 && tip[0] <= 121 + 20);
    /* A caller's smaller radius bounds the walk the same way. */
    assert_int_equal(tip_find(&tf, &d, u, v, 3, dir, 10, tip, &region), MV_OK);
    assert_true(tip[0] <= 121 + 10);
    tip_destroy(&tf);
}

/* tip_find_info says when a walk cannot be trusted: on one flat surface it
 * leaks at every radius (the recogniser then keeps the top-K mean); on the
 * rod it ends inside its disc; a rod longer than the disc runs to its rim. */
static void test_the_walk_says_when_it_leaked_or_ran_to_its_rim(void **state)
{
    tip_finder tf;
    tip_params p = tip_params_default();
    p.radius_px = 80;
    p.min_radius_px = 20;
    assert_int_equal(tip_init(&tf, &p, W, H), MV_OK);
    for (int i = 0; i < W * H; i++)
        depth[i] = 900;
    float u[15] = {120, 121, 122}, v[15] = {90, 90, 90};
    mv_image_u16 d = mv_image_u16_view(depth, W, H, W);
    const double dir[2] = {1, 0};
    double tip[3];
    tip_info info;
    assert_int_equal(tip_find_info(&tf, &d, u, v, 3, dir, NULL, tip, &info), MV_OK);
    assert_int_equal(info.leaked, 1);
    assert_near(info.radius_px, 20, 1e-9);
    /* The rod: 160 px long, walked from particles on its first half. */
    scene(30, 90, 190, 90);
    particles_on_rod(30, 90, 190, 90, u, v, 15);
    p.radius_px = 160;
    tip_params big = p;
    tip_destroy(&tf);
    assert_int_equal(tip_init(&tf, &big, W, H), MV_OK);
    assert_int_equal(tip_find_info(&tf, &d, u, v, 15, dir, NULL, tip, &info), MV_OK);
    assert_int_equal(info.leaked, 0);
    assert_int_equal(info.at_rim, 0);
    assert_true(fabs(tip[0] - 190) <= 5.0);
    /* A walk of 40 px from the particles' mean cannot reach the end. */
    tip_params small = big;
    small.radius_px = 40;
    assert_int_equal(tip_find_info(&tf, &d, u, v, 15, dir, &small, tip, &info), MV_OK);
    assert_int_equal(info.leaked, 0);
    assert_int_equal(info.at_rim, 1);
    assert_true(tip[0] < 190 - 20);
    /* A walk's radius above the finder's, which sized its queue, is refused. */
    small.radius_px = 161;
    assert_int_equal(tip_find_info(&tf, &d, u, v, 15, dir, &small, tip, &info), MV_ERR_ARG);
    tip_destroy(&tf);
}

/* A rod seen end-on: its depth falls 9 mm a pixel, more than the 6 mm step.
 * With slope_steps the pixel behind predicts the next and the walk reaches
 * the end; without, it stops at the particles. */
static void test_an_evenly_sloping_rod_is_followed_to_its_end(void **state)
{
    const double x0 = 30, x1 = 200, y = 90;
    for (int yy = 0; yy < H; yy++)
        for (int x = 0; x < W; x++) {
            int on = x >= x0 && x <= x1 && fabs(yy - y) <= 3.5;
            depth[yy * W + x] = (uint16_t)(on ? 2000 - 9 * (x - x0) : 3000);
        }
    float u[15], v[15];
    for (int i = 0; i < 15; i++) {
        u[i] = (float)(x0 + 40 + i);
        v[i] = (float)y;
    }
    tip_finder tf;
    tip_params p = tip_params_default();
    p.seed_tol_mm = 200; /* the particles span 126 mm of depth */
    assert_int_equal(tip_init(&tf, &p, W, H), MV_OK);
    mv_image_u16 d = mv_image_u16_view(depth, W, H, W);
    const double dir[2] = {1, 0};
    double tip[3];
    tip_info info;
    assert_int_equal(tip_find_info(&tf, &d, u, v, 15, dir, NULL, tip, &info), MV_OK);
    assert_true(tip[0] < x0 + 60);
    tip_params sloped = p;
    sloped.slope_steps = 4;
    assert_int_equal(tip_find_info(&tf, &d, u, v, 15, dir, &sloped, tip, &info), MV_OK);
    if (!(fabs(tip[0] - x1) <= 6.0))
        fail_msg("sloped walk ended at u %.1f, the rod ends at %.0f", tip[0], x1);
    tip_destroy(&tf);
}

/* A rounded rod (a cylinder of radius 10 px whose front is 810 mm away and
 * whose axis is at 820 mm, cut flat at its end): the walk's front depth is
 * the surface the camera sees, its outline depth (tip_info.axis_mm) near
 * the axis's. */
static void test_the_outline_gives_a_rounded_parts_axis_depth(void **state)
{
    (void)state;
    tip_finder tf;
    tip_params p = tip_params_default();
    assert_int_equal(tip_init(&tf, &p, W, H), MV_OK);
    const double r = 10.0, axis = 820.0, y0 = 90.0, x0 = 20, x1 = 200;
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            const double a = fabs(y - y0);
            const int on = x >= x0 && x <= x1 && a <= r;
            depth[y * W + x] = (uint16_t)lround(on ? axis - r * sqrt(1.0 - (a / r) * (a / r)) : 1000.0);
        }
    float u[15], v[15];
    for (int i = 0; i < 15; i++) {
        u[i] = (float)(60 + 3 * i);
        v[i] = (float)(y0 - 3 + (i % 7));
    }
    const double dir[2] = {1, 0};
    double tip[3];
    tip_info info;
    mv_image_u16 d = mv_image_u16_view(depth, W, H, W);
    /* A step of 6 mm lets the walk reach the outline, where the surface
     * turns by up to 4.4 mm a pixel. */
    assert_int_equal(tip_find_info(&tf, &d, u, v, 15, dir, NULL, tip, &info), MV_OK);
    assert_near(tip[0], x1 - 0.5 * p.band_px, 1.5);
    assert_true(tip[2] < axis - 0.7 * r); /* the front of the band */
    /* The outline: the sides at the axis's depth, and the flat end's
     * column, which is the front's; the median lies within a fifth of the
     * radius of the axis. */
    if (!(info.axis_mm > axis - 0.2 * r - 0.5 && info.axis_mm <= axis + 0.5))
        fail_msg("outline depth %.1f mm, front %.1f, axis %.0f", info.axis_mm, tip[2], axis);
    /* 21 px across, more than twice the 8 px band: a face, whose end is its
     * centre, the band's mean, at the outline's depth. */
    assert_memory_equal(info.end, ((double[3]){tip[0], tip[1], info.axis_mm}), 3 * sizeof(double));
    tip_destroy(&tf);
}

/* The part's end (tip_info.end): on a rod 7 px thick running obliquely
 * and receding 3 mm a pixel (a tool pointing away from the camera), cut
 * flat, the band's mean lies half a band back and its median depth about
 * half a band's rise nearer; the end is within a pixel of a quarter of the
 * rod's width back from its last pixels (a blunt face's mean overshoot),
 * on its axis, at their depth. */
static void test_the_end_is_the_bands_front_row_at_its_depth(void **state)
{
    (void)state;
    const double x0 = 30, y0 = 40, x1 = 190, y1 = 120, rise = 3.0;
    const double len = hypot(x1 - x0, y1 - y0), ux = (x1 - x0) / len, uy = (y1 - y0) / len;
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            const double along = (x - x0) * ux + (y - y0) * uy, across = -(x - x0) * uy + (y - y0) * ux;
            const int on = along >= 0 && along <= len && fabs(across) <= 3.5;
            depth[y * W + x] = (uint16_t)lround(on ? 700 + rise * along : 1400 + 0.5 * y);
        }
    float u[15], v[15];
    particles_on_rod(x0, y0, x1, y1, u, v, 15);
    tip_finder tf;
    tip_params p = tip_params_default();
    p.band_px = 12;
    p.seed_tol_mm = 200; /* the particles span 140 mm of depth */
    p.slope_steps = 4;   /* 3 mm a pixel along the rod, up to 4.2 mm on a diagonal step */
    assert_int_equal(tip_init(&tf, &p, W, H), MV_OK);
    mv_image_u16 d = mv_image_u16_view(depth, W, H, W);
    const double dir[2] = {ux, uy};
    double tip[3];
    tip_info info;
    unsigned long before = alloc_count();
    assert_int_equal(tip_find_info(&tf, &d, u, v, 15, dir, NULL, tip, &info), MV_OK);
    assert_int_equal(alloc_count(), before);
    const double back_mean = (x1 - tip[0]) * ux + (y1 - tip[1]) * uy;
    const double back_end = (x1 - info.end[0]) * ux + (y1 - info.end[1]) * uy;
    const double off_axis = fabs(-(info.end[0] - x1) * uy + (info.end[1] - y1) * ux);
    /* The end: a quarter of the rod's 7 px width back from its last pixels. */
    if (!(back_mean > 0.35 * p.band_px && fabs(back_end - 0.25 * 7) <= 1.0 && off_axis <= 1.0))
        fail_msg("band mean %.1f px back, end %.1f px back and %.1f px off the axis", back_mean, back_end, off_axis);
    /* Depth: the end's front is the rod's depth there (the outline's offset
     * is nil on a flat rod); the band's median is nearer by about half the
     * band's rise. */
    const double z_end = 700 + rise * len;
    if (!(fabs(info.end_front_mm - z_end) <= 1.5 * rise && fabs(info.end[2] - info.end_front_mm - (info.axis_mm - tip[2])) < 1e-9 &&
          tip[2] < z_end - 0.3 * rise * p.band_px))
        fail_msg("end depth %.1f mm (front %.1f), band median %.1f, the rod ends at %.1f", info.end[2],
                 info.end_front_mm, tip[2], z_end);
    tip_destroy(&tf);
}

/* A dark rod whose camera loses about half its readings at random (a
 * fixed hash of the pixel, no generator state): the 4-neighbour walk stops
 * short of the end (a square lattice with half its sites gone has no path
 * across), the walk with gap_px crosses the holes to the end and never
 * steps onto the table 200 mm behind. With every reading, gap_px changes
 * nothing. */
static int lost(int x, int y)
{
    unsigned h = (unsigned)x * 73856093u ^ (unsigned)y * 19349663u;
    h ^= h >> 13;
    h *= 0x5bd1e995u;
    h ^= h >> 15;
    return (h & 1023u) < 512u;
}

static void test_the_walk_with_a_gap_crosses_a_dark_rods_holes(void **state)
{
    (void)state;
    const double x0 = 20, y0 = 90, x1 = 210, y1 = 90;
    scene(x0, y0, x1, y1);
    float u[15], v[15];
    particles_on_rod(x0, y0, x1, y1, u, v, 15);
    mv_image_u16 d = mv_image_u16_view(depth, W, H, W);
    const double dir[2] = {1, 0};
    tip_finder tf;
    tip_params p = tip_params_default();
    p.radius_px = 200;
    assert_int_equal(tip_init(&tf, &p, W, H), MV_OK);
    /* With every reading the gap changes nothing, to the byte. */
    double plain[3], gapped[3];
    tip_info ip, ig;
    tip_params g = p;
    g.gap_px = 4;
    assert_int_equal(tip_find_info(&tf, &d, u, v, 15, dir, &p, plain, &ip), MV_OK);
    assert_int_equal(tip_find_info(&tf, &d, u, v, 15, dir, &g, gapped, &ig), MV_OK);
    assert_memory_equal(plain, gapped, sizeof plain);
    assert_int_equal(ip.region_px, ig.region_px);
    /* The rod beyond its first third (where the particles are) loses half
     * its readings; the particles' own pixels keep theirs. */
    int holes = 0, rod = 0;
    for (int y = 0; y < H; y++)
        for (int x = (int)x0 + 70; x < W; x++)
            if (depth[y * W + x] < 900) {
                rod++;
                if (lost(x, y)) {
                    depth[y * W + x] = 0;
                    holes++;
                }
            }
    assert_true(holes > 0.4 * rod && holes < 0.6 * rod);
    assert_int_equal(tip_find_info(&tf, &d, u, v, 15, dir, &p, plain, &ip), MV_OK);
    if (!(plain[0] < x1 - 40))
        fail_msg("the 4-neighbour walk reached u %.1f across the holes (the rod ends at %.0f)", plain[0], x1);
    unsigned long before = alloc_count();
    assert_int_equal(tip_find_info(&tf, &d, u, v, 15, dir, &g, gapped, &ig), MV_OK);
    assert_int_equal(alloc_count(), before);
    /* The walk says which gap it crossed with (the servo's live walk takes it). */
    assert_int_equal(ig.gap_px, 4);
    assert_int_equal(ip.gap_px, 0);
    if (!(hypot(gapped[0] - x1, gapped[1] - y1) <= 6.0))
        fail_msg("the walk across holes ended at (%.1f, %.1f), the rod ends at (%.0f, %.0f)", gapped[0], gapped[1],
                 x1, y1);
    assert_true(gapped[2] < 800); /* the rod's depth, not the table's */
    assert_true(ig.region_px < 7.5 * (x1 - x0)); /* the rod's pixels (7 px across), not the table's */
    /* A particle on a hole seeds from the nearest reading within the gap. */
    float hu[1] = {0}, hv[1] = {0};
    for (int x = (int)x0 + 80; x < (int)x1 - 20 && hu[0] == 0; x++)
        if (depth[90 * W + x] == 0) {
            hu[0] = (float)x;
            hv[0] = 90;
        }
    assert_true(hu[0] > 0);
    assert_int_equal(tip_find_info(&tf, &d, hu, hv, 1, dir, &p, plain, &ip), MV_ERR_STATE);
    assert_int_equal(tip_find_info(&tf, &d, hu, hv, 1, dir, &g, gapped, &ig), MV_OK);
    assert_true(fabs(gapped[0] - x1) <= 6.0);
    /* A gap beyond TIP_MAX_GAP is refused. */
    g.gap_px = TIP_MAX_GAP + 1;
    assert_int_equal(tip_find_info(&tf, &d, u, v, 15, dir, &g, gapped, &ig), MV_ERR_ARG);
    tip_destroy(&tf);
}

static void test_no_depth_or_no_direction_is_no_tip(void **state)
{
    tip_finder tf;
    tip_params p = tip_params_default();
    assert_int_equal(tip_init(&tf, &p, W, H), MV_OK);
    memset(depth, 0, sizeof depth);
    float u[2] = {50, 60}, v[2] = {50, 50};
    mv_image_u16 d = mv_image_u16_view(depth, W, H, W);
    double tip[3], dir[2] = {1, 0}, zero[2] = {0, 0};
    assert_int_equal(tip_find(&tf, &d, u, v, 2, dir, 0, tip, NULL), MV_ERR_STATE);
    scene(30, 50, 200, 50);
    assert_int_equal(tip_find(&tf, &d, u, v, 2, zero, 0, tip, NULL), MV_ERR_STATE);
    assert_int_equal(tip_find(&tf, &d, u, v, 0, dir, 0, tip, NULL), MV_ERR_STATE);
    mv_image_u16 big = mv_image_u16_view(depth, W + 1, H, W + 1);
    assert_int_equal(tip_find(&tf, &big, u, v, 2, dir, 0, tip, NULL), MV_ERR_ARG);
    tip_destroy(&tf);
    p.step_mm = 0;
    assert_int_equal(tip_init(&tf, &p, W, H), MV_ERR_ARG);
    p = tip_params_default();
    p.leak_frac = 1.5;
    assert_int_equal(tip_init(&tf, &p, W, H), MV_ERR_ARG);
    tip_destroy(&tf); /* a zeroed finder */
}

/* A held tool: a hand 11 px thick from x 30 to 100 at 800 mm, fingers and a
 * tool 5 px thick from there to x 200, 30 mm behind it (as the tuning draws'
 * pencils: hand 510-535 mm, fingers 560-590, the table 270-1000 mm behind),
 * over a table at 1000 mm. The plain walk stops at the hand's end; with
 * hops it steps onto the tool and follows it to its end; the hop never
 * takes the 170-200 mm step to the table. */
static void held_tool(int step_to_tool_mm)
{
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            int z = 1000;
            if (x >= 30 && x < 100 && abs(y - 90) <= 5)
                z = 800;
            else if (x >= 100 && x <= 200 && abs(y - 90) <= 2)
                z = 800 + step_to_tool_mm;
            depth[y * W + x] = (uint16_t)z;
        }
}

static void test_a_hop_crosses_from_the_hand_to_the_tool_it_holds(void **state)
{
    tip_finder tf;
    tip_params p = tip_params_default();
    p.band_px = 2;
    assert_int_equal(tip_init(&tf, &p, W, H), MV_OK);
    held_tool(30);
    float u[15], v[15];
    for (int i = 0; i < 15; i++) { /* on the hand */
        u[i] = (float)(40 + 3 * i);
        v[i] = (float)(87 + i % 7);
    }
    mv_image_u16 d = mv_image_u16_view(depth, W, H, W);
    const double dir[2] = {1, 0.1};
    double tip[3], again[3];
    tip_info info;
    assert_int_equal(tip_find_info(&tf, &d, u, v, 15, dir, NULL, tip, &info), MV_OK);
    if (!(tip[0] >= 96 && tip[0] < 100))
        fail_msg("plain walk: tip at x %.1f, the hand ends at 99", tip[0]);
    assert_int_equal(info.hopped, 0);
    tip_params hp = p;
    hp.hop_frac = 0.25;
    hp.hops = 2;
    unsigned long before = alloc_count();
    assert_int_equal(tip_find_info(&tf, &d, u, v, 15, dir, &hp, tip, &info), MV_OK);
    assert_int_equal(alloc_count(), before);
    if (!(fabs(tip[0] - 200) <= 2.5 && fabs(tip[1] - 90) <= 2.5))
        fail_msg("hopped walk: tip at (%.1f, %.1f), the tool ends at (200, 90)", tip[0], tip[1]);
    assert_near(tip[2], 830, 1);
    assert_int_equal(info.hopped, 1);
    /* hop_mm: a quarter of the step to the table around (200 mm). */
    assert_near(info.hop_mm, 50, 1);
    assert_int_equal(info.leaked, 0);
    /* Same input, same bytes: the visited mask was cleared. */
    assert_int_equal(tip_find_info(&tf, &d, u, v, 15, dir, &hp, again, &info), MV_OK);
    assert_true(memcmp(tip, again, sizeof tip) == 0);
    /* A step beyond a quarter of the one to the surroundings is not a hop:
     * the tool 70 mm behind the hand, the table 200 mm. */
    held_tool(70);
    assert_int_equal(tip_find_info(&tf, &d, u, v, 15, dir, &hp, tip, &info), MV_OK);
    assert_true(tip[0] < 100);
    assert_int_equal(info.hopped, 0);
    /* Walking back from the hand: nothing lies beyond its near end but the
     * table, which no hop reaches. */
    held_tool(30);
    const double back[2] = {-1, 0};
    assert_int_equal(tip_find_info(&tf, &d, u, v, 15, back, &hp, tip, &info), MV_OK);
    assert_true(tip[0] <= 32);
    assert_int_equal(info.hopped, 0);
    /* hop_frac 1 or hops above TIP_MAX_HOPS are refused. */
    hp.hop_frac = 1;
    assert_int_equal(tip_find_info(&tf, &d, u, v, 15, dir, &hp, tip, &info), MV_ERR_ARG);
    hp.hop_frac = 0.25;
    hp.hops = TIP_MAX_HOPS + 1;
    tip_destroy(&tf);
    assert_int_equal(tip_init(&tf, &hp, W, H), MV_ERR_ARG);
    tip_destroy(&tf);
}

/* A hop onto what is not the static scene (tip_set_background): the tool
 * 70 mm behind the hand is beyond the hop's bound (a quarter of the 200 mm
 * step to the table, 50 mm; as tuning draw 69's wrench, 96 mm behind the
 * hand against a 62 mm bound), but the static scene behind it is the
 * table, 130 mm farther: the hop lands when the walk knows that, and never
 * on the table itself or on a surface nearer the table than the hand. */
static void test_a_hop_lands_on_what_is_not_the_static_scene(void **state)
{
    tip_finder tf;
    tip_params p = tip_params_default();
    p.band_px = 2;
    p.hop_frac = 0.25;
    p.hops = 2;
    assert_int_equal(tip_init(&tf, &p, W, H), MV_OK);
    static uint16_t far[W * H];
    for (int i = 0; i < W * H; i++)
        far[i] = 1000; /* the table, seen wherever the arm moved away */
    held_tool(70);
    float u[15], v[15];
    for (int i = 0; i < 15; i++) {
        u[i] = (float)(40 + 3 * i);
        v[i] = (float)(87 + i % 7);
    }
    mv_image_u16 d = mv_image_u16_view(depth, W, H, W);
    const double dir[2] = {1, 0.1};
    double tip[3];
    tip_info info;
    assert_int_equal(tip_find_info(&tf, &d, u, v, 15, dir, NULL, tip, &info), MV_OK);
    assert_true(tip[0] < 100);
    assert_int_equal(info.hopped, 0);
    tip_set_background(&tf, far, W, H, 10.0);
    unsigned long before = alloc_count();
    assert_int_equal(tip_find_info(&tf, &d, u, v, 15, dir, NULL, tip, &info), MV_OK);
    assert_int_equal(alloc_count(), before);
    if (!(fabs(tip[0] - 200) <= 2.5 && fabs(tip[1] - 90) <= 2.5))
        fail_msg("hop onto the tool off the static scene: tip at (%.1f, %.1f), the tool ends at (200, 90)", tip[0], tip[1]);
    assert_near(tip[2], 870, 1);
    assert_int_equal(info.hopped, 1);
    /* The tool 150 mm behind the hand, 50 mm before the table: nearer the
     * static scene behind it than the hand, no hop. */
    held_tool(150);
    assert_int_equal(tip_find_info(&tf, &d, u, v, 15, dir, NULL, tip, &info), MV_OK);
    assert_true(tip[0] < 100);
    assert_int_equal(info.hopped, 0);
    /* Where the static scene is the tool itself (it never moved off its
     * pixels), it is the static scene: no hop. */
    held_tool(70);
    for (int i = 0; i < W * H; i++)
        far[i] = depth[i] == 870 ? 870 : 1000;
    assert_int_equal(tip_find_info(&tf, &d, u, v, 15, dir, NULL, tip, &info), MV_OK);
    assert_true(tip[0] < 100);
    /* Without the background again, the bound alone. */
    tip_set_background(&tf, NULL, 0, 0, 0);
    assert_int_equal(tip_find_info(&tf, &d, u, v, 15, dir, NULL, tip, &info), MV_OK);
    assert_true(tip[0] < 100);
    tip_destroy(&tf);
}

/* A hand (a 40 px square at 800 mm) holding a rod 5 px thick that leaves
 * its top edge upwards, 50 px long, on the same surface; the table at
 * 1000 mm. */
static void hand_with_rod(void)
{
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            const int hand = x >= 60 && x < 100 && y >= 70 && y < 110, rod = abs(x - 80) <= 2 && y >= 20 && y < 70;
            depth[y * W + x] = (uint16_t)(hand || rod ? 800 : 1000);
        }
}

static void test_the_turned_walk_finds_a_tool_at_an_angle_to_its_direction(void **state)
{
    (void)state;
    tip_finder tf;
    tip_params p = tip_params_default();
    p.band_px = 2;
    assert_int_equal(tip_init(&tf, &p, W, H), MV_OK);
    hand_with_rod();
    float u[15], v[15];
    for (int i = 0; i < 15; i++) { /* the middle of the hand */
        u[i] = (float)(74 + 3 * (i % 5));
        v[i] = (float)(86 + 4 * (i / 5));
    }
    mv_image_u16 d = mv_image_u16_view(depth, W, H, W);
    const double dir[2] = {1, -0.2}; /* from a body's centre down and to the left of the hand */
    double tip[3];
    tip_info info;
    assert_int_equal(tip_find_info(&tf, &d, u, v, 15, dir, NULL, tip, &info), MV_OK);
    if (!(tip[0] >= 96))
        fail_msg("plain walk: tip at (%.1f, %.1f), the extreme along the direction is the hand's right side",
                 tip[0], tip[1]);
    tip_params fp = p;
    fp.far_turn = 1;
    unsigned long before = alloc_count();
    assert_int_equal(tip_find_info(&tf, &d, u, v, 15, dir, &fp, tip, &info), MV_OK);
    assert_int_equal(alloc_count(), before);
    if (!(fabs(tip[0] - 80) <= 2.5 && tip[1] <= 23))
        fail_msg("turned walk: tip at (%.1f, %.1f), the rod ends at (80, 20)", tip[0], tip[1]);
    assert_true(info.dir[1] < -0.9);
    /* Nothing ahead but the hand: walking the other way, the turn stays on
     * the hand's left half, never the rod behind the mean. */
    const double back[2] = {-1, 0.2};
    assert_int_equal(tip_find_info(&tf, &d, u, v, 15, back, &fp, tip, &info), MV_OK);
    if (!(tip[0] < 80 && tip[1] >= 70))
        fail_msg("turned back: tip at (%.1f, %.1f)", tip[0], tip[1]);
    tip_destroy(&tf);
}

/* A thick bar with a blunt end, 28 px wide and 110 px long at 30 degrees in
 * the image, above the table (an amputated arm's forearm). */
static void bar_scene(double x0, double y0, double len, double wid, double a)
{
    const double ux = cos(a), uy = sin(a);
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            const double along = (x - x0) * ux + (y - y0) * uy, across = -(x - x0) * uy + (y - y0) * ux;
            const int on = along >= 0 && along <= len && fabs(across) <= wid / 2;
            depth[y * W + x] = (uint16_t)(on ? 700 : 1000 + 0.5 * y);
        }
}

/* tip_params.axis_ratio: walked along a direction 40 degrees off the bar,
 * the extreme is a corner of its end face and the band's mean sits by it,
 * off the bar's axis; along the region's own long axis the band is the
 * whole face, centred on the axis. A region about as wide as long (a
 * square) keeps the given direction, even with axis_any. */
static void test_the_walk_along_the_regions_axis_ends_mid_face(void **state)
{
    tip_finder tf;
    tip_params p = tip_params_default();
    assert_int_equal(tip_init(&tf, &p, W, H), MV_OK);
    const double x0 = 40, y0 = 40, len = 110, wid = 28, a = 30 * M_PI / 180, ux = cos(a), uy = sin(a);
    bar_scene(x0, y0, len, wid, a);
    mv_image_u16 d = mv_image_u16_view(depth, W, H, W);
    float u[5], v[5];
    for (int i = 0; i < 5; i++) { /* on the bar's middle, a little to one side */
        u[i] = (float)(x0 + (40 + 5 * i) * ux + 6 * uy);
        v[i] = (float)(y0 + (40 + 5 * i) * uy - 6 * ux);
    }
    const double b = a + 40 * M_PI / 180, dir[2] = {cos(b), sin(b)};
    const double ex = x0 + len * ux, ey = y0 + len * uy; /* the end face's middle */
    double tip[3];
    tip_info info;
    tip_params q = p;
    assert_int_equal(tip_find_info(&tf, &d, u, v, 5, dir, &q, tip, &info), MV_OK);
    const double off0 = fabs(-(tip[0] - ex) * uy + (tip[1] - ey) * ux);
    if (!(off0 > 6.0))
        fail_msg("without the axis the band's mean is %.1f px off the bar's axis (a corner's: > 6)", off0);
    q.axis_ratio = 4.0;
    unsigned long before = alloc_count();
    assert_int_equal(tip_find_info(&tf, &d, u, v, 5, dir, &q, tip, &info), MV_OK);
    assert_int_equal(alloc_count(), before);
    const double off1 = fabs(-(tip[0] - ex) * uy + (tip[1] - ey) * ux);
    const double back = (ex - tip[0]) * ux + (ey - tip[1]) * uy;
    if (!(off1 <= 2.0 && back >= 0 && back <= p.band_px))
        fail_msg("along the axis the band's mean is %.1f px off the axis, %.1f px back from the face", off1, back);
    assert_near(info.dir[0] * ux + info.dir[1] * uy, 1.0, 0.01);
    /* 10 degrees off the bar, the face's corner lies 14 sin 10 = 2.4 px ahead
     * of its middle, within the band: the walk keeps its direction, but for
     * axis_any. */
    const double c = a + 10 * M_PI / 180, near[2] = {cos(c), sin(c)};
    assert_int_equal(tip_find_info(&tf, &d, u, v, 5, near, &q, tip, &info), MV_OK);
    assert_near(info.dir[0], near[0], 1e-9);
    assert_near(info.dir[1], near[1], 1e-9);
    q.axis_any = 1;
    assert_int_equal(tip_find_info(&tf, &d, u, v, 5, near, &q, tip, &info), MV_OK);
    assert_near(info.dir[0] * ux + info.dir[1] * uy, 1.0, 0.01);
    q.axis_any = 0;
    /* Against the bar's direction the axis is signed the other way: the near end. */
    const double rev[2] = {-dir[0], -dir[1]};
    assert_int_equal(tip_find_info(&tf, &d, u, v, 5, rev, &q, tip, &info), MV_OK);
    assert_true(hypot(tip[0] - x0, tip[1] - y0) <= wid / 2 + 1);
    /* A square block: no long axis, the walk keeps its direction. */
    bar_scene(x0, y0, 60, 60, a);
    for (int i = 0; i < 5; i++) {
        u[i] = (float)(x0 + (20 + 5 * i) * ux + 10 * uy);
        v[i] = (float)(y0 + (20 + 5 * i) * uy - 10 * ux);
    }
    q.axis_any = 1;
    assert_int_equal(tip_find_info(&tf, &d, u, v, 5, dir, &q, tip, &info), MV_OK);
    assert_near(info.dir[0], dir[0], 1e-9);
    assert_near(info.dir[1], dir[1], 1e-9);
    /* A negative ratio is refused. */
    q.axis_ratio = -1;
    assert_int_equal(tip_find_info(&tf, &d, u, v, 5, dir, &q, tip, &info), MV_ERR_ARG);
    tip_destroy(&tf);
}

/* tip_params.face_turn: a short blunt bar (an amputated arm's forearm and
 * its drum, 36 px wide and 64 long: second moments 3.2 to 1, under
 * axis_ratio's 4, so the walk keeps its direction). Walked 40 degrees off
 * it, the end is by a corner of the end face, more than 6 px off the bar's
 * axis; with face_turn it is the face's middle, at the face's depth, with
 * the walk itself (its band's mean and direction) unchanged and no
 * allocation. Along the bar the end stays where it was (the widest band's
 * mean is the walk's own), and a thin rod's point in front of a wide hand
 * keeps its end: the hand's face does not hold the point. */
static void test_a_blunt_ends_face_gives_its_middle(void **state)
{
    (void)state;
    tip_finder tf;
    tip_params p = tip_params_default();
    p.axis_ratio = 4.0;
    assert_int_equal(tip_init(&tf, &p, W, H), MV_OK);
    const double x0 = 60, y0 = 50, len = 64, wid = 36, a = 30 * M_PI / 180, ux = cos(a), uy = sin(a);
    bar_scene(x0, y0, len, wid, a);
    mv_image_u16 d = mv_image_u16_view(depth, W, H, W);
    float u[5], v[5];
    for (int i = 0; i < 5; i++) { /* on the bar's middle, a little to one side */
        u[i] = (float)(x0 + (20 + 4 * i) * ux + 5 * uy);
        v[i] = (float)(y0 + (20 + 4 * i) * uy - 5 * ux);
    }
    const double b = a + 40 * M_PI / 180, dir[2] = {cos(b), sin(b)};
    const double ex = x0 + len * ux, ey = y0 + len * uy; /* the end face's middle */
    double tip0[3], tip1[3];
    tip_info i0, i1;
    tip_params q = p;
    assert_int_equal(tip_find_info(&tf, &d, u, v, 5, dir, &q, tip0, &i0), MV_OK);
    assert_near(i0.dir[0], dir[0], 1e-9); /* not elongated enough for the axis */
    const double off0 = fabs(-(i0.end[0] - ex) * uy + (i0.end[1] - ey) * ux);
    if (!(off0 > 6.0))
        fail_msg("without face_turn the end is %.1f px off the bar's axis (a corner's: > 6)", off0);
    q.face_turn = 1;
    unsigned long before = alloc_count();
    assert_int_equal(tip_find_info(&tf, &d, u, v, 5, dir, &q, tip1, &i1), MV_OK);
    assert_int_equal(alloc_count(), before);
    const double off1 = fabs(-(i1.end[0] - ex) * uy + (i1.end[1] - ey) * ux);
    const double back = (ex - i1.end[0]) * ux + (ey - i1.end[1]) * uy;
    if (!(off1 <= 2.0 && back >= 0 && back <= p.band_px))
        fail_msg("with face_turn the end is %.1f px off the axis, %.1f px back from the face", off1, back);
    assert_near(i1.end[2], 700, 1e-9);
    for (int k = 0; k < 3; k++) /* the walk itself is the same */
        assert_near(tip1[k], tip0[k], 1e-9);
    assert_near(i1.dir[0], i0.dir[0], 1e-12);
    assert_near(i1.dir[1], i0.dir[1], 1e-12);
    /* Along the bar: the band is the face already, the end as without. */
    const double along[2] = {ux, uy};
    q.face_turn = 0;
    assert_int_equal(tip_find_info(&tf, &d, u, v, 5, along, &q, tip0, &i0), MV_OK);
    q.face_turn = 1;
    assert_int_equal(tip_find_info(&tf, &d, u, v, 5, along, &q, tip1, &i1), MV_OK);
    for (int k = 0; k < 3; k++)
        assert_near(i1.end[k], i0.end[k], 1e-9);
    /* A thin rod in front of a wide hand: the rod's point keeps its end. */
    hand_with_rod();
    float hu[15], hv[15];
    for (int i = 0; i < 15; i++) {
        hu[i] = (float)(74 + 3 * (i % 5));
        hv[i] = (float)(86 + 4 * (i / 5));
    }
    const double up[2] = {0.3, -1};
    q.face_turn = 0;
    assert_int_equal(tip_find_info(&tf, &d, hu, hv, 15, up, &q, tip0, &i0), MV_OK);
    assert_true(fabs(tip0[0] - 80) <= 2.5 && tip0[1] <= 28);
    q.face_turn = 1;
    assert_int_equal(tip_find_info(&tf, &d, hu, hv, 15, up, &q, tip1, &i1), MV_OK);
    for (int k = 0; k < 3; k++)
        assert_near(i1.end[k], i0.end[k], 1e-9);
    tip_destroy(&tf);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_the_walk_ends_at_the_rods_far_end),
        cmocka_unit_test(test_a_point_drifted_onto_the_table_does_not_walk_it),
        cmocka_unit_test(test_a_region_filling_its_disc_is_walked_again_smaller),
        cmocka_unit_test(test_the_walk_says_when_it_leaked_or_ran_to_its_rim),
        cmocka_unit_test(test_an_evenly_sloping_rod_is_followed_to_its_end),
        cmocka_unit_test(test_the_outline_gives_a_rounded_parts_axis_depth),
        cmocka_unit_test(test_the_end_is_the_bands_front_row_at_its_depth),
        cmocka_unit_test(test_the_walk_with_a_gap_crosses_a_dark_rods_holes),
        cmocka_unit_test(test_no_depth_or_no_direction_is_no_tip),
        cmocka_unit_test(test_a_hop_crosses_from_the_hand_to_the_tool_it_holds),
        cmocka_unit_test(test_a_hop_lands_on_what_is_not_the_static_scene),
        cmocka_unit_test(test_the_turned_walk_finds_a_tool_at_an_angle_to_its_direction),
        cmocka_unit_test(test_the_walk_along_the_regions_axis_ends_mid_face),
        cmocka_unit_test(test_a_blunt_ends_face_gives_its_middle),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
