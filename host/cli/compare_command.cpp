// `ppmcl compare`: RMSE and relMSE of an image against a reference, over the whole image
// and optionally a region.
#include <cstdio>
#include <iostream>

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
    sub->add_option("image", options->image)->required();
    sub->add_option("reference", options->reference)->required();
    sub->add_option("--roi", options->roi, "x0,y0,x1,y1 (inclusive, row 0 at the top)")->delimiter(',')->expected(4);
    sub->callback([options, &run] {
        run = [options]() -> int {
            try {
                Image image = readImage(options->image), reference = readImage(options->reference);
                ImageError all = compareImages(image, reference);
                std::printf("image:  RMSE %.6g  relMSE %.6g\n", all.rmse, all.relMse);
                if (!options->roi.empty()) {
                    const auto& r = options->roi;
                    ImageError part = compareImages(image, reference, Region{r[0], r[1], r[2], r[3]});
                    std::printf("region: RMSE %.6g  relMSE %.6g\n", part.rmse, part.relMse);
                }
            } catch (const std::exception& e) {
                std::cerr << "ppmcl: " << e.what() << "\n";
                return ExitBadInput;
            }
            return ExitOk;
        };
    });
}

} // namespace ppmcl
