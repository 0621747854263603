/* LQDG path following (a substitute for Jha et al. 2019,
 * docs/design.md, "Baselines: LQDG substitute"): the saddle-point feedback of the LQ game on the
 * linearised transverse model, u = -(k_y e_y + k_psi e_psi), plus curvature feed-forward v
 * kappa(s_hat). The gains come from ism_controller/lqdg.py. */
#include <math.h>

#include "fmu_core.h"
#include "scalar.h"

Status model_setup(ModelInstance *inst) {
    ModelData *d = &inst->data;
    char message[256];
    if (!path_from_name(d->path, &inst->state.path, message, sizeof message)) {
        log_error(inst, "%s.", message);
        return ST_ERROR;
    }
    return ST_OK;
}

Status model_calculate_values(ModelInstance *inst) {
    ModelData *d = &inst->data;
    const Path *path = &inst->state.path;
    Projection pr;
    path_project(path, d->x, d->y, d->theta, &pr);
    d->y_tilde = pr.y_tilde;
    d->theta_tilde = pr.theta_tilde;
    d->s = pr.s;
    /* The game lives in unsigned errors (e_y left-positive); eq. (4) signs them with sgn. */
    double e_y = pr.sgn * pr.y_tilde, e_psi = pr.sgn * pr.theta_tilde;
    d->u = -(d->k_y * e_y + d->k_psi * e_psi);
    d->omega_ff = d->v * pr.kappa;
    /* The curvature limit (eq. 2), exactly as DubinsPlant applies it; v itself is not limited. */
    actuator_limits(d->v, d->omega_ff + d->u, d->R, d->v, &d->v_cmd, &d->omega);
    d->path_done = pr.s >= path->length;
    return ST_OK;
}

Status model_do_step(ModelInstance *inst, double t, double h) {
    /* Memoryless: the outputs follow the inputs, which the importer holds over the step. */
    (void)inst;
    (void)t;
    (void)h;
    return ST_OK;
}
