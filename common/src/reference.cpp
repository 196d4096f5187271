#include "coni/common/reference.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <set>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "coni/common/csv.hpp"
#include "coni/common/error.hpp"
#include "coni/common/files.hpp"
#include "quoted.hpp"

namespace coni {
namespace {

constexpr int kColumns = 18;
// Read-time ranges (docs/reference-format.md): beyond them a file is not a physical
// trajectory, and the checks and clearance computations downstream are not sized for it.
constexpr double kMaxTime_s = 1e5, kMaxPosition_m = 1e4, kMaxSpeed_mps = 1e3, kMaxAccel_mps2 = 1e3, kMaxThrust_mps2 = 1e3,
                 kMaxRate_radps = 1e3;
constexpr std::size_t kMaxRows = 1000000;
constexpr std::uintmax_t kMaxFileBytes = 512ull << 20;

void requireHeaderLine(const std::string& text, const char* key) {
  for (char c : text)
    if (static_cast<unsigned char>(c) < 0x20 && c != '\t')
      throw InputError(std::string("reference ") + key + ": contains a control character (a line break?): a header holds one line");
}

// What formatReference refuses to write, the reader refuses to read: an escaped line break
// or other control character decodes into a value that a header line cannot hold.
void requireOneLine(const std::string& decoded, const std::string& where, const std::string& key) {
  for (char c : decoded)
    if (static_cast<unsigned char>(c) < 0x20 && c != '\t')
      throw InputError(where + ": " + key + ": holds a control character (a line break?): a header holds one line");
}

std::string trim(const std::string& text) {
  const auto begin = text.find_first_not_of(" \t\r");
  if (begin == std::string::npos) return "";
  return text.substr(begin, text.find_last_not_of(" \t\r") - begin + 1);
}

double parseNumber(const std::string& text, const std::string& where, const std::string& what) {
  double value = 0.0;
  const std::string clean = trim(text);
  const auto result = std::from_chars(clean.data(), clean.data() + clean.size(), value);
  if (!clean.empty() && result.ec == std::errc::result_out_of_range && result.ptr == clean.data() + clean.size())
    throw InputError(where + ": " + what + ": out of the range of a double, got '" + clean + "'");
  if (clean.empty() || result.ec != std::errc() || result.ptr != clean.data() + clean.size())
    throw InputError(where + ": " + what + ": expected a number, got '" + clean + "'");
  if (!std::isfinite(value)) throw InputError(where + ": " + what + ": value is not finite ('" + clean + "')");
  return value;
}

// A header value is written as it is when it reads back the same, else double-quoted with
// escapes (\\ \" \n \r \t \xHH), so that a name with a newline stays on its line.
std::string headerValue(const std::string& text) {
  bool plain = text.empty() || (text.front() != '"' && text.front() != ' ' && text.back() != ' ');
  for (const char c : text)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) plain = false;
  if (plain) return text;
  return detail::doubleQuoted(text);
}

int hexDigit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

// The inverse of headerValue (the line is already trimmed).
std::string readHeaderValue(const std::string& value, const std::string& where, const std::string& key) {
  if (value.empty() || value.front() != '"') return value;
  auto bad = [&](const std::string& what) { return InputError(where + ": " + key + ": " + what + " in the quoted value"); };
  std::string text;
  for (std::size_t i = 1; i < value.size(); ++i) {
    const char c = value[i];
    if (c == '"') {
      if (i + 1 != value.size()) throw bad("text after the closing quote");
      return text;
    }
    if (c != '\\') {
      text += c;
      continue;
    }
    if (++i >= value.size()) break;
    switch (value[i]) {
      case '"': text += '"'; break;
      case '\\': text += '\\'; break;
      case 'n': text += '\n'; break;
      case 'r': text += '\r'; break;
      case 't': text += '\t'; break;
      case 'x': {
        const int high = i + 1 < value.size() ? hexDigit(value[i + 1]) : -1;
        const int low = i + 2 < value.size() ? hexDigit(value[i + 2]) : -1;
        if (high < 0 || low < 0) throw bad("a \\x escape without two hex digits");
        text += static_cast<char>(high * 16 + low);
        i += 2;
        break;
      }
      default: throw bad(std::string("an unknown escape '\\") + value[i] + "'");
    }
  }
  throw bad("no closing quote");
}

}  // namespace

