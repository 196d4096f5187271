#pragma once
// The project's error type for bad input. The CLI prints what() as one line on stderr and
// exits 2; libraries throw it and never print.
#include <stdexcept>
#include <string>
#include <string_view>

namespace coni {

// Input that a user can fix: a file, a field, a value. The message names all three. Any other
// exception is a programmer's error, a bug (exit 3): std::invalid_argument or std::out_of_range
// for a caller's broken precondition, std::logic_error for coni's own (docs/conventions.md).
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// `text` with every control character (a line break, a tab, ESC...) written as an escape
// (\n, \t, \x1b): what an error message quotes stays one line.
std::string escapeControl(std::string_view text);

// A number as it should read in an error message: shortest round-trip form, "nan", "inf".
std::string formatNumber(double value);

}  // namespace coni
