#include "coni/common/config.hpp"

#include <cmath>
#include <map>
#include <set>

#include <yaml-cpp/yaml.h>

namespace coni {
namespace {

std::string joinPath(const std::string& prefix, std::string_view name) {
  return prefix.empty() ? std::string(name) : prefix + "." + std::string(name);
}

std::string where(const std::string& source, const YAML::Mark& mark) {
  if (mark.is_null()) return source;
  return source + ":" + std::to_string(mark.line + 1);
}

std::string scalarText(const YAML::Node& node) {
  if (node.IsScalar()) return "'" + node.Scalar() + "'";
  if (node.IsSequence()) return "a list";
  if (node.IsMap()) return "a map";
  return "nothing";
}

std::vector<std::string> splitPath(std::string_view path) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = path.find('.', start);
    parts.emplace_back(path.substr(start, dot == std::string_view::npos ? std::string_view::npos : dot - start));
    if (dot == std::string_view::npos) break;
    start = dot + 1;
  }
  return parts;
}

// "[a, b, c]", built by appending (one long chain of + trips a GCC 12 false warning).
std::string listText(const double* values, std::size_t count) {
  std::string list = "[";
  for (std::size_t i = 0; i < count; ++i) {
    if (i > 0) list += ", ";
    list += formatNumber(values[i]);
  }
  list += "]";
  return list;
}

// Sets map[parts[i]][parts[i+1]]... = value, making maps on the way. Recursive on purpose:
// assigning one YAML::Node variable to another overwrites the node it refers to.
void setPath(YAML::Node map, const std::vector<std::string>& parts, std::size_t i, const YAML::Node& value) {
  if (i + 1 == parts.size()) {
    map[parts[i]] = value;
    return;
  }
  if (!map[parts[i]].IsMap()) map[parts[i]] = YAML::Node(YAML::NodeType::Map);
  setPath(map[parts[i]], parts, i + 1, value);
}

}  // namespace

struct YamlConfigReader::Impl {
  std::string source;
  YAML::Node root;
  struct Frame {
    YAML::Node node;
    std::string path;
  };
  std::vector<Frame> stack;
  std::set<std::string> visited;                             // full paths of present keys read
  std::map<std::string, std::vector<std::string>> known;     // prefix -> names asked for

  // The node for `name` in the current map; undefined when absent.
  YAML::Node lookup(std::string_view name) {
    Frame& frame = stack.back();
    known[frame.path].emplace_back(name);
    const YAML::Node& map = frame.node;
    YAML::Node child = map[std::string(name)];
    if (child.IsDefined()) visited.insert(joinPath(frame.path, name));
    return child;
  }

  [[noreturn]] void fail(const YAML::Node& node, std::string_view name, const std::string& what) {
    throw InputError(where(source, node.Mark()) + ": " + joinPath(stack.back().path, name) + ": " + what);
  }

  template <class T>
  T scalar(const YAML::Node& node, std::string_view name, const char* expected) {
    if (!node.IsScalar()) fail(node, name, std::string("expected ") + expected + ", got " + scalarText(node));
    try {
      return node.as<T>();
    } catch (const YAML::Exception&) {
      fail(node, name, std::string("expected ") + expected + ", got " + scalarText(node));
    }
  }

  double number(const YAML::Node& node, std::string_view name) {
    const double value = scalar<double>(node, name, "a number");
    if (!std::isfinite(value)) fail(node, name, "expected a finite number, got " + scalarText(node));
    return value;
  }

  void checkUnknown(const YAML::Node& map, const std::string& prefix) {
    for (const auto& entry : map) {
      const std::string key = entry.first.as<std::string>();
      const std::string path = joinPath(prefix, key);
      if (!visited.count(path)) {
        std::string message = where(source, entry.first.Mark()) + ": unknown key '" + path + "'";
        const auto names = known.find(prefix);
        if (names != known.end() && !names->second.empty()) {
          message += " (known here:";
          for (const auto& name : names->second) message += " " + name;
          message += ")";
        }
        throw InputError(message);
      }
      if (entry.second.IsMap() && known.count(path)) checkUnknown(entry.second, path);
      if (entry.second.IsSequence())
        for (std::size_t i = 0; i < entry.second.size(); ++i) {
          const std::string item = path + "[" + std::to_string(i) + "]";
          if (entry.second[i].IsMap() && known.count(item)) checkUnknown(entry.second[i], item);
        }
    }
  }
};

