// The rough conductor of kernels/shared/microfacet.h on the host: its sampling against its
// pdf (a chi-square test over the sphere of directions, as Mitsuba 3 tests every BSDF), its
// energy (white furnace), reciprocity, and finite values everywhere.
#include <gtest/gtest.h>

#include <algorithm>
#include <complex>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <utility>
#include <vector>

#include "chi_square.h"
#include "kernels/shared/materials.h"
#include "kernels/shared/microfacet.h"

namespace {

const double kPi = 3.14159265358979323846;

// Uniform in [0, 1): 24 random bits, so that 1 itself never comes out.
float uniform(std::mt19937_64& rng) { return float(rng() >> 40) * 0x1p-24f; }

float3 direction(double theta, double phi) {
    return MAKE_FLOAT3(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta));
}

// Textbook (tan) forms in double: D = 1 / (pi a^2 cos^4 (1 + tan^2 / a^2)^2) of the half vector
// of wo and wi (0 if it is below the horizon) and Lambda = (-1 + sqrt(1 + a^2 tan^2)) / 2.
double referenceDistribution(const double wo[3], const double wi[3], double alpha) {
    double h[3] = {wo[0] + wi[0], wo[1] + wi[1], wo[2] + wi[2]};
    double norm = std::sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
    if (norm == 0 || h[2] <= 0) return 0;
    double cosM = h[2] / norm, cos2M = cosM * cosM, tan2M = (1 - cos2M) / cos2M, a2 = alpha * alpha;
    return 1 / (kPi * a2 * cos2M * cos2M * (1 + tan2M / a2) * (1 + tan2M / a2));
}
double referenceLambda(const double w[3], double alpha) {
    double tan2 = (1 - w[2] * w[2]) / (w[2] * w[2]);
    return 0.5 * (-1 + std::sqrt(1 + alpha * alpha * tan2));
}

// The density of the reflected direction over the whole sphere, G1(wo) D / (4 cos_o):
// reflection about a visible normal can land below the horizon, and there this density is
// the mass that sampleConductor returns with weight 0.
double referencePdf(const double wo[3], const double wi[3], double alpha) {
    return referenceDistribution(wo, wi, alpha) / (1 + referenceLambda(wo, alpha)) / (4 * wo[2]);
}

// D G2 / (4 cos_o cos_i), height-correlated G2 = 1 / (1 + Lambda(wo) + Lambda(wi)), above.
double referenceBsdf(const double wo[3], const double wi[3], double alpha) {
    double g2 = 1 / (1 + referenceLambda(wo, alpha) + referenceLambda(wi, alpha));
    return referenceDistribution(wo, wi, alpha) * g2 / (4 * wo[2] * wi[2]);
}

struct Case {
    double alpha, thetaDegrees;
    bool operator<(const Case& o) const { return std::make_pair(alpha, thetaDegrees) < std::make_pair(o.alpha, o.thetaDegrees); }
};
const double kAlphas[] = {0.05, 0.2, 0.5, 1.0};
const double kThetas[] = {0, 30, 60, 85};

// Bins: kThetaBins in theta over [0, pi] (the horizon falls on a bin edge) by kPhiBins in phi;
// each bin integrated by adaptive 4-point Gauss-Legendre.
const int kThetaBins = 40, kPhiBins = 80;
const int kSamples = 1'000'000;
const double kGaussNodes[4] = {-0.8611363115940526, -0.3399810435848563, 0.3399810435848563, 0.8611363115940526};
const double kGaussWeights[4] = {0.3478548451374538, 0.6521451548625461, 0.6521451548625461, 0.3478548451374538};

struct Measurement {
    std::vector<double> expected;    // per bin: kSamples times the reference pdf's integral
    std::vector<long> observed;      // per bin: sampled directions
    double sphereIntegral = 0;       // of the reference pdf
    double hemisphereIntegral = 0;   // of conductorPdf
    double albedo = 0;               // quadrature of conductorBsdf cos_i over the hemisphere
    double meanWeight = 0, weightError = 0; // Monte Carlo albedo and its standard error
    double belowFraction = 0;        // sampled wi at or below the horizon
    double maxPdfMismatch = 0;       // relative, conductorPdf against the reference, above
    double maxBsdfMismatch = 0;      // relative, conductorBsdf against referenceBsdf
};

