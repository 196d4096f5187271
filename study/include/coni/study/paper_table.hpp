#pragma once
// The paper's Table I, compared like with like (docs/controller.md): the twelve (r, v, omega)
// rows flown over several seeds with the controller under test and with the paper's
// formulation (the `baseline` controller preset) beside it. In the `realistic` profile the
// fixed point is held at z = 1 m, as in the paper's real flights, and set against their
// errors; in the others (the paper's simulation) at z = 2 m, with no real-world value beside.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "coni/common/config.hpp"
#include "coni/onboard/onboard_config.hpp"
#include "coni/sim/flight_rules.hpp"
#include "coni/sim/simulator.hpp"

namespace coni::study {

struct PaperTableRowSpec {
  const char* scheme;  // fixed-point or fixed-plan
  double r_m, v_mps, omega_radps;
  double real_world_error_m;  // the paper's Table I
};
const std::vector<PaperTableRowSpec>& paperTableRows();

// The fixed point's height in a profile: 1 m in `realistic` (the paper's real flights), else 2 m.
double paperTablePointZ(const std::string& profile);
inline constexpr int kMaxPaperTableSeeds = 1000;

struct PaperTableOptions {
  std::string profile = "realistic";       // what `simulator` was loaded from; decides z and the paper column
  sim::SimulatorConfig simulator;          // after the profile and every override; motion set per row
  onboard::OnboardConfig controller;       // under test
  onboard::OnboardConfig baseline;         // beside it (the baseline preset)
  int seeds = 10;                          // flights per row and controller: seeds simulator.seed, +1, ...
  double point_z_m = 1.0;                  // fixed point at (-r, 0, z)
  double plan_start_z_m = 2.0;             // fixed plan: the landing spec started at (-r, 0, this)
  double point_duration_s = sim::fixedPointRules().duration_s;  // a fixed-point flight
  std::string landing_spec;                // the fixed plan's trajectory spec
  int jobs = 0;                            // threads; 0: every CPU
  std::vector<std::size_t> rows;           // indices into paperTableRows(); empty: all twelve
  // Called after each flight from a worker thread, one call at a time: (done, total).
  std::function<void(int, int)> progress;
  void visit(ConfigVisitor& v);            // the scalar options with their ranges (validateConfig checks them)
  void validate() const;                   // the rows, the seeds' span and the three configs

};

// Mean and sample standard deviation over the seeds (sd NaN for a single seed).
struct SeedStatistics {
  double mean = 0.0, sd = 0.0;
};

struct ControllerResult {
  SeedStatistics error_m, true_error_m;  // the flights' mean e and mean e_true
  SeedStatistics touchdown_error_m;      // fixed plan; NaN for a fixed point
  int flights = 0, failed = 0;           // failed: an outcome other than completed or landed
};

struct PaperTableRow {
  PaperTableRowSpec spec;
  double z_m = 0.0;                // the fixed point's height, or the fixed plan's start height
  double paper_error_m = 0.0;      // the real-world value; NaN where it does not apply (not the realistic profile)
  ControllerResult controller, baseline;
};

struct PaperTable {
  std::vector<PaperTableRow> rows;
  int jobs = 0;
  double wall_s = 0.0;
};

// Throws InputError for invalid options or a landing that cannot be authored.
PaperTable runPaperTable(const PaperTableOptions& options);

}  // namespace coni::study
