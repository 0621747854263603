/* Reference path geometry: arc-length parametrised chains of line and arc segments, chained
 * from a start pose (docs/design.md, Paths: segments and chaining), and the nearest-point
 * (Frenet) projection of eq. (4), global or in a window around a committed hint
 * (docs/design.md, Paths: projection). The documents that describe a path are read by
 * path_format.c; this module knows only segments. Python reference:
 * ism_controller/path_geometry.py. */
#ifndef PATH_GEOMETRY_H
#define PATH_GEOMETRY_H

#include <stdbool.h>
#include <stddef.h>

#ifndef M_PI /* not in strict C99 */
#define M_PI 3.14159265358979323846
#endif

/* Internal to the FMU binary: see the visibility note in fmu_core.h. */
#if defined(__GNUC__)
#pragma GCC visibility push(hidden)
#endif

/* Limits of docs/design.md, Paths: the string parameter `path` (validation). */
#define PATH_SEGMENTS_LIMIT 100000
#define PATH_LENGTH_LIMIT 1e7 /* checked on the finished path */
/* The step condition of path_check_tube: the nearest point moves by at most PATH_TUBE_STEP
 * half-widths between two commits. */
#define PATH_TUBE_STEP 0.05
/* Grid points of path_check_tube at most: longer paths are checked on a coarser grid. */
#define PATH_TUBE_SAMPLES 1e6
/* On a closed path a projection at s >= length - PATH_CLOSE_SNAP is at s = 0. */
#define PATH_CLOSE_SNAP 1e-9

typedef struct {
    double x0, y0, theta0; /* start point and heading */
    double kappa;          /* signed curvature 1/Rhat: > 0 turns left, 0 is a straight line */
    double length;
    double s0; /* arc length at the segment start */
    /* Derived once in path_append() because the projection runs every communication step:
     * the start heading's cosine and sine; for arcs the centre, radius and start angle. */
    double cos_theta0, sin_theta0, cx, cy, radius, phi0;
} PathSegment;

typedef struct {
    PathSegment *segments; /* heap, n_segments used of capacity; NULL while empty */
    int n_segments, capacity;
    double length;
    bool closed;
    double start_x, start_y, start_theta; /* the pose the first segment starts from */
    double R_hat_min;       /* smallest arc radius, INFINITY for lines only */
    int min_radius_segment; /* first segment attaining R_hat_min, -1 for lines only */
    double Lambda;          /* window length min(pi R_hat_min, length) of the local projection */
} Path;

/* Nearest point on the path and the Frenet errors of a pose relative to it (eq. 4). */
typedef struct {
    int segment;    /* index of the winning segment */
    double u;       /* local arc length on that segment */
    double s;       /* arc length s_hat of the nearest point; in [0, length) on closed paths */
    double x_hat, y_hat, theta_hat;
    double kappa;
    double sgn; /* sign(Rhat(s_hat)), +1 on lines (docs/design.md, "Frenet errors: sign convention") */
    double y_tilde, theta_tilde;
} Projection;

/* The committed nearest point the local projection searches around (docs/design.md, Paths:
 * projection). s is the unwrapped s0 + u of `segment`, so the window is measured on it even
 * where a closed path wraps. */
typedef struct {
    bool valid; /* false: no doStep yet, the projection is global */
    int segment;
    double u;         /* local arc length of the committed projection on `segment` */
    double s;         /* s0 + u, not wrapped */
    double s_wrapped; /* its output s (wrapped on a closed path), which laps compare against */
    int laps;
} PathHint;

double wrap_angle(double a);

/* An empty path starting at the pose (x, y, theta). */
void path_init(Path *path, double x, double y, double theta);
void path_free(Path *path); /* releases the segments; the path is empty afterwards */

/* Appends a segment of curvature kappa and length > 0 starting at the end pose of the path.
 * Returns false with a message on a failed allocation or beyond the limits. */
bool path_append(Path *path, double kappa, double length, char *message, size_t size);

/* End pose of the path (its start pose while empty). */
void path_end_pose(const Path *path, double *x, double *y, double *theta);

/* Fills R_hat_min, min_radius_segment and Lambda; call once after the last path_append. */
void path_finish(Path *path);

/* Nearest point of eq. (4): over all segments without a valid hint, else in the window around
 * it. The projection is defined for every finite input (the first candidate is the fallback
 * where squared distances overflow). */
void path_project(const Path *path, const PathHint *hint, double x, double y, double theta,
                  Projection *out);

/* The path's condition for the windowed projection to be the nearest point on the vehicle's
 * branch for every pose in the tube |y_tilde| < half_width (docs/design.md, Paths: exactness of
 * the projection): two points between Lambda and Lambda + (2 + 3 PATH_TUBE_STEP) half_width apart along the path
 * (the shorter way round on a closed path) are more than 2 half_width apart in the plane,
 * checked on a grid of spacing delta <= half_width/16 with the margin delta. Returns false with
 * a message naming the first two grid points too close. Call after path_finish. */
bool path_check_tube(const Path *path, double half_width, char *message, size_t size);

/* Lap count of a new projection against the committed hint (closed paths; 0 on open ones). */
int path_laps(const Path *path, const PathHint *hint, const Projection *pr);

/* Arc length s wrapped into [0, length) on closed paths (s - L floor(s/L)); unchanged on open ones. */
double path_wrap_s(const Path *path, double s);

/* Point (x, y), heading theta and signed curvature kappa at arc length s: wrapped on closed
 * paths, clamped to [0, length] on open ones; at a joint the later segment owns s, so kappa is
 * right-continuous. Used by the trajectory-tracking baselines, whose reference point moves
 * along the path. */
void path_point(const Path *path, double s, double *x, double *y, double *theta, double *kappa);

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#endif
