// Smooth meshes: vertex normals from OBJ files (octahedral in a triangle's spare floats,
// kernels/shared/geometry.h), interpolated where rays meet them, with Veach's corrections in
// the photon pass. A finely tessellated sphere with its exact normals must render as the
// analytic sphere does, and flat shading of the same mesh must not.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>

#include "film/metrics.h"
#include "kernels/shared/geometry.h"
#include "opencl_fixture.h"
#include "render/renderer.h"
#include "scene/scene_loader.h"

using namespace ppmcl;
using namespace ppmcl::testing;
using nlohmann::json;

namespace {

// A unit UV sphere of `rings` x 2 rings segments, with its exact (radial) vertex normals.
std::string writeSphereMesh(int rings) {
    std::string path = ::testing::TempDir() + "/smooth-sphere-" + std::to_string(rings) + ".obj";
    std::ofstream out(path);
    int segments = 2 * rings;
    for (int i = 0; i <= rings; ++i)
        for (int j = 0; j < segments; ++j) {
            double theta = M_PI * i / rings, phi = 2 * M_PI * j / segments;
            double x = std::sin(theta) * std::cos(phi), y = std::cos(theta), z = std::sin(theta) * std::sin(phi);
            out << "v " << x << " " << y << " " << z << "\nvn " << x << " " << y << " " << z << "\n";
        }
    auto index = [&](int i, int j) { return i * segments + (j % segments) + 1; };
    for (int i = 0; i < rings; ++i)
        for (int j = 0; j < segments; ++j) {
            int a = index(i, j), b = index(i + 1, j), c = index(i + 1, j + 1), d = index(i, j + 1);
            // Counter-clockwise seen from outside: the winding's normal points out.
            out << "f " << a << "//" << a << " " << d << "//" << d << " " << c << "//" << c << "\n";
            out << "f " << a << "//" << a << " " << c << "//" << c << " " << b << "//" << b << "\n";
        }
    return path;
}

// A ball of `material` (analytic, or the mesh, smooth or flat) on a floor under a point light.
Scene ballScene(const std::string& material, const std::string& ball, bool faceNormals, double floorAlbedo, uint64_t seed = 1) {
    json scene = json::parse(R"({
      "camera": {"eye": [0, 1.6, 4], "look_at": [0, 0.8, 0], "fov_y": 40, "width": 192, "height": 144},
      "materials": {"floor": {"type": "diffuse", "albedo": [0.6, 0.6, 0.6]},
                    "white": {"type": "diffuse", "albedo": [0.8, 0.8, 0.8]},
                    "glass": {"type": "glass", "ior": 1.5}},
      "shapes": [{"type": "quad", "corner": [-5, 0, -5], "edge1": [0, 0, 10], "edge2": [10, 0, 0], "material": "floor"}],
      "lights": [{"type": "point", "position": [1, 4, 2], "intensity": [30, 30, 30]}]})");
    if (ball.empty())
        scene["shapes"].push_back({{"type", "sphere"}, {"center", {0, 1, 0}}, {"radius", 1}, {"material", material}});
    else
        scene["shapes"].push_back({{"type", "mesh"}, {"file", ball}, {"translate", {0, 1, 0}}, {"material", material},
                                   {"face_normals", faceNormals}});
    scene["materials"]["floor"]["albedo"] = {floorAlbedo, floorAlbedo, floorAlbedo};
    scene["render"] = {{"photons", 1000000}, {"eye", "fixed"}, {"initial_radius", 0.03}, {"seed", seed}};
    return parseScene(scene.dump(), "smooth.json");
}

Image render(const Scene& scene) {
    Renderer renderer(scene, scene.render, context());
    renderer.begin();
    while (renderer.step(0) > 0) {
    }
    return renderer.snapshot();
}

} // namespace

