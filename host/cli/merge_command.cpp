// `ppmcl merge`: one image from the shares of a farm render (`ppmcl render --part i/K`,
// cli/farm_part.h), each weighed by the photons it traced.
//
// Why the photon counts are the weights: a share's pixel is L_i = u_i / (pi n_i)
// (../shared/PPM-MATH.md: u sums f_r Phi_p / R^2 over the photons the pixel received, n_i is
// every photon the share emitted), and one estimate from all the shares' photons is
// L = sum u_i / (pi sum n_i) = sum (n_i / N) L_i, N = sum n_i. That is exact for the u_i the
// shares have, but they are not the u a joint render would have: each share shrank its radii
// by its own photons only, so its R(k) is that of a render of n_i photons. The merge has the
// bias (the radius's blur) of a render of N / K photons and the variance of N photons
// gathered with those larger radii (so less than one render of N has); docs/render-farms.md
// has what that costs, measured. Light that needs no photon (emission seen by eye
// paths, direct light by shadow rays) is averaged over each share's eye passes or shadow
// samples; weighing it by photons is its own weight as far as the shares ran as many of those
// per photon, which they do with one batch (up to the first batches' ramp).
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <set>

#include "cli/commands.h"
#include "cli/farm_part.h"
#include "cli/units.h"
#include "film/image.h"
#include "util/atomic_file.h"

namespace ppmcl {

namespace {

namespace fs = std::filesystem;

struct Share {
    std::string path;
    Image image;
    std::map<std::string, std::string> attributes;
    std::set<uint32_t> parts;
    uint32_t partCount = 0;
    uint64_t photons = 0;

