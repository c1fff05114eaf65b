// Every malformed or unphysical scene is refused with a message naming the file and field.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>

#include "scene/scene_loader.h"

using namespace ppmcl;
using nlohmann::json;

namespace {

json validScene() {
    return json::parse(R"({
      "camera": {"eye": [0,2.2,6.5], "look_at": [0,0.8,0], "up": [0,1,0], "fov_y": 40, "width": 64, "height": 48},
      "materials": {"floor": {"type": "diffuse", "albedo": [0.75,0.75,0.75]},
                    "green": {"type": "glass", "ior": 1.5, "tint": [0.55,0.9,0.55]},
                    "chrome": {"type": "mirror", "reflectance": [0.95,0.95,0.95]},
                    "brushed": {"type": "conductor", "reflectance": [0.9,0.6,0.3], "roughness": 0.3}},
      "shapes": [{"type": "sphere", "center": [0,1,0], "radius": 1, "material": "green"},
                 {"type": "quad", "corner": [-8,0,-8], "edge1": [0,0,16], "edge2": [16,0,0], "material": "floor"}],
      "lights": [{"type": "point", "position": [4,6,3], "intensity": [100,100,100]},
                 {"type": "sphere", "center": [4,6,3], "radius": 0.25, "power": [1256.6,1256.6,1256.6]}],
      "render": {"photons": 1000, "alpha": 0.5, "initial_radius": 0.5, "max_depth": 10, "batch": 100, "seed": 1}
    })");
}

// The loader's message for `scene`, or "" if it loads.
std::string errorOf(const std::string& text) {
    try {
        parseScene(text, "test.json");
    } catch (const SceneError& e) {
        return e.what();
    }
    return "";
}
std::string errorOfJson(const json& scene) { return errorOf(scene.dump()); }

struct BadCase {
    const char* name;
    std::function<void(json&)> edit;
    const char* field; // must appear in the message
};

} // namespace

TEST(SceneLoader, ValidSceneLoads) {
    Scene scene = parseScene(validScene().dump(), "test.json");
    EXPECT_EQ(scene.primitives.size(), 2u);
    EXPECT_EQ(scene.lights.size(), 2u);
    EXPECT_FLOAT_EQ(scene.lights[0].power.x, float(4 * M_PI * 100));
    EXPECT_FLOAT_EQ(scene.lights[1].selectCdf, 1.0f);
    EXPECT_NEAR(scene.lights[0].selectProbability, 0.5, 1e-4); // 4 pi 100 W against 1256.6 W
    EXPECT_EQ(scene.render.photons, 1000u);
}

// Every JSON scene of scenes/ loads and holds something lit: a scene added there is checked
// without being named here.
TEST(SceneLoader, EverySceneOfTheRepositoryLoads) {
    size_t scenes = 0;
    for (const std::filesystem::directory_entry& entry : std::filesystem::directory_iterator(std::string(PPMCL_SOURCE_DIR) + "/scenes")) {
        if (entry.path().extension() != ".json") continue;
        SCOPED_TRACE(entry.path().string());
        Scene scene = loadScene(entry.path().string());
        EXPECT_GT(scene.primitives.size(), 0u);
        EXPECT_GT(scene.lights.size(), 0u);
        ++scenes;
    }
    EXPECT_GE(scenes, 14u);
}

TEST(SceneLoader, ProjectScenesLoad) {
    for (const char* name : {"sphere", "double-sphere", "intersection-sphere", "glasses", "sphere-clear"}) {
        Scene scene = loadScene(std::string(PPMCL_SOURCE_DIR) + "/scenes/" + name + ".json");
        EXPECT_EQ(scene.camera.width, 640) << name;
        EXPECT_EQ(scene.render.photons, 10'000'000u) << name;
        // No radius in scene units: auto, from each pixel's footprint (the thesis' 0.5 is --radius 0.5).
        EXPECT_EQ(scene.render.initialRadius, 0.0) << name;
        EXPECT_EQ(scene.render.eye, EyeMode::Stochastic) << name;
    }
    // room is the benchmark where the emission skips cannot apply: no specular surface, and
    // the light inside the geometry's box.
    Scene room = loadScene(std::string(PPMCL_SOURCE_DIR) + "/scenes/room.json");
    EXPECT_FALSE(room.hasMaterial(MATERIAL_MIRROR) || room.hasMaterial(MATERIAL_DIELECTRIC));
    Bounds geometry;
    for (const Primitive& p : room.primitives) geometry.grow(primitiveBounds(p));
    for (int k = 0; k < 3; ++k) {
        EXPECT_GT((&room.lights[0].position.x)[k], geometry.lo[k]);
        EXPECT_LT((&room.lights[0].position.x)[k], geometry.hi[k]);
    }
}

