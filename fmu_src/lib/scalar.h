/* Scalar helpers shared by the C modules, so sign() means the same everywhere (sign(0) = 0,
 * as in eq. 8-9). Header-only: nothing to list in a model's sources. */
#ifndef SCALAR_H
#define SCALAR_H

static inline double sign(double x) { return (x > 0.0) - (x < 0.0); }

static inline double clamp(double v, double lo, double hi) { return v < lo ? lo : (v > hi ? hi : v); }

/* The vehicle's actuator limits, eq. (2): 0 <= v <= v_max and |omega| <= v/R at the applied v.
 * One definition for the plant, which applies them, and for the controllers that report the
 * command the vehicle will execute. */
static inline void actuator_limits(double v, double omega, double R, double v_max,
                                   double *v_applied, double *omega_applied) {
    *v_applied = clamp(v, 0.0, v_max);
    double omega_max = *v_applied / R;
    *omega_applied = clamp(omega, -omega_max, omega_max);
}

#endif
