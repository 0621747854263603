/* Trajectory tracking of a reference point that moves along a path (the FOSM and SOSM
 * baselines, docs/design.md, "Baselines: FOSM", after Mera, Rios and Martinez 2020): the reference
 * pose and turn rate at arc length s_ref, the tracking errors e1, e2, e3 in the vehicle frame, and
 * the sliding variables s1 = e1, s2 = e3 - asin(f(e2)). Python reference:
 * ism_controller/tracking.py. */
#ifndef TRACKING_H
#define TRACKING_H

#include "path_geometry.h"

/* Internal to the FMU binary: see the visibility note in fmu_core.h. */
#if defined(__GNUC__)
#pragma GCC visibility push(hidden)
#endif

typedef struct {
    double x, y, theta; /* reference pose x_d, y_d, theta_d */
    double kappa;       /* path curvature 1/Rhat at s_ref (0 beyond the path end) */
    double omega;       /* reference turn rate w_d = v_d kappa = v_d / Rhat(s_ref) */
} TrackingReference;

typedef struct {
    double e1, e2, e3; /* longitudinal, lateral and heading errors of the reference seen from the vehicle */
    double s1, s2;     /* sliding variables */
} TrackingErrors;

/* The reference point at arc length s_ref >= 0 moving at speed vd. On a closed path s_ref
 * wraps modulo the length (docs/design.md, Paths: closed paths). Beyond the end of an open path
 * it runs on along the end tangent (kappa = 0), so that a vehicle lagging behind it still
 * reaches the path end, where the run stops (path_done). */
void tracking_reference(const Path *path, double s_ref, double vd, TrackingReference *ref);

/* f(e2) = -min(delta1/|e2|, delta2) e2, written as the equal -clamp(delta2 e2, -delta1, delta1)
 * (no division; f(0) = 0). |f| <= delta1 < 1 keeps asin defined. */
double tracking_f(double e2, double delta1, double delta2);

/* e1 = cos(th)(xd-x) + sin(th)(yd-y), e2 = -sin(th)(xd-x) + cos(th)(yd-y), e3 = wrap(thd - th),
 * s1 = e1, s2 = e3 - asin(f(e2)). */
void tracking_errors(const TrackingReference *ref, double x, double y, double theta,
                     double delta1, double delta2, TrackingErrors *e);

/* What FOSM and SOSM compute before their laws, at `elapsed` = t - t_start seconds: the
 * reference point at s_ref = vd elapsed (wrapped on a closed path) and the errors of the pose
 * (x, y, theta) from it. */
typedef struct {
    double s_ref;
    TrackingReference ref;
    TrackingErrors e;
} Tracking;

void tracking_update(const Path *path, double elapsed, double vd, double x, double y,
                     double theta, double delta1, double delta2, Tracking *tr);

/* tracking_update for a model's ModelData `d`, writing the outputs s_ref, e1, e2, e3, s1, s2:
 * FosmController and SosmController give their inputs, parameters and outputs these names. */
#define TRACKING_UPDATE(path, elapsed, d, tr)                                                    \
    do {                                                                                         \
        tracking_update((path), (elapsed), (d)->vd, (d)->x, (d)->y, (d)->theta, (d)->delta1,     \
                        (d)->delta2, (tr));                                                      \
        (d)->s_ref = (tr)->s_ref;                                                                \
        (d)->e1 = (tr)->e.e1;                                                                    \
        (d)->e2 = (tr)->e.e2;                                                                    \
        (d)->e3 = (tr)->e.e3;                                                                    \
        (d)->s1 = (tr)->e.s1;                                                                    \
        (d)->s2 = (tr)->e.s2;                                                                    \
    } while (0)

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#endif
