// `ppmcl convert scene.xml -o scene.json`: the JSON scene a Mitsuba 3 XML scene translates to,
// the same translation render, info, bench and tune load, so a user can see what was understood;
// `ppmcl convert scene.json -o scene.xml` the reverse, where it maps.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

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
    CLI::App* sub = app.add_subcommand("convert", "Translate a Mitsuba 3 XML scene into ppmcl's JSON scene, or the reverse");
    sub->add_option("scene", options->scene, "Mitsuba 3 XML scene (.xml), or a JSON scene")->required()->check(nonEmpty("a scene file"));
    sub->add_option("-o,--output", options->output, "JSON scene to write (from XML), or XML (from JSON)")
        ->required()
        ->check(nonEmpty("a file name"));
    sub->add_flag("--approximate", options->approximate,
                  "render what ppmcl cannot by the nearest thing it can, listing each substitution on stderr");
    sub->callback([options, &run] {
        run = [options]() -> int {
            const Options& o = *options;
            asUsageError("-o", [&] {
                checkOutputFile(o.output);
                checkDistinctFiles({{"-o", o.output}}, {{"the scene", o.scene}});
            });
            namespace fs = std::filesystem;
            if (!mitsuba::isMitsubaXml(o.scene)) {
                loadScene(o.scene); // every check of the JSON loader, duplicate fields included
                std::ifstream in(o.scene, std::ios::binary);
                std::stringstream text;
                text << in.rdbuf();
                writeFileAtomically(o.output, mitsuba::writeMitsubaXml(nlohmann::json::parse(text.str()), o.scene, o.output,
                                                                       {o.approximate, &std::cerr}));
                return ExitOk;
            }
            nlohmann::json scene = mitsuba::translateMitsubaXml(o.scene, {o.approximate, &std::cerr});
            // Checked as render would load it; a field the loader cannot take yet is still written, with why.
            try {
                parseSceneDocument(scene, o.scene);
            } catch (const SceneError& e) {
                std::cerr << "ppmcl: note: the JSON is written, but ppmcl cannot render it yet: " << e.what() << "\n";
            }
            mitsuba::rebaseFiles(scene, fs::path(o.scene).parent_path().string(), fs::path(o.output).parent_path().string());
            writeFileAtomically(o.output, scene.dump(2) + "\n");
            return ExitOk;
        };
    });
}

} // namespace ppmcl
