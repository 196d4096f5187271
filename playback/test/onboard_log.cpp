// Writes a real flight's log for the playback tests: the shipped landing flown in the
// simulator over a circling target (v 1 m/s, omega 0.31 rad/s, seed 1, until touchdown) by the
// default controller preset, as `coni onboard` flies by default, written by the library's
// writer as `coni onboard -o` writes one (FlightLogContent::kOnboard: no truth group), with a
// run line of coni onboard's report's shape (docs/onboard-runtime.md "The report"): what the
// onboard computer knows, no truth metric. Its link is a stand-in (no link is flown here), its
// latencies the loop's own cost per period. Deterministic: the simulator draws from its seeded
// generator.
//   playback_onboard_log LANDING.csv OUT.csv
#include <algorithm>
#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include "coni/common/config_json.hpp"
#include "coni/common/json.hpp"
#include "coni/common/reference.hpp"
#include "coni/mpc/reference_window.hpp"
#include "coni/onboard/onboard_config.hpp"
#include "coni/sim/closed_loop.hpp"
#include "coni/sim/flight_log.hpp"
#include "coni/sim/run_report.hpp"

namespace {

// {count, median, p99, max} as coni onboard writes its distributions (nearest rank).
void writeDistribution(coni::JsonWriter& json, const char* key, std::vector<double> values) {
  std::sort(values.begin(), values.end());
  const auto rank = [&](double q) { return values[static_cast<std::size_t>(q * static_cast<double>(values.size() - 1))]; };
  json.beginObject(key).value("count", static_cast<std::uint64_t>(values.size()));
  json.value("median", rank(0.5)).value("p99", rank(0.99)).value("max", values.back()).endObject();
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: playback_onboard_log LANDING.csv OUT.csv\n";
    return 2;
  }
  try {
    const std::string reference_path = argv[1];
    coni::sim::SimulatorConfig config;
    config.motion.type = "circle";
    config.motion.speed_mps = 1.0;
    config.motion.yaw_rate_radps = 0.31;
    config.seed = 1;
    coni::sim::FlightOptions options;
    options.duration_s = 12.0;
    options.stop_at_touchdown = true;
    const coni::onboard::OnboardConfig controller = coni::onboard::controllerPreset("default");
    const coni::sim::FlightResult result =
        coni::sim::fly(config, controller, coni::mpc::FixedPlanWindow(coni::readReference(reference_path)), options);
    const coni::sim::FlightMetrics& m = result.metrics;
    constexpr double kPeriod_us = 1e4;  // 100 Hz: a period longer than this is an overrun
    std::vector<double> period_us, step_us;
    int overruns = 0;
    double error_sum = 0.0, error_max = 0.0;
    for (const coni::sim::FlightLogRow& row : result.log) {
      period_us.push_back(row.input_time_us + row.step_time_us);
      step_us.push_back(row.step_time_us);
      overruns += period_us.back() > kPeriod_us;
      error_sum += row.error_m;
      error_max = std::max(error_max, row.error_m);
    }
    const double end_s = result.log.back().t_s;

    coni::JsonWriter run;
    run.beginObject();
    run.beginObject("inputs").value("scheme", "fixed-plan").value("reference", reference_path).null("point_N_m");
    run.beginArray("links").value("", "udpin://0.0.0.0:14540").endArray();
    run.value("vehicle", "paper").value("hover_throttle", config.vehicle.hover_throttle);
    run.value("controller_preset", "default").value("arm", true).value("duration_s", options.duration_s);
    run.value("reference_lands", true);
    coni::writeConfigJson(run, "controller", controller);
    coni::sim::writeControllerModelJson(run, controller, config.vehicle);
    run.endObject();
    run.beginObject("outcome").value("status", "completed").value("succeeded", true).value("time_s", end_s);
    run.null("abort_reason").endObject();
    run.value("exit_code", 0).value("duration_s", end_s);
    run.beginArray("transitions").endArray();
    run.value("tracking_start_s", 0.0);
    run.beginObject("touchdown").value("reached", m.touchdown.reached);
    if (m.touchdown.reached) {
      run.value("on_pad", m.touchdown.on_pad).value("time_s", m.touchdown.time_s);
      run.value("position_error_m", m.touchdown.position_error_m).value("relative_speed_mps", m.touchdown.relative_speed_mps);
      run.value("height_m", result.log.back().estimate.p_N_m.z());  // the estimate's, as onboard judges it
    } else {
      run.null("on_pad").null("time_s").null("position_error_m").null("relative_speed_mps").null("height_m");
    }
    run.endObject();
    run.value("steps", static_cast<std::uint64_t>(result.log.size())).value("overruns", overruns);
    run.value("setpoints_sent", static_cast<std::uint64_t>(result.log.size()));
    writeDistribution(run, "latency_us", period_us);
    writeDistribution(run, "cpu_per_period_us", period_us);
    writeDistribution(run, "step_time_us", step_us);
    run.value("records_dropped", 0).value("tracking_steps", static_cast<std::uint64_t>(result.log.size()));
    run.value("mean_error_m", error_sum / static_cast<double>(result.log.size())).value("max_error_m", error_max);
    run.endObject();
    coni::sim::writeFlightLog(argv[2], result.log, run.text(), coni::sim::FlightLogContent::kOnboard);
  } catch (const std::exception& e) {
    std::cerr << e.what() << "\n";
    return 3;
  }
  return 0;
}
