/* A small JSON reader (RFC 8259) and the three path document forms.
 *
 * Written by hand because an FMU must be standalone C: its binary is loaded into importers we do
 * not control and rebuilt from its sources/ by `fmpy compile`, so it cannot depend on a JSON
 * library being installed. The reader builds a flat tree of nodes (indices, no pointers),
 * recursion is bounded by PATH_JSON_MAX_DEPTH, and numbers are converted by strtod on a copy
 * whose decimal point is the current locale's, so they are correctly rounded whatever
 * LC_NUMERIC the importing process has set. */
#include "path_json.h"
#include "dubins.h"

#include <ctype.h>
#include <locale.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define DEG (M_PI / 180.0)

/* ---- JSON tree ----------------------------------------------------------------------------- */

typedef enum { J_NULL, J_FALSE, J_TRUE, J_NUMBER, J_STRING, J_ARRAY, J_OBJECT } JType;

typedef struct {
    JType type;
    int count;          /* children of an array or object */
    int first, next;    /* first child, next sibling; -1 for none */
    size_t key, key_len; /* member of an object: its key in the string arena */
    size_t str, str_len; /* string value in the arena */
    double number;
} JNode;

typedef struct {
    const char *text;
    size_t pos;
    JNode *nodes;
    int n_nodes, cap_nodes;
    char *arena;
    size_t arena_len, arena_cap;
    char *message;
    size_t size;
    bool failed;
} Reader;

static void fail(Reader *r, const char *format, ...) {
    if (r->failed) return;
    r->failed = true;
    va_list args;
    va_start(args, format);
    vsnprintf(r->message, r->size, format, args);
    va_end(args);
}

static void syntax(Reader *r, size_t at, const char *what) {
    fail(r, "path: malformed JSON at character %zu: %s", at, what);
}

static int new_node(Reader *r, JType type) {
    if (r->n_nodes == r->cap_nodes) {
        int cap = r->cap_nodes ? 2 * r->cap_nodes : 64;
        if (cap < r->cap_nodes || (size_t)cap > SIZE_MAX / sizeof(JNode)) {
            fail(r, "path: the document is too large");
            return -1;
        }
        JNode *grown = realloc(r->nodes, (size_t)cap * sizeof *grown);
        if (!grown) {
            fail(r, "path: out of memory reading the document");
            return -1;
        }
        r->nodes = grown;
        r->cap_nodes = cap;
    }
    JNode *n = &r->nodes[r->n_nodes];
    memset(n, 0, sizeof *n);
    n->type = type;
    n->first = n->next = -1;
    return r->n_nodes++;
}

static bool arena_put(Reader *r, const char *bytes, size_t n) {
    if (r->arena_len + n + 1 > r->arena_cap) {
        size_t cap = r->arena_cap ? r->arena_cap : 256;
        while (cap < r->arena_len + n + 1) cap *= 2;
        char *grown = realloc(r->arena, cap);
        if (!grown) {
            fail(r, "path: out of memory reading the document");
            return false;
        }
        r->arena = grown;
        r->arena_cap = cap;
    }
    memcpy(r->arena + r->arena_len, bytes, n);
    r->arena_len += n;
    r->arena[r->arena_len] = '\0';
    return true;
}

static bool is_ws(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }

static void skip_ws(Reader *r) {
    while (is_ws(r->text[r->pos])) r->pos++;
}

