/* The string parameter `path`: a built-in name or a JSON document in one of three forms
 * (segments, waypoints, poses), read into a Path (docs/design.md, Paths: the string parameter
 * `path`). The JSON itself is read by json_reader.c; ism_controller/path_format.py reads the
 * same documents in Python. */
#ifndef PATH_FORMAT_H
#define PATH_FORMAT_H

#include <stdbool.h>
#include <stddef.h>

#include "path_geometry.h"

/* Internal to the FMU binary: see the visibility note in fmu_core.h. */
#if defined(__GNUC__)
#pragma GCC visibility push(hidden)
#endif

/* Deepest JSON nesting accepted; the documents need 4. */
#define PATH_JSON_MAX_DEPTH 16

/* Room for any message path_parse writes. */
#define PATH_MESSAGE_SIZE 512

/* Parses `text` into `path` (which must be empty or freed; it is left empty on failure).
 * R_low is the radius that "radius": "R_low" stands for (eq. 10 for IsmController, R for the
 * others); pass NAN where there is none. On failure writes the reason into `message`: for a
 * document "path: <where>: <what>" as the design lists, for an unknown name the name and the
 * built-in names. */
bool path_parse(const char *text, double R_low, Path *path, char *message, size_t size);

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#endif
