/* The sliding-mode path-tracking law shared by IsmController and BalluchiController:
 * sigma of eq. (9) and omega of eq. (8) or, with a boundary layer phi > 0, eq. (15-16).
 * Balluchi et al. (1996) is the same law with q = 0 (paper, after eq. 9), so both FMUs run
 * this one function and differ only in their parameters and design checks. Python reference:
 * ism_controller/control_law.py. */
#ifndef CONTROL_LAW_H
#define CONTROL_LAW_H

#include "path_geometry.h"

/* Internal to the FMU binary: see the visibility note in fmu_core.h. */
#if defined(__GNUC__)
#pragma GCC visibility push(hidden)
#endif

typedef struct {
    double sigma;  /* eq. (9) */
    double omega;  /* eq. (8) for phi == 0, eq. (15-16) for phi > 0 */
} IsmLaw;

/* The law at the nearest path point `pr` (its Frenet errors y_tilde, theta_tilde, eq. 4). */
void ism_law(const Projection *pr, double R, double v, double q, double phi, IsmLaw *out);

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#endif
