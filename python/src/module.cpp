// clps._clps: the Python bindings of the library (docs/python.md). Thin: every function converts
// numpy arrays to the library's types and back, and calls the code the tools call; checks of
// the inputs themselves live in the library (ps::fromArrays, render::sceneRequest, ...), so the
// package and the tools refuse the same things with the same messages.
//
// Errors: ps::InputError and any other clps::Error become clps.InputError (a ValueError), the
// OpenCL layer's errors clps.DeviceError (a RuntimeError); both derive from clps.Error.
// Device work runs with the GIL released; the progress callback re-acquires it, checks for Ctrl-C
// (PyErr_CheckSignals) and calls the user's callback, whose exception (KeyboardInterrupt included)
// unwinds the estimator and reaches the caller.
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <cstring>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "clps/infer/unet4d_estimator.hpp"
#include "clps/nn/heatmap.hpp"
#include "clps/nn/model_file.hpp"
#include "clps/ps/classical.hpp"
#include "clps/ps/dataset_io.hpp"
#include "clps/ps/evaluation.hpp"
#include "clps/ps/integration.hpp"
#include "clps/ps/light_subset.hpp"
#include "clps/ps/requantisation.hpp"
#include "clps/ps/outputs.hpp"
#include "clps/ps/surface_outputs.hpp"
#include "clps/render/scene_io.hpp"
#include "clps/runtime/context.hpp"
#include "clps/runtime/device.hpp"
#include "clps/runtime/error.hpp"
#include "clps/util/paths.hpp"

namespace py = pybind11;
using namespace clps;

