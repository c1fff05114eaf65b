// `ppmcl compare`: RMSE and relMSE of an image against a reference, over the whole image
// and optionally a region.
#include <cstdio>
#include <iostream>
#include <optional>
#include <stdexcept>

#include "cli/commands.h"
#include "film/metrics.h"

namespace ppmcl {

void addCompareCommand(CLI::App& app, std::function<int()>& run) {
    struct Options {
        std::string image, reference;
        std::vector<int> roi;
    };
    auto options = std::make_shared<Options>();
    CLI::App* sub = app.add_subcommand("compare", "Error of an image against a reference image");
    sub->add_option("image", options->image, "image (EXR linear, PNG sRGB-decoded)")->required()->check(nonEmpty("an image file"));
    sub->add_option("reference", options->reference, "reference image, same size")->required()->check(nonEmpty("an image file"));
    sub->add_option("--roi", options->roi, "x0,y0,x1,y1 (inclusive, row 0 at the top)")->delimiter(',')->expected(4);
    sub->callback([options, &run] {
        run = [options]() -> int {
            Image image = readImageForComparison(options->image), reference = readImageForComparison(options->reference);
            auto compare = [&](Region region, const std::string& context) {
                try {
                    return compareImages(image, reference, region);
                } catch (const std::invalid_argument& e) {
                    throw UsageError(context + ": " + e.what());
                }
            };
            ImageError all = compare(Region{}, options->image + " against " + options->reference);
            // The region is checked before anything is printed, so a refusal leaves no half answer.
            std::optional<ImageError> part;
            if (!options->roi.empty()) {
                const auto& r = options->roi;
                part = compare(Region{r[0], r[1], r[2], r[3]},
                               "--roi " + std::to_string(r[0]) + "," + std::to_string(r[1]) + "," + std::to_string(r[2]) + "," +
                                   std::to_string(r[3]) + ": expected x0,y0,x1,y1 (inclusive) inside the " +
                                   std::to_string(image.width) + "x" + std::to_string(image.height) + " image");
            }
            std::printf("image:  RMSE %.6g  relMSE %.6g\n", all.rmse, all.relMse);
            if (part) std::printf("region: RMSE %.6g  relMSE %.6g\n", part->rmse, part->relMse);
            return ExitOk;
        };
    });
}

} // namespace ppmcl
