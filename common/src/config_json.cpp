#include "coni/common/config_json.hpp"

namespace coni {
namespace {

void vector3(JsonWriter& json, std::string_view key, const Eigen::Vector3d& v) {
  json.beginArray(key).value("", v.x()).value("", v.y()).value("", v.z()).endArray();
}

}  // namespace

void JsonConfigWriter::field(std::string_view name, double& value, std::string_view) { json_.value(name, value); }
void JsonConfigWriter::field(std::string_view name, int& value, std::string_view) { json_.value(name, value); }
void JsonConfigWriter::field(std::string_view name, std::uint64_t& value, std::string_view) {
  json_.value(name, value);
}
void JsonConfigWriter::field(std::string_view name, bool& value, std::string_view) { json_.value(name, value); }
void JsonConfigWriter::field(std::string_view name, std::string& value, std::string_view) {
  json_.value(name, std::string_view(value));
}
void JsonConfigWriter::field(std::string_view name, Eigen::Vector3d& value, std::string_view) { vector3(json_, name, value); }
void JsonConfigWriter::field(std::string_view name, std::vector<double>& value, std::string_view) {
  json_.beginArray(name);
  for (const double v : value) json_.value("", v);
  json_.endArray();
}
void JsonConfigWriter::field(std::string_view name, std::vector<Eigen::Vector3d>& value, std::string_view) {
  json_.beginArray(name);
  for (const auto& v : value) vector3(json_, "", v);
  json_.endArray();
}

bool JsonConfigWriter::enterSection(std::string_view name, std::string_view) {
  json_.beginObject(name);
  return true;
}
void JsonConfigWriter::leaveSection() { json_.endObject(); }
int JsonConfigWriter::enterList(std::string_view name, std::string_view, int current_size) {
  json_.beginArray(name);
  return current_size;
}
void JsonConfigWriter::enterItem(int) { json_.beginObject(); }
void JsonConfigWriter::leaveItem() { json_.endObject(); }
void JsonConfigWriter::leaveList() { json_.endArray(); }

}  // namespace coni
