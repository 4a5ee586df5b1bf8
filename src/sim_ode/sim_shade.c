/* The shader used when look = real or shadows = 1 (GLSL 1.20 on OSMesa's
 * compatibility context): the same ambient plus Lambert light as the fixed
 * pipeline, a Blinn-Phong highlight from each shape's material specular and
 * shininess (both per vertex; see VS), and, with shadows, a shadow map: the
 * scene is first drawn from the light (an orthographic view along light_dir
 * over the cell) into a depth texture (through a framebuffer object; without
 * one, into the window's depth buffer and copied), and each fragment's
 * diffuse and specular light is scaled by the filtered depth comparison. The label
 * stays in alpha: the fragment's alpha is the vertex colour's. Without
 * these options nothing here runs and the fixed pipeline draws as before.
 * The shadow map is drawn once a frame, at the first of the renders its
 * exposure integrates, and reused by the others; its static part (table,
 * clutter, wall) once for the world (see shadow_depth). */
#define GL_GLEXT_PROTOTYPES 1
#include "sim_ode/sim_internal.h"

#include <GL/glext.h>
#include <math.h>
#include <string.h>

#define LIGHT_HALF_M 1.2    /* the shadow map covers 2.4 m x 2.4 m about the cell's centre; beyond it, no shadow */
#define LIGHT_DIST_M 2.0

/* Lighting is computed per vertex (the light is directional, and most
 * faces are flat boxes whose normal is constant, so the diffuse term is the
 * same as per fragment; on cylinders it is Gouraud-interpolated, as is the
 * Blinn-Phong highlight); the fragment applies texture and shadow. This
 * keeps the per-fragment work near the fixed pipeline's. */
static const char *VS =
    "#version 120\n"
    "uniform mat4 u_shadow;\n"
    "varying vec2 v_light;\n"
    "varying vec4 v_sc;\n"
    "void main() {\n"
    "  vec4 pe = gl_ModelViewMatrix * gl_Vertex;\n"
    "  vec3 n = normalize(gl_NormalMatrix * gl_Normal), l = normalize(gl_LightSource[0].position.xyz);\n"
    "  float ndl = max(dot(n, l), 0.0);\n"
    "  vec3 h = normalize(l - normalize(pe.xyz));\n"
    "  float sp = ndl > 0.0 ? pow(max(dot(n, h), 0.0), max(gl_FrontMaterial.shininess, 1.0)) : 0.0;\n"
    "  v_light = vec2(ndl, sp); v_sc = u_shadow * pe;\n"
    "  gl_TexCoord[0] = gl_MultiTexCoord0; gl_FrontColor = gl_Color;\n"
    "  gl_FrontSecondaryColor = vec4(gl_FrontMaterial.specular.rgb, 0.0);\n"
    "  gl_Position = gl_ProjectionMatrix * pe;\n"
    "}\n";

static const char *FS =
    "#version 120\n"
    "uniform sampler2D u_tex;\n"
    "uniform sampler2DShadow u_map;\n"
    "uniform float u_use_shadow, u_ambient;\n"
    "varying vec2 v_light;\n"
    "varying vec4 v_sc;\n"
    "void main() {\n"
    "  vec3 sc = v_sc.xyz / v_sc.w;\n"
    "  bool in_map = all(greaterThan(sc, vec3(0.0))) && all(lessThan(sc, vec3(1.0)));\n"
    "  float sh = u_use_shadow > 0.5 && in_map ? shadow2D(u_map, sc).r : 1.0;\n"
    "  vec3 base = gl_Color.rgb * texture2D(u_tex, gl_TexCoord[0].st).rgb;\n"
    "  vec3 c = base * (u_ambient + (1.0 - u_ambient) * v_light.x * sh) + gl_SecondaryColor.rgb * (v_light.y * sh);\n"
    "  gl_FragColor = vec4(min(c, vec3(1.0)), gl_Color.a);\n"
    "}\n";