static int hex_digit(char c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

static bool read_hex4(Reader *r, size_t at, unsigned *value) {
    *value = 0;
    for (int i = 0; i < 4; i++) {
        int h = hex_digit(r->text[at + (size_t)i]);
        if (h < 0) return false;
        *value = *value * 16 + (unsigned)h;
    }
    return true;
}

static bool put_utf8(Reader *r, unsigned cp) {
    char b[4];
    size_t n;
    if (cp < 0x80) {
        b[0] = (char)cp;
        n = 1;
    } else if (cp < 0x800) {
        b[0] = (char)(0xC0 | (cp >> 6));
        b[1] = (char)(0x80 | (cp & 0x3F));
        n = 2;
    } else if (cp < 0x10000) {
        b[0] = (char)(0xE0 | (cp >> 12));
        b[1] = (char)(0x80 | ((cp >> 6) & 0x3F));
        b[2] = (char)(0x80 | (cp & 0x3F));
        n = 3;
    } else {
        b[0] = (char)(0xF0 | (cp >> 18));
        b[1] = (char)(0x80 | ((cp >> 12) & 0x3F));
        b[2] = (char)(0x80 | ((cp >> 6) & 0x3F));
        b[3] = (char)(0x80 | (cp & 0x3F));
        n = 4;
    }
    return arena_put(r, b, n);
}

/* A string at r->pos (the opening quote), unescaped into the arena. */
static bool read_string(Reader *r, size_t *offset, size_t *length) {
    size_t start = r->pos;
    r->pos++;
    *offset = r->arena_len;
    for (;;) {
        size_t run = r->pos;
        while (r->text[r->pos] != '"' && r->text[r->pos] != '\\' &&
               (unsigned char)r->text[r->pos] >= 0x20)
            r->pos++;
        if (!arena_put(r, r->text + run, r->pos - run)) return false;
        char c = r->text[r->pos];
        if (c == '"') {
            r->pos++;
            *length = r->arena_len - *offset;
            return true;
        }
        if (c == '\0') {
            syntax(r, start, "unterminated string");
            return false;
        }
        if (c != '\\') {
            syntax(r, r->pos, "control character in a string");
            return false;
        }
        char e = r->text[r->pos + 1];
        const char *simple = strchr("\"\\/bfnrt", e);
        if (e != '\0' && simple) {
            static const char decoded[] = "\"\\/\b\f\n\r\t";
            if (!arena_put(r, &decoded[simple - "\"\\/bfnrt"], 1)) return false;
            r->pos += 2;
            continue;
        }
        if (e != 'u') {
            syntax(r, r->pos, "invalid escape in a string");
            return false;
        }
        unsigned cp;
        if (!read_hex4(r, r->pos + 2, &cp)) {
            syntax(r, r->pos, "invalid \\u escape in a string");
            return false;
        }
        r->pos += 6;
        unsigned low;
        if (cp >= 0xD800 && cp < 0xDC00 && r->text[r->pos] == '\\' && r->text[r->pos + 1] == 'u' &&
            read_hex4(r, r->pos + 2, &low) && low >= 0xDC00 && low < 0xE000) {
            cp = 0x10000 + ((cp - 0xD800) << 10) + (low - 0xDC00);
            r->pos += 6;
        }
        if (!put_utf8(r, cp)) return false;
    }
}

/* A number token per the JSON grammar, converted with strtod on a copy that uses the current
 * locale's decimal point. */
static bool read_number(Reader *r, double *value) {
    const char *t = r->text;
    size_t start = r->pos, p = r->pos;
    if (t[p] == '-') p++;
    if (t[p] == '0') {
        p++;
    } else if (t[p] >= '1' && t[p] <= '9') {
        while (isdigit((unsigned char)t[p])) p++;
    } else {
        syntax(r, start, "invalid number");
        return false;
    }
    size_t point = 0;
    if (t[p] == '.') {
        point = p++;
        if (!isdigit((unsigned char)t[p])) {
            syntax(r, start, "invalid number");
            return false;
        }
        while (isdigit((unsigned char)t[p])) p++;
    }
    if (t[p] == 'e' || t[p] == 'E') {
        p++;
        if (t[p] == '+' || t[p] == '-') p++;
        if (!isdigit((unsigned char)t[p])) {
            syntax(r, start, "invalid number");
            return false;
        }
        while (isdigit((unsigned char)t[p])) p++;
    }
    const char *decimal = localeconv()->decimal_point;
    if (!decimal || !*decimal) decimal = ".";
    size_t dlen = strlen(decimal), n = p - start;
    char local[128], *copy = local;
    if (n + dlen + 1 > sizeof local) {
        copy = malloc(n + dlen + 1);
        if (!copy) {
            fail(r, "path: out of memory reading the document");
            return false;
        }
    }
    size_t k = 0;
    for (size_t i = start; i < p; i++) {
        if (point && i == point) {
            memcpy(copy + k, decimal, dlen);
            k += dlen;
        } else {
            copy[k++] = t[i];
        }
    }
    copy[k] = '\0';
    *value = strtod(copy, NULL);
    if (copy != local) free(copy);
    r->pos = p;
    return true;
}

static bool literal(Reader *r, const char *word) {
    size_t n = strlen(word);
    if (strncmp(r->text + r->pos, word, n) != 0) return false;
    r->pos += n;
    return true;
}

static int read_value(Reader *r, int depth);

static int read_container(Reader *r, int depth, bool object) {
    int node = new_node(r, object ? J_OBJECT : J_ARRAY);
    if (node < 0) return -1;
    r->pos++;
    skip_ws(r);
    char close = object ? '}' : ']';
    if (r->text[r->pos] == close) {
        r->pos++;
        return node;
    }
    int last = -1;
    for (;;) {
        size_t key = 0, key_len = 0;
        if (object) {
            if (r->text[r->pos] != '"') {
                syntax(r, r->pos, "expected a string key");
                return -1;
            }
            if (!read_string(r, &key, &key_len)) return -1;
            skip_ws(r);
            if (r->text[r->pos] != ':') {
                syntax(r, r->pos, "expected ':'");
                return -1;
            }
            r->pos++;
            skip_ws(r);
        }
        int child = read_value(r, depth + 1);
        if (child < 0) return -1;
        r->nodes[child].key = key;
        r->nodes[child].key_len = key_len;
        if (last < 0)
            r->nodes[node].first = child;
        else
            r->nodes[last].next = child;
        last = child;
        r->nodes[node].count++;
        skip_ws(r);
        char c = r->text[r->pos];
        if (c == ',') {
            r->pos++;
            skip_ws(r);
            continue;
        }
        if (c == close) {
            r->pos++;
            return node;
        }
        syntax(r, r->pos, object ? "expected ',' or '}'" : "expected ',' or ']'");
        return -1;
    }
}

static int read_value(Reader *r, int depth) {
    char c = r->text[r->pos];
    if ((c == '{' || c == '[') && depth >= PATH_JSON_MAX_DEPTH) {
        char what[64];
        snprintf(what, sizeof what, "nesting deeper than %d", PATH_JSON_MAX_DEPTH);
        syntax(r, r->pos, what);
        return -1;
    }
    if (c == '{') return read_container(r, depth, true);
    if (c == '[') return read_container(r, depth, false);
    if (c == '"') {
        int node = new_node(r, J_STRING);
        if (node < 0) return -1;
        size_t off, len;
        if (!read_string(r, &off, &len)) return -1;
        r->nodes[node].str = off;
        r->nodes[node].str_len = len;
        return node;
    }
    if (c == '-' || (c >= '0' && c <= '9')) {
        double value;
        if (!read_number(r, &value)) return -1;
        int node = new_node(r, J_NUMBER);
        if (node >= 0) r->nodes[node].number = value;
        return node;
    }
    JType type = J_NULL;
    if (literal(r, "true"))
        type = J_TRUE;
    else if (literal(r, "false"))
        type = J_FALSE;
    else if (!literal(r, "null")) {
        syntax(r, r->pos, "expected a value");
        return -1;
    }
    return new_node(r, type);
}

/* ---- document forms ------------------------------------------------------------------------ */

static const char *const KEYS[] = {"start", "segments", "waypoints", "poses", "radius", "closed"};
enum { K_START, K_SEGMENTS, K_WAYPOINTS, K_POSES, K_RADIUS, K_CLOSED, N_KEYS };

static const char *arena_str(const Reader *r, size_t offset) { return r->arena + offset; }

/* A key for a message: printable ASCII, at most 40 characters. */
static void printable(const char *s, size_t n, char *out, size_t size) {
    size_t k = 0;
    for (size_t i = 0; i < n && k + 4 < size; i++) {
        if (i == 40) {
            out[k++] = '.';
            out[k++] = '.';
            out[k++] = '.';
            break;
        }
        unsigned char c = (unsigned char)s[i];
        out[k++] = (c >= 0x20 && c < 0x7F) ? (char)c : '?';
    }
    out[k] = '\0';
}

static bool key_is(const Reader *r, const JNode *n, const char *key) {
    return n->key_len == strlen(key) && memcmp(arena_str(r, n->key), key, n->key_len) == 0;
}

static const JNode *child(const Reader *r, const JNode *n, int i) {
    int c = n->first;
    while (i-- > 0 && c >= 0) c = r->nodes[c].next;
    return c >= 0 ? &r->nodes[c] : NULL;
}

/* A finite number at `where`. */
static bool get_number(Reader *r, const JNode *n, const char *where, double *value) {
    if (!n || n->type != J_NUMBER) {
        fail(r, "path: %s: expected a number", where);
        return false;
    }
    if (!isfinite(n->number)) {
        fail(r, "path: %s: must be finite, got %g", where, n->number);
        return false;
    }
    *value = n->number;
    return true;
}

static bool check_abs(Reader *r, const char *where, const char *name, double v, double limit) {
    if (fabs(v) > limit) {
        fail(r, "path: %s: |%s| must be <= %g, got %g", where, name, limit, v);
        return false;
    }
    return true;
}

static bool check_positive(Reader *r, const char *where, const char *name, double v) {
    if (!(v > 0.0)) {
        fail(r, "path: %s: %s must be > 0, got %g", where, name, v);
        return false;
    }
    if (v > 1e6) {
        fail(r, "path: %s: %s must be <= 1e6, got %g", where, name, v);
        return false;
    }
    return true;
}

/* [x, y] or [x, y, heading_deg] at `where`; the heading is returned in degrees. */
static bool get_point(Reader *r, const JNode *n, const char *where, int arity, double out[3]) {
    if (!n || n->type != J_ARRAY || n->count != arity) {
        fail(r, "path: %s: expected %s", where, arity == 2 ? "[x, y]" : "[x, y, heading_deg]");
        return false;
    }
    static const char *const NAMES[] = {"x", "y", "heading_deg"};
    for (int i = 0; i < arity; i++) {
        char at[96];
        snprintf(at, sizeof at, "%s[%d]", where, i);
        if (!get_number(r, child(r, n, i), at, &out[i])) return false;
        if (!check_abs(r, at, NAMES[i], out[i], 1e6)) return false;
    }
    return true;
}

static bool append(Reader *r, Path *path, double kappa, double length) {
    if (r->failed) return false;
    if (!path_append(path, kappa, length, r->message, r->size)) {
        r->failed = true;
        return false;
    }
    return true;
}

static bool build_segments(Reader *r, const JNode *start, const JNode *segments, Path *path) {
    double pose[3];
    if (!get_point(r, start, "start", 3, pose)) return false;
    path_init(path, pose[0], pose[1], pose[2] * DEG);
    if (!segments || segments->type != J_ARRAY || segments->count == 0) {
        fail(r, "path: segments: expected a non-empty array");
        return false;
    }
    int i = 0;
    for (int c = segments->first; c >= 0; c = r->nodes[c].next, i++) {
        const JNode *e = &r->nodes[c];
        char where[64];
        snprintf(where, sizeof where, "segments[%d]", i);
        if (e->type != J_OBJECT || e->count != 1) {
            fail(r, "path: %s: expected {\"line\": L} or {\"arc\": [radius, angle_deg]}", where);
            return false;
        }
        const JNode *v = child(r, e, 0);
        char at[96];
        if (key_is(r, v, "line")) {
            snprintf(at, sizeof at, "%s.line", where);
            double length;
            if (!get_number(r, v, at, &length) || !check_positive(r, at, "length", length))
                return false;
            if (!append(r, path, 0.0, length)) return false;
        } else if (key_is(r, v, "arc")) {
            snprintf(at, sizeof at, "%s.arc", where);
            if (v->type != J_ARRAY || v->count != 2) {
                fail(r, "path: %s: expected [radius, angle_deg]", at);
                return false;
            }
            double radius, angle_deg;
            char item[112];
            snprintf(item, sizeof item, "%s[0]", at);
            if (!get_number(r, child(r, v, 0), item, &radius)) return false;
            snprintf(item, sizeof item, "%s[1]", at);
            if (!get_number(r, child(r, v, 1), item, &angle_deg)) return false;
            if (!check_positive(r, at, "radius", radius)) return false;
            if (angle_deg == 0.0) {
                fail(r, "path: %s: angle_deg must be != 0", at);
                return false;
            }
            if (!check_abs(r, at, "angle_deg", angle_deg, 1e6)) return false;
            double a = angle_deg * DEG;
            if (!append(r, path, (a > 0 ? 1.0 : -1.0) / radius, radius * fabs(a))) return false;
        } else {
            char key[64];
            printable(arena_str(r, v->key), v->key_len, key, sizeof key);
            fail(r, "path: %s: unknown key '%s'", where, key);
            return false;
        }
    }
    return true;
}

/* The fillet arc turning by delta (radians) with radius rad, left out for delta == 0. */
static bool append_fillet(Reader *r, Path *path, double delta, double rad) {
    if (delta == 0.0) return true;
    return append(r, path, (delta > 0 ? 1.0 : -1.0) / rad, rad * fabs(delta));
}

static bool build_waypoints(Reader *r, const JNode *list, double rad, bool closed, Path *path) {
    if (!list || list->type != J_ARRAY || list->count < 2) {
        fail(r, "path: waypoints: expected an array of at least 2 points [x, y]");
        return false;
    }
    int n = list->count;
    double *P = malloc((size_t)n * 2 * sizeof *P);
    /* per waypoint: leg direction h and length l of the leg leaving it, turn delta, tangent t */
    double *h = malloc((size_t)n * sizeof *h), *l = malloc((size_t)n * sizeof *l);
    double *delta = malloc((size_t)n * sizeof *delta), *t = malloc((size_t)n * sizeof *t);
    bool ok = P && h && l && delta && t;
    if (!ok) fail(r, "path: out of memory for %d waypoints", n);
    int i = 0;
    for (int c = list->first; ok && c >= 0; c = r->nodes[c].next, i++) {
        char where[64];
        snprintf(where, sizeof where, "waypoints[%d]", i);
        double pt[3];
        ok = get_point(r, &r->nodes[c], where, 2, pt);
        if (!ok) break;
        P[2 * i] = pt[0];
        P[2 * i + 1] = pt[1];
        if (i > 0 && pt[0] == P[2 * i - 2] && pt[1] == P[2 * i - 1]) {
            fail(r, "path: %s: equals waypoints[%d]", where, i - 1);
            ok = false;
        }
    }
    if (ok && closed && hypot(P[2 * n - 2] - P[0], P[2 * n - 1] - P[1]) <= 1e-9) n--;
    if (ok && closed && n < 3) {
        fail(r, "path: waypoints: a closed path needs at least 3 distinct waypoints");
        ok = false;
    }
    int legs = closed ? n : n - 1;
    for (i = 0; ok && i < legs; i++) {
        int j = (i + 1) % n;
        double dx = P[2 * j] - P[2 * i], dy = P[2 * j + 1] - P[2 * i + 1];
        h[i] = atan2(dy, dx);
        l[i] = hypot(dx, dy);
    }
    for (i = 0; ok && i < n; i++) {
        bool corner = closed || (i > 0 && i < n - 1);
        delta[i] = 0.0;
        t[i] = 0.0;
        if (!corner) continue;
        int before = (i - 1 + n) % n;
        delta[i] = wrap_angle(h[i] - h[before]);
        if (fabs(delta[i]) > M_PI - 1e-9) {
            fail(r, "path: waypoints[%d]: the path reverses there", i);
            ok = false;
            break;
        }
        t[i] = rad * tan(fabs(delta[i]) / 2.0);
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
        if (line < -1e-9) {
            fail(r,
                 "path: leg %d (waypoints[%d] to waypoints[%d]) is %g m long but its fillets "
                 "need %g m",
                 i, i, j, l[i], t[i] + t[j]);
            ok = false;
            break;
        }
        if (line >= 1e-9) ok = append(r, path, 0.0, line);
        if (ok) ok = append_fillet(r, path, delta[j], rad);
    }
    free(P);
    free(h);
    free(l);
    free(delta);
    free(t);
    return ok;
}

static bool build_poses(Reader *r, const JNode *list, double rad, Path *path) {
    if (!list || list->type != J_ARRAY || list->count < 2) {
        fail(r, "path: poses: expected an array of at least 2 poses [x, y, heading_deg]");
        return false;
    }
    double before[3] = {0.0, 0.0, 0.0};
    int i = 0;
    for (int c = list->first; c >= 0; c = r->nodes[c].next, i++) {
        char where[64];
        snprintf(where, sizeof where, "poses[%d]", i);
        double pose[3];
        if (!get_point(r, &r->nodes[c], where, 3, pose)) return false;
        pose[2] *= DEG;
        if (i == 0) {
            path_init(path, pose[0], pose[1], pose[2]);
        } else {
            if (hypot(pose[0] - before[0], pose[1] - before[1]) <= 1e-9 &&
                fabs(wrap_angle(pose[2] - before[2])) <= 1e-9) {
                fail(r, "path: %s: equals poses[%d]", where, i - 1);
                return false;
            }
            /* Each leg starts from the end pose of the path so far, so rounding does not add up. */
            double from[3];
            path_end_pose(path, &from[0], &from[1], &from[2]);
            DubinsPlan plan;
            if (!dubins_shortest(from, pose, rad, &plan)) {
                fail(r, "path: %s: no Dubins path found", where);
                return false;
            }
            for (int k = 0; k < 3; k++) {
                double length = rad * plan.piece[k];
                if (length > 0.0 && !append(r, path, plan.kappa[k], length)) return false;
            }
        }
        memcpy(before, pose, sizeof before);
    }
    return true;
}

static bool get_radius(Reader *r, const JNode *n, double R_low, double *rad) {
    if (n->type == J_STRING && n->str_len == 5 && memcmp(arena_str(r, n->str), "R_low", 5) == 0) {
        if (!(R_low > 0.0) || !isfinite(R_low)) {
            fail(r, "path: radius: \"R_low\" is not available here (R_low = %g)", R_low);
            return false;
        }
        *rad = R_low;
    } else if (n->type != J_NUMBER) {
        fail(r, "path: radius: expected a number or \"R_low\"");
        return false;
    } else if (!get_number(r, n, "radius", rad)) {
        return false;
    }
    return check_positive(r, "radius", "radius", *rad);
}

static bool build_document(Reader *r, int root, double R_low, Path *path) {
    const JNode *doc = &r->nodes[root];
    if (doc->type != J_OBJECT) {
        fail(r, "path: the document must be a JSON object");
        return false;
    }
    const JNode *member[N_KEYS] = {NULL};
    for (int c = doc->first; c >= 0; c = r->nodes[c].next) {
        const JNode *m = &r->nodes[c];
        int k = 0;
        while (k < N_KEYS && !key_is(r, m, KEYS[k])) k++;
        char key[64];
        printable(arena_str(r, m->key), m->key_len, key, sizeof key);
        if (k == N_KEYS) {
            fail(r, "path: unknown key '%s'", key);
            return false;
        }
        if (member[k]) {
            fail(r, "path: duplicate key '%s'", key);
            return false;
        }
        member[k] = m;
    }
    int form = -1;
    for (int k = K_SEGMENTS; k <= K_POSES; k++) {
        if (!member[k]) continue;
        if (form >= 0) {
            fail(r, "path: the keys '%s' and '%s' exclude each other", KEYS[form], KEYS[k]);
            return false;
        }
        form = k;
    }
    if (form < 0) {
        fail(r, "path: the document needs one of the keys 'segments', 'waypoints', 'poses'");
        return false;
    }
    int needed = form == K_SEGMENTS ? K_START : K_RADIUS;
    int foreign = form == K_SEGMENTS ? K_RADIUS : K_START;
    if (member[foreign]) {
        fail(r, "path: key '%s' does not belong with '%s'", KEYS[foreign], KEYS[form]);
        return false;
    }
    if (!member[needed]) {
        fail(r, "path: missing key '%s' (needed with '%s')", KEYS[needed], KEYS[form]);
        return false;
    }
    bool closed = false;
    if (member[K_CLOSED]) {
        JType type = member[K_CLOSED]->type;
        if (type != J_TRUE && type != J_FALSE) {
            fail(r, "path: closed: expected true or false");
            return false;
        }
        closed = type == J_TRUE;
    }
    double rad = 0.0;
    bool ok;
    if (form == K_SEGMENTS)
        ok = build_segments(r, member[K_START], member[K_SEGMENTS], path);
    else
        ok = get_radius(r, member[K_RADIUS], R_low, &rad) &&
             (form == K_WAYPOINTS ? build_waypoints(r, member[K_WAYPOINTS], rad, closed, path)
                                  : build_poses(r, member[K_POSES], rad, path));
    if (!ok) return false;
    if (path->n_segments == 0) {
        fail(r, "path: the path has no segment (every piece is shorter than 1e-9 m)");
        return false;
    }
    if (closed) {
        double x, y, theta;
        path_end_pose(path, &x, &y, &theta);
        double miss = hypot(x - path->start_x, y - path->start_y);
        double turn = fabs(wrap_angle(theta - path->start_theta));
        if (!(miss <= 1e-6) || !(turn <= 1e-6)) {
            fail(r, "path: closed is true but the path ends %g m and %g deg from its start", miss,
                 turn / DEG);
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

const char *path_builtin_document(const char *name) {
    for (size_t i = 0; i < N_BUILTIN; i++)
        if (strcmp(name, BUILTIN[i].name) == 0) return BUILTIN[i].document;
    return NULL;
}

static bool parse_document(const char *text, double R_low, Path *path, char *message, size_t size) {
    Reader r = {.text = text, .message = message, .size = size};
    skip_ws(&r);
    int root = read_value(&r, 0);
    if (root >= 0) {
        skip_ws(&r);
        if (text[r.pos] != '\0') syntax(&r, r.pos, "text after the document");
    }
    bool ok = !r.failed && build_document(&r, root, R_low, path);
    free(r.nodes);
    free(r.arena);
    if (!ok) path_free(path);
    return ok;
}

bool path_parse(const char *text, double R_low, Path *path, char *message, size_t size) {
    path_init(path, 0.0, 0.0, 0.0);
    if (size > 0) message[0] = '\0';
    const char *begin = text;
    while (is_ws(*begin)) begin++;
    if (*begin == '{') return parse_document(text, R_low, path, message, size);
    size_t n = strlen(begin);
    while (n > 0 && is_ws(begin[n - 1])) n--;
    for (size_t i = 0; i < N_BUILTIN; i++)
        if (strlen(BUILTIN[i].name) == n && strncmp(begin, BUILTIN[i].name, n) == 0)
            return parse_document(BUILTIN[i].document, R_low, path, message, size);
    char name[64];
    printable(begin, n, name, sizeof name);
    int used = snprintf(message, size, "Unknown path '%s'; known paths:", name);
    for (size_t i = 0; i < N_BUILTIN && used >= 0 && (size_t)used < size; i++)
        used += snprintf(message + used, size - (size_t)used, "%s %s", i ? "," : "", BUILTIN[i].name);
    if (used >= 0 && (size_t)used < size)
        snprintf(message + used, size - (size_t)used, "; or a JSON document starting with '{'");
    return false;
}
