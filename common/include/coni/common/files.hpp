#pragma once
// File output that never leaves half a file under the real name.
#include <string>

namespace coni {

// Writes `content` to a temporary file beside `path`, flushes it, and renames it into
// place. Throws InputError naming the path when the folder cannot be written.
void writeFileAtomically(const std::string& path, const std::string& content);

}  // namespace coni
