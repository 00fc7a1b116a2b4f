/*
 * Test harness for ffgen's generated Simulink S-functions: it plays Simulink against the test
 * stand-in tests/support/simstruc.h (not Simulink, not from MathWorks).
 *
 * Build (one translation unit with the S-function, linked with the standalone core):
 *   cc -std=c99 -Wall -Wextra -Werror -I<generated> -Itests/support \
 *      -DFF_NAME=<name> '-DSFUN_SOURCE="<name>_sfun.c"' [-DMATLAB_MEX_FILE] \
 *      tests/support/sfun_harness.c <generated>/<name>.c -o harness
 * With MATLAB_MEX_FILE the S-function includes "simulink.c", otherwise "cg_sfun.h": the test
 * writes an empty stand-in of either into the build folder.
 *
 * Usage:
 *   harness info [-p P]... [-inherit TS] sizes, sample time and DWork of one block
 *   harness run IN [-p P]... [-twice] [-reinit K] [-inherit TS] [-counts]
 *                                        one block over the samples in file IN
 *   harness pair IN_A IN_B [-p P]... [-q P]...
 *                                        two blocks stepped in turn (-p: A's parameters,
 *                                        -q: B's); prints "a b" per sample
 *   harness core IN [X0]                 the standalone core: init, [reset(X0)], step
 * A parameter P is "[]" (empty) or comma-separated numbers (a row vector). Outputs are printed
 * with %.17g, one line per sample. The order of calls per block is Simulink's:
 * mdlInitializeSizes, mdlInitializeSampleTimes, mdlStart, mdlInitializeConditions, then per
 * sample mdlOutputs and mdlUpdate, and mdlTerminate. -twice calls mdlOutputs twice per sample
 * (both must agree); -reinit K calls mdlInitializeConditions again before sample K;
 * -inherit TS plays Simulink's sample-time propagation: a block that asks for an inherited
 * sample time (-1) gets TS after mdlInitializeSampleTimes (without it, it stays -1: the block
 * runs as in a triggered subsystem); -counts also prints output 1 (bad-data counts and
 * status) after u.
 * Exit status: 0 ok, 2 usage, 3 error status set by the S-function or a Simulink-side check,
 * 4 input file.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include SFUN_SOURCE

#define HARNESS_CAT(a, b) a##b
#define HARNESS_XCAT(a, b) HARNESS_CAT(a, b)
#define CORE(suffix) HARNESS_XCAT(FF_NAME, suffix)
#define HARNESS_STR(x) #x
#define HARNESS_XSTR(x) HARNESS_STR(x)

#define MAX_VALUES 16

typedef struct {
    SimStruct S;
    real_T x;
    real_T u;
    real_T counts[4];
    int n_params;
    mxArray params[FFSIM_MAX_PARAMS];
    double values[FFSIM_MAX_PARAMS][MAX_VALUES];
    int inherit;      /* whether -inherit was given */
    real_T inherited; /* its sample time */
} Block;

static void fail(int status, const char *what, const char *detail)
{
    fprintf(stderr, "harness: %s%s%s\n", what, detail ? ": " : "", detail ? detail : "");
    exit(status);
}

static void check_status(Block *b, const char *where)
{
    if (ssGetErrorStatus(&b->S) != NULL) {
        fprintf(stderr, "harness: error status after %s: %s\n", where, ssGetErrorStatus(&b->S));
        exit(3);
    }
}

/* Append dialog parameter text ("[]" or "v1,v2,...") to a block. */
static void add_param(Block *b, const char *text)
{
    mxArray *p;
    size_t n = 0;
    const char *c = text;
    if (b->n_params >= FFSIM_MAX_PARAMS) {
        fail(2, "too many parameters", text);
    }
    p = &b->params[b->n_params];
    if (strcmp(text, "[]") != 0) {
        for (;;) {
            char *end;
            if (n >= MAX_VALUES) {
                fail(2, "parameter too long", text);
            }
            b->values[b->n_params][n++] = strtod(c, &end);
            if (end == c) {
                fail(2, "bad parameter", text);
            }
            if (*end == '\0') {
                break;
            }
            if (*end != ',') {
                fail(2, "bad parameter", text);
            }
            c = end + 1;
        }
    }
    p->m = n > 0 ? 1 : 0;
    p->n = n;
    p->pr = b->values[b->n_params];
    p->is_double = 1;
    p->is_complex = 0;
    b->n_params++;
}

static size_t dtype_size(int_T type)
{
    switch (type) {
    case SS_DOUBLE:
        return sizeof(real_T);
    case SS_BOOLEAN:
        return sizeof(boolean_T);
    default:
        fail(3, "unknown DWork data type", NULL);
    }
    return 0;
}

