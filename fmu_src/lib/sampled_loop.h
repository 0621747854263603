/* The sampled loop's h_max (docs/sampled-loop.md, "h_max and what each number covers"): the
 * largest communication step at which the invariant sets of the design stay proved, with the
 * command held over a step (Gauss-Seidel) or over two (Jacobi). Python reference:
 * ism_controller/sampled_loop.py (h_max, s_invariance_age, layer_invariance_age). */
#ifndef SAMPLED_LOOP_H
#define SAMPLED_LOOP_H

#include <stdbool.h>
#include <stddef.h>

#include "design.h"

/* Internal to the FMU binary: see the visibility note in fmu_core.h. */
#if defined(__GNUC__)
#pragma GCC visibility push(hidden)
#endif

/* The master's ordering: the command in force is at most 1 (Gauss-Seidel) or 2 (Jacobi) steps
 * old; the value is that factor. */
typedef enum { ORDERING_GAUSS_SEIDEL = 1, ORDERING_JACOBI = 2 } Ordering;

/* Reads "gauss-seidel" or "jacobi"; otherwise writes the known names into `message`. */
bool ordering_from_name(const char *name, Ordering *ordering, char *message, size_t size);

typedef struct {
    double h_max;   /* the supremum of the covered steps: every h < h_max is; NaN outside Theorem 1 */
    double s_age;   /* h_S of (sl-hs): the command ages at which S stays invariant */
    double k_age;   /* h_K of (sl-k) for phi > 0 where K is claimed, else NaN */
    bool k_limits;  /* h_K, not h_S, gives h_max */
} SampledLimit;

/* h_max for the design `d` with speed v on a path whose smallest arc radius is R_hat_min
 * (INFINITY for lines only; every bound of docs/sampled-loop.md is worst on the tightest
 * segment), the ordering, the actuator lag tau_omega and delay delay_omega. h_max is NaN when
 * the design violates Theorems 1-2 (v > 0, eq. 10, 13, 18, 19, and q >= p unless
 * allow_q_below_p), as ism_controller.sampled_loop.h_max with check_design. */
SampledLimit sampled_h_max(const IsmDesign *d, double v, bool allow_q_below_p, double R_hat_min,
                           Ordering ordering, double tau_omega, double delay_omega);

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#endif
