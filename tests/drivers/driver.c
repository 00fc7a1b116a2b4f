/*
 * Test driver for a generated ffgen controller (not generated; part of the test suite).
 *
 * Build with -DCTRL=<design name> -DCTRL_HEADER='"<design name>.h"' and the controller's .c
 * (add -DCTRL_BANK for a bank, which has <name>_select).
 *
 *   driver INPUT FORMAT [STEPS] [RESET] [CALL] [SWITCHES]
 *
 * INPUT: text file with one sample per line (read as double, converted to the controller's
 * real type). FORMAT: "g" prints each command with %.17g, "a" with %a (exact bits, for
 * comparing builds), "sum" prints only the sum of the commands (for long runs). STEPS (default:
 * the number of samples) repeats the input cyclically. RESET = "reset" calls <name>_reset with
 * the first sample instead of <name>_init ("init"). CALL = "process" runs the second instance
 * through <name>_process on blocks of 1, 2, 3, ... 16 samples (default "step": both instances
 * sample by sample). SWITCHES (a bank only) = "K:I,K:I,...": select design I on both instances
 * before sample K (K ascending).
 *
 * Uses stdio/stdlib only, no libm: glibc's libm trig traps under qemu-ppc (see DESIGN.md).
 * Two controller instances run side by side on the same input and must agree bit for bit
 * (reentrancy: the state is the caller's; and <name>_process equals <name>_step).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include CTRL_HEADER

#define PASTE2(a, b) a##b
#define PASTE(a, b) PASTE2(a, b)
#define FN(suffix) PASTE(CTRL, suffix)

#define MAX_SAMPLES 1000000L
#define MAX_SWITCHES 64

int main(int argc, char **argv)
{
    FILE *in;
    double *samples;
    long n = 0, steps, i, block = 0;
    long switch_at[MAX_SWITCHES + 1], n_switches = 0, next = 0;
    unsigned int switch_to[MAX_SWITCHES + 1];
    double value, sum = 0.0;
    FN(_state) first, second;
    FN(_real) xs[16], us[16];
    const char *format;
    int use_process;

    if (argc < 3) {
        fprintf(stderr, "usage: %s INPUT g|a|sum [STEPS] [reset|init] [step|process] [K:I,...]\n",
                argv[0]);
        return 2;
    }
    format = argv[2];
    use_process = argc > 5 && strcmp(argv[5], "process") == 0;
    if (argc > 6) {
        const char *c = argv[6];
        while (*c != '\0' && n_switches < MAX_SWITCHES) {
            char *end;
            switch_at[n_switches] = strtol(c, &end, 10);
            if (*end != ':') {
                fprintf(stderr, "bad switches %s\n", argv[6]);
                return 2;
            }
            switch_to[n_switches] = (unsigned int)strtoul(end + 1, &end, 10);
            n_switches++;
            c = *end == ',' ? end + 1 : end;
        }
    }
    switch_at[n_switches] = -1;
    samples = (double *)malloc(sizeof(double) * MAX_SAMPLES);
    in = fopen(argv[1], "r");
    if (samples == NULL || in == NULL) {
        fprintf(stderr, "cannot read %s\n", argv[1]);
        return 2;
    }
    while (n < MAX_SAMPLES && fscanf(in, "%lf", &value) == 1) {
        samples[n++] = value;
    }
    fclose(in);
    if (n == 0) {
        fprintf(stderr, "no samples in %s\n", argv[1]);
        return 2;
    }
    steps = argc > 3 ? atol(argv[3]) : n;
    if (argc > 4 && strcmp(argv[4], "reset") == 0) {
#ifdef CTRL_BANK
        FN(_init)(&first); /* a bank's reset is for the selected design: init selects 0 */
        FN(_init)(&second);
        if (n_switches > 0 && switch_at[0] == 0) {
            FN(_select)(&first, switch_to[0]);
            FN(_select)(&second, switch_to[0]);
        }
#endif
        FN(_reset)(&first, (FN(_real))samples[0]);
        FN(_reset)(&second, (FN(_real))samples[0]);
    } else {
        FN(_init)(&first);
        FN(_init)(&second);
    }
    for (i = 0; i < steps;) {
        long k, m = use_process ? 1 + block % 16 : 1;
        if (next < n_switches && switch_at[next] == i) {
#ifdef CTRL_BANK
            if (FN(_select)(&first, switch_to[next]) != 0
                || FN(_select)(&second, switch_to[next]) != 0) {
                fprintf(stderr, "select %u refused\n", switch_to[next]);
                return 3;
            }
#else
            fprintf(stderr, "switch to %u: not a bank\n", switch_to[next]);
            return 2;
#endif
            next++;
        }
        if (m > steps - i) {
            m = steps - i;
        }
        if (next < n_switches && switch_at[next] - i < m) {
            m = switch_at[next] - i;
        }
        for (k = 0; k < m; k++) {
            xs[k] = (FN(_real))samples[(i + k) % n];
        }
        if (use_process) {
            FN(_process)(&second, xs, us, (size_t)m);
        }
        for (k = 0; k < m; k++) {
            FN(_real) u = FN(_step)(&first, xs[k]);
            FN(_real) v = use_process ? us[k] : FN(_step)(&second, xs[k]);
            if (memcmp(&u, &v, sizeof u) != 0) {
                fprintf(stderr, "instances disagree at step %ld\n", i + k);
                return 3;
            }
            if (format[0] == 'g') {
                printf("%.17g\n", (double)u);
            } else if (format[0] == 'a') {
                printf("%a\n", (double)u);
            } else {
                sum += (double)u;
            }
        }
        i += m;
        block++;
    }
    if (format[0] == 's') {
        printf("%.17g\n", sum);
    }
    free(samples);
    return 0;
}
