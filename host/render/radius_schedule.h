// The per-photon rule's radius after k photons, R^2(k), tabulated on the host in long double
// for the kernels (kernels/shared/estimator.h explains the form and the tail beyond it).
#pragma once
#include <vector>

#include "kernels/shared/estimator.h"
#include "scene/scene.h"

namespace ppmcl {

struct RadiusSchedule {
    std::vector<float> radius2; // R^2(k) for k < size
    float a = 0, b = 0;         // Gamma-ratio parameters of the counting rule
    ScheduleTail tail() const { return {unsigned(radius2.size()), a, b, 0}; } // what the kernels take beside the table
};

RadiusSchedule makeRadiusSchedule(double initialRadius, double alpha, CountingRule counting,
                                  unsigned tableSize = 4096);

// The same schedule exactly, in long double, for any k: the reference tests compare against.
long double referenceRadius2(double initialRadius, double alpha, CountingRule counting, unsigned long long k);

} // namespace ppmcl
