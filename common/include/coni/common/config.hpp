#pragma once
// Config structs in the style of Drake: in-class defaults, a visit() that names every field
// with a one-line doc, a validate() that throws InputError naming field and value. One
// visitor reads YAML (unknown keys are errors), another writes the documented defaults.
//
//   struct Gains {
//     double kp = 2.0;
//     void visit(ConfigVisitor& v) { v.field("kp", kp, "proportional gain (1/s)"); }
//     void validate() const;
//   };
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "coni/common/error.hpp"

namespace coni {

class ConfigVisitor {
 public:
  virtual ~ConfigVisitor() = default;
  virtual void field(std::string_view name, double& value, std::string_view doc) = 0;
  virtual void field(std::string_view name, int& value, std::string_view doc) = 0;
  virtual void field(std::string_view name, std::uint64_t& value, std::string_view doc) = 0;
  virtual void field(std::string_view name, bool& value, std::string_view doc) = 0;
  virtual void field(std::string_view name, std::string& value, std::string_view doc) = 0;
  virtual void field(std::string_view name, Eigen::Vector3d& value, std::string_view doc) = 0;
  virtual void field(std::string_view name, std::vector<double>& value, std::string_view doc) = 0;
  virtual void field(std::string_view name, std::vector<Eigen::Vector3d>& value, std::string_view doc) = 0;

  // A nested config struct: a YAML map under `name`.
  template <class Config>
  void section(std::string_view name, Config& config, std::string_view doc) {
    if (enterSection(name, doc)) {
      config.visit(*this);
      leaveSection();
    }
  }

  // A list of config structs: a YAML sequence of maps under `name`.
  template <class Item>
  void list(std::string_view name, std::vector<Item>& items, std::string_view doc) {
    const int count = enterList(name, doc, static_cast<int>(items.size()));
    if (count < 0) return;  // absent: the default stays
    items.resize(static_cast<std::size_t>(count));
    for (int i = 0; i < count; ++i) {
      enterItem(i);
      items[static_cast<std::size_t>(i)].visit(*this);
      leaveItem();
    }
    leaveList();
  }

 protected:
  // Returns false when the section is absent and need not be visited.
  virtual bool enterSection(std::string_view name, std::string_view doc) = 0;
  virtual void leaveSection() = 0;
  // Returns the number of items, or -1 when the list is absent.
  virtual int enterList(std::string_view name, std::string_view doc, int current_size) = 0;
  virtual void enterItem(int index) = 0;
  virtual void leaveItem() = 0;
  virtual void leaveList() = 0;
};

// Dotted path = YAML value, as given on the command line by --set (motion.speed_mps=1.0).
struct ConfigOverride {
  ConfigOverride() = default;
  ConfigOverride(std::string path_, std::string value_, std::string origin_ = {})
      : path(std::move(path_)), value(std::move(value_)), origin(std::move(origin_)) {}
  std::string path;
  std::string value;
  // For messages: the key as the user gave it ("controller.horizon_s", named "--set
  // controller.horizon_s"), or the option that set it ("--v"); empty: the path.
  std::string origin;
};
ConfigOverride parseConfigOverride(std::string_view text);  // throws InputError

// Reads a YAML document into config structs. Fields absent from the document keep their
// defaults; a key that no field visits is an error naming it, with the keys known there.
// Stricter than YAML: one document, keys are names and unique, numbers fit a double (or
// an int); each fault is named "file:line: key: what" (values from --set: "--set key: what").
class YamlConfigReader final : public ConfigVisitor {
 public:
  // `source` names the document in messages (a file name, "--set"). A directory, or a
  // file over kMaxYamlBytes, is refused before yaml-cpp reads it.
  static YamlConfigReader fromFile(const std::string& path);
  static YamlConfigReader fromString(const std::string& yaml_text, std::string source);
  YamlConfigReader(YamlConfigReader&&) noexcept;
  ~YamlConfigReader() override;

  void applyOverrides(const std::vector<ConfigOverride>& overrides);
  // Throws InputError for the first key that was never visited.
  void finish();
  const std::string& source() const;
  // A validate() message ("motion.speed_mps: must be ...") with where its field was given:
  // "file:line: motion.speed_mps: ...", "--set motion.speed_mps: ...", or "file: ..." when
  // the field kept its default.
  std::string placeMessage(const std::string& message) const;
  // The full paths of the keys present (in the document or set over it) that the visit read,
  // sections too, sorted: {"motion", "motion.speed_mps"}.
  std::vector<std::string> keysRead() const;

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
  struct Impl;
  explicit YamlConfigReader(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Writes the visited values as commented YAML: the documented defaults of a config.
class YamlConfigWriter final : public ConfigVisitor {
 public:
  std::string text() const { return text_; }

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
  void line(std::string_view name, const std::string& value, std::string_view doc);
  std::string text_;
  int depth_ = 0;
  bool item_start_ = false;  // the next line opens a list item: "- "
};

// Reads the visited fields of `config` from `reader`, applies the overrides, rejects unknown
// keys and validates; a validate() error is prefixed with where its field was given.
template <class Config>
void loadConfigFrom(YamlConfigReader& reader, const std::vector<ConfigOverride>& overrides, Config& config) {
  reader.applyOverrides(overrides);
  config.visit(reader);
  reader.finish();
  try {
    config.validate();
  } catch (const InputError& error) {
    throw InputError(reader.placeMessage(error.what()));
  }
}

// Reads `config` from a YAML file (or only defaults when path is empty), applies the
// overrides, rejects unknown keys and validates. Every error names the source.
template <class Config>
void loadConfig(const std::string& path, const std::vector<ConfigOverride>& overrides, Config& config) {
  YamlConfigReader reader = path.empty() ? YamlConfigReader::fromString("{}", "--set")
                                         : YamlConfigReader::fromFile(path);
  loadConfigFrom(reader, overrides, config);
}

// The same from YAML text; `source` names it in messages (tests, fuzzing).
template <class Config>
void loadConfigText(const std::string& yaml_text, const std::string& source, const std::vector<ConfigOverride>& overrides,
                    Config& config) {
  YamlConfigReader reader = YamlConfigReader::fromString(yaml_text, source);
  loadConfigFrom(reader, overrides, config);
}

// A preset first (its YAML text, named `preset_source` in messages: a profile, a controller
// preset), then the file at `path` (none when empty) and the overrides over it.
template <class Config>
Config loadOverPreset(const std::string& preset_yaml, const std::string& preset_source, const std::string& path,
                      const std::vector<ConfigOverride>& overrides) {
  Config config;
  YamlConfigReader reader = YamlConfigReader::fromString(preset_yaml, preset_source);
  config.visit(reader);
  reader.finish();
  loadConfig(path, overrides, config);
  return config;
}

// A config as YAML (every field, with its doc): equal texts, equal configs.
template <class Config>
std::string configAsYaml(Config config) {
  YamlConfigWriter writer;
  config.visit(writer);
  return writer.text();
}

template <class Config>
std::string defaultsAsYaml() {
  const Config defaults;  // named: GCC 12 warns falsely (-Wmaybe-uninitialized) on a temporary here
  return configAsYaml(defaults);
}

// For validate(): throws InputError "field: must be <requirement>, got <value>".
void requireField(bool condition, std::string_view field, std::string_view requirement, double value);
// The same for each component of a vector: every one in [low, high].
void requireEach(const Eigen::Vector3d& value, double low, double high, std::string_view field, std::string_view range);

}  // namespace coni
