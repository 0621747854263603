#ifndef MODEL_H
#define MODEL_H

#include "car_state.h"

#endif
