/* Dynamic single-track vehicle (CommonRoad ST: linear tyres scaled by the friction coefficient
 * mu, load transfer, the kinematic model below 0.1 m/s; reference point the centre of gravity)
 * behind the Dubins command interface: the steering adapter, the steering chain and the speed
 * lag of fmu_src/lib/car.c (docs/manual/your-vehicle.md). The controller reads the course
 * theta = psi + beta, the direction the centre of gravity moves in. */
#include "fmu_core.h"

#include "car.h"

static void car_params(const ModelData *d, CarParams *p) {
    *p = (CarParams){.dynamic = true, .lf = d->lf, .lr = d->lr, .m = d->m, .I_z = d->I_z,
                     .h_s = d->h_s, .C_Sf = d->C_Sf, .C_Sr = d->C_Sr, .mu = d->mu,
                     .delta_max = d->delta_max, .delta_rate_max = d->delta_rate_max,
                     .tau_delta = d->tau_delta, .tau_v = d->tau_v, .v_max = d->v_max};
}

static void car_get_state(const ModelData *d, double s[CAR_NX]) {
    double from[CAR_NX] = {d->x, d->y, d->psi, d->delta, d->v_applied, d->yaw_rate, d->beta};
    for (int i = 0; i < CAR_NX; i++) s[i] = from[i];
}

static void car_put_state(ModelData *d, const double s[CAR_NX], const double ds[CAR_NX]) {
    d->x = s[CAR_X];
    d->y = s[CAR_Y];
    d->psi = s[CAR_PSI];
    d->delta = s[CAR_DELTA];
    d->v_applied = s[CAR_V];
    d->yaw_rate = s[CAR_YAW_RATE];
    d->beta = s[CAR_BETA];
    d->theta = s[CAR_PSI] + s[CAR_BETA];
    d->der_x = ds[CAR_X];
    d->der_y = ds[CAR_Y];
    d->der_psi = ds[CAR_PSI];
    d->der_delta = ds[CAR_DELTA];
    d->der_v_applied = ds[CAR_V];
    d->der_yaw_rate = ds[CAR_YAW_RATE];
    d->der_beta = ds[CAR_BETA];
    d->omega_applied = ds[CAR_PSI] + ds[CAR_BETA];
}

#include "car_hooks.h"
