/* The three path document forms of path_format.h, read from the tree of json_reader.h.
 *
 * The checks and their messages follow the catalogue of docs/design.md, Paths: the string
 * parameter `path`, in its order, so C and Python (ism_controller/path_format.py) report the same
 * first failure. */
#include "path_format.h"
#include "dubins.h"
#include "json_reader.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define DEG (M_PI / 180.0)

/* One document being read: its tree, and where its first failure is written. */
typedef struct {
    const JsonDocument *json;
    char *message;
    size_t size;
    bool failed;
} Reader;

/* "path: <place>: <what>", or "path: <what>" for the top level; only the first failure counts. */
static void fail_at(Reader *r, const char *place, const char *format, ...) {
    if (r->failed) return;
    r->failed = true;
    char what[PATH_MESSAGE_SIZE];
    va_list args;
    va_start(args, format);
    vsnprintf(what, sizeof what, format, args);
    va_end(args);
    if (*place)
        snprintf(r->message, r->size, "path: %s: %s", place, what);
    else
        snprintf(r->message, r->size, "path: %s", what);
}

/* A string for a message: printable ASCII, long ones shortened with "...". */
static void printable(const char *s, size_t n, char *out, size_t size) {
    size_t k = 0;
    for (size_t i = 0; i < n && k + 4 < size; i++) {
        if (i == 200) {
            memcpy(out + k, "...", 3);
            k += 3;
            break;
        }
        unsigned char c = (unsigned char)s[i];
        out[k++] = (c >= 0x20 && c < 0x7F) ? (char)c : '?';
    }
    out[k] = '\0';
}

/* Duplicate keys first, then unknown ones, each in document order. */
static bool check_keys(Reader *r, const JsonNode *obj, const char *place, const char *const *allowed,
                       int n_allowed) {
    const JsonNode *dup;
    if (!json_first_duplicate(r->json, obj, &dup)) {
        fail_at(r, "", "out of memory reading the document");
        return false;
    }
    char key[256];
    if (dup) {
        printable(json_key(r->json, dup), dup->key_len, key, sizeof key);
        fail_at(r, place, "duplicate key '%s'", key);
        return false;
    }
    for (const JsonNode *m = json_first(r->json, obj); m; m = json_next(r->json, m)) {
        int k = 0;
        while (k < n_allowed && !json_key_is(r->json, m, allowed[k])) k++;
        if (k == n_allowed) {
            printable(json_key(r->json, m), m->key_len, key, sizeof key);
            fail_at(r, place, "unknown key '%s'", key);
            return false;
        }
    }
    return true;
}

static bool number(Reader *r, const JsonNode *n, const char *place, const char *name, double *v) {
    if (!n || n->type != JSON_NUMBER) {
        fail_at(r, place, "%s: expected a number", name);
        return false;
    }
    *v = n->number;
    return true;
}

/* |v| <= 1e6 (an overflowing literal, inf, fails here). */
static bool coordinate(Reader *r, const JsonNode *n, const char *place, const char *name, double *v) {
    if (!number(r, n, place, name, v)) return false;
    if (!(fabs(*v) <= 1e6)) {
        fail_at(r, place, "|%s| must be <= 1e6, got %g", name, *v);
        return false;
    }
    return true;
}

/* 0 < v <= 1e6. */
static bool positive(Reader *r, const JsonNode *n, const char *place, const char *name, double *v) {
    if (!number(r, n, place, name, v)) return false;
    if (!(*v > 0.0)) {
        fail_at(r, place, "%s must be > 0, got %g", name, *v);
        return false;
    }
    if (!(*v <= 1e6)) {
        fail_at(r, place, "%s must be <= 1e6, got %g", name, *v);
        return false;
    }
    return true;
}

static bool tuple(Reader *r, const JsonNode *n, int count, const char *place, const char *shape) {
    if (!n || n->type != JSON_ARRAY || n->count != count) {
        fail_at(r, place, "expected %s", shape);
        return false;
    }
    return true;
}

