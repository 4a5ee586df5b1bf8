/* Which point of the body the servo controls (docs/results/any-point.md):
 * the MRCP (the paper's), the control point of one discovered link,
 * or the particles nearest a pixel chosen on the first frame. Each is a set
 * of self-recognition's particles that the live tracker (control/ctl_live.h)
 * follows and averages into S*, with its own batched Broyden Jacobian
 * estimated online by the servo (src/servo).
 *
 * Links are self-recognition's K-means clusters of control points
 * (recog/control_points.c), numbered from the base to the end: by how far
 * their particles moved during the exploration (the median of their
 * position variances), least first, so that link 0 moves least (nearest the
 * base) and the last link moves most (nearest the end-effector). A negative
 * number counts from the end: link:-1 is the last link, link:-2 the one
 * before it. Clusters with fewer than CTL_POINT_MIN_PARTICLES particles are
 * not numbered: too few to track. The control point of a link is the mean
 * of its best-scoring particles, at most top_k of them.
 *
 * Nothing here allocates; everything works on a recog_result. */
#ifndef MV_CONTROL_CTL_POINT_H
#define MV_CONTROL_CTL_POINT_H

#include <stddef.h>

#include "common/mv_status.h"
#include "recog/recog.h"

#define CTL_POINT_MIN_PARTICLES 3
#define CTL_POINT_MAX_LINKS 64

/* CTL_POINT_POSE is no --point: it names the 6-D steps of reach --pose
 * (control/ctl_pose.h) in the telemetry. */
typedef enum { CTL_POINT_MRCP = 0, CTL_POINT_LINK = 1, CTL_POINT_PIXEL = 2, CTL_POINT_POSE = 3 } ctl_point_kind;

typedef struct {
    ctl_point_kind kind;
    int link;        /* CTL_POINT_LINK: the link's number (< 0: from the end) */
    double u_px, v_px; /* CTL_POINT_PIXEL: the pixel on the first frame */
} ctl_point_spec;

/* "mrcp", "link:N" (N an integer, negative from the end) or "U,V" (pixels,
 * >= 0). 0 on success, -1 for anything else (out untouched). */
int ctl_point_parse(const char *s, ctl_point_spec *out);
/* The spec as parse takes it ("mrcp", "link:-1", "312.0,208.0"). */
void ctl_point_format(const ctl_point_spec *p, char *buf, size_t n);

/* One numbered link. */
typedef struct {
    int cluster;       /* recognition's K-means label */
    int n;             /* its control points */
    double motion_px;  /* sqrt of the median position variance of its particles over the exploration */
    double u0, v0;     /* its control point (mean of its best particles) on the first frame */
    double u, v;       /* and on the last frame */
} ctl_link;

/* Numbers the links of res into links[0..max) from the base to the end;
 * returns how many. top_k: particles in a control point. */
int ctl_point_links(const recog_result *res, int top_k, ctl_link *links, int max);

/* The particles a servo follows for one point. */
typedef struct {
    int n;
    float u0[RECOG_MAX_TOP_K], v0[RECOG_MAX_TOP_K]; /* on the first exploration frame */
    float u[RECOG_MAX_TOP_K], v[RECOG_MAX_TOP_K];   /* on the last (where the arm is after it) */
    int link;          /* the link's number (0..), -1 for the MRCP */
    int cluster;       /* recognition's label of that link, -1 for the MRCP */
    int tip;           /* 1: S* walks to the tip with recognition's tip direction (the MRCP) */
} ctl_point_set;

/* The particles of the point `spec` in res, at most top_k (1..RECOG_MAX_TOP_K):
 *  - MRCP: recognition's top-K, with its tip;
 *  - LINK: the link's control point (ctl_point_links);
 *  - PIXEL: the control point nearest the pixel on the first frame names the
 *    link, and that link's top_k particles nearest the pixel are the set;
 *    no control point within max_px of it (> 0; <= 0: any distance) is an
 *    error.
 * MV_ERR_ARG (with a message naming the link or the pixel) when there is no
 * such point; MV_ERR_STATE when recognition found no control points. */
mv_status ctl_point_select(const ctl_point_spec *spec, const recog_result *res, int top_k, double max_px,
                           ctl_point_set *out);

/* The telemetry id (lcmtypes/servo_step_t.lcm point_kind, point_link). */
static inline int ctl_point_kind_id(ctl_point_kind k) { return (int)k; }

#endif
