#ifndef MODEL_H
#define MODEL_H

#include "design.h"
#include "control_law.h"
#include "implicit_law.h"
#include "sampled_loop.h"

typedef enum { LAW_EXPLICIT, LAW_IMPLICIT } LawKind;

/* What sampling_check does when a communication step is not below h_max. */
typedef enum { SAMPLING_CHECK_OFF, SAMPLING_CHECK_WARN, SAMPLING_CHECK_REFUSE } SamplingCheck;

/* A path-following controller (the framework holds the path) with a memoryless law; what it
 * derives from the parameters at set-up is the design the checks and in_S use, the law, and the
 * sampled loop's h_max its doStep compares the communication step with. Its one state beyond
 * the variables is whether that comparison has already warned. */
typedef struct {
    IsmDesign design;
    LawKind law; /* from the `law` parameter at set-up */
    SamplingCheck sampling_check;
    SampledLimit limit;
    bool sampling_warned;
} ModelState;

#define MODEL_HAS_STATE
#define MODEL_STATE_IMAGE(BOOL, REAL, REALS) BOOL(sampling_warned)
#define MODEL_HAS_DO_STEP /* the law is memoryless: doStep checks the step against h_max */
#define MODEL_FOLLOWS_PATH

#endif
