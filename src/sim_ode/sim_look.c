/* The real look (look = real): surfaces in the finishes of the customer's
 * cell instead of dense full-contrast textures. Matte black anodised
 * brackets and servos with few features (screw heads, servo horns, white
 * servo labels, a cable running along them, drawn into the bracket
 * texture); a yellow hexagonal pencil with a little printed lettering and a
 * sharpened graphite tip; a marker with a label band and a glossy black cap;
 * a chrome wrench; pliers with steel jaws and red grips; a dark table mat
 * with sparse marks; a pale wall behind the cell. Metal and gloss get
 * Blinn-Phong highlights (sim_shade.c). */
#include "sim_ode/sim_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define TEX_N SIM_TEX_N /* a tile spans 0.2 m (sim_mesh.c), 0.8 mm a texel */

static void disc(float *t, int cx, int cy, int r, float v)
{
    for (int dy = -r; dy <= r; dy++)
        for (int dx = -r; dx <= r; dx++)
            if (dx * dx + dy * dy <= r * r)
                t[((cy + dy) & (TEX_N - 1)) * TEX_N + ((cx + dx) & (TEX_N - 1))] = v;
}

static void rect(float *t, int x0, int y0, int w, int h, float v)
{
    for (int y = y0; y < y0 + h; y++)
        for (int x = x0; x < x0 + w; x++)
            t[(y & (TEX_N - 1)) * TEX_N + (x & (TEX_N - 1))] = v;
}

mv_status sim_look_textures(sim_world *w)
{
    float *t = malloc(sizeof(float) * TEX_N * TEX_N);
    uint8_t *level = malloc(4 * TEX_N * TEX_N);
    if (!t || !level) {
        free(t);
        free(level);
        return MV_FAIL(MV_ERR_NOMEM, "no memory for textures");
    }
    glGenTextures(SIM_TEX_ALL - SIM_TEX_COUNT, w->tex + SIM_TEX_COUNT);
    for (int k = SIM_TEX_COUNT; k < SIM_TEX_ALL; k++) {
        mv_rng r;
        mv_rng_seed2(&r, w->p.seed, 200 + (uint64_t)k);
        for (int i = 0; i < TEX_N * TEX_N; i++)
            t[i] = 1.0f + (float)mv_rng_range(&r, -0.02, 0.02); /* a faint grain, as paint and anodising have */
        if (k == SIM_TEX_REAL_ARM) {
            /* On black: a few screw heads (3 mm, silver), two servo horns
             * (rings 20 mm across), one white label, one cable. The shape's
             * colour is near black, so 1 here is black and 8 is bright. */
            for (int s = 0; s < 8; s++)
                disc(t, (int)mv_rng_below(&r, TEX_N), (int)mv_rng_below(&r, TEX_N), 2, 6.0f);
            for (int h = 0; h < 2; h++) {
                int cx = (int)mv_rng_below(&r, TEX_N), cy = (int)mv_rng_below(&r, TEX_N);
                disc(t, cx, cy, 12, 2.5f);
                disc(t, cx, cy, 9, 1.0f);
            }
            rect(t, (int)mv_rng_below(&r, TEX_N), (int)mv_rng_below(&r, TEX_N), 24, 12, 9.0f);
            int cy = (int)mv_rng_below(&r, TEX_N);
            for (int x = 0; x < TEX_N; x++)
                rect(t, x, cy + (int)lround(6 * sin(x * 0.05)), 1, 5, 0.6f); /* the cable, a little darker */
        } else if (k == SIM_TEX_REAL_PRINT) {
            /* A line of small lettering along one stretch of the tile. */
            for (int c = 0; c < 14; c++)
                rect(t, 20 + 7 * c, 120 + (int)mv_rng_below(&r, 2), 4 + (int)mv_rng_below(&r, 2),
                     6 + (int)mv_rng_below(&r, 3), 0.15f);
        } else if (k == SIM_TEX_REAL_LABEL) {
            /* The marker's label band: white, with a line of print and a stripe. */
            rect(t, 0, 100, TEX_N, 40, 0.35f);
            for (int c = 0; c < 20; c++)
                rect(t, 10 + 9 * c, 150, 5, 7, 0.1f);
        } else if (k == SIM_TEX_REAL_MAT) {
            /* A cutting mat: a faint 10 cm grid and a few marks. */
            for (int x = 0; x < TEX_N; x += TEX_N / 2) {
                rect(t, x, 0, 2, TEX_N, 1.25f);
                rect(t, 0, x, TEX_N, 2, 1.25f);
            }
            for (int m = 0; m < 5; m++)
                disc(t, (int)mv_rng_below(&r, TEX_N), (int)mv_rng_below(&r, TEX_N), 2 + (int)mv_rng_below(&r, 3),
                     0.6f);
        }
        /* Brightness above 1 lights a dark shape: store v / 9 and let the
         * shape's colour carry 9x (see sim_look_part). */
        if (k == SIM_TEX_REAL_ARM)
            for (int i = 0; i < TEX_N * TEX_N; i++)
                t[i] /= 9.0f;
        sim_texture_upload(w->tex[k], t, level);
    }
    free(t);
    free(level);
    return glGetError() == GL_NO_ERROR ? MV_OK : MV_FAIL(MV_ERR_DEVICE, "GL error making the real textures");
}

