#pragma once
// The page's script and style: playback/web bundled with its npm dependencies at build time
// (playback/CMakeLists.txt) and compiled in, so the generator needs no files at run time.
#include <string_view>

namespace coni::playback {

std::string_view pageScript();
std::string_view pageStyle();

}  // namespace coni::playback
