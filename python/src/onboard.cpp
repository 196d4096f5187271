// OnboardController: the controller as a vehicle runs it (onboard/onboard_controller.hpp), for
// a user's own loop: the inputs as they arrive, then one step a control period.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "coni/common/config.hpp"
#include "coni/common/error.hpp"
#include "coni/mpc/reference_window.hpp"
#include "coni/onboard/onboard_config.hpp"
#include "coni/onboard/onboard_controller.hpp"
#include "coni/vehicles/vehicle.hpp"

namespace py = pybind11;

namespace coni::python {
namespace {

Eigen::Quaterniond quaternion(const Eigen::Vector4d& wxyz, const char* what) {
  const double norm = wxyz.norm();
  if (!std::isfinite(norm) || std::abs(norm - 1.0) > 1e-6)
    throw InputError(std::string(what) + ": expected a unit quaternion (w, x, y, z), its norm is " + formatNumber(norm));
  return Eigen::Quaterniond(wxyz(0), wxyz(1), wxyz(2), wxyz(3));
}

class PyOnboardController {
 public:
  PyOnboardController(const std::string& vehicle, const std::optional<std::string>& preset, const std::optional<std::string>& config_file,
                      const std::vector<std::string>& set, double command_delay_s) {
    std::vector<ConfigOverride> overrides;
    for (const std::string& text : set) overrides.push_back(parseConfigOverride(text));
    const onboard::OnboardConfig config = onboard::loadOnboardConfig(preset.value_or(""), config_file.value_or(""), overrides);
    flown_ = vehicles::loadVehicle(vehicle.empty() ? vehicles::kDefaultVehicle : vehicle);
    if (!(command_delay_s >= 0.0 && command_delay_s <= 1.0))
      throw InputError("command_delay_s: must be in [0, 1] s, got " + formatNumber(command_delay_s));
    controller_ = std::make_unique<onboard::OnboardController>(config, onboard::modelledVehicle(config, flown_), command_delay_s);
  }

  void addImu(double stamp_s, double arrival_s, const Eigen::Vector3d& f_N_mps2, const Eigen::Vector3d& rate_N_radps) {
    mpc::FrameMotion raw;
    raw.specific_force_N_mps2 = f_N_mps2;
    raw.rate_N_radps = rate_N_radps;
    controller_->addImu(stamp_s, arrival_s, raw);
  }

  void addMeasurement(double stamp_s, double arrival_s, const Eigen::Vector3d& p_N_m, const Eigen::Vector3d& v_N_mps,
                      const Eigen::Vector4d& q_NB) {
    controller_->addMeasurement(stamp_s, arrival_s, {p_N_m, v_N_mps, quaternion(q_NB, "q_NB")});
  }

  py::dict step(double t_s, py::object target, const Eigen::Vector3d& p_N_m, const Eigen::Vector3d& v_N_mps, const Eigen::Vector4d& q_NB,
                const Eigen::Vector3d& f_N_mps2, const Eigen::Vector3d& rate_N_radps, const Eigen::Vector3d& beta_N_radps2) {
    const mpc::ReferenceWindow& window = windowOf(target);
    const mpc::RelativeState measured{p_N_m, v_N_mps, quaternion(q_NB, "q_NB")};
    mpc::FrameMotion imu;
    imu.specific_force_N_mps2 = f_N_mps2;
    imu.rate_N_radps = rate_N_radps;
    imu.angular_accel_N_radps2 = beta_N_radps2;
    onboard::OnboardStepInfo info;
    mpc::Command command;
    {
      py::gil_scoped_release released;
      command = controller_->step(t_s, measured, imu, window, info);
    }
    py::dict out;
    out["thrust_mps2"] = command.thrust_mps2;
    out["rate_B_radps"] = Eigen::Vector3d(command.rate_B_radps);
    out["status"] = mpc::solveStatusName(info.solve.status);
    out["fallback"] = info.solve.fallback;
    out["sqp_iterations"] = info.solve.sqp_iterations;
    out["qp_iterations"] = info.solve.qp_iterations;
    out["from_estimator"] = info.from_estimator;
    out["state_time_s"] = info.state_time_s;
    out["x0_p_N_m"] = Eigen::Vector3d(info.x0.p_N_m);
    out["x0_v_N_mps"] = Eigen::Vector3d(info.x0.v_N_mps);
    const Eigen::Quaterniond& q = info.x0.q_NB;
    out["x0_q_NB"] = Eigen::Vector4d(q.w(), q.x(), q.y(), q.z());
    out["specific_force_bias_N_mps2"] = Eigen::Vector3d(info.specific_force_bias_N_mps2);
    return out;
  }

  std::string modelledVehicleName() const { return controller_->modelledVehicle().name; }
  int horizon() const { return controller_->horizon(); }

 private:
  // A Reference's window is built once and kept while the same Reference is flown (its samples
  // are copied into the window); a point's is built each step (three numbers).
  const mpc::ReferenceWindow& windowOf(py::object target) {
    if (py::isinstance<Reference>(target)) {
      if (!window_reference_ || !window_reference_.is(target)) {
        window_ = std::make_unique<mpc::FixedPlanWindow>(target.cast<const Reference&>());
        window_reference_ = target;
      }
      return *window_;
    }
    const std::vector<double> p = target.cast<std::vector<double>>();
    if (p.size() != 3) throw InputError("target: expected a Reference or a point (x, y, z) in metres in N");
    window_reference_ = py::object();
    window_ = std::make_unique<mpc::FixedPointWindow>(Eigen::Vector3d(p[0], p[1], p[2]));
    return *window_;
  }

  vehicles::VehicleDescription flown_;
  std::unique_ptr<onboard::OnboardController> controller_;
  std::unique_ptr<mpc::ReferenceWindow> window_;
  py::object window_reference_;
};

}  // namespace

void registerOnboard(py::module_& m) {
  py::class_<PyOnboardController>(m, "_OnboardController")
      .def(py::init<const std::string&, const std::optional<std::string>&, const std::optional<std::string>&, const std::vector<std::string>&,
                    double>(),
           py::arg("vehicle"), py::arg("controller"), py::arg("controller_config"), py::arg("set"), py::arg("command_delay_s"))
      .def("add_imu", &PyOnboardController::addImu, py::arg("stamp_s"), py::arg("arrival_s"), py::arg("f_N_mps2"), py::arg("rate_N_radps"))
      .def("add_measurement", &PyOnboardController::addMeasurement, py::arg("stamp_s"), py::arg("arrival_s"), py::arg("p_N_m"),
           py::arg("v_N_mps"), py::arg("q_NB"))
      .def("step", &PyOnboardController::step, py::arg("t_s"), py::arg("target"), py::arg("p_N_m"), py::arg("v_N_mps"), py::arg("q_NB"),
           py::arg("f_N_mps2"), py::arg("rate_N_radps"), py::arg("beta_N_radps2"))
      .def_property_readonly("modelled_vehicle", &PyOnboardController::modelledVehicleName)
      .def_property_readonly("horizon", &PyOnboardController::horizon);
}

}  // namespace coni::python
