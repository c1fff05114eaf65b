// The statistics of the sampling tests (tests/test_materials.cpp, tests/test_dielectric.cpp):
// Pearson's chi-square over bins of directions and its p-value, as Mitsuba 3 tests every BSDF.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

// Regularized upper incomplete gamma Q(a, x) = Gamma(a, x) / Gamma(a): by the power series of
// the lower function gamma(a, x) = x^a e^-x sum x^n / (a (a+1) ... (a+n)) where it converges
// fast (x < a + 1), else by Legendre's continued fraction for Gamma(a, x), evaluated with the
// modified Lentz method.
inline double regularizedGammaQ(double a, double x) {
    if (x <= 0) return 1;
    double prefactor = std::exp(-x + a * std::log(x) - std::lgamma(a));
    if (x < a + 1) {
        double term = 1 / a, sum = term;
        for (int n = 1; n < 10000 && std::fabs(term) > 1e-16 * std::fabs(sum); ++n) {
            term *= x / (a + n);
            sum += term;
        }
        return std::max(0.0, 1 - prefactor * sum);
    }
    const double tiny = 1e-300;
    double b = x + 1 - a, c = 1 / tiny, d = 1 / b, fraction = d;
    for (int i = 1; i < 10000; ++i) {
        double an = -i * (i - a);
        b += 2;
        d = an * d + b;
        if (std::fabs(d) < tiny) d = tiny;
        c = b + an / c;
        if (std::fabs(c) < tiny) c = tiny;
        d = 1 / d;
        double step = d * c;
        fraction *= step;
        if (std::fabs(step - 1) < 1e-15) break;
    }
    return prefactor * fraction;
}

// Pearson's statistic with the bins expecting fewer than 5 samples pooled into one; returns
// the p-value and writes the degrees of freedom.
inline double pearsonPValue(const std::vector<double>& expected, const std::vector<long>& observed, int& degreesOfFreedom,
                            double& statistic) {
    double pooledExpected = 0, pooledObserved = 0;
    statistic = 0;
    int cells = 0;
    for (size_t k = 0; k < expected.size(); ++k) {
        if (expected[k] < 5) {
            pooledExpected += expected[k];
            pooledObserved += observed[k];
            continue;
        }
        double d = observed[k] - expected[k];
        statistic += d * d / expected[k];
        ++cells;
    }
    if (pooledExpected > 0) {
        double d = pooledObserved - pooledExpected;
        statistic += d * d / pooledExpected;
        ++cells;
    }
    degreesOfFreedom = cells - 1;
    return regularizedGammaQ(0.5 * degreesOfFreedom, 0.5 * statistic);
}