std::string formatReference(const Reference& r) {
  requireHeaderLine(r.name, "name");
  requireHeaderLine(r.spec, "spec");
  std::string out;
  out += std::string("# format: ") + kReferenceFormat + "\n";
  out += "# name: " + headerValue(r.name) + "\n";
  out += "# frame: N\n";
  out += "# sample_step_s: " + formatNumber(r.sample_step_s) + "\n";
  out += std::string("# periodic: ") + (r.periodic ? "true" : "false") + "\n";
  out += "# duration_s: " + formatNumber(r.duration_s) + "\n";
  out += "# max_speed_mps: " + formatNumber(r.max_speed_mps) + "\n";
  out += "# max_accel_mps2: " + formatNumber(r.max_accel_mps2) + "\n";
  out += "# spec: " + headerValue(r.spec) + "\n";
  out += std::string(kReferenceColumns) + "\n";
  for (const ReferenceSample& s : r.samples) {
    const double values[kColumns] = {s.t_s, s.p_N_m.x(), s.p_N_m.y(), s.p_N_m.z(), s.v_N_mps.x(), s.v_N_mps.y(),
                                     s.v_N_mps.z(), s.q_NB.w(), s.q_NB.x(), s.q_NB.y(), s.q_NB.z(), s.a_N_mps2.x(),
                                     s.a_N_mps2.y(), s.a_N_mps2.z(), s.thrust_mps2, s.rate_B_radps.x(),
                                     s.rate_B_radps.y(), s.rate_B_radps.z()};
    for (int i = 0; i < kColumns; ++i) {
      if (i > 0) out += ',';
      out += formatNumber(values[i]);
    }
    out += '\n';
  }
  return out;
}

void writeReference(const std::string& path, const Reference& reference) {
  writeFileAtomically(path, formatReference(reference));
}

Reference readReference(const std::string& path) {
  return parseReference(readInputFile(path, static_cast<std::size_t>(kMaxFileBytes)), path);
}

