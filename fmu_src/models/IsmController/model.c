/* iSM path-tracking control law: sigma of eq. (9), omega of eq. (8) or, with a boundary
 * layer phi > 0, eq. (15-16). */
#include <math.h>

#include "fmu_core.h"

Status model_setup(ModelInstance *inst) {
    ModelData *d = &inst->data;
    ModelState *st = &inst->state;
    if (!path_from_name(d->path, &st->path)) {
        log_error(inst, "Unknown path '%s'; known paths: %s.", d->path, path_known_names());
        return ST_ERROR;
    }
    st->design = (IsmDesign){.R = d->R, .p = d->p, .q = d->q, .d1_bar = d->d1_bar,
                             .d2_bar = d->d2_bar, .y_R_d = d->y_R_d, .phi = d->phi};
    char message[512];
    if (!ism_check_design(&st->design, path_min_radius(&st->path), message, sizeof message)) {
        log_error(inst, "Inadmissible parameters (Theorems 1-2): %s", message);
        return ST_ERROR;
    }
    return ST_OK;
}

static double sign(double x) { return (x > 0.0) - (x < 0.0); }

Status model_calculate_values(ModelInstance *inst) {
    ModelData *d = &inst->data;
    ModelState *st = &inst->state;
    Projection pr;
    path_project(&st->path, d->x, d->y, d->theta, &pr);
    d->y_tilde = pr.y_tilde;
    d->theta_tilde = pr.theta_tilde;
    d->s = pr.s;
    d->sigma = -pr.y_tilde * (1.0 - d->q) / d->R - sign(pr.theta_tilde) * (1.0 - cos(pr.theta_tilde));
    double u = d->phi > 0.0 ? fmax(-1.0, fmin(1.0, d->sigma / d->phi)) : sign(d->sigma);
    d->omega = pr.sgn * u * d->v / d->R;
    d->v_cmd = d->v;
    d->in_S = ism_in_S(&st->design, pr.y_tilde, pr.theta_tilde);
    d->path_done = pr.s >= st->path.length;
    return ST_OK;
}

Status model_do_step(ModelInstance *inst, double t, double h) {
    /* Memoryless: the outputs follow the inputs, which the importer holds over the step. */
    (void)inst;
    (void)t;
    (void)h;
    return ST_OK;
}
