#include "shipped_files.hpp"

#include <filesystem>
#include <system_error>

namespace coni::cli {

std::string shippedFile(const std::string& name) {
  namespace fs = std::filesystem;
  std::error_code error;
  // An installed coni: bin/coni beside share/coni/trajectories.
  const fs::path exe = fs::read_symlink("/proc/self/exe", error);
  if (!error) {
    const fs::path installed = exe.parent_path() / CONI_DATA_FROM_BIN / "trajectories" / name;
    if (fs::is_regular_file(installed, error)) return installed.lexically_normal().string();
  }
  // A build tree: the sources it was built from.
  return std::string(CONI_SOURCE_DIR) + "/trajectories/" + name;
}

}  // namespace coni::cli
