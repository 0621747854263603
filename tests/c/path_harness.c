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
 *   path_harness track R_LOW HALF_WIDTH   documents as for parse, each followed by command
 *       lines up to "E": "P x y theta" projects the pose with the committed hint and commits
 *       (a doStep), "Q x y theta" projects without committing, "H segment u laps" commits the
 *       nearest point u of `segment`, "G" clears the hint (the next projection is global). Per
 *       document "OK <tube>" (<tube>: "-" if path_check_tube(HALF_WIDTH) passes, else its
 *       message) or "ERR <message>" (its commands are then skipped); per P or Q
 *       "<s> <y_tilde> <theta_tilde> <kappa> <laps> <segment> <u> <path_done>".
 */
#include <locale.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dubins.h"
#include "path_geometry.h"
#include "path_follower.h"
#include "path_format.h"

/* The next document "<byte count>\n<bytes>" of stdin into *text (malloc'ed): 1, or 0 at the
 * end of the input, -1 on a malformed record. */
static int read_record(char **text) {
    size_t n;
    if (scanf("%zu", &n) != 1) return 0;
    if (getchar() != '\n') return -1;
    *text = malloc(n + 1);
    if (!*text || fread(*text, 1, n, stdin) != n) return -1;
    (*text)[n] = '\0';
    return 1;
}

static int parse_mode(double R_low, int full) {
    char *text;
    int got;
    while ((got = read_record(&text)) > 0) {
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
    return got < 0 ? 2 : 0;
}

static void track_commands(PathFollower *f, bool parsed) {
    char line[256];
    while (fgets(line, sizeof line, stdin)) {
        if (line[0] == 'E') return;
        if (!parsed) continue;
        double x, y, theta, u;
        int segment, laps;
        if ((line[0] == 'P' || line[0] == 'Q') && sscanf(line + 1, "%lf %lf %lf", &x, &y, &theta) == 3) {
            path_follower_project(f, x, y, theta);
            double s, length, y_tilde, theta_tilde;
            int32_t out_laps;
            bool done;
            path_follower_outputs(f, &s, &length, &out_laps, &done, &y_tilde, &theta_tilde);
            printf("%.17g %.17g %.17g %.17g %d %d %.17g %d\n", s, y_tilde, theta_tilde,
                   f->pending.kappa, (int)out_laps, f->pending.segment, f->pending.u, done ? 1 : 0);
            if (line[0] == 'P') path_follower_commit(f);
        } else if (line[0] == 'H' && sscanf(line + 1, "%d %lf %d", &segment, &u, &laps) == 3) {
            const PathSegment *seg = &f->path.segments[segment];
            double s = seg->s0 + u;
            f->hint = (PathHint){.valid = true, .segment = segment, .u = u, .s = s,
                                 .s_wrapped = f->path.closed && s >= f->path.length - PATH_CLOSE_SNAP
                                                  ? 0.0 : s,
                                 .laps = laps};
        } else if (line[0] == 'G') {
            f->hint.valid = false;
        }
    }
}

static int track_mode(double R_low, double half_width) {
    char *text;
    int got;
    while ((got = read_record(&text)) > 0) {
        PathFollower f;
        memset(&f, 0, sizeof f);
        char message[PATH_MESSAGE_SIZE + 64];
        bool parsed = path_follower_setup(&f, text, R_low, message, sizeof message);
        if (parsed) {
            char tube[PATH_MESSAGE_SIZE + 256];
            bool wide = path_check_tube(&f.path, half_width, tube, sizeof tube);
            printf("OK %s\n", wide ? "-" : tube);
        } else {
            printf("ERR %s\n", message);
        }
        track_commands(&f, parsed);
        path_follower_release(&f);
        free(text);
    }
    return got < 0 ? 2 : 0;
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
    if (argc == 4 && strcmp(argv[1], "track") == 0)
        return track_mode(strtod(argv[2], NULL), strtod(argv[3], NULL));
    fprintf(stderr, "usage: path_harness parse R_LOW full|summary | path_harness dubins | "
                    "path_harness track R_LOW HALF_WIDTH\n");
    return 1;
}