struct Integrals {
    double reference = 0, pdf = 0, albedo = 0; // of the reference pdf, conductorPdf, conductorBsdf cos_i
};

// 4x4-point Gauss-Legendre over a (theta, phi) cell, with solid angle sin theta dtheta dphi.
Integrals integrateCell(float3 wo, double alpha, double t0, double t1, double p0, double p1, Measurement& m) {
    double woD[3] = {wo.x, wo.y, wo.z}; // the float direction the sampler sees
    Integrals sum;
    for (int gi = 0; gi < 4; ++gi)
        for (int gj = 0; gj < 4; ++gj) {
            double theta = t0 + 0.5 * (1 + kGaussNodes[gi]) * (t1 - t0);
            double phi = p0 + 0.5 * (1 + kGaussNodes[gj]) * (p1 - p0);
            double weight = kGaussWeights[gi] * kGaussWeights[gj] * 0.25 * (t1 - t0) * (p1 - p0) * std::sin(theta);
            double wiD[3] = {std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta)};
            double reference = referencePdf(woD, wiD, alpha);
            sum.reference += weight * reference;
            if (wiD[2] > 0) {
                float3 wi = MAKE_FLOAT3(wiD[0], wiD[1], wiD[2]);
                double pdf = conductorPdf(wo, wi, float(alpha));
                sum.pdf += weight * pdf;
                double bsdf = conductorBsdf(wo, wi, float(alpha));
                sum.albedo += weight * bsdf * wiD[2];
                // Where the values are not vanishingly small (and so carry float's relative precision).
                if (reference > 1e-3) m.maxPdfMismatch = std::max(m.maxPdfMismatch, std::fabs(pdf / reference - 1));
                double expectedBsdf = referenceBsdf(woD, wiD, alpha);
                if (expectedBsdf > 1e-3)
                    m.maxBsdfMismatch = std::max(m.maxBsdfMismatch, std::fabs(bsdf / expectedBsdf - 1));
            }
        }
    return sum;
}

// Split into four until the halves agree with the whole to 1e-9 (of a unit mass: 1e-3
// samples of the 1e6), at most kMaxDepth times.
const int kMaxDepth = 10;
Integrals integrateAdaptive(float3 wo, double alpha, double t0, double t1, double p0, double p1, int depth,
                            Measurement& m, const Integrals* whole = nullptr) {
    Integrals coarse = whole ? *whole : integrateCell(wo, alpha, t0, t1, p0, p1, m);
    double tm = 0.5 * (t0 + t1), pm = 0.5 * (p0 + p1);
    Integrals quarters[4] = {integrateCell(wo, alpha, t0, tm, p0, pm, m), integrateCell(wo, alpha, tm, t1, p0, pm, m),
                             integrateCell(wo, alpha, t0, tm, pm, p1, m), integrateCell(wo, alpha, tm, t1, pm, p1, m)};
    Integrals fine;
    for (const Integrals& q : quarters) {
        fine.reference += q.reference;
        fine.pdf += q.pdf;
        fine.albedo += q.albedo;
    }
    bool converged = std::fabs(fine.reference - coarse.reference) < 1e-9 && std::fabs(fine.albedo - coarse.albedo) < 1e-9;
    if (converged || depth >= kMaxDepth) return fine;
    double bounds[4][4] = {{t0, tm, p0, pm}, {tm, t1, p0, pm}, {t0, tm, pm, p1}, {tm, t1, pm, p1}};
    Integrals refined;
    for (int q = 0; q < 4; ++q) {
        Integrals r = integrateAdaptive(wo, alpha, bounds[q][0], bounds[q][1], bounds[q][2], bounds[q][3], depth + 1, m,
                                        &quarters[q]);
        refined.reference += r.reference;
        refined.pdf += r.pdf;
        refined.albedo += r.albedo;
    }
    return refined;
}

