/* iSM path-tracking control law: sigma of eq. (9), omega of eq. (8) or, with a boundary
 * layer phi > 0, eq. (15-16); the law itself is lib/ism_law.c, shared with
 * BalluchiController. This model adds the design checks of Theorems 1-2 and in_S. */
#include "fmu_core.h"

Status model_setup(ModelInstance *inst) {
    ModelData *d = &inst->data;
    ModelState *st = &inst->state;
    char message[512];
    if (!path_from_name(d->path, &st->path, message, sizeof message)) {
        log_error(inst, "%s.", message);
        return ST_ERROR;
    }
    st->design = (IsmDesign){.R = d->R, .p = d->p, .q = d->q, .d1_bar = d->d1_bar,
                             .d2_bar = d->d2_bar, .y_R_d = d->y_R_d, .phi = d->phi};
    if (!ism_check_design(&st->design, path_min_radius(&st->path), message, sizeof message)) {
        log_error(inst, "Inadmissible parameters (Theorems 1-2): %s", message);
        return ST_ERROR;
    }
    return ST_OK;
}

Status model_calculate_values(ModelInstance *inst) {
    ModelData *d = &inst->data;
    ModelState *st = &inst->state;
    IsmLaw law;
    ism_law(&st->path, d->x, d->y, d->theta, d->R, d->v, d->q, d->phi, &law);
    d->y_tilde = law.pr.y_tilde;
    d->theta_tilde = law.pr.theta_tilde;
    d->s = law.pr.s;
    d->sigma = law.sigma;
    d->omega = law.omega;
    d->v_cmd = d->v;
    d->in_S = ism_in_S(&st->design, law.pr.y_tilde, law.pr.theta_tilde);
    d->path_done = law.pr.s >= st->path.length;
    return ST_OK;
}

Status model_do_step(ModelInstance *inst, double t, double h) {
    /* Memoryless: the outputs follow the inputs, which the importer holds over the step. */
    (void)inst;
    (void)t;
    (void)h;
    return ST_OK;
}
