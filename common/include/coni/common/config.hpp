#pragma once
// Config structs in the style of Drake: in-class defaults, a visit() that names every field
// with a one-line doc and, where it has one, its range; a validate() (optional) that throws
// InputError for the rules between fields. One visitor reads YAML (unknown keys are errors),
// one writes the documented defaults with their ranges, one checks every declared range and
// runs each section's validate(), naming a field by its full path from the sections.
//
//   struct Gains {
//     double kp = 2.0;
//     double ki = 0.0;
//     void visit(ConfigVisitor& v) {
//       v.field("kp", kp, "proportional gain (1/s)", Range::closed(0, 200));
//       v.field("ki", ki, "integral gain (1/s^2)", Range::closed(0, 100));
//     }
//     void validate() const { requireField(ki <= kp, "ki", "at most kp", ki); }  // a rule between fields
//   };
//
// A config is checked by validateConfig(config) (loadConfig does it): the ranges, then the
// rules of every section and of the config itself.
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <typeinfo>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "coni/common/error.hpp"

namespace coni {

// The values a field allows, declared with it in visit(): the YAML writer prints it after the
// doc, validateConfig() refuses a value outside it ("motion.speed_mps: must be in [0, 30], got
// 31"); every component of a vector or list must lie in it. NaN and the infinities lie in none,
// so that a bound left open ("> 0") still means a finite value.
struct Range {
  double low = -std::numeric_limits<double>::infinity();
  double high = std::numeric_limits<double>::infinity();
  bool low_open = false;
  bool high_open = false;
  bool zero_too = false;   // 0 (off) allowed besides [low, high]
  bool symmetric = false;  // [-high, high], written "within +-high"

  static constexpr Range closed(double low, double high) { return {low, high, false, false}; }       // [low, high]
  static constexpr Range openLow(double low, double high) { return {low, high, true, false}; }       // (low, high]
  static constexpr Range openHigh(double low, double high) { return {low, high, false, true}; }      // [low, high)
  static constexpr Range open(double low, double high) { return {low, high, true, true}; }           // (low, high)
  static constexpr Range within(double bound) { return {-bound, bound, false, false, false, true}; }  // [-bound, bound]
  static constexpr Range atLeast(double low) { return {low, std::numeric_limits<double>::infinity(), false, false}; }  // [low, inf)
  static constexpr Range above(double low) { return {low, std::numeric_limits<double>::infinity(), true, false}; }     // (low, inf)
  static constexpr Range atMost(double high) { return {-std::numeric_limits<double>::infinity(), high, false, false}; }  // (-inf, high]
  static constexpr Range below(double high) { return {-std::numeric_limits<double>::infinity(), high, false, true}; }    // (-inf, high)
  static constexpr Range finite() { return {}; }  // any finite value
  constexpr Range orZero() const {  // "0 or in [low, high]"
    Range range = *this;
    range.zero_too = true;
    return range;
  }
  bool contains(double value) const;
  std::string text() const;  // "in [0, 30]", "in (0, 1]", "within +-10", "0 or in [1, 1000]", "> 0", "finite"
};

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

  // A field with its range (struct Range): the field as above, and its range declared.
  void field(std::string_view name, double& value, std::string_view doc, const Range& range) {
    declareRange(name, &value, 1, RangeOf::kValue, range);
    field(name, value, doc);
  }
  void field(std::string_view name, int& value, std::string_view doc, const Range& range) {
    const double as_double = value;
    declareRange(name, &as_double, 1, RangeOf::kValue, range);
    field(name, value, doc);
  }
  void field(std::string_view name, std::uint64_t& value, std::string_view doc, const Range& range) {
    const double as_double = static_cast<double>(value);
    declareRange(name, &as_double, 1, RangeOf::kValue, range);
    field(name, value, doc);
  }
  void field(std::string_view name, Eigen::Vector3d& value, std::string_view doc, const Range& range) {
    declareRange(name, value.data(), 3, RangeOf::kEachAxis, range);
    field(name, value, doc);
  }
  void field(std::string_view name, std::vector<double>& value, std::string_view doc, const Range& range) {
    declareRange(name, value.data(), value.size(), RangeOf::kEachItem, range);
    field(name, value, doc);
  }
  static_assert(sizeof(Eigen::Vector3d) == 3 * sizeof(double), "a list of points is its coordinates in a row");
  // Every axis of every point in the range ("waypoints[2]: must be within +-1000 on each axis").
  void field(std::string_view name, std::vector<Eigen::Vector3d>& value, std::string_view doc, const Range& range) {
    declareRange(name, value.empty() ? nullptr : value.front().data(), 3 * value.size(), RangeOf::kEachPointAxis, range);
    field(name, value, doc);
  }

