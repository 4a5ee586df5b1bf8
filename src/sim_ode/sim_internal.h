/* Insides of the simulated world, shared by the files of src/sim_ode only.
 * The world owns everything: ODE objects, the GL context and its buffers, the
 * random streams. */
#ifndef MV_SIM_INTERNAL_H
#define MV_SIM_INTERNAL_H

#include <stdint.h>

#include <ode/ode.h>
#include <GL/osmesa.h>

#include "common/mv_rng.h"
#include "sim_ode/sim.h"

/* ---- small rigid transforms (sim_math.c) ------------------------------- */
/* world = R * local + p, R row-major. */
typedef struct {
    double R[9];
    double p[3];
} sim_pose;

void sim_pose_identity(sim_pose *t);
void sim_pose_mul(const sim_pose *a, const sim_pose *b, sim_pose *out); /* a * b */
void sim_pose_apply(const sim_pose *t, const double in[3], double out[3]);
void sim_pose_apply_inv(const sim_pose *t, const double in[3], double out[3]);
void sim_rot_axis(const double axis[3], double angle_rad, double R[9]); /* unit axis */
void sim_rot_vec(const double rv[3], double R[9]); /* rotation vector (axis * angle) */
void sim_pose_trans_rot(sim_pose *t, double x, double y, double z, const double R[9]);
void sim_mat3_mul(const double a[9], const double b[9], double out[9]);
/* Column-major 4x4 for glLoadMatrixd. */
void sim_pose_to_gl(const sim_pose *t, double m[16]);

/* ---- shapes a part is made of (sim_geom.c, sim_tools.c) ---------------- */
typedef enum { SIM_SHAPE_BOX, SIM_SHAPE_CYL } sim_shape_kind;
typedef struct {
    sim_shape_kind kind;
    sim_pose pose;      /* in the part's joint frame; a cylinder's axis is local z */
    double size[3];     /* box: full extents x y z; cyl: radius at -z end, radius at +z end, length */
    float rgb[3];
    int tex;            /* which procedural texture */
    float spec, shininess; /* Blinn-Phong highlight (look = real; 0: matte) */
    int sides;          /* cylinder facets (0: by radius); 6 makes a hexagonal pencil */
} sim_shape;

#define SIM_MAX_SHAPES 12
typedef struct {
    int n;
    sim_shape s[SIM_MAX_SHAPES];
} sim_shape_list;

enum { SIM_TEX_ARM, SIM_TEX_TOOL, SIM_TEX_TABLE, SIM_TEX_CLUTTER0, SIM_TEX_COUNT = SIM_TEX_CLUTTER0 + 4 };
/* The real look's textures (sim_look.c), made only when look = real. */
enum { SIM_TEX_REAL_ARM = SIM_TEX_COUNT, SIM_TEX_REAL_PRINT, SIM_TEX_REAL_LABEL, SIM_TEX_REAL_MAT, SIM_TEX_REAL_PLAIN,
       SIM_TEX_ALL };

void sim_shapes_add_box(sim_shape_list *l, const sim_pose *pose, double sx, double sy, double sz,
                        const float rgb[3], int tex);
void sim_shapes_add_cyl(sim_shape_list *l, const sim_pose *pose, double r0, double r1, double len,
                        const float rgb[3], int tex);
/* A box spanning the segment a -> b (its local x), with cross-section sy x sz. */
void sim_shapes_add_bar(sim_shape_list *l, const double a[3], const double b[3], double sy, double sz,
                        const float rgb[3], int tex);

/* Geometry of one arm part in its joint frame, given the tool (sim_geom.c). */
void sim_geom_part(int part, sim_tool tool, sim_shape_list *out);
/* Tool geometry in the hand's joint frame, its tip there and the gap it
 * leaves between the closed fingers (sim_tools.c). */
void sim_tool_shapes(sim_tool tool, sim_shape_list *out);
void sim_tool_tip(sim_tool tool, double tip[3]);
double sim_tool_gap_m(sim_tool tool);

/* ---- WidowX kinematics (sim_arm.c) ------------------------------------- */
#define SIM_SERVO_QUEUE 64        /* goals in flight (command_latency_ms * command_hz, bounded) */
#define SIM_WRIST_ROLL_X 0.0715   /* m, wrist pitch axis to the gripper */
#define SIM_RAIL_X 0.043          /* m, gripper rail beyond the wrist */
#define SIM_FINGER_LEN 0.035      /* m, fingers beyond the rail */