static void finish(sim_shape *s, float r, float g, float b, int tex, float spec, float shininess)
{
    s->rgb[0] = r;
    s->rgb[1] = g;
    s->rgb[2] = b;
    s->tex = tex;
    s->spec = spec;
    s->shininess = shininess;
}

void sim_look_part(int part, sim_tool tool, sim_shape_list *l)
{
    if (part != SIM_PART_TOOL) {
        /* Black anodised aluminium and black servos, a little sheen. The
         * bracket texture's base is 1/9, so the colour is 9x the black. */
        for (int i = 0; i < l->n; i++)
            finish(&l->s[i], 0.63f, 0.63f, 0.68f, SIM_TEX_REAL_ARM, 0.25f, 20.0f);
        return;
    }
    switch (tool) {
    case SIM_TOOL_PENCIL:
        /* Yellow paint with lettering, hexagonal; the cone is bare wood
         * ending in graphite. */
        finish(&l->s[0], 0.95f, 0.78f, 0.10f, SIM_TEX_REAL_PRINT, 0.3f, 30.0f);
        l->s[0].sides = 6;
        finish(&l->s[1], 0.85f, 0.68f, 0.48f, SIM_TEX_REAL_PLAIN, 0.0f, 1.0f);
        if (l->n < SIM_MAX_SHAPES) {
            sim_shape g = l->s[1];
            /* The last 3 mm of the cone (radius 1.3 -> 0.7 mm) is graphite. */
            double len = g.size[2], cut = 0.003;
            g.size[0] = 0.0007 + (0.0035 - 0.0007) * cut / len;
            g.size[2] = cut;
            for (int i = 0; i < 3; i++)
                g.pose.p[i] += g.pose.R[3 * i + 2] * 0.5 * (len - cut);
            finish(&g, 0.18f, 0.18f, 0.19f, SIM_TEX_REAL_PLAIN, 0.6f, 40.0f);
            l->s[l->n++] = g;
        }
        break;
    case SIM_TOOL_MARKER:
        finish(&l->s[0], 0.92f, 0.92f, 0.90f, SIM_TEX_REAL_LABEL, 0.3f, 30.0f);
        for (int i = 1; i < l->n; i++)
            finish(&l->s[i], 0.06f, 0.06f, 0.07f, SIM_TEX_REAL_PLAIN, 0.9f, 80.0f); /* glossy cap */
        break;
    case SIM_TOOL_WRENCH:
        for (int i = 0; i < l->n; i++)
            finish(&l->s[i], 0.55f, 0.56f, 0.58f, SIM_TEX_REAL_PLAIN, 1.0f, 60.0f); /* chrome */
        break;
    case SIM_TOOL_PLIERS:
        for (int i = 0; i < l->n; i++) {
            int grip = l->s[i].rgb[0] > 0.75f && l->s[i].rgb[1] < 0.3f;
            if (grip)
                finish(&l->s[i], 0.80f, 0.12f, 0.10f, SIM_TEX_REAL_PLAIN, 0.2f, 15.0f);
            else
                finish(&l->s[i], 0.62f, 0.63f, 0.66f, SIM_TEX_REAL_PLAIN, 0.8f, 50.0f); /* steel */
        }
        break;
    default:
        break;
    }
}

void sim_look_static(sim_static *s, int is_table)
{
    if (is_table)
        finish(&s->shape, 0.22f, 0.30f, 0.26f, SIM_TEX_REAL_MAT, 0.05f, 8.0f);
    else
        s->shape.tex = SIM_TEX_REAL_PLAIN; /* clutter keeps its colour, loses its dense texture */
}
