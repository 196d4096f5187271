#include "coni/common/config.hpp"
#include "commands.hpp"

namespace coni::cli {

int controllerConfigCommand(const std::vector<std::string>& argv, std::ostream& out) {
  std::vector<Option> options = controllerOptions();
  options.push_back({"set", "KEY=VALUE", "override one key (estimator.enabled=false, weights.position=[500,500,500])", true});
  Arguments arguments("coni controller-config [--controller NAME] [--controller-config CONTROLLER.yaml] [--set KEY=VALUE ...]",
                      "Prints the controller config as YAML with a comment on every key: a preset's (default\n"
                      "'default'), with a file and overrides applied over it, after checking it.",
                      options);
  if (!arguments.parseOrHelp(argv, out)) return 0;
  std::vector<ConfigOverride> overrides;
  for (const std::string& text : arguments.all("set")) overrides.push_back(parseConfigOverride(text));
  onboard::OnboardConfig config = loadControllerConfig(arguments, overrides);
  YamlConfigWriter writer;
  config.visit(writer);
  out << writer.text();
  return 0;
}

}  // namespace coni::cli
