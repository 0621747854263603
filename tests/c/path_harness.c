/* Test driver for the C path modules outside an FMU (tests/paths/test_path_c.py builds it, with
 * AddressSanitizer and UBSan where the compiler has them):
 *
 *   path_harness parse R_LOW full|summary   documents on stdin as "<byte count>\n<bytes>";
 *       per document "OK <n> <closed> <length> <R_hat_min> <min_radius_segment>" and, with
 *       full, one line "<x0> <y0> <theta0> <kappa> <length> <s0>" per segment; or
 *       "ERR <message>". R_LOW "nan" stands for no R_low.
 *   With the environment variable PATH_HARNESS_LOCALE set, LC_NUMERIC is set to that locale
 *   first (its decimal point is printed on stderr), as an importing process may do.
 *   path_harness dubins   lines "x0 y0 theta0 x1 y1 theta1 r" on stdin; per line, per word in
 *       the order LSL RSR LSR RSL RLR LRL, "<word> <feasible> <t> <p> <q> <x> <y> <theta>"
 *       with the end pose of the word's pieces chained by path_append, then "best <word>".
 */
#include <locale.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dubins.h"
#include "path_geometry.h"
#include "path_format.h"

static int parse_mode(double R_low, int full) {
    size_t n;
    while (scanf("%zu", &n) == 1) {
        if (getchar() != '\n') return 2;
        char *text = malloc(n + 1);
        if (!text || fread(text, 1, n, stdin) != n) return 2;
        text[n] = '\0';
        Path path;
        char message[PATH_MESSAGE_SIZE];
        if (path_parse(text, R_low, &path, message, sizeof message)) {
            printf("OK %d %d %.17g %.17g %d\n", path.n_segments, path.closed ? 1 : 0, path.length,
                   path.R_hat_min, path.min_radius_segment);
            for (int i = 0; full && i < path.n_segments; i++) {
                const PathSegment *s = &path.segments[i];
                printf("%.17g %.17g %.17g %.17g %.17g %.17g\n", s->x0, s->y0, s->theta0, s->kappa,
                       s->length, s->s0);
            }
            path_free(&path);
        } else {
            printf("ERR %s\n", message);
        }
        free(text);
    }
    return 0;
}

static const char *const WORDS[] = {"LSL", "RSR", "LSR", "RSL", "RLR", "LRL"};

static int dubins_mode(void) {
    double start[3], goal[3], r;
    while (scanf("%lf %lf %lf %lf %lf %lf %lf", &start[0], &start[1], &start[2], &goal[0],
                 &goal[1], &goal[2], &r) == 7) {
        for (int w = 0; w < DUBINS_N_WORDS; w++) {
            DubinsPlan plan;
            if (!dubins_plan_word((DubinsWord)w, start, goal, r, &plan)) {
                printf("%s 0 0 0 0 0 0 0\n", WORDS[w]);
                continue;
            }
            Path path;
            char message[PATH_MESSAGE_SIZE];
            path_init(&path, start[0], start[1], start[2]);
            for (int k = 0; k < 3; k++)
                if (r * plan.piece[k] > 0.0 &&
                    !path_append(&path, plan.kappa[k], r * plan.piece[k], message, sizeof message))
                    return 3;
            double x, y, th;
            path_end_pose(&path, &x, &y, &th);
            printf("%s 1 %.17g %.17g %.17g %.17g %.17g %.17g\n", WORDS[w], plan.piece[0],
                   plan.piece[1], plan.piece[2], x, y, th);
            path_free(&path);
        }
        DubinsPlan best;
        if (!dubins_shortest(start, goal, r, &best)) return 4;
        printf("best %s\n", WORDS[best.word]);
    }
    return 0;
}

int main(int argc, char **argv) {
    const char *locale = getenv("PATH_HARNESS_LOCALE");
    if (locale) {
        if (!setlocale(LC_NUMERIC, locale)) return fprintf(stderr, "no locale %s\n", locale), 5;
        fprintf(stderr, "decimal point '%s'\n", localeconv()->decimal_point);
    }
    if (argc == 4 && strcmp(argv[1], "parse") == 0)
        return parse_mode(strtod(argv[2], NULL), strcmp(argv[3], "full") == 0);
    if (argc == 2 && strcmp(argv[1], "dubins") == 0) return dubins_mode();
    fprintf(stderr, "usage: path_harness parse R_LOW full|summary | path_harness dubins\n");
    return 1;
}
