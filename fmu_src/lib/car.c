#include "car.h"

#include <float.h>
#include <math.h>
#include <stdio.h>

#include "scalar.h"

/* The shortest lag admitted (as the DubinsPlant's TAU_MIN): below it the lag is stiff for an
 * importer's integrator of Model Exchange. */
#define CAR_TAU_MIN 1e-6

double car_steering_command(double omega, double v, double L, double delta_max) {
    /* atan2 is atan(L omega / v) for v > 0 and its limit +-pi/2 (then full lock) at v = 0. */
    return clamp(atan2(L * omega, v), -delta_max, delta_max);
}

double car_steering_rate(const CarParams *p, double delta, double delta_ref) {
    if (p->tau_delta == 0.0) return 0.0;
    double rate = (delta_ref - delta) / p->tau_delta;
    return p->delta_rate_max > 0.0 ? clamp(rate, -p->delta_rate_max, p->delta_rate_max) : rate;
}

double car_acceleration(const CarParams *p, double v, double v_ref) {
    return p->tau_v == 0.0 ? 0.0 : (v_ref - v) / p->tau_v;
}

/* CommonRoad's vehicle_dynamics_ks: x' = v cos psi, y' = v sin psi, psi' = v tan(delta)/L. */
static void ks_rhs(const CarParams *p, const double s[CAR_NX], double tan_delta, double d1,
                   double ds[CAR_NX]) {
    double L = p->lf + p->lr, v = s[CAR_V];
    ds[CAR_X] = (1.0 + d1) * v * cos(s[CAR_PSI]);
    ds[CAR_Y] = (1.0 + d1) * v * sin(s[CAR_PSI]);
    ds[CAR_PSI] = v / L * tan_delta;
    ds[CAR_YAW_RATE] = 0.0;
    ds[CAR_BETA] = 0.0;
}

/* CommonRoad's vehicle_dynamics_st, term for term (its kinematic branch below
 * CAR_ST_SWITCH_SPEED included), with delta the effective steering angle. */
static void st_rhs(const CarParams *p, const double s[CAR_NX], double delta, double u0,
                   double u1, double d1, double ds[CAR_NX]) {
    double lf = p->lf, lr = p->lr, L = lf + lr, m = p->m, I = p->I_z, h = p->h_s, mu = p->mu;
    double C_Sf = p->C_Sf, C_Sr = p->C_Sr, g = CAR_GRAVITY;
    double v = s[CAR_V], psi = s[CAR_PSI], r = s[CAR_YAW_RATE], beta = s[CAR_BETA];
    if (fabs(v) < CAR_ST_SWITCH_SPEED) {
        /* vehicle_dynamics_ks_cog, and the slip angle and yaw rate it implies */
        double tan_d = tan(delta), cos_d = cos(delta);
        double beta_ks = atan(tan_d * lr / L);
        ds[CAR_X] = (1.0 + d1) * v * cos(beta_ks + psi);
        ds[CAR_Y] = (1.0 + d1) * v * sin(beta_ks + psi);
        ds[CAR_PSI] = v * cos(beta_ks) * tan_d / L;
        double k = tan_d * tan_d * lr / L;
        double d_beta = (lr * u0) / (L * cos_d * cos_d * (1.0 + k * k));
        ds[CAR_YAW_RATE] = 1.0 / L * (u1 * cos(beta) * tan_d - v * sin(beta) * d_beta * tan_d +
                                      v * cos(beta) * u0 / (cos_d * cos_d));
        ds[CAR_BETA] = d_beta;
        return;
    }
    double front = g * lr - u1 * h, rear = g * lf + u1 * h; /* the axle loads per unit mass */
    ds[CAR_X] = (1.0 + d1) * v * cos(beta + psi);
    ds[CAR_Y] = (1.0 + d1) * v * sin(beta + psi);
    ds[CAR_PSI] = r;
    ds[CAR_YAW_RATE] = -mu * m / (v * I * L) * (lf * lf * C_Sf * front + lr * lr * C_Sr * rear) * r +
                       mu * m / (I * L) * (lr * C_Sr * rear - lf * C_Sf * front) * beta +
                       mu * m / (I * L) * lf * C_Sf * front * delta;
    ds[CAR_BETA] = (mu / (v * v * L) * (C_Sr * rear * lr - C_Sf * front * lf) - 1.0) * r -
                   mu / (v * L) * (C_Sr * rear + C_Sf * front) * beta +
                   mu / (v * L) * C_Sf * front * delta;
}

