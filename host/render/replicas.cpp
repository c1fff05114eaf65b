// One render over several devices and processes. Every device holds the whole scene, the
// HitPoints and their tree, and traces its own stretch of the batch's photon indices (so of
// the photon stream); the per-HitPoint sums of the batch are then added over all of them and
// written back to each, and every device runs the same shrink (or drain) and refit. Under the
// batch rule that is exactly one device tracing the whole batch: the image does not depend on
// how many devices there are or how the batch was split.
//
// The per-photon rule updates each HitPoint's count photon by photon, which no reduction can
// replay: each device counts its own photons from the counts at the batch start, and the
// increments add. A HitPoint that k photons reach within a batch, k1 on one device and k2 on
// another, shrinks through R(n..n+k1) and R(n..n+k2) instead of R(n..n+k): radii a little
// larger within the batch, a difference that vanishes as batches get small against the
// photons so far. The render converges to the single-device image; it is not equal to it.
//
// Each pixel's eye path is traced by one device only and its HitPoint copied to all others:
// traced twice, by two kinds of device, the HitPoints could differ in the last bit, and then
// in number, and the sums could no longer be added index by index. SPPM's eye passes are split
// over all devices (sharedStochasticEyePass); the fixed one, traced once, by rank 0's lead.
#include <algorithm>
#include <chrono>
#include <cstring>
#include <future>
#include <numeric>
#include <stdexcept>

#include "render/renderer.h"

