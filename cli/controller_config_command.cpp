#include "coni/common/config.hpp"
#include "commands.hpp"

namespace coni::cli {

int controllerConfigCommand(const std::vector<std::string>& argv, std::ostream& out) {
  CommandLine command("coni controller-config [--controller NAME] [--controller-config CONTROLLER.yaml] [--set KEY=VALUE ...]",
                      "Prints the controller config as YAML with a comment on every key: a preset's (default\n"
                      "'default'), with a file and overrides applied over it, after checking it.");
  ControllerOptions options;
  options.declare(command);
  std::vector<std::string> set;
  command.option("--set", set, "KEY=VALUE", "override one key (estimator.enabled=false, weights.position=[500,500,500])");
  if (!command.parse(argv, out)) return 0;
  const std::vector<ConfigOverride> overrides = setOverrides(set);
  onboard::OnboardConfig config = loadControllerConfig(options, overrides);
  YamlConfigWriter writer;
  config.visit(writer);
  out << writer.text();
  return 0;
}

}  // namespace coni::cli
