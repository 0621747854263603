/* Super-twisting trajectory tracking on the FOSM sliding variables (a substitute for the SOSM
 * controller of Mera et al., DESIGN.md sec. 4):
 *   v = vd cos e3 + lambda_v sqrt|s1| sign(s1) + z_v,     z_v' = alpha_v sign(s1),
 *   omega = wd + lambda_w sqrt|s2| sign(s2) + z_w,        z_w' = alpha_w sign(s2). */
#include <math.h>

#include "fmu_core.h"
#include "scalar.h"

Status model_setup(ModelInstance *inst) {
    ModelData *d = &inst->data;
    char message[PATH_MESSAGE_SIZE + 64];
    /* "radius": "R_low" is the vehicle's minimum turning radius R. */
    if (!path_follower_setup(&inst->state.follower, d->path, d->R, message, sizeof message)) {
        log_error(inst, "%s", message);
        return ST_ERROR;
    }
    d->z_v = 0.0;
    d->z_w = 0.0;
    return ST_OK;
}


Status model_calculate_values(ModelInstance *inst) {
    ModelData *d = &inst->data;
    const Path *path = &inst->state.follower.path;
    d->s_ref = path_wrap_s(path, d->vd * (inst->time - inst->start_time));
    TrackingReference ref;
    TrackingErrors e;
    tracking_reference(path, d->s_ref, d->vd, &ref);
    tracking_errors(&ref, d->x, d->y, d->theta, d->delta1, d->delta2, &e);
    d->e1 = e.e1;
    d->e2 = e.e2;
    d->e3 = e.e3;
    d->s1 = e.s1;
    d->s2 = e.s2;
    d->v_law = d->vd * cos(e.e3) + d->lambda_v * sqrt(fabs(e.s1)) * sign(e.s1) + d->z_v;
    d->omega_law = ref.omega + d->lambda_w * sqrt(fabs(e.s2)) * sign(e.s2) + d->z_w;
    /* The vehicle's limits (eq. 2), exactly as DubinsPlant applies them. */
    actuator_limits(d->v_law, d->omega_law, d->R, d->v_max, &d->v_cmd, &d->omega);
    path_follower_project(&inst->state.follower, d->x, d->y, d->theta);
    PATH_FOLLOWER_OUTPUTS(&inst->state.follower, d);
    return ST_OK;
}

Status model_do_step(ModelInstance *inst, double t, double h) {
    /* The sampled controller holds sign(s) over [t, t + h): the integrals grow linearly (exact
     * for the held input). Anti-windup by conditional integration: an integral is frozen while
     * its command is limited and integrating would push it further into the limit (beyond the
     * limit it cannot act, and a wound-up integral delays the recovery when the limit releases);
     * the bounds |z_v| <= v_max, |z_w| <= v_max/R keep it within the actuator range. */
    ModelData *d = &inst->data;
    (void)t;
    path_follower_commit(&inst->state.follower); /* the next step's search hint */
    double sv = sign(d->s1), sw = sign(d->s2);
    if (!((d->v_law > d->v_cmd && sv > 0.0) || (d->v_law < d->v_cmd && sv < 0.0)))
        d->z_v = clamp(d->z_v + h * d->alpha_v * sv, -d->v_max, d->v_max);
    double z_w_max = d->v_max / d->R;
    if (!((d->omega_law > d->omega && sw > 0.0) || (d->omega_law < d->omega && sw < 0.0)))
        d->z_w = clamp(d->z_w + h * d->alpha_w * sw, -z_w_max, z_w_max);
    return ST_OK;
}

void model_release(ModelInstance *inst) { path_follower_release(&inst->state.follower); }
