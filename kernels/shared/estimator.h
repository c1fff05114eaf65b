/* The progressive radiance estimator of PPM-MATH.md (thesis eqs. 3.2-3.4), in the forms
 * that stay exact in float32. Shared by the kernels and the host. */
#ifndef PPMCL_ESTIMATOR_H
#define PPMCL_ESTIMATOR_H

#include "portable.h"

#define COUNT_SATURATED 0xFFFFFFFFu

/* Per-photon rule (M = 1). After k accepted photons
 *     R^2(k) / R0^2 = Gamma(k + a) Gamma(b) / (Gamma(a) Gamma(k + b)),
 * with (a, b) = (alpha, 1) for unit counting (N += 1) and (1, 1/alpha) for alpha counting
 * (N += alpha). The host tabulates R^2(k) exactly (long double) for k < tableSize; beyond it,
 * the ratio to the last entry follows from the asymptotic series
 *     ln Gamma(z + a) - ln Gamma(z + b) = (a - b) ln z + (B2(a) - B2(b)) / 2z
 *                                          - (B3(a) - B3(b)) / 6z^2 + O(z^-3),
 * whose differences are formed directly so nothing cancels and nothing is multiplied k times.
 * This never rounds the ratio to 1, which (N + alpha)/(N + 1) in float does near N ~ 1e7. */
typedef struct {
    uint tableSize; /* entries of the host's table (the radius2Table buffer) */
    float a, b;     /* the exponents above */
    uint unused;
} ScheduleTail;

/* R^2(k) past the table: the asymptotic tail, kept out of line so that the table lookup, which
 * nearly every update takes, inlines into the photon kernel. */
OUT_OF_LINE float radius2Tail(uint k, GLOBAL const float* table, ScheduleTail schedule) {
    float a = schedule.a, b = schedule.b;
    float last = (float)(schedule.tableSize - 1);
    float z = (float)k;
    /* (a - b) ln(z / last) is taken in one log so its relative accuracy holds for any z. */
    float b2 = (a * a - a) - (b * b - b);
    float b3 = (a * a * a - 1.5f * a * a + 0.5f * a) - (b * b * b - 1.5f * b * b + 0.5f * b);
    float tail = (a - b) * log(z / last) + 0.5f * b2 * (1.0f / z - 1.0f / last) -
                 (b3 / 6.0f) * (1.0f / (z * z) - 1.0f / (last * last));
    return table[schedule.tableSize - 1] * exp(tail);
}

INLINE float radius2AfterPhotons(uint k, GLOBAL const float* table, ScheduleTail schedule) {
    return k < schedule.tableSize ? table[k] : radius2Tail(k, table, schedule);
}

/* The per-photon rule's R^2 after k photons of statistics whose R0^2 is initialRadius2: the
 * table holds the schedule for R0 = 1, since R0 may differ from pixel to pixel. */
INLINE float perPhotonRadius2(float initialRadius2, uint k, GLOBAL const float* table, ScheduleTail schedule) {
    return initialRadius2 * radius2AfterPhotons(k, table, schedule);
}

/* Auto R0: radiusFootprints pixel footprints (the pixel's width where its eye path arrives),
 * held to the lengths the scene loader accepts so R0^2 stays a normal float. */
INLINE float autoInitialRadius2(float footprint, float radiusFootprints) {
    float radius = fmin(fmax(footprint * radiusFootprints, 1e-18f), 1e15f);
    return radius * radius;
}

/* Batch rule (Hachisuka 2008): M photons arrived at a HitPoint whose count is N.
 * ratio = (N + alpha M) / (N + M), written as 1 - (1 - alpha) M / (N + M) so it does not
 * round to 1 while (1 - alpha) M / (N + M) is still representable. */
INLINE float batchShrinkRatio(float n, float m, float alpha) {
    return 1.0f - (1.0f - alpha) * m / (n + m);
}

INLINE uint saturatingAdd(uint a, uint b) { return a > COUNT_SATURATED - b ? COUNT_SATURATED : a + b; }

#endif
