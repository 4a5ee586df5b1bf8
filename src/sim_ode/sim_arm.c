/* One WidowX arm in ODE: five hinge joints driven by velocity motors with
 * bounded torque, under gravity, with stops at the joint limits. The hand
 * body carries the fingers and the tool rigidly (the gripper stays closed).
 * No collision geometry: links may pass through each other and the table,
 * which exploration with small random moves hardly ever provokes. */
#include "sim_ode/sim_internal.h"

#include <math.h>
#include <string.h>

static const double LIMIT_RAD[SIM_ARM_JOINTS] = {2.6, 1.57, 1.57, 1.75, 2.6};
static const double VEL_LIMIT_RAD_S[SIM_ARM_JOINTS] = {2.0, 2.0, 2.0, 2.0, 2.0};
static const double FMAX_NM[SIM_ARM_JOINTS] = {4.0, 6.0, 4.0, 2.0, 1.0};
static const double MASS_KG[SIM_ARM_JOINTS] = {0.25, 0.15, 0.12, 0.08, 0.12};
static const double BOX_M[SIM_ARM_JOINTS][3] = {
    {0.06, 0.06, 0.08}, {0.15, 0.035, 0.03}, {0.14, 0.03, 0.03}, {0.07, 0.035, 0.03}, {0.08, 0.07, 0.03}};
/* Centre of mass of each moving body in its joint frame. */
static const double COM_M[SIM_ARM_JOINTS][3] = {
    {0, 0, 0.08}, {0.024, 0, 0.071}, {0.071, 0, 0}, {0.036, 0, 0}, {0.04, 0, 0}};
static const double AXIS_LOCAL[SIM_ARM_JOINTS][3] = {{0, 0, 1}, {0, 1, 0}, {0, 1, 0}, {0, 1, 0}, {1, 0, 0}};
static const double LINK_OFFSET_M[SIM_ARM_JOINTS][3] = {
    {0, 0, 0}, {0, 0, 0.125}, {0.048, 0, 0.142}, {0.142, 0, 0}, {SIM_WRIST_ROLL_X, 0, 0}};

void sim_arm_fk(const double q[SIM_ARM_JOINTS], sim_pose frames[SIM_ARM_JOINTS])
{
    sim_pose prev;
    sim_pose_identity(&prev);
    for (int j = 0; j < SIM_ARM_JOINTS; j++) {
        double R[9];
        sim_rot_axis(AXIS_LOCAL[j], q[j], R);
        sim_pose step;
        sim_pose_trans_rot(&step, LINK_OFFSET_M[j][0], LINK_OFFSET_M[j][1], LINK_OFFSET_M[j][2], R);
        sim_pose_mul(&prev, &step, &frames[j]);
        prev = frames[j];
    }
}

int sim_arm_part_body(int part)
{
    switch (part) {
    case SIM_PART_BASE: return -1;
    case SIM_PART_SHOULDER: return 0;
    case SIM_PART_UPPER_ARM: return 1;
    case SIM_PART_FOREARM: return 2;
    case SIM_PART_WRIST: return 3;
    default: return 4;
    }
}

int sim_arm_part_present(const sim_arm *a, int part)
{
    if (!a->enabled || part < 0 || part >= SIM_PART_COUNT)
        return 0;
    if (part == SIM_PART_TOOL && (a->p.tool == SIM_TOOL_NONE || a->p.amputate > 0))
        return 0;
    return sim_arm_part_body(part) < a->n_bodies;
}

static void to_ode_rot(const double R[9], dMatrix3 m)
{
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++)
            m[4 * i + j] = R[3 * i + j];
        m[4 * i + 3] = 0;
    }
}

