/* Balluchi et al. (1996) path tracking: the iSM law (lib/ism_law.c) with q = 0. Its only design
 * condition is the path assumption |Rhat| >= R, which is eq. (10) with p = 0 and (y/R)_d = 1
 * (paper, after Theorem 1); the disturbance conditions (13), (18), (19) do not apply to a law
 * designed without disturbances. */
#include "fmu_core.h"

Status model_setup(ModelInstance *inst) {
    ModelData *d = &inst->data;
    ModelState *st = &inst->state;
    char message[256];
    if (!path_from_name(d->path, &st->path, message, sizeof message)) {
        log_error(inst, "%s.", message);
        return ST_ERROR;
    }
    double R_low = ism_R_low(d->R, 0.0, 1.0);
    double radius = path_min_radius(&st->path);
    if (radius < R_low - 1e-12) {
        log_error(inst,
                  "Balluchi (1996) needs a path with |Rhat| >= R (eq. 10 with p = 0): the path's "
                  "smallest |Rhat| is %g, R = %g.",
                  radius, d->R);
        return ST_ERROR;
    }
    return ST_OK;
}

Status model_calculate_values(ModelInstance *inst) {
    ModelData *d = &inst->data;
    IsmLaw law;
    ism_law(&inst->state.path, d->x, d->y, d->theta, d->R, d->v, 0.0, d->phi, &law);
    d->y_tilde = law.pr.y_tilde;
    d->theta_tilde = law.pr.theta_tilde;
    d->s = law.pr.s;
    d->sigma = law.sigma;
    d->omega = law.omega;
    d->v_cmd = d->v;
    d->path_done = law.pr.s >= inst->state.path.length;
    return ST_OK;
}

Status model_do_step(ModelInstance *inst, double t, double h) {
    /* Memoryless: the outputs follow the inputs, which the importer holds over the step. */
    (void)inst;
    (void)t;
    (void)h;
    return ST_OK;
}
