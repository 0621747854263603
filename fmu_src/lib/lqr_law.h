/* LQR on the path-frame error model (docs/rivals.md, "LQR"): the errors x = (e_y, e_psi) of
 * geometric_laws.h linearised at the nearest point's curvature kappa,
 *     e_y'   = v e_psi,
 *     e_psi' = u - v kappa^2 e_y,          omega = v kappa_preview + u,
 * i.e. A = [[0, v], [-v kappa^2, 0]], B = [0, 1]^T, and u = -K x with K = B'P/r_u from the
 * stabilising solution P of the continuous algebraic Riccati equation
 *     A'P + PA - P B B' P / r_u + Q = 0,   Q = diag(q_y, q_psi).
 * For this A and B the equation has a closed form (solved in lqr_gains), so the FMU computes
 * the gains for each segment's curvature itself, with no solver and no Python. Python
 * reference: ism_controller/lqr_law.py. */
#ifndef LQR_LAW_H
#define LQR_LAW_H

/* Internal to the FMU binary: see the visibility note in fmu_core.h. */
#if defined(__GNUC__)
#pragma GCC visibility push(hidden)
#endif

typedef struct {
    double k_y, k_psi; /* u = -(k_y e_y + k_psi e_psi) */
} LqrGains;

/* Gains for speed v >= 0 and curvature kappa, weights q_y > 0, q_psi >= 0, r_u > 0. With
 * P = [[p1, p2], [p2, p3]] the (1,1), (2,2) entries of the equation give
 *     p2 = r_u q_y / (r_u v kappa^2 + sqrt((r_u v kappa^2)^2 + r_u q_y))   (the root > 0,
 *          written without the cancellation of -r_u v kappa^2 + sqrt(...)),
 *     p3 = sqrt(r_u (q_psi + 2 v p2)),
 * and K = (p2, p3)/r_u; p1 = p3 (kappa^2 + p2/(r_u v)) from the (1,2) entry makes P > 0. */
LqrGains lqr_gains(double v, double kappa, double q_y, double q_psi, double r_u);

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#endif
