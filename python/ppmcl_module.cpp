// The Python module: scenes, the progressive Renderer and its images as numpy arrays, for
// scripting experiments without shelling out to the CLI. It drives the same Renderer, settings
// table and scene loader as `ppmcl render`, so one seed gives one image either way, and its
// exceptions carry the messages the CLI prints (without the "ppmcl: " prefix).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <chrono>
#include <cstring>
#include <memory>
#include <optional>
#include <string>

#include "device/opencl_context.h"
#include "device/tuning_cache.h"
#include "film/image.h"
#include "render/renderer.h"
#include "scene/scene_loader.h"
#include "scene/settings_table.h"

namespace py = pybind11;
using namespace ppmcl;

namespace {

// ppmcl.Error and its kinds, each also the Python exception a caller would catch for it.
PyObject* errorType = nullptr;
PyObject* sceneErrorType = nullptr;
PyObject* usageErrorType = nullptr;
PyObject* deviceErrorType = nullptr;
PyObject* outputErrorType = nullptr;

PyObject* addErrorType(py::module_& m, const char* name, py::tuple bases, const char* doc) {
    std::string qualified = std::string("ppmcl.") + name;
    PyObject* type = PyErr_NewExceptionWithDoc(qualified.c_str(), doc, bases.ptr(), nullptr);
    if (!type) throw py::error_already_set();
    m.add_object(name, py::handle(type));
    return type;
}

void translateErrors(std::exception_ptr thrown) {
    try {
        if (thrown) std::rethrow_exception(thrown);
    } catch (const SceneError& e) {
        PyErr_SetString(sceneErrorType, e.what());
    } catch (const UsageError& e) {
        PyErr_SetString(usageErrorType, e.what());
    } catch (const DeviceError& e) {
        PyErr_SetString(deviceErrorType, e.what());
    } catch (const OutputError& e) {
        PyErr_SetString(outputErrorType, e.what());
    } catch (const Error& e) {
        PyErr_SetString(errorType, e.what());
    } catch (const cl::Error& e) {
        // As reportFailure (host/cli/commands.cpp) words it.
        PyErr_SetString(deviceErrorType, ("OpenCL call failed: " + describeClError(e)).c_str());
    }
}

// A keyword argument's name for a setting of the table: its flag, '-' written '_'.
std::string keywordOf(const Setting& setting) {
    std::string name = setting.flag;
    for (char& c : name)
        if (c == '-') c = '_';
    return name;
}

const Setting* findSettingByKeyword(const std::string& keyword) {
    for (const Setting& s : renderSettingsTable())
        if (keywordOf(s) == keyword) return &s;
    return nullptr;
}

std::string keywordList() {
    std::string list;
    for (const Setting& s : renderSettingsTable()) list += (list.empty() ? "" : ", ") + keywordOf(s);
    return list;
}

// A keyword's value, checked against the setting's range as the CLI and the scene loader
// check theirs: a str as the command line's text ("10M", "30s", "auto", "fixed"), a number as
// a scene file's.
SettingValue checkedValue(const Setting& setting, const std::string& keyword, const py::handle& value) {
    std::optional<SettingValue> checked;
    bool integral = setting.type == SettingType::Count;
    if (py::isinstance<py::str>(value)) {
        checked = tryParseSettingText(setting, value.cast<std::string>());
    } else if (py::isinstance<py::bool_>(value)) {
        // bool is an int in Python; True is no photon count.
    } else if (py::isinstance<py::int_>(value)) {
        if (integral) {
            std::optional<uint64_t> count;
            try {
                count = value.cast<uint64_t>();
            } catch (const py::cast_error&) { // negative, or beyond 2^64 - 1: refused below
            }
            if (count) checked = checkCount(setting, *count);
        } else if (setting.type != SettingType::Choice) {
            checked = checkNumber(setting, value.cast<double>());
        }
    } else if (py::isinstance<py::float_>(value) && !integral && setting.type != SettingType::Choice) {
        checked = checkNumber(setting, value.cast<double>());
    }
    if (!checked)
        throw UsageError(keyword + ": expected " + expectedValue(setting, true) + ", got " + py::repr(value).cast<std::string>());
    return *checked;
}

// What the Renderer refers to, kept alive with it: its own copy of the scene and the OpenCL
// context (members destroyed in reverse order, the Renderer first).
class PythonRenderer {
public:
    PythonRenderer(const Scene& scene, const py::object& device, const py::kwargs& keywords) : scene_(scene) {
        RenderSettings settings = scene_.render;
        bool batchGiven = false, workGroupGiven = false;
        for (const auto& [key, value] : keywords) {
            std::string keyword = key.cast<std::string>();
            if (value.is_none()) continue; // as if not given: the scene's value
            if (keyword == "aov") { // render --aov's list: the layers aovs() returns
                if (!py::isinstance<py::str>(value)) throw UsageError("aov: expected a str such as \"albedo,normal\"");
                settings.auxiliaryImages = parseAuxiliaryImages("aov", value.cast<std::string>());
                continue;
            }
            const Setting* setting = findSettingByKeyword(keyword);
            if (!setting) throw UsageError(keyword + ": not a render setting; expected one of " + keywordList());
            setting->apply(settings, checkedValue(*setting, keyword, value));
            batchGiven |= keyword == "batch";
            workGroupGiven |= keyword == "work_group";
        }
        // As render: `time` or `halt_noise` alone renders until it stops it, not until the scene's photon count.
        auto given = [&](const char* keyword) { return keywords.contains(keyword) && !keywords[keyword].is_none(); };
        if ((given("time") || given("halt_noise")) && !given("photons")) settings.photons = uint64_t(1) << 50;
        std::string selector = device.is_none() ? "" : py::str(device).cast<std::string>();
        py::gil_scoped_release unlocked;
        opencl_ = std::make_unique<OpenClContext>(selector);
        if (!batchGiven && !workGroupGiven) applyTuning(settings, opencl_->description().name);
        renderer_ = std::make_unique<Renderer>(scene_, settings, *opencl_,
                                               workGroupGiven ? WorkGroupRequest::Required : WorkGroupRequest::Preferred);
        renderer_->begin();
    }

