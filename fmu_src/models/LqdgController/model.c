/* LQDG path following (a substitute for Jha et al. 2019, DESIGN.md sec. 4): the saddle-point
 * feedback of the LQ game on the linearised transverse model, u = -(k_y e_y + k_psi e_psi),
 * plus curvature feed-forward v kappa(s_hat). The gains come from ism_controller/lqdg.py. */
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
    PathFollower *f = &inst->state.follower;
    const Projection pr = *path_follower_project(f, d->x, d->y, d->theta);
    PATH_FOLLOWER_OUTPUTS(f, d);
    /* The game lives in unsigned errors (e_y left-positive); eq. (4) signs them with sgn. */
    double e_y = pr.sgn * pr.y_tilde, e_psi = pr.sgn * pr.theta_tilde;
    d->u = -(d->k_y * e_y + d->k_psi * e_psi);
    d->omega_ff = d->v * pr.kappa;
    /* The curvature limit (eq. 2), exactly as DubinsPlant applies it; v itself is not limited. */
    actuator_limits(d->v, d->omega_ff + d->u, d->R, d->v, &d->v_cmd, &d->omega);
    return ST_OK;
}

Status model_do_step(ModelInstance *inst, double t, double h) {
    /* The law is memoryless; the nearest point is committed as the next step's search hint. */
    (void)t;
    (void)h;
    path_follower_commit(&inst->state.follower);
    return ST_OK;
}

void model_release(ModelInstance *inst) { path_follower_release(&inst->state.follower); }
