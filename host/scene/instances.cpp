// Instances: copies of one mesh placed by their own transforms, the mesh's triangles kept once
// (Scene::instancedMeshes) and each copy one PRIMITIVE_INSTANCE box in the scene's top level.
#include <algorithm>
#include <cmath>

#include "scene/scene_fields.h"
#include "scene/transform.h"

namespace ppmcl::scene_file {

namespace {

// The rows (xyz: the linear part's row, w: the translation) of an affine map, in float.
void affineRows(const glm::dmat4& m, float4 rows[3]) {
    for (int r = 0; r < 3; ++r) rows[r] = float4{float(m[0][r]), float(m[1][r]), float(m[2][r]), float(m[3][r])};
}

} // namespace

void placeInstance(Scene& scene, int mesh, const glm::dmat4& toWorld, const Field& placement) {
    const InstancedMesh& instanced = scene.instancedMeshes[size_t(mesh)];
    Instance instance{};
    affineRows(toWorld, instance.toWorld);
    affineRows(glm::inverse(toWorld), instance.toObject);
    instance.mesh = mesh;
    instance.root = -1; // the scene's tree sets it
    // The copy's world box: its mesh box's corners, moved.
    Bounds world;
    for (int corner = 0; corner < 8; ++corner) {
        glm::dvec3 p((corner & 1) ? instanced.bounds.hi.x : instanced.bounds.lo.x, (corner & 2) ? instanced.bounds.hi.y : instanced.bounds.lo.y,
                     (corner & 4) ? instanced.bounds.hi.z : instanced.bounds.lo.z);
        world.grow(roundToFloat(transformPoint(toWorld, p)));
    }
    if (!(std::max({std::fabs(world.lo.x), std::fabs(world.lo.y), std::fabs(world.lo.z), std::fabs(world.hi.x), std::fabs(world.hi.y),
                    std::fabs(world.hi.z)}) <= kMaxCoordinate))
        placement.fail("a placement that keeps the mesh within +-1e15 (squared distances would overflow float)");
    Primitive proxy{};
    proxy.type = PRIMITIVE_INSTANCE;
    proxy.material = instanced.triangles.front().material;
    proxy.a = float4{world.lo.x, world.lo.y, world.lo.z, 0};
    proxy.edge1 = float4{world.hi.x, world.hi.y, world.hi.z, 0};
    proxy.attributes = int(scene.instances.size());
    scene.instances.push_back(instance);
    scene.primitives.push_back(proxy);
}

} // namespace ppmcl::scene_file
