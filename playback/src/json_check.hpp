#pragma once
// A strict JSON syntax check (RFC 8259), so that text embedded in the page always parses.
#include <string>
#include <string_view>

namespace coni::playback {

// Empty when `text` is exactly one JSON object (surrounding whitespace allowed); otherwise
// what is wrong and at which character (1-based).
std::string jsonObjectError(std::string_view text);

}  // namespace coni::playback
