#include "geometric_laws.h"
#include "scalar.h"

#include <math.h>

PathFrameError path_frame_error(const Projection *pr) {
    return (PathFrameError){.e_y = pr->sgn * pr->y_tilde, .e_psi = pr->sgn * pr->theta_tilde,
                            .kappa = pr->kappa};
}

double pure_pursuit_distance(double lookahead, double lookahead_gain, double v) {
    return lookahead + lookahead_gain * v;
}

double pure_pursuit_omega(const Path *path, const Projection *pr, double x, double y,
                          double theta, double v, double distance, double *target_x,
                          double *target_y) {
    double th_t, kappa_t;
    path_point(path, pr->s + distance, target_x, target_y, &th_t, &kappa_t);
    double dx = *target_x - x, dy = *target_y - y;
    double y_b = -sin(theta) * dx + cos(theta) * dy;
    double d2 = dx * dx + dy * dy;
    double curvature = d2 > PURE_PURSUIT_MIN_D2 ? 2.0 * y_b / d2 : 0.0;
    return v * curvature;
}

double stanley_delta(const PathFrameError *e, double v, double k, double k_soft) {
    return -(e->e_psi + atan2(k * e->e_y, k_soft + v));
}

double rear_wheel_omega(const PathFrameError *e, double v, double k_e, double k_psi) {
    double denominator = fmax(1.0 - e->kappa * e->e_y, REAR_WHEEL_MIN_DENOMINATOR);
    double sinc = e->e_psi == 0.0 ? 1.0 : sin(e->e_psi) / e->e_psi;
    return v * e->kappa * cos(e->e_psi) / denominator - k_psi * fabs(v) * e->e_psi -
           k_e * v * sinc * e->e_y;
}
