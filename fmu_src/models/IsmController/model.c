/* iSM path-tracking control law: sigma of eq. (9), omega of eq. (8) or, with a boundary
 * layer phi > 0, eq. (15-16); the law itself is lib/control_law.c, shared with
 * BalluchiController. This model adds the design checks of Theorems 1-2 (with the corrected
 * Theorem 1's q >= p unless allow_q_below_p) and in_S. */
#include "fmu_core.h"

Status model_setup(ModelInstance *inst) {
    ModelData *d = &inst->data;
    ModelState *st = &inst->state;
    char message[PATH_MESSAGE_SIZE];
    st->design = (IsmDesign){.R = d->R, .p = d->p, .q = d->q, .d1_bar = d->d1_bar,
                             .d2_bar = d->d2_bar, .y_R_d = d->y_R_d, .phi = d->phi};
    /* The design first (eq. 19, 13, 18): "radius": "R_low" needs a valid R_low. */
    if (!ism_check_design(&st->design, message, sizeof message)) {
        log_error(inst, "Inadmissible parameters (Theorems 1-2): %s", message);
        return ST_ERROR;
    }
    if (!d->allow_q_below_p && !ism_check_q_at_least_p(&st->design, message, sizeof message)) {
        log_error(inst, "Inadmissible parameters (Theorem 1, corrected): %s", message);
        return ST_ERROR;
    }
    if (core_setup_path(inst, ism_R_low(d->R, d->p, d->y_R_d)) >= ST_ERROR) return ST_ERROR;
    const Path *path = &inst->follower.path;
    if (!ism_check_path_radius(path->R_hat_min, path->min_radius_segment, d->R, d->p, d->y_R_d,
                               message, sizeof message)) {
        log_error(inst, "Inadmissible parameters (Theorems 1-2): %s", message);
        return ST_ERROR;
    }
    /* The windowed projection is the nearest point on the vehicle's branch only where the tube
     * of S does not overlap itself within a window (docs/design.md, Paths: exactness). */
    char tube[PATH_MESSAGE_SIZE];
    if (!path_check_tube(path, d->y_R_d * d->R, tube, sizeof tube)) {
        log_error(inst, "Inadmissible parameters (Theorems 1-2): %s", tube);
        return ST_ERROR;
    }
    return ST_OK;
}

Status model_calculate_values(ModelInstance *inst) {
    const Projection *pr = core_project_path(inst);
    ModelData *d = &inst->data;
    IsmLaw law;
    ism_law(pr, d->R, d->v, d->q, d->phi, &law);
    d->sigma = law.sigma;
    d->omega = law.omega;
    d->v_cmd = d->v;
    d->in_S = ism_in_S(&inst->state.design, pr->y_tilde, pr->theta_tilde);
    return ST_OK;
}
