// The progressive driver: eye pass -> HitPoint kd-tree -> photon batches (each followed by
// the shrink or drain and a tree refit) -> radiance. One API that the CLI, the bench, the
// tuner and the tests all drive; none of them re-implements the loop.
#pragma once
#include <glm/glm.hpp>

#include <chrono>
#include <cstdint>
#include <memory>
#include <vector>

#include "accel/bvh.h"
#include "accel/kdtree.h"
#include "device/kernel_launch.h"
#include "device/opencl_context.h"
#include "film/image.h"
#include "film/noise_estimate.h"
#include "render/radius_schedule.h"
#include "render/batch_exchange.h"
#include "render/reachability.h"
#include "render/render_plan.h"
#include "render/scene_buffers.h"
#include "scene/scene.h"

namespace ppmcl {

struct RenderStats {
    std::string device;
    double compileSeconds = 0;     // building the OpenCL program (cached by the driver later)
    double bvhSeconds = 0;         // building the scene BVH on the host
    double eyePassSeconds = 0;     // eye rays, HitPoint sort and kd-tree, their direct light (every iteration)
    double photonPassSeconds = 0;  // photon batches, shrink, refit, direct samples
    // Of the stochastic eye passes' time: tracing and reading back, the HitPoint tree (compaction,
    // build, upload, refit), shadow rays.
    double eyeTraceSeconds = 0, treeSeconds = 0, directSeconds = 0;
    uint64_t eyePasses = 0;        // 1 for the fixed eye pass; one per iteration for the stochastic
    uint64_t medianSplitTrees = 0; // stochastic eye passes whose tree was split at medians (stochasticTreeSplit)
    uint64_t hitPoints = 0;        // of the last eye pass
    uint64_t hitPointsFacingAway = 0; // not stored: no light can reach their side (Skips::facingAway)
    uint64_t photonsEmitted = 0;
    uint64_t maxPhotonsAtHitPoint = 0;
    uint64_t photonsAccepted = 0; // sum over HitPoints of photons received
    uint64_t batches = 0;          // drains and refits: steps, or their parts (step)
    // Several devices or processes: how many, the time spent adding their batch sums (reads,
    // the exchange, writes), and the bytes this process exchanged with the others.
    int devices = 1, processes = 1;
    double mergeSeconds = 0;
    uint64_t bytesExchanged = 0;
    double photonsPerSecond() const { return photonPassSeconds > 0 ? photonsEmitted / photonPassSeconds : 0; }
};

// What a work-group size larger than a kernel can safely run means: the user asked for it
// (refused, UnsupportedSettingError), or it is a default or a tuned value (clamped, with a note).
// Auxiliary (AOV) paths per pixel that a fixed eye pass takes at the start (a stochastic one
// takes one per iteration).
constexpr int kFixedAuxiliaryIterations = 16;

enum class WorkGroupRequest { Required, Preferred };

class Renderer {
public:
    Renderer(const Scene& scene, const RenderSettings& settings, OpenClContext& opencl,
             WorkGroupRequest workGroupRequest = WorkGroupRequest::Required);

    // Another device that traces a share of every batch; call before begin(). This renderer,
    // the lead, traces the eye passes, shadow rays and auxiliary paths and holds the image;
    // after every batch all devices hold the same statistics (render/replicas.cpp).
    void addDevice(OpenClContext& opencl);
    // The other processes of a distributed render; call before begin(). Rank 0's lead traces
    // the eye passes and holds the image; the others' leads receive its HitPoints.
    void setExchange(BatchExchange* exchange) { exchange_ = exchange; }

    // Compiles the kernels, runs the (first) eye pass and builds the HitPoint tree.
    void begin();
    // Traces one batch of min(photons, remaining, the ramp) photons (0: the batch); returns
    // how many were emitted, 0 once finished. The first batches are smaller (from batch/16,
    // doubling up to the batch size); under the fixed eye pass's per-photon rule the first
    // steps also go in parts from batch/4096, each drained and refitted (stats().batches
    // counts the parts).
    // The stochastic eye pass makes each batch an SPPM iteration: every step after the first
    // begins with a new eye pass.
    uint64_t step(uint64_t photons);
    bool finished() const { return photonsEmitted_ >= settings_.photons; }
    // False when the scene has no light that photons could carry (see Skips::photonPass):
    // the image is complete after the eye pass and step() traces nothing.
    bool photonPassNeeded() const { return plan_.photonPassNeeded; }
    const RenderPlan& plan() const { return plan_; }

