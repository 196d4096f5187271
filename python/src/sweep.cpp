// sweep and read_sweep: the sweep runner (study/sweep.hpp) and the results file's reader
// (study/results.hpp), as coni sweep runs and reads them.
#include <optional>
#include <string>
#include <vector>

#include <pybind11/stl.h>

#include "bindings.hpp"
#include "coni/common/config.hpp"
#include "coni/common/error.hpp"
#include "coni/study/results.hpp"
#include "coni/study/sweep.hpp"
#include "coni/study/sweep_spec.hpp"

namespace py = pybind11;

namespace coni::python {
namespace {

// A results file as (columns, rows of fields as text, header): the Python side types the columns.
py::tuple readSweepTable(const std::string& path) {
  study::ResultsFile file;
  {
    py::gil_scoped_release released;
    file = study::readResults(path);
  }
  py::list rows;
  for (const study::ResultRow& row : file.rows) rows.append(py::cast(row.fields));
  py::dict header;
  header["format"] = file.header.format;
  header["spec_hash"] = file.header.spec_hash;
  header["spec_json"] = file.header.spec_json;
  header["shard"] = file.header.shard;
  header["sweep_file"] = file.header.sweep_file;
  header["reference_path"] = file.header.reference_path;
  header["grid_runs"] = file.header.runs;
  header["dropped_torn_row"] = file.dropped_torn_row;
  return py::make_tuple(file.header.columns, rows, header);
}

}  // namespace

void registerSweep(py::module_& m) {
  m.def(
      "_sweep",
      [](const std::string& sweep_file, const std::string& results, int jobs, const std::vector<std::string>& set,
         std::optional<std::string> vehicle, std::optional<std::string> shard, std::optional<std::int64_t> max_runs) {
        std::vector<ConfigOverride> overrides;
        for (const std::string& text : set) overrides.push_back(parseConfigOverride(text));
        if (vehicle) {  // as coni sweep --vehicle
          if (vehicle->empty()) throw InputError("--vehicle: empty value");
          overrides.push_back({"simulator.vehicle", yamlQuoted(*vehicle), "--vehicle"});
        }
        if (jobs < 0) throw InputError("jobs: must be 0 (every CPU) or more, got " + std::to_string(jobs));
        study::SweepOptions options;
        options.results_path = results;
        options.jobs = jobs;
        if (shard) options.shard = study::parseShard(*shard);
        if (max_runs) options.max_runs = *max_runs;
        study::SweepSummary s;
        {
          py::gil_scoped_release released;
          const study::SweepPlan plan(study::loadSweepSpec(sweep_file, overrides), sweep_file);
          s = study::runSweep(plan, options);
        }
        py::dict summary;
        summary["runs"] = s.runs;
        summary["skipped"] = s.skipped;
        summary["flown"] = s.flown;
        summary["failed"] = s.failed;
        summary["remaining"] = s.remaining;
        summary["jobs"] = s.jobs;
        summary["jobs_note"] = s.jobs_note;
        summary["dropped_torn_row"] = s.dropped_torn_row;
        summary["wall_s"] = s.wall_s;
        return summary;
      },
      py::arg("sweep_file"), py::arg("results"), py::arg("jobs"), py::arg("set"), py::arg("vehicle"), py::arg("shard"),
      py::arg("max_runs"));
  m.def("_read_sweep", &readSweepTable, py::arg("path"));
  m.def("_is_timing_column", &study::isTimingColumn, py::arg("column"));
}

}  // namespace coni::python