/* Simulink's part before the first sample: sizes, checks, DWork, sample times, start. */
static void block_start(Block *b)
{
    SimStruct *S = &b->S;
    int_T i;
    memset(S, 0, sizeof *S);
    S->n_params_given = b->n_params;
    for (i = 0; i < b->n_params; i++) {
        S->params[i] = &b->params[i];
    }
    S->input_ptrs[0][0] = &b->x;
    S->output[0] = &b->u;
    S->output[1] = b->counts;

    mdlInitializeSizes(S);
    check_status(b, "mdlInitializeSizes");
    if (ssGetNumSFcnParams(S) != ssGetSFcnParamsCount(S)) {
        fail(3, "parameter count mismatch", NULL);
    }
    if (S->n_inputs != 1 || S->input_width[0] != 1 || S->n_outputs != 2
        || S->output_width[0] != 1 || S->output_width[1] != 4 || S->n_sample_times != 1) {
        fail(3, "unexpected ports or sample times", NULL);
    }
    if (S->n_dwork < 0 || S->n_dwork > FFSIM_MAX_DWORK) {
        fail(3, "bad number of DWork vectors", NULL);
    }
    for (i = 0; i < S->n_dwork; i++) {
        size_t bytes = (size_t) S->dwork_width[i] * dtype_size(S->dwork_type[i]);
        if (S->dwork_width[i] <= 0) {
            fail(3, "bad DWork width", NULL);
        }
        S->dwork[i] = malloc(bytes);
        if (S->dwork[i] == NULL) {
            fail(3, "out of memory", NULL);
        }
        memset(S->dwork[i], 0xA5, bytes); /* Simulink gives no promise of zeroed memory */
    }

    mdlInitializeSampleTimes(S);
    check_status(b, "mdlInitializeSampleTimes");
    if (b->inherit && ssGetSampleTime(S, 0) == INHERITED_SAMPLE_TIME) {
        ssSetSampleTime(S, 0, b->inherited); /* propagation from the driving block */
    }
#if defined(MDL_START)
    mdlStart(S);
    check_status(b, "mdlStart");
#endif
#if defined(MDL_INITIALIZE_CONDITIONS)
    mdlInitializeConditions(S);
    check_status(b, "mdlInitializeConditions");
#endif
}

static real_T block_step(Block *b, real_T x, int twice)
{
    real_T u;
    b->x = x;
    mdlOutputs(&b->S, 0);
    check_status(b, "mdlOutputs");
    u = b->u;
    if (twice) {
        b->u = 0.0;
        mdlOutputs(&b->S, 0);
        check_status(b, "mdlOutputs");
        if (b->u != u) {
            fail(3, "mdlOutputs is not repeatable", NULL);
        }
    }
#if defined(MDL_UPDATE)
    mdlUpdate(&b->S, 0);
    check_status(b, "mdlUpdate");
#endif
    return u;
}

static void block_terminate(Block *b)
{
    int_T i;
    mdlTerminate(&b->S);
    check_status(b, "mdlTerminate");
    for (i = 0; i < b->S.n_dwork; i++) {
        free(b->S.dwork[i]);
    }
}

/* All numbers of a text file (whitespace separated). */
static double *read_values(const char *path, size_t *count)
{
    FILE *f = fopen(path, "r");
    size_t n = 0, cap = 1024;
    double *v = (double *) malloc(cap * sizeof *v);
    double d;
    if (f == NULL || v == NULL) {
        fail(4, "cannot read", path);
    }
    while (fscanf(f, "%lf", &d) == 1) {
        if (n == cap) {
            cap *= 2;
            v = (double *) realloc(v, cap * sizeof *v);
            if (v == NULL) {
                fail(4, "out of memory", path);
            }
        }
        v[n++] = d;
    }
    if (!feof(f)) {
        fail(4, "not a number in", path);
    }
    fclose(f);
    *count = n;
    return v;
}