    // The current estimate: a valid image after any number of batches. In a distributed render
    // every process must call it at the same point (the per-pixel sums are added at rank 0);
    // only rank 0's image is whole.
    Image snapshot() const;
    RenderStats stats() const; // reads the HitPoint states back: call per snapshot, not per batch
    uint64_t photonsEmitted() const { return photonsEmitted_; }
    // SPPM iterations (stochastic eye passes) or, under the fixed eye pass, photon batches.
    uint64_t iterations() const { return stochastic() ? stats_.eyePasses : stats_.batches; }
    double elapsedSeconds() const { return stats_.eyePassSeconds + stats_.photonPassSeconds; } // eye + photon pass

    // The last eye pass's HitPoints, in the kd-tree's order.
    const std::vector<HitPoint>& hitPoints() const { return hitPoints_; }
    const Bvh& bvh() const { return bvh_; }
    const HitPointTree& hitPointTree() const { return tree_; } // the last eye pass's
    bool stochastic() const { return settings_.eye == EyeMode::Stochastic; }
    const RenderSettings& settings() const { return settings_; } // batch resolved (resolvedBatch)

private:
    Image estimate() const; // snapshot()'s work
    void beginOn(const Renderer* lead); // begin() of the lead (nullptr) or of a replica of `lead`
    bool tracesEyePass() const { return !replica_ && (!exchange_ || exchange_->isRoot()); }
    bool grouped() const { return !replicas_.empty() || exchange_; }
    void enqueuePhotons(uint64_t firstPhoton, uint64_t count); // tracePhotons over [first, first + count)
    void enqueueEndBatch();                                    // the shrink or drain, the refit
    // render/replicas.cpp: the batch split over devices and processes, and what they share.
    void tracePhotonShares(uint64_t firstPhoton, uint64_t photons);
    void mergeBatchSums();
    void shareEyePass();              // the fixed eye pass's HitPoints, to every device and process
    void sharedStochasticEyePass();   // an SPPM iteration's eye pass, split over them
    std::vector<Renderer*> localDevices();
    // Per pixel (or statistics) sums kept on every device, added over them all: at rank 0 the whole.
    std::vector<float4> summedOverDevices(cl::Buffer Renderer::*buffer, size_t count) const;
    // The fixed eye pass's HitPoints with their statistics (once), or an SPPM iteration's with
    // the radii of all statistics (the rest of which every device holds alike already).
    void adoptEyePass(const std::vector<HitPoint>& hitPoints, const HitPointTree& tree, const std::vector<HitPointState>& states);
    void adoptEyePass(const std::vector<HitPoint>& hitPoints, const HitPointTree& tree, const std::vector<float>& radius2);
    void adoptHitPoints(const HitPointTree& tree);
    void uploadTreeNodes();
    std::string hostMemoryShortage(const char* stage) const;
    SizedKernel makeKernel(const char* name, size_t privateArrayBytes = 0) const;
    EyePassParameters eyePassParameters(cl_uint iteration, cl_uint capacity, float radiusFootprints, size_t firstPixel,
                                        size_t pixelEnd) const;
    // The stochastic eye pass over pixels [firstPixel, pixelEnd), its HitPoint slots read into `slots`.
    void traceEyePixels(size_t firstPixel, size_t pixelEnd, HitPoint* slots);
    void fixedEyePass();
    void stochasticEyePass();
    void keepReachable();            // drops HitPoints that no light can reach (Skips::facingAway)
    void uploadTree();               // the kd-tree of hitPoints_ (reordering them), refitted
    void buildStochasticTree();      // tree_ for a stochastic eye pass's hitPoints_ (reordering them)
    void uploadHitPoints();          // the fixed eye pass's: statistics per HitPoint
    void createHitPointBuffers();    // the fixed eye pass's HitPoints, states_ and their sums, on the device
    int pixelOf(size_t state) const; // the pixel that statistics `state` belong to
    void refitTree();
    void sampleDirectLight(int samples, size_t firstHitPoint = 0, size_t hitPointEnd = SIZE_MAX);
    // Auxiliary paths per pixel (settings_.auxiliaryImages), of pixels [firstPixel, pixelEnd).
    void traceAuxiliary(int iterations, size_t firstPixel = 0, size_t pixelEnd = SIZE_MAX);
    void addAuxiliaryLayers(Image& image) const;
    void refreshStates() const; // states_ from the device, if a batch ran since the last read
    bool deviceDrains() const;  // per-photon rule: totals kept on the device
    template <typename T>
    cl::Buffer upload(const char* what, const std::vector<T>& data, cl_mem_flags flags = CL_MEM_READ_ONLY);