static mv_status compile(GLenum kind, const char *src, GLuint *out)
{
    GLuint s = glCreateShader(kind);
    glShaderSource(s, 1, &src, NULL);
    glCompileShader(s);
    GLint ok = 0;
    glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char log[512] = "";
        glGetShaderInfoLog(s, sizeof log, NULL, log);
        glDeleteShader(s);
        return MV_FAIL(MV_ERR_DEVICE, "shader compile failed: %s", log);
    }
    *out = s;
    return MV_OK;
}

/* A depth-only framebuffer on texture tex; 0 if this Mesa cannot make one. */
static GLuint depth_target(GLuint tex)
{
    GLuint fb;
    glGenFramebuffers(1, &fb);
    glBindFramebuffer(GL_FRAMEBUFFER, fb);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, tex, 0);
    glDrawBuffer(GL_NONE);
    glReadBuffer(GL_NONE);
    GLenum st = glCheckFramebufferStatus(GL_FRAMEBUFFER);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    if (st != GL_FRAMEBUFFER_COMPLETE) {
        glDeleteFramebuffers(1, &fb);
        return 0;
    }
    return fb;
}

/* The shadow pass draws straight into the shadow map (no copy from the
 * window), and a second texture of the same format keeps the static
 * scene's part of it. Without framebuffer objects the pass draws
 * everything in the window and copies its depth, as before. */
static void shadow_targets(sim_world *w)
{
    const int S = w->shadow_size;
    glGenTextures(1, &w->static_tex);
    glBindTexture(GL_TEXTURE_2D, w->static_tex);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_DEPTH_COMPONENT24, S, S, 0, GL_DEPTH_COMPONENT, GL_UNSIGNED_INT, NULL);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glBindTexture(GL_TEXTURE_2D, 0);
    w->shadow_fbo = depth_target(w->shadow_tex);
    w->static_fbo = w->shadow_fbo ? depth_target(w->static_tex) : 0;
    if (!w->static_fbo) {
        if (w->shadow_fbo)
            glDeleteFramebuffers(1, &w->shadow_fbo);
        w->shadow_fbo = 0;
    }
    while (glGetError() != GL_NO_ERROR) /* a failed attempt is not an error of the set-up */
        ;
}

mv_status sim_shade_init(sim_world *w)
{
    GLuint vs, fs;
    mv_status st = compile(GL_VERTEX_SHADER, VS, &vs);
    if (st != MV_OK)
        return st;
    if ((st = compile(GL_FRAGMENT_SHADER, FS, &fs)) != MV_OK)
        return st;
    w->prog = glCreateProgram();
    glAttachShader(w->prog, vs);
    glAttachShader(w->prog, fs);
    glLinkProgram(w->prog);
    glDeleteShader(vs);
    glDeleteShader(fs);
    GLint ok = 0;
    glGetProgramiv(w->prog, GL_LINK_STATUS, &ok);
    if (!ok)
        return MV_FAIL(MV_ERR_DEVICE, "shader link failed");
    glUseProgram(w->prog);
    glUniform1i(glGetUniformLocation(w->prog, "u_tex"), 0);
    glUniform1i(glGetUniformLocation(w->prog, "u_map"), 1);
    glUniform1f(glGetUniformLocation(w->prog, "u_use_shadow"), w->p.shadows ? 1.0f : 0.0f);
    glUniform1f(glGetUniformLocation(w->prog, "u_ambient"), (float)w->p.ambient);
    glUseProgram(0);
    /* Light specular on, so the materials' highlights show. */
    const float one[4] = {1, 1, 1, 1};
    glLightfv(GL_LIGHT0, GL_SPECULAR, one);
    if (w->p.shadows) {
        const sim_camera_params *c = &w->p.camera;
        w->shadow_size = c->width < c->height ? c->width : c->height;
        glGenTextures(1, &w->shadow_tex);
        glActiveTexture(GL_TEXTURE1);
        glBindTexture(GL_TEXTURE_2D, w->shadow_tex);
        glTexImage2D(GL_TEXTURE_2D, 0, GL_DEPTH_COMPONENT24, w->shadow_size, w->shadow_size, 0, GL_DEPTH_COMPONENT,
                     GL_UNSIGNED_INT, NULL);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_MODE, GL_COMPARE_R_TO_TEXTURE);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_FUNC, GL_LEQUAL);
        glActiveTexture(GL_TEXTURE0);
        shadow_targets(w);
    }
    return glGetError() == GL_NO_ERROR ? MV_OK : MV_FAIL(MV_ERR_DEVICE, "GL error setting up the shader");
}

