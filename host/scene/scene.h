// The scene model: what a scene file describes, already in the layout the device reads.
// Everything here has been validated by the loader; nothing downstream re-checks input.
#pragma once
#include <glm/glm.hpp>

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "accel/kdtree.h"
#include "kernels/shared/camera.h"
#include "kernels/shared/types.h"
#include "util/errors.h"

namespace ppmcl {

enum class UpdateRule { PerPhoton, Batch };
enum class CountingRule { Alpha, Unit };
enum class DirectLight { Photons, Rays };
// Fixed: the thesis' one eye pass through pixel centres. Stochastic: SPPM, a new eye pass per
// iteration (a new point in each pixel, one branch at glass), statistics per pixel.
enum class EyeMode { Fixed, Stochastic };

const char* toString(UpdateRule rule);
const char* toString(CountingRule rule);
const char* toString(DirectLight mode);
const char* toString(EyeMode mode);

// Work a scene doesn't need, skipped by default; `--no-skip[=NAME]` turns it back on so its
// effect can be measured. None of them changes the image beyond the noise.
struct Skips {
    bool refit = true;          // refit the kd-tree to the current radii between batches
    bool photonPass = true;     // no photon pass where no light can bounce (direct by rays only)
    bool zeroWeight = true;     // no HitPoints whose weight is zero (black surfaces)
    bool programCache = true;   // reuse built kernel binaries from disk
    bool guiding = true;        // point lights emit only toward the box of all geometry
    bool causticGuiding = true; // point lights send a share of photons toward mirrors and glass
    bool facingAway = true;     // no HitPoints on sides that no light, direct or bounced, can reach

    static Skips none() { return Skips{false, false, false, false, false, false, false}; }
};

// Auxiliary images (AOVs) for denoisers, at the first surface an eye path would leave a HitPoint
// on (kernels/auxiliary.cl): the path weight times its reflectance, its shading normal, the
// path length to it.
constexpr unsigned AUXILIARY_ALBEDO = 1, AUXILIARY_NORMAL = 2, AUXILIARY_DEPTH = 4;

struct RenderSettings {
    uint64_t photons = 10'000'000;
    double alpha = 0.5;
    double initialRadius = 0;      // R0 in scene units; 0: auto, radiusFootprints pixel footprints
    double radiusFootprints = 4;   // measured best on sphere and sphere-clear (docs/benchmarks.md)
    EyeMode eye = EyeMode::Stochastic;
    int maxDepth = 10;
    uint64_t batch = 0;            // photons per batch (an SPPM iteration's); 0: auto, see resolvedBatch
    uint64_t seed = 1;
    // Where this render starts in the seed's random streams: 0 for a whole render. A farm's
    // share (`render --part`, host/cli/farm_part.h) starts further on, so that no two shares
    // trace the same photon (photon index -> stream) or the same eye pass or shadow sample.
    uint64_t firstPhoton = 0;
    uint32_t firstSample = 0; // the first eye pass's (SPPM iteration's) and shadow sample's number
    UpdateRule update = UpdateRule::PerPhoton;
    CountingRule counting = CountingRule::Unit;
    DirectLight direct = DirectLight::Rays; // measured: far less error per second (docs/benchmarks.md)
    double timeLimitSeconds = 0; // 0: no limit
    double haltNoise = 0;        // stop once the estimated relMSE is below this (film/noise_estimate.h); 0: never
    int directSamplesPerBatch = 4; // shadow rays per HitPoint per step (Renderer::step) for area lights
    bool deposits = true;          // false: photons are traced but update nothing (throughput runs)
    int workGroupSize = 64;        // 0: the driver's choice (PoCL then compiles a variant per launch size)
    bool doubleSums = true;        // batch sums in double where the device can (else float)
    bool updateLocks = true;       // where takesUpdateLocks allows (PoCL on x86), update HitPoints under a lock word
    unsigned auxiliaryImages = 0;  // AUXILIARY_* bits: the AOVs snapshots carry as layers (render --aov)
    double causticBoost = 4;       // photon density toward mirrors and glass over elsewhere (caustic guiding)
    // The HitPoint tree's split (render --kd-split); none: the median for a fixed eye pass,
    // stochasticTreeSplit's choice for each stochastic one.
    std::optional<HitPointTreeSplit> treeSplit;
    Skips skips;
};

// Auto batch: 1M photons per batch for the fixed eye pass (its batches only pace the
// refits); for the stochastic one, kPhotonsPerPixel photons per pixel per iteration, which
// keeps the eye pass's share of the time about the same at any resolution.
constexpr double kPhotonsPerPixel = 1.0;
uint64_t resolvedBatch(const RenderSettings& settings, int width, int height);

// "0.05" or "auto (2 pixel footprints)", for figures and `ppmcl info`.
std::string describeInitialRadius(const RenderSettings& settings);

struct CameraSpec {
    glm::vec3 eye{0, 0, 0}, lookAt{0, 0, -1}, up{0, 1, 0};
    float fovY = 40;
    int width = 640, height = 480;
    int filter = FILTER_BOX;  // FILTER_* of kernels/shared/camera.h
    float apertureRadius = 0; // 0: a pinhole
    float focusDistance = 0;  // along the view direction; 0: the distance from eye to lookAt
};

// An axis-aligned box; empty (lo > hi) until something grows it.
struct Bounds {
    glm::vec3 lo{INFINITY}, hi{-INFINITY};
    void grow(glm::vec3 p) { lo = glm::min(lo, p); hi = glm::max(hi, p); }
    void grow(const Bounds& b) { lo = glm::min(lo, b.lo); hi = glm::max(hi, b.hi); }
    bool empty() const { return lo.x > hi.x; }
};

// The exact box of a sphere, quad or triangle.
Bounds primitiveBounds(const Primitive& p);

struct Sphere {
    glm::dvec3 centre;
    double radius;
};

// The bounding sphere of all primitives' box, a little enlarged so that float rounding of its
// centre and radius cannot cut a corner off the box: where far point lights aim their photons
// and what a directional light's disc of photons covers.
Sphere geometryBoundingSphere(const std::vector<Primitive>& primitives);
float4 sphereOf(const Sphere& s); // as a Light's sceneSphere: xyz centre, w radius
// Directional and environment lights: from infinitely far, their photons start on a disc
// covering the scene's bounding sphere (Light.sceneSphere), and they have no position.
bool isDistantLight(const Light& l);
// A diffuse material black at every point: its albedo, or both colours of its checkerboard.
bool isBlackDiffuse(const Material& m);

// A mesh that instances place copies of (Instance, kernels/shared/types.h): its triangles in
// its file's coordinates, kept once however many copies there are.
struct InstancedMesh {
    std::string name;
    std::vector<Primitive> triangles;
    Bounds bounds; // of the triangles, in the mesh's coordinates
};

struct Scene {
    std::string path; // the file it came from, for messages
    CameraSpec camera;
    std::vector<std::string> materialNames;
    std::vector<Material> materials;
    std::vector<Primitive> primitives; // of the scene's top level: an instance is one PRIMITIVE_INSTANCE
    std::vector<InstancedMesh> instancedMeshes;
    std::vector<Instance> instances; // PRIMITIVE_INSTANCE's attributes index them
    std::vector<Light> lights; // selectCdf/selectProbability filled in by the loader
    std::vector<EmitterTriangle> emitterTriangles; // of the emitting meshes (Light.firstTriangle)
    std::vector<TriangleUv> triangleUvs;           // of textured meshes' triangles (Primitive.attributes)
    std::vector<TextureImage> textureImages;       // Material.image
    std::vector<float4> texels;                    // linear RGB of every image, one after another
    std::vector<std::string> textureFiles;         // textureImages' files, so that each is read once
    RenderSettings render;

