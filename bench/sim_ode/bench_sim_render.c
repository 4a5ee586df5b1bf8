/* Frames per second of the simulated RGB-D camera at 640x480 on one core:
 * render-only (rgb, grey, depth and labels of a still scene), and one 0.2 s
 * exploration step (a random joint-velocity command, 40 physics steps) plus
 * its render; and, to show where the time goes, GL alone (no outputs) and
 * the physics alone. llvmpipe is held to one thread (LP_NUM_THREADS=1, set
 * before the GL context exists, unless the environment already sets it).
 *
 * The machine is shared, so wall-clock rates are noisy; the *_cpu_ms fields
 * are CPU time of the whole process (llvmpipe's worker thread included) per
 * frame or step, which is what a frame costs when other work shares the
 * machine. Prints one JSON line for the ideal camera and textured look
 * (sim_render), and one for the real cell (sim_render_real: the SR300
 * profile with its depth artefacts, 33 ms exposure integrated from
 * blur_samples renders, rolling shutter, look = real, shadows). The real
 * camera runs on its own 30 Hz clock, so each frame there also runs the
 * physics steps until the next delivery (about 7 of 5 ms), as a blocking
 * grab would; those are counted in its time. Its figures are for the arm
 * at rest, as they have always been measured, and then (moving_*) with a
 * new random joint-velocity command before each frame, so that the
 * exposure's renders differ and the blur's box spans the motion.
 *
 * The ideal camera is still, so after its first two frames it draws the
 * static scene no more and only the arms (sim_cache.c: the same bytes);
 * handheld_* are the same scene through a handheld camera, whose pose
 * changes every frame, so that every frame is the full render.
 *
 * With the argument `real` only the sim_render_real line is measured (its
 * moving frames get the same joint-velocity commands as after the whole
 * run): to repeat that line alone on a shared machine. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "common/mv_clock.h"
#include "common/mv_rng.h"
#include "sim_ode/sim.h"

/* The exploration steps of the sim_render line. */
#define EXPLORE_STEPS 150

static double cpu_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

typedef struct {
    double wall_s, cpu_s;
} span;

static span span_start(void) { return (span){mv_clock_now_s(), cpu_s()}; }

static span span_end(span s) { return (span){mv_clock_now_s() - s.wall_s, cpu_s() - s.cpu_s}; }

/* n frames of a still arm, timed after 5 not timed (the GL pipeline's and
 * the caches' first frames). */
static span still_frames(sim_world *w, sim_frame *f, int n)
{
    for (int i = 0; i < 5; i++)
        sim_render(w, f);
    span s = span_start();
    for (int i = 0; i < n; i++)
        sim_render(w, f);
    return span_end(s);
}

/* The sim_render line: the ideal camera's frames, steps and handheld
 * frames; r is the exploration's random commands, which go on in the real
 * cell's moving frames. */
