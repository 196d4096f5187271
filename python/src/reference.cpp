// Reference, read_reference, author and check: the reference file and the author pipeline.
#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include "arrays.hpp"
#include "bindings.hpp"
#include "coni/common/config.hpp"
#include "coni/common/error.hpp"
#include "coni/common/reference.hpp"
#include "coni/geometry/clearance.hpp"
#include "coni/geometry/scene.hpp"
#include "coni/trajectories/check.hpp"
#include "coni/trajectories/spec.hpp"
#include "coni/vehicles/vehicle.hpp"

namespace py = pybind11;

namespace coni::python {
namespace {

// The reference file's columns (docs/reference-format.md) and where each lives in a sample.
struct ReferenceColumn {
  const char* name;
  const double* (*at)(const ReferenceSample&);
};
const ReferenceColumn kColumns[] = {
    {"t", [](const ReferenceSample& s) { return &s.t_s; }},
    {"px", [](const ReferenceSample& s) { return &s.p_N_m.x(); }},
    {"py", [](const ReferenceSample& s) { return &s.p_N_m.y(); }},
    {"pz", [](const ReferenceSample& s) { return &s.p_N_m.z(); }},
    {"vx", [](const ReferenceSample& s) { return &s.v_N_mps.x(); }},
    {"vy", [](const ReferenceSample& s) { return &s.v_N_mps.y(); }},
    {"vz", [](const ReferenceSample& s) { return &s.v_N_mps.z(); }},
    {"qw", [](const ReferenceSample& s) { return &s.q_NB.w(); }},
    {"qx", [](const ReferenceSample& s) { return &s.q_NB.x(); }},
    {"qy", [](const ReferenceSample& s) { return &s.q_NB.y(); }},
    {"qz", [](const ReferenceSample& s) { return &s.q_NB.z(); }},
    {"ax", [](const ReferenceSample& s) { return &s.a_N_mps2.x(); }},
    {"ay", [](const ReferenceSample& s) { return &s.a_N_mps2.y(); }},
    {"az", [](const ReferenceSample& s) { return &s.a_N_mps2.z(); }},
    {"T", [](const ReferenceSample& s) { return &s.thrust_mps2; }},
    {"wx", [](const ReferenceSample& s) { return &s.rate_B_radps.x(); }},
    {"wy", [](const ReferenceSample& s) { return &s.rate_B_radps.y(); }},
    {"wz", [](const ReferenceSample& s) { return &s.rate_B_radps.z(); }},
};

py::array referenceColumn(py::object self, const std::string& name) {
  const Reference& reference = self.cast<const Reference&>();
  for (const ReferenceColumn& column : kColumns) {
    if (name != column.name) continue;
    const double* first = reference.samples.empty() ? nullptr : column.at(reference.samples.front());
    return viewDoubles(first, reference.samples.size(), sizeof(ReferenceSample), self);
  }
  throw py::key_error("no reference column '" + name + "' (the columns: " + std::string(kReferenceColumns) + ")");
}


// A spec given as text (a dict's JSON: a YAML flow mapping) or a file, with overrides.
Reference authorSpec(const std::string& spec_path, const std::string& spec_text, const std::vector<std::string>& set,
                     bool accept_unconverged, std::vector<std::string>& warnings) {
  const std::string source = spec_path.empty() ? "spec" : spec_path;
  std::vector<ConfigOverride> overrides;
  std::string origin = source;  // as coni author records it
  for (const std::string& text : set) {
    overrides.push_back(parseConfigOverride(text));
    origin += " --set " + text;
  }
  trajectories::TrajectorySpec spec;
  if (spec_path.empty()) loadConfigText(spec_text, source, overrides, spec);
  else spec = trajectories::loadSpec(spec_path, overrides);
  trajectories::AuthorResult result;
  try {
    result = trajectories::author(spec, origin);
  } catch (const InputError& error) {
    throw InputError(source + ": " + error.what());
  }
  warnings = result.warnings;
  const minco::PlanInfo& info = result.plan.info;
  if (info.status == minco::PlanStatus::kNotConverged && !accept_unconverged)
    throw InputError(source + ": the optimiser did not converge: " + info.solver_message +
                     " (accept_unconverged=True returns its iterate, made feasible)");
  return std::move(result.reference);
}

py::dict valueAt(const trajectories::ValueAt& v, double bound) {
  py::dict d;
  d["value"] = v.value;
  d["time_s"] = v.time_s;
  d["bound"] = bound;
  return d;
}

// The limit names of CheckLimits a caller may set, each its field.
double* limitField(trajectories::CheckLimits& limits, const std::string& name) {
  if (name == "max_speed_mps") return &limits.max_speed_mps;
  if (name == "max_accel_mps2") return &limits.max_accel_mps2;
  if (name == "thrust_min_mps2") return &limits.thrust_min_mps2;
  if (name == "thrust_max_mps2") return &limits.thrust_max_mps2;
  if (name == "max_rate_xy_radps") return &limits.max_rate_xy_radps;
  if (name == "max_rate_z_radps") return &limits.max_rate_z_radps;
  return nullptr;
}

// coni check's report of a reference as a dict: the limits applied, each limit's worst value
// with its time and bound, the violations, the first inconsistency, and with a scene the
// clearance to each ring (its passes) and box, and the scene's failures.
py::dict checkReferenceDict(const Reference& reference, const std::string& vehicle_name, const std::map<std::string, double>& given,
                            const std::string& scene_path, std::optional<double> margin_m) {
  const vehicles::VehicleDescription vehicle = vehicles::loadVehicle(vehicle_name.empty() ? vehicles::kDefaultVehicle : vehicle_name);
  trajectories::CheckLimits limits;
  limits.thrust_min_mps2 = vehicle.limits.thrust_min_mps2;
  limits.thrust_max_mps2 = vehicle.limits.thrust_max_mps2;
  limits.max_rate_xy_radps = vehicle.limits.rate_max_xy_radps;
  limits.max_rate_z_radps = vehicle.limits.rate_max_z_radps;
  limits.max_speed_mps = reference.max_speed_mps;
  limits.max_accel_mps2 = reference.max_accel_mps2;
  for (const auto& [name, value] : given) {
    double* field = limitField(limits, name);
    if (!field)
      throw InputError("limits: unknown key '" + name +
                       "' (known: max_speed_mps, max_accel_mps2, thrust_min_mps2, thrust_max_mps2, max_rate_xy_radps, max_rate_z_radps)");
    *field = value;
  }
  try {
    validateConfig(limits);
  } catch (const InputError& error) {
    throw InputError(std::string("limits: ") + error.what());
  }
  geometry::Scene scene;
  if (!scene_path.empty()) {
    scene = geometry::loadScene(scene_path);
    if (margin_m) scene.margin_m = *margin_m;
  }
  py::dict out;
  trajectories::CheckReport report;
  geometry::ClearanceReport clearance;
  std::vector<std::string> failures;
  {
    py::gil_scoped_release released;
    report = trajectories::checkReference(reference, limits);
    if (!scene_path.empty()) {
      std::vector<geometry::Pose> poses;
      for (const auto& s : reference.samples) poses.push_back({s.t_s, s.p_N_m, s.q_NB});
      geometry::ClearanceOptions options;
      options.landing = !reference.periodic;  // as coni check: a reference that ends may land
      clearance = geometry::checkClearance(scene, poses, options);
      failures = geometry::clearanceFailures(scene, clearance);
    }
  }
  py::dict limits_out;
  limits_out["max_speed_mps"] = valueAt(report.max_speed_mps, limits.max_speed_mps);
  limits_out["max_accel_mps2"] = valueAt(report.max_accel_mps2, limits.max_accel_mps2);
  limits_out["thrust_min_mps2"] = valueAt(report.thrust_min_mps2, limits.thrust_min_mps2);
  limits_out["thrust_max_mps2"] = valueAt(report.thrust_max_mps2, limits.thrust_max_mps2);
  limits_out["max_rate_xy_radps"] = valueAt(report.max_rate_xy_radps, limits.max_rate_xy_radps);
  limits_out["max_rate_z_radps"] = valueAt(report.max_rate_z_radps, limits.max_rate_z_radps);
  limits_out["attitude_rate_xy_radps"] = valueAt(report.attitude_rate_xy_radps, limits.max_rate_xy_radps);
  limits_out["attitude_rate_z_radps"] = valueAt(report.attitude_rate_z_radps, limits.max_rate_z_radps);
  out["limits"] = limits_out;
  py::list violations;
  for (const auto& v : report.violations) {
    py::dict d;
    d["limit"] = v.limit;
    d["time_s"] = v.time_s;
    d["value"] = v.value;
    d["bound"] = v.bound;
    violations.append(d);
  }
  out["violations"] = violations;
  if (report.inconsistency) {
    const auto& bad = *report.inconsistency;
    py::dict d;
    d["columns"] = bad.what;
    d["row"] = bad.row;
    d["time_s"] = bad.time_s;
    d["residual"] = bad.residual;
    d["tolerance"] = bad.tolerance;
    d["seam"] = bad.seam;
    out["inconsistency"] = d;
  } else {
    out["inconsistency"] = py::none();
  }
  out["feasible"] = report.feasible();
  if (scene_path.empty()) {
    out["scene"] = py::none();
    return out;
  }
  py::dict scene_out;
  scene_out["path"] = scene_path;
  scene_out["margin_m"] = scene.margin_m;
  py::list rings, boxes;
  for (const auto& ring : clearance.rings) {
    py::dict d;
    d["name"] = ring.name;
    d["required"] = ring.required;
    d["min_clearance_m"] = ring.min_clearance_m;
    d["time_s"] = ring.time_s;
    py::list passes;
    for (const auto& pass : ring.passes) {
      py::dict p;
      p["time_s"] = pass.time_s;
      p["clearance_m"] = pass.clearance_m;
      p["offset_m"] = pass.offset_m;
      passes.append(p);
    }
    d["passes"] = passes;
    rings.append(d);
  }
  for (const auto& box : clearance.boxes) {
    py::dict d;
    d["name"] = box.name;
    d["min_clearance_m"] = box.min_clearance_m;
    d["time_s"] = box.time_s;
    boxes.append(d);
  }
  scene_out["rings"] = rings;
  scene_out["boxes"] = boxes;
  scene_out["min_clearance_m"] = clearance.min_clearance_m;
  scene_out["closest_object"] = clearance.closest_object;
  scene_out["closest_time_s"] = clearance.closest_time_s;
  scene_out["failures"] = failures;
  scene_out["passed"] = failures.empty();
  out["scene"] = scene_out;
  return out;
}

}  // namespace

void registerReference(py::module_& m) {
  py::class_<Reference>(m, "Reference",
                        "A reference: a relative trajectory in the target frame N, sampled (docs/reference-format.md).\n"
                        "Each column (t, px, ..., wz) is a read-only numpy array viewing the samples, no copy.")
      .def_readwrite("name", &Reference::name, "the reference's name")
      .def_readwrite("sample_step_s", &Reference::sample_step_s, "the sample step, s")
      .def_readwrite("periodic", &Reference::periodic, "a lap (its last sample one step before the period)")
      .def_readwrite("duration_s", &Reference::duration_s, "its duration (the period when periodic), s")
      .def_readwrite("spec", &Reference::spec, "what it was authored from (the spec and its overrides)")
      .def_readwrite("max_speed_mps", &Reference::max_speed_mps, "the speed limit it was authored under (0: none)")
      .def_readwrite("max_accel_mps2", &Reference::max_accel_mps2, "the acceleration limit it was authored under (0: none)")
      .def("__len__", [](const Reference& r) { return r.samples.size(); }, "the number of samples")
      .def("__getitem__", &referenceColumn, py::arg("column"), "the column named `column` (t, px, ..., wz) as a read-only view")
      .def("write", [](const Reference& r, const std::filesystem::path& path) { writeReference(path.string(), r); }, py::arg("path"),
           "Writes the reference file (atomically: a temporary file, then renamed).")
      .def("to_csv", [](const Reference& r) { return formatReference(r); }, "The reference file's text.")
      .def("__repr__", [](const Reference& r) {
        return "<coni.Reference '" + r.name + "': " + std::to_string(r.samples.size()) + " samples, " + formatNumber(r.duration_s) +
               " s" + (r.periodic ? ", periodic" : "") + ">";
      });
  m.attr("REFERENCE_COLUMNS") = py::cast([] {
    std::vector<std::string> names;
    for (const ReferenceColumn& column : kColumns) names.push_back(column.name);
    return names;
  }());
  m.def("read_reference", [](const std::filesystem::path& path) { return readReference(path.string()); }, py::arg("path"),
        "Reads a reference file; an InputError names the file, line and fault.");
  m.def("parse_reference", [](const std::string& text, const std::string& source) { return parseReference(text, source); },
        py::arg("text"), py::arg("source") = "reference", "Parses a reference file's text; `source` names it in errors.");
  m.def(
      "_author",
      [](const std::string& spec_path, const std::string& spec_text, const std::vector<std::string>& set, bool accept_unconverged) {
        std::vector<std::string> warnings;
        Reference reference;
        {
          py::gil_scoped_release released;
          reference = authorSpec(spec_path, spec_text, set, accept_unconverged, warnings);
        }
        return py::make_tuple(std::move(reference), warnings);
      },
      py::arg("spec_path"), py::arg("spec_text"), py::arg("set"), py::arg("accept_unconverged"));
  m.def("_check", &checkReferenceDict, py::arg("reference"), py::arg("vehicle"), py::arg("limits"), py::arg("scene"), py::arg("margin_m"));
}

}  // namespace coni::python
