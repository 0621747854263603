/* Uncertain Dubins vehicle, eq. (1), with the actuator limits of eq. (2) behind a transport
 * delay and a first-order lag of the turn rate (docs/design.md, "Plant: actuator dynamics"). */
#include <float.h>
#include <math.h>

#include "fmu_core.h"
#include "scalar.h"

/* The pose outputs the controller reads (x_meas, y_meas, theta_meas) at the current time. */
static void read_sensor(ModelInstance *inst) {
    ModelData *d = &inst->data;
    const Sensor *sensor = &inst->state.sensor;
    double pose[3] = {d->x, d->y, d->theta}, out[3];
    sensor_read(sensor, inst->time, pose, out);
    d->x_meas = out[0];
    d->y_meas = out[1];
    d->theta_meas = out[2];
}

Status model_setup(ModelInstance *inst) {
    ModelData *d = &inst->data;
    DisturbanceKind kind;
    char message[512];
    if (!disturbance_kind_from_name(d->disturbance, &kind, message, sizeof message)) {
        log_error(inst, "%s.", message);
        return ST_ERROR;
    }
    disturbance_init(&inst->state.d1, kind, d->d1_bar, d->d1_freq, (uint64_t)d->seed, 0);
    /* The antiphase profiles pump the boundary layer at one frequency (d2 = -d1 in shape). */
    double f2 = disturbance_antiphase(kind) ? d->d1_freq : d->d2_freq;
    disturbance_init(&inst->state.d2, kind, d->d2_bar, f2, (uint64_t)d->seed, 1);
    /* Co-simulation reads the profiles on the RK4 stage grid of sub-steps of max_step from
     * t = 0 (the random profile is computed incrementally there); Model Exchange at the
     * importer's times, directly. */
    double grid = inst->model_exchange ? 0.0 : 0.5 * d->max_step;
    disturbance_set_grid(&inst->state.d1, grid);
    disturbance_set_grid(&inst->state.d2, grid);
    if (d->tau_omega > 0.0 && d->tau_omega < TAU_MIN) {
        log_error(inst, "tau_omega = %g s is below %g s, where the lag is stiff for an "
                  "integrator of Model Exchange; set tau_omega = 0 for no lag, or at least %g s.",
                  d->tau_omega, TAU_MIN, TAU_MIN);
        return ST_ERROR;
    }
    if (inst->model_exchange && d->delay_omega > 0.0) {
        log_error(inst, "delay_omega = %g s: the Model Exchange interface has no transport delay "
                  "(its input is a continuous-time signal the FMU cannot keep exactly); set "
                  "delay_omega = 0, or use the co-simulation interface, which delays the held "
                  "command exactly.", d->delay_omega);
        return ST_ERROR;
    }
    Sensor *sensor = &inst->state.sensor;
    double start[3] = {d->x0, d->y0, d->theta0};
    sensor_setup(sensor, d->sensor_delay, d->sigma_xy, d->sigma_theta, d->sensor_seed, start);
    if (inst->model_exchange &&
        !sensor_chain_model_exchange(sensor, "slew_omega", d->slew_omega, message,
                                     sizeof message)) {
        log_error(inst, "%s.", message);
        return ST_ERROR;
    }
    d->x = d->x0;
    d->y = d->y0;
    d->theta = d->theta0;
    d->omega_lag = 0.0; /* the lag starts at rest */
    inst->state.latched = false;
    delay_line_clear(&inst->state.omega_line);
    inst->state.omega_held = 0.0; /* the slew-rate limit starts at rest */
    read_sensor(inst);
    return ST_OK;
}

/* The delay's switch instants closer than this to a communication point t are taken as at it:
 * the master's t_k + delay_omega and a later t_j that should equal it may differ by rounding,
 * by a few ulps of their size. The same at a step and at the point's outputs. */
static double switch_tolerance(const ModelData *d, double t) {
    return 16.0 * DBL_EPSILON * (fabs(t) + d->delay_omega);
}

/* The turn-rate command in force at time s of the step from t (the held command delayed). */
static double delayed_omega(ModelInstance *inst, double s, double omega_now) {
    const ModelData *d = &inst->data;
    if (d->delay_omega == 0.0) return omega_now;
    return delay_line_value(&inst->state.omega_line, d->delay_omega, s, inst->time, omega_now,
                            0.0);
}

/* The turn-rate command as it reaches the delay: quantised to quant_omega; with the slew-rate
 * limit, the one held over the last step until doStep moves it (command_slew). */
static double command_now(ModelInstance *inst) {
    const ModelData *d = &inst->data;
    return d->slew_omega > 0.0 ? inst->state.omega_held : command_quantise(d->omega, d->quant_omega);
}

typedef struct {
    double x, y, theta;
} Pose;

/* Eq. (1) with the applied (limited) inputs. */
static Pose rhs(Pose p, double d1, double d2, double v, double omega) {
    return (Pose){cos(p.theta) * (1.0 + d1) * v, sin(p.theta) * (1.0 + d1) * v, (1.0 + d2) * omega};
}