    const Scene& scene_;
    RenderSettings settings_;
    OpenClContext& opencl_;
    RenderPlan plan_;
    cl::Program program_;
    WorkGroupRequest workGroupRequest_;
    SizedKernel eyeKernel_, photonKernel_, endBatchKernel_, refitLeavesKernel_, refitLevelKernel_, directKernel_, auxiliaryKernel_;
    // Several devices or processes: the batch sums and the radii out and in.
    SizedKernel exportSumsKernel_, importSumsKernel_, exportRadiiKernel_, importRadiiKernel_;
    cl::Buffer batchCounts_, batchFlux_, radii_;

    Bvh bvh_;
    HitPointTree tree_;
    HitPointTreeBuilder treeBuilder_; // its memory is reused by every SPPM iteration's tree
    RadiusSchedule schedule_;
    std::vector<HitPoint> hitPoints_;
    mutable std::vector<HitPointState> states_;
    mutable bool statesStale_ = false;
    std::vector<HitPoint> eyeSlots_;          // a shared stochastic eye pass's output, one slot per pixel
    std::unique_ptr<Reachability> reachability_;
    double powerUnit_ = 1;                    // W per device power unit (EmissionGuide::powerUnit)
    int directSamples_ = 0;                   // calls of the direct kernel, each one sample per HitPoint
    bool eyePassDue_ = false;                 // the next step starts a new iteration
    // The last stochastic iteration's photon pass and Morton tree build (stochasticTreeSplit).
    double lastPhotonPassSeconds_ = 0, lastMortonBuildSeconds_ = 0;
    size_t kdNodeCapacity_ = 0;               // nodes kdNodes_ and kdMaxRadius2_ can hold

    SceneBuffers sceneBuffers_;
    cl::Buffer emissionCones_, specularSpheres_, camera_;
    int specularSphereCount_ = 0;
    // directSum_: per statistics, direct light by rays summed over calls; emission_: per pixel,
    // lights seen by eye paths (summed over the stochastic eye passes).
    cl::Buffer hitPointBuffer_, stateBuffer_, kdNodes_, kdMaxRadius2_, radius2Table_, directSum_, deviceTotals_;
    cl::Buffer emission_, eyeOutput_, eyeCounter_;
    cl::Buffer albedoSum_, normalDepthSum_; // the auxiliary pass's per-pixel sums
    int auxiliaryIterations_ = 0;

    uint64_t photonsEmitted_ = 0;
    RenderStats stats_;

    // Several devices or processes (render/replicas.cpp).
    std::vector<std::unique_ptr<Renderer>> replicas_;
    BatchExchange* exchange_ = nullptr;
    bool replica_ = false;
    std::vector<double> photonRates_;        // per local device (this one first): photons/s of its last shares
    std::vector<double> processRates_;       // per process: the sums of theirs, as last gathered
    std::vector<uint32_t> batchStartCounts_; // per-photon rule: the counts every device started the batch from
};

// --halt-noise's estimate (film/noise_estimate.h), fed as `render` and the Python module feed
// it: from the fourth batch on (the first are the ramp's, at R0, too young to say how the
// image converges), a snapshot whenever the estimate wants one.
void observeNoise(const Renderer& renderer, NoiseEstimate& noise);
// Whether observeNoise would take a snapshot now.
bool noiseWantsSnapshot(const Renderer& renderer, const NoiseEstimate& noise);
// Whether the render's halt-noise threshold is set and the estimate is below it.
bool reachedHaltNoise(const Renderer& renderer, const NoiseEstimate& noise);

} // namespace ppmcl