    glm::vec3 boundsLo{0}, boundsHi{0}; // of all geometry and lights
    float extent() const { return glm::length(boundsHi - boundsLo); }

    bool hasPrimitive(int type) const;
    bool hasMaterial(int type) const;
    bool hasTexture() const; // a shape's material has a textured albedo (a checkerboard)
    bool hasLight(int type) const;
    bool hasAreaLight() const; // lights whose direct light needs several shadow samples (area lights, an environment)
    bool hasEmittingShape() const; // a sphere or quad of the scene that emits (Light::isShape)
    int triangleCount() const; // drawn: an instanced mesh's count once per instance
    // Triangles held: an instanced mesh's once, however many instances place it.
    size_t storedTriangleCount() const;
    bool hasSmoothShading() const; // a triangle, of the scene or of an instanced mesh, has vertex normals
    // True if light leaving any surface can reach another: false only for specular-free
    // scenes whose surfaces all lie in one plane, or that are one sphere lit from outside
    // (nothing there can light anything else).
    bool canInterreflect() const;
};

// The device's view of the camera (rays by cameraRay, kernels/shared/camera.h): row 0 at the
// top, right = normalize(forward x up), so world +x is on the image's right when looking down -z.
Camera makeCamera(const CameraSpec& spec);

// Light selection probabilities in proportion to mean power over RGB; recomputes bounds;
// no emission guiding (host/scene/emission_guide.h adds it).
void finalizeScene(Scene& scene);

// Light choice for emission: selectProbability in proportion to `weights` (one per light),
// selectCdf their running sum. finalizeScene weighs by power, guideEmission by the power sent
// into the directions it samples.
void selectLightsByWeight(std::vector<Light>& lights, const std::vector<double>& weights);

} // namespace ppmcl
