#include "implicit_law.h"
#include "path_geometry.h"
#include "scalar.h"

#include <math.h>
#include <stdio.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* sin(a)/a, 1 at a = 0; below 1e-8 the series' next term is below a double's resolution. */
static double sinc(double a) { return fabs(a) < 1e-8 ? 1.0 - a * a / 6.0 : sin(a) / a; }

double implicit_sigma_next(double y_tilde, double theta_tilde, double k, double u, double v,
                           double h, double R, double q) {
    /* The exact Dubins arc of turn rate u: the chord v h sinc(u h/2) at the mean heading. */
    double a = 0.5 * u * h;
    double chord = v * h * sinc(a);
    double x1 = chord * cos(theta_tilde + a);
    double y1 = y_tilde + chord * sin(theta_tilde + a);
    double heading = theta_tilde + u * h;
    double y_next, theta_next;
    if (k == 0.0) {
        y_next = y1;
        theta_next = wrap_angle(heading);
    } else {
        double rho = 1.0 / k;
        double dy = y1 - rho;
        y_next = rho - hypot(x1, dy);
        theta_next = wrap_angle(heading - (atan2(dy, x1) + 0.5 * M_PI));
    }
    return -y_next * (1.0 - q) / R - sign(theta_next) * (1.0 - cos(theta_next));
}

bool implicit_omega(double y_tilde, double theta_tilde, double kappa, double sgn, double R,
                    double v, double q, double h, double *omega, char *message, size_t size) {
    double u_max = v / R;
    double k = fabs(kappa);
    double f_hi = implicit_sigma_next(y_tilde, theta_tilde, k, u_max, v, h, R, q);
    double f_lo = implicit_sigma_next(y_tilde, theta_tilde, k, -u_max, v, h, R, q);
    if (!isfinite(f_hi) || !isfinite(f_lo)) {
        snprintf(message, size, "the one-step prediction of sigma is not finite (y_tilde = %g, "
                 "theta_tilde = %g, kappa = %g, h = %g)", y_tilde, theta_tilde, kappa, h);
        return false;
    }
    /* sigma_next falls as u grows (a left turn lowers y_tilde's and theta_tilde's share of
     * eq. 9): u = v/R while even it leaves sigma_next >= 0, -v/R while even it leaves <= 0. */
    double u;
    if (f_hi >= 0.0) {
        u = u_max;
    } else if (f_lo <= 0.0) {
        u = -u_max;
    } else {
        double lo = -u_max, hi = u_max; /* sigma_next(lo) > 0 > sigma_next(hi) */
        for (int i = 0; i < IMPLICIT_MAX_ITERATIONS; i++) {
            double mid = 0.5 * (lo + hi);
            if (mid <= lo || mid >= hi) break;
            double f = implicit_sigma_next(y_tilde, theta_tilde, k, mid, v, h, R, q);
            if (!isfinite(f)) {
                snprintf(message, size, "the one-step prediction of sigma is not finite at "
                         "omega = %g (y_tilde = %g, theta_tilde = %g, h = %g)", sgn * mid,
                         y_tilde, theta_tilde, h);
                return false;
            }
            if (f > 0.0) lo = mid;
            else if (f < 0.0) hi = mid;
            else { lo = hi = mid; break; }
        }
        u = 0.5 * (lo + hi);
    }
    *omega = sgn * u;
    return true;
}