/* Eq. (2) on the lagged rate: the vehicle turns at the lag's output, limited to v_applied/R. */
static void apply_limits(ModelData *d) {
    actuator_limits(d->v, d->omega_lag, d->R, d->v_max, &d->v_applied, &d->omega_applied);
}

/* The input profile holds the importer's d1_in, d2_in over the step, as it holds omega and v. */
static void take_inputs(ModelInstance *inst) {
    ModelData *d = &inst->data;
    ModelState *st = &inst->state;
    st->d1.input = d->d1_in;
    st->d2.input = d->d2_in;
    d->d_clamped = st->d1.kind == DIST_INPUT &&
                   (disturbance_clamp_input(d->d1_in, d->d1_bar) != d->d1_in ||
                    disturbance_clamp_input(d->d2_in, d->d2_bar) != d->d2_in);
}

Status model_calculate_values(ModelInstance *inst) {
    ModelData *d = &inst->data;
    ModelState *st = &inst->state;
    /* The command in force now; without lag it is the lag's output itself. Co-simulation
     * reads it just after the communication point, where a delayed switch snapped to the point
     * is already in force. */
    double omega_now = command_now(inst);
    double omega_cmd = inst->model_exchange
                           ? omega_now
                           : delayed_omega(inst, inst->time + switch_tolerance(d, inst->time),
                                           omega_now);
    if (d->tau_omega == 0.0) d->omega_lag = omega_cmd;
    d->der_omega_lag = d->tau_omega > 0.0 ? (omega_cmd - d->omega_lag) / d->tau_omega : 0.0;
    apply_limits(d);
    take_inputs(inst);
    if (st->latched) {
        d->d1 = st->d1_latched;
        d->d2 = st->d2_latched;
    } else {
        d->d1 = disturbance_value_on_grid(&st->d1, inst->time);
        d->d2 = disturbance_value_on_grid(&st->d2, inst->time);
    }
    /* The state derivatives (Model Exchange; in co-simulation, the derivative at the
     * communication point). */
    Pose dp = rhs((Pose){d->x, d->y, d->theta}, d->d1, d->d2, d->v_applied, d->omega_applied);
    d->der_x = dp.x;
    d->der_y = dp.y;
    d->der_theta = dp.theta;
    read_sensor(inst);
    return ST_OK;
}

Status model_event_update(ModelInstance *inst) {
    ModelState *st = &inst->state;
    st->latched = disturbance_piecewise(st->d1.kind);
    if (st->latched) {
        st->d1_latched = disturbance_value(&st->d1, inst->time);
        st->d2_latched = disturbance_value(&st->d2, inst->time);
    }
    return ST_OK;
}

/* The telegraph switches (and window ends, where the sign may jump) and the square wave's
 * half periods are the time events. */
double model_next_time_event(ModelInstance *inst) {
    return fmin(disturbance_next_switch(&inst->state.d1, inst->time),
                disturbance_next_switch(&inst->state.d2, inst->time));
}

static Pose axpy(Pose p, double a, Pose k) {
    return (Pose){p.x + a * k.x, p.y + a * k.y, p.theta + a * k.theta};
}

/* One classical RK4 step from t to t + h, with the applied turn rate omega[i] at t, t + h/2 and
 * t + h. A piecewise-constant profile is constant on the piece (the caller splits at its
 * switches), so it is read at the midpoint, away from either switch; smooth profiles are read
 * at the stage times, which keeps RK4 fourth order (on the profiles' grid when the sub-steps
 * are of max_step from a multiple of it, and the piece is not split). */
static Pose rk4(ModelInstance *inst, Pose p, double t, double h, double v, const double omega[3]) {
    DisturbanceChannel *c1 = &inst->state.d1, *c2 = &inst->state.d2;
    bool piecewise = disturbance_piecewise(c1->kind);
    double ts[3] = {t, t + 0.5 * h, t + h}, d1[3], d2[3];
    for (int i = 0; i < 3; i++) {
        double ti = piecewise ? t + 0.5 * h : ts[i];
        d1[i] = disturbance_value_on_grid(c1, ti);
        d2[i] = disturbance_value_on_grid(c2, ti);
    }
    Pose k1 = rhs(p, d1[0], d2[0], v, omega[0]);
    Pose k2 = rhs(axpy(p, 0.5 * h, k1), d1[1], d2[1], v, omega[1]);
    Pose k3 = rhs(axpy(p, 0.5 * h, k2), d1[1], d2[1], v, omega[1]);
    Pose k4 = rhs(axpy(p, h, k3), d1[2], d2[2], v, omega[2]);
    return (Pose){p.x + h / 6.0 * (k1.x + 2.0 * k2.x + 2.0 * k3.x + k4.x),
                  p.y + h / 6.0 * (k1.y + 2.0 * k2.y + 2.0 * k3.y + k4.y),
                  p.theta + h / 6.0 * (k1.theta + 2.0 * k2.theta + 2.0 * k3.theta + k4.theta)};
}

