#include "tracking.h"

#include <math.h>

void tracking_reference(const Path *path, double s_ref, double vd, TrackingReference *ref) {
    if (path->closed || s_ref <= path->length) {
        /* path_point wraps s_ref - L floor(s_ref / L) on a closed path */
        path_point(path, s_ref, &ref->x, &ref->y, &ref->theta, &ref->kappa);
    } else {
        double xe, ye, the, ke;
        path_point(path, path->length, &xe, &ye, &the, &ke);
        double run = s_ref - path->length;
        ref->x = xe + run * cos(the);
        ref->y = ye + run * sin(the);
        ref->theta = the;
        ref->kappa = 0.0;
    }
    ref->omega = vd * ref->kappa;
}

double tracking_f(double e2, double delta1, double delta2) {
    double z = delta2 * e2;
    return -(z < -delta1 ? -delta1 : (z > delta1 ? delta1 : z));
}

void tracking_errors(const TrackingReference *ref, double x, double y, double theta,
                     double delta1, double delta2, TrackingErrors *e) {
    double dx = ref->x - x, dy = ref->y - y;
    double c = cos(theta), sn = sin(theta);
    e->e1 = c * dx + sn * dy;
    e->e2 = -sn * dx + c * dy;
    e->e3 = wrap_angle(ref->theta - theta);
    e->s1 = e->e1;
    e->s2 = e->e3 - asin(tracking_f(e->e2, delta1, delta2));
}
