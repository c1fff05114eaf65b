// Shapes: obj and ply (ppmcl meshes), sphere, rectangle and cube (ppmcl spheres and quads),
// each with its BSDF and area emitter; serialized and disk have no ppmcl equivalent.
#include <cmath>

#include "scene/mitsuba/translation.h"
#include "scene/mitsuba/xml_transform.h"
#include "scene/transform.h"

namespace ppmcl::mitsuba {
namespace {

using scene_file::transformPoint;
using scene_file::transformVector;

// A shape without a BSDF is Mitsuba's default: diffuse of reflectance 0.5 (an emitter too).
std::string defaultMaterial(Translation& t) {
    const char* name = "default diffuse";
    t.scene["materials"][name] = {{"type", "diffuse"}, {"albedo", toJson(glm::dvec3(0.5))}};
    return name;
}

// Mitsuba's rectangle [-1, 1]^2 in z = 0 with normal +z (and its cube's faces, disk's square)
// under to_world: a quad whose edge1 x edge2 is the transformed normal, which is the inverse
// transpose's, so a mirroring transform (negative determinant) swaps the edges; flip_normals too.
json quad(const glm::dmat4& toWorld, glm::dvec3 corner, glm::dvec3 edge1, glm::dvec3 edge2, bool flip) {
    glm::dvec3 e1 = transformVector(toWorld, edge1), e2 = transformVector(toWorld, edge2);
    if ((glm::determinant(glm::dmat3(toWorld)) < 0) != flip) std::swap(e1, e2);
    return {{"type", "quad"}, {"corner", toJson(transformPoint(toWorld, corner))}, {"edge1", toJson(e1)}, {"edge2", toJson(e2)}};
}

// The cube [-1, 1]^3: for each axis a and side s, the face at s e_a with edges along the two
// other axes (b, c with e_b x e_c = e_a), ordered so that edge1 x edge2 points out.
std::vector<json> cube(const glm::dmat4& toWorld, bool flip) {
    std::vector<json> faces;
    for (int a = 0; a < 3; ++a)
        for (double side : {-1.0, 1.0}) {
            glm::dvec3 ea(0), eb(0), ec(0);
            ea[a] = 1, eb[(a + 1) % 3] = 1, ec[(a + 2) % 3] = 1;
            glm::dvec3 corner = side * ea - eb - ec;
            glm::dvec3 e1 = 2.0 * eb, e2 = 2.0 * ec;
            if (side < 0) std::swap(e1, e2);
            faces.push_back(quad(toWorld, corner, e1, e2, flip));
        }
    return faces;
}

} // namespace

void translateShape(Translation& t, pugi::xml_node node) {
    Plugin shape(t.xml, node);
    std::string type = shape.type();
    std::vector<pugi::xml_node> bsdfs = shape.objects("bsdf");
    if (bsdfs.size() > 1) t.xml.fail(bsdfs[1], "a second <bsdf>; expected one per shape");
    std::vector<pugi::xml_node> emitters = shape.objects("emitter");
    if (emitters.size() > 1) t.xml.fail(emitters[1], "a second <emitter>; expected one per shape");
    XmlTransform toWorld = shape.transform("to_world").value_or(XmlTransform{});
    bool flip = shape.boolean("flip_normals").value_or(false);
    std::vector<json> shapes;
    if (type == "obj" || type == "ply") {
        std::optional<std::string> file = shape.string("filename");
        if (!file) t.xml.fail(node, "missing filename");
        json mesh = {{"type", "mesh"}, {"file", *file}};
        if (shape.has("to_world")) mesh["transform"] = {{"matrix", matrixToJson(toWorld.matrix)}};
        if (std::optional<bool> faceNormals = shape.boolean("face_normals")) mesh["face_normals"] = *faceNormals;
        // Every shape carries Mitsuba's own texture coordinates (a bitmap's translation turns
        // its v = 0 at the top row into ppmcl's at the bottom): Mitsuba flips an OBJ's v by
        // default (flip_tex_coords) and, as measured with Mitsuba 3.9, not a PLY's.
        if (shape.boolean("flip_tex_coords").value_or(type == "obj")) mesh["flip_tex_coords"] = true;
        if (flip) t.xml.approximate(shape.at("flip_normals"), "flip_normals on a mesh: ppmcl keeps the file's winding", "not flipped");
        shapes.push_back(mesh);
    } else if (type == "sphere") {
        glm::dvec3 centre = shape.point("center").value_or(glm::dvec3(0));
        double radius = shape.number("radius", 1);
        if (!(radius > 0)) t.xml.fail(shape.at("radius"), "expected a radius > 0");
        std::optional<double> scale = scene_file::uniformScaleFactor(toWorld.matrix);
        if (!scale) t.xml.fail(shape.at("to_world"), "a sphere's to_world with non-uniform scale or shear; ppmcl's spheres stay spheres");
        if (flip) t.xml.approximate(shape.at("flip_normals"), "flip_normals on a sphere: ppmcl's spheres face out", "facing out");
        shapes.push_back({{"type", "sphere"}, {"center", toJson(transformPoint(toWorld.matrix, centre))}, {"radius", radius * *scale}});
    } else if (type == "rectangle") {
        shapes.push_back(quad(toWorld.matrix, {-1, -1, 0}, {2, 0, 0}, {0, 2, 0}, flip));
    } else if (type == "cube") {
        shapes = cube(toWorld.matrix, flip);
    } else if (type == "disk") {
        // The square of the disk's area: the same emitted power and about the same shadow.
        double half = std::sqrt(M_PI) / 2;
        t.xml.approximate(node, "a disk: ppmcl has no disks", "a square of the same area (side sqrt(pi) in its local units)");
        shapes.push_back(quad(toWorld.matrix, {-half, -half, 0}, {2 * half, 0, 0}, {0, 2 * half, 0}, flip));
    } else {
        std::string known = type == "serialized" ? "serialized meshes (Mitsuba's own compressed format): convert it to .obj or .ply"
                                                 : "shape type " + type + ": ppmcl has obj, ply, sphere, rectangle and cube";
        t.xml.approximate(node, known, "the shape left out");
        return;
    }
    std::string material = bsdfs.empty() ? defaultMaterial(t) : translateBsdf(t, bsdfs[0]);
    std::optional<glm::dvec3> radiance;
    if (!emitters.empty()) radiance = areaRadiance(t, emitters[0]);
    shape.finish();
    for (json& s : shapes) {
        s["material"] = material;
        if (radiance) s["emission"] = toJson(*radiance);
        t.scene["shapes"].push_back(s);
    }
}

} // namespace ppmcl::mitsuba