/* [x, y, heading_deg]; the heading is returned in radians. */
static bool pose(Reader *r, const JsonNode *n, const char *place, double out[3]) {
    if (!tuple(r, n, 3, place, "[x, y, heading_deg]")) return false;
    if (!coordinate(r, json_child(r->json, n, 0), place, "x", &out[0]) ||
        !coordinate(r, json_child(r->json, n, 1), place, "y", &out[1]) ||
        !coordinate(r, json_child(r->json, n, 2), place, "heading", &out[2]))
        return false;
    out[2] = out[2] * DEG;
    return true;
}

static bool point(Reader *r, const JsonNode *n, const char *place, double out[2]) {
    return tuple(r, n, 2, place, "[x, y]") && coordinate(r, json_child(r->json, n, 0), place, "x", &out[0]) &&
           coordinate(r, json_child(r->json, n, 1), place, "y", &out[1]);
}

static bool append(Reader *r, Path *path, double kappa, double length) {
    if (r->failed) return false;
    if (!path_append(path, kappa, length, r->message, r->size)) {
        r->failed = true;
        return false;
    }
    return true;
}

static bool build_segments(Reader *r, const JsonNode *doc, Path *path) {
    double start[3];
    if (!pose(r, json_member(r->json, doc, "start"), "start", start)) return false;
    path_init(path, start[0], start[1], start[2]);
    const JsonNode *list = json_member(r->json, doc, "segments");
    if (list->type != JSON_ARRAY || list->count == 0) {
        fail_at(r, "segments", "expected a non-empty array");
        return false;
    }
    if (list->count > PATH_SEGMENTS_LIMIT) {
        fail_at(r, "", "more than %d segments", PATH_SEGMENTS_LIMIT);
        return false;
    }
    static const char *const ELEMENT_KEYS[] = {"line", "arc"};
    int i = 0;
    for (const JsonNode *e = json_first(r->json, list); e; e = json_next(r->json, e), i++) {
        char place[64], at[80];
        snprintf(place, sizeof place, "segments[%d]", i);
        if (e->type != JSON_OBJECT) {
            fail_at(r, place, "expected {\"line\": length} or {\"arc\": [radius, angle_deg]}");
            return false;
        }
        if (!check_keys(r, e, place, ELEMENT_KEYS, 2)) return false;
        if (e->count != 1) {
            fail_at(r, place, "expected exactly one key, 'line' or 'arc'");
            return false;
        }
        const JsonNode *v = json_child(r->json, e, 0);
        if (json_key_is(r->json, v, "line")) {
            snprintf(at, sizeof at, "%s.line", place);
            double length;
            if (!positive(r, v, at, "length", &length) || !append(r, path, 0.0, length))
                return false;
            continue;
        }
        snprintf(at, sizeof at, "%s.arc", place);
        double radius, angle;
        if (!tuple(r, v, 2, at, "[radius, angle_deg]") ||
            !positive(r, json_child(r->json, v, 0), at, "radius", &radius) ||
            !coordinate(r, json_child(r->json, v, 1), at, "angle", &angle))
            return false;
        if (angle == 0.0) {
            fail_at(r, at, "angle must be != 0, got 0");
            return false;
        }
        double a = angle * DEG;
        double length = radius * fabs(a);
        double kappa = (a > 0 ? 1.0 : -1.0) / radius;
        if (!(length > 0.0 && isfinite(kappa))) {
            fail_at(r, at, "radius %g and angle %g give no usable arc (too small)", radius, angle);
            return false;
        }
        if (!append(r, path, kappa, length)) return false;
    }
    return true;
}

static bool same_point(const double *a, const double *b) {
    return hypot(a[0] - b[0], a[1] - b[1]) <= 1e-9;
}

/* Reads the items of the array `list` of the form `key` ("waypoints" or "poses"), `width`
 * numbers each, into out[], refusing an item the `same` as the one before it: what the two
 * forms check alike (as ism_controller/path_format.py, _distinct_items). */
static bool read_distinct(Reader *r, const JsonNode *list, const char *key, int width,
                          bool (*read)(Reader *, const JsonNode *, const char *, double *),
                          bool (*same)(const double *, const double *), double *out) {
    bool ok = true;
    int i = 0;
    for (const JsonNode *e = json_first(r->json, list); ok && e; e = json_next(r->json, e), i++) {
        char place[64];
        snprintf(place, sizeof place, "%s[%d]", key, i);
        ok = read(r, e, place, &out[width * i]);
    }
    for (i = 1; ok && i < list->count; i++)
        if (same(&out[width * i], &out[width * (i - 1)])) {
            char place[64];
            snprintf(place, sizeof place, "%s[%d]", key, i);
            fail_at(r, place, "equals %s[%d]", key, i - 1);
            ok = false;
        }
    return ok;
}

