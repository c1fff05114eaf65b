// `ppmcl convert scene.xml -o scene.json`: the JSON scene a Mitsuba 3 XML scene translates to,
// the same translation render, info, bench and tune load, so a user can see what was understood.
#include <filesystem>
#include <iostream>

#include "cli/commands.h"
#include "scene/mitsuba/mitsuba_xml.h"
#include "util/atomic_file.h"

namespace ppmcl {

void addConvertCommand(CLI::App& app, std::function<int()>& run) {
    struct Options {
        std::string scene, output;
        bool approximate = false;
    };
    auto options = std::make_shared<Options>();
    CLI::App* sub = app.add_subcommand("convert", "Translate a Mitsuba 3 XML scene into ppmcl's JSON scene");
    sub->add_option("scene", options->scene, "Mitsuba 3 XML scene (.xml)")->required()->check(nonEmpty("a Mitsuba XML scene file"));
    sub->add_option("-o,--output", options->output, "JSON scene to write")->required()->check(nonEmpty("a JSON file name"));
    sub->add_flag("--approximate", options->approximate,
                  "render what ppmcl cannot by the nearest thing it can, listing each substitution on stderr");
    sub->callback([options, &run] {
        run = [options]() -> int {
            const Options& o = *options;
            if (!mitsuba::isMitsubaXml(o.scene))
                throw UsageError(o.scene + ": expected a Mitsuba 3 XML scene (.xml); JSON to XML is not implemented");
            asUsageError("-o", [&] {
                checkOutputFile(o.output);
                checkDistinctFiles({{"-o", o.output}}, {{"the scene", o.scene}});
            });
            nlohmann::json scene = mitsuba::translateMitsubaXml(o.scene, {o.approximate, &std::cerr});
            // Checked as render would load it; a field the loader cannot take yet is still written, with why.
            try {
                parseSceneDocument(scene, o.scene);
            } catch (const SceneError& e) {
                std::cerr << "ppmcl: note: the JSON is written, but ppmcl cannot render it yet: " << e.what() << "\n";
            }
            namespace fs = std::filesystem;
            mitsuba::rebaseFiles(scene, fs::path(o.scene).parent_path().string(), fs::path(o.output).parent_path().string());
            writeFileAtomically(o.output, scene.dump(2) + "\n");
            return ExitOk;
        };
    });
}

} // namespace ppmcl
