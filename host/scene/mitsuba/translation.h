// The translation of one Mitsuba scene into ppmcl's JSON scene (docs/mitsuba-xml.md), shared by
// the files that map each kind of plugin: sensors, BSDFs, shapes and emitters.
#pragma once
#include <map>
#include <string>

#include "scene/mitsuba/xml_reader.h"

namespace ppmcl::mitsuba {

struct Translation {
    XmlScene& xml;
    json scene = json::object(); // ppmcl's scene as docs/scene-format.md defines it
    std::map<const void*, std::string> materialNames; // BSDF element -> its material, once translated

    explicit Translation(XmlScene& xml) : xml(xml) {}
};

// The camera, its film and pixel filter, and the sampler's seed (translate_sensor.cpp).
void translateSensor(Translation& t, pugi::xml_node sensor);
// max_depth onto render.max_depth (translate_sensor.cpp).
void translateIntegrator(Translation& t, pugi::xml_node integrator);
// A material for the BSDF, added to scene.materials once; its name (translate_bsdfs.cpp).
std::string translateBsdf(Translation& t, pugi::xml_node bsdf);
// Shapes, with their BSDF and area emitter (translate_shapes.cpp).
void translateShape(Translation& t, pugi::xml_node shape);
// Point, spot, directional and environment lights (translate_emitters.cpp).
void translateEmitter(Translation& t, pugi::xml_node emitter);
// An area emitter's radiance, for the shape that holds it (translate_emitters.cpp).
glm::dvec3 areaRadiance(Translation& t, pugi::xml_node emitter);

} // namespace ppmcl::mitsuba
