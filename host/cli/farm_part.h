// Render farms without an interconnect: `ppmcl render --part i/K` renders share i of K on
// its own machine, `ppmcl merge` combines the shares' EXR files (merge_command.cpp).
//
// A share is the whole render with its own range of the random streams (photon index ->
// stream, kernels/shared/optics.h rngCreate): part i traces the photons of the seed's stream
// that a single render of the same total would trace as its i-th K-th, and its eye passes
// and shadow samples are numbered from (i - 1) * floor(2^32 / K) on, so no share repeats
// another's photon, eye pass or shadow sample, and K shares are statistically independent.
// Part 1/1 is the plain render.
#pragma once
#include <cstdint>
#include <map>
#include <set>
#include <string>

#include "scene/scene.h"

namespace ppmcl {

// Up to 4096 shares, so that each one's eye passes and shadow samples have 2^20 numbers of
// their own (2^32 / K): a million SPPM iterations per share.
constexpr uint32_t kMaxFarmParts = 4096;

struct FarmPart {
    uint32_t index = 1, count = 1; // part `index` of `count`, 1 <= index <= count
};

// "i/K"; anything else (0/3, 4/3, a/b, 3) is a UsageError naming --part.
FarmPart parseFarmPart(const std::string& text);

// `settings.photons` is the total over all K parts (what --photons or the scene's
// render.photons says, so that the merged image has the photons asked for whatever K is);
// this part traces floor(N / K) of them, the first N mod K parts one more, starting where
// the parts before it end. Throws UsageError if N < K (a part would trace nothing).
void applyFarmPart(const FarmPart& part, RenderSettings& settings);

// The settings that change what a render estimates (not only how fast or with what noise):
// shares rendered with different ones are not merged. The batch is left out: a tuned batch
// differs from machine to machine and only paces refits and shadow samples.
std::string estimatorSettingsText(const RenderSettings& settings);

// FNV-1a (64-bit) of the scene file's bytes, in hex: the farm's machines may hold the scene
// at different paths, so shares are matched by its content.
std::string sceneFileHash(const std::string& path);

// The EXR attributes of a share, beside ppmcl:photons_emitted and ppmcl:scene.
namespace part_keys {
constexpr const char* kPart = "ppmcl:part";                   // "i/K", or "1,3/K" for a merge of parts 1 and 3
constexpr const char* kPhotonsTotal = "ppmcl:photons_total";  // N over all K parts
constexpr const char* kSceneHash = "ppmcl:scene_fnv1a";       // sceneFileHash
constexpr const char* kSeed = "ppmcl:seed";
constexpr const char* kEstimator = "ppmcl:estimator";         // estimatorSettingsText
} // namespace part_keys

// "1,3/4" for parts {1, 3} of 4; parsePartList reads it back (nullopt-like: false if malformed).
std::string formatPartList(const std::set<uint32_t>& indices, uint32_t count);
bool parsePartList(const std::string& text, std::set<uint32_t>& indices, uint32_t& count);

} // namespace ppmcl
