#include "scene/transform.h"

#include <cmath>
#include <limits>
#include <optional>

#include "scene/scene_fields.h"

namespace ppmcl::scene_file {
namespace {

const char* const kTransformElements = "exactly one of translate, rotate, scale or matrix (a list applies several in order)";

// |det| of the linear part with each column scaled to unit length: 1 for a rotation or any
// scale, 0 for a matrix that flattens space. Normalising first keeps huge or tiny entries from
// overflowing or underflowing the determinant.
double flatness(const glm::dmat4& m) {
    glm::dmat3 unitColumns;
    for (int c = 0; c < 3; ++c) {
        glm::dvec3 column(m[c]);
        double largest = std::fmax(std::fabs(column.x), std::fmax(std::fabs(column.y), std::fabs(column.z)));
        if (!(largest > 0)) return 0;
        unitColumns[c] = glm::normalize(column / largest);
    }
    return std::fabs(glm::determinant(unitColumns));
}

// A shear this strong (columns within 1e-12 rad of a plane) is a flattening, not a shape.
constexpr double kMinFlatness = 1e-12;

glm::dmat4 parseMatrix(const Field& f) {
    const json& a = f.value();
    const char* expected = "an array of 16 finite numbers (a 4x4 matrix, row by row)";
    if (!a.is_array() || a.size() != 16) f.fail(expected);
    glm::dmat4 m;
    for (int row = 0; row < 4; ++row)
        for (int column = 0; column < 4; ++column) {
            const json& x = a[4 * row + column];
            if (!x.is_number() || !std::isfinite(x.get<double>())) f.fail(expected);
            m[column][row] = x.get<double>(); // glm is column-major
        }
    if (m[0][3] != 0 || m[1][3] != 0 || m[2][3] != 0 || m[3][3] != 1)
        f.fail("a last row of 0, 0, 0, 1 (an affine transform: no projection)");
    if (flatness(m) < kMinFlatness) f.fail("a non-singular matrix (this one flattens the shape)");
    return m;
}

// cos and sin of `degrees`, exact at multiples of 90 so that a quarter turn keeps an
// axis-aligned quad axis-aligned.
glm::dvec2 cosineSine(double degrees) {
    double quarters = degrees / 90;
    if (quarters == std::round(quarters)) {
        const glm::dvec2 exact[4] = {{1, 0}, {0, 1}, {-1, 0}, {0, -1}};
        return exact[((long long)quarters % 4 + 4) % 4];
    }
    double radians = degrees * M_PI / 180;
    return {std::cos(radians), std::sin(radians)};
}

// Right-handed, as Mitsuba's rotate: positive angles turn counter-clockwise seen from the
// axis' tip (Rodrigues' formula).
glm::dmat4 parseRotation(const Field& f) {
    f.requireObject({"axis", "angle"});
    if (!f.has("axis")) f.failMissing("axis", "an array of 3 numbers, not all 0");
    if (!f.has("angle")) f.failMissing("angle", "degrees in [-360, 360]");
    glm::dvec3 axis = f["axis"].dvec3();
    double largest = std::fmax(std::fabs(axis.x), std::fmax(std::fabs(axis.y), std::fabs(axis.z)));
    if (!(largest > 0)) f["axis"].fail("a non-zero axis");
    return rotation(axis, f["angle"].number(-360, 360, false, false));
}

} // namespace

glm::dmat4 rotation(glm::dvec3 axis, double degrees) {
    double largest = std::fmax(std::fabs(axis.x), std::fmax(std::fabs(axis.y), std::fabs(axis.z)));
    axis = glm::normalize(axis / largest);
    glm::dvec2 cs = cosineSine(degrees);
    double c = cs.x, s = cs.y;
    glm::dmat3 r;
    for (int column = 0; column < 3; ++column)
        for (int row = 0; row < 3; ++row)
            r[column][row] = (row == column ? c : 0) + (1 - c) * axis[row] * axis[column];
    // s [axis]x, the cross-product matrix
    r[1][0] -= s * axis.z, r[2][0] += s * axis.y;
    r[0][1] += s * axis.z, r[2][1] -= s * axis.x;
    r[0][2] -= s * axis.y, r[1][2] += s * axis.x;
    return glm::dmat4(r);
}

namespace {

glm::dmat4 parseScale(const Field& f) {
    const char* expected = "a non-zero number or 3 non-zero numbers (negative ones mirror)";
    glm::dvec3 factors;
    if (f.value().is_number()) factors = glm::dvec3(f.value().get<double>());
    else if (f.value().is_array()) factors = f.dvec3();
    else f.fail(expected);
    for (int k = 0; k < 3; ++k)
        if (!std::isfinite(factors[k]) || factors[k] == 0) f.fail(expected);
    glm::dmat4 m(1.0);
    for (int k = 0; k < 3; ++k) m[k][k] = factors[k];
    return m;
}

glm::dmat4 parseElement(const Field& element) {
    element.requireObject({"translate", "rotate", "scale", "matrix"});
    if (element.value().size() != 1) element.fail(kTransformElements);
    const std::string& key = element.value().begin().key();
    Field f = element[key.c_str()];
    if (key == "matrix") return parseMatrix(f);
    if (key == "rotate") return parseRotation(f);
    if (key == "scale") return parseScale(f);
    glm::dmat4 m(1.0);
    m[3] = glm::dvec4(f.dvec3(), 1);
    return m;
}

} // namespace

glm::dmat4 parseTransform(const Field& transform) {
    glm::dmat4 toWorld(1.0);
    if (transform.value().is_array()) {
        for (size_t i = 0; i < transform.value().size(); ++i) toWorld = parseElement(transform.at(i)) * toWorld;
    } else if (transform.value().is_object()) {
        toWorld = parseElement(transform);
    } else {
        transform.fail(std::string("an object holding ") + kTransformElements + ", or a list of such objects");
    }
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 3; ++r)
            if (!std::isfinite(toWorld[c][r])) transform.fail("a transform whose composite matrix stays finite");
    if (flatness(toWorld) < kMinFlatness) transform.fail("a non-singular transform (this one flattens the shape)");
    return toWorld;
}

