#pragma once
// The controller's solvers by name: ControllerConfig::solver is one of these names (a YAML
// string), parsed once when the controller is built. This table is the one list of them:
// the config's check, its error message and its documentation are made from it.
#include <optional>
#include <string_view>

namespace coni::mpc {

enum class SolverKind {
  kRti,    // Gauss-Newton SQP, one iteration a step (the real-time iteration)
  kSqp,    // the same SQP iterated to convergence
  kIpopt,  // the whole NLP by Ipopt: the reference optimum
};

struct SolverKindName {
  SolverKind kind;
  std::string_view name;
  std::string_view doc;  // for the config's documentation; empty: the name says it
};
inline constexpr SolverKindName kSolverKindNames[] = {
    {SolverKind::kRti, "rti", "one SQP iteration per step"},
    {SolverKind::kSqp, "sqp", "iterated to convergence"},
    {SolverKind::kIpopt, "ipopt", ""},
};

// nullopt for a name that is not in the table.
constexpr std::optional<SolverKind> parseSolverKind(std::string_view name) {
  for (const SolverKindName& entry : kSolverKindNames)
    if (entry.name == name) return entry.kind;
  return std::nullopt;
}

}  // namespace coni::mpc