TEST(SceneLoader, EveryBadInputNamesItsField) {
    std::vector<BadCase> cases = {
        {"caustic boost below 1", [](json& s) { s["render"]["caustic_boost"] = 0.5; }, "render.caustic_boost"},
        {"no lights", [](json& s) { s["lights"] = json::array(); }, "lights"},
        {"light without power", [](json& s) { s["lights"] = json::parse(R"([{"type":"point","position":[0,1,0],"intensity":[0,0,0]}])"); }, "lights"},
        {"negative intensity", [](json& s) { s["lights"][0]["intensity"] = {-1, 1, 1}; }, "lights[0].intensity"},
        {"negative power", [](json& s) { s["lights"][1]["power"] = {1, -1, 1}; }, "lights[1].power"},
        {"light type", [](json& s) { s["lights"][0]["type"] = "laser"; }, "lights[0].type"},
        {"sphere light radius 0", [](json& s) { s["lights"][1]["radius"] = 0; }, "lights[1].radius"},
        {"shape type", [](json& s) { s["shapes"][0]["type"] = "torus"; }, "shapes[0].type"},
        {"material type", [](json& s) { s["materials"]["floor"]["type"] = "velvet"; }, "materials.floor.type"},
        {"roughness above 1", [](json& s) { s["materials"]["brushed"]["roughness"] = 1.5; }, "materials.brushed.roughness"},
        {"negative roughness", [](json& s) { s["materials"]["brushed"]["roughness"] = -0.1; }, "materials.brushed.roughness"},
        {"text roughness", [](json& s) { s["materials"]["brushed"]["roughness"] = "rough"; }, "materials.brushed.roughness"},
        {"conductor reflectance above 1", [](json& s) { s["materials"]["brushed"]["reflectance"] = {1, 1.1, 1}; }, "materials.brushed.reflectance"},
        {"conductor ior", [](json& s) { s["materials"]["brushed"]["ior"] = 1.5; }, "materials.brushed.ior"},
        {"undefined material", [](json& s) { s["shapes"][1]["material"] = "marble"; }, "shapes[1].material"},
        {"negative radius", [](json& s) { s["shapes"][0]["radius"] = -1; }, "shapes[0].radius"},
        {"text radius", [](json& s) { s["shapes"][0]["radius"] = "big"; }, "shapes[0].radius"},
        {"two-component vector", [](json& s) { s["shapes"][0]["center"] = {0, 1}; }, "shapes[0].center"},
        {"vector of text", [](json& s) { s["shapes"][0]["center"] = {0, "a", 1}; }, "shapes[0].center"},
        {"alpha 0", [](json& s) { s["render"]["alpha"] = 0; }, "render.alpha"},
        {"alpha 1", [](json& s) { s["render"]["alpha"] = 1; }, "render.alpha"},
        {"R0 0", [](json& s) { s["render"]["initial_radius"] = 0; }, "render.initial_radius"},
        {"negative photons", [](json& s) { s["render"]["photons"] = -5; }, "render.photons"},
        {"fractional photons", [](json& s) { s["render"]["photons"] = 2.5; }, "render.photons"},
        {"max depth 0", [](json& s) { s["render"]["max_depth"] = 0; }, "render.max_depth"},
        {"albedo above 1", [](json& s) { s["materials"]["floor"]["albedo"] = {1.2, 0.5, 0.5}; }, "materials.floor.albedo"},
        {"negative albedo", [](json& s) { s["materials"]["floor"]["albedo"] = {-0.1, 0.5, 0.5}; }, "materials.floor.albedo"},
        {"IOR 0", [](json& s) { s["materials"]["green"]["ior"] = 0; }, "materials.green.ior"},
        {"negative IOR", [](json& s) { s["materials"]["green"]["ior"] = -1.5; }, "materials.green.ior"},
        {"tint above 1", [](json& s) { s["materials"]["green"]["tint"] = {2, 1, 1}; }, "materials.green.tint"},
        {"eye at target", [](json& s) { s["camera"]["look_at"] = s["camera"]["eye"]; }, "camera.look_at"},
        {"up parallel to view", [](json& s) { s["camera"]["eye"] = {0, 5, 0}; s["camera"]["look_at"] = {0, 0, 0}; }, "camera.up"},
        {"zero up", [](json& s) { s["camera"]["up"] = {0, 0, 0}; }, "camera.up"},
        {"fov 0", [](json& s) { s["camera"]["fov_y"] = 0; }, "camera.fov_y"},
        {"fov 180", [](json& s) { s["camera"]["fov_y"] = 180; }, "camera.fov_y"},
        {"width 0", [](json& s) { s["camera"]["width"] = 0; }, "camera.width"},
        {"absurd resolution", [](json& s) { s["camera"]["width"] = 1000000; }, "camera.width"},
        {"too many pixels", [](json& s) { s["camera"]["width"] = 16000; s["camera"]["height"] = 16000; }, "camera.width"},
        {"degenerate quad", [](json& s) { s["shapes"][1]["edge2"] = {0, 0, 8}; }, "shapes[1].edge2"},
        {"zero edge quad", [](json& s) { s["shapes"][1]["edge1"] = {0, 0, 0}; }, "shapes[1].edge1"},
        {"missing mesh file", [](json& s) { s["shapes"].push_back({{"type", "mesh"}, {"file", "nowhere.obj"}, {"material", "floor"}}); }, "shapes[2].file"},
        {"mesh without file", [](json& s) { s["shapes"].push_back({{"type", "mesh"}, {"material", "floor"}}); }, "shapes[2].file"},
        {"missing camera", [](json& s) { s.erase("camera"); }, "camera"},
        {"missing shapes", [](json& s) { s.erase("shapes"); }, "shapes"},
        {"empty shapes", [](json& s) { s["shapes"] = json::array(); }, "shapes"},
        {"unknown field", [](json& s) { s["shapes"][0]["radus"] = 1; }, "shapes[0].radus"},
        {"unknown top-level field", [](json& s) { s["lightz"] = 1; }, "lightz"},
        {"update rule", [](json& s) { s["render"]["update"] = "sometimes"; }, "render.update"},
        {"batch 0", [](json& s) { s["render"]["batch"] = 0; }, "render.batch"},
    };
    for (const BadCase& c : cases) {
        json scene = validScene();
        c.edit(scene);
        std::string message = errorOfJson(scene);
        EXPECT_NE(message, "") << c.name << ": accepted";
        EXPECT_NE(message.find("test.json"), std::string::npos) << c.name << ": " << message;
        EXPECT_NE(message.find(c.field), std::string::npos) << c.name << ": " << message;
        EXPECT_NE(message.find("expected"), std::string::npos) << c.name << ": " << message;
    }
}

