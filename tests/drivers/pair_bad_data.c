/*
 * Bad-data driver for a generated unit on (desired, measured) pairs: the LQG compensator or the
 * FF+LQG unit (not generated; part of the test suite, tests/test_bad_data.py). Build with
 * -DCTRL=<unit> -DCTRL_HEADER='"<unit>.h"' and the unit's C files.
 *
 *   pair_bad_data INPUT [U_LIMIT]
 *
 * INPUT: one "desired measured" pair per line, read with strtod ("nan", "inf" are samples).
 * U_LIMIT: the command limit written into the state after init ("-": the default). Prints each
 * command with %a and the status of its step, then "clips".
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include CTRL_HEADER

#define PASTE2(a, b) a##b
#define PASTE(a, b) PASTE2(a, b)
#define FN(suffix) PASTE(CTRL, suffix)

int main(int argc, char **argv)
{
    FILE *in;
    char line[256];
    FN(_state) * state;

    if (argc < 2 || (in = fopen(argv[1], "r")) == NULL) {
        fprintf(stderr, "usage: %s INPUT [U_LIMIT|-]\n", argv[0]);
        return 2;
    }
    state = (FN(_state) *)malloc(sizeof *state);
    if (state == NULL) {
        return 2;
    }
    FN(_init)(state);
    if (argc > 2 && strcmp(argv[2], "-") != 0) {
        state->u_limit = (FN(_real))strtod(argv[2], NULL);
    }
    while (fgets(line, sizeof line, in) != NULL) {
        char *p = line;
        double desired = strtod(p, &p);
        double measured = strtod(p, &p);
        FN(_real) u = FN(_step)(state, (FN(_real))desired, (FN(_real))measured);
        printf("%a %u\n", (double)u, state->status);
    }
    fclose(in);
    printf("%lu\n", state->clips);
    free(state);
    return 0;
}
