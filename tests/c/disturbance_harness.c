/* Driver for tests/plant_models/test_disturbance_grid.py: the random profile on the RK4 grid
 * (disturbance_value_on_grid) against its direct sum (disturbance_value), in C, over many
 * grid points.
 *
 *   disturbance_harness SEED CHANNEL FREQUENCY BOUND DELTA J0 N
 *
 * walks the grid points t_j = j DELTA, j = J0 .. J0 + N - 1, in order, and prints
 *   points max_error max_error/bound anchors_exact random_access_exact
 * where bound is disturbance_grid_bound at t_j; anchors_exact says whether every anchor's value
 * equals the direct sum bit for bit, random_access_exact whether a fresh channel asked for
 * every 9973rd point alone gives the walk's value bit for bit. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "disturbances.h"

int main(int argc, char **argv) {
    if (argc != 8) {
        fprintf(stderr, "usage: %s SEED CHANNEL FREQUENCY BOUND DELTA J0 N\n", argv[0]);
        return 2;
    }
    uint64_t seed = strtoull(argv[1], NULL, 10);
    int channel = atoi(argv[2]);
    double frequency = atof(argv[3]), bound = atof(argv[4]), delta = atof(argv[5]);
    long long j0 = atoll(argv[6]), n = atoll(argv[7]);
    DisturbanceChannel walk, direct, fresh;
    disturbance_init(&walk, DIST_RANDOM, bound, frequency, seed, channel);
    disturbance_set_grid(&walk, delta);
    disturbance_init(&direct, DIST_RANDOM, bound, frequency, seed, channel);
    double max_error = 0.0, max_ratio = 0.0;
    int anchors_exact = 1, random_access_exact = 1;
    for (long long i = 0; i < n; i++) {
        long long j = j0 + i;
        double t = (double)j * delta;
        double g = disturbance_value_on_grid(&walk, t);
        double d = disturbance_value(&direct, t);
        double error = fabs(g - d);
        double ratio = error / disturbance_grid_bound(&walk, t, 0.0);
        if (!(error <= max_error)) max_error = error;
        if (!(ratio <= max_ratio)) max_ratio = ratio;
        if (j % DISTURBANCE_ANCHOR_EVERY == 0 && g != d) anchors_exact = 0;
        if (i % 9973 == 0) {
            disturbance_init(&fresh, DIST_RANDOM, bound, frequency, seed, channel);
            disturbance_set_grid(&fresh, delta);
            if (disturbance_value_on_grid(&fresh, t) != g) random_access_exact = 0;
        }
    }
    printf("%lld %.17g %.17g %d %d\n", n, max_error, max_ratio, anchors_exact, random_access_exact);
    return 0;
}
