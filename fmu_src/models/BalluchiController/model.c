/* Balluchi et al. (1996) path tracking: the iSM law (lib/control_law.c) with q = 0. Its only design
 * condition is the path assumption |Rhat| >= R, which is eq. (10) with p = 0 and (y/R)_d = 1
 * (paper, after Theorem 1); the disturbance conditions (13), (18), (19) do not apply to a law
 * designed without disturbances. */
#include "fmu_core.h"

Status model_setup(ModelInstance *inst) {
    ModelData *d = &inst->data;
    if (core_setup_path(inst, d->R) >= ST_ERROR) return ST_ERROR;
    const Path *path = &inst->follower.path;
    char message[PATH_MESSAGE_SIZE];
    if (!ism_check_path_radius(path->R_hat_min, path->min_radius_segment, d->R, 0.0, 1.0, message,
                               sizeof message)) {
        log_error(inst, "Balluchi (1996) needs a path with |Rhat| >= R: %s", message);
        return ST_ERROR;
    }
    return ST_OK;
}

Status model_calculate_values(ModelInstance *inst) {
    ModelData *d = &inst->data;
    IsmLaw law;
    ism_law(core_project_path(inst), d->R, d->v, 0.0, d->phi, &law);
    d->sigma = law.sigma;
    d->omega = law.omega;
    d->v_cmd = d->v;
    return ST_OK;
}
