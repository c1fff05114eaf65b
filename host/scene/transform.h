// A shape's "transform" (docs/scene-format.md): translations, rotations, scales and 4x4 matrices
// composed in double into one affine map from the shape's own coordinates to the scene's.
#pragma once
#include <glm/glm.hpp>
#include <optional>

namespace ppmcl::scene_file {

class Field;

// {"matrix": [16 numbers, row by row]}, one of {"translate"|"rotate"|"scale"|"matrix": ...}, or a
// list of those applied in order: the first to the points first (M_last * ... * M_first), as
// Mitsuba composes the elements of a to_world. Fails at the element's field for anything
// malformed, singular or projective.
glm::dmat4 parseTransform(const Field& transform);

glm::dvec3 transformPoint(const glm::dmat4& toWorld, glm::dvec3 p);
glm::dvec3 transformVector(const glm::dmat4& toWorld, glm::dvec3 v);

// The factor by which a rotation (or mirroring) and uniform scale multiplies every length;
// fails at `transform` for a non-uniform scale or a shear, which would not keep a sphere one.
double uniformScale(const glm::dmat4& toWorld, const Field& transform);
// The same factor, or nothing for a non-uniform scale or a shear.
std::optional<double> uniformScaleFactor(const glm::dmat4& toWorld);

// Right-handed rotation by `degrees` about a non-zero `axis` (any length), exact at multiples of 90.
glm::dmat4 rotation(glm::dvec3 axis, double degrees);

// Rounded to float for the renderer; a component beyond float's range, or NaN from an
// overflow, becomes infinite, so that the range checks after it refuse it.
glm::vec3 roundToFloat(glm::dvec3 v);

} // namespace ppmcl::scene_file
