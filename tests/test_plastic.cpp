// Plastic, a diffuse base under a smooth dielectric coat: the loader, its sampling against its
// own BSDF (energy, reciprocity, the photon and eye passes' weights agreeing), and renders of a
// plastic floor against closed forms: under a point light (the base, seen through the coat)
// and under a constant sky over a black base (the coat's mirror image alone).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <random>
#include <string>

#include "chi_square.h"
#include "kernels/shared/materials.h"
#include "opencl_fixture.h"
#include "render_to_end.h"
#include "render/renderer.h"
#include "scene/scene_loader.h"

using namespace ppmcl;
using namespace ppmcl::testing;
using nlohmann::json;

namespace {

// Unpolarised Fresnel reflectance of a dielectric, in double, from outside (eta = inside over outside).
double fresnel(double cosine, double eta) {
    double sin2 = (1 - cosine * cosine) / (eta * eta);
    if (sin2 >= 1) return 1;
    double cosT = std::sqrt(1 - sin2);
    double rs = (cosine - eta * cosT) / (cosine + eta * cosT), rp = (eta * cosine - cosT) / (eta * cosine + cosT);
    return 0.5 * (rs * rs + rp * rp);
}

// A floor quad of `material`, seen from above at an angle, under `light`.
json floorScene(const json& material, const json& light, const std::string& eye, const std::string& direct) {
    json scene = {
        {"camera", {{"eye", {0, 1.2, 1.6}}, {"look_at", {0, 0, 0}}, {"fov_y", 30}, {"width", 32}, {"height", 32}}},
        {"materials", {{"floor", material}}},
        {"shapes", json::array({{{"type", "quad"}, {"corner", {-4, 0, -4}}, {"edge1", {0, 0, 8}}, {"edge2", {8, 0, 0}},
                                 {"material", "floor"}}})},
        {"lights", json::array({light})},
        {"render", {{"photons", 4000000}, {"batch", 200000}, {"initial_radius", 0.03}, {"eye", eye}, {"direct", direct}, {"seed", 3}}}};
    return scene;
}

json plastic(double albedo, double ior) {
    return {{"type", "plastic"}, {"albedo", {albedo, albedo, albedo}}, {"ior", ior}};
}

Material loadPlastic(double albedo, double ior) {
    json scene = floorScene(plastic(albedo, ior), {{"type", "point"}, {"position", {0, 2, 0}}, {"intensity", {1, 1, 1}}},
                            "fixed", "rays");
    return parseScene(scene.dump(), "plastic.json").materials[0];
}

// The floor point a pixel centre's ray meets, in double, and the unit vector from it to the eye.
bool floorPoint(const Scene& scene, int x, int y, double point[3], double toEye[3]) {
    Camera camera = makeCamera(scene.camera);
    double d[3];
    pixelCentreDirection(camera, scene.camera.width, scene.camera.height, x, y, d);
    double eye[3] = {camera.eye.x, camera.eye.y, camera.eye.z};
    if (d[1] >= 0) return false;
    double t = -eye[1] / d[1], length = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    for (int k = 0; k < 3; ++k) {
        point[k] = eye[k] + t * d[k];
        toEye[k] = -d[k] / length;
    }
    return true;
}

float3 vector3(double x, double y, double z) { return MAKE_FLOAT3(float(x), float(y), float(z)); }

} // namespace

