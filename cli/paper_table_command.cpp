#include <cstdio>

#include "coni/common/config_json.hpp"
#include "coni/common/json.hpp"
#include "coni/sim/closed_loop.hpp"
#include "coni/trajectories/spec.hpp"
#include "commands.hpp"
#include "shipped_files.hpp"

namespace coni::cli {
namespace {

// The paper's Table I: real-world mean tracking errors.
struct PaperRow {
  const char* scheme;
  double r, v, omega, paper_error_m;
};
constexpr PaperRow kTable[] = {
    {"fixed-point", 1.0, 1.0, 0.31, 0.13}, {"fixed-point", 1.0, 1.0, 0.71, 0.23}, {"fixed-point", 1.0, 0.3, 1.0, 0.13},
    {"fixed-point", 1.0, 0.7, 1.0, 0.14},  {"fixed-point", 0.3, 1.0, 1.0, 0.11},  {"fixed-point", 0.7, 1.0, 1.0, 0.16},
    {"fixed-plan", 4.0, 1.0, 0.31, 0.15},  {"fixed-plan", 4.0, 1.0, 0.71, 0.19},  {"fixed-plan", 4.0, 0.3, 1.0, 0.21},
    {"fixed-plan", 4.0, 0.7, 1.0, 0.24},   {"fixed-plan", 3.3, 1.0, 1.0, 0.18},   {"fixed-plan", 3.7, 1.0, 1.0, 0.23},
};


}  // namespace

int paperTableCommand(const std::vector<std::string>& argv, std::ostream& out) {
  std::vector<Option> options = {
      {"landing", "SPEC.yaml", "the fixed-plan spec, started at (-r, 0, 2) (default: the shipped trajectories/landing.yaml)"},
      {"controller-config", "CONTROLLER.yaml", "controller YAML"},
      {"point-duration", "S", "simulated time of a fixed-point row (default 20)"},
      {"json", "", "print one JSON object"},
  };
  for (Option& option : simulatorOptions()) options.push_back(option);
  Arguments arguments("coni paper-table [--json] [options]",
                      "Runs the twelve configurations of the paper's Table I in simulation: the target on a\n"
                      "circle of speed v and yaw rate omega; fixed point at (-r, 0, 2); fixed plan = the landing\n"
                      "spec started at (-r, 0, 2). Prints our mean error e beside the paper's real-world one.",
                      options);
  if (!arguments.parseOrHelp(argv, out)) return 0;
  std::vector<ConfigOverride> controller_overrides;
  sim::SimulatorConfig base = loadSimulatorConfig(arguments, &controller_overrides);
  base.motion.type = "circle";
  const mpc::ControllerConfig controller = loadControllerConfig(arguments, controller_overrides);
  const std::string landing = arguments.text("landing", shippedFile("landing.yaml"));
  const double point_duration = arguments.number("point-duration", 20.0);
  if (!(point_duration > 0.0)) throw InputError("option '--point-duration': must be > 0");

  struct Row {
    PaperRow paper;
    sim::FlightMetrics metrics;
  };
  std::vector<Row> rows;
  bool all_below = true;
  for (const PaperRow& paper : kTable) {
    sim::SimulatorConfig config = base;
    config.motion.speed_mps = paper.v;
    config.motion.yaw_rate_radps = paper.omega;
    sim::FlightOptions flight;
    sim::FlightResult result;
    flight.keep_log = false;
    if (std::string(paper.scheme) == "fixed-point") {
      flight.duration_s = point_duration;
      result = sim::fly(config, controller, mpc::FixedPointWindow({-paper.r, 0.0, 2.0}), flight);
    } else {
      const std::string start = "[" + formatNumber(-paper.r) + ",0,2]";
      trajectories::AuthorResult authored;
      try {
        authored = trajectories::author(trajectories::loadSpec(landing, {{"start.position", start}}), landing);
      } catch (const InputError& error) {
        throw InputError(landing + ": " + error.what());
      }
      flight.duration_s = authored.reference.duration_s + 5.0;
      flight.stop_at_touchdown = true;
      result = sim::fly(config, controller, mpc::FixedPlanWindow(authored.reference), flight);
    }
    all_below = all_below && result.metrics.mean_error_m < paper.paper_error_m;
    rows.push_back({paper, result.metrics});
  }

  if (arguments.has("json")) {
    JsonWriter json;
    json.beginObject().beginObject("inputs").value("landing", landing).value("point_duration_s", point_duration);
    json.value("profile", arguments.text("profile", "paper"));
    writeConfigJson(json, "simulator", base);
    writeConfigJson(json, "controller", controller);
    json.endObject().beginArray("rows");
    for (const Row& row : rows) {
      json.beginObject()
          .value("scheme", row.paper.scheme)
          .value("r_m", row.paper.r)
          .value("v_mps", row.paper.v)
          .value("omega_radps", row.paper.omega)
          .value("paper_error_m", row.paper.paper_error_m)
          .value("mean_error_m", row.metrics.mean_error_m)
          .value("mean_true_error_m", row.metrics.mean_true_error_m)
          .value("max_error_m", row.metrics.max_error_m)
          .value("fallbacks", row.metrics.fallbacks);
      if (row.metrics.ends_on_pad) json.value("touchdown_error_m", row.metrics.touchdown.position_error_m);
      else json.null("touchdown_error_m");
      json.endObject();
    }
    json.endArray().value("all_below_paper", all_below).endObject();
    out << json.text() << "\n";
  } else {
    out << "scheme        (r, v, omega)         paper e [m]  our e [m]  true [m]   max e [m]  touchdown [m]\n";
    char line[200];
    for (const Row& row : rows) {
      char touchdown[32] = "-";
      if (row.metrics.ends_on_pad) std::snprintf(touchdown, sizeof touchdown, "%.4f", row.metrics.touchdown.position_error_m);
      std::snprintf(line, sizeof line, "%-12s  (%.1f, %.1f, %.2f)   %11.2f  %9.4f  %8.4f  %10.4f  %s\n", row.paper.scheme,
                    row.paper.r, row.paper.v, row.paper.omega, row.paper.paper_error_m, row.metrics.mean_error_m,
                    row.metrics.mean_true_error_m, row.metrics.max_error_m, touchdown);
      out << line;
    }
    out << (all_below ? "every row below the paper's real-world error\n" : "SOME ROWS ABOVE the paper's real-world error\n");
  }
  return 0;
}

}  // namespace coni::cli