static bool build_waypoints(Reader *r, const JsonNode *list, double rad, bool closed, Path *path) {
    if (list->type != JSON_ARRAY || list->count < 2) {
        fail_at(r, "waypoints", "expected an array of at least 2 waypoints [x, y]");
        return false;
    }
    int n = list->count;
    /* per waypoint P: the leg leaving it (direction h, length l), the turn delta and the
     * fillet's tangent length t there */
    double *P = malloc((size_t)n * 2 * sizeof *P), *h = malloc((size_t)n * sizeof *h);
    double *l = malloc((size_t)n * sizeof *l), *delta = malloc((size_t)n * sizeof *delta);
    double *t = malloc((size_t)n * sizeof *t);
    bool ok = P && h && l && delta && t;
    if (!ok) fail_at(r, "", "out of memory for %d waypoints", n);
    ok = ok && read_distinct(r, list, "waypoints", 2, point, same_point, P);
    int i;
    if (ok && closed) {
        if (same_point(&P[2 * n - 2], P)) n--;
        if (n < 3) {
            fail_at(r, "waypoints", "a closed path needs at least 3 distinct waypoints");
            ok = false;
        }
    }
    int legs = closed ? n : n - 1;
    for (i = 0; ok && i < legs; i++) {
        int j = (i + 1) % n;
        double dx = P[2 * j] - P[2 * i];
        double dy = P[2 * j + 1] - P[2 * i + 1];
        h[i] = atan2(dy, dx);
        l[i] = hypot(dx, dy);
    }
    for (i = 0; ok && i < n; i++) {
        delta[i] = 0.0;
        t[i] = 0.0;
        if (!closed && (i == 0 || i == n - 1)) continue;
        double d = wrap_angle(h[i] - h[(i - 1 + n) % n]); /* h[n-1]: the closing leg */
        if (fabs(d) > M_PI - 1e-9) {
            char place[64];
            snprintf(place, sizeof place, "waypoints[%d]", i);
            fail_at(r, place, "the path turns back on itself there (a 180 deg turn)");
            ok = false;
            break;
        }
        delta[i] = d;
        t[i] = d != 0.0 ? rad * tan(fabs(d) / 2.0) : 0.0;
    }
    for (i = 0; ok && i < legs; i++) {
        int j = (i + 1) % n;
        if (l[i] - t[i] - t[j] < -1e-9) {
            fail_at(r, "", "leg %d (waypoints[%d] to waypoints[%d]) is %g m long but its fillets need %g m",
                    i, i, j, l[i], t[i] + t[j]);
            ok = false;
        }
    }
    if (ok) {
        if (closed)
            path_init(path, P[0] + t[0] * cos(h[0]), P[1] + t[0] * sin(h[0]), h[0]);
        else
            path_init(path, P[0], P[1], h[0]);
    }
    for (i = 0; ok && i < legs; i++) {
        int j = (i + 1) % n;
        double line = l[i] - t[i] - t[j];
        if (line >= 1e-9) ok = append(r, path, 0.0, line);
        if (ok && delta[j] != 0.0)
            ok = append(r, path, (delta[j] > 0 ? 1.0 : -1.0) / rad, rad * fabs(delta[j]));
    }
    free(P);
    free(h);
    free(l);
    free(delta);
    free(t);
    return ok;
}

static bool same_pose(const double *a, const double *b) {
    return hypot(a[0] - b[0], a[1] - b[1]) <= 1e-9 && fabs(wrap_angle(a[2] - b[2])) <= 1e-9;
}

