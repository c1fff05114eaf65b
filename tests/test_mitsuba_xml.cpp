// Mitsuba 3 XML (host/scene/mitsuba): the file level (defaults, substitution, includes, refs,
// property tags, transforms), the sensor, film, sampler and integrator, what is refused with
// its line, the repository's XML scenes against their JSON originals, and `ppmcl convert`.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <glm/gtc/matrix_transform.hpp>

#include "cli_runner.h"
#include "host_reference.h"
#include "kernels/shared/camera.h"
#include "mitsuba_xml_helpers.h"
#include "scene/scene_loader.h"

using namespace ppmcl;
using namespace ppmcl::testing;
namespace fs = std::filesystem;

namespace {

const double kDegrees = 180 / M_PI;

struct Case {
    const char* body;
    const char* marker; // where the refused element begins
    const char* message;
};

std::string sensorWith(const std::string& inside, int width = 200, int height = 100) {
    return "<sensor type=\"perspective\">\n" + inside + "\n<film type=\"hdrfilm\"><integer name=\"width\" value=\"" +
           std::to_string(width) + "\"/><integer name=\"height\" value=\"" + std::to_string(height) +
           "\"/></film>\n</sensor>\n<shape type=\"sphere\"/>";
}

double fovY(const std::string& inside, int width = 200, int height = 100) {
    return translate(sensorWith(inside, width, height)).scene["camera"]["fov_y"].get<double>();
}

TEST(MitsubaXml, FovAlongEachAxisBecomesTheVerticalFov) {
    // 200 x 100: aspect 2. tan(fov_y / 2) = tan(fov_x / 2) / aspect, and the diagonal's / sqrt(1 + aspect^2).
    double t = std::tan(30 / kDegrees);
    EXPECT_NEAR(fovY("<float name=\"fov\" value=\"60\"/>"), 2 * std::atan(t / 2) * kDegrees, 1e-12);
    EXPECT_NEAR(fovY("<float name=\"fov\" value=\"60\"/><string name=\"fov_axis\" value=\"x\"/>"), 2 * std::atan(t / 2) * kDegrees, 1e-12);
    EXPECT_NEAR(fovY("<float name=\"fov\" value=\"60\"/><string name=\"fov_axis\" value=\"y\"/>"), 60, 1e-12);
    EXPECT_NEAR(fovY("<float name=\"fov\" value=\"60\"/><string name=\"fov_axis\" value=\"diagonal\"/>"),
                2 * std::atan(t / std::sqrt(5.0)) * kDegrees, 1e-12);
    // smaller is the height of a wide image, the width of a tall one; larger the opposite.
    EXPECT_NEAR(fovY("<float name=\"fov\" value=\"60\"/><string name=\"fov_axis\" value=\"smaller\"/>"), 60, 1e-12);
    EXPECT_NEAR(fovY("<float name=\"fov\" value=\"60\"/><string name=\"fov_axis\" value=\"larger\"/>"), 2 * std::atan(t / 2) * kDegrees, 1e-12);
    EXPECT_NEAR(fovY("<float name=\"fov\" value=\"60\"/><string name=\"fov_axis\" value=\"smaller\"/>", 100, 200),
                2 * std::atan(t * 2) * kDegrees, 1e-12);
    EXPECT_NEAR(fovY("<float name=\"fov\" value=\"60\"/><string name=\"fov_axis\" value=\"larger\"/>", 100, 200), 60, 1e-12);
    // focal_length: a 35 mm film's diagonal (43.27 mm) over twice the focal length.
    EXPECT_NEAR(fovY("<string name=\"focal_length\" value=\"50mm\"/>"),
                2 * std::atan(std::sqrt(36.0 * 36 + 24 * 24) / 100 / std::sqrt(5.0)) * kDegrees, 1e-12);
    std::string bad = sensorWith("<float name=\"fov\" value=\"60\"/><string name=\"fov_axis\" value=\"z\"/>");
    EXPECT_EQ(refusal(bad).rfind(expectedPlace(bad, "<string name=\"fov_axis\""), 0), 0u) << refusal(bad);
}

TEST(MitsubaXml, LookAtGivesEyeTargetAndUp) {
    Translated t = translate(sensorWith("<float name=\"fov\" value=\"40\"/><transform name=\"to_world\">"
                                        "<lookat origin=\"1, 2, 3\" target=\"1, 2, 13\" up=\"0, 1, 0\"/></transform>"));
    expectVector(t.scene["camera"]["eye"], 1, 2, 3);
    expectVector(t.scene["camera"]["look_at"], 1, 2, 13);
    expectVector(t.scene["camera"]["up"], 0, 1, 0);
    EXPECT_EQ(t.scene["camera"]["width"], 200);
    EXPECT_EQ(t.scene["camera"]["filter"], "gaussian"); // Mitsuba's default rfilter
}

// Mitsuba's camera looks along its local +z, +y up, +x toward the image's LEFT: the ppmcl
// camera made of the translation must send the left column's ray toward to_world's +x.
TEST(MitsubaXml, AGeneralCameraMatrixKeepsMitsubasHandedness) {
    glm::dmat4 m = glm::translate(glm::dmat4(1.0), glm::dvec3(1, 2, 3)) * glm::rotate(glm::dmat4(1.0), 0.7, glm::normalize(glm::dvec3(1, 2, -1)));
    std::ostringstream matrix;
    matrix.precision(17);
    for (int row = 0; row < 4; ++row)
        for (int column = 0; column < 4; ++column) matrix << m[column][row] << " ";
    std::string body = sensorWith("<float name=\"fov\" value=\"50\"/><transform name=\"to_world\"><matrix value=\"" + matrix.str() +
                                  "\"/></transform>") + "<emitter type=\"point\"/>";
    Scene scene = parseSceneDocument(translate(body).scene, (mitsubaDirectory() / "scene.xml").string());
    Camera camera = makeCamera(scene.camera);
    auto ray = [&](float x, float y) {
        float3 origin, direction;
        cameraRay(&camera, x, y, 0.5f, 0.5f, &origin, &direction);
        EXPECT_NEAR(origin.x, 1, 1e-6);
        EXPECT_NEAR(origin.z, 3, 1e-6);
        return glm::dvec3(direction.x, direction.y, direction.z);
    };
    // Mitsuba: the left edge's middle looks along (tan(fov_x / 2), 0, 1) in camera space, the top edge's along (0, tan(fov_y / 2), 1).
    double tanX = std::tan(25 / kDegrees), tanY = tanX / 2;
    glm::dvec3 left = glm::normalize(glm::dvec3(m * glm::dvec4(tanX, 0, 1, 0)));
    glm::dvec3 top = glm::normalize(glm::dvec3(m * glm::dvec4(0, tanY, 1, 0)));
    glm::dvec3 centre = glm::dvec3(m * glm::dvec4(0, 0, 1, 0));
    EXPECT_NEAR(glm::dot(ray(0, 50), left), 1, 1e-6);
    EXPECT_NEAR(glm::dot(ray(100, 0), top), 1, 1e-6);
    EXPECT_NEAR(glm::dot(ray(100, 50), centre), 1, 1e-6);
}

TEST(MitsubaXml, CameraScaleIsRefusedAndAMirrorOnlyApproximated) {
    std::string scaled = sensorWith("<float name=\"fov\" value=\"40\"/><transform name=\"to_world\"><scale value=\"2\"/></transform>");
    EXPECT_NE(refusal(scaled).find("scale or shear"), std::string::npos) << refusal(scaled);
    std::string mirrored = sensorWith("<float name=\"fov\" value=\"40\"/><transform name=\"to_world\"><scale x=\"-1\"/></transform>");
    EXPECT_EQ(refusal(mirrored).rfind(expectedPlace(mirrored, "<transform"), 0), 0u) << refusal(mirrored);
    Translated t = translate(mirrored, true);
    EXPECT_NE(t.notes.find("approximated: a mirroring camera transform"), std::string::npos) << t.notes;
}

TEST(MitsubaXml, ThinLensClipsAndFilters) {
    Translated t = translate("<sensor type=\"thinlens\"><float name=\"fov\" value=\"40\"/><float name=\"aperture_radius\" value=\"0.05\"/>"
                             "<float name=\"focus_distance\" value=\"3.5\"/><float name=\"near_clip\" value=\"0.01\"/>"
                             "<film type=\"hdrfilm\"><rfilter type=\"tent\"/></film></sensor><shape type=\"sphere\"/>");
    EXPECT_EQ(t.scene["camera"]["aperture_radius"], 0.05);
    EXPECT_EQ(t.scene["camera"]["focus_distance"], 3.5);
    EXPECT_EQ(t.scene["camera"]["filter"], "tent");
    EXPECT_EQ(t.scene["camera"]["width"], 768); // Mitsuba's default film
    EXPECT_EQ(t.scene["camera"]["height"], 576);
    EXPECT_EQ(translate("<sensor type=\"thinlens\"><float name=\"fov\" value=\"40\"/><float name=\"aperture_radius\" value=\"0.1\"/>"
                        "</sensor>").scene["camera"]["focus_distance"], 1e4); // Mitsuba's: far_clip
    std::string clipped = sensorWith("<float name=\"fov\" value=\"40\"/>\n<float name=\"near_clip\" value=\"0.5\"/>");
    EXPECT_EQ(refusal(clipped).rfind(expectedPlace(clipped, "<float name=\"near_clip\""), 0), 0u) << refusal(clipped);
    EXPECT_NE(translate(clipped, true).notes.find("approximated: near_clip 0.5"), std::string::npos);
    std::string wide = "<sensor type=\"perspective\"><float name=\"fov\" value=\"40\"/><film type=\"hdrfilm\">\n"
                       "<rfilter type=\"gaussian\"><float name=\"stddev\" value=\"1\"/></rfilter></film></sensor>";
    EXPECT_EQ(refusal(wide).rfind(expectedPlace(wide, "<float name=\"stddev\""), 0), 0u) << refusal(wide);
    Translated approximated = translate(wide, true);
    EXPECT_EQ(approximated.scene["camera"]["filter"], "gaussian");
    EXPECT_NE(approximated.notes.find("stddev 1"), std::string::npos) << approximated.notes;
    EXPECT_NE(refusal("<sensor type=\"orthographic\"/>").find("expected perspective or thinlens"), std::string::npos);
}

TEST(MitsubaXml, SamplerAndIntegratorAreNotedOnce) {
    Translated t = translate("<sensor type=\"perspective\"><float name=\"fov\" value=\"40\"/><sampler type=\"independent\">"
                             "<integer name=\"sample_count\" value=\"64\"/><integer name=\"seed\" value=\"7\"/></sampler></sensor>\n"
                             "<integrator type=\"path\"><integer name=\"max_depth\" value=\"-1\"/></integrator>\n"
                             "<integrator type=\"volpath\"><integer name=\"max_depth\" value=\"6\"/></integrator>");
    EXPECT_EQ(t.scene["render"]["seed"], 7);
    // Mitsuba's max_depth counts segments, ppmcl's vertices: 6 is 5. The last integrator counts; the first's -1 went to 32.
    EXPECT_EQ(t.scene["render"]["max_depth"], 5);
    auto count = [&](const std::string& what) {
        size_t n = 0;
        for (size_t at = t.notes.find(what); at != std::string::npos; at = t.notes.find(what, at + 1)) ++n;
        return n;
    };
    EXPECT_EQ(count("sample_count"), 1u) << t.notes;
    EXPECT_EQ(count("progressive photon mapping"), 1u) << t.notes;
    EXPECT_EQ(count("max_depth -1 (unbounded) is ppmcl's largest, 32"), 1u) << t.notes;
    EXPECT_EQ(translate("<integrator type=\"path\"><integer name=\"max_depth\" value=\"-1\"/></integrator>").scene["render"]["max_depth"], 32);
    expectRefusedAt("<integrator type=\"path\">\n<integer name=\"max_depth\" value=\"1\"/></integrator>", "<integer", "max_depth 1");
    expectRefusedAt("<integrator type=\"path\">\n<integer name=\"max_depth\" value=\"0\"/></integrator>", "<integer", "expected max_depth -1");
}

TEST(MitsubaXml, DefaultsSubstituteAndUndefinedNamesAreRefused) {
    Translated t = translate("<default name=\"r\" value=\"2.5\"/>\n<default name=\"r\" value=\"9\"/>\n"
                             "<shape type=\"sphere\"><float name=\"radius\" value=\"$r\"/><string name=\"x\" value=\"\\$r\"/></shape>",
                             true);
    EXPECT_EQ(t.scene["shapes"][0]["radius"], 2.5); // the first definition counts
    EXPECT_NE(t.notes.find("unknown parameter \"x\""), std::string::npos) << t.notes;
    std::string body = "<shape type=\"sphere\">\n<float name=\"radius\" value=\"$radius\"/></shape>";
    std::string message = refusal(body);
    EXPECT_EQ(message.rfind(expectedPlace(body, "<float name=\"radius\""), 0), 0u) << message;
    EXPECT_NE(message.find("undefined parameter $radius"), std::string::npos) << message;
}

TEST(MitsubaXml, IncludesAreRelativeToTheIncludingFile) {
    writeXml("parts/inner.xml", "<scene version=\"3.0.0\">\n<bsdf type=\"diffuse\" id=\"shared\"><rgb name=\"reflectance\" value=\"0.25\"/></bsdf>\n"
                                "<include filename=\"deeper/light.xml\"/>\n</scene>\n");
    writeXml("parts/deeper/light.xml", "<scene version=\"3.0.0\"><emitter type=\"point\"><point name=\"position\" value=\"0,5,0\"/></emitter></scene>");
    Translated t = translate("<include filename=\"parts/inner.xml\"/>\n<shape type=\"sphere\"><ref id=\"shared\"/></shape>");
    EXPECT_EQ(t.scene["shapes"][0]["material"], "shared");
    expectVector(t.scene["materials"]["shared"]["albedo"], 0.25, 0.25, 0.25);
    expectVector(t.scene["lights"][0]["position"], 0, 5, 0);
    std::string missing = "<shape type=\"sphere\"/>\n<include filename=\"parts/absent.xml\"/>";
    std::string message = refusal(missing);
    EXPECT_EQ(message.rfind(expectedPlace(missing, "<include"), 0), 0u) << message;
    EXPECT_NE(message.find("not found"), std::string::npos) << message;
    writeXml("loop.xml", "<scene version=\"3.0.0\"><include filename=\"loop.xml\"/></scene>");
    EXPECT_NE(refusal("<include filename=\"loop.xml\"/>").find("nested deeper than 16"), std::string::npos);
}

TEST(MitsubaXml, DanglingAndDuplicateIdsAreRefused) {
    std::string dangling = "<shape type=\"sphere\">\n<ref id=\"marble\"/></shape>";
    std::string message = refusal(dangling);
    EXPECT_EQ(message.rfind(expectedPlace(dangling, "<ref"), 0), 0u) << message;
    EXPECT_NE(message.find("no object has id \"marble\""), std::string::npos) << message;
    std::string twice = "<bsdf type=\"diffuse\" id=\"a\"/>\n<bsdf id=\"a\" type=\"diffuse\"/>";
    EXPECT_EQ(refusal(twice).rfind(expectedPlace(twice, "<bsdf id="), 0), 0u) << refusal(twice);
    EXPECT_NE(refusal(twice).find("given twice"), std::string::npos);
}

TEST(MitsubaXml, PropertyTagsAreReadStrictly) {
    Translated t = translate("<shape type=\"obj\"><string name=\"filename\" value=\"m.obj\"/><boolean name=\"face_normals\" value=\"TRUE\"/>"
                             "<bsdf type=\"diffuse\"><spectrum name=\"reflectance\" value=\"0.3\"/></bsdf></shape>");
    EXPECT_EQ(t.scene["shapes"][0]["face_normals"], true);
    expectVector(t.scene["materials"].begin().value()["albedo"], 0.3, 0.3, 0.3);
    const Case cases[] = {
        {"<bsdf type=\"diffuse\">\n<spectrum name=\"reflectance\" value=\"400:0.1, 700:0.5\"/></bsdf>", "<spectrum", "wavelength:value"},
        {"<shape type=\"sphere\">\n<float name=\"radius\" value=\"1m\"/></shape>", "<float name=\"radius\"", "expected finite numbers"},
        {"<shape type=\"sphere\">\n<boolean name=\"flip_normals\" value=\"yes\"/></shape>", "<boolean", "\"true\" or \"false\""},
        {"<shape type=\"sphere\">\n<point name=\"center\" x=\"1\" y=\"2\"/></shape>", "<point", "missing z"},
        {"<shape type=\"sphere\">\n<float name=\"radius\" value=\"1\" unit=\"m\"/></shape>", "<float name=\"radius\"", "unknown attribute unit"},
        {"<shape type=\"sphere\">\n<rgb name=\"radius\" value=\"1\"/></shape>", "<rgb", "expected radius as <float> or <integer>"},
        {"<shape type=\"sphere\">\n<float name=\"radius\" value=\"1\"/><float name=\"radius\" value=\"2\"/></shape>", "<float name=\"radius\" value=\"2\"", "given twice"},
        {"<shape type=\"sphere\">\n<colour name=\"x\" value=\"1\"/></shape>", "<colour", "unknown element"},
        {"<shape type=\"sphere\">\n<float name=\"size\" value=\"1\"/></shape>", "<float name=\"size\"", "unknown parameter \"size\""},
        {"\n<medley type=\"x\"/>", "<medley", "unknown element"},
        {"\n<shape type=\"sphere\" colour=\"red\"/>", "<shape type=\"sphere\" colour", "unknown attribute colour"},
        {"\n<shape type=\"torus\"/>", "<shape type=\"torus\"", "shape type torus"},
        {"\n<emitter type=\"sunsky\"/>", "<emitter", "emitter type sunsky"},
    };
    for (const Case& c : cases) expectRefusedAt(c.body, c.marker, c.message);
}

TEST(MitsubaXml, MalformedXmlIsRefusedWithItsLine) {
    std::string path = writeXml("malformed.xml", "<scene version=\"3.0.0\">\n<shape type=\"sphere\">\n<float name=\"radius\" value=\"1\">\n</shape>\n</scene>\n");
    try {
        mitsuba::translateMitsubaXml(path, {});
        FAIL() << "accepted";
    } catch (const SceneError& e) {
        EXPECT_EQ(std::string(e.what()).rfind(path + ":4: not well-formed XML", 0), 0u) << e.what();
    }
    path = writeXml("old.xml", "<scene version=\"0.6.0\"/>");
    EXPECT_THROW(mitsuba::translateMitsubaXml(path, {}), SceneError);
    path = writeXml("nosensor.xml", "<scene version=\"3.0.0\"><shape type=\"sphere\"/></scene>");
    EXPECT_THROW(mitsuba::translateMitsubaXml(path, {}), SceneError);
}

TEST(MitsubaXml, TransformsComposeInMitsubasOrder) {
    // translate then rotate 90 about z: (1,0,0) goes to (2,0,0) and then to (0,2,0), as docs/scene-format.md's example.
    Translated t = translate("<shape type=\"sphere\"><point name=\"center\" value=\"1, 0, 0\"/><float name=\"radius\" value=\"0.5\"/>"
                             "<transform name=\"to_world\"><translate x=\"1\"/><rotate z=\"1\" angle=\"90\"/><scale value=\"2\"/></transform></shape>");
    expectVector(t.scene["shapes"][0]["center"], 0, 4, 0);
    EXPECT_NEAR(t.scene["shapes"][0]["radius"].get<double>(), 1, 1e-12);
    t = translate("<shape type=\"sphere\"><transform name=\"to_world\"><matrix value=\"1 0 0 5  0 1 0 6  0 0 1 7  0 0 0 1\"/>"
                  "<rotate value=\"0, 1, 0\" angle=\"180\"/></transform></shape>");
    expectVector(t.scene["shapes"][0]["center"], -5, 6, -7);
    const Case cases[] = {
        {"<shape type=\"sphere\"><transform name=\"to_world\">\n<rotate angle=\"30\"/></transform></shape>", "<rotate", "non-zero axis"},
        {"<shape type=\"sphere\"><transform name=\"to_world\">\n<matrix value=\"1 0 0 0 1 0 0 0 1 0 0 0 1 0 0\"/></transform></shape>", "<matrix", "16 numbers"},
        {"<shape type=\"sphere\"><transform name=\"to_world\">\n<lookat origin=\"0,0,0\" target=\"0,1,0\" up=\"0,1,0\"/></transform></shape>", "<lookat", "not parallel"},
        {"<shape type=\"sphere\"><transform name=\"to_world\">\n<scale x=\"0\"/></transform></shape>", "<scale", "non-zero scale"},
        {"<shape type=\"sphere\"><transform name=\"to_world\">\n<shear value=\"1\"/></transform></shape>", "<shear", "unknown element in <transform>"},
        {"<shape type=\"sphere\">\n<transform name=\"to_world\"><scale x=\"2\"/></transform></shape>", "<transform", "non-uniform scale"},
    };
    for (const Case& c : cases) expectRefusedAt(c.body, c.marker, c.message);
}

// Everything a loaded scene renders from, compared within float rounding.
void expectSameScene(const Scene& a, const Scene& b, bool compareRender = true) {
    auto near3 = [](glm::vec3 x, glm::vec3 y) { return glm::length(x - y) <= 1e-5f * (1 + glm::length(x)); };
    EXPECT_TRUE(near3(a.camera.eye, b.camera.eye));
    EXPECT_TRUE(near3(glm::normalize(a.camera.lookAt - a.camera.eye), glm::normalize(b.camera.lookAt - b.camera.eye)));
    EXPECT_NEAR(a.camera.fovY, b.camera.fovY, 1e-4);
    EXPECT_EQ(a.camera.width, b.camera.width);
    EXPECT_EQ(a.camera.height, b.camera.height);
    EXPECT_EQ(a.camera.filter, b.camera.filter);
    ASSERT_EQ(a.primitives.size(), b.primitives.size());
    for (size_t i = 0; i < a.primitives.size(); ++i) {
        const Primitive &p = a.primitives[i], &q = b.primitives[i];
        EXPECT_EQ(p.type, q.type);
        // w: a sphere's radius, or a triangle's packed normals (bits, NaN among them)
        EXPECT_TRUE(near3({p.a.x, p.a.y, p.a.z}, {q.a.x, q.a.y, q.a.z}) &&
                    (std::fabs(p.a.w - q.a.w) < 1e-5f || std::memcmp(&p.a.w, &q.a.w, sizeof(float)) == 0)) << i;
        EXPECT_TRUE(near3({p.edge1.x, p.edge1.y, p.edge1.z}, {q.edge1.x, q.edge1.y, q.edge1.z})) << i;
        EXPECT_TRUE(near3({p.edge2.x, p.edge2.y, p.edge2.z}, {q.edge2.x, q.edge2.y, q.edge2.z})) << i;
        const Material &m = a.materials[p.material], &n = b.materials[q.material];
        EXPECT_EQ(m.type, n.type) << i;
        EXPECT_TRUE(near3({m.color.x, m.color.y, m.color.z}, {n.color.x, n.color.y, n.color.z})) << i;
        EXPECT_FLOAT_EQ(m.ior, n.ior) << i;
        EXPECT_FLOAT_EQ(m.roughness, n.roughness) << i;
        EXPECT_TRUE(near3({m.eta.x, m.eta.y, m.eta.z}, {n.eta.x, n.eta.y, n.eta.z})) << i;
        EXPECT_EQ(m.texture, n.texture) << i;
        // A checkerboard's odd colour and scale, an image's scale of u and v.
        EXPECT_TRUE(near3({m.color1.x, m.color1.y, m.color1.z}, {n.color1.x, n.color1.y, n.color1.z})) << i;
        EXPECT_NEAR(m.color1.w, n.color1.w, 1e-5f) << i;
    }
    ASSERT_EQ(a.lights.size(), b.lights.size());
    for (size_t i = 0; i < a.lights.size(); ++i) {
        EXPECT_EQ(a.lights[i].type, b.lights[i].type);
        EXPECT_TRUE(near3({a.lights[i].power.x, a.lights[i].power.y, a.lights[i].power.z}, {b.lights[i].power.x, b.lights[i].power.y, b.lights[i].power.z}));
        EXPECT_TRUE(near3({a.lights[i].position.x, a.lights[i].position.y, a.lights[i].position.z},
                          {b.lights[i].position.x, b.lights[i].position.y, b.lights[i].position.z}));
    }
    // The image's right, forward x up: up need only lie in the same plane with forward.
    auto right = [](const CameraSpec& c) { return glm::normalize(glm::cross(c.lookAt - c.eye, c.up)); };
    EXPECT_TRUE(near3(right(a.camera), right(b.camera)));
    EXPECT_FLOAT_EQ(a.camera.apertureRadius, b.camera.apertureRadius);
    EXPECT_NEAR(a.camera.focusDistance, b.camera.focusDistance, 1e-5 * b.camera.focusDistance);
    if (!compareRender) return;
    EXPECT_EQ(a.render.maxDepth, b.render.maxDepth);
    EXPECT_EQ(a.render.photons, b.render.photons);
}

std::string readText(const std::string& path) {
    std::ifstream in(path);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// JSON -> XML -> JSON keeps every scene of the repository that Mitsuba can hold: the geometry,
// materials (diffuse as twosided, conductors, rough glass, an image's scale), lights, the thin
// lens, max_depth.
TEST(MitsubaXml, JsonScenesWrittenAsXmlReadBackAlike) {
    fs::path directory = freshDirectory("mitsuba-reverse") / "xml";
    fs::create_directories(directory);
    for (const char* name : {"sphere", "cornell-box", "glossy-panel", "daylight", "glasses-dof", "tumbler", "textured-floor"}) {
        SCOPED_TRACE(name);
        std::string source = std::string(PPMCL_SOURCE_DIR) + "/scenes/" + name + ".json";
        std::string output = (directory / (std::string(name) + ".xml")).string();
        std::ostringstream notes;
        std::ofstream(output) << mitsuba::writeMitsubaXml(json::parse(readText(source)), source, output, {false, &notes});
        Scene original = loadScene(source), back = loadScene(output);
        expectSameScene(back, original, false);
        EXPECT_EQ(back.render.maxDepth, original.render.maxDepth);
    }
    json lit = json::parse(tinySceneText());
    lit["lights"] = json::array({{{"type", "sphere"}, {"center", {0, 4, 0}}, {"radius", 0.2}, {"power", {100, 100, 100}}}});
    std::string source = writeXml("sphere-light.json", lit.dump());
    try {
        mitsuba::writeMitsubaXml(lit, source, source + ".xml", {});
        ADD_FAILURE() << "a sphere light was written";
    } catch (const SceneError& e) {
        EXPECT_NE(std::string(e.what()).find("lights[0]: a sphere light"), std::string::npos) << e.what();
    }
    std::ostringstream notes;
    std::string xml = mitsuba::writeMitsubaXml(lit, source, source + ".xml", {true, &notes});
    EXPECT_EQ(xml.find("<emitter"), std::string::npos);
    EXPECT_NE(notes.str().find("left out of the XML"), std::string::npos);
    CliResult cli = runPpmcl("convert " + std::string(PPMCL_SOURCE_DIR) + "/scenes/glossy-panel.json -o " + (directory / "cli.xml").string());
    EXPECT_EQ(cli.exitCode, 0) << cli.output;
    expectSameScene(loadScene((directory / "cli.xml").string()), loadScene(std::string(PPMCL_SOURCE_DIR) + "/scenes/glossy-panel.json"), false);
}

TEST(MitsubaXml, TheRepositorysXmlScenesAreTheirJsonScenes) {
    for (const char* name : {"sphere", "cornell-box"}) {
        SCOPED_TRACE(name);
        Scene xml = loadScene(std::string(PPMCL_SOURCE_DIR) + "/scenes/mitsuba/" + name + ".xml");
        Scene original = loadScene(std::string(PPMCL_SOURCE_DIR) + "/scenes/" + name + ".json");
        expectSameScene(xml, original);
    }
}

TEST(MitsubaXml, EveryXmlSceneOfTheRepositoryLoadsWithoutApproximation) {
    size_t scenes = 0;
    for (const fs::directory_entry& entry : fs::directory_iterator(std::string(PPMCL_SOURCE_DIR) + "/scenes/mitsuba")) {
        if (entry.path().extension() != ".xml") continue;
        SCOPED_TRACE(entry.path().string());
        std::ostringstream notes;
        Scene scene = loadScene(entry.path().string(), {false, &notes});
        EXPECT_GT(scene.primitives.size(), 0u);
        EXPECT_EQ(notes.str().find("approximated"), std::string::npos) << notes.str();
        ++scenes;
    }
    EXPECT_GE(scenes, 3u);
}

TEST(MitsubaXml, ConvertWritesTheTranslationThatRendersAlike) {
    fs::path directory = freshDirectory("mitsuba-convert") / "out";
    fs::create_directories(directory);
    std::string source = std::string(PPMCL_SOURCE_DIR) + "/scenes/mitsuba/cornell-box.xml";
    std::string output = (directory / "cornell.json").string();
    CliResult converted = runPpmcl("convert " + source + " -o " + output);
    ASSERT_EQ(converted.exitCode, 0) << converted.output;
    EXPECT_NE(converted.output.find("sample_count"), std::string::npos) << converted.output;
    // The mesh files are found from the JSON's own directory.
    expectSameScene(loadScene(output), loadScene(source));
    CliResult info = runPpmcl("info " + output + " --photons 1000");
    CliResult infoXml = runPpmcl("info " + source + " --photons 1000");
    ASSERT_EQ(info.exitCode, 0) << info.output;
    ASSERT_EQ(infoXml.exitCode, 0) << infoXml.output;
    auto line = [](const std::string& text, const std::string& start) { return text.substr(text.find(start), text.find('\n', text.find(start)) - text.find(start)); };
    EXPECT_EQ(line(info.output, "primitives:"), line(infoXml.output, "primitives:"));
    EXPECT_EQ(line(info.output, "HitPoints:"), line(infoXml.output, "HitPoints:"));
    // A refusal writes nothing and exits 2, naming the line; --approximate lists what it substituted.
    std::string bad = writeXml("convert-bad.xml", sceneText("<shape type=\"sphere\"/>\n<shape type=\"disk\"/>"));
    CliResult refused = runPpmcl("convert " + bad + " -o " + (directory / "bad.json").string());
    EXPECT_EQ(refused.exitCode, 2);
    EXPECT_NE(refused.output.find(bad + ":5: <shape type=\"disk\">: a disk"), std::string::npos) << refused.output;
    EXPECT_FALSE(fs::exists(directory / "bad.json"));
    CliResult approximated = runPpmcl("convert --approximate " + bad + " -o " + (directory / "bad.json").string());
    EXPECT_EQ(approximated.exitCode, 0) << approximated.output;
    EXPECT_NE(approximated.output.find(bad + ":5: <shape type=\"disk\">: approximated: a disk"), std::string::npos) << approximated.output;
    CliResult rendered = runPpmcl("info --approximate " + bad + " --photons 1000");
    EXPECT_NE(rendered.output.find("approximated: a disk"), std::string::npos) << rendered.output;
    EXPECT_EQ(runPpmcl("info " + bad).exitCode, 2);
}

} // namespace
