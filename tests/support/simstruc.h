/*
 * NOT SIMULINK. NOT FROM MATHWORKS. TEST STAND-IN.
 *
 * A small stand-in for Simulink's simstruc.h, written for ffgen's tests from the documented
 * behaviour of the S-function API; no MathWorks file was copied. It declares only the types,
 * constants and ss* / mx* accessors that ffgen's generated S-function uses, as macros over a
 * plain struct, so tests/support/sfun_harness.c can play Simulink: it fills the parameters,
 * allocates the DWork vectors of each SimStruct (one instance = one block) and calls the
 * mdl* methods in Simulink's order. Real builds use MATLAB's own simstruc.h.
 */
#ifndef FFGEN_TEST_STANDIN_SIMSTRUC_H
#define FFGEN_TEST_STANDIN_SIMSTRUC_H

#include <stddef.h>

/* -- basic types ------------------------------------------------------------------------- */
typedef double real_T;
typedef double time_T;
typedef int int_T;
typedef unsigned char boolean_T;
typedef const real_T *const *InputRealPtrsType;

/* Data type identifiers (stand-in values). */
#define SS_DOUBLE  0
#define SS_BOOLEAN 8

/* Options (stand-in bit values). */
#define SS_OPTION_EXCEPTION_FREE_CODE   0x1u
#define SS_OPTION_WORKS_WITH_CODE_REUSE 0x2u
#define SS_OPTION_DISALLOW_CONSTANT_SAMPLE_TIME 0x4u

/* Sample time -1: inherited from the driving block; after propagation still -1 in a triggered
 * or function-call subsystem (the harness's -inherit option plays the propagation). */
#define INHERITED_SAMPLE_TIME (-1.0)

/* Operating point and run-time thread safety declarations (stand-in values). */
#define USE_DEFAULT_OPERATING_POINT           1
#define RUNTIME_THREAD_SAFETY_COMPLIANCE_TRUE 1

/* -- parameters: a real double matrix (stand-in for mxArray) ---------------------------- */
typedef struct ffsim_mxArray {
    size_t m, n;
    double *pr;
    int is_double;
    int is_complex;
} mxArray;

#define mxGetPr(p)               ((p)->pr)
#define mxGetNumberOfElements(p) ((p)->m * (p)->n)
#define mxIsDouble(p)            ((p)->is_double)
#define mxIsComplex(p)           ((p)->is_complex)

/* -- the SimStruct of one block ----------------------------------------------------------- */
#define FFSIM_MAX_PARAMS 4
#define FFSIM_MAX_OUTPUTS 2 /* the command and the bad-data counts (docs/safety.md) */
#ifndef FFSIM_MAX_PORTS /* -DFFSIM_MAX_PORTS=N for a block with N input ports */
#define FFSIM_MAX_PORTS  1
#endif
#define FFSIM_MAX_DWORK  4

typedef struct SimStruct_tag {
    const char *error_status;
    int_T n_params_expected;
    int_T n_params_given;
    const mxArray *params[FFSIM_MAX_PARAMS];
    int_T param_tunable[FFSIM_MAX_PARAMS];
    int_T n_cont_states, n_disc_states;
    int_T n_inputs, input_width[FFSIM_MAX_PORTS], input_feedthrough[FFSIM_MAX_PORTS];
    const real_T *input_ptrs[FFSIM_MAX_PORTS][1];
    int_T n_outputs, output_width[FFSIM_MAX_OUTPUTS];
    real_T *output[FFSIM_MAX_OUTPUTS];
    int_T n_sample_times;
    time_T sample_time[1], offset_time[1];
    int_T n_rwork, n_iwork, n_pwork, n_modes, n_nonsampled_zcs;
    int_T n_dwork;
    int_T dwork_width[FFSIM_MAX_DWORK];
    int_T dwork_type[FFSIM_MAX_DWORK];
    void *dwork[FFSIM_MAX_DWORK];
    unsigned options;
    int_T operating_point, thread_safety; /* 0: not declared */
} SimStruct;

#define ssSetErrorStatus(S, msg)        ((S)->error_status = (msg))
#define ssGetErrorStatus(S)             ((S)->error_status)

#define ssSetNumSFcnParams(S, n)        ((S)->n_params_expected = (n))
#define ssGetNumSFcnParams(S)           ((S)->n_params_expected)
#define ssGetSFcnParamsCount(S)         ((S)->n_params_given)
#define ssGetSFcnParam(S, i)            ((S)->params[i])
#define ssSetSFcnParamTunable(S, i, t)  ((S)->param_tunable[i] = (t))

#define ssSetNumContStates(S, n)        ((S)->n_cont_states = (n))
#define ssSetNumDiscStates(S, n)        ((S)->n_disc_states = (n))

#define ssSetNumInputPorts(S, n) \
    ((n) >= 0 && (n) <= FFSIM_MAX_PORTS ? ((S)->n_inputs = (n)) >= 0 : 0)
#define ssSetInputPortWidth(S, p, w)             ((S)->input_width[p] = (w))
#define ssSetInputPortDirectFeedThrough(S, p, d) ((S)->input_feedthrough[p] = (d))
#define ssGetInputPortRealSignalPtrs(S, p)       ((InputRealPtrsType) (S)->input_ptrs[p])

#define ssSetNumOutputPorts(S, n) \
    ((n) >= 0 && (n) <= FFSIM_MAX_OUTPUTS ? ((S)->n_outputs = (n)) >= 0 : 0)
#define ssSetOutputPortWidth(S, p, w)   ((S)->output_width[p] = (w))
#define ssGetOutputPortRealSignal(S, p) ((S)->output[p])

#define ssSetNumSampleTimes(S, n)       ((S)->n_sample_times = (n))
#define ssSetSampleTime(S, i, t)        ((S)->sample_time[i] = (t))
#define ssGetSampleTime(S, i)           ((S)->sample_time[i])
#define ssSetOffsetTime(S, i, t)        ((S)->offset_time[i] = (t))
#define ssGetOffsetTime(S, i)           ((S)->offset_time[i])

#define ssSetNumRWork(S, n)             ((S)->n_rwork = (n))
#define ssSetNumIWork(S, n)             ((S)->n_iwork = (n))
#define ssSetNumPWork(S, n)             ((S)->n_pwork = (n))
#define ssSetNumModes(S, n)             ((S)->n_modes = (n))
#define ssSetNumNonsampledZCs(S, n)     ((S)->n_nonsampled_zcs = (n))

#define ssSetNumDWork(S, n)             ((S)->n_dwork = (n))
#define ssGetNumDWork(S)                ((S)->n_dwork)
#define ssSetDWorkWidth(S, i, w)        ((S)->dwork_width[i] = (w))
#define ssGetDWorkWidth(S, i)           ((S)->dwork_width[i])
#define ssSetDWorkDataType(S, i, t)     ((S)->dwork_type[i] = (t))
#define ssGetDWorkDataType(S, i)        ((S)->dwork_type[i])
#define ssGetDWork(S, i)                ((S)->dwork[i])

#define ssSetOptions(S, o)              ((S)->options = (o))
#define ssSetOperatingPointCompliance(S, c)      ((S)->operating_point = (c))
#define ssSetRuntimeThreadSafetyCompliance(S, c) ((S)->thread_safety = (c))

#endif /* FFGEN_TEST_STANDIN_SIMSTRUC_H */
