/* Test driver for fmu_src/lib/sampled_loop.c outside an FMU (tests/ism_controller/
 * test_sampled_loop_c.py builds it): per line of stdin
 *   "R v p q d1_bar d2_bar y_R_d phi allow_q_below_p R_hat_min ordering tau_omega delay_omega"
 * (R_hat_min "inf" for lines only, ordering "gauss-seidel" or "jacobi") it prints
 * "<h_max> <s_age> <k_age> <k_limits>" with 17 significant digits. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "sampled_loop.h"

int main(void) {
    IsmDesign d;
    double v, R_hat_min, tau, delay;
    int allow;
    char name[32], message[128];
    while (scanf("%lf %lf %lf %lf %lf %lf %lf %lf %d %lf %31s %lf %lf", &d.R, &v, &d.p, &d.q,
                 &d.d1_bar, &d.d2_bar, &d.y_R_d, &d.phi, &allow, &R_hat_min, name, &tau,
                 &delay) == 13) {
        Ordering ordering;
        if (!ordering_from_name(name, &ordering, message, sizeof message)) {
            printf("ERR %s\n", message);
            continue;
        }
        SampledLimit lim = sampled_h_max(&d, v, allow != 0, R_hat_min, ordering, tau, delay);
        printf("%.17g %.17g %.17g %d\n", lim.h_max, lim.s_age, lim.k_age, lim.k_limits ? 1 : 0);
    }
    return 0;
}
