// Mitsuba 3 XML scenes translated into ppmcl's JSON scene (docs/mitsuba-xml.md), which the
// JSON loader then checks as any other: `ppmcl convert` writes the same translation out.
#pragma once
#include <nlohmann/json.hpp>
#include <string>

#include "scene/scene_loader.h"

namespace ppmcl::mitsuba {

// A path ending in .xml (any case).
bool isMitsubaXml(const std::string& path);

// The JSON scene; throws SceneError "FILE:LINE: <element>: ..." for what ppmcl cannot render
// (unless options.approximate) or what is malformed. File names stay relative to `path`'s directory.
nlohmann::json translateMitsubaXml(const std::string& path, const SceneLoadOptions& options);

// A valid JSON scene read from `path`, as Mitsuba 3 XML to be written to `output` (file names
// rewritten for its directory), where it maps: sphere lights and sun discs are refused (options.approximate:
// left out, listed on options.notes); render settings other than max_depth and seed are noted.
// Diffuse materials become twosided, quads rectangles.
std::string writeMitsubaXml(nlohmann::json scene, const std::string& path, const std::string& output,
                            const SceneLoadOptions& options);

// Rewrites the scene's relative file names (meshes, textures, environment images), relative to
// directory `from`, to be relative to directory `to`: for a JSON file written elsewhere.
void rebaseFiles(nlohmann::json& scene, const std::string& from, const std::string& to);

} // namespace ppmcl::mitsuba
