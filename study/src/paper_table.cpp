#include "coni/study/paper_table.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <mutex>

#include "coni/mpc/reference_window.hpp"
#include "coni/mpc/solver_kind.hpp"
#include "coni/sim/closed_loop.hpp"
#include "coni/sim/flight_rules.hpp"
#include "coni/study/parallel.hpp"
#include "coni/trajectories/spec.hpp"

namespace coni::study {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

SeedStatistics statistics(const std::vector<double>& values) {
  SeedStatistics s;
  if (values.empty()) return {kNaN, kNaN};
  for (double v : values) s.mean += v;
  s.mean /= static_cast<double>(values.size());
  if (values.size() < 2) {
    s.sd = kNaN;
    return s;
  }
  double sum = 0.0;
  for (double v : values) sum += (v - s.mean) * (v - s.mean);
  s.sd = std::sqrt(sum / static_cast<double>(values.size() - 1));
  return s;
}

}  // namespace

const std::vector<PaperTableRowSpec>& paperTableRows() {
  static const std::vector<PaperTableRowSpec> rows = {
      {"fixed-point", 1.0, 1.0, 0.31, 0.13}, {"fixed-point", 1.0, 1.0, 0.71, 0.23}, {"fixed-point", 1.0, 0.3, 1.0, 0.13},
      {"fixed-point", 1.0, 0.7, 1.0, 0.14},  {"fixed-point", 0.3, 1.0, 1.0, 0.11},  {"fixed-point", 0.7, 1.0, 1.0, 0.16},
      {"fixed-plan", 4.0, 1.0, 0.31, 0.15},  {"fixed-plan", 4.0, 1.0, 0.71, 0.19},  {"fixed-plan", 4.0, 0.3, 1.0, 0.21},
      {"fixed-plan", 4.0, 0.7, 1.0, 0.24},   {"fixed-plan", 3.3, 1.0, 1.0, 0.18},   {"fixed-plan", 3.7, 1.0, 1.0, 0.23},
  };
  return rows;
}

double paperTablePointZ(const std::string& profile) { return profile == "realistic" ? 1.0 : 2.0; }

void PaperTableOptions::visit(ConfigVisitor& v) {
  v.field("profile", profile, "the simulator profile `simulator` was loaded from: decides z and the paper's column");
  v.field("seeds", seeds, "flights per row and controller, seeds simulator.seed, +1, ...", Range::closed(1, kMaxPaperTableSeeds));
  v.field("point_z_m", point_z_m, "the fixed point's height: (-r, 0, z) (m)", Range::closed(0.2, 100.0));
  v.field("plan_start_z_m", plan_start_z_m, "the fixed plan's landing started at (-r, 0, this) (m)", Range::closed(0.2, 100.0));
  v.field("point_duration_s", point_duration_s, "a fixed-point flight's simulated time (s)", Range::closed(1.0, 3600.0));
  v.field("landing_spec", landing_spec, "the fixed plan's trajectory spec");
  v.field("jobs", jobs, "threads; 0: every CPU", Range::closed(0, 1024));
}

// The rules beyond the declared ranges: the rows (indices, not a visited field), the seeds
// against the simulator's, and the configs, each checked whole so that its messages name its
// own keys.
void PaperTableOptions::validate() const {
  for (std::size_t i = 0; i < rows.size(); ++i) {
    requireField(rows[i] < paperTableRows().size(), "rows", "indices in [0, 11]", static_cast<double>(rows[i]));
    requireField(std::find(rows.begin(), rows.begin() + static_cast<long>(i), rows[i]) == rows.begin() + static_cast<long>(i),
                 "rows", "each row once", static_cast<double>(rows[i]));
  }
  // Seeds seed .. seed + seeds - 1 must not wrap past 2^64 - 1 to 0.
  if (simulator.seed > std::numeric_limits<std::uint64_t>::max() - static_cast<std::uint64_t>(std::max(seeds, 1) - 1))
    throw InputError("seed: with seeds " + std::to_string(seeds) + " the last seed seed + " + std::to_string(seeds - 1) +
                     " is beyond 2^64 - 1, got " + std::to_string(simulator.seed));
  validateConfig(simulator);
  validateConfig(controller);
  validateConfig(baseline);
  // As coni fly: neither controller may ask more thrust than the flown vehicle gives.
  sim::requireThrustTheVehicleGives(simulator, controller);
  try {
    sim::requireThrustTheVehicleGives(simulator, baseline);
  } catch (const InputError& error) {
    throw InputError(std::string("baseline ") + error.what());
  }
}

