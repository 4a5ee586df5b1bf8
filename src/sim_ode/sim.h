/* The simulated world: ODE WidowX arms (the controlled one and an optional
 * distractor), a table and clutter, rendered offscreen with OSMesa by an
 * SR300-like RGB-D camera that may be handheld.
 *
 * Two faces:
 *  - what a real robot and camera would give (sim_set_velocity, sim_step,
 *    sim_render's rgb, grey and depth), which the sim drivers expose;
 *  - ground truth (sim_gt_*, the label image), for evaluation and tests only.
 *    Nothing on the control path may call sim_gt_* or read labels.
 *
 * Everything random comes from the seed in sim_params: the same parameters and
 * the same sequence of calls give the same bytes on one machine.
 * All memory is taken in sim_create; sim_set_velocity, sim_step and sim_render
 * allocate nothing. Coordinates: metres, world frame with the controlled arm's
 * base at the origin and z up; camera frame x right, y down, z forward. */
#ifndef MV_SIM_H
#define MV_SIM_H

#include <stdint.h>

#include "common/mv_status.h"

#define SIM_ARM_JOINTS 5   /* waist, shoulder, elbow, wrist pitch, wrist roll */
#define SIM_MAX_ARMS 2     /* 0: the controlled arm, 1: the distractor */
#define SIM_MAX_CLUTTER 16
#define SIM_MAX_BLUR 8      /* renders integrated into one frame at most */

typedef enum { SIM_TOOL_NONE, SIM_TOOL_PENCIL, SIM_TOOL_MARKER, SIM_TOOL_WRENCH, SIM_TOOL_PLIERS } sim_tool;
typedef enum { SIM_CAM_IDEAL, SIM_CAM_SR300, SIM_CAM_D435 } sim_cam_profile;
typedef enum { SIM_SERVO_VELOCITY, SIM_SERVO_POSITION } sim_servo_model;
typedef enum { SIM_LOOK_TEXTURED, SIM_LOOK_REAL } sim_look;

/* Body parts of one arm, in kinematic order. */
typedef enum {
    SIM_PART_BASE = 0,      /* fixed to the table */
    SIM_PART_SHOULDER,      /* turns with the waist joint */
    SIM_PART_UPPER_ARM,     /* shoulder joint */
    SIM_PART_FOREARM,       /* elbow joint */
    SIM_PART_WRIST,         /* wrist pitch joint */
    SIM_PART_HAND,          /* wrist roll joint: gripper body */
    SIM_PART_FINGER_L,
    SIM_PART_FINGER_R,
    SIM_PART_TOOL,          /* the held tool, when there is one */
    SIM_PART_COUNT
} sim_part;

/* Label image values: which surface a pixel shows. */
enum {
    SIM_LABEL_BACKGROUND = 0,
    SIM_LABEL_TABLE = 1,
    SIM_LABEL_CLUTTER = 2,            /* CLUTTER + i for clutter object i, i < SIM_MAX_CLUTTER */
    SIM_LABEL_ARM0 = 32,              /* SIM_LABEL_ARM0 + arm * SIM_LABEL_ARM_STRIDE + part */
    SIM_LABEL_ARM_STRIDE = 16,
};
static inline int sim_label_arm(uint8_t label)   /* -1 when not on an arm */
{
    return label >= SIM_LABEL_ARM0 && label < SIM_LABEL_ARM0 + SIM_MAX_ARMS * SIM_LABEL_ARM_STRIDE
               ? (label - SIM_LABEL_ARM0) / SIM_LABEL_ARM_STRIDE : -1;
}
static inline int sim_label_part(uint8_t label)  /* a sim_part, or -1 when not on an arm */
{
    return sim_label_arm(label) < 0 ? -1 : (label - SIM_LABEL_ARM0) % SIM_LABEL_ARM_STRIDE;
}

typedef struct {
    double base[3];             /* m, world position of the base */
    double yaw_deg;             /* rotation of the base about z */
    double joints[SIM_ARM_JOINTS]; /* initial angles, rad */
    sim_tool tool;
    int amputate;               /* 0, 1 (hand, fingers and tool removed) or 2 (wrist too) */
    double act_noise;           /* multiplicative std on each commanded joint velocity */
    double act_noise_abs;       /* additive std on each commanded joint velocity, rad/s */
    /* How the joints are driven. velocity: ideal velocity motors (today's).
     * position: Dynamixel-like servos, each following a goal position
     * (sim_set_goal) with a proportional controller, a deadband and gear
     * backlash, under gravity. The fields below are NaN until
     * sim_params_resolve gives them the model's values; a number is kept. */
    sim_servo_model servo_model;
    double command_hz;          /* goal updates a second (the driver's rate) */
    double servo_gain;          /* 1/s: motor speed = gain * goal error, up to the servo's no-load speed */
    double deadband_deg;        /* errors this small are not corrected */
    double backlash_deg;        /* gear play between motor and link */
    double command_latency_ms;  /* a goal takes effect this long after it is sent */
} sim_arm_params;

