/* The word formulas are those of Shkel and Lumelsky (2001), "Classification of the Dubins set",
 * written out here (no library: the FMU is standalone C). tests/paths/test_path_c.py checks every
 * word's end pose against the goal. */
#include "dubins.h"

#include <math.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

double dubins_mod2pi(double a) {
    double m = a - 2.0 * M_PI * floor(a / (2.0 * M_PI));
    return m >= 2.0 * M_PI - 1e-10 ? 0.0 : m;
}

bool dubins_word(DubinsWord word, double alpha, double beta, double d, double piece[3]) {
    double sa = sin(alpha), sb = sin(beta), ca = cos(alpha), cb = cos(beta);
    double c_ab = cos(alpha - beta);
    double p2, tmp;
    switch (word) {
    case DUBINS_LSL:
        p2 = 2.0 + d * d - 2.0 * c_ab + 2.0 * d * (sa - sb);
        if (p2 < 0.0) return false;
        tmp = atan2(cb - ca, d + sa - sb);
        piece[0] = dubins_mod2pi(tmp - alpha);
        piece[1] = sqrt(p2);
        piece[2] = dubins_mod2pi(beta - tmp);
        return true;
    case DUBINS_RSR:
        p2 = 2.0 + d * d - 2.0 * c_ab + 2.0 * d * (sb - sa);
        if (p2 < 0.0) return false;
        tmp = atan2(ca - cb, d - sa + sb);
        piece[0] = dubins_mod2pi(alpha - tmp);
        piece[1] = sqrt(p2);
        piece[2] = dubins_mod2pi(tmp - beta);
        return true;
    case DUBINS_LSR:
        p2 = -2.0 + d * d + 2.0 * c_ab + 2.0 * d * (sa + sb);
        if (p2 < 0.0) return false;
        piece[1] = sqrt(p2);
        tmp = atan2(-ca - cb, d + sa + sb) - atan2(-2.0, piece[1]);
        piece[0] = dubins_mod2pi(tmp - alpha);
        piece[2] = dubins_mod2pi(tmp - dubins_mod2pi(beta));
        return true;
    case DUBINS_RSL:
        p2 = -2.0 + d * d + 2.0 * c_ab - 2.0 * d * (sa + sb);
        if (p2 < 0.0) return false;
        piece[1] = sqrt(p2);
        tmp = atan2(ca + cb, d - sa - sb) - atan2(2.0, piece[1]);
        piece[0] = dubins_mod2pi(alpha - tmp);
        piece[2] = dubins_mod2pi(beta - tmp);
        return true;
    case DUBINS_RLR:
        tmp = (6.0 - d * d + 2.0 * c_ab + 2.0 * d * (sa - sb)) / 8.0;
        if (fabs(tmp) > 1.0) return false;
        piece[1] = dubins_mod2pi(2.0 * M_PI - acos(tmp));
        piece[0] = dubins_mod2pi(alpha - atan2(ca - cb, d - sa + sb) + piece[1] / 2.0);
        piece[2] = dubins_mod2pi(alpha - beta - piece[0] + piece[1]);
        return true;
    case DUBINS_LRL:
        tmp = (6.0 - d * d + 2.0 * c_ab + 2.0 * d * (sb - sa)) / 8.0;
        if (fabs(tmp) > 1.0) return false;
        piece[1] = dubins_mod2pi(2.0 * M_PI - acos(tmp));
        piece[0] = dubins_mod2pi(-alpha - atan2(ca - cb, d + sa - sb) + piece[1] / 2.0);
        piece[2] = dubins_mod2pi(beta - alpha - piece[0] + piece[1]);
        return true;
    }
    return false;
}

/* Piece turn directions of each word: +1 left, -1 right, 0 straight. */
static const int TURNS[DUBINS_N_WORDS][3] = {
    {1, 0, 1}, {-1, 0, -1}, {1, 0, -1}, {-1, 0, 1}, {-1, 1, -1}, {1, -1, 1}};

bool dubins_plan_word(DubinsWord word, const double start[3], const double goal[3], double r,
                      DubinsPlan *plan) {
    double dx = goal[0] - start[0], dy = goal[1] - start[1];
    double d = hypot(dx, dy) / r;
    double phi = atan2(dy, dx);
    double alpha = dubins_mod2pi(start[2] - phi), beta = dubins_mod2pi(goal[2] - phi);
    if (!dubins_word(word, alpha, beta, d, plan->piece)) return false;
    plan->word = word;
    plan->r = r;
    for (int i = 0; i < 3; i++) plan->kappa[i] = TURNS[word][i] / r;
    plan->total = plan->piece[0] + plan->piece[1] + plan->piece[2];
    plan->length = r * plan->total;
    return true;
}

bool dubins_shortest(const double start[3], const double goal[3], double r, DubinsPlan *plan) {
    bool found = false;
    for (int w = 0; w < DUBINS_N_WORDS; w++) {
        DubinsPlan candidate;
        if (!dubins_plan_word((DubinsWord)w, start, goal, r, &candidate)) continue;
        if (!found || candidate.total < plan->total) { /* strict: ties keep the earlier word */
            *plan = candidate;
            found = true;
        }
    }
    return found;
}
