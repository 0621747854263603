/* Balluchi et al. (1996) path tracking: the iSM law (lib/ism_law.c) with q = 0. Its only design
 * condition is the path assumption |Rhat| >= R, which is eq. (10) with p = 0 and (y/R)_d = 1
 * (paper, after Theorem 1); the disturbance conditions (13), (18), (19) do not apply to a law
 * designed without disturbances. */
#include "fmu_core.h"

Status model_setup(ModelInstance *inst) {
    ModelData *d = &inst->data;
    PathFollower *f = &inst->state.follower;
    char message[PATH_MESSAGE_SIZE + 64];
    if (!path_follower_setup(f, d->path, d->R, message, sizeof message)) {
        log_error(inst, "%s", message);
        return ST_ERROR;
    }
    if (!ism_check_path_radius(f->path.R_hat_min, f->path.min_radius_segment, d->R, 0.0, 1.0,
                               message, sizeof message)) {
        log_error(inst, "Balluchi (1996) needs a path with |Rhat| >= R: %s", message);
        return ST_ERROR;
    }
    return ST_OK;
}

Status model_calculate_values(ModelInstance *inst) {
    ModelData *d = &inst->data;
    PathFollower *f = &inst->state.follower;
    IsmLaw law;
    ism_law(path_follower_project(f, d->x, d->y, d->theta), d->R, d->v, 0.0, d->phi, &law);
    PATH_FOLLOWER_OUTPUTS(f, d);
    d->sigma = law.sigma;
    d->omega = law.omega;
    d->v_cmd = d->v;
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
