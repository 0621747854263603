/* FOSM trajectory tracking (docs/design.md, "Baselines: FOSM", after Mera, Rios and Martinez 2020):
 * v = vd cos e3 + rho1 sign(s1), omega = wd + rho2 sign(s2), with the reference point at
 * s_ref = vd (t - t_start) and wd = vd kappa(s_ref). */
#include <math.h>

#include "fmu_core.h"
#include "scalar.h"

Status model_setup(ModelInstance *inst) {
    /* "radius": "R_low" is the vehicle's minimum turning radius R. */
    return core_setup_path(inst, inst->data.R);
}

Status model_calculate_values(ModelInstance *inst) {
    ModelData *d = &inst->data;
    Tracking tr;
    TRACKING_UPDATE(&inst->follower.path, inst->time - inst->start_time, d, &tr);
    d->v_law = d->vd * cos(tr.e.e3) + d->rho1 * sign(tr.e.s1);
    d->omega_law = tr.ref.omega + d->rho2 * sign(tr.e.s2);
    /* The vehicle's limits (eq. 2), exactly as DubinsPlant applies them, so that the command
     * reported here is the one the vehicle executes. */
    actuator_limits(d->v_law, d->omega_law, d->R, d->v_max, &d->v_cmd, &d->omega);
    core_project_path(inst);
    return ST_OK;
}
