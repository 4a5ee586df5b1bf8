/* Pictures of self-recognition, drawn on the first exploration frame like
 * the paper's Figs. 1, 4 and 6(c): coarse.png (coarse tracks coloured by
 * score, blue = low to green = high), fine.png (the fine-stage grids,
 * coloured the same way, candidates ringed in white), mrcp.png (the top-K in
 * green, the MRCP in red) and links.png (control points and their tracks,
 * one colour per link, each link's control point ringed with its number:
 * control/ctl_point.h numbers them from the base to the end). */
#ifndef MV_APP_RECOG_PICTURES_H
#define MV_APP_RECOG_PICTURES_H

#include <stdint.h>

#include "control/ctl_point.h"
#include "recog/recog.h"

/* rgb0: frame 0, width*height*3 (not modified). scratch: the same size.
 * Returns MV_OK or the first write error (logged). */
mv_status recog_pictures(const char *dir, const uint8_t *rgb0, uint8_t *scratch, int width, int height,
                         const recog *rec, const recog_result *res);

/* links.png alone; chosen (may be NULL): the particles of the point being
 * servoed, drawn in red. top_k: particles in a link's control point. */
mv_status recog_links_picture(const char *dir, const uint8_t *rgb0, uint8_t *scratch, int width, int height,
                              const recog *rec, const recog_result *res, int top_k, const ctl_point_set *chosen);

#endif
