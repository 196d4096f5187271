#pragma once
// A small JSON writer for the CLI's --json output: one object, keys in insertion order,
// numbers in shortest round-trip form, non-finite numbers as null. (By hand: src/json.cpp says
// why; coni/common/json_read.hpp reads JSON back.)
#include <cstdint>
#include <string>
#include <string_view>

namespace coni {

class JsonWriter {
 public:
  JsonWriter& beginObject(std::string_view key = {});
  JsonWriter& endObject();
  JsonWriter& beginArray(std::string_view key = {});
  JsonWriter& endArray();
  JsonWriter& value(std::string_view key, double number);
  JsonWriter& value(std::string_view key, std::int64_t number);
  JsonWriter& value(std::string_view key, std::uint64_t number);
  JsonWriter& value(std::string_view key, int number) { return value(key, static_cast<std::int64_t>(number)); }
  JsonWriter& null(std::string_view key);  // a value that does not apply
  JsonWriter& value(std::string_view key, bool flag);
  JsonWriter& value(std::string_view key, std::string_view text);
  JsonWriter& value(std::string_view key, const char* text) { return value(key, std::string_view(text)); }
  const std::string& text() const { return text_; }

 private:
  void prefix(std::string_view key);
  std::string text_;
  bool need_comma_ = false;
};

std::string jsonQuote(std::string_view text);

}  // namespace coni
