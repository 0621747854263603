/* The JSON reader of json_reader.h.
 *
 * Written by hand because an FMU must be standalone C: its binary is loaded into importers we do
 * not control and rebuilt from its sources/ by `fmpy compile`, so it cannot depend on a JSON
 * library being installed. Recursion is bounded by HARD_DEPTH, and numbers are converted by
 * strtod on a copy whose decimal point is the current locale's, so they are correctly rounded
 * whatever LC_NUMERIC the importing process has set. */
#include "json_reader.h"

#include <ctype.h>
#include <locale.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    const char *text;
    size_t pos;
    JsonDocument doc;
    char *message;
    size_t size;
    bool failed;
    int depth_limit; /* the caller's max_depth */
    int max_depth;   /* deepest container nesting seen, the top level counting 1 */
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
    fail(r, "malformed JSON at character %zu: %s", at + 1, what);
}

static int new_node(Reader *r, JsonType type) {
    if (r->doc.n_nodes == r->doc.cap_nodes) {
        int cap = r->doc.cap_nodes ? 2 * r->doc.cap_nodes : 64;
        if (cap < r->doc.cap_nodes || (size_t)cap > SIZE_MAX / sizeof(JsonNode)) {
            fail(r, "the document is too large");
            return -1;
        }
        JsonNode *grown = realloc(r->doc.nodes, (size_t)cap * sizeof *grown);
        if (!grown) {
            fail(r, "out of memory reading the document");
            return -1;
        }
        r->doc.nodes = grown;
        r->doc.cap_nodes = cap;
    }
    JsonNode *n = &r->doc.nodes[r->doc.n_nodes];
    memset(n, 0, sizeof *n);
    n->type = type;
    n->first = n->next = -1;
    return r->doc.n_nodes++;
}

static bool arena_put(Reader *r, const char *bytes, size_t n) {
    if (r->doc.arena_len + n + 1 > r->doc.arena_cap) {
        size_t cap = r->doc.arena_cap ? r->doc.arena_cap : 256;
        while (cap < r->doc.arena_len + n + 1) cap *= 2;
        char *grown = realloc(r->doc.arena, cap);
        if (!grown) {
            fail(r, "out of memory reading the document");
            return false;
        }
        r->doc.arena = grown;
        r->doc.arena_cap = cap;
    }
    memcpy(r->doc.arena + r->doc.arena_len, bytes, n);
    r->doc.arena_len += n;
    r->doc.arena[r->doc.arena_len] = '\0';
    return true;
}

bool json_is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }

static void skip_ws(Reader *r) {
    while (json_is_space(r->text[r->pos])) r->pos++;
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
    *offset = r->doc.arena_len;
    for (;;) {
        size_t run = r->pos;
        while (r->text[r->pos] != '"' && r->text[r->pos] != '\\' &&
               (unsigned char)r->text[r->pos] >= 0x20)
            r->pos++;
        if (!arena_put(r, r->text + run, r->pos - run)) return false;
        char c = r->text[r->pos];
        if (c == '"') {
            r->pos++;
            *length = r->doc.arena_len - *offset;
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
            fail(r, "out of memory reading the document");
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
    int node = new_node(r, object ? JSON_OBJECT : JSON_ARRAY);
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
        r->doc.nodes[child].key = key;
        r->doc.nodes[child].key_len = key_len;
        if (last < 0)
            r->doc.nodes[node].first = child;
        else
            r->doc.nodes[last].next = child;
        last = child;
        r->doc.nodes[node].count++;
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

/* Recursion stops here whatever the document; between the caller's max_depth and this the reader
 * goes on, so that a syntax error anywhere is reported first, as Python's json does. */
#define HARD_DEPTH 256

static int read_value(Reader *r, int depth) {
    char c = r->text[r->pos];
    if (c == '{' || c == '[') {
        if (depth + 1 > r->max_depth) r->max_depth = depth + 1;
        if (depth + 1 > HARD_DEPTH) {
            fail(r, "JSON nesting deeper than %d", r->depth_limit);
            return -1;
        }
    }
    if (c == '{') return read_container(r, depth, true);
    if (c == '[') return read_container(r, depth, false);
    if (c == '"') {
        int node = new_node(r, JSON_STRING);
        if (node < 0) return -1;
        size_t off, len;
        if (!read_string(r, &off, &len)) return -1;
        r->doc.nodes[node].str = off;
        r->doc.nodes[node].str_len = len;
        return node;
    }
    if (c == '-' || (c >= '0' && c <= '9')) {
        double value;
        if (!read_number(r, &value)) return -1;
        int node = new_node(r, JSON_NUMBER);
        if (node >= 0) r->doc.nodes[node].number = value;
        return node;
    }
    JsonType type = JSON_NULL;
    if (literal(r, "true"))
        type = JSON_TRUE;
    else if (literal(r, "false"))
        type = JSON_FALSE;
    else if (!literal(r, "null")) {
        syntax(r, r->pos, "expected a value");
        return -1;
    }
    return new_node(r, type);
}

bool json_read(const char *text, int max_depth, JsonDocument *doc, char *message, size_t size) {
    if (size > 0) message[0] = '\0';
    Reader r = {.text = text, .message = message, .size = size, .depth_limit = max_depth};
    skip_ws(&r);
    int root = read_value(&r, 0);
    if (root >= 0) {
        skip_ws(&r);
        if (text[r.pos] != '\0') syntax(&r, r.pos, "text after the document");
    }
    if (!r.failed && r.max_depth > max_depth) fail(&r, "JSON nesting deeper than %d", max_depth);
    r.doc.root = r.failed ? -1 : root;
    *doc = r.doc;
    if (r.failed) json_free(doc);
    return !r.failed;
}

void json_free(JsonDocument *doc) {
    free(doc->nodes);
    free(doc->arena);
    memset(doc, 0, sizeof *doc);
    doc->root = -1;
}

const JsonNode *json_root(const JsonDocument *doc) {
    return doc->root >= 0 ? &doc->nodes[doc->root] : NULL;
}

const JsonNode *json_first(const JsonDocument *doc, const JsonNode *n) {
    return n->first >= 0 ? &doc->nodes[n->first] : NULL;
}

const JsonNode *json_next(const JsonDocument *doc, const JsonNode *n) {
    return n->next >= 0 ? &doc->nodes[n->next] : NULL;
}

const JsonNode *json_child(const JsonDocument *doc, const JsonNode *n, int i) {
    int c = n->first;
    while (i-- > 0 && c >= 0) c = doc->nodes[c].next;
    return c >= 0 ? &doc->nodes[c] : NULL;
}

const char *json_key(const JsonDocument *doc, const JsonNode *n) { return doc->arena + n->key; }

const char *json_string(const JsonDocument *doc, const JsonNode *n) { return doc->arena + n->str; }

bool json_key_is(const JsonDocument *doc, const JsonNode *n, const char *key) {
    return n->key_len == strlen(key) && memcmp(json_key(doc, n), key, n->key_len) == 0;
}

const JsonNode *json_member(const JsonDocument *doc, const JsonNode *obj, const char *key) {
    for (const JsonNode *m = json_first(doc, obj); m; m = json_next(doc, m))
        if (json_key_is(doc, m, key)) return m;
    return NULL;
}

static bool same_key(const JsonDocument *doc, const JsonNode *a, const JsonNode *b) {
    return a->key_len == b->key_len && memcmp(json_key(doc, a), json_key(doc, b), a->key_len) == 0;
}

bool json_first_duplicate(const JsonDocument *doc, const JsonNode *obj, const JsonNode **dup) {
    *dup = NULL;
    size_t cap = 16;
    while (cap < 2 * (size_t)obj->count) cap *= 2;
    int *table = malloc(cap * sizeof *table);
    if (!table) return false;
    for (size_t i = 0; i < cap; i++) table[i] = -1;
    for (int c = obj->first; c >= 0 && !*dup; c = doc->nodes[c].next) {
        const JsonNode *m = &doc->nodes[c];
        uint64_t h = 1469598103934665603u; /* FNV-1a */
        for (size_t i = 0; i < m->key_len; i++) h = (h ^ (unsigned char)doc->arena[m->key + i]) * 1099511628211u;
        for (size_t slot = (size_t)(h & (cap - 1));; slot = (slot + 1) & (cap - 1)) {
            if (table[slot] < 0) {
                table[slot] = c;
                break;
            }
            if (same_key(doc, &doc->nodes[table[slot]], m)) {
                *dup = m;
                break;
            }
        }
    }
    free(table);
    return true;
}