TEST(Plastic, LoaderReadsItsFieldsAndMitsubasDefaults) {
    json scene = floorScene({{"type", "plastic"}, {"albedo", {0.5, 0.25, 0.1}}, {"specular_reflectance", {0.9, 0.8, 0.7}}},
                            {{"type", "point"}, {"position", {0, 2, 0}}, {"intensity", {1, 1, 1}}}, "fixed", "rays");
    Material m = parseScene(scene.dump(), "plastic.json").materials[0];
    EXPECT_EQ(m.type, MATERIAL_PLASTIC);
    EXPECT_FLOAT_EQ(m.color.y, 0.25f);
    EXPECT_FLOAT_EQ(m.coat.z, 0.7f);
    EXPECT_NEAR(m.ior, 1.49 / 1.000277, 1e-6); // polypropylene in air
    // 1 / (eta^2 (1 - Fdr)) with Fdr integrated in double here.
    double sum = 0;
    const int steps = 200000;
    for (int i = 0; i < steps; ++i) {
        double mu = (i + 0.5) / steps;
        sum += 2 * mu * fresnel(mu, 1 / double(m.ior)); // from inside: the relative index inverts
    }
    EXPECT_NEAR(m.coat.w, 1 / (double(m.ior) * m.ior * (1 - sum / steps)), 2e-5);

    scene["materials"]["floor"]["roughness"] = 0.1;
    try {
        parseScene(scene.dump(), "plastic.json");
        ADD_FAILURE() << "a rough plastic loaded";
    } catch (const SceneError& e) {
        EXPECT_NE(std::string(e.what()).find("plastic.json: materials.floor.roughness: unknown field"), std::string::npos)
            << e.what();
    }
    scene["materials"]["floor"].erase("roughness");
    scene["materials"]["floor"]["ior"] = 0;
    EXPECT_THROW(parseScene(scene.dump(), "plastic.json"), SceneError);
}

// Over a white base and a white coat nothing is absorbed: every direction's mean weight is 1.
// A grey base keeps F_o of the coat and (1 - F_o) albedo of the base, exactly.
TEST(Plastic, SamplingConservesEnergyAndKeepsTheBasesShare) {
    for (double albedo : {1.0, 0.5}) {
        Material m = loadPlastic(albedo, 1.5);
        std::mt19937_64 random(7);
        std::uniform_real_distribution<float> uniform(0.0f, 1.0f);
        for (double cosine : {1.0, 0.7, 0.3, 0.05}) {
            float3 wo = vector3(std::sqrt(1 - cosine * cosine), cosine, 0), normal = vector3(0, 1, 0);
            const int n = 400000;
            double sum = 0, sum2 = 0;
            for (int i = 0; i < n; ++i) {
                PathSampler sampler = randomPathSampler(rngCreate(11, uint64_t(i)));
                MaterialSample s = sampleMaterial(&m, wo, normal, 1, XYZ(m.color), &sampler);
                ASSERT_GE(s.direction.y, 0.0f);
                sum += s.weight.x;
                sum2 += double(s.weight.x) * s.weight.x;
            }
            double mean = sum / n, sigma = std::sqrt((sum2 / n - mean * mean) / n);
            double coat = fresnel(cosine, 1.5), expected = coat + (1 - coat) * albedo;
            EXPECT_NEAR(mean, expected, 4 * sigma + 2e-4) << "albedo " << albedo << ", cos " << cosine;
        }
    }
}

// The directions sampleMaterial draws against plastic's own density: the coat's mirror
// direction with probability F(cos_o), else cosine-distributed, by Pearson's chi-square over
// 20 x 40 bins of the hemisphere plus the mirror direction's own bin (tests/chi_square.h).
TEST(Plastic, SamplingMatchesItsDensity) {
    Material m = loadPlastic(0.6, 1.5);
    const int thetaBins = 20, phiBins = 40, n = 400000;
    for (double cosine : {0.9, 0.4, 0.1}) {
        float3 wo = vector3(std::sqrt(1 - cosine * cosine), cosine, 0), normal = vector3(0, 1, 0);
        double coat = fresnel(cosine, 1.5);
        std::vector<double> expected(thetaBins * phiBins + 1);
        std::vector<long> observed(expected.size(), 0);
        for (int i = 0; i < thetaBins; ++i)
            for (int j = 0; j < phiBins; ++j) {
                double a = M_PI / 2 * i / thetaBins, b = M_PI / 2 * (i + 1) / thetaBins;
                expected[size_t(i * phiBins + j)] = n * (1 - coat) * (2 * M_PI / phiBins) / M_PI *
                                                    (std::sin(b) * std::sin(b) - std::sin(a) * std::sin(a)) / 2;
            }
        expected.back() = n * coat;
        for (int k = 0; k < n; ++k) {
            PathSampler sampler = randomPathSampler(rngCreate(29, uint64_t(k)));
            MaterialSample s = sampleMaterial(&m, wo, normal, 1, XYZ(m.color), &sampler);
            bool mirrored = std::fabs(s.direction.y - cosine) < 1e-6 && std::fabs(s.direction.x + wo.x) < 1e-6;
            if (mirrored) {
                ++observed.back();
                continue;
            }
            double theta = std::acos(std::min(1.0, double(s.direction.y)));
            double phi = std::atan2(double(s.direction.z), double(s.direction.x));
            if (phi < 0) phi += 2 * M_PI;
            int i = std::min(thetaBins - 1, int(theta / (M_PI / 2) * thetaBins)), j = std::min(phiBins - 1, int(phi / (2 * M_PI) * phiBins));
            ++observed[size_t(i * phiBins + j)];
        }
        int dof;
        double statistic, p = pearsonPValue(expected, observed, dof, statistic);
        std::printf("plastic, cos_o %.1f: chi2 %.1f, %d dof, p %.3f; mirrored %.4f (F %.4f)\n", cosine, statistic, dof, p,
                    double(observed.back()) / n, coat);
        EXPECT_GT(p, 0.01) << "cos_o " << cosine;
    }
}

