#include "eval/eval_random.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

const double EVAL_RANDOM_CENTRE[3] = {0.25, 0.0, 0.15};

static const int SIZES[5][2] = {{320, 240}, {424, 240}, {640, 480}, {848, 480}, {1280, 720}};
static const char *TOOLS[5] = {"none", "pencil", "marker", "wrench", "pliers"};

static void unit(double v[3])
{
    double n = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    for (int i = 0; i < 3; i++)
        v[i] /= n;
}

static void cross(const double a[3], const double b[3], double o[3])
{
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}

void eval_random_draw(mv_rng *rng, eval_random_scene *s)
{
    const double deg = M_PI / 180.0;
    memset(s, 0, sizeof *s);
    s->azimuth_deg = mv_rng_range(rng, 0, 360);
    s->elevation_deg = mv_rng_range(rng, 10, 80);
    s->distance_m = mv_rng_range(rng, 0.45, 1.5);
    for (int i = 0; i < 3; i++)
        s->target[i] = EVAL_RANDOM_CENTRE[i] + mv_rng_range(rng, -0.10, 0.10);
    const double a = s->azimuth_deg * deg, e = s->elevation_deg * deg;
    s->eye[0] = EVAL_RANDOM_CENTRE[0] + s->distance_m * cos(e) * cos(a);
    s->eye[1] = EVAL_RANDOM_CENTRE[1] + s->distance_m * cos(e) * sin(a);
    s->eye[2] = EVAL_RANDOM_CENTRE[2] + s->distance_m * sin(e);
    s->roll_deg = mv_rng_range(rng, -15, 15);
    /* up: world z made perpendicular to the line of sight, turned by the
     * roll about it (elevation <= 80 deg keeps the two apart). */
    double f[3] = {s->target[0] - s->eye[0], s->target[1] - s->eye[1], s->target[2] - s->eye[2]}, right[3], up0[3];
    const double z[3] = {0, 0, 1};
    unit(f);
    cross(f, z, right);
    unit(right);
    cross(right, f, up0);
    const double r = s->roll_deg * deg;
    for (int i = 0; i < 3; i++)
        s->up[i] = cos(r) * up0[i] + sin(r) * right[i];
    const int k = (int)mv_rng_below(rng, 5);
    s->width = SIZES[k][0];
    s->height = SIZES[k][1];
    s->hfov_deg = mv_rng_range(rng, 50, 90);
    s->f_px = 0.5 * s->width / tan(0.5 * s->hfov_deg * deg);
    /* Morphology: the four tools, the bare gripper, and the two amputations. */
    const int m = (int)mv_rng_below(rng, 7);
    s->tool = m < 5 ? TOOLS[m] : "none";
    s->amputate = m < 5 ? 0 : m - 4;
    /* Light: uniform over the whole sphere of directions. */
    const double lz = mv_rng_range(rng, -1, 1), phi = mv_rng_range(rng, 0, 2 * M_PI), ls = sqrt(1 - lz * lz);
    s->light[0] = ls * cos(phi);
    s->light[1] = ls * sin(phi);
    s->light[2] = lz;
    s->ambient = mv_rng_range(rng, 0.1, 0.5);
    s->pixel_noise = mv_rng_range(rng, 1, 5);
    s->depth_noise_mm = mv_rng_range(rng, 0.5, 4);
    s->act_noise = mv_rng_range(rng, 0.05, 0.25);
    s->shake_rot_deg = mv_rng_range(rng, 0, 0.5);
    s->shake_trans_mm = mv_rng_range(rng, 0, 3);
    s->distractor = mv_rng_uniform(rng) < 1.0 / 3.0;
    s->distractor_tool = TOOLS[mv_rng_below(rng, 5)];
    s->clutter = (int)mv_rng_below(rng, 17);
    s->steps = 30 + (int)mv_rng_below(rng, 121);
    s->profile = "ideal";
    s->real = 0;
}

