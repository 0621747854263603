/* iSM path-tracking control law: sigma of eq. (9), omega of eq. (8) or, with a boundary
 * layer phi > 0, eq. (15-16); the law itself is lib/ism_law.c, shared with
 * BalluchiController. This model adds the design checks of Theorems 1-2 and in_S. */
#include <math.h>

#include "fmu_core.h"

Status model_setup(ModelInstance *inst) {
    ModelData *d = &inst->data;
    ModelState *st = &inst->state;
    char message[PATH_MESSAGE_SIZE + 64];
    st->design = (IsmDesign){.R = d->R, .p = d->p, .q = d->q, .d1_bar = d->d1_bar,
                             .d2_bar = d->d2_bar, .y_R_d = d->y_R_d, .phi = d->phi};
    /* The design first (eq. 19, 13, 18): "radius": "R_low" needs a valid R_low. */
    if (!ism_check_design(&st->design, INFINITY, -1, message, sizeof message)) {
        log_error(inst, "Inadmissible parameters (Theorems 1-2): %s", message);
        return ST_ERROR;
    }
    double R_low = ism_R_low(d->R, d->p, d->y_R_d);
    if (!path_follower_setup(&st->follower, d->path, R_low, message, sizeof message)) {
        log_error(inst, "%s", message);
        return ST_ERROR;
    }
    const Path *path = &st->follower.path;
    if (!ism_check_design(&st->design, path->R_hat_min, path->min_radius_segment, message,
                          sizeof message)) {
        log_error(inst, "Inadmissible parameters (Theorems 1-2): %s", message);
        return ST_ERROR;
    }
    return ST_OK;
}

Status model_calculate_values(ModelInstance *inst) {
    ModelData *d = &inst->data;
    ModelState *st = &inst->state;
    const Projection *pr = path_follower_project(&st->follower, d->x, d->y, d->theta);
    IsmLaw law;
    ism_law(pr, d->R, d->v, d->q, d->phi, &law);
    PATH_FOLLOWER_OUTPUTS(&st->follower, d);
    d->sigma = law.sigma;
    d->omega = law.omega;
    d->v_cmd = d->v;
    d->in_S = ism_in_S(&st->design, pr->y_tilde, pr->theta_tilde);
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
