#pragma once
// One escaping for the text formats that write a string in double quotes (a YAML config, a
// reference file's header): \" \\ \n \t \r and \xHH for the other control bytes, which both
// readers undo.
#include <string>

namespace coni::detail {

inline std::string doubleQuoted(const std::string& text) {
  static const char* hex = "0123456789abcdef";
  std::string quoted = "\"";
  for (const char c : text) {
    const auto byte = static_cast<unsigned char>(c);
    switch (c) {
      case '"': quoted += "\\\""; break;
      case '\\': quoted += "\\\\"; break;
      case '\n': quoted += "\\n"; break;
      case '\t': quoted += "\\t"; break;
      case '\r': quoted += "\\r"; break;
      default:
        if (byte < 0x20 || byte == 0x7f) {
          quoted += "\\x";
          quoted += hex[byte >> 4];
          quoted += hex[byte & 15];
        } else {
          quoted += c;
        }
    }
  }
  return quoted + "\"";
}

}  // namespace coni::detail
