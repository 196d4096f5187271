#include "coni/vehicle_sim/truth_log.hpp"

#include <cstdio>
#include <sstream>

#include "coni/common/files.hpp"

namespace coni::vehicle_sim {
namespace {

void put(std::string& out, double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.9g", value);
  out += ',';
  out += text;
}

void put3(std::string& out, const Eigen::Vector3d& v) {
  for (int i = 0; i < 3; ++i) put(out, v(i));
}

void putQ(std::string& out, const Eigen::Quaterniond& q) {
  put(out, q.w());
  put(out, q.x());
  put(out, q.y());
  put(out, q.z());
}

}  // namespace

const std::vector<std::string>& truthLogColumns() {
  static const std::vector<std::string> columns = [] {
    std::vector<std::string> c = {"t", "t_sim", "t_track"};
    const auto add3 = [&](const std::string& prefix) {
      for (const char* axis : {"x", "y", "z"}) c.push_back(prefix + axis);
    };
    const auto addQ = [&](const std::string& prefix) {
      for (const char* axis : {"w", "x", "y", "z"}) c.push_back(prefix + axis);
    };
    add3("target_w_p");
    addQ("target_w_q");
    add3("target_w_v");
    add3("quad_w_p");
    addQ("quad_w_q");
    add3("quad_w_v");
    add3("quad_b_w");
    c.push_back("quad_thrust_mps2");
    add3("rel_true_p");
    add3("rel_true_v");
    addQ("rel_true_q");
    add3("ref_p");
    c.push_back("e_true");
    c.push_back("cmd_thrust_mps2");
    add3("cmd_w");
    for (const char* name : {"custom_mode", "armed", "obeying", "failsafe", "held", "contact_force_n"}) c.push_back(name);
    return c;
  }();
  return columns;
}

std::string formatTruthLog(const std::vector<TruthRow>& rows, double start_monotonic_s, const std::string& run_json) {
  std::string out = std::string("# format: ") + kTruthLogFormat + "\n";
  if (!run_json.empty()) out += "# run: " + run_json + "\n";
  const std::vector<std::string>& columns = truthLogColumns();
  for (std::size_t i = 0; i < columns.size(); ++i) out += (i ? "," : "") + columns[i];
  out += '\n';
  for (const TruthRow& r : rows) {
    std::string line;
    char t[40];
    std::snprintf(t, sizeof t, "%.6f", start_monotonic_s + r.t_s);  // microseconds of the monotonic clock
    line += t;
    put(line, r.t_s);
    put(line, r.track_t_s);
    put3(line, r.target.position_W_m);
    putQ(line, r.target.q_WN);
    put3(line, r.target.velocity_W_mps);
    put3(line, r.quadrotor.position_W_m);
    putQ(line, r.quadrotor.q_WB);
    put3(line, r.quadrotor.velocity_W_mps);
    put3(line, r.quadrotor.rate_B_radps);
    put(line, r.quadrotor.thrust_mps2);
    put3(line, r.truth.p_N_m);
    put3(line, r.truth.v_N_mps);
    putQ(line, r.truth.q_NB);
    put3(line, r.reference_N_m);
    put(line, r.true_error_m);
    put(line, r.command.thrust_mps2);
    put3(line, r.command.rate_B_radps);
    put(line, static_cast<double>(r.custom_mode));
    put(line, r.armed);
    put(line, r.obeying);
    put(line, r.failsafe);
    put(line, r.held);
    put(line, r.quadrotor.contact_force_N);
    out += line;
    out += '\n';
  }
  return out;
}

void writeTruthLog(const std::string& path, const std::vector<TruthRow>& rows, double start_monotonic_s, const std::string& run_json) {
  writeFileAtomically(path, formatTruthLog(rows, start_monotonic_s, run_json));
}

}  // namespace coni::vehicle_sim
