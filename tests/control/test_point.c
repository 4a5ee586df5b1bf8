/* Control of any point (control/ctl_point.h, eval/eval_point.h): the
 * --point syntax, links numbered from the base to the end, a pixel mapped
 * to the link under it, a link's control point reaching a pose it can
 * reach in the simulated cell, and no allocation per servo step. */
#include "mv_test.h"

#include <math.h>
#include <string.h>

#include "control/ctl_point.h"
#include "eval/eval_point.h"
#include "rig_fixture.h"

static void test_that_points_parse(void **state)
{
    ctl_point_spec p;
    assert_int_equal(ctl_point_parse("mrcp", &p), 0);
    assert_int_equal(p.kind, CTL_POINT_MRCP);
    assert_int_equal(ctl_point_parse("link:3", &p), 0);
    assert_int_equal(p.kind, CTL_POINT_LINK);
    assert_int_equal(p.link, 3);
    assert_int_equal(ctl_point_parse("link:-2", &p), 0);
    assert_int_equal(p.link, -2);
    assert_int_equal(ctl_point_parse("312.5,208", &p), 0);
    assert_int_equal(p.kind, CTL_POINT_PIXEL);
    assert_near(p.u_px, 312.5, 1e-12);
    assert_near(p.v_px, 208, 1e-12);
    const char *bad[] = {"", "link", "link:", "link:x", "link:1x", "1,", "1,2,3", "-1,5", "tip", "link:99", NULL};
    for (int i = 0; bad[i]; i++)
        assert_int_equal(ctl_point_parse(bad[i], &p), -1);
    char buf[32];
    p = (ctl_point_spec){.kind = CTL_POINT_LINK, .link = -1};
    ctl_point_format(&p, buf, sizeof buf);
    assert_string_equal(buf, "link:-1");
}

/* Three clusters along a chain: cluster 2 moves least (the base's end),
 * cluster 0 most; a cluster of two particles is too small to be a link. */
static recog_particle parts[40];

static recog_result chain(void)
{
    recog_result r;
    memset(&r, 0, sizeof r);
    int n = 0;
    const int cluster[4] = {2, 1, 0, 3}, members[4] = {10, 10, 10, 2};
    const double var[4] = {4, 25, 100, 400}, u[4] = {100, 200, 300, 400};
    for (int c = 0; c < 4; c++)
        for (int i = 0; i < members[c]; i++) {
            recog_particle *p = &parts[n++];
            memset(p, 0, sizeof *p);
            p->u0_px = (float)(u[c] + 3 * i);
            p->v0_px = 50.0f;
            p->u_px = p->u0_px + 10;
            p->v_px = 60.0f;
            p->var_px2 = (float)var[c];
            p->score = 1.0 + 0.01 * (40 - n); /* rank order: best first */
            p->cluster = cluster[c];
        }
    r.coarse = parts;
    r.particles_coarse = n;
    r.n_clusters = 4;
    r.n_control = n;
    r.motion_px = 7.0;
    return r;
}

static void test_that_links_are_numbered_from_the_base_to_the_end(void **state)
{
    recog_result r = chain();
    ctl_link l[CTL_POINT_MAX_LINKS];
    assert_int_equal(ctl_point_links(&r, 4, l, CTL_POINT_MAX_LINKS), 3);
    assert_int_equal(l[0].cluster, 2);
    assert_int_equal(l[1].cluster, 1);
    assert_int_equal(l[2].cluster, 0);
    assert_near(l[2].motion_px, 10.0, 1e-6);
    /* the control point: the mean of the best 4 (the first 4 in rank order) */
    assert_near(l[0].u0, 100 + 3 * 1.5, 1e-4);
    ctl_point_set s;
    ctl_point_spec last = {.kind = CTL_POINT_LINK, .link = -1};
    assert_int_equal(ctl_point_select(&last, &r, 4, 0, &s), MV_OK);
    assert_int_equal(s.link, 2);
    assert_int_equal(s.cluster, 0);
    assert_int_equal(s.n, 4);
    assert_int_equal(s.tip, 0);
    ctl_point_spec far = {.kind = CTL_POINT_LINK, .link = 3};
    assert_int_equal(ctl_point_select(&far, &r, 4, 0, &s), MV_ERR_ARG);
    far.link = -4;
    assert_int_equal(ctl_point_select(&far, &r, 4, 0, &s), MV_ERR_ARG);
}

static void test_that_a_pixel_takes_the_nearest_particles_of_the_link_under_it(void **state)
{
    recog_result r = chain();
    ctl_point_set s;
    /* between the middle cluster's particles 6 and 7 (u 218, 221) */
    ctl_point_spec px = {.kind = CTL_POINT_PIXEL, .u_px = 219.0, .v_px = 52.0};
    assert_int_equal(ctl_point_select(&px, &r, 3, 50, &s), MV_OK);
    assert_int_equal(s.cluster, 1);
    assert_int_equal(s.link, 1);
    assert_int_equal(s.n, 3);
    assert_near(s.u0[0], 218, 1e-4);
    assert_near(s.u0[1], 221, 1e-4);
    assert_near(s.u0[2], 215, 1e-4);
    /* the two-particle cluster is no link: its pixel goes to the nearest link */
    px.u_px = 401;
    assert_int_equal(ctl_point_select(&px, &r, 3, 0, &s), MV_OK);
    assert_int_equal(s.cluster, 0);
    /* nothing near */
    px.u_px = 600;
    assert_int_equal(ctl_point_select(&px, &r, 3, 50, &s), MV_ERR_ARG);
}