    const std::string& attribute(const char* key) const {
        auto found = attributes.find(key);
        if (found == attributes.end())
            throw UsageError(path + ": not a part of a farm render: it has no " + key +
                             " attribute (render each part with `ppmcl render --part i/K -o PART.exr`)");
        return found->second;
    }
    std::string describeParts() const {
        return parts.size() == 1 ? "part " + formatPartList(parts, partCount) : "parts " + formatPartList(parts, partCount);
    }
};

Share readShare(const std::string& path) {
    std::error_code error;
    if (!fs::exists(path, error)) throw UsageError(path + ": no such file (expected a part's EXR file)");
    if (fs::is_directory(path, error)) throw UsageError(path + ": a directory, expected a part's EXR file");
    Share share;
    share.path = path;
    share.image = asUsageError("", [&] { return readImage(path, &share.attributes); });
    // A PNG holds 8-bit sRGB, clamped at 1: averaging it would not average the radiance.
    if (std::string format = imageFileFormat(path); format != "openexr")
        throw UsageError(path + ": a " + format + " image, expected a part's EXR file (linear float)");
    const std::string& parts = share.attribute(part_keys::kPart);
    if (!parsePartList(parts, share.parts, share.partCount))
        throw UsageError(path + ": " + part_keys::kPart + ": expected i/K or a list i,j/K (1 <= i <= K <= " +
                         std::to_string(kMaxFarmParts) + "), got \"" + parts + "\"");
    const std::string& photons = share.attribute("ppmcl:photons_emitted");
    std::optional<uint64_t> count = parseCount(photons);
    if (!count || *count == 0)
        throw UsageError(path + ": ppmcl:photons_emitted: expected the photons the part traced, a whole number > 0, got \"" +
                         photons + "\"");
    share.photons = *count;
    for (const char* key : {part_keys::kSceneHash, part_keys::kSeed, part_keys::kEstimator, "ppmcl:scene"})
        share.attribute(key);
    return share;
}

std::vector<std::string> splitSettings(const std::string& text) {
    std::vector<std::string> items;
    for (size_t start = 0;;) {
        size_t comma = text.find(", ", start);
        items.push_back(text.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
        if (comma == std::string::npos) return items;
        start = comma + 2;
    }
}

// Throws UsageError naming `share` if it is not a part of the render `first` is a part of,
// or holds a part that an earlier share holds.
void checkMatches(const Share& share, const Share& first, const std::map<uint32_t, std::string>& holders) {
    auto refuse = [&](const std::string& what) {
        throw UsageError(share.path + ": " + what + ": expected the parts of one render");
    };
    const std::string& scene = share.attribute("ppmcl:scene");
    const std::string& firstScene = first.attribute("ppmcl:scene");
    if (share.image.width != first.image.width || share.image.height != first.image.height)
        refuse(std::to_string(share.image.width) + "x" + std::to_string(share.image.height) + " pixels, but " + first.path +
               " has " + std::to_string(first.image.width) + "x" + std::to_string(first.image.height));
    if (share.attribute(part_keys::kSceneHash) != first.attribute(part_keys::kSceneHash))
        refuse("rendered from the scene " + scene + ", but " + first.path + " from " + firstScene +
               (scene == firstScene ? " with other contents" : "") + " (" + part_keys::kSceneHash + " " +
               share.attribute(part_keys::kSceneHash) + " against " + first.attribute(part_keys::kSceneHash) + ")");
    if (share.partCount != first.partCount)
        refuse(share.describeParts() + ", but " + first.path + " is of " + std::to_string(first.partCount) + " parts");
    if (share.attribute(part_keys::kSeed) != first.attribute(part_keys::kSeed))
        refuse("seed " + share.attribute(part_keys::kSeed) + ", but " + first.path + " seed " + first.attribute(part_keys::kSeed) +
               " (a part's photons are its range of the seed's stream)");
    if (share.attribute(part_keys::kEstimator) != first.attribute(part_keys::kEstimator)) {
        // Only the settings that differ, of the list estimatorSettingsText writes.
        std::vector<std::string> mine = splitSettings(share.attribute(part_keys::kEstimator)),
                                 theirs = splitSettings(first.attribute(part_keys::kEstimator));
        std::string these, those;
        for (size_t i = 0; i < std::max(mine.size(), theirs.size()); ++i) {
            std::string a = i < mine.size() ? mine[i] : "", b = i < theirs.size() ? theirs[i] : "";
            if (a == b) continue;
            these += (these.empty() ? "" : ", ") + a;
            those += (those.empty() ? "" : ", ") + b;
        }
        refuse("rendered with " + these + ", but " + first.path + " with " + those);
    }
    for (uint32_t index : share.parts)
        if (holders.count(index))
            throw UsageError(share.path + ": part " + std::to_string(index) + "/" + std::to_string(share.partCount) +
                             " again: " + holders.at(index) + " holds it too; expected each part once");
}

} // namespace

void addMergeCommand(CLI::App& app, std::function<int()>& run) {
    struct Options {
        std::vector<std::string> parts;
        std::string output;
    };
    auto options = std::make_shared<Options>();
    CLI::App* sub = app.add_subcommand("merge", "Combine the parts of a farm render (render --part i/K), weighed by their photons");
    sub->add_option("parts", options->parts, "the parts' EXR files")->required()->check(nonEmpty("a part's EXR file"));
    sub->add_option("-o,--output", options->output, "the merged image: .exr (linear float) or .png (sRGB)")
        ->required()
        ->check(nonEmpty("an image path ending in .exr or .png"));
    sub->callback([options, &run] {
        run = [options]() -> int {
            asUsageError("-o", [&] { checkOutputPath(options->output); });
            std::vector<NamedPath> inputs;
            for (const std::string& part : options->parts) inputs.push_back({"a part", part});
            asUsageError("", [&] { checkDistinctFiles({{"-o", options->output}}, inputs); });
            // Every share is read and checked before anything is written: a refusal leaves no output.
            std::vector<Share> shares;
            std::map<uint32_t, std::string> holders; // part index -> the file that holds it
            uint64_t photons = 0;
            for (const std::string& path : options->parts) {
                shares.push_back(readShare(path));
                if (shares.size() > 1) checkMatches(shares.back(), shares.front(), holders);
                for (uint32_t index : shares.back().parts) holders[index] = path;
                photons += shares.back().photons;
            }
            const Share& first = shares.front();
            Image merged(first.image.width, first.image.height);
            for (size_t i = 0; i < merged.rgb.size(); ++i) {
                double sum = 0;
                for (const Share& share : shares) sum += double(share.photons) * share.image.rgb[i];
                merged.rgb[i] = float(sum / double(photons));
            }
            std::set<uint32_t> all;
            for (const auto& [index, path] : holders) all.insert(index);
            std::map<std::string, std::string> metadata = first.attributes; // a merge of some parts is itself a part
            metadata[part_keys::kPart] = formatPartList(all, first.partCount);
            metadata["ppmcl:photons_emitted"] = std::to_string(photons);
            writeImage(merged, options->output, metadata);
            std::printf("merged:              %s %s, %s photons\n", all.size() == 1 ? "part" : "parts",
                        formatPartList(all, first.partCount).c_str(), formatCount(double(photons)).c_str());
            if (all.size() < first.partCount) {
                std::set<uint32_t> missing;
                for (uint32_t index = 1; index <= first.partCount; ++index)
                    if (!all.count(index)) missing.insert(index);
                std::string which = missing.size() == 1  ? "part " + formatPartList(missing, first.partCount) + " is"
                                    : missing.size() <= 16 ? "parts " + formatPartList(missing, first.partCount) + " are"
                                                           : std::to_string(missing.size()) + " of the " +
                                                                 std::to_string(first.partCount) + " parts are";
                std::fprintf(stderr, "ppmcl: note: %s missing; the image holds the photons of the parts given\n", which.c_str());
            }
            std::printf("wrote:               %s\n", options->output.c_str());
            return ExitOk;
        };
    });
}

} // namespace ppmcl
