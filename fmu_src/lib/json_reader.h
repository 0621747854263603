/* A small JSON reader (RFC 8259): a text becomes a flat tree of nodes (indices into one array,
 * no pointers) whose keys and strings are unescaped into one arena. It knows nothing of what a
 * document means; path_format.c reads the `path` parameter with it. */
#ifndef JSON_READER_H
#define JSON_READER_H

#include <stdbool.h>
#include <stddef.h>

/* Internal to the FMU binary: see the visibility note in fmu_core.h. */
#if defined(__GNUC__)
#pragma GCC visibility push(hidden)
#endif

/* Room for any message json_read writes. */
#define JSON_MESSAGE_SIZE 128

typedef enum {
    JSON_NULL, JSON_FALSE, JSON_TRUE, JSON_NUMBER, JSON_STRING, JSON_ARRAY, JSON_OBJECT
} JsonType;

typedef struct {
    JsonType type;
    int count;           /* children of an array or object */
    int first, next;     /* first child, next sibling: indices into `nodes`, -1 for none */
    size_t key, key_len; /* member of an object: its key in the arena */
    size_t str, str_len; /* string value in the arena */
    double number;
} JsonNode;

typedef struct {
    JsonNode *nodes;
    int n_nodes, cap_nodes;
    char *arena; /* keys and strings (UTF-8), each followed by '\0' */
    size_t arena_len, arena_cap;
    int root; /* the top-level value */
} JsonDocument;

/* Reads `text`, one value with white space around it, into `doc`. Numbers are correctly rounded
 * whatever LC_NUMERIC the process has set. Nesting deeper than `max_depth` (the top level
 * counting 1) is refused after the whole text is read, so that a syntax error anywhere is
 * reported first, as Python's json does. On failure writes the reason into `message` ("malformed
 * JSON at character <n>: <what>" with n counted from 1, "JSON nesting deeper than <max_depth>",
 * or that memory ran out) and leaves `doc` empty. */
bool json_read(const char *text, int max_depth, JsonDocument *doc, char *message, size_t size);

/* Releases the nodes and the arena; the document is empty afterwards. */
void json_free(JsonDocument *doc);

/* JSON's white space: space, tab, line feed, carriage return. */
bool json_is_space(char c);

const JsonNode *json_root(const JsonDocument *doc);
/* The first child of an array or object, the next sibling of a node: NULL for none. */
const JsonNode *json_first(const JsonDocument *doc, const JsonNode *n);
const JsonNode *json_next(const JsonDocument *doc, const JsonNode *n);
/* The i-th child (from 0), or NULL. */
const JsonNode *json_child(const JsonDocument *doc, const JsonNode *n, int i);
/* The first member of `obj` with key `key`, or NULL. */
const JsonNode *json_member(const JsonDocument *doc, const JsonNode *obj, const char *key);

/* A member's key and a string's value: key_len and str_len bytes, then '\0'. */
const char *json_key(const JsonDocument *doc, const JsonNode *n);
const char *json_string(const JsonDocument *doc, const JsonNode *n);
bool json_key_is(const JsonDocument *doc, const JsonNode *n, const char *key);

/* The first member of `obj` (in document order) whose key equals an earlier one's, in *dup
 * (NULL if none). A hash set keeps this linear for objects with many keys (a hostile document
 * must not make it quadratic). False if out of memory. */
bool json_first_duplicate(const JsonDocument *doc, const JsonNode *obj, const JsonNode **dup);

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#endif
