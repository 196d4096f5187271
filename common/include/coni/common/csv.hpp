#pragma once
// The fields of one line of coni's CSV files (references, flight logs, sweep results): split
// at every comma, no quoting (the files hold numbers and plain names).
#include <string_view>
#include <vector>

namespace coni {

// Views into `line`, which must outlive them: "" is one empty field, "a," two.
void splitCsvFields(std::string_view line, std::vector<std::string_view>& fields);

}  // namespace coni
