// A loaded scene as bytes and back: rank 0 of a distributed render reads the scene (and its
// meshes and textures) and sends the other processes this, so only one process needs the files.
#pragma once
#include <vector>

#include "scene/scene.h"

namespace ppmcl {

std::vector<unsigned char> sceneToBytes(const Scene& scene);
Scene sceneFromBytes(const std::vector<unsigned char>& bytes);

} // namespace ppmcl