typedef struct {
    int enabled;
    sim_arm_params p;
    int dof;
    int n_bodies;                   /* moving bodies: dof (hand carries fingers and tool) */
    dBodyID body[SIM_ARM_JOINTS];   /* body j turns with joint j */
    dJointID joint[SIM_ARM_JOINTS];
    double body_com[SIM_ARM_JOINTS][3]; /* in joint frame j */
    double q0[SIM_ARM_JOINTS];      /* angles at attachment (ODE measures from there) */
    double vel_limit[SIM_ARM_JOINTS];
    double fmax[SIM_ARM_JOINTS];    /* N m, the joint motor's torque bound */
    double applied[SIM_ARM_JOINTS]; /* rad/s actually sent */
    sim_pose base;                  /* base frame in world */
    int autonomous;
    double auto_amp;
    mv_rng act_rng, auto_rng;
    int ee_part;                    /* the part the end-effector point is fixed to */
    double ee_local[3];             /* in that part's frame */
    GLuint list[SIM_PART_COUNT];    /* display lists, 0 where the part is absent */
    double bound[SIM_PART_COUNT][4]; /* a sphere holding the list's vertices: centre (body frame), radius */
    float rgb[SIM_PART_COUNT][3];
    /* position servos (servo_model = position; sim_servo.c) */
    double motor[SIM_ARM_JOINTS];   /* motor-side angle, rad */
    double goal[SIM_ARM_JOINTS];    /* the goal in effect, rad */
    double sent_goal[SIM_SERVO_QUEUE][SIM_ARM_JOINTS]; /* goals on their way, oldest first */
    double sent_at_s[SIM_SERVO_QUEUE];
    int n_sent;
} sim_arm;

/* Forward kinematics in the base frame: joint frame of each moving link. */
void sim_arm_fk(const double q[SIM_ARM_JOINTS], sim_pose frames[SIM_ARM_JOINTS]);
int sim_arm_part_present(const sim_arm *a, int part);
/* The body index carrying a part (-1: the fixed base). */
int sim_arm_part_body(int part);
mv_status sim_arm_build(sim_arm *a, dWorldID world, const sim_arm_params *p, uint64_t act_seed);
/* The end-effector point (ee_part, ee_local) for the arm's tool and amputation. */
void sim_arm_place_ee(sim_arm *a);
/* Compiles the display list of one part of arm a (sim_world.c); nothing for
 * a part that is absent or has no shapes. The GL context must be current. */
mv_status sim_world_compile_part(sim_world *w, int a, int part);
void sim_arm_get_joints(const sim_arm *a, double *q);
void sim_arm_apply(sim_arm *a);
/* Body-frame pose of a part (the frame its anchors and geometry live in). */
void sim_arm_part_pose(const sim_arm *a, int part, sim_pose *out);
/* The same from recorded body poses (one per moving body) instead of ODE's. */
void sim_arm_part_pose_from(const sim_arm *a, const sim_pose *bodies, int part, sim_pose *out);
/* Record the moving bodies' poses (n_bodies entries). */
void sim_arm_body_poses(const sim_arm *a, sim_pose *out);
/* sim_servo.c: position servos. Start them at the arm's pose; one physics
 * step of the servos (goals that arrive, motor motion, backlash, the ODE
 * motor's command) at simulated time now_s. */
void sim_servo_init(sim_arm *a);
void sim_servo_step(sim_arm *a, double now_s, double dt_s);
/* Joint-frame -> body-frame offset of a part (geometry is shifted by -com). */
void sim_arm_part_com(const sim_arm *a, int part, double com[3]);

/* ---- static scene (sim_scene.c) ---------------------------------------- */
typedef struct {
    sim_shape shape;                /* world frame */
    uint8_t label;
    GLuint list;
} sim_static;

#define SIM_MAX_STATIC (SIM_MAX_CLUTTER + 2) /* table, clutter, the wall (look = real) */

/* ---- camera (sim_camera.c) --------------------------------------------- */
typedef struct {
    sim_pose nominal;               /* world -> camera */
    sim_pose pose;                  /* world -> camera at the last render */
    double drift_rot[3], drift_trans[3];
    mv_rng rng;
} sim_cam;

void sim_camera_init(sim_cam *c, const sim_camera_params *p, uint64_t seed);
void sim_camera_next(sim_cam *c, const sim_camera_params *p);
void sim_camera_project(const sim_pose *world_to_cam, const sim_camera_params *p, const double world[3],
                        sim_point *out);
void sim_camera_gl_projection(const sim_camera_params *p, double m[16]);

/* ---- pixel noise (sim_noise.c) ----------------------------------------- */
/* Each image row takes its noise from a window of the table at a random
 * offset, so the per-pixel work is a vectorisable saturating add. */
