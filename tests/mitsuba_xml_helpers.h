// Small Mitsuba XML scenes for the translation's tests: written to a scratch directory,
// translated, and the refusals' messages (with their line numbers) returned.
#pragma once
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "scene/mitsuba/mitsuba_xml.h"
#include "scratch_files.h"
#include "util/errors.h"

namespace ppmcl::testing {

using nlohmann::json;

inline std::filesystem::path mitsubaDirectory() {
    static std::filesystem::path directory = freshDirectory("mitsuba-xml");
    return directory;
}

inline std::string writeXml(const std::string& name, const std::string& text) {
    std::filesystem::path path = mitsubaDirectory() / name;
    std::filesystem::create_directories(path.parent_path());
    std::ofstream(path) << text;
    return path.string();
}

// A scene of `body`, after a sensor (unless the body has one) on line 2 and 3.
inline std::string sceneText(const std::string& body) {
    std::string sensor = body.find("<sensor") == std::string::npos
                             ? "<sensor type=\"perspective\"><float name=\"fov\" value=\"45\"/>\n</sensor>\n"
                             : "\n\n";
    return "<scene version=\"3.0.0\">\n" + sensor + body + "\n</scene>\n";
}

// The 1-based line of the first `marker` in `text`.
inline int lineOf(const std::string& text, const std::string& marker) {
    size_t at = text.find(marker);
    EXPECT_NE(at, std::string::npos) << marker;
    return 1 + int(std::count(text.begin(), text.begin() + at, '\n'));
}

struct Translated {
    json scene;
    std::string notes;
};

inline Translated translate(const std::string& body, bool approximate = false, const std::string& name = "scene.xml") {
    std::string path = writeXml(name, sceneText(body));
    std::ostringstream notes;
    Translated out;
    out.scene = mitsuba::translateMitsubaXml(path, {approximate, &notes});
    out.notes = notes.str();
    return out;
}

// The message of the refusal; a test failure if the scene is accepted.
inline std::string refusal(const std::string& body, bool approximate = false, const std::string& name = "refused.xml") {
    std::string path = writeXml(name, sceneText(body));
    std::ostringstream notes;
    try {
        mitsuba::translateMitsubaXml(path, {approximate, &notes});
    } catch (const SceneError& e) {
        return e.what();
    }
    ADD_FAILURE() << "accepted: " << body;
    return "";
}

// "FILE:LINE: " of the refusal of `body`, whose offending element begins with `marker`.
inline std::string expectedPlace(const std::string& body, const std::string& marker, const std::string& name = "refused.xml") {
    return (mitsubaDirectory() / name).string() + ":" + std::to_string(lineOf(sceneText(body), marker)) + ": ";
}

// Refused at the line of `marker`, with a message holding `message`.
inline void expectRefusedAt(const std::string& body, const std::string& marker, const std::string& message) {
    std::string refused = refusal(body);
    EXPECT_EQ(refused.rfind(expectedPlace(body, marker), 0), 0u) << refused;
    EXPECT_NE(refused.find(message), std::string::npos) << refused;
}

inline void expectVector(const json& value, double x, double y, double z, double tolerance = 1e-12) {
    ASSERT_TRUE(value.is_array() && value.size() == 3) << value;
    EXPECT_NEAR(value[0].get<double>(), x, tolerance) << value;
    EXPECT_NEAR(value[1].get<double>(), y, tolerance) << value;
    EXPECT_NEAR(value[2].get<double>(), z, tolerance) << value;
}

} // namespace ppmcl::testing
