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
// The eye pass (fixed or stochastic) is traced by one device, the lead of rank 0, and its
// HitPoints, tree and statistics copied to the others: traced twice, the HitPoints of two
// different devices could differ in the last bit, and then in count.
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
    replica->replica_ = true;
    // The lead's batch, also where a device's tuning would choose another: the image must not
    // depend on which devices took part.
    replica->settings_ = settings_;
    stats_.device += " + " + opencl.description().name;
    replicas_.push_back(std::move(replica));
}

void Renderer::tracePhotonShares(uint64_t firstPhoton, uint64_t photons) {
    std::vector<Renderer*> devices{this};
    for (auto& replica : replicas_) devices.push_back(replica.get());
    if (photonRates_.size() != devices.size()) photonRates_.assign(devices.size(), 0.0);
    // This process's stretch of the batch, by the processes' measured speeds.
    if (exchange_) {
        bool measured = std::all_of(photonRates_.begin(), photonRates_.end(), [](double r) { return r > 0; });
        double rate = measured ? std::accumulate(photonRates_.begin(), photonRates_.end(), 0.0) : 0.0;
        std::vector<uint64_t> shares = splitByWeight(photons, exchange_->gather(rate));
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
    std::vector<Renderer*> devices{this};
    for (auto& replica : replicas_) devices.push_back(replica.get());
    size_t n = states_.size();
    bool perPhoton = deviceDrains();
    if (batchStartCounts_.size() != n) {
        batchStartCounts_.resize(n);
        for (size_t i = 0; i < n; ++i) batchStartCounts_[i] = states_[i].count;
    }
    std::vector<uint32_t> counts(n, 0);
    std::vector<double> flux(3 * n, 0.0);
    std::vector<HitPointState> merged, read(n);
    for (Renderer* device : devices) {
        device->opencl_.queue().enqueueReadBuffer(device->stateBuffer_, CL_TRUE, 0, n * sizeof(HitPointState), read.data());
        bool wide = device->plan_.accumulateInDouble;
        for (size_t i = 0; i < n; ++i) {
            const HitPointState& s = read[i];
            counts[i] += perPhoton ? s.count - batchStartCounts_[i] : s.batchCount;
            const float batch[3] = {s.batchFlux.x, s.batchFlux.y, s.batchFlux.z};
            for (int c = 0; c < 3; ++c) flux[3 * i + c] += wide ? bitsToDouble(s.batchFluxWide[c]) : double(batch[c]);
        }
        // All devices agree on everything but the batch's sums: the lead's copy is the base.
        if (device == this) merged = read;
    }
    if (exchange_) exchange_->sum(counts, flux);
    for (size_t i = 0; i < n; ++i) {
        HitPointState& s = merged[i];
        if (perPhoton) s.count = batchStartCounts_[i] = saturatingAdd(batchStartCounts_[i], counts[i]);
        else s.batchCount = counts[i];
        // Both forms: each device's endBatch reads the one it accumulates in.
        s.batchFlux = float4{float(flux[3 * i]), float(flux[3 * i + 1]), float(flux[3 * i + 2]), 0.0f};
        for (int c = 0; c < 3; ++c) s.batchFluxWide[c] = doubleToBits(flux[3 * i + c]);
    }
    for (Renderer* device : devices)
        device->opencl_.queue().enqueueWriteBuffer(device->stateBuffer_, CL_TRUE, 0, n * sizeof(HitPointState), merged.data());
    stats_.mergeSeconds += secondsSince(start);
}

void Renderer::shareEyePass() {
    if (!grouped()) return;
    if (exchange_) {
        // A stochastic pass changes of the statistics only the R0 of pixels seen for the
        // first time, and all else is the same everywhere after every batch: only radius2
        // travels (4 bytes a pixel, not 80). The fixed pass's statistics travel once, whole.
        std::vector<unsigned char> bytes;
        if (exchange_->isRoot()) {
            refreshStates();
            ByteWriter out;
            out.vector(hitPoints_);
            out.vector(tree_.nodes);
            out.value(tree_.depth);
            if (stochastic()) {
                std::vector<float> radius2(states_.size());
                for (size_t i = 0; i < states_.size(); ++i) radius2[i] = states_[i].radius2;
                out.vector(radius2);
            } else {
                out.vector(states_);
            }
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
            std::vector<HitPointState> states;
            if (stochastic()) {
                refreshStates();
                states = states_;
                std::vector<float> radius2 = in.vector<float>();
                if (radius2.size() != states.size()) throw std::runtime_error("the processes disagree on the pixel count");
                for (size_t i = 0; i < states.size(); ++i) states[i].radius2 = radius2[i];
            } else {
                states = in.vector<HitPointState>();
            }
            stats_.hitPointsFacingAway = in.value<uint64_t>();
            adoptEyePass(hitPoints, tree, states);
        }
    }
    if (replicas_.empty()) return;
    refreshStates();
    for (auto& replica : replicas_) replica->adoptEyePass(hitPoints_, tree_, states_);
}

void Renderer::adoptEyePass(const std::vector<HitPoint>& hitPoints, const HitPointTree& tree,
                            const std::vector<HitPointState>& states) {
    hitPoints_ = hitPoints;
    tree_ = tree;
    states_ = states;
    statesStale_ = false;
    stats_.hitPoints = hitPoints_.size();
    stats_.eyePasses += 1;
    if (stochastic()) {
        // The buffers were sized per pixel by beginOn.
        if (!hitPoints_.empty())
            opencl_.queue().enqueueWriteBuffer(hitPointBuffer_, CL_FALSE, 0, hitPoints_.size() * sizeof(HitPoint), hitPoints_.data());
        opencl_.queue().enqueueWriteBuffer(stateBuffer_, CL_FALSE, 0, states_.size() * sizeof(HitPointState), states_.data());
    } else {
        createHitPointBuffers(); // the fixed eye pass's, sized by its HitPoints
    }
    if (!hitPoints_.empty()) {
        uploadTreeNodes();
        refitTree();
    }
    opencl_.queue().finish();
}

} // namespace ppmcl
