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
    int max_depth; /* deepest container nesting seen, the top level counting 1 */
} Reader;

static void fail(Reader *r, const char *format, ...) {
    if (r->failed) return;
    r->failed = true;
    va_list args;
    va_start(args, format);
    vsnprintf(r->message, r->size, format, args);
    va_end(args);
}

/* `at` is the offset in the whole string; the message counts characters from 1. */
static void syntax(Reader *r, size_t at, const char *what) {
    fail(r, "path: malformed JSON at character %zu: %s", at + 1, what);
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
 * locale's decimal point. As in Python's json, a fraction or exponent without digits ends the
 * number before it (the next character is then the error). */
static bool read_number(Reader *r, double *value) {
    const char *t = r->text;
    size_t start = r->pos, p = r->pos;
    if (t[p] == '-') p++;
    if (t[p] == '0') {
        p++;
    } else if (t[p] >= '1' && t[p] <= '9') {
        while (isdigit((unsigned char)t[p])) p++;
    } else {
        syntax(r, start, "expected a value");
        return false;
    }
    size_t point = 0;
    if (t[p] == '.' && isdigit((unsigned char)t[p + 1])) {
        point = p++;
        while (isdigit((unsigned char)t[p])) p++;
    }
    if (t[p] == 'e' || t[p] == 'E') {
        size_t q = p + 1;
        if (t[q] == '+' || t[q] == '-') q++;
        if (isdigit((unsigned char)t[q])) {
            p = q;
            while (isdigit((unsigned char)t[p])) p++;
        }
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
                syntax(r, r->pos, "expected a key in double quotes");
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

/* Recursion stops here whatever the document; between PATH_JSON_MAX_DEPTH and this the reader
 * goes on, so that a syntax error anywhere is reported first, as Python's json does. */
#define HARD_DEPTH 256

static int read_value(Reader *r, int depth) {
    char c = r->text[r->pos];
    if (c == '{' || c == '[') {
        if (depth + 1 > r->max_depth) r->max_depth = depth + 1;
        if (depth + 1 > HARD_DEPTH) {
            fail(r, "path: JSON nesting deeper than %d", PATH_JSON_MAX_DEPTH);
            return -1;
        }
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

/* ---- document forms ------------------------------------------------------------------------
 * The checks and their messages follow the catalogue of docs/design.md, Paths: the string
 * parameter `path`, in its order, so C and Python report the same first failure. */

static const char *arena_str(const Reader *r, size_t offset) { return r->arena + offset; }

/* "path: <place>: <what>", or "path: <what>" for the top level. */
static void fail_at(Reader *r, const char *place, const char *format, ...) {
    if (r->failed) return;
    char what[PATH_MESSAGE_SIZE];
    va_list args;
    va_start(args, format);
    vsnprintf(what, sizeof what, format, args);
    va_end(args);
    if (*place)
        fail(r, "path: %s: %s", place, what);
    else
        fail(r, "path: %s", what);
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

static bool key_is(const Reader *r, const JNode *n, const char *key) {
    return n->key_len == strlen(key) && memcmp(arena_str(r, n->key), key, n->key_len) == 0;
}

static bool same_key(const Reader *r, const JNode *a, const JNode *b) {
    return a->key_len == b->key_len &&
           memcmp(arena_str(r, a->key), arena_str(r, b->key), a->key_len) == 0;
}

static const JNode *child(const Reader *r, const JNode *n, int i) {
    int c = n->first;
    while (i-- > 0 && c >= 0) c = r->nodes[c].next;
    return c >= 0 ? &r->nodes[c] : NULL;
}

/* The first key (in document order) equal to an earlier one, or NULL. A hash set keeps this
 * linear for objects with many keys (a hostile document must not make set-up quadratic). */
static const JNode *first_duplicate(Reader *r, const JNode *obj) {
    size_t cap = 16;
    while (cap < 2 * (size_t)obj->count) cap *= 2;
    int *table = malloc(cap * sizeof *table);
    if (!table) {
        fail(r, "path: out of memory reading the document");
        return NULL;
    }
    for (size_t i = 0; i < cap; i++) table[i] = -1;
    const JNode *found = NULL;
    for (int c = obj->first; c >= 0 && !found; c = r->nodes[c].next) {
        const JNode *m = &r->nodes[c];
        uint64_t h = 1469598103934665603u; /* FNV-1a */
        for (size_t i = 0; i < m->key_len; i++) h = (h ^ (unsigned char)r->arena[m->key + i]) * 1099511628211u;
        for (size_t slot = (size_t)(h & (cap - 1));; slot = (slot + 1) & (cap - 1)) {
            if (table[slot] < 0) {
                table[slot] = c;
                break;
            }
            if (same_key(r, &r->nodes[table[slot]], m)) {
                found = m;
                break;
            }
        }
    }
    free(table);
    return found;
}

/* Duplicate keys first, then unknown ones, each in document order. */
static bool check_keys(Reader *r, const JNode *obj, const char *place, const char *const *allowed,
                       int n_allowed) {
    const JNode *dup = first_duplicate(r, obj);
    if (r->failed) return false;
    char key[256];
    if (dup) {
        printable(arena_str(r, dup->key), dup->key_len, key, sizeof key);
        fail_at(r, place, "duplicate key '%s'", key);
        return false;
    }
    for (int c = obj->first; c >= 0; c = r->nodes[c].next) {
        const JNode *m = &r->nodes[c];
        int k = 0;
        while (k < n_allowed && !key_is(r, m, allowed[k])) k++;
        if (k == n_allowed) {
            printable(arena_str(r, m->key), m->key_len, key, sizeof key);
            fail_at(r, place, "unknown key '%s'", key);
            return false;
        }
    }
    return true;
}

static const JNode *member(const Reader *r, const JNode *obj, const char *key) {
    for (int c = obj->first; c >= 0; c = r->nodes[c].next)
        if (key_is(r, &r->nodes[c], key)) return &r->nodes[c];
    return NULL;
}

static bool number(Reader *r, const JNode *n, const char *place, const char *name, double *v) {
    if (!n || n->type != J_NUMBER) {
        fail_at(r, place, "%s: expected a number", name);
        return false;
    }
    *v = n->number;
    return true;
}

/* |v| <= 1e6 (an overflowing literal, inf, fails here). */
static bool coordinate(Reader *r, const JNode *n, const char *place, const char *name, double *v) {
    if (!number(r, n, place, name, v)) return false;
    if (!(fabs(*v) <= 1e6)) {
        fail_at(r, place, "|%s| must be <= 1e6, got %g", name, *v);
        return false;
    }
    return true;
}

/* 0 < v <= 1e6. */
static bool positive(Reader *r, const JNode *n, const char *place, const char *name, double *v) {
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

static bool tuple(Reader *r, const JNode *n, int count, const char *place, const char *shape) {
    if (!n || n->type != J_ARRAY || n->count != count) {
        fail_at(r, place, "expected %s", shape);
        return false;
    }
    return true;
}

/* [x, y, heading_deg]; the heading is returned in radians. */
static bool pose(Reader *r, const JNode *n, const char *place, double out[3]) {
    if (!tuple(r, n, 3, place, "[x, y, heading_deg]")) return false;
    if (!coordinate(r, child(r, n, 0), place, "x", &out[0]) ||
        !coordinate(r, child(r, n, 1), place, "y", &out[1]) ||
        !coordinate(r, child(r, n, 2), place, "heading", &out[2]))
        return false;
    out[2] = out[2] * DEG;
    return true;
}

static bool point(Reader *r, const JNode *n, const char *place, double out[2]) {
    return tuple(r, n, 2, place, "[x, y]") && coordinate(r, child(r, n, 0), place, "x", &out[0]) &&
           coordinate(r, child(r, n, 1), place, "y", &out[1]);
}

static bool append(Reader *r, Path *path, double kappa, double length) {
    if (r->failed) return false;
    if (!path_append(path, kappa, length, r->message, r->size)) {
        r->failed = true;
        return false;
    }
    return true;
}

static bool build_segments(Reader *r, const JNode *doc, Path *path) {
    double start[3];
    if (!pose(r, member(r, doc, "start"), "start", start)) return false;
    path_init(path, start[0], start[1], start[2]);
    const JNode *list = member(r, doc, "segments");
    if (list->type != J_ARRAY || list->count == 0) {
        fail_at(r, "segments", "expected a non-empty array");
        return false;
    }
    if (list->count > PATH_SEGMENTS_LIMIT) {
        fail_at(r, "", "more than %d segments", PATH_SEGMENTS_LIMIT);
        return false;
    }
    static const char *const ELEMENT_KEYS[] = {"line", "arc"};
    int i = 0;
    for (int c = list->first; c >= 0; c = r->nodes[c].next, i++) {
        const JNode *e = &r->nodes[c];
        char place[64], at[80];
        snprintf(place, sizeof place, "segments[%d]", i);
        if (e->type != J_OBJECT) {
            fail_at(r, place, "expected {\"line\": length} or {\"arc\": [radius, angle_deg]}");
            return false;
        }
        if (!check_keys(r, e, place, ELEMENT_KEYS, 2)) return false;
        if (e->count != 1) {
            fail_at(r, place, "expected exactly one key, 'line' or 'arc'");
            return false;
        }
        const JNode *v = child(r, e, 0);
        if (key_is(r, v, "line")) {
            snprintf(at, sizeof at, "%s.line", place);
            double length;
            if (!positive(r, v, at, "length", &length) || !append(r, path, 0.0, length))
                return false;
            continue;
        }
        snprintf(at, sizeof at, "%s.arc", place);
        double radius, angle;
        if (!tuple(r, v, 2, at, "[radius, angle_deg]") ||
            !positive(r, child(r, v, 0), at, "radius", &radius) ||
            !coordinate(r, child(r, v, 1), at, "angle", &angle))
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
static bool read_distinct(Reader *r, const JNode *list, const char *key, int width,
                          bool (*read)(Reader *, const JNode *, const char *, double *),
                          bool (*same)(const double *, const double *), double *out) {
    bool ok = true;
    int i = 0;
    for (int c = list->first; ok && c >= 0; c = r->nodes[c].next, i++) {
        char place[64];
        snprintf(place, sizeof place, "%s[%d]", key, i);
        ok = read(r, &r->nodes[c], place, &out[width * i]);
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

static bool build_waypoints(Reader *r, const JNode *list, double rad, bool closed, Path *path) {
    if (list->type != J_ARRAY || list->count < 2) {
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
    if (!ok) fail(r, "path: out of memory for %d waypoints", n);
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

static bool build_poses(Reader *r, const JNode *list, double rad, bool closed, Path *path) {
    if (list->type != J_ARRAY || list->count < 2) {
        fail_at(r, "poses", "expected an array of at least 2 poses [x, y, heading_deg]");
        return false;
    }
    int n = list->count;
    double *poses = malloc((size_t)n * 3 * sizeof *poses);
    if (!poses) {
        fail(r, "path: out of memory for %d poses", n);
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
                fail(r, "path: poses[%d]: no Dubins path found", i <= last ? i : 0);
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

static bool get_radius(Reader *r, const JNode *n, double R_low, double *rad) {
    if (n->type == J_STRING) {
        if (!(n->str_len == 5 && memcmp(arena_str(r, n->str), "R_low", 5) == 0)) {
            char text[256];
            printable(arena_str(r, n->str), n->str_len, text, sizeof text);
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

static bool build_document(Reader *r, int root, double R_low, Path *path) {
    const JNode *doc = &r->nodes[root];
    if (doc->type != J_OBJECT) {
        fail_at(r, "", "the document must be a JSON object");
        return false;
    }
    if (!check_keys(r, doc, "", KEYS, 6)) return false;
    int form = -1;
    for (int f = 0; f < 3; f++) {
        if (!member(r, doc, FORMS[f])) continue;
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
    for (int c = doc->first; c >= 0; c = r->nodes[c].next) {
        const JNode *m = &r->nodes[c];
        if (!key_is(r, m, FORMS[form]) && !key_is(r, m, required) && !key_is(r, m, "closed")) {
            char key[256];
            printable(arena_str(r, m->key), m->key_len, key, sizeof key);
            fail_at(r, "", "key '%s' does not belong to the %s form", key, FORMS[form]);
            return false;
        }
    }
    if (!member(r, doc, required)) {
        fail_at(r, "", "missing key '%s'", required);
        return false;
    }
    bool closed = false;
    const JNode *c = member(r, doc, "closed");
    if (c) {
        if (c->type != J_TRUE && c->type != J_FALSE) {
            fail_at(r, "closed", "expected true or false");
            return false;
        }
        closed = c->type == J_TRUE;
    }
    double rad = 0.0;
    bool ok;
    if (form == 0)
        ok = build_segments(r, doc, path);
    else if (form == 1)
        ok = get_radius(r, member(r, doc, "radius"), R_low, &rad) &&
             build_waypoints(r, member(r, doc, "waypoints"), rad, closed, path);
    else
        ok = get_radius(r, member(r, doc, "radius"), R_low, &rad) &&
             build_poses(r, member(r, doc, "poses"), rad, closed, path);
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
    while (n > 0 && is_ws(original[n - 1])) n--;
    char *text = malloc(n + 1);
    if (!text) {
        snprintf(message, size, "path: out of memory for a document of %zu characters", n);
        return false;
    }
    memcpy(text, original, n);
    text[n] = '\0';
    Reader r = {.text = text, .message = message, .size = size};
    skip_ws(&r);
    int root = read_value(&r, 0);
    if (root >= 0) {
        skip_ws(&r);
        if (text[r.pos] != '\0') syntax(&r, r.pos, "text after the document");
    }
    if (!r.failed && r.max_depth > PATH_JSON_MAX_DEPTH)
        fail(&r, "path: JSON nesting deeper than %d", PATH_JSON_MAX_DEPTH);
    bool ok = !r.failed && build_document(&r, root, R_low, path);
    free(r.nodes);
    free(r.arena);
    free(text);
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
    char name[256];
    printable(begin, n, name, sizeof name);
    int used = snprintf(message, size, "path: unknown path '%s'; known paths:", name);
    for (size_t i = 0; i < N_BUILTIN && used >= 0 && (size_t)used < size; i++)
        used += snprintf(message + used, size - (size_t)used, " %s,", BUILTIN[i].name);
    if (used >= 0 && (size_t)used < size)
        snprintf(message + used, size - (size_t)used, " or a JSON document starting with '{'");
    return false;
}