/* The applied turn rate at the three RK4 stage times of a piece from a to a + h with the
 * command u in force: the lag solved exactly from its state *w (advanced to a + h), then
 * eq. (2). Without lag the lag's output is u itself. */
static void stage_rates(const ModelData *d, double *w, double u, double h, double omega[3]) {
    double w_stage[3] = {u, u, u};
    if (d->tau_omega > 0.0) {
        w_stage[0] = *w;
        w_stage[1] = lag_response(*w, u, d->tau_omega, 0.5 * h);
        w_stage[2] = lag_response(*w, u, d->tau_omega, h);
    }
    *w = w_stage[2];
    double omega_max = d->v_applied / d->R;
    for (int i = 0; i < 3; i++) omega[i] = clamp(w_stage[i], -omega_max, omega_max);
}

Status model_do_step(ModelInstance *inst, double t, double h) {
    ModelData *d = &inst->data;
    ModelState *st = &inst->state;
    apply_limits(d);
    take_inputs(inst);
    bool delayed = d->delay_omega > 0.0;
    double tol = switch_tolerance(d, t);
    /* Equal sub-steps covering h exactly: no remainder is dropped or added. The 1e-9 keeps an
     * h that is a multiple of max_step up to rounding from gaining an extra sub-step. */
    double n_real = ceil(h / d->max_step - 1e-9);
    double splits = disturbance_max_splits(&st->d1, h) + disturbance_max_splits(&st->d2, h) +
                    (delayed ? st->omega_line.count + 1.0 : 0.0);
    if (!(n_real + splits <= PLANT_MAX_RK4_STEPS)) {
        log_error(inst,
                  "The step h = %g needs %.0f RK4 sub-steps of max_step = %g (plus up to %.0f "
                  "splits at telegraph and delayed-command switches), beyond the bound of %.0f "
                  "RK4 steps per doStep; take shorter communication steps or a larger max_step.",
                  h, n_real, d->max_step, splits, PLANT_MAX_RK4_STEPS);
        return ST_ERROR;
    }
    double omega_in = command_slew(st->omega_held, command_quantise(d->omega, d->quant_omega),
                                   d->slew_omega, h);
    if (delayed && !delay_line_push(&st->omega_line, d->delay_omega, t, omega_in, tol)) {
        log_error(inst,
                  "delay_omega = %g s needs more than the %d held turn-rate commands of the "
                  "delay line at the step h = %g s; take communication steps of at least "
                  "delay_omega/%d, or a shorter delay_omega.",
                  d->delay_omega, DELAY_LINE_ENTRIES, h, DELAY_LINE_ENTRIES - 1);
        return ST_ERROR;
    }
    double pose[3] = {d->x, d->y, d->theta};
    char message[512];
    if (!sensor_sample(&st->sensor, t, h, pose, message, sizeof message)) {
        log_error(inst, "%s.", message);
        return ST_ERROR;
    }
    st->omega_held = omega_in;
    long n = n_real < 1.0 ? 1 : (long)n_real;
    double dt = h / (double)n;
    Pose p = {d->x, d->y, d->theta};
    double w = d->omega_lag;
    for (long i = 0; i < n; i++) {
        double a = t + (double)i * dt, b = (i + 1 == n) ? t + h : t + (double)(i + 1) * dt;
        /* Split the sub-step at the profile's switches, and at the delayed command's, so that
         * RK4 never straddles a jump. A delayed switch within tol of the step's end is at it. */
        while (a < b) {
            double next = fmin(disturbance_next_switch(&st->d1, a),
                               disturbance_next_switch(&st->d2, a));
            if (delayed) {
                double q = delay_line_next_switch(&st->omega_line, d->delay_omega, a + tol);
                if (q < t + h - tol) next = fmin(next, q);
            }
            double end = next < b ? next : b;
            /* The command is constant on the piece: read at its midpoint, away from a switch. */
            double u = delayed ? delayed_omega(inst, 0.5 * (a + end), omega_in) : omega_in;
            /* Where the lag's output crosses the limit of eq. (2), theta' has a kink: split
             * there too, so that RK4 keeps its order (the crossing is exact: the lag is). */
            if (d->tau_omega > 0.0) {
                double omega_max = d->v_applied / d->R;
                double cross = a + lag_crossing(w, u, d->tau_omega, omega_max);
                double cross_low = a + lag_crossing(w, u, d->tau_omega, -omega_max);
                cross = fmin(cross, cross_low);
                if (cross > a + tol && cross < end) {
                    end = cross;
                    u = delayed ? delayed_omega(inst, 0.5 * (a + end), omega_in) : omega_in;
                }
            }
            double omega[3];
            stage_rates(d, &w, u, end - a, omega);
            p = rk4(inst, p, a, end - a, d->v_applied, omega);
            a = end;
        }
    }
    d->x = p.x;
    d->y = p.y;
    d->theta = p.theta;
    d->omega_lag = w;
    sensor_advance(&st->sensor);
    return ST_OK;
}
