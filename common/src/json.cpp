#include "coni/common/json.hpp"

#include <cmath>
#include <cstdio>

#include "coni/common/error.hpp"

namespace coni {

std::string jsonQuote(std::string_view text) {
  std::string out = "\"";
  for (const char c : text) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buffer[8];
          std::snprintf(buffer, sizeof buffer, "\\u%04x", c);
          out += buffer;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

void JsonWriter::prefix(std::string_view key) {
  if (need_comma_) text_ += ",";
  if (!key.empty()) text_ += jsonQuote(key) + ":";
  need_comma_ = true;
}

JsonWriter& JsonWriter::beginObject(std::string_view key) {
  prefix(key);
  text_ += "{";
  need_comma_ = false;
  return *this;
}
JsonWriter& JsonWriter::endObject() {
  text_ += "}";
  need_comma_ = true;
  return *this;
}
JsonWriter& JsonWriter::beginArray(std::string_view key) {
  prefix(key);
  text_ += "[";
  need_comma_ = false;
  return *this;
}
JsonWriter& JsonWriter::endArray() {
  text_ += "]";
  need_comma_ = true;
  return *this;
}
JsonWriter& JsonWriter::value(std::string_view key, double number) {
  prefix(key);
  text_ += std::isfinite(number) ? formatNumber(number) : "null";
  return *this;
}
JsonWriter& JsonWriter::value(std::string_view key, std::int64_t number) {
  prefix(key);
  text_ += std::to_string(number);
  return *this;
}
JsonWriter& JsonWriter::value(std::string_view key, std::uint64_t number) {
  prefix(key);
  text_ += std::to_string(number);
  return *this;
}
JsonWriter& JsonWriter::null(std::string_view key) {
  prefix(key);
  text_ += "null";
  return *this;
}
JsonWriter& JsonWriter::value(std::string_view key, bool flag) {
  prefix(key);
  text_ += flag ? "true" : "false";
  return *this;
}
JsonWriter& JsonWriter::value(std::string_view key, std::string_view text) {
  prefix(key);
  text_ += jsonQuote(text);
  return *this;
}

}  // namespace coni
