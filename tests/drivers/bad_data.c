/*
 * Bad-data driver for a generated ffgen feedforward controller (not generated; part of the
 * test suite, tests/test_bad_data.py). Build with -DCTRL=<name> -DCTRL_HEADER='"<name>.h"'
 * (and -DN_ARGS=3 for a controller on x, x_d1, x_d2: N_ARGS numbers per line).
 *
 *   bad_data INPUT [U_LIMIT] [START]
 *
 * INPUT: one sample per line, read with strtod (so "nan", "inf", "-inf" are samples).
 * U_LIMIT: the command limit written into the state after init ("-": the default). START:
 * "init" (default); "garbage": the state filled with 0xff bytes, then reset(state, 0)
 * without init; "badindex" (a bank): init, then the design index set out of range (both
 * defined, docs/safety.md). Prints each command with %a and the status of its step, then
 * one line "status bad_inputs bad_commands clips".
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include CTRL_HEADER

#define PASTE2(a, b) a##b
#define PASTE(a, b) PASTE2(a, b)
#define FN(suffix) PASTE(CTRL, suffix)

#ifndef N_ARGS
#define N_ARGS 1
#endif

int main(int argc, char **argv)
{
    FILE *in;
    char line[256];
    FN(_state) * state;

    if (argc < 2 || (in = fopen(argv[1], "r")) == NULL) {
        fprintf(stderr, "usage: %s INPUT [U_LIMIT|-] [init|garbage]\n", argv[0]);
        return 2;
    }
    state = (FN(_state) *)malloc(sizeof *state);
    if (state == NULL) {
        return 2;
    }
    if (argc > 3 && strcmp(argv[3], "garbage") == 0) {
        memset(state, 0xff, sizeof *state);
        FN(_reset)(state, 0);
    } else {
        FN(_init)(state);
#ifdef CTRL_BANK
        if (argc > 3 && strcmp(argv[3], "badindex") == 0) {
            state->design = 1000u;
        }
#endif
    }
    if (argc > 2 && strcmp(argv[2], "-") != 0) {
        state->u_limit = (FN(_real))strtod(argv[2], NULL);
    }
    while (fgets(line, sizeof line, in) != NULL) {
        FN(_real) v[N_ARGS], u;
        char *p = line;
        int k;
        for (k = 0; k < N_ARGS; ++k) {
            v[k] = (FN(_real))strtod(p, &p);
        }
#if N_ARGS == 1
        u = FN(_step)(state, v[0]);
#elif N_ARGS == 2
        u = FN(_step)(state, v[0], v[1]);
#else
        u = FN(_step)(state, v[0], v[1], v[2]);
#endif
        printf("%a %u\n", (double)u, state->status);
    }
    fclose(in);
    printf("%u %lu %lu %lu\n", state->status, state->bad_inputs, state->bad_commands,
           state->clips);
    free(state);
    return 0;
}
