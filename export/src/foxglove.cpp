#include "coni/export/foxglove.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include <Eigen/Geometry>

#include "coni/common/error.hpp"
#include "coni/common/json.hpp"
#include "coni/common/json_read.hpp"
#include "coni/common/rotation.hpp"
#include "coni/export/mcap_writer.hpp"
#include "coni/mpc/controller.hpp"
#include "coni/sim/flight_log.hpp"

namespace coni::exporter {

bool FlightTable::has(std::string_view name) const {
  return std::find(columns.begin(), columns.end(), name) != columns.end();
}

const std::vector<double>& FlightTable::column(std::string_view name) const {
  const auto it = std::find(columns.begin(), columns.end(), name);
  if (it == columns.end()) throw std::out_of_range("flight log has no column '" + std::string(name) + "'");
  return values[static_cast<std::size_t>(it - columns.begin())];
}

namespace {

// Up to about 31 years in ns: far inside uint64 (MCAP's timestamps), and every flight.
constexpr double kMaxTime_s = 1e9;

}  // namespace

FlightTable readFlightTable(InputLines& in, const std::string& source) {
  // Every column of version 2 (a truth column only of a log with truth); a real flight's log
  // exports what it has.
  sim::FlightLogRules rules;
  rules.required = sim::flightLogColumns(sim::FlightLogContent::kWithTruth);
  rules.version_1 = false;
  rules.truth_required = false;
  // NaN estimates only under the estimate_nan fault the log records (sim::FlightLogRules): no
  // B_est transform there, null in the series. e and e_x0 also on coni onboard's rows without a step.
  rules.estimates_nan_need_fault = true;
  rules.errors_may_be_nan = true;
  sim::FlightLogReader reader(in, source, rules);
  FlightTable table;
  table.source = source;
  table.has_truth = reader.hasTruth();
  if (reader.runLine() > 0) {
    const std::string error = jsonObjectError(reader.runJson());
    if (!error.empty()) throw InputError(source + ":" + std::to_string(reader.runLine()) + ": run: not one JSON object: " + error);
    table.run_json = reader.runJson();
  }
  table.columns = reader.columns();
  table.values.assign(table.columns.size(), {});
  const std::size_t t = reader.column("t");
  std::vector<double> row;
  while (reader.next(row)) {
    if (!(row[t] >= 0.0 && row[t] <= kMaxTime_s))
      throw InputError(reader.where() + "t: " + formatNumber(row[t]) + " is outside [0, 1e9] s (MCAP's log times are ns from 0)");
    for (std::size_t i = 0; i < row.size(); ++i) table.values[i].push_back(row[i]);
  }
  if (table.rows() == 0) throw InputError(source + ": no rows");
  return table;
}

namespace {

// --- Foxglove's JSON schemas (docs.foxglove.dev, "Message schemas"): the fields coni writes,
// with the names and types of the published schemas.

std::string numberProperties(std::string_view names) {
  std::string out;
  for (const char name : names) out.append(out.empty() ? "" : ",").append("\"").append(1, name).append("\":{\"type\":\"number\"}");
  return out;
}
const std::string kTimeSchema =
    R"({"type":"object","title":"time","properties":{"sec":{"type":"integer","minimum":0},"nsec":{"type":"integer","minimum":0,"maximum":999999999}}})";
const std::string kDurationSchema =
    R"({"type":"object","title":"duration","properties":{"sec":{"type":"integer"},"nsec":{"type":"integer","minimum":0,"maximum":999999999}}})";
const std::string kVector3Schema = R"({"title":"foxglove.Vector3","type":"object","properties":{)" + numberProperties("xyz") + "}}";
const std::string kPoint3Schema = R"({"title":"foxglove.Point3","type":"object","properties":{)" + numberProperties("xyz") + "}}";
const std::string kQuaternionSchema = R"({"title":"foxglove.Quaternion","type":"object","properties":{)" + numberProperties("xyzw") + "}}";
const std::string kColorSchema = R"({"title":"foxglove.Color","type":"object","properties":{)" + numberProperties("rgba") + "}}";
const std::string kPoseSchema = R"({"title":"foxglove.Pose","type":"object","properties":{"position":)" + kVector3Schema +
                                R"(,"orientation":)" + kQuaternionSchema + "}}";

std::string frameTransformSchema() {
  return R"({"title":"foxglove.FrameTransform","description":"A transform between two reference frames in 3D space","type":"object","properties":{"timestamp":)" +
         kTimeSchema + R"(,"parent_frame_id":{"type":"string"},"child_frame_id":{"type":"string"},"translation":)" + kVector3Schema +
         R"(,"rotation":)" + kQuaternionSchema + "}}";
}

std::string sceneUpdateSchema() {
  const std::string cube = R"({"title":"foxglove.CubePrimitive","type":"object","properties":{"pose":)" + kPoseSchema +
                           R"(,"size":)" + kVector3Schema + R"(,"color":)" + kColorSchema + "}}";
  const std::string line =
      R"({"title":"foxglove.LinePrimitive","type":"object","properties":{"type":{"title":"foxglove.LineType","oneOf":[{"title":"LINE_STRIP","const":0},{"title":"LINE_LOOP","const":1},{"title":"LINE_LIST","const":2}]},"pose":)" +
      kPoseSchema + R"(,"thickness":{"type":"number"},"scale_invariant":{"type":"boolean"},"points":{"type":"array","items":)" +
      kPoint3Schema + R"(},"color":)" + kColorSchema + R"(,"colors":{"type":"array","items":)" + kColorSchema +
      R"(},"indices":{"type":"array","items":{"type":"integer","minimum":0}}}})";
  // coni writes no arrows, spheres, cylinders, triangles, texts or models: empty arrays, their
  // items objects of no fields (a reader of the schema needs an object's properties).
  std::string unused;
  for (const char* name : {"arrows", "spheres", "cylinders", "triangles", "texts", "models"})
    unused += std::string(",\"") + name + "\":{\"type\":\"array\",\"items\":{\"type\":\"object\",\"properties\":{}}}";
  const std::string entity =
      R"({"title":"foxglove.SceneEntity","type":"object","properties":{"timestamp":)" + kTimeSchema +
      R"(,"frame_id":{"type":"string"},"id":{"type":"string"},"lifetime":)" + kDurationSchema +
      R"(,"frame_locked":{"type":"boolean"},"metadata":{"type":"array","items":{"title":"foxglove.KeyValuePair","type":"object","properties":{"key":{"type":"string"},"value":{"type":"string"}}}},"cubes":{"type":"array","items":)" +
      cube + R"(},"lines":{"type":"array","items":)" + line + "}" + unused + "}}";
  const std::string deletion =
      R"({"title":"foxglove.SceneEntityDeletion","type":"object","properties":{"timestamp":)" + kTimeSchema +
      R"(,"type":{"title":"foxglove.SceneEntityDeletionType","oneOf":[{"title":"MATCHING_ID","const":0},{"title":"ALL","const":1}]},"id":{"type":"string"}}})";
  return R"({"title":"foxglove.SceneUpdate","description":"An update to the entities displayed in a 3D scene","type":"object","properties":{"deletions":{"type":"array","items":)" +
         deletion + R"(},"entities":{"type":"array","items":)" + entity + "}}}";
}

// --- The time series: plain objects, a field per column, nested one level for vectors.

enum class FieldKind { kNumber, kMaybeNull, kInteger, kBool, kStatusName };

struct Field {
  std::string path;  // "key" or "group.key"
  std::string column;
  FieldKind kind;
};

struct SeriesChannel {
  const char* topic;
  const char* schema;
  const char* description;
  std::vector<Field> fields;
};

// The columns prefix + axis + suffix (a unit after the axis: est_n_bias_x_mps2).
std::vector<Field> vec3(const std::string& group, const std::string& prefix, FieldKind kind = FieldKind::kNumber,
                        const std::string& suffix = "") {
  std::vector<Field> out;
  for (const char axis : {'x', 'y', 'z'}) out.push_back({group + "." + axis, prefix + axis + suffix, kind});
  return out;
}

std::vector<Field> quat(const std::string& group, const std::string& prefix, FieldKind kind = FieldKind::kNumber) {
  std::vector<Field> out;
  for (const char axis : {'w', 'x', 'y', 'z'}) out.push_back({group + "." + axis, prefix + axis, kind});
  return out;
}

std::vector<Field> join(std::initializer_list<std::vector<Field>> parts) {
  std::vector<Field> out;
  for (const auto& part : parts) out.insert(out.end(), part.begin(), part.end());
  return out;
}

const std::vector<SeriesChannel>& seriesChannels() {
  using K = FieldKind;
  static const std::vector<SeriesChannel> channels = {
      {"/errors", "coni.Errors", "The tracking errors (docs/flight-log.md): e, e_true, e_x0",
       {{"e_m", "e", K::kMaybeNull}, {"e_true_m", "e_true", K::kNumber}, {"e_x0_m", "e_x0", K::kMaybeNull}}},
      {"/command", "coni.Command", "The command sent to the rate loop, and its delay",
       join({{{"thrust_mps2", "cmd_thrust_mps2", K::kNumber}}, vec3("rate_B_radps", "cmd_w"), {{"delay_s", "cmd_delay_s", K::kNumber}}})},
      {"/frame_motion", "coni.FrameMotion", "The target IMU as fed to the controller (filtered), in N",
       join({vec3("f_N_mps2", "imu_n_f"), vec3("omega_N_radps", "imu_n_w"), vec3("beta_N_radps2", "imu_n_beta")})},
      {"/solver", "coni.Solver", "The MPC's solve at each step",
       {{"status", "solver_status", K::kInteger},
        {"status_name", "solver_status", K::kStatusName},
        {"fallback", "solver_fallback", K::kBool},
        {"time_us", "solver_time_us", K::kNumber},
        {"sqp_iterations", "sqp_iterations", K::kInteger},
        {"qp_iterations", "qp_iterations", K::kInteger},
        {"gap", "solver_gap", K::kNumber}}},
      {"/estimate", "coni.Estimate", "The relative state the MPC ran on (x0), its stamp, and the newest measurement",
       join({vec3("p_N_m", "rel_est_p", K::kMaybeNull), vec3("v_N_mps", "rel_est_v", K::kMaybeNull),
             quat("q_NB", "rel_est_q", K::kMaybeNull), {{"stamp_s", "est_stamp", K::kNumber}},
             vec3("meas_p_N_m", "meas_p", K::kMaybeNull)})},
      {"/estimator_bias", "coni.EstimatorBias",
       "The estimator's specific-force bias removed from f (b + b_W) and its part fixed in W (b_W), in N; null where the MPC flew without the estimator or without the world-bias state",
       join({vec3("bias_N_mps2", "est_n_bias_", K::kMaybeNull, "_mps2"), vec3("world_bias_N_mps2", "est_n_world_bias_", K::kMaybeNull, "_mps2")})},
      {"/reference", "coni.Reference", "The reference window's first point, in N",
       join({vec3("p_N_m", "ref_p"), vec3("v_N_mps", "ref_v"), quat("q_NB", "ref_q")})},
      {"/timing", "coni.Timing", "The onboard cost of each period (CPU wall time)",
       {{"input_time_us", "input_time_us", K::kNumber}, {"step_time_us", "step_time_us", K::kNumber}}},
      {"/truth/relative", "coni.RelativeTruth", "The simulator's true relative state, in N",
       join({vec3("p_N_m", "rel_true_p"), vec3("v_N_mps", "rel_true_v"), quat("q_NB", "rel_true_q")})},
      {"/truth/target", "coni.TargetTruth", "The target's world truth, in W",
       join({vec3("p_W_m", "target_w_p"), quat("q_WN", "target_w_q"), vec3("v_W_mps", "target_w_v")})},
      {"/truth/quadrotor", "coni.QuadrotorTruth", "The quadrotor's world truth, its actual body rates and thrust",
       join({vec3("p_W_m", "quad_w_p"), quat("q_WB", "quad_w_q"), vec3("v_W_mps", "quad_w_v"), vec3("rate_B_radps", "quad_b_w"),
             {{"thrust_mps2", "quad_thrust_mps2", K::kNumber}}})},
      {"/truth/world", "coni.WorldTruth", "The world the simulator flew in: faults injected, deck contact, wind",
       join({{{"faults", "faults", K::kInteger}, {"contact_force_N", "contact_force_n", K::kNumber}}, vec3("wind_W_mps", "wind_w_v")})},
  };
  return channels;
}

std::string_view groupOf(std::string_view path) {
  const std::size_t dot = path.find('.');
  return dot == std::string_view::npos ? std::string_view() : path.substr(0, dot);
}
std::string_view keyOf(std::string_view path) {
  const std::size_t dot = path.find('.');
  return dot == std::string_view::npos ? path : path.substr(dot + 1);
}

std::string fieldSchema(const Field& field) {
  std::string type;
  switch (field.kind) {
    case FieldKind::kNumber: type = "\"number\""; break;
    case FieldKind::kMaybeNull: type = "\"number\""; break;  // null in a message where the log has NaN
    case FieldKind::kInteger: type = "\"integer\""; break;
    case FieldKind::kBool: type = "\"boolean\""; break;
    case FieldKind::kStatusName: type = "\"string\""; break;
  }
  // One type each: Foxglove reads a field's "type" as one name (a list such as ["number", "null"]
  // it refuses), so a NaN's null is said in the description.
  const std::string nan_note = field.kind == FieldKind::kMaybeNull ? " (null where the log has NaN)" : "";
  return "{\"type\":" + type + ",\"description\":" + jsonQuote("column " + field.column + nan_note) + "}";
}

std::string seriesSchema(const SeriesChannel& channel, const std::vector<Field>& fields) {
  std::string properties;
  for (std::size_t i = 0; i < fields.size();) {
    const std::string_view group = groupOf(fields[i].path);
    if (!properties.empty()) properties += ",";
    if (group.empty()) {
      properties += jsonQuote(fields[i].path) + ":" + fieldSchema(fields[i]);
      ++i;
      continue;
    }
    std::string inner;
    for (; i < fields.size() && groupOf(fields[i].path) == group; ++i)
      inner += (inner.empty() ? "" : ",") + jsonQuote(keyOf(fields[i].path)) + ":" + fieldSchema(fields[i]);
    properties += jsonQuote(group) + ":{\"type\":\"object\",\"properties\":{" + inner + "}}";
  }
  return "{\"title\":" + jsonQuote(channel.schema) + ",\"description\":" + jsonQuote(channel.description) +
         ",\"type\":\"object\",\"properties\":{" + properties + "}}";
}

struct BoundField {
  Field field;
  const std::vector<double>* values;
};

std::string seriesMessage(const std::vector<BoundField>& fields, std::size_t row) {
  JsonWriter json;
  json.beginObject();
  std::string_view open;
  for (const BoundField& bound : fields) {
    const std::string_view group = groupOf(bound.field.path);
    if (group != open) {
      if (!open.empty()) json.endObject();
      if (!group.empty()) json.beginObject(group);
      open = group;
    }
    const double value = (*bound.values)[row];
    const std::string_view key = keyOf(bound.field.path);
    switch (bound.field.kind) {
      case FieldKind::kNumber:
      case FieldKind::kMaybeNull: json.value(key, value); break;  // NaN (an estimate under a fault) as null
      case FieldKind::kInteger: json.value(key, static_cast<std::int64_t>(std::llround(value))); break;
      case FieldKind::kBool: json.value(key, value != 0.0); break;
      case FieldKind::kStatusName:
        json.value(key, mpc::solveStatusName(static_cast<mpc::SolveStatus>(std::llround(value))));
        break;
    }
  }
  if (!open.empty()) json.endObject();
  return json.endObject().text();
}

// --- Messages of Foxglove's schemas.

std::uint64_t nanoseconds(double t_s) { return static_cast<std::uint64_t>(std::llround(t_s * 1e9)); }

void putTime(JsonWriter& json, std::string_view key, std::uint64_t ns) {
  json.beginObject(key)
      .value("sec", static_cast<std::uint64_t>(ns / 1000000000u))
      .value("nsec", static_cast<std::uint64_t>(ns % 1000000000u))
      .endObject();
}
void putVector(JsonWriter& json, std::string_view key, const Eigen::Vector3d& v) {
  json.beginObject(key).value("x", v.x()).value("y", v.y()).value("z", v.z()).endObject();
}
void putQuaternion(JsonWriter& json, std::string_view key, const Eigen::Quaterniond& q) {
  json.beginObject(key).value("x", q.x()).value("y", q.y()).value("z", q.z()).value("w", q.w()).endObject();
}
void putPose(JsonWriter& json, const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  json.beginObject("pose");
  putVector(json, "position", p);
  putQuaternion(json, "orientation", q);
  json.endObject();
}

struct Colour {
  double r, g, b, a;
};
void putColour(JsonWriter& json, std::string_view key, const Colour& c) {
  json.beginObject(key).value("r", c.r).value("g", c.g).value("b", c.b).value("a", c.a).endObject();
}

std::string frameTransform(std::uint64_t ns, const char* parent, const char* child, const Eigen::Vector3d& p,
                           const Eigen::Quaterniond& q) {
  JsonWriter json;
  json.beginObject();
  putTime(json, "timestamp", ns);
  json.value("parent_frame_id", parent).value("child_frame_id", child);
  putVector(json, "translation", p);
  putQuaternion(json, "rotation", q);
  return json.endObject().text();
}

struct Cube {
  Eigen::Vector3d centre, size;
  Eigen::Quaterniond q;
  Colour colour;
};
struct Line {
  int type;  // 0 strip, 1 loop, 2 list
  double thickness;
  bool scale_invariant;
  std::vector<Eigen::Vector3d> points;
  Colour colour;
};
struct Entity {
  std::string frame, id;
  std::vector<std::pair<std::string, std::string>> metadata;
  std::vector<Cube> cubes;
  std::vector<Line> lines;
};

std::string sceneUpdate(std::uint64_t ns, const std::vector<Entity>& entities) {
  JsonWriter json;
  json.beginObject().beginArray("deletions").endArray().beginArray("entities");
  for (const Entity& entity : entities) {
    json.beginObject();
    putTime(json, "timestamp", ns);
    json.value("frame_id", entity.frame).value("id", entity.id);
    json.beginObject("lifetime").value("sec", 0).value("nsec", 0).endObject();  // zero: until replaced
    json.value("frame_locked", true);  // it moves with its frame (N drives through W, B flies)
    json.beginArray("metadata");
    for (const auto& [key, value] : entity.metadata) json.beginObject().value("key", key).value("value", value).endObject();
    json.endArray().beginArray("cubes");
    for (const Cube& cube : entity.cubes) {
      json.beginObject();
      putPose(json, cube.centre, cube.q);
      putVector(json, "size", cube.size);
      putColour(json, "color", cube.colour);
      json.endObject();
    }
    json.endArray().beginArray("lines");
    for (const Line& line : entity.lines) {
      json.beginObject().value("type", line.type);
      putPose(json, Eigen::Vector3d::Zero(), Eigen::Quaterniond::Identity());
      json.value("thickness", line.thickness).value("scale_invariant", line.scale_invariant).beginArray("points");
      for (const Eigen::Vector3d& p : line.points) json.beginObject().value("x", p.x()).value("y", p.y()).value("z", p.z()).endObject();
      json.endArray();
      putColour(json, "color", line.colour);
      json.beginArray("colors").endArray().beginArray("indices").endArray().endObject();
    }
    json.endArray();
    for (const char* name : {"arrows", "spheres", "cylinders", "triangles", "texts", "models"}) json.beginArray(name).endArray();
    json.endObject();
  }
  return json.endArray().endObject().text();
}

constexpr Colour kVehicleColour{0.36, 0.40, 0.45, 1.0};
constexpr Colour kPadColour{0.18, 0.62, 0.56, 1.0};
constexpr Colour kPostColour{0.54, 0.56, 0.60, 1.0};
constexpr Colour kRingColour{0.89, 0.61, 0.11, 1.0};
constexpr Colour kQuadColour{0.12, 0.47, 0.71, 0.6};
constexpr Colour kEstimateColour{0.12, 0.47, 0.71, 0.2};
constexpr Colour kReferenceColour{0.07, 0.07, 0.07, 0.55};
constexpr Colour kFlownColour{0.12, 0.47, 0.71, 0.9};
constexpr Colour kEstimatePathColour{0.85, 0.37, 0.01, 0.6};
constexpr double kPathThickness_px = 2.0;
constexpr int kRingSegments = 72;

Colour boxColour(const geometry::BoxConfig& box) {
  std::string name = box.name;
  std::transform(name.begin(), name.end(), name.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (box.landing_target || name.find("pad") != std::string::npos) return kPadColour;
  if (name.find("post") != std::string::npos) return kPostColour;
  return kVehicleColour;
}

// A ring as a loop along its tube's centre circle, the tube's thickness wide.
Line ringLine(const geometry::RingConfig& ring) {
  const Eigen::Vector3d n = ring.normal_N.normalized();
  const Eigen::Vector3d u = n.unitOrthogonal(), w = n.cross(u);
  const double radius = ring.inner_diameter_m / 2 + ring.tube_thickness_m / 2;
  Line line{1, ring.tube_thickness_m, false, {}, kRingColour};
  if (ring.tube_thickness_m <= 0.0) line.thickness = kPathThickness_px, line.scale_invariant = true;  // a rim of no width: a hairline
  for (int k = 0; k < kRingSegments; ++k) {
    const double angle = 2.0 * std::numbers::pi * k / kRingSegments;
    line.points.push_back(ring.centre_N_m + radius * (std::cos(angle) * u + std::sin(angle) * w));
  }
  return line;
}

std::vector<Entity> sceneEntities(const std::optional<geometry::Scene>& scene) {
  std::vector<Entity> entities;
  if (!scene) {  // the shipped scenes' vehicle and pad, as the playback page's stand-in
    const std::vector<std::pair<std::string, std::string>> note = {{"stand-in", "no scene given (--scene)"}};
    entities.push_back({"N", "vehicle", note, {{{0.0, 0.0, -0.2}, {1.0, 0.7, 0.4}, Eigen::Quaterniond::Identity(), kVehicleColour}}, {}});
    entities.push_back({"N", "pad", note, {{{0.0, 0.0, 0.005}, {0.5, 0.5, 0.01}, Eigen::Quaterniond::Identity(), kPadColour}}, {}});
    return entities;
  }
  for (const geometry::BoxConfig& box : scene->boxes) {
    std::vector<std::pair<std::string, std::string>> metadata = {{"kind", "box"}};
    if (box.landing_target) metadata.push_back({"landing_target", "true"});
    entities.push_back({"N", box.name, metadata,
                        {{box.centre_N_m, box.size_m, quaternionFromRotationVector(box.rotation_N_rad), boxColour(box)}}, {}});
  }
  for (const geometry::RingConfig& ring : scene->rings)
    entities.push_back({"N", ring.name,
                        {{"kind", "ring"}, {"inner_diameter_m", formatNumber(ring.inner_diameter_m)},
                         {"required", ring.required ? "true" : "false"}},
                        {},
                        {ringLine(ring)}});
  return entities;
}

Entity quadrotorEntity(const char* frame, const char* id, const Eigen::Vector3d& size, const Colour& colour) {
  // The clearance check's body box and a nose along body x.
  Line nose{2, 0.01, false, {Eigen::Vector3d::Zero(), {size.x() / 2 + 0.08, 0.0, 0.0}}, {0.84, 0.15, 0.16, 1.0}};
  return {frame, id, {}, {{Eigen::Vector3d::Zero(), size, Eigen::Quaterniond::Identity(), colour}}, {nose}};
}

std::vector<Eigen::Vector3d> columnPoints(const FlightTable& log, const std::string& prefix) {
  const auto& x = log.column(prefix + "x");
  const auto& y = log.column(prefix + "y");
  const auto& z = log.column(prefix + "z");
  std::vector<Eigen::Vector3d> points;
  points.reserve(x.size());
  for (std::size_t i = 0; i < x.size(); ++i)
    if (std::isfinite(x[i]) && std::isfinite(y[i]) && std::isfinite(z[i])) points.emplace_back(x[i], y[i], z[i]);
  return points;
}

struct PoseColumns {
  const std::vector<double>*p[3], *q[4];
  PoseColumns(const FlightTable& log, const std::string& p_prefix, const std::string& q_prefix) {
    for (int k = 0; k < 3; ++k) p[k] = &log.column(p_prefix + "xyz"[k]);
    for (int k = 0; k < 4; ++k) q[k] = &log.column(q_prefix + "wxyz"[k]);
  }
  bool finite(std::size_t row) const {
    for (const auto* c : p)
      if (!std::isfinite((*c)[row])) return false;
    for (const auto* c : q)
      if (!std::isfinite((*c)[row])) return false;
    return true;
  }
  Eigen::Vector3d position(std::size_t row) const { return {(*p[0])[row], (*p[1])[row], (*p[2])[row]}; }
  Eigen::Quaterniond attitude(std::size_t row) const { return {(*q[0])[row], (*q[1])[row], (*q[2])[row], (*q[3])[row]}; }
};

struct TransformChannel {
  std::uint16_t id;
  const char *parent, *child;
  PoseColumns pose;
};

}  // namespace

FlightExport exportFlight(const FlightExportInputs& inputs, std::ostream& out) {
  if (inputs.log == nullptr) throw std::invalid_argument("exportFlight: no log");
  const FlightTable& log = *inputs.log;
  const bool truth = log.has_truth;
  McapWriter writer(out, "coni export");
  FlightExport result;
  const auto channel = [&](std::uint16_t schema, const std::string& topic, const std::string& schema_name, const McapMap& metadata) {
    const std::uint16_t id = writer.addChannel(schema, topic, "json", metadata);
    result.channels.push_back({topic, schema_name, 0});
    return id;
  };

  // What the file holds, and where each part came from.
  const std::string b_source = truth ? "rel_true_p*, rel_true_q* (the simulator's truth)"
                                     : "rel_est_p*, rel_est_q* (the estimate: a real flight's log has no truth)";
  McapMap about = {
      {"log", log.source},
      {"format", sim::kFlightLogFormat},
      {"truth", truth ? "yes: a simulated flight (the truth group)" : "no: a real flight's log (no truth group)"},
      {"frame_W", truth ? "target_w_p*, target_w_q* (the target's world truth)" : "absent: a real flight's log has no world truth"},
      {"frame_B", b_source},
      {"frame_B_est", truth ? "rel_est_p*, rel_est_q* (the estimate the MPC ran on)" : "absent: B is the estimate"},
      {"reference_path", inputs.reference ? inputs.reference_source : "the log's ref_p* (the reference window's first point each step)"},
      {"scene", inputs.scene ? inputs.scene_source : "none given: a stand-in vehicle and pad"},
      {"rows", std::to_string(log.rows())},
  };
  if (!log.run_json.empty()) about.push_back({"run", log.run_json});
  writer.addMetadata("coni.flight", about);

  const std::uint16_t tf_schema = writer.addSchema("foxglove.FrameTransform", "jsonschema", frameTransformSchema());
  const std::uint16_t scene_schema = writer.addSchema("foxglove.SceneUpdate", "jsonschema", sceneUpdateSchema());

  std::vector<TransformChannel> transforms;
  if (truth)
    transforms.push_back({channel(tf_schema, "/tf/W_N", "foxglove.FrameTransform", {{"source", "target_w_p*, target_w_q*"}}), "W", "N",
                          PoseColumns(log, "target_w_p", "target_w_q")});
  transforms.push_back({channel(tf_schema, "/tf/N_B", "foxglove.FrameTransform", {{"source", b_source}}), "N", "B",
                        truth ? PoseColumns(log, "rel_true_p", "rel_true_q") : PoseColumns(log, "rel_est_p", "rel_est_q")});
  if (truth)
    transforms.push_back({channel(tf_schema, "/tf/N_B_est", "foxglove.FrameTransform", {{"source", "rel_est_p*, rel_est_q*"}}), "N",
                          "B_est", PoseColumns(log, "rel_est_p", "rel_est_q")});

  // The still things, once at the first row: the scene, the quadrotor's body, the paths.
  const std::vector<double>& t = log.column("t");
  const std::uint64_t first_ns = nanoseconds(t[0]);
  const Eigen::Vector3d body_size = inputs.scene ? inputs.scene->body.size_m : geometry::BodyConfig{}.size_m;
  std::vector<std::pair<std::uint16_t, std::string>> once;
  once.push_back({channel(scene_schema, "/scene", "foxglove.SceneUpdate",
                          {{"frame", "N"}, {"source", inputs.scene ? inputs.scene_source : "stand-in"}}),
                  sceneUpdate(first_ns, sceneEntities(inputs.scene))});
  std::vector<Entity> quadrotors = {quadrotorEntity("B", "quadrotor", body_size, kQuadColour)};
  if (truth) quadrotors.push_back(quadrotorEntity("B_est", "quadrotor estimate", body_size, kEstimateColour));
  once.push_back({channel(scene_schema, "/quadrotor", "foxglove.SceneUpdate", {{"frame", truth ? "B, B_est" : "B"}}),
                  sceneUpdate(first_ns, quadrotors)});
  {
    Line reference{0, kPathThickness_px, true, {}, kReferenceColour};
    if (inputs.reference) {
      for (const ReferenceSample& sample : inputs.reference->samples) reference.points.push_back(sample.p_N_m);
      if (inputs.reference->periodic) reference.type = 1;
    } else {
      reference.points = columnPoints(log, "ref_p");
    }
    once.push_back({channel(scene_schema, "/path/reference", "foxglove.SceneUpdate",
                            {{"frame", "N"}, {"source", inputs.reference ? inputs.reference_source : "ref_p*"}}),
                    sceneUpdate(first_ns, {{"N", "reference", {}, {}, {reference}}})});
  }
  if (truth)
    once.push_back({channel(scene_schema, "/path/flown", "foxglove.SceneUpdate", {{"frame", "N"}, {"source", "rel_true_p*"}}),
                    sceneUpdate(first_ns, {{"N", "flown", {}, {}, {{0, kPathThickness_px, true, columnPoints(log, "rel_true_p"), kFlownColour}}}})});
  once.push_back({channel(scene_schema, "/path/estimate", "foxglove.SceneUpdate", {{"frame", "N"}, {"source", "rel_est_p*"}}),
                  sceneUpdate(first_ns, {{"N", "estimate", {}, {}, {{0, kPathThickness_px, true, columnPoints(log, "rel_est_p"), kEstimatePathColour}}}})});

  // The time series: each channel with the fields whose columns the log has.
  std::vector<std::pair<std::uint16_t, std::vector<BoundField>>> series;
  for (const SeriesChannel& spec : seriesChannels()) {
    std::vector<Field> fields;
    std::vector<BoundField> bound;
    std::string columns;
    for (const Field& field : spec.fields) {
      if (!log.has(field.column)) continue;
      fields.push_back(field);
      bound.push_back({field, &log.column(field.column)});
      if (field.kind != FieldKind::kStatusName) columns += (columns.empty() ? "" : ",") + field.column;
    }
    if (fields.empty()) continue;
    const std::uint16_t schema = writer.addSchema(spec.schema, "jsonschema", seriesSchema(spec, fields));
    series.push_back({channel(schema, spec.topic, spec.schema, {{"columns", columns}}), std::move(bound)});
  }

  for (const auto& [id, text] : once) writer.addMessage(id, first_ns, first_ns, text);
  for (std::size_t row = 0; row < log.rows(); ++row) {
    const std::uint64_t ns = nanoseconds(t[row]);
    for (const TransformChannel& tf : transforms)
      if (tf.pose.finite(row))  // an estimate under a NaN fault has no pose
        writer.addMessage(tf.id, ns, ns, frameTransform(ns, tf.parent, tf.child, tf.pose.position(row), tf.pose.attitude(row)));
    for (const auto& [id, fields] : series) writer.addMessage(id, ns, ns, seriesMessage(fields, row));
  }
  for (std::size_t i = 0; i < result.channels.size(); ++i) result.channels[i].messages = writer.messageCount(static_cast<std::uint16_t>(i + 1));
  writer.finish();
  result.bytes = writer.bytesWritten();
  return result;
}

}  // namespace coni::exporter