  // A key this config no longer has, renamed: a reader refuses it with one line naming the new
  // key ("file:3: estimate: renamed to localisation"); other visitors ignore it.
  virtual void renamed(std::string_view /*old_name*/, std::string_view /*new_name*/) {}

  // A nested config struct: a YAML map under `name`. A visitor that checks (validateConfig)
  // runs its validate() there too, naming its fields under the section's path.
  template <class Config>
  void section(std::string_view name, Config& config, std::string_view doc) {
    containerAt(&config, typeid(Config));
    if (enterSection(name, doc)) {
      config.visit(*this);
      checkRules(config);
      leaveSection();
    }
  }

  // A list of config structs: a YAML sequence of maps under `name`.
  template <class Item>
  void list(std::string_view name, std::vector<Item>& items, std::string_view doc) {
    containerAt(&items, typeid(items));
    const int count = enterList(name, doc, static_cast<int>(items.size()));
    if (count < 0) return;  // absent: the default stays
    items.resize(static_cast<std::size_t>(count));
    for (int i = 0; i < count; ++i) {
      enterItem(i);
      items[static_cast<std::size_t>(i)].visit(*this);
      checkRules(items[static_cast<std::size_t>(i)]);
      leaveItem();
    }
    leaveList();
  }

 protected:
  enum class RangeOf { kValue, kEachAxis, kEachItem, kEachPointAxis };  // the last: 3 values a point, points in a row
  // A ranged field's values, before the field itself is visited: the writer prints the range,
  // the checker checks the values; the others need not look.
  virtual void declareRange(std::string_view /*name*/, const double* /*values*/, std::size_t /*count*/, RangeOf /*of*/,
                            const Range& /*range*/) {}
  // Whether section() and list() run validate(), and the message of a rule that failed there
  // with the section's path in front ("motion.ramp_s: ...").
  virtual bool checksRules() const { return false; }
  // The member of the section or list about to be entered (ConfigSchema records it).
  virtual void containerAt(const void* /*member*/, const std::type_info& /*type*/) {}
  virtual std::string inSection(std::string_view message) const { return std::string(message); }

  // Returns false when the section is absent and need not be visited.
  virtual bool enterSection(std::string_view name, std::string_view doc) = 0;
  virtual void leaveSection() = 0;
  // Returns the number of items, or -1 when the list is absent.
  virtual int enterList(std::string_view name, std::string_view doc, int current_size) = 0;
  virtual void enterItem(int index) = 0;
  virtual void leaveItem() = 0;
  virtual void leaveList() = 0;

 private:
  template <class Config>
  void checkRules(const Config& config) {
    if constexpr (requires { config.validate(); }) {
      if (!checksRules()) return;
      try {
        config.validate();
      } catch (const InputError& error) {
        throw InputError(inSection(error.what()));
      }
    }
  }
};

// Checks every declared range of a config, with its full path from the sections
// ("wind.gust_sigma_W_mps: must be in [0, 10] on each axis, got 12"), and runs each section's
// validate() (a list item's too), its messages under the section's path.
class ConfigChecker final : public ConfigVisitor {
 public:
  using ConfigVisitor::field;
  void field(std::string_view, double&, std::string_view) override {}
  void field(std::string_view, int&, std::string_view) override {}
  void field(std::string_view, std::uint64_t&, std::string_view) override {}
  void field(std::string_view, bool&, std::string_view) override {}
  void field(std::string_view, std::string&, std::string_view) override {}
  void field(std::string_view, Eigen::Vector3d&, std::string_view) override {}
  void field(std::string_view, std::vector<double>&, std::string_view) override {}
  void field(std::string_view, std::vector<Eigen::Vector3d>&, std::string_view) override {}

 protected:
  void declareRange(std::string_view name, const double* values, std::size_t count, RangeOf of, const Range& range) override;
  bool checksRules() const override { return true; }
  std::string inSection(std::string_view message) const override;
  bool enterSection(std::string_view name, std::string_view doc) override;
  void leaveSection() override { paths_.pop_back(); }
  int enterList(std::string_view name, std::string_view doc, int current_size) override;
  void enterItem(int index) override;
  void leaveItem() override { paths_.pop_back(); }
  void leaveList() override { paths_.pop_back(); }

 private:
  std::string path(std::string_view name) const;
  std::vector<std::string> paths_;  // the open sections' and items' full paths
};

// What a config declares, field by field, as the YAML writer and the checker read it: the
// full path ("limits.max_speed_mps", a list item's "rings[0].name"), the value as YAML, the doc
// and the declared range. Sections and lists are entries too (value empty), before their fields.
struct ConfigEntry {
  std::string path;
  std::string value;  // as YamlConfigWriter writes it ("0.1", "[0, 0, 2]", "false")
  std::string doc;
  bool has_range = false;
  Range range;        // when has_range; its text as the writer prints it: range.text()
  bool container = false;  // a section or a list
  const void* address = nullptr;  // the member visited: a field's, a section's or a list's
  const std::type_info* type = nullptr;  // its type: a section and its first field share an address
};

