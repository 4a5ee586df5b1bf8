/* Boxes and cylinders into GL display lists: positions, normals for Lambert
 * shading, and texture coordinates in metres (so the texture's grain has the
 * same physical size on every surface). Faces wind counter-clockwise seen
 * from outside, so back faces can be culled. */
#include "sim_ode/sim_internal.h"

#include <math.h>

#define SIM_TEX_PERIOD_M 0.2 /* one texture tile spans this many metres */

typedef struct {
    const sim_pose *pose;
    const double *shift;
    double uv0[2];
} emit_ctx;

static void vert(const emit_ctx *e, const double v[3], const double n[3], double s, double t)
{
    double w[3], wn[3];
    const double *R = e->pose->R;
    sim_pose_apply(e->pose, v, w);
    for (int i = 0; i < 3; i++)
        wn[i] = R[3 * i] * n[0] + R[3 * i + 1] * n[1] + R[3 * i + 2] * n[2];
    glNormal3d(wn[0], wn[1], wn[2]);
    glTexCoord2d(e->uv0[0] + s / SIM_TEX_PERIOD_M, e->uv0[1] + t / SIM_TEX_PERIOD_M);
    glVertex3d(w[0] - e->shift[0], w[1] - e->shift[1], w[2] - e->shift[2]);
}

static void box(const emit_ctx *e, const double size[3])
{
    double h[3] = {0.5 * size[0], 0.5 * size[1], 0.5 * size[2]};
    /* For each face: normal axis k with sign, in-plane axes a, b with a x b = n. */
    for (int k = 0; k < 3; k++) {
        for (int sgn = -1; sgn <= 1; sgn += 2) {
            int a = (k + 1) % 3, b = (k + 2) % 3;
            if (sgn < 0) {
                int t = a;
                a = b;
                b = t;
            }
            double n[3] = {0, 0, 0};
            n[k] = sgn;
            double c[4][3];
            const double sa[4] = {-1, 1, 1, -1}, sb[4] = {-1, -1, 1, 1};
            for (int i = 0; i < 4; i++) {
                c[i][k] = sgn * h[k];
                c[i][a] = sa[i] * h[a];
                c[i][b] = sb[i] * h[b];
            }
            const int tri[6] = {0, 1, 2, 0, 2, 3};
            for (int i = 0; i < 6; i++) {
                const double *p = c[tri[i]];
                vert(e, p, n, p[a] + 0.37 * k + 0.11 * sgn, p[b] + 0.23 * k);
            }
        }
    }
}

static void cylinder(const emit_ctx *e, const double size[3], int sides)
{
    double r0 = size[0], r1 = size[1], half = 0.5 * size[2];
    double rmax = r0 > r1 ? r0 : r1;
    int n = sides > 2 ? sides : rmax < 0.006 ? 10 : rmax < 0.02 ? 18 : 28;
    /* Side normals lean with the taper of a cone. */
    double slope = (r0 - r1) / size[2];
    double nz = slope / sqrt(1 + slope * slope), nr = 1 / sqrt(1 + slope * slope);
    double rm = 0.5 * (r0 + r1);
    for (int i = 0; i < n; i++) {
        double t0 = 2 * M_PI * i / n, t1 = 2 * M_PI * (i + 1) / n;
        double c0 = cos(t0), s0 = sin(t0), c1 = cos(t1), s1 = sin(t1);
        double p[4][3] = {{r0 * c0, r0 * s0, -half}, {r0 * c1, r0 * s1, -half},
                          {r1 * c1, r1 * s1, half}, {r1 * c0, r1 * s0, half}};
        double nn[4][3] = {{nr * c0, nr * s0, nz}, {nr * c1, nr * s1, nz}, {nr * c1, nr * s1, nz},
                           {nr * c0, nr * s0, nz}};
        double u[4] = {rm * t0, rm * t1, rm * t1, rm * t0};
        const int tri[6] = {0, 1, 2, 0, 2, 3};
        for (int k = 0; k < 6; k++)
            vert(e, p[tri[k]], nn[tri[k]], u[tri[k]], p[tri[k]][2]);
        /* Caps: a fan around the axis, one triangle per segment. */
        double up[3] = {0, 0, 1}, dn[3] = {0, 0, -1};
        double ct[3] = {0, 0, half}, cb[3] = {0, 0, -half};
        if (r1 > 0) {
            vert(e, ct, up, 0, 0);
            vert(e, p[3], up, p[3][0], p[3][1]);
            vert(e, p[2], up, p[2][0], p[2][1]);
        }
        if (r0 > 0) {
            vert(e, cb, dn, 0.5, 0.5);
            vert(e, p[1], dn, 0.5 + p[1][0], 0.5 + p[1][1]);
            vert(e, p[0], dn, 0.5 + p[0][0], 0.5 + p[0][1]);
        }
    }
}

