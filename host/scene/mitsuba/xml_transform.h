// Mitsuba's <transform> elements (translate, rotate, scale, lookat, matrix) composed as Mitsuba
// composes them: each element is applied after those before it (M = M_last ... M_first).
#pragma once
#include <optional>

#include "scene/mitsuba/xml_reader.h"

namespace ppmcl::mitsuba {

// Fails at the element for anything malformed (a zero axis, a lookat along its up, a matrix
// of other than 9 or 16 numbers, a transform that is not finite or flattens space).
XmlTransform parseTransform(const XmlScene& scene, pugi::xml_node transform);

// value="x, y, z" (or one value for all three) or x=, y=, z= attributes; a missing component is
// `missing`, or an error without one. `attributes` are the element's other allowed attributes.
glm::dvec3 readVector(const XmlScene& scene, pugi::xml_node element, const std::vector<std::string>& attributes,
                      std::optional<double> missing);

// The 16 entries row by row, as ppmcl's {"matrix": [...]} takes them.
json matrixToJson(const glm::dmat4& m);

} // namespace ppmcl::mitsuba
