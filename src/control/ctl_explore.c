#include "control/ctl_explore.h"

#include <stdio.h>
#include <string.h>

mv_status ctl_explore(ctl_cell *cell, const explore_params *ep, recog *rec, const ctl_explore_options *o)
{
    if (!cell || !ep || !rec)
        return MV_FAIL(MV_ERR_ARG, "need a cell, a plan and a recogniser");
    if (ep->steps < 0 || cell->dof < 1 || cell->dof > MV_MAX_DOF)
        return MV_FAIL(MV_ERR_ARG, "bad plan or robot (%d steps, %d dof)", ep->steps, cell->dof);
    const int progress = o && o->progress;
    recog_reset(rec);
    ctl_report_phase(cell, "explore");
    double vel[MV_MAX_DOF];
    mv_status s = MV_OK;
    for (int t = 0; t <= ep->steps; t++) {
        if ((s = ctl_grab(cell)) != MV_OK)
            break;
        if (t == 0 && o && o->rgb_first)
            memcpy(o->rgb_first, cell->rgb, (size_t)cell->width * cell->height * 3);
        if (t == 0 && o)
            ctl_cell_copy_frame(cell, o->grey_first, o->depth_first);
        s = recog_add_frame(rec, cell->grey, cell->depth_mm, cell->width, cell->height, cell->frame.stamp_s);
        if (s != MV_OK || t == ep->steps)
            break;
        explore_action(ep, t, cell->dof, vel);
        if ((s = recog_add_action(rec, vel, cell->dof)) != MV_OK)
            break;
        if ((s = ctl_act(cell, t, vel, ep->step_s)) != MV_OK)
            break;
        if (progress && ((t + 1) % 10 == 0 || t + 1 == ep->steps))
            fprintf(stderr, "\rexplore: step %d/%d", t + 1, ep->steps);
    }
    if (progress && ep->steps > 0)
        fputc('\n', stderr);
    return s;
}
