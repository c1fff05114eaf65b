#include "render/radius_schedule.h"

#include <cmath>

namespace ppmcl {

// The sequential rule, photon by photon: N counts alpha (thesis text) or 1 (thesis code).
static long double ratio(long double n, long double alpha) { return (n + alpha) / (n + 1); }

RadiusSchedule makeRadiusSchedule(double initialRadius, double alpha, CountingRule counting, unsigned tableSize) {
    RadiusSchedule schedule;
    schedule.a = counting == CountingRule::Unit ? float(alpha) : 1.0f;
    schedule.b = counting == CountingRule::Unit ? 1.0f : float(1.0 / alpha);
    schedule.radius2.resize(tableSize);
    long double r2 = (long double)initialRadius * initialRadius, n = 0;
    for (unsigned k = 0; k < tableSize; ++k) {
        schedule.radius2[k] = float(r2);
        r2 *= ratio(n, alpha);
        n += counting == CountingRule::Unit ? 1.0L : (long double)alpha;
    }
    return schedule;
}

long double referenceRadius2(double initialRadius, double alpha, CountingRule counting, unsigned long long k) {
    // ln R^2(k)/R0^2 = lgamma(k+a) + lgamma(b) - lgamma(a) - lgamma(k+b), in long double
    long double a = counting == CountingRule::Unit ? alpha : 1.0L;
    long double b = counting == CountingRule::Unit ? 1.0L : 1.0L / alpha;
    long double kk = (long double)k;
    long double logRatio = std::lgamma(kk + a) + std::lgamma(b) - std::lgamma(a) - std::lgamma(kk + b);
    return (long double)initialRadius * initialRadius * std::exp(logRatio);
}

} // namespace ppmcl
