// Microbenchmarks (Google Benchmark) that estimate this machine's limits for what the photon
// pass does, on the host CPU in plain C++: the per-photon HitPoint update (the same
// compare-exchange on the count and three double additions), the kd-tree walk, BVH traversal
// and the BVH build. Compare their rates with `ppmcl render --stats-json` (photons_accepted /
// photon pass seconds) and with `--no-deposits`. Run: build/bench/ppmcl_microbenchmarks
#include <benchmark/benchmark.h>

#include <atomic>
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "accel/bvh.h"
#include "accel/kdtree.h"
#include "kernels/shared/estimator.h"
#include "kernels/shared/kdtree.h"
#include "render/radius_schedule.h"

using namespace ppmcl;

namespace {

struct AtomicHitPoint {
    std::atomic<uint32_t> count{0};
    std::atomic<uint64_t> sum[3] = {};
};

void addDouble(std::atomic<uint64_t>& bits, double value) {
    uint64_t expected = bits.load(std::memory_order_relaxed), desired;
    do {
        double current;
        std::memcpy(&current, &expected, sizeof current);
        current += value;
        std::memcpy(&desired, &current, sizeof desired);
    } while (!bits.compare_exchange_weak(expected, desired, std::memory_order_relaxed));
}

// Photons landing on runs of 30 neighbours of the thesis' sphere count of HitPoints (356,180);
// two threads race as the two PoCL threads do. update(hitPoint, schedule) is one update.
template <typename HitPoint, typename Update>
void updateRuns(benchmark::State& state, Update update) {
    static std::vector<HitPoint> hitPoints(356180);
    static RadiusSchedule schedule = makeRadiusSchedule(0.5, 0.5, CountingRule::Unit);
    std::mt19937 rng(state.thread_index());
    std::uniform_int_distribution<size_t> pick(0, hitPoints.size() - 31);
    for (auto _ : state) {
        size_t first = pick(rng);
        for (size_t i = first; i < first + 30; ++i) update(hitPoints[i], schedule);
    }
    state.SetItemsProcessed(state.iterations() * 30);
}

// The renderer's per-photon rule on the CPU: a compare-exchange on the count, three on the sums.
void HitPointUpdate(benchmark::State& state) {
    updateRuns<AtomicHitPoint>(state, [](AtomicHitPoint& h, const RadiusSchedule& schedule) {
        uint32_t k = h.count.load(std::memory_order_relaxed);
        float radius2;
        do {
            radius2 = radius2AfterPhotons(k, schedule.radius2.data(), schedule.tail());
        } while (!h.count.compare_exchange_weak(k, k + 1, std::memory_order_relaxed));
        for (auto& component : h.sum) addDouble(component, 1.0 / radius2);
    });
}
BENCHMARK(HitPointUpdate)->Threads(1)->Threads(2)->UseRealTime();

// The same updates with the count as a lock: one compare-exchange takes the HitPoint (its top
// bit set), plain additions, one store gives it back with k + 1. What the three
// compare-exchanges on the sums cost.
struct LockedHitPoint {
    std::atomic<uint32_t> count{0};
    double sum[3] = {};
};

void HitPointUpdateLocked(benchmark::State& state) {
    constexpr uint32_t kLocked = 0x80000000u;
    updateRuns<LockedHitPoint>(state, [](LockedHitPoint& h, const RadiusSchedule& schedule) {
        for (;;) {
            uint32_t k = h.count.load(std::memory_order_relaxed);
            if (k & kLocked) continue;
            float radius2 = radius2AfterPhotons(k, schedule.radius2.data(), schedule.tail());
            if (!h.count.compare_exchange_weak(k, k | kLocked, std::memory_order_acquire)) continue;
            for (double& component : h.sum) component += 1.0 / radius2;
            h.count.store(k + 1, std::memory_order_release);
            return;
        }
    });
}
BENCHMARK(HitPointUpdateLocked)->Threads(1)->Threads(2)->UseRealTime();

HitPointTreeSplit splitOf(const benchmark::State& state) {
    return state.range(0) == 0 ? HitPointTreeSplit::Median : HitPointTreeSplit::Morton;
}

// The kd-tree walk of kernels/shared/kdtree.h over HitPoints on a floor, every radius 0.01,
// for either split (0: median, 1: Morton). How many nodes each tests: tests/test_accel.cpp,
// HitPointTree.MedianSplitWalkTestsFewerNodes.
void KdTreeQuery(benchmark::State& state) {
    std::mt19937 rng(1);
    std::uniform_real_distribution<float> u(-4, 4);
    std::vector<HitPoint> points(231536);
    for (HitPoint& h : points) h.position = float4{u(rng), 0, u(rng), 0};
    HitPointTree tree = buildHitPointTree(points, splitOf(state));
    std::vector<float> maxRadius2(tree.nodes.size(), 1e-4f);
    size_t found = 0;
    for (auto _ : state) {
        float3 p = MAKE_FLOAT3(u(rng), 0, u(rng));
        for (int leaf = kdFindLeaf(0, p, tree.nodes.data(), maxRadius2.data(), tree.firstLeaf()); leaf >= 0;
             leaf = kdFindLeaf(kdSkipSubtree(leaf), p, tree.nodes.data(), maxRadius2.data(), tree.firstLeaf()))
            found += size_t(tree.nodes[leaf].count);
    }
    benchmark::DoNotOptimize(found);
    state.SetItemsProcessed(state.iterations());
}
BENCHMARK(KdTreeQuery)->Arg(0)->Arg(1);

// A stochastic eye pass builds a new tree every iteration: 640x480 HitPoints on a floor, in
// pixel order as the eye pass returns them; either split (0: median, 1: Morton, which the
// stochastic eye pass uses).
void KdTreeBuild(benchmark::State& state) {
    std::vector<HitPoint> pixels(640 * 480);
    for (int y = 0; y < 480; ++y)
        for (int x = 0; x < 640; ++x) pixels[size_t(y) * 640 + x].position = float4{(x - 320) / 40.0f, 0, (y - 100) / 20.0f, 0};
    // As the renderer does: the HitPoints copied into the same vector, the tree built in the
    // same memory every iteration.
    std::vector<HitPoint> points;
    HitPointTree tree;
    HitPointTreeBuilder builder;
    for (auto _ : state) {
        points.assign(pixels.begin(), pixels.end());
        builder.build(points, tree, splitOf(state));
        benchmark::DoNotOptimize(tree.nodes.data());
    }
    state.SetItemsProcessed(state.iterations() * int64_t(pixels.size()));
}
BENCHMARK(KdTreeBuild)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// Closest-hit BVH traversal through 100k random triangles.
void TraceRay(benchmark::State& state) {
    std::mt19937 rng(2);
    std::uniform_real_distribution<float> u(-1, 1);
    std::vector<Primitive> triangles(100000);
    for (Primitive& t : triangles) {
        t.type = PRIMITIVE_TRIANGLE;
        t.a = float4{u(rng) * 5, u(rng) * 5, u(rng) * 5, 0};
        t.edge1 = float4{u(rng) * 0.1f, u(rng) * 0.1f, u(rng) * 0.1f, 0};
        t.edge2 = float4{u(rng) * 0.1f, u(rng) * 0.1f, u(rng) * 0.1f, 0};
    }
    Bvh bvh = buildBvh(triangles);
    int hits = 0;
    for (auto _ : state) {
        float3 direction = normalize(MAKE_FLOAT3(u(rng), u(rng), u(rng)));
        int index, instanceMet;
        hits += traceRay(bvh.nodes.data(), bvh.primitives.data(), bvh.instances.data(), MAKE_FLOAT3(0, 0, 0), direction, 0, NO_HIT, 0, &index, &instanceMet) != NO_HIT;
    }
    benchmark::DoNotOptimize(hits);
    state.SetItemsProcessed(state.iterations());
}
BENCHMARK(TraceRay);

// The scene BVH's build over a height field of 999,698 triangles (the size of
// tools/make-terrain.py's terrain): --benchmark_filter=BvhBuild --benchmark_repetitions=3.
void BvhBuild(benchmark::State& state) {
    const int grid = 708;
    auto at = [&](int i, int j) {
        float x = i * 0.03f, z = j * 0.03f;
        return float4{x, 0.5f * std::sin(0.7f * x) * std::cos(0.5f * z) + 0.05f * std::sin(7.0f * x + 3.0f * z), z, 0};
    };
    auto minus = [](float4 a, float4 b) { return float4{a.x - b.x, a.y - b.y, a.z - b.z, 0}; };
    std::vector<Primitive> triangles;
    for (int j = 0; j + 1 < grid; ++j)
        for (int i = 0; i + 1 < grid; ++i) {
            Primitive t{};
            t.type = PRIMITIVE_TRIANGLE;
            t.a = at(i, j);
            t.edge1 = minus(at(i, j + 1), t.a);
            t.edge2 = minus(at(i + 1, j + 1), t.a);
            triangles.push_back(t);
            t.edge1 = t.edge2;
            t.edge2 = minus(at(i + 1, j), t.a);
            triangles.push_back(t);
        }
    for (auto _ : state) {
        Bvh bvh = buildBvh(triangles);
        benchmark::DoNotOptimize(bvh.nodes.data());
    }
    state.SetItemsProcessed(state.iterations() * int64_t(triangles.size()));
}
BENCHMARK(BvhBuild)->Unit(benchmark::kMillisecond);

} // namespace

BENCHMARK_MAIN();
