/* A tool change mid-run (sim_set_tool): the parts that depend on the tool
 * (the fingers' grip and the tool itself) are compiled again, and the
 * end-effector point moves to the new tool's tip. Nothing physical changes:
 * the tool rides on the hand's body, whose mass is the gripper's. */
#include "sim_ode/sim_internal.h"

mv_status sim_set_tool(sim_world *w, int arm, sim_tool tool)
{
    if (!w || arm < 0 || arm >= SIM_MAX_ARMS || !w->arm[arm].enabled)
        return MV_FAIL(MV_ERR_ARG, "no arm %d", arm);
    sim_arm *a = &w->arm[arm];
    if (a->p.amputate)
        return MV_FAIL(MV_ERR_ARG, "arm %d is amputated: it holds no tool", arm);
    if (tool < SIM_TOOL_NONE || tool > SIM_TOOL_PLIERS)
        return MV_FAIL(MV_ERR_ARG, "unknown tool %d", (int)tool);
    const sim_camera_params *c = &w->p.camera;
    if (OSMesaGetCurrentContext() != w->gl &&
        !OSMesaMakeCurrent(w->gl, w->rgba, GL_UNSIGNED_BYTE, c->width, c->height))
        return MV_FAIL(MV_ERR_DEVICE, "OSMesaMakeCurrent failed");
    static const int parts[] = {SIM_PART_FINGER_L, SIM_PART_FINGER_R, SIM_PART_TOOL};
    for (int i = 0; i < 3; i++)
        if (a->list[parts[i]]) {
            glDeleteLists(a->list[parts[i]], 1);
            a->list[parts[i]] = 0;
        }
    a->p.tool = tool;
    if (arm == 0)
        w->p.arm.tool = tool;
    else
        w->p.distractor_arm.tool = tool;
    for (int i = 0; i < 3; i++) {
        mv_status s = sim_world_compile_part(w, arm, parts[i]);
        if (s != MV_OK)
            return s;
    }
    sim_arm_place_ee(a);
    return MV_OK;
}
