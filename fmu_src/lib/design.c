#include "design.h"

#include <math.h>
#include <stdio.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* Bounds are compared with this slack in the user's favour, so that a p or q computed in
 * another language as exactly the bound is not refused for a rounding difference. */
static const double SLACK = 1e-12;

double ism_p_min(double d1_bar, double d2_bar) { return 1.0 - (1.0 - d2_bar) / (1.0 + d1_bar); }
double ism_q_max(double d1_bar, double d2_bar) { return (1.0 - d2_bar) / (1.0 + d1_bar); }
double ism_R_low(double R, double p, double y_R_d) { return 2.0 * R / (1.0 - p) - y_R_d * R; }

bool ism_check_path_radius(double R_hat_min, int segment, double R, double p, double y_R_d,
                           char *message, size_t size) {
    double R_low = ism_R_low(R, p, y_R_d);
    if (R_hat_min < R_low - SLACK) {
        snprintf(message, size,
                 "eq. (10) minimum path radius violated: segment %d has |R_hat| = %g m, below "
                 "R_low = %g m (R = %g, p = %g, (y/R)_d = %g)",
                 segment, R_hat_min, R_low, R, p, y_R_d);
        return false;
    }
    return true;
}

bool ism_check_design(const IsmDesign *d, char *message, size_t size) {
    if (1.0 - d->d2_bar < 0.5 * (1.0 + d->d1_bar) - SLACK) {
        snprintf(message, size,
                 "eq. (19) admissible disturbances violated: need (1 - d2_bar) >= 0.5 (1 + d1_bar), "
                 "got d1_bar = %g, d2_bar = %g (for d1_bar = %g, d2_bar must be <= %g).",
                 d->d1_bar, d->d2_bar, d->d1_bar, 1.0 - 0.5 * (1.0 + d->d1_bar));
        return false;
    }
    double p_min = ism_p_min(d->d1_bar, d->d2_bar);
    if (d->p < p_min - SLACK || d->p >= 1.0) {
        snprintf(message, size, "eq. (13) p range violated: p = %g, admissible %.6g <= p < 1.", d->p,
                 p_min);
        return false;
    }
    double q_max = ism_q_max(d->d1_bar, d->d2_bar);
    if (d->q < p_min - SLACK || d->q > q_max + SLACK) {
        snprintf(message, size, "eq. (18) q range violated: q = %g, admissible %.6g <= q <= %.6g.",
                 d->q, p_min, q_max);
        return false;
    }
    return true;
}

bool ism_check_q_at_least_p(const IsmDesign *d, char *message, size_t size) {
    if (d->q >= d->p - SLACK) return true;
    double q_max = ism_q_max(d->d1_bar, d->d2_bar);
    char no_q_left[160] = "";
    if (d->p > q_max + SLACK) {
        snprintf(no_q_left, sizeof no_q_left,
                 ", and no q is left: p is above q_max = %.6g of eq. (18), choose p <= %.6g", q_max,
                 q_max);
    }
    snprintf(message, size,
             "q = %g < p = %g%s; the invariance proof needs sigma >= 0 on Gamma2 = 0, and "
             "sigma = (q - p)(y/R)_d < 0 at its corner with L2 = 0 "
             "(docs/design.md, \"Theorem 1: the missing condition q >= p\"). "
             "Set allow_q_below_p = true to run the paper's conditions alone; "
             "S is then not invariant.",
             d->q, d->p, no_q_left);
    return false;
}

bool ism_in_S(const IsmDesign *d, double y_tilde, double theta_tilde) {
    double y = y_tilde / d->R;
    if (fabs(y) > d->y_R_d || fabs(theta_tilde) > M_PI / 2.0) return false;
    double base = -2.0 + d->y_R_d * (1.0 - d->p) + 2.0 * cos(theta_tilde);
    double gamma1 = base - y * (1.0 - d->p);
    double gamma2 = base + y * (1.0 - d->p);
    if (theta_tilde >= 0.0 && gamma1 < 0.0) return false;
    if (theta_tilde <= 0.0 && gamma2 < 0.0) return false;
    return true;
}
