#include "render/renderer.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <new>
#include <tuple>

#include "device/kernel_launch.h"
#include "device/kernel_options.h"
#include "kernels/shared/estimator.h"
#include "render/reachability.h"
#include "scene/emission_guide.h"

namespace ppmcl {
namespace {

using Clock = std::chrono::steady_clock;
double secondsSince(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

} // namespace

Renderer::Renderer(const Scene& scene, const RenderSettings& settings, OpenClContext& opencl,
                   WorkGroupRequest workGroupRequest)
    : scene_(scene), settings_(settings), opencl_(opencl), workGroupRequest_(workGroupRequest) {
    stats_.device = opencl.description().name;
    settings_.batch = resolvedBatch(settings, scene.camera.width, scene.camera.height);
    plan_ = makeRenderPlan(scene_, settings_, opencl.description());
}

template <typename T>
cl::Buffer Renderer::upload(const char* what, const std::vector<T>& data, cl_mem_flags flags) {
    // An empty vector gets a placeholder buffer (createBuffer allocates at least a byte): the
    // kernels never read it, since its count is zero.
    return opencl_.createBuffer(what, data.size() * sizeof(T), flags, data.empty() ? nullptr : const_cast<T*>(data.data()));
}

SizedKernel Renderer::makeKernel(const char* name, size_t privateArrayBytes) const {
    SizedKernel sized{cl::Kernel(program_, name), 0};
    WorkGroupLimit limit = opencl_.workGroupLimit(sized.kernel, privateArrayBytes);
    size_t requested = size_t(std::max(0, settings_.workGroupSize));
    // The largest power of two that is safe: drivers and kernels like those best.
    size_t safe = 1;
    while (safe * 2 <= limit.safeMaximum) safe *= 2;
    const std::string& device = opencl_.description().name;
    if (requested == 0) {
        // The driver may choose up to kernelMaximum (PoCL takes 4096); where that is unsafe, ppmcl chooses.
        sized.workGroupSize = limit.safeMaximum < limit.kernelMaximum ? safe : 0;
    } else if (requested <= limit.safeMaximum) {
        sized.workGroupSize = requested;
    } else if (workGroupRequest_ == WorkGroupRequest::Required) {
        throw UnsupportedSettingError("--work-group " + std::to_string(requested) + ": the " + name + " kernel runs at most " +
                                      std::to_string(limit.safeMaximum) + " work-items per group on " + device + " (" +
                                      limit.reason + "); give --work-group " + std::to_string(limit.safeMaximum) +
                                      " or less, or 0 to let ppmcl choose");
    } else {
        sized.workGroupSize = safe;
        std::fprintf(stderr, "ppmcl: work-group size %zu (tuned or default) is more than the %s kernel runs on %s (%s); it uses %zu\n",
                     requested, name, device.c_str(), limit.reason.c_str(), safe);
    }
    return sized;
}

void Renderer::begin() { beginOn(nullptr); }

void Renderer::beginOn(const Renderer* lead) {
    auto start = Clock::now();
    opencl_.setProgramCache(settings_.skips.programCache);
    program_ = opencl_.buildProgram("ppmcl.cl", joinKernelOptions(plan_.kernelOptions));
    eyeKernel_ = makeKernel("eyePass", size_t(plan_.eyeStackSize) * EyeRayBytes);
    photonKernel_ = makeKernel("tracePhotons");
    endBatchKernel_ = makeKernel("endBatch");
    refitLeavesKernel_ = makeKernel("refitLeaves");
    refitLevelKernel_ = makeKernel("refitLevel");
    directKernel_ = makeKernel("directLight");
    if (settings_.auxiliaryImages) auxiliaryKernel_ = makeKernel("auxiliaryPass");
    exportSumsKernel_ = makeKernel("exportBatchSums");
    importSumsKernel_ = makeKernel("importBatchSums");
    exportRadiiKernel_ = makeKernel("exportRadii");
    importRadiiKernel_ = makeKernel("importRadii");
    stats_.compileSeconds = secondsSince(start);

    start = Clock::now();
    bvh_ = lead ? lead->bvh_ : buildSceneBvh(scene_);
    stats_.bvhSeconds = secondsSince(start);
    reachability_ = std::make_unique<Reachability>(scene_, bvh_);
    sceneBuffers_.primitives = upload("primitives", bvh_.primitives);
    sceneBuffers_.nodes = upload("the scene BVH", bvh_.nodes);
    sceneBuffers_.instances = upload("instances", bvh_.instances);
    sceneBuffers_.materials = upload("materials", scene_.materials);
    sceneBuffers_.triangleUvs = upload("texture coordinates", scene_.triangleUvs);
    sceneBuffers_.textureImages = upload("texture images", scene_.textureImages);
    sceneBuffers_.texels = upload("texels", scene_.texels);
    const EmissionGuide& guide = plan_.guide;
    sceneBuffers_.lights = upload("lights", guide.lights);
    sceneBuffers_.emitterTriangles = upload("the emitting meshes' triangles", scene_.emitterTriangles);
    powerUnit_ = guide.powerUnit;
    emissionCones_ = upload("emission cones", guide.cones);
    specularSphereCount_ = int(guide.specularSpheres.size());
    specularSpheres_ = upload("specular bounding spheres", guide.specularSpheres);
    camera_ = upload("the camera", std::vector<Camera>{makeCamera(scene_.camera)});
    // R0 may differ between HitPoints or pixels (auto): the table is for R0 = 1, scaled by each one's R0^2.
    schedule_ = makeRadiusSchedule(1.0, settings_.alpha, settings_.counting);
    radius2Table_ = upload("the radius table", schedule_.radius2);
    size_t pixels = size_t(scene_.camera.width) * scene_.camera.height;
    try {
        emission_ = upload("the emission image", std::vector<float4>(pixels, float4{0, 0, 0, 0}), CL_MEM_READ_WRITE);
        eyeCounter_ = opencl_.createBuffer("the HitPoint counter", sizeof(cl_uint), CL_MEM_READ_WRITE);
        if (settings_.auxiliaryImages) {
            albedoSum_ = upload("the albedo image", std::vector<float4>(pixels, float4{0, 0, 0, 0}), CL_MEM_READ_WRITE);
            normalDepthSum_ = upload("the normal and depth image", std::vector<float4>(pixels, float4{0, 0, 0, 0}), CL_MEM_READ_WRITE);
        }
        if (stochastic()) {
            // Statistics per pixel, kept from iteration to iteration; R0 = 0 until the pixel's
            // first HitPoint sets it (auto), else the given R0 from the start.
            HitPointState fresh{};
            fresh.radius2 = settings_.initialRadius > 0 ? float(settings_.initialRadius * settings_.initialRadius) : 0.0f;
            states_.assign(pixels, fresh);
            stateBuffer_ = upload("per-pixel statistics", states_, CL_MEM_READ_WRITE);
            directSum_ = upload("direct light sums", std::vector<float4>(pixels, float4{0, 0, 0, 0}), CL_MEM_READ_WRITE);
            deviceTotals_ = upload("per-pixel totals", std::vector<cl_ulong>(deviceDrains() ? 4 * pixels : 0, 0), CL_MEM_READ_WRITE);
            eyeOutput_ = opencl_.createBuffer("the eye pass's HitPoints", pixels * sizeof(HitPoint), CL_MEM_READ_WRITE);
            hitPointBuffer_ = opencl_.createBuffer("HitPoints", pixels * sizeof(HitPoint), CL_MEM_READ_ONLY);
            if (!grouped() && !replica_) stochasticEyePass(); // else sharedStochasticEyePass, below
        } else if (tracesEyePass()) {
            fixedEyePass();
            uploadHitPoints();
            // The fixed pass looks through pixel centres; its AOVs are anti-aliased all the same.
            traceAuxiliary(kFixedAuxiliaryIterations);
            if (settings_.direct == DirectLight::Rays)
                sampleDirectLight(scene_.hasAreaLight() ? settings_.directSamplesPerBatch : 1);
        }
        if (!lead) {
            for (auto& replica : replicas_) replica->beginOn(this);
            if (!stochastic()) shareEyePass();
            else if (grouped()) sharedStochasticEyePass();
        }
    } catch (const std::bad_alloc&) {
        throw OpenClError(hostMemoryShortage(stochastic() ? "the per-pixel statistics and eye pass" : "the eye pass and the HitPoint tree"));
    }
    opencl_.queue().finish();
    stats_.eyePassSeconds = secondsSince(start);
}

EyePassParameters Renderer::eyePassParameters(cl_uint iteration, cl_uint capacity, float radiusFootprints, size_t firstPixel,
                                                size_t pixelEnd) const {
    EyePassParameters parameters{};
    parameters.firstPixel = cl_uint(firstPixel);
    parameters.pixelEnd = cl_uint(pixelEnd);
    parameters.seed = settings_.seed;
    parameters.iteration = iteration;
    parameters.capacity = capacity;
    parameters.maxDepth = settings_.maxDepth;
    parameters.lightCount = cl_int(scene_.lights.size());
    parameters.radiusFootprints = radiusFootprints;
    return parameters;
}

void Renderer::fixedEyePass() {
    cl::CommandQueue& queue = opencl_.queue();
    size_t pixels = size_t(scene_.camera.width) * scene_.camera.height;
    // Most pixels make one HitPoint; a pixel seeing glass makes several. If the guess is too
    // small, the pass is repeated with the exact count it reported.
    // The guess shrinks to what the device can hold (down to one per pixel) before it is refused.
    size_t room = size_t(std::min<cl_ulong>(opencl_.allocationLimit() / sizeof(HitPoint), 0xFFFFFFFFu));
    cl_uint capacity = cl_uint(std::min<size_t>({pixels * 2, std::max(pixels, room), 0xFFFFFFFFu})), count = 0;
    for (;;) {
        cl::Buffer hitPoints = opencl_.createBuffer("the eye pass's HitPoints", size_t(capacity) * sizeof(HitPoint), CL_MEM_WRITE_ONLY);
        queue.enqueueFillBuffer(eyeCounter_, cl_uint(0), 0, sizeof(cl_uint));
        // The fixed pass reads no states (its R0 is set on the host): the counter stands in.
        setKernelArguments(eyeKernel_.kernel, sceneBuffers_, camera_, hitPoints, eyeCounter_, emission_, eyeCounter_,
                           eyePassParameters(0, capacity, 0.0f, 0, pixels));
        enqueueKernel(queue, eyeKernel_, pixels);
        queue.enqueueReadBuffer(eyeCounter_, CL_TRUE, 0, sizeof(cl_uint), &count);
        if (count <= capacity) {
            hitPoints_.resize(count);
            if (count) queue.enqueueReadBuffer(hitPoints, CL_TRUE, 0, count * sizeof(HitPoint), hitPoints_.data());
            break;
        }
        capacity = count;
    }
    // The atomic counter hands out slots in a different order on every run; a total order
    // makes the tree, and so the render, independent of that.
    auto key = [](const HitPoint& h) {
        return std::make_tuple(h.pixel, h.position.x, h.position.y, h.position.z, h.weight.x, h.weight.y, h.weight.z);
    };
    std::sort(hitPoints_.begin(), hitPoints_.end(), [&](const HitPoint& a, const HitPoint& b) { return key(a) < key(b); });
    keepReachable();
    stats_.eyePasses = 1;
}

// One SPPM iteration's HitPoints: at most one per pixel, each in its pixel's slot, so they
// come back in pixel order and need no sort. Read into slots, or left in eyeOutput_ if null.
void Renderer::traceEyePixels(size_t firstPixel, size_t pixelEnd, HitPoint* slots) {
    cl::CommandQueue& queue = opencl_.queue();
    size_t pixels = size_t(scene_.camera.width) * scene_.camera.height;
    setKernelArguments(eyeKernel_.kernel, sceneBuffers_, camera_, eyeOutput_, eyeCounter_, emission_, stateBuffer_,
                       eyePassParameters(cl_uint(settings_.firstSample + stats_.eyePasses), cl_uint(pixels),
                                         settings_.initialRadius > 0 ? 0.0f : float(settings_.radiusFootprints), firstPixel, pixelEnd));
    enqueueKernel(queue, eyeKernel_, pixelEnd - firstPixel);
    if (slots && pixelEnd > firstPixel)
        queue.enqueueReadBuffer(eyeOutput_, CL_TRUE, firstPixel * sizeof(HitPoint), (pixelEnd - firstPixel) * sizeof(HitPoint),
                                slots + firstPixel);
}

void Renderer::stochasticEyePass() {
    cl::CommandQueue& queue = opencl_.queue();
    size_t pixels = size_t(scene_.camera.width) * scene_.camera.height;
    auto start = Clock::now();
    hitPoints_.reserve(pixels); // so nothing below throws while the slots are mapped
    traceEyePixels(0, pixels, nullptr);
    // Mapped, not read: on a CPU device the slots are host memory already, and a read would
    // copy 80 bytes a pixel every iteration only for the HitPoints to be copied out again.
    auto* slots = static_cast<const HitPoint*>(queue.enqueueMapBuffer(eyeOutput_, CL_TRUE, CL_MAP_READ, 0, pixels * sizeof(HitPoint)));
    stats_.eyeTraceSeconds += secondsSince(start);
    start = Clock::now();
    hitPoints_.clear();
    for (size_t p = 0; p < pixels; ++p)
        if (slots[p].pixel >= 0) hitPoints_.push_back(slots[p]);
    queue.enqueueUnmapMemObject(eyeOutput_, const_cast<HitPoint*>(slots));
    keepReachable();
    if (!hitPoints_.empty()) {
        uploadTree();
        queue.enqueueWriteBuffer(hitPointBuffer_, CL_FALSE, 0, hitPoints_.size() * sizeof(HitPoint), hitPoints_.data());
        refitTree();
    }
    queue.finish();
    stats_.treeSeconds += secondsSince(start);
    statesStale_ = true; // the kernel set the R0 of pixels seen for the first time
    traceAuxiliary(1);
    stats_.eyePasses += 1;
    start = Clock::now();
    // One shadow sample per light per iteration: the iterations themselves average them.
    if (settings_.direct == DirectLight::Rays) sampleDirectLight(1);
    queue.finish();
    stats_.directSeconds += secondsSince(start);
}

void Renderer::keepReachable() {
    if (settings_.skips.facingAway) {
        size_t before = hitPoints_.size();
        hitPoints_.erase(std::remove_if(hitPoints_.begin(), hitPoints_.end(),
                                        [&](const HitPoint& h) { return !reachability_->canReceiveLight(h); }),
                         hitPoints_.end());
        stats_.hitPointsFacingAway = before - hitPoints_.size();
    }
    stats_.hitPoints = hitPoints_.size();
}

void Renderer::buildStochasticTree() {
    // Processes build their own trees of the same HitPoints and share the HitPoints out by
    // their index in it: they must split alike, which their own timings would not ensure, nor
    // a median split's order of tied points across standard libraries (nth_element is not
    // stable); the Morton sort is.
    HitPointTreeSplit split = exchange_            ? HitPointTreeSplit::Morton
                              : settings_.treeSplit ? *settings_.treeSplit
                                                    : stochasticTreeSplit(lastPhotonPassSeconds_, lastMortonBuildSeconds_);
    auto start = Clock::now();
    treeBuilder_.build(hitPoints_, tree_, split);
    if (split == HitPointTreeSplit::Morton) lastMortonBuildSeconds_ = secondsSince(start);
    else ++stats_.medianSplitTrees;
}

void Renderer::uploadTree() {
    buildStochasticTree();
    uploadTreeNodes();
}

void Renderer::uploadTreeNodes() {
    // A stochastic pass builds a tree every iteration: its buffers are kept and only grow.
    if (tree_.nodes.size() > kdNodeCapacity_) {
        kdNodeCapacity_ = tree_.nodes.size();
        kdNodes_ = opencl_.createBuffer("the HitPoint kd-tree", kdNodeCapacity_ * sizeof(KdNode), CL_MEM_READ_ONLY);
        kdMaxRadius2_ = opencl_.createBuffer("the kd-tree radii", kdNodeCapacity_ * sizeof(float), CL_MEM_READ_WRITE);
    }
    opencl_.queue().enqueueWriteBuffer(kdNodes_, CL_FALSE, 0, tree_.nodes.size() * sizeof(KdNode), tree_.nodes.data());
}

void Renderer::uploadHitPoints() {
    treeBuilder_.build(hitPoints_, tree_, settings_.treeSplit.value_or(HitPointTreeSplit::Median));
    // Statistics per HitPoint, in the tree's order.
    states_.assign(hitPoints_.size(), HitPointState{});
    for (size_t i = 0; i < hitPoints_.size(); ++i) {
        hitPoints_[i].state = int(i);
        tree_.setLeafState(i, int(i));
        states_[i].radius2 = settings_.initialRadius > 0 ? float(settings_.initialRadius * settings_.initialRadius)
                                                         : autoInitialRadius2(hitPoints_[i].normal.w, float(settings_.radiusFootprints));
    }
    uploadTreeNodes();
    createHitPointBuffers();
    refitTree();
}

static_assert(sizeof(HitPointState) == 64, "a photon's update touches one cache line (kernels/shared/types.h)");

void Renderer::createHitPointBuffers() {
    hitPointBuffer_ = upload("HitPoints", hitPoints_);
    stateBuffer_ = upload("HitPoint states", states_, CL_MEM_READ_WRITE);
    directSum_ = upload("direct light sums", std::vector<float4>(hitPoints_.size(), float4{0, 0, 0, 0}), CL_MEM_READ_WRITE);
    deviceTotals_ = upload("per-HitPoint totals", std::vector<cl_ulong>(deviceDrains() ? 4 * hitPoints_.size() : 0, 0),
                           CL_MEM_READ_WRITE);
}

int Renderer::pixelOf(size_t state) const { return stochastic() ? int(state) : hitPoints_[state].pixel; }

void Renderer::refitTree() {
    cl::CommandQueue& queue = opencl_.queue();
    setKernelArguments(refitLeavesKernel_.kernel, kdNodes_, kdMaxRadius2_, cl_int(tree_.firstLeaf()), cl_int(tree_.leafCount()),
                 hitPointBuffer_, stateBuffer_, radius2Table_, schedule_.tail());
    enqueueKernel(queue, refitLeavesKernel_, tree_.leafCount());
    for (int level = tree_.depth - 1; level >= 0; --level) {
        setKernelArguments(refitLevelKernel_.kernel, kdMaxRadius2_, cl_int((1 << level) - 1), cl_int(1 << level));
        enqueueKernel(queue, refitLevelKernel_, size_t(1) << level);
    }
}

void Renderer::sampleDirectLight(int samples, size_t firstHitPoint, size_t hitPointEnd) {
    hitPointEnd = std::min(hitPointEnd, hitPoints_.size());
    for (int s = 0; s < samples; ++s) {
        // Counted even with no HitPoint: each call is one sample of every pixel's direct light.
        if (hitPointEnd > firstHitPoint) {
            DirectLightParameters parameters{};
            parameters.firstHitPoint = cl_uint(firstHitPoint);
            parameters.seed = settings_.seed;
            parameters.sampleIndex = cl_ulong(settings_.firstSample + directSamples_);
            parameters.hitPointCount = cl_uint(hitPointEnd);
            parameters.lightCount = cl_int(scene_.lights.size());
            setKernelArguments(directKernel_.kernel, sceneBuffers_, hitPointBuffer_, directSum_, parameters);
            enqueueKernel(opencl_.queue(), directKernel_, hitPointEnd - firstHitPoint);
        }
        ++directSamples_;
    }
}

bool Renderer::deviceDrains() const { return settings_.update == UpdateRule::PerPhoton; }

void Renderer::refreshStates() const {
    if (statesStale_ && !states_.empty())
        opencl_.queue().enqueueReadBuffer(stateBuffer_, CL_TRUE, 0, states_.size() * sizeof(HitPointState), states_.data());
    statesStale_ = false;
}

uint64_t Renderer::step(uint64_t photons) {
    if (photons == 0) photons = settings_.batch; // "a batch": the caller need not resolve auto
    // Batches ramp up from batch/16, doubling: the first photons meet radii still at R0 and a
    // tree not yet refitted, so early refits pay for themselves (2x on sphere at 1M photons).
    uint64_t ramp = std::clamp<uint64_t>(photonsEmitted_, std::max<uint64_t>(1, settings_.batch / 16), settings_.batch);
    photons = std::min({photons, ramp, settings_.photons - std::min(settings_.photons, photonsEmitted_), uint64_t(1) << 31});
    if (photons == 0) return 0;
    cl::CommandQueue& queue = opencl_.queue();
    if (eyePassDue_) {
        auto eyeStart = Clock::now();
        if (grouped()) sharedStochasticEyePass();
        else stochasticEyePass();
        stats_.eyePassSeconds += secondsSince(eyeStart);
    }
    eyePassDue_ = stochastic();
    auto start = Clock::now();
    if (!photonPassNeeded()) {
        // Nothing for photons to carry (see Scene::canInterreflect): direct light by rays is
        // exact. A stochastic eye pass has taken its samples; the fixed one's area lights get
        // the shadow samples all the remaining batches would have taken.
        if (!stochastic()) {
            uint64_t batches = (settings_.photons - photonsEmitted_ + settings_.batch - 1) / settings_.batch;
            if (scene_.hasAreaLight() && tracesEyePass()) sampleDirectLight(int(std::min<uint64_t>(batches, 256)) * settings_.directSamplesPerBatch);
            photons = settings_.photons - photonsEmitted_;
        }
    } else if (!hitPoints_.empty()) {
        // Where a batch only paces the refits (the fixed eye pass's per-photon rule, on one
        // device), the ramp goes on inside the step, from batch/4096: with large radii each
        // photon lands in hundreds of HitPoints, and refits after a few hundred photons keep
        // the walk to those still in reach (docs/benchmarks.md, "Large radii"). An SPPM
        // iteration traces an eye pass and the batch rule shrinks by the batch: theirs are
        // whole steps.
        bool refitsWithinStep = !stochastic() && settings_.update == UpdateRule::PerPhoton && !grouped() && settings_.skips.refit &&
                                settings_.deposits;
        for (uint64_t traced = 0; traced < photons;) {
            uint64_t remaining = photons - traced, part = remaining;
            if (refitsWithinStep) {
                part = std::max<uint64_t>({1, settings_.batch / 4096, photonsEmitted_ + traced});
                if (remaining < 2 * part) part = remaining; // no short part (and its refit) at the end
            }
            uint64_t firstPhoton = settings_.firstPhoton + photonsEmitted_ + traced;
            if (grouped()) tracePhotonShares(firstPhoton, part);
            else enqueuePhotons(firstPhoton, part);
            enqueueEndBatch();
            for (auto& replica : replicas_) replica->enqueueEndBatch();
            traced += part;
            stats_.batches += traced < photons;
        }
        if (settings_.direct == DirectLight::Rays && scene_.hasAreaLight() && !stochastic() && tracesEyePass())
            sampleDirectLight(settings_.directSamplesPerBatch);
        queue.finish();
        for (auto& replica : replicas_) replica->opencl_.queue().finish();
    }
    for (auto& replica : replicas_) replica->photonsEmitted_ += photons;
    photonsEmitted_ += photons;
    stats_.batches += 1;
    lastPhotonPassSeconds_ = secondsSince(start);
    stats_.photonPassSeconds += lastPhotonPassSeconds_;
    return photons;
}

void Renderer::enqueuePhotons(uint64_t firstPhoton, uint64_t count) {
    PhotonPassParameters parameters{};
    parameters.schedule = schedule_.tail();
    parameters.seed = settings_.seed;
    parameters.firstPhoton = firstPhoton;
    parameters.photonCount = cl_uint(count);
    parameters.maxDepth = settings_.maxDepth;
    parameters.lightCount = cl_int(scene_.lights.size());
    parameters.specularSphereCount = specularSphereCount_;
    parameters.causticBoost = float(settings_.causticBoost);
    parameters.kdFirstLeaf = cl_int(tree_.firstLeaf());
    setKernelArguments(photonKernel_.kernel, sceneBuffers_, emissionCones_, specularSpheres_, hitPointBuffer_, stateBuffer_,
                       kdNodes_, kdMaxRadius2_, radius2Table_, parameters);
    enqueueKernel(opencl_.queue(), photonKernel_, count);
}

void Renderer::enqueueEndBatch() {
    // The per-photon rule's batch sums are drained on the device into per-HitPoint totals
    // (double, or compensated float pairs where the device has no fp64) so 10^9 small
    // additions keep their digits (PPM-MATH.md, "Where float32 breaks") and nothing is
    // read back between batches.
    setKernelArguments(endBatchKernel_.kernel, stateBuffer_, cl_uint(states_.size()), float(settings_.alpha), deviceTotals_);
    enqueueKernel(opencl_.queue(), endBatchKernel_, states_.size());
    // Without the refit the tree keeps R0 bounds, as the thesis' queries; a stochastic
    // pass builds its tree anew, refitted.
    if (settings_.skips.refit && !stochastic()) refitTree();
    statesStale_ = true;
}

std::string Renderer::hostMemoryShortage(const char* stage) const {
    size_t pixels = size_t(scene_.camera.width) * scene_.camera.height;
    std::string need;
    if (stochastic()) {
        // What begin() holds per pixel on the host: statistics, the HitPoints and the tree
        // builder's reordered copy, entries and sort keys (HitPointTreeBuilder), the tree's leaf
        // points, and the largest zeroed upload (the totals).
        size_t perPixel = sizeof(HitPointState) + 2 * sizeof(HitPoint) + 2 * sizeof(HitPointTreeBuilder::Entry) +
                          2 * sizeof(HitPointTreeBuilder::Key) + sizeof(float4) + 4 * sizeof(cl_ulong);
        need = "cannot allocate " + std::to_string((pixels * perPixel + (1 << 20) - 1) >> 20) + " MiB for ";
    }
    std::string hitPoints = hitPoints_.empty() ? "" : ", " + std::to_string(hitPoints_.size()) + " HitPoints of " +
                                                          std::to_string(sizeof(HitPoint) + sizeof(HitPointState)) + " bytes";
    return "out of host memory: " + need + std::string(stage) + " at " + std::to_string(scene_.camera.width) + "x" +
           std::to_string(scene_.camera.height) + " pixels" + hitPoints + "; lower the resolution or raise the memory limit (ulimit -v)";
}

void Renderer::traceAuxiliary(int iterations, size_t firstPixel, size_t pixelEnd) {
    if (!settings_.auxiliaryImages) return;
    pixelEnd = std::min(pixelEnd, size_t(scene_.camera.width) * scene_.camera.height);
    for (int k = 0; k < iterations; ++k) {
        AuxiliaryParameters parameters{};
        parameters.firstPixel = cl_uint(firstPixel);
        parameters.pixelEnd = cl_uint(pixelEnd);
        parameters.seed = settings_.seed;
        parameters.iteration = cl_uint(auxiliaryIterations_);
        parameters.maxDepth = settings_.maxDepth;
        parameters.lightCount = cl_int(scene_.lights.size());
        setKernelArguments(auxiliaryKernel_.kernel, sceneBuffers_, camera_, albedoSum_, normalDepthSum_, parameters);
        enqueueKernel(opencl_.queue(), auxiliaryKernel_, pixelEnd - std::min(firstPixel, pixelEnd));
        ++auxiliaryIterations_;
    }
}

void Renderer::addAuxiliaryLayers(Image& image) const {
    if (!settings_.auxiliaryImages) return;
    size_t pixels = size_t(image.width) * image.height;
    std::vector<float4> albedo = summedOverDevices(&Renderer::albedoSum_, pixels);
    std::vector<float4> normalDepth = summedOverDevices(&Renderer::normalDepthSum_, pixels);
    float scale = 1.0f / float(std::max(1, auxiliaryIterations_));
    auto layer = [&](const char* name, std::vector<std::string> channels, auto value) {
        ImageLayer l{name, channels, std::vector<float>(pixels * channels.size())};
        for (size_t i = 0; i < pixels; ++i)
            for (size_t c = 0; c < channels.size(); ++c) l.values[i * channels.size() + c] = value(i, c) * scale;
        image.layers.push_back(std::move(l));
    };
    auto component = [](const float4& v, size_t c) { return c == 0 ? v.x : c == 1 ? v.y : c == 2 ? v.z : v.w; };
    if (settings_.auxiliaryImages & AUXILIARY_ALBEDO)
        layer("albedo", {"R", "G", "B"}, [&](size_t i, size_t c) { return component(albedo[i], c); });
    // The mean of unit normals, as denoisers take them (shorter where a pixel sees several).
    if (settings_.auxiliaryImages & AUXILIARY_NORMAL)
        layer("normal", {"X", "Y", "Z"}, [&](size_t i, size_t c) { return component(normalDepth[i], c); });
    if (settings_.auxiliaryImages & AUXILIARY_DEPTH)
        layer("depth", {"Z"}, [&](size_t i, size_t) { return normalDepth[i].w; });
}

Image Renderer::snapshot() const {
    try {
        Image image = estimate();
        addAuxiliaryLayers(image);
        return image;
    } catch (const std::bad_alloc&) {
        throw OpenClError(hostMemoryShortage("the image"));
    }
}

Image Renderer::estimate() const {
    Image image(scene_.camera.width, scene_.camera.height);
    size_t pixels = size_t(scene_.camera.width) * scene_.camera.height;
    cl::CommandQueue& queue = opencl_.queue();
    // Summed in double in the device's units (those of the brightest light, EmissionGuide::
    // powerUnit), then converted once; a pixel beyond float's range is held at its largest
    // value, never Inf. Light that needs no photon (seen along the eye path, or direct by
    // rays) is the mean over eye passes and direct samples.
    std::vector<float4> emitted = summedOverDevices(&Renderer::emission_, pixels);
    double eyePasses = double(std::max<uint64_t>(1, stats_.eyePasses));
    std::vector<double> sum(3 * pixels);
    for (size_t i = 0; i < pixels; ++i) {
        sum[3 * i] = emitted[i].x / eyePasses;
        sum[3 * i + 1] = emitted[i].y / eyePasses;
        sum[3 * i + 2] = emitted[i].z / eyePasses;
    }
    size_t stateCount = states_.size();
    std::vector<float4> direct;
    // Every process takes part in the sums (summedOverDevices), whether it sampled or not.
    if (settings_.direct == DirectLight::Rays && stateCount > 0) {
        direct = summedOverDevices(&Renderer::directSum_, stateCount);
    }
    double emittedPhotons = double(std::max<uint64_t>(1, photonsEmitted_));
    if (settings_.update == UpdateRule::Batch) refreshStates(); // the per-photon rule needs only its totals
    // 32 bytes per statistics: 4 doubles, or float pairs hi[3], lo[3] (kernels/batch.cl endBatch).
    std::vector<double> totals;
    if (deviceDrains() && stateCount > 0) {
        totals.resize(4 * stateCount);
        queue.enqueueReadBuffer(deviceTotals_, CL_TRUE, 0, totals.size() * sizeof(double), totals.data());
    }
    bool doubleTotals = plan_.accumulateInDouble;
    auto total = [&](size_t i) {
        if (doubleTotals) return glm::dvec3(totals[4 * i], totals[4 * i + 1], totals[4 * i + 2]);
        float pairs[8];
        std::memcpy(pairs, &totals[4 * i], sizeof pairs);
        return glm::dvec3(double(pairs[0]) + pairs[3], double(pairs[1]) + pairs[4], double(pairs[2]) + pairs[5]);
    };
    // The HitPoint weights entered with each deposit and direct sample, so a statistics' sums
    // are already the radiance its pixel sees, times pi N_emitted.
    for (size_t i = 0; i < stateCount; ++i) {
        glm::dvec3 radiance(0);
        if (photonsEmitted_ > 0) {
            if (settings_.update == UpdateRule::PerPhoton) {
                radiance = total(i) / (M_PI * emittedPhotons);
            } else {
                const HitPointState& s = states_[i];
                if (s.radius2 > 0)
                    radiance = glm::dvec3(s.flux.x, s.flux.y, s.flux.z) / (M_PI * double(s.radius2) * emittedPhotons);
            }
        }
        if (!direct.empty() && directSamples_ > 0)
            radiance += glm::dvec3(direct[i].x, direct[i].y, direct[i].z) / double(directSamples_);
        double* pixel = &sum[size_t(pixelOf(i)) * 3];
        pixel[0] += radiance.x;
        pixel[1] += radiance.y;
        pixel[2] += radiance.z;
    }
    for (size_t i = 0; i < sum.size(); ++i) image.rgb[i] = float(std::min(sum[i] * powerUnit_, double(FLT_MAX)));
    return image;
}

RenderStats Renderer::stats() const {
    RenderStats stats = stats_;
    stats.photonsEmitted = photonsEmitted_;
    stats.devices = int(1 + replicas_.size());
    stats.processes = exchange_ ? exchange_->size() : 1;
    stats.bytesExchanged = exchange_ ? exchange_->bytesExchanged() : 0;
    refreshStates();
    for (const HitPointState& s : states_) {
        stats.maxPhotonsAtHitPoint = std::max<uint64_t>(stats.maxPhotonsAtHitPoint, s.count);
        stats.photonsAccepted += s.count;
    }
    return stats;
}

bool noiseWantsSnapshot(const Renderer& renderer, const NoiseEstimate& noise) {
    uint64_t photons = renderer.photonsEmitted();
    return photons >= 4 * renderer.settings().batch && noise.wants(photons);
}

void observeNoise(const Renderer& renderer, NoiseEstimate& noise) {
    if (noiseWantsSnapshot(renderer, noise)) noise.add(renderer.snapshot(), renderer.photonsEmitted());
}

bool reachedHaltNoise(const Renderer& renderer, const NoiseEstimate& noise) {
    double threshold = renderer.settings().haltNoise;
    return threshold > 0 && noise.relMse() && *noise.relMse() < threshold;
}

} // namespace ppmcl
