/* iSM path-tracking control law: sigma of eq. (9), omega of eq. (8) or, with a boundary
 * layer phi > 0, eq. (15-16); the law itself is lib/control_law.c, shared with
 * BalluchiController, or with law = "implicit" the implicit sampled law of lib/implicit_law.c.
 * This model adds the design checks of Theorems 1-2 (with the corrected Theorem 1's q >= p
 * unless allow_q_below_p), in_S, and the check of the communication step against the sampled
 * loop's h_max (docs/sampled-loop.md, "The FMU's check of its step"). */
#include <string.h>

#include "fmu_core.h"

/* The `law` parameter: "sign" is the explicit law of eq. (8), with phi > 0 eq. (15-16), as
 * when `law` is left at its default; "layer" asks for eq. (15-16) and so needs phi > 0;
 * "implicit" has no layer, so phi must be 0. */
static Status setup_law(ModelInstance *inst) {
    ModelData *d = &inst->data;
    ModelState *st = &inst->state;
    if (strcmp(d->law, "sign") == 0) {
        st->law = LAW_EXPLICIT;
    } else if (strcmp(d->law, "layer") == 0) {
        if (!(d->phi > 0.0)) {
            log_error(inst, "law = \"layer\" needs a boundary layer phi > 0 (eq. 15-16), got "
                      "phi = %g; law = \"sign\" is the law of eq. (8).", d->phi);
            return ST_ERROR;
        }
        st->law = LAW_EXPLICIT;
    } else if (strcmp(d->law, "implicit") == 0) {
        if (d->phi != 0.0) {
            log_error(inst, "law = \"implicit\" has no boundary layer: set phi = 0, got "
                      "phi = %g (law = \"layer\" is eq. 15-16).", d->phi);
            return ST_ERROR;
        }
        st->law = LAW_IMPLICIT;
    } else {
        log_error(inst, "Unknown law \"%.64s\": choose sign, layer or implicit.", d->law);
        return ST_ERROR;
    }
    return ST_OK;
}

static bool sampling_check_from_name(const char *name, SamplingCheck *check) {
    static const struct {
        const char *name;
        SamplingCheck check;
    } CHECKS[] = {{"warn", SAMPLING_CHECK_WARN},
                  {"refuse", SAMPLING_CHECK_REFUSE},
                  {"off", SAMPLING_CHECK_OFF}};
    for (size_t i = 0; i < sizeof CHECKS / sizeof CHECKS[0]; i++)
        if (strcmp(name, CHECKS[i].name) == 0) {
            *check = CHECKS[i].check;
            return true;
        }
    return false;
}

Status model_setup(ModelInstance *inst) {
    ModelData *d = &inst->data;
    ModelState *st = &inst->state;
    char message[PATH_MESSAGE_SIZE];
    st->design = (IsmDesign){.R = d->R, .p = d->p, .q = d->q, .d1_bar = d->d1_bar,
                             .d2_bar = d->d2_bar, .y_R_d = d->y_R_d, .phi = d->phi};
    if (setup_law(inst) >= ST_ERROR) return ST_ERROR;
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
    if (!sampling_check_from_name(d->sampling_check, &st->sampling_check)) {
        log_error(inst, "Unknown sampling_check '%s'; known values: warn, refuse, off.",
                  d->sampling_check);
        return ST_ERROR;
    }
    Ordering ordering;
    if (!ordering_from_name(d->ordering, &ordering, message, sizeof message)) {
        log_error(inst, "%s (the master's ordering the sampling check assumes).", message);
        return ST_ERROR;
    }
    st->limit = sampled_h_max(&st->design, d->v, d->allow_q_below_p, path->R_hat_min, ordering,
                              d->tau_omega, d->delay_omega);
    return ST_OK;
}

/* The law is memoryless (the outputs are recomputed from the inputs); a step only checks h.
 * Every h < h_max is covered, so h >= h_max (or an undefined h_max) is reported. */
Status model_do_step(ModelInstance *inst, double t, double h) {
    (void)t;
    ModelState *st = &inst->state;
    const SampledLimit *lim = &st->limit;
    if (st->sampling_check == SAMPLING_CHECK_OFF || h < lim->h_max) return ST_OK;
    if (st->sampling_check == SAMPLING_CHECK_WARN && st->sampling_warned) return ST_OK;
    const ModelData *d = &inst->data;
    const IsmDesign *g = &st->design;
    char why[160];
    if (isnan(lim->h_max))
        snprintf(why, sizeof why, "h_max is not defined: the design violates Theorems 1-2 (v = %g m/s)",
                 d->v);
    else if (lim->h_max == 0.0)
        snprintf(why, sizeof why, "no step is covered (%s)",
                 g->q < g->p ? "q < p: S is not invariant even in continuous time"
                             : "the actuator's lag or delay uses up the margin");
    else
        snprintf(why, sizeof why, "the invariant set %s is not proved at this step",
                 lim->k_limits ? "K = {|sigma| <= phi, |y_tilde| <= Y0}" : "S");
    char radius[48] = "lines only";
    if (isfinite(inst->follower.path.R_hat_min))
        snprintf(radius, sizeof radius, "smallest |R_hat| = %g m", inst->follower.path.R_hat_min);
    Status status = st->sampling_check == SAMPLING_CHECK_REFUSE ? ST_ERROR : ST_WARNING;
    fmu_log(inst, status, status == ST_ERROR ? "logStatusError" : "logStatusWarning",
            "doStep: the communication step h = %.9g s is not below h_max = %.9g s of the "
            "sampled loop (docs/sampled-loop.md) for the design R = %g m, v = %g m/s, p = %g, "
            "q = %g, (y/R)_d = %g, d1_bar = %g, d2_bar = %g, phi = %g on this path (%s), %s, tau_omega = %g s, delay_omega = %g s: %s. %s",
            h, lim->h_max, g->R, d->v, g->p, g->q, g->y_R_d, g->d1_bar, g->d2_bar, g->phi,
            radius, d->ordering, d->tau_omega, d->delay_omega, why,
            status == ST_ERROR ? "sampling_check = \"refuse\" stops here; choose a step below "
                                 "h_max or set sampling_check = \"warn\" or \"off\"."
                               : "Reported once per instance (sampling_check = \"warn\").");
    st->sampling_warned = true;
    return status;
}

Status model_calculate_values(ModelInstance *inst) {
    const Projection *pr = core_project_path(inst);
    ModelData *d = &inst->data;
    IsmLaw law;
    ism_law(pr, d->R, d->v, d->q, d->phi, &law);
    d->sigma = law.sigma;
    d->omega = law.omega;
    if (inst->state.law == LAW_IMPLICIT) {
        char message[PATH_MESSAGE_SIZE];
        if (!implicit_omega(pr->y_tilde, pr->theta_tilde, pr->kappa, pr->sgn, d->R, d->v, d->q,
                            d->h_law, &d->omega, message, sizeof message)) {
            log_error(inst, "Implicit law at t = %.17g: %s", inst->time, message);
            return ST_ERROR;
        }
    }
    d->v_cmd = d->v;
    d->in_S = ism_in_S(&inst->state.design, pr->y_tilde, pr->theta_tilde);
    return ST_OK;
}