namespace {

// ---- arrays ----------------------------------------------------------------------------------

std::vector<size_t> shapeOf(const py::array& a) {
  std::vector<size_t> s;
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s.push_back(static_cast<size_t>(a.shape(i)));
  return s;
}

// A numeric array as C-order float32 values; anything else (strings, objects) is an InputError
// naming the argument.
std::vector<float> floatValues(const py::handle& obj, const std::string& what, std::vector<size_t>& shape) {
  const py::array any = py::array::ensure(obj);
  if (!any) throw ps::InputError(what + ": expected a numpy array (or something numpy.asarray accepts)");
  const char kind = any.dtype().kind();
  if (kind != 'b' && kind != 'i' && kind != 'u' && kind != 'f')
    throw ps::InputError(what + ": dtype " + std::string(py::str(any.dtype())) + " is not numeric");
  const auto f = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(any);
  shape = shapeOf(f);
  return std::vector<float>(f.data(), f.data() + f.size());
}

template <typename T>
py::array_t<T> toArray(const std::vector<T>& v, const std::vector<size_t>& shape) {
  py::array_t<T> a(shape);
  std::memcpy(a.mutable_data(), v.data(), v.size() * sizeof(T));
  return a;
}

py::array_t<bool> maskArray(const std::vector<uint8_t>& mask, int height, int width) {
  py::array_t<bool> a({static_cast<size_t>(height), static_cast<size_t>(width)});
  bool* d = a.mutable_data();
  for (size_t i = 0; i < mask.size(); ++i) d[i] = mask[i] != 0;
  return a;
}

std::vector<uint8_t> maskValues(const py::handle& obj, const std::string& what, std::vector<size_t>& shape) {
  const std::vector<float> v = floatValues(obj, what, shape);
  std::vector<uint8_t> m(v.size());
  for (size_t i = 0; i < v.size(); ++i) m[i] = v[i] != 0;
  return m;
}

// Normals [H][W][3] from an array, checked against an expected size when given.
std::vector<float> normalValues(const py::handle& obj, const std::string& what, int& height, int& width) {
  std::vector<size_t> shape;
  std::vector<float> n = floatValues(obj, what, shape);
  if (shape.size() != 3 || shape[2] != 3 || shape[0] == 0 || shape[1] == 0)
    throw ps::InputError(what + ": expected an [H, W, 3] array of normals, got " + std::to_string(shape.size()) +
                         " dimensions" + (shape.size() == 3 ? " of shape (" + std::to_string(shape[0]) + ", " +
                                                                  std::to_string(shape[1]) + ", " + std::to_string(shape[2]) + ")"
                                                            : std::string()));
  if (height > 0 && (static_cast<int>(shape[0]) != height || static_cast<int>(shape[1]) != width))
    throw ps::InputError(what + ": " + std::to_string(shape[1]) + " x " + std::to_string(shape[0]) + ", expected " +
                         std::to_string(width) + " x " + std::to_string(height));
  height = static_cast<int>(shape[0]), width = static_cast<int>(shape[1]);
  return n;
}

// A mask for normals of h x w: all pixels when None, else an [H, W] array of that size.
std::vector<uint8_t> maskOfNormalsSize(const py::object& mask, int h, int w) {
  if (mask.is_none()) return std::vector<uint8_t>(static_cast<size_t>(w) * h, 1);
  std::vector<size_t> shape;
  std::vector<uint8_t> m = maskValues(mask, "mask", shape);
  if (shape != std::vector<size_t>{static_cast<size_t>(h), static_cast<size_t>(w)})
    throw ps::InputError("mask: expected an [H, W] array of the normals' size (" + std::to_string(h) + ", " +
                         std::to_string(w) + ")");
  return m;
}

// ---- devices ---------------------------------------------------------------------------------

struct Device {
  cl::DeviceInfo info;
  std::string reason;
};

// One context per device, opened on first use and kept (building a program is the costly part;
// the context caches them). The mutex serialises work on a device across Python threads.
struct OpenDevice {
  std::unique_ptr<cl::Context> ctx;
  std::mutex busy;
};
std::mutex gDevicesMutex;
std::map<int, std::unique_ptr<OpenDevice>>& openDevices() {
  static auto* m = new std::map<int, std::unique_ptr<OpenDevice>>();  // never destroyed: no OpenCL calls at exit
  return *m;
}

std::string selectorOf(const py::object& device) {
  if (device.is_none()) return {};
  if (py::isinstance<py::bool_>(device)) throw ps::InputError("device: expected an index or a name, not a bool");
  if (py::isinstance<py::int_>(device) || PyIndex_Check(device.ptr()))  // numpy integers too
    return std::to_string(py::int_(device).cast<long long>());
  if (py::isinstance<py::str>(device)) {
    const std::string s = device.cast<std::string>();
    if (s.empty()) throw ps::InputError("device: an empty selector");
    return s;
  }
  if (py::isinstance<Device>(device)) return std::to_string(device.cast<const Device&>().info.index);
  throw ps::InputError("device: expected an index, a name (substring of \"platform / device\") or a clps.Device");
}

OpenDevice& openDevice(const py::object& device) {
  const cl::DeviceChoice choice = cl::selectDevice(selectorOf(device));
  std::lock_guard<std::mutex> lock(gDevicesMutex);
  auto& slot = openDevices()[choice.device.index];
  if (!slot) {
    auto d = std::make_unique<OpenDevice>();
    d->ctx = std::make_unique<cl::Context>(choice.device);
    slot = std::move(d);
  }
  return *slot;
}

// ---- inputs ----------------------------------------------------------------------------------

struct Input {
  ps::PhotometricData data;
};

Input fromArrays(const py::handle& images, const py::handle& lights, const py::object& intensities,
                 const py::object& mask, const py::object& normals, const std::string& name) {
  const py::array imgs = py::array::ensure(images);
  if (!imgs) throw ps::InputError("images: expected a numpy array");
  ps::ArrayInput in;
  // By kind and size, not dtype identity: a big-endian or otherwise equivalent dtype is the same
  // type, converted below to native order (and C order) only when it is not already.
  const char kind = imgs.dtype().kind();
  const auto size = imgs.dtype().itemsize();
  constexpr int kFlags = py::array::c_style | py::array::forcecast;
  py::array c;
  if (kind == 'u' && size == 1) in.imageType = ps::PixelType::U8, c = py::array_t<uint8_t, kFlags>::ensure(imgs);
  else if (kind == 'u' && size == 2) in.imageType = ps::PixelType::U16, c = py::array_t<uint16_t, kFlags>::ensure(imgs);
  else if (kind == 'f' && size == 4) in.imageType = ps::PixelType::F32, c = py::array_t<float, kFlags>::ensure(imgs);
  else if (kind == 'f' && size == 8) in.imageType = ps::PixelType::F64, c = py::array_t<double, kFlags>::ensure(imgs);
  else
    throw ps::InputError("images: dtype " + std::string(py::str(imgs.dtype())) +
                         " is not supported (uint8 and uint16: fractions of full scale; float32 and float64: as stored)");
  if (!c) throw ps::InputError("images: cannot be read as a C-order array of its dtype");
  in.images = c.data();
  in.imageShape = shapeOf(c);
  in.lights = floatValues(lights, "lights", in.lightShape);
  if (!intensities.is_none()) in.intensities = floatValues(intensities, "intensities", in.intensityShape);
  if (!mask.is_none()) in.mask = maskValues(mask, "mask", in.maskShape);
  if (!normals.is_none()) in.normals = floatValues(normals, "normals", in.normalShape);
  in.name = name;
  Input out;
  {
    py::gil_scoped_release release;  // the caller's arrays stay referenced by `c` and the handles
    out.data = ps::fromArrays(in);
  }
  return out;
}

Input load(const std::string& folder, int dropFirst, const std::vector<int>& drop, bool flipGtY, bool groundTruth,
           const std::string& lightSubset, const std::string& requantise) {
  ps::LoadOptions o;
  o.dropFirst = dropFirst;
  o.dropImages = drop;
  o.flipNormalsY = flipGtY;
  o.loadNormals = groundTruth;
  o.progress = false;
  o.requantisation = ps::parseRequantisation(requantise);
  const ps::LightSubset subset = ps::parseLightSubset(lightSubset);
  Input out;
  py::gil_scoped_release release;
  out.data = ps::applyLightSubset(ps::loadFolder(folder, o), subset);
  return out;
}

// ---- estimation ------------------------------------------------------------------------------

py::array_t<float> normalArray(const std::vector<float>& n, const ps::PhotometricData& d) {
  return toArray(n, {static_cast<size_t>(d.height), static_cast<size_t>(d.width), 3});
}

py::array_t<float> estimate(const Input& input, const std::string& method, const py::object& device,
                            const py::object& model, int kTest, const std::string& decoder, int tile, bool perPatch,
                            double robustDark, double robustBright, const py::object& progress) {
  const ps::PhotometricData& d = input.data;
  if (method == "lstsq" || method == "robust") {
    if (!(robustDark >= 0 && robustDark <= 0.95) || !(robustBright >= 0 && robustBright <= 0.95))
      throw ps::InputError("robust_dark and robust_bright must be in [0, 0.95]");
    std::vector<float> n;
    {
      py::gil_scoped_release release;
      n = method == "lstsq" ? ps::solveLeastSquares(d) : ps::solveRobust(d, {robustDark, robustBright});
    }
    return normalArray(n, d);
  }
  if (method != "unet4d") throw ps::InputError("unknown method '" + method + "' (available: lstsq, robust, unet4d)");
  if (kTest < 1 || kTest > 4096) throw ps::InputError("k_test must be 1 to 4096");
  if (tile < 1 || tile > 4096) throw ps::InputError("tile must be 1 to 4096");
  infer::UNet4dOptions o;
  o.rotations = kTest;
  o.tile = tile;
  o.perPatch = perPatch;
  o.decoding = nn::parseDecoding(decoder);
  const std::string modelPath = model.is_none()
                                    ? infer::defaultModelPath(py::module_::import("clps").attr("DEFAULT_MODEL").cast<std::string>())
                                    : py::str(model).cast<std::string>();
  if (!paths::exists(modelPath)) throw ps::InputError(modelPath + ": no such model file (pass model=PATH, or set CLPS_MODEL)");
  const nn::ModelFile weights = nn::ModelFile::load(modelPath);
  OpenDevice& dev = openDevice(device);

  auto report = [&progress](size_t done, size_t total) {
    py::gil_scoped_acquire acquire;
    if (PyErr_CheckSignals() != 0) throw py::error_already_set();  // Ctrl-C: KeyboardInterrupt
    if (!progress.is_none()) progress(done, total);
  };
  std::vector<float> n;
  {
    py::gil_scoped_release release;
    std::lock_guard<std::mutex> lock(dev.busy);
    n = infer::UNet4dEstimator(*dev.ctx, weights, o).estimate(d, report);
  }
  return normalArray(n, d);
}

// ---- scores ----------------------------------------------------------------------------------

py::array_t<float> angularError(const py::handle& normals, const py::handle& truth, const py::object& mask) {
  int h = 0, w = 0;
  const std::vector<float> n = normalValues(normals, "normals", h, w);
  const std::vector<float> t = normalValues(truth, "truth", h, w);
  const std::vector<uint8_t> m = maskOfNormalsSize(mask, h, w);
  return toArray(ps::angularErrorMap(n, t, m), {static_cast<size_t>(h), static_cast<size_t>(w)});
}

py::dict errorStats(const py::handle& errors) {
  std::vector<size_t> shape;
  const std::vector<float> e = floatValues(errors, "errors", shape);
  const nlohmann::json j = ps::toJson(ps::errorStats(e));
  py::dict out;
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (it->is_number_integer()) out[py::str(it.key())] = it->get<long long>();
    else out[py::str(it.key())] = it->get<double>();
  }
  return out;
}

