/* Reference path geometry: arc-length parametrised chains of line and arc segments and the
 * nearest-point (Frenet) projection of eq. (4). Kept apart from the control law so that a
 * general path format only touches this module. */
#ifndef PATH_H
#define PATH_H

#include <stdbool.h>
#include <stddef.h>

#ifndef M_PI /* not in strict C99 */
#define M_PI 3.14159265358979323846
#endif

/* Internal to the FMU binary: see the visibility note in fmu_core.h. */
#if defined(__GNUC__)
#pragma GCC visibility push(hidden)
#endif

#define PATH_MAX_SEGMENTS 64

typedef struct {
    double x0, y0, theta0; /* start point and heading */
    double kappa;          /* signed curvature 1/Rhat: > 0 turns left, 0 is a straight line */
    double length;
    double s0; /* arc length at the segment start */
    /* Derived once in append() because the projection runs every communication step:
     * the start heading's cosine and sine; for arcs the centre, radius and start angle. */
    double cos_theta0, sin_theta0, cx, cy, radius, phi0;
} PathSegment;

typedef struct {
    PathSegment segments[PATH_MAX_SEGMENTS];
    int n_segments;
    double length;
} Path;

/* Nearest point on the path and the Frenet errors of a pose relative to it (eq. 4). */
typedef struct {
    double s;                 /* arc length s_hat of the nearest point */
    double x_hat, y_hat, theta_hat;
    double kappa;
    double sgn; /* sign(Rhat(s_hat)), +1 on lines (docs/design.md, "Frenet errors: sign convention") */
    double y_tilde, theta_tilde;
} Projection;

double wrap_angle(double a);

/* Fills `path` from a builtin name. For an unknown name, writes the reason and the known
 * names into `message` and returns false. */
bool path_from_name(const char *name, Path *path, char *message, size_t size);

/* Smallest |Rhat| over the path (infinity for a path made of lines only). */
double path_min_radius(const Path *path);

void path_project(const Path *path, double x, double y, double theta, Projection *out);

/* Point (x, y), heading theta and signed curvature kappa at arc length s, with s clamped to
 * [0, length]; at a joint the later segment owns s, so kappa is right-continuous (as
 * ism_controller.paths.Path.evaluate). Used by the trajectory-tracking baselines, whose
 * reference point moves along the path. */
void path_point(const Path *path, double s, double *x, double *y, double *theta, double *kappa);

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#endif