typedef struct {
    int width, height;          /* pixels */
    double fx, fy, cx, cy;      /* pixels (pinhole, no distortion) */
    double eye[3], target[3], up[3]; /* m, world: nominal pose */
    double shake_rot_deg;       /* per-frame handheld jitter, rotation std */
    double shake_trans_mm;      /* per-frame handheld jitter, translation std */
    double drift_rot_deg;       /* per-frame random-walk step of the pose, rotation std */
    double drift_trans_mm;      /* per-frame random-walk step of the pose, translation std */
    double pixel_noise;         /* grey levels, std, added to rgb and grey */
    double depth_noise_mm;      /* std before quantisation to whole millimetres */
    double near_m, far_m;       /* depth range; outside it depth reads 0 */
    /* A real RGB-D camera's artefacts (scenarios/README.md gives units and
     * sources). The profile sets every field below that is NaN when the
     * world is created (sim_params_resolve); a field given a number keeps
     * it. The ideal profile sets them all to 0: today's camera, byte for byte. */
    sim_cam_profile profile;
    double depth_noise_per_m2;  /* mm: depth std = depth_noise_mm + this * (z / 1 m)^2 */
    double depth_edge_px;       /* band without depth beside steps > 20 mm, background side (+u; < 0: -u) */
    double depth_min_width_px;  /* image structures narrower than this give no depth */
    double depth_flying;        /* fraction of silhouette pixels given a depth between the two sides */
    double depth_dropout;       /* fraction of pixels without depth, in blobs */
    double depth_dark_loss;     /* probability that a dark or specular pixel has no depth */
    double depth_offset_px[2];  /* du, dv: depth image shifted against colour, whole pixels */
    double fps;                 /* Hz, the camera's own clock; 0: a frame of the world as it is now */
    double latency_ms;          /* middle of exposure to delivery */
    double exposure_ms;         /* motion blur: the image integrates the scene over this */
    double rolling_shutter_ms;  /* first to last row start; 0: global shutter */
    double drop_rate;           /* fraction of frames lost */
    double gain_flicker;        /* per-frame std of the global brightness gain */
    double vignetting;          /* fractional brightness fall-off at the corners */
    int blur_samples;           /* renders integrated per frame when exposure or rolling shutter > 0 */
} sim_camera_params;

typedef struct {
    uint64_t seed;
    int clutter;                /* number of static textured objects, <= SIM_MAX_CLUTTER */
    double light_dir[3];        /* direction the light shines from (world, need not be unit) */
    double ambient;             /* 0..1 */
    double physics_dt_s;        /* ODE step */
    sim_camera_params camera;
    sim_arm_params arm;         /* arm 0, the controlled one */
    int distractor;             /* 1: a second identical arm, arm 1, in the scene */
    sim_arm_params distractor_arm;
    uint64_t distractor_seed;   /* its own random moves */
    double distractor_amplitude;/* rad/s bound of its random joint velocities */
    sim_look look;              /* textured: dense full-contrast textures (today's); real: the cell's finishes */
    int shadows;                /* 1: the light casts shadows (shadow mapping) */
} sim_params;

/* The REPLAB cell with an SR300 (see scenarios/README.md for the values);
 * the camera profile is ideal and the servos velocity motors. */
void sim_params_default(sim_params *p);
/* Give every camera artefact and servo field that is NaN its profile's or
 * servo model's value (sim_create does this on its copy). */
void sim_params_resolve(sim_params *p);

typedef struct sim_world sim_world;

/* Checks the parameters (MV_ERR_ARG with a message naming the field) and
 * builds the world, the GL context and every buffer. */
mv_status sim_create(const sim_params *p, sim_world **out);
void sim_destroy(sim_world *w); /* accepts NULL */

const sim_params *sim_get_params(const sim_world *w);
/* Controllable joints of an arm: SIM_ARM_JOINTS - amputate (0 if no such arm). */
int sim_arm_dof(const sim_world *w, int arm);
/* Velocity bound of joint j of an arm, rad/s. */
double sim_joint_vel_limit(const sim_world *w, int arm, int j);

/* Command joint velocities (dof values) for the next sim_step. Actuation noise
 * is drawn here, once per command. An arm that is commanded is no longer
 * autonomous. */
mv_status sim_set_velocity(sim_world *w, int arm, const double *vel_rad_s);
/* Let an arm pick its own uniform random velocities in [-amplitude, amplitude]
 * at every sim_step (the distractor starts this way, from distractor_seed),
 * nudged toward its initial pose (-0.3/s times the offset, then clipped to
 * the amplitude) so it wanders about the pose instead of drifting off to its
 * stops. Its moves depend only on its seed and its own state. */
mv_status sim_set_autonomous(sim_world *w, int arm, double amplitude_rad_s);
/* Advance the physics by step_s seconds, rounded to a whole number of
 * physics steps (physics_dt_s); step_s in [0, 60]. */
mv_status sim_step(sim_world *w, double step_s);
/* Simulated time since creation, s. */
double sim_time_s(const sim_world *w);
/* The arm's actual joint angles, rad, dof values (for tests and emulated
 * hardware). */
