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

/* Index of the last segment with s0 <= s (the first for s < 0): at a joint the later segment
 * owns s. A binary search: the projection's window and the tracking baselines' reference point
 * look it up every step, and a linear scan would grow with the segment count. */
static int segment_at(const Path *path, double s) {
    int lo = 0, hi = path->n_segments - 1;
    while (lo < hi) {
        int mid = lo + (hi - lo + 1) / 2;
        if (path->segments[mid].s0 <= s)
            lo = mid;
        else
            hi = mid - 1;
    }
    return lo;
}

/* The window of docs/design.md, Paths: projection: the arc-length interval [s_k - W, s_k + W],
 * W = 2 d_k + Lambda, on the path unrolled over its laps (closed paths) or cut to [0, length]
 * (open ones). Every piece of a segment inside it is a candidate, in order along the path from
 * the window's start, so on a closed path the same segment counts twice where the window
 * crosses the end of the path into its own start. A window of a whole lap or more is the
 * global search. */
static void search_local(const Path *path, const PathHint *hint, double x, double y,
                         Candidate *best) {
    const int n = path->n_segments;
    const double L = path->length;
    Candidate own;
    candidate(path, hint->segment, x, y, &own);
    const double W = 2.0 * sqrt(own.d2) + path->Lambda;
    if (path->closed && !(2.0 * W < L)) {
        search_global(path, x, y, best);
        return;
    }
    double a = hint->s - W, b = hint->s + W;
    double base = 0.0; /* arc length of the start of the lap the walk is on */
    if (!path->closed) {
        a = fmax(a, 0.0);
        b = fmin(b, L);
    } else if (a < 0.0) {
        base = -L; /* the window starts on the previous lap */
    }
    int j = segment_at(path, a - base);
    for (int count = 0; count <= n; count++) {
        const PathSegment *seg = &path->segments[j];
        const double start = base + seg->s0;
        if (count > 0 && start > b) break;
        Candidate c;
        candidate_within(path, j, x, y, fmin(fmax(0.0, a - start), seg->length),
                         fmin(seg->length, b - start), &c);
        if (count == 0)
            *best = c;
        else
            consider(&c, best);
        if (++j == n) {
            if (!path->closed) break;
            j = 0;
            base = base + L;
        }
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
    const PathSegment *seg = &path->segments[segment_at(path, s)];
    point_at(seg, clamp(s - seg->s0, 0.0, seg->length), x, y, theta);
    *kappa = seg->kappa;
}

bool path_check_tube(const Path *path, double half_width, char *message, size_t size) {
    const double L = path->length, Lambda = path->Lambda;
    /* An open path no longer than its window has no pair Lambda apart along it. */
    if (path->n_segments == 0 || (!path->closed && !(Lambda < L))) return true;
    const double reach = Lambda + (2.0 + 3.0 * PATH_TUBE_STEP) * half_width;
    const double step = fmax(half_width / 16.0, L / PATH_TUBE_SAMPLES);
    const long N = (long)ceil(L / step);
    const double delta = L / (double)N;
    long m_lo = (long)ceil(Lambda / delta) - 1, m_hi = (long)floor(reach / delta) + 1;
    if (m_lo < 1) m_lo = 1;
    if (path->closed && m_hi > N / 2) m_hi = N / 2;
    if (!path->closed && m_hi > N) m_hi = N;
    const long n_points = path->closed ? N : N + 1;
    double *px = malloc((size_t)n_points * sizeof *px), *py = malloc((size_t)n_points * sizeof *py);
    if (!px || !py) {
        free(px);
        free(py);
        snprintf(message, size, "path: out of memory checking its tube (%ld points)", n_points);
        return false;
    }
    for (long k = 0; k < n_points; k++) {
        double theta, kappa;
        path_point(path, (double)k * delta, &px[k], &py[k], &theta, &kappa);
    }
    const double limit = 2.0 * half_width + delta;
    bool ok = true;
    for (long i = 0; ok && i < n_points; i++) {
        for (long m = m_lo; m <= m_hi; m++) {
            long j = i + m;
            if (j >= n_points) {
                if (!path->closed) break;
                j -= N;
            }
            double d = hypot(px[j] - px[i], py[j] - py[i]);
            if (d <= limit) {
                double s_i = (double)i * delta, s_j = (double)j * delta;
                snprintf(message, size,
                         "path: its tube |y_tilde| < %g m overlaps itself: s = %g m (segment %d) "
                         "and s = %g m (segment %d) are %g m apart, %g m along the path; the "
                         "projection needs more than 2 x %g m + %g m there "
                         "(docs/design.md, Paths: exactness of the projection)",
                         half_width, s_i, segment_at(path, s_i), s_j, segment_at(path, s_j), d,
                         (double)m * delta, half_width, delta);
                ok = false;
                break;
            }
        }
    }
    free(px);
    free(py);
    return ok;
}