// The camera's pixel filter and thin lens: defaults, each value parsed, each bad value refused
// with a message naming camera.<field> and what it expects.
TEST(SceneLoader, CameraFilterAndLens) {
    CameraSpec defaults = parseScene(validScene().dump(), "test.json").camera;
    EXPECT_EQ(defaults.filter, FILTER_BOX);
    EXPECT_EQ(defaults.apertureRadius, 0.0f);
    EXPECT_FLOAT_EQ(defaults.focusDistance, float(std::sqrt(1.4 * 1.4 + 6.5 * 6.5))); // |look_at - eye|
    const std::pair<const char*, int> filters[] = {{"box", FILTER_BOX}, {"tent", FILTER_TENT}, {"gaussian", FILTER_GAUSSIAN}};
    for (auto [name, filter] : filters) {
        json scene = validScene();
        scene["camera"]["filter"] = name;
        scene["camera"]["aperture_radius"] = 0.125;
        scene["camera"]["focus_distance"] = 3.5;
        CameraSpec camera = parseScene(scene.dump(), "test.json").camera;
        EXPECT_EQ(camera.filter, filter) << name;
        EXPECT_EQ(camera.apertureRadius, 0.125f);
        EXPECT_EQ(camera.focusDistance, 3.5f);
        Camera device = makeCamera(camera);
        EXPECT_EQ(device.filter, filter);
        EXPECT_EQ(device.apertureRadius, 0.125f);
        EXPECT_EQ(device.focusDistance, 3.5f);
    }
    struct LensCase {
        const char* name;
        std::function<void(json&)> edit;
        const char* field;
        const char* expected; // must appear in the message too
    };
    const std::vector<LensCase> cases = {
        {"unknown filter", [](json& s) { s["camera"]["filter"] = "mitchell"; }, "camera.filter", "\"box\", \"tent\" or \"gaussian\""},
        {"filter not a string", [](json& s) { s["camera"]["filter"] = 2; }, "camera.filter", "a string"},
        {"negative aperture", [](json& s) { s["camera"]["aperture_radius"] = -0.1; }, "camera.aperture_radius", "[0, 1e+15]"},
        {"aperture beyond the coordinates", [](json& s) { s["camera"]["aperture_radius"] = 2e15; }, "camera.aperture_radius", "[0, 1e+15]"},
        {"aperture as text", [](json& s) { s["camera"]["aperture_radius"] = "wide"; }, "camera.aperture_radius", "a number"},
        {"aperture 1e16 times the focus", [](json& s) { s["camera"]["aperture_radius"] = 1e3; s["camera"]["focus_distance"] = 1e-13; },
         "camera.aperture_radius", "times focus_distance"},
        {"zero focus distance", [](json& s) { s["camera"]["focus_distance"] = 0; }, "camera.focus_distance", "[1e-18, 1e+15]"},
        {"negative focus distance", [](json& s) { s["camera"]["focus_distance"] = -2; }, "camera.focus_distance", "[1e-18, 1e+15]"},
        {"focus beyond the coordinates", [](json& s) { s["camera"]["focus_distance"] = 1e16; }, "camera.focus_distance", "[1e-18, 1e+15]"},
        {"focus distance as array", [](json& s) { s["camera"]["focus_distance"] = {1, 2, 3}; }, "camera.focus_distance", "a number"},
        {"misspelt lens field", [](json& s) { s["camera"]["aperture"] = 0.1; }, "camera.aperture", "aperture_radius"},
    };
    for (const LensCase& c : cases) {
        json scene = validScene();
        c.edit(scene);
        std::string message = errorOfJson(scene);
        EXPECT_NE(message.find("test.json: " + std::string(c.field) + ":"), std::string::npos) << c.name << ": " << message;
        EXPECT_NE(message.find(c.expected), std::string::npos) << c.name << ": " << message;
    }
}

