/*
 * Plays Simulink for one block with several input ports, on the stand-in simstruc.h (not
 * Simulink, not from MathWorks): compile with -DFFSIM_MAX_PORTS=N -DSFUN_SOURCE="name_sfun.c".
 * Parameters: the sample time -1 (inherited) and x0 (argv[1], else empty: rest at the first
 * input; "[]" for empty too); argv[2], when given, is the sample time the propagation gives the
 * block (else it stays -1, as in a triggered subsystem). Reads one line of port values per
 * sample, prints "inputs N feedthrough f..." and then u (%a) per sample; mdlOutputs runs twice
 * a step, as Simulink may call it, and sees only the inputs with direct feedthrough (the others
 * read as NaN then, as a value Simulink does not promise), then the four values of output 1
 * (the bad-data counts and status). Exit status 3: error status.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include SFUN_SOURCE

int main(int argc, char **argv)
{
    SimStruct S;
    mxArray ts, x0;
    double ts_value = -1.0, x0_value = 0.0, in[FFSIM_MAX_PORTS], values[FFSIM_MAX_PORTS];
    double u = 0.0, zero = 0.0, nan, counts[4];
    int_T i, k;
    memset(&S, 0, sizeof S);
    nan = zero / zero;
    ts.m = ts.n = 1; ts.pr = &ts_value; ts.is_double = 1; ts.is_complex = 0;
    x0 = ts;
    x0.pr = &x0_value;
    if (argc > 1 && strcmp(argv[1], "[]") != 0) {
        x0_value = strtod(argv[1], NULL);
    } else {
        x0.m = x0.n = 0;
    }
    S.n_params_given = 2;
    S.params[0] = &ts;
    S.params[1] = &x0;
    for (i = 0; i < FFSIM_MAX_PORTS; i++) {
        S.input_ptrs[i][0] = &in[i];
    }
    S.output[0] = &u;
    S.output[1] = counts;
    mdlInitializeSizes(&S);
    if (ssGetErrorStatus(&S) != NULL) {
        return 3;
    }
    printf("inputs %d feedthrough", (int) S.n_inputs);
    for (i = 0; i < S.n_inputs; i++) {
        printf(" %d", (int) S.input_feedthrough[i]);
    }
    printf("\n");
    for (i = 0; i < S.n_dwork; i++) {
        S.dwork[i] = calloc((size_t) S.dwork_width[i], sizeof(real_T));
    }
    mdlInitializeSampleTimes(&S);
    if (argc > 2 && ssGetSampleTime(&S, 0) == INHERITED_SAMPLE_TIME) {
        ssSetSampleTime(&S, 0, strtod(argv[2], NULL));
    }
#if defined(MDL_START)
    mdlStart(&S);
#endif
    if (ssGetErrorStatus(&S) != NULL) {
        fprintf(stderr, "%s\n", ssGetErrorStatus(&S));
        return 3;
    }
    mdlInitializeConditions(&S);
    for (;;) {
        for (k = 0; k < S.n_inputs; k++) {
            if (scanf("%lf", &values[k]) != 1) {
                mdlTerminate(&S);
                return ssGetErrorStatus(&S) != NULL ? 3 : 0;
            }
        }
        for (k = 0; k < S.n_inputs; k++) {
            in[k] = S.input_feedthrough[k] ? values[k] : nan;
        }
        mdlOutputs(&S, 0);
        mdlOutputs(&S, 0);
        printf("%a %g %g %g %g\n", u, counts[0], counts[1], counts[2], counts[3]);
        for (k = 0; k < S.n_inputs; k++) {
            in[k] = values[k];
        }
        mdlUpdate(&S, 0);
    }
}