Measurement measureCase(Case c) {
    Measurement m;
    m.expected.assign(kThetaBins * kPhiBins, 0);
    m.observed.assign(kThetaBins * kPhiBins, 0);
    double thetaO = c.thetaDegrees * kPi / 180;
    float3 wo = direction(thetaO, 0);
    float alpha = float(c.alpha);
    double binTheta = kPi / kThetaBins, binPhi = 2 * kPi / kPhiBins;
    // The density jumps to 0 where the half vector reaches the horizon, on the circle
    // cos_i = -cos_o, so a bin that this circle crosses is integrated on either side of it;
    // near grazing wo it also has a thin ridge from -wo to the mirror direction (the wi whose
    // half vector is near the normal), which the adaptive rule resolves.
    double jump = kPi - thetaO;
    for (int i = 0; i < kThetaBins; ++i)
        for (int j = 0; j < kPhiBins; ++j) {
            double lo = i * binTheta, hi = (i + 1) * binTheta;
            std::vector<std::pair<double, double>> pieces = {{lo, hi}};
            if (jump > lo && jump < hi) pieces = {{lo, jump}, {jump, hi}};
            Integrals bin;
            for (auto [pieceLo, pieceHi] : pieces) {
                Integrals piece = integrateAdaptive(wo, c.alpha, pieceLo, pieceHi, j * binPhi, (j + 1) * binPhi, 0, m);
                bin.reference += piece.reference;
                bin.pdf += piece.pdf;
                bin.albedo += piece.albedo;
            }
            m.expected[i * kPhiBins + j] = bin.reference * kSamples;
            m.sphereIntegral += bin.reference;
            m.hemisphereIntegral += bin.pdf;
            m.albedo += bin.albedo;
        }

    std::mt19937_64 rng(uint64_t(c.alpha * 1000) * 131 + uint64_t(c.thetaDegrees));
    double weightSum = 0, weightSquares = 0;
    long below = 0;
    for (int k = 0; k < kSamples; ++k) {
        float u1 = uniform(rng), u2 = uniform(rng), weight;
        float3 wi = sampleConductor(wo, alpha, u1, u2, &weight);
        weightSum += weight;
        weightSquares += double(weight) * weight;
        if (wi.z <= 0) {
            ++below;
            EXPECT_EQ(weight, 0.0f);
        }
        double length = std::sqrt(double(wi.x) * wi.x + double(wi.y) * wi.y + double(wi.z) * wi.z);
        double theta = std::acos(std::clamp(wi.z / length, -1.0, 1.0));
        double phi = std::atan2(double(wi.y), double(wi.x));
        if (phi < 0) phi += 2 * kPi;
        int i = std::min(kThetaBins - 1, int(theta / binTheta)), j = std::min(kPhiBins - 1, int(phi / binPhi));
        ++m.observed[i * kPhiBins + j];
    }
    m.meanWeight = weightSum / kSamples;
    double variance = weightSquares / kSamples - m.meanWeight * m.meanWeight;
    m.weightError = std::sqrt(std::max(0.0, variance) / kSamples);
    m.belowFraction = double(below) / kSamples;
    return m;
}

// Each case is measured once and shared by the tests below.
const Measurement& measurement(Case c) {
    static std::map<Case, Measurement> cache;
    auto it = cache.find(c);
    if (it == cache.end()) it = cache.emplace(c, measureCase(c)).first;
    return it->second;
}

// Pearson's statistic over the measurement's bins (tests/chi_square.h).
double chiSquarePValue(const Measurement& m, int& degreesOfFreedom, double& statistic) {
    return pearsonPValue(m.expected, m.observed, degreesOfFreedom, statistic);
}

} // namespace

TEST(Materials, IncompleteGammaMatchesClosedForms) {
    for (double x : {0.01, 0.5, 1.0, 2.0, 7.5, 30.0, 200.0}) {
        EXPECT_NEAR(regularizedGammaQ(1, x), std::exp(-x), 1e-14 + 1e-12 * std::exp(-x)) << x;
        EXPECT_NEAR(regularizedGammaQ(0.5, x), std::erfc(std::sqrt(x)), 1e-14 + 1e-10 * std::erfc(std::sqrt(x))) << x;
        // Q(2, x) = (1 + x) e^-x: the chi-square with 4 degrees of freedom.
        EXPECT_NEAR(regularizedGammaQ(2, x), (1 + x) * std::exp(-x), 1e-14 + 1e-10 * (1 + x) * std::exp(-x)) << x;
    }
    // Many degrees of freedom: the statistic at its mean has p near one half.
    EXPECT_NEAR(regularizedGammaQ(500, 500), 0.5, 0.02);
}

