/* Offscreen rendering with OSMesa (llvmpipe), legacy fixed-function GL.
 *
 * One pass gives everything: colour with Lambert shading (one directional
 * light plus ambient) modulated by a luminance texture, the z-buffer for
 * depth, and the label in alpha. Alpha survives the pipeline exactly because
 * lighting sets it to the material's diffuse alpha (glColor with
 * GL_COLOR_MATERIAL), the textures' alpha is 1 so GL_MODULATE leaves it alone,
 * and blending and dithering are off. */
#define GL_GLEXT_PROTOTYPES 1
#include "sim_ode/sim_internal.h"
#include "sim_ode/sim_pixels.h"

#include <GL/glext.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void sim_part_drawn_pose(const sim_world *w, int a, int part, sim_pose *out)
{
    if (w->view[a])
        sim_arm_part_pose_from(&w->arm[a], w->view[a], part, out);
    else
        sim_arm_part_pose(&w->arm[a], part, out);
}

/* The same frame on every CPU. llvmpipe filters 8-bit textures on an
 * integer fast path (its "AoS" sampler) whose rounding depends on the CPU:
 * with SSSE3 it takes x86-only code, elsewhere (ARM, or x86 told it has no
 * SSSE3) generic code, and the two frames differ by 1-2 grey levels in about
 * 70 % of the pixels. GALLIVM_PERF=no_aos_sampling makes it filter in
 * 32-bit float on the general path instead, which x86-64 (AVX2, 256-bit) and
 * aarch64 (NEON, 128-bit) compute to the same bits here: every pixel of the
 * default scenario's frames is equal, at no measurable cost (bench
 * sim_render). It must be in the environment before llvmpipe starts (the
 * first OSMesa context reads it once); a GALLIVM_PERF the user set is kept,
 * with the flag added. */
static void llvmpipe_same_on_every_cpu(void)
{
    static const char flag[] = "no_aos_sampling";
    const char *have = getenv("GALLIVM_PERF");
    if (!have || !*have) {
        setenv("GALLIVM_PERF", flag, 1);
    } else if (!strstr(have, flag)) {
        char both[256];
        if (snprintf(both, sizeof both, "%s,%s", have, flag) < (int)sizeof both)
            setenv("GALLIVM_PERF", both, 1);
    }
}

mv_status sim_render_init(sim_world *w)
{
    const sim_camera_params *c = &w->p.camera;
    w->rgba = malloc((size_t)c->width * (size_t)c->height * 4);
    if (!w->rgba)
        return MV_FAIL(MV_ERR_NOMEM, "no memory for a %dx%d colour buffer", c->width, c->height);
    w->frame = w->rgba;
    llvmpipe_same_on_every_cpu();
    w->gl = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, NULL);
    if (!w->gl)
        return MV_FAIL(MV_ERR_DEVICE, "OSMesaCreateContextExt failed (is libosmesa6 installed?)");
    if (!OSMesaMakeCurrent(w->gl, w->rgba, GL_UNSIGNED_BYTE, c->width, c->height))
        return MV_FAIL(MV_ERR_DEVICE, "OSMesaMakeCurrent failed for %dx%d", c->width, c->height);
    OSMesaPixelStore(OSMESA_Y_UP, 0); /* row 0 of the buffer is the top of the image */

    glViewport(0, 0, c->width, c->height);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glEnable(GL_CULL_FACE);
    glCullFace(GL_BACK);
    glDisable(GL_BLEND);
    glDisable(GL_DITHER);
    glShadeModel(GL_SMOOTH);
    glEnable(GL_TEXTURE_2D);
    glTexEnvi(GL_TEXTURE_ENV, GL_TEXTURE_ENV_MODE, GL_MODULATE);
    glEnable(GL_LIGHTING);
    glEnable(GL_LIGHT0);
    glEnable(GL_COLOR_MATERIAL);
    glColorMaterial(GL_FRONT, GL_AMBIENT_AND_DIFFUSE);
    float amb = (float)w->p.ambient, dif = 1.0f - amb;
    const float model_ambient[4] = {amb, amb, amb, 1}, zero[4] = {0, 0, 0, 1}, diffuse[4] = {dif, dif, dif, 1};
    glLightModelfv(GL_LIGHT_MODEL_AMBIENT, model_ambient);
    glLightfv(GL_LIGHT0, GL_AMBIENT, zero);
    glLightfv(GL_LIGHT0, GL_DIFFUSE, diffuse);
    glLightfv(GL_LIGHT0, GL_SPECULAR, zero);
    glMaterialfv(GL_FRONT, GL_SPECULAR, zero);
    glClearColor(0, 0, 0, 0); /* background: black, label 0 */
    glClearDepth(1.0);

    double proj[16];
    sim_camera_gl_projection(c, proj);
    glMatrixMode(GL_PROJECTION);
    glLoadMatrixd(proj);
    glMatrixMode(GL_MODELVIEW);

    /* Find out how this Mesa stores depth: clear to the far plane and look. */
    glClear(GL_DEPTH_BUFFER_BIT);
    glFinish();
    GLint dw, dh, bytes;
    void *zb;
    if (!OSMesaGetDepthBuffer(w->gl, &dw, &dh, &bytes, &zb) || dw != c->width || dh != c->height)
        return MV_FAIL(MV_ERR_DEVICE, "no OSMesa depth buffer");
    w->zbytes = bytes;
    if (bytes == 2) {
        w->zshift = 0;
        w->zmask = 0xffff;
    } else if (bytes == 4) {
        uint32_t v = *(const uint32_t *)zb;
        w->zshift = 0;
        w->zmask = 0xffffffffu;
        if (v == 0x00ffffffu)
            w->zmask = 0xffffff;
        else if ((v & 0xffffff00u) == 0xffffff00u && v != 0xffffffffu) {
            w->zshift = 8;
            w->zmask = 0xffffff;
        }
    } else {
        return MV_FAIL(MV_ERR_UNSUPPORTED, "depth buffer of %d bytes a value", (int)bytes);
    }
    w->zmax = (double)w->zmask;
    w->simd = sim_px_simd_available();
    w->zbuf = zb;
    return glGetError() == GL_NO_ERROR ? MV_OK : MV_FAIL(MV_ERR_DEVICE, "GL error setting up");
}

