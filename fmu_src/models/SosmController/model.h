#ifndef MODEL_H
#define MODEL_H

#include "tracking.h"

/* A path-following controller (the framework holds the path); the super-twisting integrals z_v,
 * z_w are outputs (ModelData) and advance in model_do_step. */
#define MODEL_FOLLOWS_PATH
#define MODEL_HAS_DO_STEP

#endif