    uint64_t step(uint64_t photons) {
        py::gil_scoped_release unlocked;
        return renderer_->step(photons);
    }

    // Steps until the photon count or the time limit, as `ppmcl render` does; Ctrl-C stops
    // it between batches with KeyboardInterrupt, the render kept.
    uint64_t run() {
        uint64_t emitted = 0;
        double limit = renderer_->settings().timeLimitSeconds;
        while (!renderer_->finished()) {
            emitted += step(0);
            if (PyErr_CheckSignals() != 0) throw py::error_already_set();
            if (limit > 0 && renderer_->elapsedSeconds() >= limit) break;
            if (renderer_->settings().haltNoise > 0) {
                observeNoise(*renderer_, noise_);
                if (reachedHaltNoise(*renderer_, noise_)) break;
            }
        }
        return emitted;
    }

    // The estimated relMSE that halt_noise stops at (None before run() has made one).
    std::optional<double> estimatedRelMse() const { return noise_.relMse(); }

    const Renderer& renderer() const { return *renderer_; }
    const OpenClContext& opencl() const { return *opencl_; }

private:
    Scene scene_;
    std::unique_ptr<OpenClContext> opencl_;
    std::unique_ptr<Renderer> renderer_;
    NoiseEstimate noise_;
};

py::array_t<float> toArray(const Image& image) {
    py::array_t<float> array({image.height, image.width, 3});
    std::memcpy(array.mutable_data(), image.rgb.data(), image.rgb.size() * sizeof(float));
    return array;
}

py::dict statsDict(const RenderStats& s) {
    py::dict d;
    d["device"] = s.device;
    d["compile_seconds"] = s.compileSeconds;
    d["bvh_seconds"] = s.bvhSeconds;
    d["eye_pass_seconds"] = s.eyePassSeconds;
    d["photon_pass_seconds"] = s.photonPassSeconds;
    d["eye_trace_seconds"] = s.eyeTraceSeconds;
    d["tree_seconds"] = s.treeSeconds;
    d["direct_seconds"] = s.directSeconds;
    d["eye_passes"] = s.eyePasses;
    d["hit_points"] = s.hitPoints;
    d["hit_points_facing_away"] = s.hitPointsFacingAway;
    d["photons_emitted"] = s.photonsEmitted;
    d["max_photons_at_hit_point"] = s.maxPhotonsAtHitPoint;
    d["photons_accepted"] = s.photonsAccepted;
    d["batches"] = s.batches;
    d["photons_per_second"] = s.photonsPerSecond();
    return d;
}

py::dict deviceDict(const DeviceDescription& d) {
    py::dict out;
    out["index"] = d.index;
    out["name"] = d.name;
    out["platform"] = d.platform;
    out["version"] = d.version;
    out["driver"] = d.driver;
    out["type"] = d.type;
    out["global_memory"] = d.globalMemory;
    out["compute_units"] = d.computeUnits;
    out["max_allocation"] = d.maxAllocation;
    out["fp64"] = d.fp64;
    out["int64_atomics"] = d.int64Atomics;
    return out;
}

} // namespace

