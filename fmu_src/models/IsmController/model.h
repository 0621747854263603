#ifndef MODEL_H
#define MODEL_H

#include "design.h"
#include "control_law.h"
#include "implicit_law.h"

typedef enum { LAW_EXPLICIT, LAW_IMPLICIT } LawKind;

/* A path-following controller (the framework holds the path) with a memoryless law; what it
 * derives from the parameters at set-up is the design the checks and in_S use, and the law. */
typedef struct {
    IsmDesign design;
    LawKind law; /* from the `law` parameter at set-up */
} ModelState;

#define MODEL_HAS_STATE
#define MODEL_FOLLOWS_PATH

#endif