void sim_render_destroy(sim_world *w)
{
    if (w->gl && OSMesaGetCurrentContext() == w->gl)
        sim_shade_destroy(w);
    if (w->gl) {
        if (OSMesaGetCurrentContext() == w->gl)
            OSMesaMakeCurrent(NULL, NULL, GL_UNSIGNED_BYTE, 0, 0);
        OSMesaDestroyContext(w->gl);
    }
    w->gl = NULL;
    free(w->rgba);
    w->rgba = NULL;
}

static void load(const sim_pose *cam, const sim_pose *model)
{
    sim_pose mv;
    double m[16];
    sim_pose_mul(cam, model, &mv);
    sim_pose_to_gl(&mv, m);
    glLoadMatrixd(m);
}

void sim_draw_scene(sim_world *w, const sim_pose *view, int arms, int statics)
{
    for (int a = 0; a < SIM_MAX_ARMS && arms; a++) {
        const sim_arm *arm = &w->arm[a];
        if (!arm->enabled)
            continue;
        for (int part = 0; part < SIM_PART_COUNT; part++) {
            if (!arm->list[part])
                continue;
            sim_pose pose;
            sim_part_drawn_pose(w, a, part, &pose);
            load(view, &pose);
            glCallList(arm->list[part]);
        }
    }
    if (!statics)
        return;
    sim_pose id;
    sim_pose_identity(&id);
    load(view, &id);
    for (int i = w->n_static - 1; i >= 0; i--) /* the table, stat[0], last */
        glCallList(w->stat[i].list);
}

void sim_render_draw(sim_world *w)
{
    if (w->prog)
        sim_shade_begin(w);
    /* Cleared whole even when the draw is scissored to a box: llvmpipe
     * clears a scissored box by drawing a quad through the fragment
     * pipeline, the whole buffer by a flag per tile; the values in the box
     * are the same, and outside it nothing is read. */
    GLboolean scissor = glIsEnabled(GL_SCISSOR_TEST);
    if (scissor)
        glDisable(GL_SCISSOR_TEST);
    /* The stencil too, though nothing uses it: llvmpipe clears a depth
     * buffer with stencil bits (the exposure framebuffer's) by storing
     * whole words when both are cleared, and by a read-modify-write of
     * every pixel when the depth alone is (six times the instructions). */
    GLbitfield zs = GL_DEPTH_BUFFER_BIT | GL_STENCIL_BUFFER_BIT;
    glClear(w->clear_depth_only ? zs : GL_COLOR_BUFFER_BIT | zs);
    if (scissor)
        glEnable(GL_SCISSOR_TEST);
    sim_pose id;
    sim_pose_identity(&id);
    load(&w->cam.pose, &id);
    /* Directional light fixed in the world: w = 0, transformed by the view. */
    const float light[4] = {(float)w->p.light_dir[0], (float)w->p.light_dir[1], (float)w->p.light_dir[2], 0};
    glLightfv(GL_LIGHT0, GL_POSITION, light);
    /* Front to back, roughly: the arms and clutter hide parts of the table,
     * and a fragment behind what is already drawn fails the depth test before
     * it is textured. */
    sim_draw_scene(w, &w->cam.pose, w->draw_only != SIM_DRAW_STATIC, w->draw_only != SIM_DRAW_ARMS);
    if (w->prog)
        sim_shade_end(w);
    /* A part drawn alone goes to the exposure framebuffer and is read back
     * with glReadPixels, which waits for it; a glFinish there would also
     * have OSMesa copy the whole window's colour out again. */
    if (!w->draw_only)
        glFinish();
}

mv_status sim_render(sim_world *w, sim_frame *f)
{
    if (!w || !f)
        return MV_FAIL(MV_ERR_ARG, "NULL world or frame");
    const sim_camera_params *c = &w->p.camera;
    if (OSMesaGetCurrentContext() != w->gl &&
        !OSMesaMakeCurrent(w->gl, w->rgba, GL_UNSIGNED_BYTE, c->width, c->height))
        return MV_FAIL(MV_ERR_DEVICE, "OSMesaMakeCurrent failed");
    w->shadow_done = 0;
    if (w->timed || w->compose)
        return sim_timing_frame(w, f);
    sim_camera_next(&w->cam, c);
    if (!sim_cache_frame(w)) {
        sim_render_draw(w);
        w->frame = w->rgba;
        GLint dw, dh, bytes;
        void *zb;
        if (!OSMesaGetDepthBuffer(w->gl, &dw, &dh, &bytes, &zb))
            return MV_FAIL(MV_ERR_DEVICE, "no OSMesa depth buffer");
        w->zbuf = zb;
    }
    w->rendered = 1;
    w->frame_step = w->steps;
    f->stamp_s = sim_time_s(w);
    f->seq = w->seq++;
    sim_postproc(w, f);
    return MV_OK;
}