// Every unit direction survives the 32-bit encoding within 1e-4 rad (measured 6.4e-5).
TEST(ShadingNormals, OctahedralEncodingKeepsDirections) {
    std::mt19937 rng(3);
    std::normal_distribution<float> gauss;
    double worst = 0;
    for (int i = 0; i < 200000; ++i) {
        float3 n = normalize(MAKE_FLOAT3(gauss(rng), gauss(rng), gauss(rng)));
        if (i < 6) n = MAKE_FLOAT3(i == 0 ? 1 : i == 1 ? -1 : 0, i == 2 ? 1 : i == 3 ? -1 : 0, i == 4 ? 1 : i == 5 ? -1 : 0);
        float3 back = decodeOctahedral(encodeOctahedral(n));
        // |n - back| in double is the angle; acos of a float dot could not see below 5e-4.
        double dx = double(n.x) - back.x, dy = double(n.y) - back.y, dz = double(n.z) - back.z;
        worst = std::max(worst, std::sqrt(dx * dx + dy * dy + dz * dz));
    }
    std::printf("worst angle after encoding: %.2e rad\n", worst);
    EXPECT_LT(worst, 1e-4);
}

// The loader keeps vertex normals (turned by the inverse transpose of a non-uniform scale),
// and face_normals drops them.
TEST(ShadingNormals, LoaderKeepsVertexNormalsUnderTransforms) {
    std::string path = ::testing::TempDir() + "/tilted-normals.obj";
    std::ofstream(path) << "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 1 1 1\nvn 0 0 1\nvn 0 0 1\nf 1//1 2//2 3//3\n";
    json scene = json::parse(R"({
      "camera": {"eye": [0, 0, 3], "look_at": [0, 0, 0], "fov_y": 40},
      "materials": {"white": {"type": "diffuse", "albedo": [0.8, 0.8, 0.8]}},
      "lights": [{"type": "point", "position": [0, 0, 3], "intensity": [1, 1, 1]}]})");
    scene["shapes"] = {{{"type", "mesh"}, {"file", path}, {"material", "white"}, {"scale", {2, 1, 1}}}};
    Scene smooth = parseScene(scene.dump(), "normals.json");
    ASSERT_EQ(smooth.primitives.size(), 1u);
    const Primitive& p = smooth.primitives[0];
    EXPECT_EQ(p.attributes & PRIMITIVE_SMOOTH, PRIMITIVE_SMOOTH);
    // (1, 1, 1) under scale (2, 1, 1): the inverse transpose gives (1/2, 1, 1), normalised.
    float3 n0 = decodeOctahedral(as_uint(p.a.w));
    double length = std::sqrt(0.25 + 1 + 1);
    EXPECT_NEAR(n0.x, 0.5 / length, 1e-4);
    EXPECT_NEAR(n0.y, 1 / length, 1e-4);
    EXPECT_NEAR(n0.z, 1 / length, 1e-4);
    EXPECT_NEAR(decodeOctahedral(as_uint(p.edge1.w)).z, 1.0, 1e-6);
    // At the corner the shading normal is vertex 0's, at the middle of the far edge the mean of 1 and 2's.
    float3 geometric = MAKE_FLOAT3(0, 0, 1);
    float3 atCorner = shadingNormal(&p, MAKE_FLOAT3(0, 0, 0), geometric);
    EXPECT_NEAR(atCorner.x, n0.x, 1e-5);
    float3 onEdge = shadingNormal(&p, MAKE_FLOAT3(1, 0.5, 0), geometric);
    EXPECT_NEAR(onEdge.z, 1.0, 1e-5);
    scene["shapes"][0]["face_normals"] = true;
    EXPECT_EQ(parseScene(scene.dump(), "normals.json").primitives[0].attributes & PRIMITIVE_SMOOTH, 0);
    scene["shapes"][0]["face_normals"] = "yes";
    try {
        parseScene(scene.dump(), "normals.json");
        ADD_FAILURE() << "a text face_normals must be refused";
    } catch (const SceneError& e) {
        EXPECT_NE(std::string(e.what()).find("shapes[0].face_normals: expected true or false"), std::string::npos) << e.what();
    }
}