PYBIND11_MODULE(ppmcl, m) {
    m.doc() = "ppmcl: progressive photon mapping (Hachisuka et al. 2008) on any OpenCL device";

    py::tuple exceptionBase = py::make_tuple(py::handle(PyExc_Exception));
    errorType = addErrorType(m, "Error", exceptionBase, "Any failure ppmcl reports; the message is the CLI's.");
    sceneErrorType = addErrorType(m, "SceneError", py::make_tuple(py::handle(errorType), py::handle(PyExc_ValueError)),
                                  "A scene file or dict: \"FILE: FIELD: expected ..., got ...\".");
    usageErrorType = addErrorType(m, "UsageError", py::make_tuple(py::handle(errorType), py::handle(PyExc_ValueError)),
                                  "A setting, a device choice or an input file other than the scene.");
    deviceErrorType = addErrorType(m, "DeviceError", py::make_tuple(py::handle(errorType), py::handle(PyExc_RuntimeError)),
                                   "The OpenCL platform, device, program or a buffer.");
    outputErrorType = addErrorType(m, "OutputError", py::make_tuple(py::handle(errorType), py::handle(PyExc_OSError)),
                                   "An output that could not be written.");
    py::register_exception_translator(translateErrors);

    py::class_<Scene>(m, "Scene", "A scene, loaded and checked (docs/scene-format.md)")
        .def_static(
            "load", [](const std::string& path, bool approximate) { return loadScene(path, {approximate, nullptr}); },
            py::arg("path"), py::arg("approximate") = false,
            "A JSON scene file, or a Mitsuba 3 XML one (approximate: substitute what ppmcl cannot render)")
        .def_static(
            "from_dict",
            [](const py::dict& document, const std::string& path) {
                std::string text = py::module_::import("json").attr("dumps")(document).cast<std::string>();
                return parseScene(text, path);
            },
            py::arg("document"), py::arg("path") = "<dict>",
            "A JSON scene as a dict; `path` names it in messages, and relative file names start from its directory")
        .def_property_readonly("path", [](const Scene& s) { return s.path; })
        .def_property_readonly("width", [](const Scene& s) { return s.camera.width; })
        .def_property_readonly("height", [](const Scene& s) { return s.camera.height; });

    std::string rendererDoc = "Renderer(scene, device=None, **settings): a progressive render, its kernels built and its "
                              "first eye pass run.\ndevice: an index from ppmcl.devices() or part of a name (None: the first, "
                              "or $PPMCL_DEVICE).\nsettings override the scene's render block; None leaves one as it is:\n";
    for (const Setting& s : renderSettingsTable())
        rendererDoc += "  " + keywordOf(s) + ": " + s.meaning + "; " + expectedValue(s, true) + " (default " + s.defaultText + ")\n";
    py::class_<PythonRenderer>(m, "Renderer", rendererDoc.c_str())
        .def(py::init<const Scene&, const py::object&, const py::kwargs&>(), py::arg("scene"), py::arg("device") = py::none())
        .def("step", &PythonRenderer::step, py::arg("photons") = 0,
             "Traces one batch of at most `photons` (0: the batch size); returns how many were emitted, 0 once finished")
        .def("run", &PythonRenderer::run, "Steps until the photon count or the time limit; returns the photons emitted")
        .def("snapshot", [](const PythonRenderer& r) { return toArray(r.renderer().snapshot()); },
             "The current estimate: linear RGB, float32, shape (height, width, 3), row 0 at the top")
        .def(
            "aovs",
            [](const PythonRenderer& r) {
                Image image = r.renderer().snapshot();
                py::dict layers;
                for (const ImageLayer& layer : image.layers) {
                    py::array_t<float> array({size_t(image.height), size_t(image.width), layer.channels.size()});
                    std::memcpy(array.mutable_data(), layer.values.data(), layer.values.size() * sizeof(float));
                    layers[py::str(layer.name)] = array;
                }
                return layers;
            },
            "The auxiliary images asked for with aov=\"albedo,normal,depth\": a dict of float32 arrays (H, W, C)")
        .def_property_readonly("estimated_rel_mse", &PythonRenderer::estimatedRelMse,
                               "run()'s reference-free relMSE estimate (halt_noise), or None")
        .def("stats", [](const PythonRenderer& r) { return statsDict(r.renderer().stats()); },
             "Timings and counts (reads the HitPoints back: call per snapshot, not per step)")
        .def_property_readonly("photons_emitted", [](const PythonRenderer& r) { return r.renderer().photonsEmitted(); })
        .def_property_readonly("finished", [](const PythonRenderer& r) { return r.renderer().finished(); })
        .def_property_readonly("device", [](const PythonRenderer& r) { return deviceDict(r.opencl().description()); });

    m.def(
        "devices",
        [] {
            py::list out;
            for (const DeviceDescription& d : listDevices()) out.append(deviceDict(d));
            return out;
        },
        "Every OpenCL device, numbered as Renderer's device takes them");
    m.def(
        "read_image",
        [](const std::string& path) {
            try {
                return toArray(readImage(path));
            } catch (const Error&) {
                throw;
            } catch (const std::runtime_error& e) {
                throw UsageError(e.what());
            }
        },
        py::arg("path"), "An EXR's or PNG's colour as float32 (height, width, 3), linear RGB");
}
