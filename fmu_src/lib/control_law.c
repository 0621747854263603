#include "control_law.h"
#include "scalar.h"

#include <math.h>


void ism_law(const Projection *pr, double R, double v, double q, double phi, IsmLaw *out) {
    out->sigma = -pr->y_tilde * (1.0 - q) / R - sign(pr->theta_tilde) * (1.0 - cos(pr->theta_tilde));
    double u = phi > 0.0 ? fmax(-1.0, fmin(1.0, out->sigma / phi)) : sign(out->sigma);
    out->omega = pr->sgn * u * v / R;
}