namespace ppmcl {
namespace {

using Clock = std::chrono::steady_clock;
double secondsSince(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

double bitsToDouble(cl_ulong bits) {
    double value;
    std::memcpy(&value, &bits, sizeof value);
    return value;
}

float bitsToFloat(cl_ulong bits) {
    uint32_t low = uint32_t(bits);
    float value;
    std::memcpy(&value, &low, sizeof value);
    return value;
}

cl_ulong floatToBits(float value) {
    uint32_t bits;
    std::memcpy(&bits, &value, sizeof bits);
    return bits;
}

cl_ulong doubleToBits(double value) {
    cl_ulong bits;
    std::memcpy(&bits, &value, sizeof bits);
    return bits;
}

} // namespace

std::vector<uint64_t> splitByWeight(uint64_t total, const std::vector<double>& weights) {
    size_t n = weights.size();
    std::vector<uint64_t> shares(n, 0);
    if (n == 0) return shares;
    // Until every device has been measured, equal shares.
    bool measured = std::all_of(weights.begin(), weights.end(), [](double w) { return w > 0; });
    std::vector<double> w = measured ? weights : std::vector<double>(n, 1.0);
    double sum = std::accumulate(w.begin(), w.end(), 0.0);
    std::vector<std::pair<double, size_t>> remainders;
    uint64_t given = 0;
    for (size_t i = 0; i < n; ++i) {
        double exact = double(total) * w[i] / sum;
        shares[i] = std::min<uint64_t>(uint64_t(exact), total - given);
        given += shares[i];
        remainders.push_back({exact - double(shares[i]), i});
    }
    // Ties go to the lower index, so every process computes the same shares.
    std::stable_sort(remainders.begin(), remainders.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
    for (size_t k = 0; given < total; k = (k + 1) % n, ++given) shares[remainders[k].second] += 1;
    return shares;
}

void Renderer::addDevice(OpenClContext& opencl) {
    auto replica = std::make_unique<Renderer>(scene_, settings_, opencl, workGroupRequest_);
    // Made from the lead's settings (their batch already resolved), not the device's tuning:
    // the image must not depend on which devices took part.
    replica->replica_ = true;
    stats_.device += " + " + opencl.description().name;
    replicas_.push_back(std::move(replica));
}

void Renderer::tracePhotonShares(uint64_t firstPhoton, uint64_t photons) {
    std::vector<Renderer*> devices = localDevices();
    if (photonRates_.size() != devices.size()) photonRates_.assign(devices.size(), 0.0);
    // This process's stretch of the batch, by the processes' measured speeds.
    if (exchange_) {
        bool measured = std::all_of(photonRates_.begin(), photonRates_.end(), [](double r) { return r > 0; });
        double rate = measured ? std::accumulate(photonRates_.begin(), photonRates_.end(), 0.0) : 0.0;
        processRates_ = exchange_->gather(rate);
        std::vector<uint64_t> shares = splitByWeight(photons, processRates_);
        firstPhoton += std::accumulate(shares.begin(), shares.begin() + exchange_->rank(), uint64_t(0));
        photons = shares[size_t(exchange_->rank())];
    }
    std::vector<uint64_t> shares = splitByWeight(photons, photonRates_);
    // One thread per device, each timing its own share: a queue's finish() says when that
    // device is done, whatever the others do.
    std::vector<std::future<double>> traced;
    uint64_t first = firstPhoton;
    for (size_t d = 0; d < devices.size(); ++d) {
        traced.push_back(std::async(std::launch::async, [device = devices[d], first, count = shares[d]] {
            auto start = Clock::now();
            device->enqueuePhotons(first, count);
            device->opencl_.queue().finish();
            return secondsSince(start);
        }));
        first += shares[d];
    }
    std::vector<double> seconds;
    for (auto& t : traced) t.wait();
    for (auto& t : traced) seconds.push_back(t.get()); // rethrows a device's failure
    for (size_t d = 0; d < devices.size(); ++d) {
        if (shares[d] == 0 || seconds[d] <= 0) continue;
        double rate = double(shares[d]) / seconds[d];
        // Smoothed, so one slow batch (a refit, another process) does not swing the split.
        photonRates_[d] = photonRates_[d] > 0 ? 0.5 * (photonRates_[d] + rate) : rate;
    }
    mergeBatchSums();
}

void Renderer::mergeBatchSums() {
    auto start = Clock::now();
    std::vector<Renderer*> devices = localDevices();
    size_t n = states_.size();
    if (n == 0) return;
    bool perPhoton = deviceDrains();
    if (batchStartCounts_.size() != n) {
        batchStartCounts_.resize(n);
        for (size_t i = 0; i < n; ++i) batchStartCounts_[i] = states_[i].count;
    }
    std::vector<uint32_t> counts(n, 0), deviceCounts(n);
    std::vector<double> flux(3 * n, 0.0);
    std::vector<cl_ulong> deviceFlux(3 * n);
    for (Renderer* device : devices) {
        cl::CommandQueue& queue = device->opencl_.queue();
        if (!device->batchCounts_()) {
            device->batchCounts_ = device->opencl_.createBuffer("the batch counts", n * sizeof(cl_uint), CL_MEM_READ_WRITE);
            device->batchFlux_ = device->opencl_.createBuffer("the batch flux", 3 * n * sizeof(cl_ulong), CL_MEM_READ_WRITE);
        }
        setKernelArguments(device->exportSumsKernel_.kernel, device->stateBuffer_, cl_uint(n), device->batchCounts_, device->batchFlux_);
        enqueueKernel(queue, device->exportSumsKernel_, n);
        queue.enqueueReadBuffer(device->batchCounts_, CL_TRUE, 0, n * sizeof(cl_uint), deviceCounts.data());
        queue.enqueueReadBuffer(device->batchFlux_, CL_TRUE, 0, 3 * n * sizeof(cl_ulong), deviceFlux.data());
        bool wide = device->plan_.accumulateInDouble;
        for (size_t i = 0; i < n; ++i) counts[i] += perPhoton ? deviceCounts[i] - batchStartCounts_[i] : deviceCounts[i];
        for (size_t k = 0; k < 3 * n; ++k) flux[k] += wide ? bitsToDouble(deviceFlux[k]) : double(bitsToFloat(deviceFlux[k]));
    }
    if (exchange_) exchange_->sum(counts, flux);
    if (perPhoton)
        for (size_t i = 0; i < n; ++i) counts[i] = batchStartCounts_[i] = saturatingAdd(batchStartCounts_[i], counts[i]);
    // The sums in each device's own form: doubles, or floats where it sums in float.
    std::vector<cl_ulong> wideFlux, narrowFlux;
    for (Renderer* device : devices) {
        bool wide = device->plan_.accumulateInDouble;
        std::vector<cl_ulong>& form = wide ? wideFlux : narrowFlux;
        if (form.empty()) {
            form.resize(3 * n);
            for (size_t k = 0; k < 3 * n; ++k) form[k] = wide ? doubleToBits(flux[k]) : floatToBits(float(flux[k]));
        }
        cl::CommandQueue& queue = device->opencl_.queue();
        queue.enqueueWriteBuffer(device->batchCounts_, CL_FALSE, 0, n * sizeof(cl_uint), counts.data());
        queue.enqueueWriteBuffer(device->batchFlux_, CL_FALSE, 0, 3 * n * sizeof(cl_ulong), form.data());
        setKernelArguments(device->importSumsKernel_.kernel, device->stateBuffer_, cl_uint(n), device->batchCounts_, device->batchFlux_);
        enqueueKernel(queue, device->importSumsKernel_, n);
    }
    // The writes read the host's vectors: done before they go.
    for (Renderer* device : devices) device->opencl_.queue().finish();
    stats_.mergeSeconds += secondsSince(start);
}

// The fixed eye pass, traced once by rank 0's lead: its HitPoints, tree and statistics.
void Renderer::shareEyePass() {
    if (!grouped()) return;
    if (exchange_) {
        std::vector<unsigned char> bytes;
        if (exchange_->isRoot()) {
            ByteWriter out;
            out.vector(hitPoints_);
            out.vector(tree_.nodes);
            out.value(tree_.depth);
            out.vector(states_);
            out.value(stats_.hitPointsFacingAway);
            bytes = std::move(out.bytes);
        }
        exchange_->broadcast(bytes);
        if (!exchange_->isRoot()) {
            ByteReader in(bytes);
            std::vector<HitPoint> hitPoints = in.vector<HitPoint>();
            HitPointTree tree;
            tree.nodes = in.vector<KdNode>();
            tree.depth = in.value<int>();
            std::vector<HitPointState> states = in.vector<HitPointState>();
            stats_.hitPointsFacingAway = in.value<uint64_t>();
            adoptEyePass(hitPoints, tree, states);
        }
    }
    for (auto& replica : replicas_) replica->adoptEyePass(hitPoints_, tree_, states_);
}

// An SPPM iteration's eye pass, split over every device of every process by their photon
// rates: each traces a stretch of the pixels, and the HitPoints (with the R0 their pass set
// for pixels seen the first time) are gathered in pixel order, the order one device would
// have made them in. Every process then builds the same tree from the same HitPoints. The
// shadow rays and auxiliary paths are split alike; their per-pixel sums stay where they were
// made and are added when an image is taken (summedOverDevices).
void Renderer::sharedStochasticEyePass() {
    std::vector<Renderer*> devices = localDevices();
    size_t pixels = size_t(scene_.camera.width) * scene_.camera.height;
    eyeSlots_.resize(pixels); // every device's share is read into its stretch of the slots
    auto start = Clock::now();
    auto processShare = [&](size_t total) -> std::pair<size_t, size_t> {
        if (!exchange_) return {0, total};
        std::vector<double> rates = processRates_.size() == size_t(exchange_->size()) ? processRates_
                                                                                       : std::vector<double>(size_t(exchange_->size()), 0.0);
        std::vector<uint64_t> shares = splitByWeight(total, rates);
        size_t first = std::accumulate(shares.begin(), shares.begin() + exchange_->rank(), uint64_t(0));
        return {first, size_t(shares[size_t(exchange_->rank())])};
    };
    // The devices' stretches of [first, first + count).
    auto deviceRanges = [&](size_t first, size_t count) {
        std::vector<uint64_t> shares = splitByWeight(count, photonRates_.size() == devices.size() ? photonRates_
                                                                                                : std::vector<double>(devices.size(), 0.0));
        std::vector<std::pair<size_t, size_t>> ranges;
        for (uint64_t share : shares) {
            ranges.push_back({first, first + share});
            first += share;
        }
        return ranges;
    };
    auto [firstPixel, pixelCount] = processShare(pixels);
    auto pixelRanges = deviceRanges(firstPixel, pixelCount);
    std::vector<float> radius2(pixels, 0.0f);
    std::vector<std::future<void>> traced;
    for (size_t d = 0; d < devices.size(); ++d)
        traced.push_back(std::async(std::launch::async, [&, device = devices[d], range = pixelRanges[d]] {
            device->traceEyePixels(range.first, range.second, eyeSlots_.data());
            if (range.second == range.first) return;
            if (!device->radii_()) device->radii_ = device->opencl_.createBuffer("the radii", pixels * sizeof(float), CL_MEM_READ_WRITE);
            setKernelArguments(device->exportRadiiKernel_.kernel, device->stateBuffer_, cl_uint(range.first), cl_uint(range.second),
                               device->radii_);
            enqueueKernel(device->opencl_.queue(), device->exportRadiiKernel_, range.second - range.first);
            device->opencl_.queue().enqueueReadBuffer(device->radii_, CL_TRUE, range.first * sizeof(float),
                                                      (range.second - range.first) * sizeof(float), radius2.data() + range.first);
        }));
    for (auto& t : traced) t.wait();
    for (auto& t : traced) t.get();
    stats_.eyeTraceSeconds += secondsSince(start);
    start = Clock::now();
    std::vector<HitPoint> mine;
    for (size_t p = firstPixel; p < firstPixel + pixelCount; ++p)
        if (eyeSlots_[p].pixel >= 0) mine.push_back(eyeSlots_[p]);
    std::vector<HitPoint> hitPoints;
    if (exchange_) {
        ByteWriter out;
        out.vector(mine);
        out.vector(std::vector<float>(radius2.begin() + firstPixel, radius2.begin() + firstPixel + pixelCount));
        size_t pixel = 0;
        for (const std::vector<unsigned char>& part : exchange_->gatherBytes(out.bytes)) {
            ByteReader in(part);
            std::vector<HitPoint> theirs = in.vector<HitPoint>();
            std::vector<float> theirRadius2 = in.vector<float>();
            if (pixel + theirRadius2.size() > pixels) throw std::runtime_error("the processes disagree on the pixel count");
            hitPoints.insert(hitPoints.end(), theirs.begin(), theirs.end());
            std::copy(theirRadius2.begin(), theirRadius2.end(), radius2.begin() + pixel);
            pixel += theirRadius2.size();
        }
    } else {
        hitPoints = std::move(mine);
    }
    hitPoints_ = std::move(hitPoints);
    keepReachable();
    if (hitPoints_.empty())
        tree_ = HitPointTree{};
    else
        buildStochasticTree();
    for (Renderer* device : devices) device->adoptEyePass(hitPoints_, tree_, radius2);
    stats_.treeSeconds += secondsSince(start);
    start = Clock::now();
    auto [firstHitPoint, hitPointCount] = processShare(hitPoints_.size());
    auto hitPointRanges = deviceRanges(firstHitPoint, hitPointCount);
    for (size_t d = 0; d < devices.size(); ++d) {
        devices[d]->traceAuxiliary(1, pixelRanges[d].first, pixelRanges[d].second);
        // One shadow sample per light per iteration: the iterations themselves average them.
        if (settings_.direct == DirectLight::Rays)
            devices[d]->sampleDirectLight(1, hitPointRanges[d].first, hitPointRanges[d].second);
    }
    for (Renderer* device : devices) device->opencl_.queue().finish();
    stats_.directSeconds += secondsSince(start);
}

std::vector<float4> Renderer::summedOverDevices(cl::Buffer Renderer::*buffer, size_t count) const {
    std::vector<float4> sum(count, float4{0, 0, 0, 0}), part(count);
    if (count == 0) return sum;
    std::vector<const Renderer*> devices{this};
    for (const auto& replica : replicas_) devices.push_back(replica.get());
    for (const Renderer* device : devices) {
        device->opencl_.queue().enqueueReadBuffer(device->*buffer, CL_TRUE, 0, count * sizeof(float4), part.data());
        for (size_t i = 0; i < count; ++i) {
            sum[i].x += part[i].x;
            sum[i].y += part[i].y;
            sum[i].z += part[i].z;
            sum[i].w += part[i].w;
        }
    }
    if (exchange_) {
        std::vector<float> values(4 * count);
        std::memcpy(values.data(), sum.data(), values.size() * sizeof(float));
        exchange_->sumAtRoot(values);
        std::memcpy(sum.data(), values.data(), values.size() * sizeof(float));
    }
    return sum;
}

std::vector<Renderer*> Renderer::localDevices() {
    std::vector<Renderer*> devices{this};
    for (auto& replica : replicas_) devices.push_back(replica.get());
    return devices;
}

void Renderer::adoptEyePass(const std::vector<HitPoint>& hitPoints, const HitPointTree& tree,
                            const std::vector<HitPointState>& states) {
    if (&states != &states_) states_ = states;
    statesStale_ = false;
    if (&hitPoints != &hitPoints_) hitPoints_ = hitPoints;
    createHitPointBuffers(); // sized by the HitPoints
    adoptHitPoints(tree);
}

void Renderer::adoptEyePass(const std::vector<HitPoint>& hitPoints, const HitPointTree& tree, const std::vector<float>& radius2) {
    cl::CommandQueue& queue = opencl_.queue();
    if (!radii_()) radii_ = opencl_.createBuffer("the radii", radius2.size() * sizeof(float), CL_MEM_READ_WRITE);
    queue.enqueueWriteBuffer(radii_, CL_FALSE, 0, radius2.size() * sizeof(float), radius2.data());
    setKernelArguments(importRadiiKernel_.kernel, stateBuffer_, cl_uint(radius2.size()), radii_);
    enqueueKernel(queue, importRadiiKernel_, radius2.size());
    statesStale_ = true;
    // The buffers were sized per pixel by beginOn.
    if (&hitPoints != &hitPoints_) hitPoints_ = hitPoints;
    if (!hitPoints_.empty())
        queue.enqueueWriteBuffer(hitPointBuffer_, CL_FALSE, 0, hitPoints_.size() * sizeof(HitPoint), hitPoints_.data());
    adoptHitPoints(tree);
}

// The tree of the HitPoints now in hitPoints_, refitted to the radii now on the device.
void Renderer::adoptHitPoints(const HitPointTree& tree) {
    if (&tree != &tree_) tree_ = tree;
    stats_.hitPoints = hitPoints_.size();
    stats_.eyePasses += 1;
    if (!hitPoints_.empty()) {
        uploadTreeNodes();
        refitTree();
    }
    opencl_.queue().finish(); // the writes read host memory the caller may free
}

} // namespace ppmcl
