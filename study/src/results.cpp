#include "coni/study/results.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include "coni/common/csv.hpp"
#include "coni/common/files.hpp"
#include "coni/common/json.hpp"
#include "coni/common/json_read.hpp"
#include "coni/sim/run_report.hpp"

namespace coni::study {
namespace {

const std::vector<std::string> kInputColumns = {"run",       "scheme",    "r_m",       "v_mps",    "omega_radps",
                                                "seed",      "point_x_m", "point_y_m", "point_z_m", "duration_s"};

std::string metricsJson(const sim::FlightMetrics& metrics) {
  JsonWriter json;
  json.beginObject();
  sim::writeFlightMetricsJson(json, metrics);
  json.endObject();
  return json.text();
}

std::vector<std::string> metricColumns() {
  sim::FlightMetrics all;  // every optional part present, so that every key shows
  all.ends_on_pad = true;
  all.faults.any = true;
  all.estimator.enabled = true;
  std::vector<std::string> keys;
  for (const JsonLeaf& v : flattenJson(metricsJson(all))) keys.push_back(v.key);
  return keys;
}

std::vector<std::string> splitFields(const std::string& line) {
  std::vector<std::string_view> views;
  splitCsvFields(line, views);
  return {views.begin(), views.end()};
}

bool parseInt(const std::string& text, std::int64_t& out) {
  const auto r = std::from_chars(text.data(), text.data() + text.size(), out);
  return r.ec == std::errc() && r.ptr == text.data() + text.size();
}

// The grid as the spec JSON records it, to check each row's inputs against its run index.
struct GridText {
  std::vector<std::string> r, v, omega;
  std::int64_t seeds = 1;
  std::uint64_t first_seed = 1;
  std::int64_t runs() const { return static_cast<std::int64_t>(r.size() * v.size() * omega.size()) * seeds; }
};

GridText gridFromSpec(const std::string& spec_json) {
  GridText grid;
  for (const JsonLeaf& value : flattenJson(spec_json, '.')) {
    if (value.key.rfind("r_m[", 0) == 0) grid.r.push_back(value.text);
    else if (value.key.rfind("v_mps[", 0) == 0) grid.v.push_back(value.text);
    else if (value.key.rfind("omega_radps[", 0) == 0) grid.omega.push_back(value.text);
    else if (value.key == "seeds") grid.seeds = std::stoll(value.text);
    else if (value.key == "first_seed") grid.first_seed = std::stoull(value.text);
  }
  return grid;
}

}  // namespace

Shard parseShard(const std::string& text) {
  const std::size_t slash = text.find('/');
  Shard shard;
  if (slash == std::string::npos || !parseInt(text.substr(0, slash), shard.index) ||
      !parseInt(text.substr(slash + 1), shard.count) || shard.count < 1 || shard.count > 100000 || shard.index < 1 ||
      shard.index > shard.count)
    throw InputError("option '--shard': expected K/N with 1 <= K <= N <= 100000, got '" + text + "'");
  return shard;
}

const std::vector<std::string>& resultColumns() {
  static const std::vector<std::string> columns = [] {
    std::vector<std::string> c = kInputColumns;
    for (const std::string& key : metricColumns()) c.push_back(key);
    for (const char* key : {"failed", "wall_s", "check"}) c.push_back(key);
    return c;
  }();
  return columns;
}

bool isTimingColumn(const std::string& column) {
  return column.rfind("solver_time", 0) == 0 || column.rfind("onboard_time", 0) == 0 || column == "wall_s" || column == "check";
}

std::string formatRow(const SweepPlan& plan, const RunPoint& point, const sim::FlightMetrics& metrics, bool failed,
                      double wall_s) {
  const std::vector<std::string>& columns = resultColumns();
  const Eigen::Vector3d p = plan.flownPoint(point.r_index);
  std::string row = std::to_string(point.run) + "," + plan.spec().scheme;
  // Appended piecewise: GCC 12 warns falsely (-Wrestrict) on "," + a temporary string.
  auto append = [&row](const std::string& cell) {
    row += ',';
    row += cell;
  };
  for (const double x : {point.r_m, point.v_mps, point.omega_radps}) append(formatNumber(x));
  append(std::to_string(point.seed));
  for (const double x : {p.x(), p.y(), p.z(), plan.flightDuration(point.r_index)}) append(formatNumber(x));
  // The metrics through the same JSON as `coni fly --json`, so that every metric it has is here.
  const std::vector<JsonLeaf> flat = flattenJson(metricsJson(metrics));
  std::map<std::string, const JsonLeaf*> by_key;
  for (const JsonLeaf& v : flat) by_key[v.key] = &v;
  std::set<std::string> used;
  for (std::size_t c = kInputColumns.size(); c + 3 < columns.size(); ++c) {
    row += ',';
    if (const auto it = by_key.find(columns[c]); it != by_key.end()) {
      std::string text = it->second->text;
      for (char& ch : text)  // a free-text field (the outcome's reason) stays one CSV field
        if (ch == ',') ch = ';';
        else if (ch == '"') ch = '\'';
        else if (ch == '\n' || ch == '\r') ch = ' ';
      row += text;
      used.insert(columns[c]);
      continue;
    }
    bool under_null = false;  // a null object (a touchdown that does not apply): its columns stay empty
    for (const JsonLeaf& v : flat)
      if (v.is_null && columns[c].rfind(v.key + "_", 0) == 0) under_null = true, used.insert(v.key);
    if (!under_null) throw std::logic_error("formatRow: no metric for the column '" + columns[c] + "'");
  }
  for (const JsonLeaf& v : flat)
    if (!used.count(v.key)) throw std::logic_error("formatRow: the metric '" + v.key + "' has no column");
  row += failed ? ",1," : ",0,";
  row += formatNumber(wall_s) + ",";
  row += fnv1a32Hex(row);
  return row;
}

std::string formatHeader(const SweepPlan& plan, const Shard& shard) {
  std::string out = std::string("# format: ") + kResultsFormat + "\n";
  out += "# spec_hash: " + plan.specHash() + "\n";
  out += "# spec: " + plan.specJson() + "\n";
  out += "# runs: " + std::to_string(plan.runCount()) + "\n";
  out += "# shard: " + shard.text() + "\n";
  if (!plan.sweepFile().empty()) out += "# sweep_file: " + plan.sweepFile() + "\n";
  const std::string& reference = plan.spec().reference_spec.empty() ? plan.spec().reference_file : plan.spec().reference_spec;
  if (!reference.empty()) out += "# reference: " + reference + "\n";
  const std::vector<std::string>& columns = resultColumns();
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (i) out += ',';
    out += columns[i];
  }
  return out + "\n";
}