// roughness 0 is today's mirror (constant reflectance at every angle), so it loads as one;
// only a rough conductor needs the microfacet code.
TEST(SceneLoader, ConductorLoadsAsMirrorWhenSmooth) {
    auto loaded = [](const json& conductor) {
        json scene = validScene();
        scene["materials"]["brushed"] = conductor;
        scene["shapes"][0]["material"] = "brushed";
        Scene s = parseScene(scene.dump(), "test.json");
        return s.materials[s.primitives[0].material];
    };
    Material rough = loaded(json::parse(R"({"type": "conductor", "reflectance": [0.9,0.6,0.3], "roughness": 0.3})"));
    EXPECT_EQ(rough.type, MATERIAL_CONDUCTOR);
    EXPECT_FLOAT_EQ(rough.roughness, 0.3f);
    EXPECT_FLOAT_EQ(rough.color.x, 0.9f);
    EXPECT_FLOAT_EQ(rough.color.z, 0.3f);
    Material smooth = loaded(json::parse(R"({"type": "conductor", "reflectance": [0.9,0.6,0.3], "roughness": 0})"));
    EXPECT_EQ(smooth.type, MATERIAL_MIRROR);
    EXPECT_FLOAT_EQ(smooth.color.y, 0.6f);
    Material defaults = loaded(json::parse(R"({"type": "conductor"})"));
    EXPECT_EQ(defaults.type, MATERIAL_MIRROR);
    EXPECT_FLOAT_EQ(defaults.color.x, 1.0f);
    EXPECT_FLOAT_EQ(defaults.color.z, 1.0f);
    Material roughest = loaded(json::parse(R"({"type": "conductor", "roughness": 1})"));
    EXPECT_EQ(roughest.type, MATERIAL_CONDUCTOR);
    EXPECT_FLOAT_EQ(roughest.roughness, 1.0f);

    // A lone sphere lit from outside cannot light itself unless it is specular, as a rough
    // conductor is: the photon pass must not be skipped for it.
    json lone = validScene();
    lone["shapes"] = json::array({lone["shapes"][0]});
    lone["shapes"][0]["material"] = "floor";
    EXPECT_FALSE(parseScene(lone.dump(), "test.json").canInterreflect());
    lone["shapes"][0]["material"] = "brushed";
    EXPECT_TRUE(parseScene(lone.dump(), "test.json").canInterreflect());

    json scene = validScene();
    scene["materials"]["floor"]["type"] = "velvet";
    std::string message = errorOfJson(scene);
    EXPECT_NE(message.find("\"conductor\""), std::string::npos) << message;
    scene["materials"]["floor"] = json::object();
    message = errorOfJson(scene);
    EXPECT_NE(message.find("\"conductor\""), std::string::npos) << message;
    scene = validScene();
    scene["materials"]["brushed"]["roughness"] = 2;
    message = errorOfJson(scene);
    EXPECT_NE(message.find("materials.brushed.roughness: expected a number in [0, 1]"), std::string::npos) << message;
}