void sim_shade_destroy(sim_world *w)
{
    if (w->prog)
        glDeleteProgram(w->prog);
    if (w->shadow_fbo)
        glDeleteFramebuffers(1, &w->shadow_fbo);
    if (w->static_fbo)
        glDeleteFramebuffers(1, &w->static_fbo);
    if (w->static_tex)
        glDeleteTextures(1, &w->static_tex);
    if (w->shadow_tex)
        glDeleteTextures(1, &w->shadow_tex);
    w->prog = w->shadow_tex = w->shadow_fbo = w->static_fbo = w->static_tex = 0;
    w->static_drawn = 0;
}

/* World -> light frame (x, y across, z along the light's travel). */
static void light_pose(const sim_world *w, sim_pose *t)
{
    double d[3] = {w->p.light_dir[0], w->p.light_dir[1], w->p.light_dir[2]};
    double n = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    double z[3] = {-d[0] / n, -d[1] / n, -d[2] / n}, up[3] = {1, 0, 0};
    if (fabs(z[0]) > 0.9) {
        up[0] = 0;
        up[1] = 1;
    }
    double x[3] = {up[1] * z[2] - up[2] * z[1], up[2] * z[0] - up[0] * z[2], up[0] * z[1] - up[1] * z[0]};
    double xn = sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
    for (int i = 0; i < 3; i++)
        x[i] /= xn;
    double y[3] = {z[1] * x[2] - z[2] * x[1], z[2] * x[0] - z[0] * x[2], z[0] * x[1] - z[1] * x[0]};
    const double centre[3] = {0.2, 0.2, 0.05};
    double eye[3];
    for (int i = 0; i < 3; i++)
        eye[i] = centre[i] - z[i] * LIGHT_DIST_M;
    for (int j = 0; j < 3; j++) {
        t->R[j] = x[j];
        t->R[3 + j] = y[j];
        t->R[6 + j] = z[j];
    }
    for (int i = 0; i < 3; i++)
        t->p[i] = -(t->R[3 * i] * eye[0] + t->R[3 * i + 1] * eye[1] + t->R[3 * i + 2] * eye[2]);
}

/* The shadow pass's depth, in the light's view (viewport, projection and
 * state set). The light, the table, the clutter and the wall never move,
 * so their part of the map is drawn once, into static_tex; each frame
 * copies it into the map (a blit between textures of one format and size,
 * byte for byte) and draws only the arms over it. Depth-only with
 * GL_LESS, each texel ends with the least depth of the fragments that fall
 * on it, whatever their order, so the map is the one the whole scene drawn
 * at once gives. */
static void shadow_depth(sim_world *w, const sim_pose *lp)
{
    const int S = w->shadow_size;
    if (!w->shadow_fbo) {
        glClear(GL_DEPTH_BUFFER_BIT);
        sim_draw_scene(w, lp, 1, 1);
        glActiveTexture(GL_TEXTURE1);
        glBindTexture(GL_TEXTURE_2D, w->shadow_tex);
        glCopyTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, 0, 0, S, S);
        glActiveTexture(GL_TEXTURE0);
        return;
    }
    GLint prev = 0;
    glGetIntegerv(GL_FRAMEBUFFER_BINDING, &prev);
    if (!w->static_drawn) {
        glBindFramebuffer(GL_FRAMEBUFFER, w->static_fbo);
        glClear(GL_DEPTH_BUFFER_BIT);
        sim_draw_scene(w, lp, 0, 1);
        w->static_drawn = 1;
    }
    glBindFramebuffer(GL_READ_FRAMEBUFFER, w->static_fbo);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, w->shadow_fbo);
    glBlitFramebuffer(0, 0, S, S, 0, 0, S, S, GL_DEPTH_BUFFER_BIT, GL_NEAREST);
    glBindFramebuffer(GL_FRAMEBUFFER, w->shadow_fbo);
    if (!w->shadow_statics_only)
        sim_draw_scene(w, lp, 1, 0);
    glBindFramebuffer(GL_FRAMEBUFFER, (GLuint)prev);
}