static int bench_ideal(const sim_params *p, sim_frame *f, mv_rng *r)
{
    sim_world *w;
    if (sim_create(p, &w) != MV_OK)
        return 1;
    for (int i = 0; i < 10; i++)
        sim_render(w, f);

    /* Full frames and GL-only frames alternate, so that a change in the
     * machine's load falls on both alike and their difference (the
     * post-processing) is not swamped by it. */
    const int frames = 300;
    sim_frame none = {0};
    span full = {0, 0}, gl = {0, 0};
    for (int i = 0; i < 2 * frames; i++) {
        span t = span_start();
        sim_render(w, i & 1 ? &none : f);
        span d = span_end(t);
        span *acc = i & 1 ? &gl : &full;
        acc->wall_s += d.wall_s;
        acc->cpu_s += d.cpu_s;
    }

    double step_cpu = 0;
    span t = span_start();
    for (int i = 0; i < EXPLORE_STEPS; i++) {
        double v[SIM_ARM_JOINTS];
        for (int j = 0; j < SIM_ARM_JOINTS; j++)
            v[j] = mv_rng_range(r, -0.3, 0.3);
        sim_set_velocity(w, 0, v);
        double c0 = cpu_s();
        sim_step(w, 0.2);
        step_cpu += cpu_s() - c0;
        sim_render(w, f);
    }
    span step = span_end(t);
    sim_destroy(w);

    /* The same scene seen by the handheld camera of scenarios/handheld.ini:
     * its pose changes every frame, so every frame is the full render. */
    sim_params ph = *p;
    ph.camera.shake_rot_deg = 0.3;
    ph.camera.shake_trans_mm = 2.0;
    ph.camera.drift_rot_deg = 0.05;
    ph.camera.drift_trans_mm = 0.5;
    if (sim_create(&ph, &w) != MV_OK)
        return 1;
    const int hand_frames = 150;
    const span hand = still_frames(w, f, hand_frames);
    sim_destroy(w);
    printf("{\"bench\":\"sim_render\",\"fps\":%.1f,\"step_render_fps\":%.1f,\"gl_only_fps\":%.1f,\"cpu_fps\":%.1f,"
           "\"render_cpu_ms\":%.3f,\"gl_only_cpu_ms\":%.3f,\"post_cpu_ms\":%.3f,\"step_cpu_ms\":%.3f,"
           "\"step_render_cpu_ms\":%.3f,\"handheld_fps\":%.1f,\"handheld_cpu_fps\":%.1f,\"width\":%d,\"height\":%d}\n",
           frames / full.wall_s, EXPLORE_STEPS / step.wall_s, frames / gl.wall_s, frames / full.cpu_s,
           1e3 * full.cpu_s / frames, 1e3 * gl.cpu_s / frames, 1e3 * (full.cpu_s - gl.cpu_s) / frames,
           1e3 * step_cpu / EXPLORE_STEPS, 1e3 * step.cpu_s / EXPLORE_STEPS, hand_frames / hand.wall_s,
           hand_frames / hand.cpu_s, p->camera.width, p->camera.height);
    return 0;
}

int main(int argc, char **argv)
{
    const int real_only = argc > 1 && !strcmp(argv[1], "real");
    setenv("LP_NUM_THREADS", "1", 0);
    sim_params p;
    sim_params_default(&p);
    p.arm.tool = SIM_TOOL_MARKER;
    size_t n = (size_t)p.camera.width * (size_t)p.camera.height;
    sim_frame f = {malloc(3 * n), malloc(n), malloc(2 * n), malloc(n), 0, 0};
    if (!f.rgb || !f.grey || !f.depth_mm || !f.label)
        return 1;
    mv_rng r;
    mv_rng_seed(&r, 3);
    if (!real_only) {
        if (bench_ideal(&p, &f, &r))
            return 1;
    } else {
        for (int i = 0; i < EXPLORE_STEPS * SIM_ARM_JOINTS; i++)
            (void)mv_rng_range(&r, -0.3, 0.3);
    }

    /* The real cell. */
    sim_world *w;
    p.camera.profile = SIM_CAM_SR300;
    p.look = SIM_LOOK_REAL;
    p.shadows = 1;
    if (sim_create(&p, &w) != MV_OK)
        return 1;
    const int real_frames = 120;
    const span real = still_frames(w, &f, real_frames);
    span moving = span_start();
    for (int i = 0; i < real_frames; i++) {
        double v[SIM_ARM_JOINTS];
        for (int j = 0; j < SIM_ARM_JOINTS; j++)
            v[j] = mv_rng_range(&r, -0.3, 0.3);
        sim_set_velocity(w, 0, v);
        sim_render(w, &f);
    }
    moving = span_end(moving);
    printf("{\"bench\":\"sim_render_real\",\"fps\":%.1f,\"cpu_fps\":%.1f,\"render_cpu_ms\":%.3f,"
           "\"moving_fps\":%.1f,\"moving_cpu_fps\":%.1f,\"moving_render_cpu_ms\":%.3f,"
           "\"blur_samples\":%d,\"exposure_ms\":%.1f,\"shadows\":1,\"look\":\"real\",\"profile\":\"sr300\","
           "\"width\":%d,\"height\":%d}\n",
           real_frames / real.wall_s, real_frames / real.cpu_s, 1e3 * real.cpu_s / real_frames,
           real_frames / moving.wall_s, real_frames / moving.cpu_s, 1e3 * moving.cpu_s / real_frames,
           sim_get_params(w)->camera.blur_samples, sim_get_params(w)->camera.exposure_ms, p.camera.width,
           p.camera.height);
    sim_destroy(w);
    free(f.rgb);
    free(f.grey);
    free(f.depth_mm);
    free(f.label);
    return 0;
}
