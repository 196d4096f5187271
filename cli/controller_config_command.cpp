#include "coni/common/config.hpp"
#include "coni/mpc/ocp.hpp"
#include "commands.hpp"

namespace coni::cli {

int controllerConfigCommand(const std::vector<std::string>& argv, std::ostream& out) {
  Arguments arguments("coni controller-config [--controller-config CONTROLLER.yaml] [--set KEY=VALUE ...]",
                      "Prints the controller config as YAML with a comment on every key: the defaults, or a\n"
                      "file with overrides applied, after checking it.",
                      {{"controller-config", "CONTROLLER.yaml", "controller YAML to check and print in full"},
                       {"set", "KEY=VALUE", "override one key", true}});
  if (!arguments.parseOrHelp(argv, out)) return 0;
  std::vector<ConfigOverride> overrides;
  for (const std::string& text : arguments.all("set")) overrides.push_back(parseConfigOverride(text));
  mpc::ControllerConfig config = loadControllerConfig(arguments, overrides);
  YamlConfigWriter writer;
  config.visit(writer);
  out << writer.text();
  return 0;
}

}  // namespace coni::cli