static bool build_poses(Reader *r, const JsonNode *list, double rad, bool closed, Path *path) {
    if (list->type != JSON_ARRAY || list->count < 2) {
        fail_at(r, "poses", "expected an array of at least 2 poses [x, y, heading_deg]");
        return false;
    }
    int n = list->count;
    double *poses = malloc((size_t)n * 3 * sizeof *poses);
    if (!poses) {
        fail_at(r, "", "out of memory for %d poses", n);
        return false;
    }
    bool ok = read_distinct(r, list, "poses", 3, pose, same_pose, poses);
    if (ok) {
        /* goals: poses 1 .. n-1; a closed path drops a last pose equal to the first and
         * plans a final leg back to the first */
        int last = n - 1;
        if (closed && same_pose(&poses[3 * (n - 1)], poses)) last = n - 2;
        path_init(path, poses[0], poses[1], poses[2]);
        for (int i = 1; ok && i <= last + (closed ? 1 : 0); i++) {
            const double *goal = i <= last ? &poses[3 * i] : poses;
            /* From the end pose of the path so far, so rounding does not add up. */
            double from[3];
            path_end_pose(path, &from[0], &from[1], &from[2]);
            DubinsPlan plan;
            if (!dubins_shortest(from, goal, rad, &plan)) {
                char place[64];
                snprintf(place, sizeof place, "poses[%d]", i <= last ? i : 0);
                fail_at(r, place, "no Dubins path found");
                ok = false;
                break;
            }
            for (int k = 0; ok && k < 3; k++) {
                double length = rad * plan.piece[k];
                if (length > 0.0) ok = append(r, path, plan.kappa[k], length);
            }
        }
        if (ok && path->n_segments == 0) {
            fail_at(r, "poses", "the poses give an empty path");
            ok = false;
        }
    }
    free(poses);
    return ok;
}

static bool get_radius(Reader *r, const JsonNode *n, double R_low, double *rad) {
    if (n->type == JSON_STRING) {
        if (!(n->str_len == 5 && memcmp(json_string(r->json, n), "R_low", 5) == 0)) {
            char text[256];
            printable(json_string(r->json, n), n->str_len, text, sizeof text);
            fail_at(r, "", "radius must be a number or \"R_low\", got \"%s\"", text);
            return false;
        }
        if (isnan(R_low)) {
            fail_at(r, "", "radius \"R_low\" needs a controller design (no R_low given)");
            return false;
        }
        if (!(isfinite(R_low) && R_low > 0.0)) {
            fail_at(r, "", "radius \"R_low\" = %g must be > 0", R_low);
            return false;
        }
        if (!(R_low <= 1e6)) {
            fail_at(r, "", "radius \"R_low\" = %g must be <= 1e6", R_low);
            return false;
        }
        *rad = R_low;
        return true;
    }
    return positive(r, n, "", "radius", rad);
}

static const char *const KEYS[] = {"start", "segments", "waypoints", "poses", "radius", "closed"};
static const char *const FORMS[] = {"segments", "waypoints", "poses"};

static bool build_document(Reader *r, double R_low, Path *path) {
    const JsonNode *doc = json_root(r->json);
    if (doc->type != JSON_OBJECT) {
        fail_at(r, "", "the document must be a JSON object");
        return false;
    }
    if (!check_keys(r, doc, "", KEYS, 6)) return false;
    int form = -1;
    for (int f = 0; f < 3; f++) {
        if (!json_member(r->json, doc, FORMS[f])) continue;
        if (form >= 0) {
            fail_at(r, "", "keys '%s' and '%s' cannot be used together", FORMS[form], FORMS[f]);
            return false;
        }
        form = f;
    }
    if (form < 0) {
        fail_at(r, "", "missing key: one of 'segments', 'waypoints', 'poses'");
        return false;
    }
    const char *required = form == 0 ? "start" : "radius";
    for (const JsonNode *m = json_first(r->json, doc); m; m = json_next(r->json, m)) {
        if (!json_key_is(r->json, m, FORMS[form]) && !json_key_is(r->json, m, required) && !json_key_is(r->json, m, "closed")) {
            char key[256];
            printable(json_key(r->json, m), m->key_len, key, sizeof key);
            fail_at(r, "", "key '%s' does not belong to the %s form", key, FORMS[form]);
            return false;
        }
    }
    if (!json_member(r->json, doc, required)) {
        fail_at(r, "", "missing key '%s'", required);
        return false;
    }
    bool closed = false;
    const JsonNode *c = json_member(r->json, doc, "closed");
    if (c) {
        if (c->type != JSON_TRUE && c->type != JSON_FALSE) {
            fail_at(r, "closed", "expected true or false");
            return false;
        }
        closed = c->type == JSON_TRUE;
    }
    double rad = 0.0;
    bool ok;
    if (form == 0)
        ok = build_segments(r, doc, path);
    else if (form == 1)
        ok = get_radius(r, json_member(r->json, doc, "radius"), R_low, &rad) &&
             build_waypoints(r, json_member(r->json, doc, "waypoints"), rad, closed, path);
    else
        ok = get_radius(r, json_member(r->json, doc, "radius"), R_low, &rad) &&
             build_poses(r, json_member(r->json, doc, "poses"), rad, closed, path);
    if (!ok) return false;
    if (!(path->length <= PATH_LENGTH_LIMIT)) {
        fail_at(r, "", "length %g m, more than 1e7 m", path->length);
        return false;
    }
    if (closed) {
        double x, y, theta;
        path_end_pose(path, &x, &y, &theta);
        double miss = hypot(x - path->start_x, y - path->start_y);
        double turn = fabs(wrap_angle(theta - path->start_theta));
        if (!(miss <= 1e-6 && turn <= 1e-6)) {
            fail_at(r, "", "closed is true but the path ends %g m and %g deg from its start",
                    miss, turn / DEG);
            return false;
        }
    }
    path->closed = closed;
    path_finish(path);
    return true;
}

