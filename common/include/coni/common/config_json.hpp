#pragma once
// A config struct as a JSON object, through its visit(): reports echo the full configs that
// produced them, with every key the YAML has. It writes through JsonWriter, whose bytes every
// output holds (src/json.cpp says why that is not nlohmann-json's serializer).
#include <string_view>

#include "coni/common/config.hpp"
#include "coni/common/json.hpp"

namespace coni {

class JsonConfigWriter final : public ConfigVisitor {
 public:
  explicit JsonConfigWriter(JsonWriter& json) : json_(json) {}
  using ConfigVisitor::field;

  void field(std::string_view name, double& value, std::string_view doc) override;
  void field(std::string_view name, int& value, std::string_view doc) override;
  void field(std::string_view name, std::uint64_t& value, std::string_view doc) override;
  void field(std::string_view name, bool& value, std::string_view doc) override;
  void field(std::string_view name, std::string& value, std::string_view doc) override;
  void field(std::string_view name, Eigen::Vector3d& value, std::string_view doc) override;
  void field(std::string_view name, std::vector<double>& value, std::string_view doc) override;
  void field(std::string_view name, std::vector<Eigen::Vector3d>& value, std::string_view doc) override;

 protected:
  bool enterSection(std::string_view name, std::string_view doc) override;
  void leaveSection() override;
  int enterList(std::string_view name, std::string_view doc, int current_size) override;
  void enterItem(int index) override;
  void leaveItem() override;
  void leaveList() override;

 private:
  JsonWriter& json_;
};

// `config` as the JSON object `key` (visit() is not const, so the config is copied).
template <class Config>
void writeConfigJson(JsonWriter& json, std::string_view key, Config config) {
  json.beginObject(key);
  JsonConfigWriter writer(json);
  config.visit(writer);
  json.endObject();
}

}  // namespace coni
