/* Uncertain Dubins vehicle, eq. (1), with the actuator limits of eq. (2). */
#include <math.h>

#include "fmu_core.h"
#include "scalar.h"

Status model_setup(ModelInstance *inst) {
    ModelData *d = &inst->data;
    DisturbanceKind kind;
    char message[256];
    if (!disturbance_kind_from_name(d->disturbance, &kind, message, sizeof message)) {
        log_error(inst, "%s.", message);
        return ST_ERROR;
    }
    disturbance_init(&inst->state.d1, kind, d->d1_bar, d->d1_freq, (uint64_t)d->seed, 0);
    /* The antiphase profiles pump the boundary layer at one frequency (d2 = -d1 in shape). */
    double f2 = disturbance_antiphase(kind) ? d->d1_freq : d->d2_freq;
    disturbance_init(&inst->state.d2, kind, d->d2_bar, f2, (uint64_t)d->seed, 1);
    d->x = d->x0;
    d->y = d->y0;
    d->theta = d->theta0;
    inst->state.latched = false;
    return ST_OK;
}

typedef struct {
    double x, y, theta;
} Pose;

/* Eq. (1) with the applied (limited) inputs. */
static Pose rhs(Pose p, double d1, double d2, double v, double omega) {
    return (Pose){cos(p.theta) * (1.0 + d1) * v, sin(p.theta) * (1.0 + d1) * v, (1.0 + d2) * omega};
}

static void apply_limits(ModelData *d) {
    actuator_limits(d->v, d->omega, d->R, d->v_max, &d->v_applied, &d->omega_applied);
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
    apply_limits(d);
    take_inputs(inst);
    if (st->latched) {
        d->d1 = st->d1_latched;
        d->d2 = st->d2_latched;
    } else {
        d->d1 = disturbance_value(&st->d1, inst->time);
        d->d2 = disturbance_value(&st->d2, inst->time);
    }
    /* The state derivatives (Model Exchange; in co-simulation, the derivative at the
     * communication point). */
    Pose dp = rhs((Pose){d->x, d->y, d->theta}, d->d1, d->d2, d->v_applied, d->omega_applied);
    d->der_x = dp.x;
    d->der_y = dp.y;
    d->der_theta = dp.theta;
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

/* One classical RK4 step from t to t + h. A piecewise-constant profile is constant on the piece (the
 * caller splits at its switches), so it is read at the midpoint, away from either switch;
 * smooth profiles are read at the stage times, which keeps RK4 fourth order. */
static Pose rk4(ModelInstance *inst, Pose p, double t, double h, double v, double omega) {
    DisturbanceChannel *c1 = &inst->state.d1, *c2 = &inst->state.d2;
    bool piecewise = disturbance_piecewise(c1->kind);
    double ts[3] = {t, t + 0.5 * h, t + h}, d1[3], d2[3];
    for (int i = 0; i < 3; i++) {
        double ti = piecewise ? t + 0.5 * h : ts[i];
        d1[i] = disturbance_value(c1, ti);
        d2[i] = disturbance_value(c2, ti);
    }
    Pose k1 = rhs(p, d1[0], d2[0], v, omega);
    Pose k2 = rhs(axpy(p, 0.5 * h, k1), d1[1], d2[1], v, omega);
    Pose k3 = rhs(axpy(p, 0.5 * h, k2), d1[1], d2[1], v, omega);
    Pose k4 = rhs(axpy(p, h, k3), d1[2], d2[2], v, omega);
    return (Pose){p.x + h / 6.0 * (k1.x + 2.0 * k2.x + 2.0 * k3.x + k4.x),
                  p.y + h / 6.0 * (k1.y + 2.0 * k2.y + 2.0 * k3.y + k4.y),
                  p.theta + h / 6.0 * (k1.theta + 2.0 * k2.theta + 2.0 * k3.theta + k4.theta)};
}

Status model_do_step(ModelInstance *inst, double t, double h) {
    ModelData *d = &inst->data;
    apply_limits(d);
    take_inputs(inst);
    /* Equal sub-steps covering h exactly: no remainder is dropped or added. The 1e-9 keeps an
     * h that is a multiple of max_step up to rounding from gaining an extra sub-step. */
    double n_real = ceil(h / d->max_step - 1e-9);
    double splits = disturbance_max_splits(&inst->state.d1, h) +
                    disturbance_max_splits(&inst->state.d2, h);
    if (!(n_real + splits <= PLANT_MAX_RK4_STEPS)) {
        log_error(inst,
                  "The step h = %g needs %.0f RK4 sub-steps of max_step = %g (plus up to %.0f "
                  "splits at telegraph switches), beyond the bound of %.0f RK4 steps per doStep; "
                  "take shorter communication steps or a larger max_step.",
                  h, n_real, d->max_step, splits, PLANT_MAX_RK4_STEPS);
        return ST_ERROR;
    }
    long n = n_real < 1.0 ? 1 : (long)n_real;
    double dt = h / (double)n;
    Pose p = {d->x, d->y, d->theta};
    for (long i = 0; i < n; i++) {
        double a = t + (double)i * dt, b = (i + 1 == n) ? t + h : t + (double)(i + 1) * dt;
        /* Split the sub-step at the profile's switches so that RK4 never straddles a jump. */
        while (a < b) {
            double next = fmin(disturbance_next_switch(&inst->state.d1, a),
                               disturbance_next_switch(&inst->state.d2, a));
            double end = next < b ? next : b;
            p = rk4(inst, p, a, end - a, d->v_applied, d->omega_applied);
            a = end;
        }
    }
    d->x = p.x;
    d->y = p.y;
    d->theta = p.theta;
    return ST_OK;
}
