/* Fine-stage seeds (paper, "Implementation details": "we reinitialize
 * tracking with a grid of 15x15 points around each of the selected
 * candidates"). Grids of neighbouring candidates overlap, so a seed is
 * skipped when one is already within half a spacing of it: the stage then
 * tracks each place once. */
#include <math.h>
#include <string.h>

#include "common/mv_stop.h"
#include "recog/recog_internal.h"

/* Whether depth z at pixel (x, y) of frame 0 is the static scene's there
 * (recog/background.h); never without the background test (bg_margin 0):
 * the depth step alone cannot tell the scene from a part receding from the
 * camera (tuning seed 4 of pencil.ini). */
static int on_static(const recog *r, int x, int y, int z)
{
    return r->bg_active && bg_on_at(&r->bg, x, y, z, r->bg_tol_mm) == 1;
}

int recog_fine_seeds(recog *r, const recog_particle *coarse, int n_coarse)
{
    const int w = r->frames.width, h = r->frames.height, side = r->p.grid_side;
    const double sp = r->p.grid_spacing_px;
    /* The mask marks a square of about one spacing around each seed. */
    const int half = (int)floor(sp / 2.0 - 1e-9);
    const int margin = 2; /* keep seeds off the border where the tracker has no window */
    memset(r->grid_mask, 0, (size_t)w * (size_t)h);
    /* Candidates: the best coarse particles, each at least candidate_sep_px
     * (frame 0) from those already taken; r->order holds their indices. */
    const double sep2 = r->p.candidate_sep_px * r->p.candidate_sep_px;
    int cands = 0;
    for (int i = 0; i < n_coarse && cands < r->p.candidates; i++) {
        int far = 1;
        for (int j = 0; j < cands && far; j++) {
            double du = coarse[i].u0_px - coarse[r->order[j]].u0_px, dv = coarse[i].v0_px - coarse[r->order[j]].v0_px;
            far = du * du + dv * dv >= sep2;
        }
        if (far)
            r->order[cands++] = i;
    }
    /* Grid points behind their candidate's surface (fine_behind_noise) and
     * on the static scene's depth there are the scene behind a thin part:
     * they are flagged, to rank after the others (stage.c). A part receding
     * from the camera (a pencil seen end-on) is behind its candidate but
     * nearer than the static scene, and is not flagged. They are seeded
     * all the same, so the other particles' indices, and with them their
     * noise draws and scores, stay what they were. */
    const mv_image_u16 d0 = frame_store_depth(&r->frames, 0);
    const double behind_mm = r->p.lk.depth_gate_mm + r->p.fine_behind_noise * r->seed_noise_mm;
    int n = 0;
    for (int k = 0; k < cands; k++) {
        const int c = r->order[k];
        const double zc = coarse[c].depth0_mm;
        const int gate = r->p.fine_behind_noise > 0 && d0.data && zc > 0;
        for (int gy = 0; gy < side; gy++)
            for (int gx = 0; gx < side; gx++) {
                double u = coarse[c].u0_px + (gx - side / 2) * sp, v = coarse[c].v0_px + (gy - side / 2) * sp;
                if (u < margin || v < margin || u > w - 1 - margin || v > h - 1 - margin)
                    continue;
                int iu = (int)lround(u), iv = (int)lround(v);
                if (r->grid_mask[(size_t)iv * w + iu])
                    continue;

                for (int y = iv - half; y <= iv + half; y++)
                    for (int x = iu - half; x <= iu + half; x++)
                        if (x >= 0 && y >= 0 && x < w && y < h)
                            r->grid_mask[(size_t)y * w + x] = 1;
                int behind = 0;
                if (gate) {
                    const int z = d0.data[(size_t)iv * d0.stride + iu];
                    behind = z > 0 && z - zc > behind_mm && on_static(r, iu, iv, z);
                }
                r->fine_behind[n] = (uint8_t)behind;
                r->seed_u[n] = (float)u;
                r->seed_v[n] = (float)v;
                r->fine_parent[n] = coarse[c].track;
                n++;
            }
    }
    return n;
}

mv_status recog_fine_track(recog *r, lk_tracker *lk, trackset *ts, int frames)
{
    const trackset *cs = &r->ts[0];
    if (cs->frames < frames)
        return MV_FAIL(MV_ERR_STATE, "the coarse tracks have %d frames, the fine stage needs %d", cs->frames, frames);
    const pyr *prev = NULL, *next = NULL;
    mv_status s = frame_store_pyr(&r->frames, 0, &prev);
    for (int t = 1; s == MV_OK && t < frames && ts->n_alive > 0; t++) {
        if (mv_stop_signal())
            return MV_ERR_INTERRUPTED; /* as in stage.c */
        /* The candidates are coarse survivors: tracked in every frame. */
        for (int i = 0; i < ts->n; i++) {
            const float *u = trackset_u(cs, r->fine_parent[i]), *v = trackset_v(cs, r->fine_parent[i]);
            r->guess_du[i] = u[t] - u[t - 1];
            r->guess_dv[i] = v[t] - v[t - 1];
        }
        mv_image_u16 d = frame_store_depth(&r->frames, t);
        s = frame_store_pyr(&r->frames, t, &next);
        if (s == MV_OK)
            s = trackset_advance_guess(ts, lk, prev, next, &d, r->guess_du, r->guess_dv);
        prev = next;
    }
    return s;
}
