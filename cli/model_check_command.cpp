#include <cstdio>

#include "coni/common/json.hpp"
#include "coni/sim/model_check.hpp"
#include "commands.hpp"

namespace coni::cli {

int modelCheckCommand(const std::vector<std::string>& argv, std::ostream& out) {
  CommandLine command("coni model-check [--motion NAME|all] [--seconds S] [options]",
                      "Checks the relative model (paper eqs. v_dot_imu, rotdot) against the world-frame\n"
                      "simulation: the simulator flies smooth varying commands in ideal mode, the model is\n"
                      "integrated alongside from the same relative state with the exact target IMU.\n"
                      "Exit 0 when every error is within the tolerance, 1 otherwise.");
  std::string motion = "all";
  double seconds = 10.0, tolerance = 1e-6;
  bool json_output = false;
  command.option("--motion", motion, "NAME", "still, circle, s-curve, random, deck, or all (default all)");
  command.option("--seconds", seconds, "S", "simulated time per motion (default 10)")->check(inRange(0.0, 3600.0, "", Interval::kOpenLow));
  command.option("--tolerance", tolerance, "X", "largest error that passes, in m, m/s and rad (default 1e-6)")
      ->check(mustBe("> 0", [](double x) { return x > 0.0; }));
  command.flag("--json", json_output, "print one JSON object");
  SimulatorOptions simulator;
  simulator.declare(command);
  if (!command.parse(argv, out)) return 0;

  std::vector<std::string> motions;
  if (motion == "all") {
    motions = sim::motionTypes();
  } else {
    bool known = false;
    for (const auto& name : sim::motionTypes()) known = known || name == motion;
    if (!known) throw InputError("option '--motion': unknown motion '" + motion + "' (known: still, circle, s-curve, random, deck, all)");
    motions = {motion};
  }
  const std::vector<ConfigOverride> set = setOverrides(simulator.set);
  sim::SimulatorConfig config = loadSimulatorConfig(simulator, set);
  // One motion: its options must be ones it reads. All: each motion reads those it does.
  if (motions.size() == 1) requireMotionOptionsRead(simulator, set, motions.front());

  std::vector<sim::ModelCheckResult> results;
  bool passed = true;
  for (const std::string& name : motions) {
    config.motion.type = name;
    validateConfig(config);
    results.push_back(sim::runModelCheck(config, seconds));
    const auto& r = results.back();
    // Written as !(x <= tol) so that a NaN fails.
    if (!(r.max_position_error_m <= tolerance) || !(r.max_velocity_error_mps <= tolerance) ||
        !(r.max_attitude_error_rad <= tolerance))
      passed = false;
  }

  if (json_output) {
    JsonWriter json;
    json.beginObject();
    const bool single = results.size() == 1;
    auto write = [&](const sim::ModelCheckResult& r) {
      json.value("motion", r.motion).value("seconds", r.seconds).value("step_s", r.step_s)
          .value("steps", static_cast<std::int64_t>(r.steps))
          .value("max_position_error_m", r.max_position_error_m)
          .value("max_velocity_error_mps", r.max_velocity_error_mps)
          .value("max_attitude_error_rad", r.max_attitude_error_rad);
    };
    if (single) {
      write(results[0]);
    } else {
      json.beginArray("results");
      for (const auto& r : results) {
        json.beginObject();
        write(r);
        json.endObject();
      }
      json.endArray();
    }
    json.value("tolerance", tolerance).value("passed", passed).endObject();
    out << json.text() << "\n";
  } else {
    char line[200];
    std::snprintf(line, sizeof line, "%-8s  %9s  %22s  %24s  %24s\n", "motion", "seconds", "max_position_error_m",
                  "max_velocity_error_mps", "max_attitude_error_rad");
    out << line;
    for (const auto& r : results) {
      std::snprintf(line, sizeof line, "%-8s  %9.3f  %22.3e  %24.3e  %24.3e\n", r.motion.c_str(), r.seconds,
                    r.max_position_error_m, r.max_velocity_error_mps, r.max_attitude_error_rad);
      out << line;
    }
    out << (passed ? "passed" : "FAILED") << ": tolerance " << formatNumber(tolerance) << " (step "
        << formatNumber(config.step_s) << " s)\n";
  }
  return passed ? 0 : 1;
}

}  // namespace coni::cli