// Named metals load their complex index (eta.w = 1 marks it); "eta" and "k" give one by hand;
// "glass" is "dielectric" and takes a roughness.
TEST(SceneLoader, MetalsAndDielectrics) {
    auto loaded = [](const json& material) {
        json scene = validScene();
        scene["materials"]["test"] = material;
        scene["shapes"][0]["material"] = "test";
        Scene s = parseScene(scene.dump(), "test.json");
        return s.materials[s.primitives[0].material];
    };
    Material gold = loaded(json::parse(R"({"type": "conductor", "metal": "Au", "roughness": 0.3})"));
    EXPECT_EQ(gold.type, MATERIAL_CONDUCTOR);
    EXPECT_FLOAT_EQ(gold.eta.w, 1.0f);
    EXPECT_NEAR(gold.eta.x, 0.143, 1e-3);
    EXPECT_NEAR(gold.k.x, 3.983, 1e-3);
    EXPECT_FLOAT_EQ(gold.color.y, 1.0f); // reflectance defaults to 1: the Fresnel term alone
    Material silver = loaded(json::parse(R"({"type": "conductor", "metal": "Ag"})"));
    EXPECT_EQ(silver.type, MATERIAL_MIRROR); // smooth, with its Fresnel term
    EXPECT_FLOAT_EQ(silver.eta.w, 1.0f);
    Material custom = loaded(json::parse(R"({"type": "conductor", "eta": [0.2, 0.9, 1.1], "k": [3.9, 2.4, 2.1]})"));
    EXPECT_FLOAT_EQ(custom.eta.y, 0.9f);
    EXPECT_FLOAT_EQ(custom.k.z, 2.1f);
    EXPECT_FLOAT_EQ(custom.eta.w, 1.0f);
    EXPECT_FLOAT_EQ(loaded(json::parse(R"({"type": "conductor"})")).eta.w, 0.0f); // constant reflectance
    Material frosted = loaded(json::parse(R"({"type": "glass", "ior": 1.33, "roughness": 0.2})"));
    EXPECT_EQ(frosted.type, MATERIAL_DIELECTRIC);
    EXPECT_FLOAT_EQ(frosted.roughness, 0.2f);
    EXPECT_FLOAT_EQ(frosted.ior, 1.33f);
    Material clear = loaded(json::parse(R"({"type": "dielectric"})"));
    EXPECT_EQ(clear.type, MATERIAL_DIELECTRIC);
    EXPECT_FLOAT_EQ(clear.roughness, 0.0f);
    EXPECT_FLOAT_EQ(clear.ior, 1.5f);

    struct Bad {
        const char* material;
        const char* expected;
    } bad[] = {
        {R"({"type": "conductor", "metal": "Pt"})", "materials.test.metal: expected \"Au\", \"Ag\", \"Cu\" or \"Al\""},
        {R"({"type": "conductor", "metal": "Au", "eta": [1, 1, 1], "k": [1, 1, 1]})", "materials.test.metal: expected either a named metal"},
        {R"({"type": "conductor", "eta": [1, 1, 1]})", "materials.test.k: missing"},
        {R"({"type": "conductor", "eta": [0, 1, 1], "k": [1, 1, 1]})", "materials.test.eta: expected 3 numbers in (0, 100]"},
        {R"({"type": "conductor", "eta": [1, 1, 1], "k": [-1, 1, 1]})", "materials.test.k"},
        {R"({"type": "glass", "roughness": 1.5})", "materials.test.roughness: expected a number in [0, 1]"},
        {R"({"type": "dielectric", "metal": "Au"})", "materials.test.metal: unknown field"},
        {R"({"type": "mirror", "metal": "Au"})", "materials.test.metal: unknown field"},
    };
    for (const Bad& b : bad) {
        json scene = validScene();
        scene["materials"]["test"] = json::parse(b.material);
        scene["shapes"][0]["material"] = "test";
        std::string message = errorOfJson(scene);
        EXPECT_NE(message.find(b.expected), std::string::npos) << b.material << "\n" << message;
    }
}

TEST(SceneLoader, NonFiniteAndMalformedText) {
    // JSON has no literal for infinity; a number too large for a double is how it arrives,
    // and the parser refuses it before any field is read, naming the text.
    std::string text = validScene().dump();
    std::string infinite = text;
    infinite.replace(infinite.find("\"radius\":1"), 10, "\"radius\":1e999");
    EXPECT_NE(errorOf(infinite).find("1e999"), std::string::npos) << errorOf(infinite);
    EXPECT_NE(errorOf("").find("not valid JSON"), std::string::npos);
    EXPECT_NE(errorOf("{\"camera\": ").find("not valid JSON"), std::string::npos);
    EXPECT_NE(errorOf("[1, 2]").find("expected an object"), std::string::npos);
}

