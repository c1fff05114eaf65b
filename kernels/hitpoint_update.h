/* How one photon updates one HitPoint, under the rule the program was built for.
 * Per-photon rule (UPDATE_PER_PHOTON, the thesis' M = 1): the photon claims the HitPoint's
 * next count k -> k + 1 by compare-exchange, re-testing against R^2(k) after any lost race,
 * so the result equals the sequential algorithm in the order the exchanges succeeded.
 * Batch rule (Hachisuka's M photons per pass): radius fixed during the batch, sums only. */
#ifndef PPMCL_HITPOINT_UPDATE_H
#define PPMCL_HITPOINT_UPDATE_H

#include "atomics.h"
#include "shared/estimator.h"
#include "shared/types.h"

/* The radius photons are accepted within now, under the rule the program was built for. */
inline float currentRadius2(__global const HitPointState* state, __global const float* radius2Table, ScheduleTail schedule) {
#ifdef UPDATE_PER_PHOTON
    return perPhotonRadius2(state->radius2, state->count, radius2Table, schedule);
#else
    return state->radius2;
#endif
}

inline void updateHitPoint(__global HitPointState* state, float distance2, float3 flux,
                           __global const float* radius2Table, ScheduleTail schedule) {
#ifdef UPDATE_PER_PHOTON
    volatile __global uint* count = (volatile __global uint*)&state->count;
    for (;;) {
        uint k = *count;
        float radius2 = perPhotonRadius2(state->radius2, k, radius2Table, schedule);
        /* R^2 can underflow to 0 (alpha counting with small alpha shrinks as k^(1 - 1/alpha)):
         * such a HitPoint is frozen rather than handed phi / 0; so is one whose R0 is not set. */
        if (distance2 > radius2 || radius2 <= 0.0f) return;
#ifdef RACE_WINDOW_FOR_TESTS
        /* Tests only: hold k until another work-item takes it (or the window ends), so that
         * the exchange below loses and the retry runs even where races are rare (PoCL). */
        for (uint spin = 0; spin < RACE_WINDOW_FOR_TESTS && *count == k; ++spin) {
        }
#endif
        /* A saturated count freezes the radius instead of wrapping to R0. */
        if (k == COUNT_SATURATED || atomic_cmpxchg(count, k, k + 1) == k) {
            ADD_TO_BATCH_SUM(state, flux / radius2);
            return;
        }
#ifdef COUNT_LOST_EXCHANGES_FOR_TESTS
        /* Tests only: batchCount is unused by the per-photon rule, so it can count lost races. */
        atomic_inc((volatile __global uint*)&state->batchCount);
#endif
    }
#else
    if (distance2 > state->radius2) return;
    atomic_inc((volatile __global uint*)&state->batchCount);
    ADD_TO_BATCH_SUM(state, flux);
#endif
}

#endif
