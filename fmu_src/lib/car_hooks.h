/* The model hooks of the car-like plants (BicyclePlant, SingleTrackPlant), written once: each
 * model.c defines what differs, its physics' parameters and where its states live,
 *     static void car_params(const ModelData *d, CarParams *p);
 *     static void car_get_state(const ModelData *d, double s[CAR_NX]);
 *     static void car_put_state(ModelData *d, const double s[CAR_NX], const double ds[CAR_NX]);
 * and then includes this header. Header-only: the hooks reach the model's ModelData, which
 * only a model.c sees (fmu_core.h with its generated model_vars.h). */
#ifndef CAR_HOOKS_H
#define CAR_HOOKS_H

#include "car.h"
#include "fmu_core.h"
#include "scalar.h"

/* The commands as the vehicle takes them: the speed limited to 0 <= v <= v_max, the steering
 * angle from the adapter at that speed (car_steering_command). */
static double car_commands(ModelInstance *inst, double *v_cmd) {
    ModelData *d = &inst->data;
    const CarParams *p = &inst->state.car.p;
    *v_cmd = clamp(d->v, 0.0, p->v_max);
    inst->state.car.d1.input = d->d1_in;
    inst->state.car.d2.input = d->d2_in;
    d->d_clamped = inst->state.car.d1.kind == DIST_INPUT &&
                   (disturbance_clamp_input(d->d1_in, d->d1_bar) != d->d1_in ||
                    disturbance_clamp_input(d->d2_in, d->d2_bar) != d->d2_in);
    return car_steering_command(d->omega, *v_cmd, p->lf + p->lr, p->delta_max);
}

Status model_setup(ModelInstance *inst) {
    ModelData *d = &inst->data;
    CarPlant *c = &inst->state.car;
    car_params(d, &c->p);
    c->max_step = d->max_step;
    c->delay_delta = d->delay_delta;
    c->model_exchange = inst->model_exchange;
    char message[512];
    if (!car_plant_setup(c, d->disturbance, d->d1_bar, d->d2_bar, d->d1_freq, d->d2_freq,
                         d->seed, message, sizeof message)) {
        log_error(inst, "%s.", message);
        return ST_ERROR;
    }
    /* at the start pose, at rest, wheels straight */
    double s[CAR_NX] = {d->x0, d->y0, d->theta0, 0.0, 0.0, 0.0, 0.0}, ds[CAR_NX] = {0.0};
    car_put_state(d, s, ds);
    return ST_OK;
}

Status model_calculate_values(ModelInstance *inst) {
    ModelData *d = &inst->data;
    double v_cmd, s[CAR_NX], ds[CAR_NX];
    d->delta_cmd = car_commands(inst, &v_cmd);
    car_get_state(d, s);
    car_plant_values(&inst->state.car, inst->time, s, d->delta_cmd, v_cmd, &d->d1, &d->d2, ds);
    car_put_state(d, s, ds);
    return ST_OK;
}

Status model_event_update(ModelInstance *inst) {
    car_plant_event_update(&inst->state.car, inst->time);
    return ST_OK;
}

double model_next_time_event(ModelInstance *inst) {
    return car_plant_next_time_event(&inst->state.car, inst->time);
}

Status model_do_step(ModelInstance *inst, double t, double h) {
    ModelData *d = &inst->data;
    double v_cmd, s[CAR_NX], ds[CAR_NX];
    double delta_cmd = car_commands(inst, &v_cmd);
    car_get_state(d, s);
    char message[512];
    if (!car_plant_step(&inst->state.car, t, h, s, delta_cmd, v_cmd, message, sizeof message)) {
        log_error(inst, "%s.", message);
        return ST_ERROR;
    }
    /* the derivatives are recomputed with the outputs at t + h (model_calculate_values) */
    for (int i = 0; i < CAR_NX; i++) ds[i] = 0.0;
    car_put_state(d, s, ds);
    return ST_OK;
}

#endif
