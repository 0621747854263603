/* Pure pursuit (Coulter 1992; docs/rivals.md): steer on the arc through the path point a
 * look-ahead distance ahead of the nearest point; the law is lib/geometric_laws.c. */
#include "fmu_core.h"
#include "scalar.h"

Status model_setup(ModelInstance *inst) {
    /* "radius": "R_low" is the vehicle's minimum turning radius R. */
    return core_setup_path(inst, inst->data.R);
}

Status model_calculate_values(ModelInstance *inst) {
    ModelData *d = &inst->data;
    const Projection *pr = core_project_path(inst);
    d->lookahead_distance = pure_pursuit_distance(d->lookahead, d->lookahead_gain, d->v);
    d->omega_law = pure_pursuit_omega(&inst->follower.path, pr, d->x, d->y, d->theta, d->v,
                                      d->lookahead_distance, &d->target_x, &d->target_y);
    actuator_limits(d->v, d->omega_law, d->R, d->v, &d->v_cmd, &d->omega);
    d->saturated = d->omega != d->omega_law;
    return ST_OK;
}
