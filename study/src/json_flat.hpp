#pragma once
// A flattening reader for the JSON this project writes (JsonWriter): nested keys joined by
// the separator (arrays: [i] with '.', _i with '_'), each leaf as its text: numbers as written, true/false as 1/0, null as
// an empty value, strings unquoted. For the rows of a results file and for naming the first
// difference between two specs.
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace coni::study::detail {

struct FlatValue {
  std::string key;
  std::string text;
  bool is_null = false;
};

// Throws std::runtime_error for malformed JSON (it only ever reads what coni wrote).
std::vector<FlatValue> flattenJson(std::string_view json, char separator = '_');

// The first key whose value differs (or that only one side has), as
// "key: A there, B here"; empty when equal.
std::string firstDifference(std::string_view there_json, std::string_view here_json);

}  // namespace coni::study::detail

namespace coni::study::detail {
// The text of the top-level member `key` of a JSON object (an object, array or scalar), or
// empty when absent.
std::string jsonMember(std::string_view json, std::string_view key);
}  // namespace coni::study::detail
