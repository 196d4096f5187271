#include "coni/common/config.hpp"

#include <charconv>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include "coni/common/files.hpp"
#include "quoted.hpp"

namespace coni {
namespace {

// Budgets of a YAML document: aliases can make a small file a huge tree, and nesting this
// deep is no config.
constexpr long kMaxYamlNodes = 1000000;
constexpr int kMaxYamlDepth = 64;

std::string joinPath(const std::string& prefix, std::string_view name) {
  return prefix.empty() ? std::string(name) : prefix + "." + std::string(name);
}

std::string where(const std::string& source, const YAML::Mark& mark) {
  if (mark.is_null() || mark.line < 0) return source;
  return source + ":" + std::to_string(mark.line + 1);
}

// A value as an error line names it: a long one (a whole CSV read as YAML is one scalar) is
// cut at a character boundary, so the error stays one readable line.
std::string scalarText(const YAML::Node& node) {
  constexpr std::size_t kShown = 60;
  if (node.IsScalar() && node.Scalar().size() > kShown + 20) {
    const std::string& text = node.Scalar();
    std::size_t end = kShown;
    while (end > 0 && (static_cast<unsigned char>(text[end]) & 0xC0) == 0x80) --end;  // not inside a UTF-8 character
    return "'" + text.substr(0, end) + "...' (" + std::to_string(text.size()) + " characters)";
  }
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

// What yaml-cpp accepts silently and a config must not: a key given twice (yaml-cpp keeps
// both, lookups find the first), a key that is a list or a map, runaway size or nesting.
class DocumentChecker {
 public:
  DocumentChecker(std::string source, bool with_lines) : source_(std::move(source)), with_lines_(with_lines) {}
  void check(const YAML::Node& node, const std::string& path, int depth) {
    if (++nodes_ > kMaxYamlNodes)
      throw InputError(source_ + ": more than " + std::to_string(kMaxYamlNodes) + " YAML nodes (aliases expanding?): refused");
    if (depth > kMaxYamlDepth)
      throw InputError(at(node) + ": nested deeper than " + std::to_string(kMaxYamlDepth) + " levels: refused");
    if (node.IsSequence()) {
      for (std::size_t i = 0; i < node.size(); ++i) check(node[i], path + "[" + std::to_string(i) + "]", depth + 1);
    } else if (node.IsMap()) {
      std::map<std::string, int> first_line;
      for (const auto& entry : node) {
        const YAML::Node& key = entry.first;
        if (!key.IsScalar())
          throw InputError(at(key) + ": " + (path.empty() ? "" : path + ": ") + "a key must be a name, got " +
                           scalarText(key) + " (a complex '?' key)");
        const std::string name = joinPath(path, key.Scalar());
        const auto [first, inserted] = first_line.emplace(key.Scalar(), key.Mark().line + 1);
        if (!inserted)
          throw InputError(at(key) + ": duplicate key '" + name + "'" +
                           (with_lines_ ? " (first at line " + std::to_string(first->second) + ")" : ""));
        check(entry.second, name, depth + 1);
      }
    }
  }

 private:
  std::string at(const YAML::Node& node) const { return with_lines_ ? where(source_, node.Mark()) : source_; }
  std::string source_;
  bool with_lines_;
  long nodes_ = 0;
};

// A first pass over the parser's events that stops at a second document. yaml-cpp's LoadAll
// would collect them all, and on some garbage (",#A\x92") it yields empty documents without
// end, at the same place, until memory runs out.
class DocumentCounter final : public YAML::EventHandler {
 public:
  struct SecondDocument {
    YAML::Mark mark;
    bool progress;  // false: the parser started it where the first began
  };
  void OnDocumentStart(const YAML::Mark& mark) override {
    if (++documents_ == 1) {
      first_ = mark;
      return;
    }
    throw SecondDocument{mark, mark.pos > first_.pos};
  }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
  void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
  void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t, const std::string&) override {}
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {}
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {}
  void OnMapEnd() override {}

 private:
  int documents_ = 0;
  YAML::Mark first_;
};

// One YAML document from `text`, checked by DocumentChecker; null when there is none.
YAML::Node parseDocument(const std::string& text, const std::string& source, bool with_lines) {
  auto at = [&](const YAML::Mark& mark) { return with_lines ? where(source, mark) : source; };
  YAML::Node document;
  try {
    {
      std::istringstream stream(text);
      YAML::Parser parser(stream);
      DocumentCounter counter;
      while (parser.HandleNextDocument(counter)) {
      }
    }
    document = YAML::Load(text);
  } catch (const DocumentCounter::SecondDocument& second) {
    if (!second.progress) throw InputError(at(second.mark) + ": YAML syntax error: text the parser cannot read");
    throw InputError(at(second.mark) + ": a second YAML document (after '---'): one document expected");
  } catch (const YAML::DeepRecursion& error) {
    throw InputError(at(error.mark) + ": YAML nested too deeply: refused");
  } catch (const YAML::ParserException& error) {
    throw InputError(at(error.mark) + ": YAML syntax error: " + error.msg);
  } catch (const YAML::Exception& error) {
    throw InputError(source + ": cannot read YAML: " + error.msg);
  }
  if (!document.IsDefined()) return YAML::Node(YAML::NodeType::Null);
  DocumentChecker(source, with_lines).check(document, "", 0);
  return document;
}

// YAML 1.2 core-schema numbers, parsed strictly: a sign, digits, a fraction, an exponent.
// Returns false for anything else; `out_of_range` for a magnitude a double cannot hold.
bool parseDouble(std::string_view text, double& value, bool& out_of_range) {
  out_of_range = false;
  std::string_view digits = text;
  if (!digits.empty() && digits[0] == '+') digits.remove_prefix(1);
  const std::string_view body = !digits.empty() && digits[0] == '-' ? digits.substr(1) : digits;
  if (body == ".inf" || body == ".Inf" || body == ".INF") {
    value = digits[0] == '-' ? -std::numeric_limits<double>::infinity() : std::numeric_limits<double>::infinity();
    return true;
  }
  if (body == ".nan" || body == ".NaN" || body == ".NAN") {
    value = std::numeric_limits<double>::quiet_NaN();
    return true;
  }
  if (body.empty() || !(std::isdigit(static_cast<unsigned char>(body[0])) || body[0] == '.')) return false;
  const auto result = std::from_chars(digits.data(), digits.data() + digits.size(), value, std::chars_format::general);
  if (result.ptr != digits.data() + digits.size()) return false;
  if (result.ec == std::errc::result_out_of_range) {
    out_of_range = true;
    return false;
  }
  return result.ec == std::errc();
}

template <class Whole>
bool parseWhole(std::string_view text, Whole& value, bool& out_of_range) {
  out_of_range = false;
  if (!text.empty() && text[0] == '+') text.remove_prefix(1);
  if (text.empty() || text[0] == '+') return false;
  const auto result = std::from_chars(text.data(), text.data() + text.size(), value, 10);
  if (result.ptr != text.data() + text.size()) return false;
  if (result.ec == std::errc::result_out_of_range) {
    out_of_range = true;
    return false;
  }
  return result.ec == std::errc();
}

// A string as YAML: plain when it cannot be read as anything else, double-quoted with
// escapes otherwise (quotes, ': ', '#', newlines, leading blanks, null-like words).
std::string yamlString(const std::string& text) {
  bool plain = !text.empty() && text != "~" && text != "null" && text != "Null" && text != "NULL" &&
               (std::isalnum(static_cast<unsigned char>(text[0])) || text[0] == '_' || text[0] == '/');
  for (const char c : text)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.' || c == '/' || c == '+')) plain = false;
  if (plain) return text;
  return detail::doubleQuoted(text);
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
  std::map<std::string, int> lines;                          // full path of a key read -> its line
  struct SetKey {
    std::string path, origin;
  };
  std::vector<SetKey> overrides;  // keys set by --set, the last one last

  // A value given by --set, or under one, has no line in the file: it is named by its --set.
  const SetKey* overrideOf(const std::string& path) const {
    for (auto o = overrides.rbegin(); o != overrides.rend(); ++o) {
      const std::string& p = o->path;
      if (path == p || (path.size() > p.size() && path.compare(0, p.size(), p) == 0 && (path[p.size()] == '.' || path[p.size()] == '[')))
        return &*o;
    }
    return nullptr;
  }
  bool fromOverride(const std::string& path) const { return overrideOf(path) != nullptr; }
  std::string locate(const std::string& path, const YAML::Mark& mark) const {
    const SetKey* o = overrideOf(path);
    return o ? label(*o) : where(source, mark);
  }
  // "--set KEY", or the option itself when a caller named one as the origin ("--v").
  static std::string label(const SetKey& o) { return o.origin.rfind('-', 0) == 0 ? o.origin : "--set " + o.origin; }

  // The node for `name` in the current map; undefined when absent.
  YAML::Node lookup(std::string_view name) {
    Frame& frame = stack.back();
    known[frame.path].emplace_back(name);
    const YAML::Node& map = frame.node;
    YAML::Node child = map[std::string(name)];
    if (child.IsDefined()) {
      const std::string path = joinPath(frame.path, name);
      visited.insert(path);
      if (!child.Mark().is_null() && !fromOverride(path)) lines[path] = child.Mark().line + 1;
    }
    return child;
  }

  // "file:line: path", or "--set KEY" for the value of that --set (with the path below it).
  std::string place(const std::string& path, const YAML::Mark& mark) const {
    const SetKey* o = overrideOf(path);
    if (!o) return where(source, mark) + ": " + path;
    const std::string named = label(*o);
    return path == o->path && named.rfind("--set ", 0) == 0 ? named : named + ": " + path;
  }

  [[noreturn]] void fail(const YAML::Node& node, std::string_view name, const std::string& what) {
    throw InputError(place(joinPath(stack.back().path, name), node.Mark()) + ": " + what);
  }

  // Reads the field `name` with `read(node)` when it is present and not null; a yaml-cpp
  // exception becomes an InputError naming the field.
  template <class Read>
  void present(std::string_view name, Read&& read) {
    const YAML::Node node = lookup(name);
    if (!node.IsDefined() || node.IsNull()) return;
    try {
      read(node);
    } catch (const YAML::Exception& error) {
      fail(node, name, "cannot read: " + error.msg);
    }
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
    if (!node.IsScalar()) fail(node, name, "expected a number, got " + scalarText(node));
    double value = 0.0;
    bool out_of_range = false;
    if (!parseDouble(node.Scalar(), value, out_of_range))
      fail(node, name, out_of_range ? "out of the range of a double (magnitude 1e-308 to 1e308), got " + scalarText(node)
                                    : "expected a number, got " + scalarText(node));
    if (!std::isfinite(value)) fail(node, name, "expected a finite number, got " + scalarText(node));
    return value;
  }

  template <class Whole>
  Whole whole(const YAML::Node& node, std::string_view name, const char* expected) {
    if (!node.IsScalar()) fail(node, name, std::string("expected ") + expected + ", got " + scalarText(node));
    Whole value = 0;
    bool out_of_range = false;
    if (!parseWhole(node.Scalar(), value, out_of_range))
      fail(node, name, out_of_range ? std::string("out of range (at most ") + std::to_string(std::numeric_limits<Whole>::max()) +
                                          "), got " + scalarText(node)
                                    : std::string("expected ") + expected + ", got " + scalarText(node));
    return value;
  }

  void checkUnknown(const YAML::Node& map, const std::string& prefix) {
    for (const auto& entry : map) {
      const std::string key = entry.first.Scalar();
      const std::string path = joinPath(prefix, key);
      if (!visited.count(path)) {
        std::string message = locate(path, entry.first.Mark()) + ": unknown key '" + path + "'";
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
  // Read here, not by yaml-cpp: a directory or a device is refused before it sees it.
  return fromString(readInputFile(path, kMaxYamlBytes), path);
}

YamlConfigReader YamlConfigReader::fromString(const std::string& yaml_text, std::string source) {
  auto impl = std::make_unique<Impl>();
  impl->source = std::move(source);
  impl->root = parseDocument(yaml_text, impl->source, true);
  return YamlConfigReader(std::move(impl));
}

const std::string& YamlConfigReader::source() const { return impl_->source; }

std::string YamlConfigReader::placeMessage(const std::string& message) const {
  const std::size_t colon = message.find(": ");
  const std::string field = message.substr(0, colon == std::string::npos ? 0 : colon);
  if (field.empty() || field.find(' ') != std::string::npos) return impl_->source + ": " + message;
  for (std::string path = field;;) {
    if (impl_->fromOverride(path)) return impl_->place(field, YAML::Mark::null_mark()) + message.substr(colon);
    const auto line = impl_->lines.find(path);
    if (line != impl_->lines.end()) return impl_->source + ":" + std::to_string(line->second) + ": " + message;
    if (path.empty() || path.back() != ']') break;
    path.erase(path.rfind('['));  // time.durations_s[1]: the line of time.durations_s
  }
  return impl_->source + ": " + message;
}

std::vector<std::string> YamlConfigReader::keysRead() const { return {impl_->visited.begin(), impl_->visited.end()}; }

void YamlConfigReader::applyOverrides(const std::vector<ConfigOverride>& overrides) {
  for (const ConfigOverride& override_value : overrides) {
    const std::vector<std::string> parts = splitPath(override_value.path);
    const Impl::SetKey key{override_value.path, override_value.origin.empty() ? override_value.path : override_value.origin};
    const std::string label = Impl::label(key);
    for (const std::string& part : parts)
      if (part.empty()) throw InputError(label + ": a key with an empty part");
    if (override_value.value.find_first_not_of(" \t") == std::string::npos) throw InputError(label + ": empty value");
    const YAML::Node value = parseDocument(override_value.value, label, false);
    setPath(impl_->root, parts, 0, value);
    impl_->overrides.push_back(key);
  }
}

void YamlConfigReader::finish() { impl_->checkUnknown(impl_->root, ""); }

void YamlConfigReader::field(std::string_view name, double& value, std::string_view) {
  impl_->present(name, [&](const YAML::Node& node) { value = impl_->number(node, name); });
}

void YamlConfigReader::field(std::string_view name, int& value, std::string_view) {
  impl_->present(name, [&](const YAML::Node& node) { value = impl_->whole<int>(node, name, "a whole number"); });
}

void YamlConfigReader::field(std::string_view name, std::uint64_t& value, std::string_view) {
  impl_->present(name, [&](const YAML::Node& node) {
    value = impl_->whole<std::uint64_t>(node, name, "a non-negative whole number");
  });
}

void YamlConfigReader::field(std::string_view name, bool& value, std::string_view) {
  impl_->present(name, [&](const YAML::Node& node) { value = impl_->scalar<bool>(node, name, "true or false"); });
}

void YamlConfigReader::field(std::string_view name, std::string& value, std::string_view) {
  impl_->present(name, [&](const YAML::Node& node) { value = impl_->scalar<std::string>(node, name, "a string"); });
}

void YamlConfigReader::field(std::string_view name, Eigen::Vector3d& value, std::string_view) {
  impl_->present(name, [&](const YAML::Node& node) {
    if (!node.IsSequence() || node.size() != 3)
      impl_->fail(node, name, "expected a list of 3 numbers [x, y, z], got " + scalarText(node));
    Eigen::Vector3d read;
    for (int i = 0; i < 3; ++i) read(i) = impl_->number(node[i], name);
    value = read;
  });
}

void YamlConfigReader::field(std::string_view name, std::vector<double>& value, std::string_view) {
  impl_->present(name, [&](const YAML::Node& node) {
    if (!node.IsSequence()) impl_->fail(node, name, "expected a list of numbers, got " + scalarText(node));
    std::vector<double> read;
    for (std::size_t i = 0; i < node.size(); ++i)
      read.push_back(impl_->number(node[i], std::string(name) + "[" + std::to_string(i) + "]"));
    value = std::move(read);
  });
}

void YamlConfigReader::field(std::string_view name, std::vector<Eigen::Vector3d>& value, std::string_view) {
  impl_->present(name, [&](const YAML::Node& node) {
    if (!node.IsSequence()) impl_->fail(node, name, "expected a list of [x, y, z] points, got " + scalarText(node));
    std::vector<Eigen::Vector3d> read;
    for (std::size_t i = 0; i < node.size(); ++i) {
      const std::string item = std::string(name) + "[" + std::to_string(i) + "]";
      const YAML::Node point = node[i];
      if (!point.IsSequence() || point.size() != 3)
        impl_->fail(point, item, "expected a list of 3 numbers [x, y, z], got " + scalarText(point));
      read.emplace_back(impl_->number(point[0], item), impl_->number(point[1], item), impl_->number(point[2], item));
    }
    value = std::move(read);
  });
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
    throw InputError(impl_->locate(path, item.Mark()) + ": " + path + ": expected a map of keys, got " + scalarText(item));
  if (!item.Mark().is_null() && !impl_->fromOverride(path)) impl_->lines[path] = item.Mark().line + 1;
  impl_->known[path];
  impl_->stack.push_back({item, path});
}

void YamlConfigReader::renamed(std::string_view old_name, std::string_view new_name) {
  const Impl::Frame& frame = impl_->stack.back();
  const std::string path = joinPath(frame.path, old_name);
  const std::string what = ": renamed to " + std::string(new_name);
  // Set by --set (the key or one below it): named by that --set.
  for (auto o = impl_->overrides.rbegin(); o != impl_->overrides.rend(); ++o)
    if (o->path == path || o->path.rfind(path + ".", 0) == 0) throw InputError(Impl::label(*o) + ": " + path + what);
  if (!frame.node.IsMap()) return;
  for (auto it = frame.node.begin(); it != frame.node.end(); ++it)  // the key's own line, not its value's
    if (it->first.IsScalar() && it->first.Scalar() == old_name)
      throw InputError(where(impl_->source, it->first.Mark()) + ": " + path + what);
}

void YamlConfigReader::leaveItem() { impl_->stack.pop_back(); }
void YamlConfigReader::leaveList() { impl_->stack.pop_back(); }

ConfigOverride parseConfigOverride(std::string_view text) {
  const std::size_t equals = text.find('=');
  if (equals == std::string_view::npos || equals == 0)
    throw InputError("--set: expected key=value, got '" + std::string(text) + "'");
  const std::string key(text.substr(0, equals));
  // One line each: a line break in a key would split the error naming it, one in a value
  // would be YAML's business (a second document, a block) that no option means.
  for (const auto& [what, part] : {std::pair{"key", std::string_view(key)}, std::pair{"value", text.substr(equals + 1)}})
    for (const char c : part)
      if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f)
        throw InputError("--set " + escapeControl(text) + ": the " + what + " holds a control character (shown escaped): " +
                         "keys and values are one line");
  return {key, std::string(text.substr(equals + 1)), key};
}

namespace {

// "on each axis" after a vector's range, "each" after a list's.
std::string rangeText(const Range& range, bool each_axis, bool each_item) {
  return range.text() + (each_axis ? " on each axis" : each_item ? " each" : "");
}

}  // namespace

bool Range::contains(double value) const {
  if (!std::isfinite(value)) return false;  // an open bound is a finite one
  if (zero_too && value == 0.0) return true;
  const bool above = low_open ? value > low : value >= low;
  const bool below = high_open ? value < high : value <= high;
  return above && below;  // false for NaN
}

// A bound as people write it: 1e-4 and 1e6 rather than 0.0001 and 1000000, otherwise as is.
static std::string boundText(double value) {
  const double magnitude = std::abs(value);
  if (magnitude > 0.0 && std::isfinite(magnitude) && (magnitude < 1e-3 || magnitude >= 1e5)) {
    const int exponent = static_cast<int>(std::floor(std::log10(magnitude) + 1e-12));
    const double mantissa = value / std::pow(10.0, exponent);
    if (std::abs(mantissa - std::round(mantissa)) < 1e-9)
      return formatNumber(std::round(mantissa)) + "e" + std::to_string(exponent);
  }
  return formatNumber(value);
}

std::string Range::text() const {
  if (symmetric) return "within +-" + boundText(high);
  std::string text;
  if (std::isinf(high) && std::isinf(low)) text = "finite";
  else if (std::isinf(high) && !std::isinf(low)) text = low_open ? "> " + boundText(low) : "at least " + boundText(low);
  else if (std::isinf(low) && !std::isinf(high)) text = high_open ? "< " + boundText(high) : "at most " + boundText(high);
  else
    text = std::string("in ") + (low_open ? "(" : "[") + boundText(low) + ", " + boundText(high) + (high_open ? ")" : "]");
  return zero_too ? "0 or " + text : text;
}

void ConfigChecker::declareRange(std::string_view name, const double* values, std::size_t count, RangeOf of,
                                 const Range& range) {
  for (std::size_t i = 0; i < count; ++i) {
    if (range.contains(values[i])) continue;
    const std::string field = of == RangeOf::kEachItem        ? path(name) + "[" + std::to_string(i) + "]"
                              : of == RangeOf::kEachPointAxis ? path(name) + "[" + std::to_string(i / 3) + "]"
                                                              : path(name);
    throw InputError(field + ": must be " +
                     rangeText(range, of == RangeOf::kEachAxis || of == RangeOf::kEachPointAxis, false) + ", got " +
                     formatNumber(values[i]));
  }
}

std::string ConfigChecker::path(std::string_view name) const {
  return paths_.empty() ? std::string(name) : joinPath(paths_.back(), name);
}

std::string ConfigChecker::inSection(std::string_view message) const {
  return paths_.empty() ? std::string(message) : paths_.back() + "." + std::string(message);
}

bool ConfigChecker::enterSection(std::string_view name, std::string_view) {
  paths_.push_back(path(name));
  return true;
}

int ConfigChecker::enterList(std::string_view name, std::string_view, int current_size) {
  paths_.push_back(path(name));
  return current_size;
}

void ConfigChecker::enterItem(int index) { paths_.push_back(paths_.back() + "[" + std::to_string(index) + "]"); }

void YamlConfigWriter::declareRange(std::string_view, const double*, std::size_t, RangeOf of, const Range& range) {
  range_ = of == RangeOf::kEachPointAxis ? range.text() + " on each axis of each point"
                                         : rangeText(range, of == RangeOf::kEachAxis, of == RangeOf::kEachItem);
}

void YamlConfigWriter::line(std::string_view name, const std::string& value, std::string_view doc) {
  std::string indent(2 * depth_, ' ');
  if (item_start_ && indent.size() >= 2) indent.replace(indent.size() - 2, 2, "- ");
  item_start_ = false;
  text_ += indent + std::string(name) + ": " + value;
  std::string comment(doc);
  if (!range_.empty()) comment += (comment.empty() ? "" : "; ") + range_;
  range_.clear();
  if (!comment.empty()) text_ += "  # " + comment;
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
  line(name, yamlString(value), doc);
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

void ConfigSchema::add(std::string_view name, const void* address, const std::type_info& type, std::string value,
                       std::string_view doc) {
  ConfigEntry entry;
  entry.path = path(name);
  entry.value = std::move(value);
  entry.doc = std::string(doc);
  entry.has_range = pending_range_;
  entry.range = range_;
  entry.address = address;
  entry.type = &type;
  pending_range_ = false;
  entries_.push_back(std::move(entry));
}

std::string ConfigSchema::path(std::string_view name) const {
  return paths_.empty() ? std::string(name) : joinPath(paths_.back(), name);
}

void ConfigSchema::declareRange(std::string_view, const double*, std::size_t, RangeOf, const Range& range) {
  pending_range_ = true;
  range_ = range;
}

// Each value as the YAML writer writes it: one writer, so that the two cannot differ.
template <class T>
static std::string asYaml(std::string_view name, T& value) {
  YamlConfigWriter writer;
  writer.field(name, value, "");
  const std::string text = writer.text();  // "name: value\n"
  return text.substr(name.size() + 2, text.size() - name.size() - 3);
}

void ConfigSchema::field(std::string_view name, double& value, std::string_view doc) {
  add(name, &value, typeid(value), asYaml(name, value), doc);
}
void ConfigSchema::field(std::string_view name, int& value, std::string_view doc) {
  add(name, &value, typeid(value), asYaml(name, value), doc);
}
void ConfigSchema::field(std::string_view name, std::uint64_t& value, std::string_view doc) {
  add(name, &value, typeid(value), asYaml(name, value), doc);
}
void ConfigSchema::field(std::string_view name, bool& value, std::string_view doc) {
  add(name, &value, typeid(value), asYaml(name, value), doc);
}
void ConfigSchema::field(std::string_view name, std::string& value, std::string_view doc) {
  add(name, &value, typeid(value), asYaml(name, value), doc);
}
void ConfigSchema::field(std::string_view name, Eigen::Vector3d& value, std::string_view doc) {
  add(name, &value, typeid(value), asYaml(name, value), doc);
}
void ConfigSchema::field(std::string_view name, std::vector<double>& value, std::string_view doc) {
  add(name, &value, typeid(value), asYaml(name, value), doc);
}
void ConfigSchema::field(std::string_view name, std::vector<Eigen::Vector3d>& value, std::string_view doc) {
  add(name, &value, typeid(value), asYaml(name, value), doc);
}

bool ConfigSchema::enterSection(std::string_view name, std::string_view doc) {
  add(name, container_, *container_type_, "", doc);
  entries_.back().container = true;
  paths_.push_back(path(name));
  return true;
}

int ConfigSchema::enterList(std::string_view name, std::string_view doc, int current_size) {
  add(name, container_, *container_type_, "", doc);
  entries_.back().container = true;
  paths_.push_back(path(name));
  return current_size;
}

void ConfigSchema::enterItem(int index) { paths_.push_back(paths_.back() + "[" + std::to_string(index) + "]"); }

std::string fieldPathAt(const std::vector<ConfigEntry>& schema, const void* config_begin, const void* member,
                        const std::type_info& type) {
  for (const ConfigEntry& entry : schema)
    if (entry.address == member && *entry.type == type) return entry.path;
  throw std::logic_error("fieldPath: the member at offset " +
                         std::to_string(static_cast<const char*>(member) - static_cast<const char*>(config_begin)) +
                         " is not a visited field");
}

void requireField(bool condition, std::string_view field, std::string_view requirement, double value) {
  if (!condition)
    throw InputError(std::string(field) + ": must be " + std::string(requirement) + ", got " + formatNumber(value));
}

void requireEach(const Eigen::Vector3d& value, double low, double high, std::string_view field, std::string_view range) {
  for (int i = 0; i < 3; ++i) requireField(value(i) >= low && value(i) <= high, field, range, value(i));
}

std::string yamlQuoted(const std::string& text) {
  std::string quoted = "\"";
  for (const char c : text) {
    if (c == '"' || c == '\\') quoted += '\\';
    quoted += c;
  }
  return quoted + "\"";
}

}  // namespace coni