// A 64 x 128 UV sphere (16k triangles) against the analytic sphere it approximates, fixed eye
// pass. Diffuse on a black floor (direct light alone, exact by shadow rays): with its vertex
// normals the mesh differs only along its polygonal outline; flat, every facet shows.
// Measured relMSE against the sphere: smooth 6e-5, flat 3.8e-4 (at 192 x 144).
TEST(ShadingNormals, SmoothDiffuseMeshShadesAsTheSphere) {
    std::string mesh = writeSphereMesh(64);
    Image sphere = render(ballScene("white", "", false, 0));
    double smooth = compareImages(render(ballScene("white", mesh, false, 0)), sphere).relMse;
    double flat = compareImages(render(ballScene("white", mesh, true, 0)), sphere).relMse;
    std::printf("diffuse: relMSE against the analytic sphere: smooth %.2e, flat %.2e\n", smooth, flat);
    EXPECT_LT(smooth * 3, flat);
    EXPECT_LT(smooth, 2e-4);
}

// Glass on a grey floor: the eye pass refracts through the smooth mesh as through the sphere
// and its caustic, made by photons through Veach's adjoint correction, lands the same. Against
// the sphere's own noise (the sphere at another seed): the smooth mesh within 1.5 times it,
// the flat one far beyond. Measured: noise 9.4e-4, smooth 9.8e-4, flat 2.0e-2.
TEST(ShadingNormals, SmoothGlassMeshRefractsAsTheSphere) {
    std::string mesh = writeSphereMesh(64);
    Image sphere = render(ballScene("glass", "", false, 0.6));
    double noise = compareImages(render(ballScene("glass", "", false, 0.6, 2)), sphere).relMse;
    double smooth = compareImages(render(ballScene("glass", mesh, false, 0.6)), sphere).relMse;
    double flat = compareImages(render(ballScene("glass", mesh, true, 0.6)), sphere).relMse;
    std::printf("glass: relMSE against the analytic sphere: its own noise %.2e, smooth %.2e, flat %.2e\n", noise, smooth, flat);
    EXPECT_LT(smooth, 1.5 * noise);
    EXPECT_GT(flat, 2 * smooth);
}

// A point light inside a smooth glass ball mesh (32 x 64 rings): as with the analytic ball
// (tests/test_stability.cpp, Energy), everything it reflects leaves on the other side, so the
// floor gets what it gets without the ball. Directions sampled about the shading normal that
// would leave on the wrong side of a facet carry nothing: this bounds what that loses.
// Measured: 0.9978 (flat shading of the same mesh: 1.0040).
TEST(ShadingNormals, SmoothGlassMeshAroundTheLightLosesAlmostNothing) {
    std::string written = writeSphereMesh(32);
    json base = json::parse(R"({
      "camera": {"eye": [0, 1.5, 0], "look_at": [0, 0, 0], "up": [0, 0, -1], "fov_y": 60, "width": 16, "height": 16},
      "materials": {"floor": {"type": "diffuse", "albedo": [0.5, 0.5, 0.5]}, "glass": {"type": "glass", "ior": 1.5}},
      "shapes": [{"type": "quad", "corner": [-10, 0, -10], "edge1": [0, 0, 20], "edge2": [20, 0, 0], "material": "floor"}],
      "lights": [{"type": "point", "position": [0, 2, 0], "intensity": [10, 10, 10]}],
      "render": {"photons": 4000000, "initial_radius": 0.2, "alpha": 0.8, "batch": 1000000, "max_depth": 32}})");
    json withBall = base;
    withBall["shapes"].push_back({{"type", "mesh"}, {"file", written}, {"scale", 0.3}, {"translate", {0, 2, 0}}, {"material", "glass"}});
    auto sum = [](const json& scene) {
        Image image = render(parseScene(scene.dump(), "energy.json"));
        double total = 0;
        for (float v : image.rgb) total += v;
        return total;
    };
    double ratio = sum(withBall) / sum(base);
    std::printf("with the smooth ball / without: %.5f\n", ratio);
    EXPECT_NEAR(ratio, 1.0, 0.006);
}
