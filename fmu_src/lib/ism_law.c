#include "ism_law.h"
#include "scalar.h"

#include <math.h>


void ism_law(const Path *path, double x, double y, double theta, double R, double v, double q,
             double phi, IsmLaw *out) {
    Projection *pr = &out->pr;
    path_project(path, x, y, theta, pr);
    out->sigma = -pr->y_tilde * (1.0 - q) / R - sign(pr->theta_tilde) * (1.0 - cos(pr->theta_tilde));
    double u = phi > 0.0 ? fmax(-1.0, fmin(1.0, out->sigma / phi)) : sign(out->sigma);
    out->omega = pr->sgn * u * v / R;
}
