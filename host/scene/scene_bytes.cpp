#include "scene/scene_bytes.h"

#include <type_traits>

#include "util/bytes.h"

namespace ppmcl {
namespace {

static_assert(std::is_trivially_copyable_v<CameraSpec> && std::is_trivially_copyable_v<RenderSettings>,
              "sceneToBytes copies the camera and the settings whole");

void writeStrings(ByteWriter& out, const std::vector<std::string>& strings) {
    out.value(uint64_t(strings.size()));
    for (const std::string& s : strings) out.string(s);
}

std::vector<std::string> readStrings(ByteReader& in) {
    std::vector<std::string> strings(in.value<uint64_t>());
    for (std::string& s : strings) s = in.string();
    return strings;
}

} // namespace

std::vector<unsigned char> sceneToBytes(const Scene& scene) {
    ByteWriter out;
    out.string(scene.path);
    out.value(scene.camera);
    writeStrings(out, scene.materialNames);
    out.vector(scene.materials);
    out.vector(scene.primitives);
    out.value(uint64_t(scene.instancedMeshes.size()));
    for (const InstancedMesh& mesh : scene.instancedMeshes) {
        out.string(mesh.name);
        out.vector(mesh.triangles);
        out.value(mesh.bounds);
    }
    out.vector(scene.instances);
    out.vector(scene.lights);
    out.vector(scene.emitterTriangles);
    out.vector(scene.triangleUvs);
    out.vector(scene.textureImages);
    out.vector(scene.texels);
    writeStrings(out, scene.textureFiles);
    out.value(scene.render);
    out.value(scene.boundsLo);
    out.value(scene.boundsHi);
    return std::move(out.bytes);
}

Scene sceneFromBytes(const std::vector<unsigned char>& bytes) {
    ByteReader in(bytes);
    Scene scene;
    scene.path = in.string();
    scene.camera = in.value<CameraSpec>();
    scene.materialNames = readStrings(in);
    scene.materials = in.vector<Material>();
    scene.primitives = in.vector<Primitive>();
    scene.instancedMeshes.resize(in.value<uint64_t>());
    for (InstancedMesh& mesh : scene.instancedMeshes) {
        mesh.name = in.string();
        mesh.triangles = in.vector<Primitive>();
        mesh.bounds = in.value<Bounds>();
    }
    scene.instances = in.vector<Instance>();
    scene.lights = in.vector<Light>();
    scene.emitterTriangles = in.vector<EmitterTriangle>();
    scene.triangleUvs = in.vector<TriangleUv>();
    scene.textureImages = in.vector<TextureImage>();
    scene.texels = in.vector<float4>();
    scene.textureFiles = readStrings(in);
    scene.render = in.value<RenderSettings>();
    scene.boundsLo = in.value<glm::vec3>();
    scene.boundsHi = in.value<glm::vec3>();
    return scene;
}

} // namespace ppmcl
