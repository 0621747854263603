/* Kinematic single-track vehicle (CommonRoad KS, reference point the rear axle) behind the
 * Dubins command interface: the steering adapter, the steering chain and the speed lag of
 * fmu_src/lib/car.c (docs/manual/your-vehicle.md). The pose (x, y, theta) is the rear axle's,
 * theta its yaw, the direction the axle moves in. */
#include "fmu_core.h"

#include "car.h"

static void car_params(const ModelData *d, CarParams *p) {
    *p = (CarParams){.dynamic = false, .lf = 0.0, .lr = d->L, .delta_max = d->delta_max,
                     .delta_rate_max = d->delta_rate_max, .tau_delta = d->tau_delta,
                     .tau_v = d->tau_v, .v_max = d->v_max};
}

static void car_get_state(const ModelData *d, double s[CAR_NX]) {
    double from[CAR_NX] = {d->x, d->y, d->theta, d->delta, d->v_applied, 0.0, 0.0};
    for (int i = 0; i < CAR_NX; i++) s[i] = from[i];
}

static void car_put_state(ModelData *d, const double s[CAR_NX], const double ds[CAR_NX]) {
    d->x = s[CAR_X];
    d->y = s[CAR_Y];
    d->theta = s[CAR_PSI];
    d->delta = s[CAR_DELTA];
    d->v_applied = s[CAR_V];
    d->der_x = ds[CAR_X];
    d->der_y = ds[CAR_Y];
    d->der_theta = ds[CAR_PSI];
    d->der_delta = ds[CAR_DELTA];
    d->der_v_applied = ds[CAR_V];
    d->omega_applied = ds[CAR_PSI];
}

#include "car_hooks.h"