void sim_shade_begin(sim_world *w)
{
    if (w->p.shadows && w->shadow_done) {
        glUseProgram(w->prog);
        return;
    }
    if (w->p.shadows) {
        w->shadow_done = 1;
        GLboolean scissor = glIsEnabled(GL_SCISSOR_TEST);
        glDisable(GL_SCISSOR_TEST);
        const int S = w->shadow_size;
        const double nr = LIGHT_DIST_M - 1.5, fr = LIGHT_DIST_M + 1.5, h = LIGHT_HALF_M;
        /* Orthographic along the light's z (forward); rows of P. */
        const double P[4][4] = {{1 / h, 0, 0, 0},
                                {0, 1 / h, 0, 0},
                                {0, 0, 2 / (fr - nr), -(fr + nr) / (fr - nr)},
                                {0, 0, 0, 1}};
        double pm[16];
        for (int r = 0; r < 4; r++)
            for (int c = 0; c < 4; c++)
                pm[4 * c + r] = P[r][c];
        sim_pose lp;
        light_pose(w, &lp);
        glViewport(0, 0, S, S);
        glMatrixMode(GL_PROJECTION);
        glPushMatrix();
        glLoadMatrixd(pm);
        glMatrixMode(GL_MODELVIEW);
        glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
        glDisable(GL_CULL_FACE);
        glDisable(GL_LIGHTING);
        glDisable(GL_TEXTURE_2D);
        glEnable(GL_POLYGON_OFFSET_FILL);
        glPolygonOffset(2.0f, 8.0f);
        shadow_depth(w, &lp);
        glDisable(GL_POLYGON_OFFSET_FILL);
        glEnable(GL_TEXTURE_2D);
        glEnable(GL_LIGHTING);
        glEnable(GL_CULL_FACE);
        glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
        glMatrixMode(GL_PROJECTION);
        glPopMatrix();
        glMatrixMode(GL_MODELVIEW);
        const sim_camera_params *c = &w->p.camera;
        glViewport(0, 0, c->width, c->height);
        if (scissor)
            glEnable(GL_SCISSOR_TEST);
        /* Camera eye -> shadow-map texture coordinates: bias * P * light * cam^-1. */
        sim_pose inv, m;
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                inv.R[3 * i + j] = w->cam.pose.R[3 * j + i];
        for (int i = 0; i < 3; i++)
            inv.p[i] = -(inv.R[3 * i] * w->cam.pose.p[0] + inv.R[3 * i + 1] * w->cam.pose.p[1] +
                         inv.R[3 * i + 2] * w->cam.pose.p[2]);
        sim_pose_mul(&lp, &inv, &m);
        double L[4][4] = {{0}};
        for (int i = 0; i < 3; i++) {
            for (int j = 0; j < 3; j++)
                L[i][j] = m.R[3 * i + j];
            L[i][3] = m.p[i];
        }
        L[3][3] = 1;
        /* The light's projection is orthographic (its last row is 0 0 0 1),
         * so the bias [-1, 1] -> [0, 1] is half each row plus half a unit
         * of translation. */
        float u[16];
        for (int r = 0; r < 4; r++)
            for (int c2 = 0; c2 < 4; c2++) {
                double v = 0;
                for (int k = 0; k < 4; k++)
                    v += P[r][k] * L[k][c2];
                if (r < 3)
                    v = 0.5 * v + (c2 == 3 ? 0.5 : 0.0);
                u[4 * c2 + r] = (float)v;
            }
        glUseProgram(w->prog);
        glUniformMatrix4fv(glGetUniformLocation(w->prog, "u_shadow"), 1, GL_FALSE, u);
    } else {
        glUseProgram(w->prog);
    }
}

void sim_shade_end(sim_world *w) { glUseProgram(0); }

void sim_shade_light_uv(const sim_world *w, sim_pose *world_to_light, double *scale)
{
    light_pose(w, world_to_light);
    *scale = 0.5 / LIGHT_HALF_M; /* u = scale * x + 0.5 (sim_shade_begin's bias * P) */
}
