/* FOSM trajectory tracking (DESIGN.md sec. 4, after Mera, Rios and Martinez 2020):
 * v = vd cos e3 + rho1 sign(s1), omega = wd + rho2 sign(s2), with the reference point at
 * s_ref = vd (t - t_start) and wd = vd kappa(s_ref). */
#include <math.h>

#include "fmu_core.h"
#include "scalar.h"

Status model_setup(ModelInstance *inst) {
    ModelData *d = &inst->data;
    char message[PATH_MESSAGE_SIZE + 64];
    /* "radius": "R_low" is the vehicle's minimum turning radius R. */
    if (!path_follower_setup(&inst->state.follower, d->path, d->R, message, sizeof message)) {
        log_error(inst, "%s", message);
        return ST_ERROR;
    }
    return ST_OK;
}


Status model_calculate_values(ModelInstance *inst) {
    ModelData *d = &inst->data;
    const Path *path = &inst->state.follower.path;
    d->s_ref = path_wrap_s(path, d->vd * (inst->time - inst->start_time));
    TrackingReference ref;
    TrackingErrors e;
    tracking_reference(path, d->s_ref, d->vd, &ref);
    tracking_errors(&ref, d->x, d->y, d->theta, d->delta1, d->delta2, &e);
    d->e1 = e.e1;
    d->e2 = e.e2;
    d->e3 = e.e3;
    d->s1 = e.s1;
    d->s2 = e.s2;
    d->v_law = d->vd * cos(e.e3) + d->rho1 * sign(e.s1);
    d->omega_law = ref.omega + d->rho2 * sign(e.s2);
    /* The vehicle's limits (eq. 2), exactly as DubinsPlant applies them, so that the command
     * reported here is the one the vehicle executes. */
    actuator_limits(d->v_law, d->omega_law, d->R, d->v_max, &d->v_cmd, &d->omega);
    path_follower_project(&inst->state.follower, d->x, d->y, d->theta);
    PATH_FOLLOWER_OUTPUTS(&inst->state.follower, d);
    return ST_OK;
}

Status model_do_step(ModelInstance *inst, double t, double h) {
    /* The reference point follows the FMU time, which the core advances; the nearest point is
     * committed as the next step's search hint. */
    (void)t;
    (void)h;
    path_follower_commit(&inst->state.follower);
    return ST_OK;
}

void model_release(ModelInstance *inst) { path_follower_release(&inst->state.follower); }
