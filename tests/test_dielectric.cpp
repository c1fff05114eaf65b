// The rough dielectric of kernels/shared/materials.h (Walter et al. 2007, sampled through GGX
// visible normals) on the host, through sampleMaterial as every pass calls it: the directions
// it draws against a double-precision density over the whole sphere (reflection and
// refraction together, chi-square), its weights against the energy that density implies
// (white furnace), and the smooth limit against today's glass.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <vector>

#include "chi_square.h"
#include "kernels/shared/materials.h"

namespace {

const double kPi = 3.14159265358979323846;

struct Vector {
    double x, y, z;
};
Vector operator+(Vector a, Vector b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
Vector operator*(Vector a, double s) { return {a.x * s, a.y * s, a.z * s}; }
double dotD(Vector a, Vector b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
Vector unitD(Vector a) { return a * (1 / std::sqrt(dotD(a, a))); }

// Textbook forms in double: the tan form of GGX's D and Smith's Lambda.
double distribution(Vector h, double alpha) {
    if (h.z <= 0) return 0;
    double cos2 = h.z * h.z, tan2 = (1 - cos2) / cos2, a2 = alpha * alpha;
    return 1 / (kPi * a2 * cos2 * cos2 * (1 + tan2 / a2) * (1 + tan2 / a2));
}
double lambda(Vector w, double alpha) {
    double cos2 = w.z * w.z, tan2 = (1 - cos2) / cos2;
    return 0.5 * (-1 + std::sqrt(1 + alpha * alpha * tan2));
}
double fresnel(double cosIncident, double eta) { // eta = n_incident / n_transmitted
    double sin2T = eta * eta * (1 - cosIncident * cosIncident);
    if (sin2T >= 1) return 1;
    double cosT = std::sqrt(1 - sin2T);
    double parallel = (cosIncident - eta * cosT) / (cosIncident + eta * cosT);
    double perpendicular = (eta * cosIncident - cosT) / (eta * cosIncident + cosT);
    return 0.5 * (parallel * parallel + perpendicular * perpendicular);
}

struct Case {
    double alpha, thetaDegrees;
    bool entering; // from outside (n 1 into 1.5), else from inside (1.5 into 1)
};

const double kIor = 1.5;

// The density of sampled wi over the sphere (the normal is +z, wo above it): visible normal
// h with density G1(wo) (wo.h) D(h) / cos_o, then reflection with probability F(wo.h),
// Jacobian 1 / (4 wo.h), or refraction, Jacobian n_t^2 |wi.h| / (n_i wo.h + n_t wi.h)^2.
double referencePdf(Vector wo, Vector wi, const Case& c) {
    double ni = c.entering ? 1 : kIor, nt = c.entering ? kIor : 1;
    auto visible = [&](Vector h) { return dotD(wo, h) > 0 ? distribution(h, c.alpha) * dotD(wo, h) / (wo.z * (1 + lambda(wo, c.alpha))) : 0; };
    if (wi.z > 0) {
        Vector h = unitD(wo + wi);
        return visible(h) * fresnel(dotD(wo, h), ni / nt) / (4 * dotD(wo, h));
    }
    Vector h = unitD(wo * ni + wi * nt) * -1.0;
    if (h.z < 0) h = h * -1.0;
    double woH = dotD(wo, h), wiH = dotD(wi, h);
    if (woH <= 0 || wiH >= 0) return 0;
    double denominator = ni * woH + nt * wiH;
    return visible(h) * (1 - fresnel(woH, ni / nt)) * nt * nt * std::fabs(wiH) / (denominator * denominator);
}

// The weight the sampler should give wi: G2 / G1(wo) = (1 + Lambda_o) / (1 + Lambda_o + Lambda_i).
double referenceWeight(Vector wo, Vector wi, double alpha) {
    double lo = lambda(wo, alpha);
    return (1 + lo) / (1 + lo + lambda(wi, alpha));
}

const int kThetaBins = 20, kPhiBins = 40, kSamples = 400'000;
const double kGaussNodes[4] = {-0.8611363115940526, -0.3399810435848563, 0.3399810435848563, 0.8611363115940526};
const double kGaussWeights[4] = {0.3478548451374538, 0.6521451548625461, 0.6521451548625461, 0.3478548451374538};

struct Measurement {
    std::vector<double> expected; // bins, then one for directions drawn with weight 0 (invalid)
    std::vector<long> observed;
    double total = 0, energy = 0; // integrals of the pdf and of pdf x weight
    double meanWeight = 0, weightError = 0;
    long transmittedMismatches = 0, nonUnit = 0;
};

Measurement measure(const Case& c) {
    Measurement m;
    m.expected.assign(kThetaBins * kPhiBins + 1, 0);
    m.observed.assign(kThetaBins * kPhiBins + 1, 0);
    double thetaO = c.thetaDegrees * kPi / 180;
    Vector wo = {std::sin(thetaO), 0, std::cos(thetaO)};
    // The float wo the sampler sees, in double.
    float3 woF = MAKE_FLOAT3(wo.x, wo.y, wo.z);
    wo = {woF.x, woF.y, woF.z};
    double binTheta = kPi / kThetaBins, binPhi = 2 * kPi / kPhiBins;
    const int sub = 16; // sub-cells per bin side: the density has jumps and narrow peaks
    for (int i = 0; i < kThetaBins; ++i)
        for (int j = 0; j < kPhiBins; ++j) {
            double mass = 0;
            for (int si = 0; si < sub; ++si)
                for (int sj = 0; sj < sub; ++sj) {
                    double t0 = (i + double(si) / sub) * binTheta, t1 = t0 + binTheta / sub;
                    double p0 = (j + double(sj) / sub) * binPhi, p1 = p0 + binPhi / sub;
                    for (int gi = 0; gi < 4; ++gi)
                        for (int gj = 0; gj < 4; ++gj) {
                            double theta = t0 + 0.5 * (1 + kGaussNodes[gi]) * (t1 - t0);
                            double phi = p0 + 0.5 * (1 + kGaussNodes[gj]) * (p1 - p0);
                            double w = kGaussWeights[gi] * kGaussWeights[gj] * 0.25 * (t1 - t0) * (p1 - p0) * std::sin(theta);
                            Vector wi = {std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta)};
                            double pdf = referencePdf(wo, wi, c);
                            mass += w * pdf;
                            m.energy += w * pdf * referenceWeight(wo, wi, c.alpha);
                        }
                }
            m.expected[i * kPhiBins + j] = mass * kSamples;
            m.total += mass;
        }
    m.expected.back() = std::max(0.0, 1 - m.total) * kSamples;

    Material material{};
    material.type = MATERIAL_DIELECTRIC;
    material.color = float4{1, 1, 1, 0};
    material.ior = float(kIor);
    material.roughness = float(c.alpha);
    double sum = 0, squares = 0;
    for (int k = 0; k < kSamples; ++k) {
        PathSampler sampler = randomPathSampler(rngCreate(uint64_t(c.alpha * 1e3) * 7919 + uint64_t(c.thetaDegrees) * 31 + c.entering, k));
        MaterialSample s = sampleMaterial(&material, woF, MAKE_FLOAT3(0, 0, 1), c.entering, XYZ(material.color), &sampler);
        double weight = s.weight.y;
        sum += weight;
        squares += weight * weight;
        if (weight == 0) {
            ++m.observed.back();
            continue;
        }
        Vector wi = {s.direction.x, s.direction.y, s.direction.z};
        if (std::fabs(dotD(wi, wi) - 1) > 1e-5) ++m.nonUnit;
        if (s.transmitted != (wi.z < 0)) ++m.transmittedMismatches;
        double theta = std::acos(std::clamp(wi.z / std::sqrt(dotD(wi, wi)), -1.0, 1.0));
        double phi = std::atan2(wi.y, wi.x);
        if (phi < 0) phi += 2 * kPi;
        int i = std::min(kThetaBins - 1, int(theta / binTheta)), j = std::min(kPhiBins - 1, int(phi / binPhi));
        ++m.observed[i * kPhiBins + j];
    }
    m.meanWeight = sum / kSamples;
    m.weightError = std::sqrt(std::max(0.0, squares / kSamples - m.meanWeight * m.meanWeight) / kSamples);
    return m;
}

const Case kCases[] = {
    {0.1, 0, true}, {0.1, 45, true}, {0.1, 80, true},  {0.3, 0, true},  {0.3, 60, true},
    {0.7, 30, true}, {0.7, 80, true}, {0.1, 20, false}, {0.3, 35, false}, {0.3, 60, false}, {0.7, 45, false},
};

// Each case is measured once, for both tests below.
const Measurement& measurement(size_t index) {
    static std::vector<Measurement> all;
    if (all.empty())
        for (const Case& c : kCases) all.push_back(measure(c));
    return all[index];
}

} // namespace

// Measured p-values 0.14 to 0.87 (400k samples, 801 bins, fixed seeds), printed per case; a wrong Jacobian, Fresnel choice or half vector moves
// whole lobes and gives p < 1e-10.
TEST(Dielectric, RoughSamplingMatchesItsPdfOverTheSphere) {
    for (size_t index = 0; index < std::size(kCases); ++index) {
        const Case& c = kCases[index];
        const Measurement& m = measurement(index);
        int dof;
        double statistic, p = pearsonPValue(m.expected, m.observed, dof, statistic);
        std::printf("alpha %.1f theta_o %2.0f %s: chi2 %.1f, %d dof, p %.3f; pdf mass %.5f, weight 0 drawn %.5f\n", c.alpha,
                    c.thetaDegrees, c.entering ? "outside" : "inside ", statistic, dof, p, m.total,
                    double(m.observed.back()) / kSamples);
        EXPECT_GT(p, 1e-3) << "alpha " << c.alpha << " theta " << c.thetaDegrees << " entering " << c.entering;
        EXPECT_EQ(m.transmittedMismatches, 0);
        EXPECT_EQ(m.nonUnit, 0);
        // The directions that fall on the wrong side of the surface are the only mass lost.
        EXPECT_GT(m.total, 0.75);
        EXPECT_LE(m.total, 1 + 1e-3);
    }
}

// White furnace (clear glass): the mean weight is the albedo of single scattering, the
// integral of pdf x G2 / G1; below 1 by what masking loses, more at grazing and rough
// (measured 0.59 at alpha 0.7 from inside to 0.999 at alpha 0.1, normal incidence).
TEST(Dielectric, RoughWeightsCarryTheEnergyOfTheirDensity) {
    for (size_t index = 0; index < std::size(kCases); ++index) {
        const Case& c = kCases[index];
        const Measurement& m = measurement(index);
        std::printf("alpha %.1f theta_o %2.0f %s: mean weight %.5f +- %.5f, quadrature %.5f\n", c.alpha, c.thetaDegrees,
                    c.entering ? "outside" : "inside ", m.meanWeight, m.weightError, m.energy);
        EXPECT_NEAR(m.meanWeight, m.energy, 4 * m.weightError + 2e-3);
        EXPECT_LE(m.meanWeight, 1.0);
        EXPECT_GT(m.meanWeight, 0.5);
    }
}

// Roughness 1e-4 is smooth glass within float: the reflected share is the Fresnel reflectance
// and every direction is the mirror or Snell direction (measured within 1e-3 rad).
TEST(Dielectric, NearlySmoothIsTheSmoothGlass) {
    Material rough{}, smooth{};
    rough.type = smooth.type = MATERIAL_DIELECTRIC;
    rough.color = smooth.color = float4{1, 1, 1, 0};
    rough.ior = smooth.ior = 1.5f;
    rough.roughness = 1e-4f;
    for (double thetaDegrees : {0.0, 30.0, 60.0, 85.0}) {
        double theta = thetaDegrees * kPi / 180;
        float3 wo = MAKE_FLOAT3(std::sin(theta), 0, std::cos(theta));
        const int n = 100'000;
        long reflected = 0, far = 0;
        for (int k = 0; k < n; ++k) {
            PathSampler a = randomPathSampler(rngCreate(5, k)), b = randomPathSampler(rngCreate(6, k));
            MaterialSample s = sampleMaterial(&rough, wo, MAKE_FLOAT3(0, 0, 1), 1, XYZ(rough.color), &a);
            MaterialSample exact = sampleMaterial(&smooth, wo, MAKE_FLOAT3(0, 0, 1), 1, XYZ(smooth.color), &b);
            float3 target = s.transmitted == exact.transmitted ? exact.direction : exact.otherDirection;
            reflected += !s.transmitted;
            if (std::acos(std::min(1.0f, dot(s.direction, target))) > 2e-3) ++far;
        }
        double expected = fresnel(std::cos(theta), 1 / 1.5);
        double error = std::sqrt(expected * (1 - expected) / n);
        EXPECT_NEAR(double(reflected) / n, expected, 5 * error + 1e-4) << thetaDegrees;
        EXPECT_LT(double(far) / n, 0.01) << thetaDegrees; // GGX's tail: P(tan > t) = a^2 / (a^2 + t^2)
    }
}
