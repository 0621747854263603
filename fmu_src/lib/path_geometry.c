#include "path_geometry.h"
#include "scalar.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

double wrap_angle(double a) { return a - 2.0 * M_PI * floor((a + M_PI) / (2.0 * M_PI)); }

void path_init(Path *path, double x, double y, double theta) {
    memset(path, 0, sizeof *path);
    path->start_x = x;
    path->start_y = y;
    path->start_theta = theta;
    path->R_hat_min = INFINITY;
    path->min_radius_segment = -1;
}

void path_free(Path *path) {
    free(path->segments);
    path_init(path, 0.0, 0.0, 0.0);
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

void path_end_pose(const Path *path, double *x, double *y, double *theta) {
    if (path->n_segments == 0) {
        *x = path->start_x;
        *y = path->start_y;
        *theta = path->start_theta;
        return;
    }
    const PathSegment *last = &path->segments[path->n_segments - 1];
    point_at(last, last->length, x, y, theta);
}

bool path_append(Path *path, double kappa, double length, char *message, size_t size) {
    if (path->n_segments >= PATH_SEGMENTS_LIMIT) {
        snprintf(message, size, "path: more than %d segments", PATH_SEGMENTS_LIMIT);
        return false;
    }
    if (path->n_segments == path->capacity) {
        /* Geometric growth: documents of 1e5 segments are built in linear time. */
        int capacity = path->capacity ? 2 * path->capacity : 16;
        if (capacity > PATH_SEGMENTS_LIMIT) capacity = PATH_SEGMENTS_LIMIT;
        PathSegment *grown = realloc(path->segments, (size_t)capacity * sizeof *grown);
        if (!grown) {
            snprintf(message, size, "path: out of memory for %d segments", capacity);
            return false;
        }
        path->segments = grown;
        path->capacity = capacity;
    }
    double x0, y0, theta0;
    path_end_pose(path, &x0, &y0, &theta0);
    PathSegment *seg = &path->segments[path->n_segments++];
    memset(seg, 0, sizeof *seg);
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
    return true;
}

void path_finish(Path *path) {
    path->R_hat_min = INFINITY;
    path->min_radius_segment = -1;
    for (int i = 0; i < path->n_segments; i++) {
        const PathSegment *seg = &path->segments[i];
        if (seg->kappa != 0.0 && seg->radius < path->R_hat_min) {
            path->R_hat_min = seg->radius;
            path->min_radius_segment = i;
        }
    }
    path->Lambda = path->min_radius_segment < 0 ? path->length
                                                : fmin(M_PI * path->R_hat_min, path->length);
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

typedef struct {
    int segment;
    double u, x, y, theta, d2;
} Candidate;

/* Nearest point of segment j, its local arc length restricted to [lo, hi] (docs/design.md,
 * Paths: projection: the window cuts long segments); the unrestricted nearest point where it
 * lies inside. */
static void candidate_within(const Path *path, int j, double x, double y, double lo, double hi,
                             Candidate *c) {
    const PathSegment *seg = &path->segments[j];
    double u = nearest_u(seg, x, y);
    if (!(lo <= u && u <= hi)) {
        if (seg->kappa == 0.0) {
            u = clamp(u, lo, hi);
        } else {
            double beta = atan2(y - seg->cy, x - seg->cx);
            double mid = (lo + hi) / 2.0;
            double phi_m = seg->phi0 + seg->kappa * mid;
            u = clamp(wrap_angle(beta - phi_m) / seg->kappa + mid, lo, hi);
        }
    }
    c->segment = j;
    c->u = u;
    point_at(seg, u, &c->x, &c->y, &c->theta);
    c->d2 = (x - c->x) * (x - c->x) + (y - c->y) * (y - c->y);
}

static void candidate(const Path *path, int j, double x, double y, Candidate *c) {
    candidate_within(path, j, x, y, 0.0, path->segments[j].length, c);
}

/* Candidates come in path order: the first is taken as is, so the result is defined even where
 * every d2 overflows to infinity; a later one wins only if strictly nearer (ties: earlier). */
static void consider(const Candidate *c, Candidate *best) {
    if (c->d2 < best->d2) *best = *c;
}

static void search_global(const Path *path, double x, double y, Candidate *best) {
    candidate(path, 0, x, y, best);
    for (int j = 1; j < path->n_segments; j++) {
        Candidate c;
        candidate(path, j, x, y, &c);
        consider(&c, best);
    }
}

/* Arc length from s_k to the start of the m-th forward neighbour (m >= 1), or from the end of
 * the m-th backward neighbour (m <= -1) to s_k, with the operation order of the design. */
static double window_gap(const Path *path, int k, double s_k, int m) {
    const int n = path->n_segments;
    if (m > 0) {
        int i = k + m;
        double gap = path->segments[i % n].s0 - s_k;
        if (i >= n) gap = gap + path->length; /* wrapped past the end of a closed path */
        return gap;
    }
    int i = k + m;
    const PathSegment *seg = &path->segments[i < 0 ? i + n : i];
    double gap = s_k - (seg->s0 + seg->length);
    if (i < 0) gap = gap + path->length; /* wrapped past the start of a closed path */
    return gap;
}

/* The window of docs/design.md, Paths: projection: segment k and its neighbours within arc
 * length W = 2 d_k + Lambda of s_k, never a segment twice, each cut to its part within W. */
static void search_local(const Path *path, const PathHint *hint, double x, double y,
                         Candidate *best) {
    const int n = path->n_segments, k = hint->segment;
    const double s_k = hint->s;
    Candidate own;
    candidate(path, k, x, y, &own);
    const double W = 2.0 * sqrt(own.d2) + path->Lambda;
    int forward = 0, backward = 0;
    while (1 + forward < n && (path->closed || k + forward + 1 < n) &&
           window_gap(path, k, s_k, forward + 1) <= W)
        forward++;
    while (1 + forward + backward < n && (path->closed || k - backward - 1 >= 0) &&
           window_gap(path, k, s_k, -(backward + 1)) <= W)
        backward++;
    for (int m = -backward; m <= forward; m++) {
        const int j = ((k + m) % n + n) % n;
        const double length = path->segments[j].length;
        double lo, hi;
        if (m == 0) {
            lo = fmax(0.0, hint->u - W);
            hi = fmin(length, hint->u + W);
        } else if (m > 0) {
            lo = 0.0;
            hi = fmin(length, W - window_gap(path, k, s_k, m));
        } else {
            lo = fmax(0.0, length - (W - window_gap(path, k, s_k, m)));
            hi = length;
        }
        Candidate c;
        if (m == 0 && lo <= own.u && own.u <= hi)
            c = own; /* what candidate_within gives where the nearest point lies inside */
        else
            candidate_within(path, j, x, y, lo, hi, &c);
        if (m == -backward)
            *best = c;
        else
            consider(&c, best);
    }
}

void path_project(const Path *path, const PathHint *hint, double x, double y, double theta,
                  Projection *out) {
    memset(out, 0, sizeof *out);
    out->sgn = 1.0;
    if (path->n_segments == 0) return; /* never reached: set-up refuses an empty path */
    Candidate best;
    if (hint && hint->valid && hint->segment >= 0 && hint->segment < path->n_segments)
        search_local(path, hint, x, y, &best);
    else
        search_global(path, x, y, &best);
    const PathSegment *seg = &path->segments[best.segment];
    out->segment = best.segment;
    out->u = best.u;
    out->s = seg->s0 + best.u;
    /* The end of a closed path is its start: a point within 1e-9 m of the end is at s = 0, so a
     * vehicle placed at s = 0 does not count a lap at its first step (docs/design.md, Paths:
     * projection). */
    if (path->closed && out->s >= path->length - PATH_CLOSE_SNAP) out->s = 0.0;
    out->x_hat = best.x;
    out->y_hat = best.y;
    out->theta_hat = best.theta;
    out->kappa = seg->kappa;
    out->sgn = out->kappa < 0.0 ? -1.0 : 1.0;
    out->y_tilde =
        out->sgn * ((y - out->y_hat) * cos(out->theta_hat) - (x - out->x_hat) * sin(out->theta_hat));
    out->theta_tilde = out->sgn * wrap_angle(theta - out->theta_hat);
}

int path_laps(const Path *path, const PathHint *hint, const Projection *pr) {
    if (!path->closed || !hint || !hint->valid) return 0;
    double ds = pr->s - hint->s_wrapped;
    if (ds < -path->length / 2.0) return hint->laps + 1;
    if (ds > path->length / 2.0) return hint->laps - 1;
    return hint->laps;
}

double path_wrap_s(const Path *path, double s) {
    return path->closed ? s - path->length * floor(s / path->length) : s;
}

void path_point(const Path *path, double s, double *x, double *y, double *theta, double *kappa) {
    if (path->n_segments == 0) {
        *x = path->start_x;
        *y = path->start_y;
        *theta = path->start_theta;
        *kappa = 0.0;
        return;
    }
    s = path->closed ? path_wrap_s(path, s) : clamp(s, 0.0, path->length);
    /* Binary search for the last segment with s0 <= s: the reference point of the tracking
     * baselines moves every step, and a linear scan would grow with the segment count. */
    int lo = 0, hi = path->n_segments - 1;
    while (lo < hi) {
        int mid = lo + (hi - lo + 1) / 2;
        if (path->segments[mid].s0 <= s)
            lo = mid;
        else
            hi = mid - 1;
    }
    const PathSegment *seg = &path->segments[lo];
    point_at(seg, clamp(s - seg->s0, 0.0, seg->length), x, y, theta);
    *kappa = seg->kappa;
}
