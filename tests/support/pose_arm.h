/* A synthetic 5-joint arm for the pose servo's tests: base yaw, three pitch
 * joints (links of 0.30 and 0.25 m, then an end part of 0.15 m) and a roll
 * about the end part that carries a second point 0.10 m back along it and
 * 0.02 m off its axis (so the roll moves it), 1 m in front of a pinhole
 * camera of focal length f_px centred on (320, 240). */
#ifndef TU_POSE_ARM_H
#define TU_POSE_ARM_H

/* S: the tip as measured, `bias_m` back along the end part from the true
 * one (0: the true tip), then the second point, (u px, v px, depth mm)
 * each; dir (may be NULL): the true direction from the second point to the
 * tip, in metres. */
void tu_pose_arm(const double q[5], double f_px, double bias_m, double S[6], double dir[3]);

/* The angle between two 3-D vectors, degrees. */
double tu_angle_deg(const double a[3], const double b[3]);

#endif
