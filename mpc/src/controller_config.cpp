#include "coni/mpc/controller_config.hpp"

#include <cmath>
#include <iterator>
#include <optional>
#include <string>

#include "coni/mpc/solver_kind.hpp"

namespace coni::mpc {
namespace {

// kSolverKindNames as the solver field's doc, "rti (one SQP iteration per step), ... or
// ipopt", or as the list in an error message, "rti, sqp, ipopt".
std::string solverKindList(bool with_docs) {
  std::string list;
  const std::size_t n = std::size(kSolverKindNames);
  for (std::size_t i = 0; i < n; ++i) {
    const SolverKindName& entry = kSolverKindNames[i];
    if (i > 0) list += with_docs && i + 1 == n ? " or " : ", ";
    list += entry.name;
    if (with_docs && !entry.doc.empty()) list.append(" (").append(entry.doc).append(")");
  }
  return list;
}

}  // namespace

void WeightsConfig::visit(ConfigVisitor& v) {
  v.field("position", position, "on p - p_ref, per axis", Range::closed(0.0, 1e6));
  v.field("velocity", velocity, "on v - v_ref, per axis", Range::closed(0.0, 1e6));
  v.field("attitude", attitude, "on the attitude error 2 vec(q_ref^-1 q), per axis", Range::closed(0.0, 1e6));
  // The input weights stay positive: the QP needs them so.
  v.field("thrust", thrust, "on T - T_ref", Range::closed(1e-6, 1e6));
  v.field("rate_xy", rate_xy, "on wx and wy", Range::closed(1e-6, 1e6));
  v.field("rate_z", rate_z, "on wz", Range::closed(1e-6, 1e6));
  v.field("terminal_scale", terminal_scale, "terminal weight = this * state weight", Range::closed(0.0, 1e3));
}

void VerticalSpeedBoundConfig::visit(ConfigVisitor& v) {
  v.field("enabled", enabled, "penalise |v_z| above max_mps (the authors' state bound, soft)");
  v.field("max_mps", max_mps, "the bound b on |v_z| (m/s)", Range::closed(0.05, 20.0));
  v.field("weight", weight, "w of the penalty w max(0, |v_z| - b)^2 at every node", Range::closed(1e-3, 1e7));
}

void ControllerConfig::visit(ConfigVisitor& v) {
  static const std::string solver_doc = solverKindList(true);
  v.field("solver", solver, solver_doc);
  v.field("horizon_s", horizon_s, "prediction horizon: a whole number of step_s, 1 to 200 steps");
  v.field("step_s", step_s, "shooting interval (s)", Range::closed(1e-3, 1.0));
  v.field("substeps", substeps, "RK4 steps per shooting interval, at most 2000 over the horizon", Range::closed(1, 100));
  v.section("weights", weights, "cost weights (the paper's authors' values by default)");
  // The input bounds are not keys: they are the modelled vehicle's limits (onboard::mpcOnVehicle).
  v.field("feedforward", feedforward, "input reference from the reference's flatness T, w (else hover)");
  v.section("vz_bound", vz_bound, "a soft bound on the vertical speed |v_z| (off in the paper)");
  v.field("qp_max_iterations", qp_max_iterations, "active-set iterations per QP", Range::closed(0, 10000));
  v.field("sqp_max_iterations", sqp_max_iterations, "solver sqp: iterations per step", Range::closed(1, 1000));
  v.field("sqp_tolerance", sqp_tolerance, "solver sqp: stop when a step moves no variable more than this",
          Range::openLow(1e-15, 1.0));
}

void ControllerConfig::validate() const {
  // The ranges (visit()) keep every step's work bounded (no hang from an iteration cap of 2e9
  // with a tolerance of 1e-300) and every value physical; NaN fails every comparison. The
  // input bounds and the beta hold are no keys: whoever sets them (onboard::mpcOnVehicle) is
  // checked here.
  const std::optional<SolverKind> kind = parseSolverKind(solver);
  if (!kind) throw InputError("solver: unknown solver '" + solver + "' (known: " + solverKindList(false) + ")");
  if (*kind == SolverKind::kIpopt && !CONI_WITH_IPOPT)
    throw InputError("solver: 'ipopt' is not in this build (configured without Ipopt: CONI_CONTROLLER_ONLY); use rti or sqp");
  requireField(horizon_s >= step_s && horizon_s <= 200.0 * step_s, "horizon_s", "between 1 and 200 steps of step_s", horizon_s);
  requireField(std::abs(horizon_s / step_s - std::round(horizon_s / step_s)) < 1e-9, "horizon_s",
               "a whole number of step_s", horizon_s);
  requireField(horizon() * substeps <= 2000, "substeps", "at most 2000 RK4 steps over the horizon (horizon_s / step_s * substeps)",
               substeps);
  requireField(thrust_min_mps2 >= 0.0 && thrust_min_mps2 < kGravity_mps2, "thrust_min_mps2", "in [0, 9.81) (below hover)",
               thrust_min_mps2);
  requireField(thrust_max_mps2 > kGravity_mps2 && thrust_max_mps2 <= 1e3, "thrust_max_mps2", "in (9.81, 1e3] (above hover)",
               thrust_max_mps2);
  requireField(rate_max_xy_radps > 0.0 && rate_max_xy_radps <= 1e3, "rate_max_xy_radps", "in (0, 1e3]", rate_max_xy_radps);
  requireField(rate_max_z_radps > 0.0 && rate_max_z_radps <= 1e3, "rate_max_z_radps", "in (0, 1e3]", rate_max_z_radps);
  requireField(beta_hold_s >= 0.0, "beta_hold_s", "at least 0 s (infinite: the whole horizon)", beta_hold_s);
}

int ControllerConfig::horizon() const { return static_cast<int>(std::lround(horizon_s / step_s)); }

}  // namespace coni::mpc
