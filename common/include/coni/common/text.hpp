#pragma once
// Text formatting shared by the pages and reports coni writes (playback, sweep report) and
// its messages, one definition each so that they read the same everywhere.
#include <string>
#include <string_view>

namespace coni {

// `text` with & < > " as HTML entities: safe as element text and inside a double-quoted
// attribute. ' is left alone: harmless there, and every page keeps its bytes.
std::string escapeHtml(std::string_view text);

// `value` with `digits` digits after the point, as printf's "%.*f" writes it ("nan", "inf"
// and "-inf" when not finite).
std::string formatFixed(double value, int digits);

}  // namespace coni
