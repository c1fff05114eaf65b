#include "scene/mitsuba/xml_transform.h"

#include <cmath>

#include "scene/transform.h"

namespace ppmcl::mitsuba {

glm::dvec3 readVector(const XmlScene& scene, pugi::xml_node element, const std::vector<std::string>& attributes,
                      std::optional<double> missing) {
    std::vector<std::string> allowed = attributes;
    for (const char* a : {"value", "x", "y", "z"}) allowed.push_back(a);
    requireAttributes(scene, element, {}, allowed);
    if (element.attribute("value")) {
        if (element.attribute("x") || element.attribute("y") || element.attribute("z"))
            scene.fail(element, "expected value or x, y, z, not both");
        std::vector<double> v = parseNumbers(scene, element, scene.attribute(element, "value"));
        if (v.size() == 1) return glm::dvec3(v[0]);
        if (v.size() != 3) scene.fail(element, "expected value of 1 or 3 numbers");
        return {v[0], v[1], v[2]};
    }
    glm::dvec3 out;
    const char* names[3] = {"x", "y", "z"};
    for (int k = 0; k < 3; ++k) {
        if (!element.attribute(names[k])) {
            if (!missing) scene.fail(element, std::string("missing ") + names[k] + "; expected x, y and z (or value)");
            out[k] = *missing;
            continue;
        }
        std::vector<double> v = parseNumbers(scene, element, scene.attribute(element, names[k]));
        if (v.size() != 1) scene.fail(element, std::string("expected one number in ") + names[k]);
        out[k] = v[0];
    }
    return out;
}

namespace {

glm::dvec3 vectorAttribute(const XmlScene& scene, pugi::xml_node element, const char* name) {
    std::vector<double> v = parseNumbers(scene, element, scene.attribute(element, name));
    if (v.size() != 3) scene.fail(element, std::string("expected ") + name + " as 3 numbers");
    return {v[0], v[1], v[2]};
}

// Mitsuba's look_at: +z along the view, +y up, +x = up x view (to the image's left).
glm::dmat4 lookAt(const XmlScene& scene, pugi::xml_node element, glm::dvec3& target) {
    requireAttributes(scene, element, {"origin", "target"}, {"up"});
    glm::dvec3 origin = vectorAttribute(scene, element, "origin");
    target = vectorAttribute(scene, element, "target");
    glm::dvec3 dir = target - origin;
    if (!(glm::length(dir) > 0)) scene.fail(element, "expected a target other than the origin");
    dir = glm::normalize(dir);
    glm::dvec3 up(0);
    if (element.attribute("up")) up = vectorAttribute(scene, element, "up");
    if (up == glm::dvec3(0)) {
        // Mitsuba's coordinate_system (Duff et al. 2017): the first tangent of the view.
        double sign = std::copysign(1.0, dir.z), a = -1 / (sign + dir.z), b = dir.x * dir.y * a;
        up = {1 + sign * dir.x * dir.x * a, sign * b, -sign * dir.x};
    }
    glm::dvec3 left = glm::cross(glm::normalize(up), dir);
    if (!(glm::length(left) > 1e-9)) scene.fail(element, "expected an up not parallel to the view (target - origin)");
    left = glm::normalize(left);
    glm::dvec3 newUp = glm::cross(dir, left);
    glm::dmat4 m(1.0);
    m[0] = glm::dvec4(left, 0);
    m[1] = glm::dvec4(newUp, 0);
    m[2] = glm::dvec4(dir, 0);
    m[3] = glm::dvec4(origin, 1);
    return m;
}

glm::dmat4 matrix(const XmlScene& scene, pugi::xml_node element) {
    requireAttributes(scene, element, {"value"});
    std::vector<double> v = parseNumbers(scene, element, scene.attribute(element, "value"));
    if (v.size() != 16 && v.size() != 9) scene.fail(element, "expected 16 numbers (a 4x4 matrix row by row) or 9 (3x3)");
    int n = v.size() == 16 ? 4 : 3;
    glm::dmat4 m(1.0);
    for (int row = 0; row < n; ++row)
        for (int column = 0; column < n; ++column) m[column][row] = v[n * row + column]; // glm is column-major
    if (m[0][3] != 0 || m[1][3] != 0 || m[2][3] != 0 || m[3][3] != 1)
        scene.fail(element, "expected a last row of 0 0 0 1 (an affine transform: no projection)");
    return m;
}

} // namespace

XmlTransform parseTransform(const XmlScene& scene, pugi::xml_node transform) {
    requireAttributes(scene, transform, {"name"});
    XmlTransform out;
    int elements = 0;
    for (pugi::xml_node element : transform.children()) {
        if (element.type() == pugi::node_pcdata) scene.fail(transform, "text inside <transform>; expected only elements");
        if (element.type() != pugi::node_element) continue;
        ++elements;
        std::string tag = element.name();
        glm::dmat4 m(1.0);
        out.lookAtTarget.reset();
        if (tag == "translate") {
            m[3] = glm::dvec4(readVector(scene, element, {}, 0.0), 1);
        } else if (tag == "scale") {
            glm::dvec3 s = readVector(scene, element, {}, 1.0);
            for (int k = 0; k < 3; ++k) {
                if (s[k] == 0) scene.fail(element, "expected non-zero scale factors (a zero flattens the shape)");
                m[k][k] = s[k];
            }
        } else if (tag == "rotate") {
            glm::dvec3 axis = readVector(scene, element, {"angle"}, 0.0);
            if (axis == glm::dvec3(0)) scene.fail(element, "expected a non-zero axis (x, y, z or value)");
            std::vector<double> angle = parseNumbers(scene, element, scene.attribute(element, "angle"));
            if (angle.size() != 1) scene.fail(element, "expected angle, one number of degrees");
            m = scene_file::rotation(axis, angle[0]);
        } else if (tag == "lookat") {
            glm::dvec3 target;
            m = lookAt(scene, element, target);
            if (elements == 1) out.lookAtTarget = target;
        } else if (tag == "matrix") {
            m = matrix(scene, element);
        } else {
            scene.fail(element, "unknown element in <transform>; expected translate, rotate, scale, lookat or matrix");
        }
        out.matrix = m * out.matrix;
        if (elements > 1) out.lookAtTarget.reset();
        for (int c = 0; c < 4; ++c)
            for (int r = 0; r < 3; ++r)
                if (!std::isfinite(out.matrix[c][r])) scene.fail(element, "the transform overflows: expected finite entries");
    }
    if (std::fabs(glm::determinant(glm::dmat3(out.matrix))) == 0)
        scene.fail(transform, "a singular transform (it flattens space); expected an invertible one");
    return out;
}

json matrixToJson(const glm::dmat4& m) {
    json rows = json::array();
    for (int row = 0; row < 4; ++row)
        for (int column = 0; column < 4; ++column) rows.push_back(m[column][row]);
    return rows;
}

} // namespace ppmcl::mitsuba