// The photon pass scatters by sampleMaterial; the eye pass weighs what a HitPoint receives by
// hitPointWeight x materialResponse, having taken 1 - F_o (hitPointCoatReflectance). Both must
// be the same BSDF f = albedo coat.w (1 - F_i)(1 - F_o) / pi, and it must be reciprocal.
TEST(Plastic, PhotonAndEyeWeightsAreOneReciprocalBsdf) {
    Material m = loadPlastic(0.6, 1.4);
    float3 normal = vector3(0, 1, 0);
    auto eyeBsdf = [&](float3 wo, float3 wi) {
        float3 weight = hitPointWeight(&m, XYZ(m.color)) * materialResponse(&m, normal, wo, wi);
        return double(weight.x) * (1 - hitPointCoatReflectance(&m, wo, normal));
    };
    std::mt19937_64 random(5);
    std::uniform_real_distribution<double> uniform(0, 1);
    for (int i = 0; i < 200; ++i) {
        // A diffuse-branch sample of the photon pass: weight = f cos_i / ((1 - F_o) cos_i / pi).
        double cosine = 0.02 + 0.98 * uniform(random), phi = 2 * M_PI * uniform(random);
        float3 wo = vector3(std::sqrt(1 - cosine * cosine) * std::cos(phi), cosine, std::sqrt(1 - cosine * cosine) * std::sin(phi));
        PathSampler sampler = randomPathSampler(rngCreate(3, uint64_t(i)));
        MaterialSample s = sampleMaterial(&m, wo, normal, 1, XYZ(m.color), &sampler);
        if (std::fabs(s.direction.y - cosine) < 1e-6 && s.weight.x == m.coat.x) continue; // the coat's mirror branch
        double photonBsdf = s.weight.x * (1 - fresnel(cosine, 1.4)) / M_PI;
        EXPECT_NEAR(photonBsdf, eyeBsdf(wo, s.direction), 1e-5 * photonBsdf + 1e-7);
        EXPECT_NEAR(eyeBsdf(wo, s.direction), eyeBsdf(s.direction, wo), 1e-6);
        double cosI = s.direction.y;
        double exact = 0.6 * m.coat.w * (1 - fresnel(cosI, 1.4)) * (1 - fresnel(cosine, 1.4)) / M_PI;
        EXPECT_NEAR(eyeBsdf(wo, s.direction), exact, 1e-5 * exact);
    }
    // Light from below the surface never reaches the base.
    EXPECT_EQ(materialResponse(&m, normal, vector3(0, 1, 0), vector3(0, -1, 0)).x, 0.0f);
}

// A plastic floor under a point light: radiance albedo coat.w (1 - F_i)(1 - F_o) / pi I cos_i
// / d^2 at every pixel (the coat mirrors no point light), with either eye pass, from shadow
// rays and from photons.
class PlasticFloor : public ::testing::TestWithParam<std::pair<const char*, const char*>> {};

