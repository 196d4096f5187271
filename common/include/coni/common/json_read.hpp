#pragma once
// Reading JSON back (RFC 8259, parsed by nlohmann-json): the check of a flight log's run line,
// the leaves of a results file's spec and of the metrics, one member of an object.
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace coni {

// How deep a checked object may nest: the playback page parses what it embeds in the browser.
inline constexpr int kMaxJsonDepth = 64;

// Empty when `text` is exactly one JSON object (whitespace around it allowed) nested at most
// kMaxJsonDepth deep; otherwise, in one line, what is wrong and at which character (1-based).
std::string jsonObjectError(std::string_view text);

// One leaf (number, string, true, false or null) of a JSON text.
struct JsonLeaf {
  std::string key;   // the object keys down to it joined by the separator; an array item is [i] after '.', _i after '_'
  std::string text;  // a number as written, true/false as 1/0, a string unquoted (unescaped), null as ""
  bool is_null = false;
};

// Every leaf in document order (an empty object or array has none). Throws std::runtime_error
// for malformed JSON: it reads what coni wrote (the metrics, a results file's checked spec line).
std::vector<JsonLeaf> flattenJson(std::string_view json, char separator = '_');

// The text of the top-level member `key` of the JSON object `json` exactly as written (an
// object, array, string with its quotes, number or literal); empty when absent or malformed.
std::string jsonMember(std::string_view json, std::string_view key);

// `json` with each string value for which `edit(key, value)` returns a text replaced by that
// text, JSON-quoted; key as flattenJson's with '.' ("inputs.reference", "list[2]"), value
// unescaped. Everything else stays byte for byte. Throws std::runtime_error for malformed JSON.
std::string editJsonStrings(std::string_view json,
                            const std::function<std::optional<std::string>(const std::string& key, const std::string& value)>& edit);

}  // namespace coni
