// Mitsuba 3 XML plugins (host/scene/mitsuba): shapes, BSDFs with their textures and presets,
// and emitters, each translated and checked field by field; what ppmcl cannot render is
// refused with its line, or under --approximate substituted and listed.
#include <gtest/gtest.h>

#include <cmath>

#include "mitsuba_xml_helpers.h"

using namespace ppmcl;
using namespace ppmcl::testing;

namespace {

glm::dvec3 vec(const json& v) { return {v[0].get<double>(), v[1].get<double>(), v[2].get<double>()}; }

json material(const std::string& bsdf, bool approximate = false, std::string* notes = nullptr) {
    Translated t = translate("<shape type=\"sphere\">" + bsdf + "</shape>", approximate);
    if (notes) *notes = t.notes;
    return t.scene["materials"][t.scene["shapes"][0]["material"].get<std::string>()];
}

TEST(MitsubaXmlShapes, RectangleBecomesAQuadFacingTheTransformedNormal) {
    // rotate -90 about x turns the local +z normal to +y, then scale 2 and translate.
    json q = translate("<shape type=\"rectangle\"><transform name=\"to_world\"><rotate x=\"1\" angle=\"-90\"/><scale value=\"2\"/>"
                       "<translate value=\"1, 0, 0\"/></transform></shape>").scene["shapes"][0];
    EXPECT_EQ(q["type"], "quad");
    expectVector(q["corner"], -1, 0, 2); // (-1,-1,0) -> (-1,0,1) -> (-2,0,2) -> (-1,0,2)
    expectVector(q["edge1"], 4, 0, 0);
    expectVector(q["edge2"], 0, 0, -4);
    glm::dvec3 normal = glm::cross(vec(q["edge1"]), vec(q["edge2"]));
    EXPECT_GT(normal.y, 0);
    EXPECT_EQ(q["material"], "default diffuse"); // Mitsuba's default BSDF, diffuse 0.5
    // A mirror (negative determinant) transforms the normal as the inverse transpose does: z -> -z.
    json mirrored = translate("<shape type=\"rectangle\"><transform name=\"to_world\"><scale z=\"-1\"/></transform></shape>").scene["shapes"][0];
    EXPECT_LT(glm::cross(vec(mirrored["edge1"]), vec(mirrored["edge2"])).z, 0);
    json flipped = translate("<shape type=\"rectangle\"><boolean name=\"flip_normals\" value=\"true\"/></shape>").scene["shapes"][0];
    EXPECT_LT(glm::cross(vec(flipped["edge1"]), vec(flipped["edge2"])).z, 0);
    expectVector(flipped["corner"], -1, -1, 0);
}

TEST(MitsubaXmlShapes, CubeIsSixQuadsFacingOut) {
    json shapes = translate("<shape type=\"cube\"><transform name=\"to_world\"><scale x=\"1\" y=\"2\" z=\"3\"/><translate value=\"5, 6, 7\"/>"
                            "</transform></shape>").scene["shapes"];
    ASSERT_EQ(shapes.size(), 6u);
    glm::dvec3 centre(5, 6, 7);
    double area = 0;
    for (const json& q : shapes) {
        glm::dvec3 e1 = vec(q["edge1"]), e2 = vec(q["edge2"]);
        glm::dvec3 faceCentre = vec(q["corner"]) + 0.5 * (e1 + e2);
        glm::dvec3 normal = glm::cross(e1, e2);
        EXPECT_NEAR(glm::length(glm::cross(glm::normalize(normal), glm::normalize(faceCentre - centre))), 0, 1e-12);
        EXPECT_GT(glm::dot(normal, faceCentre - centre), 0) << q;
        area += glm::length(normal);
    }
    EXPECT_NEAR(area, 2 * (2 * 4 + 2 * 6 + 4 * 6), 1e-9); // faces 2x4, 2x6, 4x6, twice each
}

TEST(MitsubaXmlShapes, SpheresMeshesAndWhatHasNoEquivalent) {
    json s = translate("<shape type=\"sphere\"><point name=\"center\" value=\"0, 1, 0\"/><float name=\"radius\" value=\"0.5\"/>"
                       "<transform name=\"to_world\"><scale value=\"3\"/><translate y=\"1\"/></transform></shape>").scene["shapes"][0];
    expectVector(s["center"], 0, 4, 0);
    EXPECT_NEAR(s["radius"].get<double>(), 1.5, 1e-12);
    json mesh = translate("<shape type=\"obj\"><string name=\"filename\" value=\"meshes/bunny.obj\"/><boolean name=\"face_normals\" value=\"false\"/>"
                          "<transform name=\"to_world\"><translate value=\"1, 2, 3\"/></transform></shape>").scene["shapes"][0];
    EXPECT_EQ(mesh["type"], "mesh");
    EXPECT_EQ(mesh["file"], "meshes/bunny.obj");
    EXPECT_EQ(mesh["face_normals"], false);
    EXPECT_EQ(mesh["transform"]["matrix"], json({1, 0, 0, 1, 0, 1, 0, 2, 0, 0, 1, 3, 0, 0, 0, 1}));
    EXPECT_EQ(translate("<shape type=\"ply\"><string name=\"filename\" value=\"a.ply\"/></shape>").scene["shapes"][0]["file"], "a.ply");
    expectRefusedAt("<shape type=\"sphere\"/>\n<shape type=\"serialized\"><string name=\"filename\" value=\"a.serialized\"/></shape>",
                    "<shape type=\"serialized\"", "serialized meshes");
    expectRefusedAt("<shape type=\"sphere\"/>\n<shape type=\"disk\"/>", "<shape type=\"disk\"", "ppmcl has no disks");
    Translated disk = translate("<shape type=\"disk\"><emitter type=\"area\"><rgb name=\"radiance\" value=\"2\"/></emitter></shape>", true);
    json square = disk.scene["shapes"][0];
    EXPECT_NEAR(glm::length(glm::cross(vec(square["edge1"]), vec(square["edge2"]))), M_PI, 1e-12); // the disk's area
    expectVector(square["emission"], 2, 2, 2);
    EXPECT_NE(disk.notes.find("approximated: a disk"), std::string::npos) << disk.notes;
    expectRefusedAt("<shape type=\"sphere\">\n<bsdf type=\"diffuse\"/><bsdf type=\"diffuse\"/></shape>", "<bsdf", "a second <bsdf>");
}

TEST(MitsubaXmlBsdfs, DiffuseAndTextures) {
    json diffuse = material("<bsdf type=\"diffuse\"><rgb name=\"reflectance\" value=\"0.1, 0.2, 0.3\"/></bsdf>");
    EXPECT_EQ(diffuse, json({{"type", "diffuse"}, {"albedo", {0.1, 0.2, 0.3}}}));
    EXPECT_EQ(material("<bsdf type=\"diffuse\"/>")["albedo"], json({0.5, 0.5, 0.5})); // Mitsuba's default
    json checkerboard = material("<bsdf type=\"diffuse\"><texture type=\"checkerboard\" name=\"reflectance\"><rgb name=\"color0\" value=\"0.9\"/>"
                                 "<rgb name=\"color1\" value=\"0.1\"/><transform name=\"to_uv\"><scale x=\"3\" y=\"3\"/></transform></texture></bsdf>");
    EXPECT_EQ(checkerboard["albedo"], json({{"checkerboard", {{"color0", {0.9, 0.9, 0.9}}, {"color1", {0.1, 0.1, 0.1}}, {"scale", 6.0}}}}));
    // A texture declared at the top with an id, used by <ref name="reflectance">.
    Translated referenced = translate("<texture type=\"bitmap\" id=\"wood\"><string name=\"filename\" value=\"wood.png\"/></texture>\n"
                                      "<shape type=\"sphere\"><bsdf type=\"diffuse\"><ref name=\"reflectance\" id=\"wood\"/></bsdf></shape>");
    // Mitsuba's image v = 0 is the top row, ppmcl's the bottom: v's scale changes sign.
    EXPECT_EQ(referenced.scene["materials"].begin().value()["albedo"], json({{"texture", "wood.png"}, {"scale", {1.0, -1.0}}}));
    json scaled = material("<bsdf type=\"diffuse\"><texture type=\"bitmap\" name=\"reflectance\"><string name=\"filename\" value=\"wood.png\"/>"
                           "<transform name=\"to_uv\"><scale x=\"3\" y=\"2.5\"/></transform></texture></bsdf>");
    EXPECT_EQ(scaled["albedo"], json({{"texture", "wood.png"}, {"scale", {3.0, -2.5}}}));
    expectRefusedAt("<shape type=\"sphere\"><bsdf type=\"diffuse\"><texture type=\"bitmap\" name=\"reflectance\">\n"
                    "<string name=\"filename\" value=\"wood.png\"/><transform name=\"to_uv\"><translate x=\"0.5\"/></transform></texture></bsdf></shape>",
                    "<transform name=\"to_uv\"", "other than a scale of u and v");
    expectRefusedAt("<shape type=\"sphere\"><bsdf type=\"diffuse\"><texture type=\"checkerboard\" name=\"reflectance\">\n"
                    "<transform name=\"to_uv\"><rotate z=\"1\" angle=\"10\"/></transform></texture></bsdf></shape>",
                    "<transform name=\"to_uv\"", "one uniform positive scale");
    expectRefusedAt("<shape type=\"sphere\"><bsdf type=\"diffuse\">\n<texture type=\"noise\" name=\"reflectance\"/></bsdf></shape>",
                    "<texture", "texture type noise");
}

TEST(MitsubaXmlBsdfs, DielectricsWithNamedIndices) {
    json glass = material("<bsdf type=\"dielectric\"/>"); // Mitsuba's defaults: bk7 in air
    EXPECT_EQ(glass["type"], "dielectric");
    EXPECT_DOUBLE_EQ(glass["ior"].get<double>(), 1.5046 / 1.000277);
    json water = material("<bsdf type=\"dielectric\"><string name=\"int_ior\" value=\"Water\"/><float name=\"ext_ior\" value=\"1\"/>"
                          "<rgb name=\"specular_transmittance\" value=\"0.5, 0.6, 0.7\"/></bsdf>");
    EXPECT_DOUBLE_EQ(water["ior"].get<double>(), 1.3330);
    EXPECT_EQ(water["tint"], json({0.5, 0.6, 0.7}));
    EXPECT_DOUBLE_EQ(material("<bsdf type=\"dielectric\"><string name=\"int_ior\" value=\"diamond\"/>"
                              "<string name=\"ext_ior\" value=\"water\"/></bsdf>")["ior"].get<double>(), 2.419 / 1.3330);
    expectRefusedAt("<shape type=\"sphere\"><bsdf type=\"dielectric\">\n<string name=\"int_ior\" value=\"glass\"/></bsdf></shape>",
                    "<string", "unknown index of refraction \"glass\"");
    json rough = material("<bsdf type=\"roughdielectric\"><string name=\"distribution\" value=\"ggx\"/><float name=\"alpha\" value=\"0.2\"/></bsdf>");
    EXPECT_EQ(rough["roughness"], 0.2);
    // Mitsuba's default distribution is Beckmann: refused, or GGX of the same alpha.
    expectRefusedAt("<shape type=\"sphere\">\n<bsdf type=\"roughdielectric\"/></shape>", "<bsdf", "Beckmann");
    std::string notes;
    EXPECT_EQ(material("<bsdf type=\"roughdielectric\"/>", true, &notes)["roughness"], 0.1);
    EXPECT_NE(notes.find("approximated: the Beckmann distribution"), std::string::npos) << notes;
    expectRefusedAt("<shape type=\"sphere\">\n<bsdf type=\"thindielectric\"/></shape>", "<bsdf", "thindielectric");
    EXPECT_EQ(material("<bsdf type=\"thindielectric\"/>", true)["type"], "dielectric");
    expectRefusedAt("<shape type=\"sphere\"><bsdf type=\"dielectric\">\n<rgb name=\"specular_reflectance\" value=\"0.5\"/></bsdf></shape>",
                    "<rgb", "specular_reflectance other than 1");
}

TEST(MitsubaXmlBsdfs, ConductorsPlasticsAndTwosided) {
    EXPECT_EQ(material("<bsdf type=\"conductor\"><string name=\"material\" value=\"Au\"/></bsdf>"), json({{"type", "conductor"}, {"metal", "Au"}}));
    EXPECT_EQ(material("<bsdf type=\"conductor\"/>"), json({{"type", "conductor"}})); // Mitsuba's "none": a perfect mirror
    json indexed = material("<bsdf type=\"roughconductor\"><string name=\"distribution\" value=\"ggx\"/><rgb name=\"eta\" value=\"0.2, 0.9, 1.1\"/>"
                            "<rgb name=\"k\" value=\"3.9, 2.4, 2.1\"/><rgb name=\"specular_reflectance\" value=\"0.9\"/>"
                            "<float name=\"alpha_u\" value=\"0.3\"/><float name=\"alpha_v\" value=\"0.3\"/></bsdf>");
    EXPECT_EQ(indexed, json({{"type", "conductor"}, {"eta", {0.2, 0.9, 1.1}}, {"k", {3.9, 2.4, 2.1}}, {"reflectance", {0.9, 0.9, 0.9}}, {"roughness", 0.3}}));
    expectRefusedAt("<shape type=\"sphere\"><bsdf type=\"conductor\">\n<string name=\"material\" value=\"Cr\"/></bsdf></shape>", "<string",
                    "conductor material \"Cr\"");
    expectRefusedAt("<shape type=\"sphere\"><bsdf type=\"roughconductor\"><string name=\"distribution\" value=\"ggx\"/>\n"
                    "<float name=\"alpha_u\" value=\"0.1\"/><float name=\"alpha_v\" value=\"0.4\"/></bsdf></shape>",
                    "<float name=\"alpha_u\"", "anisotropic");
    EXPECT_NEAR(material("<bsdf type=\"roughconductor\"><string name=\"distribution\" value=\"ggx\"/><float name=\"alpha_u\" value=\"0.1\"/>"
                         "<float name=\"alpha_v\" value=\"0.4\"/></bsdf>", true)["roughness"].get<double>(), 0.2, 1e-12);
    json plastic = material("<bsdf type=\"plastic\"><rgb name=\"diffuse_reflectance\" value=\"0.1, 0.2, 0.3\"/><float name=\"int_ior\" value=\"1.6\"/>"
                            "<float name=\"ext_ior\" value=\"1\"/></bsdf>");
    EXPECT_EQ(plastic, json({{"type", "plastic"}, {"albedo", {0.1, 0.2, 0.3}}, {"ior", 1.6}}));
    EXPECT_EQ(material("<bsdf type=\"plastic\"><rgb name=\"specular_reflectance\" value=\"0.8, 0.7, 0.6\"/></bsdf>")["specular_reflectance"],
              json({0.8, 0.7, 0.6}));
    json defaults = material("<bsdf type=\"plastic\"/>");
    EXPECT_DOUBLE_EQ(defaults["ior"].get<double>(), 1.49 / 1.000277); // polypropylene in air
    // ppmcl's plastic is smooth: a rough one is refused, or made smooth under --approximate.
    const std::string rough = "<bsdf type=\"roughplastic\"><string name=\"distribution\" value=\"ggx\"/><float name=\"alpha\" value=\"0.25\"/></bsdf>";
    EXPECT_THROW(material(rough), SceneError);
    std::string substitutions;
    json smooth = material(rough, true, &substitutions);
    EXPECT_EQ(smooth["type"], "plastic");
    EXPECT_FALSE(smooth.contains("roughness"));
    EXPECT_NE(substitutions.find("roughplastic"), std::string::npos) << substitutions;
    // twosided: ppmcl's diffuse is two-sided already; around anything else it is noted.
    std::string notes;
    EXPECT_EQ(material("<bsdf type=\"twosided\"><bsdf type=\"diffuse\"/></bsdf>", false, &notes)["type"], "diffuse");
    EXPECT_EQ(notes, "");
    EXPECT_EQ(material("<bsdf type=\"twosided\"><bsdf type=\"conductor\"/></bsdf>", false, &notes)["type"], "conductor");
    EXPECT_NE(notes.find("<twosided> around a conductor"), std::string::npos) << notes;
    expectRefusedAt("<shape type=\"sphere\">\n<bsdf type=\"principled\"/></shape>", "<bsdf", "BSDF type principled");
}

TEST(MitsubaXmlEmitters, LightsMapWithTheirUnits) {
    Translated t = translate(
        "<shape type=\"sphere\"/>"
        "<emitter type=\"point\"><point name=\"position\" value=\"1, 2, 3\"/><rgb name=\"intensity\" value=\"10, 20, 30\"/></emitter>"
        "<emitter type=\"point\"><transform name=\"to_world\"><translate value=\"4, 5, 6\"/></transform></emitter>"
        "<emitter type=\"spot\"><transform name=\"to_world\"><lookat origin=\"0, 5, 0\" target=\"0, 0, 0\" up=\"1, 0, 0\"/></transform>"
        "<rgb name=\"intensity\" value=\"50\"/><float name=\"cutoff_angle\" value=\"30\"/></emitter>"
        "<emitter type=\"directional\"><vector name=\"direction\" value=\"0, -2, 0\"/><rgb name=\"irradiance\" value=\"3\"/></emitter>"
        "<emitter type=\"directional\"><transform name=\"to_world\"><rotate x=\"1\" angle=\"90\"/></transform></emitter>"
        "<emitter type=\"constant\"><rgb name=\"radiance\" value=\"0.5\"/></emitter>"
        "<emitter type=\"envmap\"><string name=\"filename\" value=\"sky.exr\"/><float name=\"scale\" value=\"2\"/></emitter>");
    const json& l = t.scene["lights"];
    ASSERT_EQ(l.size(), 7u);
    EXPECT_EQ(l[0], json({{"type", "point"}, {"position", {1, 2, 3}}, {"intensity", {10, 20, 30}}}));
    EXPECT_EQ(l[1]["position"], json({4, 5, 6}));
    EXPECT_EQ(l[1]["intensity"], json({1, 1, 1})); // Mitsuba's default
    EXPECT_EQ(l[2]["type"], "spot");
    expectVector(l[2]["position"], 0, 5, 0);
    expectVector(l[2]["direction"], 0, -1, 0); // the spot's local +z
    EXPECT_EQ(l[2]["cutoff_angle"], 30);
    EXPECT_EQ(l[2]["beam_width"], 22.5); // Mitsuba's default: 3/4 of the cutoff
    EXPECT_EQ(l[3], json({{"type", "directional"}, {"direction", {0, -1, 0}}, {"irradiance", {3, 3, 3}}}));
    expectVector(l[4]["direction"], 0, -1, 0); // +z turned 90 degrees about x
    EXPECT_EQ(l[5], json({{"type", "environment"}, {"radiance", {0.5, 0.5, 0.5}}}));
    EXPECT_EQ(l[6], json({{"type", "environment"}, {"file", "sky.exr"}, {"scale", 2.0}}));
    json lamp = translate("<shape type=\"rectangle\"><emitter type=\"area\"><rgb name=\"radiance\" value=\"17, 12, 4\"/></emitter></shape>"
                          "<shape type=\"obj\"><string name=\"filename\" value=\"m.obj\"/><emitter type=\"area\"><rgb name=\"radiance\" value=\"1\"/></emitter></shape>")
                    .scene["shapes"];
    EXPECT_EQ(lamp[0]["emission"], json({17, 12, 4}));
    EXPECT_EQ(lamp[1]["emission"], json({1, 1, 1}));
    expectRefusedAt("<shape type=\"sphere\"/>\n<emitter type=\"area\"/>", "<emitter", "outside a shape");
    expectRefusedAt("<shape type=\"sphere\">\n<emitter type=\"area\"/></shape>", "<emitter", "missing radiance");
    expectRefusedAt("<shape type=\"sphere\"/><emitter type=\"point\"><point name=\"position\" value=\"0,0,0\"/>\n"
                    "<transform name=\"to_world\"><translate x=\"1\"/></transform></emitter>", "<emitter", "both position and to_world");
}

TEST(MitsubaXmlApproximate, ListsEverySubstitutionWithItsLine) {
    std::string body = "<shape type=\"sphere\">\n<float name=\"size\" value=\"2\"/>\n<bsdf type=\"roughconductor\">\n"
                       "<string name=\"material\" value=\"W\"/></bsdf></shape>\n<shape type=\"disk\"/>";
    Translated t = translate(body, true, "approximate.xml");
    std::string file = (mitsubaDirectory() / "approximate.xml").string();
    std::string text = sceneText(body);
    for (const char* marker : {"<float name=\"size\"", "<string name=\"material\"", "<bsdf type=\"roughconductor\"", "<shape type=\"disk\""})
        EXPECT_NE(t.notes.find(file + ":" + std::to_string(lineOf(text, marker)) + ": "), std::string::npos) << marker << "\n" << t.notes;
    size_t lines = std::count(t.notes.begin(), t.notes.end(), '\n');
    EXPECT_EQ(lines, 4u) << t.notes; // size ignored, W, Beckmann, the disk
    EXPECT_EQ(t.scene["shapes"].size(), 2u);
}

} // namespace