#define SIM_PIX_TABLE (1 << 20)       /* int8 deviates, + 3 * MV_MAX_WIDTH slack */
#define SIM_DEPTH_TABLE (1 << 18)     /* float deviates, + MV_MAX_WIDTH slack */
typedef struct {
    int8_t *pix;                    /* round(N(0,1) * pixel_noise), grey levels */
    float *depth;                   /* N(0,1) * depth_noise_mm */
    mv_rng rng;
} sim_noise;

mv_status sim_noise_init(sim_noise *n, double pixel_std, double depth_std_mm, uint64_t seed);
void sim_noise_destroy(sim_noise *n);

/* ---- camera timing (sim_timing.c) ------------------------------------- */
#define SIM_HIST_LEN 1024         /* physics steps of arm poses kept for past frames (5 s at 5 ms) */

/* ---- the world --------------------------------------------------------- */
struct sim_world {
    sim_params p;
    dWorldID world;
    sim_arm arm[SIM_MAX_ARMS];
    int n_static;
    sim_static stat[SIM_MAX_STATIC];
    sim_cam cam;
    sim_noise noise;
    long long steps;
    uint64_t seq;
    /* rendering */
    OSMesaContext gl;
    uint8_t *rgba;                  /* the colour buffer GL draws into: alpha is the label */
    const uint8_t *frame;           /* the last frame's colour and labels: rgba, or cache_frame (sim_cache.c) */
    const void *zbuf;               /* Mesa's depth buffer of the last render */
    int zbytes;                     /* bytes per depth value: 2 or 4 */
    int zshift;                     /* depth bits start here in a 4-byte value */
    uint32_t zmask;                 /* and are this wide (after the shift) */
    double zmax;                    /* depth value at the far plane (= zmask) */
    int rendered;
    int simd;                       /* post-processing takes the vector kernels (sim_pixels.h) */
    GLuint tex[SIM_TEX_ALL];
    /* look = real or shadows (sim_shade.c) */
    GLuint prog, shadow_tex;
    int shadow_size;
    int shadow_done;                /* this frame's shadow map is drawn (one per frame, not per blur render) */
    GLuint shadow_fbo, static_fbo;  /* draw into shadow_tex; hold the static scene's part of it (0: none) */
    GLuint static_tex;
    int static_drawn;               /* static_fbo holds the static scene's shadow depth */
    int shadow_statics_only;        /* the shadow pass leaves the arms out (sim_cache.c's picture) */
    double light_view[16];          /* world -> light clip, column-major, with the [0, 1] bias */
    /* depth artefacts (sim_depthfx.c), when the profile asks for any */
    int depth_fx;
    float *fx_z;                    /* W*H noise-free depth, mm */
    uint8_t *fx_mask;               /* W*H flags */
    float *fx_unit;                 /* N(0,1) deviates, SIM_DEPTH_TABLE + MV_MAX_WIDTH */
    mv_rng fx_rng;                  /* per-frame seeds of the artefacts, flicker, the clock's phase */
    /* camera timing and image formation (sim_timing.c) */
    int timed;                      /* fps > 0 */
    int compose;                    /* blur, rolling shutter, flicker or vignetting: rgb is composed */
    double phase_s;                 /* the camera clock's first tick */
    long long last_tick;            /* the last frame handed out, -1 before the first */
    uint64_t dropped;               /* frames lost to drop_rate */
    uint64_t drop_seed;
    sim_pose *hist;                 /* SIM_HIST_LEN x SIM_MAX_ARMS x SIM_ARM_JOINTS body poses */
    const sim_pose *view[SIM_MAX_ARMS]; /* bodies to draw (NULL: ODE's, now) */
    int draw_only;                  /* sim_render_draw draws SIM_DRAW_ARMS or SIM_DRAW_STATIC alone (0: both) */
    int clear_depth_only;           /* and clears only the depth buffer (the colour is not read where nothing drew) */
    long long frame_step;           /* the physics step the last frame's middle shows */
    uint16_t *acc;                  /* W*H*4 sums (rgba) of the renders a row integrates */
    GLuint blur_fbo, blur_rb[2];    /* the renders other than the middle one go here, and with the kept
                                     * picture the middle one's arms too (0: to the window) */
    uint8_t *blur_rgba;             /* their box, read back: rows bottom first, box width * 4 bytes each */
    uint32_t *blur_z;               /* and its depth (24 bits, then 8 of stencil) */
    uint8_t *stat_rgba;             /* the box with the static scene alone */
    uint32_t *stat_z;
    float *vig;                     /* W gain per pixel, W*H */
    /* the untimed camera's static scene, drawn once (sim_cache.c) */
    uint8_t *cache_rgba;            /* W*H*4: the static scene alone, rows top first (NULL: not used) */
    uint8_t *cache_frame;           /* the frame: the static scene, merged with the arms in their box
                                     * (with shadows: the middle render, composed in place) */
    uint32_t *cache_z;              /* its z-buffer, as Mesa's (rows bottom first) */
    uint32_t *cache_zmix;           /* the frame's z-buffer: the static scene's, merged with the arms' in their box */
    uint8_t *cache_arm;             /* the arms' box read back, rows bottom first */
    uint32_t *cache_armz;           /* and its depth (GL_UNSIGNED_INT: 24 bits on top) */
    sim_pose cache_pose;            /* the camera pose the picture (or the last frame) was taken from */
    int cache_state;                /* SIM_CACHE_* */
    int cache_dirty[4];             /* the box of cache_frame and cache_zmix that the last frame changed */
    int cache_off;                  /* tests: always the full render */
    /* with shadows (sim_cache.c's second half) */
    int32_t *cache_texel;           /* W*H: the shadow-map texel (row * size + column) each pixel's static
                                     * surface falls in (-1: none) */
    int32_t *cache_texel_rows;      /* H*2: the least and greatest of each row's (INT32_MAX, -1: none) */
    uint32_t *cache_smap;           /* size*size: the static scene's part of the shadow map, read back */
    uint32_t *cache_fmap;           /* size*size: this frame's map, read back inside the arms' reach */
    uint32_t *cache_kmap;           /* size*size: the map shade_* are drawn under, inside kmap_rect (the
                                     * static part's outside it) */
    long shade_redrawn_px;          /* pixels of the static scene drawn again in the last frame (tests) */
    int kmap_rect[4];               /* texels (end exclusive) where cache_kmap holds it: the arms' reach
                                     * in the frame it was read (0: none) */
    uint8_t *cache_near;            /* size*size: texels within SHADE_MARGIN of a changed one (0 elsewhere) */
    uint8_t *shade_rgba;            /* W*H*4: the static scene under this frame's map, drawn in the exposure
                                     * framebuffer, rows top first */
    uint32_t *shade_z;              /* and its depth as glReadPixels gives it (24 bits on top), rows top first */
    uint8_t *pic_rgba;              /* the picture drawn there: W*H*4, rows top first */
    uint32_t *pic_z;                /* and its depth in the same form */
    uint8_t *shade_win;             /* W*H*4: the static scene under this frame's map drawn in the window, rows
                                     * top first (its depth is cache_z's) */
    int smap_read;                  /* cache_smap holds the static map */
    unsigned cache_gen;             /* counts the pictures drawn */
    float *fx_pic_z;                /* W*H: the picture's noise-free depth in mm, rows top first (depth artefacts) */
    unsigned fx_pic_gen;            /* the picture fx_pic_z is of (cache_gen) */
};