/* On the simulated cell: the last link's control point reaches a pose it
 * can reach; a pixel on the arm maps to the link whose particles lie there
 * (the same sim part); and a servo step of the point allocates nothing. */
static void test_that_a_link_point_reaches_a_reachable_pose_and_a_pixel_finds_its_link(void **state)
{
    mv_rig rig;
    assert_int_equal(fixture_open_rig(&rig, "scenarios/default.ini"), 0);
    ctl_task_params tp;
    rig_task_params(&rig, &tp);
    tp.explore.steps = 60;
    tp.point = (ctl_point_spec){.kind = CTL_POINT_LINK, .link = -1};
    ctl_task *t = NULL;
    assert_int_equal(ctl_task_create(&tp, &rig.cell, &t), MV_OK);
    eval_point_options po;
    eval_point_options_default(&po);
    po.goals = 1;
    eval_point_result r;
    assert_int_equal(eval_point(t, &rig.cell, &rig.world, &po, &r), MV_OK);
    assert_true(r.links >= 2);
    assert_int_equal(r.link, r.links - 1);
    assert_true(r.goal_dist_cm[0] >= 3.0);
    assert_int_equal(r.res[0].end, CTL_END_CONVERGED);
    assert_true(r.error_cm[0] < 1.5);
    assert_true(fixture_robot_stopped(&rig));

    /* A pixel beside the particle nearest a link's control point (the
     * first and the last link): the set is that link's, and most of its
     * particles anchor on the same arm part as that particle. */
    ctl_link links[CTL_POINT_MAX_LINKS];
    const int nl = ctl_point_links(&t->res, tp.recog.top_k, links, CTL_POINT_MAX_LINKS);
    assert_int_equal(nl, r.links);
    assert_int_equal(eval_world_reset(&rig.world), MV_OK);
    ctl_cell_mark_start(&rig.cell);
    assert_int_equal(ctl_task_restart_at_first_frame(t, &rig.cell), MV_OK); /* frame 0 rendered */
    for (int l = 0; l < nl; l += nl - 1) {
        const recog_particle *p = NULL;
        double best = INFINITY;
        for (int i = 0; i < t->res.particles_coarse; i++) {
            const recog_particle *q = &t->res.coarse[i];
            const double d = hypot(q->u0_px - links[l].u0, q->v0_px - links[l].v0);
            if (q->cluster == links[l].cluster && d < best) {
                best = d;
                p = q;
            }
        }
        assert_non_null(p);
        sim_anchor a;
        assert_int_equal(sim_gt_anchor_at(rig.world.sim, p->u0_px, p->v0_px, &a), MV_OK);
        assert_int_equal(a.arm, 0);
        ctl_point_spec px = {.kind = CTL_POINT_PIXEL, .u_px = p->u0_px + 1, .v_px = p->v0_px};
        ctl_point_set s;
        assert_int_equal(ctl_point_select(&px, &t->res, tp.recog.top_k, 8 * t->res.motion_px, &s), MV_OK);
        assert_int_equal(s.link, l);
        int same = 0;
        for (int i = 0; i < s.n; i++) {
            sim_anchor b;
            same += sim_gt_anchor_at(rig.world.sim, s.u0[i], s.v0[i], &b) == MV_OK && b.arm == 0 && b.part == a.part;
        }
        assert_true(2 * same > s.n); /* most of the set on that part */
    }

    /* No allocation per step: a warm-up goal, then a goal counted. */
    double S[3];
    ctl_servo_last(t->sr, S, NULL);
    ctl_goal_result g;
    const double G1[3] = {r.goal[0].cam[0], r.goal[0].cam[1], r.goal[0].cam[2]};
    assert_int_equal(ctl_servo_goal(t->sr, &rig.cell, G1, 0, NULL, NULL, &g), MV_OK);
    const unsigned long before = alloc_count();
    assert_int_equal(ctl_servo_goal(t->sr, &rig.cell, S, 1, NULL, NULL, &g), MV_OK);
    assert_true(g.steps >= 1);
    assert_int_equal(alloc_count() - before, 0);
    ctl_task_destroy(t);
    rig_close(&rig);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_that_points_parse),
        cmocka_unit_test(test_that_links_are_numbered_from_the_base_to_the_end),
        cmocka_unit_test(test_that_a_pixel_takes_the_nearest_particles_of_the_link_under_it),
        cmocka_unit_test(test_that_a_link_point_reaches_a_reachable_pose_and_a_pixel_finds_its_link),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