mv_status sim_arm_build(sim_arm *a, dWorldID world, const sim_arm_params *p, uint64_t act_seed)
{
    a->enabled = 1;
    a->p = *p;
    a->dof = SIM_ARM_JOINTS - p->amputate;
    a->n_bodies = a->dof;
    for (int j = 0; j < a->dof; j++)
        if (fabs(p->joints[j]) > LIMIT_RAD[j])
            return MV_FAIL(MV_ERR_ARG, "initial joint %d = %g rad beyond its limit %g", j, p->joints[j],
                           LIMIT_RAD[j]);
    double yaw[9], z[3] = {0, 0, 1};
    sim_rot_axis(z, p->yaw_deg * M_PI / 180.0, yaw);
    sim_pose_trans_rot(&a->base, p->base[0], p->base[1], p->base[2], yaw);
    mv_rng_seed2(&a->act_rng, act_seed, 11);

    sim_pose frames[SIM_ARM_JOINTS];
    sim_arm_fk(p->joints, frames);
    for (int j = 0; j < a->dof; j++) {
        sim_pose fw, com;
        sim_pose_mul(&a->base, &frames[j], &fw);
        sim_pose_trans_rot(&com, COM_M[j][0], COM_M[j][1], COM_M[j][2], NULL);
        sim_pose bw;
        sim_pose_mul(&fw, &com, &bw);
        memcpy(a->body_com[j], COM_M[j], sizeof a->body_com[j]);

        a->body[j] = dBodyCreate(world);
        dMass m;
        dMassSetBoxTotal(&m, MASS_KG[j], BOX_M[j][0], BOX_M[j][1], BOX_M[j][2]);
        dBodySetMass(a->body[j], &m);
        dBodySetPosition(a->body[j], bw.p[0], bw.p[1], bw.p[2]);
        dMatrix3 R;
        to_ode_rot(bw.R, R);
        dBodySetRotation(a->body[j], R);

        a->joint[j] = dJointCreateHinge(world, 0);
        dJointAttach(a->joint[j], a->body[j], j == 0 ? 0 : a->body[j - 1]);
        dJointSetHingeAnchor(a->joint[j], fw.p[0], fw.p[1], fw.p[2]);
        double ax[3];
        for (int i = 0; i < 3; i++)
            ax[i] = fw.R[3 * i] * AXIS_LOCAL[j][0] + fw.R[3 * i + 1] * AXIS_LOCAL[j][1] +
                    fw.R[3 * i + 2] * AXIS_LOCAL[j][2];
        dJointSetHingeAxis(a->joint[j], ax[0], ax[1], ax[2]);
        a->q0[j] = p->joints[j];
        /* ODE measures the angle from the attachment pose, so the stops are shifted. */
        double lo = fmax(-LIMIT_RAD[j] - a->q0[j], -M_PI), hi = fmin(LIMIT_RAD[j] - a->q0[j], M_PI);
        dJointSetHingeParam(a->joint[j], dParamLoStop, lo);
        dJointSetHingeParam(a->joint[j], dParamHiStop, hi);
        dJointSetHingeParam(a->joint[j], dParamVel, 0.0);
        dJointSetHingeParam(a->joint[j], dParamFMax, FMAX_NM[j]);
        a->vel_limit[j] = VEL_LIMIT_RAD_S[j];
        a->fmax[j] = FMAX_NM[j];
        a->applied[j] = 0.0;
    }

    sim_arm_place_ee(a);
    return MV_OK;
}

void sim_arm_place_ee(sim_arm *a)
{
    /* The end-effector point and the part it is fixed to. */
    const sim_arm_params *p = &a->p;
    double tip[3] = {0, 0, 0};
    if (p->amputate == 0) {
        sim_tool_tip(p->tool, tip);
        a->ee_part = p->tool == SIM_TOOL_NONE ? SIM_PART_HAND : SIM_PART_TOOL;
    } else if (p->amputate == 1) {
        tip[0] = SIM_WRIST_ROLL_X;
        a->ee_part = SIM_PART_WRIST;
    } else {
        tip[0] = 0.142 + 0.016; /* the far side of the wrist-pitch drum */
        a->ee_part = SIM_PART_FOREARM;
    }
    double com[3];
    sim_arm_part_com(a, a->ee_part, com);
    for (int i = 0; i < 3; i++)
        a->ee_local[i] = tip[i] - com[i];
}

void sim_arm_part_com(const sim_arm *a, int part, double com[3])
{
    int b = sim_arm_part_body(part);
    for (int i = 0; i < 3; i++)
        com[i] = b < 0 ? 0.0 : a->body_com[b][i];
}

void sim_arm_get_joints(const sim_arm *a, double *q)
{
    for (int j = 0; j < SIM_ARM_JOINTS; j++)
        q[j] = j < a->dof ? a->q0[j] + dJointGetHingeAngle(a->joint[j]) : 0.0;
}

void sim_arm_apply(sim_arm *a)
{
    for (int j = 0; j < a->dof; j++)
        dJointSetHingeParam(a->joint[j], dParamVel, a->applied[j]);
}

void sim_arm_part_pose(const sim_arm *a, int part, sim_pose *out)
{
    int b = sim_arm_part_body(part);
    if (b < 0) {
        *out = a->base;
        return;
    }
    const dReal *pos = dBodyGetPosition(a->body[b]);
    const dReal *R = dBodyGetRotation(a->body[b]);
    for (int i = 0; i < 3; i++) {
        out->p[i] = pos[i];
        for (int j = 0; j < 3; j++)
            out->R[3 * i + j] = R[4 * i + j];
    }
}

void sim_arm_body_poses(const sim_arm *a, sim_pose *out)
{
    for (int b = 0; b < a->n_bodies; b++) {
        const dReal *pos = dBodyGetPosition(a->body[b]);
        const dReal *R = dBodyGetRotation(a->body[b]);
        for (int i = 0; i < 3; i++) {
            out[b].p[i] = pos[i];
            for (int j = 0; j < 3; j++)
                out[b].R[3 * i + j] = R[4 * i + j];
        }
    }
}

void sim_arm_part_pose_from(const sim_arm *a, const sim_pose *bodies, int part, sim_pose *out)
{
    int b = sim_arm_part_body(part);
    *out = b < 0 ? a->base : bodies[b];
}
