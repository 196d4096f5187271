#include "coni/common/json.hpp"

#include <cmath>
#include <cstdio>

#include "coni/common/error.hpp"

// Written by hand, not through nlohmann-json (which reads JSON back, json_read.cpp): every
// output's bytes are this text, and nlohmann's serializer cannot be set to write it. It prints
// the double 1 as 1.0 and -0 as -0.0 (here std::to_chars: 1, -0), \b \f \r as short escapes
// (here \u0008 \u000c \u000d), and a bad UTF-8 sequence as one raw U+FFFD or an exception (here
// \ufffd for each byte). Its tree with a serializer of our own would be this file again.
namespace coni {

namespace {

// The length of the valid UTF-8 sequence at text[i], or 0 when the byte starts none.
std::size_t utf8Length(std::string_view text, std::size_t i) {
  const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(text[k]); };
  const unsigned char first = byte(i);
  std::size_t length = 0;
  unsigned low = 0x80, high = 0xbf;  // the range of the second byte (no overlongs, no surrogates)
  if (first >= 0xc2 && first <= 0xdf) length = 2;
  else if (first >= 0xe0 && first <= 0xef) length = 3, low = first == 0xe0 ? 0xa0 : 0x80, high = first == 0xed ? 0x9f : 0xbf;
  else if (first >= 0xf0 && first <= 0xf4) length = 4, low = first == 0xf0 ? 0x90 : 0x80, high = first == 0xf4 ? 0x8f : 0xbf;
  else return 0;
  if (i + length > text.size()) return 0;
  if (byte(i + 1) < low || byte(i + 1) > high) return 0;
  for (std::size_t k = 2; k < length; ++k)
    if (byte(i + k) < 0x80 || byte(i + k) > 0xbf) return 0;
  return length;
}

}  // namespace

std::string jsonQuote(std::string_view text) {
  std::string out = "\"";
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    const auto byte = static_cast<unsigned char>(c);
    if (byte >= 0x80) {  // JSON is UTF-8: a byte that starts no valid sequence becomes U+FFFD
      const std::size_t length = utf8Length(text, i);
      if (length == 0) {
        out += "\\ufffd";
      } else {
        out.append(text.substr(i, length));
        i += length - 1;
      }
      continue;
    }
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      default:
        if (byte < 0x20) {
          char buffer[8];
          std::snprintf(buffer, sizeof buffer, "\\u%04x", byte);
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
