/* The geometric path-tracking laws an engineer picks instead of the iSM (docs/rivals.md):
 * pure pursuit (Coulter 1992), Stanley (Hoffmann et al. 2007) and rear-wheel feedback
 * (Samson 1992), each a memoryless turn-rate law at the nearest path point of eq. (4). Each
 * returns the law's unlimited turn rate; the controller FMUs limit it to |omega| <= v/R
 * (eq. 2) with actuator_limits, the limit the plant applies, and report both. Python
 * reference: ism_controller/geometric_laws.py. */
#ifndef GEOMETRIC_LAWS_H
#define GEOMETRIC_LAWS_H

#include "path_geometry.h"

/* Internal to the FMU binary: see the visibility note in fmu_core.h. */
#if defined(__GNUC__)
#pragma GCC visibility push(hidden)
#endif

/* Below this squared distance [m^2] the pure-pursuit target is at the vehicle and the arc
 * through it is undefined; the law then steers straight (curvature 0). */
#define PURE_PURSUIT_MIN_D2 1e-18
/* Smallest 1 - kappa e_y of the rear-wheel feed-forward: the law divides by it and it vanishes
 * at the centre of curvature (e_y = Rhat), where the Frenet frame is singular. */
#define REAR_WHEEL_MIN_DENOMINATOR 1e-3

/* The path-frame errors every law here uses, unsigned (docs/design.md, "Frenet errors: sign
 * convention"): e_y = sgn y_tilde positive to the left of the path, e_psi = sgn theta_tilde =
 * wrap(theta - theta_hat), and the signed curvature kappa = 1/Rhat at s_hat. */
typedef struct {
    double e_y, e_psi, kappa;
} PathFrameError;

PathFrameError path_frame_error(const Projection *pr);

/* The look-ahead distance L_d = lookahead + lookahead_gain v (speed-scaled with gain > 0). */
double pure_pursuit_distance(double lookahead, double lookahead_gain, double v);

/* Pure pursuit: the target is the path point at arc length s_hat + L_d (wrapped on a closed
 * path, the end point beyond an open path's end); the arc from the pose through it has
 * curvature 2 sin(alpha)/d = 2 y_b/d^2 with (x_b, y_b) the target in the vehicle frame and d
 * its distance; omega = v times that curvature. Writes the target point. */
double pure_pursuit_omega(const Path *path, const Projection *pr, double x, double y,
                          double theta, double v, double distance, double *target_x,
                          double *target_y);

/* Stanley: the steering angle delta = -(e_psi + atan2(k e_y, k_soft + v)) of a kinematic
 * bicycle of wheelbase L, with the errors at the vehicle's reference point (the Dubins
 * vehicle's only point). The steering limit that corresponds to |omega| <= v/R is
 * |delta| <= atan(L/R); the turn rate is omega = v tan(delta)/L. */
double stanley_delta(const PathFrameError *e, double v, double k, double k_soft);

/* Rear-wheel feedback: omega = v kappa cos(e_psi)/(1 - kappa e_y)
 *                              - k_psi |v| e_psi - k_e v (sin(e_psi)/e_psi) e_y,
 * 1 - kappa e_y no smaller than REAR_WHEEL_MIN_DENOMINATOR. */
double rear_wheel_omega(const PathFrameError *e, double v, double k_e, double k_psi);

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#endif