// Measured p-values (1e6 samples, 3200 bins, fixed seeds): 0.011 to 0.917, printed per case.
TEST(Materials, ConductorSamplingMatchesItsPdf) {
    double lowest = 1, highest = 0;
    for (double alpha : kAlphas)
        for (double theta : kThetas) {
            const Measurement& m = measurement({alpha, theta});
            int dof;
            double statistic, p = chiSquarePValue(m, dof, statistic);
            std::printf("alpha %.2f theta_o %2.0f: chi2 %.1f, %d dof, p %.3f; pdf over the sphere %.6f, "
                        "hemisphere %.6f, sampled below %.6f\n",
                        alpha, theta, statistic, dof, p, m.sphereIntegral, m.hemisphereIntegral, m.belowFraction);
            if (p <= 0.01)
                for (size_t k = 0; k < m.expected.size(); ++k) {
                    double d = m.observed[k] - m.expected[k];
                    if (m.expected[k] >= 5 && d * d / m.expected[k] > 12)
                        std::printf("  bin theta %zu phi %zu: expected %.1f, observed %ld\n", k / kPhiBins, k % kPhiBins,
                                    m.expected[k], m.observed[k]);
                }
            lowest = std::min(lowest, p);
            highest = std::max(highest, p);
            EXPECT_GT(p, 0.01) << "alpha " << alpha << " theta_o " << theta;
            EXPECT_NEAR(m.sphereIntegral, 1.0, 1e-3) << "alpha " << alpha << " theta_o " << theta;
            // conductorPdf is the reference above the horizon; what it lacks there is the
            // mass reflected below, which the sampler returns with weight 0.
            EXPECT_LT(m.maxPdfMismatch, 1e-4) << "alpha " << alpha << " theta_o " << theta;
            double binomialError = std::sqrt(m.belowFraction * (1 - m.belowFraction) / kSamples);
            EXPECT_NEAR(1 - m.hemisphereIntegral, m.belowFraction, 5 * binomialError + 1e-4)
                << "alpha " << alpha << " theta_o " << theta;
        }
    std::printf("p-values in [%.3f, %.3f]\n", lowest, highest);
}

// Single scattering loses energy to the masked paths, more the rougher. Measured albedos
// (quadrature; sampling agrees within 3 standard errors), theta_o 0, 30, 60, 85 degrees:
//   alpha 0.05: 0.9973 0.9968 0.9927 0.9026
//   alpha 0.2:  0.9477 0.9391 0.8952 0.8999
//   alpha 0.5:  0.6878 0.6831 0.6983 0.8720
//   alpha 1:    0.3069 0.3352 0.4507 0.7801
TEST(Materials, ConductorWhiteFurnace) {
    for (double alpha : kAlphas)
        for (double theta : kThetas) {
            const Measurement& m = measurement({alpha, theta});
            std::printf("alpha %.2f theta_o %2.0f: albedo %.6f by quadrature, %.6f +- %.6f by sampling; "
                        "bsdf within %.1e of double, pdf within %.1e\n",
                        alpha, theta, m.albedo, m.meanWeight, m.weightError, m.maxBsdfMismatch, m.maxPdfMismatch);
            EXPECT_LE(m.albedo, 1 + 1e-3) << "alpha " << alpha << " theta_o " << theta;
            EXPECT_LT(m.maxBsdfMismatch, 1e-4) << "alpha " << alpha << " theta_o " << theta;
            // The adaptive quadrature is good to about 1e-6, far inside the sampling error.
            EXPECT_NEAR(m.albedo, m.meanWeight, 5 * m.weightError) << "alpha " << alpha << " theta_o " << theta;
        }
    EXPECT_GE(measurement({0.05, 0}).albedo, 0.99);
    // Closed form at alpha 1, normal incidence: D = 1 / pi, so visible normals are cosine
    // distributed, wi is at 2 theta_m, and G2 / G1 = 2 cos_i / (1 + cos_i); the integral over
    // theta_m < 45 degrees is 1 - ln 2.
    EXPECT_NEAR(measurement({1.0, 0}).albedo, 1 - std::log(2.0), 1e-5);
}

