#include "flight_inputs.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>
#include <vector>

#include "coni/common/error.hpp"
#include "coni/common/json.hpp"

namespace coni::cli {

Eigen::Vector3d parsePointOption(const std::string& option, const std::string& text) {
  Eigen::Vector3d p;
  std::vector<std::string> items;
  std::stringstream stream(text);
  std::string item;
  while (std::getline(stream, item, ',')) items.push_back(item);
  if (!text.empty() && text.back() == ',') items.push_back("");
  bool ok = items.size() == 3;
  for (int i = 0; ok && i < 3; ++i) {
    char* end = nullptr;
    p(i) = std::strtod(items[i].c_str(), &end);
    ok = !items[i].empty() && *end == '\0' && std::isfinite(p(i));
  }
  if (!ok) throw InputError("option '--" + option + "': expected X,Y,Z in metres in N (three numbers), got '" + text + "'");
  for (int i = 0; i < 3; ++i)
    if (std::abs(p(i)) > 100.0)
      throw InputError("option '--" + option + "': each coordinate must be within +-100 m, got " + formatNumber(p(i)));
  return p;
}

}  // namespace coni::cli
