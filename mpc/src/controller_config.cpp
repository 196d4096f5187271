#include "coni/mpc/controller_config.hpp"

#include <cmath>
#include <iterator>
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
  v.field("position", position, "on p - p_ref, per axis; [0, 1e6]");
  v.field("velocity", velocity, "on v - v_ref, per axis; [0, 1e6]");
  v.field("attitude", attitude, "on the attitude error 2 vec(q_ref^-1 q), per axis; [0, 1e6]");
  v.field("thrust", thrust, "on T - T_ref; [1e-6, 1e6]");
  v.field("rate_xy", rate_xy, "on wx and wy; [1e-6, 1e6]");
  v.field("rate_z", rate_z, "on wz; [1e-6, 1e6]");
  v.field("terminal_scale", terminal_scale, "terminal weight = this * state weight; [0, 1e3]");
}

void WeightsConfig::validate() const {
  // NaN fails every comparison below, so it is refused with the rest.
  for (int i = 0; i < 3; ++i) {
    requireField(position(i) >= 0.0 && position(i) <= 1e6, "weights.position", "in [0, 1e6]", position(i));
    requireField(velocity(i) >= 0.0 && velocity(i) <= 1e6, "weights.velocity", "in [0, 1e6]", velocity(i));
    requireField(attitude(i) >= 0.0 && attitude(i) <= 1e6, "weights.attitude", "in [0, 1e6]", attitude(i));
  }
  requireField(thrust >= 1e-6 && thrust <= 1e6, "weights.thrust", "in [1e-6, 1e6] (the QP needs positive input weights)", thrust);
  requireField(rate_xy >= 1e-6 && rate_xy <= 1e6, "weights.rate_xy", "in [1e-6, 1e6]", rate_xy);
  requireField(rate_z >= 1e-6 && rate_z <= 1e6, "weights.rate_z", "in [1e-6, 1e6]", rate_z);
  requireField(terminal_scale >= 0.0 && terminal_scale <= 1e3, "weights.terminal_scale", "in [0, 1e3]", terminal_scale);
}

void VerticalSpeedBoundConfig::visit(ConfigVisitor& v) {
  v.field("enabled", enabled, "penalise |v_z| above max_mps (the authors' state bound, soft)");
  v.field("max_mps", max_mps, "the bound b on |v_z|; [0.05, 20] m/s");
  v.field("weight", weight, "w of the penalty w max(0, |v_z| - b)^2 at every node; [1e-3, 1e7]");
}

void VerticalSpeedBoundConfig::validate() const {
  requireField(max_mps >= 0.05 && max_mps <= 20.0, "vz_bound.max_mps", "in [0.05, 20] m/s", max_mps);
  requireField(weight >= 1e-3 && weight <= 1e7, "vz_bound.weight", "in [1e-3, 1e7]", weight);
}

void ControllerConfig::visit(ConfigVisitor& v) {
  static const std::string solver_doc = solverKindList(true);
  v.field("solver", solver, solver_doc);
  v.field("horizon_s", horizon_s, "prediction horizon: a whole number of step_s, 1 to 200 steps");
  v.field("step_s", step_s, "shooting interval; [1e-3, 1] s");
  v.field("substeps", substeps, "RK4 steps per shooting interval; [1, 100], at most 2000 over the horizon");
  v.section("weights", weights, "cost weights (the paper's authors' values by default)");
  // The input bounds are not keys: they are the modelled vehicle's limits (onboard::mpcOnVehicle).
  v.field("feedforward", feedforward, "input reference from the reference's flatness T, w (else hover)");
  v.section("vz_bound", vz_bound, "a soft bound on the vertical speed |v_z| (off in the paper)");
  v.field("qp_max_iterations", qp_max_iterations, "active-set iterations per QP; [0, 10000]");
  v.field("sqp_max_iterations", sqp_max_iterations, "solver sqp: iterations per step; [1, 1000]");
  v.field("sqp_tolerance", sqp_tolerance, "solver sqp: stop when a step moves no variable more than this; (1e-15, 1]");
}

void ControllerConfig::validate() const {
  // The ranges keep every step's work bounded (no hang from an iteration cap of 2e9 with a
  // tolerance of 1e-300) and every value physical; NaN fails every comparison.
  if (!parseSolverKind(solver)) throw InputError("solver: unknown solver '" + solver + "' (known: " + solverKindList(false) + ")");
  requireField(step_s >= 1e-3 && step_s <= 1.0, "step_s", "in [1e-3, 1] s", step_s);
  requireField(horizon_s >= step_s && horizon_s <= 200.0 * step_s, "horizon_s", "between 1 and 200 steps of step_s", horizon_s);
  requireField(std::abs(horizon_s / step_s - std::round(horizon_s / step_s)) < 1e-9, "horizon_s",
               "a whole number of step_s", horizon_s);
  requireField(substeps >= 1 && substeps <= 100, "substeps", "in [1, 100]", substeps);
  requireField(horizon() * substeps <= 2000, "substeps", "at most 2000 RK4 steps over the horizon (horizon_s / step_s * substeps)",
               substeps);
  weights.validate();
  vz_bound.validate();
  requireField(thrust_min_mps2 >= 0.0 && thrust_min_mps2 < kGravity_mps2, "thrust_min_mps2", "in [0, 9.81) (below hover)",
               thrust_min_mps2);
  requireField(thrust_max_mps2 > kGravity_mps2 && thrust_max_mps2 <= 1e3, "thrust_max_mps2", "in (9.81, 1e3] (above hover)",
               thrust_max_mps2);
  requireField(rate_max_xy_radps > 0.0 && rate_max_xy_radps <= 1e3, "rate_max_xy_radps", "in (0, 1e3]", rate_max_xy_radps);
  requireField(rate_max_z_radps > 0.0 && rate_max_z_radps <= 1e3, "rate_max_z_radps", "in (0, 1e3]", rate_max_z_radps);
  requireField(beta_hold_s >= 0.0, "beta_hold_s", "at least 0 s (infinite: the whole horizon)", beta_hold_s);
  requireField(qp_max_iterations >= 0 && qp_max_iterations <= 10000, "qp_max_iterations", "in [0, 10000]", qp_max_iterations);
  requireField(sqp_max_iterations >= 1 && sqp_max_iterations <= 1000, "sqp_max_iterations", "in [1, 1000]", sqp_max_iterations);
  requireField(sqp_tolerance > 1e-15 && sqp_tolerance <= 1.0, "sqp_tolerance", "in (1e-15, 1]", sqp_tolerance);
}

int ControllerConfig::horizon() const { return static_cast<int>(std::lround(horizon_s / step_s)); }

}  // namespace coni::mpc
