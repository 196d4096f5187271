#pragma once
// The sweep spec (YAML, docs/sweeps.md): the paper's study over (r, v, omega) of the target's
// circle, for one scheme. The grid it spans, each run's inputs, and the canonical JSON (and
// its hash) that a results file records so that a resume or a merge can refuse another spec.
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "coni/common/config.hpp"
#include "coni/common/files.hpp"
#include "coni/common/reference.hpp"
#include "coni/onboard/onboard_config.hpp"
#include "coni/sim/flight_rules.hpp"
#include "coni/sim/simulator.hpp"

namespace coni::study {

// One axis of the grid: from, to, step (inclusive), or an explicit list of values.
struct GridAxis {
  double from = 0.0;
  double to = 0.0;
  double step = 0.1;
  std::vector<double> values;  // when given, these instead of from/to/step
  // What a reader found given (not visited): `values: []`, or values beside from/to/step,
  // are refused, not read as the default r = 0 or as values alone.
  bool values_given = false, range_given = false;
  Range bounds;  // the axis's values (not visited): declared with from, to and values
  static GridAxis over(const Range& bounds) {
    GridAxis axis;
    axis.bounds = bounds;
    return axis;
  }
  void visit(ConfigVisitor& v);
  // The values, rounded to 1e-9 so that 0.1 * 3 reads 0.3. Throws InputError naming `field`
  // for a value outside `bounds`, a step that does not divide the span, too many values, an
  // empty list, or a list given together with from/to/step.
  std::vector<double> expand(const std::string& field) const;
};

struct SweepSpec {
  std::string name = "sweep";
  std::string scheme = "fixed-point";             // fixed-point or fixed-plan
  Eigen::Vector3d point_N_m{0.0, 0.0, 2.0};       // fixed point: flown at (x - r, y, z)
  std::string reference_spec;                     // fixed plan: a trajectory spec, re-authored per r with start x = -r
  std::string reference_file;                     // or a reference file, translated along x so that it starts at x = -r
  GridAxis r_m = GridAxis::over(Range::closed(0.0, 100.0));          // m
  GridAxis v_mps = GridAxis::over(Range::closed(0.0, 10.0));          // m/s
  GridAxis omega_radps = GridAxis::over(Range::closed(-10.0, 10.0));  // rad/s
  int seeds = 1;                                  // runs per cell, seeds first_seed, first_seed + 1, ...
  std::uint64_t first_seed = 1;
  double duration_s = 0.0;                        // 0: 20 s for a point; the reference + 5 s (3 laps when periodic)
  std::string profile = "paper";                  // simulator profile, applied before `simulator`
  std::string motion_type = "circle";             // target motion: circle or deck (v and omega as in the paper)
  double fail_above_m = 0.30;                     // the paper's failure threshold on the mean error e
  sim::SimulatorConfig simulator;
  onboard::OnboardConfig controller;              // the default preset's, under the spec's controller keys
  void visit(ConfigVisitor& v);
  void validate() const;
};

inline constexpr int kMaxSeedsPerCell = 1000;
inline constexpr std::int64_t kMaxRuns = 1000000;
inline constexpr int kMaxAxisValues = 10000;

// The simulator profile's config (sim/profiles: ideal, paper, realistic).
sim::SimulatorConfig simulatorProfile(const std::string& name);

// Reads a sweep spec: the profile first, then the file's `simulator` keys, then `overrides`.
// An override whose first key is not a sweep key is a simulator key (as on `coni fly`:
// --set imu.rate_hz=200); `controller.` keys go to the controller. Relative reference paths
// are taken from the sweep file's folder. Errors name the file, the key and the value.
SweepSpec loadSweepSpec(const std::string& path, const std::vector<ConfigOverride>& overrides);

// One run of the grid.
struct RunPoint {
  std::int64_t run = 0;  // index in the grid: ((r * nv + v) * nomega + omega) * seeds + seed
  int r_index = 0, v_index = 0, omega_index = 0;
  double r_m = 0.0, v_mps = 0.0, omega_radps = 0.0;
  std::uint64_t seed = 1;
};

// The spec resolved: grid values, references authored or read, canonical JSON and hash.
class SweepPlan {
 public:
  // Authors (fixed plan from a spec) one reference per r value; throws InputError naming r
  // when one cannot be authored. Validates every run's simulator config up front.
  explicit SweepPlan(SweepSpec spec, std::string sweep_file = "");

  const SweepSpec& spec() const { return spec_; }
  const std::string& sweepFile() const { return sweep_file_; }
  std::int64_t runCount() const { return run_count_; }
  RunPoint point(std::int64_t run) const;
  const std::vector<double>& rValues() const { return r_; }
  const std::vector<double>& vValues() const { return v_; }
  const std::vector<double>& omegaValues() const { return omega_; }

  // What each run of r flies: the point, or the reference and whether it ends on the pad.
  Eigen::Vector3d flownPoint(int r_index) const;
  const Reference& reference(int r_index) const { return references_.at(static_cast<std::size_t>(r_index)); }
  // sim::fixedPointRules or sim::fixedPlanRules (as coni fly); the spec's duration_s over its length.
  sim::FlightRules flightRules(int r_index) const;
  double flightDuration(int r_index) const;
  bool endsOnPad(int r_index) const;
  // The full simulator config of one run (seed, motion, v, omega set from the grid).
  sim::SimulatorConfig simulatorConfig(const RunPoint& point) const;

  // Canonical one-line JSON of everything that determines the rows, and its FNV-1a hash.
  const std::string& specJson() const { return spec_json_; }
  const std::string& specHash() const { return spec_hash_; }

 private:
  SweepSpec spec_;
  std::string sweep_file_;
  std::vector<double> r_, v_, omega_;
  std::int64_t run_count_ = 0;
  std::vector<Reference> references_;  // fixed plan: one per r value
  std::string spec_json_, spec_hash_;
};

// FNV-1a, 64 bit, as 16 hex digits (the spec hash; common/files.hpp), and 32 bit as 8 (a row's check).
using coni::fnv1a64Hex;
std::string fnv1a32Hex(const std::string& text);

}  // namespace coni::study
