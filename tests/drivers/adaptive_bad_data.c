/*
 * Bad-data driver for a generated adaptive controller (not generated; part of the test suite,
 * tests/test_bad_data.py). Build with -DCTRL=<name> -DCTRL_HEADER='"<name>.h"' -DN_ARGS=<the
 * number of step arguments after the state> -DCTRL_N_TERMS=<its N_TERMS macro>.
 *
 *   adaptive_bad_data INPUT
 *
 * INPUT: one sample per line, N_ARGS numbers (x, its given derivatives, xm) read with strtod
 * (so "nan", "inf" are samples). Prints, per sample, the command with %a and the status of its
 * step; then theta (%a each) on one line; then "bad_inputs bad_commands skipped_updates
 * clipped updates".
 */
#include <stdio.h>
#include <stdlib.h>

#include CTRL_HEADER

#define PASTE2(a, b) a##b
#define PASTE(a, b) PASTE2(a, b)
#define FN(suffix) PASTE(CTRL, suffix)

int main(int argc, char **argv)
{
    FILE *in;
    char line[512];
    double theta[CTRL_N_TERMS];
    FN(_state) * state;
    int k;

    if (argc < 2 || (in = fopen(argv[1], "r")) == NULL) {
        fprintf(stderr, "usage: %s INPUT\n", argv[0]);
        return 2;
    }
    state = (FN(_state) *)malloc(sizeof *state);
    if (state == NULL) {
        return 2;
    }
    FN(_init)(state);
    while (fgets(line, sizeof line, in) != NULL) {
        double v[N_ARGS], u;
        char *p = line;
        for (k = 0; k < N_ARGS; ++k) {
            v[k] = strtod(p, &p);
        }
#if N_ARGS == 2
        u = FN(_step)(state, v[0], v[1]);
#elif N_ARGS == 3
        u = FN(_step)(state, v[0], v[1], v[2]);
#else
        u = FN(_step)(state, v[0], v[1], v[2], v[3]);
#endif
        printf("%a %u\n", u, state->status);
    }
    fclose(in);
    FN(_theta)(state, theta);
    for (k = 0; k < CTRL_N_TERMS; ++k) {
        printf("%a ", theta[k]);
    }
    printf("\n%lu %lu %lu %lu %lu\n", state->bad_inputs, state->bad_commands,
           state->skipped_updates, state->clipped, state->updates);
    free(state);
    return 0;
}