// ---- rendering -------------------------------------------------------------------------------

struct Scene {
  ps::SceneToWrite s;
  double exposure = 1;
};

// ---- integration -----------------------------------------------------------------------------

struct Surface {
  ps::Surface s;
  ps::IntegrationOptions options;
  std::vector<float> normals;
};

}  // namespace

PYBIND11_MODULE(_clps, m) {
  m.doc() = "clps: calibrated photometric stereo (the C++ library's bindings; see the clps package)";

  // Exceptions: created here (the translator needs the objects), re-exported by clps/__init__.py.
  // Plain PyObject* kept for the life of the process: a static py::object would be released
  // after the interpreter has finalised.
  static PyObject* base = PyErr_NewExceptionWithDoc("clps.Error", "Base of the errors clps raises on purpose.",
                                                    PyExc_Exception, nullptr);
  const py::tuple inputBases = py::make_tuple(py::handle(base), py::handle(PyExc_ValueError));
  static PyObject* inputError = PyErr_NewExceptionWithDoc(
      "clps.InputError", "Bad input: a file, an array or an argument (the tools' exit status 2).", inputBases.ptr(), nullptr);
  const py::tuple deviceBases = py::make_tuple(py::handle(base), py::handle(PyExc_RuntimeError));
  static PyObject* deviceError = PyErr_NewExceptionWithDoc(
      "clps.DeviceError", "No OpenCL device, a selector matching none, or an OpenCL failure.", deviceBases.ptr(), nullptr);
  if (!base || !inputError || !deviceError) throw py::error_already_set();
  m.attr("Error") = py::handle(base);
  m.attr("InputError") = py::handle(inputError);
  m.attr("DeviceError") = py::handle(deviceError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const cl::DeviceError& e) {
      PyErr_SetString(deviceError, e.what());
    } catch (const cl::Error& e) {
      PyErr_SetString(deviceError, e.what());
    } catch (const clps::Error& e) {
      PyErr_SetString(inputError, e.what());
    }
  });

  py::class_<Device>(m, "Device", "An OpenCL device, as clps-info lists it.")
      .def_property_readonly("index", [](const Device& d) { return d.info.index; }, "position in clps.devices() (clps-info's index)")
      .def_property_readonly("label", [](const Device& d) { return d.info.label(); }, "\"platform / device\", what name selectors match")
      .def_property_readonly("name", [](const Device& d) { return d.info.name; })
      .def_property_readonly("platform", [](const Device& d) { return d.info.platformName; })
      .def_property_readonly("type", [](const Device& d) { return d.info.typeName(); }, "\"CPU\", \"GPU\", ...")
      .def_property_readonly("compute_units", [](const Device& d) { return d.info.computeUnits; })
      .def_property_readonly("global_memory", [](const Device& d) { return d.info.globalMemBytes; }, "bytes")
      .def_property_readonly("reason", [](const Device& d) { return d.reason; },
                             "why select_device chose it (\"CLPS_DEVICE=pthread\", \"default (first GPU)\"); empty in devices()")
      .def("__repr__", [](const Device& d) {
        return "<clps.Device [" + std::to_string(d.info.index) + "] " + d.info.label() + " (" + d.info.typeName() + ")>";
      });
  m.def(
      "devices",
      [] {
        std::vector<Device> out;
        for (const auto& d : cl::listDevices()) out.push_back({d, ""});
        return out;
      },
      "Every OpenCL device of every platform, in clps-info's order.");
  m.def(
      "select_device",
      [](const py::object& device) {
        const auto c = cl::selectDevice(selectorOf(device));
        return Device{c.device, c.reason};
      },
      py::arg("device") = py::none(),
      "The device clps uses: `device` (an index or a case-insensitive substring of \"platform / device\"), "
      "else $CLPS_DEVICE, else the first GPU, else the first device.");

  py::class_<Input>(m, "Input",
                    "One object: grey images divided by the light intensities, lights, mask, optional ground truth "
                    "(each property returns a new numpy copy).")
      .def_property_readonly("images", [](const Input& i) {
        return toArray(i.data.images, {static_cast<size_t>(i.data.numLights()), static_cast<size_t>(i.data.height),
                                       static_cast<size_t>(i.data.width)});
      }, "float32 [L, H, W]: grey value (mean of R, G, B, each over its intensity) per light")
      .def_property_readonly("lights", [](const Input& i) { return toArray(i.data.lights, {static_cast<size_t>(i.data.numLights()), 3}); },
                             "float32 [L, 3]: unit directions (x right, y up, z toward the camera)")
      .def_property_readonly("mask", [](const Input& i) { return maskArray(i.data.mask, i.data.height, i.data.width); }, "bool [H, W]")
      .def_property_readonly("normals", [](const Input& i) -> py::object {
        if (!i.data.hasNormals()) return py::none();
        return normalArray(i.data.normals, i.data);
      }, "float32 [H, W, 3] ground truth, or None")
      .def_property_readonly("name", [](const Input& i) { return i.data.name; })
      .def_property_readonly("width", [](const Input& i) { return i.data.width; })
      .def_property_readonly("height", [](const Input& i) { return i.data.height; })
      .def_property_readonly("num_lights", [](const Input& i) { return i.data.numLights(); })
      .def_property_readonly("image_files", [](const Input& i) { return i.data.imageFiles; })
      .def_property_readonly("image_numbers", [](const Input& i) { return i.data.imageNumbers; },
                             "1-based position of each image in the folder's list (empty for arrays)")
      .def_property_readonly("warnings", [](const Input& i) { return i.data.warnings; })
      .def("light_subset", [](const Input& i, const std::string& spec) {
        return Input{ps::applyLightSubset(i.data, ps::parseLightSubset(spec))};
      }, py::arg("spec"), "The same object with only some lights: \"even:N\", \"first:N\", \"A,B,C\" or \"all\" (docs/inputs.md).")
      .def("__repr__", [](const Input& i) {
        return "<clps.Input " + i.data.name + ": " + std::to_string(i.data.width) + " x " + std::to_string(i.data.height) + ", " +
               std::to_string(i.data.numLights()) + " lights" + (i.data.hasNormals() ? ", ground truth>" : ">");
      });

  m.def("_load", &load, py::arg("folder"), py::arg("drop_first"), py::arg("drop"), py::arg("flip_gt_y"),
        py::arg("ground_truth"), py::arg("light_subset"), py::arg("requantise"));
  m.def("_from_arrays", &fromArrays, py::arg("images"), py::arg("lights"), py::arg("intensities"), py::arg("mask"),
        py::arg("normals"), py::arg("name"));
  m.def("_estimate", &estimate, py::arg("input"), py::arg("method"), py::arg("device"), py::arg("model"), py::arg("k_test"),
        py::arg("decoder"), py::arg("tile"), py::arg("per_patch"), py::arg("robust_dark"), py::arg("robust_bright"),
        py::arg("progress"));
  m.def("angular_error", &angularError, py::arg("normals"), py::arg("truth"), py::arg("mask") = py::none(),
        "Degrees between estimated and true normals, float32 [H, W]; -1 where not evaluated (outside the mask, or "
        "no true normal). An estimate of zero length counts as 90 degrees. As clps-infer's error.png and stats.json.");
  m.def("error_stats", &errorStats, py::arg("errors"),
        "Statistics of an angular-error map over its evaluated pixels (>= 0): pixels, mean_deg, median_deg and the "
        "fractions under 10, 20 and 30 degrees, as clps-infer's stats.json.");
  m.def(
      "albedo",
      [](const Input& i, const py::handle& normals) {
        int h = i.data.height, w = i.data.width;
        const std::vector<float> n = normalValues(normals, "normals", h, w);
        return toArray(ps::albedoFromNormals(i.data, n), {static_cast<size_t>(h), static_cast<size_t>(w)});
      },
      py::arg("input"), py::arg("normals"),
      "Lambertian albedo per pixel given normals (the mesh's colours), float32 [H, W]; 0 where no light is in front.");
  m.def(
      "write_normal_png",
      [](const std::string& path, const py::handle& normals, const py::object& mask, int bits) {
        int h = 0, w = 0;
        const std::vector<float> n = normalValues(normals, "normals", h, w);
        std::vector<uint8_t> mk = maskOfNormalsSize(mask, h, w);
        if (bits != 8 && bits != 16) throw ps::InputError("bits must be 8 or 16");
        ps::writeNormalPng(path, n, mk, w, h, bits);
      },
      py::arg("path"), py::arg("normals"), py::arg("mask") = py::none(), py::arg("bits") = 8,
      "Writes a normal map as clps-infer's normal.png (bits=8) or normal16.png (bits=16): RGB = (n + 1) / 2, black outside the mask.");
  m.def(
      "write_error_png",
      [](const std::string& path, const py::handle& errors, double maxDegrees) {
        std::vector<size_t> shape;
        const std::vector<float> e = floatValues(errors, "errors", shape);
        if (shape.size() != 2 || shape[0] == 0 || shape[1] == 0) throw ps::InputError("errors: expected an [H, W] array");
        if (!(maxDegrees > 0)) throw ps::InputError("max_degrees must be positive");
        ps::writeErrorMapPng(path, e, static_cast<int>(shape[1]), static_cast<int>(shape[0]), maxDegrees);
      },
      py::arg("path"), py::arg("errors"), py::arg("max_degrees") = 45.0,
      "Writes an angular-error map as clps-infer's error.png (colour scale 0 to max_degrees, legend on the right).");

  py::class_<Scene>(m, "Scene", "A rendered synthetic scene (clps-render scene).")
      .def_property_readonly("images", [](const Scene& s) {
        const size_t n = s.s.directions.size() / 3;
        return toArray(s.s.images, {n, static_cast<size_t>(s.s.height), static_cast<size_t>(s.s.width), 3});
      }, "float32 [L, H, W, 3]: RGB in [0, 1], quantised to the sensor's bits")
      .def_property_readonly("lights", [](const Scene& s) { return toArray(s.s.directions, {s.s.directions.size() / 3, 3}); },
                             "float32 [L, 3]: the directions as written (with calibration_error, not those rendered)")
      .def_property_readonly("intensities", [](const Scene& s) { return toArray(s.s.intensities, {s.s.intensities.size() / 3, 3}); },
                             "float32 [L, 3]: R, G, B intensity of each light as written")
      .def_property_readonly("mask", [](const Scene& s) { return maskArray(s.s.mask, s.s.height, s.s.width); })
      .def_property_readonly("normals", [](const Scene& s) {
        return toArray(s.s.normals, {static_cast<size_t>(s.s.height), static_cast<size_t>(s.s.width), 3});
      }, "float32 [H, W, 3]: the true normals, zero outside the mask")
      .def_property_readonly("exposure", [](const Scene& s) { return s.exposure; })
      .def("input", [](const Scene& s) { return Input{render::toPhotometricData(s.s, "rendered")}; },
           "The scene as clps.load would read it back, without the files' quantisation to the PNGs' bits.")
      .def("save", [](const Scene& s, const std::string& folder) {
        py::gil_scoped_release release;
        ps::writeDiligentFolder(folder, s.s);
      }, py::arg("folder"), "Writes the scene in the DiLiGenT layout (16-bit PNGs) into `folder`, which must not exist.");
  m.def("_render_scene", [](const render::SceneOptions& o) {
    Scene out;
    py::gil_scoped_release release;
    const render::RenderedScene r = render::renderScene(render::sceneRequest(o));
    out.s = r.scene;
    out.exposure = r.exposure;
    return out;
  });
  py::class_<render::SceneOptions>(m, "_SceneOptions")
      .def(py::init<>())
      .def_readwrite("shape", &render::SceneOptions::shape)
      .def_readwrite("material", &render::SceneOptions::material)
      .def_readwrite("light_file", &render::SceneOptions::lightFile)
      .def_readwrite("seed", &render::SceneOptions::seed)
      .def_readwrite("size", &render::SceneOptions::size)
      .def_readwrite("lights", &render::SceneOptions::lights)
      .def_readwrite("bits", &render::SceneOptions::bits)
      .def_readwrite("threads", &render::SceneOptions::threads)
      .def_readwrite("cap", &render::SceneOptions::cap)
      .def_readwrite("jitter", &render::SceneOptions::jitter)
      .def_readwrite("min_intensity", &render::SceneOptions::minIntensity)
      .def_readwrite("max_intensity", &render::SceneOptions::maxIntensity)
      .def_readwrite("ambient", &render::SceneOptions::ambient)
      .def_readwrite("calibration_error", &render::SceneOptions::calibration)
      .def_readwrite("intensity_error", &render::SceneOptions::calibrationIntensity)
      .def_readwrite("full_well", &render::SceneOptions::fullWell)
      .def_readwrite("read_noise", &render::SceneOptions::readNoise)
      .def_readwrite("colour", &render::SceneOptions::colour)
      .def_readwrite("no_shadows", &render::SceneOptions::noShadows)
      .def_readwrite("no_interreflections", &render::SceneOptions::noInterreflections)
      .def_readwrite("no_saturation", &render::SceneOptions::noSaturation);

  py::class_<Surface>(m, "Surface", "A surface integrated from normals (clps-integrate).")
      .def_property_readonly("depth", [](const Surface& s) {
        return toArray(s.s.z, {static_cast<size_t>(s.s.height), static_cast<size_t>(s.s.width)});
      }, "float32 [H, W]: camera z (toward the camera) of each pixel's surface point, NaN outside the surface")
      .def_property_readonly("component", [](const Surface& s) {
        std::vector<int32_t> c(s.s.component.begin(), s.s.component.end());
        return toArray(c, {static_cast<size_t>(s.s.height), static_cast<size_t>(s.s.width)});
      }, "int32 [H, W]: the 4-connected component of each pixel, -1 outside")
      .def_property_readonly("components", [](const Surface& s) { return s.s.components; })
      .def_property_readonly("iterations", [](const Surface& s) { return s.s.iterations; }, "solves (poisson: 1)")
      .def_property_readonly("seconds", [](const Surface& s) { return s.s.seconds; })
      .def("points", [](const Surface& s) {
        std::vector<float> p(static_cast<size_t>(s.s.width) * s.s.height * 3, NAN);
        for (int r = 0; r < s.s.height; ++r)
          for (int c = 0; c < s.s.width; ++c)
            if (s.s.inside(r, c)) {
              const auto q = s.s.point(r, c);
              std::copy(q.begin(), q.end(), &p[(static_cast<size_t>(r) * s.s.width + c) * 3]);
            }
        return toArray(p, {static_cast<size_t>(s.s.height), static_cast<size_t>(s.s.width), 3});
      }, "float32 [H, W, 3]: each pixel's 3D point in camera coordinates, NaN outside the surface")
      .def("mesh", [](const Surface& s, const py::object& albedo) {
        std::vector<float> a;
        if (!albedo.is_none()) {
          std::vector<size_t> shape;
          a = floatValues(albedo, "albedo", shape);
          if (shape != std::vector<size_t>{static_cast<size_t>(s.s.height), static_cast<size_t>(s.s.width)})
            throw ps::InputError("albedo: expected an [H, W] array of the surface's size");
        }
        const ps::Mesh mesh = ps::buildMesh(s.s, s.normals, a);
        py::dict out;
        const size_t v = mesh.pixel.size();
        out["vertices"] = toArray(mesh.vertices, {v, 3});
        out["normals"] = toArray(mesh.normals, {v, 3});
        out["faces"] = toArray(mesh.faces, {mesh.faces.size() / 3, 3});
        out["pixels"] = toArray(mesh.pixel, {v});
        out["grey"] = a.empty() ? py::object(py::none()) : py::object(toArray(mesh.grey, {v}));
        return out;
      }, py::arg("albedo") = py::none(),
      "The mesh mesh.ply holds, as a dict of arrays: vertices float32 [V, 3], normals float32 [V, 3], faces int32 "
      "[F, 3] (counter-clockwise seen from the camera), pixels int32 [V] (row * W + col of each vertex), grey uint8 [V] "
      "(from `albedo`, else None).")
      .def("save", [](const Surface& s, const std::string& folder, const py::object& albedo, bool mesh, double shadedYaw) {
        std::vector<float> a;
        if (!albedo.is_none()) {
          std::vector<size_t> shape;
          a = floatValues(albedo, "albedo", shape);
          if (shape != std::vector<size_t>{static_cast<size_t>(s.s.height), static_cast<size_t>(s.s.width)})
            throw ps::InputError("albedo: expected an [H, W] array of the surface's size");
        }
        paths::createFolders(folder);
        py::gil_scoped_release release;
        ps::writeSurfaceFiles(folder, s.s, s.options, s.normals, a, mesh, shadedYaw);
      }, py::arg("folder"), py::arg("albedo") = py::none(), py::arg("mesh") = true, py::arg("shaded_yaw") = 0.0,
      "Writes clps-integrate's files into `folder` (created): depth.npy, depth16.png, depth_shaded.png, depth.json and "
      "with mesh=True mesh.ply (grey vertex colours from `albedo` when given).");
  m.def(
      "_integrate",
      [](const py::handle& normals, const py::object& mask, const std::string& method, double k, double focal,
         const std::vector<double>& principal, int maxIterations, double tolerance) {
        Surface out;
        int h = 0, w = 0;
        out.normals = normalValues(normals, "normals", h, w);
        for (float& v : out.normals)
          if (!std::isfinite(v)) v = 0;  // NaN marks no estimate, as in clps-integrate's .npy input
        std::vector<uint8_t> mk = maskOfNormalsSize(mask, h, w);
        out.options.method = ps::parseIntegrationMethod(method);
        if (!(k > 0)) throw ps::InputError("k must be positive");
        out.options.k = k;
        if (focal < 0) throw ps::InputError("focal must be positive (None: orthographic)");
        out.options.camera.focal = focal;
        if (!principal.empty()) {
          if (principal.size() != 2) throw ps::InputError("principal: expected (column, row)");
          if (!(focal > 0)) throw ps::InputError("principal needs focal (a perspective camera)");
          out.options.camera.cx = principal[0], out.options.camera.cy = principal[1];
        }
        out.options.maxIterations = maxIterations;
        out.options.tolerance = tolerance;
        py::gil_scoped_release release;
        out.s = ps::integrateNormals(out.normals, mk, w, h, out.options);
        return out;
      },
      py::arg("normals"), py::arg("mask"), py::arg("method"), py::arg("k"), py::arg("focal"), py::arg("principal"),
      py::arg("max_iterations"), py::arg("tolerance"));
}
