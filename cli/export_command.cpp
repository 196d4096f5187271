#include "coni/common/files.hpp"
#include "coni/common/json.hpp"
#include "coni/export/foxglove.hpp"
#include "coni/sim/flight_log.hpp"
#include "commands.hpp"

namespace coni::cli {

int exportCommand(const std::vector<std::string>& argv, std::ostream& out) {
  CommandLine command("coni export LOG.csv [--ref REF.csv] [--scene SCENE.yaml] -o FLIGHT.mcap",
                      "Writes the flight as MCAP for Foxglove Studio: the frames W, N and B as transforms, the\n"
                      "scene, the quadrotor and the reference, flown and estimated paths for the 3D panel, and\n"
                      "the log's time series (errors, command, frame motion, solver, estimate, timings) for the\n"
                      "Plot panel. A real flight's log (no truth columns) exports what it has (docs/foxglove.md).");
  std::string log_path;
  std::optional<std::string> ref, scene, output_path;
  bool json_output = false;
  command.positional("LOG.csv", log_path, "the flight log", "flight log LOG.csv");
  command.option("--ref", ref, "REF.csv", "draw this reference file's path (default: the log's reference points)");
  command.option("--scene", scene, "SCENE.yaml", "draw this scene's vehicle, pad, rings and posts (default: a stand-in vehicle and pad)");
  command.option("-o", output_path, "FLIGHT.mcap", "the MCAP file to write");
  command.flag("--json", json_output, "print one JSON object");
  if (!command.parse(argv, out)) return 0;
  if (!output_path) throw InputError("option '-o FLIGHT.mcap' is required: the file to write");
  const std::string output = *output_path;
  requireOutputPath(output);  // before the log is read
  requireDistinctOutputs({{"-o", output}, {"log", log_path}});
  if (ref) requireDistinctOutputs({{"-o", output}, {"--ref", *ref}});
  if (scene) requireDistinctOutputs({{"-o", output}, {"--scene", *scene}});

  InputLines lines(log_path, kMaxCsvBytes);  // read once: a pipe works
  const exporter::FlightTable log = exporter::readFlightTable(lines, log_path);
  exporter::FlightExportInputs inputs;
  inputs.log = &log;
  // Each file read once, its own faults first, then refused when the log records another one
  // as flown. A reference of another length than the flight is fine: it is drawn as a path.
  if (ref) {
    const std::string path = *ref, text = readInputFile(path, kMaxCsvBytes);
    inputs.reference = parseReference(text, path);
    inputs.reference_source = path;
    sim::requireFlownFile(log.run_json, log.source, "reference", "--ref", path, fnv1a64Hex(text));
  }
  if (scene) {
    const std::string path = *scene, text = readInputFile(path, kMaxYamlBytes);
    inputs.scene = geometry::parseScene(text, path);
    inputs.scene_source = path;
    sim::requireFlownFile(log.run_json, log.source, "scene", "--scene", path, fnv1a64Hex(text));
  }
  exporter::FlightExport result;
  writeFileAtomically(output, [&](std::ostream& file) { result = exporter::exportFlight(inputs, file); });

  std::uint64_t messages = 0;
  for (const auto& channel : result.channels) messages += channel.messages;
  if (json_output) {
    JsonWriter json;
    json.beginObject().beginObject("inputs").value("log", log_path);
    if (ref) json.value("reference", *ref); else json.null("reference");
    if (scene) json.value("scene", *scene); else json.null("scene");
    json.endObject();
    json.value("mcap", output).value("bytes", result.bytes);
    json.value("rows", static_cast<std::uint64_t>(log.rows())).value("truth", log.has_truth).value("messages", messages);
    json.beginArray("channels");
    for (const auto& channel : result.channels)
      json.beginObject().value("topic", channel.topic).value("schema", channel.schema).value("messages", channel.messages).endObject();
    out << json.endArray().endObject().text() << "\n";
  } else {
    out << "wrote " << output << " (" << result.bytes << " bytes, " << result.channels.size() << " channels, " << messages
        << " messages from " << log.rows() << " rows" << (log.has_truth ? "" : "; a real flight's log: no truth, no frame W")
        << ")\n";
  }
  return 0;
}

}  // namespace coni::cli
