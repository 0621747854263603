/* Theorems 1-2 of the paper: admissible disturbances, p and q ranges, minimum path radius,
 * and membership in the invariant set S. Mirrored by ism_controller/design.py and
 * ism_controller/invariant_set.py. */
#ifndef ISM_DESIGN_H
#define ISM_DESIGN_H

#include <stdbool.h>
#include <stddef.h>

/* Internal to the FMU binary: see the visibility note in fmu_core.h. */
#if defined(__GNUC__)
#pragma GCC visibility push(hidden)
#endif

typedef struct {
    double R, p, q, d1_bar, d2_bar, y_R_d, phi;
} IsmDesign;

/* 1 - (1 - d2_bar)/(1 + d1_bar): lower bound of p (eq. 13) and of q (eq. 18). */
double ism_p_min(double d1_bar, double d2_bar);
/* (1 - d2_bar)/(1 + d1_bar): upper bound of q (eq. 18). */
double ism_q_max(double d1_bar, double d2_bar);
/* R_low = 2R/(1-p) - (y/R)_d R (eq. 10). */
double ism_R_low(double R, double p, double y_R_d);

/* Checks eq. (19), (13), (18), (10) in that order. Returns true if all hold; otherwise writes
 * the first violated condition, with the admissible range, into `message`. */
bool ism_check_design(const IsmDesign *d, double path_min_radius, char *message, size_t size);

/* S as the appendix's proof uses it (eq. 11-12): |y_tilde| <= (y/R)_d R, |theta_tilde| <= pi/2,
 * Gamma1 >= 0 where theta_tilde >= 0 and Gamma2 >= 0 where theta_tilde <= 0. */
bool ism_in_S(const IsmDesign *d, double y_tilde, double theta_tilde);

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#endif
