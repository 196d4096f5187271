#include "coni/playback/page.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <stdexcept>

#include "coni/common/error.hpp"
#include "coni/common/files.hpp"
#include "coni/common/json.hpp"
#include "coni/common/json_read.hpp"
#include "coni/common/text.hpp"
#include "coni/geometry/clearance.hpp"
#include "coni/mpc/controller.hpp"
#include "coni/sim/faults.hpp"
#include "web_assets.hpp"

namespace coni::playback {
namespace {

// The columns the page draws; time in double precision (it keys the timeline), the rest as
// Float32, which holds positions to a few micrometres over kilometres. A real flight's log
// has no truth group: its truth columns are left out, and the page draws what it has.
constexpr const char* kTimeColumn = "t";
constexpr const char* kPageColumns[] = {
    "target_w_px", "target_w_py", "target_w_pz", "target_w_qw", "target_w_qx", "target_w_qy", "target_w_qz",
    "quad_w_px", "quad_w_py", "quad_w_pz", "quad_w_qw", "quad_w_qx", "quad_w_qy", "quad_w_qz",
    "rel_true_px", "rel_true_py", "rel_true_pz", "rel_true_qw", "rel_true_qx", "rel_true_qy", "rel_true_qz",
    "rel_est_px", "rel_est_py", "rel_est_pz", "ref_px", "ref_py", "ref_pz",
    "cmd_thrust_mps2", "cmd_wx", "cmd_wy", "cmd_wz",
    "solver_status", "solver_fallback", "solver_time_us", "sqp_iterations", "qp_iterations", "solver_gap",
    "e", "e_true", "input_time_us", "step_time_us"};
// A real flight's quadrotor is drawn at its estimate, with the measurements beside it.
constexpr const char* kRealFlightColumns[] = {"rel_est_qw", "rel_est_qx", "rel_est_qy", "rel_est_qz", "meas_px", "meas_py", "meas_pz"};
// The columns only the plots' chooser offers, each written when the log has it (a real flight's
// log lacks the truth ones), so the page offers what the log holds and nothing drawn as zeros.
constexpr const char* kPlotColumns[] = {
    "rel_true_vx", "rel_true_vy", "rel_true_vz", "rel_est_vx", "rel_est_vy", "rel_est_vz", "ref_vx", "ref_vy", "ref_vz",
    "rel_est_qw", "rel_est_qx", "rel_est_qy", "rel_est_qz", "ref_qw", "ref_qx", "ref_qy", "ref_qz",
    "meas_px", "meas_py", "meas_pz", "quad_b_wx", "quad_b_wy", "quad_b_wz", "quad_thrust_mps2",
    "imu_n_fx", "imu_n_fy", "imu_n_fz", "imu_n_wx", "imu_n_wy", "imu_n_wz",
    "faults", "contact_force_n", "wind_w_vx", "wind_w_vy", "wind_w_vz", "cmd_delay_s", "e_x0",
    "est_n_bias_x_mps2", "est_n_bias_y_mps2", "est_n_bias_z_mps2",  // absent from a log before them
    "est_n_world_bias_x_mps2", "est_n_world_bias_y_mps2", "est_n_world_bias_z_mps2"};
constexpr double kSameReferenceTolerance_m = 1e-6;

std::string base64(const unsigned char* data, std::size_t size) {
  static const char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((size + 2) / 3 * 4);
  for (std::size_t i = 0; i < size; i += 3) {
    const std::uint32_t n = (std::uint32_t(data[i]) << 16) | (i + 1 < size ? std::uint32_t(data[i + 1]) << 8 : 0) |
                            (i + 2 < size ? std::uint32_t(data[i + 2]) : 0);
    out += kAlphabet[(n >> 18) & 63];
    out += kAlphabet[(n >> 12) & 63];
    out += i + 1 < size ? kAlphabet[(n >> 6) & 63] : '=';
    out += i + 2 < size ? kAlphabet[n & 63] : '=';
  }
  return out;
}

// Little-endian bytes whatever the host, so the page is the same on every machine.
std::string float32Base64(const std::vector<double>& values) {
  std::vector<unsigned char> bytes(values.size() * 4);
  for (std::size_t i = 0; i < values.size(); ++i) {
    const float f = static_cast<float>(values[i]);
    std::uint32_t u;
    std::memcpy(&u, &f, 4);
    for (int k = 0; k < 4; ++k) bytes[4 * i + k] = static_cast<unsigned char>(u >> (8 * k));
  }
  return base64(bytes.data(), bytes.size());
}

std::string float64Base64(const std::vector<double>& values) {
  std::vector<unsigned char> bytes(values.size() * 8);
  for (std::size_t i = 0; i < values.size(); ++i) {
    std::uint64_t u;
    std::memcpy(&u, &values[i], 8);
    for (int k = 0; k < 8; ++k) bytes[8 * i + k] = static_cast<unsigned char>(u >> (8 * k));
  }
  return base64(bytes.data(), bytes.size());
}

// Small JSON building: the page's data object is written by hand because it embeds the logs'
// checked '# run:' objects verbatim.
std::string number(double value) { return std::isfinite(value) ? formatNumber(value) : "null"; }
std::string vector3(const Eigen::Vector3d& v) {
  std::string out = "[";  // appended, not "[" + ...: GCC 12 warns falsely (-Wrestrict) on the latter
  out += number(v.x()) + "," + number(v.y()) + "," + number(v.z()) + "]";
  return out;
}

std::string fileName(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

void requireSameReference(const FlightLog& a, const FlightLog& b) {
  const auto& ta = a.column("t");
  const auto& tb = b.column("t");
  const char* axes[] = {"ref_px", "ref_py", "ref_pz"};
  std::size_t i = 0, j = 0;
  while (i < ta.size() && j < tb.size()) {
    if (std::abs(ta[i] - tb[j]) <= 1e-9) {
      double distance2 = 0.0;
      for (const char* axis : axes) distance2 += std::pow(a.column(axis)[i] - b.column(axis)[j], 2);
      if (std::sqrt(distance2) > kSameReferenceTolerance_m)
        throw InputError(b.source + ": flies another reference than " + a.source + ": ref_p differs by " +
                         formatNumber(std::sqrt(distance2)) + " m at t = " + formatNumber(ta[i]) +
                         " s (compare overlays flights of one reference)");
      ++i, ++j;
    } else if (ta[i] < tb[j]) {
      ++i;
    } else {
      ++j;
    }
  }
}

std::vector<geometry::Pose> truePoses(const FlightLog& log) {
  const auto& t = log.column("t");
  const auto &px = log.column("rel_true_px"), &py = log.column("rel_true_py"), &pz = log.column("rel_true_pz");
  const auto &qw = log.column("rel_true_qw"), &qx = log.column("rel_true_qx"), &qy = log.column("rel_true_qy"),
             &qz = log.column("rel_true_qz");
  std::vector<geometry::Pose> poses(t.size());
  for (std::size_t i = 0; i < t.size(); ++i)
    poses[i] = {t[i], {px[i], py[i], pz[i]}, Eigen::Quaterniond(qw[i], qx[i], qy[i], qz[i]).normalized()};
  return poses;
}

// Each ring's passes and every object's least clearance (geometry::checkClearance on the true
// poses), the touchdown, the failures as coni check names them, and per step the clearance to
// the nearest ring, for the clearance plot.
std::string clearanceJson(const geometry::Scene& scene, const FlightLog& log) {
  const std::vector<geometry::Pose> poses = truePoses(log);
  geometry::ClearanceOptions options;
  options.landing = true;  // as coni check LOG.csv: a log that ends on the landing target touched down there
  const geometry::ClearanceReport report = geometry::checkClearance(scene, poses, options);
  std::string out = "{\"min_clearance_m\":" + number(report.min_clearance_m) + ",\"closest_object\":" +
                    jsonQuote(report.closest_object) + ",\"closest_time_s\":" + number(report.closest_time_s) + ",\"rings\":[";
  for (std::size_t r = 0; r < report.rings.size(); ++r) {
    const geometry::RingReport& ring = report.rings[r];
    out += std::string(r ? "," : "") + "{\"name\":" + jsonQuote(ring.name) + ",\"required\":" + (ring.required ? "true" : "false") +
           ",\"min_clearance_m\":" + number(ring.min_clearance_m) + ",\"time_s\":" + number(ring.time_s) + ",\"passes\":[";
    for (std::size_t p = 0; p < ring.passes.size(); ++p)
      out += std::string(p ? "," : "") + "{\"time_s\":" + number(ring.passes[p].time_s) + ",\"clearance_m\":" +
             number(ring.passes[p].clearance_m) + ",\"offset_m\":" + number(ring.passes[p].offset_m) + "}";
    out += "]}";
  }
  out += "],\"boxes\":[";
  for (std::size_t b = 0; b < report.boxes.size(); ++b)
    out += std::string(b ? "," : "") + "{\"name\":" + jsonQuote(report.boxes[b].name) + ",\"min_clearance_m\":" +
           number(report.boxes[b].min_clearance_m) + ",\"time_s\":" + number(report.boxes[b].time_s) + "}";
  out += "],\"contacts\":[";
  for (std::size_t c = 0; c < report.contacts.size(); ++c)
    out += std::string(c ? "," : "") + "{\"object\":" + jsonQuote(report.contacts[c].object) + ",\"time_s\":" +
           number(report.contacts[c].time_s) + ",\"clearance_m\":" + number(report.contacts[c].clearance_m) + "}";
  out += "],\"touchdown\":";
  const geometry::TouchdownReport& touchdown = report.touchdown;
  out += touchdown.reached ? "{\"object\":" + jsonQuote(touchdown.object) + ",\"time_s\":" + number(touchdown.time_s) + "}" : "null";
  out += ",\"failures\":[";
  const std::vector<std::string> failures = geometry::clearanceFailures(scene, report);
  for (std::size_t f = 0; f < failures.size(); ++f) out += std::string(f ? "," : "") + jsonQuote(failures[f]);
  out += "]";
  if (!scene.rings.empty()) {
    std::vector<double> nearest(poses.size());
    for (std::size_t i = 0; i < poses.size(); ++i) {
      double least = INFINITY;
      for (const geometry::RingConfig& ring : scene.rings) least = std::min(least, geometry::ringClearance(scene.body, poses[i], ring));
      nearest[i] = least;
    }
    out += ",\"ring_clearance_m\":\"" + float32Base64(nearest) + "\"";
  }
  return out + "}";
}

// The run line as the page shows it: a file the user named on this command line (--ref,
// --scene) under the name given there; any other absolute path (the run line records the
// paths its flight was given, perhaps by a script on another machine) by its file name, so
// that a page names no folder of the machine that made it unless the user typed it.
std::string shareableRun(const std::string& run_json, const PageInputs& inputs) {
  return editJsonStrings(run_json, [&](const std::string& key, const std::string& value) -> std::optional<std::string> {
    if (key == "inputs.reference" && !inputs.reference_path.empty()) return inputs.reference_path;
    if (key == "inputs.scene" && !inputs.scene_path.empty()) return inputs.scene_path;
    if (!value.empty() && value[0] == '/') return fileName(value);
    return std::nullopt;
  });
}

bool hasColumn(const FlightLog& log, const char* name) {
  return std::find(log.columns.begin(), log.columns.end(), name) != log.columns.end();
}

bool isRealFlightColumn(const char* name) {
  return std::find_if(std::begin(kRealFlightColumns), std::end(kRealFlightColumns),
                      [&](const char* c) { return std::string_view(c) == name; }) != std::end(kRealFlightColumns);
}

std::string logJson(const FlightLog& log, const PageInputs& inputs) {
  std::string out = "{\"name\":" + jsonQuote(fileName(log.source)) + ",\"source\":" + jsonQuote(log.source) +
                    ",\"rows\":" + std::to_string(log.rows()) + ",\"truth\":" + (log.has_truth ? "true" : "false") +
                    ",\"run\":" + (log.run_json.empty() ? "null" : shareableRun(log.run_json, inputs)) +
                    ",\"f64\":{\"t\":\"" + float64Base64(log.column(kTimeColumn)) + "\"},\"f32\":{";
  bool first = true;
  const auto add = [&](const char* name) {
    out += std::string(first ? "" : ",") + "\"" + name + "\":\"" + float32Base64(log.column(name)) + "\"";
    first = false;
  };
  for (const char* name : kPageColumns)
    if (hasColumn(log, name)) add(name);  // absent: a truth column of a real flight's log
  if (!log.has_truth)
    for (const char* name : kRealFlightColumns) add(name);
  for (const char* name : kPlotColumns)  // what the log has, each once
    if (hasColumn(log, name) && !(!log.has_truth && isRealFlightColumn(name))) add(name);
  // The estimate's age, taken in double: as Float32 a stamp an hour in is off by 0.2 ms.
  const std::vector<double>& t = log.column(kTimeColumn);
  const std::vector<double>& stamp = log.column("est_stamp");
  std::vector<double> latency(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) latency[i] = t[i] - stamp[i];
  out += ",\"est_latency_s\":\"" + float32Base64(latency) + "\"";
  // The clearance is of the true poses (as coni check's): a real flight has none to show.
  out += "},\"clearance\":" + (inputs.scene && log.has_truth ? clearanceJson(*inputs.scene, log) : std::string("null"));
  return out + "}";
}

std::string sceneJson(const geometry::Scene& scene) {
  std::string out = "{\"name\":" + jsonQuote(scene.name) + ",\"margin_m\":" + number(scene.margin_m) + ",\"rings\":[";
  for (std::size_t r = 0; r < scene.rings.size(); ++r) {
    const geometry::RingConfig& ring = scene.rings[r];
    out += std::string(r ? "," : "") + "{\"name\":" + jsonQuote(ring.name) + ",\"centre_N_m\":" + vector3(ring.centre_N_m) +
           ",\"normal_N\":" + vector3(ring.normal_N.normalized()) + ",\"inner_diameter_m\":" + number(ring.inner_diameter_m) +
           ",\"tube_thickness_m\":" + number(ring.tube_thickness_m) + ",\"required\":" + (ring.required ? "true" : "false") + "}";
  }
  out += "],\"boxes\":[";
  for (std::size_t b = 0; b < scene.boxes.size(); ++b) {
    const geometry::BoxConfig& box = scene.boxes[b];
    out += std::string(b ? "," : "") + "{\"name\":" + jsonQuote(box.name) + ",\"centre_N_m\":" + vector3(box.centre_N_m) +
           ",\"size_m\":" + vector3(box.size_m) + ",\"rotation_N_rad\":" + vector3(box.rotation_N_rad) + "}";
  }
  return out + "]}";
}

std::string referenceJson(const Reference& reference) {
  std::vector<double> p;
  p.reserve(reference.samples.size() * 3);
  for (const ReferenceSample& s : reference.samples)
    for (int k = 0; k < 3; ++k) p.push_back(s.p_N_m(k));
  return "{\"name\":" + jsonQuote(reference.name) + ",\"periodic\":" + (reference.periodic ? "true" : "false") +
         ",\"duration_s\":" + number(reference.duration_s) + ",\"p_N_m\":\"" + float32Base64(p) + "\"}";
}

// Text inside <script> and <style> must not close the element early; '<' occurs in the data
// only inside strings, where \u003c means the same.
std::string escapeScriptText(const std::string& json) {
  std::string out;
  out.reserve(json.size());
  for (char c : json) {
    if (c == '<') out += "\\u003c";
    else out += c;
  }
  return out;
}

}  // namespace

std::string renderPage(const PageInputs& inputs) {
  if (inputs.logs.empty()) throw InputError("playback: no flight log given");
  if (inputs.logs.size() > kMaxLogs)
    throw InputError("playback: " + std::to_string(inputs.logs.size()) + " logs, at most " + std::to_string(kMaxLogs) + " compare on one page");
  std::size_t rows = 0;
  for (const FlightLog& log : inputs.logs) rows += log.rows();
  if (rows > kMaxRowsInAll)
    throw InputError("playback: " + std::to_string(rows) + " rows in all, at most " + std::to_string(kMaxRowsInAll) +
                     " on one page (an hour at 100 Hz)");
  for (std::size_t k = 1; k < inputs.logs.size(); ++k) requireSameReference(inputs.logs[0], inputs.logs[k]);

  const geometry::BodyConfig body = inputs.scene ? inputs.scene->body : geometry::BodyConfig{};
  std::string status_names;
  for (int s = 0; s < mpc::kSolveStatusCount; ++s)
    status_names += std::string(s ? "," : "") + jsonQuote(mpc::solveStatusName(static_cast<mpc::SolveStatus>(s)));
  std::string fault_names;  // the faults column's bits, lowest first (docs/simulator.md#faults)
  for (unsigned bit = 1; std::string(sim::faultName(bit)) != "unknown"; bit <<= 1)
    fault_names += std::string(bit > 1 ? "," : "") + jsonQuote(sim::faultName(bit));
  std::string data = "{\"format\":\"coni-playback 1\",\"status_names\":[" + status_names + "],\"fault_names\":[" + fault_names +
                     "],\"body_size_m\":" + vector3(body.size_m) +
                     ",\"scene\":" + (inputs.scene ? sceneJson(*inputs.scene) : std::string("null")) +
                     ",\"reference\":" + (inputs.reference ? referenceJson(*inputs.reference) : std::string("null")) + ",\"logs\":[";
  for (std::size_t k = 0; k < inputs.logs.size(); ++k) {
    if (k) data += ",";
    data += logJson(inputs.logs[k], inputs);
  }
  data += "]}";

  const std::string_view script = pageScript();
  const std::string_view style = pageStyle();
  // The build refuses such a bundle; checked again here because the page would break silently.
  if (script.find("</script") != std::string_view::npos || style.find("</style") != std::string_view::npos)
    throw std::logic_error("playback: the bundled page code closes its own element");
  std::string title = "coni playback: " + fileName(inputs.logs[0].source);
  for (std::size_t k = 1; k < inputs.logs.size(); ++k) title += ", " + fileName(inputs.logs[k].source);

  std::string page;
  page.reserve(data.size() + script.size() + style.size() + 1024);
  page += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  // Nothing may be fetched: the page is complete in itself.
  page += "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; script-src 'unsafe-inline'; "
          "style-src 'unsafe-inline'; img-src data: blob:\">\n";
  page += "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n";
  page += "<title>" + escapeHtml(title) + "</title>\n<link rel=\"icon\" href=\"data:,\">\n<style>\n";
  page += style;
  page += "\n</style>\n</head>\n<body>\n<noscript>This page needs JavaScript.</noscript>\n";
  page += "<script type=\"application/json\" id=\"coni-data\">";
  page += escapeScriptText(data);
  page += "</script>\n<script>\n";
  page += script;
  page += "\n</script>\n</body>\n</html>\n";
  return page;
}

void writePage(const std::string& path, const PageInputs& inputs) { writeFileAtomically(path, renderPage(inputs)); }

}  // namespace coni::playback
