/* Rear-wheel feedback (Samson 1992; docs/rivals.md): curvature feed-forward plus Lyapunov
 * feedback on the path-frame errors; the law is lib/geometric_laws.c. */
#include "fmu_core.h"
#include "scalar.h"

Status model_setup(ModelInstance *inst) {
    return core_setup_path(inst, inst->data.R);
}

Status model_calculate_values(ModelInstance *inst) {
    ModelData *d = &inst->data;
    const PathFrameError e = path_frame_error(core_project_path(inst));
    d->omega_law = rear_wheel_omega(&e, d->v, d->k_e, d->k_psi);
    actuator_limits(d->v, d->omega_law, d->R, d->v, &d->v_cmd, &d->omega);
    d->saturated = d->omega != d->omega_law;
    return ST_OK;
}
