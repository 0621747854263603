#include "lqr_law.h"

#include <math.h>

LqrGains lqr_gains(double v, double kappa, double q_y, double q_psi, double r_u) {
    double a = r_u * v * kappa * kappa;
    double p2 = r_u * q_y / (a + sqrt(a * a + r_u * q_y));
    double p3 = sqrt(r_u * (q_psi + 2.0 * v * p2));
    return (LqrGains){.k_y = p2 / r_u, .k_psi = p3 / r_u};
}
