#include "path.h"
#include "scalar.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

double wrap_angle(double a) { return a - 2.0 * M_PI * floor((a + M_PI) / (2.0 * M_PI)); }

static void append(Path *path, double x0, double y0, double theta0, double kappa, double length) {
    PathSegment *seg = &path->segments[path->n_segments++];
    seg->x0 = x0;
    seg->y0 = y0;
    seg->theta0 = theta0;
    seg->kappa = kappa;
    seg->length = length;
    seg->s0 = path->length;
    path->length += length;
    seg->cos_theta0 = cos(theta0);
    seg->sin_theta0 = sin(theta0);
    if (kappa != 0.0) {
        seg->cx = x0 - sin(theta0) / kappa;
        seg->cy = y0 + cos(theta0) / kappa;
        seg->radius = 1.0 / fabs(kappa);
        seg->phi0 = atan2(y0 - seg->cy, x0 - seg->cx);
    }
}

/* The paper's path (Sec. 4): left half circle of radius 2 from (0,4) to (0,0), a line to
 * (4,0), a right half circle of radius 2 to (4,-4). */
static void paper_path(Path *path) {
    path->n_segments = 0;
    path->length = 0.0;
    append(path, 0.0, 4.0, M_PI, 0.5, 2.0 * M_PI);
    append(path, 0.0, 0.0, 0.0, 0.0, 4.0);
    append(path, 4.0, 0.0, 0.0, -0.5, 2.0 * M_PI);
}

/* Test paths: a 20 m straight line, and a full left circle of radius 2 through the origin. */
static void straight_path(Path *path) {
    path->n_segments = 0;
    path->length = 0.0;
    append(path, 0.0, 0.0, 0.0, 0.0, 20.0);
}

static void circle_path(Path *path) {
    path->n_segments = 0;
    path->length = 0.0;
    append(path, 0.0, 0.0, 0.0, 0.5, 4.0 * M_PI);
}

static const struct {
    const char *name;
    void (*build)(Path *);
} BUILTIN[] = {{"paper", paper_path}, {"straight", straight_path}, {"circle", circle_path}};

bool path_from_name(const char *name, Path *path, char *message, size_t size) {
    size_t n = sizeof BUILTIN / sizeof BUILTIN[0];
    for (size_t i = 0; i < n; i++)
        if (strcmp(name, BUILTIN[i].name) == 0) {
            BUILTIN[i].build(path);
            return true;
        }
    int used = snprintf(message, size, "Unknown path '%s'; known paths:", name);
    for (size_t i = 0; i < n && used >= 0 && (size_t)used < size; i++)
        used += snprintf(message + used, size - (size_t)used, "%s %s", i ? "," : "", BUILTIN[i].name);
    return false;
}

double path_min_radius(const Path *path) {
    double r = INFINITY;
    for (int i = 0; i < path->n_segments; i++)
        if (path->segments[i].kappa != 0.0) r = fmin(r, 1.0 / fabs(path->segments[i].kappa));
    return r;
}


/* Local arc length of the point of `seg` nearest to (x, y). */
static double nearest_u(const PathSegment *seg, double x, double y) {
    if (seg->kappa == 0.0)
        return clamp((x - seg->x0) * seg->cos_theta0 + (y - seg->y0) * seg->sin_theta0, 0.0,
                     seg->length);
    /* Measuring the angle about the arc's middle puts the wrap cut opposite the arc, so points
     * beyond either end clamp to the nearer end. */
    double phi_mid = seg->phi0 + seg->kappa * seg->length / 2.0;
    double beta = atan2(y - seg->cy, x - seg->cx);
    return clamp(wrap_angle(beta - phi_mid) / seg->kappa + seg->length / 2.0, 0.0, seg->length);
}

static void point_at(const PathSegment *seg, double u, double *x, double *y, double *theta) {
    if (seg->kappa == 0.0) {
        *x = seg->x0 + u * seg->cos_theta0;
        *y = seg->y0 + u * seg->sin_theta0;
    } else {
        double phi = seg->phi0 + seg->kappa * u;
        *x = seg->cx + seg->radius * cos(phi);
        *y = seg->cy + seg->radius * sin(phi);
    }
    *theta = seg->theta0 + seg->kappa * u;
}

void path_project(const Path *path, double x, double y, double theta, Projection *out) {
    double best_d2 = INFINITY;
    for (int i = 0; i < path->n_segments; i++) {
        const PathSegment *seg = &path->segments[i];
        double u = nearest_u(seg, x, y), px, py, pth;
        point_at(seg, u, &px, &py, &pth);
        double d2 = (x - px) * (x - px) + (y - py) * (y - py);
        if (d2 < best_d2) { /* strict: on a tie the earlier segment wins */
            best_d2 = d2;
            out->s = seg->s0 + u;
            out->x_hat = px;
            out->y_hat = py;
            out->theta_hat = pth;
            out->kappa = seg->kappa;
        }
    }
    out->sgn = out->kappa < 0.0 ? -1.0 : 1.0;
    out->y_tilde =
        out->sgn * ((y - out->y_hat) * cos(out->theta_hat) - (x - out->x_hat) * sin(out->theta_hat));
    out->theta_tilde = out->sgn * wrap_angle(theta - out->theta_hat);
}

void path_point(const Path *path, double s, double *x, double *y, double *theta, double *kappa) {
    s = clamp(s, 0.0, path->length);
    int i = path->n_segments - 1;
    while (i > 0 && s < path->segments[i].s0) i--;
    const PathSegment *seg = &path->segments[i];
    point_at(seg, clamp(s - seg->s0, 0.0, seg->length), x, y, theta);
    *kappa = seg->kappa;
}