class ConfigSchema final : public ConfigVisitor {
 public:
  using ConfigVisitor::field;
  const std::vector<ConfigEntry>& entries() const { return entries_; }
  void field(std::string_view name, double& value, std::string_view doc) override;
  void field(std::string_view name, int& value, std::string_view doc) override;
  void field(std::string_view name, std::uint64_t& value, std::string_view doc) override;
  void field(std::string_view name, bool& value, std::string_view doc) override;
  void field(std::string_view name, std::string& value, std::string_view doc) override;
  void field(std::string_view name, Eigen::Vector3d& value, std::string_view doc) override;
  void field(std::string_view name, std::vector<double>& value, std::string_view doc) override;
  void field(std::string_view name, std::vector<Eigen::Vector3d>& value, std::string_view doc) override;

 protected:
  void declareRange(std::string_view name, const double* values, std::size_t count, RangeOf of, const Range& range) override;
  void containerAt(const void* member, const std::type_info& type) override {
    container_ = member;
    container_type_ = &type;
  }
  bool enterSection(std::string_view name, std::string_view doc) override;
  void leaveSection() override { paths_.pop_back(); }
  int enterList(std::string_view name, std::string_view doc, int current_size) override;
  void enterItem(int index) override;
  void leaveItem() override { paths_.pop_back(); }
  void leaveList() override { paths_.pop_back(); }

 private:
  const void* container_ = nullptr;
  const std::type_info* container_type_ = nullptr;
  void add(std::string_view name, const void* address, const std::type_info& type, std::string value, std::string_view doc);
  std::string path(std::string_view name) const;
  std::vector<std::string> paths_;
  std::vector<ConfigEntry> entries_;
  bool pending_range_ = false;
  Range range_;
};

// The entries of a config (a copy is visited: visit() is not const).
template <class Config>
std::vector<ConfigEntry> configSchema(Config config) {
  ConfigSchema schema;
  config.visit(schema);
  return schema.entries();
}

// The names a config reads at its top level (fields, sections, lists), in visit order.
template <class Config>
std::vector<std::string> configTopLevelKeys(const Config& config) {
  std::vector<std::string> keys;
  for (const ConfigEntry& entry : configSchema(config))
    if (entry.path.find_first_of(".[") == std::string::npos) keys.push_back(entry.path);
  return keys;
}

// The declared key of a member of `config` ("motion.speed_mps" for config.motion.speed_mps, a
// section's or list's too), so that a message or a routing rule names a field as its
// declaration does. The member must be one that config.visit() visits, stored in config itself
// (not behind a pointer or in a list): anything else is a programmer's error (std::logic_error).
std::string fieldPathAt(const std::vector<ConfigEntry>& schema, const void* config_begin, const void* member,
                        const std::type_info& type);
template <class Config, class Member>
std::string fieldPath(const Config& config, const Member& member) {
  Config copy = config;  // visited at the copy's addresses: the member's offset names it
  const auto offset = reinterpret_cast<const char*>(&member) - reinterpret_cast<const char*>(&config);
  ConfigSchema schema;
  copy.visit(schema);
  return fieldPathAt(schema.entries(), &copy, reinterpret_cast<const char*>(&copy) + offset, typeid(Member));
}

// A config checked: its declared ranges, each section's validate() and its own (a copy is
// visited: visit() is not const). Throws InputError naming the field by its full path.
template <class Config>
void validateConfig(Config config) {
  ConfigChecker checker;
  config.visit(checker);
  if constexpr (requires { config.validate(); }) config.validate();
}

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
// A YAML double-quoted scalar, for an override's value: a path stays one string whatever it
// holds (': ', '#', quotes).
std::string yamlQuoted(const std::string& text);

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
  using ConfigVisitor::field;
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
  void renamed(std::string_view old_name, std::string_view new_name) override;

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

// Writes the visited values as commented YAML: the documented defaults of a config, each
// declared range after its doc ("step_s: 0.1  # shooting interval (s); in [0.001, 1]").
class YamlConfigWriter final : public ConfigVisitor {
 public:
  std::string text() const { return text_; }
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
  // The range goes into the next line's doc comment.
  void declareRange(std::string_view, const double*, std::size_t, RangeOf of, const Range& range) override;
  bool enterSection(std::string_view name, std::string_view doc) override;
  void leaveSection() override;
  int enterList(std::string_view name, std::string_view doc, int current_size) override;
  void enterItem(int index) override;
  void leaveItem() override;
  void leaveList() override;

 private:
  std::string range_;  // the declared range of the field about to be written, as its doc ends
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
    validateConfig(config);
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