glm::dvec3 transformPoint(const glm::dmat4& toWorld, glm::dvec3 p) { return glm::dvec3(toWorld * glm::dvec4(p, 1)); }
glm::dvec3 transformVector(const glm::dmat4& toWorld, glm::dvec3 v) { return glm::dvec3(toWorld * glm::dvec4(v, 0)); }

std::optional<double> uniformScaleFactor(const glm::dmat4& toWorld) {
    glm::dvec3 columns[3] = {glm::dvec3(toWorld[0]), glm::dvec3(toWorld[1]), glm::dvec3(toWorld[2])};
    double lengths[3], scale = 0;
    for (int k = 0; k < 3; ++k) scale += (lengths[k] = glm::length(columns[k])) / 3;
    // Written so that NaN (from an overflowing length) fails too.
    constexpr double tolerance = 1e-9;
    bool uniform = std::isfinite(scale);
    for (int k = 0; k < 3; ++k) {
        uniform &= std::fabs(lengths[k] - scale) <= tolerance * scale;
        uniform &= std::fabs(glm::dot(columns[k], columns[(k + 1) % 3])) <= tolerance * scale * scale;
    }
    if (!uniform) return std::nullopt;
    return scale;
}

double uniformScale(const glm::dmat4& toWorld, const Field& transform) {
    std::optional<double> scale = uniformScaleFactor(toWorld);
    if (!scale) transform.fail("a transform with uniform scale (a sphere stays a sphere)");
    return *scale;
}

glm::vec3 roundToFloat(glm::dvec3 v) {
    glm::vec3 rounded;
    for (int k = 0; k < 3; ++k)
        rounded[k] = std::fabs(v[k]) <= std::numeric_limits<float>::max() ? float(v[k]) : INFINITY;
    return rounded;
}

} // namespace ppmcl::scene_file