// The smallest alpha is the mirror that roughness 0 loads as: the mirror direction with weight
// 1, but for GGX's long tail, where P(tan theta_m > t) = alpha^2 / (alpha^2 + t^2): 1 % of the
// microfacet normals are more than 1e-3 off the normal, turning wi by over 2e-3 (measured:
// 0.9932 of wi within 2e-3, all weights above 0.999).
TEST(Materials, NearlySmoothConductorIsTheMirror) {
    std::mt19937_64 rng(13);
    const int n = 100000;
    int mirrored = 0, unitWeight = 0;
    for (int k = 0; k < n; ++k) {
        float3 wo = direction(std::acos(0.01 + 0.99 * uniform(rng)), 2 * kPi * uniform(rng));
        float weight;
        float3 wi = sampleConductor(wo, 1e-4f, uniform(rng), uniform(rng), &weight);
        float3 offMirror = wi - MAKE_FLOAT3(-wo.x, -wo.y, wo.z);
        mirrored += length(offMirror) < 2e-3f;
        unitWeight += weight > 0.999f;
    }
    std::printf("alpha 1e-4: %.4f of wi within 2e-3 of the mirror direction, %.4f with weight > 0.999\n",
                double(mirrored) / n, double(unitWeight) / n);
    EXPECT_GT(mirrored, 0.985 * n);
    EXPECT_GT(unitWeight, 0.995 * n);
}

TEST(Materials, ConductorIsReciprocal) {
    std::mt19937_64 rng(11);
    for (int k = 0; k < 100000; ++k) {
        float3 wo = direction(std::acos(uniform(rng)), 2 * kPi * uniform(rng));
        float3 wi = direction(std::acos(uniform(rng)), 2 * kPi * uniform(rng));
        float alpha = 0.001f + uniform(rng);
        float forward = conductorBsdf(wo, wi, alpha), backward = conductorBsdf(wi, wo, alpha);
        ASSERT_NEAR(forward, backward, 1e-5 * std::fabs(forward)) << k;
    }
}

// Random inputs, a third of them grazing (cos 1e-7) and a third at alpha 1e-4: every value is
// finite, sampled directions are unit vectors, and a direction at or below the horizon has
// weight 0.
TEST(Materials, ConductorStaysFiniteEverywhere) {
    std::mt19937_64 rng(12);
    auto randomDirection = [&](int kind) {
        double cosTheta = kind == 0 ? 1e-7 : kind == 1 ? 1 - uniform(rng) : 1e-7 + 1e-3 * uniform(rng);
        return direction(std::acos(cosTheta), 2 * kPi * uniform(rng));
    };
    for (int k = 0; k < 1'000'000; ++k) {
        float3 wo = randomDirection(k % 3), wi = randomDirection((k / 3) % 3);
        float alpha = (k / 9) % 3 == 0 ? 1e-4f : (k / 9) % 3 == 1 ? uniform(rng) : 1.0f;
        float bsdf = conductorBsdf(wo, wi, alpha), pdf = conductorPdf(wo, wi, alpha), weight;
        float3 sampled = sampleConductor(wo, alpha, uniform(rng), uniform(rng), &weight);
        ASSERT_TRUE(std::isfinite(bsdf) && bsdf >= 0) << k << ": " << bsdf;
        ASSERT_TRUE(std::isfinite(pdf) && pdf >= 0) << k << ": " << pdf;
        ASSERT_TRUE(weight >= 0 && weight <= 1) << k << ": " << weight;
        ASSERT_TRUE(std::isfinite(sampled.x) && std::isfinite(sampled.y) && std::isfinite(sampled.z)) << k;
        ASSERT_NEAR(length(sampled), 1.0f, 1e-5f) << k;
        if (sampled.z <= 0) {
            ASSERT_EQ(weight, 0.0f) << k;
        }
        // Shading frames round-trip.
        if (k % 1000 == 0) {
            ShadingFrame frame = shadingFrame(normalize(MAKE_FLOAT3(uniform(rng) - 0.5f, uniform(rng) - 0.5f, uniform(rng) - 0.5f)));
            float3 back = toLocal(frame, toWorld(frame, wo));
            ASSERT_NEAR(back.x, wo.x, 1e-6f);
            ASSERT_NEAR(back.z, wo.z, 1e-6f);
            ASSERT_NEAR(dot(frame.tangent, frame.normal), 0.0f, 1e-6f);
            ASSERT_NEAR(dot(frame.bitangent, frame.normal), 0.0f, 1e-6f);
        }
    }
    // Below the surface: nothing.
    float weight;
    float3 up = MAKE_FLOAT3(0, 0, 1), down = MAKE_FLOAT3(0.6f, 0, -0.8f);
    EXPECT_EQ(conductorBsdf(down, up, 0.3f), 0.0f);
    EXPECT_EQ(conductorPdf(up, down, 0.3f), 0.0f);
    sampleConductor(down, 0.3f, 0.5f, 0.5f, &weight);
    EXPECT_EQ(weight, 0.0f);
}