void sim_shapes_bound(const sim_shape_list *l, const double shift[3], double out[4])
{
    /* The corners of each shape's local bounding box (a cylinder's facets
     * lie inside its circumscribed square), where vert() puts them. */
    double lo[3] = {1e9, 1e9, 1e9}, hi[3] = {-1e9, -1e9, -1e9}, pts[SIM_MAX_SHAPES * 8][3];
    int n = 0;
    for (int i = 0; i < l->n; i++) {
        const sim_shape *s = &l->s[i];
        double h[3];
        if (s->kind == SIM_SHAPE_BOX) {
            for (int k = 0; k < 3; k++)
                h[k] = 0.5 * s->size[k];
        } else {
            h[0] = h[1] = s->size[0] > s->size[1] ? s->size[0] : s->size[1];
            h[2] = 0.5 * s->size[2];
        }
        for (int c = 0; c < 8; c++, n++) {
            const double v[3] = {c & 1 ? h[0] : -h[0], c & 2 ? h[1] : -h[1], c & 4 ? h[2] : -h[2]};
            sim_pose_apply(&s->pose, v, pts[n]);
            for (int k = 0; k < 3; k++) {
                pts[n][k] -= shift[k];
                lo[k] = fmin(lo[k], pts[n][k]);
                hi[k] = fmax(hi[k], pts[n][k]);
            }
        }
    }
    double r2 = 0;
    for (int k = 0; k < 3; k++)
        out[k] = 0.5 * (lo[k] + hi[k]);
    for (int i = 0; i < n; i++) {
        double d2 = 0;
        for (int k = 0; k < 3; k++)
            d2 += (pts[i][k] - out[k]) * (pts[i][k] - out[k]);
        r2 = fmax(r2, d2);
    }
    out[3] = n ? sqrt(r2) : -1;
}

void sim_render_compile_shapes(sim_world *w, const sim_shape_list *l, const double shift[3], uint8_t label,
                               GLuint list)
{
    glNewList(list, GL_COMPILE);
    for (int i = 0; i < l->n; i++) {
        const sim_shape *s = &l->s[i];
        /* The label rides in alpha, which lighting passes through untouched
         * (see sim_render.c). */
        glColor4ub((GLubyte)lrint(255 * s->rgb[0]), (GLubyte)lrint(255 * s->rgb[1]), (GLubyte)lrint(255 * s->rgb[2]),
                   label);
        if (w->p.look == SIM_LOOK_REAL) { /* highlights; the textured look keeps its lists as they were */
            const float spec[4] = {s->spec, s->spec, s->spec, 1};
            glMaterialfv(GL_FRONT, GL_SPECULAR, spec);
            glMaterialf(GL_FRONT, GL_SHININESS, s->shininess > 128 ? 128 : s->shininess);
        }
        glBindTexture(GL_TEXTURE_2D, w->tex[s->tex]);
        emit_ctx e = {&s->pose, shift, {0.13 * i + 0.05 * s->tex, 0.29 * i}};
        glBegin(GL_TRIANGLES);
        if (s->kind == SIM_SHAPE_BOX)
            box(&e, s->size);
        else
            cylinder(&e, s->size, s->sides);
        glEnd();
    }
    glEndList();
}