void eval_random_draw_cell(mv_rng *rng, eval_random_cell cell, eval_random_scene *s)
{
    s->profile = "ideal";
    s->real = 0;
    const double a = mv_rng_uniform(rng), b = mv_rng_uniform(rng);
    if (cell == EVAL_CELL_IDEAL || (cell == EVAL_CELL_MIXED && a < 0.5))
        return;
    s->real = 1;
    s->profile = b < 0.5 ? "sr300" : "d435";
}

void eval_random_write_ini(FILE *f, uint64_t seed, const eval_random_scene *s)
{
    fprintf(f, "; random scene %llu (mavric eval --random; scenarios/README.md)\n", (unsigned long long)seed);
    fprintf(f, "[scene]\nseed = %llu\nclutter = %d\nlight_dir = %.6f, %.6f, %.6f\nambient = %.4f\n",
            (unsigned long long)seed, s->clutter, s->light[0], s->light[1], s->light[2], s->ambient);
    fprintf(f, "[camera]\nwidth = %d\nheight = %d\nfx = %.4f\nfy = %.4f\ncx = %.1f\ncy = %.1f\n", s->width, s->height,
            s->f_px, s->f_px, 0.5 * s->width, 0.5 * s->height);
    fprintf(f, "eye = %.6f, %.6f, %.6f\ntarget = %.6f, %.6f, %.6f\nup = %.6f, %.6f, %.6f\n", s->eye[0], s->eye[1],
            s->eye[2], s->target[0], s->target[1], s->target[2], s->up[0], s->up[1], s->up[2]);
    fprintf(f, "shake_rot_deg = %.4f\nshake_trans_mm = %.4f\npixel_noise = %.4f\ndepth_noise_mm = %.4f\n",
            s->shake_rot_deg, s->shake_trans_mm, s->pixel_noise, s->depth_noise_mm);
    fprintf(f, "[robot]\ntool = %s\namputate = %d\nact_noise = %.4f\n", s->tool, s->amputate, s->act_noise);
    if (s->distractor)
        fprintf(f, "[distractor]\nenabled = 1\ntool = %s\nseed = %llu\n", s->distractor_tool,
                (unsigned long long)(seed + 100000));
    fprintf(f, "[explore]\nsteps = %d\n", s->steps);
    if (s->real)
        fprintf(f, "[camera]\nprofile = %s\n[scene]\nlook = real\nshadows = 1\n[robot]\nservo_model = position\n",
                s->profile);
}

mv_status eval_random_visible(const sim_params *p, int *visible)
{
    *visible = 0;
    sim_world *w = NULL;
    /* A cell the simulator cannot build (its clutter finds no free place in
     * view) is not a scene either: the caller draws again. */
    if (sim_create(p, &w) != MV_OK)
        return MV_OK;
    mv_status s = MV_OK;
    const int W = p->camera.width, H = p->camera.height, R = EVAL_RANDOM_VISIBLE_PX;
    uint8_t *label = malloc((size_t)W * H);
    sim_frame fr = {.label = label};
    sim_point ee;
    if (!label)
        s = MV_FAIL(MV_ERR_NOMEM, "no memory for a %dx%d label image", W, H);
    if (s == MV_OK)
        s = sim_render(w, &fr);
    if (s == MV_OK)
        s = sim_gt_ee(w, 0, &ee);
    if (s == MV_OK && ee.depth_m > p->camera.near_m && ee.u >= R && ee.v >= R && ee.u < W - R && ee.v < H - R) {
        const int x0 = (int)ee.u, y0 = (int)ee.v;
        for (int y = y0 - R; y <= y0 + R && !*visible; y++)
            for (int x = x0 - R; x <= x0 + R && !*visible; x++)
                if ((x - ee.u) * (x - ee.u) + (y - ee.v) * (y - ee.v) <= R * R &&
                    sim_gt_label_is_ee(w, 0, label[(size_t)y * W + x]))
                    *visible = 1;
    }
    free(label);
    sim_destroy(w);
    return s;
}