TEST_P(PlasticFloor, UnderAPointLightMatchesTheClosedForm) {
    auto [eye, direct] = GetParam();
    const double light[3] = {0.3, 1.5, -0.2}, intensity = 4, ior = 1.5;
    json file = floorScene(plastic(0.7, ior), {{"type", "point"}, {"position", {light[0], light[1], light[2]}},
                                               {"intensity", {intensity, intensity, intensity}}},
                           eye, direct);
    Scene scene = parseScene(file.dump(), "plastic.json");
    double coatW = scene.materials[0].coat.w;
    Image image = renderToEnd(scene);
    double sum = 0, expectedSum = 0, worst = 0;
    for (int by = 0; by < 8; ++by)
        for (int bx = 0; bx < 8; ++bx) {
            double block = 0, expected = 0;
            for (int y = by * 4; y < by * 4 + 4; ++y)
                for (int x = bx * 4; x < bx * 4 + 4; ++x) {
                    double p[3], toEye[3];
                    ASSERT_TRUE(floorPoint(scene, x, y, p, toEye));
                    double d[3] = {light[0] - p[0], light[1] - p[1], light[2] - p[2]};
                    double d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2], cosI = d[1] / std::sqrt(d2);
                    expected += 0.7 * coatW * (1 - fresnel(cosI, ior)) * (1 - fresnel(toEye[1], ior)) / M_PI * intensity *
                                cosI / d2;
                    block += image.pixel(x, y)[1];
                }
            worst = std::max(worst, std::fabs(block / expected - 1));
            sum += block;
            expectedSum += expected;
        }
    std::printf("%s eye, direct %s: mean %.4f of the closed form, worst 4x4 block %.4f\n", eye, direct, sum / expectedSum,
                worst);
    EXPECT_NEAR(sum / expectedSum, 1, 0.01);
    // Photon noise per block is a few percent at 4M photons (the far blocks get few); shadow
    // rays leave the pixel jitter of the stochastic pass alone.
    EXPECT_LT(worst, std::string(direct) == "photons" ? 0.12 : 0.05);
}

INSTANTIATE_TEST_SUITE_P(EyeAndDirectModes, PlasticFloor,
                         ::testing::Values(std::make_pair("fixed", "rays"), std::make_pair("stochastic", "rays"),
                                           std::make_pair("stochastic", "photons")),
                         [](const auto& info) { return std::string(info.param.first) + "_eye_" + info.param.second; });

// A black base under a constant sky: the floor shows the coat's mirror image of the sky alone,
// F(cos_o) L, which only the eye pass's coat branch can give (fixed: weighted; stochastic:
// chosen with its probability, the other branch's first segment looked along).
TEST(Plastic, CoatMirrorsTheSkyWithItsFresnelWeight) {
    const double radiance = 2, ior = 1.5;
    for (const char* eye : {"fixed", "stochastic"}) {
        json file = floorScene(plastic(0, ior), {{"type", "environment"}, {"radiance", {radiance, radiance, radiance}}}, eye,
                               "rays");
        file["render"]["photons"] = 65536;
        file["render"]["batch"] = 1024;
        Scene scene = parseScene(file.dump(), "plastic.json");
        Image image = renderToEnd(scene);
        double worst = 0;
        for (int y = 0; y < 32; y += 3)
            for (int x = 0; x < 32; x += 3) {
                double p[3], toEye[3];
                ASSERT_TRUE(floorPoint(scene, x, y, p, toEye));
                double expected = fresnel(toEye[1], ior) * radiance;
                // The stochastic pass jitters within the pixel, so it is held to the pixel's spread of angles.
                worst = std::max(worst, std::fabs(image.pixel(x, y)[0] / expected - 1));
            }
        std::printf("%s eye: worst pixel %.4f off F(cos) L\n", eye, worst);
        EXPECT_LT(worst, std::string(eye) == "fixed" ? 1e-4 : 0.02) << eye;
    }
}