// The conductor Fresnel term in float (Lagarde's tan-free form) against the textbook complex
// amplitudes in double, r_s = (cos - n cos_t) / (cos + n cos_t), r_p = (n cos - cos_t) /
// (n cos + cos_t) with n = eta + i k and n cos_t = sqrt(n^2 - sin^2), at the four named
// metals' indices and every angle to grazing. Measured: within 8e-6 (float's rounding).
TEST(Materials, ConductorFresnelMatchesTheComplexAmplitudes) {
    const double indices[][2] = {{0.143, 3.983}, {0.155, 4.828}, {1.102, 2.142}, {1.657, 9.224}, {0.2, 0.0}, {1.5, 0.0}};
    double worst = 0;
    for (const auto& index : indices)
        for (int a = 0; a <= 900; ++a) {
            double cosine = std::cos(a * 0.1 * kPi / 180);
            if (a == 900) cosine = 0;
            std::complex<double> n(index[0], index[1]);
            std::complex<double> nCosT = std::sqrt(n * n - (1 - cosine * cosine));
            std::complex<double> rs = (cosine - nCosT) / (cosine + nCosT);
            std::complex<double> rp = (n * n * cosine - nCosT) / (n * n * cosine + nCosT);
            double expected = 0.5 * (std::norm(rs) + std::norm(rp));
            double value = fresnelConductorChannel(float(cosine), float(index[0]), float(index[1]));
            EXPECT_TRUE(std::isfinite(value));
            worst = std::max(worst, std::fabs(value - expected));
            EXPECT_NEAR(value, expected, 2e-5) << "eta " << index[0] << " k " << index[1] << " cos " << cosine;
        }
    std::printf("worst absolute error %.2e\n", worst);
    // Normal incidence: ((eta - 1)^2 + k^2) / ((eta + 1)^2 + k^2); grazing: 1.
    EXPECT_NEAR(fresnelConductorChannel(1, 0.143f, 3.983f), (0.857 * 0.857 + 3.983 * 3.983) / (1.143 * 1.143 + 3.983 * 3.983), 1e-6);
    EXPECT_NEAR(fresnelConductorChannel(0, 0.143f, 3.983f), 1.0, 1e-6);
}

// A named metal's reflectance is its colour times the Fresnel term of its index; without one,
// the colour alone at every angle (what roughness 0 "mirror" and constant conductors keep).
TEST(Materials, ConductorReflectanceUsesTheMetalsIndex) {
    Material gold{};
    gold.type = MATERIAL_CONDUCTOR;
    gold.color = float4{0.9f, 0.8f, 0.7f, 0};
    gold.eta = float4{0.143119f, 0.374957f, 1.44248f, 1};
    gold.k = float4{3.98316f, 2.38572f, 1.60322f, 0};
    for (double cosine : {1.0, 0.7, 0.3, 0.05}) {
        float3 r = conductorReflectance(&gold, float(cosine));
        EXPECT_NEAR(r.x, 0.9 * fresnelConductorChannel(float(cosine), gold.eta.x, gold.k.x), 1e-6) << cosine;
        EXPECT_NEAR(r.z, 0.7 * fresnelConductorChannel(float(cosine), gold.eta.z, gold.k.z), 1e-6) << cosine;
    }
    // Gold at normal incidence: ((n - 1)^2 + k^2) / ((n + 1)^2 + k^2) per channel, red above blue.
    float3 normal = conductorReflectance(&gold, 1.0f);
    EXPECT_NEAR(normal.x / 0.9, (0.856881 * 0.856881 + 3.98316 * 3.98316) / (1.143119 * 1.143119 + 3.98316 * 3.98316), 1e-5);
    EXPECT_GT(normal.x / 0.9, normal.z / 0.7 + 0.3);
    Material plain = gold;
    plain.eta.w = 0;
    for (double cosine : {1.0, 0.3, 0.01}) {
        float3 r = conductorReflectance(&plain, float(cosine));
        EXPECT_EQ(r.x, 0.9f);
        EXPECT_EQ(r.y, 0.8f);
    }
}
