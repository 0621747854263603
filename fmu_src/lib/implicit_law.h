/* The implicit (Acary-Brogliato) sampled iSM law: the set-valued sign of eq. (8) evaluated at
 * the next sample through a one-step model of the loop (docs/implicit-law.md). Python
 * reference: ism_controller/implicit_law.py. */
#ifndef IMPLICIT_LAW_H
#define IMPLICIT_LAW_H

#include <stdbool.h>
#include <stddef.h>

/* Internal to the FMU binary: see the visibility note in fmu_core.h. */
#if defined(__GNUC__)
#pragma GCC visibility push(hidden)
#endif

/* Most bisection steps of the one-step inclusion: the bracket [-v/R, v/R] shrinks to
 * 2 (v/R) 2^-IMPLICIT_MAX_ITERATIONS, below the resolution of a double near v/R. */
#define IMPLICIT_MAX_ITERATIONS 64

/* sigma of eq. (9) at the next sample predicted by the nominal model (d1 = d2 = 0, the turn
 * rate u held over h) in the Frenet frame of the current segment: the vehicle at
 * (0, y_tilde) with heading theta_tilde, the segment the line y = 0 (k = 0) or the circle of
 * curvature k > 0 about (0, 1/k) turning towards +y. u = sgn omega. */
double implicit_sigma_next(double y_tilde, double theta_tilde, double k, double u, double v,
                           double h, double R, double q);

/* The turn rate omega in [-v/R, v/R] of the one-step inclusion
 *     u in (v/R) Sgn(sigma_next(u)),   omega = sgn u,
 * (Sgn the set-valued sign): u = +-v/R where sigma_next cannot be brought to 0 within the
 * bounds, else the root of sigma_next, by bisection. kappa is the current segment's signed
 * curvature, sgn its sign convention (+1 on lines). Returns false, with a message, where the
 * prediction is not a finite number. */
bool implicit_omega(double y_tilde, double theta_tilde, double kappa, double sgn, double R,
                    double v, double q, double h, double *omega, char *message, size_t size);

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#endif