void car_body_rhs(const CarParams *p, const double s[CAR_NX], double delta_rate, double accel,
                  double d1, double d2, double ds[CAR_NX]) {
    double tan_eff = (1.0 + d2) * tan(s[CAR_DELTA]);
    if (p->dynamic) {
        /* d2 = 0 keeps delta itself (atan(tan delta) may differ from it in the last bit) */
        double delta_eff = d2 == 0.0 ? s[CAR_DELTA] : atan(tan_eff);
        st_rhs(p, s, delta_eff, delta_rate, accel, d1, ds);
    } else {
        ks_rhs(p, s, tan_eff, d1, ds);
    }
    ds[CAR_DELTA] = delta_rate;
    ds[CAR_V] = accel;
}

void car_rhs(const CarParams *p, const double s[CAR_NX], const CarDrive *u, double ds[CAR_NX]) {
    car_body_rhs(p, s, car_steering_rate(p, s[CAR_DELTA], u->delta_ref),
                 car_acceleration(p, s[CAR_V], u->v_ref), u->d1, u->d2, ds);
}

static void axpy(double out[CAR_NX], const double s[CAR_NX], double a, const double k[CAR_NX]) {
    for (int i = 0; i < CAR_NX; i++) out[i] = s[i] + a * k[i];
}

