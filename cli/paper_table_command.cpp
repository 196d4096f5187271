#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "coni/common/config_json.hpp"
#include "coni/common/files.hpp"
#include "coni/common/json.hpp"
#include "coni/study/paper_table.hpp"
#include "commands.hpp"
#include "shipped_files.hpp"

namespace coni::cli {
namespace {

// --rows 1,7,12: Table I's rows, numbered from 1 (fixed point 1-6, fixed plan 7-12).
std::vector<std::size_t> parseRows(const std::string& text) {
  std::vector<std::size_t> rows;
  std::stringstream stream(text);
  std::string item;
  while (std::getline(stream, item, ',')) {
    char* end = nullptr;
    const long row = std::strtol(item.c_str(), &end, 10);
    if (item.empty() || *end != '\0' || row < 1 || row > static_cast<long>(study::paperTableRows().size()))
      throw InputError("option '--rows': expected row numbers 1 to 12 separated by commas, got '" + text + "'");
    if (std::find(rows.begin(), rows.end(), static_cast<std::size_t>(row - 1)) != rows.end())
      throw InputError("option '--rows': row " + item + " given twice in '" + text + "'");
    rows.push_back(static_cast<std::size_t>(row - 1));
  }
  if (rows.empty() || text.back() == ',') throw InputError("option '--rows': expected row numbers 1 to 12, got '" + text + "'");
  return rows;
}

void numberOrNull(JsonWriter& json, std::string_view key, double value) {
  if (std::isfinite(value)) json.value(key, value);
  else json.null(key);
}

std::string meanSd(const study::SeedStatistics& s) {
  char text[48];
  if (!std::isfinite(s.mean)) return "-";
  if (std::isfinite(s.sd)) std::snprintf(text, sizeof text, "%.4f +- %.4f", s.mean, s.sd);
  else std::snprintf(text, sizeof text, "%.4f", s.mean);
  return text;
}

}  // namespace

int paperTableCommand(const std::vector<std::string>& argv, std::ostream& out) {
  CommandLine command("coni paper-table [--profile NAME] [--seeds N] [--controller NAME] [--json] [options]",
                      "Flies the twelve configurations of the paper's Table I, the target on a circle of speed v and\n"
                      "yaw rate omega; fixed point at (-r, 0, z), fixed plan = the landing spec started at (-r, 0, 2);\n"
                      "each over --seeds seeds with the controller (--controller, --controller-config) and with the\n"
                      "baseline preset (the paper's formulation) beside it: mean and sd over seeds of e and e_true.\n"
                      "In the realistic profile z = 1 m and rows stand beside the paper's real-world errors; in the\n"
                      "paper profile (its simulation) z = 2 m, with no real-world value. Without --profile both, as\n"
                      "two tables (rows name their profile). Exit 1 when a\n"
                      "flight of the controller failed (diverged, crashed, no or a hard touchdown).");
  study::PaperTableOptions common;
  std::uint64_t seeds = 10;
  std::optional<std::string> rows, landing;
  std::optional<double> point_z;
  int jobs = 0;
  bool json_output = false;
  command.option("--seeds", seeds, "N", "flights per row and controller, seeds --seed, +1, ... (default 10): mean and sd over them")
      ->check(declaredRange(common, common.seeds, ""));
  command.option("--rows", rows, "LIST", "Table I's rows to fly, numbered 1 to 12 (1-6 fixed point, 7-12 fixed plan), e.g. 1,7 (default all)")
      ->check(CLI::Validator([](std::string& text) { return parseRows(text), std::string(); }, ""));
  command.option("--landing", landing, "SPEC.yaml", "the fixed-plan spec, started at (-r, 0, 2) (default: the shipped trajectories/landing.yaml)");
  command.option("--point-z", point_z, "M", "height of the fixed point (-r, 0, z) (default 1 m in the realistic profile, the paper's real flights; else 2 m)")
      ->check(declaredRange(common, common.point_z_m, "m"));
  command.option("--point-duration", common.point_duration_s, "S", "simulated time of a fixed-point row (default 20)")
      ->check(declaredRange(common, common.point_duration_s, "s"));
  command.option("--jobs", jobs, "N", "threads (default: every CPU)")->check(wholeInRange(1, kMaxJobs, " threads"));
  command.flag("--json", json_output, "print one JSON object");
  ControllerOptions controller;
  controller.declare(command);
  // Each row sets the motion, its speed and yaw rate: no --v or --omega.
  SimulatorOptions simulator;
  simulator.declare(command, false,
                    "simulator profile: realistic (against the paper's real flights), paper or ideal (its simulation); default both realistic and paper");
  if (!command.parse(argv, out)) return 0;
  // Without --profile: the real-world comparison (realistic, z = 1 m) and the paper's
  // simulation (paper, z = 2 m), as two tables.
  std::vector<std::string> profiles = {"realistic", "paper"};
  if (simulator.profile) profiles = {*simulator.profile};
  // Read once for every profile: a pipe gives it once (the second profile got an empty file).
  const std::string sim_config = simulator.sim_config && !simulator.sim_config->empty()
                                     ? readInputFile(*simulator.sim_config, kMaxYamlBytes)
                                     : std::string();
  const std::string preset = controller.preset.value_or(onboard::kDefaultControllerPreset);
  std::vector<ConfigOverride> simulator_set = setOverrides(simulator.set);
  const std::vector<ConfigOverride> controller_set = takeControllerOverrides(simulator_set);
  loadSimulatorConfig(simulator, simulator_set, profiles.front(), &sim_config);  // its errors before the controller's
  common.controller = loadControllerConfig(controller, controller_set);
  requireMotionOptionsRead(simulator, simulator_set, "circle");  // every row flies a circle
  const sim::SimulatorConfig shape;  // the keys each row sets, as the simulator declares them
  const std::string row_keys[] = {fieldPath(shape, shape.motion), fieldPath(shape, shape.motion.type),
                                  fieldPath(shape, shape.motion.speed_mps), fieldPath(shape, shape.motion.yaw_rate_radps)};
  for (const std::string& text : simulator.set) {
    const ConfigOverride o = parseConfigOverride(text);
    if (std::find(std::begin(row_keys), std::end(row_keys), o.path) != std::end(row_keys))
      throw InputError("--set " + o.path + ": each row sets the target's motion, speed and yaw rate: not a key of paper-table");
  }
  common.baseline = onboard::controllerPreset("baseline");
  common.seeds = static_cast<int>(seeds);
  if (rows) common.rows = parseRows(*rows);
  common.landing_spec = landing.value_or(shippedFile("landing.yaml"));
  if (point_z) common.point_z_m = *point_z;
  common.jobs = jobs;
  if (isatty(STDERR_FILENO) == 1)
    common.progress = [](int done, int total) {
      std::fprintf(stderr, "\rconi paper-table: %d/%d flights   %s", done, total, done == total ? "\n" : "");
      std::fflush(stderr);
    };

  struct Table {
    study::PaperTableOptions options;
    study::PaperTable table;
  };
  std::vector<Table> tables;
  for (const std::string& profile : profiles) {  // every input is checked before the first flight
    Table t{common, {}};
    t.options.profile = profile;
    t.options.simulator = loadSimulatorConfig(simulator, simulator_set, profile, &sim_config);
    if (!point_z) t.options.point_z_m = study::paperTablePointZ(profile);
    validateConfig(t.options);
    tables.push_back(std::move(t));
  }
  bool any_real_world = false, all_below = true, all_halved = true, any_failed = false;
  for (Table& t : tables) {
    t.table = study::runPaperTable(t.options);
    for (const study::PaperTableRow& row : t.table.rows) {
      if (std::isfinite(row.paper_error_m)) {
        any_real_world = true;
        all_below = all_below && row.controller.error_m.mean < row.paper_error_m;
      }
      all_halved = all_halved && row.controller.true_error_m.mean <= 0.5 * row.baseline.true_error_m.mean;
      any_failed = any_failed || row.controller.failed > 0;
    }
  }

  if (json_output) {
    JsonWriter json;
    json.beginObject().beginObject("inputs");
    json.beginArray("profiles");
    for (const Table& t : tables) json.value("", std::string_view(t.options.profile));
    json.endArray();
    json.value("controller_preset", std::string_view(preset));
    json.value("seeds", common.seeds).value("first_seed", tables.front().options.simulator.seed);
    json.beginArray("rows");
    for (std::size_t i = 0; i < study::paperTableRows().size(); ++i)
      if (common.rows.empty() || std::find(common.rows.begin(), common.rows.end(), i) != common.rows.end())
        json.value("", static_cast<int>(i) + 1);
    json.endArray();
    if (point_z) json.value("point_z_m", common.point_z_m);
    else json.null("point_z_m");  // per profile: each row's z_m
    json.value("plan_start_z_m", common.plan_start_z_m)
        .value("point_duration_s", common.point_duration_s)
        .value("landing", std::string_view(common.landing_spec))
        .value("jobs", tables.front().table.jobs);
    json.beginObject("simulator");  // each profile's simulator config, in full
    for (const Table& t : tables) writeConfigJson(json, t.options.profile, t.options.simulator);
    json.endObject();
    writeConfigJson(json, "controller", common.controller);
    writeConfigJson(json, "baseline_controller", common.baseline);
    json.endObject().beginArray("rows");
    for (const Table& t : tables)
      for (const study::PaperTableRow& row : t.table.rows) {
        json.beginObject()
            .value("scheme", row.spec.scheme)
            .value("r_m", row.spec.r_m)
            .value("v_mps", row.spec.v_mps)
            .value("omega_radps", row.spec.omega_radps)
            .value("z_m", row.z_m)
            .value("profile", std::string_view(t.options.profile))
            .value("seeds", row.controller.flights);
        numberOrNull(json, "paper_error_m", row.paper_error_m);
        const auto put = [&](const std::string& prefix, const study::ControllerResult& r) {
          numberOrNull(json, prefix + "mean_error_m", r.error_m.mean);
          numberOrNull(json, prefix + "mean_error_sd_m", r.error_m.sd);
          numberOrNull(json, prefix + "mean_true_error_m", r.true_error_m.mean);
          numberOrNull(json, prefix + "mean_true_error_sd_m", r.true_error_m.sd);
          numberOrNull(json, prefix + "touchdown_error_m", r.touchdown_error_m.mean);
          json.value(prefix + "failed", r.failed);
        };
        put("", row.controller);
        put("baseline_", row.baseline);
        json.endObject();
      }
    json.endArray();
    if (any_real_world) json.value("all_below_paper", all_below);
    else json.null("all_below_paper");
    json.value("true_error_at_most_half_baseline", all_halved).value("any_failed", any_failed).endObject();
    out << json.text() << "\n";
  } else {
    char line[320];
    for (const Table& t : tables) {
      const bool real_world = t.options.profile == "realistic";
      std::snprintf(line, sizeof line,
                    "%sTable I, profile %s (%s), %d seed%s (mean +- sd over seeds), fixed point at z = %.2f m; controller '%s' beside the baseline\n",
                    &t == &tables.front() ? "" : "\n", t.options.profile.c_str(),
                    real_world ? "against the paper's real-world errors" : "no real-world value beside it", common.seeds,
                    common.seeds == 1 ? "" : "s", t.options.point_z_m, preset.c_str());
      out << line;
      out << "scheme        (r, v, omega)       paper e  controller e [m]   e_true [m]         baseline e [m]     e_true [m]\n";
      bool below = true, halved = true;
      for (const study::PaperTableRow& row : t.table.rows) {
        below = below && row.controller.error_m.mean < row.paper_error_m;
        halved = halved && row.controller.true_error_m.mean <= 0.5 * row.baseline.true_error_m.mean;
        char paper[16] = "-";
        if (std::isfinite(row.paper_error_m)) std::snprintf(paper, sizeof paper, "%.2f", row.paper_error_m);
        const std::string failed =
            row.controller.failed + row.baseline.failed > 0
                ? " failed: " + std::to_string(row.controller.failed) + " / baseline " + std::to_string(row.baseline.failed)
                : "";
        std::snprintf(line, sizeof line, "%-12s  (%.1f, %.1f, %.2f)  %7s  %-17s  %-17s  %-17s  %-17s%s\n", row.spec.scheme,
                      row.spec.r_m, row.spec.v_mps, row.spec.omega_radps, paper, meanSd(row.controller.error_m).c_str(),
                      meanSd(row.controller.true_error_m).c_str(), meanSd(row.baseline.error_m).c_str(),
                      meanSd(row.baseline.true_error_m).c_str(), failed.c_str());
        out << line;
      }
      if (real_world)
        out << (below ? "every row's mean e below the paper's real-world error\n" : "SOME ROWS ABOVE the paper's real-world error\n");
      out << (halved ? "every row's e_true at most half the baseline's\n" : "some rows' e_true above half the baseline's\n");
    }
    if (any_failed) out << "FAILED: some flights of the controller failed\n";
  }
  return any_failed ? 1 : 0;
}

}  // namespace coni::cli
