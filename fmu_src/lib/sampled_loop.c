#include "sampled_loop.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

/* The slack of the design checks (design.c, ism_controller.design.TOL), for (A1). */
static const double TOL = 1e-12;

bool ordering_from_name(const char *name, Ordering *ordering, char *message, size_t size) {
    if (strcmp(name, "gauss-seidel") == 0) {
        *ordering = ORDERING_GAUSS_SEIDEL;
        return true;
    }
    if (strcmp(name, "jacobi") == 0) {
        *ordering = ORDERING_JACOBI;
        return true;
    }
    snprintf(message, size, "Unknown ordering '%s'; known orderings: gauss-seidel, jacobi", name);
    return false;
}

static double beta_of(const IsmDesign *d) { return (1.0 + d->d1_bar) / (1.0 - d->d2_bar); }

/* 1/(|R_hat| - y_max), 0 on a line (_kappa_bar). */
static double kappa_bar(double radius, double y_max) {
    if (isinf(radius)) return 0.0;
    return radius > y_max ? 1.0 / (radius - y_max) : INFINITY;
}

/* C of Lemma 1 (sl-rate), sigma_rate_factor. */
static double rate_factor(const IsmDesign *d, double kb) {
    return (1.0 + d->d1_bar) * (1.0 - d->q + d->R * kb) + (1.0 + d->d2_bar);
}

/* u_req of (sl-hs) on the tightest segment, u_required. */
static double u_required(const IsmDesign *d, double radius) {
    double curv = isinf(radius) ? 0.0 : 2.0 * d->R / (radius + d->y_R_d * d->R);
    return beta_of(d) * ((1.0 - d->p) + curv) / 2.0;
}

/* h_S of (sl-hs), s_invariance_age. */
static double s_age(const IsmDesign *d, double v, double radius, double tau_omega) {
    double sigma_B = d->y_R_d * fmin(d->q - d->p, 1.0 - d->q);
    double M_S = v / d->R * rate_factor(d, kappa_bar(radius, d->y_R_d * d->R));
    double window = (sigma_B - d->phi) / M_S;
    if (tau_omega > 0.0) {
        double u_req = u_required(d, radius);
        if (!(u_req < 1.0)) return 0.0;
        window -= tau_omega * log(2.0 / (1.0 - u_req));
    }
    return fmax(window, 0.0);
}

/* h_K of (sl-k), layer_invariance_age: NaN unless (A1) and (A2) hold (K is not claimed). */
static double k_age(const IsmDesign *d, double v, double radius) {
    double beta = beta_of(d), one_q = 1.0 - d->q;
    double p_min = 1.0 - 1.0 / beta;
    double y0 = d->R * d->phi / one_q;
    bool a1 = d->q > d->p && d->phi <= d->y_R_d * fmin(d->q - d->p, one_q) + TOL;
    double kb = kappa_bar(radius, y0);
    double gamma = beta * (one_q + d->R * kb);
    if (!(a1 && d->q > p_min && gamma < 1.0)) return NAN;
    double g = fmin(fmax(2.0 * d->phi, 0.0), 1.0);
    double s_k = sqrt(g * (2.0 - g));
    double A = v / d->R * rate_factor(d, kb) * s_k / d->phi;
    return (1.0 - gamma) / A;
}

SampledLimit sampled_h_max(const IsmDesign *d, double v, bool allow_q_below_p, double R_hat_min,
                           Ordering ordering, double tau_omega, double delay_omega) {
    SampledLimit out = {NAN, NAN, NAN, false};
    char message[256];
    bool theorem1 = v > 0.0 && d->R > 0.0 && ism_check_design(d, message, sizeof message) &&
                    (allow_q_below_p || ism_check_q_at_least_p(d, message, sizeof message)) &&
                    ism_check_path_radius(R_hat_min, 0, d->R, d->p, d->y_R_d, message,
                                          sizeof message);
    if (!theorem1) return out;
    out.s_age = s_age(d, v, R_hat_min, tau_omega);
    double age = out.s_age;
    if (d->phi > 0.0) {
        out.k_age = k_age(d, v, R_hat_min);
        if (tau_omega == 0.0 && !isnan(out.k_age) && out.k_age < age) {
            age = out.k_age;
            out.k_limits = true;
        }
    }
    out.h_max = fmax(age - delay_omega, 0.0) / (double)ordering;
    return out;
}
