// fly, the flight it returns, and read_log: coni fly's library path (study/single_flight.hpp)
// and the one flight-log reader (sim/flight_log.hpp).
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <pybind11/stl.h>

#include "arrays.hpp"
#include "bindings.hpp"
#include "coni/common/files.hpp"
#include "coni/common/json.hpp"
#include "coni/playback/flight_page.hpp"
#include "coni/sim/flight_log.hpp"
#include "coni/sim/run_report.hpp"
#include "coni/study/single_flight.hpp"

namespace py = pybind11;

namespace coni::python {
namespace {

// A flight flown: what coni fly resolved and what it measured, with its log.
struct FlightRun {
  sim::RunInputs inputs;
  sim::FlightResult result;
  Reference reference;                     // as flown (no samples for a point), for the page
  std::unique_ptr<geometry::Scene> scene;  // null: none

  std::string runJson() const { return sim::runJson(inputs, result.metrics); }
  // coni fly --json's object without a scene: the inputs, the metrics, fail_above_m,
  // error_passed and passed, by the same writers.
  std::string flyJson(double fail_above_m) const {
    const sim::FlightMetrics& m = result.metrics;
    const bool error_ok = std::isfinite(m.mean_error_m) && m.mean_error_m <= fail_above_m;
    JsonWriter json;
    json.beginObject();
    sim::writeRunInputsJson(json, inputs);
    sim::writeFlightMetricsJson(json, m);
    json.value("fail_above_m", fail_above_m).value("error_passed", error_ok);
    json.value("passed", sim::flightSucceeded(m.outcome.outcome) && error_ok);
    return json.endObject().text();
  }
};

// Every row of a flight log's text or file as one structured array, read by the one reader
// (NaN allowed wherever a reader allows it: a real flight's log, a step without a controller).
py::tuple readLogRows(InputLines& in, const std::string& source) {
  sim::FlightLogRules rules;
  rules.truth_required = false;
  rules.errors_may_be_nan = true;
  std::vector<std::string> columns;
  std::vector<double> values;
  std::string run_json;
  {
    py::gil_scoped_release released;
    sim::FlightLogReader reader(in, source, rules);
    columns = reader.columns();
    run_json = reader.runJson();
    std::vector<double> row;
    while (reader.next(row)) values.insert(values.end(), row.begin(), row.end());
  }
  return py::make_tuple(structuredRows(columns, std::move(values)), run_json);
}

}  // namespace

void registerFlight(py::module_& m) {
  py::class_<FlightRun>(m, "_FlightRun", "The C++ half of coni.Flight.")
      .def("run_json", &FlightRun::runJson)
      .def("fly_json", &FlightRun::flyJson, py::arg("fail_above_m"))
      .def("log_csv", [](const FlightRun& f) {
        py::gil_scoped_release released;
        return sim::formatFlightLog(f.result.log, f.runJson());
      })
      .def("log_rows", [](const FlightRun& f) {
        std::string text;
        {
          py::gil_scoped_release released;
          text = sim::formatFlightLog(f.result.log, f.runJson());
        }
        InputLines in(text);
        return readLogRows(in, "the flight's log");
      })
      .def("write_log", [](const FlightRun& f, const std::string& path) {
        requireOutputPath(path);
        py::gil_scoped_release released;
        sim::writeFlightLog(path, f.result.log, f.runJson());
      }, py::arg("path"))
      .def("write_playback", [](const FlightRun& f, const std::string& path, const std::string& log_name) {
        requireOutputPath(path);
        py::gil_scoped_release released;
        playback::writeFlightPage(path, log_name, f.result, f.inputs, f.reference, f.scene ? *f.scene : geometry::Scene{});
      }, py::arg("path"), py::arg("log_name"));

  m.def(
      "_fly",
      [](std::optional<std::string> reference_path, std::optional<Reference> reference, std::optional<std::vector<double>> point,
         std::optional<std::string> motion, std::optional<double> duration_s, std::optional<std::string> scene_path, bool force,
         std::optional<std::string> profile, std::optional<std::string> vehicle, std::optional<std::string> sim_config,
         std::optional<std::uint64_t> seed, std::optional<double> v_mps, std::optional<double> omega_radps,
         const std::vector<std::string>& set, std::optional<std::string> controller, std::optional<std::string> controller_config) {
        study::FlightRequest request;
        request.reference_path = std::move(reference_path);
        request.reference = std::move(reference);
        if (point) {
          if (point->size() != 3) throw InputError("point: expected (x, y, z) in metres in N, got " + std::to_string(point->size()) + " values");
          request.point_N_m = Eigen::Vector3d((*point)[0], (*point)[1], (*point)[2]);
        }
        request.motion = std::move(motion);
        request.duration_s = duration_s;
        request.scene_path = std::move(scene_path);
        request.force = force;
        request.keep_log = true;
        request.simulator.profile = std::move(profile);
        request.simulator.vehicle = std::move(vehicle);
        request.simulator.sim_config = std::move(sim_config);
        request.simulator.seed = seed;
        request.simulator.v_mps = v_mps;
        request.simulator.omega_radps = omega_radps;
        for (const std::string& text : set) request.set.push_back(parseConfigOverride(text));
        request.controller_preset = std::move(controller);
        request.controller_config = std::move(controller_config);
        auto run = std::make_unique<FlightRun>();
        {
          py::gil_scoped_release released;
          study::PlannedFlight plan = study::planFlight(request);
          run->result = study::flyPlanned(plan);
          run->inputs = std::move(plan.inputs);
          run->reference = std::move(plan.reference);
          run->scene = std::move(plan.scene);
        }
        return run;
      },
      py::arg("reference_path"), py::arg("reference"), py::arg("point"), py::arg("motion"), py::arg("duration_s"), py::arg("scene"),
      py::arg("force"), py::arg("profile"), py::arg("vehicle"), py::arg("sim_config"), py::arg("seed"), py::arg("v_mps"),
      py::arg("omega_radps"), py::arg("set"), py::arg("controller"), py::arg("controller_config"));

  m.def(
      "_read_log",
      [](const std::string& path) {
        InputLines in(path, kMaxCsvBytes);
        return readLogRows(in, path);
      },
      py::arg("path"));
  m.attr("FLIGHT_LOG_COLUMNS") = py::cast(sim::flightLogColumns());
}

}  // namespace coni::python
