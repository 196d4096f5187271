#pragma once
// The MPC's settings (docs/controller.md): horizon, weights, input bounds, the soft |v_z|
// bound, the solver and its iteration limits. YAML keys by member name (ConfigVisitor).
#include <limits>
#include <string>

#include "coni/common/config.hpp"
#include "coni/mpc/relative_model.hpp"
#include "coni/mpc/riccati_qp.hpp"

namespace coni::mpc {

struct WeightsConfig {
  Eigen::Vector3d position{500.0, 500.0, 500.0};  // on p - p_ref (1/m^2)
  Eigen::Vector3d velocity{10.0, 10.0, 10.0};     // on v - v_ref
  Eigen::Vector3d attitude{50.0, 50.0, 50.0};     // on the attitude error e_q
  double thrust = 1.0;                            // on T - T_ref
  double rate_xy = 10.0;                          // on wx, wy
  double rate_z = 10.0;                           // on wz
  double terminal_scale = 1.0;                    // Q_N = scale * Q
  void visit(ConfigVisitor& v);  // every field's range
};

// The authors' |v_z| <= b state bound, soft: a one-sided penalty w max(0, |v_z| - b)^2 at
// every node, one more least-squares residual, so that the Gauss-Newton structure stays (it
// adds to Q and q on v_z alone, where the bound is exceeded).
struct VerticalSpeedBoundConfig {
  bool enabled = false;
  double max_mps = 1.0;    // b
  double weight = 1e5;     // w (s^2/m^2): against the position's 500, a 3 m step down held 5 % over b
  void visit(ConfigVisitor& v);  // every field's range
};

struct ControllerConfig {
  std::string solver = "rti";        // a name in kSolverKindNames (solver_kind.hpp)
  double horizon_s = 2.0;
  double step_s = 0.1;
  int substeps = 1;                  // RK4 steps per shooting interval
  WeightsConfig weights;
  // Input bounds: in a flight, the modelled vehicle's limits (onboard::mpcOnVehicle; not YAML
  // keys); these are the paper's, for the MPC on its own.
  double thrust_min_mps2 = 2.0;
  double thrust_max_mps2 = 20.0;
  double rate_max_xy_radps = 3.14;
  double rate_max_z_radps = 3.14;
  // How long the horizon follows the frame's beta: Omega(t) = Omega + beta min(t, hold), then
  // held. Infinite: the paper's beta held over the whole horizon. In a flight it is the
  // controller's beta.hold_s (onboard::mpcOnVehicle; not an MPC key).
  double beta_hold_s = std::numeric_limits<double>::infinity();
  bool feedforward = true;           // u_ref from the reference's flatness T, w (false: hover, the paper)
  VerticalSpeedBoundConfig vz_bound;
  int qp_max_iterations = QpSettings{}.max_iterations;  // active-set iterations per QP
  int sqp_max_iterations = 50;       // solver sqp
  double sqp_tolerance = 1e-9;       // solver sqp: max |du|, |dx| of a step
  void visit(ConfigVisitor& v);
  void validate() const;
  int horizon() const;               // N = horizon_s / step_s
  InputVector lowerBound() const { return {thrust_min_mps2, -rate_max_xy_radps, -rate_max_xy_radps, -rate_max_z_radps}; }
  InputVector upperBound() const { return {thrust_max_mps2, rate_max_xy_radps, rate_max_xy_radps, rate_max_z_radps}; }
};

}  // namespace coni::mpc