void car_rk4(const CarParams *p, double s[CAR_NX], double h, const CarDrive u[3]) {
    double k1[CAR_NX], k2[CAR_NX], k3[CAR_NX], k4[CAR_NX], tmp[CAR_NX];
    car_rhs(p, s, &u[0], k1);
    axpy(tmp, s, 0.5 * h, k1);
    car_rhs(p, tmp, &u[1], k2);
    axpy(tmp, s, 0.5 * h, k2);
    car_rhs(p, tmp, &u[1], k3);
    axpy(tmp, s, h, k3);
    car_rhs(p, tmp, &u[2], k4);
    for (int i = 0; i < CAR_NX; i++) s[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

bool car_plant_setup(CarPlant *c, const char *disturbance, double d1_bar, double d2_bar,
                     double d1_freq, double d2_freq, int seed, char *message, size_t size) {
    const CarParams *p = &c->p;
    DisturbanceKind kind;
    if (!disturbance_kind_from_name(disturbance, &kind, message, size)) return false;
    disturbance_init(&c->d1, kind, d1_bar, d1_freq, (uint64_t)seed, 0);
    disturbance_init(&c->d2, kind, d2_bar, disturbance_antiphase(kind) ? d1_freq : d2_freq,
                     (uint64_t)seed, 1);
    /* the profiles on the RK4 stage grid in co-simulation, as the DubinsPlant reads them */
    double grid = c->model_exchange ? 0.0 : 0.5 * c->max_step;
    disturbance_set_grid(&c->d1, grid);
    disturbance_set_grid(&c->d2, grid);
    const char *lag_name[2] = {"tau_delta", "tau_v"};
    double lag[2] = {p->tau_delta, p->tau_v};
    for (int i = 0; i < 2; i++)
        if (lag[i] > 0.0 && lag[i] < CAR_TAU_MIN) {
            snprintf(message, size, "%s = %g s is below %g s, where the lag is stiff for an "
                     "integrator of Model Exchange; set %s = 0 for no lag, or at least %g s",
                     lag_name[i], lag[i], CAR_TAU_MIN, lag_name[i], CAR_TAU_MIN);
            return false;
        }
    if (p->delta_rate_max > 0.0 && p->tau_delta == 0.0) {
        snprintf(message, size, "delta_rate_max = %g rad/s limits the rate of the steering lag, "
                 "but tau_delta = 0 (no lag: the angle follows its command at once); set a "
                 "steering lag tau_delta > 0, or delta_rate_max = 0 for no rate limit",
                 p->delta_rate_max);
        return false;
    }
    if (c->model_exchange && c->delay_delta > 0.0) {
        snprintf(message, size, "delay_delta = %g s: the Model Exchange interface has no dead "
                 "time (its input is a continuous-time signal the FMU cannot keep exactly); set "
                 "delay_delta = 0, or use the co-simulation interface", c->delay_delta);
        return false;
    }
    c->latched = false;
    delay_line_clear(&c->delta_line);
    return true;
}

/* Delayed switch instants this close to a communication point t are at it (as the DubinsPlant). */
static double switch_tolerance(const CarPlant *c, double t) {
    return 16.0 * DBL_EPSILON * (fabs(t) + c->delay_delta);
}

double car_plant_delta_ref(const CarPlant *c, double s, double t_now, double delta_cmd) {
    if (c->delay_delta == 0.0) return delta_cmd;
    return delay_line_value(&c->delta_line, c->delay_delta, s, t_now, delta_cmd, 0.0);
}

/* An angle or a speed without lag is its reference itself (algebraic, not integrated). */
static void follow_references(const CarParams *p, double s[CAR_NX], double delta_ref,
                              double v_ref) {
    if (p->tau_delta == 0.0) s[CAR_DELTA] = delta_ref;
    if (p->tau_v == 0.0) s[CAR_V] = v_ref;
}

void car_plant_values(CarPlant *c, double t, double s[CAR_NX], double delta_cmd, double v_cmd,
                      double *d1, double *d2, double ds[CAR_NX]) {
    double delta_ref = c->model_exchange
                           ? delta_cmd
                           : car_plant_delta_ref(c, t + switch_tolerance(c, t), t, delta_cmd);
    follow_references(&c->p, s, delta_ref, v_cmd);
    if (c->latched) {
        *d1 = c->d1_latched;
        *d2 = c->d2_latched;
    } else {
        *d1 = disturbance_value_on_grid(&c->d1, t);
        *d2 = disturbance_value_on_grid(&c->d2, t);
    }
    CarDrive u = {delta_ref, v_cmd, *d1, *d2};
    car_rhs(&c->p, s, &u, ds);
}

void car_plant_event_update(CarPlant *c, double t) {
    c->latched = disturbance_piecewise(c->d1.kind);
    if (c->latched) {
        c->d1_latched = disturbance_value(&c->d1, t);
        c->d2_latched = disturbance_value(&c->d2, t);
    }
}

double car_plant_next_time_event(CarPlant *c, double t) {
    return fmin(disturbance_next_switch(&c->d1, t), disturbance_next_switch(&c->d2, t));
}

bool car_plant_step(CarPlant *c, double t, double h, double s[CAR_NX], double delta_cmd,
                    double v_cmd, char *message, size_t size) {
    bool delayed = c->delay_delta > 0.0;
    double tol = switch_tolerance(c, t);
    double n_real = ceil(h / c->max_step - 1e-9); /* as the DubinsPlant's sub-steps */
    double splits = disturbance_max_splits(&c->d1, h) + disturbance_max_splits(&c->d2, h) +
                    (delayed ? c->delta_line.count + 1.0 : 0.0);
    if (!(n_real + splits <= CAR_MAX_RK4_STEPS)) {
        snprintf(message, size, "The step h = %g needs %.0f RK4 sub-steps of max_step = %g "
                 "(plus up to %.0f splits at telegraph and delayed-command switches), beyond the "
                 "bound of %.0f RK4 steps per doStep; take shorter communication steps or a "
                 "larger max_step", h, n_real, c->max_step, splits, CAR_MAX_RK4_STEPS);
        return false;
    }
    if (delayed && !delay_line_push(&c->delta_line, c->delay_delta, t, delta_cmd, tol)) {
        snprintf(message, size, "delay_delta = %g s needs more than the %d held steering "
                 "commands of the delay line at the step h = %g s; take communication steps of "
                 "at least delay_delta/%d, or a shorter delay_delta", c->delay_delta,
                 DELAY_LINE_ENTRIES, h, DELAY_LINE_ENTRIES - 1);
        return false;
    }
    bool piecewise = disturbance_piecewise(c->d1.kind);
    long n = n_real < 1.0 ? 1 : (long)n_real;
    double dt = h / (double)n;
    for (long i = 0; i < n; i++) {
        double a = t + (double)i * dt, b = (i + 1 == n) ? t + h : t + (double)(i + 1) * dt;
        /* split at the profiles' and the delayed command's switches, as the DubinsPlant */
        while (a < b) {
            double next = fmin(disturbance_next_switch(&c->d1, a),
                               disturbance_next_switch(&c->d2, a));
            if (delayed) {
                double q = delay_line_next_switch(&c->delta_line, c->delay_delta, a + tol);
                if (q < t + h - tol) next = fmin(next, q);
            }
            double end = next < b ? next : b, piece = end - a;
            double delta_ref = car_plant_delta_ref(c, 0.5 * (a + end), t, delta_cmd);
            follow_references(&c->p, s, delta_ref, v_cmd);
            double ts[3] = {a, a + 0.5 * piece, end};
            CarDrive u[3];
            for (int k = 0; k < 3; k++) {
                double tk = piecewise ? a + 0.5 * piece : ts[k];
                u[k] = (CarDrive){delta_ref, v_cmd, disturbance_value_on_grid(&c->d1, tk),
                                  disturbance_value_on_grid(&c->d2, tk)};
            }
            car_rk4(&c->p, s, piece, u);
            a = end;
        }
    }
    return true;
}