/* ---- entry points ---------------------------------------------------------------------------- */

static const struct {
    const char *name, *document;
} BUILTIN[] = {
    {"paper", "{\"start\": [0, 4, 180], \"segments\": [{\"arc\": [2, 180]}, {\"line\": 4}, "
              "{\"arc\": [2, -180]}]}"},
    {"straight", "{\"start\": [0, 0, 0], \"segments\": [{\"line\": 20}]}"},
    {"circle", "{\"start\": [0, 0, 0], \"segments\": [{\"arc\": [2, 360]}]}"},
};
#define N_BUILTIN (sizeof BUILTIN / sizeof BUILTIN[0])

static bool parse_document(const char *original, double R_low, Path *path, char *message,
                           size_t size) {
    /* Read without the trailing white space, as Python reads the stripped string, so that an
     * error at the end of the input has the same position in both. */
    size_t n = strlen(original);
    while (n > 0 && json_is_space(original[n - 1])) n--;
    char *text = malloc(n + 1);
    if (!text) {
        snprintf(message, size, "path: out of memory for a document of %zu characters", n);
        return false;
    }
    memcpy(text, original, n);
    text[n] = '\0';
    JsonDocument json;
    char what[JSON_MESSAGE_SIZE];
    bool ok = json_read(text, PATH_JSON_MAX_DEPTH, &json, what, sizeof what);
    if (ok) {
        Reader r = {.json = &json, .message = message, .size = size};
        ok = build_document(&r, R_low, path);
        json_free(&json);
    } else {
        snprintf(message, size, "path: %s", what);
    }
    free(text);
    if (!ok) path_free(path);
    return ok;
}

bool path_parse(const char *text, double R_low, Path *path, char *message, size_t size) {
    path_init(path, 0.0, 0.0, 0.0);
    if (size > 0) message[0] = '\0';
    const char *begin = text;
    while (json_is_space(*begin)) begin++;
    if (*begin == '{') return parse_document(text, R_low, path, message, size);
    size_t n = strlen(begin);
    while (n > 0 && json_is_space(begin[n - 1])) n--;
    for (size_t i = 0; i < N_BUILTIN; i++)
        if (strlen(BUILTIN[i].name) == n && strncmp(begin, BUILTIN[i].name, n) == 0)
            return parse_document(BUILTIN[i].document, R_low, path, message, size);
    char name[256];
    printable(begin, n, name, sizeof name);
    int used = snprintf(message, size, "path: unknown path '%s'; known paths:", name);
    for (size_t i = 0; i < N_BUILTIN && used >= 0 && (size_t)used < size; i++)
        used += snprintf(message + used, size - (size_t)used, " %s,", BUILTIN[i].name);
    if (used >= 0 && (size_t)used < size)
        snprintf(message + used, size - (size_t)used, " or a JSON document starting with '{'");
    return false;
}
