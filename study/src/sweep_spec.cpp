#include "coni/study/sweep_spec.hpp"

#include <cmath>
#include <filesystem>
#include <limits>
#include <set>
#include <sstream>

#include "coni/common/config_json.hpp"
#include "coni/common/json.hpp"
#include "coni/sim/flight_rules.hpp"
#include "coni/sim/profiles.hpp"
#include "coni/trajectories/spec.hpp"

namespace coni::study {
namespace {

double round9(double x) { return std::round(x * 1e9) / 1e9; }

// A default spec, whose declaration names the keys and holds the defaults.
const SweepSpec& sweepShape() {
  static const SweepSpec shape;
  return shape;
}

// The sweep's own top-level keys, as SweepSpec::visit declares them.
const std::set<std::string>& sweepKeys() {
  static const std::set<std::string> keys = [] {
    const std::vector<std::string> top = configTopLevelKeys(sweepShape());
    return std::set<std::string>(top.begin(), top.end());
  }();
  return keys;
}

std::string firstKey(const std::string& path) { return path.substr(0, path.find_first_of(".[")); }

// A sweep key as SweepSpec::visit declares it.
template <class Member>
std::string sweepKey(Member SweepSpec::*member) {
  return fieldPath(sweepShape(), sweepShape().*member);
}

// The profile alone, read first: it decides what the simulator keys lie over. Only this key:
// the rest (a vehicle file among it) is read once, by the spec's own reading.
struct ProfileOnly {
  std::string profile = sweepShape().profile;
  void visit(ConfigVisitor& v) { v.field(sweepKey(&SweepSpec::profile), profile, "simulator profile"); }
};

}  // namespace

std::string fnv1a32Hex(const std::string& text) {
  std::uint32_t h = 2166136261u;
  for (const unsigned char c : text) h = (h ^ c) * 16777619u;
  char out[9];
  std::snprintf(out, sizeof out, "%08x", static_cast<unsigned>(h));
  return out;
}

void GridAxis::visit(ConfigVisitor& v) {
  // A reader leaves an absent key's value alone (and refuses a NaN): NaN marks what was not
  // given, so that an empty list, or a list beside from/to/step, is told from an absent key.
  const bool reading = dynamic_cast<YamlConfigReader*>(&v) != nullptr;
  const GridAxis before = *this;
  const double unset = std::numeric_limits<double>::quiet_NaN();
  if (reading) from = to = step = unset, values = {unset};
  v.field("from", from, "first value", bounds);
  v.field("to", to, "last value (inclusive)", bounds);
  v.field("step", step, "spacing; must divide to - from");
  v.field("values", values, "an explicit increasing list instead of from/to/step", bounds);
  if (!reading) return;
  auto given = [](double& x, double fallback) {
    if (!std::isnan(x)) return true;
    x = fallback;
    return false;
  };
  const bool from_given = given(from, before.from), to_given = given(to, before.to), step_given = given(step, before.step);
  range_given = before.range_given || from_given || to_given || step_given;
  const bool list_given = !(values.size() == 1 && std::isnan(values[0]));
  if (!list_given) values = before.values;
  values_given = before.values_given || list_given;
}

std::vector<double> GridAxis::expand(const std::string& field) const {
  // Each value's range (bounds) is checked here too, not only by validateConfig: the grid's
  // values come from this one function.
  const std::string range = bounds.text();
  std::vector<double> out;
  if (values_given && range_given)
    throw InputError(field + ": values and from/to/step given together: give one of them");
  if (values_given && values.empty()) throw InputError(field + ".values: empty: give at least one value, got []");
  if (!values.empty()) {
    if (values.size() > static_cast<std::size_t>(kMaxAxisValues))
      throw InputError(field + ".values: " + std::to_string(values.size()) + " values, more than the limit " +
                       std::to_string(kMaxAxisValues));
    for (std::size_t i = 0; i < values.size(); ++i) {
      const std::string name = field + ".values[" + std::to_string(i) + "]";
      requireField(bounds.contains(values[i]), name, range, values[i]);
      if (i > 0) requireField(values[i] > values[i - 1], name, "greater than the value before it", values[i]);
      out.push_back(round9(values[i]));
    }
    return out;
  }
  requireField(bounds.contains(from), field + ".from", range, from);
  requireField(bounds.contains(to) && to >= from, field + ".to", ">= from and " + range, to);
  if (to == from) return {round9(from)};
  requireField(std::isfinite(step) && step > 0.0, field + ".step", "> 0", step);
  const double intervals = (to - from) / step;
  if (intervals > kMaxAxisValues)
    throw InputError(field + ": " + formatNumber(std::floor(intervals) + 1) + " values, more than the limit " +
                     std::to_string(kMaxAxisValues));
  if (std::abs(intervals - std::round(intervals)) > 1e-6)
    throw InputError(field + ".step: " + formatNumber(step) + " does not divide to - from = " + formatNumber(to - from));
  const long count = std::lround(intervals) + 1;
  for (long i = 0; i < count; ++i) out.push_back(round9(from + static_cast<double>(i) * step));
  return out;
}

void SweepSpec::visit(ConfigVisitor& v) {
  v.field("name", name, "recorded in the results");
  v.field("scheme", scheme, "fixed-point (hold a point of N) or fixed-plan (fly a reference)");
  v.field("point_N_m", point_N_m, "fixed point: the point at r = 0; each run holds (x - r, y, z), level, yaw 0");
  v.field("reference_spec", reference_spec,
          "fixed plan: a trajectory spec (relative to this file), re-authored for each r with start.position x = -r");
  v.field("reference_file", reference_file,
          "fixed plan, instead: a reference file (relative to this file), translated along x to start at x = -r");
  v.section("r_m", r_m, "range r: the point (or the reference's start) at x = -r in N, m");
  v.section("v_mps", v_mps, "the target's speed on its circle, m/s");
  v.section("omega_radps", omega_radps, "the target's yaw rate (circle radius v / omega), rad/s");
  v.field("seeds", seeds, "runs per (r, v, omega) cell, with seeds first_seed, first_seed + 1, ... (1 to 1000)",
          Range::closed(1, kMaxSeedsPerCell));
  v.field("first_seed", first_seed, "the first cell seed (the simulator seed of the run)");
  v.field("duration_s", duration_s, "simulated time; 0: the scheme's default, 20 s for a point, the reference + 5 s (3 laps if periodic)",
          Range::closed(0.0, 3600.0));
  v.field("profile", profile, "simulator profile, applied before the simulator keys");
  v.field("motion_type", motion_type, "target motion: circle (the paper's) or deck (the circle rolling and heaving)");
  v.field("fail_above_m", fail_above_m, "a run fails when its mean error e is above this (the paper: 0.30 m)",
          Range::openLow(0.0, 100.0));
  v.section("simulator", simulator, "simulator keys over the profile (coni sim-config); the grid sets seed, motion.type, "
                                    "motion.speed_mps and motion.yaw_rate_radps");
  v.section("controller", controller, "controller keys (coni controller-config)");
}

// The rules between fields; each field's own range (the axes' too) is declared in visit().
void SweepSpec::validate() const {
  if (name.empty() || name.find_first_of("\n\r") != std::string::npos) throw InputError("name: must be one non-empty line");
  if (scheme != "fixed-point" && scheme != "fixed-plan")
    throw InputError("scheme: unknown scheme '" + scheme + "' (known: fixed-point, fixed-plan)");
  if (scheme == "fixed-point") {
    if (!reference_spec.empty() || !reference_file.empty())
      throw InputError("reference_spec, reference_file: given, but the scheme is fixed-point (use fixed-plan)");
    // Read only by this scheme, so its range is a rule with the scheme, not the field's.
    for (int i = 0; i < 3; ++i)
      requireField(std::isfinite(point_N_m(i)) && std::abs(point_N_m(i)) <= 100.0, "point_N_m", "within 100 m", point_N_m(i));
  } else if (reference_spec.empty() == reference_file.empty()) {
    throw InputError("reference_spec, reference_file: a fixed-plan sweep needs exactly one of them");
  }
  // The seeds first_seed .. first_seed + seeds - 1 must not wrap past 2^64 - 1 to 0.
  if (first_seed > std::numeric_limits<std::uint64_t>::max() - static_cast<std::uint64_t>(seeds - 1))
    throw InputError("first_seed: with seeds " + std::to_string(seeds) + " the last seed first_seed + " +
                     std::to_string(seeds - 1) + " is beyond 2^64 - 1, got " + std::to_string(first_seed));
  if (motion_type != "circle" && motion_type != "deck")
    throw InputError("motion_type: '" + motion_type + "' is not swept by v and omega (known: circle, deck)");
  const auto nr = r_m.expand("r_m").size(), nv = v_mps.expand("v_mps").size(), nw = omega_radps.expand("omega_radps").size();
  const double runs = static_cast<double>(nr) * static_cast<double>(nv) * static_cast<double>(nw) * seeds;
  if (runs > static_cast<double>(kMaxRuns))
    throw InputError("r_m, v_mps, omega_radps, seeds: " + formatNumber(runs) + " runs, more than the limit " +
                     std::to_string(kMaxRuns) + " per sweep (shard a larger study into several sweeps)");
  // simulator and controller are sections: validateConfig() checks them, named under their keys.
}

sim::SimulatorConfig simulatorProfile(const std::string& name) {
  if (name.empty()) throw InputError("profile: must be given (known: ideal, paper, realistic)");
  try {
    return sim::loadSimulatorConfig(name, "", {});
  } catch (const InputError& error) {
    throw InputError(std::string("profile: ") + error.what());
  }
}

SweepSpec loadSweepSpec(const std::string& path, const std::vector<ConfigOverride>& overrides) {
  std::vector<ConfigOverride> routed = overrides;
  for (ConfigOverride& o : routed)
    if (!sweepKeys().count(firstKey(o.path))) o.path = sweepKey(&SweepSpec::simulator) + "." + o.path;

  const std::string text = readInputFile(path, kMaxYamlBytes);  // read once: a pipe gives its bytes once
  YamlConfigReader first = YamlConfigReader::fromString(text, path);
  first.applyOverrides(routed);
  ProfileOnly profile;
  profile.visit(first);
  SweepSpec spec;
  try {
    spec.simulator = simulatorProfile(profile.profile);
  } catch (const InputError& error) {
    throw InputError(path + ": " + error.what());
  }
  const sim::SimulatorConfig from_profile = spec.simulator;

  YamlConfigReader reader = YamlConfigReader::fromString(text, path);
  reader.applyOverrides(routed);
  spec.visit(reader);
  reader.finish();
  // The grid owns these: a value here would be silently replaced, so it is refused. Keys are
  // named as their declarations name them.
  const sim::SimulatorConfig& s = spec.simulator;
  auto owned = [&](const auto& value, const auto& profile_value, const std::string& by) {
    if (value != profile_value)
      throw InputError(path + ": " + sweepKey(&SweepSpec::simulator) + "." + fieldPath(s, value) + ": set for each run by " + by +
                       ", not here");
  };
  owned(s.seed, from_profile.seed, sweepKey(&SweepSpec::first_seed) + " and " + sweepKey(&SweepSpec::seeds));
  owned(s.motion.type, from_profile.motion.type, "the sweep key '" + sweepKey(&SweepSpec::motion_type) + "'");
  owned(s.motion.speed_mps, from_profile.motion.speed_mps, sweepKey(&SweepSpec::v_mps));
  owned(s.motion.yaw_rate_radps, from_profile.motion.yaw_rate_radps, sweepKey(&SweepSpec::omega_radps));
  owned(s.initial_position_N_m, from_profile.initial_position_N_m, "the scheme (a run starts on its reference's first state)");
  const std::filesystem::path folder = std::filesystem::path(path).parent_path();
  for (std::string* file : {&spec.reference_spec, &spec.reference_file})
    if (!file->empty() && std::filesystem::path(*file).is_relative()) *file = (folder / *file).lexically_normal().string();
  try {
    validateConfig(spec);
  } catch (const InputError& error) {
    throw InputError(path + ": " + error.what());
  }
  // A motion key the swept motion does not read would change no run (a deck's roll under a
  // circle): refused, as on the command line (sim::requireMotionReads).
  const std::string unread = sim::motionKeyNotRead(spec.motion_type, reader.keysRead(), sweepKey(&SweepSpec::simulator) + ".");
  if (!unread.empty())
    throw InputError(reader.placeMessage(unread + ": not used by motion_type '" + spec.motion_type + "' (it reads " +
                                         sim::motionKeysRead(spec.motion_type) + ")"));
  return spec;
}

SweepPlan::SweepPlan(SweepSpec spec, std::string sweep_file) : spec_(std::move(spec)), sweep_file_(std::move(sweep_file)) {
  validateConfig(spec_);
  r_ = spec_.r_m.expand("r_m");
  v_ = spec_.v_mps.expand("v_mps");
  omega_ = spec_.omega_radps.expand("omega_radps");
  run_count_ = static_cast<std::int64_t>(r_.size() * v_.size() * omega_.size()) * spec_.seeds;

  JsonWriter json;
  json.beginObject().value("format", "coni-sweep-spec 1").value("name", std::string_view(spec_.name));
  json.value("scheme", std::string_view(spec_.scheme));
  if (spec_.scheme == "fixed-point") {
    json.beginArray("point_N_m").value("", spec_.point_N_m.x()).value("", spec_.point_N_m.y()).value("", spec_.point_N_m.z());
    json.endArray().null("reference");
  } else {
    json.null("point_N_m").beginObject("reference");
    trajectories::TrajectorySpec base;
    Reference from_file;
    if (!spec_.reference_spec.empty()) {
      base = trajectories::loadSpec(spec_.reference_spec, {});
      json.value("source", "spec");
      writeConfigJson(json, "spec", base);
    } else {
      const std::string text = readInputFile(spec_.reference_file, kMaxCsvBytes);  // once: hashed and parsed
      json.value("source", "file").value("file_fnv1a64", fnv1a64Hex(text));
      json.null("spec");
      from_file = parseReference(text, spec_.reference_file);
    }
    json.beginArray("authored_fnv1a64");
    for (const double r : r_) {
      Reference reference;
      if (!spec_.reference_spec.empty()) {
        trajectories::TrajectorySpec at_r = base;
        at_r.start.position.x() = -r;
        try {
          validateConfig(at_r);
          reference = trajectories::author(at_r, spec_.reference_spec + " with start.position x = -" + formatNumber(r)).reference;
        } catch (const InputError& error) {
          throw InputError(spec_.reference_spec + ": r_m " + formatNumber(r) + ": " + error.what());
        }
      } else {
        reference = from_file;
        const double shift = -r - reference.samples.front().p_N_m.x();
        for (ReferenceSample& sample : reference.samples) sample.p_N_m.x() += shift;
      }
      // The samples and header, not where the spec was read from: the same sweep run from
      // another folder (a Slurm node, a relative path) is the same sweep.
      Reference unplaced = reference;
      unplaced.spec.clear();
      json.value("", fnv1a64Hex(formatReference(unplaced)));
      references_.push_back(std::move(reference));
    }
    json.endArray().endObject();
  }
  for (const auto& [key, values] : {std::pair{"r_m", &r_}, {"v_mps", &v_}, {"omega_radps", &omega_}}) {
    json.beginArray(key);
    for (const double x : *values) json.value("", x);
    json.endArray();
  }
  json.value("seeds", spec_.seeds).value("first_seed", spec_.first_seed).value("duration_s", spec_.duration_s);
  json.value("profile", std::string_view(spec_.profile)).value("motion_type", std::string_view(spec_.motion_type));
  json.value("fail_above_m", spec_.fail_above_m);
  writeConfigJson(json, "simulator", spec_.simulator);
  writeConfigJson(json, "controller", spec_.controller);
  // The vehicle in full, not only its name or path: a vehicle file edited between two runs
  // of a sweep changes its hash, so that a resume refuses it.
  writeConfigJson(json, "vehicle", spec_.simulator.vehicle);
  json.endObject();
  spec_json_ = json.text();
  spec_hash_ = fnv1a64Hex(spec_json_);

  // As coni fly: a controller asking more thrust than the flown vehicle gives (there is no --force here).
  sim::requireThrustTheVehicleGives(spec_.simulator, spec_.controller);
  // A fault that opens after a run's end is refused now, before the results file exists.
  for (std::size_t i = 0; i < r_.size(); ++i) {
    try {
      spec_.simulator.faults.validateWithin(flightDuration(static_cast<int>(i)));
    } catch (const InputError& error) {
      throw InputError("r_m " + formatNumber(r_[i]) + ": " + sweepKey(&SweepSpec::simulator) + "." +
                       fieldPath(spec_.simulator, spec_.simulator.faults) + "." + error.what());
    }
  }
  // Every run's simulator config, checked before the first flight (the seed changes nothing here).
  for (std::size_t iv = 0; iv < v_.size(); ++iv)
    for (std::size_t iw = 0; iw < omega_.size(); ++iw) {
      RunPoint p;
      p.v_mps = v_[iv], p.omega_radps = omega_[iw], p.seed = spec_.first_seed;
      try {
        validateConfig(simulatorConfig(p));
      } catch (const InputError& error) {
        throw InputError("v_mps " + formatNumber(p.v_mps) + ", omega_radps " + formatNumber(p.omega_radps) + ": " + error.what());
      }
    }
}

RunPoint SweepPlan::point(std::int64_t run) const {
  if (run < 0 || run >= run_count_) throw std::out_of_range("SweepPlan::point: run " + std::to_string(run));
  RunPoint p;
  p.run = run;
  std::int64_t rest = run;
  const int seed_index = static_cast<int>(rest % spec_.seeds);
  rest /= spec_.seeds;
  p.omega_index = static_cast<int>(rest % static_cast<std::int64_t>(omega_.size()));
  rest /= static_cast<std::int64_t>(omega_.size());
  p.v_index = static_cast<int>(rest % static_cast<std::int64_t>(v_.size()));
  p.r_index = static_cast<int>(rest / static_cast<std::int64_t>(v_.size()));
  p.r_m = r_[static_cast<std::size_t>(p.r_index)];
  p.v_mps = v_[static_cast<std::size_t>(p.v_index)];
  p.omega_radps = omega_[static_cast<std::size_t>(p.omega_index)];
  p.seed = spec_.first_seed + static_cast<std::uint64_t>(seed_index);
  return p;
}

Eigen::Vector3d SweepPlan::flownPoint(int r_index) const {
  if (spec_.scheme == "fixed-point")
    return spec_.point_N_m - Eigen::Vector3d(r_.at(static_cast<std::size_t>(r_index)), 0.0, 0.0);
  return reference(r_index).samples.front().p_N_m;
}

sim::FlightRules SweepPlan::flightRules(int r_index) const {
  return spec_.scheme == "fixed-point" ? sim::fixedPointRules() : sim::fixedPlanRules(reference(r_index));
}

double SweepPlan::flightDuration(int r_index) const {
  return spec_.duration_s > 0.0 ? spec_.duration_s : flightRules(r_index).duration_s;
}

bool SweepPlan::endsOnPad(int r_index) const { return flightRules(r_index).stop_at_touchdown; }

sim::SimulatorConfig SweepPlan::simulatorConfig(const RunPoint& point) const {
  sim::SimulatorConfig config = spec_.simulator;
  config.seed = point.seed;
  config.motion.type = spec_.motion_type;
  config.motion.speed_mps = point.v_mps;
  config.motion.yaw_rate_radps = point.omega_radps;
  return config;
}

}  // namespace coni::study
