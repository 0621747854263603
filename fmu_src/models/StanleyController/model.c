/* Stanley (Hoffmann et al. 2007; docs/rivals.md): steer the kinematic bicycle of wheelbase L
 * against the heading and the cross-track error; the law is lib/geometric_laws.c. The steering
 * limit atan(L/R) is the turn-rate limit |omega| <= v/R of eq. (2) seen through
 * omega = v tan(delta)/L. */
#include <math.h>

#include "fmu_core.h"
#include "scalar.h"

Status model_setup(ModelInstance *inst) {
    return core_setup_path(inst, inst->data.R);
}

Status model_calculate_values(ModelInstance *inst) {
    ModelData *d = &inst->data;
    const PathFrameError e = path_frame_error(core_project_path(inst));
    d->delta_law = stanley_delta(&e, d->v, d->k, d->k_soft);
    double delta_max = atan(d->wheelbase / d->R);
    double delta = clamp(d->delta_law, -delta_max, delta_max);
    /* omega_law is v tan(delta_law)/L where tan is finite and monotone, |delta_law| < pi/2;
     * beyond, the law asks for more than any finite turn rate and the limit holds it. */
    d->omega_law = fabs(d->delta_law) < 0.5 * M_PI - 1e-9
                       ? d->v * tan(d->delta_law) / d->wheelbase
                       : sign(d->delta_law) * d->v / d->R;
    d->v_cmd = d->v;
    d->omega = d->v * tan(delta) / d->wheelbase;
    d->saturated = delta != d->delta_law;
    return ST_OK;
}