void sim_get_joints(const sim_world *w, int arm, double *q_rad);
/* The velocity the arm's joints actually received at the last command, after
 * actuation noise and clamping to the velocity bound, rad/s, dof values (for
 * tests). */
void sim_get_applied_velocity(const sim_world *w, int arm, double *vel_rad_s);

/* One rendered frame into caller-owned buffers of width*height pixels (rgb:
 * 3 bytes a pixel). Any pointer may be NULL to skip that output. The handheld
 * camera's pose for this frame is drawn first. */
typedef struct {
    uint8_t *rgb;
    uint8_t *grey;
    uint16_t *depth_mm;  /* 0 = no reading */
    uint8_t *label;      /* ground truth: SIM_LABEL_* values */
    double stamp_s;      /* simulated time of the frame (with fps > 0: the middle of its exposure) */
    uint64_t seq;        /* frame number, from 0 (with fps > 0: the camera clock's tick) */
} sim_frame;
/* With fps = 0 the frame shows the world as it is now. With fps > 0 it is
 * the newest frame the camera has delivered (taken on its own clock,
 * latency_ms after the middle of its exposure, some lost at drop_rate):
 * when none has come since the last call, simulated time runs on (the arms
 * keep their commands) until one does, as a blocking grab would. */
mv_status sim_render(sim_world *w, sim_frame *f);
/* Frames the camera has lost to drop_rate so far (not those a slow reader
 * skipped; those show as gaps in seq). */
uint64_t sim_frames_dropped(const sim_world *w);

/* Swaps the tool held by an arm (a tool change mid-run: scenario key
 * [robot] tool_change_at_step): its shape and look, the fingers' grip, the
 * end-effector point (sim_gt_ee) and region follow from the next render.
 * MV_ERR_ARG for an arm that does not exist or is amputated. */
mv_status sim_set_tool(sim_world *w, int arm, sim_tool tool);

/* Position servos (servo_model = position): the goal angles, rad, dof
 * values, that the arm's servos follow from command_latency_ms on. */
mv_status sim_set_goal(sim_world *w, int arm, const double *goal_rad);
/* The servos' motor-side angles, rad (the link lags them within the
 * backlash); the joints themselves when servo_model = velocity. */
void sim_get_motor(const sim_world *w, int arm, double *q_rad);

/* ---- ground truth: evaluation and tests only -------------------------------
 * All of these refer to the current physical state and the camera pose of the
 * last sim_render. */

typedef struct {
    double world[3];  /* m */
    double cam[3];    /* m, camera frame */
    double u, v;      /* pixels */
    double depth_m;   /* camera z */
} sim_point;

/* The true end-effector point: the tool tip; with no tool, between the
 * fingertips; when amputated, the end of the last link. */
mv_status sim_gt_ee(const sim_world *w, int arm, sim_point *out);
/* The same point where the last frame shows it: the arm's pose at the
 * middle of that frame's exposure (= sim_gt_ee when fps = 0). */
mv_status sim_gt_ee_frame(const sim_world *w, int arm, sim_point *out);
/* Whether a label belongs to the end-effector region (the whole tool; with no
 * tool, hand and fingers; when amputated, the last link) or to the body of an arm. */
int sim_gt_label_is_ee(const sim_world *w, int arm, uint8_t label);
int sim_gt_label_is_body(const sim_world *w, int arm, uint8_t label);
/* The label the last render shows at pixel (u, v) (nearest pixel;
 * background outside the image). Never logs. */
uint8_t sim_gt_label_at(const sim_world *w, double u, double v);
/* The whole label image of the last render, width*height bytes. */
mv_status sim_gt_labels(const sim_world *w, uint8_t *label);
/* Project a world point with the last render's camera. */
void sim_gt_project(const sim_world *w, const double world[3], sim_point *out);
/* The world point seen at pixel (u, v) of the last render (the nearest
 * pixel's noise-free depth along the ray through (u, v)); MV_ERR_STATE,
 * not logged, where the pixel shows nothing. */
mv_status sim_gt_backproject(const sim_world *w, double u, double v, double world[3]);

/* A point fixed to whatever it lies on (an arm part, or the static scene), so
 * its true image motion can be followed from frame to frame. */
typedef struct {
    int arm, part;       /* -1, -1 for the static scene */
    double local[3];     /* m, in that part's frame (world for the static scene) */
} sim_anchor;
mv_status sim_gt_anchor_at(const sim_world *w, double u, double v, sim_anchor *out);
/* Where the anchored point is now, seen by the last render's camera. */
void sim_gt_anchor_project(const sim_world *w, const sim_anchor *a, sim_point *out);
/* The pose of an arm part: position (m) and row-major rotation, world frame.
 * MV_ERR_ARG when the part does not exist (amputated, or no tool); that
 * answer is not logged, so callers may ask. The frame is that of the rigid
 * body carrying the part (its centre of mass): fingers and tool share the
 * hand's frame, the base is the arm's base frame. Either pointer may be NULL. */
mv_status sim_gt_part_pose(const sim_world *w, int arm, int part, double pos[3], double rot[9]);

#endif
