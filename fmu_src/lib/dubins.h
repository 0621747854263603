/* Shortest Dubins paths (Dubins 1957) between two poses for a turning radius r: the six words
 * LSL, RSR, LSR, RSL, RLR, LRL in normalised coordinates (docs/design.md, Paths: Dubins). Python
 * reference: ism_controller/dubins.py. */
#ifndef DUBINS_H
#define DUBINS_H

#include <stdbool.h>

/* Internal to the FMU binary: see the visibility note in fmu_core.h. */
#if defined(__GNUC__)
#pragma GCC visibility push(hidden)
#endif

typedef enum { DUBINS_LSL, DUBINS_RSR, DUBINS_LSR, DUBINS_RSL, DUBINS_RLR, DUBINS_LRL } DubinsWord;
#define DUBINS_N_WORDS 6

typedef struct {
    DubinsWord word;
    double r;
    double piece[3];     /* normalised lengths (t, p, q) */
    double kappa[3];     /* signed curvature of each piece: +1/r (L), -1/r (R), 0 (S) */
    double total;        /* t + p + q, what the shortest word minimises */
    double length;       /* r * total */
} DubinsPlan;

/* mod2pi(a) = a - 2 pi floor(a / (2 pi)), with a result >= 2 pi - 1e-10 taken as 0. */
double dubins_mod2pi(double a);

/* The normalised pieces (t, p, q) of `word` for alpha, beta, d (docs/design.md, Paths: Dubins);
 * false if the word is infeasible. */
bool dubins_word(DubinsWord word, double alpha, double beta, double d, double piece[3]);

/* Fills `plan` with `word` from the start pose (x0, y0, theta0) to the goal (x1, y1, theta1);
 * false if infeasible. */
bool dubins_plan_word(DubinsWord word, const double start[3], const double goal[3], double r,
                      DubinsPlan *plan);

/* The shortest of the six words (ties to the earlier word in the order above). Returns false
 * only if no word is feasible, which does not happen for r > 0 and finite poses. */
bool dubins_shortest(const double start[3], const double goal[3], double r, DubinsPlan *plan);

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#endif