TEST(SceneLoader, MeshesLoadRelativeToTheSceneFile) {
    std::string directory = testing::TempDir();
    std::ofstream(directory + "/triangle.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n";
    std::ofstream(directory + "/broken.obj") << "v 0 0 0\nv 1 0\nf 1 2 7\n";
    std::ofstream(directory + "/flat.obj") << "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n";
    // Found by the fuzzer: a face index whose 3x overflowed int.
    std::ofstream(directory + "/huge-index.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 747385740\n";
    json scene = validScene();
    scene["shapes"].push_back({{"type", "mesh"}, {"file", "triangle.obj"}, {"material", "floor"}, {"scale", 2},
                               {"translate", {0, 1, 0}}});
    std::ofstream(directory + "/mesh-scene.json") << scene.dump();
    Scene loaded = loadScene(directory + "/mesh-scene.json");
    ASSERT_EQ(loaded.triangleCount(), 2);
    EXPECT_FLOAT_EQ(loaded.primitives[2].a.y, 1.0f);
    EXPECT_FLOAT_EQ(loaded.primitives[2].edge1.x, 2.0f);
    for (const char* bad : {"broken.obj", "flat.obj", "huge-index.obj"}) {
        scene["shapes"][2]["file"] = bad;
        std::ofstream(directory + "/mesh-scene.json") << scene.dump();
        try {
            loadScene(directory + "/mesh-scene.json");
            ADD_FAILURE() << bad << " accepted";
        } catch (const SceneError& e) {
            EXPECT_NE(std::string(e.what()).find("shapes[2].file"), std::string::npos) << e.what();
            EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
        }
    }
}

TEST(SceneLoader, MissingFile) {
    try {
        loadScene("/nonexistent/scene.json");
        FAIL();
    } catch (const SceneError& e) {
        EXPECT_NE(std::string(e.what()).find("/nonexistent/scene.json"), std::string::npos);
    }
}

namespace {

// The scene's primitives after replacing its quad (shapes[1]) by `quad` with `transform`.
Primitive transformedQuad(const json& transform, json quad = json::parse(R"({"type": "quad", "corner": [1,0,0],
                                                 "edge1": [2,0,0], "edge2": [0,1,0], "material": "floor"})")) {
    json scene = validScene();
    quad["transform"] = transform;
    scene["shapes"][1] = quad;
    return parseScene(scene.dump(), "test.json").primitives[1];
}

void expectNear(float4 actual, glm::dvec3 expected, const char* what) {
    EXPECT_NEAR(actual.x, expected.x, 1e-6) << what;
    EXPECT_NEAR(actual.y, expected.y, 1e-6) << what;
    EXPECT_NEAR(actual.z, expected.z, 1e-6) << what;
}

} // namespace

// Rotated 30 degrees about z, then translated: the corner moves as a point, the edges as vectors.
TEST(SceneLoader, QuadTransformMovesCornerAndEdges) {
    double c = std::cos(M_PI / 6), s = 0.5;
    Primitive quad = transformedQuad(json::parse(R"([{"rotate": {"axis": [0,0,1], "angle": 30}}, {"translate": [1,2,3]}])"));
    expectNear(quad.a, {1 + c, 2 + s, 3}, "corner");
    expectNear(quad.edge1, {2 * c, 2 * s, 0}, "edge1");
    expectNear(quad.edge2, {-s, c, 0}, "edge2");
    // 120 degrees about (1,1,1) takes x to y and y to z.
    quad = transformedQuad(json::parse(R"({"rotate": {"axis": [2,2,2], "angle": 120}})"));
    expectNear(quad.a, {0, 1, 0}, "corner about (1,1,1)");
    expectNear(quad.edge2, {0, 0, 1}, "edge2 about (1,1,1)");
    // A mirror turns the emitting side edge1 x edge2 over: mirrored in x, the quad's plane
    // maps onto itself and its front (+z) would stay +z, but edge1 x edge2 is now -z.
    quad = transformedQuad(json::parse(R"({"scale": [-1,1,1]})"));
    glm::dvec3 normal = glm::cross(glm::dvec3(quad.edge1.x, quad.edge1.y, quad.edge1.z),
                                   glm::dvec3(quad.edge2.x, quad.edge2.y, quad.edge2.z));
    EXPECT_NEAR(normal.z, -2, 1e-12);
}

// The first element of the list applies to the points first.
TEST(SceneLoader, TransformListsComposeInOrder) {
    Primitive translatedThenRotated = transformedQuad(json::parse(R"([{"translate": [1,0,0]}, {"rotate": {"axis": [0,0,1], "angle": 90}}])"));
    Primitive rotatedThenTranslated = transformedQuad(json::parse(R"([{"rotate": {"axis": [0,0,1], "angle": 90}}, {"translate": [1,0,0]}])"));
    expectNear(translatedThenRotated.a, {0, 2, 0}, "translate, then rotate");
    expectNear(rotatedThenTranslated.a, {1, 1, 0}, "rotate, then translate");
    expectNear(rotatedThenTranslated.edge1, {0, 2, 0}, "edges only rotate");
    expectNear(translatedThenRotated.edge1, {0, 2, 0}, "edges only rotate");
}

// A row-major matrix gives what the list it multiplies out gives: T R_x(30) S(2).
TEST(SceneLoader, TransformMatrixEqualsItsList) {
    double c = std::cos(M_PI / 6), s = 0.5;
    json matrix = {{"matrix", {2, 0, 0, 1, 0, 2 * c, -2 * s, 2, 0, 2 * s, 2 * c, 3, 0, 0, 0, 1}}};
    json list = json::parse(R"([{"scale": 2}, {"rotate": {"axis": [1,0,0], "angle": 30}}, {"translate": [1,2,3]}])");
    json quad = json::parse(R"({"type": "quad", "corner": [1,1,1], "edge1": [0,1,0], "edge2": [0,0,1], "material": "floor"})");
    Primitive fromMatrix = transformedQuad(matrix, quad), fromList = transformedQuad(list, quad);
    expectNear(fromMatrix.a, {3, 2 + 2 * c - 2 * s, 3 + 2 * s + 2 * c}, "matrix corner");
    for (auto [a, b] : {std::pair{fromMatrix.a, fromList.a}, {fromMatrix.edge1, fromList.edge1}, {fromMatrix.edge2, fromList.edge2}})
        expectNear(a, {b.x, b.y, b.z}, "matrix against list");
    // A list of one matrix is the matrix.
    Primitive listOfMatrix = transformedQuad(json::array({matrix}), quad);
    expectNear(listOfMatrix.edge2, {fromMatrix.edge2.x, fromMatrix.edge2.y, fromMatrix.edge2.z}, "list of one matrix");
}

TEST(SceneLoader, SphereTransformScalesItsRadius) {
    json scene = validScene();
    scene["shapes"][0] = json::parse(R"({"type": "sphere", "center": [1,0,0], "radius": 0.5, "material": "green",
        "transform": [{"scale": 3}, {"rotate": {"axis": [0,1,0], "angle": 45}}, {"translate": [0,1,0]}]})");
    Primitive sphere = parseScene(scene.dump(), "test.json").primitives[0];
    expectNear(sphere.a, {3 * std::sqrt(0.5), 1, -3 * std::sqrt(0.5)}, "centre");
    EXPECT_NEAR(sphere.a.w, 1.5, 1e-6);
    // A mirror keeps a sphere one.
    scene["shapes"][0]["transform"] = {{"scale", -2}};
    sphere = parseScene(scene.dump(), "test.json").primitives[0];
    expectNear(sphere.a, {-2, 0, 0}, "mirrored centre");
    EXPECT_FLOAT_EQ(sphere.a.w, 1.0f);
}