static void print_info(Block *b)
{
    SimStruct *S = &b->S;
    int_T i;
    printf("name %s\n", HARNESS_XSTR(S_FUNCTION_NAME));
    printf("level %d\n", S_FUNCTION_LEVEL);
    printf("params %d\n", ssGetNumSFcnParams(S));
    for (i = 0; i < b->n_params; i++) {
        printf("param_tunable %d %d\n", i, S->param_tunable[i]);
    }
    printf("cont_states %d\ndisc_states %d\n", S->n_cont_states, S->n_disc_states);
    printf("inputs %d\ninput_width %d\nfeedthrough %d\n", S->n_inputs, S->input_width[0],
           S->input_feedthrough[0]);
    printf("outputs %d\noutput_width %d\n", S->n_outputs, S->output_width[0]);
    printf("counts_width %d\n", S->output_width[1]);
    printf("sample_times %d\nsample_time %.17g\noffset_time %.17g\n", S->n_sample_times,
           ssGetSampleTime(S, 0), ssGetOffsetTime(S, 0));
    printf("work %d %d %d %d %d\n", S->n_rwork, S->n_iwork, S->n_pwork, S->n_modes,
           S->n_nonsampled_zcs);
    printf("dwork %d\n", S->n_dwork);
    for (i = 0; i < S->n_dwork; i++) {
        printf("dwork_bytes %d %lu\n", i,
               (unsigned long) ((size_t) S->dwork_width[i] * dtype_size(S->dwork_type[i])));
    }
    printf("state_bytes %lu\n", (unsigned long) sizeof(CORE(_state)));
    printf("options %u\n", S->options);
    printf("operating_point %d\nthread_safety %d\n", S->operating_point, S->thread_safety);
}

static void usage(void)
{
    fail(2, "usage: harness info|run|pair|core ... (see the comment at the top)", NULL);
}

int main(int argc, char **argv)
{
    static Block a, b; /* the harness's blocks; the S-function itself has no static data */
    size_t n = 0, nb = 0, i;
    double *x = NULL, *xb = NULL;
    int arg, twice = 0, counts = 0;
    long reinit = -1;
    const char *mode;

    if (argc < 2) {
        usage();
    }
    mode = argv[1];
    arg = 2;
    if (strcmp(mode, "core") == 0) {
        CORE(_state) state;
        if (argc < 3 || argc > 4) {
            usage();
        }
        x = read_values(argv[2], &n);
        CORE(_init)(&state);
        if (argc == 4) {
            CORE(_reset)(&state, (CORE(_real)) strtod(argv[3], NULL));
        }
        for (i = 0; i < n; i++) {
            printf("%.17g\n", (double) CORE(_step)(&state, (CORE(_real)) x[i]));
        }
        free(x);
        return 0;
    }
    if (strcmp(mode, "run") == 0 || strcmp(mode, "pair") == 0) {
        if (argc < 3) {
            usage();
        }
        x = read_values(argv[arg++], &n);
        if (strcmp(mode, "pair") == 0) {
            if (argc < 4) {
                usage();
            }
            xb = read_values(argv[arg++], &nb);
            if (nb != n) {
                fail(4, "pair inputs differ in length", NULL);
            }
        }
    } else if (strcmp(mode, "info") != 0) {
        usage();
    }
    for (; arg < argc; arg++) {
        if (strcmp(argv[arg], "-p") == 0 && arg + 1 < argc) {
            add_param(&a, argv[++arg]);
        } else if (strcmp(argv[arg], "-q") == 0 && arg + 1 < argc) {
            add_param(&b, argv[++arg]);
        } else if (strcmp(argv[arg], "-twice") == 0) {
            twice = 1;
        } else if (strcmp(argv[arg], "-inherit") == 0 && arg + 1 < argc) {
            a.inherit = b.inherit = 1;
            a.inherited = b.inherited = strtod(argv[++arg], NULL);
        } else if (strcmp(argv[arg], "-counts") == 0) {
            counts = 1;
        } else if (strcmp(argv[arg], "-reinit") == 0 && arg + 1 < argc) {
            reinit = strtol(argv[++arg], NULL, 10);
        } else {
            usage();
        }
    }

    block_start(&a);
    if (strcmp(mode, "info") == 0) {
        print_info(&a);
    } else if (xb == NULL) {
        for (i = 0; i < n; i++) {
            real_T u;
#if defined(MDL_INITIALIZE_CONDITIONS)
            if ((long) i == reinit) {
                mdlInitializeConditions(&a.S);
                check_status(&a, "mdlInitializeConditions");
            }
#endif
            u = block_step(&a, x[i], twice);
            if (counts) { /* output 1 as mdlOutputs left it for this sample */
                printf("%.17g %g %g %g %g\n", u, a.counts[0], a.counts[1], a.counts[2],
                       a.counts[3]);
            } else {
                printf("%.17g\n", u);
            }
        }
    } else {
        block_start(&b);
        for (i = 0; i < n; i++) {
            real_T ua = block_step(&a, x[i], 0);
            real_T ub = block_step(&b, xb[i], 0);
            printf("%.17g %.17g\n", ua, ub);
        }
        block_terminate(&b);
    }
    block_terminate(&a);
    free(x);
    free(xb);
    return 0;
}
