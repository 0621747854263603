/* LQDG path following (a substitute for Jha et al. 2019,
 * docs/design.md, "Baselines: LQDG substitute"): the saddle-point feedback of the LQ game on the
 * linearised transverse model, u = -(k_y e_y + k_psi e_psi), plus curvature feed-forward v
 * kappa(s_hat). The gains come from ism_controller/lqdg.py. */
#include <math.h>

#include "fmu_core.h"
#include "scalar.h"

Status model_setup(ModelInstance *inst) {
    /* "radius": "R_low" is the vehicle's minimum turning radius R. */
    return core_setup_path(inst, inst->data.R);
}

Status model_calculate_values(ModelInstance *inst) {
    ModelData *d = &inst->data;
    const Projection pr = *core_project_path(inst);
    /* The game lives in unsigned errors (e_y left-positive); eq. (4) signs them with sgn. */
    double e_y = pr.sgn * pr.y_tilde, e_psi = pr.sgn * pr.theta_tilde;
    d->u = -(d->k_y * e_y + d->k_psi * e_psi);
    d->omega_ff = d->v * pr.kappa;
    /* The curvature limit (eq. 2), exactly as DubinsPlant applies it; v itself is not limited. */
    actuator_limits(d->v, d->omega_ff + d->u, d->R, d->v, &d->v_cmd, &d->omega);
    return ST_OK;
}