int ResultsFile::column(const std::string& name) const {
  for (std::size_t i = 0; i < header.columns.size(); ++i)
    if (header.columns[i] == name) return static_cast<int>(i);
  return -1;
}

const std::string& ResultsFile::field(const ResultRow& row, const std::string& name) const {
  const int i = column(name);
  if (i < 0) throw InputError(path + ": no column '" + name + "'");
  return row.fields[static_cast<std::size_t>(i)];
}

ResultsFile readResults(const std::string& path) {
  // Refused as every input is (a device, a folder, over the CSV limit), read once.
  const std::string text = readInputFile(path, kMaxCsvBytes);

  ResultsFile file;
  file.path = path;
  std::size_t pos = 0;
  int line_number = 0;
  auto where = [&] { return path + ":" + std::to_string(line_number) + ": "; };
  // Header lines and the column row: written at once when the file is created.
  while (true) {
    const std::size_t end = text.find('\n', pos);
    ++line_number;
    if (end == std::string::npos) throw InputError(where() + "no column row: not a coni sweep results file");
    const std::string line = text.substr(pos, end - pos);
    pos = end + 1;
    if (line.empty() || line[0] != '#') {
      file.header.columns = splitFields(line);
      break;
    }
    const std::size_t colon = line.find(": ");
    if (colon == std::string::npos) continue;
    const std::string key = line.substr(2, colon - 2), value = line.substr(colon + 2);
    if (key == "format") file.header.format = value;
    else if (key == "spec_hash") file.header.spec_hash = value;
    else if (key == "spec") file.header.spec_json = value;
    else if (key == "shard") file.header.shard = value;
    else if (key == "sweep_file") file.header.sweep_file = value;
    else if (key == "reference") file.header.reference_path = value;
    else if (key == "runs" && !parseInt(value, file.header.runs)) throw InputError(where() + "runs: not a whole number");
  }
  if (file.header.format != kResultsFormat)
    throw InputError(path + ": format: expected '" + kResultsFormat + "', got '" + file.header.format + "'");
  if (file.header.spec_hash.empty() || file.header.spec_json.empty() || file.header.shard.empty())
    throw InputError(path + ": the header lacks its spec_hash, spec or shard line");
  if (fnv1a64Hex(file.header.spec_json) != file.header.spec_hash)
    throw InputError(path + ": spec_hash does not match the spec line (edited by hand?)");
  if (file.header.columns != resultColumns())
    throw InputError(path + ": its columns differ from this coni's (" + std::to_string(file.header.columns.size()) + " vs " +
                     std::to_string(resultColumns().size()) + "): written by another version");
  const GridText grid = gridFromSpec(file.header.spec_json);
  if (grid.runs() != file.header.runs) throw InputError(path + ": runs: " + std::to_string(file.header.runs) +
                                                        ", but the spec's grid has " + std::to_string(grid.runs()));
  file.valid_bytes = pos;

  const std::size_t n_columns = file.header.columns.size();
  std::set<std::int64_t> seen;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    ++line_number;
    const bool last = end == std::string::npos || end + 1 >= text.size();
    const bool whole = end != std::string::npos;
    const std::string line = text.substr(pos, (whole ? end : text.size()) - pos);
    pos = whole ? end + 1 : text.size();
    std::vector<std::string> fields = splitFields(line);
    std::string why;
    if (!whole) why = "no newline";
    else if (fields.size() != n_columns) why = std::to_string(fields.size()) + " fields, expected " + std::to_string(n_columns);
    else if (fnv1a32Hex(line.substr(0, line.size() - fields.back().size())) != fields.back()) why = "its check does not match";
    if (!why.empty()) {
      if (last) {  // a row torn by a kill mid-write: dropped, and overwritten on resume
        file.dropped_torn_row = true;
        break;
      }
      throw InputError(where() + "corrupt row (" + why + ")");
    }
    ResultRow row;
    if (!parseInt(fields[0], row.run) || row.run < 0 || row.run >= file.header.runs)
      throw InputError(where() + "run: '" + fields[0] + "' is not a run of the grid (0 to " +
                       std::to_string(file.header.runs - 1) + ")");
    if (!seen.insert(row.run).second) throw InputError(where() + "run " + fields[0] + " appears twice");
    // The row's inputs are those of its run index in the recorded grid.
    std::int64_t rest = row.run;
    const std::uint64_t seed = grid.first_seed + static_cast<std::uint64_t>(rest % grid.seeds);
    rest /= grid.seeds;
    const std::string& omega = grid.omega[static_cast<std::size_t>(rest % static_cast<std::int64_t>(grid.omega.size()))];
    rest /= static_cast<std::int64_t>(grid.omega.size());
    const std::string& v = grid.v[static_cast<std::size_t>(rest % static_cast<std::int64_t>(grid.v.size()))];
    const std::string& r = grid.r[static_cast<std::size_t>(rest / static_cast<std::int64_t>(grid.v.size()))];
    if (fields[2] != r || fields[3] != v || fields[4] != omega || fields[5] != std::to_string(seed))
      throw InputError(where() + "run " + fields[0] + " has (r, v, omega, seed) = (" + fields[2] + ", " + fields[3] + ", " +
                       fields[4] + ", " + fields[5] + "), the grid says (" + r + ", " + v + ", " + omega + ", " +
                       std::to_string(seed) + ")");
    row.fields = std::move(fields);
    row.line = line;
    file.rows.push_back(std::move(row));
    file.valid_bytes = pos;
  }
  return file;
}

std::string specDifference(const std::string& there_json, const std::string& here_json) {
  const std::vector<JsonLeaf> there = flattenJson(there_json, '.'), here = flattenJson(here_json, '.');
  const auto shown = [](const JsonLeaf* v) { return !v ? std::string("absent") : v->is_null ? std::string("null") : v->text; };
  std::map<std::string, const JsonLeaf*> here_by_key;
  for (const JsonLeaf& v : here) here_by_key[v.key] = &v;
  std::set<std::string> there_keys;
  for (const JsonLeaf& v : there) {
    there_keys.insert(v.key);
    const auto it = here_by_key.find(v.key);
    const JsonLeaf* other = it == here_by_key.end() ? nullptr : it->second;
    if (!other || other->text != v.text || other->is_null != v.is_null)
      return v.key + ": " + shown(&v) + " there, " + shown(other) + " here";
  }
  for (const JsonLeaf& v : here)
    if (!there_keys.count(v.key)) return v.key + ": absent there, " + shown(&v) + " here";
  return "";
}

}  // namespace coni::study