TEST(SceneLoader, BadTransformsNameTheirField) {
    struct TransformCase {
        const char* name;
        int shape; // 0: the sphere, 1: the quad
        json transform;
        const char* field; // the message names it, followed by ": "
        const char* expected;
    };
    std::vector<TransformCase> cases = {
        {"non-uniform scale on a sphere", 0, {{"scale", {1, 2, 1}}}, "shapes[0].transform", "uniform scale"},
        {"shear on a sphere", 0, {{"matrix", {1, 1, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}}}, "shapes[0].transform", "uniform scale"},
        {"sphere scaled below float's reach", 0, {{"scale", 1e-30}}, "shapes[0].transform", "a length of at least"},
        {"singular matrix", 1, {{"matrix", {1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}}}, "shapes[1].transform.matrix", "non-singular"},
        {"projective matrix", 1, {{"matrix", {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 1, 1}}}, "shapes[1].transform.matrix", "last row"},
        {"matrix of 3 numbers", 1, {{"matrix", {1, 2, 3}}}, "shapes[1].transform.matrix", "16 finite numbers"},
        {"matrix holding text", 1, {{"matrix", {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, "1"}}}, "shapes[1].transform.matrix", "16 finite numbers"},
        {"unknown element", 1, json::parse(R"([{"translate": [1,0,0]}, {"shear": 1}])"), "shapes[1].transform[1].shear", "one of translate"},
        {"two keys in one element", 1, {{"translate", {1, 0, 0}}, {"scale", 2}}, "shapes[1].transform", "exactly one of"},
        {"empty element", 1, json::array({json::object()}), "shapes[1].transform[0]", "exactly one of"},
        {"number as transform", 1, 5, "shapes[1].transform", "an object holding"},
        {"zero rotation axis", 1, json::parse(R"([{"rotate": {"axis": [0,0,0], "angle": 10}}])"), "shapes[1].transform[0].rotate.axis", "non-zero axis"},
        {"rotation without angle", 1, json::parse(R"([{"rotate": {"axis": [0,0,1]}}])"), "shapes[1].transform[0].rotate.angle", "degrees"},
        {"rotation past a turn", 1, json::parse(R"([{"rotate": {"axis": [0,0,1], "angle": 400}}])"), "shapes[1].transform[0].rotate.angle", "[-360, 360]"},
        {"unknown rotation field", 1, json::parse(R"([{"rotate": {"axis": [0,0,1], "angle": 4, "center": [0,0,0]}}])"), "shapes[1].transform[0].rotate.center", "axis, angle"},
        {"zero scale", 1, {{"scale", 0}}, "shapes[1].transform.scale", "non-zero"},
        {"scale of two numbers", 1, {{"scale", {1, 2}}}, "shapes[1].transform.scale", "3 numbers"},
        {"translation of text", 1, {{"translate", "up"}}, "shapes[1].transform.translate", "3 numbers"},
        {"translated beyond range", 1, {{"translate", {2e15, 0, 0}}}, "shapes[1].transform", "within +-1e+15"},
        {"composite overflows", 1, json::parse(R"([{"scale": 1e300}, {"scale": 1e300}])"), "shapes[1].transform", "stays finite"},
        {"quad shrunk below float's reach", 1, json::parse(R"([{"translate": [1e6,0,0]}, {"scale": [1e-30,1,1]}])"), "shapes[1].transform", "a length of at least"},
    };
    for (const TransformCase& c : cases) {
        json scene = validScene();
        scene["shapes"][c.shape]["transform"] = c.transform;
        std::string message = errorOfJson(scene);
        EXPECT_NE(message.find(std::string("test.json: ") + c.field + ": "), std::string::npos) << c.name << ": " << message;
        EXPECT_NE(message.find("expected"), std::string::npos) << c.name << ": " << message;
        EXPECT_NE(message.find(c.expected), std::string::npos) << c.name << ": " << message;
    }
}

