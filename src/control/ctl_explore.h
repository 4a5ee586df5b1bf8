/* The exploration loop (paper, sec. III-A and "Implementation details"): N
 * small random actions from the plan (recog/explore.h) sent to the robot,
 * every frame and every action handed to the recogniser. The only place that
 * drives the robot for self-recognition; recog itself never sees a driver. */
#ifndef MV_CONTROL_CTL_EXPLORE_H
#define MV_CONTROL_CTL_EXPLORE_H

#include "control/ctl_cell.h"
#include "recog/explore.h"
#include "recog/recog.h"

typedef struct {
    int progress;        /* 1: a progress line on stderr */
    uint8_t *rgb_first;  /* if not NULL (width*height*3): receives frame 0's RGB, for pictures */
    uint8_t *grey_first; /* if not NULL (width*height): receives frame 0's grey */
    uint16_t *depth_first; /* if not NULL (width*height): receives frame 0's depth (mm, 0 = none) */
} ctl_explore_options;

/* Grabs frame 0, then for t = 0..steps-1 sends action t and grabs frame t+1,
 * feeding recog (which it resets first). On a robot or camera fault the
 * robot is left stopped and the fault is returned (already reported).
 * Reports the "explore" phase. */
mv_status ctl_explore(ctl_cell *cell, const explore_params *ep, recog *rec, const ctl_explore_options *o);

#endif