YamlConfigReader::YamlConfigReader(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {
  if (impl_->root.IsNull() || !impl_->root.IsDefined()) impl_->root = YAML::Node(YAML::NodeType::Map);
  if (!impl_->root.IsMap())
    throw InputError(where(impl_->source, impl_->root.Mark()) + ": expected a map of keys at the top level, got " +
                     scalarText(impl_->root));
  impl_->stack.push_back({impl_->root, ""});
}
YamlConfigReader::YamlConfigReader(YamlConfigReader&&) noexcept = default;
YamlConfigReader::~YamlConfigReader() = default;

YamlConfigReader YamlConfigReader::fromFile(const std::string& path) {
  auto impl = std::make_unique<Impl>();
  impl->source = path;
  try {
    impl->root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw InputError(path + ": cannot open file");
  } catch (const YAML::ParserException& error) {
    throw InputError(where(path, error.mark) + ": YAML syntax error: " + error.msg);
  }
  return YamlConfigReader(std::move(impl));
}

YamlConfigReader YamlConfigReader::fromString(const std::string& yaml_text, std::string source) {
  auto impl = std::make_unique<Impl>();
  impl->source = std::move(source);
  try {
    impl->root = YAML::Load(yaml_text);
  } catch (const YAML::ParserException& error) {
    throw InputError(where(impl->source, error.mark) + ": YAML syntax error: " + error.msg);
  }
  return YamlConfigReader(std::move(impl));
}

const std::string& YamlConfigReader::source() const { return impl_->source; }

void YamlConfigReader::applyOverrides(const std::vector<ConfigOverride>& overrides) {
  for (const ConfigOverride& override_value : overrides) {
    YAML::Node value;
    try {
      value = YAML::Load(override_value.value);
    } catch (const YAML::ParserException& error) {
      throw InputError("--set " + override_value.path + ": cannot parse value '" + override_value.value +
                       "': " + error.msg);
    }
    setPath(impl_->root, splitPath(override_value.path), 0, value);
  }
}

void YamlConfigReader::finish() { impl_->checkUnknown(impl_->root, ""); }

void YamlConfigReader::field(std::string_view name, double& value, std::string_view) {
  const YAML::Node node = impl_->lookup(name);
  if (node.IsDefined() && !node.IsNull()) value = impl_->number(node, name);
}

void YamlConfigReader::field(std::string_view name, int& value, std::string_view) {
  const YAML::Node node = impl_->lookup(name);
  if (node.IsDefined() && !node.IsNull()) value = impl_->scalar<int>(node, name, "a whole number");
}

void YamlConfigReader::field(std::string_view name, std::uint64_t& value, std::string_view) {
  const YAML::Node node = impl_->lookup(name);
  if (!node.IsDefined() || node.IsNull()) return;
  if (node.IsScalar() && !node.Scalar().empty() && node.Scalar()[0] == '-')
    impl_->fail(node, name, "expected a non-negative whole number, got " + scalarText(node));
  value = impl_->scalar<std::uint64_t>(node, name, "a non-negative whole number");
}

void YamlConfigReader::field(std::string_view name, bool& value, std::string_view) {
  const YAML::Node node = impl_->lookup(name);
  if (node.IsDefined() && !node.IsNull()) value = impl_->scalar<bool>(node, name, "true or false");
}

void YamlConfigReader::field(std::string_view name, std::string& value, std::string_view) {
  const YAML::Node node = impl_->lookup(name);
  if (node.IsDefined() && !node.IsNull()) value = impl_->scalar<std::string>(node, name, "a string");
}

void YamlConfigReader::field(std::string_view name, Eigen::Vector3d& value, std::string_view) {
  const YAML::Node node = impl_->lookup(name);
  if (!node.IsDefined() || node.IsNull()) return;
  if (!node.IsSequence() || node.size() != 3)
    impl_->fail(node, name, "expected a list of 3 numbers [x, y, z], got " + scalarText(node));
  for (int i = 0; i < 3; ++i) value(i) = impl_->number(node[i], name);
}

void YamlConfigReader::field(std::string_view name, std::vector<double>& value, std::string_view) {
  const YAML::Node node = impl_->lookup(name);
  if (!node.IsDefined() || node.IsNull()) return;
  if (!node.IsSequence()) impl_->fail(node, name, "expected a list of numbers, got " + scalarText(node));
  value.clear();
  for (std::size_t i = 0; i < node.size(); ++i) value.push_back(impl_->number(node[i], std::string(name) + "[" + std::to_string(i) + "]"));
}

void YamlConfigReader::field(std::string_view name, std::vector<Eigen::Vector3d>& value, std::string_view) {
  const YAML::Node node = impl_->lookup(name);
  if (!node.IsDefined() || node.IsNull()) return;
  if (!node.IsSequence()) impl_->fail(node, name, "expected a list of [x, y, z] points, got " + scalarText(node));
  value.clear();
  for (std::size_t i = 0; i < node.size(); ++i) {
    const std::string item = std::string(name) + "[" + std::to_string(i) + "]";
    const YAML::Node point = node[i];
    if (!point.IsSequence() || point.size() != 3)
      impl_->fail(point, item, "expected a list of 3 numbers [x, y, z], got " + scalarText(point));
    value.emplace_back(impl_->number(point[0], item), impl_->number(point[1], item), impl_->number(point[2], item));
  }
}

bool YamlConfigReader::enterSection(std::string_view name, std::string_view) {
  const YAML::Node node = impl_->lookup(name);
  if (!node.IsDefined()) return false;
  const std::string path = joinPath(impl_->stack.back().path, name);
  if (node.IsNull()) {  // "deck:" with nothing under it: an empty map
    impl_->stack.push_back({YAML::Node(YAML::NodeType::Map), path});
    return true;
  }
  if (!node.IsMap()) impl_->fail(node, name, "expected a map of keys, got " + scalarText(node));
  impl_->stack.push_back({node, path});
  return true;
}

void YamlConfigReader::leaveSection() { impl_->stack.pop_back(); }

int YamlConfigReader::enterList(std::string_view name, std::string_view, int) {
  const YAML::Node node = impl_->lookup(name);
  if (!node.IsDefined()) return -1;
  const std::string path = joinPath(impl_->stack.back().path, name);
  if (node.IsNull()) {
    impl_->stack.push_back({YAML::Node(YAML::NodeType::Sequence), path});
    return 0;
  }
  if (!node.IsSequence()) impl_->fail(node, name, "expected a list, got " + scalarText(node));
  impl_->stack.push_back({node, path});
  return static_cast<int>(node.size());
}

void YamlConfigReader::enterItem(int index) {
  const Impl::Frame list = impl_->stack.back();
  const YAML::Node item = list.node[static_cast<std::size_t>(index)];
  const std::string path = list.path + "[" + std::to_string(index) + "]";
  if (!item.IsMap())
    throw InputError(where(impl_->source, item.Mark()) + ": " + path + ": expected a map of keys, got " + scalarText(item));
  impl_->known[path];
  impl_->stack.push_back({item, path});
}

void YamlConfigReader::leaveItem() { impl_->stack.pop_back(); }
void YamlConfigReader::leaveList() { impl_->stack.pop_back(); }

ConfigOverride parseConfigOverride(std::string_view text) {
  const std::size_t equals = text.find('=');
  if (equals == std::string_view::npos || equals == 0)
    throw InputError("--set: expected key=value, got '" + std::string(text) + "'");
  return {std::string(text.substr(0, equals)), std::string(text.substr(equals + 1))};
}

void YamlConfigWriter::line(std::string_view name, const std::string& value, std::string_view doc) {
  std::string indent(2 * depth_, ' ');
  if (item_start_ && indent.size() >= 2) indent.replace(indent.size() - 2, 2, "- ");
  item_start_ = false;
  text_ += indent + std::string(name) + ": " + value;
  if (!doc.empty()) text_ += "  # " + std::string(doc);
  text_ += "\n";
}

void YamlConfigWriter::field(std::string_view name, double& value, std::string_view doc) {
  line(name, formatNumber(value), doc);
}
void YamlConfigWriter::field(std::string_view name, int& value, std::string_view doc) {
  line(name, std::to_string(value), doc);
}
void YamlConfigWriter::field(std::string_view name, std::uint64_t& value, std::string_view doc) {
  line(name, std::to_string(value), doc);
}
void YamlConfigWriter::field(std::string_view name, bool& value, std::string_view doc) {
  line(name, value ? "true" : "false", doc);
}
void YamlConfigWriter::field(std::string_view name, std::string& value, std::string_view doc) {
  line(name, value, doc);
}
void YamlConfigWriter::field(std::string_view name, Eigen::Vector3d& value, std::string_view doc) {
  line(name, listText(value.data(), 3), doc);
}
void YamlConfigWriter::field(std::string_view name, std::vector<double>& value, std::string_view doc) {
  line(name, listText(value.data(), value.size()), doc);
}

void YamlConfigWriter::field(std::string_view name, std::vector<Eigen::Vector3d>& value, std::string_view doc) {
  std::string list = "[";
  for (std::size_t i = 0; i < value.size(); ++i) {
    if (i > 0) list += ", ";
    list += listText(value[i].data(), 3);
  }
  list += "]";
  line(name, list, doc);
}

bool YamlConfigWriter::enterSection(std::string_view name, std::string_view doc) {
  line(name, "", doc);
  ++depth_;
  return true;
}
void YamlConfigWriter::leaveSection() { --depth_; }

int YamlConfigWriter::enterList(std::string_view name, std::string_view doc, int current_size) {
  line(name, current_size == 0 ? "[]" : "", doc);
  ++depth_;
  return current_size;
}
void YamlConfigWriter::enterItem(int) {
  ++depth_;
  item_start_ = true;
}
void YamlConfigWriter::leaveItem() { --depth_; }
void YamlConfigWriter::leaveList() { --depth_; }

void requireField(bool condition, std::string_view field, std::string_view requirement, double value) {
  if (!condition)
    throw InputError(std::string(field) + ": must be " + std::string(requirement) + ", got " + formatNumber(value));
}

}  // namespace coni
