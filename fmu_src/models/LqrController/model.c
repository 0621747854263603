/* LQR on the path-frame error model (docs/rivals.md, "LQR"): the gains of lib/lqr_law.c for
 * the nearest point's curvature, recomputed at every evaluation (two square roots) so that
 * they follow the path from segment to segment, and the curvature feed-forward read
 * v t_preview ahead. */
#include "fmu_core.h"
#include "scalar.h"

Status model_setup(ModelInstance *inst) {
    return core_setup_path(inst, inst->data.R);
}

Status model_calculate_values(ModelInstance *inst) {
    ModelData *d = &inst->data;
    const Projection *pr = core_project_path(inst);
    const PathFrameError e = path_frame_error(pr);
    LqrGains K = lqr_gains(d->v, e.kappa, d->q_y, d->q_psi, d->r_u);
    d->k_y = K.k_y;
    d->k_psi = K.k_psi;
    double x_p, y_p, theta_p, kappa_p;
    path_point(&inst->follower.path, pr->s + d->v * d->t_preview, &x_p, &y_p, &theta_p, &kappa_p);
    d->omega_ff = d->v * kappa_p;
    d->omega_law = d->omega_ff - (K.k_y * e.e_y + K.k_psi * e.e_psi);
    actuator_limits(d->v, d->omega_law, d->R, d->v, &d->v_cmd, &d->omega);
    d->saturated = d->omega != d->omega_law;
    return ST_OK;
}
