/*
 * The RTHS benchmark loop of ffgen.rths (see ffgen/rths/loop.py for the same loop in Python).
 *
 * Built with the controller of a run (ffgen's generated C plus a small glue file that defines
 * rths_ctrl_state, rths_ctrl_init and rths_ctrl_step) into one shared library with
 * -std=c99 -ffp-contract=off, so every product and sum is rounded as written.
 *
 * Per sample k (t_k = k dt):
 *   y      = X[floor]                          desired displacement y^(floor)
 *   F, x_e = X[8], X[9]                        (ideal: x_e = y, F = m_e a + c_e v + k_e y)
 *   x_m    = x_e + nx[k],   f_m = F + nf[k]    sensors
 *   v, a   = X[3 + floor], acc . [X, f_used, ag[k]]   velocity and acceleration of that floor
 *   u      = rths_ctrl_step(y, v, a, x_m)      controller with its converters (not ideal)
 *   X     <- Ad X + Bd [u, f_used, ag[k], ag[k+1]],   f_used <- f_m (one sample late)
 *
 * A glue that defines RTHS_CTRL_TRACE (a width W > 0) and rths_ctrl_trace also records W
 * values of the controller's state after every step (the adaptive controller's theta and its
 * counts) into trace_out (n x W); rths_trace_width tells the caller W.
 */
#include <math.h>
#include "rths_glue.h"

#ifndef RTHS_CTRL_TRACE
#define RTHS_CTRL_TRACE 0
#endif

#define RTHS_NX 11
#define RTHS_FULL_SCALE 3.8
#define RTHS_STEPS_PER_UNIT 262144.0 /* 2^18: the quantization interval is 1 / 2^18 */

#if defined(__GNUC__)
#define RTHS_EXPORT __attribute__((visibility("default")))
#else
#define RTHS_EXPORT
#endif

/* Round to the nearest multiple of 1/2^18, halves away from zero (Simulink's Quantizer). */
static double rths_quantize(double v)
{
    return copysign(floor(fabs(v) * RTHS_STEPS_PER_UNIT + 0.5) / RTHS_STEPS_PER_UNIT, v);
}

/* A/D: clip to +-3.8, then quantize. */
double rths_ad(rths_conv *cv, double v)
{
    if (v > RTHS_FULL_SCALE || v < -RTHS_FULL_SCALE) {
        cv->ad_clips += 1;
        v = v > 0.0 ? RTHS_FULL_SCALE : -RTHS_FULL_SCALE;
    }
    return cv->quantize ? rths_quantize(v) : v;
}

/* D/A: quantize, then clip to +-3.8 (a NaN passes, so the loop sees it). */
double rths_da(rths_conv *cv, double v)
{
    if (cv->quantize) {
        v = rths_quantize(v);
    }
    if (v > RTHS_FULL_SCALE || v < -RTHS_FULL_SCALE) {
        cv->da_clips += 1;
        v = v > 0.0 ? RTHS_FULL_SCALE : -RTHS_FULL_SCALE;
    }
    return v;
}

/* The width of a row of trace_out (0: the controller records nothing). */
RTHS_EXPORT long rths_trace_width(void)
{
    return RTHS_CTRL_TRACE;
}

/*
 * One run of n samples. Ad: 11 x 11, Bd: 11 x 4 (row-major); ag: n + 1 samples; nx, nf: n.
 * par = {m_e, c_e, k_e, capacity}; acc: floor acceleration on [X[0..5], f_used, ag].
 * Outputs (n each; y: n x 3, va: n x 2): floor displacements, x_m, F, u, the specimen floor's
 * velocity and acceleration.
 * trace_out: n x RTHS_CTRL_TRACE values (may be NULL; unused when the width is 0).
 * info = {A/D clips, D/A clips, first sample with |F| >= capacity (-1: none),
 *         first non-finite sample (-1: none)}.
 * Returns the number of samples recorded (n, or fewer when the loop stopped at a
 * non-finite value).
 */
RTHS_EXPORT long rths_run(long n, const double *Ad, const double *Bd, const double *ag,
                          const double *nx, const double *nf, int ideal, int quantize,
                          int floor_index, const double *par, const double *acc,
                          double *y_out, double *xm_out, double *f_out, double *u_out,
                          double *va_out, long *info, double *trace_out)
{
    double X[RTHS_NX] = {0.0};
    double next[RTHS_NX];
    double f_used = 0.0;
    const int nstates = ideal ? 6 : RTHS_NX;
    rths_ctrl_state state;
    rths_conv cv;
    long k;
    int i, j;

    cv.quantize = quantize;
    cv.ad_clips = 0;
    cv.da_clips = 0;
    info[2] = -1;
    info[3] = -1;
    rths_ctrl_init(&state);
    for (k = 0; k < n; ++k) {
        double y = X[floor_index];
        double v = X[3 + floor_index];
        double a = 0.0;
        double xe, force, xm, u, w[4];
        for (j = 0; j < 6; ++j) {
            a += acc[j] * X[j];
        }
        a += acc[6] * f_used;
        a += acc[7] * ag[k];
        if (ideal) {
            force = par[0] * a + par[1] * v + par[2] * y;
            xe = y;
        } else {
            force = X[8];
            xe = X[9];
        }
        xm = xe + nx[k];
        u = ideal ? 0.0 : rths_ctrl_step(&state, &cv, y, v, a, xm);
#if RTHS_CTRL_TRACE > 0
        if (trace_out != NULL && !ideal) {
            rths_ctrl_trace(&state, trace_out + (long)RTHS_CTRL_TRACE * k);
        }
#else
        (void)trace_out;
#endif
        y_out[3 * k] = X[0];
        y_out[3 * k + 1] = X[1];
        y_out[3 * k + 2] = X[2];
        xm_out[k] = xm;
        f_out[k] = force;
        u_out[k] = u;
        va_out[2 * k] = v;
        va_out[2 * k + 1] = a;
        if (!(isfinite(y) && isfinite(force) && isfinite(xm) && isfinite(u))) {
            info[3] = k;
            break;
        }
        if (info[2] < 0 && fabs(force) >= par[3]) {
            info[2] = k;
        }
        w[0] = u;
        w[1] = f_used;
        w[2] = ag[k];
        w[3] = ag[k + 1];
        for (i = 0; i < nstates; ++i) {
            double s = 0.0;
            for (j = 0; j < nstates; ++j) {
                s += Ad[RTHS_NX * i + j] * X[j];
            }
            for (j = 0; j < 4; ++j) {
                s += Bd[4 * i + j] * w[j];
            }
            next[i] = s;
        }
        for (i = 0; i < nstates; ++i) {
            X[i] = next[i];
        }
        f_used = force + nf[k];
    }
    info[0] = cv.ad_clips;
    info[1] = cv.da_clips;
    return k < n ? k + 1 : n;
}
