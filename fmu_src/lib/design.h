/* Theorems 1-2 of the paper: admissible disturbances, p and q ranges, minimum path radius,
 * and membership in the invariant set S. Mirrored by ism_controller/design.py and
 * ism_controller/invariant_set.py. */
#ifndef DESIGN_H
#define DESIGN_H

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

/* Eq. (10) on the path: R_hat_min >= R_low(R, p, y_R_d), with slack 1e-12 in the user's favour.
 * Otherwise writes which segment (index `segment`) has |R_hat| = R_hat_min, and R_low
 * (docs/design.md, Paths: eq. (10) on the user's path). BalluchiController calls it with p = 0,
 * (y/R)_d = 1, where R_low = R. */
bool ism_check_path_radius(double R_hat_min, int segment, double R, double p, double y_R_d,
                           char *message, size_t size);

/* Checks the design's eq. (19), (13), (18) in that order (eq. 10 on the path is
 * ism_check_path_radius). Returns true if all hold; otherwise writes the first violated
 * condition, with the admissible range, into `message`. */
bool ism_check_design(const IsmDesign *d, char *message, size_t size);

/* The condition Theorem 1's proof needs beyond eq. (13) and (18): q >= p, with slack 1e-12 in
 * the user's favour (docs/design.md, "Theorem 1: the missing condition q >= p"). Returns true
 * if it holds; otherwise writes why, and whether any q is left (p <= q_max), into `message`,
 * in the words of ism_controller.design.theorem1_corrected_message. */
bool ism_check_q_at_least_p(const IsmDesign *d, char *message, size_t size);

/* S as the appendix's proof uses it (eq. 11-12): |y_tilde| <= (y/R)_d R, |theta_tilde| <= pi/2,
 * Gamma1 >= 0 where theta_tilde >= 0 and Gamma2 >= 0 where theta_tilde <= 0. */
bool ism_in_S(const IsmDesign *d, double y_tilde, double theta_tilde);

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#endif