/* sim_cache.c: the untimed camera's frame from the static scene drawn once.
 * sim_cache_frame draws the frame (w->frame, w->zbuf) and returns 1, or
 * returns 0 when the full render must (first frames, a moving camera). */
enum { SIM_CACHE_NONE, SIM_CACHE_POSE, SIM_CACHE_DRAWN };
int sim_cache_wanted(const sim_world *w);
int sim_cache_shadow_wanted(const sim_world *w);
mv_status sim_cache_init(sim_world *w);
void sim_cache_destroy(sim_world *w);
int sim_cache_frame(sim_world *w);
/* With shadows, the static scene alone under this frame's shadow map (drawn
 * at shadow_views), for the real camera's exposure (sim_timing.c's
 * exposure_offscreen): w->shade_rgba and w->shade_z are the picture's
 * except inside the box `redraw` it returns, where the arms' shadow can
 * change it and the caller draws the static scene alone and reads it back
 * into them. Returns 0 when the picture cannot stand in (not drawn yet,
 * the camera moved): the caller renders whole. Call
 * sim_cache_shadow_prepare before the frame's shadow pass. */
void sim_cache_shadow_prepare(sim_world *w);
#define SIM_REDRAW_BOXES 4 /* at most this many boxes of the static scene drawn again a frame */
int sim_cache_shaded(sim_world *w, const sim_pose *const shadow_views[SIM_MAX_ARMS], int redraw[SIM_REDRAW_BOXES][4],
                     int *n_redraw);
/* sim_timing.c: draw into the exposure framebuffer, flipped in y so that its
 * rows run top down (and until sim_flipped_end). */
