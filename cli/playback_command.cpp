#include "coni/common/files.hpp"
#include "coni/common/json.hpp"
#include "coni/playback/page.hpp"
#include "commands.hpp"
#include "playback_page.hpp"

namespace coni::cli {

int playbackCommand(const std::vector<std::string>& argv, std::ostream& out) {
  CommandLine command("coni playback LOG.csv [LOG2.csv ...] [--ref REF.csv] [--scene SCENE.yaml] -o FLIGHT.html",
                      "Writes one self-contained HTML page (it opens from disk, needs no network) that plays the\n"
                      "flight back: 3D view in frame N or W, a timeline, and plots on one zoomable time axis,\n"
                      "chosen from what the log holds: the tracking errors, position, velocity and attitude in N\n"
                      "(truth, estimate, measurement, reference), the commands and actual rates against their\n"
                      "bounds, onboard time and solver iterations, latency, the target IMU, the estimator's bias,\n"
                      "wind and contact, ring clearance, the height at touchdown; fault windows shaded. A real\n"
                      "flight's log (coni onboard -o, no truth) is drawn from its estimate. Several logs of the\n"
                      "same reference are overlaid for comparison (docs/playback.md).");
  std::vector<std::string> logs;
  std::optional<std::string> ref_path, scene_path, page_path;
  bool json_output = false;
  command.positionals("LOG.csv", logs, "flight logs (coni fly -o, coni onboard -o), overlaid", "one or more flight logs LOG.csv");
  command.option("--ref", ref_path, "REF.csv", "draw this reference file's path (default: the logs' reference points)");
  command.option("--scene", scene_path, "SCENE.yaml", "draw the scene and mark each ring pass with its clearance");
  command.option("-o", page_path, "FLIGHT.html", "the page to write");
  command.flag("--json", json_output, "print one JSON object");
  if (!command.parse(argv, out)) return 0;
  if (!page_path) throw InputError("option '-o FLIGHT.html' is required: the page to write");
  const std::string& page_file = *page_path;
  requireOutputPath(page_file);  // before the logs are read
  for (const std::string& path : logs)  // the page written over a log it draws
    requireDistinctOutputs({{"-o", page_file}, {"log", path}});
  playback::PageInputs inputs;
  for (const std::string& path : logs) inputs.logs.push_back(playback::readFlightLog(path));
  // Each file read once (a pipe works), its own faults first, then refused when a log records
  // another one as flown.
  if (ref_path) {
    const std::string path = *ref_path, text = readInputFile(path, kMaxCsvBytes);
    inputs.reference = parseReference(text, path);
    inputs.reference_path = path;
    for (const playback::FlightLog& log : inputs.logs) playback::requireFlownFile(log, "reference", "--ref", path, fnv1a64Hex(text));
  }
  if (scene_path) {
    const std::string path = *scene_path, text = readInputFile(path, kMaxYamlBytes);
    inputs.scene = geometry::parseScene(text, path);
    inputs.scene_path = path;
    for (const playback::FlightLog& log : inputs.logs) playback::requireFlownFile(log, "scene", "--scene", path, fnv1a64Hex(text));
  }
  const std::string page = playback::renderPage(inputs);
  writeFileAtomically(page_file, page);
  if (json_output) {
    JsonWriter json;
    json.beginObject().value("page", page_file).value("bytes", static_cast<std::uint64_t>(page.size()));
    json.beginArray("logs");
    for (const auto& log : inputs.logs)
      json.beginObject().value("log", log.source).value("rows", static_cast<std::uint64_t>(log.rows())).endObject();
    out << json.endArray().endObject().text() << "\n";
  } else {
    out << "wrote " << page_file << " (" << page.size() << " bytes, " << inputs.logs.size() << " flight"
        << (inputs.logs.size() > 1 ? "s" : "") << ")\n";
  }
  return 0;
}

}  // namespace coni::cli