// scale, then translate (the mesh fields), then the transform: every vertex moves.
TEST(SceneLoader, MeshTransformMovesEveryVertex) {
    std::string directory = testing::TempDir();
    std::ofstream(directory + "/transformed-triangle.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    json scene = validScene();
    scene["shapes"].push_back(json::parse(R"({"type": "mesh", "file": "transformed-triangle.obj", "material": "floor",
        "scale": 2, "translate": [0,1,0],
        "transform": [{"rotate": {"axis": [0,0,1], "angle": 90}}, {"translate": [0,0,5]}]})"));
    std::ofstream(directory + "/transformed-mesh.json") << scene.dump();
    Scene loaded = loadScene(directory + "/transformed-mesh.json");
    ASSERT_EQ(loaded.triangleCount(), 1);
    // (0,0,0) -> (0,1,0) -> (-1,0,0) -> (-1,0,5); (1,0,0) -> (-1,2,5); (0,1,0) -> (-3,0,5).
    expectNear(loaded.primitives[2].a, {-1, 0, 5}, "vertex 0");
    expectNear(loaded.primitives[2].edge1, {0, 2, 0}, "vertex 1 - vertex 0");
    expectNear(loaded.primitives[2].edge2, {-2, 0, 0}, "vertex 2 - vertex 0");
    scene["shapes"][2]["transform"] = {{"translate", {2e15, 0, 0}}};
    std::ofstream(directory + "/transformed-mesh.json") << scene.dump();
    try {
        loadScene(directory + "/transformed-mesh.json");
        ADD_FAILURE() << "a mesh beyond range accepted";
    } catch (const SceneError& e) {
        EXPECT_NE(std::string(e.what()).find("shapes[2].file"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("transform"), std::string::npos) << e.what();
    }
}