void sim_flipped_begin(sim_world *w);
void sim_flipped_end(sim_world *w);
/* One row of the merge, n pixels (the vector kernel when simd). */
void sim_cache_merge_row(uint8_t *out, uint32_t *oz, const uint8_t *s, const uint32_t *sz, const uint8_t *a,
                         const uint32_t *az, int n, int shift, int simd);
/* Grow b (x0, y0, x1, y1: image coordinates) by the image of the
 * bounding sphere of every arm part at the pose it is drawn at
 * (sim_part_drawn_pose); and b as whole pixels in the image with a pixel
 * of margin, end exclusive (all 0 if empty): every pixel the arms draw. */
void sim_arms_box_grow(const sim_world *w, double b[4]);
void sim_box_pixels(const sim_world *w, const double b[4], int out[4]);

/* sim_texture.c: make the procedural textures (in the current GL context). */
mv_status sim_texture_make(sim_world *w);
/* Texture images are SIM_TEX_N texels a side (a power of two: they repeat). */
#define SIM_TEX_N 256
/* Uploads a grey SIM_TEX_N² image t (values clamped to [0, 1] as they are
 * written; levels below average the unclamped values) with its mipmaps into
 * tex, repeating; t is overwritten, level is 4 SIM_TEX_N² bytes of scratch. */
void sim_texture_upload(GLuint tex, float *t, uint8_t *level);
/* sim_look.c: the real look: its textures, and the finishes of a part's
 * shapes (colours, textures, highlights; the pencil's facets and graphite). */
mv_status sim_look_textures(sim_world *w);
void sim_look_part(int part, sim_tool tool, sim_shape_list *l);
void sim_look_static(sim_static *s, int is_table);
/* sim_shade.c: the shader for look = real or shadows, and the shadow map. */
mv_status sim_shade_init(sim_world *w);
void sim_shade_destroy(sim_world *w);
void sim_shade_begin(sim_world *w); /* before drawing the scene: the shadow pass, then the program */
void sim_shade_end(sim_world *w);
/* The light's frame and the scale of its map: a world point p seen there
 * as x, y falls at texture coordinates (scale x + 0.5, scale y + 0.5). */
void sim_shade_light_uv(const sim_world *w, sim_pose *world_to_light, double *scale);
/* sim_scene.c: table and clutter, from the seed. */
mv_status sim_scene_build(sim_world *w);
/* sim_render.c */
mv_status sim_render_init(sim_world *w);
/* The pose part `part` of arm `a` is drawn at: from the bodies the current
 * render shows (w->view, set while rendering an exposure), else ODE's now.
 * The colour pass and the shadow pass share it, so they cannot disagree. */
void sim_part_drawn_pose(const sim_world *w, int a, int part, sim_pose *out);
void sim_render_destroy(sim_world *w);
void sim_render_compile_shapes(sim_world *w, const sim_shape_list *l, const double shift[3], uint8_t label,
                               GLuint list);
/* sim_mesh.c: a sphere (centre, radius) holding every vertex that
 * sim_render_compile_shapes emits for l and shift. */
void sim_shapes_bound(const sim_shape_list *l, const double shift[3], double out[4]);
/* sim_postproc.c: noisy rgb, grey, depth and labels from the GL buffers. */
void sim_postproc(sim_world *w, sim_frame *f);
/* The noise-free camera z at a pixel of the last render, m (0 for nothing). */
double sim_render_depth_at(const sim_world *w, int x, int y);
/* sim_params.c */
mv_status sim_params_check(const sim_params *p);
/* sim_depthfx.c: the frame's depth with the camera's artefacts, from the
 * z-buffer and the colour buffer of the last render. */
void sim_depth_artefacts(sim_world *w, sim_frame *f, uint64_t seed);
/* sim_timing.c */
mv_status sim_timing_init(sim_world *w);
void sim_timing_destroy(sim_world *w);
void sim_timing_record(sim_world *w);  /* after each physics step */
mv_status sim_timing_frame(sim_world *w, sim_frame *f); /* the timed or composed frame */
/* sim_render.c: draw the scene into the GL buffers, arms from w->view;
 * only the arms or only the static scene when w->draw_only says so. */
enum { SIM_DRAW_ARMS = 1, SIM_DRAW_STATIC = 2 };
void sim_render_draw(sim_world *w);
/* Draws the arms (if arms) and the static scene (if statics, after them)
 * seen from `view` (a world-to-eye pose: the camera's, or the light's for
 * the shadow map), in the current GL state. */
void sim_draw_scene(sim_world *w, const sim_pose *view, int arms, int statics);

#endif
