// The docs' tables of keys against the declarations: a table row that names a key and gives
// its default (or a preset's or a vehicle's value) and its range must say what visit()
// declares, so that the docs cannot drift from the code. Values compare exactly: a documented
// value is the declared value's text, and any other number is drift.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "coni/common/config.hpp"
#include "coni/geometry/scene.hpp"
#include "coni/onboard/onboard_config.hpp"
#include "coni/study/sweep_spec.hpp"
#include "coni/trajectories/spec.hpp"
#include "coni/vehicles/vehicle.hpp"

namespace coni {
namespace {

std::string trim(const std::string& text) {
  const auto begin = text.find_first_not_of(" \t");
  if (begin == std::string::npos) return "";
  return text.substr(begin, text.find_last_not_of(" \t") - begin + 1);
}

struct DocTable {
  std::vector<std::string> header;
  struct Row {
    int line = 0;
    std::vector<std::string> cells;
  };
  std::vector<Row> rows;
  int column(const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return static_cast<int>(i);
    return -1;
  }
};

// A Markdown table row's cells; "\|" is a bar inside a cell.
std::vector<std::string> cellsOf(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  for (std::size_t i = 1; i < line.size(); ++i) {
    if (line[i] == '\\' && i + 1 < line.size() && line[i + 1] == '|') {
      cell += '|';
      ++i;
    } else if (line[i] == '|') {
      cells.push_back(trim(cell));
      cell.clear();
    } else {
      cell += line[i];
    }
  }
  return cells;
}

std::vector<DocTable> tablesOf(const std::string& doc) {
  std::ifstream in(std::string(CONI_SOURCE_DIR) + "/docs/" + doc);
  EXPECT_TRUE(in.good()) << doc;
  std::vector<DocTable> tables;
  std::string line;
  bool in_table = false;
  for (int number = 1; std::getline(in, line); ++number) {
    if (line.rfind("|", 0) != 0) {
      in_table = false;
      continue;
    }
    if (!in_table) {
      tables.push_back({cellsOf(line), {}});
      in_table = true;
    } else if (line.rfind("| ---", 0) != 0) {
      tables.back().rows.push_back({number, cellsOf(line)});
    }
  }
  return tables;
}

// The keys a row's first cell names: `a.b`, then `.c` (a.c) or `d` (a.d); keys inside
// parentheses, wildcards (`estimator.*`) and options (`--v`) are mentions, not keys.
std::vector<std::string> keysOf(const std::string& cell) {
  std::vector<std::string> keys;
  int depth = 0;
  for (std::size_t i = 0; i < cell.size(); ++i) {
    if (cell[i] == '(') ++depth;
    if (cell[i] == ')') --depth;
    if (cell[i] != '`') continue;
    const std::size_t end = cell.find('`', i + 1);
    if (end == std::string::npos) break;
    const std::string token = cell.substr(i + 1, end - i - 1);
    i = end;
    if (depth > 0 || token.find('*') != std::string::npos || token.rfind("-", 0) == 0) continue;
    std::string key = token;
    if (!keys.empty()) {
      const std::string& previous = keys.back();
      const std::size_t dot = previous.rfind('.');
      if (token.front() == '.') key = previous.substr(0, dot == std::string::npos ? 0 : dot) + token;
      else if (token.find('.') == std::string::npos && dot != std::string::npos) key = previous.substr(0, dot + 1) + token;
    }
    if (!key.empty() && key.front() == '.') key.erase(0, 1);
    keys.push_back(key);
  }
  return keys;
}

std::map<std::string, ConfigEntry> byPath(const std::vector<ConfigEntry>& schema) {
  std::map<std::string, ConfigEntry> entries;
  for (const ConfigEntry& entry : schema) entries[entry.path] = entry;
  return entries;
}

// The ranges a key declares: its own, or for a section without one (a sweep axis: from, to,
// values) those of the fields directly in it, which a doc gives as one range.
std::vector<Range> declaredRanges(const std::map<std::string, ConfigEntry>& declared, const std::string& key) {
  const ConfigEntry& entry = declared.at(key);
  if (entry.has_range) return {entry.range};
  std::vector<Range> ranges;
  if (!entry.container) return ranges;
  for (const auto& [path, child] : declared)
    if (path.rfind(key + ".", 0) == 0 && path.find('.', key.size() + 1) == std::string::npos && child.has_range)
      ranges.push_back(child.range);
  return ranges;
}

// "(a, b), c" -> {"(a, b)", "c"}: split at the commas outside brackets.
std::vector<std::string> topLevelParts(const std::string& text) {
  std::vector<std::string> parts;
  std::string part;
  int depth = 0;
  for (const char c : text) {
    if (c == '(' || c == '[') ++depth;
    if (c == ')' || c == ']') --depth;
    if (c == ',' && depth == 0) {
      parts.push_back(trim(part));
      part.clear();
    } else {
      part += c;
    }
  }
  parts.push_back(trim(part));
  return parts;
}

// The numbers of "0.5", "(1, 2, 3)" or "[1, 2, 3]"; false when the text is not such.
bool numbersOf(std::string text, std::vector<double>& numbers) {
  numbers.clear();
  if (!text.empty() && (text.front() == '(' || text.front() == '[')) {
    const char close = text.front() == '(' ? ')' : ']';
    if (text.back() != close) return false;
    text = text.substr(1, text.size() - 2);
    if (trim(text).empty()) return true;
  }
  for (const std::string& part : topLevelParts(text)) {
    char* end = nullptr;
    const double value = std::strtod(part.c_str(), &end);
    if (part.empty() || end != part.c_str() + part.size()) return false;
    numbers.push_back(value);
  }
  return true;
}

// A value cell without its remarks: backticks gone, a trailing "(words)" gone; empty when the
// cell holds no value (blank, a remark only, "the same", "see below", "(required)").
std::string valueOf(std::string cell) {
  std::string text;
  for (const char c : cell)
    if (c != '`') text += c;
  static const std::regex remark(R"(\s*\([^()]*[A-Za-z][^()]*\)\s*$)");
  text = trim(std::regex_replace(text, remark, ""));
  if (text == "the same" || text == "see below") return "";
  return text;
}

// Whether a documented value equals the declared one (the YAML writer's text of it).
bool sameValue(const std::string& documented, const std::string& declared) {
  std::vector<double> doc_numbers, declared_numbers;
  if (numbersOf(documented, doc_numbers) && numbersOf(declared, declared_numbers)) {
    if (doc_numbers.size() == 1 && declared_numbers.size() > 1)  // "0" for [0, 0, 0]
      doc_numbers.assign(declared_numbers.size(), doc_numbers.front());
    return doc_numbers == declared_numbers;
  }
  return documented == declared;
}

struct DocRange {
  bool found = false;
  Range range;
};

// The first interval a cell writes ("[0.01, 100]", "(0, 1e6]", "0 (none) or (9.81, 100]",
// "at least 0"), as a Range to compare with the declared one.
const std::regex& intervalPattern() {
  static const std::regex interval(R"((0(?: \(none\))? or )?([\[(])\s*(-?[0-9.]+(?:e[-+]?[0-9]+)?)\s*,\s*(-?[0-9.]+(?:e[-+]?[0-9]+)?)\s*([\])]))");
  return interval;
}

DocRange rangeFrom(const std::smatch& match) {
  DocRange doc;
  doc.found = true;
  doc.range.zero_too = match[1].matched;
  doc.range.low_open = match[2] == "(";
  doc.range.low = std::strtod(match[3].str().c_str(), nullptr);
  doc.range.high = std::strtod(match[4].str().c_str(), nullptr);
  doc.range.high_open = match[5] == ")";
  return doc;
}

DocRange rangeOf(const std::string& cell) {
  std::smatch match;
  if (!std::regex_search(cell, match, intervalPattern())) return {};
  return rangeFrom(match);
}

// Every interval a cell writes, in order: a row of several keys may give one for each.
std::vector<DocRange> rangesOf(const std::string& cell) {
  std::vector<DocRange> ranges;
  for (auto it = std::sregex_iterator(cell.begin(), cell.end(), intervalPattern()); it != std::sregex_iterator(); ++it)
    ranges.push_back(rangeFrom(*it));
  return ranges;
}

bool sameRange(const Range& doc, const Range& declared) {
  return doc.low == declared.low && doc.high == declared.high && doc.low_open == declared.low_open &&
         doc.high_open == declared.high_open && doc.zero_too == declared.zero_too;
}

struct ValueColumn {
  std::string column;                    // the header's name: "default", "baseline", "paper"
  std::map<std::string, ConfigEntry> entries;  // the config whose values the column shows
};

struct TableCheck {
  std::string doc;
  std::vector<ConfigEntry> schema;  // the declaration: paths and ranges
  std::vector<ValueColumn> values;
  std::string range_column;         // a column of ranges ("range"), or none
  bool every_range = true;          // false: a prose column that gives some ranges (each must be the declared one)
  // Fields whose documented range is a rule of validate() (a relation, or one that holds only
  // with another field's value), not a declared range: field -> why.
  std::map<std::string, std::string> rules;
};

// Checks every row of every table of `check.doc` whose header has the check's columns;
// returns how many keys it compared.
int checkTables(const TableCheck& check) {
  const std::map<std::string, ConfigEntry> declared = byPath(check.schema);
  int compared = 0;
  for (const DocTable& table : tablesOf(check.doc)) {
    if (table.header.empty() || table.header[0] != "key") continue;
    std::vector<std::pair<int, const ValueColumn*>> columns;
    for (const ValueColumn& values : check.values)
      if (table.column(values.column) >= 0) columns.push_back({table.column(values.column), &values});
    const int range_column = check.range_column.empty() ? -1 : table.column(check.range_column);
    if (columns.empty() && range_column < 0) continue;
    for (const DocTable::Row& row : table.rows) {
      const std::string where = "docs/" + check.doc + ":" + std::to_string(row.line);
      const std::vector<std::string> keys = keysOf(row.cells.at(0));
      for (const std::string& key : keys) {
        EXPECT_TRUE(declared.count(key)) << where << ": `" << key << "` is no declared key";
        if (!declared.count(key)) continue;
        ++compared;
        if (range_column >= 0 && static_cast<std::size_t>(range_column) < row.cells.size()) {
          const std::vector<Range> ranges = declaredRanges(declared, key);
          // One range for the row, or one for each of its keys, in order.
          const std::vector<DocRange> docs = rangesOf(row.cells[static_cast<std::size_t>(range_column)]);
          const std::size_t k = static_cast<std::size_t>(&key - keys.data());
          const DocRange doc = docs.size() == keys.size() && keys.size() > 1 ? docs[k] : docs.empty() ? DocRange{} : docs.front();
          if (!ranges.empty() && (doc.found || check.every_range)) {
            EXPECT_TRUE(doc.found) << where << ": " << key << ": declared " << ranges.front().text() << ", the docs give none";
            for (const Range& range : ranges)
              if (doc.found) {
                EXPECT_TRUE(sameRange(doc.range, range))
                    << where << ": " << key << ": the docs say " << doc.range.text() << ", the declaration " << range.text();
              }
          } else if (doc.found) {
            EXPECT_TRUE(check.rules.count(key))
                << where << ": " << key << ": the docs give " << doc.range.text() << ", the declaration no range";
          }
        }
      }
      for (const auto& [index, values] : columns) {
        if (static_cast<std::size_t>(index) >= row.cells.size()) continue;
        const std::string value = valueOf(row.cells[static_cast<std::size_t>(index)]);
        if (value.empty() || keys.empty()) continue;
        const std::vector<std::string> parts = topLevelParts(value);
        if (parts.size() != 1 && parts.size() != keys.size()) {
          ADD_FAILURE() << where << ": " << values->column << ": " << parts.size() << " values for " << keys.size() << " keys";
          continue;
        }
        for (std::size_t k = 0; k < keys.size(); ++k) {
          const auto entry = values->entries.find(keys[k]);
          if (entry == values->entries.end()) continue;  // named above
          const std::string& part = parts.size() == 1 ? parts[0] : parts[k];
          EXPECT_TRUE(sameValue(part, entry->second.value))
              << where << ": " << keys[k] << ": the " << values->column << " column says " << part << ", the declaration "
              << entry->second.value;
        }
      }
    }
  }
  return compared;
}

TEST(ConfigDocs, TheTrajectorySpecTableSaysTheDeclaredDefaultsAndRanges) {
  const trajectories::TrajectorySpec defaults;
  TableCheck check{"trajectory-spec.md", configSchema(defaults), {{"default", byPath(configSchema(defaults))}}, "range", true, {}};
  check.rules = {{"time.total_s", "read only in time.mode total"}};
  // Every field of the spec has its row (25 keys as the table lists them).
  EXPECT_GE(checkTables(check), 25);
}

TEST(ConfigDocs, TheControllerTableSaysEachPresetsValues) {
  const onboard::OnboardConfig defaults;  // named: GCC 12 warns falsely on a temporary
  TableCheck check{"onboard.md", configSchema(defaults),
                   {{"default", byPath(configSchema(onboard::controllerPreset("default")))},
                    {"baseline", byPath(configSchema(onboard::controllerPreset("baseline")))}},
                   "",
                   true,
                   {}};
  EXPECT_GE(checkTables(check), 10);
}

TEST(ConfigDocs, TheVehicleTableSaysEachShippedVehiclesValues) {
  const vehicles::VehicleDescription defaults;
  TableCheck check{"vehicle-description.md", configSchema(defaults),
                   {{"paper", byPath(configSchema(vehicles::loadVehicle("paper")))},
                    {"realistic", byPath(configSchema(vehicles::loadVehicle("realistic")))}},
                   "meaning",
                   false,
                   {}};
  EXPECT_GE(checkTables(check), 15);
}

// Ranges in a doc's prose: "`key` in [a, b]", "`key` values in (a, b]", "every `key` coordinate
// within X": each must be what `key` declares. A key names the schema's fields whose path ends
// with it (list items' indices dropped: `inner_diameter_m` is rings[].inner_diameter_m); a
// key that names none is an error. Returns how many it compared.
int checkProseRanges(const std::string& doc, const std::vector<ConfigEntry>& schema) {
  std::ifstream in(std::string(CONI_SOURCE_DIR) + "/docs/" + doc);
  EXPECT_TRUE(in.good()) << doc;
  std::stringstream buffer;
  buffer << in.rdbuf();
  std::string text = buffer.str();
  // By path without list indices; a key given bare names a list item's field (`size_m`:
  // boxes[].size_m), not a section's (body.size_m is written whole).
  std::map<std::string, ConfigEntry> declared;
  for (const ConfigEntry& entry : schema) declared[std::regex_replace(entry.path, std::regex(R"(\[[0-9]*\])"), "")] = entry;
  static const std::regex prose(
      R"(`([A-Za-z_][A-Za-z0-9_.]*)`(?: [a-z]+){0,2} (?:(0 or )?in ([\[(])\s*(-?[0-9.]+(?:e[-+]?[0-9]+)?)\s*,\s*(-?[0-9.]+(?:e[-+]?[0-9]+)?)\s*([\])])|within (?:\+-)?([0-9.]+(?:e[-+]?[0-9]+)?)))");
  std::string flat = text;
  std::replace(flat.begin(), flat.end(), '\n', ' ');  // a range may run over a line break
  int compared = 0;
  for (auto it = std::sregex_iterator(flat.begin(), flat.end(), prose); it != std::sregex_iterator(); ++it) {
    const std::smatch& match = *it;
    const std::string where = "docs/" + doc + ":" + std::to_string(1 + std::count(text.begin(), text.begin() + match.position(0), '\n'));
    const std::string key = match[1];
    DocRange written;
    written.found = true;
    if (match[7].matched) {
      written.range = Range::within(std::strtod(match[7].str().c_str(), nullptr));
    } else {
      written.range.zero_too = match[2].matched;
      written.range.low_open = match[3] == "(";
      written.range.low = std::strtod(match[4].str().c_str(), nullptr);
      written.range.high = std::strtod(match[5].str().c_str(), nullptr);
      written.range.high_open = match[6] == ")";
    }
    int named = 0;
    for (const auto& [path, entry] : declared) {
      const std::string item_end = "]." + key;  // the key is a list item's own field
      const bool item_field = entry.path.size() > item_end.size() &&
                              entry.path.compare(entry.path.size() - item_end.size(), std::string::npos, item_end) == 0;
      if (path != key && !item_field) continue;
      ++named;
      for (const Range& range : declaredRanges(declared, path)) {
        ++compared;
        EXPECT_TRUE(sameRange(written.range, range))
            << where << ": " << path << ": the docs say " << written.range.text() << ", the declaration " << range.text();
      }
    }
    EXPECT_GT(named, 0) << where << ": `" << key << "` is no declared key";
  }
  return compared;
}

TEST(ConfigDocs, TheSceneRangesInProseAreTheDeclaredOnes) {
  geometry::Scene scene;  // one ring and one box, so that their fields are in the schema
  scene.rings.emplace_back();
  scene.boxes.emplace_back();
  // inner_diameter_m, tube_thickness_m, size_m (boxes and body), rotation_N_rad, margin_m,
  // centre_N_m (rings and boxes), normal_N.
  EXPECT_GE(checkProseRanges("scene.md", configSchema(scene)), 9);
}

TEST(ConfigDocs, TheSweepSpecTableSaysTheDeclaredRanges) {
  const study::SweepSpec defaults;
  TableCheck check{"sweeps.md", configSchema(defaults), {}, "meaning", false, {}};
  // Every key of the table (16), the grid axes' three ranges, seeds, duration_s and
  // fail_above_m compared with their declarations.
  EXPECT_GE(checkTables(check), 16);
}

// The parsing the checks above rest on: a drifted value or range is seen.
TEST(ConfigDocs, ADriftedValueOrRangeIsSeen) {
  EXPECT_TRUE(sameValue("0", "[0, 0, 0]"));
  EXPECT_TRUE(sameValue("(0.544, 0.386, 0)", "[0.544, 0.386, 0]"));
  EXPECT_FALSE(sameValue("20", "19.9"));
  EXPECT_FALSE(sameValue("(20, 20, 8)", "[20, 20, 7]"));
  EXPECT_TRUE(sameValue("frame-filter", "frame-filter"));
  EXPECT_EQ(valueOf("2 (the controller's)"), "2");
  EXPECT_EQ(valueOf("(off with the estimator)"), "");
  EXPECT_EQ(keysOf("`start.velocity`, `.acceleration`, `goal.velocity`"),
            (std::vector<std::string>{"start.velocity", "start.acceleration", "goal.velocity"}));
  EXPECT_EQ(keysOf("`limits.max_speed_mps`, `max_accel_mps2`"),
            (std::vector<std::string>{"limits.max_speed_mps", "limits.max_accel_mps2"}));
  EXPECT_EQ(keysOf("`vz_bound.enabled` (`max_mps`, `weight`)"), std::vector<std::string>{"vz_bound.enabled"});
  const DocRange limit = rangeOf("0 (none) or [0.01, 100]");
  ASSERT_TRUE(limit.found);
  EXPECT_TRUE(sameRange(limit.range, Range::closed(0.01, 100.0).orZero()));
  EXPECT_FALSE(sameRange(limit.range, Range::closed(0.01, 100.0)));
  const DocRange open = rangeOf("(0, 1e6]");
  ASSERT_TRUE(open.found);
  EXPECT_TRUE(sameRange(open.range, Range::openLow(0.0, 1e6)));
  EXPECT_TRUE(sameRange(rangeOf("each coordinate in [-1000, 1000] m").range, Range::within(1000.0)));
  EXPECT_FALSE(rangeOf("optimise, fixed, total").found);
}

}  // namespace
}  // namespace coni