PaperTable runPaperTable(const PaperTableOptions& options) {
  const auto started = std::chrono::steady_clock::now();
  validateConfig(options);
  std::vector<std::size_t> row_indices = options.rows;
  if (row_indices.empty())
    for (std::size_t i = 0; i < paperTableRows().size(); ++i) row_indices.push_back(i);
  const bool real_world = options.profile == "realistic";

  // The fixed plan's reference for each r, authored once, here (Ipopt is not thread-safe).
  std::map<double, Reference> landings;
  for (std::size_t index : row_indices) {
    const PaperTableRowSpec& spec = paperTableRows()[index];
    if (std::string(spec.scheme) != "fixed-plan" || landings.count(spec.r_m)) continue;
    const std::string start = "[" + formatNumber(-spec.r_m) + ",0," + formatNumber(options.plan_start_z_m) + "]";
    try {
      landings[spec.r_m] =
          trajectories::author(trajectories::loadSpec(options.landing_spec, {{"start.position", start}}), options.landing_spec).reference;
    } catch (const InputError& error) {
      throw InputError(options.landing_spec + ": " + error.what());
    }
  }

  // One task per (row, controller, seed); each flight builds its own simulator and controller.
  struct Flight {
    std::size_t row;
    bool baseline;
    int seed_index;
    sim::FlightMetrics metrics;
  };
  std::vector<Flight> flights;
  for (std::size_t r = 0; r < row_indices.size(); ++r)
    for (int b = 0; b < 2; ++b)
      for (int s = 0; s < options.seeds; ++s) flights.push_back({r, b == 1, s, {}});
  const auto isIpopt = [](const onboard::OnboardConfig& c) { return mpc::parseSolverKind(c.mpc.solver) == mpc::SolverKind::kIpopt; };
  const bool ipopt = isIpopt(options.controller) || isIpopt(options.baseline);
  std::mutex mutex;
  int done = 0;
  const int total = static_cast<int>(flights.size());
  if (options.progress) options.progress(0, total);
  PaperTable table;
  table.jobs = runInParallel(flights.size(), ipopt ? 1 : options.jobs, [&](std::size_t i) {
    Flight& flight = flights[i];
    const PaperTableRowSpec& spec = paperTableRows()[row_indices[flight.row]];
    sim::SimulatorConfig config = options.simulator;
    config.seed = options.simulator.seed + static_cast<std::uint64_t>(flight.seed_index);
    config.motion.type = "circle";
    config.motion.speed_mps = spec.v_mps;
    config.motion.yaw_rate_radps = spec.omega_radps;
    const onboard::OnboardConfig& controller = flight.baseline ? options.baseline : options.controller;
    sim::FlightOptions f;
    f.keep_log = false;
    if (std::string(spec.scheme) == "fixed-point") {
      f.duration_s = options.point_duration_s;
      flight.metrics = sim::fly(config, controller, mpc::FixedPointWindow({-spec.r_m, 0.0, options.point_z_m}), f).metrics;
    } else {
      const Reference& reference = landings.at(spec.r_m);
      const sim::FlightRules rules = sim::fixedPlanRules(reference);  // as coni fly --ref
      f.duration_s = rules.duration_s;
      f.stop_at_touchdown = rules.stop_at_touchdown;
      flight.metrics = sim::fly(config, controller, mpc::FixedPlanWindow(reference), f).metrics;
    }
    const std::lock_guard<std::mutex> lock(mutex);
    ++done;
    if (options.progress) options.progress(done, total);
  });

  for (std::size_t r = 0; r < row_indices.size(); ++r) {
    PaperTableRow row;
    row.spec = paperTableRows()[row_indices[r]];
    const bool point = std::string(row.spec.scheme) == "fixed-point";
    row.z_m = point ? options.point_z_m : options.plan_start_z_m;
    row.paper_error_m = real_world ? row.spec.real_world_error_m : kNaN;
    for (int b = 0; b < 2; ++b) {
      std::vector<double> e, e_true, touchdown;
      ControllerResult& result = b == 1 ? row.baseline : row.controller;
      for (const Flight& flight : flights) {
        if (flight.row != r || flight.baseline != (b == 1)) continue;
        e.push_back(flight.metrics.mean_error_m);
        e_true.push_back(flight.metrics.mean_true_error_m);
        if (!point) touchdown.push_back(flight.metrics.touchdown.position_error_m);
        ++result.flights;
        result.failed += !sim::flightSucceeded(flight.metrics.outcome.outcome);
      }
      result.error_m = statistics(e);
      result.true_error_m = statistics(e_true);
      result.touchdown_error_m = point ? SeedStatistics{kNaN, kNaN} : statistics(touchdown);
    }
    table.rows.push_back(row);
  }
  table.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return table;
}

}  // namespace coni::study
