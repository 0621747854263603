/* The model hooks of the car-like plants (BicyclePlant, SingleTrackPlant), written once: each
 * model.c defines what differs, its physics' parameters and where its states live,
 *     static void car_params(const ModelData *d, CarParams *p);
 *     static void car_get_state(const ModelData *d, double s[CAR_NX]);
 *     static void car_put_state(ModelData *d, const double s[CAR_NX], const double ds[CAR_NX]);
 * and then includes this header. Header-only: the hooks reach the model's ModelData, which
 * only a model.c sees (fmu_core.h with its generated model_vars.h). */
#ifndef CAR_HOOKS_H
#define CAR_HOOKS_H

#include <float.h>
#include <math.h>

#include "car.h"
#include "fmu_core.h"
#include "scalar.h"
#include "sensor.h"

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

/* The steering command as it reaches the dead time: quantised to quant_delta; with the
 * slew-rate limit, the one held over the last step until doStep moves it (command_slew). */
static double car_steering_in(ModelInstance *inst, double delta_cmd) {
    const ModelData *d = &inst->data;
    return d->slew_delta > 0.0 ? inst->state.delta_held : command_quantise(delta_cmd, d->quant_delta);
}

/* The pose outputs the controller reads (x_meas, y_meas, theta_meas) at the current time. */
static void car_read_sensor(ModelInstance *inst) {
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
    Sensor *sensor = &inst->state.sensor;
    double start[3] = {d->x0, d->y0, d->theta0};
    sensor_setup(sensor, d->sensor_delay, d->sigma_xy, d->sigma_theta, d->sensor_seed, start);
    if (inst->model_exchange &&
        !sensor_chain_model_exchange(sensor, "slew_delta", d->slew_delta, message,
                                     sizeof message)) {
        log_error(inst, "%s.", message);
        return ST_ERROR;
    }
    double s[CAR_NX] = {d->x0, d->y0, d->theta0, 0.0, 0.0, 0.0, 0.0}, ds[CAR_NX] = {0.0};
    car_put_state(d, s, ds);
    inst->state.delta_held = 0.0; /* wheels straight */
    car_read_sensor(inst);
    return ST_OK;
}

Status model_calculate_values(ModelInstance *inst) {
    ModelData *d = &inst->data;
    double v_cmd, s[CAR_NX], ds[CAR_NX];
    d->delta_cmd = car_commands(inst, &v_cmd);
    car_get_state(d, s);
    car_plant_values(&inst->state.car, inst->time, s, car_steering_in(inst, d->delta_cmd), v_cmd,
                     &d->d1, &d->d2, ds);
    car_put_state(d, s, ds);
    car_read_sensor(inst);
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
    ModelState *st = &inst->state;
    double delta_in = command_slew(st->delta_held,
                                   command_quantise(car_commands(inst, &v_cmd), d->quant_delta),
                                   d->slew_delta, h);
    double pose[3] = {d->x, d->y, d->theta};
    char message[512];
    if (!sensor_sample(&st->sensor, t, h, pose, message, sizeof message)) {
        log_error(inst, "%s.", message);
        return ST_ERROR;
    }
    car_get_state(d, s);
    if (!car_plant_step(&st->car, t, h, s, delta_in, v_cmd, message, sizeof message)) {
        log_error(inst, "%s.", message);
        return ST_ERROR;
    }
    st->delta_held = delta_in;
    sensor_advance(&st->sensor);
    /* the derivatives are recomputed with the outputs at t + h (model_calculate_values) */
    for (int i = 0; i < CAR_NX; i++) ds[i] = 0.0;
    car_put_state(d, s, ds);
    return ST_OK;
}

#endif