Reference parseReference(const std::string& text, const std::string& source) {
  Reference reference;
  bool have_format = false, have_frame = false, have_step = false, have_periodic = false, have_duration = false,
       have_columns = false;
  std::set<std::string> header_keys;
  std::vector<std::string_view> fields;
  std::size_t position = 0;
  long line_number = 0;
  while (position < text.size()) {
    ++line_number;
    const std::size_t end = text.find('\n', position);
    const std::string where = source + ":" + std::to_string(line_number);
    if (end == std::string::npos)
      throw InputError(where + ": the last line has no line end: the file was cut off mid-row");
    const std::string line = trim(text.substr(position, end - position));
    position = end + 1;
    if (line.empty()) continue;
    if (line[0] == '#') {
      if (have_columns) throw InputError(where + ": a '#' line after the column header");
      const std::size_t colon = line.find(':');
      if (colon == std::string::npos) continue;  // a free comment
      const std::string key = trim(line.substr(1, colon - 1)), value = trim(line.substr(colon + 1));
      if (!header_keys.insert(key).second) throw InputError(where + ": header key '" + key + "' given twice");
      if (key == "format") {
        if (value != kReferenceFormat)
          throw InputError(where + ": format: expected '" + kReferenceFormat + "', got '" + value + "'");
        have_format = true;
      } else if (!have_format) {
        throw InputError(where + ": the first header line must be '# format: " + kReferenceFormat + "'");
      } else if (key == "name") {
        reference.name = readHeaderValue(value, where, key);
        requireOneLine(reference.name, where, key);
      } else if (key == "frame") {
        if (value != "N") throw InputError(where + ": frame: expected 'N' (the target frame), got '" + value + "'");
        have_frame = true;
      } else if (key == "sample_step_s") {
        reference.sample_step_s = parseNumber(value, where, "sample_step_s");
        if (!(reference.sample_step_s > 0.0 && reference.sample_step_s <= 100.0))
          throw InputError(where + ": sample_step_s: must be in (0, 100], got " + value);
        have_step = true;
      } else if (key == "periodic") {
        if (value != "true" && value != "false")
          throw InputError(where + ": periodic: expected true or false, got '" + value + "'");
        reference.periodic = value == "true";
        have_periodic = true;
      } else if (key == "duration_s") {
        reference.duration_s = parseNumber(value, where, "duration_s");
        if (!(reference.duration_s >= 0.0 && reference.duration_s <= kMaxTime_s))
          throw InputError(where + ": duration_s: must be in [0, " + formatNumber(kMaxTime_s) + "], got " + value);
        have_duration = true;
      } else if (key == "max_speed_mps") {
        reference.max_speed_mps = parseNumber(value, where, "max_speed_mps");
        if (!(reference.max_speed_mps >= 0.0 && reference.max_speed_mps <= kMaxSpeed_mps))
          throw InputError(where + ": max_speed_mps: must be in [0, " + formatNumber(kMaxSpeed_mps) + "], got " + value);
      } else if (key == "max_accel_mps2") {
        reference.max_accel_mps2 = parseNumber(value, where, "max_accel_mps2");
        if (!(reference.max_accel_mps2 >= 0.0 && reference.max_accel_mps2 <= kMaxAccel_mps2))
          throw InputError(where + ": max_accel_mps2: must be in [0, " + formatNumber(kMaxAccel_mps2) + "], got " + value);
      } else if (key == "spec") {
        reference.spec = readHeaderValue(value, where, key);
        requireOneLine(reference.spec, where, key);
      } else {
        throw InputError(where + ": unknown header key '" + key + "'");
      }
      continue;
    }
    if (!have_columns) {
      if (!have_format) throw InputError(where + ": the first header line must be '# format: " + kReferenceFormat + "'");
      const char* missing = !have_frame ? "frame" : !have_step ? "sample_step_s" : !have_periodic ? "periodic"
                          : !have_duration ? "duration_s" : nullptr;
      if (missing) throw InputError(where + ": header line '# " + std::string(missing) + ": ...' is missing");
      std::string columns = line;
      columns.erase(std::remove(columns.begin(), columns.end(), ' '), columns.end());
      if (columns != kReferenceColumns)
        throw InputError(where + ": columns: expected '" + kReferenceColumns + "', got '" + line + "'");
      have_columns = true;
      continue;
    }
    double values[kColumns];
    splitCsvFields(line, fields);
    const int count = static_cast<int>(fields.size());
    for (int i = 0; i < std::min(count, kColumns); ++i)
      values[i] = parseNumber(std::string(fields[static_cast<std::size_t>(i)]), where, std::string("column ") + std::to_string(i + 1));
    if (count != kColumns)
      throw InputError(where + ": expected " + std::to_string(kColumns) + " values, got " + std::to_string(count));
    if (reference.samples.size() >= kMaxRows)
      throw InputError(where + ": more than " + std::to_string(kMaxRows) + " samples, above the reference budget");
    // Physical ranges: each column's magnitude, named by the column.
    static const char* const kNames[kColumns] = {"t", "px", "py", "pz", "vx", "vy", "vz", "qw", "qx", "qy", "qz",
                                                 "ax", "ay", "az", "T", "wx", "wy", "wz"};
    for (int i = 0; i < kColumns; ++i) {
      if (i >= 7 && i <= 10) continue;  // the quaternion: its norm is checked below
      const double bound = i == 0 ? kMaxTime_s : i <= 3 ? kMaxPosition_m : i <= 6 ? kMaxSpeed_mps : i <= 13 ? kMaxAccel_mps2 : i == 14 ? kMaxThrust_mps2 : kMaxRate_radps;
      const bool ok = (i == 0 || i == 14) ? values[i] >= 0.0 && values[i] <= bound : std::abs(values[i]) <= bound;
      if (!ok)
        throw InputError(where + ": " + kNames[i] + ": " + formatNumber(values[i]) + " is outside its range " +
                         ((i == 0 || i == 14) ? "[0, " : "[-" + formatNumber(bound) + ", ") + formatNumber(bound) + "]");
    }
    ReferenceSample s;
    s.t_s = values[0];
    s.p_N_m = {values[1], values[2], values[3]};
    s.v_N_mps = {values[4], values[5], values[6]};
    s.q_NB = Eigen::Quaterniond(values[7], values[8], values[9], values[10]);
    s.a_N_mps2 = {values[11], values[12], values[13]};
    s.thrust_mps2 = values[14];
    s.rate_B_radps = {values[15], values[16], values[17]};
    if (std::abs(s.q_NB.norm() - 1.0) > 1e-6)
      throw InputError(where + ": quaternion (qw, qx, qy, qz) has norm " + formatNumber(s.q_NB.norm()) + ", expected 1");
    if (!reference.samples.empty() && !(s.t_s > reference.samples.back().t_s))
      throw InputError(where + ": t: " + formatNumber(s.t_s) + " does not increase (previous " +
                       formatNumber(reference.samples.back().t_s) + ")");
    reference.samples.push_back(s);
  }
  if (!have_columns) throw InputError(source + ": no column header: not a reference file");
  if (reference.samples.empty()) throw InputError(source + ": no samples");
  if (reference.samples.front().t_s != 0.0)
    throw InputError(source + ": t: the first sample must be at 0, got " + formatNumber(reference.samples.front().t_s));
  const double last = reference.samples.back().t_s;
  if (reference.periodic ? !(last < reference.duration_s) : std::abs(last - reference.duration_s) > 1e-9)
    throw InputError(source + ": duration_s: " + formatNumber(reference.duration_s) + " does not fit the last sample at t = " +
                     formatNumber(last));
  return reference;
}

}  // namespace coni
